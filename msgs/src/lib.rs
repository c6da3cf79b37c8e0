//! The message types of uvss, field for field in `.msg` order so that their plain CDR is what a
//! ROS 2 peer sends: the standard ROS 2 messages the suite uses and its own (`msg/*.msg`, the
//! source of truth of the ROS 2 interface package `uvss_msgs`).
//!
//! Every type has `TYPE` (`pkg/msg/Name`) and, for uvss's own, `DEFINITION` (the `.msg` text).

pub mod msgdef;

use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

/// A ROS 2 message type: its package and name.
pub trait RosMessage: Serialize + for<'de> Deserialize<'de> + Clone + Send + 'static {
    /// Package, e.g. `geometry_msgs`.
    const PACKAGE: &'static str;
    /// Type name, e.g. `Twist`.
    const NAME: &'static str;
}

macro_rules! ros_message {
    ($t:ty, $pkg:literal, $name:literal) => {
        impl RosMessage for $t {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
        }
    };
}

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds since the epoch of the clock.
    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds; negative times count as 0.
    pub fn nanos(&self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + u64::from(self.nanosec)
    }

    pub fn seconds(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// std_msgs/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}
ros_message!(Header, "std_msgs", "Header");

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/Point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/Quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// geometry_msgs/Twist.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}
ros_message!(Twist, "geometry_msgs", "Twist");

/// geometry_msgs/TwistStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistStamped {
    pub header: Header,
    pub twist: Twist,
}
ros_message!(TwistStamped, "geometry_msgs", "TwistStamped");

/// geometry_msgs/Pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// geometry_msgs/PoseStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}
ros_message!(PoseStamped, "geometry_msgs", "PoseStamped");

/// geometry_msgs/PoseWithCovariance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

/// geometry_msgs/TwistWithCovariance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

/// nav_msgs/Odometry: pose in `header.frame_id`, twist in `child_frame_id`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}
ros_message!(Odometry, "nav_msgs", "Odometry");

/// sensor_msgs/Imu (REP 145): `linear_acceleration` is specific force, as an accelerometer
/// reads it; `orientation_covariance[0]` = −1 means no orientation.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Imu {
    pub header: Header,
    pub orientation: Quaternion,
    pub orientation_covariance: [f64; 9],
    pub angular_velocity: Vector3,
    pub angular_velocity_covariance: [f64; 9],
    pub linear_acceleration: Vector3,
    pub linear_acceleration_covariance: [f64; 9],
}
ros_message!(Imu, "sensor_msgs", "Imu");

/// rosgraph_msgs/Clock.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}
ros_message!(Clock, "rosgraph_msgs", "Clock");

/// geometry_msgs/Wrench: force (N) and torque (N·m).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    pub force: Vector3,
    pub torque: Vector3,
}
ros_message!(Wrench, "geometry_msgs", "Wrench");

/// geometry_msgs/WrenchStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WrenchStamped {
    pub header: Header,
    pub wrench: Wrench,
}
ros_message!(WrenchStamped, "geometry_msgs", "WrenchStamped");

/// std_msgs/Float64.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64 {
    pub data: f64,
}
ros_message!(Float64, "std_msgs", "Float64");

/// std_msgs/MultiArrayDimension.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    pub label: String,
    pub size: u32,
    pub stride: u32,
}

/// std_msgs/MultiArrayLayout.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    pub dim: Vec<MultiArrayDimension>,
    pub data_offset: u32,
}

/// std_msgs/Float64MultiArray.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64MultiArray {
    pub layout: MultiArrayLayout,
    pub data: Vec<f64>,
}
ros_message!(Float64MultiArray, "std_msgs", "Float64MultiArray");

/// geometry_msgs/Transform.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// geometry_msgs/TransformStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// tf2_msgs/TFMessage.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}
ros_message!(TfMessage, "tf2_msgs", "TFMessage");

/// rcl_interfaces/Log: what nodes write to `/rosout`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Log {
    pub stamp: Time,
    /// 10 debug, 20 info, 30 warn, 40 error, 50 fatal.
    pub level: u8,
    pub name: String,
    pub msg: String,
    pub file: String,
    pub function: String,
    pub line: u32,
}
ros_message!(Log, "rcl_interfaces", "Log");

/// uvss_msgs/TuningState (see `msg/TuningState.msg`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TuningState {
    pub header: Header,
    pub dof: String,
    pub setpoint: f64,
    /// v as the law took it: measured, or its own estimate (v_d − e) at a step that measured none.
    pub velocity: f64,
    pub error: f64,
    pub error_rate: f64,
    pub s: f64,
    pub relay: i8,
    pub c: f64,
    pub mu: f64,
    pub mu_max: f64,
    pub t_hyperbolic: f64,
    pub t_other: f64,
    pub cycles: u32,
    pub tuning: bool,
    pub u: f64,
    pub thrust: f64,
}
ros_message!(TuningState, "uvss_msgs", "TuningState");

/// uvss_msgs/ThrusterState (see `msg/ThrusterState.msg`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ThrusterState {
    pub header: Header,
    pub dof: String,
    pub command: f64,
    pub thrust_reference: f64,
    pub thrust: f64,
    pub voltage: f64,
    pub rotor_speed: f64,
    pub adapting: bool,
    pub parameters: Vec<f64>,
}
ros_message!(ThrusterState, "uvss_msgs", "ThrusterState");

/// uvss_msgs/ControlSignal (internal).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ControlSignal {
    pub header: Header,
    pub step: u64,
    pub u: f64,
}
ros_message!(ControlSignal, "uvss_msgs", "ControlSignal");

/// uvss_msgs/ThrusterCommand (internal).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ThrusterCommand {
    pub header: Header,
    pub step: u64,
    pub command: f64,
    pub saturated: bool,
}
ros_message!(ThrusterCommand, "uvss_msgs", "ThrusterCommand");

/// uvss_msgs/DofFeedback (internal).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DofFeedback {
    pub header: Header,
    pub step: u64,
    pub velocity: f64,
    pub acceleration: f64,
    pub thrust: f64,
    pub rotor_speed: f64,
    pub velocity_measured: bool,
    pub acceleration_measured: bool,
    pub saturated: bool,
}
ros_message!(DofFeedback, "uvss_msgs", "DofFeedback");

/// diagnostic_msgs/KeyValue.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}
ros_message!(KeyValue, "diagnostic_msgs", "KeyValue");

/// diagnostic_msgs/DiagnosticStatus; `level` is one of the `LEVEL_*` constants.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    pub level: u8,
    pub name: String,
    pub message: String,
    pub hardware_id: String,
    pub values: Vec<KeyValue>,
}
ros_message!(DiagnosticStatus, "diagnostic_msgs", "DiagnosticStatus");

impl DiagnosticStatus {
    pub const OK: u8 = 0;
    pub const WARN: u8 = 1;
    pub const ERROR: u8 = 2;
    pub const STALE: u8 = 3;
}

/// diagnostic_msgs/DiagnosticArray.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    pub header: Header,
    pub status: Vec<DiagnosticStatus>,
}
ros_message!(DiagnosticArray, "diagnostic_msgs", "DiagnosticArray");

/// `.msg` texts of the standard ROS 2 messages the suite uses, by `pkg/Type` (their definitions
/// as ROS 2 Jazzy ships them), for self-describing recordings.
pub const STANDARD_DEFINITIONS: [(&str, &str); 27] = [
    (
        "geometry_msgs/Wrench",
        include_str!("../std/geometry_msgs__Wrench.msg"),
    ),
    (
        "geometry_msgs/WrenchStamped",
        include_str!("../std/geometry_msgs__WrenchStamped.msg"),
    ),
    (
        "std_msgs/Float64",
        include_str!("../std/std_msgs__Float64.msg"),
    ),
    (
        "std_msgs/MultiArrayDimension",
        include_str!("../std/std_msgs__MultiArrayDimension.msg"),
    ),
    (
        "std_msgs/MultiArrayLayout",
        include_str!("../std/std_msgs__MultiArrayLayout.msg"),
    ),
    (
        "std_msgs/Float64MultiArray",
        include_str!("../std/std_msgs__Float64MultiArray.msg"),
    ),
    (
        "diagnostic_msgs/DiagnosticArray",
        include_str!("../std/diagnostic_msgs__DiagnosticArray.msg"),
    ),
    (
        "diagnostic_msgs/DiagnosticStatus",
        include_str!("../std/diagnostic_msgs__DiagnosticStatus.msg"),
    ),
    (
        "diagnostic_msgs/KeyValue",
        include_str!("../std/diagnostic_msgs__KeyValue.msg"),
    ),
    (
        "builtin_interfaces/Time",
        include_str!("../std/builtin_interfaces__Time.msg"),
    ),
    (
        "std_msgs/Header",
        include_str!("../std/std_msgs__Header.msg"),
    ),
    (
        "geometry_msgs/Vector3",
        include_str!("../std/geometry_msgs__Vector3.msg"),
    ),
    (
        "geometry_msgs/Point",
        include_str!("../std/geometry_msgs__Point.msg"),
    ),
    (
        "geometry_msgs/Quaternion",
        include_str!("../std/geometry_msgs__Quaternion.msg"),
    ),
    (
        "geometry_msgs/Twist",
        include_str!("../std/geometry_msgs__Twist.msg"),
    ),
    (
        "geometry_msgs/TwistStamped",
        include_str!("../std/geometry_msgs__TwistStamped.msg"),
    ),
    (
        "geometry_msgs/Pose",
        include_str!("../std/geometry_msgs__Pose.msg"),
    ),
    (
        "geometry_msgs/PoseStamped",
        include_str!("../std/geometry_msgs__PoseStamped.msg"),
    ),
    (
        "geometry_msgs/PoseWithCovariance",
        include_str!("../std/geometry_msgs__PoseWithCovariance.msg"),
    ),
    (
        "geometry_msgs/TwistWithCovariance",
        include_str!("../std/geometry_msgs__TwistWithCovariance.msg"),
    ),
    (
        "geometry_msgs/Transform",
        include_str!("../std/geometry_msgs__Transform.msg"),
    ),
    (
        "geometry_msgs/TransformStamped",
        include_str!("../std/geometry_msgs__TransformStamped.msg"),
    ),
    (
        "nav_msgs/Odometry",
        include_str!("../std/nav_msgs__Odometry.msg"),
    ),
    (
        "rosgraph_msgs/Clock",
        include_str!("../std/rosgraph_msgs__Clock.msg"),
    ),
    (
        "sensor_msgs/Imu",
        include_str!("../std/sensor_msgs__Imu.msg"),
    ),
    (
        "tf2_msgs/TFMessage",
        include_str!("../std/tf2_msgs__TFMessage.msg"),
    ),
    (
        "rcl_interfaces/Log",
        include_str!("../std/rcl_interfaces__Log.msg"),
    ),
];

/// The `.msg` text of `pkg/Type`, standard or uvss's own.
pub fn definition(full_name: &str) -> Option<&'static str> {
    STANDARD_DEFINITIONS
        .iter()
        .find(|(n, _)| *n == full_name)
        .map(|(_, t)| *t)
        .or_else(|| {
            let name = full_name.strip_prefix("uvss_msgs/")?;
            DEFINITIONS
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, t)| *t)
        })
}

/// The `ros2msg` schema of `pkg/Type` as rosbag2 writes it into MCAP: its text, then for every
/// dependency (transitively, once each, in order of first use) a line of 80 `=`,
/// `MSG: pkg/Type` and that type's text. `None` if a type is unknown.
pub fn ros2msg_schema(full_name: &str) -> Option<String> {
    let mut out = definition(full_name)?.trim_end().to_string();
    let mut seen = vec![full_name.to_string()];
    let mut queue =
        msgdef::dependencies(full_name.split('/').next()?, definition(full_name)?).ok()?;
    while !queue.is_empty() {
        let dep = queue.remove(0);
        if seen.contains(&dep) {
            continue;
        }
        let text = definition(&dep)?;
        out.push('\n');
        out.push_str(&"=".repeat(80));
        out.push_str(&format!("\nMSG: {dep}\n"));
        out.push_str(text.trim_end());
        let package = dep.split('/').next()?.to_string();
        queue.extend(msgdef::dependencies(&package, text).ok()?);
        seen.push(dep);
    }
    out.push('\n');
    Some(out)
}

/// `.msg` texts of uvss's own messages, by type name.
pub const DEFINITIONS: [(&str, &str); 5] = [
    ("TuningState", include_str!("../msg/TuningState.msg")),
    ("ThrusterState", include_str!("../msg/ThrusterState.msg")),
    ("ControlSignal", include_str!("../msg/ControlSignal.msg")),
    (
        "ThrusterCommand",
        include_str!("../msg/ThrusterCommand.msg"),
    ),
    ("DofFeedback", include_str!("../msg/DofFeedback.msg")),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Field names of a `.msg` text, in order.
    fn fields(text: &str) -> Vec<&str> {
        text.lines()
            .map(|l| l.split('#').next().unwrap_or("").trim())
            .filter(|l| !l.is_empty())
            .map(|l| l.split_whitespace().nth(1).unwrap_or(""))
            .collect()
    }

    #[test]
    fn tuning_state_has_the_fixed_fields_in_order() {
        assert_eq!(
            fields(DEFINITIONS[0].1),
            [
                "header",
                "dof",
                "setpoint",
                "velocity",
                "error",
                "error_rate",
                "s",
                "relay",
                "c",
                "mu",
                "mu_max",
                "t_hyperbolic",
                "t_other",
                "cycles",
                "tuning",
                "u",
                "thrust"
            ]
        );
        assert_eq!(
            fields(DEFINITIONS[1].1),
            [
                "header",
                "dof",
                "command",
                "thrust_reference",
                "thrust",
                "voltage",
                "rotor_speed",
                "adapting",
                "parameters"
            ]
        );
    }

    #[test]
    fn the_interface_package_builds_every_message() {
        let cmake = include_str!("../CMakeLists.txt");
        for (name, _) in DEFINITIONS {
            assert!(
                cmake.contains(&format!("\"msg/{name}.msg\"")),
                "{name} missing from CMakeLists.txt"
            );
        }
    }

    #[test]
    fn schemas_carry_every_dependency_once() {
        let s = ros2msg_schema("nav_msgs/Odometry").unwrap();
        for dep in [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ] {
            assert_eq!(
                s.matches(&format!("\nMSG: {dep}\n")).count(),
                1,
                "{dep} in {s}"
            );
        }
        let separator = format!("\n{}\nMSG: ", "=".repeat(80));
        assert_eq!(s.matches(&separator).count(), 9);
        assert!(!s.contains('\r'));
        assert!(s.starts_with("std_msgs/Header header\n"));
        let t = ros2msg_schema("uvss_msgs/TuningState").unwrap();
        assert!(
            t.contains("\nMSG: std_msgs/Header\n")
                && t.contains("\nMSG: builtin_interfaces/Time\n")
        );
        assert_eq!(
            ros2msg_schema("rcl_interfaces/Log")
                .unwrap()
                .matches("MSG: ")
                .count(),
            1
        );
        assert!(ros2msg_schema("geometry_msgs/Accel").is_none());
    }

    #[test]
    fn every_type_has_a_schema() {
        let names = [
            Twist::NAME,
            TwistStamped::NAME,
            PoseStamped::NAME,
            Odometry::NAME,
            Clock::NAME,
            TfMessage::NAME,
            Log::NAME,
            DiagnosticArray::NAME,
            TuningState::NAME,
            ThrusterState::NAME,
        ];
        let pkgs = [
            Twist::PACKAGE,
            TwistStamped::PACKAGE,
            PoseStamped::PACKAGE,
            Odometry::PACKAGE,
            Clock::PACKAGE,
            TfMessage::PACKAGE,
            Log::PACKAGE,
            DiagnosticArray::PACKAGE,
            TuningState::PACKAGE,
            ThrusterState::PACKAGE,
        ];
        for (p, n) in pkgs.iter().zip(names) {
            assert!(ros2msg_schema(&format!("{p}/{n}")).is_some(), "{p}/{n}");
        }
        for (n, _) in DEFINITIONS {
            assert!(ros2msg_schema(&format!("uvss_msgs/{n}")).is_some(), "{n}");
        }
    }

    #[test]
    fn time_round_trips_nanoseconds() {
        let t = Time::from_nanos(3_000_000_123);
        assert_eq!(
            t,
            Time {
                sec: 3,
                nanosec: 123
            }
        );
        assert_eq!(t.nanos(), 3_000_000_123);
    }
}
