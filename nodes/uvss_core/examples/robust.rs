use uvss_core::presets::{DragLaw, PaperVehicle};
use uvss_core::sim::metrics::step_metrics;
use uvss_core::sim::paper::{PaperCase, ThrusterCase};
fn main() {
    for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
        for (lag, kf) in [(0.005, 1.0), (0.0, 0.8), (0.0, 1.0)] {
            let case = PaperCase {
                vehicle,
                drag: DragLaw::Quadratic,
                thruster: ThrusterCase::Ideal,
            };
            let mut exp = case.experiment(&case.default_set(), 1000.0);
            exp.thruster.lag_s = lag;
            exp.thruster.k_d *= kf;
            let s = exp.run().unwrap();
            let m = step_metrics(&s, 2.0).unwrap();
            let cmax = s.iter().map(|x| x.c).fold(0.0, f64::max);
            println!("{vehicle:?} lag={lag} k={kf} C={:.2} Cmax={cmax:.2} mu={:.3} os={:.4} static={:.4} settle={:.3}", m.c_final, m.mu_final, m.overshoot, m.static_error, m.settle_time);
        }
    }
}
