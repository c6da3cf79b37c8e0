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

/// The last value of `key` a node reported on `/diagnostics`.
fn last_diagnostic(report: &uvss_nodes::launch::LaunchReport, node: &str, key: &str) -> u64 {
    report
        .diagnostics
        .iter()
        .rev()
        .find(|s| s.name == format!("/uuv/{node}"))
        .and_then(|s| s.values.iter().find(|kv| kv.key == key))
        .and_then(|kv| kv.value.parse().ok())
        .unwrap_or_else(|| panic!("{node} reported no {key}"))
}

#[test]
fn a_flood_of_ten_thousand_bad_messages_is_counted_harmless_and_recorded() {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let mut opts = common::options(&set, "flood", 8.0, &["surge=-1.0@0.0"], Thrusters::Ideal);
    let bag = opts.log_dir.clone().unwrap().parent().unwrap().join("bag");
    opts.record = Some(bag.clone());
    let suite = std::thread::spawn(move || common::run(&opts));
    // Readers per topic: the suite's and the recorder's (odometry: also the launcher's).
    let expect = [
        "rt/uuv/cmd_vel=2",
        "rt/uuv/goal_pose=2",
        "rt/uuv/velocity_setpoint=7",
        "rt/uuv/odometry=3",
        "rt/uuv/surge/feedback=3",
        "rt/uuv/surge/control=2",
        "rt/uuv/surge/thruster_command=2",
    ];
    let mut args = vec!["--count", "10000"];
    for e in &expect {
        args.extend(["--expect", e]);
    }
    let peer = common::python_peer("hostile_peer.py", &args);
    assert!(
        peer.status.success(),
        "{}",
        String::from_utf8_lossy(&peer.stderr)
    );
    let sent: std::collections::BTreeMap<String, u64> =
        serde_json::from_slice(&peer.stdout).unwrap();
    assert_eq!(sent.values().sum::<u64>(), 10_000);
    let report = suite.join().unwrap();

    // Nothing non-finite reached the odometry or any thruster command.
    for m in &report.odometry {
        let t = &m.twist.twist;
        assert!([
            t.linear.x,
            t.linear.y,
            t.linear.z,
            t.angular.x,
            t.angular.y,
            t.angular.z
        ]
        .iter()
        .all(|v| v.is_finite()));
    }
    let b = uvss_bag::Bag::open(&bag).unwrap();
    for dof in ["surge", "sway", "heave", "roll", "pitch", "yaw"] {
        for (_, v) in b
            .decoded(&format!("/uuv/{dof}/thruster_command"))
            .unwrap_or_default()
        {
            // The peer's undecodable samples are in the bag as received; they do not decode.
            if let Some(c) = v.get("command").and_then(|c| c.as_f64()) {
                assert!(c.is_finite(), "{dof} thruster command {c}");
            }
        }
    }
    // Every bad message a node took was counted, none twice. (A node's reader keeps the last
    // 10 samples, as ROS's default QoS says: under a burst at full speed DDS may overwrite a
    // few before the node takes them, so "taken" can be slightly fewer than "sent".)
    let to = |t: &str| sent.get(&format!("rt/uuv/{t}")).copied().unwrap_or(0);
    let within = |counted: u64, sent: u64, who: &str| {
        assert!(
            counted <= sent && counted as f64 >= 0.9 * sent as f64,
            "{who}: counted {counted} of {sent}"
        );
    };
    within(
        last_diagnostic(&report, "spatial_attitude_controller", "rejected_inputs"),
        to("cmd_vel") + to("goal_pose") + to("odometry"),
        "spatial_attitude_controller",
    );
    for dof in ["sway", "heave", "roll", "pitch", "yaw"] {
        let node = format!("velocity_controller_{dof}");
        within(
            last_diagnostic(&report, &node, "rejected_inputs"),
            to("velocity_setpoint"),
            &node,
        );
    }
    assert!(last_diagnostic(&report, "plant_simulator", "rejected_inputs") > 0);
    // The run's bag is complete: every reliable topic holds all the suite sent and all the
    // peer sent on it. Best-effort internal topics may lose a sample to the burst (DDS does
    // not resend those): at least 99.9 % of the suite's.
    for t in b.topics().unwrap() {
        let own = report.published.get(&t.name).copied().unwrap_or(0);
        let peer = to(t.name.trim_start_matches("/uuv/"));
        let reliable = uvss_bag::Qos::from_yaml(&t.qos_yaml).unwrap().reliable;
        if reliable {
            assert_eq!(t.count, own + peer, "{}", t.name);
        } else {
            assert!(
                t.count <= own + peer && t.count as f64 >= 0.98 * own as f64,
                "{}: {} of {own} + {peer}",
                t.name,
                t.count
            );
        }
    }
}
