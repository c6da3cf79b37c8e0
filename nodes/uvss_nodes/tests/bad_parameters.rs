//! An invalid parameter, on the command line or in a parameter file, stops the node before it
//! runs, with exit code 2 and a message that names the parameter.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::process::Command;

fn refused(binary: &str, args: &[&str], expect: &str) {
    let out = Command::new(binary)
        .args(args)
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        err.contains(expect),
        "{args:?}: stderr does not name {expect:?}: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn command_line_parameters_are_validated() {
    let vc = env!("CARGO_BIN_EXE_velocity_controller");
    refused(
        vc,
        &["--dof", "surge", "--ros-args", "-p", "mu_max:=1.5"],
        "velocity_controller_surge.mu_max",
    );
    refused(
        vc,
        &["--dof", "surge", "--ros-args", "-p", "k_u1:=.nan"],
        "velocity_controller_surge.k_u1",
    );
    refused(
        vc,
        &["--dof", "surge", "--ros-args", "-p", "mu_maxx:=0.9"],
        "mu_maxx",
    );
    refused(
        vc,
        &["--dof", "surge", "--ros-args", "-p", "mu_max"],
        "mu_max",
    );
    refused(vc, &["--dof", "sideways"], "sideways");
    refused(
        vc,
        &[
            "--dof",
            "yaw",
            "--ros-args",
            "-r",
            "__node:=vc",
            "-p",
            "c_min:=50.0",
        ],
        "vc.c_min",
    );
    let plant = env!("CARGO_BIN_EXE_plant_simulator");
    refused(
        plant,
        &["--ros-args", "-p", "vehicle.mass:=-1.0"],
        "plant_simulator.vehicle.mass",
    );
    refused(
        plant,
        &["--ros-args", "-p", "control_rate_hz:=0.0"],
        "control_rate_hz",
    );
    let sac = env!("CARGO_BIN_EXE_spatial_attitude_controller");
    refused(
        sac,
        &["--ros-args", "-p", "schedule:=[\"surge=fast@0\"]"],
        "schedule",
    );
}

#[test]
fn parameter_files_are_validated() {
    let dir = std::env::temp_dir().join(format!("uvss-badparams-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.yaml");
    std::fs::write(
        &file,
        "thruster_controller_heave:\n  ros__parameters:\n    k_d: -50.0\n",
    )
    .unwrap();
    let tc = env!("CARGO_BIN_EXE_thruster_controller");
    refused(
        tc,
        &[
            "--dof",
            "heave",
            "--ros-args",
            "--params-file",
            file.to_str().unwrap(),
        ],
        "thruster_controller_heave.k_d",
    );
    std::fs::write(&file, "/**:\n  ros__parameters:\n    run_mode: fast\n").unwrap();
    refused(
        tc,
        &[
            "--dof",
            "heave",
            "--ros-args",
            "--params-file",
            file.to_str().unwrap(),
        ],
        "run_mode",
    );
    refused(
        tc,
        &[
            "--dof",
            "heave",
            "--ros-args",
            "--params-file",
            "/nonexistent.yaml",
        ],
        "/nonexistent.yaml",
    );
}

/// DDS Security asked of a build without it (`ROS_SECURITY_ENABLE=true` with a keystore, no
/// `--features security`) stops the node with an error instead of running in the clear: fail
/// closed. (A node that ran anyway would never exit: it is killed after 30 s and fails.)
#[cfg(not(feature = "security"))]
#[test]
fn security_asked_of_a_build_without_it_stops_the_node() {
    use std::io::Read;
    let keystore = std::env::temp_dir().join(format!("uvss-keystore-off-{}", std::process::id()));
    std::fs::create_dir_all(&keystore).unwrap();
    for f in [
        "identity_ca.cert.pem",
        "permissions_ca.cert.pem",
        "cert.pem",
        "key.pem",
        "governance.p7s",
        "permissions.p7s",
    ] {
        std::fs::write(keystore.join(f), "").unwrap();
    }
    let mut node = Command::new(env!("CARGO_BIN_EXE_velocity_controller"))
        .args(["--dof", "surge"])
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_KEYSTORE", &keystore)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let status = loop {
        if let Some(status) = node.try_wait().unwrap() {
            break status;
        }
        if std::time::Instant::now() > deadline {
            node.kill().unwrap();
            panic!("the node ran without the security it was asked for");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let mut err = String::new();
    node.stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("this build has no DDS Security"), "{err}");
}
