//! `vehicle_interface`: connects the controllers to a vehicle uvss did not model, in place of
//! the plant simulator, as a ros2_control hardware interface does.
//!
//! In: `odometry` (`nav_msgs/Odometry`, twist in the child frame, FLU `base_link` or FRD
//! `base_link_frd`) and the controlled DOFs' `<dof>/thruster_command`. Out: per odometry message,
//! the controlled DOFs' `<dof>/feedback` — v, dv/dt from a constant-acceleration Kalman filter
//! ([`uvss_core::control::estimate`]) and the thrust now applied — and, once every controlled
//! DOF's command of that step is in, `wrench` (`geometry_msgs/WrenchStamped`, FLU, N and N·m).
//!
//! The thruster controllers run in `thrust_demand` mode: their commands are the first-order
//! model's thrust, so the wrench is what the law believes it applies.
//!
//! Step k of an odometry message is its stamp at `control_rate_hz`, which must be the odometry's
//! rate (the spatial-attitude controller sends each setpoint for the step after the odometry's;
//! a gap is warned about and counted). Refused, warned and counted:
//! a non-finite twist, an unknown `child_frame_id`, a stamp not after the previous one. Odometry
//! older than `odometry_timeout_s` (wall time) is stale: the wrench goes to zero and the estimator
//! forgets, until odometry comes again, whatever its stamp (a simulator reset starts from 0).

use std::pin::pin;

use crate::frames::odometry_body_twist;
use crate::node_util::Staleness;
use crate::shell::{internal_qos, shutdown_signal, Counted, Shell, Sub};
use crate::stamp;
use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::estimate::AccelerationEstimator;
use uvss_core::external::{dof_indices, InterfaceParams};
use uvss_core::plant::DOF_NAMES;
use uvss_msgs::{DiagnosticStatus, DofFeedback, Header, Odometry, ThrusterCommand, WrenchStamped};

/// What the node keeps between messages.
struct State {
    params: InterfaceParams,
    controlled: [bool; 6],
    estimators: Vec<AccelerationEstimator>,
    /// The step and stamp of the newest accepted odometry.
    last: Option<(u64, u64)>,
    /// The step whose commands are being collected, and those in so far.
    pending: Option<(u64, [Option<f64>; 6])>,
    /// Thrust of the wrench last published, FLU.
    applied: [f64; 6],
    stale: bool,
    stale_count: u64,
    /// Steps whose wrench went out before every command came (the next odometry came first).
    incomplete: u64,
    /// Odometry messages that came more than one control period after the previous one.
    gaps: u64,
}

impl State {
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
            params,
            controlled,
            last: None,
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
        wrench: crate::node_util::array_wrench(f),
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

/// An odometry message: refused with the reason, or the step it starts (with a warning to give
/// when it skipped control steps).
async fn on_odometry(
    st: &mut State,
    m: &Odometry,
    rate: f64,
    feedback: &[Option<Counted<DofFeedback>>],
    wrench_pub: &Counted<WrenchStamped>,
) -> Result<Option<String>, String> {
    let twist = odometry_body_twist(m, &st.params)?;
    if st.stale {
        // After a silence any stamp starts afresh: a simulator reset counts from 0 again.
        st.last = None;
    }
    let ns = m.header.stamp.nanos();
    let k = stamp::step_of(&m.header.stamp, rate);
    if let Some((last_k, last_ns)) = st.last {
        if ns <= last_ns || k <= last_k {
            return Err(format!(
                "`header.stamp` {:.6} s is not after the previous one, {:.6} s (step {k} after step {last_k})",
                ns as f64 * 1e-9,
                last_ns as f64 * 1e-9
            ));
        }
    }
    let dt = st
        .last
        .map_or(0.0, |(_, last_ns)| (ns - last_ns) as f64 * 1e-9);
    let mut warning = None;
    if let Some((last_k, _)) = st.last.filter(|(last_k, _)| k > last_k + 1) {
        // The setpoints come for the next control step: odometry slower than the control rate
        // leaves the velocity controllers without one.
        st.gaps += 1;
        if st.gaps == 1 {
            warning = Some(format!(
                "odometry of step {k} came {} control periods after step {last_k}: set \
                 control_rate_hz ({rate} Hz) to the odometry's rate",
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
    for (i, publisher) in feedback.iter().enumerate() {
        let Some(publisher) = publisher else { continue };
        let acceleration = st.estimators[i].update(twist[i], dt);
        let _ = publisher
            .publish(DofFeedback {
                header: stamp::header(k, rate, "base_link"),
                step: k,
                velocity: twist[i],
                acceleration,
                thrust: st.applied[i],
                rotor_speed: 0.0,
                velocity_measured: true,
                // The Kalman filter's estimate from the velocities.
                acceleration_measured: false,
                saturated: false,
            })
            .await;
    }
    st.pending = Some((k, [None; 6]));
    Ok(warning)
}

/// A thruster command of DOF `i`: when it completes its step, the step's wrench goes out.
async fn on_command(
    shell: &Shell,
    st: &mut State,
    i: usize,
    m: &ThrusterCommand,
    rate: f64,
    wrench_pub: &Counted<WrenchStamped>,
) {
    if !m.command.is_finite() {
        shell.reject(&format!(
            "{}/thruster_command: `command` = {} is not finite",
            DOF_NAMES[i], m.command
        ));
        return;
    }
    let Some((step, got)) = st.pending.as_mut() else {
        return;
    };
    if m.step != *step || st.stale {
        return;
    }
    got[i] = Some(m.command);
    let complete = (0..6).all(|d| !st.controlled[d] || got[d].is_some());
    if complete {
        let (step, got) = (*step, *got);
        st.pending = None;
        apply(st, step, &got, rate, wrench_pub).await;
    }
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
    let rate = shell.suite.control_rate_hz;
    let odometry_sub = shell.subscription::<Odometry>("odometry")?;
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
    let mut commands = pin!(crate::merge::merge(command_subs.iter().map(|(i, s)| {
        let i = *i;
        s.async_stream().map(move |r| (i, r)).boxed_local()
    })));
    let mut shutdown = pin!(shutdown_signal());
    let mut age = Staleness::always(st.params.odometry_timeout_s);
    let mut watchdog = age.timer();
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::shell::Diagnostics::interval();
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
