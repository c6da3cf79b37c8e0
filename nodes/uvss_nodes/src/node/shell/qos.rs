//! The QoS profiles of the suite's topics.

use super::*;

/// What `ros2 topic pub` and `ros2 topic echo` use: reliable, volatile, keep-last 10.
pub fn reliable_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// What a node's reliable subscriptions request: reliable and volatile, matching every ROS 2
/// publisher that `ros2 topic pub` or a driver makes, and a history deep enough that a burst
/// (a flood of bad commands, a backlog after a stall) is taken whole, each message checked and
/// counted, instead of overwritten unseen in the reader's keep-last 10.
pub fn reader_qos() -> QosProfile {
    reliable_qos().history(History::KeepLast {
        depth: READER_DEPTH,
    })
}

/// Messages a node's reliable reader keeps until taken.
pub const READER_DEPTH: usize = 5000;

/// The QoS of the suite's internal per-step topics (acceleration, thruster telemetry, control
/// signals, thruster commands): best-effort, keep-last 10. On loopback nothing is lost but to
/// overload, and lockstep covers a loss with its timeout; reliability would double the packets
/// per step (data plus acknowledgements) on the suite's critical path.
pub fn internal_qos() -> QosProfile {
    best_effort_qos()
}

/// Best-effort keep-last 10: a reader with it matches best-effort and reliable writers alike
/// (simulators and `ros2 bag play` publish `/clock` either way).
pub fn best_effort_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .history(History::KeepLast { depth: 10 })
}
