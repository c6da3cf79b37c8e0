//! What each process of a launched suite runs: its members and their arguments and parameter
//! files, the recorder's start waits, the plan of a respawn, and the child process itself.

use super::*;

/// A running process of the layout.
pub(super) struct Process {
    pub(super) plan: ProcessPlan,
    pub(super) child: Child,
}

impl Process {
    pub(super) fn pid(&self) -> Option<rustix::process::Pid> {
        self.child
            .id()
            .and_then(|p| rustix::process::Pid::from_raw(p as i32))
    }
}

/// The environment of the children: the caller's, with loopback-only discovery unless the ROS
/// variables already say what to do.
pub(super) fn child_env(cmd: &mut Command) {
    if std::env::var_os("ROS_LOCALHOST_ONLY").is_none()
        && std::env::var_os("ROS_AUTOMATIC_DISCOVERY_RANGE").is_none()
    {
        cmd.env("ROS_LOCALHOST_ONLY", "1");
    }
}

pub(super) fn spawn(opts: &LaunchOptions, plan: &ProcessPlan) -> Result<Process> {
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
pub(super) fn namespace_args(opts: &LaunchOptions) -> Vec<String> {
    opts.namespace
        .iter()
        .map(|ns| format!("__ns:={ns}"))
        .chain(opts.remaps.iter().cloned())
        .flat_map(|r| ["-r".to_string(), r])
        .collect()
}

/// The observed DOFs: surge and every DOF with a scheduled step.
pub(super) fn observed_dofs(opts: &LaunchOptions) -> [bool; 6] {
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
/// `external`: the external vehicle's set-up (the DOFs controlled, the allocator's thrusters).
pub(super) fn members(
    opts: &LaunchOptions,
    observed: &[bool; 6],
    stats: &Path,
    state_dir: Option<&Path>,
    external: Option<&ExternalSetup>,
) -> Vec<Member> {
    let params = NodeParams::new(opts, external.is_some());
    let waits = RecorderWait::new(opts, external);
    let mut out = Vec::new();
    if let Some(dir) = &opts.record {
        let mut own = vec!["-o".to_string(), dir.display().to_string()];
        own.extend(opts.record_args.iter().cloned());
        let choice = crate::components::recorder::topic_choice(&opts.record_args);
        if choice == crate::components::recorder::TopicChoice::Default {
            own.extend(recorded_by_default(external).into_iter().map(|t| t.name));
        }
        out.push(member("recorder", "recorder", own, &params.common));
    }
    let controlled = external.map_or([true; 6], |e| e.controlled);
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
        Some(e) => {
            if e.thrusters.is_some() {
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

pub(super) fn member(kind: &str, name: &str, own: Vec<String>, params: &[String]) -> Member {
    Member {
        kind: kind.into(),
        name: name.into(),
        own,
        params: params.to_vec(),
    }
}

/// The `-p` parameters of the suite's nodes: what every node gets, and the plant's, thruster
/// controllers' and spatial controller's on top of it.
pub(super) struct NodeParams {
    pub(super) common: Vec<String>,
    pub(super) plant: Vec<String>,
    pub(super) thruster: Vec<String>,
    pub(super) spatial: Vec<String>,
}

impl NodeParams {
    pub(super) fn new(opts: &LaunchOptions, external: bool) -> Self {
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

/// Flags (each with one value) that hold a node's first step until its readers listen, so that
/// a bag or an observer started with the suite has the run from step 0.
pub(super) const START_WAITS: [&str; 4] = [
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
pub(super) fn respawn_plan(
    plan: &ProcessPlan,
    duration_s: f64,
    at: f64,
    sim_s: f64,
) -> ProcessPlan {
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
pub(super) fn without_flags(args: &[String], flags: &[&str]) -> Vec<String> {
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
