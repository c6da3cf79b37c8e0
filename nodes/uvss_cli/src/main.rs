//! `uvss`: run the paper's experiment, benchmark the core, manage parameter files.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use uvss_cli::{
    bench_vehicle, load_vehicle, paper_sets, render_table, run_paper, write_csv, write_figures,
    PaperRow,
};
use uvss_core::param_file::{render_vehicle_set, render_vehicle_set_with, RunMode, SuiteParams};
use uvss_core::plant::DOF_NAMES;
use uvss_core::presets::{by_name, PRESET_NAMES};
use uvss_core::sim::metrics::{split_steps, step_metrics};
use uvss_core::sim::paper::PaperCase;
use uvss_core::sim::sensing::{ImuModel, LawKind, Sensing};
use uvss_nodes::launch::{launch, sibling_bin_dir, LaunchOptions, LaunchReport, Thrusters};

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

/// How `uvss paper` measures the plant.
#[derive(clap::Args)]
struct SensingArgs {
    /// The velocity law: `multirate` runs it at 1 kHz on a model between measurements,
    /// `plain` once per control message.
    #[arg(long, default_value = "multirate", value_parser = ["multirate", "plain"])]
    law: String,
    /// σ of the measured velocity, m/s (seeded Gaussian noise).
    #[arg(long, default_value_t = 0.0)]
    odometry_noise: f64,
    /// An IMU measuring the acceleration at this rate, Hz; the control messages are then its.
    #[arg(long)]
    imu_rate: Option<f64>,
    /// σ of the IMU's acceleration, m/s².
    #[arg(long, default_value_t = 0.0)]
    imu_noise: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

impl SensingArgs {
    fn sensing(&self) -> Result<Sensing> {
        let sensing = Sensing {
            velocity_noise: self.odometry_noise,
            imu: self.imu_rate.map(|rate_hz| ImuModel {
                rate_hz,
                acceleration_noise: self.imu_noise,
            }),
            law: if self.law == "plain" {
                LawKind::Plain
            } else {
                LawKind::Multirate
            },
            seed: self.seed,
            ..Sensing::default()
        };
        sensing
            .validate("")
            .map_err(|e| anyhow::anyhow!("bad sensing option: {e}"))?;
        Ok(sensing)
    }
}

fn describe_sensing(s: &Sensing) -> String {
    let mut text = String::new();
    if s.velocity_noise > 0.0 {
        text += &format!(" (σ_v {} m/s)", s.velocity_noise);
    }
    if let Some(imu) = &s.imu {
        text += &format!(
            ", IMU at {} Hz (σ_a {} m/s²)",
            imu.rate_hz, imu.acceleration_noise
        );
    }
    text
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
        #[command(flatten)]
        sensing: SensingArgs,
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
    /// Start the node suite (composed in one container by default; see --layout) and run it.
    Launch(Box<LaunchArgs>),
    /// The paper's light-vehicle step in lockstep, composed (every node in one container),
    /// loopback-only, recorded into a bag under `bags/`; prints the bag's path and its analysis.
    Demo {
        #[arg(long, default_value = "out/launch")]
        logs: PathBuf,
        /// Directory the demo's bag goes into.
        #[arg(long, default_value = "bags")]
        bags: PathBuf,
    },
    /// Recorded bags (a rosbag2 directory or a bare .mcap file).
    Bag {
        #[command(subcommand)]
        command: BagCommand,
    },
    /// Parameter files.
    Params {
        #[command(subcommand)]
        command: ParamsCommand,
    },
}

#[derive(clap::Args)]
struct LaunchArgs {
    /// ROS 2 parameter file(s); default: the built-in paper light vehicle.
    #[arg(long = "params")]
    params: Vec<PathBuf>,
    /// lockstep (deterministic) or realtime (paced by the wall clock); default lockstep for the
    /// simulated vehicle, as the parameter file says for an external one.
    #[arg(long)]
    mode: Option<String>,
    /// Lockstep: at most this many sim seconds per wall second (1 keeps the wall clock's pace,
    /// for a bag player or `ros2 topic pub`); default: as fast as the nodes go.
    #[arg(long)]
    real_time_factor: Option<f64>,
    /// Sim seconds to run; without it the suite runs until SIGINT/SIGTERM (Ctrl-C).
    #[arg(long)]
    duration: Option<f64>,
    /// composed (every node in one process, topics in-process), isolated (a process per node)
    /// or split (the plant in one process, the controllers in another).
    #[arg(long, default_value = "composed")]
    layout: String,
    /// simulated (uvss's plant) or external (your vehicle or simulator on `odometry` and
    /// `wrench`; the parameters come from `uvss params derive`).
    #[arg(long, default_value = "simulated")]
    vehicle: String,
    /// A topic remap FROM:=TO for every node (repeatable), as `--ros-args -r` gives one node:
    /// `--remap odometry:=/model/bluerov2/odometry`.
    #[arg(long = "remap")]
    remaps: Vec<String>,
    /// The suite's namespace (default /uuv): several suites, one per namespace, share a domain.
    #[arg(long)]
    namespace: Option<String>,
    /// Do not subscribe to the tuning states and odometry from the launcher (no step table;
    /// nothing read from outside the suite's processes, for benchmarks).
    #[arg(long)]
    no_observe: bool,
    /// Velocity step DOF=VALUE@SIM_SECONDS (repeatable), applied at that control step.
    #[arg(long = "step")]
    steps: Vec<String>,
    /// Publish a twist on cmd_vel from outside, DOF=VALUE@SIM_SECONDS (repeatable; other DOFs 0),
    /// as `ros2 topic pub` would.
    #[arg(long = "cmd-vel")]
    cmd_vel: Vec<String>,
    /// ideal (first-order), adaptive or nonadaptive; default: as the parameter file says.
    #[arg(long)]
    thrusters: Option<String>,
    /// Record the run into this bag directory.
    #[arg(long)]
    record: Option<PathBuf>,
    /// An argument for the recorder (repeatable): a topic, `-e`, a pattern, `--flush-interval`,
    /// `--max-bag-duration`, `--max-bag-size`.
    #[arg(long = "record-arg", allow_hyphen_values = true)]
    record_args: Vec<String>,
    /// Restart a node that dies; velocity controllers resume with the C they had.
    #[arg(long)]
    respawn: bool,
    /// Directory for the nodes' logs.
    #[arg(long, default_value = "out/launch")]
    logs: PathBuf,
    /// Print the per-DOF table as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum BagCommand {
    /// Topics, types, counts and duration, like `ros2 bag info`.
    Info {
        bag: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Every velocity step per DOF: rise, settling, overshoot, static error, and the tuning.
    Analyze {
        bag: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// PNG and SVG figures: every DOF's velocity, and per stepped DOF v against v_d, e, μ with
    /// μ_max and C on one time axis.
    Plot {
        bag: PathBuf,
        #[arg(long, default_value = "out/plot")]
        out: PathBuf,
    },
    /// One self-contained HTML page (info, step table, figures as inline SVG), for any browser
    /// offline.
    Report {
        bag: PathBuf,
        /// HTML file to write (default: `<bag>_report.html` beside the bag).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// One topic as a flat CSV (fields flattened), to a file or stdout.
    Export {
        bag: PathBuf,
        #[arg(long)]
        topic: String,
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Republish the bag on DDS with its recorded timing and QoS.
    Play {
        bag: PathBuf,
        /// Speed factor.
        #[arg(long, default_value_t = 1.0)]
        rate: f64,
        /// Topics to play (default: all).
        #[arg(long, num_args = 1..)]
        topics: Vec<String>,
        /// Publish /clock with the recorded times at this rate, Hz (100 if given without a value).
        #[arg(long, num_args = 0..=1, default_missing_value = "100")]
        clock: Option<f64>,
        /// Wait (up to 30 s) until every played topic has this many readers.
        #[arg(long, default_value_t = 0)]
        wait_readers: usize,
        /// `--ros-args` for the player node (namespace, remaps, domain).
        #[arg(long = "ros-arg", allow_hyphen_values = true)]
        ros_args: Vec<String>,
    },
    /// Turn an unfinished MCAP file (a killed recorder) into a clean bag of everything flushed.
    Recover {
        file: PathBuf,
        /// Bag directory to write (default: `<file stem>_recovered` beside the file).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum ParamsCommand {
    /// Print a preset as a ROS 2 parameter file.
    Dump {
        preset: String,
        /// The simulated plant's feedback at this rate, Hz (its physics as fine as at
        /// 1 kHz), and each velocity controller on the multirate law between messages.
        #[arg(long)]
        feedback_rate: Option<f64>,
    },
    /// Validate parameter files; a non-zero exit names the first bad parameter.
    Check { files: Vec<PathBuf> },
    /// Print every node's parameters for a vehicle uvss did not model, from a description of
    /// it (DOFs with inertia, drags and max force; the actuator's time constant; optionally its
    /// thrusters' TAM and limits): for `uvss launch --vehicle external`.
    Derive { description: PathBuf },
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
            sensing,
        } => paper_cmd(
            &out,
            rate,
            &sensing.sensing()?,
            json,
            light.as_deref(),
            heavy.as_deref(),
        )?,
        Command::Bench {
            steps,
            rate,
            vehicle,
            json,
        } => bench_cmd(&vehicle, rate, steps, json)?,
        Command::Launch(args) => {
            launch_and_report(*args)?;
        }
        Command::Demo { logs, bags } => demo_cmd(&bags, logs)?,
        Command::Bag { command } => match command {
            BagCommand::Info { bag, json } => uvss_cli::bag_cmd::info(&bag, json)?,
            BagCommand::Analyze { bag, json } => uvss_cli::bag_cmd::analyze_cmd(&bag, json)?,
            BagCommand::Plot { bag, out } => {
                for f in uvss_cli::bag_cmd::plot_cmd(&bag, &out)? {
                    println!("{}", f.display());
                }
            }
            BagCommand::Report { bag, out } => {
                let file = uvss_cli::bag_cmd::report_cmd(&bag, out.as_deref())?;
                println!("{}", file.display());
            }
            BagCommand::Export { bag, topic, out } => {
                uvss_cli::bag_cmd::export(&bag, &topic, out.as_deref())?
            }
            BagCommand::Play {
                bag,
                rate,
                topics,
                clock,
                wait_readers,
                ros_args,
            } => play_cmd(
                &bag,
                uvss_nodes::bag::play::PlayOptions {
                    rate,
                    topics,
                    clock_hz: clock,
                    wait_readers,
                    ros_args,
                },
            )?,
            BagCommand::Recover { file, out } => uvss_cli::bag_cmd::recover(&file, out.as_deref())?,
        },
        Command::Params { command } => match command {
            ParamsCommand::Dump {
                preset: name,
                feedback_rate,
            } => {
                let set = preset(&name)?;
                let text = match feedback_rate {
                    None => render_vehicle_set(&set)?,
                    Some(hz) => {
                        let suite = SuiteParams::default();
                        let substeps =
                            (f64::from(suite.plant_substeps) * suite.control_rate_hz / hz).round();
                        let suite = SuiteParams {
                            control_rate_hz: hz,
                            plant_substeps: substeps.clamp(1.0, 10_000.0) as u32,
                            ..suite
                        };
                        suite
                            .validate("--feedback-rate")
                            .map_err(anyhow::Error::from)?;
                        render_vehicle_set_with(&set.with_multirate_law(), &suite)?
                    }
                };
                print!("{text}")
            }
            ParamsCommand::Derive { description } => {
                let source = description.display().to_string();
                let text = std::fs::read_to_string(&description)
                    .with_context(|| format!("cannot read {source}"))?;
                let d = uvss_core::derive::parse(&source, &text)?;
                print!("{}", uvss_core::derive::render(&d, &source)?);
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

/// `uvss paper`: the paper's table in process, with its CSV and figures.
fn paper_cmd(
    out: &Path,
    rate: f64,
    sensing: &Sensing,
    json: bool,
    light: Option<&Path>,
    heavy: Option<&Path>,
) -> Result<()> {
    if !(rate.is_finite() && rate >= 10.0) {
        bail!("--rate {rate}: the control rate must be a number of at least 10 Hz");
    }
    let sets = paper_sets(light, heavy)?;
    let start = std::time::Instant::now();
    let bar = uvss_cli::progress::bar(PaperCase::all().len() as u64, "paper cases");
    let runs = run_paper(&sets, rate, sensing, &mut || bar.inc(1))?;
    bar.finish_and_clear();
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    for r in &runs {
        write_csv(&out.join(format!("{}.csv", r.case.file_stem())), r)?;
    }
    write_figures(
        out,
        &runs,
        [sets[0].velocity[0].mu_max, sets[1].velocity[0].mu_max],
    )?;
    let rows: Vec<PaperRow> = runs.iter().map(PaperRow::from).collect();
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", render_table(&rows));
        println!(
            "{} runs, odometry at {rate} Hz{}, {} law, in {:.2} s; CSV, PNG and SVG in {}",
            runs.len(),
            describe_sensing(sensing),
            sensing.law.name(),
            start.elapsed().as_secs_f64(),
            out.display()
        );
    }
    Ok(())
}

/// `uvss bench`: the in-process control loop's speed.
fn bench_cmd(vehicle: &str, rate: f64, steps: u64, json: bool) -> Result<()> {
    let set = if PRESET_NAMES.contains(&vehicle) {
        preset(vehicle)?
    } else {
        load_vehicle(Path::new(vehicle), &preset("paper_light")?)?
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
    Ok(())
}

/// `uvss demo`: the paper light vehicle's surge step, composed, recorded and analysed.
fn demo_cmd(bags: &Path, logs: PathBuf) -> Result<()> {
    // Two demos in one second would share a name, and a bag is never written over.
    let stamp = utc_stamp();
    let mut dir = bags.join(format!("demo_{stamp}"));
    let mut n = 1;
    while dir.exists() {
        n += 1;
        dir = bags.join(format!("demo_{stamp}_{n}"));
    }
    std::fs::create_dir_all(bags).with_context(|| format!("cannot create {}", bags.display()))?;
    launch_and_report(LaunchArgs {
        params: vec![],
        mode: Some("lockstep".into()),
        real_time_factor: None,
        duration: Some(5.0),
        layout: "composed".into(),
        vehicle: "simulated".into(),
        remaps: vec![],
        // The table comes from the bag.
        no_observe: true,
        namespace: None,
        steps: vec!["surge=-1.0@0.0".into()],
        cmd_vel: vec![],
        thrusters: Some("ideal".into()),
        record: Some(dir.clone()),
        record_args: vec![],
        respawn: false,
        logs,
        json: false,
    })?;
    println!("\nbag: {}\n", dir.display());
    uvss_cli::bag_cmd::analyze_cmd(&dir, false)?;
    Ok(())
}

/// `uvss bag play`: a bag back onto DDS.
fn play_cmd(bag: &Path, opts: uvss_nodes::bag::play::PlayOptions) -> Result<()> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let bar = uvss_cli::progress::bar(0, "playing");
    let r = runtime.block_on(uvss_nodes::bag::play::play_with(
        bag,
        &opts,
        &mut |n, total| {
            bar.set_length(total);
            bar.set_position(n);
        },
    ))?;
    bar.finish_and_clear();
    println!("played {} messages in {:.3} s", r.messages, r.wall_s);
    for (t, n) in r.per_topic {
        println!("  {t}: {n}");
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

/// `YYYYmmdd_HHMMSS` in UTC.
fn utc_stamp() -> String {
    let [y, m, d, hh, mm, ss] = uvss_bag::utc_now();
    format!("{y:04}{m:02}{d:02}_{hh:02}{mm:02}{ss:02}")
}

/// `DOF=VALUE@SECONDS` as a cmd_vel twist (that DOF set, the others 0) and its time.
fn parse_cmd_vel(s: &str) -> Result<(f64, [f64; 6])> {
    let step = uvss_core::control::spatial::parse_step(s)
        .map_err(|e| anyhow::anyhow!("--cmd-vel: {e}"))?;
    let mut v = [0.0; 6];
    v[step.dof] = step.value;
    Ok((step.at_s, v))
}

/// Launch the suite, then print each stepped DOF's step response and tuning.
fn launch_and_report(args: LaunchArgs) -> Result<()> {
    let json = args.json;
    let (opts, temp) = launch_options(args)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let report = runtime.block_on(launch(&opts));
    if let Some(t) = temp {
        let _ = std::fs::remove_file(t);
    }
    let report = report?;
    let recording = match &opts.record {
        Some(dir) => recording_summary(dir, &report)?,
        None => serde_json::Value::Null,
    };
    let rows = step_rows(&report, opts.duration_s);
    if json {
        print_json(&report, &rows, recording)
    } else {
        print_tables(&report, &rows, &recording);
        Ok(())
    }
}

/// The launcher's options from the command line, and the temporary parameter file of the
/// paper's light vehicle when none was given (to remove after the run).
fn launch_options(args: LaunchArgs) -> Result<(LaunchOptions, Option<PathBuf>)> {
    let LaunchArgs {
        mut params,
        mode,
        real_time_factor,
        duration,
        layout,
        vehicle,
        remaps,
        no_observe,
        namespace,
        steps,
        cmd_vel,
        thrusters,
        record,
        record_args,
        respawn,
        logs,
        json: _,
    } = args;
    let duration_s = duration.unwrap_or(f64::INFINITY);
    let layout: uvss_nodes::host::layout::Layout = layout.parse()?;
    let vehicle: uvss_nodes::launch::Vehicle = vehicle.parse()?;
    if vehicle == uvss_nodes::launch::Vehicle::External {
        if params.is_empty() {
            bail!("--vehicle external needs --params: the file `uvss params derive` makes");
        }
        if thrusters.is_some() {
            bail!("--thrusters is for the simulated vehicle; an external one gets thrust demands");
        }
    }
    let default_mode = (vehicle == uvss_nodes::launch::Vehicle::Simulated).then_some("lockstep");
    let run_mode = match mode.as_deref().or(default_mode) {
        Some("lockstep") => Some(RunMode::Lockstep),
        Some("realtime") => Some(RunMode::Realtime),
        Some(other) => bail!("--mode {other}: expected lockstep or realtime"),
        None => None,
    };
    if let Some(f) = real_time_factor {
        // The nodes' own rule, checked before anything starts.
        SuiteParams {
            run_mode: run_mode.unwrap_or(RunMode::Lockstep),
            real_time_factor: f,
            ..SuiteParams::default()
        }
        .validate("")
        .map_err(|e| anyhow::anyhow!("--real-time-factor {f}: {e}"))?;
    }
    let thrusters = thrusters.as_deref().map(parse_thrusters).transpose()?;
    let cmd_vel = cmd_vel
        .iter()
        .map(|s| parse_cmd_vel(s))
        .collect::<Result<Vec<_>>>()?;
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
        layout,
        vehicle,
        remaps,
        observe: !no_observe,
        progress: true,
        steps,
        thrusters,
        log_dir: Some(logs),
        extra_params: real_time_factor
            .map(|f| format!("real_time_factor:={f}"))
            .into_iter()
            .collect(),
        namespace,
        goal: None,
        cmd_vel,
        record,
        record_args,
        respawn,
        faults: vec![],
    };
    Ok((opts, temp))
}

/// A recording against what the nodes say they published, topic by topic: every topic in the
/// bag and every topic the recorder was given, so that one missing from the bag counts. A topic
/// no node of the suite published on (an external vehicle's odometry) has no published count.
fn recording_summary(dir: &Path, report: &LaunchReport) -> Result<serde_json::Value> {
    let bag = uvss_bag::Bag::open(dir)?;
    let mut counts: std::collections::BTreeMap<String, u64> = report
        .recorded_topics
        .iter()
        .map(|t| (t.clone(), 0))
        .collect();
    for t in bag.topics()? {
        counts.insert(t.name, t.count);
    }
    let topics: Vec<serde_json::Value> = counts
        .iter()
        .map(|(name, recorded)| {
            // Zero: the suite has a publisher there that sent nothing (the launcher's
            // `cmd_vel` when something else steps the vehicle).
            let sent = report.published.get(name).filter(|n| **n > 0);
            serde_json::json!({ "topic": name, "recorded": recorded, "published": sent })
        })
        .collect();
    let short: Vec<&serde_json::Value> = topics
        .iter()
        .filter(|t| !t["published"].is_null() && t["recorded"] != t["published"])
        .collect();
    Ok(serde_json::json!({
        "bag": dir.display().to_string(),
        // Of the topics the suite published, to compare with "published".
        "recorded": topics
            .iter()
            .filter(|t| !t["published"].is_null())
            .filter_map(|t| t["recorded"].as_u64())
            .sum::<u64>(),
        "published": topics.iter().filter_map(|t| t["published"].as_u64()).sum::<u64>(),
        "topics": topics,
        "topics_short": short,
        "recorder_cpu_share": report.recorder_cpu_share,
    }))
}

/// Each step of each DOF the launcher observed, measured.
fn step_rows(report: &LaunchReport, duration_s: f64) -> Vec<serde_json::Value> {
    let mut rows = Vec::new();
    for (i, dof) in DOF_NAMES.iter().enumerate() {
        let samples = report.samples(i);
        let cut = report.window_cut(i);
        for m in split_steps(&samples)
            .into_iter()
            // The first of a cut window is no setpoint change: nothing to measure there.
            .filter(|s| !(cut && std::ptr::eq(s.as_ptr(), samples.as_ptr())))
            .filter_map(|s| step_metrics(s, (duration_s / 3.0).min(2.0)))
        {
            rows.push(serde_json::json!({
                "dof": dof, "c_final": m.c_final, "mu_final": m.mu_final, "overshoot": m.overshoot,
                "static_error": m.static_error, "settle_time": m.settle_time, "cycles": m.cycles,
                "steps_recorded": samples.len(),
            }));
        }
    }
    rows
}

/// The whole report as JSON: the steps, the plant's summary, memory, C's drift, the recording.
fn print_json(
    report: &LaunchReport,
    rows: &[serde_json::Value],
    recording: serde_json::Value,
) -> Result<()> {
    let stats: serde_json::Value = report
        .plant_stats
        .as_deref()
        .and_then(|s| serde_json::from_str(s).ok())
        .unwrap_or(serde_json::Value::Null);
    // Memory over the run: the mean of its second minute against that of its last minute.
    let mean_rss = |from: f64, to: f64| {
        let v: Vec<f64> = report
            .rss_samples
            .iter()
            .filter(|(t, _)| *t >= from && *t < to)
            .map(|(_, b)| *b as f64)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let end = report.rss_samples.last().map_or(0.0, |(t, _)| *t);
    let memory = serde_json::json!({
        "second_minute_bytes": mean_rss(60.0, 120.0),
        "last_minute_bytes": mean_rss(end - 60.0, end + 1.0),
    });
    // C of each stepped DOF when its adaptation stopped, against C at the end of the run.
    let c_drift: Vec<serde_json::Value> = (0..6)
        .filter_map(|i| {
            let s = report.samples(i);
            let frozen = s.iter().find(|x| x.stopped)?;
            let last = s.last()?;
            Some(serde_json::json!({ "dof": DOF_NAMES[i], "c_frozen": frozen.c, "c_end": last.c }))
        })
        .collect();
    let all = serde_json::json!({ "steps": rows, "plant": stats, "peak_rss_bytes": report.peak_rss_bytes, "cpu_share": report.cpu_share, "memory": memory, "c_drift": c_drift, "recording": recording, "events": report.events });
    println!("{}", serde_json::to_string_pretty(&all)?);
    Ok(())
}

/// The report as Markdown tables and lines.
fn print_tables(report: &LaunchReport, rows: &[serde_json::Value], recording: &serde_json::Value) {
    if !rows.is_empty() {
        println!("| dof | C final | μ final | overshoot | static error | 2 % settling | cycles | steps |");
        println!("|---|---|---|---|---|---|---|---|");
    }
    for r in rows {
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
    if !recording.is_null() {
        // A recorder in a container shares its process's CPU figure: none of its own.
        let cpu = recording["recorder_cpu_share"].as_f64().map_or_else(
            || "the recorder in a container".to_string(),
            |c| format!("recorder CPU {:.1} % of one core", 100.0 * c),
        );
        println!(
            "recording: {} of {} published messages in {}; topics short: {}; {cpu}",
            recording["recorded"],
            recording["published"],
            recording["bag"].as_str().unwrap_or(""),
            recording["topics_short"].as_array().map_or(0, Vec::len),
        );
    }
    if let Some(stats) = &report.plant_stats {
        println!("plant: {}", stats.trim());
    }
    println!(
        "resident memory of the fourteen nodes, peak: {:.1} MB; their CPU {:.1} % of one core",
        report.peak_rss_bytes as f64 / 1e6,
        100.0 * report.cpu_share.unwrap_or(f64::NAN)
    );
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
