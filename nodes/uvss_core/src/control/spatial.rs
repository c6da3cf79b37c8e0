//! The spatial position/attitude loop above the six velocity controllers: it passes a commanded
//! body velocity through, or drives the vehicle to a goal pose with a saturated kinematic outer
//! loop that produces body-frame velocity setpoints.
//!
//! Frames are whatever the caller uses consistently; the ROS node feeds ENU positions, the ENU
//! yaw of the FLU body, and gets FLU setpoints.

use serde::{Deserialize, Serialize};

use crate::params::{Checker, ParamError};

/// Parameters of the spatial-attitude controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialParams {
    /// Proportional gain from position error to velocity, 1/s.
    pub position_gain: f64,
    /// Proportional gain from yaw error to yaw rate, 1/s.
    pub yaw_gain: f64,
    /// Saturation of the horizontal speed setpoint, m/s.
    pub max_speed: f64,
    /// Saturation of the vertical speed setpoint, m/s.
    pub max_vertical_speed: f64,
    /// Saturation of the yaw-rate setpoint, rad/s.
    pub max_yaw_rate: f64,
    /// The goal counts as reached within this distance, m …
    pub arrival_radius: f64,
    /// … and this yaw error, rad.
    pub arrival_yaw: f64,
    /// A held `cmd_vel` goes to zero after this long without a new one, s; 0 = hold forever.
    pub cmd_vel_timeout_s: f64,
    /// Largest |linear| component accepted in a command, m/s.
    pub max_linear_command: f64,
    /// Largest |angular| component accepted in a command, rad/s.
    pub max_angular_command: f64,
    /// Scheduled velocity steps, `dof=value@seconds` (e.g. `surge=-1.0@0.5`): each sets that
    /// DOF of the held command at exactly the control step of that time.
    pub schedule: Vec<String>,
}

impl Default for SpatialParams {
    fn default() -> Self {
        Self {
            position_gain: 0.5,
            yaw_gain: 1.0,
            max_speed: 0.5,
            max_vertical_speed: 0.3,
            max_yaw_rate: 0.3,
            arrival_radius: 0.1,
            arrival_yaw: 0.05,
            cmd_vel_timeout_s: 0.0,
            max_linear_command: 5.0,
            max_angular_command: 2.0,
            schedule: Vec::new(),
        }
    }
}

/// One parsed entry of [`SpatialParams::schedule`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduledStep {
    pub dof: usize,
    pub value: f64,
    pub at_s: f64,
}

/// Parse `dof=value@seconds`.
pub fn parse_step(text: &str) -> Result<ScheduledStep, String> {
    let (dof, rest) = text
        .split_once('=')
        .ok_or_else(|| format!("step `{text}`: expected dof=value@seconds"))?;
    let (value, at) = rest
        .split_once('@')
        .ok_or_else(|| format!("step `{text}`: expected dof=value@seconds"))?;
    let dof = crate::plant::DOF_NAMES
        .iter()
        .position(|d| *d == dof.trim())
        .ok_or_else(|| {
            format!(
                "step `{text}`: unknown DOF `{dof}` (one of {})",
                crate::plant::DOF_NAMES.join(", ")
            )
        })?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("step `{text}`: `{value}` is not a number"))?;
    let at_s: f64 = at
        .trim()
        .parse()
        .map_err(|_| format!("step `{text}`: `{at}` is not a time in seconds"))?;
    if !value.is_finite() || !at_s.is_finite() || at_s < 0.0 {
        return Err(format!(
            "step `{text}`: value and time must be finite, time >= 0"
        ));
    }
    Ok(ScheduledStep { dof, value, at_s })
}

impl SpatialParams {
    pub fn validate(&self, prefix: &str) -> Result<Vec<ScheduledStep>, ParamError> {
        let c = Checker::new(prefix);
        c.positive("position_gain", self.position_gain)?;
        c.positive("yaw_gain", self.yaw_gain)?;
        c.positive("max_speed", self.max_speed)?;
        c.positive("max_vertical_speed", self.max_vertical_speed)?;
        c.positive("max_yaw_rate", self.max_yaw_rate)?;
        c.positive("arrival_radius", self.arrival_radius)?;
        c.positive("arrival_yaw", self.arrival_yaw)?;
        c.non_negative("cmd_vel_timeout_s", self.cmd_vel_timeout_s)?;
        c.positive("max_linear_command", self.max_linear_command)?;
        c.positive("max_angular_command", self.max_angular_command)?;
        self.schedule
            .iter()
            .map(|s| {
                parse_step(s).map_err(|reason| ParamError::File {
                    source_name: c.name("schedule"),
                    reason,
                })
            })
            .collect()
    }
}

/// Why a command was refused; names the field.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejected {
    pub field: String,
    pub value: f64,
    pub reason: &'static str,
}

impl std::fmt::Display for Rejected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` = {} rejected: {}",
            self.field, self.value, self.reason
        )
    }
}

/// Where the vehicle is: position and heading in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarPose {
    pub position: [f64; 3],
    pub yaw: f64,
}

/// A goal pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub position: [f64; 3],
    pub yaw: f64,
}

/// What one step of the spatial loop produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpatialEvent {
    None,
    /// The goal was reached this step.
    Arrived,
}

/// The spatial-attitude controller. See the module docs.
#[derive(Debug, Clone)]
pub struct SpatialController {
    params: SpatialParams,
    schedule: Vec<ScheduledStep>,
    next_scheduled: usize,
    hold: [f64; 6],
    hold_since_s: f64,
    goal: Option<Goal>,
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let r = (a + std::f64::consts::PI).rem_euclid(two_pi);
    r - std::f64::consts::PI
}

/// Names of a twist's six components (linear xyz, angular xyz), for messages about them.
pub const TWIST_FIELDS: [&str; 6] = [
    "linear.x",
    "linear.y",
    "linear.z",
    "angular.x",
    "angular.y",
    "angular.z",
];

impl SpatialController {
    pub fn new(params: SpatialParams) -> Result<Self, ParamError> {
        let mut schedule = params.validate("")?;
        schedule.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        Ok(Self {
            params,
            schedule,
            next_scheduled: 0,
            hold: [0.0; 6],
            hold_since_s: 0.0,
            goal: None,
        })
    }

    pub fn goal(&self) -> Option<Goal> {
        self.goal
    }

    /// A commanded body velocity (linear xyz, angular xyz), held until the next; it cancels a
    /// goal. Non-finite or out-of-range components reject the whole command.
    pub fn command(&mut self, v: [f64; 6], t_s: f64) -> Result<(), Rejected> {
        for (i, x) in v.iter().enumerate() {
            let limit = if i < 3 {
                self.params.max_linear_command
            } else {
                self.params.max_angular_command
            };
            if !x.is_finite() {
                return Err(Rejected {
                    field: TWIST_FIELDS[i].into(),
                    value: *x,
                    reason: "not a finite number",
                });
            }
            if x.abs() > limit {
                return Err(Rejected {
                    field: TWIST_FIELDS[i].into(),
                    value: *x,
                    reason: "beyond the command limit",
                });
            }
        }
        self.hold = v;
        self.hold_since_s = t_s;
        self.goal = None;
        Ok(())
    }

    /// A goal pose; replaces the held command until reached or cancelled.
    pub fn set_goal(&mut self, goal: Goal) -> Result<(), Rejected> {
        let names = ["pose.position.x", "pose.position.y", "pose.position.z"];
        for (i, x) in goal.position.iter().enumerate() {
            if !x.is_finite() {
                return Err(Rejected {
                    field: names[i].into(),
                    value: *x,
                    reason: "not a finite number",
                });
            }
            if x.abs() > 1e6 {
                return Err(Rejected {
                    field: names[i].into(),
                    value: *x,
                    reason: "beyond 1000 km",
                });
            }
        }
        if !goal.yaw.is_finite() {
            return Err(Rejected {
                field: "pose.orientation".into(),
                value: goal.yaw,
                reason: "not a valid rotation",
            });
        }
        self.goal = Some(goal);
        Ok(())
    }

    /// Drop the goal (e.g. on stale odometry).
    pub fn abort_goal(&mut self) {
        self.goal = None;
        self.hold = [0.0; 6];
    }

    /// The body velocity setpoint at time `t_s` for the vehicle at `pose`.
    pub fn step(&mut self, t_s: f64, pose: &PlanarPose) -> ([f64; 6], SpatialEvent) {
        while let Some(s) = self.schedule.get(self.next_scheduled) {
            if s.at_s > t_s + 1e-12 {
                break;
            }
            self.hold[s.dof] = s.value;
            self.hold_since_s = t_s;
            self.goal = None;
            self.next_scheduled += 1;
        }
        let p = &self.params;
        if let Some(goal) = self.goal {
            let dx = goal.position[0] - pose.position[0];
            let dy = goal.position[1] - pose.position[1];
            let dz = goal.position[2] - pose.position[2];
            let dyaw = wrap_angle(goal.yaw - pose.yaw);
            let distance = (dx * dx + dy * dy + dz * dz).sqrt();
            if distance < p.arrival_radius && dyaw.abs() < p.arrival_yaw {
                self.goal = None;
                self.hold = [0.0; 6];
                return ([0.0; 6], SpatialEvent::Arrived);
            }
            // World error into the body frame, then a saturated proportional law.
            let (s, c) = pose.yaw.sin_cos();
            let (bx, by) = (c * dx + s * dy, -s * dx + c * dy);
            let mut vx = p.position_gain * bx;
            let mut vy = p.position_gain * by;
            let horizontal = (vx * vx + vy * vy).sqrt();
            if horizontal > p.max_speed {
                vx *= p.max_speed / horizontal;
                vy *= p.max_speed / horizontal;
            }
            let vz = (p.position_gain * dz).clamp(-p.max_vertical_speed, p.max_vertical_speed);
            let r = (p.yaw_gain * dyaw).clamp(-p.max_yaw_rate, p.max_yaw_rate);
            return ([vx, vy, vz, 0.0, 0.0, r], SpatialEvent::None);
        }
        if p.cmd_vel_timeout_s > 0.0 && t_s - self.hold_since_s > p.cmd_vel_timeout_s {
            self.hold = [0.0; 6];
        }
        (self.hold, SpatialEvent::None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_commands_and_applies_the_schedule_at_its_step() {
        let mut c = SpatialController::new(SpatialParams {
            schedule: vec!["surge=-1@0.5".into(), "yaw=0.3@1".into()],
            ..SpatialParams::default()
        })
        .unwrap();
        let pose = PlanarPose {
            position: [0.0; 3],
            yaw: 0.0,
        };
        assert_eq!(c.step(0.499, &pose).0, [0.0; 6]);
        assert_eq!(c.step(0.5, &pose).0[0], -1.0);
        assert_eq!(c.step(1.0, &pose).0, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.3]);
        c.command([0.2, 0.0, 0.0, 0.0, 0.0, 0.0], 1.1).unwrap();
        assert_eq!(c.step(2.0, &pose).0[0], 0.2);
    }

    #[test]
    fn rejects_bad_commands_naming_the_field() {
        let mut c = SpatialController::new(SpatialParams::default()).unwrap();
        let e = c
            .command([0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0], 0.0)
            .unwrap_err();
        assert_eq!(e.field, "linear.y");
        let e = c.command([0.0, 0.0, 0.0, 0.0, 0.0, 1e9], 0.0).unwrap_err();
        assert_eq!(e.field, "angular.z");
        let e = c
            .set_goal(Goal {
                position: [f64::INFINITY, 0.0, 0.0],
                yaw: 0.0,
            })
            .unwrap_err();
        assert_eq!(e.field, "pose.position.x");
        assert!(parse_step("sideways=1@0").unwrap_err().contains("sideways"));
    }

    #[test]
    fn drives_to_a_goal_saturated_and_reports_arrival() {
        let mut c = SpatialController::new(SpatialParams::default()).unwrap();
        c.set_goal(Goal {
            position: [10.0, 0.0, 0.0],
            yaw: 0.0,
        })
        .unwrap();
        // facing +y (yaw 90°), a goal along +x is to the right: negative body y
        let (v, _) = c.step(
            0.0,
            &PlanarPose {
                position: [0.0; 3],
                yaw: std::f64::consts::FRAC_PI_2,
            },
        );
        assert!(v[0].abs() < 1e-9 && (v[1] + 0.5).abs() < 1e-9, "{v:?}");
        assert!((v[5] + 0.3).abs() < 1e-12, "yaw rate saturated towards 0");
        let (v, e) = c.step(
            1.0,
            &PlanarPose {
                position: [9.95, 0.0, 0.0],
                yaw: 0.01,
            },
        );
        assert_eq!((v, e), ([0.0; 6], SpatialEvent::Arrived));
    }
}
