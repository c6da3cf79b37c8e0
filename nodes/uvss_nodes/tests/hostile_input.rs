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
        let mut opts = common::options(&set, "hostile", 6.0, &["surge=-1.0@0.0"], Thrusters::Ideal);
        // In real time: a lockstep suite runs its 6 s of sim time in a fraction of a second
        // and could end before the peer's 3 s of junk reached every node (a run saw no
        // undecodable thruster command at the plant).
        opts.run_mode = Some(uvss_core::param_file::RunMode::Realtime);
        common::run(&opts)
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
    // Rejections are counted: every rejection warning carries the node's count so far, which
    // includes the rejection warned about, so a node's k-th warning says at least k and the
    // counts only grow.
    for node in [
        "spatial_attitude_controller",
        "velocity_controller_surge",
        "thruster_controller_surge",
        "plant_simulator",
    ] {
        let counts: Vec<u64> = report
            .rosout
            .iter()
            .filter(|(n, _, _)| n.ends_with(node))
            .filter_map(|(_, _, m)| {
                m.rsplit_once("(rejected inputs: ")?
                    .1
                    .strip_suffix(')')?
                    .parse()
                    .ok()
            })
            .collect();
        assert!(!counts.is_empty(), "{node}: no counted rejection");
        for (k, n) in counts.iter().enumerate() {
            assert!(*n > k as u64, "{node}: warning {} says {n} rejected", k + 1);
        }
        assert!(counts.windows(2).all(|w| w[0] < w[1]), "{node}: {counts:?}");
    }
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
    // In real time, as the hostile test above: a lockstep suite could end while the burst was
    // still in its readers (under load a node counted 2584 of 7144).
    opts.run_mode = Some(uvss_core::param_file::RunMode::Realtime);
    let started = std::time::Instant::now();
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
    let peer_done = started.elapsed();
    let sent: std::collections::BTreeMap<String, u64> =
        serde_json::from_slice(&peer.stdout).unwrap();
    assert_eq!(sent.values().sum::<u64>(), 10_000);
    let report = suite.join().unwrap();
    let wall = started.elapsed();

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
        let topic = format!("/uuv/{dof}/thruster_command");
        // The peer's undecodable samples are in the bag as received: counted and skipped, each
        // other message checked.
        let (commands, undecodable) = b.decoded_lenient(&topic).unwrap();
        let own = report.published.get(&topic).copied().unwrap_or(0);
        assert!(
            commands.len() as u64 == own && own > 0,
            "{topic}: {} decoded of the suite's {own} ({undecodable} undecodable)",
            commands.len()
        );
        for (_, v) in &commands {
            let c = v.get("command").and_then(|c| c.as_f64());
            assert!(c.is_some_and(f64::is_finite), "{topic}: command {c:?}");
        }
    }
    // Every bad message sent to a node is counted, exactly. Why nothing can be missing: the
    // peer starts once every reader has matched (a volatile write before that is lost); its
    // reliable keep-all writers resend what is lost and return from `wait_for_acks` only when
    // every sample is in the readers' histories, which keep 5,000 (more than the burst on any
    // topic); the best-effort bursts (about one sample per ms per topic) stay far below
    // loopback's socket buffers; and the nodes, stepping every millisecond in real time, take
    // all that is in their readers, which the check below shows happened before they stopped.
    let to = |t: &str| sent.get(&format!("rt/uuv/{t}")).copied().unwrap_or(0);
    let rejected = |node: &str| last_diagnostic(&report, node, "rejected_inputs");
    assert!(
        peer_done + std::time::Duration::from_secs(1) < wall,
        "the burst ended at {peer_done:?}, too near the suite's end at {wall:?} for every \
         sample to have been taken"
    );
    let counted = |node: &str, topics: &[&str]| {
        let sent: u64 = topics.iter().map(|t| to(t)).sum();
        assert_eq!(
            rejected(node),
            sent,
            "{node}: counted of the {sent} sent on {topics:?}"
        );
    };
    counted(
        "spatial_attitude_controller",
        &["cmd_vel", "goal_pose", "odometry"],
    );
    for dof in ["sway", "heave", "roll", "pitch", "yaw"] {
        counted(
            &format!("velocity_controller_{dof}"),
            &["velocity_setpoint"],
        );
    }
    counted(
        "velocity_controller_surge",
        &["velocity_setpoint", "surge/feedback"],
    );
    counted(
        "thruster_controller_surge",
        &["surge/control", "surge/feedback"],
    );
    counted("plant_simulator", &["surge/thruster_command"]);
    // A flood of one kind is warned about once a second, not once a message.
    let mut warnings: std::collections::BTreeMap<(String, String), u64> = Default::default();
    for (node, level, msg) in &report.rosout {
        if let (true, Some(kind)) = (*level >= 30, msg.split(" (rejected inputs").next()) {
            *warnings
                .entry((node.clone(), kind.to_string()))
                .or_insert(0) += 1;
        }
    }
    let most = 2 + wall.as_secs();
    for ((node, kind), n) in &warnings {
        assert!(
            *n <= most,
            "{node} warned {n} times in {wall:?} of `{kind}`"
        );
    }
    // The run's bag is complete: every topic the suite published (but `/rosout`, recorded only
    // when asked for) is in it, and each holds all the suite sent (its recorder takes the
    // container's topics in-process) and all the peer sent, by the reasoning above.
    let in_bag: std::collections::BTreeMap<String, u64> = b
        .topics()
        .unwrap()
        .into_iter()
        .map(|t| (t.name, t.count))
        .collect();
    let published = report
        .published
        .iter()
        .filter(|(n, c)| **c > 0 && *n != "/rosout");
    for name in published.map(|(n, _)| n).chain(in_bag.keys()) {
        let own = report.published.get(name).copied().unwrap_or(0);
        let peer = to(name.trim_start_matches("/uuv/"));
        let recorded = in_bag.get(name).copied().unwrap_or(0);
        assert_eq!(recorded, own + peer, "{name}: recorded of {own} + {peer}");
    }
}
