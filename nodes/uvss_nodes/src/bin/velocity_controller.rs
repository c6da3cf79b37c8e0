//! `velocity_controller --dof DOF`: the self-tuning sliding-mode velocity controller of one DOF.
//!
//! Subscribes `velocity_setpoint` (TwistStamped), `odometry` (Odometry), `acceleration`
//! (AccelStamped) and `<dof>/thruster_telemetry`; for each control step whose four inputs have
//! arrived it runs `uvss_core::control::VssController::step` and publishes `<dof>/control` and
//! `<dof>/tuning_state`.

use std::pin::pin;

use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::{VssController, VssInput, VssParams};
use uvss_core::plant::DOF_NAMES;
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_msgs::{AccelStamped, ControlSignal, Odometry, ThrusterTelemetry, TuningState, TwistStamped};
use uvss_nodes::join::StepJoin;
use uvss_nodes::node_util::{dof_arg, twist_array, TWIST_FIELDS};
use uvss_nodes::shell::{run_node, shutdown_signal, Shell};
use uvss_nodes::stamp;

#[derive(Default)]
struct Inputs {
    setpoint: Option<f64>,
    velocity: Option<f64>,
    acceleration: Option<f64>,
    thrust: Option<f64>,
}

impl Inputs {
    fn complete(&self) -> bool {
        self.setpoint.is_some()
            && self.velocity.is_some()
            && self.acceleration.is_some()
            && self.thrust.is_some()
    }
}

async fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (own, _) = uvss_nodes::ros_args::parse(&args)?;
    let dof = dof_arg(&own)?;
    let dof_name = DOF_NAMES[dof];
    let (mut shell, _) = Shell::start(&format!("velocity_controller_{dof_name}"), args)?;
    let defaults = paper(PaperVehicle::Light, DragLaw::Quadratic).velocity[dof].clone();
    let params: VssParams = shell.params.typed(&shell.name, "", &defaults)?;
    params.validate(&shell.name)?;
    let mu_max = params.mu_max;
    let mut controller = VssController::new(params)?;
    let rate = shell.suite.control_rate_hz;

    let setpoint_sub = shell.subscription::<TwistStamped>("velocity_setpoint")?;
    let odometry_sub = shell.subscription::<Odometry>("odometry")?;
    let accel_sub = shell.subscription::<AccelStamped>("acceleration")?;
    let telemetry_sub = shell.subscription::<ThrusterTelemetry>(&format!("{dof_name}/thruster_telemetry"))?;
    let control_pub = shell.publisher::<ControlSignal>(&format!("{dof_name}/control"))?;
    let state_pub = shell.publisher::<TuningState>(&format!("{dof_name}/tuning_state"))?;
    shell.spawn_spinner()?;
    shell.info(&format!("controlling {dof_name} at {rate} Hz"));
    // `--wait-state-readers N`: hold step 0 until N readers listen to the tuning state, so that
    // an observer started with the suite sees every step.
    let wait_state_readers: usize = uvss_nodes::node_util::flag_value(&own, "--wait-state-readers")
        .map(|v| v.parse().map_err(|_| anyhow::anyhow!("--wait-state-readers {v}: expected a count")))
        .transpose()?
        .unwrap_or(0);
    while state_pub.get_subscription_count(&shell.node) < wait_state_readers {
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }

    let mut setpoints = pin!(setpoint_sub.async_stream());
    let mut odometry = pin!(odometry_sub.async_stream());
    let mut accel = pin!(accel_sub.async_stream());
    let mut telemetry = pin!(telemetry_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let mut join = StepJoin::<Inputs>::default();
    let mut last_step: Option<u64> = None;
    let mut rejected: u64 = 0;
    let mut reject = |shell: &Shell, what: String| {
        rejected += 1;
        shell.warn(&format!("{what} (rejected inputs: {rejected})"));
    };

    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = setpoints.next() => match r {
                Ok((m, _)) => {
                    let v = twist_array(&m.twist)[dof];
                    if !v.is_finite() {
                        reject(&shell, format!("velocity_setpoint: `twist.{}` = {v} is not finite", TWIST_FIELDS[dof]));
                    } else if let Some(e) = join.entry(stamp::step_of(&m.header.stamp, rate)) {
                        e.setpoint = Some(v);
                    }
                }
                Err(e) => reject(&shell, format!("velocity_setpoint: undecodable message: {e:?}")),
            },
            Some(r) = odometry.next() => match r {
                Ok((m, _)) => {
                    let v = twist_array(&m.twist.twist)[dof];
                    if !v.is_finite() {
                        reject(&shell, format!("odometry: `twist.twist.{}` = {v} is not finite", TWIST_FIELDS[dof]));
                    } else if let Some(e) = join.entry(stamp::step_of(&m.header.stamp, rate)) {
                        e.velocity = Some(v);
                    }
                }
                Err(e) => reject(&shell, format!("odometry: undecodable message: {e:?}")),
            },
            Some(r) = accel.next() => match r {
                Ok((m, _)) => {
                    let a = [m.accel.linear.x, m.accel.linear.y, m.accel.linear.z,
                             m.accel.angular.x, m.accel.angular.y, m.accel.angular.z][dof];
                    if !a.is_finite() {
                        reject(&shell, format!("acceleration: `accel.{}` = {a} is not finite", TWIST_FIELDS[dof]));
                    } else if let Some(e) = join.entry(stamp::step_of(&m.header.stamp, rate)) {
                        e.acceleration = Some(a);
                    }
                }
                Err(e) => reject(&shell, format!("acceleration: undecodable message: {e:?}")),
            },
            Some(r) = telemetry.next() => match r {
                Ok((m, _)) => {
                    if !m.thrust.is_finite() {
                        reject(&shell, format!("thruster_telemetry: `thrust` = {} is not finite", m.thrust));
                    } else if let Some(e) = join.entry(m.step) {
                        e.thrust = Some(m.thrust);
                    }
                }
                Err(e) => reject(&shell, format!("thruster_telemetry: undecodable message: {e:?}")),
            },
        }
        while let Some((k, input)) = join.take_ready(Inputs::complete) {
            let steps = last_step.map_or(1, |l| k.saturating_sub(l).max(1));
            last_step = Some(k);
            let dt = steps as f64 / rate;
            let (Some(setpoint), Some(velocity), Some(acceleration), Some(thrust)) =
                (input.setpoint, input.velocity, input.acceleration, input.thrust)
            else {
                continue;
            };
            let out = controller.step(
                &VssInput { setpoint, velocity, acceleration: Some(acceleration), thrust },
                dt,
            );
            let header = stamp::header(k, rate, "base_link");
            let _ = control_pub
                .async_publish(ControlSignal { header: header.clone(), step: k, u: out.u })
                .await;
            let _ = state_pub
                .async_publish(TuningState {
                    header,
                    dof: dof_name.to_string(),
                    setpoint,
                    velocity,
                    error: out.e,
                    error_rate: out.e_dot,
                    s: out.s,
                    relay: out.g,
                    c: out.c,
                    mu: out.mu,
                    mu_max,
                    t_hyperbolic: out.t_hyperbolic_s,
                    t_other: out.t_other_s,
                    cycles: out.cycles,
                    tuning: out.tuning(),
                    u: out.u,
                    thrust: out.thrust,
                })
                .await;
        }
    }
    shell.info("shutting down");
    Ok(())
}

fn main() -> std::process::ExitCode {
    run_node(run())
}
