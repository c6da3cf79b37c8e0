use uvss_core::presets::{DragLaw, PaperVehicle};
use uvss_core::sim::paper::{PaperCase, ThrusterCase};
fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let vehicle = if a[0] > 0.5 {
        PaperVehicle::Heavy
    } else {
        PaperVehicle::Light
    };
    let case = PaperCase {
        vehicle,
        drag: DragLaw::Quadratic,
        thruster: ThrusterCase::Ideal,
    };
    let mut exp = case.experiment(&case.default_set(), 1000.0);
    exp.thruster.lag_s = a[1];
    exp.thruster.k_d *= a[2];
    let s = exp.run().unwrap();
    for x in s.iter().step_by(50) {
        println!(
            "t={:.3} c={:.3} mu={:.3} cyc={} e={:.5} tuning={} stopped={}",
            x.t, x.c, x.mu, x.cycles, x.e, x.tuning, x.stopped
        );
    }
}
