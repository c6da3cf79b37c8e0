//! The launcher: every node of the suite as a child process, an observer that records the
//! tuning state and odometry, clean shutdown, and a report of any child that died.

use std::path::{Path, PathBuf};
use std::process::Stdio;

use anyhow::{anyhow, bail, Context as _, Result};
use tokio::process::{Child, Command};
use uvss_core::param_file::RunMode;
use uvss_core::plant::DOF_NAMES;
use uvss_core::sim::metrics::Sample;
use uvss_msgs::{Odometry, TuningState};

use crate::host::layout::{self, Layout, Member, ProcessPlan};
use crate::node::shell;

mod fault_schedule;
mod observer;
mod progress;
mod run;
mod supervision;

use observer::Observer;
use run::{Run, Suite};

/// What drives the thrust in a launched suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Thrusters {
    /// First-order thrusters with pass-through thruster controllers.
    Ideal,
    /// The parameter file's rotor thrusters under adaptive control.
    Adaptive,
    /// The same rotors under the fixed nominal inversion.
    Nonadaptive,
}

/// Which vehicle the controllers drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Vehicle {
    /// uvss's plant simulator.
    #[default]
    Simulated,
    /// A vehicle of the user's, on `odometry` and `wrench`: the vehicle interface in the plant's
    /// place (with the thruster allocator when the parameters have a `thruster_allocator` block),
    /// controllers only for the DOFs `vehicle_interface.dofs` lists.
    External,
}

impl std::str::FromStr for Vehicle {
    type Err = anyhow::Error;

    fn from_str(s: &str) -> Result<Self> {
        Ok(match s {
            "simulated" => Vehicle::Simulated,
            "external" => Vehicle::External,
            other => bail!("--vehicle {other}: expected simulated or external"),
        })
    }
}

/// What an external vehicle's parameter files ask for: the DOFs controlled, and whether there
/// is a thruster allocator.
fn external_setup(params: &[PathBuf]) -> Result<([bool; 6], bool)> {
    let mut file = uvss_core::param_file::ParamFile::default();
    for p in params {
        let text =
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        file.merge(uvss_core::param_file::ParamFile::parse(
            &p.display().to_string(),
            &text,
        )?);
    }
    let interface: uvss_core::external::InterfaceParams = file.typed(
        "vehicle_interface",
        "",
        &uvss_core::external::InterfaceParams::default(),
    )?;
    interface.validate("vehicle_interface")?;
    let controlled =
        uvss_core::external::dof_indices(&interface.dofs, "vehicle_interface", "dofs")?;
    let allocate = file.nodes().any(|n| n == "thruster_allocator");
    Ok((controlled, allocate))
}

/// How to launch the suite.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    /// Directory of the node binaries.
    pub bin_dir: PathBuf,
    pub params: Vec<PathBuf>,
    pub run_mode: Option<RunMode>,
    /// Sim seconds to run; the plant stops there and the launcher shuts the suite down.
    /// Infinite: run until SIGINT/SIGTERM.
    pub duration_s: f64,
    /// Which nodes share a process.
    pub layout: Layout,
    /// The plant simulator, or a vehicle of the user's.
    pub vehicle: Vehicle,
    /// `FROM:=TO` topic remaps for every node (`-r`), e.g. `odometry:=/model/rov/odometry`.
    pub remaps: Vec<String>,
    /// Subscribe to the observed DOFs' tuning states and the odometry for the report (each a
    /// delivery out of the suite's process every step).
    pub observe: bool,
    /// Show the sim time, real-time factor and missed steps as the run goes (stderr).
    pub progress: bool,
    /// Scheduled steps `dof=value@seconds`, applied at their exact control step.
    pub steps: Vec<String>,
    pub thrusters: Option<Thrusters>,
    /// Where each node's log goes (`<node>.log`); `None` inherits the launcher's stderr.
    pub log_dir: Option<PathBuf>,
    /// Extra `-p name:=value` for every node.
    pub extra_params: Vec<String>,
    /// The suite's namespace (`-r __ns:=` for every node and the launcher's own); `None`: /uuv.
    pub namespace: Option<String>,
    /// A goal pose (x, y, z in `odom`, ENU; yaw) for the launcher to send once the suite runs.
    pub goal: Option<[f64; 4]>,
    /// Twists (linear xyz, angular xyz) the launcher publishes on `cmd_vel` once the odometry
    /// passes each sim time, s: from outside, as `ros2 topic pub` would, not step-exact.
    pub cmd_vel: Vec<(f64, [f64; 6])>,
    /// Record the run into this bag directory (a recorder node, started first and stopped
    /// last; every publisher waits for it).
    pub record: Option<PathBuf>,
    /// Extra arguments of the recorder (topics, `-e REGEX`, `--flush-interval S`).
    pub record_args: Vec<String>,
    /// Restart a node that dies (velocity controllers resume with the C they had; see
    /// `velocity_controller --state-dir`).
    pub respawn: bool,
    /// Signals to send to nodes during the run, for fault tests.
    pub faults: Vec<Fault>,
}

pub use crate::launch::fault_schedule::{Fault, FaultSignal, FaultWhen};

/// What a launch observed.
#[derive(Debug, Clone, Default)]
pub struct LaunchReport {
    /// Tuning state of each observed DOF (surge and every stepped one), one per control step, in
    /// step order; empty for the others.
    pub tuning: [Vec<TuningState>; 6],
    /// The plant's timing summary (JSON), when it wrote one.
    pub plant_stats: Option<String>,
    /// Everything the nodes wrote to `/rosout`: node name, level, message.
    pub rosout: Vec<(String, u8, String)>,
    /// Odometry, every 10 ms of sim time.
    pub odometry: Vec<Odometry>,
    /// Largest sum of the children's resident memory seen (sampled every 200 ms), bytes.
    pub peak_rss_bytes: u64,
    /// Messages each topic's publishers sent, summed over the nodes (from the `published:`
    /// line each node writes to its log when it stops; empty without a log directory).
    pub published: std::collections::BTreeMap<String, u64>,
    /// Tuning states received per observed DOF, repeats of resent steps included.
    pub tuning_received: [u64; 6],
    /// CPU time of the recorder over its wall time, in cores (0.25 = a quarter of one core),
    /// when it had its own process.
    pub recorder_cpu_share: Option<f64>,
    /// CPU time of all the suite's processes over the run's wall time, in cores.
    pub cpu_share: Option<f64>,
    /// Deaths, respawns and injected faults, in order.
    pub events: Vec<String>,
    /// Every status received on `/diagnostics`.
    pub diagnostics: Vec<uvss_msgs::DiagnosticStatus>,
    /// The children's summed resident memory over the run: (wall seconds since the plant
    /// started, bytes), every 200 ms.
    pub rss_samples: Vec<(f64, u64)>,
}

/// CPU time (user + system) of process `pid` from /proc, seconds.
fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the parenthesised command name; utime and stime are the 14th and 15th.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?;
    Some(ticks as f64 / rustix::param::clock_ticks_per_second() as f64)
}

/// Resident memory of process `pid` from /proc, bytes (0 when unreadable).
fn rss_bytes(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

impl LaunchReport {
    /// The tuning state of `dof` as metric samples.
    pub fn samples(&self, dof: usize) -> Vec<Sample> {
        uvss_bag::analyze::samples(&self.tuning[dof])
    }

    /// Whether the launcher let go of the first tuning states of `dof` (a run until stopped
    /// keeps a window): the first one kept is then where the window begins, not a setpoint
    /// change, and a step seen to start there was not measured from its start.
    pub fn window_cut(&self, dof: usize) -> bool {
        let kept = &self.tuning[dof];
        kept.first().is_some_and(|m| m.header.stamp.nanos() > 0)
            && self.tuning_received[dof] > kept.len() as u64
    }
}

/// A running process of the layout.
struct Process {
    plan: ProcessPlan,
    child: Child,
}

impl Process {
    fn pid(&self) -> Option<rustix::process::Pid> {
        self.child
            .id()
            .and_then(|p| rustix::process::Pid::from_raw(p as i32))
    }
}

/// The environment of the children: the caller's, with loopback-only discovery unless the ROS
/// variables already say what to do.
fn child_env(cmd: &mut Command) {
    if std::env::var_os("ROS_LOCALHOST_ONLY").is_none()
        && std::env::var_os("ROS_AUTOMATIC_DISCOVERY_RANGE").is_none()
    {
        cmd.env("ROS_LOCALHOST_ONLY", "1");
    }
}

fn spawn(opts: &LaunchOptions, plan: &ProcessPlan) -> Result<Process> {
    let mut ros_args = Vec::new();
    for p in &opts.params {
        ros_args.push("--params-file".to_string());
        ros_args.push(p.display().to_string());
    }
    for p in &opts.extra_params {
        ros_args.push("-p".to_string());
        ros_args.push(p.clone());
    }
    ros_args.extend(namespace_args(opts));
    let (path, args) = plan.command(&opts.bin_dir, &ros_args);
    let mut cmd = Command::new(&path);
    cmd.args(&args);
    child_env(&mut cmd);
    cmd.stdin(Stdio::null()).stdout(Stdio::null());
    match &opts.log_dir {
        Some(dir) => {
            let name = &plan.name;
            let log = std::fs::File::create(dir.join(format!("{name}.log")))
                .with_context(|| format!("cannot create the log of {name} in {}", dir.display()))?;
            cmd.stderr(log);
        }
        None => {
            cmd.stderr(Stdio::inherit());
        }
    }
    cmd.kill_on_drop(true);
    let child = cmd.spawn().with_context(|| {
        format!(
            "cannot start {} (build the node binaries first)",
            path.display()
        )
    })?;
    Ok(Process {
        plan: plan.clone(),
        child,
    })
}

/// `-r __ns:=NS` when the suite has a namespace of its own.
/// The namespace and the remaps, for every node and the launcher's own observer.
fn namespace_args(opts: &LaunchOptions) -> Vec<String> {
    opts.namespace
        .iter()
        .map(|ns| format!("__ns:={ns}"))
        .chain(opts.remaps.iter().cloned())
        .flat_map(|r| ["-r".to_string(), r])
        .collect()
}

/// The observed DOFs: surge and every DOF with a scheduled step.
fn observed_dofs(opts: &LaunchOptions) -> [bool; 6] {
    let mut observed = [false; 6];
    observed[0] = true;
    for s in &opts.steps {
        if let Ok(step) = uvss_core::control::spatial::parse_step(s) {
            observed[step.dof] = true;
        }
    }
    if !opts.observe {
        observed = [false; 6];
    }
    observed
}

/// The suite's nodes with their arguments, recorder first and plant last.
/// `external`: the DOFs controlled and whether to allocate, for an external vehicle.
fn members(
    opts: &LaunchOptions,
    observed: &[bool; 6],
    stats: &Path,
    state_dir: Option<&Path>,
    external: Option<([bool; 6], bool)>,
) -> Vec<Member> {
    let params = NodeParams::new(opts, external.is_some());
    let waits = RecorderWait::new(opts);
    let mut out = Vec::new();
    if let Some(dir) = &opts.record {
        let mut own = vec!["-o".to_string(), dir.display().to_string()];
        own.extend(opts.record_args.iter().cloned());
        out.push(member("recorder", "recorder", own, &params.common));
    }
    let controlled = external.map_or([true; 6], |(c, _)| c);
    for (i, d) in DOF_NAMES.iter().enumerate().filter(|(i, _)| controlled[*i]) {
        let readers = if observed[i] { "1" } else { "0" };
        let mut own = vec![
            "--dof".to_string(),
            (*d).to_string(),
            "--wait-state-readers".into(),
            readers.into(),
        ];
        if let Some(s) = state_dir {
            own.extend(["--state-dir".to_string(), s.display().to_string()]);
        }
        out.push(member(
            "velocity_controller",
            &format!("velocity_controller_{d}"),
            waits.add(own),
            &params.common,
        ));
        out.push(member(
            "thruster_controller",
            &format!("thruster_controller_{d}"),
            waits.add(vec!["--dof".into(), (*d).into()]),
            &params.thruster,
        ));
    }
    let dofs = controlled.iter().filter(|c| **c).count().to_string();
    out.push(member(
        "spatial_attitude_controller",
        "spatial_attitude_controller",
        waits.add(vec!["--wait-readers".into(), dofs]),
        &params.spatial,
    ));
    match external {
        Some((_, allocate)) => {
            if allocate {
                let kind = "thruster_allocator";
                out.push(member(kind, kind, waits.add(vec![]), &params.common));
            }
            let kind = "vehicle_interface";
            out.push(member(kind, kind, waits.add(vec![]), &params.common));
        }
        None => {
            let mut own = vec!["--stats".to_string(), stats.display().to_string()];
            if opts.duration_s.is_finite() {
                own.extend(["--duration".to_string(), format!("{}", opts.duration_s)]);
            }
            out.push(member(
                "plant_simulator",
                "plant_simulator",
                waits.add(own),
                &params.plant,
            ));
        }
    }
    out
}

fn member(kind: &str, name: &str, own: Vec<String>, params: &[String]) -> Member {
    Member {
        kind: kind.into(),
        name: name.into(),
        own,
        params: params.to_vec(),
    }
}

/// The `-p` parameters of the suite's nodes: what every node gets, and the plant's, thruster
/// controllers' and spatial controller's on top of it.
struct NodeParams {
    common: Vec<String>,
    plant: Vec<String>,
    thruster: Vec<String>,
    spatial: Vec<String>,
}

impl NodeParams {
    fn new(opts: &LaunchOptions, external: bool) -> Self {
        let mut common: Vec<String> = Vec::new();
        if let Some(mode) = opts.run_mode {
            common.push(format!(
                "run_mode:={}",
                match mode {
                    RunMode::Lockstep => "lockstep",
                    RunMode::Realtime => "realtime",
                }
            ));
        }
        if opts.layout == layout::Layout::Isolated {
            // Fifteen participants whose DDS traffic is most of two cores: at realtime priority
            // they took the machine from everything else (a Cyclone peer listed no node within
            // 5 s; under load the launcher saw a death 3 s late).
            common.push("thread_priority:=0".into());
        }
        let mut plant = common.clone();
        let mut thruster = common.clone();
        match opts.thrusters.filter(|_| !external) {
            Some(Thrusters::Ideal) => {
                for d in DOF_NAMES {
                    plant.push(format!("thrusters.{d}.model:=first_order"));
                }
                thruster.push("mode:=pass_through".into());
            }
            Some(Thrusters::Adaptive) => thruster.push("mode:=adaptive".into()),
            Some(Thrusters::Nonadaptive) => thruster.push("mode:=nonadaptive".into()),
            None => {}
        }
        let mut spatial = common.clone();
        if !opts.steps.is_empty() {
            let list: Vec<String> = opts.steps.iter().map(|s| format!("\"{s}\"")).collect();
            spatial.push(format!("schedule:=[{}]", list.join(", ")));
        }
        Self {
            common,
            plant,
            thruster,
            spatial,
        }
    }
}

/// What holds a publisher's first step until the recorder listens. Only when it records
/// everything, or with the pattern of what it records: a node cannot tell which of its topics
/// a selection leaves out (and would wait for ever on those).
struct RecorderWait {
    recording: bool,
    recorded: Option<String>,
}

impl RecorderWait {
    fn new(opts: &LaunchOptions) -> Self {
        Self {
            recording: opts.record.is_some(),
            recorded: recorded_pattern(&opts.record_args),
        }
    }

    /// `own`, a node's own arguments, with the wait added when the run records.
    fn add(&self, mut own: Vec<String>) -> Vec<String> {
        if self.recording {
            own.extend(["--wait-recorders".to_string(), "1".to_string()]);
            if let Some(re) = &self.recorded {
                own.extend(["--wait-recorders-for".to_string(), re.clone()]);
            }
        }
        own
    }
}

/// Flags (each with one value) that hold a node's first step until its readers listen, so that
/// a bag or an observer started with the suite has the run from step 0.
const START_WAITS: [&str; 4] = [
    "--wait-recorders",
    "--wait-recorders-for",
    "--wait-state-readers",
    "--wait-readers",
];

/// The plan of a process to start again after it died at `at` s of wall time, when the plant
/// had reached `sim_s` of sim time: a new bag beside the one a dead recorder left, a new plant
/// (at rest, step 0) for what is left of the run. A process without the plant rejoins a running
/// vehicle: its nodes do not wait for readers before they step (the vehicle needs its controller
/// back at once; a recorder that was itself restarting held a respawned controller for seconds).
/// A process with the plant starts the run afresh, and waits as at the start.
fn respawn_plan(plan: &ProcessPlan, duration_s: f64, at: f64, sim_s: f64) -> ProcessPlan {
    let mut plan = plan.clone();
    let rejoins = !plan.has("plant_simulator");
    for m in &mut plan.members {
        if rejoins {
            m.own = without_flags(&m.own, &START_WAITS);
        }
        let (flag, value) = match m.kind.as_str() {
            "recorder" => ("-o", None),
            "plant_simulator" => (
                "--duration",
                Some(format!("{}", (duration_s - sim_s).max(1.0))),
            ),
            _ => continue,
        };
        if let Some(i) = m.own.iter().position(|a| a == flag) {
            if let Some(v) = m.own.get_mut(i + 1) {
                *v = value.unwrap_or_else(|| format!("{v}_respawned_{at:.0}s"));
            }
        }
    }
    plan
}

/// `args` without each of `flags` and the value that follows it.
fn without_flags(args: &[String], flags: &[&str]) -> Vec<String> {
    let mut out = Vec::with_capacity(args.len());
    let mut args = args.iter();
    while let Some(a) = args.next() {
        if flags.contains(&a.as_str()) {
            args.next();
        } else {
            out.push(a.clone());
        }
    }
    out
}

/// Start the suite, run it for `opts.duration_s` sim seconds (or until SIGINT/SIGTERM when it is
/// infinite), shut it down and report.
pub async fn launch(opts: &LaunchOptions) -> Result<LaunchReport> {
    check(opts)?;
    if let Some(dir) = &opts.log_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    if std::env::var_os("ROS_LOCALHOST_ONLY").is_none()
        && std::env::var_os("ROS_AUTOMATIC_DISCOVERY_RANGE").is_none()
    {
        // Only this process and its children read it; set before any thread starts DDS.
        std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    }
    let external = match opts.vehicle {
        Vehicle::Simulated => None,
        Vehicle::External => Some(external_setup(&opts.params)?),
    };
    let mut observed = observed_dofs(opts);
    if let Some((controlled, _)) = external {
        // Every controlled DOF, and only these, has a tuning state: an external vehicle's steps
        // come on cmd_vel from anywhere, not from a schedule.
        observed = controlled.map(|c| c && opts.observe);
    }
    // Odometry, when something is timed by it or the run is observed.
    // (An external vehicle's run of a set duration ends by the odometry's sim time.)
    let needs_odometry = opts.observe
        || opts.goal.is_some()
        || !opts.cmd_vel.is_empty()
        || !opts.faults.is_empty()
        || (external.is_some() && opts.duration_s.is_finite());
    let observer = Observer::open(opts, &observed, needs_odometry)?;
    let mut suite = Suite::start(opts, &observed, external)?;
    let mut run = Run::new(opts, external.is_some(), &observer, &suite);
    run.until_done(&observer, &mut suite).await;
    run.finish(&observer, suite).await
}

/// The options' own errors, found before anything starts.
fn check(opts: &LaunchOptions) -> Result<()> {
    for s in &opts.steps {
        uvss_core::control::spatial::parse_step(s).map_err(|e| anyhow!("--step: {e}"))?;
    }
    for r in &opts.remaps {
        if !r
            .split_once(":=")
            .is_some_and(|(a, b)| !a.is_empty() && !b.is_empty())
        {
            bail!("--remap {r}: expected FROM:=TO");
        }
    }
    if opts.duration_s.is_nan() || opts.duration_s <= 0.0 {
        bail!(
            "--duration {}: must be a positive number of seconds",
            opts.duration_s
        );
    }
    Ok(())
}

/// The topics a recorder with arguments `args` records, as one regular expression over
/// resolved names; `None` when it records every suite topic. Relative names are taken in the
/// default namespace.
fn recorded_pattern(args: &[String]) -> Option<String> {
    let mut parts = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            // Options with a value that is not a topic.
            "--flush-interval" | "-d" | "--max-bag-duration" | "-b" | "--max-bag-size" => {
                it.next();
            }
            "-e" | "--regex" => parts.extend(it.next().map(|re| format!("(?:{re})"))),
            "-a" | "--all" => return None,
            name => {
                let full = if name.starts_with('/') {
                    name.to_string()
                } else {
                    format!("{}/{name}", shell::DEFAULT_NAMESPACE)
                };
                parts.push(format!("^{}$", regex_lite::escape(&full)));
            }
        }
    }
    (!parts.is_empty()).then(|| parts.join("|"))
}

/// The directory of the running executable, where cargo puts the node binaries.
pub fn sibling_bin_dir() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot find the running executable")?;
    let dir = exe
        .parent()
        .ok_or_else(|| anyhow!("executable has no directory"))?;
    // Test binaries live in target/<profile>/deps.
    if dir.file_name().is_some_and(|n| n == "deps") {
        return Ok(dir.parent().unwrap_or(Path::new(".")).to_path_buf());
    }
    Ok(dir.to_path_buf())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::respawn_plan;
    use super::run::published_counts;
    use crate::host::layout::{Member, ProcessPlan};

    fn plan(kinds: &[&str]) -> ProcessPlan {
        let own = |kind: &str| {
            let mut own = vec!["--dof".to_string(), "surge".into()];
            own.extend(["--wait-recorders", "1", "--wait-state-readers", "1"].map(String::from));
            if kind == "plant_simulator" {
                own.extend(["--duration", "10"].map(String::from));
            }
            own
        };
        ProcessPlan {
            name: "p".into(),
            members: kinds
                .iter()
                .map(|k| Member {
                    kind: (*k).into(),
                    name: (*k).into(),
                    own: own(k),
                    params: vec![],
                })
                .collect(),
        }
    }

    #[test]
    fn a_node_rejoining_a_running_vehicle_waits_for_no_readers() {
        let again = respawn_plan(&plan(&["velocity_controller"]), 10.0, 4.0, 4.0);
        assert_eq!(again.members[0].own, ["--dof", "surge"]);
        // With the plant the run starts afresh: the waits stay, the plant runs what is left.
        let again = respawn_plan(
            &plan(&["velocity_controller", "plant_simulator"]),
            10.0,
            4.0,
            3.0,
        );
        assert_eq!(
            again.members[0].own,
            plan(&["velocity_controller"]).members[0].own
        );
        assert_eq!(again.members[1].own.last().unwrap(), "7");
    }

    #[test]
    fn a_window_that_lost_the_runs_start_is_cut() {
        let state = |k: u64| uvss_msgs::TuningState {
            header: crate::ros::stamp::header(k, 1000.0, "base_link"),
            ..Default::default()
        };
        let mut report = super::LaunchReport::default();
        report.tuning[0] = (0..10).map(state).collect();
        report.tuning_received[0] = 10;
        assert!(!report.window_cut(0), "everything kept");
        report.tuning[0].drain(..4);
        assert!(report.window_cut(0), "the first four let go");
        report.tuning[1] = (0..10).map(state).collect();
        report.tuning_received[1] = 12;
        assert!(
            !report.window_cut(1),
            "repeats deduplicated, the start kept"
        );
    }

    #[test]
    fn publish_counts_come_from_this_runs_logs_only() {
        let dir = std::env::temp_dir().join(format!("uvss-counts-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("container.log"), "x\npublished: /a=3 /b=4\n").unwrap();
        // Left by an earlier run of another layout in the same directory.
        std::fs::write(dir.join("controllers.log"), "published: /a=100\n").unwrap();
        let counts = published_counts(&dir, ["container", "plant_simulator"].into_iter());
        assert_eq!(counts.get("/a"), Some(&3));
        assert_eq!(counts.get("/b"), Some(&4));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
