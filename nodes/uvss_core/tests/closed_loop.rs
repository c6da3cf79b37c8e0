//! Closed-loop invariants of the core, checked against the theory of
//! `shared/design/self-tuning.md` §2: between switches the loop
//! d²e/dt² + b·de/dt + a·|e|·g = 0 is linear, μ ≈ (a + C² − b·C)/(2a) for a thin band, and
//! sliding exists only below the degenerate slope C_deg = (b + √(b² + 4a))/2.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use uvss_core::control::thruster::{ThrusterController, ThrusterFeedback};
use uvss_core::nalgebra::Vector6;
use uvss_core::plant::{OneDofPlant, Thruster, ThrusterParams, VehicleState};
use uvss_core::presets::{adaptive_control, paper, real_thruster, DragLaw, PaperVehicle};
use uvss_core::sim::experiment::DofExperiment;
use uvss_core::sim::metrics::step_metrics;
use uvss_core::sim::paper::{PaperCase, ThrusterCase};
use uvss_core::sim::sensing::Sensing;
use uvss_core::sim::vehicle::VehicleSim;

/// Light vehicle, linear drag (b = d/m constant), ideal thruster, tuning off at slope `c`.
fn fixed_slope(c: f64, rate_hz: f64) -> DofExperiment {
    let case = PaperCase {
        vehicle: PaperVehicle::Light,
        drag: DragLaw::Linear,
        thruster: ThrusterCase::Ideal,
    };
    let mut exp = case.experiment(
        &paper(PaperVehicle::Light, DragLaw::Linear),
        rate_hz,
        &Sensing::default(),
    );
    exp.velocity.tuning_gain = 0.0;
    exp.velocity.c_initial = c;
    exp.velocity.delta_s = 1e-4;
    exp.duration_s = 3.0;
    exp
}

fn theory(c: f64) -> (f64, f64, f64) {
    let m: f64 = 700.0;
    let a: f64 = 50.0 * 100.0 / (0.1 * m);
    let b = 500.0 / m;
    let c_deg = (b + (b * b + 4.0 * a).sqrt()) / 2.0;
    ((a + c * c - b * c) / (2.0 * a), c_deg, a)
}

#[test]
fn measured_mu_matches_thin_band_theory() {
    // Given tuning off and 100 kHz control (sampling does not matter), for C from 2 to 0.9·C_deg
    let (_, c_deg, _) = theory(0.0);
    for c in [2.0, 4.0, 6.0, 0.9 * c_deg] {
        let samples = fixed_slope(c, 100_000.0).run().unwrap();
        // then the median μ of the cycles while 0.1 < |e| < 0.8 agrees with (a + C² − bC)/(2a)
        let mut mus: Vec<f64> = samples
            .windows(2)
            .filter(|w| w[1].cycles != w[0].cycles && w[1].e.abs() < 0.8 && w[1].e.abs() > 0.1)
            .map(|w| w[1].mu)
            .collect();
        assert!(mus.len() >= 5, "C = {c}: only {} cycles", mus.len());
        mus.sort_by(f64::total_cmp);
        let measured = mus[mus.len() / 2];
        let (expected, _, _) = theory(c);
        assert!(
            (measured - expected).abs() < 0.03,
            "C = {c:.2}: measured μ {measured:.4}, theory {expected:.4}"
        );
    }
}

#[test]
fn sliding_is_lost_past_the_degenerate_slope() {
    // Given a fixed C 30 % above C_deg there is no sliding mode: once the loop has left the
    // reaching phase g stops switching and the error approaches along the saddle's asymptote or
    // overshoots; with C below C_deg it keeps switching until the end of the transient.
    let (_, c_deg, _) = theory(0.0);
    let cycles = |c: f64| {
        let s = fixed_slope(c, 100_000.0).run().unwrap();
        s.iter()
            .filter(|x| x.e.abs() > 0.05)
            .map(|x| x.cycles)
            .max()
            .unwrap_or(0)
    };
    let below = cycles(0.8 * c_deg);
    let above = cycles(1.3 * c_deg);
    assert!(below > 20, "below C_deg: {below} cycles");
    assert!(
        above <= 2,
        "above C_deg: {above} cycles, expected no sliding"
    );
}

#[test]
fn pure_surge_on_the_six_dof_plant_is_the_one_dof_plant() {
    // Given the paper light vehicle (neutral, CG at the origin) and a surge step only, every
    // coupling term of the 6-DOF model is zero, so its surge trajectory is the 1-DOF one.
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let mut sim = VehicleSim::new(
        &set,
        &set.ideal_thrusters,
        &std::array::from_fn(|i| uvss_core::control::thruster::ThrusterControlParams {
            t_d_s: set.ideal_thrusters[i].t_d_s,
            k_d: set.ideal_thrusters[i].k_d,
            ..Default::default()
        }),
        1000.0,
        4,
    )
    .unwrap();
    let case = PaperCase {
        vehicle: PaperVehicle::Light,
        drag: DragLaw::Quadratic,
        thruster: ThrusterCase::Ideal,
    };
    let one = case
        .experiment(&set, 1000.0, &Sensing::default())
        .run()
        .unwrap();
    let setpoint = Vector6::new(-1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, expected) in one.iter().enumerate().take(3000) {
        let VehicleState { velocity, pose } = sim.state();
        assert!(
            (velocity[0] - expected.v).abs() < 1e-9,
            "step {k}: {} vs {}",
            velocity[0],
            expected.v
        );
        assert!(velocity.rows(1, 5).norm() < 1e-12 && pose.rows(1, 5).norm() < 1e-12);
        let out = sim.step(&setpoint);
        assert!((out[0].vss.c - expected.c).abs() < 1e-9, "step {k}: C");
    }
}

#[test]
fn first_order_thruster_steady_state_and_time_constant() {
    // T_d dτ/dt + τ = K_d u: after one T_d the thrust is 1 − 1/e of K_d·u.
    let th = Thruster::new(ThrusterParams::default()).unwrap();
    let mut plant = OneDofPlant::new(
        uvss_core::plant::OneDofParams {
            mass: 1e12,
            linear_damping: 0.0,
            quadratic_damping: 0.0,
        },
        th,
    )
    .unwrap();
    for _ in 0..100 {
        plant.step(2.0, 0.0, 0.001, 4);
    }
    let at_td = plant.thruster_reading().thrust;
    assert!(
        (at_td / 100.0 - (1.0 - (-1.0f64).exp())).abs() < 1e-6,
        "{at_td}"
    );
    for _ in 0..1900 {
        plant.step(2.0, 0.0, 0.001, 4);
    }
    assert!((plant.thruster_reading().thrust - 100.0).abs() < 1e-6);
}

#[test]
fn rotor_thrusters_steady_state_and_time_constant() {
    // The realistic rotor: top speed at the voltage limit, and a linearised time constant of
    // 25 ms at half speed (measured from a small voltage step there).
    let params = real_thruster(8000.0);
    let rotor = params.rotor().unwrap();
    let steady = |v: f64| {
        let (mut lo, mut hi) = (0.0, 1e4);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if rotor.acceleration(mid, v) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        lo
    };
    assert!((steady(params.voltage_limit) - 300.0).abs() < 1e-6);
    assert!((params.map_thrust(300.0) - 8000.0).abs() < 1e-6);
    // Small step around half speed: time to 63 % of the change.
    let v_half = (rotor.k_1 * 150.0 + rotor.k_2 * 150.0 * 150.0) / rotor.torque_gain;
    let (w0, w1) = (steady(v_half), steady(v_half * 1.01));
    let mut w = w0;
    let dt = 1e-5;
    let mut t = 0.0;
    while (w - w0) < (1.0 - (-1.0f64).exp()) * (w1 - w0) {
        w += dt * rotor.acceleration(w, v_half * 1.01);
        t += dt;
    }
    assert!((t - 0.025).abs() < 0.001, "time constant {t}");
    // Yoerger: dΩ/dt = βV − αΩ|Ω| settles at √(βV/α).
    let yoerger = ThrusterParams {
        model: uvss_core::plant::ThrusterKind::Yoerger,
        alpha: 0.01,
        beta: 4.0,
        c_right: 1.0,
        c_left: 1.0,
        voltage_limit: 50.0,
        ..ThrusterParams::default()
    };
    let r = yoerger.rotor().unwrap();
    assert!(r.acceleration((4.0f64 * 10.0 / 0.01).sqrt(), 10.0).abs() < 1e-9);
    // Dead zone: no thrust inside, offset outside.
    let dz = ThrusterParams {
        thrust_map: uvss_core::plant::ThrustMapKind::DeadZone,
        c_right: 2.0,
        c_left: 1.0,
        delta_right: 100.0,
        delta_left: -50.0,
        ..yoerger
    };
    assert_eq!(dz.map_thrust(5.0), 0.0);
    assert_eq!(dz.map_thrust(-5.0), 0.0);
    assert!((dz.map_thrust(20.0) - 2.0 * 300.0).abs() < 1e-9);
    assert!((dz.map_thrust(-10.0) - 1.0 * (-100.0 + 50.0)).abs() < 1e-9);
}

/// Random thrust steps through a thruster with its controller; RMS error against the reference
/// model after 2 s, as a share of the rated thrust.
fn tracking_rms(nominal_scale: [f64; 5]) -> f64 {
    let rated = 8000.0;
    let real = real_thruster(rated);
    let mut cp = adaptive_control(&real, rated, 50.0, 0.1);
    cp.nominal_inertia = real.inertia * nominal_scale[0];
    cp.nominal_torque_gain = real.torque_gain * nominal_scale[1];
    cp.nominal_k_v1 = real.k_v1 * nominal_scale[2];
    cp.nominal_k_v2 = real.k_v2 * nominal_scale[3];
    cp.nominal_thrust_coefficient = real.c_right * nominal_scale[4];
    let mut plant = OneDofPlant::new(
        uvss_core::plant::OneDofParams {
            mass: 1e12,
            linear_damping: 0.0,
            quadratic_damping: 0.0,
        },
        Thruster::new(real).unwrap(),
    )
    .unwrap();
    let mut ctl = ThrusterController::new(cp).unwrap();
    let mut seed: u64 = 0x5eed;
    let (mut u, mut reference, mut se, mut n) = (0.0, 0.0, 0.0, 0);
    for k in 0..4000 {
        if k % 200 == 0 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            u = ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 0.8 * rated / 50.0;
        }
        let r = plant.thruster_reading();
        if k > 2000 {
            se += (r.thrust - reference).powi(2);
            n += 1;
        }
        let cmd = ctl.step(
            u,
            &ThrusterFeedback {
                rotor_speed: r.rotor_speed,
                thrust: r.thrust,
            },
            0.001,
        );
        reference = cmd.thrust_reference;
        plant.step(cmd.command, 0.0, 0.001, 4);
    }
    (se / n as f64).sqrt() / rated
}

#[test]
fn adaptive_thruster_tracks_its_reference_model_with_half_wrong_parameters() {
    // Every nominal parameter ±50 % off, in both directions.
    for scale in [
        [1.5, 0.5, 1.5, 0.5, 1.5],
        [0.5, 1.5, 0.5, 1.5, 0.5],
        [1.4, 0.65, 1.5, 0.7, 1.3],
    ] {
        let rms = tracking_rms(scale);
        assert!(rms < 0.02, "scale {scale:?}: RMS {rms:.4} of rated thrust");
    }
}

#[test]
fn halving_the_plant_step_changes_the_paper_metrics_by_less_than_half_a_percent() {
    for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
        let case = PaperCase {
            vehicle,
            drag: DragLaw::Quadratic,
            thruster: ThrusterCase::Ideal,
        };
        let set = case.default_set();
        let mut a = case.experiment(&set, 1000.0, &Sensing::default());
        let mut b = a.clone();
        a.plant_substeps = 4;
        b.plant_substeps = 8;
        let (sa, sb) = (a.run().unwrap(), b.run().unwrap());
        // The tuner is continuous in the plant state: the C series agree far below any bound.
        let dc = sa
            .iter()
            .zip(&sb)
            .map(|(x, y)| (x.c - y.c).abs())
            .fold(0.0, f64::max);
        eprintln!("{vehicle:?}: C series differ by at most {dc:e}");
        assert!(dc < 1e-9, "{vehicle:?}: C series differ by {dc:e}");
        let ma = step_metrics(&sa, 2.0).unwrap();
        let mb = step_metrics(&sb, 2.0).unwrap();
        let rel = |x: f64, y: f64| ((x - y) / x).abs();
        assert!(
            rel(ma.c_final, mb.c_final) < 0.005,
            "{vehicle:?} C {} vs {}",
            ma.c_final,
            mb.c_final
        );
        assert!(rel(ma.mu_final, mb.mu_final) < 0.005, "{vehicle:?} mu");
        assert!(
            rel(ma.settle_time, mb.settle_time) < 0.005,
            "{vehicle:?} settle"
        );
        assert!(
            (ma.overshoot - mb.overshoot).abs() < 0.005,
            "{vehicle:?} overshoot"
        );
    }
}

#[test]
fn tuner_does_not_run_away_without_thruster_adaptation() {
    // An extra 5 ms actuator lag, or a thruster gain 20 % low, with no adaptation: C stays in
    // [c_min, c_max] off its clamps and the overshoot stays under 5 %.
    for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
        for (lag_s, gain) in [(0.005, 1.0), (0.0, 0.8)] {
            let case = PaperCase {
                vehicle,
                drag: DragLaw::Quadratic,
                thruster: ThrusterCase::Ideal,
            };
            let mut exp = case.experiment(&case.default_set(), 1000.0, &Sensing::default());
            exp.thruster.lag_s = lag_s;
            exp.thruster.k_d *= gain;
            let s = exp.run().unwrap();
            let m = step_metrics(&s, 2.0).unwrap();
            let (c_min, c_max) = (exp.velocity.c_min, exp.velocity.c_max);
            let peak = s.iter().map(|x| x.c).fold(0.0, f64::max);
            assert!(
                peak < 0.5 * c_max && m.c_final > c_min,
                "{vehicle:?} lag {lag_s} gain {gain}: C peak {peak}, final {}",
                m.c_final
            );
            assert!(
                m.overshoot < 0.05,
                "{vehicle:?} lag {lag_s} gain {gain}: overshoot {}",
                m.overshoot
            );
        }
    }
}

#[test]
fn every_preset_vehicle_follows_a_combined_step_with_adaptive_thrusters() {
    // The full 6-DOF model with all couplings and realistic rotors under adaptive control: surge,
    // sway, heave and yaw step at once while roll and pitch hold zero. Every DOF settles to
    // within 1 % of its step (roll and pitch within 0.01 rad/s) in 10 s, overshoot under 5 %, no
    // NaN anywhere. (Constant roll or pitch *rates* are no test: the righting moment then grows
    // without bound.)
    for name in uvss_core::presets::PRESET_NAMES {
        let set = uvss_core::presets::by_name(name).unwrap();
        let mut sim =
            VehicleSim::new(&set, &set.real_thrusters, &set.thruster_control, 1000.0, 4).unwrap();
        let setpoint = Vector6::new(-0.5, 0.2, 0.2, 0.0, 0.0, 0.3);
        let mut overshoot = [0.0f64; 6];
        for _ in 0..10_000 {
            let out = sim.step(&setpoint);
            for (i, o) in out.iter().enumerate() {
                assert!(
                    o.vss.u.is_finite() && o.thruster.command.is_finite(),
                    "{name}: NaN in DOF {i}"
                );
            }
            let nu = sim.state().velocity;
            for i in [0, 1, 2, 5] {
                overshoot[i] = overshoot[i].max((nu[i] - setpoint[i]) / setpoint[i]);
            }
        }
        let nu = sim.state().velocity;
        for i in [0, 1, 2, 5] {
            let err = ((nu[i] - setpoint[i]) / setpoint[i]).abs();
            assert!(
                err < 0.01,
                "{name} DOF {i}: final error {err:.4} of the step"
            );
            assert!(
                overshoot[i] < 0.05,
                "{name} DOF {i}: overshoot {:.4}",
                overshoot[i]
            );
        }
        for i in [3, 4] {
            assert!(nu[i].abs() < 0.01, "{name} DOF {i}: {} rad/s", nu[i]);
        }
    }
}

#[test]
fn the_tuning_of_a_step_does_not_depend_on_when_it_comes() {
    // From rest, a step at control step 93 or 202 (times whose differences round differently)
    // must tune the same: the C and μ series from the step on agree to 1e-9. A window boundary
    // compared on raw time differences once flipped and split them by 4e-4 in C.
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let series = |start: usize| {
        let mut sim =
            VehicleSim::new(&set, &set.ideal_thrusters, &set.thruster_control, 1000.0, 4).unwrap();
        let rest = Vector6::zeros();
        let step = Vector6::new(-1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut out = Vec::new();
        for k in 0..start + 2500 {
            let o = sim.step(if k < start { &rest } else { &step });
            if k >= start {
                out.push((o[0].vss.c, o[0].vss.mu));
            }
        }
        out
    };
    let (a, b) = (series(93), series(202));
    for (k, ((ca, ma), (cb, mb))) in a.iter().zip(&b).enumerate() {
        assert!((ca - cb).abs() < 1e-9, "C at step {k}: {ca} vs {cb}");
        assert!(
            (ma - mb).abs() < 1e-9 || (ma.is_nan() && mb.is_nan()),
            "μ at step {k}: {ma} vs {mb}"
        );
    }
}
