//! A ROS 2 user's `ros2 node list` (a Cyclone DDS peer reading `ros_discovery_info`,
//! `tests/peer/graph_peer.py`) lists all fourteen nodes within 5 s of the suite's start, whether
//! the peer started before the suite, with it, or after it was running, in every layout. A peer
//! that starts with the suite or after it joins the domain then, its Python interpreter loaded
//! beforehand: beside a starting suite, which keeps both cores busy (its nodes at real-time
//! priority), the interpreter's start alone took 3–7 s of the 5.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use std::io::{BufRead, Write};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use uvss_core::param_file::RunMode;
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_nodes::host::layout::Layout;
use uvss_nodes::launch::Thrusters;

#[derive(Debug, Clone, Copy)]
enum PeerStarts {
    Before,
    With,
    After,
}

fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

fn peer(args: &[&str]) -> std::process::Child {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/peer/graph_peer.py");
    std::process::Command::new("python3")
        .arg(path)
        .args(["--timeout", "60"])
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// Wait for the peer's first line (it is listening, or loaded and waiting to join).
fn first_line(p: &mut std::process::Child) {
    let mut first = String::new();
    std::io::BufReader::new(p.stdout.as_mut().unwrap())
        .read_line(&mut first)
        .unwrap();
}

/// The peer's JSON lines, to its end.
fn lines(child: std::process::Child) -> Vec<serde_json::Value> {
    let out = child.wait_with_output().unwrap();
    out.stdout
        .lines()
        .map(|l| serde_json::from_str(&l.unwrap()).unwrap())
        .collect()
}

fn listed_within_five_seconds(layout: Layout, starts: PeerStarts) {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let mut opts = common::options(
        &set,
        &format!("graph-{layout:?}"),
        8.0,
        &["surge=-1@0.5"],
        Thrusters::Ideal,
    );
    opts.layout = layout;
    opts.run_mode = Some(RunMode::Realtime);
    let logs = opts.log_dir.clone().unwrap();
    // Before: listening already. With and after: loaded, to join the domain when told.
    let mut p = peer(match starts {
        PeerStarts::Before => &[],
        PeerStarts::With | PeerStarts::After => &["--join-on-stdin"],
    });
    first_line(&mut p);
    let join = |p: &mut std::process::Child| writeln!(p.stdin.as_mut().unwrap(), "join").unwrap();
    let suite_started = now_s();
    let suite = std::thread::spawn(move || common::run(&opts));
    match starts {
        PeerStarts::Before => {}
        PeerStarts::With => join(&mut p),
        PeerStarts::After => {
            // Running: the plant has started stepping.
            let plant_log = |f: &str| std::fs::read_to_string(logs.join(f)).unwrap_or_default();
            while !["container.log", "plant_simulator.log"]
                .iter()
                .any(|f| plant_log(f).contains("starting"))
            {
                assert!(now_s() - suite_started < 60.0, "the suite did not start");
                std::thread::sleep(Duration::from_millis(20));
            }
            join(&mut p);
        }
    }
    let out = lines(p);
    suite.join().unwrap();
    let listed_at = out
        .iter()
        .find_map(|l| l["all_listed_at"].as_f64())
        .unwrap_or_else(|| panic!("not every node listed: {out:?}"));
    let after = listed_at - suite_started;
    // The Before peer's listening line was read before the start.
    let listening = out
        .iter()
        .find_map(|l| l["listening_at"].as_f64())
        .map_or("before it".to_string(), |t| {
            format!("{:.2} s", t - suite_started)
        });
    eprintln!(
        "{layout:?}, peer {starts:?}: all fourteen listed {after:.2} s after the start \
         (the peer listening from {listening})"
    );
    assert!(after <= 5.0, "listed {after:.2} s after the suite's start");
}

#[test]
fn a_peer_started_before_a_composed_suite_lists_every_node() {
    listed_within_five_seconds(Layout::Composed, PeerStarts::Before);
}

#[test]
fn a_peer_started_with_a_split_suite_lists_every_node() {
    listed_within_five_seconds(Layout::Split, PeerStarts::With);
}

#[test]
fn a_peer_started_after_an_isolated_suite_lists_every_node() {
    listed_within_five_seconds(Layout::Isolated, PeerStarts::After);
}

#[test]
fn a_peer_started_with_a_composed_suite_lists_every_node() {
    listed_within_five_seconds(Layout::Composed, PeerStarts::With);
}
