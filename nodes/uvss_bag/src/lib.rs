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
