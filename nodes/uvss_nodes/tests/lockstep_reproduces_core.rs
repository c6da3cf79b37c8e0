//! Lockstep is the in-process core, step for step, in every layout: fourteen nodes, whether in
//! fourteen processes exchanging CDR over RustDDS, in one container delivering in-process, or
//! split plant | controllers over DDS, compute exactly what `uvss_core::sim::vehicle::VehicleSim`
//! computes, because every node runs the same core code on the same f64 inputs (CDR and clones
//! carry them bit for bit) in the same order.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use uvss_core::control::thruster::{ThrusterControlMode, ThrusterControlParams};
use uvss_core::nalgebra::Vector6;
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_core::sim::vehicle::VehicleSim;
use uvss_nodes::host::layout::Layout;
use uvss_nodes::launch::Thrusters;

fn reproduces(which: PaperVehicle, layout: Layout) {
    let set = paper(which, DragLaw::Quadratic);
    let steps = 2000;
    let mut opts = common::options(
        &set,
        &format!("lockstep-{which:?}-{layout:?}"),
        steps as f64 / 1000.0,
        &["surge=-1.0@0.0"],
        Thrusters::Ideal,
    );
    opts.layout = layout;
    // The tuning states as the suite's own recorder took them (in-process where the layout
    // shares a process): the launcher's reader outside could not keep up with a composed
    // lockstep run, and would measure DDS, not the suite.
    let bag_dir = opts.log_dir.clone().unwrap().with_file_name("bag");
    opts.record = Some(bag_dir.clone());
    opts.record_args = vec!["surge/tuning_state".into()];
    opts.observe = false;
    let report = common::run(&opts);
    let bag = uvss_bag::Bag::open(&bag_dir).unwrap();
    let series = uvss_bag::analyze::tuning_series(&bag).unwrap();
    let surge = &series
        .iter()
        .find(|(t, _)| t == "/uuv/surge/tuning_state")
        .unwrap()
        .1;
    assert!(
        surge.len() >= steps,
        "{} of {steps} steps recorded",
        surge.len()
    );

    let pass: [ThrusterControlParams; 6] = std::array::from_fn(|i| ThrusterControlParams {
        mode: ThrusterControlMode::PassThrough,
        t_d_s: set.ideal_thrusters[i].t_d_s,
        k_d: set.ideal_thrusters[i].k_d,
        ..ThrusterControlParams::default()
    });
    let mut sim = VehicleSim::new(&set, &set.ideal_thrusters, &pass, 1000.0, 4).unwrap();
    let setpoint = Vector6::new(-1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, dds) in surge.iter().take(steps).enumerate() {
        let core = sim.step(&setpoint)[0].vss;
        assert_eq!(
            dds.header.stamp.nanos(),
            k as u64 * 1_000_000,
            "step {k} in order"
        );
        assert!(
            (dds.c - core.c).abs() <= 1e-9,
            "step {k}: C {} over DDS, {} in process",
            dds.c,
            core.c
        );
        let same_mu = (dds.mu.is_nan() && core.mu.is_nan()) || (dds.mu - core.mu).abs() <= 1e-9;
        assert!(
            same_mu,
            "step {k}: μ {} over DDS, {} in process",
            dds.mu, core.mu
        );
        assert!(
            (dds.error - core.e).abs() <= 1e-9,
            "step {k}: e {} vs {}",
            dds.error,
            core.e
        );
    }
    let stats = report.plant_stats.unwrap_or_default();
    assert!(
        stats.contains("\"missed_steps\": 0"),
        "lockstep missed steps: {stats}"
    );
}

#[test]
fn lockstep_light_equals_the_core_composed() {
    reproduces(PaperVehicle::Light, Layout::Composed);
}

#[test]
fn lockstep_heavy_equals_the_core_composed() {
    reproduces(PaperVehicle::Heavy, Layout::Composed);
}

#[test]
fn lockstep_light_equals_the_core_isolated() {
    reproduces(PaperVehicle::Light, Layout::Isolated);
}

#[test]
fn lockstep_heavy_equals_the_core_isolated() {
    reproduces(PaperVehicle::Heavy, Layout::Isolated);
}

#[test]
fn lockstep_light_equals_the_core_split() {
    reproduces(PaperVehicle::Light, Layout::Split);
}

#[test]
fn lockstep_heavy_equals_the_core_split() {
    reproduces(PaperVehicle::Heavy, Layout::Split);
}
