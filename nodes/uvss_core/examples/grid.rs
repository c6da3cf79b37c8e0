use uvss_core::presets::{DragLaw, PaperVehicle};
use uvss_core::sim::metrics::step_metrics;
use uvss_core::sim::paper::{run_case, PaperCase, ThrusterCase};
fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let tweak = |set: &mut uvss_core::presets::VehicleSet| {
        for v in set.velocity.iter_mut() {
            v.tuning_gain = a[0];
            v.mu_window_cycles = a[1] as u32;
            v.mu_floor = a[2];
            v.delta_s = a[3];
        }
    };
    let mut fails = Vec::new();
    let mut ideal_c = std::collections::HashMap::new();
    let mut worst_mu: f64 = 1.0;
    for case in PaperCase::all() {
        if case.thruster == ThrusterCase::Nonadaptive {
            continue;
        }
        let mut set = case.default_set();
        tweak(&mut set);
        let m = run_case(case, &set, 1000.0).unwrap().metrics;
        let name = case.file_stem();
        let (mu_tol, os_max) = if case.thruster == ThrusterCase::Ideal {
            (0.05, 0.01)
        } else {
            (0.07, 0.02)
        };
        worst_mu = worst_mu.min(0.9 - (m.mu_final - 0.9).abs() - (0.9 - mu_tol));
        if (m.mu_final - 0.9).abs() > mu_tol {
            fails.push(format!("{name} mu {:.3}", m.mu_final));
        }
        if m.overshoot > os_max {
            fails.push(format!("{name} os {:.4}", m.overshoot));
        }
        if case.thruster == ThrusterCase::Ideal {
            ideal_c.insert((case.vehicle as u8, case.drag as u8), m.c_final);
            let ok = match case.vehicle {
                PaperVehicle::Light => (7.0..=9.5).contains(&m.c_final),
                PaperVehicle::Heavy => (4.5..=6.8).contains(&m.c_final),
            };
            if !ok {
                fails.push(format!("{name} C {:.2}", m.c_final));
            }
            if m.tail_error > 0.001 {
                fails.push(format!("{name} tail {:.4}", m.tail_error));
            }
            if m.settle_time > 1.2 {
                fails.push(format!("{name} settle {:.3}", m.settle_time));
            }
        } else {
            let ci = ideal_c[&(case.vehicle as u8, case.drag as u8)];
            if (m.c_final / ci - 1.0).abs() > 0.15 {
                fails.push(format!("{name} C {:.2} vs {ci:.2}", m.c_final));
            }
            if m.static_error > 0.001 {
                fails.push(format!("{name} static {:.4}", m.static_error));
            }
        }
    }
    for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
        for (lag, kf) in [(0.005, 1.0), (0.0, 0.8)] {
            let case = PaperCase {
                vehicle,
                drag: DragLaw::Quadratic,
                thruster: ThrusterCase::Ideal,
            };
            let mut set = case.default_set();
            tweak(&mut set);
            let mut exp = case.experiment(&set, 1000.0);
            exp.thruster.lag_s = lag;
            exp.thruster.k_d *= kf;
            let s = exp.run().unwrap();
            let m = step_metrics(&s, 2.0).unwrap();
            let cmax = s.iter().map(|x| x.c).fold(0.0, f64::max);
            if m.overshoot > 0.05 || cmax >= 39.9 {
                fails.push(format!(
                    "{vehicle:?} lag={lag} k={kf} os {:.4} cmax {cmax:.2}",
                    m.overshoot
                ));
            }
        }
    }
    println!(
        "{:?} fails={} margin_mu={worst_mu:.3} {:?}",
        a,
        fails.len(),
        fails
    );
}
