//! `uvss params derive`: every node's parameters for a vehicle uvss did not model, from a short
//! description of it.
//!
//! ```yaml
//! dofs:                      # any subset of surge, sway, heave, roll, pitch, yaw
//!   surge: {inertia: 32.8, linear_drag: 1.6, quadratic_drag: 5.0, max_force: 40.0}
//!   yaw: {inertia: 0.5, linear_drag: 0.2, max_force: 8.0, typical_step: 0.3}
//! actuator_time_constant: 0.1
//! control_rate_hz: 1000      # optional: the odometry's rate (the law runs on each message)
//! estimator: {velocity_noise: 1.0e-4, jerk_density: 1.0e4}   # optional
//! sensors:                   # optional: a vehicle's rates and noise (module `sensors`)
//!   odometry: {rate_hz: 50, velocity_noise: 0.005, angular_velocity_noise: 0.002}
//!   imu: {rate_hz: 200, acceleration_noise: 0.02, angular_velocity_noise: 0.002}
//! thrusters:                 # optional: per-thruster output through the allocator
//!   names: [t1, t2]
//!   tam: {x: [1, 1], y: [0, 0], z: [0, 0], rx: [0, 0], ry: [0, 0], rz: [0.2, -0.2]}
//!   frame: frd               # the TAM's body frame (default frd, as auv_controllers)
//!   # or, instead of tam: positions: [x, y, z, …] and directions: [x, y, z, …] per thruster
//!   min_thrust: -40.0        # one value for all, or one per thruster
//!   max_thrust: 60.0
//!   normalise_array: false
//! ```
//!
//! Inertia includes added mass (kg or kg·m²); drags in N·s/m and N·s²/m² (or N·m·s/rad,
//! N·m·s²/rad²); forces in N (N·m).
//!
//! How each law parameter follows (`docs/own-vehicle.md`):
//! - the vehicle takes thrust in newtons, so the first-order model's gain is K_d = 1 N per control
//!   unit and k_u2 = 1/K_d = 1; its time constant T_d is `actuator_time_constant`;
//! - k_u1 = a·T_d·m/K_d with the paper's loop gain a = K_d·k_u1/(T_d·m) = 71.4 s⁻² (surge of the
//!   paper vehicle): the same sliding dynamics on every vehicle, whatever its inertia m;
//! - the thruster controller runs in `thrust_demand` mode and holds the model's thrust within
//!   ±`max_force` (a saturated actuator is modelled as one);
//! - the relay's band Δs = 0.005·`typical_step` (default 1 m/s or rad/s): the law is unchanged
//!   when e, s and Δs scale together, so the band keeps the share of the step it has in the
//!   paper's 1 m/s case (measured: a 0.2 m/s heave step with Δs = 0.002 repeats a 0.5 m/s one
//!   with 0.005 to every digit of μ, and with 0.005 its μ_final drops from 0.85 to 0.75);
//! - C starts at the larger of the default c_initial (1/s) and the vehicle's own decay rate
//!   d_lin/m: a sliding line slower than the free decay would be no control at all; with an
//!   accelerometer measuring the DOF, at √a/2 ≈ 4.2 1/s ([`sensors::Sensors::velocity_params`]);
//! - the drags give the largest steady velocity under `max_force`, written into the file as a
//!   comment per DOF: steps beyond it saturate the actuator and the law loses its sliding mode.
//!
//! The self-tuning finds C; nothing else of the plant enters the law.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_yaml::{Mapping, Value};

use crate::control::estimate::EstimatorParams;
use crate::control::thruster::{ThrusterControlMode, ThrusterControlParams};
use crate::control::VssParams;
use crate::external::{AllocatorParams, BodyFrame, InterfaceParams, TamRows};
use crate::param_file::{RunMode, SuiteParams};
use crate::params::ParamError;
use crate::plant::DOF_NAMES;
use crate::presets::LOOP_GAIN;

pub mod sensors;
use sensors::Sensors;

/// One DOF of a vehicle description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofDescription {
    /// Apparent inertia (rigid body and added mass), kg or kg·m².
    pub inertia: f64,
    #[serde(default)]
    pub linear_drag: f64,
    #[serde(default)]
    pub quadratic_drag: f64,
    /// The largest force or torque the vehicle can apply in this DOF, N or N·m.
    pub max_force: f64,
    /// The size of the velocity steps commanded in this DOF, m/s or rad/s (default 1).
    #[serde(default = "one")]
    pub typical_step: f64,
}

fn one() -> f64 {
    1.0
}

/// Thrust limits: one for every thruster, or one each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Limits {
    All(f64),
    Each(Vec<f64>),
}

impl Limits {
    fn expand(&self, n: usize) -> Vec<f64> {
        match self {
            Limits::All(v) => vec![*v; n],
            Limits::Each(v) => v.clone(),
        }
    }
}

fn frd() -> BodyFrame {
    BodyFrame::Frd
}

/// The thrusters of a description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrusterLayout {
    pub names: Vec<String>,
    /// Row per DOF; or, instead, `positions` and `directions` (three values per thruster).
    #[serde(default)]
    pub tam: TamRows,
    #[serde(default)]
    pub positions: Vec<f64>,
    #[serde(default)]
    pub directions: Vec<f64>,
    #[serde(default = "frd")]
    pub frame: BodyFrame,
    pub min_thrust: Limits,
    pub max_thrust: Limits,
    #[serde(default)]
    pub normalise_array: bool,
}

impl VehicleDescription {
    /// The rate of the control messages.
    pub fn control_rate_hz(&self) -> f64 {
        match (&self.sensors, self.control_rate_hz) {
            (Some(s), _) => s.control_rate_hz(),
            (None, Some(r)) => r,
            (None, None) => 1000.0,
        }
    }
}

/// A vehicle description (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleDescription {
    pub dofs: BTreeMap<String, DofDescription>,
    pub actuator_time_constant: f64,
    /// The odometry's rate without a `sensors` block; with one, the sensors set it.
    #[serde(default)]
    pub control_rate_hz: Option<f64>,
    #[serde(default)]
    pub estimator: EstimatorParams,
    #[serde(default)]
    pub thrusters: Option<ThrusterLayout>,
    #[serde(default)]
    pub sensors: Option<Sensors>,
}

pub(crate) fn error(source: &str, reason: impl Into<String>) -> ParamError {
    ParamError::File {
        source_name: source.to_string(),
        reason: reason.into(),
    }
}

/// The first of `checks` — (key, value, whether it holds) — that fails or is not finite, as an
/// error naming `{prefix}{key}`; `positive(key)`: the bound is > 0 (else ≥ 0).
pub(crate) fn first_failed(
    source: &str,
    prefix: &str,
    checks: &[(&str, f64, bool)],
    positive: impl Fn(&str) -> bool,
) -> Result<(), ParamError> {
    for &(key, value, ok) in checks {
        if !(ok && value.is_finite()) {
            let bound = if positive(key) {
                "a finite number > 0"
            } else {
                "a finite number >= 0"
            };
            return Err(error(
                source,
                format!("`{prefix}{key}` = {value}: must be {bound}"),
            ));
        }
    }
    Ok(())
}

/// The DOFs of `d` in surge … yaw order, each checked.
fn dofs(d: &VehicleDescription, source: &str) -> Result<Vec<(usize, DofDescription)>, ParamError> {
    let mut out = Vec::new();
    for (name, dof) in &d.dofs {
        let Some(i) = DOF_NAMES.iter().position(|n| n == name) else {
            return Err(error(
                source,
                format!(
                    "`dofs.{name}` is not a DOF (one of {})",
                    DOF_NAMES.join(", ")
                ),
            ));
        };
        let checks = [
            ("inertia", dof.inertia, dof.inertia > 0.0),
            ("linear_drag", dof.linear_drag, dof.linear_drag >= 0.0),
            (
                "quadratic_drag",
                dof.quadratic_drag,
                dof.quadratic_drag >= 0.0,
            ),
            ("max_force", dof.max_force, dof.max_force > 0.0),
            ("typical_step", dof.typical_step, dof.typical_step > 0.0),
        ];
        first_failed(source, &format!("dofs.{name}."), &checks, |key| {
            !key.ends_with("drag")
        })?;
        out.push((i, dof.clone()));
    }
    if out.is_empty() {
        return Err(error(source, "`dofs` lists no DOF"));
    }
    out.sort_by_key(|(i, _)| *i);
    Ok(out)
}

/// Parse and check a description; `source` names it in errors.
pub fn parse(source: &str, text: &str) -> Result<VehicleDescription, ParamError> {
    let d: VehicleDescription =
        serde_yaml::from_str(text).map_err(|e| error(source, format!("{e}")))?;
    dofs(&d, source)?;
    let t = d.actuator_time_constant;
    if !(t.is_finite() && t > 0.0) {
        return Err(error(
            source,
            format!("`actuator_time_constant` = {t}: must be a finite number > 0"),
        ));
    }
    if let Some(sensors) = &d.sensors {
        sensors.validate(source)?;
        if let Some(rate) = d
            .control_rate_hz
            .filter(|r| *r != sensors.control_rate_hz())
        {
            return Err(error(
                source,
                format!(
                    "`control_rate_hz` = {rate} and `sensors` (control messages at {} Hz): \
                     with a sensors block the sensors set the control rate; leave it out",
                    sensors.control_rate_hz()
                ),
            ));
        }
    }
    let suite = SuiteParams {
        control_rate_hz: d.control_rate_hz(),
        ..SuiteParams::default()
    };
    suite.validate("")?;
    d.estimator.validate("estimator")?;
    if let Some(a) = allocator(&d) {
        a.validate("thrusters")
            .map_err(|e| error(source, e.to_string()))?;
    }
    Ok(d)
}

fn names(d: &VehicleDescription) -> Vec<String> {
    let mut v: Vec<(usize, String)> = d
        .dofs
        .keys()
        .filter_map(|n| {
            DOF_NAMES
                .iter()
                .position(|d| d == n)
                .map(|i| (i, n.clone()))
        })
        .collect();
    v.sort();
    v.into_iter().map(|(_, n)| n).collect()
}

fn allocator(d: &VehicleDescription) -> Option<AllocatorParams> {
    let t = d.thrusters.as_ref()?;
    let n = t.names.len();
    Some(AllocatorParams {
        thruster_names: t.names.clone(),
        tam: t.tam.clone(),
        thruster_positions: t.positions.clone(),
        thruster_directions: t.directions.clone(),
        tam_frame: t.frame,
        min_thrust: t.min_thrust.expand(n),
        max_thrust: t.max_thrust.expand(n),
        dofs: names(d),
        normalise_array: t.normalise_array,
        ..AllocatorParams::default()
    })
}

/// The largest steady velocity `max_force` holds against the drags.
pub fn top_speed(dof: &DofDescription) -> f64 {
    let (a, b, f) = (dof.quadratic_drag, dof.linear_drag, dof.max_force);
    if a > 0.0 {
        (-b + (b * b + 4.0 * a * f).sqrt()) / (2.0 * a)
    } else if b > 0.0 {
        f / b
    } else {
        f64::INFINITY
    }
}

/// The velocity controller of one DOF (module docs).
pub fn velocity_params(dof: &DofDescription, t_d_s: f64) -> VssParams {
    let defaults = VssParams::default();
    let k_d = 1.0;
    VssParams {
        k_u1: LOOP_GAIN * t_d_s * dof.inertia / k_d,
        k_u2: 1.0 / k_d,
        delta_s: defaults.delta_s * dof.typical_step,
        c_initial: defaults
            .c_initial
            .max(dof.linear_drag / dof.inertia)
            .min(defaults.c_max),
        ..defaults
    }
}

/// The thruster controller of one DOF (module docs).
pub fn thruster_params(dof: &DofDescription, t_d_s: f64) -> ThrusterControlParams {
    ThrusterControlParams {
        mode: ThrusterControlMode::ThrustDemand,
        t_d_s,
        k_d: 1.0,
        rated_thrust: dof.max_force,
        ..ThrusterControlParams::default()
    }
}

fn block(v: Value) -> Value {
    let mut b = Mapping::new();
    b.insert("ros__parameters".into(), v);
    Value::Mapping(b)
}

/// The parameter file of every node for description `d` (already [`parse`]d).
pub fn render(d: &VehicleDescription, source: &str) -> Result<String, ParamError> {
    let err = |e: serde_yaml::Error| error(source, e.to_string());
    let t_d = d.actuator_time_constant;
    let suite = SuiteParams {
        control_rate_hz: d.control_rate_hz(),
        odometry_rate_hz: d
            .sensors
            .as_ref()
            .filter(|s| s.imu.is_some())
            .map_or(0.0, |s| s.odometry.rate_hz),
        // Watchdogs on: a vehicle does not wait for its controllers.
        run_mode: RunMode::Realtime,
        ..SuiteParams::default()
    };
    let mut top = Mapping::new();
    top.insert(
        "/**".into(),
        block(serde_yaml::to_value(&suite).map_err(err)?),
    );
    let mut estimator = d.estimator.clone();
    if let Some(s) = &d.sensors {
        // The plain law's dv/dt from the odometry's velocities, with their noise.
        estimator.velocity_noise = estimator.velocity_noise.max(s.odometry.velocity_noise);
    }
    let interface = InterfaceParams {
        dofs: names(d),
        estimator,
        ..InterfaceParams::default()
    };
    top.insert(
        "vehicle_interface".into(),
        block(serde_yaml::to_value(&interface).map_err(err)?),
    );
    if let Some(a) = allocator(d) {
        top.insert(
            "thruster_allocator".into(),
            block(serde_yaml::to_value(&a).map_err(err)?),
        );
    }
    let mut notes = String::new();
    for (i, dof) in dofs(d, source)? {
        let name = DOF_NAMES[i];
        top.insert(
            format!("velocity_controller_{name}").into(),
            block(
                serde_yaml::to_value(match &d.sensors {
                    Some(s) => s.velocity_params(i, &dof, t_d),
                    None => velocity_params(&dof, t_d),
                })
                .map_err(err)?,
            ),
        );
        top.insert(
            format!("thruster_controller_{name}").into(),
            block(serde_yaml::to_value(thruster_params(&dof, t_d)).map_err(err)?),
        );
        notes.push_str(&format!(
            "#   {name}: k_u1 = {:.4} (m = {}), steady velocity under max_force {} = {:.4}\n",
            LOOP_GAIN * t_d * dof.inertia,
            dof.inertia,
            dof.max_force,
            top_speed(&dof)
        ));
    }
    let body = serde_yaml::to_string(&Value::Mapping(top)).map_err(err)?;
    Ok(format!(
        "# uvss parameters for the vehicle described in {source}: a ROS 2 parameter file, one\n\
         # block per node. Generated by `uvss params derive {source}`: k_u1 = a·T_d·m, a = {LOOP_GAIN:.2} s^-2,\n\
         # T_d = {t_d} s, K_d = 1 (docs/own-vehicle.md).\n{notes}{body}"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::param_file::ParamFile;

    const SURGE: &str = "dofs:\n  surge: {inertia: 32.8, linear_drag: 1.6, quadratic_drag: 5.0, max_force: 40.0}\nactuator_time_constant: 0.1\n";

    #[test]
    fn the_derived_file_reads_back_with_the_rule_applied() {
        let d = parse("v.yaml", SURGE).unwrap();
        let text = render(&d, "v.yaml").unwrap();
        let file = ParamFile::parse("derived", &text).unwrap();
        let vc: VssParams = file
            .typed("velocity_controller_surge", "", &VssParams::default())
            .unwrap();
        assert!((vc.k_u1 - LOOP_GAIN * 0.1 * 32.8).abs() < 1e-9);
        assert_eq!(vc.k_u2, 1.0);
        vc.validate("vc").unwrap();
        let tc: ThrusterControlParams = file
            .typed(
                "thruster_controller_surge",
                "",
                &ThrusterControlParams::default(),
            )
            .unwrap();
        assert_eq!(tc.mode, ThrusterControlMode::ThrustDemand);
        assert_eq!(tc.rated_thrust, 40.0);
        let vi: InterfaceParams = file
            .typed("vehicle_interface", "", &InterfaceParams::default())
            .unwrap();
        assert_eq!(vi.dofs, ["surge"]);
        assert_eq!(
            file.suite("vehicle_interface").unwrap().run_mode,
            RunMode::Realtime
        );
        assert!(file.nodes().all(|n| n != "velocity_controller_sway"));
        // 5 v² + 1.6 v = 40
        let v = top_speed(&d.dofs["surge"]);
        assert!((5.0 * v * v + 1.6 * v - 40.0).abs() < 1e-9);
    }

    #[test]
    fn a_sensors_block_gives_the_multirate_law_and_the_control_rate() {
        let text = format!(
            "{SURGE}sensors:\n  odometry: {{rate_hz: 50, velocity_noise: 0.005}}\n  imu: {{rate_hz: 200, acceleration_noise: 0.02, angular_velocity_noise: 0.002}}\n"
        );
        let d = parse("v.yaml", &text).unwrap();
        let file = ParamFile::parse("derived", &render(&d, "v.yaml").unwrap()).unwrap();
        assert_eq!(
            file.suite("vehicle_interface").unwrap().control_rate_hz,
            200.0
        );
        let vc: VssParams = file
            .typed("velocity_controller_surge", "", &VssParams::default())
            .unwrap();
        vc.validate("vc").unwrap();
        let p = vc.multirate.expect("a multirate block").predictor;
        assert_eq!(
            (p.inertia, p.linear_drag, p.quadratic_drag),
            (32.8, 1.6, 5.0)
        );
        assert_eq!((p.actuator_time_constant_s, p.actuator_gain), (0.1, 1.0));
        assert_eq!((p.velocity_noise, p.acceleration_noise), (0.005, 0.02));
        // The accelerometer measures surge: C starts at half the degenerate slope, √a/2; the
        // gyro alone, in a rotational DOF, leaves it at 1/s.
        assert!(
            (vc.c_initial - 0.5 * LOOP_GAIN.sqrt()).abs() < 1e-12,
            "{}",
            vc.c_initial
        );
        let sensors = d.sensors.as_ref().unwrap();
        assert_eq!(
            sensors.velocity_params(5, &d.dofs["surge"], 0.1).c_initial,
            1.0
        );
        let odometry_only = format!("{SURGE}sensors:\n  odometry: {{rate_hz: 50}}\n");
        let file = ParamFile::parse(
            "odometry only",
            &render(&parse("v.yaml", &odometry_only).unwrap(), "v").unwrap(),
        )
        .unwrap();
        let vc_odometry: VssParams = file
            .typed("velocity_controller_surge", "", &VssParams::default())
            .unwrap();
        assert_eq!(vc_odometry.c_initial, 1.0);
        let file = ParamFile::parse("derived", &render(&d, "v.yaml").unwrap()).unwrap();
        let vi: InterfaceParams = file
            .typed("vehicle_interface", "", &InterfaceParams::default())
            .unwrap();
        assert_eq!(vi.estimator.velocity_noise, 0.005);
        // Without the block: no multirate law, the exact odometry at 1 kHz.
        let file = ParamFile::parse(
            "plain",
            &render(&parse("v.yaml", SURGE).unwrap(), "v").unwrap(),
        )
        .unwrap();
        let vc: VssParams = file
            .typed("velocity_controller_surge", "", &VssParams::default())
            .unwrap();
        assert_eq!(vc.multirate, None);
        assert_eq!(
            file.suite("vehicle_interface").unwrap().control_rate_hz,
            1000.0
        );
    }

    #[test]
    fn bad_sensors_are_named() {
        let bad = |sensors: &str| {
            parse("v.yaml", &format!("{SURGE}sensors:\n{sensors}"))
                .unwrap_err()
                .to_string()
        };
        let e = bad("  odometry: {rate_hz: 0}\n");
        assert!(
            e.contains("sensors.odometry.rate_hz") && e.contains("> 0"),
            "{e}"
        );
        let e = bad("  odometry: {rate_hz: 50, velocity_noise: -0.1}\n");
        assert!(
            e.contains("sensors.odometry.velocity_noise") && e.contains("-0.1"),
            "{e}"
        );
        let e = bad("  odometry: {rate_hz: 50}\n  imu: {rate_hz: 200, acceleration_noise: .nan}\n");
        assert!(e.contains("sensors.imu.acceleration_noise"), "{e}");
        let e = bad("  odometry: {rate_hz: 50, velocty_noise: 0.1}\n");
        assert!(e.contains("velocty_noise"), "{e}");
        let e = bad("  odometer: {rate_hz: 50}\n");
        assert!(e.contains("odometer"), "{e}");
        let e = parse(
            "v.yaml",
            &format!("{SURGE}control_rate_hz: 100\nsensors:\n  odometry: {{rate_hz: 50}}\n"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("control_rate_hz") && e.contains("50"), "{e}");
    }

    #[test]
    fn a_bad_description_is_named() {
        let bad = |text: &str| parse("v.yaml", text).unwrap_err().to_string();
        let e = bad("dofs:\n  srge: {inertia: 1, max_force: 1}\nactuator_time_constant: 0.1\n");
        assert!(e.contains("v.yaml") && e.contains("dofs.srge"), "{e}");
        let e = bad("dofs:\n  surge: {inertia: -1, max_force: 1}\nactuator_time_constant: 0.1\n");
        assert!(e.contains("dofs.surge.inertia") && e.contains("-1"), "{e}");
        let e = bad(
            "dofs:\n  surge: {inertia: 1, max_force: 1, mass: 3}\nactuator_time_constant: 0.1\n",
        );
        assert!(e.contains("mass"), "{e}");
        let e = bad("dofs: {}\nactuator_time_constant: 0.1\n");
        assert!(e.contains("no DOF"), "{e}");
        let e = bad("dofs:\n  surge: {inertia: 1, max_force: 1}\nactuator_time_constant: .nan\n");
        assert!(e.contains("actuator_time_constant"), "{e}");
        let two = "dofs:\n  surge: {inertia: 1, max_force: 1}\n  yaw: {inertia: 1, max_force: 1}\nactuator_time_constant: 0.1\nthrusters:\n  names: [a, b]\n  min_thrust: -1\n  max_thrust: 1\n  tam: {x: [1, 1], y: [0, 0], z: [0, 0], rx: [0, 0], ry: [0, 0], rz: ";
        let e = bad(&format!("{two}[1, 1]}}\n"));
        assert!(e.contains("rank 1") && e.contains("surge, yaw"), "{e}");
        let e = bad(&format!("{two}[1]}}\n"));
        assert!(e.contains("yaw row has 1 entries"), "{e}");
        parse("v.yaml", &format!("{two}[1, -1]}}\n")).unwrap();
    }
}
