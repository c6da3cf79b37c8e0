//! The launcher: every node of the suite as a child process, an observer that records the
//! tuning state and odometry, clean shutdown, and a report of any child that died.

use std::path::{Path, PathBuf};
use std::pin::pin;
use std::process::Stdio;
use std::time::Duration;

use crate::fault_schedule::FaultSchedule;
use anyhow::{anyhow, bail, Context as _, Result};
use futures::stream::{select_all, StreamExt};
use tokio::process::{Child, Command};
use uvss_core::param_file::RunMode;
use uvss_core::plant::DOF_NAMES;
use uvss_core::sim::metrics::Sample;
use uvss_msgs::{DiagnosticStatus, Header, Log, Odometry, Pose, PoseStamped, TuningState};

use crate::layout::{self, Layout, Member, ProcessPlan};
use crate::shell::{self, Diagnostics, Shell};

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

pub use crate::fault_schedule::{Fault, FaultSignal, FaultWhen};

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

/// What the launcher tells `/diagnostics` about the nodes it supervises: every death, respawn
/// and injected fault as it happens, and once a second a summary (ERROR while a node is dead).
#[derive(Default)]
struct Supervision {
    /// Events not yet published, with their levels.
    pending: Vec<(u8, String)>,
    deaths: u64,
    respawns: u64,
    /// Nodes dead and not respawned.
    dead: std::collections::BTreeSet<String>,
}

impl Supervision {
    /// Note an event for the report and for `/diagnostics`.
    fn event(&mut self, events: &mut Vec<String>, level: u8, text: String) {
        events.push(text.clone());
        self.pending.push((level, text));
    }

    fn died(
        &mut self,
        events: &mut Vec<String>,
        at: f64,
        node: &str,
        status: impl std::fmt::Display,
    ) {
        self.deaths += 1;
        self.event(
            events,
            DiagnosticStatus::ERROR,
            format!("{at:.3} s: {node} died: {status}"),
        );
    }

    fn respawned(&mut self, events: &mut Vec<String>, at: f64, node: &str) {
        self.respawns += 1;
        self.event(
            events,
            DiagnosticStatus::OK,
            format!("{at:.3} s: {node} respawned"),
        );
    }

    fn summary(&self, nodes: usize) -> (u8, String) {
        if self.dead.is_empty() {
            (DiagnosticStatus::OK, format!("{nodes} nodes running"))
        } else {
            let dead: Vec<&str> = self.dead.iter().map(String::as_str).collect();
            (
                DiagnosticStatus::ERROR,
                format!("dead: {}", dead.join(", ")),
            )
        }
    }

    fn values(&self) -> Vec<(&'static str, String)> {
        vec![
            ("deaths", self.deaths.to_string()),
            ("respawns", self.respawns.to_string()),
        ]
    }

    /// Publish the pending events, each as its own status.
    async fn publish_pending(&mut self, diagnostics: &Diagnostics, shell: &Shell) {
        let values = self.values();
        for (level, text) in self.pending.drain(..) {
            diagnostics
                .publish(shell, crate::stamp::wall(), level, &text, &values)
                .await;
        }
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

/// Sends a fault's signal to the process its node runs in, and reports it.
fn inject(
    fault: &Fault,
    processes: &[Process],
    supervision: &mut Supervision,
    events: &mut Vec<String>,
    failure: &mut Option<String>,
) {
    match processes
        .iter()
        .find(|p| p.plan.members.iter().any(|m| m.name == fault.node))
    {
        Some(p) => {
            signal(p, fault.signal.signal());
            let text = format!("{}: {:?} {}", fault.when, fault.signal, fault.node);
            supervision.event(events, DiagnosticStatus::WARN, text);
        }
        None => *failure = Some(format!("fault for {}: no such running node", fault.node)),
    }
}

fn signal(process: &Process, signal: rustix::process::Signal) {
    if let Some(pid) = process.pid() {
        let _ = rustix::process::kill_process(pid, signal);
    }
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
    let mut plant_params = common.clone();
    let mut thruster_params = common.clone();
    match opts.thrusters.filter(|_| external.is_none()) {
        Some(Thrusters::Ideal) => {
            for d in DOF_NAMES {
                plant_params.push(format!("thrusters.{d}.model:=first_order"));
            }
            thruster_params.push("mode:=pass_through".into());
        }
        Some(Thrusters::Adaptive) => thruster_params.push("mode:=adaptive".into()),
        Some(Thrusters::Nonadaptive) => thruster_params.push("mode:=nonadaptive".into()),
        None => {}
    }
    let member = |kind: &str, name: &str, own: Vec<String>, params: &[String]| Member {
        kind: kind.into(),
        name: name.into(),
        own,
        params: params.to_vec(),
    };
    let mut out = Vec::new();
    // Publishers wait for the recorder only when it records everything: a node cannot tell
    // which of its topics a selection leaves out (and would wait for ever on those).
    let recorded = recorded_pattern(&opts.record_args);
    let wait_recorders = |mut own: Vec<String>| {
        if opts.record.is_some() {
            own.extend(["--wait-recorders".to_string(), "1".to_string()]);
            if let Some(re) = &recorded {
                own.extend(["--wait-recorders-for".to_string(), re.clone()]);
            }
        }
        own
    };
    if let Some(dir) = &opts.record {
        let mut own = vec!["-o".to_string(), dir.display().to_string()];
        own.extend(opts.record_args.iter().cloned());
        out.push(member("recorder", "recorder", own, &common));
    }
    let controlled = external.map_or([true; 6], |(c, _)| c);
    for (i, d) in DOF_NAMES.iter().enumerate() {
        if !controlled[i] {
            continue;
        }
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
            wait_recorders(own),
            &common,
        ));
        out.push(member(
            "thruster_controller",
            &format!("thruster_controller_{d}"),
            wait_recorders(vec!["--dof".into(), (*d).into()]),
            &thruster_params,
        ));
    }
    let mut sac_params = common.clone();
    if !opts.steps.is_empty() {
        let list: Vec<String> = opts.steps.iter().map(|s| format!("\"{s}\"")).collect();
        sac_params.push(format!("schedule:=[{}]", list.join(", ")));
    }
    out.push(member(
        "spatial_attitude_controller",
        "spatial_attitude_controller",
        wait_recorders(vec![
            "--wait-readers".into(),
            controlled.iter().filter(|c| **c).count().to_string(),
        ]),
        &sac_params,
    ));
    if let Some((_, allocate)) = external {
        if allocate {
            out.push(member(
                "thruster_allocator",
                "thruster_allocator",
                wait_recorders(vec![]),
                &common,
            ));
        }
        out.push(member(
            "vehicle_interface",
            "vehicle_interface",
            wait_recorders(vec![]),
            &common,
        ));
        return out;
    }
    let mut plant_own = vec!["--stats".to_string(), stats.display().to_string()];
    if opts.duration_s.is_finite() {
        plant_own.extend(["--duration".to_string(), format!("{}", opts.duration_s)]);
    }
    out.push(member(
        "plant_simulator",
        "plant_simulator",
        wait_recorders(plant_own),
        &plant_params,
    ));
    out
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

/// The plant's progress from its `/diagnostics`: step and missed steps.
fn plant_progress(status: &uvss_msgs::DiagnosticStatus, namespace: &str) -> Option<(u64, u64)> {
    if status.name != format!("{}/plant_simulator", namespace.trim_end_matches('/')) {
        return None;
    }
    let value = |k: &str| {
        status
            .values
            .iter()
            .find(|v| v.key == k)
            .and_then(|v| v.value.parse::<u64>().ok())
    };
    Some((value("step")?, value("missed_steps")?))
}

/// Keep at most `cap` of the newest entries of `v` (an unbounded run keeps a window).
fn keep_newest<T>(v: &mut Vec<T>, cap: usize) {
    if v.len() > cap {
        v.drain(..v.len() - cap / 2);
    }
}

/// After the plant is done, how long the observer waits at most for the controllers' last
/// tuning states.
const TUNING_DRAIN: Duration = Duration::from_secs(3);

/// The sim time of the plant's last step, from the summary it writes when done, ns.
fn plant_final_ns(stats: &std::path::Path) -> Option<u64> {
    let text = std::fs::read_to_string(stats).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let s = v.get("sim_seconds")?.as_f64()?;
    // Stamps are whole nanoseconds of k / rate; the summary prints six decimals.
    Some((s * 1e9 - 1e3).max(0.0) as u64)
}

/// Start the suite, run it for `opts.duration_s` sim seconds (or until SIGINT/SIGTERM when it is
/// infinite), shut it down and report.
pub async fn launch(opts: &LaunchOptions) -> Result<LaunchReport> {
    if let Some(dir) = &opts.log_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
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
    let until_stopped = opts.duration_s.is_infinite();
    // The observer: a node of our own that records what the controllers publish.
    if std::env::var_os("ROS_LOCALHOST_ONLY").is_none()
        && std::env::var_os("ROS_AUTOMATIC_DISCOVERY_RANGE").is_none()
    {
        // Only this process and its children read it; set before any thread starts DDS.
        std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    }
    let mut own_args = vec!["--ros-args".to_string()];
    own_args.extend(namespace_args(opts));
    // A participant of this launch's own, closed with the observer: what an earlier launch in
    // this process observed stays with that one's (see `release_context`).
    shell::release_context();
    let (mut observer, _) = Shell::start("uvss_launcher", own_args)?;
    shell::release_context();
    // Each observed tuning state is one more delivery out of the suite's process per step.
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
    let subs: Vec<(usize, shell::Sub<TuningState>)> = DOF_NAMES
        .iter()
        .enumerate()
        .filter(|(i, _)| observed[*i])
        .map(|(i, d)| {
            observer
                .subscription(&format!("{d}/tuning_state"))
                .map(|s| (i, s))
        })
        .collect::<Result<_>>()?;
    let rosout_sub = observer.subscription_with::<Log>(
        "/rosout",
        shell::reliable_qos().history(ros2_client::qos::History::KeepLast { depth: 1000 }),
    )?;
    // Odometry, when something is timed by it or the run is observed.
    // (An external vehicle's run of a set duration ends by the odometry's sim time.)
    let needs_odometry = opts.observe
        || opts.goal.is_some()
        || !opts.cmd_vel.is_empty()
        || !opts.faults.is_empty()
        || (external.is_some() && !until_stopped);
    let odometry_sub = needs_odometry
        .then(|| observer.subscription::<Odometry>("odometry"))
        .transpose()?;
    let diagnostics_sub = observer.subscription_with::<uvss_msgs::DiagnosticArray>(
        "/diagnostics",
        shell::reliable_qos().history(ros2_client::qos::History::KeepLast { depth: 100 }),
    )?;
    let goal_pub = observer.publisher::<PoseStamped>("goal_pose")?;
    let cmd_pub = observer.publisher::<uvss_msgs::Twist>("cmd_vel")?;
    let launch_diagnostics = observer.diagnostics()?;
    observer.spawn_spinner()?;

    let stats = std::env::temp_dir().join(format!("uvss-plant-stats-{}.json", std::process::id()));
    let _ = std::fs::remove_file(&stats);
    // With respawn, velocity controllers keep their C in a state directory fresh for this run.
    let state_dir = opts.respawn.then(|| {
        opts.log_dir
            .clone()
            .unwrap_or_else(std::env::temp_dir)
            .join(format!("state-{}", std::process::id()))
    });
    if let Some(dir) = &state_dir {
        let _ = std::fs::remove_dir_all(dir);
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the state directory {}", dir.display()))?;
    }
    let plans = layout::plan(
        opts.layout,
        members(opts, &observed, &stats, state_dir.as_deref(), external),
    );
    let node_count: usize = plans.iter().map(|p| p.members.len()).sum();
    let mut processes: Vec<Process> = plans
        .iter()
        .map(|p| spawn(opts, p))
        .collect::<Result<_>>()?;
    let suite_started = tokio::time::Instant::now();
    let cpu_at_start: f64 = processes
        .iter()
        .filter_map(|p| p.child.id())
        .filter_map(cpu_seconds)
        .sum();

    let mut report = LaunchReport::default();
    let mut streams = pin!(select_all(subs.iter().map(|(i, s)| {
        let i = *i;
        s.async_stream().map(move |r| (i, r)).boxed_local()
    })));
    let mut rosout = pin!(rosout_sub.async_stream());
    let mut odometry: shell::SubStream<'_, Odometry> = match &odometry_sub {
        Some(s) => Box::pin(s.async_stream()),
        None => Box::pin(futures::stream::pending()),
    };
    let mut diagnostics = pin!(diagnostics_sub.async_stream());
    let mut faults = FaultSchedule::new(&opts.faults);
    let realtime = opts.run_mode == Some(RunMode::Realtime);
    // Realtime, no respawn: when the plant died, the run still lasts until then.
    let mut plant_dead_until: Option<tokio::time::Instant> = None;
    let mut goal_pending = opts.goal;
    let mut cmd_pending: std::collections::VecDeque<(f64, [f64; 6])> =
        opts.cmd_vel.iter().copied().collect();
    let mut shutdown = pin!(shell::shutdown_signal());
    let mut failure: Option<String> = None;
    let mut plant_done = false;
    // The newest sim time the odometry showed (when the launcher reads it).
    let mut sim_s: Option<f64> = None;
    // Once the plant is done: until when the observer waits for the last tuning states, and
    // the stamp of the plant's last step (from its summary, read until read whole).
    let mut drain_until: Option<tokio::time::Instant> = None;
    let mut last_ns: Option<u64> = None;
    let mut newest_tuning_ns: [Option<u64>; 6] = [None; 6];
    let mut progress = Progress::new(opts.progress, opts.run_mode, observer.suite.control_rate_hz);
    // One timer for the whole run: a sleep made anew in every turn of the loop would never
    // fire while messages keep arriving.
    let mut housekeeping = tokio::time::interval(Duration::from_millis(200));
    housekeeping.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    // The plant's end is looked for more often: the 200 ms tick made every run end about
    // 100 ms late (a tenth of `uvss demo`).
    let mut done_check = tokio::time::interval(Duration::from_millis(20));
    done_check.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut supervision = Supervision::default();
    let mut summary_tick = Diagnostics::interval();
    // An unbounded run keeps a window of what it observed, not all of it.
    let caps = Caps::new(until_stopped, observer.suite.control_rate_hz, node_count);
    loop {
        supervision
            .publish_pending(&launch_diagnostics, &observer)
            .await;
        tokio::select! {
            _ = summary_tick.tick() => {
                let (level, message) = supervision.summary(node_count);
                launch_diagnostics.publish(&observer, crate::stamp::wall(), level, &message, &supervision.values()).await;
                progress.show();
            }
            _ = &mut shutdown => {
                if !until_stopped {
                    failure = Some("interrupted".into());
                }
                break;
            }
            _ = tokio::time::sleep_until(plant_dead_until.unwrap_or_else(tokio::time::Instant::now)), if plant_dead_until.is_some() => break,
            Some((i, r)) = streams.next() => {
                if let Ok((m, _)) = r {
                    newest_tuning_ns[i] = newest_tuning_ns[i].max(Some(m.header.stamp.nanos()));
                    report.tuning[i].push(m);
                    report.tuning_received[i] += 1;
                    keep_newest(&mut report.tuning[i], caps.tuning);
                }
            }
            Some(Ok((m, _))) = diagnostics.next() => {
                for s in &m.status {
                    if let Some((step, missed)) = plant_progress(s, observer.resolver.namespace()) {
                        progress.plant = Some((step, missed, suite_started.elapsed().as_secs_f64()));
                    }
                }
                for s in &m.status {
                    for f in faults.diagnosed(&s.name, &s.message) {
                        inject(&f, &processes, &mut supervision, &mut report.events, &mut failure);
                    }
                }
                report.diagnostics.extend(m.status);
                keep_newest(&mut report.diagnostics, caps.diagnostics);
            }
            Some(r) = rosout.next() => {
                if let Ok((m, _)) = r {
                    for f in faults.logged(&m.name, &m.msg) {
                        inject(&f, &processes, &mut supervision, &mut report.events, &mut failure);
                    }
                    report.rosout.push((m.name, m.level, m.msg));
                    keep_newest(&mut report.rosout, caps.rosout);
                }
            }
            Some(r) = odometry.next() => {
                if let Ok((m, _)) = r {
                    sim_s = Some(m.header.stamp.seconds());
                    if external.is_some() && m.header.stamp.seconds() >= opts.duration_s && !plant_done {
                        // The vehicle's sim time is the run's: done at its duration.
                        plant_done = true;
                        last_ns = Some(m.header.stamp.nanos());
                    }
                    for f in faults.at_sim_time(m.header.stamp.seconds()) {
                        inject(&f, &processes, &mut supervision, &mut report.events, &mut failure);
                    }
                    let ready = stamp_ms(&m) >= 100 && goal_pub.readers() > 0;
                    if let Some(g) = goal_pending.filter(|_| ready) {
                        goal_pending = None;
                        let (s, c) = (0.5 * g[3]).sin_cos();
                        let pose = Pose {
                            position: uvss_msgs::Point { x: g[0], y: g[1], z: g[2] },
                            orientation: uvss_msgs::Quaternion { x: 0.0, y: 0.0, z: s, w: c },
                        };
                        let _ = goal_pub.publish(PoseStamped { header: Header { stamp: m.header.stamp, frame_id: "odom".into() }, pose }).await;
                    }
                    while let Some((at, v)) = cmd_pending.front().copied() {
                        if m.header.stamp.seconds() < at || cmd_pub.readers() == 0 {
                            break;
                        }
                        cmd_pending.pop_front();
                        let _ = cmd_pub.publish(crate::node_util::array_twist(&v)).await;
                    }
                    if opts.observe && stamp_ms(&m).is_multiple_of(10) {
                        report.odometry.push(m);
                        keep_newest(&mut report.odometry, caps.odometry);
                    }
                }
            }
            _ = housekeeping.tick() => {
                let rss: u64 = processes.iter().filter_map(|p| p.child.id()).map(rss_bytes).sum();
                report.peak_rss_bytes = report.peak_rss_bytes.max(rss);
                report.rss_samples.push((suite_started.elapsed().as_secs_f64(), rss));
                keep_newest(&mut report.rss_samples, caps.rss);
                for p in processes.iter_mut() {
                    // (A dead process stays dead: report it once.)
                    if supervision.dead.contains(&p.plan.name) {
                        continue;
                    }
                    let Ok(Some(status)) = p.child.try_wait() else { continue };
                    let plant_only = p.plan.members.iter().all(|m| m.kind == "plant_simulator");
                    if status.success() && plant_only {
                        plant_done = true;
                        supervision.dead.insert(p.plan.name.clone());
                        continue;
                    }
                    let at = suite_started.elapsed().as_secs_f64();
                    supervision.died(&mut report.events, at, &p.plan.name, status);
                    if !realtime {
                        // Lockstep cannot go on without it.
                        failure.get_or_insert(format!("{} died: {status}", p.plan.name));
                    } else if opts.respawn {
                        match spawn(opts, &respawn_plan(&p.plan, opts.duration_s, at, sim_s.unwrap_or(at))) {
                            Ok(again) => {
                                *p = again;
                                supervision.respawned(&mut report.events, at, &p.plan.name);
                            }
                            Err(e) => failure = Some(format!("cannot respawn {}: {e:#}", p.plan.name)),
                        }
                    } else {
                        // The rest keep running (their watchdogs see it) until the run's end.
                        supervision.dead.insert(p.plan.name.clone());
                        if p.plan.has("plant_simulator") {
                            plant_dead_until = Some(suite_started + Duration::from_secs_f64(opts.duration_s.min(1e6) + 2.0));
                        }
                    }
                }
                if failure.is_some() { break; }
            }
            _ = done_check.tick() => {
                // The plant writes its summary when it has run its duration.
                plant_done |= stats.exists();
                if plant_done {
                    // Done when every observed controller's tuning state of the plant's last
                    // step is in (a reliable sample lost on the way waits for its writer's next
                    // heartbeat), or after a bounded wait (a controller may be dead or stopped).
                    let deadline = *drain_until.get_or_insert_with(|| tokio::time::Instant::now() + TUNING_DRAIN);
                    last_ns = last_ns.or_else(|| plant_final_ns(&stats));
                    let all_in = last_ns.is_some_and(|last| subs.iter().all(|(i, _)| newest_tuning_ns[*i].is_some_and(|n| n >= last)));
                    if all_in || tokio::time::Instant::now() >= deadline {
                        break;
                    }
                }
            }
        }
    }
    progress.finish();
    supervision
        .publish_pending(&launch_diagnostics, &observer)
        .await;
    let wall = suite_started.elapsed().as_secs_f64();
    let cpu: f64 = processes
        .iter()
        .filter_map(|p| p.child.id())
        .filter_map(cpu_seconds)
        .sum();
    report.cpu_share = Some((cpu - cpu_at_start) / wall);
    report.recorder_cpu_share = processes
        .iter()
        .find(|p| p.plan.members.len() == 1 && p.plan.has("recorder"))
        .and_then(|p| p.child.id())
        .and_then(cpu_seconds)
        .map(|c| c / wall);
    if let Some(f) = faults.unfired().next() {
        failure.get_or_insert(format!(
            "fault never fired ({}): {:?} {}",
            f.when, f.signal, f.node
        ));
    }
    stop(&mut processes, &mut failure).await;
    if let Some(dir) = &opts.log_dir {
        report.published = published_counts(dir, processes.iter().map(|p| p.plan.name.as_str()));
    }
    // The launcher's own publications (its /diagnostics, cmd_vel, goal_pose) count too.
    for (topic, n) in observer.published_counts() {
        *report.published.entry(topic).or_insert(0) += n;
    }
    report.plant_stats = std::fs::read_to_string(&stats).ok();
    let _ = std::fs::remove_file(&stats);
    for t in report.tuning.iter_mut() {
        t.sort_by_key(|m| m.header.stamp.nanos());
        t.dedup_by_key(|m| m.header.stamp.nanos());
    }
    if let Some(f) = failure {
        bail!(
            "{f}{}",
            opts.log_dir
                .as_ref()
                .map(|d| format!(" (node logs in {})", d.display()))
                .unwrap_or_default()
        );
    }
    Ok(report)
}

/// How much of each observed series an unbounded run keeps: its last two minutes.
const WINDOW_S: f64 = 120.0;

/// The most entries of each observed series the launcher keeps (a window of [`WINDOW_S`] at
/// each series' rate, in an unbounded run; everything otherwise). One count for all series
/// kept twenty minutes of odometry (stored every 10 ms) and hours of diagnostics: the launcher
/// grew by 5 MB a minute after its first two.
struct Caps {
    tuning: usize,
    odometry: usize,
    diagnostics: usize,
    rosout: usize,
    rss: usize,
}

impl Caps {
    fn new(until_stopped: bool, control_rate_hz: f64, nodes: usize) -> Self {
        let window = |hz: f64| (WINDOW_S * hz).ceil() as usize;
        if !until_stopped {
            return Self {
                tuning: usize::MAX,
                odometry: usize::MAX,
                diagnostics: usize::MAX,
                rosout: usize::MAX,
                rss: usize::MAX,
            };
        }
        let diagnostics_hz = 1.0 / shell::DIAGNOSTICS_PERIOD.as_secs_f64();
        Self {
            tuning: window(control_rate_hz),
            odometry: window(100.0), // every 10 ms of sim time
            // A status per node and the launcher's summary per period.
            diagnostics: window(diagnostics_hz * (nodes + 1) as f64),
            rosout: 10_000,   // log lines: no rate; the newest ten thousand
            rss: window(5.0), // the 200 ms housekeeping tick
        }
    }
}

/// SIGTERM to every process: those without a recorder first, then those with one, once every
/// publisher outside them is gone, so that it drains what they sent and finishes the bag.
async fn stop(processes: &mut [Process], failure: &mut Option<String>) {
    for recorders in [false, true] {
        let group = |p: &Process| p.plan.has("recorder") == recorders;
        for p in processes.iter().filter(|p| group(p)) {
            signal(p, rustix::process::Signal::TERM);
            // A process a fault left stopped handles its SIGTERM only once continued.
            signal(p, rustix::process::Signal::CONT);
        }
        let patience = Duration::from_secs(if recorders { 20 } else { 5 });
        for p in processes.iter_mut().filter(|p| group(p)) {
            match tokio::time::timeout(patience, p.child.wait()).await {
                Ok(Ok(status))
                    if !status.success() && failure.is_none() && status.code().is_some() =>
                {
                    *failure = Some(format!("{} exited with {status}", p.plan.name));
                }
                Ok(_) => {}
                Err(_) => {
                    let _ = p.child.start_kill();
                    failure.get_or_insert(format!(
                        "{} did not stop within {patience:?} of SIGTERM; killed",
                        p.plan.name
                    ));
                }
            }
        }
    }
}

/// The run's progress as the plant reports it on `/diagnostics`: sim time, real-time factor,
/// missed steps. On a terminal one status line rewritten each second; otherwise a line every
/// ten seconds (for logs).
struct Progress {
    enabled: bool,
    terminal: bool,
    rate_hz: f64,
    /// The plant's newest (step, missed steps, wall seconds when it came).
    plant: Option<(u64, u64, f64)>,
    /// Wall seconds and step of the first report, for the real-time factor.
    first: Option<(f64, u64)>,
    shown: u64,
}

impl Progress {
    fn new(enabled: bool, _mode: Option<RunMode>, rate_hz: f64) -> Self {
        use std::io::IsTerminal;
        Self {
            enabled,
            terminal: std::io::stderr().is_terminal(),
            rate_hz,
            plant: None,
            first: None,
            shown: 0,
        }
    }

    fn show(&mut self) {
        let Some((step, missed, wall_s)) = self.plant else {
            return;
        };
        let (t0, k0) = *self.first.get_or_insert((wall_s, step));
        self.shown += 1;
        if !self.enabled || (!self.terminal && self.shown % 10 != 1) {
            return;
        }
        let sim = step as f64 / self.rate_hz;
        let rtf = if wall_s > t0 {
            (step - k0) as f64 / self.rate_hz / (wall_s - t0)
        } else {
            f64::NAN
        };
        let share = if step > 0 {
            100.0 * missed as f64 / step as f64
        } else {
            0.0
        };
        let line = format!(
            "sim {sim:.1} s | real-time factor {rtf:.2} | missed steps {missed} ({share:.2} %)"
        );
        if self.terminal {
            eprint!("\r{line}   ");
        } else {
            eprintln!("{line}");
        }
    }

    fn finish(&self) {
        if self.enabled && self.terminal && self.shown > 0 {
            eprintln!();
        }
    }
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

/// The `published: topic=N …` lines of the logs of this run's processes (`NAME.log` in `dir`),
/// summed per topic. Only theirs: a log directory used before by another layout holds logs of
/// processes this run did not start (`uvss demo` after a split run counted 1,265,595 published
/// messages, 170,070 of them its own).
fn published_counts<'a>(
    dir: &Path,
    processes: impl Iterator<Item = &'a str>,
) -> std::collections::BTreeMap<String, u64> {
    let mut out = std::collections::BTreeMap::new();
    for name in processes {
        let Ok(text) = std::fs::read_to_string(dir.join(format!("{name}.log"))) else {
            continue;
        };
        for line in text.lines().filter_map(|l| l.strip_prefix("published: ")) {
            for (topic, n) in line.split_whitespace().filter_map(|w| w.rsplit_once('=')) {
                *out.entry(topic.to_string()).or_insert(0) += n.parse::<u64>().unwrap_or(0);
            }
        }
    }
    out
}

fn stamp_ms(m: &Odometry) -> u64 {
    m.header.stamp.nanos() / 1_000_000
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
    use super::{published_counts, respawn_plan};
    use crate::layout::{Member, ProcessPlan};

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
