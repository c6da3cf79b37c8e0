//! One run of the suite: its processes started, the launcher's loop over what its observer
//! receives (faults fired, processes supervised, the end of the run found), and the report.

use super::observed::*;
use std::collections::VecDeque;
use std::pin::pin;
use std::time::Duration;

use anyhow::{bail, Result};
use futures::stream::{select_all, StreamExt};
use tokio::time::Instant;
use uvss_core::param_file::RunMode;
use uvss_msgs::TuningState;
use uvss_msgs::{DiagnosticArray, Header, Log, Odometry, Pose, PoseStamped};

use super::observer::Observer;
use super::progress::Progress;
use super::suite::Suite;
use super::supervision::{inject, stop, Supervision};
use super::{cpu_seconds, respawn_plan, rss_bytes, spawn, Fault, LaunchOptions, LaunchReport};
use crate::launch::fault_schedule::FaultSchedule;
use crate::node::shell::{self, Diagnostics};

/// What the launcher keeps track of while the suite runs.
pub(super) struct Run<'a> {
    opts: &'a LaunchOptions,
    report: LaunchReport,
    faults: FaultSchedule,
    supervision: Supervision,
    progress: Progress,
    /// An unbounded run keeps a window of what it observed, not all of it.
    caps: Caps,
    realtime: bool,
    external: bool,
    /// Realtime, no respawn: when the plant died, the run still lasts until then.
    plant_dead_until: Option<Instant>,
    goal_pending: Option<[f64; 4]>,
    cmd_pending: VecDeque<(f64, [f64; 6])>,
    failure: Option<String>,
    /// A signal ended the run (SIGINT, SIGTERM).
    interrupted: bool,
    plant_done: bool,
    /// The newest sim time the odometry showed (when the launcher reads it).
    sim_s: Option<f64>,
    /// Once the plant is done: until when the observer waits for the last tuning states, and
    /// the stamp of the plant's last step (from its summary, read until read whole).
    drain_until: Option<Instant>,
    last_ns: Option<u64>,
    newest_tuning_ns: [Option<u64>; 6],
}

impl<'a> Run<'a> {
    pub fn new(
        opts: &'a LaunchOptions,
        external: bool,
        observer: &Observer,
        suite: &Suite,
    ) -> Self {
        let rate_hz = observer.shell.suite.control_rate_hz;
        let until_stopped = opts.duration_s.is_infinite();
        Self {
            opts,
            report: LaunchReport::default(),
            faults: FaultSchedule::new(&opts.faults),
            supervision: Supervision::default(),
            progress: Progress::new(opts.progress, rate_hz),
            caps: Caps::new(until_stopped, rate_hz, suite.node_count),
            realtime: opts.run_mode == Some(RunMode::Realtime),
            external,
            plant_dead_until: None,
            goal_pending: opts.goal,
            cmd_pending: opts.cmd_vel.iter().copied().collect(),
            failure: None,
            interrupted: false,
            plant_done: false,
            sim_s: None,
            drain_until: None,
            last_ns: None,
            newest_tuning_ns: [None; 6],
        }
    }

    /// Run until the plant is done and the last tuning states are in, a signal, or a failure.
    pub async fn until_done(&mut self, observer: &Observer, suite: &mut Suite) {
        let mut tuning = pin!(select_all(observer.tuning.iter().map(|(i, s)| {
            let i = *i;
            s.async_stream().map(move |r| (i, r)).boxed_local()
        })));
        let mut rosout = pin!(observer.rosout.async_stream());
        let mut odometry: shell::SubStream<'_, Odometry> = match &observer.odometry {
            Some(s) => Box::pin(s.async_stream()),
            None => Box::pin(futures::stream::pending()),
        };
        let mut diagnostics = pin!(observer.diagnostics.async_stream());
        let mut shutdown = pin!(shell::shutdown_signal());
        // One timer for the whole run: a sleep made anew in every turn of the loop would never
        // fire while messages keep arriving.
        let mut housekeeping = tokio::time::interval(Duration::from_millis(200));
        housekeeping.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        // The plant's end is looked for more often: the 200 ms tick made every run end about
        // 100 ms late (a tenth of `uvss demo`).
        let mut done_check = tokio::time::interval(Duration::from_millis(20));
        done_check.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut summary_tick = Diagnostics::interval();
        loop {
            self.supervision
                .publish_pending(&observer.status, &observer.shell)
                .await;
            let plant_dead = self.plant_dead_until;
            tokio::select! {
                _ = summary_tick.tick() => self.publish_summary(observer, suite).await,
                _ = &mut shutdown => {
                    // As `ros2 launch`: a signal ends the run, it is no error.
                    self.interrupted = true;
                    break;
                }
                _ = tokio::time::sleep_until(plant_dead.unwrap_or_else(Instant::now)), if plant_dead.is_some() => break,
                Some((i, r)) = tuning.next() => {
                    if let Ok((m, _)) = r {
                        self.on_tuning_state(i, m);
                    }
                }
                Some(Ok((m, _))) = diagnostics.next() => self.on_diagnostics(m, observer, suite),
                Some(r) = rosout.next() => {
                    if let Ok((m, _)) = r {
                        self.on_log(m, suite);
                    }
                }
                Some(r) = odometry.next() => {
                    if let Ok((m, _)) = r {
                        self.on_odometry(m, observer, suite).await;
                    }
                }
                _ = housekeeping.tick() => {
                    self.supervise(suite);
                    if self.failure.is_some() {
                        break;
                    }
                }
                _ = done_check.tick() => {
                    if self.drained(observer, suite) {
                        break;
                    }
                }
            }
        }
    }

    async fn publish_summary(&mut self, observer: &Observer, suite: &Suite) {
        // A summary the run's recorder cannot hear yet is skipped: the next one says as much.
        if !observer.status.recorders_outside_listen(&observer.shell) {
            return;
        }
        let (level, message) = self.supervision.summary(suite.node_count);
        let values = self.supervision.values();
        observer
            .status
            .publish(
                &observer.shell,
                crate::ros::stamp::wall(),
                level,
                &message,
                &values,
            )
            .await;
        self.progress.show();
    }

    fn on_tuning_state(&mut self, dof: usize, m: TuningState) {
        let stamp = Some(m.header.stamp.nanos());
        self.newest_tuning_ns[dof] = self.newest_tuning_ns[dof].max(stamp);
        self.report.tuning[dof].push(m);
        self.report.tuning_received[dof] += 1;
        keep_newest(&mut self.report.tuning[dof], self.caps.tuning);
    }

    fn fire(&mut self, faults: Vec<Fault>, suite: &Suite) {
        for f in faults {
            inject(
                &f,
                &suite.processes,
                &mut self.supervision,
                &mut self.report.events,
                &mut self.failure,
            );
        }
    }

    fn on_diagnostics(&mut self, m: DiagnosticArray, observer: &Observer, suite: &Suite) {
        let namespace = observer.shell.resolver.namespace();
        for s in &m.status {
            if let Some((step, missed)) = plant_progress(s, namespace) {
                self.progress.plant = Some((step, missed, suite.elapsed_s()));
            }
        }
        for s in &m.status {
            let due = self.faults.diagnosed(&s.name, &s.message);
            self.fire(due, suite);
        }
        self.report.diagnostics.extend(m.status);
        keep_newest(&mut self.report.diagnostics, self.caps.diagnostics);
    }

    fn on_log(&mut self, m: Log, suite: &Suite) {
        let due = self.faults.logged(&m.name, &m.msg);
        self.fire(due, suite);
        self.report.rosout.push((m.name, m.level, m.msg));
        keep_newest(&mut self.report.rosout, self.caps.rosout);
    }

    async fn on_odometry(&mut self, m: Odometry, observer: &Observer, suite: &Suite) {
        let t = m.header.stamp.seconds();
        self.sim_s = Some(t);
        if self.external && t >= self.opts.duration_s && !self.plant_done {
            // The vehicle's sim time is the run's: done at its duration.
            self.plant_done = true;
            self.last_ns = Some(m.header.stamp.nanos());
        }
        let due = self.faults.at_sim_time(t);
        self.fire(due, suite);
        self.send_commands(&m, observer).await;
        if self.opts.observe && stamp_ms(&m).is_multiple_of(10) {
            self.report.odometry.push(m);
            keep_newest(&mut self.report.odometry, self.caps.odometry);
        }
    }

    /// The goal pose once the suite runs, and each `cmd_vel` twist once its time has come.
    async fn send_commands(&mut self, m: &Odometry, observer: &Observer) {
        let ready = stamp_ms(m) >= 100 && observer.goal.readers() > 0;
        if let Some(g) = self.goal_pending.filter(|_| ready) {
            self.goal_pending = None;
            let (s, c) = (0.5 * g[3]).sin_cos();
            let pose = Pose {
                position: uvss_msgs::Point {
                    x: g[0],
                    y: g[1],
                    z: g[2],
                },
                orientation: uvss_msgs::Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: s,
                    w: c,
                },
            };
            let header = Header {
                stamp: m.header.stamp,
                frame_id: "odom".into(),
            };
            let _ = observer.goal.publish(PoseStamped { header, pose }).await;
        }
        while let Some((at, v)) = self.cmd_pending.front().copied() {
            if m.header.stamp.seconds() < at || observer.cmd_vel.readers() == 0 {
                break;
            }
            self.cmd_pending.pop_front();
            let twist = crate::ros::node_util::array_twist(&v);
            let _ = observer.cmd_vel.publish(twist).await;
        }
    }

    /// The suite's memory, and each process that ended: the plant done, or a death reported,
    /// and with `--respawn` the process started again.
    fn supervise(&mut self, suite: &mut Suite) {
        let rss: u64 = suite
            .processes
            .iter()
            .filter_map(|p| p.child.id())
            .map(rss_bytes)
            .sum();
        self.report.peak_rss_bytes = self.report.peak_rss_bytes.max(rss);
        self.report.rss_samples.push((suite.elapsed_s(), rss));
        keep_newest(&mut self.report.rss_samples, self.caps.rss);
        let at = suite.elapsed_s();
        for p in suite.processes.iter_mut() {
            // (A dead process stays dead: report it once.)
            if self.supervision.dead.contains(&p.plan.name) {
                continue;
            }
            let Ok(Some(status)) = p.child.try_wait() else {
                continue;
            };
            let plant_only = p.plan.members.iter().all(|m| m.kind == "plant_simulator");
            if status.success() && plant_only {
                self.plant_done = true;
                self.supervision.dead.insert(p.plan.name.clone());
                continue;
            }
            self.supervision
                .died(&mut self.report.events, at, &p.plan.name, status);
            if !self.realtime {
                // Lockstep cannot go on without it.
                self.failure
                    .get_or_insert(format!("{} died: {status}", p.plan.name));
            } else if self.opts.respawn {
                let plan =
                    respawn_plan(&p.plan, self.opts.duration_s, at, self.sim_s.unwrap_or(at));
                match spawn(self.opts, &plan) {
                    Ok(again) => {
                        *p = again;
                        self.supervision
                            .respawned(&mut self.report.events, at, &p.plan.name);
                    }
                    Err(e) => self.failure = Some(format!("cannot respawn {}: {e:#}", p.plan.name)),
                }
            } else {
                // The rest keep running (their watchdogs see it) until the run's end.
                self.supervision.dead.insert(p.plan.name.clone());
                if p.plan.has("plant_simulator") {
                    let left = Duration::from_secs_f64(self.opts.duration_s.min(1e6) + 2.0);
                    self.plant_dead_until = Some(suite.started + left);
                }
            }
        }
    }

    /// True once the plant is done and every observed controller's tuning state of its last
    /// step is in (a reliable sample lost on the way waits for its writer's next heartbeat), or
    /// a bounded wait has passed (a controller may be dead or stopped).
    fn drained(&mut self, observer: &Observer, suite: &Suite) -> bool {
        // The plant writes its summary when it has run its duration.
        self.plant_done |= suite.stats.exists();
        if !self.plant_done {
            return false;
        }
        let deadline = *self
            .drain_until
            .get_or_insert_with(|| Instant::now() + TUNING_DRAIN);
        self.last_ns = self.last_ns.or_else(|| plant_final_ns(&suite.stats));
        let newest = &self.newest_tuning_ns;
        let tuning_in = self.last_ns.is_some_and(|last| {
            observer
                .tuning
                .iter()
                .all(|(i, _)| newest[*i].is_some_and(|n| n >= last))
        });
        // The odometry the report keeps runs to the end too: at a lockstep run's speed its
        // reader can still hold the last seconds when the tuning states are all in.
        let odometry_in = observer.odometry.is_none()
            || self.last_ns.is_some_and(|last| {
                self.sim_s
                    .is_some_and(|t| t * 1e9 + ODOMETRY_SLACK_NS as f64 >= last as f64)
            });
        (tuning_in && odometry_in) || Instant::now() >= deadline
    }

    /// Stop the suite and report: what was observed, the CPU used, what each process
    /// published, and the plant's summary; an error if the run failed.
    pub async fn finish(mut self, observer: &Observer, mut suite: Suite) -> Result<LaunchReport> {
        self.progress.finish();
        if self.interrupted {
            eprintln!("{}", self.progress.stopped_line());
        }
        self.supervision
            .publish_pending(&observer.status, &observer.shell)
            .await;
        let wall = suite.elapsed_s();
        let cpu = Suite::cpu_seconds(&suite.processes);
        let mut report = self.report;
        let mut failure = self.failure;
        report.cpu_share = Some((cpu - suite.cpu_at_start) / wall);
        report.recorder_cpu_share = suite
            .processes
            .iter()
            .find(|p| p.plan.members.len() == 1 && p.plan.has("recorder"))
            .and_then(|p| p.child.id())
            .and_then(cpu_seconds)
            .map(|c| c / wall);
        if let Some(f) = self.faults.unfired().next() {
            failure.get_or_insert(format!(
                "fault never fired ({}): {:?} {}",
                f.when, f.signal, f.node
            ));
        }
        stop(&mut suite.processes, &mut failure).await;
        if let Some(dir) = &self.opts.log_dir {
            let names = suite.processes.iter().map(|p| p.plan.name.as_str());
            report.published = published_counts(dir, names);
        }
        // The launcher's own publications (its /diagnostics, cmd_vel, goal_pose) count too.
        for (topic, n) in observer.shell.published_counts() {
            *report.published.entry(topic).or_insert(0) += n;
        }
        report.recorded_topics = std::mem::take(&mut suite.recorded);
        report.plant_stats = std::fs::read_to_string(&suite.stats).ok();
        let _ = std::fs::remove_file(&suite.stats);
        for t in report.tuning.iter_mut() {
            t.sort_by_key(|m| m.header.stamp.nanos());
            t.dedup_by_key(|m| m.header.stamp.nanos());
        }
        if let Some(f) = failure {
            bail!(
                "{f}{}",
                self.opts
                    .log_dir
                    .as_ref()
                    .map(|d| format!(" (node logs in {})", d.display()))
                    .unwrap_or_default()
            );
        }
        Ok(report)
    }
}
