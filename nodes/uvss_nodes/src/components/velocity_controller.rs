//! `velocity_controller --dof DOF`: the self-tuning sliding-mode velocity controller of one DOF.
//!
//! Subscribes `velocity_setpoint` (TwistStamped, FLU) and `<dof>/feedback` (the plant's v,
//! dv/dt and thrust of the DOF); for each control step whose two inputs have arrived it runs
//! the law (`uvss_core::control::VelocityLaw`: once per step, or with a `multirate` block at
//! its own rate between steps) and publishes `<dof>/control` and `<dof>/tuning_state`.

use std::pin::pin;

use crate::components::join::StepJoin;
use crate::node::shell::{internal_qos, shutdown_signal, Shell};
use crate::ros::node_util::{dof_arg, twist_array, TWIST_FIELDS};
use crate::ros::stamp;
use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::{Measurement, VelocityLaw, VssController, VssOutput, VssParams};
use uvss_core::plant::DOF_NAMES;
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_msgs::{ControlSignal, DiagnosticStatus, DofFeedback, TuningState, TwistStamped};

#[derive(Default)]
struct Inputs {
    setpoint: Option<f64>,
    feedback: Option<DofFeedback>,
}

impl Inputs {
    fn complete(&self) -> bool {
        self.setpoint.is_some() && self.feedback.is_some()
    }
}

/// `--state-dir DIR`: C survives a restart in DIR/<node>.c (written when tuning stops and once
/// a second if it moved; read at start).
struct SavedC {
    file: Option<std::path::PathBuf>,
    saved: f64,
}

impl SavedC {
    /// The node's state file, if it has one, and C resumed from it into `controller`.
    fn resume(own: &[String], shell: &Shell, controller: &mut VssController) -> Self {
        let file = crate::ros::node_util::flag_value(own, "--state-dir")
            .map(|d| std::path::Path::new(d).join(format!("{}.c", shell.name)));
        if let Some(text) = file.as_ref().and_then(|f| std::fs::read_to_string(f).ok()) {
            let shown = file
                .as_ref()
                .map(|f| f.display().to_string())
                .unwrap_or_default();
            match text.trim().parse::<f64>() {
                Ok(c) if c.is_finite() && c > 0.0 => {
                    controller.set_c(c);
                    let c = controller.c();
                    shell.info(&format!("resuming with C = {c} from {shown}"));
                }
                _ => shell.warn(&format!(
                    "{shown}: `{}` is not a slope C; starting from c_initial",
                    text.trim()
                )),
            }
        }
        Self {
            file,
            saved: controller.c(),
        }
    }

    /// Write `c` if it differs from what was saved.
    fn save(&mut self, c: f64) {
        if c == self.saved {
            return;
        }
        self.saved = c;
        if let Some(f) = &self.file {
            let tmp = f.with_extension("c.tmp");
            // Written whole, then renamed: a kill never leaves half a number.
            let _ = std::fs::write(&tmp, format!("{c:?}\n")).and_then(|_| std::fs::rename(&tmp, f));
        }
    }
}

/// The controller of one DOF between its inputs and outputs: the steps joined from setpoint
/// and feedback, the feedback watchdog, and what it reports.
struct Loop {
    dof: usize,
    rate: f64,
    controller: VelocityLaw,
    mu_max: f64,
    saved_c: SavedC,
    join: StepJoin<Inputs>,
    last_step: Option<u64>,
    last_output: Option<(ControlSignal, TuningState)>,
    /// Realtime watchdog on the feedback: when it last came, and whether it is stale now.
    feedback_age: crate::ros::node_util::Staleness,
    stale: bool,
    stale_count: u64,
    losses_reported: u32,
}

impl Loop {
    fn on_setpoint(&mut self, shell: &Shell, m: TwistStamped) {
        let v = twist_array(&m.twist)[self.dof];
        let k = stamp::step_of(&m.header.stamp, self.rate);
        if self.join.restart_if_behind(k) {
            self.last_step = None;
            shell.info("the setpoint's steps count from 0 again: the plant restarted");
        }
        if !v.is_finite() {
            let field = TWIST_FIELDS[self.dof];
            shell.reject(&format!(
                "velocity_setpoint: `twist.{field}` = {v} is not finite"
            ));
        } else if let Some(e) = self.join.entry(k) {
            e.setpoint = Some(v);
        }
    }

    /// The plant's feedback of a step; the outputs to send again when it repeats a step whose
    /// commands it is missing.
    fn on_feedback(
        &mut self,
        shell: &Shell,
        m: DofFeedback,
    ) -> Option<(ControlSignal, TuningState)> {
        let values = [
            ("velocity", m.velocity),
            ("acceleration", m.acceleration),
            ("thrust", m.thrust),
        ];
        if self.join.restart_if_behind(m.step) {
            self.last_step = None;
            shell.info(&format!(
                "the plant restarted (feedback of step {})",
                m.step
            ));
        }
        if let Some((field, v)) = values.iter().find(|(_, v)| !v.is_finite()) {
            shell.reject(&format!("feedback: `{field}` = {v} is not finite"));
            return None;
        }
        self.feedback_age.seen();
        if self.stale {
            self.stale = false;
            shell.info("feedback again; tuning stays stopped until the next setpoint step");
        }
        if self.join.last_done() == Some(m.step) {
            return self.last_output.clone();
        }
        if let Some(e) = self.join.entry(m.step) {
            e.feedback = Some(m);
        }
        None
    }

    /// The watchdog's tick: when the feedback went stale, tuning stops and the safe output (no
    /// thrust demanded, for the step after the last one) is returned to send.
    fn on_watchdog(&mut self, shell: &Shell) -> Option<ControlSignal> {
        if self.stale || !self.feedback_age.is_stale() {
            return None;
        }
        self.stale = true;
        self.stale_count += 1;
        self.controller.law_mut().stop_tuning();
        shell.warn(&format!(
            "feedback stale for {:?}: tuning stopped, u = 0 (watchdog trips: {})",
            self.feedback_age.timeout(),
            self.stale_count
        ));
        let step = self.last_step.map_or(0, |k| k + 1);
        Some(ControlSignal {
            header: stamp::header(step, self.rate, "base_link"),
            step,
            u: 0.0,
        })
    }

    /// The node's `/diagnostics` status (and C saved if it moved): level, message, values.
    fn status(&mut self) -> (u8, String, Vec<(&'static str, String)>) {
        self.saved_c.save(self.controller.law().c());
        let (c, mu, cycles, losses) = self.last_output.as_ref().map_or(
            (self.controller.law().c(), f64::NAN, 0, 0),
            |(_, st)| {
                (
                    st.c,
                    st.mu,
                    st.cycles,
                    self.controller.law().sliding_losses(),
                )
            },
        );
        let (level, message) = if self.stale {
            let message = "feedback stale: tuning stopped, u = 0";
            (DiagnosticStatus::ERROR, message.to_string())
        } else if losses > self.losses_reported {
            let message = "sliding lost in this step; C backed off";
            (DiagnosticStatus::WARN, message.to_string())
        } else {
            (DiagnosticStatus::OK, "running".to_string())
        };
        self.losses_reported = losses;
        let tuning = self.last_output.as_ref().is_some_and(|(_, st)| st.tuning);
        let values = vec![
            ("c", format!("{c}")),
            ("mu", format!("{mu}")),
            ("cycles", cycles.to_string()),
            ("tuning", tuning.to_string()),
            ("sliding_losses", losses.to_string()),
            ("watchdog_trips", self.stale_count.to_string()),
            (
                "saturated_steps",
                self.controller.law().saturated_steps().to_string(),
            ),
        ];
        let mut values = values;
        if let VelocityLaw::Multirate(law) = &self.controller {
            // What the predictor identified of the DOF: m, d₁, d₂ and the bias f.
            let [m, d1, d2, f] = law.predictor().identified();
            values.push(("identified_inertia", format!("{m}")));
            values.push(("identified_linear_drag", format!("{d1}")));
            values.push(("identified_quadratic_drag", format!("{d2}")));
            values.push(("identified_bias", format!("{f}")));
            let offset = law.predictor().acceleration_offset();
            values.push(("acceleration_offset", format!("{offset}")));
        }
        (level, message, values)
    }

    /// Parameters set through the parameter service since the last look.
    fn update_params(&mut self, shell: &Shell, new: VssParams) {
        self.mu_max = new.mu_max;
        match self.controller.set_params(new) {
            Ok(()) => shell.info("parameters changed; C and the cycle history are kept"),
            Err(e) => shell.warn(&format!("parameter change refused: {e}")),
        }
    }

    /// The next step whose setpoint and feedback are both in, computed: its control signal and
    /// tuning state.
    fn next_step(&mut self) -> Option<(ControlSignal, TuningState)> {
        loop {
            let (k, input) = self.join.take_ready(Inputs::complete)?;
            let steps = self.last_step.map_or(1, |l| k.saturating_sub(l).max(1));
            self.last_step = Some(k);
            let (Some(setpoint), Some(fb)) = (input.setpoint, input.feedback) else {
                continue;
            };
            // The plain law takes the last velocity and an estimated dv/dt as they are; the
            // multirate law only what was measured, and estimates the rest itself.
            let plain = matches!(self.controller, VelocityLaw::Plain(_));
            let input = Measurement {
                setpoint,
                velocity: (fb.velocity_measured || plain).then_some(fb.velocity),
                acceleration: (fb.acceleration_measured || plain).then_some(fb.acceleration),
                thrust: fb.thrust,
                saturated: fb.saturated,
            };
            let out = self.controller.step(&input, steps as f64 / self.rate);
            let output = self.outputs(k, &input, &out.at_message, out.u);
            let was_tuning = self.last_output.as_ref().is_some_and(|(_, st)| st.tuning);
            if was_tuning && !output.1.tuning {
                self.saved_c.save(output.1.c);
            }
            self.last_output = Some(output.clone());
            return Some(output);
        }
    }

    /// Step `k`'s messages: the control signal `u` to hold and the law's tuning state.
    fn outputs(
        &self,
        k: u64,
        input: &Measurement,
        out: &VssOutput,
        u: f64,
    ) -> (ControlSignal, TuningState) {
        let header = stamp::header(k, self.rate, "base_link");
        let control = ControlSignal {
            header: header.clone(),
            step: k,
            u,
        };
        let state = TuningState {
            header,
            dof: DOF_NAMES[self.dof].to_string(),
            setpoint: input.setpoint,
            // A step that measured no velocity (an IMU step between odometries): the law's own.
            velocity: input.velocity.unwrap_or(input.setpoint - out.e),
            error: out.e,
            error_rate: out.e_dot,
            s: out.s,
            relay: out.g,
            c: out.c,
            mu: out.mu,
            mu_max: self.mu_max,
            t_hyperbolic: out.t_hyperbolic_s,
            t_other: out.t_other_s,
            cycles: out.cycles,
            tuning: out.tuning(),
            u,
            thrust: out.thrust,
        };
        (control, state)
    }
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let own = crate::ros::node_util::own_args(&args)?;
    let dof = dof_arg(&own)?;
    let dof_name = DOF_NAMES[dof];
    let defaults = paper(PaperVehicle::Light, DragLaw::Quadratic).velocity[dof].clone();
    let (mut shell, _, live) = Shell::start_with_params(
        &format!("velocity_controller_{dof_name}"),
        args,
        &defaults,
        VssParams::validate,
    )?;
    let mut controller = VelocityLaw::new(live.initial.clone())?;
    let rate = shell.suite.control_rate_hz;
    let saved_c = SavedC::resume(&own, &shell, controller.law_mut());

    let setpoint_sub = shell.subscription::<TwistStamped>("velocity_setpoint")?;
    let feedback_sub =
        shell.subscription_with::<DofFeedback>(&format!("{dof_name}/feedback"), internal_qos())?;
    let control_pub =
        shell.publisher_with::<ControlSignal>(&format!("{dof_name}/control"), internal_qos())?;
    let state_pub = shell.publisher::<TuningState>(&format!("{dof_name}/tuning_state"))?;
    shell.spawn_spinner()?;
    shell.info(&format!("controlling {dof_name} at {rate} Hz"));
    // `--wait-state-readers N`: hold step 0 until N readers listen to the tuning state, so that
    // an observer started with the suite sees every step.
    let wait_state_readers = crate::ros::node_util::count_flag(&own, "--wait-state-readers")?;
    shell.wait_for_readers(&state_pub, wait_state_readers).await;
    // The thruster controller must hear step 0.
    shell.wait_for_readers(&control_pub, 1).await;

    let mut setpoints = pin!(setpoint_sub.async_stream());
    let mut feedback = pin!(feedback_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let feedback_age = crate::ros::node_util::Staleness::new(&shell.suite);
    let mut watchdog = feedback_age.timer();
    let mut node = Loop {
        dof,
        rate,
        controller,
        mu_max: live.initial.mu_max,
        saved_c,
        join: StepJoin::default(),
        last_step: None,
        last_output: None,
        feedback_age,
        stale: false,
        stale_count: 0,
        losses_reported: 0,
    };
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::node::shell::Diagnostics::interval();
    let publish = |(control, state): (ControlSignal, TuningState)| async {
        let _ = control_pub.publish(control).await;
        let _ = state_pub.publish(state).await;
    };

    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = setpoints.next() => match r {
                Ok((m, _)) => node.on_setpoint(&shell, m),
                Err(e) => shell.reject(&format!("velocity_setpoint: undecodable message: {e:?}")),
            },
            Some(r) = feedback.next() => match r {
                // The plant repeats a step whose commands it is missing: repeat ours.
                Ok((m, _)) => if let Some(again) = node.on_feedback(&shell, m) {
                    publish(again).await;
                },
                Err(e) => shell.reject(&format!("feedback: undecodable message: {e:?}")),
            },
            _ = watchdog.tick(), if node.feedback_age.enabled() => {
                if let Some(safe) = node.on_watchdog(&shell) {
                    let _ = control_pub.publish(safe).await;
                }
            }
            _ = diagnostics_tick.tick() => {
                let (level, message, values) = node.status();
                let stamp = stamp::header(node.last_step.unwrap_or(0), rate, "").stamp;
                diagnostics.publish(&shell, stamp, level, &message, &values).await;
            }
        }
        if let Some(new) = live.take_update() {
            node.update_params(&shell, new);
        }
        while let Some(output) = node.next_step() {
            publish(output).await;
        }
    }
    node.saved_c.save(node.controller.law().c());
    let found = match &node.controller {
        VelocityLaw::Multirate(m) => {
            let [m_, d1, d2, f] = m.predictor().identified();
            let offset = m.predictor().acceleration_offset();
            format!("; identified m {m_:.4}, d1 {d1:.4}, d2 {d2:.4}, f {f:.4}, accelerometer offset {offset:.5}")
        }
        VelocityLaw::Plain(_) => String::new(),
    };
    shell.info(&format!(
        "shutting down; saturated steps: {}{found}",
        node.controller.law().saturated_steps()
    ));
    Ok(())
}
