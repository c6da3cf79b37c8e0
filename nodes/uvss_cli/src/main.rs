//! `uvss`: run the paper's experiment, benchmark the core, manage parameter files.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use uvss_cli::{
    bench_vehicle, load_vehicle, paper_sets, render_table, run_paper, write_csv, write_figures,
    PaperRow,
};
use uvss_core::param_file::{render_vehicle_set, RunMode};
use uvss_core::plant::DOF_NAMES;
use uvss_core::presets::{by_name, PRESET_NAMES};
use uvss_core::sim::metrics::{split_steps, step_metrics};
use uvss_nodes::launch::{launch, sibling_bin_dir, LaunchOptions, Thrusters};

#[derive(Parser)]
#[command(
    name = "uvss",
    version,
    about = "Self-tuning sliding-mode velocity control for underwater vehicles"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the paper: a −1 m/s surge step for the light and heavy vehicles, in process.
    Paper {
        /// Directory for the CSV files and PNG figures.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
        /// Control rate, Hz.
        #[arg(long, default_value_t = 1000.0)]
        rate: f64,
        /// Print the table as JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Parameter file for the light vehicle (default: params/paper_light.yaml's built-in values).
        #[arg(long)]
        light: Option<PathBuf>,
        /// Parameter file for the heavy vehicle.
        #[arg(long)]
        heavy: Option<PathBuf>,
    },
    /// Benchmark: in-process control steps per second of the whole 6-DOF vehicle.
    Bench {
        /// Control steps to run.
        #[arg(long, default_value_t = 200_000)]
        steps: u64,
        /// Control rate, Hz.
        #[arg(long, default_value_t = 1000.0)]
        rate: f64,
        /// Vehicle preset or parameter file.
        #[arg(long, default_value = "paper_light")]
        vehicle: String,
        #[arg(long)]
        json: bool,
    },
    /// Start the node suite (every node its own process) and run it.
    Launch {
        /// ROS 2 parameter file(s); default: the built-in paper light vehicle.
        #[arg(long = "params")]
        params: Vec<PathBuf>,
        /// lockstep (deterministic) or realtime (paced by the wall clock).
        #[arg(long, default_value = "lockstep")]
        mode: String,
        /// Sim seconds to run.
        #[arg(long, default_value_t = 5.0)]
        duration: f64,
        /// Velocity step DOF=VALUE@SIM_SECONDS (repeatable), applied at that control step.
        #[arg(long = "step")]
        steps: Vec<String>,
        /// ideal (first-order), adaptive or nonadaptive; default: as the parameter file says.
        #[arg(long)]
        thrusters: Option<String>,
        /// Directory for the nodes' logs.
        #[arg(long, default_value = "out/launch")]
        logs: PathBuf,
        /// Print the per-DOF table as JSON.
        #[arg(long)]
        json: bool,
    },
    /// The paper's light-vehicle step over DDS in lockstep, every node its own process,
    /// loopback-only; prints the μ/C table.
    Demo {
        #[arg(long, default_value = "out/launch")]
        logs: PathBuf,
    },
    /// Parameter files.
    Params {
        #[command(subcommand)]
        command: ParamsCommand,
    },
}

#[derive(Subcommand)]
enum ParamsCommand {
    /// Print a preset as a ROS 2 parameter file.
    Dump { preset: String },
    /// Validate parameter files; a non-zero exit names the first bad parameter.
    Check { files: Vec<PathBuf> },
}

fn preset(name: &str) -> Result<uvss_core::presets::VehicleSet> {
    match by_name(name) {
        Some(s) => Ok(s),
        None => bail!(
            "unknown vehicle preset `{name}`; known: {}",
            PRESET_NAMES.join(", ")
        ),
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Paper {
            out,
            rate,
            json,
            light,
            heavy,
        } => {
            if !(rate.is_finite() && rate >= 10.0) {
                bail!("--rate {rate}: the control rate must be a number of at least 10 Hz");
            }
            let sets = paper_sets(light.as_deref(), heavy.as_deref())?;
            let start = std::time::Instant::now();
            let runs = run_paper(&sets, rate)?;
            std::fs::create_dir_all(&out)
                .with_context(|| format!("cannot create {}", out.display()))?;
            for r in &runs {
                write_csv(&out.join(format!("{}.csv", r.case.file_stem())), r)?;
            }
            write_figures(&out, &runs)?;
            let rows: Vec<PaperRow> = runs.iter().map(PaperRow::from).collect();
            if json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
            } else {
                print!("{}", render_table(&rows));
                println!(
                    "{} runs at {rate} Hz in {:.2} s; CSV and PNG in {}",
                    runs.len(),
                    start.elapsed().as_secs_f64(),
                    out.display()
                );
            }
        }
        Command::Bench {
            steps,
            rate,
            vehicle,
            json,
        } => {
            let set = if PRESET_NAMES.contains(&vehicle.as_str()) {
                preset(&vehicle)?
            } else {
                load_vehicle(std::path::Path::new(&vehicle), &preset("paper_light")?)?
            };
            let r = bench_vehicle(&set, rate, steps)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "{} control steps (6-DOF plant, 6 velocity + 6 adaptive thruster controllers, {rate} Hz) in {:.3} s: {:.0} steps/s, {:.0}x real time",
                    r.steps, r.seconds, r.steps_per_second, r.real_time_factor
                );
            }
        }
        Command::Launch {
            params,
            mode,
            duration,
            steps,
            thrusters,
            logs,
            json,
        } => {
            let run_mode = match mode.as_str() {
                "lockstep" => RunMode::Lockstep,
                "realtime" => RunMode::Realtime,
                other => bail!("--mode {other}: expected lockstep or realtime"),
            };
            let thrusters = thrusters.as_deref().map(parse_thrusters).transpose()?;
            launch_and_report(
                params,
                Some(run_mode),
                duration,
                steps,
                thrusters,
                logs,
                json,
            )?;
        }
        Command::Demo { logs } => {
            launch_and_report(
                vec![],
                Some(RunMode::Lockstep),
                5.0,
                vec!["surge=-1.0@0.0".into()],
                Some(Thrusters::Ideal),
                logs,
                false,
            )?;
        }
        Command::Params { command } => match command {
            ParamsCommand::Dump { preset: name } => {
                print!("{}", render_vehicle_set(&preset(&name)?)?)
            }
            ParamsCommand::Check { files } => {
                if files.is_empty() {
                    bail!("name at least one parameter file");
                }
                for f in files {
                    load_vehicle(&f, &preset("paper_light")?)?;
                    println!("{}: ok", f.display());
                }
            }
        },
    }
    Ok(())
}

fn parse_thrusters(s: &str) -> Result<Thrusters> {
    Ok(match s {
        "ideal" => Thrusters::Ideal,
        "adaptive" => Thrusters::Adaptive,
        "nonadaptive" => Thrusters::Nonadaptive,
        other => bail!("--thrusters {other}: expected ideal, adaptive or nonadaptive"),
    })
}

/// Launch the suite, then print each stepped DOF's step response and tuning.
fn launch_and_report(
    mut params: Vec<PathBuf>,
    run_mode: Option<RunMode>,
    duration_s: f64,
    steps: Vec<String>,
    thrusters: Option<Thrusters>,
    logs: PathBuf,
    json: bool,
) -> Result<()> {
    let mut temp = None;
    if params.is_empty() {
        let path =
            std::env::temp_dir().join(format!("uvss-paper-light-{}.yaml", std::process::id()));
        std::fs::write(&path, render_vehicle_set(&preset("paper_light")?)?)?;
        params.push(path.clone());
        temp = Some(path);
    }
    let opts = LaunchOptions {
        bin_dir: sibling_bin_dir()?,
        params,
        run_mode,
        duration_s,
        steps,
        thrusters,
        log_dir: Some(logs),
        extra_params: vec![],
        goal: None,
    };
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let report = runtime.block_on(launch(&opts));
    if let Some(t) = temp {
        let _ = std::fs::remove_file(t);
    }
    let report = report?;
    let mut rows = Vec::new();
    for (i, dof) in DOF_NAMES.iter().enumerate() {
        let samples = report.samples(i);
        for m in split_steps(&samples)
            .into_iter()
            .filter_map(|s| step_metrics(s, (duration_s / 3.0).min(2.0)))
        {
            rows.push(serde_json::json!({
                "dof": dof, "c_final": m.c_final, "mu_final": m.mu_final, "overshoot": m.overshoot,
                "static_error": m.static_error, "settle_time": m.settle_time, "cycles": m.cycles,
                "steps_recorded": samples.len(),
            }));
        }
    }
    if json {
        let stats: serde_json::Value = report
            .plant_stats
            .as_deref()
            .and_then(|s| serde_json::from_str(s).ok())
            .unwrap_or(serde_json::Value::Null);
        let all = serde_json::json!({ "steps": rows, "plant": stats, "peak_rss_bytes": report.peak_rss_bytes });
        println!("{}", serde_json::to_string_pretty(&all)?);
    } else {
        println!("| dof | C final | μ final | overshoot | static error | 2 % settling | cycles | steps |");
        println!("|---|---|---|---|---|---|---|---|");
        for r in &rows {
            println!(
                "| {} | {:.2} | {:.3} | {:.2} % | {:.3} % | {:.3} s | {} | {} |",
                r["dof"].as_str().unwrap_or(""),
                r["c_final"].as_f64().unwrap_or(f64::NAN),
                r["mu_final"].as_f64().unwrap_or(f64::NAN),
                100.0 * r["overshoot"].as_f64().unwrap_or(f64::NAN),
                100.0 * r["static_error"].as_f64().unwrap_or(f64::NAN),
                r["settle_time"].as_f64().unwrap_or(f64::NAN),
                r["cycles"],
                r["steps_recorded"]
            );
        }
        if let Some(stats) = &report.plant_stats {
            println!("plant: {}", stats.trim());
        }
        println!(
            "resident memory of the fourteen nodes, peak: {:.1} MB",
            report.peak_rss_bytes as f64 / 1e6
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
