//! DDS Security end to end (build with `--features security`): the suite runs on an encrypted,
//! authenticated domain; a participant without credentials reads nothing and its `cmd_vel` has
//! no effect; packets captured on loopback carry no plaintext payload.

#![cfg(feature = "security")]
#![allow(clippy::unwrap_used)]

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

use common::{options, python_peer, run};
use uvss_core::param_file::RunMode;
use uvss_core::presets::{paper, DragLaw, PaperVehicle, VehicleSet};
use uvss_nodes::launch::{LaunchOptions, Thrusters};

fn peer_script(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/peer")
        .join(name)
}

/// Start capturing loopback; returns once the capture runs.
fn sniff(markers: &[&str]) -> Child {
    let mut child = Command::new("python3")
        .arg(peer_script("sniff.py"))
        .args(markers)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert_eq!(line.trim(), "capturing");
    child
}

/// A realtime run: in lockstep the composed suite is done within a second of wall time, before
/// a secure participant outside it (the launcher's observer) holds its endpoints' keys, and what
/// leaves the container is only what that observer reads.
fn realtime(set: &VehicleSet, test: &str, duration_s: f64) -> LaunchOptions {
    let mut opts = options(set, test, duration_s, &["surge=-1@0.1"], Thrusters::Ideal);
    opts.run_mode = Some(RunMode::Realtime);
    opts
}

/// Stop the capture (its stdin closes) and read what it saw.
fn sniffed(mut child: Child) -> serde_json::Value {
    drop(child.stdin.take());
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    serde_json::from_slice(&out.stdout).unwrap()
}

// The test command runs it in the security build (`launch-scripts/check.sh`); by hand:
// `launch-scripts/netns.sh cargo test -p uvss_nodes --features security --test security`.
// RustDDS 0.15.1 loses what a secure writer sends between the match and the endpoints' key
// exchange (docs/faults.md, DDS Security), so the runs are realtime: the step's tuning states
// come after the keys.
#[test]
fn the_suite_runs_encrypted_and_keeps_out_a_participant_without_credentials() {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    // Control: without security the capture finds the frame id every message carries, and the
    // peer without credentials reads the odometry and commands the suite.
    let capture = sniff(&["base_link", "surge"]);
    let opts = realtime(&set, "sec-plain", 4.0);
    let suite = std::thread::spawn(move || run(&opts));
    let peer = python_peer("insecure_peer.py", &["3"]);
    let report = suite.join().unwrap();
    let plain = sniffed(capture);
    assert!(
        plain["found"]["base_link"].as_u64().unwrap() > 100,
        "{plain}"
    );
    let p: serde_json::Value = serde_json::from_slice(&peer.stdout).unwrap();
    assert!(p["odometry_received"].as_u64().unwrap() > 0, "{p}");
    assert!(
        report.tuning[0].iter().any(|s| s.setpoint == 0.5),
        "the peer's cmd_vel reached the suite"
    );

    let dir = std::env::temp_dir().join(format!("uvss-keystore-{}", std::process::id()));
    let made = Command::new("bash")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch-scripts/make-keystore.sh"))
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    std::env::set_var("ROS_SECURITY_ENABLE", "true");
    std::env::set_var("ROS_SECURITY_KEYSTORE", &dir);
    let capture = sniff(&["base_link", "surge"]);
    let opts = realtime(&set, "sec-on", 4.0);
    let suite = std::thread::spawn(move || run(&opts));
    // Alongside, a participant without credentials: it listens and commands +0.5 m/s.
    let peer = python_peer("insecure_peer.py", &["8"]);
    let report = suite.join().unwrap();
    let secured = sniffed(capture);
    std::env::remove_var("ROS_SECURITY_ENABLE");
    std::env::remove_var("ROS_SECURITY_KEYSTORE");

    // The suite works over encrypted DDS: the surge step is tracked and tuned.
    let last = report.tuning[0].last().unwrap();
    assert!(
        (last.velocity + 1.0).abs() < 0.02,
        "surge {}",
        last.velocity
    );
    assert!((7.5..9.5).contains(&last.c), "C {}", last.c);
    // The peer got no data and its commands had no effect.
    assert!(
        peer.status.success(),
        "{}",
        String::from_utf8_lossy(&peer.stderr)
    );
    let p: serde_json::Value = serde_json::from_slice(&peer.stdout).unwrap();
    assert_eq!(p["odometry_received"], 0, "{p}");
    assert!(p["cmd_sent"].as_u64().unwrap() > 100);
    assert!(report.tuning[0]
        .iter()
        .all(|s| s.setpoint == 0.0 || s.setpoint == -1.0));
    // Nothing readable on the wire.
    assert!(secured["bytes"].as_u64().unwrap() > 1_000_000, "{secured}");
    assert_eq!(secured["found"]["base_link"], 0, "{secured}");
    assert_eq!(secured["found"]["surge"], 0, "{secured}");
}
