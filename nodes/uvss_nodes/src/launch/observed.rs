//! What the launcher reads and keeps of a run it observes: the plant's progress and last step,
//! and the caps that keep an unbounded run's record to a window.

use std::time::Duration;

use super::*;

/// The plant's progress from its `/diagnostics`: step and missed steps.
pub(super) fn plant_progress(
    status: &uvss_msgs::DiagnosticStatus,
    namespace: &str,
) -> Option<(u64, u64)> {
    if status.name != format!("{}/plant_simulator", namespace.trim_end_matches('/')) {
        return None;
    }
    let value = |k: &str| {
        status
            .values
            .iter()
            .find(|v| v.key == k)
            .and_then(|v| v.value.parse::<u64>().ok())
    };
    Some((value("step")?, value("missed_steps")?))
}

/// Keep at most `cap` of the newest entries of `v` (an unbounded run keeps a window).
pub(super) fn keep_newest<T>(v: &mut Vec<T>, cap: usize) {
    if v.len() > cap {
        v.drain(..v.len() - cap / 2);
    }
}

/// After the plant is done, how long the observer waits at most for the controllers' last
/// tuning states.
pub(super) const TUNING_DRAIN: Duration = Duration::from_secs(3);

/// The observed odometry has run to the end once it is within this much of the plant's last
/// step (its last few samples need not come), ns.
pub(super) const ODOMETRY_SLACK_NS: u64 = 10_000_000;

/// The sim time of the plant's last step, from the summary it writes when done, ns.
pub(super) fn plant_final_ns(stats: &std::path::Path) -> Option<u64> {
    let text = std::fs::read_to_string(stats).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let s = v.get("sim_seconds")?.as_f64()?;
    // Stamps are whole nanoseconds of k / rate; the summary prints six decimals.
    Some((s * 1e9 - 1e3).max(0.0) as u64)
}

/// How much of each observed series an unbounded run keeps: its last two minutes.
pub(super) const WINDOW_S: f64 = 120.0;

/// The most entries of each observed series the launcher keeps (a window of [`WINDOW_S`] at
/// each series' rate, in an unbounded run; everything otherwise). One count for all series
/// kept twenty minutes of odometry (stored every 10 ms) and hours of diagnostics: the launcher
/// grew by 5 MB a minute after its first two.
pub(super) struct Caps {
    pub(super) tuning: usize,
    pub(super) odometry: usize,
    pub(super) diagnostics: usize,
    pub(super) rosout: usize,
    pub(super) rss: usize,
}

impl Caps {
    pub(super) fn new(until_stopped: bool, control_rate_hz: f64, nodes: usize) -> Self {
        let window = |hz: f64| (WINDOW_S * hz).ceil() as usize;
        if !until_stopped {
            return Self {
                tuning: usize::MAX,
                odometry: usize::MAX,
                diagnostics: usize::MAX,
                rosout: usize::MAX,
                rss: usize::MAX,
            };
        }
        let diagnostics_hz = 1.0 / shell::DIAGNOSTICS_PERIOD.as_secs_f64();
        Self {
            tuning: window(control_rate_hz),
            odometry: window(100.0), // every 10 ms of sim time
            // A status per node and the launcher's summary per period.
            diagnostics: window(diagnostics_hz * (nodes + 1) as f64),
            rosout: 10_000,   // log lines: no rate; the newest ten thousand
            rss: window(5.0), // the 200 ms housekeeping tick
        }
    }
}

/// The `published: topic=N …` lines of the logs of this run's processes (`NAME.log` in `dir`),
/// summed per topic. Only theirs: a log directory used before by another layout holds logs of
/// processes this run did not start (`uvss demo` after a split run counted 1,265,595 published
/// messages, 170,070 of them its own).
pub(super) fn published_counts<'a>(
    dir: &Path,
    processes: impl Iterator<Item = &'a str>,
) -> std::collections::BTreeMap<String, u64> {
    let mut out = std::collections::BTreeMap::new();
    for name in processes {
        let Ok(text) = std::fs::read_to_string(dir.join(format!("{name}.log"))) else {
            continue;
        };
        for line in text.lines().filter_map(|l| l.strip_prefix("published: ")) {
            for (topic, n) in line.split_whitespace().filter_map(|w| w.rsplit_once('=')) {
                *out.entry(topic.to_string()).or_insert(0) += n.parse::<u64>().unwrap_or(0);
            }
        }
    }
    out
}

pub(super) fn stamp_ms(m: &Odometry) -> u64 {
    m.header.stamp.nanos() / 1_000_000
}
