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
mod observed;
mod observer;
mod plan;
mod progress;
mod recording;
mod run;
mod suite;
mod supervision;

use observer::Observer;
use plan::*;
use recording::*;
use run::Run;
use suite::Suite;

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

/// What an external vehicle's parameter files ask for.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ExternalSetup {
    /// The DOFs the suite controls.
    pub(crate) controlled: [bool; 6],
    /// The thruster allocator's thruster names, when there is an allocator.
    pub(crate) thrusters: Option<Vec<String>>,
}

fn external_setup(params: &[PathBuf]) -> Result<ExternalSetup> {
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
    let thrusters = match file.nodes().any(|n| n == "thruster_allocator") {
        true => {
            let allocator: uvss_core::external::AllocatorParams = file.typed(
                "thruster_allocator",
                "",
                &uvss_core::external::AllocatorParams::default(),
            )?;
            Some(allocator.thruster_names)
        }
        false => None,
    };
    Ok(ExternalSetup {
        controlled,
        thrusters,
    })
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
    /// The topics (absolute names) the recorder was given: by default those of the nodes
    /// started, or those `--record-arg` named; empty when the run records nothing or all (`-a`).
    pub recorded_topics: Vec<String>,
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
    if let Some(ExternalSetup { controlled, .. }) = &external {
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
    let waits = recording::RecorderWait::new(opts, external.as_ref());
    let observer = Observer::open(opts, &observed, needs_odometry, &waits)?;
    let mut suite = Suite::start(opts, &observed, external.as_ref())?;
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
    if opts.respawn && opts.run_mode == Some(RunMode::Lockstep) {
        // A lockstep plant waits for every command of a step; a node started again has missed
        // the step's inputs and cannot answer it.
        bail!(
            "--respawn with --mode lockstep: a lockstep run cannot go on past a death (the plant \
             waits for the dead node's commands); respawn with --mode realtime"
        );
    }
    if opts.duration_s.is_nan() || opts.duration_s <= 0.0 {
        bail!(
            "--duration {}: must be a positive number of seconds",
            opts.duration_s
        );
    }
    Ok(())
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
    use super::observed::published_counts;
    use super::plan::respawn_plan;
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
