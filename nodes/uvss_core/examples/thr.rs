use uvss_core::control::thruster::{ThrusterController, ThrusterFeedback};
use uvss_core::plant::{OneDofParams, OneDofPlant, Thruster};
use uvss_core::presets::{adaptive_control, real_thruster};
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let rated = 8000.0;
    let real = real_thruster(rated);
    let mut cp = adaptive_control(&real, rated, 50.0, 0.1);
    cp.initial_covariance = args[0];
    cp.forgetting = args[1];
    cp.speed_feedback = args[2];
    // a massive vehicle so the thruster sees no load effects (thrust does not depend on v anyway)
    let mut plant = OneDofPlant::new(
        OneDofParams {
            mass: 1e9,
            linear_damping: 0.0,
            quadratic_damping: 0.0,
        },
        Thruster::new(real).unwrap(),
    )
    .unwrap();
    let mut ctl = ThrusterController::new(cp).unwrap();
    let dt = 0.001;
    let mut seed: u64 = 12345;
    let mut u = 0.0;
    let (mut se, mut n, mut se_early, mut n_early) = (0.0, 0, 0.0, 0);
    let mut last_ref = 0.0;
    for k in 0..4000 {
        if k % 200 == 0 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            u = ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 0.8 * rated / 50.0;
        }
        let r = plant.thruster_reading();
        let err = r.thrust - last_ref;
        if k > 2000 {
            se += err * err;
            n += 1;
        } else if k > 0 {
            se_early += err * err;
            n_early += 1;
        }
        let cmd = ctl.step(
            u,
            &ThrusterFeedback {
                rotor_speed: r.rotor_speed,
                thrust: r.thrust,
            },
            dt,
        );
        last_ref = cmd.thrust_reference;
        plant.step(cmd.command, 0.0, dt, 4);
        if k % 500 == 0 {
            println!(
                "k={k} u={u:.1} ref={:.1} thrust={:.1} V={:.1} est={:?}",
                cmd.thrust_reference,
                r.thrust,
                cmd.command,
                cmd.parameters.map(|x| (x * 1e4).round() / 1e4)
            );
        }
    }
    println!(
        "rms after 2s = {:.4} of rated; before = {:.4}",
        (se / n as f64).sqrt() / rated,
        (se_early / n_early as f64).sqrt() / rated
    );
}
