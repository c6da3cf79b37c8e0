//! `spatial_attitude_controller`: passes `cmd_vel` (held) to `velocity_setpoint`, or drives the
//! vehicle to `goal_pose` with `uvss_core::control::spatial::SpatialController`. On the
//! odometry of step k it publishes the setpoint of step k+1 (and, the first time, of step k):
//! the velocity controllers have it before the plant's step k+1, so this loop is off the
//! per-step critical path; scheduled steps still apply at their exact step, and the outer loop
//! acts on a pose one step old. Where the control steps are faster than the odometry (an IMU
//! drives them), the setpoint of k+1 also goes for the steps until one and a half odometry
//! periods later, so that every step between two odometry messages has one.

use std::pin::pin;

use crate::node::shell::{best_effort_qos, shutdown_signal, Shell};
use crate::ros::node_util::{array_twist, twist_array};
use crate::ros::stamp;
use anyhow::Result;
use futures::StreamExt;
use uvss_core::control::spatial::{
    Goal, PlanarPose, SpatialController, SpatialEvent, SpatialParams,
};
use uvss_core::nalgebra::{Quaternion, UnitQuaternion};
use uvss_msgs::{Clock, DiagnosticStatus, Odometry, PoseStamped, Twist, TwistStamped};

/// The most control steps one odometry message's setpoint is held for.
const MAX_SPAN: u64 = 1000;

fn yaw_of(q: &uvss_msgs::Quaternion) -> Option<f64> {
    let v = [q.x, q.y, q.z, q.w];
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !norm.is_finite() || norm < 1e-9 {
        return None;
    }
    let uq = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
    Some(uq.euler_angles().2)
}

/// The spatial-attitude controller between its inputs and the setpoints it sends: the time it
/// goes by, the setpoints of the step last sent, and the odometry watchdog.
struct Loop {
    rate: f64,
    controller: SpatialController,
    use_sim_time: bool,
    wall_start: std::time::Instant,
    /// The sim time of `/clock`, or the wall time since the start without sim time, s.
    now_s: f64,
    next_step: Option<u64>,
    /// The step of the odometry before, and the control steps an odometry period spans as the
    /// suite says it: for the control steps between two odometry messages.
    last_odometry_step: Option<u64>,
    steps_per_odometry: u64,
    sent: Vec<TwistStamped>,
    /// Realtime watchdog on the odometry: a goal is aborted when it goes stale.
    odometry_age: crate::ros::node_util::Staleness,
    aborted: u64,
    stale_reported: bool,
}

impl Loop {
    fn update_params(&mut self, shell: &Shell, new: SpatialParams) {
        shell.replace_on_change(
            &mut self.controller,
            SpatialController::new(new),
            "parameters changed; the held command and any goal are cleared",
        );
    }

    fn on_cmd_vel(&mut self, shell: &Shell, m: Twist) {
        if !self.use_sim_time {
            self.now_s = self.wall_start.elapsed().as_secs_f64();
        }
        if let Err(e) = self.controller.command(twist_array(&m), self.now_s) {
            shell.reject(&format!("cmd_vel: {e}"));
        }
    }

    fn on_clock(&mut self, m: Clock) {
        if self.use_sim_time {
            self.now_s = m.clock.seconds();
        }
    }

    fn on_goal(&mut self, shell: &Shell, m: PoseStamped) {
        let p = m.pose.position;
        let goal = Goal {
            position: [p.x, p.y, p.z],
            yaw: yaw_of(&m.pose.orientation).unwrap_or(f64::NAN),
        };
        match self.controller.set_goal(goal) {
            Ok(()) => shell.info(&format!(
                "new goal: position ({}, {}, {}), yaw {:.3}",
                p.x, p.y, p.z, goal.yaw
            )),
            Err(e) => shell.reject(&format!("goal_pose: {e}")),
        }
    }

    fn on_watchdog(&mut self, shell: &Shell) {
        let stale = self.odometry_age.is_stale();
        if stale && self.controller.goal().is_some() {
            self.controller.abort_goal();
            self.aborted += 1;
            shell.warn(&format!(
                "odometry stale for {:?}: goal aborted (aborted goals: {})",
                self.odometry_age.timeout(),
                self.aborted
            ));
        }
        self.stale_reported = stale;
    }

    /// The node's `/diagnostics` status: stamp, level, message and values.
    fn status(
        &self,
    ) -> (
        uvss_msgs::Time,
        u8,
        &'static str,
        Vec<(&'static str, String)>,
    ) {
        let stamp = stamp::header(self.next_step.unwrap_or(0), self.rate, "").stamp;
        let driving = self.controller.goal().is_some();
        let (level, message) = if self.stale_reported {
            (DiagnosticStatus::ERROR, "odometry stale")
        } else if driving {
            (DiagnosticStatus::OK, "driving to a goal")
        } else {
            (DiagnosticStatus::OK, "holding cmd_vel")
        };
        let values = vec![
            ("goal_active", driving.to_string()),
            ("goals_aborted", self.aborted.to_string()),
        ];
        (stamp, level, message, values)
    }

    /// The odometry of step k: the setpoints to send, of step k+1 (and of k the first time),
    /// or those of k+1 again when the plant repeats step k.
    fn on_odometry(&mut self, shell: &Shell, m: Odometry) -> Vec<TwistStamped> {
        self.odometry_age.seen();
        let k = stamp::step_of(&m.header.stamp, self.rate);
        if self.next_step.is_some_and(|n| k + 100 < n) {
            // The plant restarted: its steps count from 0 again.
            self.next_step = None;
            self.last_odometry_step = None;
            shell.info(&format!("the plant restarted (odometry of step {k})"));
        }
        if !self.use_sim_time {
            self.now_s = self.wall_start.elapsed().as_secs_f64();
        }
        let Some(pose) = planar_pose(shell, &m) else {
            return Vec::new();
        };
        if self.next_step == Some(k + 1) {
            return self.sent.clone();
        }
        let first = self.next_step.is_none();
        let period = self
            .last_odometry_step
            .filter(|last| *last < k)
            .map_or(1, |last| k - last)
            .max(self.steps_per_odometry)
            .min(MAX_SPAN);
        self.last_odometry_step = Some(k);
        self.sent.clear();
        for step in [k, k + 1] {
            if step < k + 1 && !first {
                continue;
            }
            let t = step as f64 / self.rate;
            let (setpoint, event) = self.controller.step(t, &pose);
            if event == SpatialEvent::Arrived {
                let [x, y, z] = pose.position;
                let yaw = pose.yaw;
                shell.info(&format!(
                    "goal reached at ({x:.3}, {y:.3}, {z:.3}), yaw {yaw:.3}"
                ));
            }
            let span = if step == k { 1 } else { period + period / 2 };
            for held in step..step + span {
                self.sent.push(TwistStamped {
                    header: stamp::header(held, self.rate, "base_link"),
                    twist: array_twist(&setpoint),
                });
            }
        }
        self.next_step = Some(k + 1);
        self.sent.clone()
    }
}

/// The odometry's pose in ENU (REP 103); `None`, rejected, when it is not finite or not a
/// rotation. A pose in `*_ned` is FRD in NED (REP 156).
fn planar_pose(shell: &Shell, m: &Odometry) -> Option<PlanarPose> {
    let p = m.pose.pose.position;
    let position = [("x", p.x), ("y", p.y), ("z", p.z)];
    if let Some((field, v)) = position.iter().find(|(_, v)| !v.is_finite()) {
        shell.reject(&format!(
            "odometry: `pose.pose.position.{field}` = {v} is not finite"
        ));
        return None;
    }
    let Some(yaw) = yaw_of(&m.pose.pose.orientation) else {
        shell.reject("odometry: `pose.pose.orientation` is not a rotation");
        return None;
    };
    Some(if m.header.frame_id.ends_with("_ned") {
        PlanarPose {
            position: crate::ros::frames::world_position([p.x, p.y, p.z]),
            yaw: crate::ros::frames::enu_yaw_of_heading(yaw),
        }
    } else {
        PlanarPose {
            position: [p.x, p.y, p.z],
            yaw,
        }
    })
}

/// Run the node with its command line `args` (program name left out) until shut down.
pub async fn run(args: Vec<String>) -> Result<()> {
    let own = crate::ros::node_util::own_args(&args)?;
    let (mut shell, _, live) = Shell::start_with_params(
        "spatial_attitude_controller",
        args,
        &SpatialParams::default(),
        |p, name| p.validate(name).map(|_| ()),
    )?;
    let controller = SpatialController::new(live.initial.clone())?;
    let rate = shell.suite.control_rate_hz;

    let cmd_sub = shell.subscription::<Twist>("cmd_vel")?;
    let goal_sub = shell.subscription::<PoseStamped>("goal_pose")?;
    let odometry_sub = shell.subscription::<Odometry>("odometry")?;
    // Sim time: `/clock` (rosgraph_msgs/Clock, best-effort or reliable writers alike) dates the
    // commands whose hold may time out; without sim time the node uses the wall clock.
    let clock_sub = shell.subscription_with::<Clock>("/clock", best_effort_qos())?;
    let setpoint_pub = shell.publisher::<TwistStamped>("velocity_setpoint")?;
    shell.spawn_spinner()?;
    // `--wait-readers N`: the setpoint of step 0 must reach all N velocity controllers.
    let wait_readers = crate::ros::node_util::count_flag(&own, "--wait-readers")?;
    shell.wait_for_readers(&setpoint_pub, wait_readers).await;

    let mut cmds = pin!(cmd_sub.async_stream());
    let mut goals = pin!(goal_sub.async_stream());
    let mut odometry = pin!(odometry_sub.async_stream());
    let mut shutdown = pin!(shutdown_signal());
    let mut clock = pin!(clock_sub.async_stream());
    let odometry_age = crate::ros::node_util::Staleness::new(&shell.suite);
    let mut watchdog = odometry_age.timer();
    let mut node = Loop {
        rate,
        controller,
        use_sim_time: shell.suite.use_sim_time,
        wall_start: std::time::Instant::now(),
        now_s: 0.0,
        next_step: None,
        last_odometry_step: None,
        steps_per_odometry: shell.suite.steps_per_odometry(),
        sent: Vec::new(),
        odometry_age,
        aborted: 0,
        stale_reported: false,
    };
    let diagnostics = shell.diagnostics()?;
    diagnostics.wait_for_recorders(&shell).await;
    let mut diagnostics_tick = crate::node::shell::Diagnostics::interval();
    loop {
        if let Some(new) = live.take_update() {
            node.update_params(&shell, new);
        }
        tokio::select! {
            _ = &mut shutdown => break,
            Some(r) = cmds.next() => match r {
                Ok((m, _)) => node.on_cmd_vel(&shell, m),
                Err(e) => shell.reject(&format!("cmd_vel: undecodable message: {e:?}")),
            },
            Some(Ok((m, _))) = clock.next() => node.on_clock(m),
            Some(r) = goals.next() => match r {
                Ok((m, _)) => node.on_goal(&shell, m),
                Err(e) => shell.reject(&format!("goal_pose: undecodable message: {e:?}")),
            },
            _ = watchdog.tick(), if node.odometry_age.enabled() => node.on_watchdog(&shell),
            _ = diagnostics_tick.tick() => {
                let (stamp, level, message, values) = node.status();
                diagnostics.publish(&shell, stamp, level, message, &values).await;
            }
            Some(r) = odometry.next() => match r {
                Ok((m, _)) => {
                    for setpoint in node.on_odometry(&shell, m) {
                        let _ = setpoint_pub.publish(setpoint).await;
                    }
                }
                Err(e) => shell.reject(&format!("odometry: undecodable message: {e:?}")),
            },
        }
    }
    shell.info("shutting down");
    Ok(())
}
