//! `vehicle_interface`: connects the controllers to a vehicle uvss did not model, in place of
//! the plant simulator, as a ros2_control hardware interface does.
//!
//! In: `odometry` (`nav_msgs/Odometry`, twist in the child frame, FLU `base_link` or FRD
//! `base_link_frd`), optionally `imu` (`sensor_msgs/Imu`, REP 145, its `frame_id` by the same
//! rule) and the controlled DOFs' `<dof>/thruster_command`. Out: per control step, the controlled
//! DOFs' `<dof>/feedback` — v, dv/dt and the thrust now applied, each flagged as measured or not
//! — and, once every controlled DOF's command of that step is in, `wrench`
//! (`geometry_msgs/WrenchStamped`, FLU, N and N·m). A DOF's feedback says `saturated` when its
//! last command sat at its limit or the allocator's `thrusters/allocation_scale` was below 1.
//!
//! Without an IMU the control step is each odometry message: v as measured, dv/dt from a
//! constant-acceleration Kalman filter ([`uvss_core::control::estimate`]). With one, the control
//! step is each IMU message: in the linear DOFs dv/dt measured (the specific force with gravity
//! and the rotating frame taken out, [`crate::ros::imu`]) and v that of the newest odometry
//! stamped before the IMU message, in the rotational DOFs ω measured. An odometry velocity is
//! flagged as measured at the first IMU step after its stamp (one of the same instant too,
//! whichever message comes first), carried there with the accelerations measured since its
//! stamp ([`AccelerationRecord`]); the steps after carry it as it was measured, unflagged. The
//! velocity controllers' predictors fuse the two by their stamps. An IMU silent for
//! `imu_timeout_s` (by the stamps) hands the control steps back to the odometry; its first
//! message after a silence (or at the start) only announces it, and it drives from the next on.
//! Which step a message makes thus follows from the stamps alone, never from which of two
//! messages of one instant DDS delivers first.
//!
//! The thruster controllers run in `thrust_demand` mode: their commands are the first-order
//! model's thrust, so the wrench is what the law believes it applies.
//!
//! Step k of an odometry message is its stamp at `control_rate_hz`, which must be the odometry's
//! rate (the spatial-attitude controller sends each setpoint for the step after the odometry's;
//! a gap is warned about and counted). Refused, warned and counted:
//! a non-finite twist, an unknown `child_frame_id`, a stamp not after the previous one; of the
//! IMU, a non-finite value, an unknown frame, a non-unit orientation, a stamp not after the
//! previous. Odometry
//! older than `odometry_timeout_s` (wall time) is stale: the wrench goes to zero and the estimator
//! forgets, until odometry comes again, whatever its stamp (a simulator reset starts from 0).

mod inputs;
use inputs::{on_command, on_imu, on_odometry};

use std::pin::pin;

use crate::node::shell::{internal_qos, shutdown_signal, Counted, Shell, Sub};
use crate::ros::frames::odometry_body_twist;
use crate::ros::node_util::Staleness;
use crate::ros::stamp;
use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::estimate::AccelerationEstimator;
use uvss_core::control::latency::AccelerationRecord;
use uvss_core::external::{dof_indices, InterfaceParams};
use uvss_core::nalgebra::UnitQuaternion;
use uvss_core::plant::DOF_NAMES;
use uvss_msgs::{
    DiagnosticStatus, DofFeedback, Float64, Header, Imu, Odometry, ThrusterCommand, WrenchStamped,
};

/// The oldest odometry (relative to the IMU's stamp) whose velocity is carried forward with the
/// IMU's accelerations: a DVL's or an EKF's latency, with room to spare.
const ODOMETRY_AGE_S: f64 = 1.0;

/// What the node keeps between messages.
struct State {
    params: InterfaceParams,
    controlled: [bool; 6],
    estimators: Vec<AccelerationEstimator>,
    /// The IMU's linear accelerations, to carry an odometry velocity to the IMU's stamp.
    accelerations: AccelerationRecord,
    /// The step and stamp of the newest control step (odometry, or IMU while it drives them).
    last: Option<(u64, u64)>,
    /// The newest accepted odometry: its stamp, twist (FLU), orientation (FLU in ENU), and
    /// whether its velocity has gone out yet; and the one before it, for an IMU step stamped
    /// before the newest.
    odometry: Option<OdometrySample>,
    odometry_previous: Option<OdometrySample>,
    /// Whether the odometry's stamps running ahead of the IMU's have been warned about.
    odometry_ahead_warned: bool,
    /// The stamps of the newest accepted IMU message and of the one before it; whether it
    /// drives the control steps.
    imu_ns: Option<u64>,
    imu_previous_ns: Option<u64>,
    imu_driving: bool,
    imu_messages: u64,
    imu_dropouts: u64,
    /// Control steps per odometry period, as the suite says (1 without an IMU).
    steps_per_odometry: u64,
    /// Each DOF's last command sat at its limit; the allocator scaled the last wrench down.
    saturated: [bool; 6],
    allocation_saturated: bool,
    /// The step whose commands are being collected, and those in so far.
    pending: Option<(u64, [Option<f64>; 6])>,
    /// Thrust of the wrench last published, FLU.
    applied: [f64; 6],
    stale: bool,
    stale_count: u64,
    /// Steps whose wrench went out before every command came (the next odometry came first).
    incomplete: u64,
    /// Control steps that came more than one control period after the previous one.
    gaps: u64,
}

#[derive(Debug, Clone, Copy)]
struct OdometrySample {
    ns: u64,
    twist: [f64; 6],
    /// dv/dt estimated from the odometry's velocities.
    estimate: [f64; 6],
    orientation: Option<UnitQuaternion<f64>>,
    fresh: bool,
}

impl OdometrySample {
    /// What an IMU step takes before any odometry: the vehicle at rest, nothing measured (the
    /// multirate law waits for a velocity; the plain law sees the vehicle at rest).
    const NONE: Self = Self {
        ns: 0,
        twist: [0.0; 6],
        estimate: [0.0; 6],
        orientation: None,
        fresh: false,
    };
}

/// One DOF's feedback of a control step: v and dv/dt, and whether each was measured.
#[derive(Debug, Clone, Copy, Default)]
struct DofValues {
    velocity: f64,
    velocity_measured: bool,
    acceleration: f64,
    acceleration_measured: bool,
}

impl State {
    /// Whether the IMU drives the control step stamped `ns`: an accepted IMU message stamped
    /// before it, within `imu_timeout_s`. By the stamps alone, so that an odometry and an IMU
    /// message of one instant make the same step whichever comes first: the IMU's first
    /// message after a silence announces it, and the odometry keeps that instant's step.
    fn imu_alive_before(&self, ns: u64) -> bool {
        [self.imu_ns, self.imu_previous_ns]
            .into_iter()
            .flatten()
            .find(|imu| *imu < ns)
            .is_some_and(|imu| (ns - imu) as f64 * 1e-9 <= self.params.imu_timeout_s)
    }

    /// The odometry went stale: thrust and estimates reset; the zero wrench to send, for the
    /// step after the last one.
    fn go_stale(&mut self, rate: f64) -> WrenchStamped {
        self.stale = true;
        self.stale_count += 1;
        self.applied = [0.0; 6];
        self.pending = None;
        for e in &mut self.estimators {
            e.reset();
        }
        self.accelerations.clear();
        let step = self.last.map_or(0, |(k, _)| k + 1);
        wrench(
            stamp::header(step, rate, &self.params.wrench_frame),
            &self.applied,
        )
    }

    /// The node's `/diagnostics` status: level, message and values.
    fn status(&self, rejected: u64) -> (u8, &'static str, Vec<(&'static str, String)>) {
        let (level, message) = if self.stale {
            (DiagnosticStatus::ERROR, "odometry stale: zero wrench")
        } else {
            (DiagnosticStatus::OK, "running")
        };
        let values = vec![
            ("watchdog_trips", self.stale_count.to_string()),
            ("incomplete_steps", self.incomplete.to_string()),
            ("odometry_gaps", self.gaps.to_string()),
            ("imu_messages", self.imu_messages.to_string()),
            ("imu_driving", self.imu_driving.to_string()),
            ("imu_dropouts", self.imu_dropouts.to_string()),
            ("rejected_inputs", rejected.to_string()),
        ];
        (level, message, values)
    }

    fn new(params: InterfaceParams) -> Result<Self> {
        let controlled = dof_indices(&params.dofs, "", "dofs")?;
        Ok(Self {
            estimators: (0..6)
                .map(|_| AccelerationEstimator::new(params.estimator.clone()))
                .collect(),
            accelerations: AccelerationRecord::new(ODOMETRY_AGE_S, params.imu_timeout_s),
            params,
            controlled,
            last: None,
            odometry: None,
            odometry_previous: None,
            odometry_ahead_warned: false,
            imu_ns: None,
            imu_previous_ns: None,
            imu_driving: false,
            imu_messages: 0,
            imu_dropouts: 0,
            steps_per_odometry: 1,
            saturated: [false; 6],
            allocation_saturated: false,
            pending: None,
            applied: [0.0; 6],
            stale: false,
            stale_count: 0,
            incomplete: 0,
            gaps: 0,
        })
    }
}

fn wrench(header: Header, f: &[f64; 6]) -> WrenchStamped {
    WrenchStamped {
        header,
        wrench: crate::ros::node_util::array_wrench(f),
    }
}

/// Apply the commands `got` of `step` (a DOF without one keeps its thrust) and publish the
/// wrench.
async fn apply(
    st: &mut State,
    step: u64,
    got: &[Option<f64>; 6],
    rate: f64,
    wrench_pub: &Counted<WrenchStamped>,
) {
    for (applied, v) in st.applied.iter_mut().zip(got) {
        if let Some(v) = v {
            *applied = *v;
        }
    }
    let header = stamp::header(step, rate, &st.params.wrench_frame);
    let _ = wrench_pub.publish(wrench(header, &st.applied)).await;
}

/// Start control step `k` at stamp `ns`: refused when not after the last one; a gap is counted
/// (the warning to give, the first time); the step still collecting commands goes out with
/// what came.
async fn begin_step(
    st: &mut State,
    k: u64,
    ns: u64,
    rate: f64,
    wrench_pub: &Counted<WrenchStamped>,
) -> Result<Option<String>, String> {
    // Odometry slower than a control rate set for an IMU is no gap.
    let expected_gap = !st.imu_driving && st.steps_per_odometry > 1;
    if let Some((last_k, last_ns)) = st.last {
        if ns <= last_ns || k <= last_k {
            return Err(format!(
                "`header.stamp` {:.6} s is not after the previous step's, {:.6} s (step {k} after step {last_k})",
                ns as f64 * 1e-9,
                last_ns as f64 * 1e-9
            ));
        }
    }
    let mut warning = None;
    if let Some((last_k, _)) = st
        .last
        .filter(|(last_k, _)| k > last_k + 1 && !expected_gap)
    {
        // The setpoints come for the next control step: messages slower than the control rate
        // leave the velocity controllers without one.
        st.gaps += 1;
        if st.gaps == 1 {
            warning = Some(format!(
                "step {k} came {} control periods after step {last_k}: set control_rate_hz \
                 ({rate} Hz) to the rate of the messages that drive the steps",
                k - last_k
            ));
        }
    }
    st.last = Some((k, ns));
    if let Some((step, got)) = st.pending.take() {
        // The vehicle moved on before every command of `step` came: apply what did.
        st.incomplete += 1;
        apply(st, step, &got, rate, wrench_pub).await;
    }
    Ok(warning)
}

/// Publish step `k`'s feedback of every controlled DOF and start collecting its commands.
async fn send_feedback(
    st: &mut State,
    k: u64,
    rate: f64,
    values: &[DofValues; 6],
    feedback: &[Option<Counted<DofFeedback>>],
) {
    for (i, publisher) in feedback.iter().enumerate() {
        let Some(publisher) = publisher else { continue };
        let v = values[i];
        let _ = publisher
            .publish(DofFeedback {
                header: stamp::header(k, rate, "base_link"),
                step: k,
                velocity: v.velocity,
                acceleration: v.acceleration,
                thrust: st.applied[i],
                rotor_speed: 0.0,
                velocity_measured: v.velocity_measured,
                acceleration_measured: v.acceleration_measured,
                saturated: st.saturated[i] || st.allocation_saturated,
            })
            .await;
    }
    st.pending = Some((k, [None; 6]));
}

/// The per-DOF topics of the interface.
struct DofTopics {
    /// The feedback publisher of each DOF; `None` for those not controlled.
    feedback: Vec<Option<Counted<DofFeedback>>>,
    /// The thruster command subscriptions of the controlled DOFs, each with its DOF's index.
    commands: Vec<(usize, Sub<ThrusterCommand>)>,
}

impl DofTopics {
    fn open(shell: &mut Shell, controlled: &[bool; 6]) -> Result<Self> {
        let mut topics = Self {
            feedback: Vec::new(),
            commands: Vec::new(),
        };
        for (i, d) in DOF_NAMES.iter().enumerate() {
            if !controlled[i] {
                topics.feedback.push(None);
                continue;
            }
            topics.feedback.push(Some(
                shell.publisher_with::<DofFeedback>(&format!("{d}/feedback"), internal_qos())?,
            ));
            let sub = shell.subscription_with::<ThrusterCommand>(
                &format!("{d}/thruster_command"),
                internal_qos(),
            )?;
            topics.commands.push((i, sub));
        }
        Ok(topics)
    }
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let (mut shell, _, live) = Shell::start_with_params(
        "vehicle_interface",
        args,
        &InterfaceParams::default(),
        InterfaceParams::validate,
    )?;
    let mut st = State::new(live.initial.clone())?;
    st.steps_per_odometry = shell.suite.steps_per_odometry();
    let rate = shell.suite.control_rate_hz;
    let odometry_sub = shell.subscription::<Odometry>("odometry")?;
    let imu_sub = shell.subscription::<Imu>("imu")?;
    let scale_sub = shell.subscription::<Float64>("thrusters/allocation_scale")?;
    let wrench_pub = shell.publisher::<WrenchStamped>("wrench")?;
    let DofTopics {
        feedback,
        commands: command_subs,
    } = DofTopics::open(&mut shell, &st.controlled)?;
    shell.spawn_spinner()?;
    shell.info(&format!(
        "interfacing {} at {rate} Hz: odometry in, wrench out",
        st.params.dofs.join(", ")
    ));
    let mut odometry = pin!(odometry_sub.async_stream());
    let mut imu = pin!(imu_sub.async_stream());
    let mut scales = pin!(scale_sub.async_stream());
    let mut commands = pin!(crate::node::merge::merge(command_subs.iter().map(
        |(i, s)| {
            let i = *i;
            s.async_stream().map(move |r| (i, r)).boxed_local()
        }
    )));
    let mut shutdown = pin!(shutdown_signal());
    let mut age = Staleness::always(st.params.odometry_timeout_s);
    let mut watchdog = age.timer();
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::node::shell::Diagnostics::interval();
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = odometry.next() => match r {
                Ok((m, _)) => match on_odometry(&mut st, &m, rate, &feedback, &wrench_pub).await {
                    Ok(warning) => {
                        if let Some(w) = warning {
                            shell.warn(&w);
                        }
                        age.seen();
                        if st.stale {
                            st.stale = false;
                            shell.info("odometry again");
                        }
                    }
                    Err(e) => shell.reject(&format!("odometry: {e}")),
                },
                Err(e) => shell.reject(&format!("odometry: undecodable message: {e:?}")),
            },
            Some(r) = scales.next() => match r {
                Ok((m, _)) if m.data.is_finite() => st.allocation_saturated = m.data < 1.0,
                Ok((m, _)) => shell.reject(&format!("thrusters/allocation_scale: {} is not finite", m.data)),
                Err(e) => shell.reject(&format!("thrusters/allocation_scale: undecodable message: {e:?}")),
            },
            Some(r) = imu.next() => match r {
                Ok((m, _)) => match on_imu(&mut st, &m, rate, &feedback, &wrench_pub).await {
                    Ok((warning, took_over)) => {
                        if let Some(w) = warning {
                            shell.warn(&w);
                        }
                        if took_over {
                            shell.info("the IMU drives the control steps");
                        }
                    }
                    Err(e) => shell.reject(&format!("imu: {e}")),
                },
                Err(e) => shell.reject(&format!("imu: undecodable message: {e:?}")),
            },
            Some((i, r)) = commands.next() => match r {
                Ok((m, _)) => on_command(&shell, &mut st, i, &m, rate, &wrench_pub).await,
                Err(e) => shell.reject(&format!("{}/thruster_command: undecodable message: {e:?}", DOF_NAMES[i])),
            },
            _ = watchdog.tick() => {
                if !st.stale && age.is_stale() {
                    let zero = st.go_stale(rate);
                    let _ = wrench_pub.publish(zero).await;
                    shell.warn(&format!(
                        "odometry stale for {:?}: zero wrench (watchdog trips: {})",
                        age.timeout(),
                        st.stale_count
                    ));
                }
            }
            _ = diagnostics_tick.tick() => {
                let stamp = stamp::header(st.last.map_or(0, |(k, _)| k), rate, "").stamp;
                let (level, message, values) = st.status(shell.rejected());
                diagnostics.publish(&shell, stamp, level, message, &values).await;
            }
        }
    }
    shell.info(&format!(
        "shutting down; rejected inputs: {}, watchdog trips: {}, incomplete steps: {}",
        shell.rejected(),
        st.stale_count,
        st.incomplete
    ));
    Ok(())
}
