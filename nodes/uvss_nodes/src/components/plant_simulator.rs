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

mod report;
mod start;
mod step;
use start::*;
use step::*;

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
}

/// Under a real-time factor, when step `k` may be sent: not before `k`·`dt`/factor of wall
/// time after step 0 (`from`). `None` without one (0: as fast as the commands come).
fn wall_clock_due(
    from: tokio::time::Instant,
    k: u64,
    dt: f64,
    real_time_factor: f64,
) -> Option<tokio::time::Instant> {
    (real_time_factor > 0.0)
        .then(|| from + Duration::from_secs_f64(k as f64 * dt / real_time_factor))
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
    let paced_from = tokio::time::Instant::now();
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
        if let Some(due) = wall_clock_due(paced_from, run.k, dt, suite.real_time_factor) {
            tokio::select! {
                _ = shutdown.as_mut() => break,
                _ = tokio::time::sleep_until(due) => {}
            }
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
