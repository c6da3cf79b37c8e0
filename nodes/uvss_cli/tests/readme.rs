//! Every command in the README's code blocks runs as written: the quick ones here, on this
//! build's `uvss` in a scratch directory that sees the repository's `params/` and `bags/`; the
//! rest in the test that runs them, named below. A command the README gains without a line here
//! fails this test.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::path::{Path, PathBuf};
use std::process::Command;

/// Where each README command is run: `Here` by this test, or by the named test in the named
/// file (checked to exist), with what that test adds in its place.
enum Where {
    Here,
    In(&'static str, &'static str),
}

const COMMANDS: [(&str, Where); 10] = [
    (
        "cargo build --release && launch-scripts/netns.sh target/release/uvss demo",
        Where::In("nodes/uvss_cli/tests/bag.rs", "fn demo_records_every_message_and_its_analysis_meets_the_paper_bounds"),
    ),
    // The test command itself: this test is one of its tests.
    ("launch-scripts/check.sh", Where::In(".ci/run", "launch-scripts/check.sh")),
    ("target/release/uvss paper --out out/paper", Where::Here),
    (
        "target/release/uvss launch --mode realtime",
        Where::In("nodes/uvss_cli/tests/cli.rs", "fn launch_without_a_duration_runs_until_sigint_and_stops_cleanly"),
    ),
    // ros2 needs a ROS 2 install: a Cyclone DDS peer publishes and reads as ros2 does.
    (
        "ros2 topic pub /uuv/cmd_vel geometry_msgs/msg/Twist \"{linear: {x: 0.5}}\"",
        Where::In("tests/peer/interop_peer.py", "rt/uuv/cmd_vel"),
    ),
    (
        "ros2 topic echo /uuv/surge/tuning_state",
        Where::In("tests/peer/interop_peer.py", "rt/uuv/surge/tuning_state"),
    ),
    (
        "target/release/uvss params derive params/vehicles/bluerov2_heavy.yaml > bluerov2_params.yaml",
        Where::Here,
    ),
    // Against a BlueROV2 model whose odometry is on /model/bluerov2/odometry.
    (
        "target/release/uvss launch --vehicle external --params bluerov2_params.yaml --remap odometry:=/model/bluerov2/odometry",
        Where::In("nodes/uvss_cli/tests/external.rs", "\"--odometry-topic\", \"/model/bluerov2/odometry\""),
    ),
    (
        "ros2 topic pub /uuv/cmd_vel geometry_msgs/msg/Twist \"{linear: {x: 0.5}}\"",
        Where::In("tests/peer/interop_peer.py", "rt/uuv/cmd_vel"),
    ),
    ("target/release/uvss bag analyze bags/paper_light", Where::Here),
];

fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The README's code lines: indented four spaces after a blank line or another code line.
fn readme_commands() -> Vec<String> {
    let text = std::fs::read_to_string(repository().join("README.md")).unwrap();
    let mut out = Vec::new();
    let mut previous_blank_or_code = true;
    for line in text.lines() {
        let code = line.strip_prefix("    ").filter(|_| previous_blank_or_code);
        if let Some(c) = code {
            out.push(c.trim().to_string());
        }
        previous_blank_or_code = line.trim().is_empty() || code.is_some();
    }
    out
}

/// Run `command` as a shell would, `target/release/uvss` being this build's.
fn run_here(command: &str, dir: &Path) {
    let uvss = env!("CARGO_BIN_EXE_uvss");
    let line = command.replace("target/release/uvss", uvss);
    let out = Command::new("sh")
        .args(["-c", &line])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "`{command}`: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn every_readme_command_runs_as_written() {
    let commands = readme_commands();
    assert_eq!(
        commands,
        COMMANDS
            .iter()
            .map(|(c, _)| c.to_string())
            .collect::<Vec<_>>(),
        "the README's commands and this test's list differ"
    );
    let dir = std::env::temp_dir().join(format!("uvss-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for shared in ["params", "bags"] {
        std::os::unix::fs::symlink(repository().join(shared), dir.join(shared)).unwrap();
    }
    for (command, place) in &COMMANDS {
        match place {
            Where::Here => run_here(command, &dir),
            Where::In(file, marker) => {
                let text = std::fs::read_to_string(repository().join(file)).unwrap();
                assert!(
                    text.contains(marker),
                    "`{command}`: {file} has no `{marker}`"
                );
            }
        }
    }
    assert!(dir.join("out/paper").is_dir(), "uvss paper wrote out/paper");
    let derived = std::fs::read_to_string(dir.join("bluerov2_params.yaml")).unwrap();
    assert!(derived.contains("vehicle_interface:"), "{derived}");
}
