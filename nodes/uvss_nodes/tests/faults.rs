#![allow(clippy::unwrap_used)]
//! Faults in realtime runs over DDS: stalled nodes trip the watchdogs (and they recover), killed
//! nodes are reported and, with respawn, restarted — a velocity controller with the C it had —
//! while the rest keep running; `/diagnostics` reports it all.

mod common;

use common::{options, run};
use uvss_core::param_file::RunMode;
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_msgs::DiagnosticStatus;
use uvss_nodes::launch::{Fault, FaultSignal, FaultWhen, LaunchOptions, LaunchReport, Thrusters};

/// A fault at `sim_s` seconds of sim time.
fn fault(sim_s: f64, node: &str, signal: FaultSignal) -> Fault {
    Fault {
        when: FaultWhen::SimTime(sim_s),
        node: node.into(),
        signal,
    }
}

fn pairs(said: &[(&str, &str)]) -> Vec<(String, String)> {
    said.iter()
        .map(|(n, t)| (n.to_string(), t.to_string()))
        .collect()
}

/// A fault sent once each `(node, text)` pair has been logged on /rosout.
fn fault_after_logged(said: &[(&str, &str)], node: &str, signal: FaultSignal) -> Fault {
    Fault {
        when: FaultWhen::Logged(pairs(said)),
        node: node.into(),
        signal,
    }
}

/// A fault sent once each `(node, text)` pair has been a /diagnostics status message.
fn fault_after_diagnosed(said: &[(&str, &str)], node: &str, signal: FaultSignal) -> Fault {
    Fault {
        when: FaultWhen::Diagnosed(pairs(said)),
        node: node.into(),
        signal,
    }
}

fn logged(report: &LaunchReport, node: &str, text: &str) -> bool {
    report
        .rosout
        .iter()
        .any(|(n, _, m)| n.ends_with(node) && m.contains(text))
}

fn diagnosed(report: &LaunchReport, node: &str, level: u8, text: &str) -> bool {
    report
        .diagnostics
        .iter()
        .any(|s| s.name == format!("/uuv/{node}") && s.level == level && s.message.contains(text))
}

fn no_nan(report: &LaunchReport) {
    for m in &report.odometry {
        let t = &m.twist.twist;
        let p = &m.pose.pose.position;
        for v in [
            t.linear.x,
            t.linear.y,
            t.linear.z,
            t.angular.z,
            p.x,
            p.y,
            p.z,
        ] {
            assert!(v.is_finite(), "non-finite odometry at {:?}", m.header.stamp);
        }
    }
    for s in report.tuning.iter().flatten() {
        assert!(s.c.is_finite() && s.u.is_finite() && s.velocity.is_finite());
    }
}

/// A realtime run of the paper light vehicle (ideal thrusters) with `faults`; `setup` adjusts
/// the options further.
fn realtime_run(
    test: &str,
    duration_s: f64,
    steps: &[&str],
    faults: Vec<Fault>,
    setup: impl FnOnce(&mut LaunchOptions),
) -> LaunchReport {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let mut opts = options(&set, test, duration_s, steps, Thrusters::Ideal);
    // Faults hit one node: each node in its own process.
    opts.layout = uvss_nodes::host::layout::Layout::Isolated;
    opts.run_mode = Some(RunMode::Realtime);
    opts.faults = faults;
    setup(&mut opts);
    run(&opts)
}

/// The vehicle ends at the −1 m/s surge setpoint (odometry twist is FLU: linear.x = −1), and no
/// NaN showed.
fn back_at_setpoint(report: &LaunchReport) {
    let last = report.odometry.last().unwrap();
    assert!(
        (last.twist.twist.linear.x + 1.0).abs() < 0.02,
        "final surge {}",
        last.twist.twist.linear.x
    );
    no_nan(report);
}

#[test]
fn watchdogs_fire_and_recover() {
    // Each stall lasts until the suite has reported it, however long that takes on a loaded
    // machine; a stall the watchdogs miss leaves its continue unfired, and the run fails.
    let mut stale: Vec<(String, &str)> = ["surge", "sway", "heave", "roll", "pitch", "yaw"]
        .iter()
        .map(|dof| (format!("velocity_controller_{dof}"), "feedback stale"))
        .collect();
    stale.push(("spatial_attitude_controller".into(), "odometry stale"));
    let stale: Vec<(&str, &str)> = stale.iter().map(|(n, t)| (n.as_str(), *t)).collect();
    let faults = vec![
        // A stalled thruster controller: the plant zeroes that thruster, reports it as ERROR on
        // /diagnostics, then takes it back.
        fault(2.0, "thruster_controller_surge", FaultSignal::Stop),
        fault_after_diagnosed(
            &[("plant_simulator", "zeroed by the watchdog: surge")],
            "thruster_controller_surge",
            FaultSignal::Continue,
        ),
        // A stalled plant: every velocity controller sees stale feedback, the spatial-attitude
        // controller stale odometry and aborts the goal.
        fault_after_logged(
            &[("plant_simulator", "surge thruster: commands again")],
            "plant_simulator",
            FaultSignal::Stop,
        ),
        // (Each logs the stall when it sees it, and reports it on /diagnostics after.)
        fault_after_diagnosed(&stale, "plant_simulator", FaultSignal::Continue),
    ];
    let report = realtime_run("watchdogs", 7.0, &[], faults, |o| {
        o.goal = Some([3.0, 0.0, 0.0, 0.0])
    });
    assert!(
        logged(&report, "plant_simulator", "surge thruster: no command for"),
        "{:?}",
        report.rosout
    );
    // ... and takes it back: the stopped and continued thruster controller commands again, and
    // goes on reporting (its DDS threads outlived the stop: uvss_poll_retry).
    // The last trip of the surge thruster is cleared.
    let said = |text: &str| {
        report
            .rosout
            .iter()
            .rposition(|(n, _, m)| n.ends_with("plant_simulator") && m.contains(text))
    };
    assert!(
        said("surge thruster: commands again") > said("surge thruster: no command for"),
        "{:?}",
        report.rosout
    );
    // The stalled thruster was reported as ERROR on /diagnostics (the stall lasted until then).
    assert!(
        diagnosed(
            &report,
            "plant_simulator",
            DiagnosticStatus::ERROR,
            "zeroed by the watchdog: surge"
        ),
        "{:?}",
        report.diagnostics
    );
    let reports = |node: &str| {
        let name = format!("/uuv/{node}");
        report.diagnostics.iter().filter(|s| s.name == name).count()
    };
    assert!(
        reports("thruster_controller_surge") + 2 >= reports("thruster_controller_heave"),
        "the surge thruster controller stopped reporting: {} reports, heave's {}",
        reports("thruster_controller_surge"),
        reports("thruster_controller_heave")
    );
    for dof in ["surge", "sway", "heave", "roll", "pitch", "yaw"] {
        let node = format!("velocity_controller_{dof}");
        assert!(logged(&report, &node, "feedback stale"), "{node}");
        assert!(logged(&report, &node, "feedback again"), "{node}");
        assert!(
            diagnosed(&report, &node, DiagnosticStatus::ERROR, "feedback stale"),
            "{node}"
        );
    }
    assert!(logged(
        &report,
        "spatial_attitude_controller",
        "odometry stale"
    ));
    // The launcher reported each stall it caused.
    assert!(diagnosed(
        &report,
        "uvss_launcher",
        DiagnosticStatus::WARN,
        "Stop plant_simulator"
    ));
    assert!(diagnosed(
        &report,
        "spatial_attitude_controller",
        DiagnosticStatus::ERROR,
        "odometry stale"
    ));
    // Every node reported, with its counters; the velocity controllers with C and μ.
    for node in [
        "plant_simulator",
        "spatial_attitude_controller",
        "velocity_controller_yaw",
        "thruster_controller_heave",
    ] {
        assert!(
            report
                .diagnostics
                .iter()
                .any(|s| s.name == format!("/uuv/{node}")
                    && s.values.iter().any(|kv| kv.key == "rejected_inputs")),
            "{node}"
        );
    }
    let vc = report
        .diagnostics
        .iter()
        .find(|s| s.name == "/uuv/velocity_controller_surge")
        .unwrap();
    assert!(vc.values.iter().any(|kv| kv.key == "c") && vc.values.iter().any(|kv| kv.key == "mu"));
    no_nan(&report);
}

#[test]
fn killed_nodes_are_respawned_and_a_velocity_controller_keeps_its_c() {
    let faults = vec![
        fault(4.0, "velocity_controller_surge", FaultSignal::Kill),
        fault(4.5, "thruster_controller_sway", FaultSignal::Kill),
        fault(5.0, "spatial_attitude_controller", FaultSignal::Kill),
        fault(5.5, "recorder", FaultSignal::Kill),
    ];
    // Kills from 4 s to 5.5 s of sim time, then 4.5 s to settle (a respawn under load takes a
    // second or two of wall time, while sim time goes on).
    let report = realtime_run("respawn", 10.0, &["surge=-1@0.3"], faults, |o| {
        o.respawn = true;
        o.record = Some(o.log_dir.clone().unwrap().parent().unwrap().join("bag"));
    });
    for node in [
        "velocity_controller_surge",
        "thruster_controller_sway",
        "spatial_attitude_controller",
        "recorder",
    ] {
        assert!(
            report
                .events
                .iter()
                .any(|e| e.contains(&format!("{node} died"))),
            "{:?}",
            report.events
        );
        assert!(
            report
                .events
                .iter()
                .any(|e| e.contains(&format!("{node} respawned"))),
            "{:?}",
            report.events
        );
        // The launcher tells /diagnostics of both.
        assert!(diagnosed(
            &report,
            "uvss_launcher",
            DiagnosticStatus::ERROR,
            &format!("{node} died")
        ));
        assert!(diagnosed(
            &report,
            "uvss_launcher",
            DiagnosticStatus::OK,
            &format!("{node} respawned")
        ));
    }
    // The surge controller's states: a gap where it was dead, then the C it had.
    let states = &report.tuning[0];
    let gaps: Vec<u64> = states
        .windows(2)
        .map(|w| w[1].header.stamp.nanos() - w[0].header.stamp.nanos())
        .collect();
    let gap = (0..gaps.len()).max_by_key(|&i| gaps[i]).unwrap();
    assert!(gaps[gap] > 50_000_000, "no gap in the surge tuning states");
    let (before, after) = (&states[gap], &states[gap + 1]);
    assert!(!before.tuning, "C had frozen before the kill");
    assert_eq!(
        after.c, before.c,
        "the respawned controller resumed with its C"
    );
    let away = (after.header.stamp.nanos() - before.header.stamp.nanos()) as f64 * 1e-9;
    // A new process, a participant and discovery: 0.5–0.7 s measured (printed here).
    eprintln!("the surge controller rejoined after {away:.3} s");
    assert!(away < 2.0, "rejoined after {away} s");
    assert!(logged(
        &report,
        "velocity_controller_surge",
        "resuming with C ="
    ));
    back_at_setpoint(&report);
}

#[test]
fn a_killed_plant_leaves_the_rest_running_and_with_respawn_the_suite_recovers() {
    let kill_plant = || vec![fault(3.0, "plant_simulator", FaultSignal::Kill)];
    // Without respawn: reported, the controllers keep running and see stale feedback.
    let report = realtime_run("plant-death", 5.0, &["surge=-1@0.3"], kill_plant(), |_| {});
    assert!(
        report
            .events
            .iter()
            .any(|e| e.contains("plant_simulator died")),
        "{:?}",
        report.events
    );
    assert_eq!(
        report.events.iter().filter(|e| e.contains("died")).count(),
        1,
        "{:?}",
        report.events
    );
    assert!(logged(
        &report,
        "velocity_controller_surge",
        "feedback stale"
    ));
    // The launcher's summary on /diagnostics says so while the run lasts.
    assert!(
        diagnosed(
            &report,
            "uvss_launcher",
            DiagnosticStatus::ERROR,
            "dead: plant_simulator"
        ),
        "{:?}",
        report.diagnostics
    );

    // With respawn: a new plant starts at rest, and the controllers bring it to the setpoint
    // with the C they had.
    let report = realtime_run("plant-respawn", 7.0, &["surge=-1@0.3"], kill_plant(), |o| {
        o.respawn = true
    });
    assert!(
        report
            .events
            .iter()
            .any(|e| e.contains("plant_simulator respawned")),
        "{:?}",
        report.events
    );
    assert!(logged(
        &report,
        "velocity_controller_surge",
        "the plant restarted"
    ));
    back_at_setpoint(&report);
}

/// Composed, the container is the process: killing one of its nodes kills them all; the
/// launcher reports the container, respawns it with all its nodes, and the surge velocity
/// controller resumes with the C it had tuned.
#[test]
fn a_killed_container_is_respawned_with_all_its_nodes() {
    let faults = vec![fault(4.0, "velocity_controller_surge", FaultSignal::Kill)];
    let report = realtime_run("respawn-container", 8.0, &["surge=-1@0.3"], faults, |o| {
        o.layout = uvss_nodes::host::layout::Layout::Composed;
        o.respawn = true;
    });
    for event in ["container died", "container respawned"] {
        assert!(
            report.events.iter().any(|e| e.contains(event)),
            "{:?}",
            report.events
        );
    }
    // The C the surge controller had frozen before the kill (stamps restart with the new plant:
    // the states before the gap are the first run's).
    let resumed: f64 = report
        .rosout
        .iter()
        .find(|(n, _, m)| {
            n.contains("velocity_controller_surge") && m.contains("resuming with C =")
        })
        .and_then(|(_, _, m)| {
            m.split("C = ")
                .nth(1)?
                .split_whitespace()
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no resume: {:?}", report.rosout));
    let frozen: Vec<f64> = report.tuning[0]
        .iter()
        .filter(|s| !s.tuning && s.cycles > 0)
        .map(|s| s.c)
        .collect();
    assert!(
        frozen.contains(&resumed) && (7.0..=9.5).contains(&resumed),
        "resumed with C = {resumed}, frozen: {:?}",
        frozen.first()
    );
    back_at_setpoint(&report);
}
