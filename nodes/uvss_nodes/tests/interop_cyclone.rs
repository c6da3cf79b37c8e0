//! A real non-Rust ROS 2 peer: Cyclone DDS (the ROS 2 Tier-1 middleware) through its Python
//! binding commands the suite exactly as `ros2 topic pub /uuv/cmd_vel` does, decodes odometry
//! and the surge tuning state, sees the surge step converge within the paper's bounds, and finds
//! all fourteen nodes in `ros_discovery_info` (`tests/peer/interop_peer.py`).

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_nodes::launch::Thrusters;

#[test]
fn cyclone_peer_commands_the_suite_and_decodes_it() {
    let suite = std::thread::spawn(|| {
        let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
        common::run_suite(&set, "interop", 12.0, &[], Thrusters::Ideal)
    });
    let out = common::python_peer("interop_peer.py", &["--timeout", "90"]);
    let report = suite.join().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!("{stdout}");
    assert!(
        out.status.success(),
        "the Cyclone peer's checks failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(report.tuning[0].len() > 1000, "the suite ran");
}
