//! `recorder`: records topics to a rosbag2 directory with MCAP storage, like `ros2 bag record`.
//!
//! Own arguments: `-o DIR` (default `rosbag2_<UTC date-time>`), topic names (absolute or relative
//! to the namespace), `-e REGEX` (topics whose absolute name matches), `-a` (the default when no
//! topic or pattern is given: every suite topic under the namespace plus `/clock`, `/tf` and
//! `/diagnostics`; the launcher instead names the topics of the nodes it started),
//! `--flush-interval SECONDS` (default 1: at most that much is lost to a SIGKILL, and
//! `uvss bag recover` saves the rest), `-d/--max-bag-duration SECONDS` and `-b/--max-bag-size
//! BYTES` (split into `<dir>_1.mcap`, … as `ros2 bag record` does; an unsplit recording holds
//! about 1.2 KB of MCAP chunk index a second in memory until it ends). Topics discovered on the
//! network whose names match a pattern and whose types uvss knows are added as they appear.
//!
//! Messages are stored as the CDR bytes received; `log_time` is the receive time (to the
//! millisecond at which the readers are emptied) in the node's clock (`/clock` when
//! `use_sim_time` is set for it, as the launcher does; else the wall clock), `publish_time` the
//! writer's source timestamp.
//! SIGINT/SIGTERM drain what has arrived and finish the bag (summary and metadata.yaml).

mod dds;
mod options;
use dds::*;
use options::*;
pub use options::{topic_choice, TopicChoice};

use std::path::PathBuf;
use std::pin::{pin, Pin};
use std::time::{Duration, SystemTime};

use crate::node::raw;
use crate::node::shell::{best_effort_qos, Shell};
use crate::ros::topics::{rosout, schema, suite_topics, thruster_topic};
use anyhow::{anyhow, bail, Result};
use futures::stream::{Stream, StreamExt};
use futures::FutureExt;
use uvss_bag::{Qos, TopicId, TopicInfo};

use crate::bag::writer::BagThread;
use uvss_msgs::Clock;

/// Which topics to record.
struct Selection {
    names: Vec<String>,
    pattern: Option<regex_lite::Regex>,
    all: bool,
}

impl Selection {
    fn wants(&self, name: &str) -> bool {
        self.all
            || self.names.iter().any(|n| n == name)
            || self.pattern.as_ref().is_some_and(|p| p.is_match(name))
    }
}

/// The bag being written and the readers feeding it.
struct Recording {
    writer: BagThread,
    /// Recorded topics and their readers, by index.
    topics: Vec<(String, TopicId)>,
    readers: Vec<raw::RawReader>,
    /// Per reader: its matched DDS writers, and whether it might hold samples (see
    /// [`DdsReaderState`]).
    dds_state: Vec<DdsReaderState>,
    /// One copy of each DDS sample per reader (see [`crate::node::intra::Dedup`]).
    seen: Vec<crate::node::intra::Dedup>,
    /// What the nodes of this process publish on each topic, delivered in-process.
    local: Vec<std::rc::Rc<crate::node::intra::Queue<crate::node::intra::RawSample>>>,
    use_sim_time: bool,
    /// The newest `/clock`, ns.
    clock_ns: u64,
    unreadable: u64,
}

impl Recording {
    /// Start recording `name`; false if it already is or uvss has no definition of its type.
    fn add(&mut self, shell: &Shell, name: &str, type_name: &str, qos: Qos) -> Result<bool> {
        if self.topics.iter().any(|(n, _)| n == name) {
            return Ok(false);
        }
        let Some(text) = schema(type_name) else {
            shell.warn(&format!(
                "not recording {name}: no definition of {type_name}"
            ));
            return Ok(false);
        };
        let local = crate::node::intra::subscribe_raw(name, type_name, raw::READER_DEPTH)?;
        let reader = raw::reader(shell, name, type_name, &qos)?;
        crate::node::intra::add_raw_dds_reader(name);
        let id = self.writer.add_topic(&TopicInfo {
            name: name.to_string(),
            type_name: type_name.to_string(),
            qos,
            schema: text,
        })?;
        self.topics.push((name.to_string(), id));
        self.readers.push(reader);
        self.dds_state.push(DdsReaderState::default());
        self.local.push(local);
        self.seen.push(crate::node::intra::Dedup::default());
        Ok(true)
    }

    /// Now in the recorder's clock: the newest `/clock` under `use_sim_time`, else the wall.
    fn now_ns(&self) -> u64 {
        if self.use_sim_time {
            self.clock_ns
        } else {
            crate::ros::stamp::wall_ns()
        }
    }

    /// Whether any recorded topic has a DDS writer outside this process: only such a writer can
    /// still be sending once this process's nodes have stopped.
    fn writers_outside(&self) -> bool {
        self.dds_state
            .iter()
            .zip(&self.topics)
            .any(|(state, (name, _))| state.writers_outside(name))
    }

    /// Store everything the readers hold; how many samples that was. After each topic that had
    /// any, the container's other nodes get the thread: a poll's takes are not one burst
    /// between a control step's feedback and its commands.
    async fn take_all(&mut self) -> Result<usize> {
        let log_ns = self.now_ns();
        let mut taken = 0;
        for (index, ((((reader, dds_state), local), seen), (name, topic))) in self
            .readers
            .iter_mut()
            .zip(&mut self.dds_state)
            .zip(&self.local)
            .zip(&self.seen)
            .zip(&self.topics)
            .enumerate()
        {
            let before = taken;
            for m in local.drain() {
                taken += 1;
                self.writer
                    .write(index, *topic, log_ns, m.published_ns, &m.cdr);
            }
            if dds_state.worth_taking(reader, name) {
                let to = Destination {
                    writer: &mut self.writer,
                    unreadable: &mut self.unreadable,
                    index,
                    topic: *topic,
                };
                taken += take_dds(reader, dds_state, seen, to, log_ns);
            }
            if taken > before {
                tokio::task::yield_now().await;
            }
        }
        self.writer.hand_over()?;
        Ok(taken)
    }
}

impl Selection {
    /// The topics `options` ask for, resolved in the node's namespace.
    fn of(options: &Options, shell: &Shell) -> Result<Self> {
        Ok(Self {
            names: options
                .topics
                .iter()
                .map(|t| shell.resolver.resolve(t))
                .collect(),
            pattern: options
                .pattern
                .as_deref()
                .map(regex_lite::Regex::new)
                .transpose()
                .map_err(|e| anyhow!("-e: not a regular expression: {e}"))?,
            all: options.all,
        })
    }

    /// Whether a known topic is recorded: by default every suite topic but `/rosout`, which is
    /// recorded only when asked for by name or pattern.
    fn takes_known(&self, name: &str) -> bool {
        let by_default = self.all && name != "/rosout";
        let asked = self.names.iter().any(|n| n == name)
            || self.pattern.as_ref().is_some_and(|p| p.is_match(name));
        by_default || asked
    }
}

impl Recording {
    /// The bag of `options`, with the selected topics of the suite's own (and `/rosout`).
    fn open(shell: &Shell, options: &Options, selection: &Selection) -> Result<Self> {
        // As `ros2 bag record`: the wall clock unless `use_sim_time` is set for this node (the
        // suite's nodes default to sim time; a recorder in a foreign stack must not wait for a
        // /clock that never comes).
        let use_sim_time = shell
            .params
            .flat(&shell.name)
            .iter()
            .any(|(k, v, _)| k == "use_sim_time" && v.as_bool() == Some(true));
        let mut rec = Recording {
            writer: BagThread::create(&options.output, options.split)?,
            topics: Vec::new(),
            readers: Vec::new(),
            dds_state: Vec::new(),
            local: Vec::new(),
            seen: Vec::new(),
            use_sim_time,
            clock_ns: 0,
            unreadable: 0,
        };
        let r = rosout();
        let known: Vec<_> = suite_topics()
            .into_iter()
            .map(|t| (shell.resolver.resolve(&t.name), t.type_name, t.qos))
            .chain([(r.name, r.type_name, r.qos)])
            .collect();
        for (name, type_name, qos) in &known {
            if selection.takes_known(name) {
                rec.add(shell, name, type_name, *qos)?;
            }
        }
        // Named topics the table has a rule for: an allocator's thrusters.
        for t in selection.names.iter().filter_map(|n| thruster_topic(n)) {
            rec.add(shell, &t.name, t.type_name, t.qos)?;
        }
        Ok(rec)
    }

    /// Topics of the wider graph that match the selection and that uvss can describe.
    fn add_discovered(&mut self, shell: &Shell, selection: &Selection) -> Result<()> {
        if selection.pattern.is_none() && selection.names.is_empty() {
            return Ok(());
        }
        for t in shell.context.discovered_topics() {
            let Some((name, type_name)) = ros_topic(&t.name, &t.type_name) else {
                continue;
            };
            if selection.wants(&name) && self.add(shell, &name, &type_name, Qos::DEFAULT)? {
                shell.info(&format!("recording discovered topic {name} ({type_name})"));
            }
        }
        Ok(())
    }

    /// The node's `/diagnostics` status: level, message and values.
    fn status(&self) -> (u8, &'static str, Vec<(&'static str, String)>) {
        let recorded: u64 = self.writer.counts().iter().map(|(_, n)| n).sum();
        let (level, message) = if self.unreadable > 0 {
            let message = "some samples could not be read";
            (uvss_msgs::DiagnosticStatus::WARN, message)
        } else {
            (uvss_msgs::DiagnosticStatus::OK, "recording")
        };
        let values = vec![
            ("topics", self.topics.len().to_string()),
            ("messages", recorded.to_string()),
            ("flushed_messages", self.writer.flushed().to_string()),
            ("unreadable_samples", self.unreadable.to_string()),
        ];
        (level, message, values)
    }

    /// Take what has arrived until the readers stay quiet for 100 ms (at most 2 s). With no
    /// writer outside the process (a composed suite whose nodes have all stopped) nothing more
    /// can come: one take that finds nothing ends it.
    async fn drain(
        &mut self,
        mut clocks: Pin<&mut impl Stream<Item = ros2_client::ReadResult<(Clock, ())>>>,
        poll: &mut tokio::time::Interval,
    ) -> Result<()> {
        let drain_end = tokio::time::Instant::now() + Duration::from_secs(2);
        let mut last_sample = tokio::time::Instant::now();
        while tokio::time::Instant::now() < drain_end
            && last_sample.elapsed() < Duration::from_millis(100)
        {
            while let Some(Some(Ok(c))) = clocks.next().now_or_never() {
                self.clock_ns = c.0.clock.nanos();
            }
            if self.take_all().await? > 0 {
                last_sample = tokio::time::Instant::now();
            } else if !self.writers_outside() {
                break;
            }
            poll.tick().await;
        }
        Ok(())
    }

    /// Finish the bag and say what it holds.
    fn finish(self, shell: &Shell) -> Result<Vec<raw::RawReader>> {
        let counts = self.writer.counts().to_vec();
        if self.unreadable > 0 {
            shell.warn(&format!("{} samples could not be read", self.unreadable));
        }
        let summary = self.writer.finish()?;
        let lines: Vec<String> = counts.iter().map(|(n, c)| format!("{n}: {c}")).collect();
        shell.info(&format!(
            "finished {} with {} messages ({})",
            summary.dir.display(),
            summary.messages,
            lines.join(", ")
        ));
        Ok(self.readers)
    }
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let own = crate::ros::node_util::own_args(&args)?;
    let (mut shell, _) = Shell::start("recorder", args)?;
    let options = parse_options(&own)?;
    let selection = Selection::of(&options, &shell)?;
    let clock_sub = shell.subscription_with::<Clock>("/clock", best_effort_qos())?;
    let mut rec = Recording::open(&shell, &options, &selection)?;
    shell.spawn_spinner()?;
    shell.info(&format!(
        "recording {} topics to {}",
        rec.topics.len(),
        options.output.display()
    ));

    let diagnostics = shell.diagnostics()?;
    let mut diagnostics_tick = crate::node::shell::Diagnostics::interval();
    let mut clocks = pin!(clock_sub.async_stream());
    // Last in a container: after every node that could still publish.
    let mut shutdown = pin!(crate::node::stop::stopped(crate::node::stop::Stage::Last));
    let mut poll = tokio::time::interval(POLL_PERIOD);
    poll.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut flush = tokio::time::interval(options.flush_interval);
    flush.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tokio::select! {
            biased;
            _ = &mut shutdown => break,
            Some(Ok(c)) = clocks.next() => rec.clock_ns = c.0.clock.nanos(),
            _ = poll.tick() => {
                rec.take_all().await?;
            }
            _ = diagnostics_tick.tick() => {
                let stamp = uvss_msgs::Time::from_nanos(rec.now_ns());
                let (level, message, values) = rec.status();
                diagnostics.publish(&shell, stamp, level, message, &values).await;
            }
            _ = flush.tick() => {
                rec.writer.flush()?;
                rec.add_discovered(&shell, &selection)?;
            }
        }
    }
    shell.info("stopping: taking what has arrived, then finishing the bag");
    rec.drain(clocks.as_mut(), &mut poll).await?;
    let readers = rec.finish(&shell)?;
    // The bag is complete. Tearing the participant down waits for its event loop, which after
    // an overload may still be working through queued datagrams for many seconds: skip it.
    shell.report_published();
    std::mem::forget(readers);
    std::mem::forget(shell);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reader_without_a_counted_outside_writer_is_still_taken_from() {
        let mut state = DdsReaderState::default();
        assert!(state.due(false), "the first poll takes");
        let taken = (0..1000).filter(|_| state.due(false)).count();
        assert_eq!(taken, 1000 / SWEEP_POLLS as usize);
        assert!(
            (0..5).all(|_| state.due(true)),
            "a counted outside writer: every poll"
        );
    }

    #[test]
    fn names_like_rosbag2() {
        let t = SystemTime::UNIX_EPOCH + Duration::from_secs(1_781_254_861);
        assert_eq!(default_name(t), "rosbag2_2026_06_12-09_01_01");
        assert_eq!(
            ros_topic("rt/uuv/odometry", "nav_msgs::msg::dds_::Odometry_"),
            Some(("/uuv/odometry".into(), "nav_msgs/msg/Odometry".into()))
        );
        assert_eq!(ros_topic("rq/x", "a::srv::dds_::B_"), None);
    }
}
