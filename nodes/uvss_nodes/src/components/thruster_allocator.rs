//! `thruster_allocator`: the body wrench to one thrust per thruster
//! (`uvss_core::control::allocation`).
//!
//! In: `wrench` (`geometry_msgs/WrenchStamped`, FLU). Out, per wrench: `thrusters/<name>/cmd_thrust`
//! (`std_msgs/Float64`, N, one per thruster: gz-sim's Thruster system and CentraleNantes'
//! thruster_manager take these) and `thrusters/cmd_thrust_array` (`std_msgs/Float64MultiArray`,
//! every thruster in TAM column order, in N or, with `normalise_array`, as thrust / limit in
//! [−1, 1] for Stonefish). Limits are met by scaling every thrust together, so the delivered
//! wrench keeps the commanded direction; `thrusters/allocation_scale` (`std_msgs/Float64`) says
//! by how much (1: not saturated), for the vehicle interface to tell the velocity controllers
//! their actuator sat at its limit. A non-finite wrench is refused; a wrench older than
//! `wrench_timeout_s` (wall time) sends every thruster to zero.

use std::pin::pin;

use crate::node::shell::{shutdown_signal, Counted, Shell};
use crate::ros::node_util::{first_non_finite, wrench_array, Staleness, WRENCH_FIELDS};
use anyhow::{anyhow, Result};
use futures::StreamExt;
use uvss_core::control::allocation::Allocator;
use uvss_core::external::AllocatorParams;
use uvss_msgs::{
    DiagnosticStatus, Float64, Float64MultiArray, MultiArrayDimension, MultiArrayLayout,
    WrenchStamped,
};

struct Outputs {
    each: Vec<Counted<Float64>>,
    array: Counted<Float64MultiArray>,
}

/// Publish `thrusts` on every output.
async fn publish(out: &Outputs, params: &AllocatorParams, thrusts: &[f64]) {
    for (p, t) in out.each.iter().zip(thrusts) {
        let _ = p.publish(Float64 { data: *t }).await;
    }
    let data: Vec<f64> = if params.normalise_array {
        thrusts
            .iter()
            .enumerate()
            .map(|(i, t)| {
                if *t >= 0.0 {
                    t / params.max_thrust[i]
                } else {
                    // min_thrust < 0 whenever a thrust is below zero (the allocator keeps it within).
                    -t / params.min_thrust[i]
                }
            })
            .collect()
    } else {
        thrusts.to_vec()
    };
    let layout = MultiArrayLayout {
        dim: vec![MultiArrayDimension {
            label: "thrusters".into(),
            size: data.len() as u32,
            stride: data.len() as u32,
        }],
        data_offset: 0,
    };
    let _ = out.array.publish(Float64MultiArray { layout, data }).await;
}

/// The body wrench of a message, in the TAM's frame.
fn wrench_of(m: &WrenchStamped, params: &AllocatorParams) -> Result<[f64; 6], String> {
    let flu = wrench_array(&m.wrench);
    if let Some((field, v)) = first_non_finite(&flu, &WRENCH_FIELDS) {
        return Err(format!("`wrench.{field}` = {v} is not finite"));
    }
    // FLU and FRD differ by a reflection, its own inverse.
    Ok(params.tam_frame.to_flu(flu))
}

/// Parameters set through the parameter service: a new TAM and limits, for the same thrusters
/// (their names fix the topics at start).
fn update_params(
    shell: &Shell,
    params: &mut AllocatorParams,
    allocator: &mut Allocator,
    new: AllocatorParams,
) {
    if new.thruster_names != params.thruster_names {
        shell.warn("parameter change refused: the thruster names fix the topics at start");
        return;
    }
    match new.allocator(&shell.name) {
        Ok(a) => {
            *allocator = a;
            *params = new;
            shell.info("parameters changed: new TAM and limits");
        }
        Err(e) => shell.warn(&format!("parameter change refused: {e}")),
    }
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let (mut shell, _, live) = Shell::start_with_params(
        "thruster_allocator",
        args,
        &AllocatorParams::default(),
        AllocatorParams::validate,
    )?;
    let mut params = live.initial.clone();
    let mut allocator: Allocator = params.allocator(&shell.name).map_err(|e| anyhow!("{e}"))?;
    let wrench_sub = shell.subscription::<WrenchStamped>("wrench")?;
    let out = Outputs {
        each: params
            .thruster_names
            .iter()
            .map(|n| shell.publisher::<Float64>(&format!("thrusters/{n}/cmd_thrust")))
            .collect::<Result<_>>()?,
        array: shell.publisher("thrusters/cmd_thrust_array")?,
    };
    let scale_pub = shell.publisher::<Float64>("thrusters/allocation_scale")?;
    shell.spawn_spinner()?;
    shell.info(&format!(
        "allocating {} to {} thrusters",
        params.dofs.join(", "),
        params.thruster_names.len()
    ));
    let mut wrenches = pin!(wrench_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let mut age = Staleness::always(params.wrench_timeout_s);
    let mut watchdog = age.timer();
    let mut stale = false;
    let mut stale_count = 0u64;
    let mut saturated = 0u64;
    let diagnostics = shell.diagnostics()?;
    let mut diagnostics_tick = crate::node::shell::Diagnostics::interval();
    loop {
        if let Some(new) = live.take_update() {
            update_params(&shell, &mut params, &mut allocator, new);
        }
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = wrenches.next() => match r {
                Ok((m, _)) => match wrench_of(&m, &params) {
                    Ok(w) => {
                        age.seen();
                        stale = false;
                        let a = allocator.allocate(&w);
                        if a.scale < 1.0 {
                            saturated += 1;
                        }
                        publish(&out, &params, &a.thrusts).await;
                        let _ = scale_pub.publish(Float64 { data: a.scale }).await;
                    }
                    Err(e) => shell.reject(&format!("wrench: {e}")),
                },
                Err(e) => shell.reject(&format!("wrench: undecodable message: {e:?}")),
            },
            _ = watchdog.tick() => {
                if !stale && age.is_stale() {
                    stale = true;
                    stale_count += 1;
                    publish(&out, &params, &vec![0.0; params.thruster_names.len()]).await;
                    shell.warn(&format!("wrench stale for {:?}: every thruster to zero (watchdog trips: {stale_count})", age.timeout()));
                }
            }
            _ = diagnostics_tick.tick() => {
                let (level, message) = if stale {
                    (DiagnosticStatus::ERROR, "wrench stale: thrusters at zero")
                } else {
                    (DiagnosticStatus::OK, "running")
                };
                let values = [
                    ("saturated_wrenches", saturated.to_string()),
                    ("watchdog_trips", stale_count.to_string()),
                    ("rejected_inputs", shell.rejected().to_string()),
                ];
                diagnostics.publish(&shell, crate::ros::stamp::wall(), level, message, &values).await;
            }
        }
    }
    shell.info(&format!(
        "shutting down; saturated wrenches: {saturated}, rejected inputs: {}",
        shell.rejected()
    ));
    Ok(())
}
