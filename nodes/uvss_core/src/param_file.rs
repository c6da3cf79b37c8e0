//! ROS 2 parameter files: one block per node, `ros__parameters`, the `/**` wildcard, nested maps
//! flattened to dotted names, as `ros2 run … --ros-args --params-file` reads them.
//!
//! A vehicle file holds the blocks `plant_simulator` (keys `vehicle.*` and `thrusters.<dof>.*`),
//! `velocity_controller_<dof>` and `thruster_controller_<dof>` for the six DOFs. Every key is
//! checked: an unknown one is an error that names it, never a silent default.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_yaml::{Mapping, Value};

use crate::control::thruster::ThrusterControlParams;
use crate::control::VssParams;
use crate::params::ParamError;
use crate::plant::{ThrusterParams, VehicleParams, DOF_NAMES};
use crate::presets::VehicleSet;

/// Parameters every node of the suite has (usually set once in `/**`), read by
/// [`ParamFile::suite`] and not part of the per-node typed parameters.
const ROS_NODE_PARAMETERS: [&str; 9] = [
    "use_sim_time",
    "control_rate_hz",
    "run_mode",
    "step_timeout_s",
    "plant_substeps",
    "input_timeout_s",
    "thread_priority",
    "odometry_rate_hz",
    "real_time_factor",
];

/// How the plant advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunMode {
    /// Step k → k+1 only when all six thruster commands of step k have arrived: deterministic.
    Lockstep,
    /// Paced by the wall clock at the control period, using the commands as they arrive.
    Realtime,
}

/// The parameters every node of the suite shares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuiteParams {
    /// Take time from `/clock` (the plant publishes it).
    pub use_sim_time: bool,
    /// Control rate, Hz: one plant step and one step of every controller per period.
    pub control_rate_hz: f64,
    pub run_mode: RunMode,
    /// Lockstep: how long the plant waits for a thruster command before it warns, counts the
    /// miss and uses the last command, s (wall time).
    pub step_timeout_s: f64,
    /// RK4 steps of the plant per control step.
    pub plant_substeps: u32,
    /// Realtime watchdogs: an input older than this is stale, s (wall time). The plant zeroes
    /// a thruster whose command is stale; a velocity controller whose feedback is stale stops
    /// tuning and commands u = 0; the spatial-attitude controller aborts a goal on stale
    /// odometry. All of it is warned about on `/rosout` and counted on `/diagnostics`.
    pub input_timeout_s: f64,
    /// Realtime: the SCHED_FIFO priority (1–99) of the thread that runs a process's nodes and
    /// of the plant's pacer, as ros2_control's loop runs (its default, 50); 0 leaves the
    /// scheduling alone. Refused without CAP_SYS_NICE or an rtprio limit: warned, and the run
    /// goes on at normal priority.
    pub thread_priority: u32,
    /// The odometry's rate where it is slower than the control steps (an IMU drives them), Hz;
    /// 0: the odometry drives them, at `control_rate_hz`.
    #[serde(skip_serializing_if = "is_zero")]
    pub odometry_rate_hz: f64,
    /// Lockstep: the most sim seconds per wall second, as a simulator's real-time factor (1
    /// keeps sim time with the wall clock, so that a player or a person at `ros2 topic pub`
    /// keeps up); 0: as fast as the commands come.
    #[serde(skip_serializing_if = "is_zero")]
    pub real_time_factor: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl SuiteParams {
    /// Control steps per odometry message: 1 where the odometry drives them.
    pub fn steps_per_odometry(&self) -> u64 {
        if self.odometry_rate_hz > 0.0 {
            ((self.control_rate_hz / self.odometry_rate_hz).round() as u64).max(1)
        } else {
            1
        }
    }
}

impl Default for SuiteParams {
    fn default() -> Self {
        Self {
            use_sim_time: true,
            control_rate_hz: 1000.0,
            run_mode: RunMode::Lockstep,
            step_timeout_s: 0.5,
            plant_substeps: 4,
            input_timeout_s: 0.1,
            thread_priority: 50,
            odometry_rate_hz: 0.0,
            real_time_factor: 0.0,
        }
    }
}

impl SuiteParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = crate::params::Checker::new(prefix);
        c.open("control_rate_hz", self.control_rate_hz, 1.0, 100_000.0)?;
        c.open("step_timeout_s", self.step_timeout_s, 0.0, 3600.0)?;
        c.open("input_timeout_s", self.input_timeout_s, 0.0, 3600.0)?;
        c.non_negative("odometry_rate_hz", self.odometry_rate_hz)?;
        c.non_negative("real_time_factor", self.real_time_factor)?;
        if self.run_mode == RunMode::Realtime && self.real_time_factor != 0.0 {
            return Err(ParamError::Invalid {
                name: c.name("real_time_factor"),
                reason: "paces a lockstep run; a realtime run keeps the wall clock".into(),
            });
        }
        if self.thread_priority > 99 {
            return Err(ParamError::OutOfRange {
                name: c.name("thread_priority"),
                value: f64::from(self.thread_priority),
                bound: "an integer from 0 to 99".into(),
            });
        }
        if !(1..=1000).contains(&self.plant_substeps) {
            return Err(ParamError::OutOfRange {
                name: c.name("plant_substeps"),
                value: f64::from(self.plant_substeps),
                bound: "an integer from 1 to 1000".into(),
            });
        }
        Ok(())
    }
}

fn file_error(source: &str, reason: impl Into<String>) -> ParamError {
    ParamError::File {
        source_name: source.to_string(),
        reason: reason.into(),
    }
}

/// Flatten nested maps into dotted keys (`a: {b: 1}` → `a.b: 1`).
fn flatten(prefix: &str, value: &Value, out: &mut Vec<(String, Value)>) {
    match value {
        Value::Mapping(m) => {
            for (k, v) in m {
                let key = match k {
                    Value::String(s) => s.clone(),
                    other => serde_yaml::to_string(other)
                        .unwrap_or_default()
                        .trim()
                        .to_string(),
                };
                let full = if prefix.is_empty() {
                    key
                } else {
                    format!("{prefix}.{key}")
                };
                flatten(&full, v, out);
            }
        }
        _ => out.push((prefix.to_string(), value.clone())),
    }
}

/// The parameters of every node block, flattened, with `/**` merged under each block.
#[derive(Debug, Clone, Default)]
pub struct ParamFile {
    source: String,
    blocks: Vec<(String, Vec<(String, Value)>)>,
    wildcard: Vec<(String, Value)>,
}

impl ParamFile {
    /// Parse the text of a parameter file; `source` names it in errors.
    pub fn parse(source: &str, text: &str) -> Result<Self, ParamError> {
        let doc: Value = serde_yaml::from_str(text)
            .map_err(|e| file_error(source, format!("not valid YAML: {e}")))?;
        if doc.is_null() {
            return Err(file_error(
                source,
                "the file is empty; a vehicle file has a `plant_simulator` block and one block per controller node",
            ));
        }
        let Value::Mapping(top) = doc else {
            return Err(file_error(
                source,
                "the top level must map node names to blocks",
            ));
        };
        let mut file = ParamFile {
            source: source.to_string(),
            ..Self::default()
        };
        for (node, block) in &top {
            let Value::String(node) = node else {
                return Err(file_error(source, "node names must be strings"));
            };
            let params = match block {
                Value::Mapping(m) => m.get("ros__parameters").ok_or_else(|| {
                    file_error(source, format!("block `{node}` has no `ros__parameters`"))
                })?,
                _ => return Err(file_error(source, format!("block `{node}` is not a map"))),
            };
            let mut flat = Vec::new();
            flatten("", params, &mut flat);
            // ROS accepts `/ns/node`, `node` and `/**`; the node's own name is the last part.
            let name = node.trim_start_matches('/');
            if name == "**" {
                file.wildcard = flat;
            } else {
                let short = name.rsplit('/').next().unwrap_or(name).to_string();
                file.blocks.push((short, flat));
            }
        }
        Ok(file)
    }

    /// Lay `other` over this file: its values win, block by block and key by key (ROS applies
    /// several `--params-file`s in order).
    pub fn merge(&mut self, other: ParamFile) {
        self.source = if self.source.is_empty() {
            other.source.clone()
        } else {
            format!("{}, {}", self.source, other.source)
        };
        for (key, value) in other.wildcard {
            self.wildcard.retain(|(k, _)| *k != key);
            self.wildcard.push((key, value));
        }
        for (node, params) in other.blocks {
            let idx = match self.blocks.iter().position(|(n, _)| *n == node) {
                Some(i) => i,
                None => {
                    self.blocks.push((node, Vec::new()));
                    self.blocks.len() - 1
                }
            };
            for (key, value) in params {
                let block = &mut self.blocks[idx].1;
                block.retain(|(k, _)| *k != key);
                block.push((key, value));
            }
        }
    }

    /// Set `key` of `node` to `value` (YAML text, as `-p key:=value` gives it), over the file.
    pub fn set(&mut self, node: &str, key: &str, value: &str) -> Result<(), ParamError> {
        let parsed: Value = serde_yaml::from_str(value).map_err(|e| {
            file_error(
                &self.source,
                format!("{node}: value `{value}` of `{key}`: {e}"),
            )
        })?;
        let idx = match self.blocks.iter().position(|(n, _)| n == node) {
            Some(i) => i,
            None => {
                self.blocks.push((node.to_string(), Vec::new()));
                self.blocks.len() - 1
            }
        };
        let block = &mut self.blocks[idx].1;
        block.retain(|(k, _)| k != key);
        block.push((key.to_string(), parsed));
        Ok(())
    }

    /// The suite-wide parameters as `node` sees them, validated.
    pub fn suite(&self, node: &str) -> Result<SuiteParams, ParamError> {
        let base = serde_yaml::to_value(SuiteParams::default())
            .map_err(|e| file_error(&self.source, e.to_string()))?;
        let mut tree = base.clone();
        let mut applied = Vec::new();
        for (key, value, _) in self.flat(node) {
            if ROS_NODE_PARAMETERS.contains(&key.as_str()) {
                set_path(&mut tree, &key, value.clone());
                applied.push((key, value));
            }
        }
        let suite: SuiteParams = serde_yaml::from_value(tree)
            .map_err(|e| self.located::<SuiteParams>(node, &base, &applied, e))?;
        suite.validate(node)?;
        Ok(suite)
    }

    /// Node names that have a block.
    pub fn nodes(&self) -> impl Iterator<Item = &str> {
        self.blocks.iter().map(|(n, _)| n.as_str())
    }

    /// The flattened parameters of `node`: wildcard values first (flagged `true`), the node's
    /// own override them.
    pub fn flat(&self, node: &str) -> Vec<(String, Value, bool)> {
        let mut out: Vec<(String, Value, bool)> = self
            .wildcard
            .iter()
            .map(|(k, v)| (k.clone(), v.clone(), true))
            .collect();
        if let Some((_, own)) = self.blocks.iter().find(|(n, _)| n == node) {
            for (k, v) in own {
                out.retain(|(ok, _, _)| ok != k);
                out.push((k.clone(), v.clone(), false));
            }
        }
        out
    }

    fn has(&self, node: &str) -> bool {
        self.blocks.iter().any(|(n, _)| n == node)
    }

    /// Typed parameters of `node` under `prefix` (e.g. `vehicle` or `thrusters.surge`, or "" for
    /// the whole block), starting from `defaults` for missing keys.
    pub fn typed<T: DeserializeOwned + Serialize>(
        &self,
        node: &str,
        prefix: &str,
        defaults: &T,
    ) -> Result<T, ParamError> {
        let where_ = if prefix.is_empty() {
            node.to_string()
        } else {
            format!("{node}.{prefix}")
        };
        let base = serde_yaml::to_value(defaults)
            .map_err(|e| file_error(&self.source, format!("{where_}: {e}")))?;
        let mut tree = base.clone();
        let mut applied: Vec<(String, Value)> = Vec::new();
        for (key, value, wildcard) in self.flat(node) {
            let rest = if prefix.is_empty() {
                if ROS_NODE_PARAMETERS.contains(&key.as_str()) {
                    continue;
                }
                key.as_str()
            } else if let Some(r) = key.strip_prefix(prefix).and_then(|r| r.strip_prefix('.')) {
                r
            } else {
                continue;
            };
            // `/**` reaches every node; each takes the keys it knows, as a ROS node would.
            if wildcard && !has_path(&tree, rest) {
                continue;
            }
            set_path(&mut tree, rest, value.clone());
            applied.push((rest.to_string(), value));
        }
        serde_yaml::from_value(tree).map_err(|e| self.located::<T>(&where_, &base, &applied, e))
    }

    /// Name the key behind a deserialisation error: serde says what is wrong, not where.
    fn located<T: DeserializeOwned>(
        &self,
        where_: &str,
        base: &Value,
        applied: &[(String, Value)],
        error: serde_yaml::Error,
    ) -> ParamError {
        for (key, value) in applied {
            let mut one = base.clone();
            set_path(&mut one, key, value.clone());
            if let Err(e) = serde_yaml::from_value::<T>(one) {
                let shown = serde_yaml::to_string(value).unwrap_or_default();
                return file_error(
                    &self.source,
                    format!("parameter `{where_}.{key}` = {}: {e}", shown.trim()),
                );
            }
        }
        file_error(&self.source, format!("{where_}: {error}"))
    }

    /// The keys of `node` that no typed view consumes (for the plant: neither `vehicle.*` nor
    /// `thrusters.<dof>.*`), to reject typos.
    fn check_plant_keys(&self, node: &str) -> Result<(), ParamError> {
        for (key, _, _) in self.flat(node).into_iter().filter(|(_, _, w)| !w) {
            let ok = ROS_NODE_PARAMETERS.contains(&key.as_str())
                || key.starts_with("vehicle.")
                || DOF_NAMES
                    .iter()
                    .any(|d| key.starts_with(&format!("thrusters.{d}.")));
            if !ok {
                return Err(file_error(
                    &self.source,
                    format!("{node}: unknown parameter `{key}` (expected vehicle.* or thrusters.<dof>.*)"),
                ));
            }
        }
        Ok(())
    }

    /// Read a complete vehicle over `defaults`, validating every value.
    pub fn vehicle_set(&self, defaults: &VehicleSet) -> Result<VehicleSet, ParamError> {
        let plant = "plant_simulator";
        if !self.has(plant) {
            return Err(file_error(&self.source, format!("no `{plant}` block")));
        }
        self.check_plant_keys(plant)?;
        let vehicle: VehicleParams = self.typed(plant, "vehicle", &defaults.vehicle)?;
        vehicle.validate(&format!("{plant}.vehicle"))?;
        let mut set = defaults.clone();
        set.vehicle = vehicle;
        for (i, dof) in DOF_NAMES.iter().enumerate() {
            let th: ThrusterParams = self.typed(
                plant,
                &format!("thrusters.{dof}"),
                &defaults.real_thrusters[i],
            )?;
            th.validate(&format!("{plant}.thrusters.{dof}"))?;
            set.real_thrusters[i] = th;
            let vc_name = format!("velocity_controller_{dof}");
            let vc: VssParams = self.typed(&vc_name, "", &defaults.velocity[i])?;
            vc.validate(&vc_name)?;
            set.velocity[i] = vc;
            let tc_name = format!("thruster_controller_{dof}");
            let tc: ThrusterControlParams =
                self.typed(&tc_name, "", &defaults.thruster_control[i])?;
            tc.validate(&tc_name)?;
            set.ideal_thrusters[i] = ThrusterParams {
                t_d_s: tc.t_d_s,
                k_d: tc.k_d,
                ..ThrusterParams::default()
            };
            set.thruster_control[i] = tc;
        }
        Ok(set)
    }
}

/// `current` with the dotted `key` set to `value`: for run-time parameter changes, typed and
/// checked like a file.
pub fn with_value<T: Serialize + DeserializeOwned>(
    current: &T,
    key: &str,
    value: Value,
) -> Result<T, String> {
    let mut tree = serde_yaml::to_value(current).map_err(|e| e.to_string())?;
    if !has_path(&tree, key) {
        return Err(format!("unknown parameter `{key}`"));
    }
    set_path(&mut tree, key, value);
    serde_yaml::from_value(tree).map_err(|e| format!("`{key}`: {e}"))
}

/// The dotted keys of `value` and their leaves (the ROS 2 view of a typed parameter struct).
pub fn flatten_value(value: &Value) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    flatten("", value, &mut out);
    out
}

fn has_path(tree: &Value, path: &str) -> bool {
    let mut node = tree;
    for part in path.split('.') {
        match node {
            Value::Mapping(m) => match m.get(part) {
                Some(v) => node = v,
                None => return false,
            },
            _ => return false,
        }
    }
    true
}

fn set_path(tree: &mut Value, path: &str, value: Value) {
    let mut node = tree;
    let mut parts = path.split('.').peekable();
    while let Some(part) = parts.next() {
        if !matches!(node, Value::Mapping(_)) {
            *node = Value::Mapping(Mapping::new());
        }
        let Value::Mapping(m) = node else { return };
        let key = Value::String(part.to_string());
        if parts.peek().is_none() {
            m.insert(key, value);
            return;
        }
        node = m
            .entry(key)
            .or_insert_with(|| Value::Mapping(Mapping::new()));
    }
}

/// Write `set` as a ROS 2 parameter file (the `params/` files are made by this).
pub fn render_vehicle_set(set: &VehicleSet) -> Result<String, ParamError> {
    render_vehicle_set_with(set, &SuiteParams::default())
}

/// [`render_vehicle_set`] with the suite's common parameters `suite`.
pub fn render_vehicle_set_with(
    set: &VehicleSet,
    suite: &SuiteParams,
) -> Result<String, ParamError> {
    let err = |e: serde_yaml::Error| file_error(&set.name, e.to_string());
    let mut top = Mapping::new();
    let mut wildcard = Mapping::new();
    let common = serde_yaml::to_value(suite).map_err(err)?;
    wildcard.insert("ros__parameters".into(), common);
    top.insert("/**".into(), Value::Mapping(wildcard));

    let mut plant = Mapping::new();
    plant.insert(
        "vehicle".into(),
        serde_yaml::to_value(&set.vehicle).map_err(err)?,
    );
    let mut thrusters = Mapping::new();
    for (i, dof) in DOF_NAMES.iter().enumerate() {
        thrusters.insert(
            (*dof).into(),
            serde_yaml::to_value(&set.real_thrusters[i]).map_err(err)?,
        );
    }
    plant.insert("thrusters".into(), Value::Mapping(thrusters));
    let block = |v: Value| {
        let mut b = Mapping::new();
        b.insert("ros__parameters".into(), v);
        Value::Mapping(b)
    };
    top.insert("plant_simulator".into(), block(Value::Mapping(plant)));
    for (i, dof) in DOF_NAMES.iter().enumerate() {
        top.insert(
            format!("velocity_controller_{dof}").into(),
            block(serde_yaml::to_value(&set.velocity[i]).map_err(err)?),
        );
        top.insert(
            format!("thruster_controller_{dof}").into(),
            block(serde_yaml::to_value(&set.thruster_control[i]).map_err(err)?),
        );
    }
    let body = serde_yaml::to_string(&Value::Mapping(top)).map_err(err)?;
    Ok(format!(
        "# uvss parameters for vehicle `{}`: a ROS 2 parameter file, one block per node.\n\
         # Generated by `uvss params dump {}`; see nodes/uvss_core/src/presets.rs for the sources.\n{body}",
        set.name, set.name
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::{by_name, PRESET_NAMES};

    #[test]
    fn every_preset_round_trips() {
        for name in PRESET_NAMES {
            let set = by_name(name).unwrap();
            let text = render_vehicle_set(&set).unwrap();
            let back = ParamFile::parse(name, &text)
                .unwrap()
                .vehicle_set(&set)
                .unwrap();
            assert_eq!(back, set, "{name}");
        }
    }

    #[test]
    fn errors_name_the_parameter() {
        let set = by_name("paper_light").unwrap();
        // The vehicle, then the suite-wide parameters as the plant sees them.
        let bad = |yaml: &str| {
            ParamFile::parse("test.yaml", yaml)
                .and_then(|f| {
                    f.vehicle_set(&set)?;
                    f.suite("plant_simulator")
                })
                .unwrap_err()
                .to_string()
        };
        // Each file, and what its error must name.
        let cases: [(&str, &[&str]); 8] = [
            ("plant_simulator:\n  ros__parameters:\n    vehicle.mass: -3.0\n", &["plant_simulator.vehicle.mass", "-3"]),
            ("plant_simulator:\n  ros__parameters: {}\nvelocity_controller_surge:\n  ros__parameters:\n    mu_max: 1.2\n", &["velocity_controller_surge.mu_max"]),
            ("plant_simulator:\n  ros__parameters: {}\nvelocity_controller_yaw:\n  ros__parameters:\n    k_u1: .nan\n", &["velocity_controller_yaw.k_u1", "NaN"]),
            ("plant_simulator:\n  ros__parameters: {}\nvelocity_controller_surge:\n  ros__parameters:\n    mu_maxx: 0.9\n", &["velocity_controller_surge", "mu_maxx"]),
            ("plant_simulator:\n  ros__parameters:\n    vehicel.mass: 3.0\n", &["vehicel.mass"]),
            ("plant_simulator: [1, 2", &["not valid YAML"]),
            ("plant_simulator:\n  ros__parameters:\n    real_time_factor: -1.0\n", &["plant_simulator.real_time_factor"]),
            ("plant_simulator:\n  ros__parameters:\n    run_mode: realtime\n    real_time_factor: 2.0\n", &["plant_simulator.real_time_factor", "lockstep"]),
        ];
        for (yaml, names) in cases {
            let e = bad(yaml);
            assert!(names.iter().all(|n| e.contains(n)), "{yaml}: {e}");
        }
    }

    #[test]
    fn wildcard_and_nested_keys() {
        let set = by_name("paper_light").unwrap();
        let yaml = "/**:\n  ros__parameters:\n    use_sim_time: true\n    mu_max: 0.8\nplant_simulator:\n  ros__parameters:\n    vehicle:\n      mass: 600.0\n/uuv/velocity_controller_heave:\n  ros__parameters:\n    mu_max: 0.85\n";
        let got = ParamFile::parse("t", yaml)
            .unwrap()
            .vehicle_set(&set)
            .unwrap();
        assert_eq!(got.vehicle.mass, 600.0);
        assert_eq!(
            got.velocity[0].mu_max, 0.8,
            "the wildcard reaches every node"
        );
        assert_eq!(got.velocity[2].mu_max, 0.85, "a node's own value wins");
    }
}
