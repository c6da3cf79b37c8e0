//! The suite's topics, one table: names (relative to the namespace unless absolute), types and
//! the QoS their publishers offer, and which node publishes or takes each. The recorder records
//! from it (the launcher names the topics of the nodes it started); docs/design.md documents it.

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

fn per_dof(dof: &str, leaf: &str, type_name: &'static str, qos: Qos) -> SuiteTopic {
    topic(&format!("{dof}/{leaf}"), type_name, qos)
}

const ODOMETRY: (&str, &str) = ("odometry", "nav_msgs/msg/Odometry");
const IMU: (&str, &str) = ("imu", "sensor_msgs/msg/Imu");
const CLOCK: (&str, &str) = ("/clock", "rosgraph_msgs/msg/Clock");
const DIAGNOSTICS: (&str, &str) = ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray");
const FLOAT64: &str = "std_msgs/msg/Float64";

fn reliable((name, type_name): (&str, &'static str)) -> SuiteTopic {
    topic(name, type_name, Qos::DEFAULT)
}

fn feedback(dof: &str) -> SuiteTopic {
    per_dof(
        dof,
        "feedback",
        "uvss_msgs/msg/DofFeedback",
        Qos::BEST_EFFORT,
    )
}

/// `thrusters/<name>/cmd_thrust`: one thruster's thrust from the allocator, N.
fn cmd_thrust(thruster: &str) -> SuiteTopic {
    topic(
        &format!("thrusters/{thruster}/cmd_thrust"),
        FLOAT64,
        Qos::DEFAULT,
    )
}

/// A node of the suite, as far as its topics go.
#[derive(Debug, Clone, Copy)]
pub enum SuiteNode<'a> {
    PlantSimulator,
    SpatialAttitudeController,
    VelocityController(&'a str),
    ThrusterController(&'a str),
    /// With the DOFs it controls.
    VehicleInterface(&'a [&'a str]),
    /// With the names of its thrusters.
    ThrusterAllocator(&'a [String]),
}

/// What `node` publishes, and what it takes from outside the suite (a user's `cmd_vel`, an
/// external vehicle's odometry, IMU and clock): the topics `ros2 bag record -a` sees of it.
pub fn node_topics(node: SuiteNode) -> Vec<SuiteTopic> {
    let mut t = match node {
        SuiteNode::PlantSimulator => {
            let mut t = vec![reliable(ODOMETRY), reliable(CLOCK)];
            t.extend(DOF_NAMES.iter().map(|d| feedback(d)));
            t.push(topic("/tf", "tf2_msgs/msg/TFMessage", Qos::DEFAULT));
            t
        }
        SuiteNode::SpatialAttitudeController => vec![
            topic("cmd_vel", "geometry_msgs/msg/Twist", Qos::DEFAULT),
            topic("goal_pose", "geometry_msgs/msg/PoseStamped", Qos::DEFAULT),
            topic(
                "velocity_setpoint",
                "geometry_msgs/msg/TwistStamped",
                Qos::DEFAULT,
            ),
        ],
        SuiteNode::VelocityController(d) => vec![
            per_dof(d, "tuning_state", "uvss_msgs/msg/TuningState", Qos::DEFAULT),
            per_dof(
                d,
                "control",
                "uvss_msgs/msg/ControlSignal",
                Qos::BEST_EFFORT,
            ),
        ],
        SuiteNode::ThrusterController(d) => vec![
            per_dof(
                d,
                "thruster_state",
                "uvss_msgs/msg/ThrusterState",
                Qos::DEFAULT,
            ),
            per_dof(
                d,
                "thruster_command",
                "uvss_msgs/msg/ThrusterCommand",
                Qos::BEST_EFFORT,
            ),
        ],
        SuiteNode::VehicleInterface(dofs) => {
            let mut t = vec![reliable(ODOMETRY), reliable(IMU), reliable(CLOCK)];
            t.extend(dofs.iter().map(|d| feedback(d)));
            t.push(topic(
                "wrench",
                "geometry_msgs/msg/WrenchStamped",
                Qos::DEFAULT,
            ));
            t
        }
        SuiteNode::ThrusterAllocator(thrusters) => {
            let mut t: Vec<SuiteTopic> = thrusters.iter().map(|n| cmd_thrust(n)).collect();
            t.push(topic(
                "thrusters/cmd_thrust_array",
                "std_msgs/msg/Float64MultiArray",
                Qos::DEFAULT,
            ));
            t.push(topic("thrusters/allocation_scale", FLOAT64, Qos::DEFAULT));
            t
        }
    };
    t.push(reliable(DIAGNOSTICS));
    t
}

/// The topics of `nodes`, each once, in the order the nodes give them.
pub fn topics_of(nodes: &[SuiteNode]) -> Vec<SuiteTopic> {
    let mut out: Vec<SuiteTopic> = Vec::new();
    for t in nodes.iter().flat_map(|n| node_topics(*n)) {
        if !out.iter().any(|o| o.name == t.name) {
            out.push(t);
        }
    }
    out
}

/// Every topic of the simulated suite with all six DOFs, and of an external vehicle's interface
/// (its allocator's per-thruster topics are [`thruster_topic`]'s): what a recorder started on its
/// own records by default.
pub fn suite_topics() -> Vec<SuiteTopic> {
    let mut nodes = vec![
        SuiteNode::SpatialAttitudeController,
        SuiteNode::PlantSimulator,
    ];
    for d in DOF_NAMES {
        nodes.push(SuiteNode::VelocityController(d));
        nodes.push(SuiteNode::ThrusterController(d));
    }
    nodes.push(SuiteNode::VehicleInterface(&[]));
    nodes.push(SuiteNode::ThrusterAllocator(&[]));
    topics_of(&nodes)
}

/// The allocator's topic of one thruster by its name, relative or absolute:
/// `thrusters/port/cmd_thrust`, `/uuv/thrusters/port/cmd_thrust`.
pub fn thruster_topic(name: &str) -> Option<SuiteTopic> {
    let (head, thruster) = name.strip_suffix("/cmd_thrust")?.rsplit_once('/')?;
    let under_thrusters = head == "thrusters" || head.ends_with("/thrusters");
    (under_thrusters && !thruster.is_empty()).then(|| SuiteTopic {
        name: name.to_string(),
        ..cmd_thrust(thruster)
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thrusters_topic_is_known_by_its_name_alone() {
        for name in [
            "thrusters/port/cmd_thrust",
            "/uuv/thrusters/port/cmd_thrust",
        ] {
            let t = thruster_topic(name).unwrap();
            assert_eq!((t.name.as_str(), t.type_name), (name, FLOAT64));
        }
        for name in [
            "thrusters//cmd_thrust",
            "/uuv/port/cmd_thrust",
            "thrusters/a/b",
        ] {
            assert_eq!(thruster_topic(name), None, "{name}");
        }
    }

    #[test]
    fn each_topic_of_the_suite_is_listed_once_with_one_type() {
        let all = suite_topics();
        for t in &all {
            assert_eq!(
                all.iter().filter(|o| o.name == t.name).count(),
                1,
                "{}",
                t.name
            );
            assert!(schema(t.type_name).is_some(), "{}: {}", t.name, t.type_name);
        }
        let names: Vec<&str> = all.iter().map(|t| t.name.as_str()).collect();
        for n in [
            "wrench",
            "imu",
            "/tf",
            "yaw/thruster_command",
            "thrusters/allocation_scale",
        ] {
            assert!(names.contains(&n), "{n} in {names:?}");
        }
    }
}
