//! `uvss bag play`: republish a bag on DDS with its recorded spacing and QoS, optionally with
//! `/clock` from the recorded times, so ROS 2 tools and the suite consume it.

use std::collections::HashMap;
use std::path::Path;
use std::pin::pin;
use std::time::Duration;

use anyhow::{anyhow, bail, Result};
use uvss_bag::{Bag, Qos};
use uvss_msgs::{Clock, Time};

use crate::node::raw::{self, RawCdr};
use crate::node::shell::{shutdown_signal, Shell};

/// After the wanted readers matched, how long their side of discovery gets before playback.
const DISCOVERY_SETTLE: Duration = Duration::from_millis(250);

/// How to play a bag.
#[derive(Debug, Clone)]
pub struct PlayOptions {
    /// Speed factor: 2 plays twice as fast.
    pub rate: f64,
    /// Topics to play; empty: all.
    pub topics: Vec<String>,
    /// Publish `/clock` at this rate (Hz of bag time) with the recorded times.
    pub clock_hz: Option<f64>,
    /// Before starting, wait (up to 30 s) until every played topic has this many readers, then
    /// 250 ms for their side of discovery.
    pub wait_readers: usize,
    /// Extra `--ros-args` for the player node.
    pub ros_args: Vec<String>,
}

/// What was played.
#[derive(Debug, Clone, Default)]
pub struct PlayReport {
    pub messages: u64,
    pub per_topic: Vec<(String, u64)>,
    pub wall_s: f64,
}

/// Play `bag_path` as the node `uvss_player`.
pub async fn play(bag_path: &Path, opts: &PlayOptions) -> Result<PlayReport> {
    play_with(bag_path, opts, &mut |_, _| {}).await
}

/// [`play`], calling `played(n, total)` after each message (progress).
pub async fn play_with(
    bag_path: &Path,
    opts: &PlayOptions,
    played: &mut dyn FnMut(u64, u64),
) -> Result<PlayReport> {
    if !(opts.rate.is_finite() && opts.rate > 0.0) {
        bail!("--rate {}: must be a positive number", opts.rate);
    }
    if let Some(hz) = opts.clock_hz {
        if !(hz.is_finite() && hz > 0.0) {
            bail!("--clock {hz}: must be a positive rate in Hz");
        }
    }
    let bag = Bag::open(bag_path)?;
    bag.check_topics(&opts.topics)?;
    let topics: Vec<_> = bag
        .topics()?
        .into_iter()
        .filter(|t| opts.topics.is_empty() || opts.topics.contains(&t.name))
        .collect();
    let total: u64 = topics.iter().map(|t| t.count).sum();
    let mut args = vec!["--ros-args".to_string()];
    args.extend(opts.ros_args.iter().cloned());
    let (mut shell, _) = Shell::start("uvss_player", args)?;
    let mut writers = HashMap::new();
    for t in &topics {
        let qos = Qos::from_yaml(&t.qos_yaml).unwrap_or(Qos::DEFAULT);
        writers.insert(
            t.name.clone(),
            raw::writer(&shell, &t.name, &t.type_name, &qos)?,
        );
    }
    let clock_pub = match opts.clock_hz {
        Some(_) => {
            Some(shell.publisher_with::<Clock>("/clock", crate::node::shell::best_effort_qos())?)
        }
        None => None,
    };
    shell.spawn_spinner()?;
    let mut shutdown = pin!(shutdown_signal());
    if opts.wait_readers > 0 {
        let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
        let mut readers: HashMap<String, i32> = HashMap::new();
        loop {
            let matched = writers.iter().all(|(name, w)| {
                raw::matched_readers(w, readers.entry(name.clone()).or_insert(0))
                    >= opts.wait_readers
            });
            if matched {
                // Matching is seen here first: the readers' side of discovery can lag by a
                // round trip, and a reader drops samples of a writer it has not matched yet
                // (measured with Cyclone: the first sample lost now and then). Give it that.
                tokio::time::sleep(DISCOVERY_SETTLE).await;
                break;
            }
            if tokio::time::Instant::now() > deadline {
                shell.warn(&format!(
                    "not every topic has {} readers after 30 s; playing anyway",
                    opts.wait_readers
                ));
                break;
            }
            tokio::select! {
                _ = &mut shutdown => return Ok(PlayReport::default()),
                _ = tokio::time::sleep(Duration::from_millis(10)) => {}
            }
        }
    }
    let start_ns = bag.stats()?.message_start_time;
    let wall_start = tokio::time::Instant::now();
    let at = |ns: u64| {
        wall_start + Duration::from_secs_f64(ns.saturating_sub(start_ns) as f64 * 1e-9 / opts.rate)
    };
    let clock_step_ns = opts.clock_hz.map(|hz| (1e9 / hz) as u64);
    let mut next_clock_ns = start_ns;
    let mut report = PlayReport::default();
    let mut counts: HashMap<String, u64> = HashMap::new();
    for m in bag.messages()? {
        let m = m?;
        let Some(writer) = writers.get(m.topic()) else {
            continue;
        };
        // `/clock` ticks due before this message.
        if let (Some(step), Some(clock)) = (clock_step_ns, &clock_pub) {
            while next_clock_ns <= m.log_ns {
                tokio::select! {
                    _ = &mut shutdown => return Ok(report),
                    _ = tokio::time::sleep_until(at(next_clock_ns)) => {}
                }
                let _ = clock
                    .publish(Clock {
                        clock: Time::from_nanos(next_clock_ns),
                    })
                    .await;
                next_clock_ns += step.max(1);
            }
        }
        tokio::select! {
            _ = &mut shutdown => return Ok(report),
            _ = tokio::time::sleep_until(at(m.log_ns)) => {}
        }
        // Stamped with the moment it is played, as an rmw publisher stamps each sample: a reader
        // sees the played spacing in the source timestamps, whenever it gets to the samples.
        writer
            .async_write(RawCdr(m.data.clone()), Some(rustdds::Timestamp::now()))
            .await
            .map_err(|e| anyhow!("{}: {e:?}", m.topic()))?;
        report.messages += 1;
        played(report.messages, total);
        *counts.entry(m.topic().to_string()).or_default() += 1;
    }
    // Reliable samples still in flight reach their readers before the participant closes
    // (bounded: a reader that went away never acknowledges).
    for w in writers.values() {
        let _ =
            tokio::time::timeout(Duration::from_secs(2), w.async_wait_for_acknowledgments()).await;
    }
    report.wall_s = wall_start.elapsed().as_secs_f64();
    let mut per_topic: Vec<(String, u64)> = counts.into_iter().collect();
    per_topic.sort();
    report.per_topic = per_topic;
    shell.info(&format!("played {} messages", report.messages));
    Ok(report)
}
