//! One DOF of a vehicle description, stepped from rest over several noise seeds with the
//! velocity measured at a rate (a gyro-only yaw, or odometry alone, or with an IMU): the
//! multirate law as `uvss params derive` sets it up, on a plant that is the description itself.
//! Prints each seed's C, μ_final, overshoot and static error, and their spread.
//!
//!   cargo run --release -p uvss_core --example dof_sweep -- DESCRIPTION.yaml DOF STEP RATE_HZ SIGMA SEEDS
//!
//! Variants of the law for `docs/sensing.md`, by environment: `DELTA_S_FACTOR` (Δs times),
//! `TUNING_GAIN` (γ), `MU_WINDOW_CYCLES`, `JERK_FACTOR` and `FORCE_NOISE_FACTOR` (the
//! predictor's jerk density and identification residual, times), `FREEZE_FRACTION` and
//! `C_INITIAL` (with `TUNING_GAIN=0`, a fixed C), `QUIET_TIME_S` (the predictor's
//! `quiet_time_s`; 0: a fixed jerk density), `ACCELERATION_BIAS` (its `acceleration_bias`),
//! `IDENTIFY=0` (no online identification), `DURATION` (s from the step to the run's end, default
//! 4). `IMU_RATE` and `IMU_NOISE` add an accelerometer (its samples are then the control
//! messages). `TRACE_DIR` writes each seed's samples there as CSV.

use std::io::Write;
use std::process::ExitCode;

use uvss_core::control::thruster::{ThrusterControlMode, ThrusterControlParams};
use uvss_core::control::VssParams;
use uvss_core::derive::{parse, thruster_params};
use uvss_core::plant::{OneDofParams, ThrusterParams};
use uvss_core::sim::experiment::DofExperiment;
use uvss_core::sim::metrics::{samples_csv, step_metrics};
use uvss_core::sim::sensing::{ImuModel, LawKind, Sensing};

const DOFS: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

fn number(name: &str, text: &str) -> Result<f64, String> {
    text.parse()
        .map_err(|e| format!("{name} `{text}` is not a number: {e}"))
}

fn variant(name: &str) -> Result<Option<f64>, String> {
    std::env::var(name)
        .ok()
        .map(|v| number(name, &v))
        .transpose()
}

fn experiment(args: &[String]) -> Result<(DofExperiment, u64), String> {
    let [path, name, step, rate, sigma, seeds] = args else {
        return Err("usage: dof_sweep DESCRIPTION.yaml DOF STEP RATE_HZ SIGMA SEEDS".into());
    };
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let description = parse(path, &text).map_err(|e| e.to_string())?;
    let i = DOFS
        .iter()
        .position(|d| d == name)
        .ok_or_else(|| format!("DOF `{name}` is not one of {DOFS:?}"))?;
    let dof = description
        .dofs
        .get(name.as_str())
        .ok_or_else(|| format!("{path} does not describe `{name}`"))?;
    let sensors = description
        .sensors
        .as_ref()
        .ok_or_else(|| format!("{path} has no `sensors` block"))?;
    let t_d = description.actuator_time_constant;
    let derived = sensors.velocity_params(i, dof, t_d);
    let mut multirate = derived.multirate.clone().unwrap_or_default();
    let mut velocity = VssParams {
        multirate: None,
        ..derived
    };
    velocity.delta_s *= variant("DELTA_S_FACTOR")?.unwrap_or(1.0);
    velocity.tuning_gain = variant("TUNING_GAIN")?.unwrap_or(velocity.tuning_gain);
    velocity.freeze_fraction = variant("FREEZE_FRACTION")?.unwrap_or(velocity.freeze_fraction);
    velocity.c_initial = variant("C_INITIAL")?.unwrap_or(velocity.c_initial);
    if let Some(n) = variant("MU_WINDOW_CYCLES")? {
        velocity.mu_window_cycles = n as u32;
    }
    multirate.predictor.jerk_density *= variant("JERK_FACTOR")?.unwrap_or(1.0);
    multirate.predictor.force_noise *= variant("FORCE_NOISE_FACTOR")?.unwrap_or(1.0);
    if let Some(t) = variant("QUIET_TIME_S")? {
        multirate.predictor.quiet_time_s = t;
    }
    if let Some(b) = variant("ACCELERATION_BIAS")? {
        multirate.predictor.acceleration_bias = b;
    }
    if variant("IDENTIFY")? == Some(0.0) {
        multirate.predictor.identify = false;
    }
    let seeds = number("SEEDS", seeds)? as u64;
    if seeds == 0 {
        return Err("SEEDS must be at least 1".into());
    }
    let x = DofExperiment {
        vehicle: OneDofParams {
            mass: dof.inertia,
            linear_damping: dof.linear_drag,
            quadratic_damping: dof.quadratic_drag,
        },
        // The first-order thruster the law assumes, K_d = 1 as derive sets it.
        thruster: ThrusterParams {
            t_d_s: t_d,
            k_d: 1.0,
            ..ThrusterParams::default()
        },
        thruster_control: ThrusterControlParams {
            mode: ThrusterControlMode::PassThrough,
            ..thruster_params(dof, t_d)
        },
        velocity,
        control_rate_hz: number("RATE_HZ", rate)?,
        plant_substeps: 4,
        duration_s: variant("DURATION")?.unwrap_or(4.0),
        setpoint: number("STEP", step)?,
        use_acceleration: false,
        disturbance: 0.0,
        sensing: Sensing {
            velocity_noise: number("SIGMA", sigma)?,
            law: LawKind::Multirate,
            multirate,
            imu: variant("IMU_RATE")?.map(|rate_hz| ImuModel {
                rate_hz,
                acceleration_noise: variant("IMU_NOISE").ok().flatten().unwrap_or(0.0),
            }),
            ..Sensing::default()
        },
    };
    x.validate().map_err(|e| e.to_string())?;
    Ok((x, seeds))
}

/// `TRACE_DIR`: each seed's samples as CSV in `DIR/seed-N.csv`, for looking at one run closely.
fn trace_path(seed: u64) -> Option<String> {
    std::env::var("TRACE_DIR")
        .ok()
        .map(|dir| format!("{dir}/seed-{seed}.csv"))
}

/// Why a sweep stopped: its own error (exit code 2, or 1 where the run itself failed), or its
/// reader closed the output (a pipe into `head`: not an error).
enum Stop {
    Failed(String, u8),
    ReaderGone,
}

fn written(result: std::io::Result<()>) -> Result<(), Stop> {
    result.map_err(|e| match e.kind() {
        std::io::ErrorKind::BrokenPipe => Stop::ReaderGone,
        _ => Stop::Failed(format!("standard output: {e}"), 1),
    })
}

/// Each seed's run of `x`, one line each, then the spread.
fn sweep(x: &DofExperiment, seeds: u64, out: &mut impl Write) -> Result<(), Stop> {
    let (mut mus, mut worst_overshoot, mut statics) = (Vec::new(), 0.0_f64, Vec::new());
    for seed in 1..=seeds {
        let mut run = x.clone();
        run.sensing.seed = seed;
        let samples = run.run().map_err(|e| Stop::Failed(e.to_string(), 2))?;
        if let Some(path) = trace_path(seed) {
            std::fs::write(&path, samples_csv(&samples))
                .map_err(|e| Stop::Failed(format!("{path}: {e}"), 1))?;
        }
        let m = step_metrics(&samples, 1.0)
            .ok_or_else(|| Stop::Failed(format!("seed {seed} gave no step"), 1))?;
        written(writeln!(
            out,
            "seed {seed}: C {:.2}, μ_final {:.3} after {} cycles, overshoot {:.2} %, static error {:.3} %",
            m.c_final,
            m.mu_final,
            m.cycles,
            100.0 * m.overshoot,
            100.0 * m.static_error
        ))?;
        mus.push(m.mu_final);
        worst_overshoot = worst_overshoot.max(m.overshoot);
        statics.push(m.static_error);
    }
    mus.sort_by(f64::total_cmp);
    written(writeln!(
        out,
        "μ_final {:.3}–{:.3}, median {:.3}; overshoot up to {:.2} %",
        mus[0],
        mus[mus.len() - 1],
        mus[mus.len() / 2],
        100.0 * worst_overshoot
    ))?;
    written(writeln!(
        out,
        "static error mean {:.3} %, up to {:.3} %, {} of {seeds} above 0.5 %",
        100.0 * statics.iter().sum::<f64>() / statics.len() as f64,
        100.0 * statics.iter().copied().fold(0.0, f64::max),
        statics.iter().filter(|&&e| e > 0.005).count()
    ))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (x, seeds) = match experiment(&args) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("dof_sweep: {e}");
            return ExitCode::from(2);
        }
    };
    match sweep(&x, seeds, &mut std::io::stdout().lock()) {
        Ok(()) | Err(Stop::ReaderGone) => ExitCode::SUCCESS,
        Err(Stop::Failed(e, code)) => {
            eprintln!("dof_sweep: {e}");
            ExitCode::from(code)
        }
    }
}
