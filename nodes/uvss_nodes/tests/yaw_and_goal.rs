//! A yaw-rate step and a goal pose, end to end over DDS (lockstep, ideal thrusters, paper light
//! vehicle). REP 103: yaw rate is counter-clockwise positive about FLU z, poses in ENU.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use uvss_core::nalgebra::{Quaternion, UnitQuaternion};
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_core::sim::metrics::{split_steps, step_metrics};
use uvss_nodes::launch::Thrusters;

#[test]
fn yaw_rate_step_converges_without_overshoot() {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let report = common::run_suite(&set, "yaw", 4.0, &["yaw=0.3@0.0"], Thrusters::Ideal);
    let samples = report.samples(5);
    let steps = split_steps(&samples);
    assert_eq!(steps.len(), 1, "one yaw step");
    let m = step_metrics(steps[0], 1.0).unwrap();
    assert!(m.overshoot < 0.01, "overshoot {}", m.overshoot);
    assert!(m.static_error < 0.005, "static error {}", m.static_error);
    assert!(m.c_final > 1.0, "C tuned up from C0 = 1: {}", m.c_final);
    // The vehicle turns counter-clockwise seen from above: ENU yaw grows.
    let yaw = |o: &uvss_msgs::Odometry| {
        let q = o.pose.pose.orientation;
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
            .euler_angles()
            .2
    };
    // The launcher's report holds the odometry to the run's end (every 10 ms it read).
    let (first, last) = (
        report.odometry.first().unwrap(),
        report.odometry.last().unwrap(),
    );
    let end = last.header.stamp.seconds();
    assert!(end >= 3.98, "the observed odometry ends at {end} s of 4");
    assert!(
        yaw(last) > yaw(first) + 0.5,
        "yaw {} -> {}",
        yaw(first),
        yaw(last)
    );
}

#[test]
fn goal_pose_is_reached_and_reported_on_rosout() {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let mut opts = common::options(&set, "goal", 18.0, &[], Thrusters::Ideal);
    // 3 m north-east of the start, facing north-west.
    opts.goal = Some([2.0, 2.0, 0.0, 2.3]);
    let report = common::run(&opts);
    let arrived = report.rosout.iter().any(|(name, _, msg)| {
        name.contains("spatial_attitude_controller") && msg.contains("goal reached")
    });
    assert!(arrived, "no arrival on /rosout: {:?}", report.rosout);
    let last = report.odometry.last().unwrap();
    let p = last.pose.pose.position;
    assert!(
        ((p.x - 2.0).powi(2) + (p.y - 2.0).powi(2)).sqrt() < 0.15,
        "ended at ({}, {})",
        p.x,
        p.y
    );
}
