//! Bad input over DDS: a Cyclone peer (`tests/peer/hostile_peer.py`) sends NaN, Inf and
//! out-of-range commands and goals, and undecodable payloads on user-facing and internal
//! topics, while the suite runs a scheduled surge step. No node may crash (the launcher reports
//! any death), every rejection is warned about on `/rosout` naming the field, and nothing
//! non-finite reaches the controllers.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_core::sim::metrics::{split_steps, step_metrics};
use uvss_nodes::launch::Thrusters;

#[test]
fn hostile_input_is_rejected_reported_and_harmless() {
    let suite = std::thread::spawn(|| {
        let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
        common::run_suite(&set, "hostile", 6.0, &["surge=-1.0@0.0"], Thrusters::Ideal)
    });
    let peer = common::python_peer("hostile_peer.py", &["--seconds", "3"]);
    assert!(
        peer.status.success(),
        "{}",
        String::from_utf8_lossy(&peer.stderr)
    );
    // launch() fails if any node died.
    let report = suite.join().unwrap();

    let warned = |node: &str, text: &str| {
        report
            .rosout
            .iter()
            .any(|(n, level, msg)| n.contains(node) && *level >= 30 && msg.contains(text))
    };
    for (node, text) in [
        ("spatial_attitude_controller", "`linear.x` = NaN"),
        ("spatial_attitude_controller", "`linear.x` = inf"),
        ("spatial_attitude_controller", "`linear.y` = 1000000000"),
        ("spatial_attitude_controller", "`angular.z` = -inf"),
        ("spatial_attitude_controller", "`pose.position.x` = NaN"),
        ("spatial_attitude_controller", "`pose.orientation`"),
        ("spatial_attitude_controller", "cmd_vel: undecodable"),
        ("spatial_attitude_controller", "goal_pose: undecodable"),
        ("velocity_controller_surge", "feedback: undecodable"),
        ("thruster_controller_surge", "control: undecodable"),
        ("plant_simulator", "thruster_command: undecodable"),
    ] {
        assert!(
            warned(node, text),
            "no warning from {node} containing {text:?}"
        );
    }
    assert!(
        report
            .rosout
            .iter()
            .any(|(_, _, m)| m.contains("rejected inputs: ")),
        "rejections are counted"
    );
    // Nothing non-finite reached the surge controller, and its step is unharmed.
    let surge = &report.tuning[0];
    assert!(surge
        .iter()
        .all(|m| m.setpoint.is_finite() && m.u.is_finite() && m.velocity.is_finite()));
    let samples = report.samples(0);
    let m = step_metrics(split_steps(&samples)[0], 2.0).unwrap();
    assert!(
        m.overshoot < 0.01 && (7.0..=9.5).contains(&m.c_final),
        "{m:?}"
    );
}
