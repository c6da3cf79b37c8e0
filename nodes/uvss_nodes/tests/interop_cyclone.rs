//! A real non-Rust ROS 2 peer: Cyclone DDS (the ROS 2 Tier-1 middleware) through its Python
//! binding commands the suite exactly as `ros2 topic pub /uuv/cmd_vel` does (repeated at 1 Hz),
//! decodes odometry, the surge tuning state and the internal `surge/control` from outside the
//! suite's process, sees the surge step within the paper's bounds, and finds all fourteen nodes
//! in `ros_discovery_info` (`tests/peer/interop_peer.py`). Composed (one container), realtime at
//! 1 kHz, light and heavy, and split (plant | controllers).

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use uvss_core::param_file::RunMode;
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_nodes::host::layout::Layout;
use uvss_nodes::launch::Thrusters;

/// The peer against the suite in `layout`, realtime at 1 kHz.
fn peer_commands_the_suite(vehicle: PaperVehicle, layout: Layout, c_range: [&str; 2]) {
    let suite = std::thread::spawn(move || {
        let set = paper(vehicle, DragLaw::Quadratic);
        let mut opts = common::options(
            &set,
            &format!("interop-{vehicle:?}-{layout:?}"),
            12.0,
            &[],
            Thrusters::Ideal,
        );
        opts.layout = layout;
        opts.run_mode = Some(RunMode::Realtime);
        common::run(&opts)
    });
    let out = common::python_peer(
        "interop_peer.py",
        &["--timeout", "90", "--c-range", c_range[0], c_range[1]],
    );
    let report = suite.join().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!("{stdout}");
    eprintln!("plant: {}", report.plant_stats.clone().unwrap_or_default());
    assert!(
        out.status.success(),
        "the Cyclone peer's checks failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(report.tuning[0].len() > 1000, "the suite ran");
}

#[test]
fn cyclone_peer_commands_the_composed_suite_light() {
    peer_commands_the_suite(PaperVehicle::Light, Layout::Composed, ["7", "9.5"]);
}

#[test]
fn cyclone_peer_commands_the_composed_suite_heavy() {
    peer_commands_the_suite(PaperVehicle::Heavy, Layout::Composed, ["4.5", "6.8"]);
}

/// Split, in realtime as the composed runs: the peer's commands come by the wall clock, and a
/// lockstep suite, many times faster than real time, would take them at a sim time that depends
/// on the machine's speed.
#[test]
fn cyclone_peer_commands_the_split_suite() {
    peer_commands_the_suite(PaperVehicle::Light, Layout::Split, ["7", "9.5"]);
}
