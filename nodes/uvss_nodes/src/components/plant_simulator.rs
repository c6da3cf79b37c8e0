//! `plant_simulator`: the 6-DOF vehicle (`uvss_core::plant::SixDofPlant`) with its six
//! thrusters' physics. Publishes, per control step, `<dof>/feedback` (v, dv/dt, thrust and rotor
//! speed of each DOF, FLU), `odometry` (pose in `odom`, ENU; twist in `base_link`, FLU), `/clock`
//! and `/tf`; consumes `<dof>/thruster_command`.
//!
//! Lockstep: step k → k+1 only once all six commands of step k have arrived; a command missing
//! for `step_timeout_s` is warned about, counted, and the last one is used. Realtime: paced by
//! the wall clock from step 1 on (step 0 is taken as in lockstep), using the newest commands; a
//! step is missed when its six commands have not all come within one period of its feedback.
//!
//! Own arguments: `--duration SECONDS` (sim time, then exit), `--wait-readers N` (start once
//! every feedback topic has N readers, its velocity and thruster controller, and `odometry` the
//! spatial-attitude controller; default 2, 0 starts at once), `--stats FILE` (timing summary,
//! JSON).

use std::future::Future;
use std::pin::{pin, Pin};
use std::time::{Duration, Instant};

use crate::node::pacer::Paced;
use crate::node::shell::{internal_qos, shutdown_signal, Counted, Shell, Sub};
use crate::ros::frames::{self, BODY_SIGN};
use crate::ros::node_util::Staleness;
use crate::ros::node_util::{array_twist, flag_value};
use crate::ros::stamp;
use anyhow::{anyhow, Result};
use futures::stream::StreamExt;
use ros2_client::ReadResult;
use uvss_core::param_file::RunMode;
use uvss_core::plant::{SixDofPlant, Thruster, DOF_NAMES};
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_msgs::DiagnosticStatus;
use uvss_msgs::{
    Clock, DofFeedback, Odometry, Point, Pose, PoseWithCovariance, Quaternion, TfMessage,
    ThrusterCommand, Transform, TransformStamped, TwistWithCovariance, Vector3,
};

/// Lockstep: how long to wait for a step's commands before sending the step again.
const RESEND: Duration = Duration::from_millis(10);

struct Outputs {
    odometry: Counted<Odometry>,
    feedback: Vec<Counted<DofFeedback>>,
    clock: Counted<Clock>,
    tf: Counted<TfMessage>,
}

/// Publish everything the controllers need for step `k`, in FLU/ENU.
async fn publish_step(
    out: &Outputs,
    plant: &SixDofPlant,
    commands_frd: &[f64; 6],
    k: u64,
    rate: f64,
) {
    let state = plant.state();
    let eta = state.pose;
    let nu = frames::body(&state.velocity);
    let accel = frames::body(&plant.acceleration(commands_frd));
    let header = stamp::header(k, rate, "odom");
    let p = frames::world_position([eta[0], eta[1], eta[2]]);
    let q = frames::attitude_to_enu(eta[3], eta[4], eta[5]);
    let orientation = Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    };
    let position = Point {
        x: p[0],
        y: p[1],
        z: p[2],
    };
    let nu_a: [f64; 6] = std::array::from_fn(|i| nu[i]);
    for i in 0..6 {
        let r = plant.thruster_reading(i);
        let _ = out.feedback[i]
            .publish(DofFeedback {
                header: stamp::header(k, rate, "base_link"),
                step: k,
                velocity: nu[i],
                acceleration: accel[i],
                thrust: BODY_SIGN[i] * r.thrust,
                rotor_speed: BODY_SIGN[i] * r.rotor_speed,
                velocity_measured: true,
                acceleration_measured: true,
                saturated: false,
            })
            .await;
    }
    let _ = out
        .clock
        .publish(Clock {
            clock: header.stamp,
        })
        .await;
    let _ = out
        .odometry
        .publish(Odometry {
            header: header.clone(),
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position,
                    orientation,
                },
                covariance: [0.0; 36],
            },
            twist: TwistWithCovariance {
                twist: array_twist(&nu_a),
                covariance: [0.0; 36],
            },
        })
        .await;
    let _ = out
        .tf
        .publish(TfMessage {
            transforms: vec![TransformStamped {
                header,
                child_frame_id: "base_link".into(),
                transform: Transform {
                    translation: Vector3 {
                        x: p[0],
                        y: p[1],
                        z: p[2],
                    },
                    rotation: orientation,
                },
            }],
        })
        .await;
}

/// The six commands of the current step: which have come since its feedback went out, and
/// whether a realtime tick is waiting out the rest of the step's period.
struct StepCommands {
    arrived: [bool; 6],
    published_at: Instant,
    waiting: bool,
}

/// What a realtime tick does with the current step (the pacer's `Paced::Tick` is the tick).
#[derive(Debug, PartialEq)]
enum Verdict {
    /// Every command is in: advance.
    Advance,
    /// The tick was due less than a period after the step's feedback, so the plant's own
    /// wake-up for the step was late (on a VM, 28 of a run's 31 misses were such ticks,
    /// most under 320 µs after the feedback): wait for the commands until then, so that the controllers get their
    /// period. The end is before the next tick, so the pace holds.
    WaitUntil(Instant),
    /// The period is over without these DOFs' commands: the step is missed.
    Missed(String),
}

impl StepCommands {
    fn new(published_at: Instant) -> Self {
        Self {
            arrived: [false; 6],
            published_at,
            waiting: false,
        }
    }

    fn all_in(&self) -> bool {
        self.arrived.iter().all(|a| *a)
    }

    /// DOF `i`'s command of this step came; false if it had already.
    fn arrive(&mut self, i: usize) -> bool {
        !std::mem::replace(&mut self.arrived[i], true)
    }

    /// The DOFs whose command has not come, named; `None` when all have.
    fn late(&self) -> Option<String> {
        let late: Vec<&str> = (0..6)
            .filter(|i| !self.arrived[*i])
            .map(|i| DOF_NAMES[i])
            .collect();
        (!late.is_empty()).then(|| late.join(", "))
    }

    /// A tick due `at`, with `period` per step. Only a tick due after the feedback went out can
    /// wait: one due before it (the loop was stalled) belongs to a period already over.
    fn tick(&mut self, at: Instant, period: Duration) -> Verdict {
        let period_end = self.published_at + period;
        match self.late() {
            None => Verdict::Advance,
            Some(_) if self.published_at < at && at < period_end => {
                self.waiting = true;
                Verdict::WaitUntil(period_end)
            }
            Some(late) => Verdict::Missed(late),
        }
    }
}

/// When the current step ends: its deadline in lockstep (and for realtime's step 0), or the
/// pacer's next tick or asked-for wake-up in realtime (after a stall the pacer goes on from now
/// rather than replaying the missed ticks). `None`: the deadline.
async fn due(
    pacer: &mut Option<crate::node::pacer::Pacer>,
    deadline: std::pin::Pin<&mut tokio::time::Sleep>,
) -> Option<crate::node::pacer::Paced> {
    match pacer {
        Some(p) => Some(p.next().await),
        None => {
            deadline.await;
            None
        }
    }
}

/// Feedback publish → command arrival, in nanoseconds (three significant digits): a histogram,
/// so that an unbounded run keeps constant memory (a list of every latency grew by 173 MB an hour
/// at 1 kHz).
fn latency_histogram() -> Result<hdrhistogram::Histogram<u64>> {
    hdrhistogram::Histogram::new_with_bounds(1, 3_600_000_000_000, 3)
        .map_err(|e| anyhow!("latency histogram: {e}"))
}

/// The `q` quantile of `h` in microseconds; NaN when nothing was recorded.
fn quantile_us(h: &hdrhistogram::Histogram<u64>, q: f64) -> f64 {
    if h.is_empty() {
        return f64::NAN;
    }
    h.value_at_quantile(q) as f64 / 1e3
}

/// The node's own arguments (see the module's doc).
struct Options {
    duration_s: f64,
    wait_readers: usize,
    stats_file: Option<String>,
}

impl Options {
    fn parse(own: &[String]) -> Result<Self> {
        let parse = |name: &str, default: f64| -> Result<f64> {
            match flag_value(own, name) {
                None => Ok(default),
                Some(v) => v
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x >= 0.0)
                    .ok_or_else(|| anyhow!("{name} {v}: expected a number >= 0")),
            }
        };
        Ok(Self {
            duration_s: parse("--duration", f64::INFINITY)?,
            wait_readers: parse("--wait-readers", 2.0)? as usize,
            stats_file: flag_value(own, "--stats").map(String::from),
        })
    }
}

/// The vehicle of the node's parameters with its six thrusters (the paper's light vehicle by
/// default), and its name.
fn vehicle(shell: &Shell) -> Result<(SixDofPlant, String)> {
    let set = shell
        .params
        .vehicle_set(&paper(PaperVehicle::Light, DragLaw::Quadratic))?;
    let thrusters: Vec<Thruster> = set
        .real_thrusters
        .iter()
        .map(|t| Thruster::new(t.clone()))
        .collect::<Result<_, _>>()?;
    let thrusters: [Thruster; 6] = thrusters.try_into().map_err(|_| anyhow!("six thrusters"))?;
    Ok((SixDofPlant::new(set.vehicle.clone(), thrusters)?, set.name))
}

/// What still holds step 0 back, named, so that a start that never happens says why. Every
/// controller's readers must be matched before it: each feedback topic's (velocity and
/// thruster controller), odometry's (spatial-attitude controller), and a writer on each command
/// topic; and a recorder (`--wait-recorders`) on each topic it records.
fn missing_peers(
    shell: &Shell,
    outputs: &Outputs,
    commands: &[Sub<ThrusterCommand>],
    wait_readers: usize,
) -> Vec<String> {
    let controllers = usize::from(wait_readers > 0);
    let readers = [
        (&outputs.clock.name, shell.has_readers(&outputs.clock, 0)),
        (&outputs.tf.name, shell.has_readers(&outputs.tf, 0)),
        (
            &outputs.odometry.name,
            shell.has_readers(&outputs.odometry, controllers),
        ),
    ]
    .into_iter()
    .chain(
        outputs
            .feedback
            .iter()
            .map(|t| (&t.name, shell.has_readers(t, wait_readers))),
    );
    let mut missing: Vec<String> = readers
        .filter(|(_, ok)| !ok)
        .map(|(name, _)| format!("readers of {name}"))
        .collect();
    if wait_readers > 0 {
        missing.extend(
            commands
                .iter()
                .zip(DOF_NAMES)
                .filter(|(s, _)| s.publishers() == 0)
                .map(|(_, d)| format!("a writer of {d}/thruster_command")),
        );
    }
    missing
}

/// Start once the controllers are listening, so that step 0 reaches all of them; false when
/// shut down first.
async fn wait_for_controllers(
    shell: &Shell,
    outputs: &Outputs,
    commands: &[Sub<ThrusterCommand>],
    wait_readers: usize,
    mut shutdown: Pin<&mut impl Future<Output = ()>>,
) -> Result<bool> {
    let since = Instant::now();
    while !missing_peers(shell, outputs, commands, wait_readers).is_empty() {
        tokio::select! {
            _ = shutdown.as_mut() => return Ok(false),
            _ = tokio::time::sleep(Duration::from_millis(20)) => {}
        }
        if since.elapsed() > Duration::from_secs(60) {
            return Err(anyhow!(
                "the controllers did not appear within 60 s; missing: {}",
                missing_peers(shell, outputs, commands, wait_readers).join(", ")
            ));
        }
    }
    Ok(true)
}

/// The run so far: the step, the commands held, and the account of what came late or not at
/// all.
struct Run {
    k: u64,
    /// The commands applied, FRD.
    applied: [f64; 6],
    /// The newest step whose command each DOF sent.
    received: [Option<u64>; 6],
    step: StepCommands,
    missed: u64,
    missed_reported: u64,
    resends: u64,
    latencies: hdrhistogram::Histogram<u64>,
    /// Realtime watchdog: when each DOF's last command came, and which thrusters it zeroed.
    command_age: [Staleness; 6],
    zeroed: [bool; 6],
    watchdog_trips: u64,
}

impl Run {
    fn new(suite: &uvss_core::param_file::SuiteParams) -> Result<Self> {
        Ok(Self {
            k: 0,
            applied: [0.0; 6],
            received: [None; 6],
            step: StepCommands::new(Instant::now()),
            missed: 0,
            missed_reported: 0,
            resends: 0,
            latencies: latency_histogram()?,
            command_age: std::array::from_fn(|_| Staleness::new(suite)),
            zeroed: [false; 6],
            watchdog_trips: 0,
        })
    }

    /// DOF `i`'s thruster command: counted for its step, and held if it is the newest.
    fn on_command(&mut self, shell: &Shell, i: usize, r: ReadResult<(ThrusterCommand, ())>) {
        let m = match r {
            Ok((m, _)) if !m.command.is_finite() => {
                let (dof, c) = (DOF_NAMES[i], m.command);
                shell.reject(&format!(
                    "{dof}/thruster_command: `command` = {c} is not finite"
                ));
                return;
            }
            Ok((m, _)) => m,
            Err(e) => {
                let dof = DOF_NAMES[i];
                shell.reject(&format!(
                    "{dof}/thruster_command: undecodable message: {e:?}"
                ));
                return;
            }
        };
        if m.step == self.k && self.step.arrive(i) {
            let latency = self.step.published_at.elapsed().as_nanos() as u64;
            self.latencies.saturating_record(latency);
        }
        if self.received[i].is_none_or(|r| m.step >= r) && m.step <= self.k {
            self.received[i] = Some(m.step);
            self.applied[i] = BODY_SIGN[i] * m.command;
            self.command_age[i].seen();
            if self.zeroed[i] {
                self.zeroed[i] = false;
                let dof = DOF_NAMES[i];
                shell.info(&format!("{dof} thruster: commands again; watchdog cleared"));
            }
        }
    }

    /// The realtime watchdog: a thruster without a command for its timeout is zeroed.
    fn watchdog(&mut self, shell: &Shell) {
        for (i, dof) in DOF_NAMES.iter().enumerate() {
            if !self.zeroed[i] && self.command_age[i].is_stale() {
                self.zeroed[i] = true;
                self.applied[i] = 0.0;
                self.watchdog_trips += 1;
                shell.warn(&format!(
                    "{dof} thruster: no command for {:?}; zeroed (watchdog trips: {})",
                    self.command_age[i].timeout(),
                    self.watchdog_trips
                ));
            }
        }
    }

    /// The step's time is up (`woken` by the pacer, or the lockstep deadline when `None`):
    /// true when the plant advances now, false when it waits on. A step that ends without all
    /// its commands is missed.
    fn on_due(
        &mut self,
        woken: Option<Paced>,
        shell: &Shell,
        pacer: Option<&crate::node::pacer::Pacer>,
        period: Duration,
        timeout: Duration,
    ) -> bool {
        let late = match woken {
            None => self.step.late(),
            // The period waited out is over (see `Verdict::WaitUntil`).
            Some(Paced::Wake) if self.step.waiting => self.step.late(),
            Some(Paced::Wake) => return false,
            Some(Paced::Tick { at, .. }) => {
                self.watchdog(shell);
                match self.step.tick(at, period) {
                    Verdict::Advance => None,
                    Verdict::WaitUntil(end) => {
                        if let Some(p) = pacer {
                            p.wake_at(end);
                        }
                        return false;
                    }
                    Verdict::Missed(late) => Some(late),
                }
            }
        };
        if let Some(late) = late {
            self.missed += 1;
            if pacer.is_none() {
                let (k, missed) = (self.k, self.missed);
                shell.warn(&format!("step {k}: no thruster command from {late} within {timeout:?}; using the last (missed steps: {missed})"));
            }
        }
        true
    }

    /// The plant's `/diagnostics` status: level, message and values.
    fn status(&mut self) -> (u8, String, Vec<(&'static str, String)>) {
        let zeroed: Vec<&str> = (0..6)
            .filter(|i| self.zeroed[*i])
            .map(|i| DOF_NAMES[i])
            .collect();
        let (level, message) = if !zeroed.is_empty() {
            let names = zeroed.join(", ");
            let message = format!("thrusters zeroed by the watchdog: {names}");
            (DiagnosticStatus::ERROR, message)
        } else if self.missed > self.missed_reported {
            let n = self.missed - self.missed_reported;
            let message = format!("{n} steps missed in the last period");
            (DiagnosticStatus::WARN, message)
        } else {
            (DiagnosticStatus::OK, "running".to_string())
        };
        self.missed_reported = self.missed;
        let values = vec![
            ("step", self.k.to_string()),
            ("missed_steps", self.missed.to_string()),
            ("resent_steps", self.resends.to_string()),
            ("watchdog_trips", self.watchdog_trips.to_string()),
            ("zeroed_thrusters", zeroed.join(" ")),
        ];
        (level, message, values)
    }

    /// The timing summary (JSON) of a run of `wall` seconds.
    fn summary(&self, dt: f64, wall: f64, rejected: u64) -> String {
        let k = self.k;
        format!(
            "{{\"steps\": {k}, \"sim_seconds\": {:.6}, \"wall_seconds\": {wall:.6}, \"real_time_factor\": {:.4}, \"missed_steps\": {}, \"resent_steps\": {}, \"watchdog_trips\": {}, \"rejected_inputs\": {rejected}, \"latency_us_p50\": {:.1}, \"latency_us_p99\": {:.1}}}",
            k as f64 * dt,
            k as f64 * dt / wall,
            self.missed,
            self.resends,
            self.watchdog_trips,
            quantile_us(&self.latencies, 0.5),
            quantile_us(&self.latencies, 0.99),
        )
    }
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let (mut shell, own) = Shell::start("plant_simulator", args)?;
    let options = Options::parse(&own)?;
    let (mut plant, vehicle_name) = vehicle(&shell)?;
    let suite = shell.suite.clone();
    let rate = suite.control_rate_hz;
    let dt = 1.0 / rate;

    let outputs = Outputs {
        odometry: shell.publisher("odometry")?,
        feedback: DOF_NAMES
            .iter()
            .map(|d| shell.publisher_with(&format!("{d}/feedback"), internal_qos()))
            .collect::<Result<_>>()?,
        clock: shell.publisher("/clock")?,
        tf: shell.publisher("/tf")?,
    };
    let command_subs: Vec<Sub<ThrusterCommand>> = DOF_NAMES
        .iter()
        .map(|d| shell.subscription_with(&format!("{d}/thruster_command"), internal_qos()))
        .collect::<Result<_>>()?;
    shell.spawn_spinner()?;

    let mut shutdown = pin!(shutdown_signal());
    let wait_readers = options.wait_readers;
    if !wait_for_controllers(
        &shell,
        &outputs,
        &command_subs,
        wait_readers,
        shutdown.as_mut(),
    )
    .await?
    {
        return Ok(());
    }
    shell.info(&format!(
        "vehicle {vehicle_name} ({:?} at {rate} Hz), starting",
        suite.run_mode
    ));

    let mut commands = pin!(crate::node::merge::merge(
        command_subs
            .iter()
            .enumerate()
            .map(|(i, s)| { s.async_stream().map(move |r| (i, r)).boxed_local() })
    ));
    let mut run = Run::new(&suite)?;
    let timeout = Duration::from_secs_f64(suite.step_timeout_s);
    let started = Instant::now();
    let period = Duration::from_secs_f64(dt);
    publish_step(&outputs, &plant, &run.applied, run.k, rate).await;
    // Lockstep: the deadline of a step's commands. Realtime: paced by the wall clock.
    // One timer each, reset once a step: a timer made anew for every message was a visible
    // share of a lockstep step.
    let deadline = tokio::time::sleep(timeout);
    tokio::pin!(deadline);
    // Realtime starts its pacer after step 0, taken as in lockstep: the wall clock runs once
    // the loop is closed (the first commands of a run took 15 ms, one missed step each run).
    let mut pacer: Option<crate::node::pacer::Pacer> = None;
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::node::shell::Diagnostics::interval();
    let resend = tokio::time::sleep(RESEND);
    tokio::pin!(resend);

    loop {
        let advance = run.step.all_in() && (pacer.is_none() || run.step.waiting);
        if !advance {
            tokio::select! {
                _ = shutdown.as_mut() => break,
                Some((i, r)) = commands.next() => {
                    run.on_command(&shell, i, r);
                    continue;
                }
                _ = &mut resend, if pacer.is_none() => {
                    // A best-effort sample of this step went missing (typically while the
                    // graph settles): send the step again; the controllers answer repeats.
                    publish_step(&outputs, &plant, &run.applied, run.k, rate).await;
                    run.resends += 1;
                    resend.as_mut().reset(tokio::time::Instant::now() + RESEND);
                    continue;
                }
                _ = diagnostics_tick.tick() => {
                    let (level, message, values) = run.status();
                    let stamp = stamp::header(run.k, rate, "").stamp;
                    diagnostics.publish(&shell, stamp, level, &message, &values).await;
                    continue;
                }
                woken = due(&mut pacer, deadline.as_mut()) => {
                    if !run.on_due(woken, &shell, pacer.as_ref(), period, timeout) {
                        continue;
                    }
                }
            }
        }
        // Advance one step with the commands held.
        plant.step(&run.applied, dt, suite.plant_substeps);
        run.k += 1;
        if pacer.is_none() && suite.run_mode == RunMode::Realtime {
            pacer = Some(
                crate::node::pacer::Pacer::start(period, suite.thread_priority)
                    .map_err(|e| anyhow!("cannot start the realtime pacer: {e}"))?,
            );
        }
        run.step = StepCommands::new(Instant::now());
        publish_step(&outputs, &plant, &run.applied, run.k, rate).await;
        let now = tokio::time::Instant::now();
        resend.as_mut().reset(now + RESEND);
        deadline.as_mut().reset(now + timeout);
        if run.k as f64 * dt >= options.duration_s - 1e-9 {
            break;
        }
    }
    let summary = run.summary(dt, started.elapsed().as_secs_f64(), shell.rejected());
    shell.info(&format!("done: {summary}"));
    if let Some(f) = options.stats_file {
        std::fs::write(&f, summary + "\n").map_err(|e| anyhow!("cannot write --stats {f}: {e}"))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD: Duration = Duration::from_millis(1);

    #[test]
    fn a_tick_soon_after_the_feedback_waits_out_the_period() {
        let published = Instant::now();
        let mut step = StepCommands::new(published);
        assert!(
            step.arrive(0) && !step.arrive(0),
            "a repeat is not a new arrival"
        );
        // The plant woke late for this step: the next tick comes 100 µs after its feedback.
        let early = published + Duration::from_micros(100);
        assert_eq!(
            step.tick(early, PERIOD),
            Verdict::WaitUntil(published + PERIOD)
        );
        assert!(step.waiting);
        for i in 1..6 {
            step.arrive(i);
        }
        assert!(step.all_in() && step.late().is_none());
    }

    #[test]
    fn a_tick_a_period_after_the_feedback_misses_the_late_dofs() {
        let published = Instant::now();
        let mut step = StepCommands::new(published);
        for i in 0..4 {
            step.arrive(i);
        }
        let late = published + PERIOD + Duration::from_micros(1);
        assert_eq!(
            step.tick(late, PERIOD),
            Verdict::Missed("pitch, yaw".to_string())
        );
        for i in [4, 5] {
            step.arrive(i);
        }
        assert_eq!(step.tick(late, PERIOD), Verdict::Advance);
    }

    #[test]
    fn a_tick_due_before_the_feedback_went_out_does_not_wait() {
        // The loop was stalled: the tick handled now was due before this step's feedback.
        let due = Instant::now();
        let mut step = StepCommands::new(due + Duration::from_micros(10));
        assert_eq!(
            step.tick(due, PERIOD),
            Verdict::Missed("surge, sway, heave, roll, pitch, yaw".to_string())
        );
        assert!(!step.waiting);
    }
}
