//! The launcher reports a node that dies and shuts the rest of the suite down.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use std::time::{Duration, Instant};

use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_nodes::launch::{launch, Thrusters};

#[test]
fn a_dead_child_is_reported_and_the_suite_stopped() {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let mut opts = common::options(&set, "death", 60.0, &["surge=-1@0"], Thrusters::Ideal);
    // One node killed: each node in its own process.
    opts.layout = uvss_nodes::host::layout::Layout::Isolated;
    let params = opts.params[0].display().to_string();
    let plant_log = opts.log_dir.clone().unwrap().join("plant_simulator.log");
    let suite = std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(launch(&opts))
    });
    // Once the plant steps, kill the surge thruster controller of this test's suite.
    let start = Instant::now();
    while !std::fs::read_to_string(&plant_log)
        .unwrap_or_default()
        .contains("starting")
    {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the suite did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let killed = std::process::Command::new("pkill")
        .args([
            "-KILL",
            "-f",
            &format!("thruster_controller --dof surge --ros-args --params-file {params}"),
        ])
        .status()
        .unwrap();
    assert!(killed.success(), "no thruster controller to kill");
    let err = suite.join().unwrap().unwrap_err().to_string();
    assert!(err.contains("thruster_controller_surge died"), "{err}");
    assert!(
        start.elapsed() < Duration::from_secs(50),
        "the launcher stopped the suite promptly"
    );
    let left = std::process::Command::new("pgrep")
        .args(["-f", &params])
        .output()
        .unwrap();
    assert!(
        left.stdout.is_empty(),
        "children left running: {}",
        String::from_utf8_lossy(&left.stdout)
    );
}

#[test]
fn a_recorder_that_cannot_start_fails_a_composed_launch_at_once() {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let mut opts = common::options(&set, "bag-exists", 60.0, &["surge=-1@0"], Thrusters::Ideal);
    // A bag is never written over: the recorder fails at its start, and every publisher of the
    // container was waiting for it to listen (the container then waited for them for good).
    let dir = opts.log_dir.clone().unwrap().parent().unwrap().join("bag");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("keep.txt"), "x").unwrap();
    opts.record = Some(dir.clone());
    let log = opts.log_dir.clone().unwrap().join("container.log");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let _ = tx.send(rt.block_on(launch(&opts)).map(|_| ()));
    });
    let result = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the launch hung after its recorder failed");
    let err = format!("{:#}", result.unwrap_err());
    assert!(err.contains("container died"), "{err}");
    let log = std::fs::read_to_string(&log).unwrap();
    assert!(
        log.contains("component recorder") && log.contains("already exists and is not empty"),
        "{log}"
    );
}
