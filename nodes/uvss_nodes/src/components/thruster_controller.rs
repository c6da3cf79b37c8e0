//! `thruster_controller --dof DOF`: makes the DOF's thruster follow the first-order reference
//! model T_d·dτ_m/dt + τ_m = K_d·u (adaptively, with the nominal parameters, or passing u
//! straight to a first-order thruster).
//!
//! Subscribes `<dof>/control` and `<dof>/feedback`; for each step with both it runs
//! `uvss_core::control::thruster::ThrusterController::step` and publishes
//! `<dof>/thruster_command` and `<dof>/thruster_state`.

use std::pin::pin;

use crate::components::join::StepJoin;
use crate::node::shell::{internal_qos, shutdown_signal, Shell};
use crate::ros::node_util::dof_arg;
use crate::ros::stamp;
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

/// The thruster controller of one DOF between its inputs and outputs: the steps joined from
/// control signal and feedback, and what it reports.
struct Loop {
    dof: usize,
    rate: f64,
    controller: ThrusterController,
    join: StepJoin<Inputs>,
    last_step: Option<u64>,
    last_command: Option<ThrusterCommand>,
    commands: u64,
}

impl Loop {
    /// A step's input arrived; the command to send again when it is of the step last done
    /// (the plant repeats a step whose command it is missing).
    fn arrive(
        &mut self,
        shell: &Shell,
        step: u64,
        what: &str,
        fill: impl FnOnce(&mut Inputs),
    ) -> Option<ThrusterCommand> {
        if self.join.restart_if_behind(step) {
            self.last_step = None;
            shell.info(&format!("the plant restarted ({what} of step {step})"));
        } else if self.join.last_done() == Some(step) {
            return self.last_command.clone();
        }
        if let Some(e) = self.join.entry(step) {
            fill(e);
        }
        None
    }

    fn on_control(&mut self, shell: &Shell, m: ControlSignal) -> Option<ThrusterCommand> {
        if !m.u.is_finite() {
            shell.reject(&format!("control: `u` = {} is not finite", m.u));
            return None;
        }
        self.arrive(shell, m.step, "control", |e| e.u = Some(m.u))
    }

    fn on_feedback(&mut self, shell: &Shell, m: DofFeedback) -> Option<ThrusterCommand> {
        if !(m.thrust.is_finite() && m.rotor_speed.is_finite()) {
            let (thrust, speed) = (m.thrust, m.rotor_speed);
            shell.reject(&format!(
                "feedback: `thrust` = {thrust}, `rotor_speed` = {speed}: not finite"
            ));
            return None;
        }
        let feedback = ThrusterFeedback {
            rotor_speed: m.rotor_speed,
            thrust: m.thrust,
        };
        self.arrive(shell, m.step, "feedback", |e| e.feedback = Some(feedback))
    }

    /// Parameters set through the parameter service: a new reference model or nominal plant
    /// starts the estimates afresh.
    fn update_params(&mut self, shell: &Shell, new: ThrusterControlParams) {
        shell.replace_on_change(
            &mut self.controller,
            ThrusterController::new(new),
            "parameters changed; the adaptive estimates start again",
        );
    }

    /// The next step whose control signal and feedback are both in, computed: its command and
    /// the thruster's state.
    fn next_step(&mut self) -> Option<(ThrusterCommand, ThrusterState)> {
        loop {
            let (k, input) = self.join.take_ready(Inputs::complete)?;
            let (Some(u), Some(feedback)) = (input.u, input.feedback) else {
                continue;
            };
            let steps = self.last_step.map_or(1, |l| k.saturating_sub(l).max(1));
            self.last_step = Some(k);
            let out = self.controller.step(u, &feedback, steps as f64 / self.rate);
            let header = stamp::header(k, self.rate, "base_link");
            let command = ThrusterCommand {
                header: header.clone(),
                step: k,
                command: out.command,
                saturated: out.saturated,
            };
            self.commands += 1;
            self.last_command = Some(command.clone());
            let state = ThrusterState {
                header,
                dof: DOF_NAMES[self.dof].to_string(),
                command: u,
                thrust_reference: out.thrust_reference,
                thrust: out.thrust,
                voltage: out.command,
                rotor_speed: feedback.rotor_speed,
                adapting: out.adapting,
                parameters: out.parameters.to_vec(),
            };
            return Some((command, state));
        }
    }

    /// The values of the node's `/diagnostics` status.
    fn status_values(&self) -> Vec<(&'static str, String)> {
        let last = self
            .last_command
            .as_ref()
            .map_or("none".into(), |c| format!("{}", c.command));
        vec![
            ("commands", self.commands.to_string()),
            ("last_command", last),
        ]
    }
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let own = crate::ros::node_util::own_args(&args)?;
    let dof = dof_arg(&own)?;
    let dof_name = DOF_NAMES[dof];
    let defaults = paper(PaperVehicle::Light, DragLaw::Quadratic).thruster_control[dof].clone();
    let (mut shell, _, live) = Shell::start_with_params(
        &format!("thruster_controller_{dof_name}"),
        args,
        &defaults,
        ThrusterControlParams::validate,
    )?;
    let controller = ThrusterController::new(live.initial.clone())?;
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
    let mut feedback = pin!(feedback_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let mut node = Loop {
        dof,
        rate,
        controller,
        join: StepJoin::default(),
        last_step: None,
        last_command: None,
        commands: 0,
    };
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::node::shell::Diagnostics::interval();
    loop {
        let again = tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = control.next() => match r {
                Ok((m, _)) => node.on_control(&shell, m),
                Err(e) => {
                    shell.reject(&format!("control: undecodable message: {e:?}"));
                    None
                }
            },
            Some(r) = feedback.next() => match r {
                Ok((m, _)) => node.on_feedback(&shell, m),
                Err(e) => {
                    shell.reject(&format!("feedback: undecodable message: {e:?}"));
                    None
                }
            },
            _ = diagnostics_tick.tick() => {
                let stamp = stamp::header(node.last_step.unwrap_or(0), rate, "").stamp;
                let values = node.status_values();
                diagnostics.publish(&shell, stamp, DiagnosticStatus::OK, "running", &values).await;
                None
            }
        };
        if let Some(command) = again {
            let _ = command_pub.publish(command).await;
        }
        if let Some(new) = live.take_update() {
            node.update_params(&shell, new);
        }
        while let Some((command, state)) = node.next_step() {
            let _ = command_pub.publish(command).await;
            let _ = state_pub.publish(state).await;
        }
    }
    shell.info("shutting down");
    Ok(())
}
