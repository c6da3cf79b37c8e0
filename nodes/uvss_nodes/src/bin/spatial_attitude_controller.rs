//! `spatial_attitude_controller`: passes `cmd_vel` (held) to `velocity_setpoint`, or drives the
//! vehicle to `goal_pose` with `uvss_core::control::spatial::SpatialController`; one setpoint
//! per control step, stamped with the step of the odometry it answers.

use std::pin::pin;

use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::spatial::{Goal, PlanarPose, SpatialController, SpatialEvent, SpatialParams};
use uvss_core::nalgebra::{Quaternion, UnitQuaternion};
use uvss_msgs::{Odometry, PoseStamped, Twist, TwistStamped};
use uvss_nodes::node_util::{array_twist, twist_array};
use uvss_nodes::shell::{run_node, shutdown_signal, Shell};
use uvss_nodes::stamp;

fn yaw_of(q: &uvss_msgs::Quaternion) -> Option<f64> {
    let v = [q.x, q.y, q.z, q.w];
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !norm.is_finite() || norm < 1e-9 {
        return None;
    }
    let uq = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
    Some(uq.euler_angles().2)
}

async fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut shell, _) = Shell::start("spatial_attitude_controller", args)?;
    let params: SpatialParams = shell.params.typed(&shell.name, "", &SpatialParams::default())?;
    params.validate(&shell.name)?;
    let mut controller = SpatialController::new(params)?;
    let rate = shell.suite.control_rate_hz;

    let cmd_sub = shell.subscription::<Twist>("cmd_vel")?;
    let goal_sub = shell.subscription::<PoseStamped>("goal_pose")?;
    let odometry_sub = shell.subscription::<Odometry>("odometry")?;
    let setpoint_pub = shell.publisher::<TwistStamped>("velocity_setpoint")?;
    shell.spawn_spinner()?;

    let mut cmds = pin!(cmd_sub.async_stream());
    let mut goals = pin!(goal_sub.async_stream());
    let mut odometry = pin!(odometry_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let mut now_s = 0.0;
    let mut rejected: u64 = 0;
    let mut reject = |shell: &Shell, what: String| {
        rejected += 1;
        shell.warn(&format!("{what} (rejected inputs: {rejected})"));
    };
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = cmds.next() => match r {
                Ok((m, _)) => if let Err(e) = controller.command(twist_array(&m), now_s) {
                    reject(&shell, format!("cmd_vel: {e}"));
                },
                Err(e) => reject(&shell, format!("cmd_vel: undecodable message: {e:?}")),
            },
            Some(r) = goals.next() => match r {
                Ok((m, _)) => {
                    let p = m.pose.position;
                    let goal = Goal {
                        position: [p.x, p.y, p.z],
                        yaw: yaw_of(&m.pose.orientation).unwrap_or(f64::NAN),
                    };
                    match controller.set_goal(goal) {
                        Ok(()) => shell.info(&format!("new goal: position ({}, {}, {}), yaw {:.3}", p.x, p.y, p.z, goal.yaw)),
                        Err(e) => reject(&shell, format!("goal_pose: {e}")),
                    }
                }
                Err(e) => reject(&shell, format!("goal_pose: undecodable message: {e:?}")),
            },
            Some(r) = odometry.next() => match r {
                Ok((m, _)) => {
                    let k = stamp::step_of(&m.header.stamp, rate);
                    now_s = m.header.stamp.seconds();
                    let p = m.pose.pose.position;
                    let Some(yaw) = yaw_of(&m.pose.pose.orientation) else {
                        reject(&shell, "odometry: `pose.pose.orientation` is not a rotation".into());
                        continue;
                    };
                    let pose = PlanarPose { position: [p.x, p.y, p.z], yaw };
                    let (setpoint, event) = controller.step(now_s, &pose);
                    if event == SpatialEvent::Arrived {
                        shell.info(&format!("goal reached at ({:.3}, {:.3}, {:.3}), yaw {:.3}", p.x, p.y, p.z, yaw));
                    }
                    let _ = setpoint_pub
                        .async_publish(TwistStamped { header: stamp::header(k, rate, "base_link"), twist: array_twist(&setpoint) })
                        .await;
                }
                Err(e) => reject(&shell, format!("odometry: undecodable message: {e:?}")),
            },
        }
    }
    shell.info("shutting down");
    Ok(())
}

fn main() -> std::process::ExitCode {
    run_node(run())
}
