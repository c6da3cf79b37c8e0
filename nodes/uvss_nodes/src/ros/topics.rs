//! The suite's topics, one table: names (relative to the namespace unless absolute), types and
//! the QoS their publishers offer. The recorder records from it; docs/design.md documents it.

use uvss_bag::Qos;
use uvss_core::plant::DOF_NAMES;

/// One topic of the suite.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteTopic {
    /// `odometry`, `surge/tuning_state`, `/clock`.
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: &'static str,
    pub qos: Qos,
}

fn topic(name: &str, type_name: &'static str, qos: Qos) -> SuiteTopic {
    SuiteTopic {
        name: name.to_string(),
        type_name,
        qos,
    }
}

/// Every topic the suite publishes or consumes, user-facing and internal.
pub fn suite_topics() -> Vec<SuiteTopic> {
    let mut t = vec![
        topic("cmd_vel", "geometry_msgs/msg/Twist", Qos::DEFAULT),
        topic("goal_pose", "geometry_msgs/msg/PoseStamped", Qos::DEFAULT),
        topic(
            "velocity_setpoint",
            "geometry_msgs/msg/TwistStamped",
            Qos::DEFAULT,
        ),
        topic("odometry", "nav_msgs/msg/Odometry", Qos::DEFAULT),
    ];
    for dof in DOF_NAMES {
        t.push(topic(
            &format!("{dof}/tuning_state"),
            "uvss_msgs/msg/TuningState",
            Qos::DEFAULT,
        ));
        t.push(topic(
            &format!("{dof}/thruster_state"),
            "uvss_msgs/msg/ThrusterState",
            Qos::DEFAULT,
        ));
        t.push(topic(
            &format!("{dof}/feedback"),
            "uvss_msgs/msg/DofFeedback",
            Qos::BEST_EFFORT,
        ));
        t.push(topic(
            &format!("{dof}/control"),
            "uvss_msgs/msg/ControlSignal",
            Qos::BEST_EFFORT,
        ));
        t.push(topic(
            &format!("{dof}/thruster_command"),
            "uvss_msgs/msg/ThrusterCommand",
            Qos::BEST_EFFORT,
        ));
    }
    t.push(topic("/clock", "rosgraph_msgs/msg/Clock", Qos::DEFAULT));
    t.push(topic("/tf", "tf2_msgs/msg/TFMessage", Qos::DEFAULT));
    t.push(topic(
        "/diagnostics",
        "diagnostic_msgs/msg/DiagnosticArray",
        Qos::DEFAULT,
    ));
    t
}

/// `/rosout`, recorded only when asked for by name or pattern. Its writers are reliable,
/// transient-local keep-last 1000 in rclcpp; a volatile reader matches them.
pub fn rosout() -> SuiteTopic {
    topic("/rosout", "rcl_interfaces/msg/Log", Qos::DEFAULT)
}

/// The `ros2msg` schema of `pkg/msg/Type`, if uvss knows the type.
pub fn schema(type_name: &str) -> Option<String> {
    uvss_msgs::ros2msg_schema(&type_name.replacen("/msg/", "/", 1))
}
