use uvss_core::control::thruster::ThrusterControlParams;
use uvss_core::control::VssParams;
use uvss_core::plant::{OneDofParams, ThrusterParams};
use uvss_core::sim::experiment::DofExperiment;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (m, d, ds) = (args[0], args[1], args[2]);
    let exp = DofExperiment {
        vehicle: OneDofParams {
            mass: m,
            linear_damping: 0.0,
            quadratic_damping: d,
        },
        thruster: ThrusterParams::default(),
        thruster_control: ThrusterControlParams::default(),
        velocity: VssParams {
            delta_s: ds,
            tuning_gain: args[3],
            ..VssParams::default()
        },
        control_rate_hz: 1000.0,
        plant_substeps: 4,
        duration_s: 5.0,
        setpoint: -1.0,
        use_acceleration: true,
        disturbance: 0.0,
    };
    let s = exp.run().unwrap();
    let mut last = 0;
    for x in &s {
        if x.cycles != last || (x.t * 1000.0).round() as i64 % 250 == 0 {
            println!(
                "t={:.3} c={:.3} mu={:.3} cyc={} e={:.5} tuning={} stopped={}",
                x.t, x.c, x.mu, x.cycles, x.e, x.tuning, x.stopped
            );
        }
        last = x.cycles;
    }
}
