//! The law at the rates and with the noise a vehicle gives it: the paper's step with odometry at
//! 100 and 50 Hz, with noise, with an IMU, with a wandering rate and a dropout. Every run is the
//! paper's setting otherwise (quadratic drag, ideal thrusters), and the heavy vehicle runs on the
//! light vehicle's gains and description: its predictor has to identify it.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_core::sim::metrics::{step_metrics, Sample, StepMetrics};
use uvss_core::sim::paper::{PaperCase, ThrusterCase};
use uvss_core::sim::sensing::{ImuModel, LawKind, Sensing};

fn run(vehicle: PaperVehicle, odometry_hz: f64, sensing: &Sensing, duration_s: f64) -> Vec<Sample> {
    let case = PaperCase {
        vehicle,
        drag: DragLaw::Quadratic,
        thruster: ThrusterCase::Ideal,
    };
    let sensing = sensing.described_by(&paper(PaperVehicle::Light, DragLaw::Quadratic), 0);
    let mut x = case.experiment(&case.default_set(), odometry_hz, &sensing);
    x.duration_s = duration_s;
    x.run().unwrap()
}

fn metrics(samples: &[Sample]) -> StepMetrics {
    step_metrics(samples, 2.0).unwrap()
}

fn multirate() -> Sensing {
    Sensing {
        law: LawKind::Multirate,
        ..Sensing::default()
    }
}

fn noisy(imu: bool) -> Sensing {
    Sensing {
        velocity_noise: 0.005,
        imu: imu.then_some(ImuModel {
            rate_hz: 200.0,
            acceleration_noise: 0.02,
        }),
        ..multirate()
    }
}

/// The paper's ranges of C: light [7.0, 9.5], heavy [4.5, 6.8].
fn c_range(vehicle: PaperVehicle) -> (f64, f64) {
    match vehicle {
        PaperVehicle::Light => (7.0, 9.5),
        PaperVehicle::Heavy => (4.5, 6.8),
    }
}

#[test]
fn exact_odometry_at_100_and_50_hz_keeps_the_papers_promises() {
    for (rate, overshoot) in [(100.0, 0.01), (50.0, 0.02)] {
        for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
            let m = metrics(&run(vehicle, rate, &multirate(), 5.0));
            let what = format!("{vehicle:?} at {rate} Hz: {m:?}");
            assert!(m.overshoot < overshoot, "{what}");
            assert!(m.static_error < 0.001, "{what}");
            assert!((m.mu_final - 0.9).abs() <= 0.05, "{what}");
            let (lo, hi) = c_range(vehicle);
            assert!(m.c_final >= lo && m.c_final <= hi, "{what}");
        }
    }
}

#[test]
fn the_plain_law_at_50_hz_does_not() {
    // The multirate law's reason to exist: the same step with the law once per message.
    let plain = Sensing::default();
    let m = metrics(&run(PaperVehicle::Heavy, 50.0, &plain, 5.0));
    assert!(m.overshoot > 0.05 && m.mu_final < 0.7, "{m:?}");
}

#[test]
fn noisy_odometry_at_50_hz_with_and_without_an_imu() {
    for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
        let m = metrics(&run(vehicle, 50.0, &noisy(true), 5.0));
        let what = format!("{vehicle:?}, odometry σ 5 mm/s + IMU 200 Hz σ 0.02: {m:?}");
        assert!(m.overshoot < 0.02, "{what}");
        assert!(m.static_error < 0.005, "{what}");
        assert!((m.mu_final - 0.9).abs() <= 0.07, "{what}");
        let m = metrics(&run(vehicle, 50.0, &noisy(false), 5.0));
        assert!(m.overshoot < 0.03, "{vehicle:?}, odometry alone: {m:?}");
    }
}

#[test]
fn a_wandering_odometry_rate_and_a_dropout_with_an_imu() {
    // Odometry at 2–15 Hz, none from 4 s to 7 s while the setpoint is held, the IMU at 200 Hz.
    let sensing = Sensing {
        odometry_rate_range_hz: Some([2.0, 15.0]),
        odometry_dropout_s: Some([4.0, 3.0]),
        ..noisy(true)
    };
    for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
        let samples = run(vehicle, 10.0, &sensing, 10.0);
        let m = metrics(&samples);
        assert!(m.overshoot < 0.03, "{vehicle:?}: {m:?}");
        let during = samples.iter().filter(|x| x.t >= 4.0 && x.t < 7.0);
        let worst = during.map(|x| (x.v_d - x.v).abs()).fold(0.0, f64::max);
        assert!(
            worst < 0.05,
            "{vehicle:?}: |e| up to {worst} during the dropout"
        );
        // The thrust's largest change in one tick after the dropout against the step's own.
        let jump = |from: f64, to: f64| {
            samples
                .windows(2)
                .filter(|w| w[0].t >= from && w[1].t < to)
                .map(|w| (w[1].u - w[0].u).abs())
                .fold(0.0, f64::max)
        };
        let (step, recovery) = (jump(0.0, 1.0), jump(7.0, 8.0));
        assert!(
            recovery <= step,
            "{vehicle:?}: control jumps {recovery} after the dropout, {step} in the step"
        );
    }
}
