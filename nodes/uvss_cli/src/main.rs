//! `uvss`: run the paper's experiment, benchmark the core, manage parameter files.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use uvss_cli::{
    bench_vehicle, load_vehicle, paper_sets, render_table, run_paper, write_csv, write_figures,
    PaperRow,
};
use uvss_core::param_file::render_vehicle_set;
use uvss_core::presets::{by_name, PRESET_NAMES};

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

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
