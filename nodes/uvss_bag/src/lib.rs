//! Bags of uvss runs, as rosbag2 directories with MCAP storage: what the recorder writes and the
//! `uvss bag` commands read. Pure: no DDS; the recorder and the player wrap it.

pub mod analyze;
pub mod cdr;
pub mod export;
pub mod info;
pub mod qos;
pub mod read;
pub mod recover;
pub mod write;

use std::path::{Path, PathBuf};

pub use qos::Qos;
pub use read::Bag;
pub use write::{BagSummary, BagWriter, TopicId, TopicInfo};

/// What went wrong with a bag, naming the path.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{}: {}", .0.display(), .1)]
    Io(PathBuf, std::io::Error),
    #[error("{}: does not exist", .0.display())]
    Missing(PathBuf),
    #[error("{}: already exists and is not empty", .0.display())]
    Exists(PathBuf),
    #[error("{}: not an MCAP file (no MCAP magic at its start)", .0.display())]
    NotMcap(PathBuf),
    #[error("{}: the file is unfinished or truncated (was its recorder killed?); `uvss bag recover {}` saves what was flushed", .0.display(), .0.display())]
    Unfinished(PathBuf),
    #[error("{}: {}", .0.display(), .1)]
    Mcap(PathBuf, mcap::McapError),
    #[error("{}: {}", .0.display(), .1)]
    Invalid(PathBuf, String),
    #[error("no topic `{topic}` in the bag; it has: {}", .available.join(", "))]
    UnknownTopic {
        topic: String,
        available: Vec<String>,
    },
}

impl BagError {
    pub(crate) fn io(path: &Path, e: std::io::Error) -> Self {
        Self::Io(path.to_path_buf(), e)
    }

    pub(crate) fn mcap(path: &Path, e: mcap::McapError) -> Self {
        Self::Mcap(path.to_path_buf(), e)
    }
}

/// Year, month, day, hour, minute, second (UTC) of `secs` since 1970-01-01, for naming bags.
pub fn utc_fields(secs: u64) -> [u64; 6] {
    // Civil date from days since the epoch (Howard Hinnant's algorithm).
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let rem = secs % 86_400;
    [
        y as u64,
        m as u64,
        d as u64,
        rem / 3600,
        rem % 3600 / 60,
        rem % 60,
    ]
}

/// [`utc_fields`] of now.
pub fn utc_now() -> [u64; 6] {
    utc_fields(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
    )
}
