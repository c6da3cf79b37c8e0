//! `spatial_attitude_controller`: passes `cmd_vel` (held) to `velocity_setpoint`, or drives the
//! vehicle to `goal_pose` with `uvss_core::control::spatial::SpatialController`. On the
//! odometry of step k it publishes the setpoint of step k+1 (and, the first time, of step k):
//! the velocity controllers have it before the plant's step k+1, so this loop is off the
//! per-step critical path; scheduled steps still apply at their exact step, and the outer loop
//! acts on a pose one step old.

use std::pin::pin;

use crate::node_util::{array_twist, twist_array};
use crate::shell::{best_effort_qos, shutdown_signal, Shell};
use crate::stamp;
use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::spatial::{
    Goal, PlanarPose, SpatialController, SpatialEvent, SpatialParams,
};
use uvss_core::nalgebra::{Quaternion, UnitQuaternion};
use uvss_msgs::{Clock, DiagnosticStatus, Odometry, PoseStamped, Twist, TwistStamped};

fn yaw_of(q: &uvss_msgs::Quaternion) -> Option<f64> {
    let v = [q.x, q.y, q.z, q.w];
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !norm.is_finite() || norm < 1e-9 {
        return None;
    }
    let uq = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
    Some(uq.euler_angles().2)
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let own = crate::node_util::own_args(&args)?;
    let (mut shell, _, live) = Shell::start_with_params(
        "spatial_attitude_controller",
        args,
        &SpatialParams::default(),
        |p, name| p.validate(name).map(|_| ()),
    )?;
    let mut controller = SpatialController::new(live.initial.clone())?;
    let rate = shell.suite.control_rate_hz;

    let cmd_sub = shell.subscription::<Twist>("cmd_vel")?;
    let goal_sub = shell.subscription::<PoseStamped>("goal_pose")?;
    let odometry_sub = shell.subscription::<Odometry>("odometry")?;
    // Sim time: `/clock` (rosgraph_msgs/Clock, best-effort or reliable writers alike) dates the
    // commands whose hold may time out; without sim time the node uses the wall clock.
    let clock_sub = shell.subscription_with::<Clock>("/clock", best_effort_qos())?;
    let use_sim_time = shell.suite.use_sim_time;
    let wall_start = std::time::Instant::now();
    let setpoint_pub = shell.publisher::<TwistStamped>("velocity_setpoint")?;
    shell.spawn_spinner()?;
    // `--wait-readers N`: the setpoint of step 0 must reach all N velocity controllers.
    let wait_readers = crate::node_util::count_flag(&own, "--wait-readers")?;
    shell.wait_for_readers(&setpoint_pub, wait_readers).await;

    let mut cmds = pin!(cmd_sub.async_stream());
    let mut goals = pin!(goal_sub.async_stream());
    let mut odometry = pin!(odometry_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let mut now_s = 0.0;
    let mut clock = pin!(clock_sub.async_stream());
    let mut next_step: Option<u64> = None;
    let mut sent: Vec<TwistStamped> = Vec::new();
    // Realtime watchdog on the odometry: a goal is aborted when it goes stale.
    let mut odometry_age = crate::node_util::Staleness::new(&shell.suite);
    let mut watchdog = odometry_age.timer();
    let mut aborted: u64 = 0;
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::shell::Diagnostics::interval();
    let mut stale_reported = false;
    loop {
        if let Some(new) = live.take_update() {
            match SpatialController::new(new) {
                Ok(c) => {
                    controller = c;
                    shell.info("parameters changed; the held command and any goal are cleared");
                }
                Err(e) => shell.warn(&format!("parameter change refused: {e}")),
            }
        }
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = cmds.next() => match r {
                Ok((m, _)) => if let Err(e) = controller.command(
                    twist_array(&m),
                    if use_sim_time { now_s } else { wall_start.elapsed().as_secs_f64() },
                ) {
                    shell.reject(&format!("cmd_vel: {e}"));
                },
                Err(e) => shell.reject(&format!("cmd_vel: undecodable message: {e:?}")),
            },
            Some(Ok((m, _))) = clock.next() => {
                if use_sim_time {
                    now_s = m.clock.seconds();
                }
            }
            Some(r) = goals.next() => match r {
                Ok((m, _)) => {
                    let p = m.pose.position;
                    let goal = Goal {
                        position: [p.x, p.y, p.z],
                        yaw: yaw_of(&m.pose.orientation).unwrap_or(f64::NAN),
                    };
                    match controller.set_goal(goal) {
                        Ok(()) => shell.info(&format!("new goal: position ({}, {}, {}), yaw {:.3}", p.x, p.y, p.z, goal.yaw)),
                        Err(e) => shell.reject(&format!("goal_pose: {e}")),
                    }
                }
                Err(e) => shell.reject(&format!("goal_pose: undecodable message: {e:?}")),
            },
            _ = watchdog.tick(), if odometry_age.enabled() => {
                let stale = odometry_age.is_stale();
                if stale && controller.goal().is_some() {
                    controller.abort_goal();
                    aborted += 1;
                    shell.warn(&format!("odometry stale for {:?}: goal aborted (aborted goals: {aborted})", odometry_age.timeout()));
                }
                stale_reported = stale;
            }
            _ = diagnostics_tick.tick() => {
                let stamp = stamp::header(next_step.unwrap_or(0), rate, "").stamp;
                let (level, message) = if stale_reported {
                    (DiagnosticStatus::ERROR, "odometry stale")
                } else {
                    (DiagnosticStatus::OK, if controller.goal().is_some() { "driving to a goal" } else { "holding cmd_vel" })
                };
                diagnostics.publish(&shell, stamp, level, message, &[
                    ("goal_active", controller.goal().is_some().to_string()),
                    ("goals_aborted", aborted.to_string()),
                ]).await;
            }
            Some(r) = odometry.next() => match r {
                Ok((m, _)) => {
                    odometry_age.seen();
                    let k = stamp::step_of(&m.header.stamp, rate);
                    if next_step.is_some_and(|n| k + 100 < n) {
                        // The plant restarted: its steps count from 0 again.
                        next_step = None;
                        shell.info(&format!("the plant restarted (odometry of step {k})"));
                    }
                    if !use_sim_time {
                        now_s = wall_start.elapsed().as_secs_f64();
                    }
                    let p = m.pose.pose.position;
                    if let Some((field, v)) = [("x", p.x), ("y", p.y), ("z", p.z)].iter().find(|(_, v)| !v.is_finite()) {
                        shell.reject(&format!("odometry: `pose.pose.position.{field}` = {v} is not finite"));
                        continue;
                    }
                    let Some(yaw) = yaw_of(&m.pose.pose.orientation) else {
                        shell.reject("odometry: `pose.pose.orientation` is not a rotation");
                        continue;
                    };
                    // REP 156: a pose in `*_ned` is FRD in NED; goals are in ENU (REP 103).
                    let (p, yaw) = if m.header.frame_id.ends_with("_ned") {
                        let [x, y, z] = crate::frames::world_position([p.x, p.y, p.z]);
                        (uvss_msgs::Point { x, y, z }, crate::frames::enu_yaw_of_heading(yaw))
                    } else {
                        (p, yaw)
                    };
                    if next_step == Some(k + 1) {
                        // The plant repeats step k: repeat the setpoints already sent.
                        for m in &sent {
                            let _ = setpoint_pub.publish(m.clone()).await;
                        }
                        continue;
                    }
                    let pose = PlanarPose { position: [p.x, p.y, p.z], yaw };
                    let first = next_step.is_none();
                    sent.clear();
                    for step in [k, k + 1] {
                        if step < k + 1 && !first {
                            continue;
                        }
                        let t = step as f64 / rate;
                        let (setpoint, event) = controller.step(t, &pose);
                        if event == SpatialEvent::Arrived {
                            shell.info(&format!("goal reached at ({:.3}, {:.3}, {:.3}), yaw {:.3}", p.x, p.y, p.z, yaw));
                        }
                        let m = TwistStamped { header: stamp::header(step, rate, "base_link"), twist: array_twist(&setpoint) };
                        let _ = setpoint_pub.publish(m.clone()).await;
                        sent.push(m);
                    }
                    next_step = Some(k + 1);
                }
                Err(e) => shell.reject(&format!("odometry: undecodable message: {e:?}")),
            },
        }
    }
    shell.info("shutting down");
    Ok(())
}
