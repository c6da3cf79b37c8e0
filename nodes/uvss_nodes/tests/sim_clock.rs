//! A ros2-client node under `use_sim_time` takes its time from a simulator's
//! `rosgraph_msgs/Clock` on `/clock`, written by Cyclone DDS (ros2-client's first patch,
//! `vendor/ros2-client/PATCHED.md`). Unpatched, its spinner read `/clock` as
//! `builtin_interfaces/Time`, which a DDS that matches type names (RustDDS's eighth patch, Cyclone
//! DDS, Fast DDS) never matches with the simulator's writer: the node's time stayed at zero. A
//! node without `use_sim_time` does not read `/clock` at all.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ros2_client::{Context, NodeName, NodeOptions, ParameterValue};

#[test]
fn a_cyclone_simulators_clock_drives_a_ros2_client_nodes_sim_time() {
    let context = Context::from_domain_participant(common::loopback_participant()).unwrap();
    let node = |name: &str, sim_time: bool| {
        let mut options = NodeOptions::new();
        if sim_time {
            options = options.declare_parameter("use_sim_time", ParameterValue::Boolean(true));
        }
        let mut node = context
            .new_node(NodeName::new("/", name).unwrap(), options)
            .unwrap();
        let spinner = node.spinner().unwrap();
        std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
        node
    };
    let simulated = node("sim_clock_simulated", true);
    let wall = node("sim_clock_wall", false);

    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/peer/clock_peer.py");
    let mut peer = Command::new("python3")
        .arg(script)
        .args(["100", "30"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // The peer's clock starts at 100 s; the node's time follows it once the spinner reads it.
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut last_ns = 0;
    while last_ns < 100_000_000_000 && Instant::now() < deadline {
        last_ns = simulated.time_now().to_nanos();
        std::thread::sleep(Duration::from_millis(10));
    }
    let wall_ns = wall.time_now().to_nanos();
    drop(peer.stdin.take());
    let mut out = String::new();
    peer.stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    peer.wait().unwrap();
    assert!(
        (100_000_000_000..130_000_000_000).contains(&last_ns),
        "the simulated node's time is {last_ns} ns; the peer: {out}"
    );
    // The other node keeps the wall clock (2026 and later), and only one spinner read /clock.
    assert!(
        wall_ns > 1_700_000_000_000_000_000,
        "wall node: {wall_ns} ns"
    );
    let report: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(report["most_readers"], 1, "{report}");
}
