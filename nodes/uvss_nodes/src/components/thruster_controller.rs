//! `thruster_controller --dof DOF`: makes the DOF's thruster follow the first-order reference
//! model T_d·dτ_m/dt + τ_m = K_d·u (adaptively, with the nominal parameters, or passing u
//! straight to a first-order thruster).
//!
//! Subscribes `<dof>/control` and `<dof>/feedback`; for each step with both it runs
//! `uvss_core::control::thruster::ThrusterController::step` and publishes
//! `<dof>/thruster_command` and `<dof>/thruster_state`.

use std::pin::pin;

use crate::join::StepJoin;
use crate::node_util::dof_arg;
use crate::shell::{internal_qos, shutdown_signal, Shell};
use crate::stamp;
use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::thruster::{ThrusterControlParams, ThrusterController, ThrusterFeedback};
use uvss_core::plant::DOF_NAMES;
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_msgs::{ControlSignal, DiagnosticStatus, DofFeedback, ThrusterCommand, ThrusterState};

#[derive(Default)]
struct Inputs {
    u: Option<f64>,
    feedback: Option<ThrusterFeedback>,
}

impl Inputs {
    fn complete(&self) -> bool {
        self.u.is_some() && self.feedback.is_some()
    }
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let own = crate::node_util::own_args(&args)?;
    let dof = dof_arg(&own)?;
    let dof_name = DOF_NAMES[dof];
    let defaults = paper(PaperVehicle::Light, DragLaw::Quadratic).thruster_control[dof].clone();
    let (mut shell, _, live) = Shell::start_with_params(
        &format!("thruster_controller_{dof_name}"),
        args,
        &defaults,
        ThrusterControlParams::validate,
    )?;
    let mut controller = ThrusterController::new(live.initial.clone())?;
    let rate = shell.suite.control_rate_hz;

    let control_sub =
        shell.subscription_with::<ControlSignal>(&format!("{dof_name}/control"), internal_qos())?;
    let feedback_sub =
        shell.subscription_with::<DofFeedback>(&format!("{dof_name}/feedback"), internal_qos())?;
    let command_pub = shell.publisher_with::<ThrusterCommand>(
        &format!("{dof_name}/thruster_command"),
        internal_qos(),
    )?;
    let state_pub = shell.publisher::<ThrusterState>(&format!("{dof_name}/thruster_state"))?;
    shell.spawn_spinner()?;
    shell.info(&format!("driving the {dof_name} thruster"));
    // The plant must hear step 0.
    shell.wait_for_readers(&command_pub, 1).await;
    shell.wait_for_readers(&state_pub, 0).await;

    let mut control = pin!(control_sub.async_stream());
    let mut feedback_stream = pin!(feedback_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let mut join = StepJoin::<Inputs>::default();
    let mut last_step: Option<u64> = None;
    let mut last_command: Option<ThrusterCommand> = None;
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::shell::Diagnostics::interval();
    let mut commands: u64 = 0;
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = control.next() => match r {
                Ok((m, _)) if m.u.is_finite() && join.restart_if_behind(m.step) => {
                    last_step = None;
                    shell.info(&format!("the plant restarted (control of step {})", m.step));
                    if let Some(e) = join.entry(m.step) { e.u = Some(m.u) }
                }
                Ok((m, _)) if !m.u.is_finite() => shell.reject(&format!("control: `u` = {} is not finite", m.u)),
                Ok((m, _)) if join.last_done() == Some(m.step) => {
                    if let Some(c) = &last_command { let _ = command_pub.publish(c.clone()).await; }
                }
                Ok((m, _)) => if let Some(e) = join.entry(m.step) { e.u = Some(m.u) },
                Err(e) => shell.reject(&format!("control: undecodable message: {e:?}")),
            },
            Some(r) = feedback_stream.next() => match r {
                Ok((m, _)) if m.thrust.is_finite() && m.rotor_speed.is_finite() && join.restart_if_behind(m.step) => {
                    last_step = None;
                    shell.info(&format!("the plant restarted (feedback of step {})", m.step));
                    if let Some(e) = join.entry(m.step) {
                        e.feedback = Some(ThrusterFeedback { rotor_speed: m.rotor_speed, thrust: m.thrust });
                    }
                }
                Ok((m, _)) if !(m.thrust.is_finite() && m.rotor_speed.is_finite()) =>
                    shell.reject(&format!("feedback: `thrust` = {}, `rotor_speed` = {}: not finite", m.thrust, m.rotor_speed)),
                Ok((m, _)) if join.last_done() == Some(m.step) => {
                    // The plant repeats a step whose command it is missing: repeat ours.
                    if let Some(c) = &last_command { let _ = command_pub.publish(c.clone()).await; }
                }
                Ok((m, _)) => if let Some(e) = join.entry(m.step) {
                    e.feedback = Some(ThrusterFeedback { rotor_speed: m.rotor_speed, thrust: m.thrust });
                },
                Err(e) => shell.reject(&format!("feedback: undecodable message: {e:?}")),
            },
            _ = diagnostics_tick.tick() => {
                let stamp = stamp::header(last_step.unwrap_or(0), rate, "").stamp;
                diagnostics.publish(&shell, stamp, DiagnosticStatus::OK, "running", &[
                    ("commands", commands.to_string()),
                    ("last_command", last_command.as_ref().map_or("none".into(), |c| format!("{}", c.command))),
                ]).await;
            }
        }
        if let Some(new) = live.take_update() {
            // A new reference model or nominal plant starts the estimates afresh.
            match ThrusterController::new(new) {
                Ok(c) => {
                    controller = c;
                    shell.info("parameters changed; the adaptive estimates start again");
                }
                Err(e) => shell.warn(&format!("parameter change refused: {e}")),
            }
        }
        while let Some((k, input)) = join.take_ready(Inputs::complete) {
            let (Some(u), Some(feedback)) = (input.u, input.feedback) else {
                continue;
            };
            let steps = last_step.map_or(1, |l| k.saturating_sub(l).max(1));
            last_step = Some(k);
            let out = controller.step(u, &feedback, steps as f64 / rate);
            let header = stamp::header(k, rate, "base_link");
            let command = ThrusterCommand {
                header: header.clone(),
                step: k,
                command: out.command,
            };
            let _ = command_pub.publish(command.clone()).await;
            commands += 1;
            last_command = Some(command);
            let _ = state_pub
                .publish(ThrusterState {
                    header,
                    dof: dof_name.to_string(),
                    command: u,
                    thrust_reference: out.thrust_reference,
                    thrust: out.thrust,
                    voltage: out.command,
                    rotor_speed: feedback.rotor_speed,
                    adapting: out.adapting,
                    parameters: out.parameters.to_vec(),
                })
                .await;
        }
    }
    shell.info("shutting down");
    Ok(())
}
