//! The `uvss` binary at its process boundary: outputs, JSON shape, and bad input.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::process::Command;

fn uvss() -> Command {
    Command::new(env!("CARGO_BIN_EXE_uvss"))
}

/// Run `uvss` with `args` (and `extra` paths) and require success.
fn run_ok(args: &[&str], extra: &std::path::Path) -> std::process::Output {
    let out = uvss().args(args).arg(extra).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("uvss-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn paper_writes_csv_png_and_json() {
    let dir = temp_dir("paper");
    let out = run_ok(&["paper", "--json", "--out"], &dir);
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 12);
    for key in [
        "vehicle",
        "drag",
        "thruster",
        "c_final",
        "mu_final",
        "overshoot",
        "static_error",
        "settle_time",
        "cycles",
    ] {
        assert!(rows[0].get(key).is_some(), "missing {key}");
    }
    let csv = std::fs::read_to_string(dir.join("light_quadratic_ideal.csv")).unwrap();
    assert!(csv.starts_with("t,v_d,v,e,e_dot,s,g,c,mu,u,tau,cycles,tuning,stopped\n"));
    assert_eq!(
        csv.lines().count(),
        5002,
        "header + 5001 samples (0..=5 s at 1 kHz)"
    );
    for stem in [
        "mu_quadratic_ideal",
        "c_quadratic_ideal",
        "e_quadratic_ideal",
        "mu_linear_nonadaptive",
        "overview_quadratic",
        "overview_linear",
    ] {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("t [s]"), "{stem}.svg has no time axis label");
    }
    // The overview: six panels (light and heavy × three thruster cases), each titled with its
    // row of the table.
    let overview = std::fs::read_to_string(dir.join("overview_quadratic.svg")).unwrap();
    for row in rows.iter().filter(|r| r["drag"] == "quadratic") {
        let title = format!(
            "{}, {}: C {:.2} 1/s",
            row["vehicle"].as_str().unwrap(),
            row["thruster"].as_str().unwrap(),
            row["c_final"].as_f64().unwrap()
        );
        assert!(overview.contains(&title), "no panel {title:?}");
    }
    // The README's figure is this overview as `uvss paper` draws it now.
    let committed = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/figures/overview_quadratic.svg"
    );
    assert!(
        std::fs::read_to_string(committed).unwrap() == overview,
        "docs/figures/overview_quadratic.svg is not what `uvss paper` draws: copy \
         out/paper/overview_quadratic.svg there"
    );
}

fn bad_params(name: &str, yaml: &str, expect: &str) {
    let dir = temp_dir(name);
    let file = dir.join("bad.yaml");
    std::fs::write(&file, yaml).unwrap();
    let out = uvss()
        .args(["paper", "--out"])
        .arg(&dir)
        .arg("--light")
        .arg(&file)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(expect),
        "stderr does not name `{expect}`: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn invalid_parameters_are_refused_with_their_name() {
    bad_params(
        "neg",
        "plant_simulator:\n  ros__parameters:\n    vehicle.mass: -700.0\n",
        "plant_simulator.vehicle.mass",
    );
    bad_params(
        "mu",
        "plant_simulator:\n  ros__parameters: {}\nvelocity_controller_surge:\n  ros__parameters:\n    mu_max: 1.0\n",
        "velocity_controller_surge.mu_max",
    );
    bad_params(
        "nan",
        "plant_simulator:\n  ros__parameters: {}\nthruster_controller_surge:\n  ros__parameters:\n    k_d: .nan\n",
        "thruster_controller_surge.k_d",
    );
    bad_params(
        "unknown",
        "plant_simulator:\n  ros__parameters: {}\nvelocity_controller_surge:\n  ros__parameters:\n    k_u3: 1.0\n",
        "k_u3",
    );
    bad_params("missing", "", "plant_simulator");
}

#[test]
fn missing_file_and_bad_rate_are_errors_not_panics() {
    let out = uvss()
        .args(["paper", "--light", "/nonexistent/x.yaml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/x.yaml"));
    let out = uvss().args(["paper", "--rate", "NaN"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--rate"));
}

/// `--respawn` in lockstep (the simulated vehicle's default mode) is refused before anything
/// starts, with exit code 2 and the reason.
#[test]
fn respawn_in_lockstep_is_refused_at_start() {
    for mode in [&["--mode", "lockstep"][..], &[]] {
        let out = uvss()
            .args(["launch", "--respawn", "--duration", "1"])
            .args(mode)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("--respawn with --mode lockstep"), "{err}");
    }
}

/// A real-time factor that is no number of sim seconds per wall second, or one given to a
/// realtime run, is refused before anything starts.
#[test]
fn a_bad_real_time_factor_is_refused_at_start() {
    for (args, expect) in [
        (&["--real-time-factor=-1"][..], "--real-time-factor -1"),
        (&["--real-time-factor", "NaN"], "--real-time-factor NaN"),
        (
            &["--real-time-factor", "2", "--mode", "realtime"],
            "paces a lockstep run",
        ),
    ] {
        let out = uvss()
            .args(["launch", "--duration", "1"])
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
    }
}

#[test]
fn every_params_file_validates_and_matches_its_preset() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../params");
    for preset in uvss_core::presets::PRESET_NAMES {
        let path = root.join(format!("{preset}.yaml"));
        run_ok(&["params", "check"], &path);
        let dump = uvss().args(["params", "dump", preset]).output().unwrap();
        assert!(
            String::from_utf8_lossy(&dump.stdout) == std::fs::read_to_string(&path).unwrap(),
            "params/{preset}.yaml is stale: regenerate with `uvss params dump {preset}`"
        );
    }
}

#[test]
fn the_shipped_external_bluerov2_params_are_derived_from_its_description() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = uvss()
        .current_dir(&root)
        .args(["params", "derive", "params/vehicles/bluerov2_heavy.yaml"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let shipped =
        std::fs::read_to_string(root.join("params/bluerov2_heavy_external.yaml")).unwrap();
    assert!(
        String::from_utf8_lossy(&out.stdout) == shipped,
        "params/bluerov2_heavy_external.yaml is stale: regenerate with \
         `uvss params derive params/vehicles/bluerov2_heavy.yaml`"
    );
    assert!(shipped.contains("thruster_allocator:") && shipped.contains("tam_frame: frd"));
}

/// `uvss launch` without `--duration` runs until SIGINT, as `ros2 launch` does, shows its
/// progress, and then stops every node cleanly (exit 0, no child left); SIGINT of a run with a
/// `--duration` ends it the same way, with a one-line summary.
#[test]
fn launch_without_a_duration_runs_until_sigint_and_stops_cleanly() {
    for (name, duration) in [
        ("until-stopped", None),
        ("duration-interrupted", Some("600")),
    ] {
        let text = interrupt_a_launch(name, duration);
        assert!(
            text.contains("stopped by a signal at sim "),
            "{name}: no summary line: {text}"
        );
        assert!(!text.contains("error"), "{name}: {text}");
    }
}

/// Launch (realtime), wait for the first progress line, SIGINT it; the launcher's stderr.
fn interrupt_a_launch(name: &str, duration: Option<&str>) -> String {
    // DDS: the test command runs inside a loopback-only network namespace.
    let dir = temp_dir(name);
    let log = dir.join("launcher.log");
    let mut launch = uvss();
    launch
        .args(["launch", "--mode", "realtime", "--thrusters", "ideal"])
        .args(["--step", "surge=-1@0.5", "--logs"])
        .arg(dir.join("logs"));
    if let Some(d) = duration {
        launch.args(["--duration", d]);
    }
    let mut child = launch
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    // Running: the first progress line (from the plant's /diagnostics) came.
    let start = std::time::Instant::now();
    while !std::fs::read_to_string(&log)
        .unwrap_or_default()
        .contains("real-time factor")
    {
        assert!(
            start.elapsed() < std::time::Duration::from_secs(60),
            "no progress line: {}",
            std::fs::read_to_string(&log).unwrap_or_default()
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the launcher ended by itself"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(status.success(), "{name}: {status}: {text}");
    // The parameter file of this run names its children.
    let params = format!("uvss-paper-light-{pid}.yaml");
    let left = Command::new("pgrep")
        .args(["-f", &params])
        .output()
        .unwrap();
    assert!(
        left.stdout.is_empty(),
        "{name}: children left running: {}",
        String::from_utf8_lossy(&left.stdout)
    );
    text
}
