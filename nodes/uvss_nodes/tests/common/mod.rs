//! Helpers of the system tests: they start real node processes over DDS. The whole test run is
//! inside a loopback-only network namespace (`launch-scripts/check.sh`), so no test traffic
//! leaves the machine; the children are told `ROS_LOCALHOST_ONLY=1` as well.

#![allow(dead_code, clippy::unwrap_used)]

use std::path::PathBuf;

use uvss_core::param_file::render_vehicle_set;
use uvss_core::presets::VehicleSet;
use uvss_nodes::launch::{launch, LaunchOptions, LaunchReport, Thrusters};

/// Directory of the node binaries cargo built for these tests.
pub fn bin_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_plant_simulator"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A parameter file of `set` in a fresh temporary directory (kept for the logs).
pub fn params_file(set: &VehicleSet, test: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("uvss-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("params.yaml");
    std::fs::write(&file, render_vehicle_set(set).unwrap()).unwrap();
    (file, dir)
}

/// Options for a lockstep run of `set` with the given steps and thrusters.
pub fn options(
    set: &VehicleSet,
    test: &str,
    duration_s: f64,
    steps: &[&str],
    thrusters: Thrusters,
) -> LaunchOptions {
    std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    let (file, dir) = params_file(set, test);
    LaunchOptions {
        bin_dir: bin_dir(),
        params: vec![file],
        run_mode: Some(uvss_core::param_file::RunMode::Lockstep),
        duration_s,
        layout: Default::default(),
        vehicle: Default::default(),
        remaps: vec![],
        observe: true,
        progress: false,
        steps: steps.iter().map(|s| s.to_string()).collect(),
        thrusters: Some(thrusters),
        log_dir: Some(dir.join("logs")),
        extra_params: vec![],
        namespace: None,
        goal: None,
        cmd_vel: vec![],
        record: None,
        record_args: vec![],
        respawn: false,
        faults: vec![],
    }
}

/// Run the suite with `opts` to the end.
pub fn run(opts: &LaunchOptions) -> LaunchReport {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(launch(opts)).unwrap()
}

/// Launch the suite in lockstep with the given steps and thrusters.
pub fn run_suite(
    set: &VehicleSet,
    test: &str,
    duration_s: f64,
    steps: &[&str],
    thrusters: Thrusters,
) -> LaunchReport {
    run(&options(set, test, duration_s, steps, thrusters))
}

/// Run a Cyclone DDS peer script of `tests/peer/` with `args` and wait for it.
pub fn python_peer(script: &str, args: &[&str]) -> std::process::Output {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/peer")
        .join(script);
    std::process::Command::new("python3")
        .arg(path)
        .args(args)
        .output()
        .unwrap()
}

/// A DDS participant on domain 0 restricted to loopback, for tests of RustDDS itself.
pub fn loopback_participant() -> rustdds::DomainParticipant {
    rustdds::DomainParticipantBuilder::new(0)
        .with_only_networks([std::net::Ipv4Addr::LOCALHOST])
        .build()
        .unwrap()
}

/// Reliable, volatile, keep-last `depth`: a ROS 2 service topic's QoS and the default one.
pub fn reliable_volatile_qos(depth: i32) -> rustdds::QosPolicies {
    use rustdds::policy::{Durability, History, Reliability};
    rustdds::QosPolicyBuilder::new()
        .reliability(Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_millis(100),
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
        .build()
}

/// Where [`note`] writes: the test command prints it after the tests, where CI shows it (a
/// passing test's own output is captured and dropped).
pub fn notes_file() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("test-notes.log")
}

/// A line for the test command's summary: a retried run, say.
pub fn note(line: &str) {
    use std::io::Write;
    eprintln!("{line}");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(notes_file());
    if let Ok(mut f) = file {
        let _ = writeln!(f, "{line}");
    }
}
