//! `velocity_controller --dof DOF`: the self-tuning sliding-mode velocity controller of one DOF.
//!
//! Subscribes `velocity_setpoint` (TwistStamped, FLU) and `<dof>/feedback` (the plant's v,
//! dv/dt and thrust of the DOF); for each control step whose two inputs have arrived it runs
//! `uvss_core::control::VssController::step` and publishes `<dof>/control` and
//! `<dof>/tuning_state`.

use std::pin::pin;

use crate::join::StepJoin;
use crate::node_util::{dof_arg, twist_array, TWIST_FIELDS};
use crate::shell::{internal_qos, shutdown_signal, Shell};
use crate::stamp;
use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::{VssController, VssInput, VssParams};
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

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let own = crate::node_util::own_args(&args)?;
    let dof = dof_arg(&own)?;
    let dof_name = DOF_NAMES[dof];
    let defaults = paper(PaperVehicle::Light, DragLaw::Quadratic).velocity[dof].clone();
    let (mut shell, _, live) = Shell::start_with_params(
        &format!("velocity_controller_{dof_name}"),
        args,
        &defaults,
        VssParams::validate,
    )?;
    let mut mu_max = live.initial.mu_max;
    let mut controller = VssController::new(live.initial.clone())?;
    let rate = shell.suite.control_rate_hz;
    // `--state-dir DIR`: C survives a restart in DIR/<node>.c (written when tuning stops and
    // once a second if it moved; read at start).
    let state_file = crate::node_util::flag_value(&own, "--state-dir")
        .map(|d| std::path::Path::new(d).join(format!("{}.c", shell.name)));
    if let Some(f) = &state_file {
        if let Ok(text) = std::fs::read_to_string(f) {
            match text.trim().parse::<f64>() {
                Ok(c) if c.is_finite() && c > 0.0 => {
                    controller.set_c(c);
                    shell.info(&format!(
                        "resuming with C = {} from {}",
                        controller.c(),
                        f.display()
                    ));
                }
                _ => shell.warn(&format!(
                    "{}: `{}` is not a slope C; starting from c_initial",
                    f.display(),
                    text.trim()
                )),
            }
        }
    }
    let mut saved_c = controller.c();
    let save_c = |c: f64| {
        if let Some(f) = &state_file {
            let tmp = f.with_extension("c.tmp");
            // Written whole, then renamed: a kill never leaves half a number.
            let _ = std::fs::write(&tmp, format!("{c:?}\n")).and_then(|_| std::fs::rename(&tmp, f));
        }
    };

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
    let wait_state_readers = crate::node_util::count_flag(&own, "--wait-state-readers")?;
    shell.wait_for_readers(&state_pub, wait_state_readers).await;
    // The thruster controller must hear step 0.
    shell.wait_for_readers(&control_pub, 1).await;

    let mut setpoints = pin!(setpoint_sub.async_stream());
    let mut feedback = pin!(feedback_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let mut join = StepJoin::<Inputs>::default();
    let mut last_step: Option<u64> = None;
    let mut last_output: Option<(ControlSignal, TuningState)> = None;
    // Realtime watchdog on the feedback: when it last came, and whether it is stale now.
    let mut feedback_age = crate::node_util::Staleness::new(&shell.suite);
    let mut watchdog = feedback_age.timer();
    let mut stale = false;
    let mut stale_count: u64 = 0;
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::shell::Diagnostics::interval();
    let mut losses_reported = 0u32;

    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = setpoints.next() => match r {
                Ok((m, _)) => {
                    let v = twist_array(&m.twist)[dof];
                    if join.restart_if_behind(stamp::step_of(&m.header.stamp, rate)) {
                        last_step = None;
                        shell.info("the setpoint's steps count from 0 again: the plant restarted");
                    }
                    if !v.is_finite() {
                        shell.reject(&format!("velocity_setpoint: `twist.{}` = {v} is not finite", TWIST_FIELDS[dof]));
                    } else if let Some(e) = join.entry(stamp::step_of(&m.header.stamp, rate)) {
                        e.setpoint = Some(v);
                    }
                }
                Err(e) => shell.reject(&format!("velocity_setpoint: undecodable message: {e:?}")),
            },
            Some(r) = feedback.next() => match r {
                Ok((m, _)) => {
                    let values = [("velocity", m.velocity), ("acceleration", m.acceleration), ("thrust", m.thrust)];
                    let finite = values.iter().all(|(_, v)| v.is_finite());
                    if join.restart_if_behind(m.step) {
                        last_step = None;
                        shell.info(&format!("the plant restarted (feedback of step {})", m.step));
                    }
                    if finite {
                        feedback_age.seen();
                        if stale {
                            stale = false;
                            shell.info("feedback again; tuning stays stopped until the next setpoint step");
                        }
                    }
                    if let Some((field, v)) = values.iter().find(|(_, v)| !v.is_finite()) {
                        shell.reject(&format!("feedback: `{field}` = {v} is not finite"));
                    } else if join.last_done() == Some(m.step) {
                        // The plant repeats a step whose commands it is missing: repeat ours.
                        if let Some((control, state)) = &last_output {
                            let _ = control_pub.publish(control.clone()).await;
                            let _ = state_pub.publish(state.clone()).await;
                        }
                    } else if let Some(e) = join.entry(m.step) {
                        e.feedback = Some(m);
                    }
                }
                Err(e) => shell.reject(&format!("feedback: undecodable message: {e:?}")),
            },
            _ = watchdog.tick(), if feedback_age.enabled() => {
                if !stale && feedback_age.is_stale() {
                    stale = true;
                    stale_count += 1;
                    controller.stop_tuning();
                    // The safe output: no thrust demanded, for the step after the last one.
                    let step = last_step.map_or(0, |k| k + 1);
                    let _ = control_pub.publish(ControlSignal { header: stamp::header(step, rate, "base_link"), step, u: 0.0 }).await;
                    shell.warn(&format!("feedback stale for {:?}: tuning stopped, u = 0 (watchdog trips: {stale_count})", feedback_age.timeout()));
                }
            }
            _ = diagnostics_tick.tick() => {
                if controller.c() != saved_c {
                    saved_c = controller.c();
                    save_c(saved_c);
                }
                let (c, mu, cycles, losses) = last_output.as_ref().map_or(
                    (controller.c(), f64::NAN, 0, 0),
                    |(_, st)| (st.c, st.mu, st.cycles, controller.sliding_losses()),
                );
                let (level, message) = if stale {
                    (DiagnosticStatus::ERROR, "feedback stale: tuning stopped, u = 0".to_string())
                } else if losses > losses_reported {
                    (DiagnosticStatus::WARN, "sliding lost in this step; C backed off".to_string())
                } else {
                    (DiagnosticStatus::OK, "running".to_string())
                };
                losses_reported = losses;
                let stamp = stamp::header(last_step.unwrap_or(0), rate, "").stamp;
                diagnostics.publish(&shell, stamp, level, &message, &[
                    ("c", format!("{c}")),
                    ("mu", format!("{mu}")),
                    ("cycles", cycles.to_string()),
                    ("tuning", last_output.as_ref().is_some_and(|(_, st)| st.tuning).to_string()),
                    ("sliding_losses", losses.to_string()),
                    ("watchdog_trips", stale_count.to_string()),
                ]).await;
            }
        }
        if let Some(new) = live.take_update() {
            mu_max = new.mu_max;
            match controller.set_params(new) {
                Ok(()) => shell.info("parameters changed; C and the cycle history are kept"),
                Err(e) => shell.warn(&format!("parameter change refused: {e}")),
            }
        }
        while let Some((k, input)) = join.take_ready(Inputs::complete) {
            let steps = last_step.map_or(1, |l| k.saturating_sub(l).max(1));
            last_step = Some(k);
            let dt = steps as f64 / rate;
            let (Some(setpoint), Some(fb)) = (input.setpoint, input.feedback) else {
                continue;
            };
            let velocity = fb.velocity;
            let out = controller.step(
                &VssInput {
                    setpoint,
                    velocity,
                    acceleration: Some(fb.acceleration),
                    thrust: fb.thrust,
                },
                dt,
            );
            let header = stamp::header(k, rate, "base_link");
            let control = ControlSignal {
                header: header.clone(),
                step: k,
                u: out.u,
            };
            let state = TuningState {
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
            };
            let _ = control_pub.publish(control.clone()).await;
            let _ = state_pub.publish(state.clone()).await;
            let was_tuning = last_output.as_ref().is_some_and(|(_, st)| st.tuning);
            if was_tuning && !state.tuning && state.c != saved_c {
                saved_c = state.c;
                save_c(saved_c);
            }
            last_output = Some((control, state));
        }
    }
    if controller.c() != saved_c {
        save_c(controller.c());
    }
    shell.info("shutting down");
    Ok(())
}
