//! Parameters of the nodes that connect the controllers to a vehicle uvss did not model: the
//! vehicle interface (odometry in, body wrench out) and the thruster allocator (wrench in, one
//! thrust per thruster out).

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::control::allocation::{AllocationError, Allocator};
use crate::control::estimate::EstimatorParams;
use crate::params::{Checker, ParamError};
use crate::plant::DOF_NAMES;

/// Sign that turns a body DOF between FRD and FLU (REP 103 vs REP 156 / Fossen): surge and roll
/// keep their sense; sway, heave, pitch and yaw flip. Its own inverse.
pub const BODY_SIGN: [f64; 6] = [1.0, -1.0, -1.0, 1.0, -1.0, -1.0];

/// A body frame convention.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyFrame {
    /// x forward, y left, z up (REP 103, `base_link`).
    Flu,
    /// x forward, y right, z down (REP 156 `base_link_frd`, Fossen, auv_controllers' TAMs).
    Frd,
}

impl BodyFrame {
    /// A body 6-vector given in this frame, in FLU (and back: the change is a reflection).
    pub fn to_flu(self, v: [f64; 6]) -> [f64; 6] {
        match self {
            BodyFrame::Flu => v,
            BodyFrame::Frd => std::array::from_fn(|i| v[i] * BODY_SIGN[i]),
        }
    }
}

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.80665;

/// dv/dt of the body velocity (FLU) from an accelerometer: its specific force `f` (FLU, what it
/// reads: +g up when level and still), the body's orientation in ENU, its angular velocity `ω`
/// and velocity `v` (FLU). The inertial acceleration is f + g; the body velocity's derivative
/// drops the frame's rotation: dv/dt = f + g_body − ω × v.
pub fn body_acceleration(
    f: Vector3<f64>,
    flu_in_enu: &UnitQuaternion<f64>,
    omega: Vector3<f64>,
    v: Vector3<f64>,
) -> Vector3<f64> {
    let g_body = flu_in_enu.inverse_transform_vector(&Vector3::new(0.0, 0.0, -GRAVITY));
    f + g_body - omega.cross(&v)
}

/// Indices of DOF names, each checked; `key` names the list in errors.
pub fn dof_indices(names: &[String], prefix: &str, key: &str) -> Result<[bool; 6], ParamError> {
    let mut out = [false; 6];
    for n in names {
        let Some(i) = DOF_NAMES.iter().position(|d| d == n) else {
            return Err(ParamError::Invalid {
                name: Checker::new(prefix).name(key),
                reason: format!("`{n}` is not a DOF (one of {})", DOF_NAMES.join(", ")),
            });
        };
        out[i] = true;
    }
    if !out.iter().any(|c| *c) {
        return Err(ParamError::Invalid {
            name: Checker::new(prefix).name(key),
            reason: "no DOF to control".into(),
        });
    }
    Ok(out)
}

/// Parameters of `vehicle_interface`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InterfaceParams {
    /// The DOFs the velocity controllers command; the others get zero force.
    pub dofs: Vec<String>,
    /// `child_frame_id` of odometry whose twist is FLU: this name, or any name ending in
    /// `/` and it (gz-sim prefixes the model's name).
    pub flu_frame: String,
    /// … and of odometry whose twist is FRD (REP 156).
    pub frd_frame: String,
    /// `header.frame_id` of the wrench published (FLU).
    pub wrench_frame: String,
    /// Odometry older than this (wall time) is stale: the wrench goes to zero, s.
    pub odometry_timeout_s: f64,
    /// An IMU whose last message is older than this, by the stamps, no longer drives the control
    /// steps: the odometry does, as without an IMU, s.
    pub imu_timeout_s: f64,
    /// dv/dt estimation from the odometry's velocities.
    pub estimator: EstimatorParams,
}

impl Default for InterfaceParams {
    fn default() -> Self {
        Self {
            dofs: DOF_NAMES.iter().map(|d| d.to_string()).collect(),
            flu_frame: "base_link".into(),
            frd_frame: "base_link_frd".into(),
            wrench_frame: "base_link".into(),
            odometry_timeout_s: 0.5,
            imu_timeout_s: 0.1,
            estimator: EstimatorParams::default(),
        }
    }
}

impl InterfaceParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        dof_indices(&self.dofs, prefix, "dofs")?;
        let c = Checker::new(prefix);
        c.positive("odometry_timeout_s", self.odometry_timeout_s)?;
        c.positive("imu_timeout_s", self.imu_timeout_s)?;
        for (key, frame) in [
            ("flu_frame", &self.flu_frame),
            ("frd_frame", &self.frd_frame),
        ] {
            if frame.is_empty() {
                return Err(ParamError::Invalid {
                    name: c.name(key),
                    reason: "a frame name is needed".into(),
                });
            }
        }
        self.estimator.validate(&format!("{}estimator", c.name("")))
    }

    /// The convention of a twist in `child_frame_id`, `None` for a frame it does not know.
    pub fn body_frame(&self, child_frame_id: &str) -> Option<BodyFrame> {
        let is = |name: &str| {
            child_frame_id == name
                || child_frame_id
                    .strip_suffix(name)
                    .is_some_and(|p| p.ends_with('/'))
        };
        if is(&self.flu_frame) {
            Some(BodyFrame::Flu)
        } else if is(&self.frd_frame) {
            Some(BodyFrame::Frd)
        } else {
            None
        }
    }
}

/// A TAM in auv_controllers' layout: one row per DOF, one column per thruster.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TamRows {
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub x: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub y: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub z: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rx: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ry: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rz: Vec<f64>,
}

impl TamRows {
    pub fn rows(&self) -> [Vec<f64>; 6] {
        [
            self.x.clone(),
            self.y.clone(),
            self.z.clone(),
            self.rx.clone(),
            self.ry.clone(),
            self.rz.clone(),
        ]
    }
}

/// The TAM of thrusters at `positions` (x, y, z per thruster, m, from the body origin) pushing
/// along `directions` (x, y, z per thruster): column i is (d̂ᵢ, rᵢ × d̂ᵢ), the force and torque of
/// one newton.
pub fn tam_from_geometry(positions: &[f64], directions: &[f64]) -> Result<TamRows, String> {
    if !positions.len().is_multiple_of(3) || positions.len() != directions.len() {
        return Err(format!(
            "{} position and {} direction values: three per thruster each",
            positions.len(),
            directions.len()
        ));
    }
    let mut tam = TamRows::default();
    for (r, d) in positions.chunks(3).zip(directions.chunks(3)) {
        let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if !(norm.is_finite() && norm > 0.0 && r.iter().all(|v| v.is_finite())) {
            return Err(format!(
                "thruster at {r:?} along {d:?}: not a position and a direction"
            ));
        }
        let d = [d[0] / norm, d[1] / norm, d[2] / norm];
        let torque = [
            r[1] * d[2] - r[2] * d[1],
            r[2] * d[0] - r[0] * d[2],
            r[0] * d[1] - r[1] * d[0],
        ];
        for (row, v) in [
            &mut tam.x,
            &mut tam.y,
            &mut tam.z,
            &mut tam.rx,
            &mut tam.ry,
            &mut tam.rz,
        ]
        .into_iter()
        .zip(d.into_iter().chain(torque))
        {
            row.push(v);
        }
    }
    Ok(tam)
}

/// Parameters of `thruster_allocator`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AllocatorParams {
    /// One per TAM column: the thrust of thruster `<name>` goes to `thrusters/<name>/cmd_thrust`.
    pub thruster_names: Vec<String>,
    /// The TAM, row per DOF; or leave it empty and give the geometry below.
    pub tam: TamRows,
    /// Instead of `tam`: each thruster's position (x, y, z, m) in the TAM's frame, …
    /// (Empty lists are left out of files: ROS 2 parameter files cannot type them.)
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub thruster_positions: Vec<f64>,
    /// … and the direction it pushes along (x, y, z).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub thruster_directions: Vec<f64>,
    /// The body frame the TAM's rows are written in (auv_controllers ships FRD TAMs).
    pub tam_frame: BodyFrame,
    /// Per-thruster thrust limits, N (≤ 0 and > 0).
    pub min_thrust: Vec<f64>,
    pub max_thrust: Vec<f64>,
    /// The DOFs the wrench commands; the TAM's rows of these must have full rank.
    pub dofs: Vec<String>,
    /// The array topic carries thrust / limit in [−1, 1] (Stonefish) instead of newtons.
    pub normalise_array: bool,
    /// A wrench older than this (wall time) is stale: every thruster goes to zero, s.
    pub wrench_timeout_s: f64,
}

impl Default for AllocatorParams {
    fn default() -> Self {
        Self {
            thruster_names: Vec::new(),
            tam: TamRows::default(),
            thruster_positions: Vec::new(),
            thruster_directions: Vec::new(),
            tam_frame: BodyFrame::Flu,
            min_thrust: Vec::new(),
            max_thrust: Vec::new(),
            dofs: DOF_NAMES.iter().map(|d| d.to_string()).collect(),
            normalise_array: false,
            wrench_timeout_s: 0.5,
        }
    }
}

impl AllocatorParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        self.allocator(prefix).map(|_| ())
    }

    /// The TAM: as given, or from the thrusters' geometry when no row is.
    pub fn resolved_tam(&self) -> Result<TamRows, String> {
        let given = self.tam.rows().iter().any(|r| !r.is_empty());
        let geometry = !self.thruster_positions.is_empty() || !self.thruster_directions.is_empty();
        match (given, geometry) {
            (true, true) => {
                Err("give `tam` or the thrusters' positions and directions, not both".into())
            }
            (false, true) => tam_from_geometry(&self.thruster_positions, &self.thruster_directions),
            _ => Ok(self.tam.clone()),
        }
    }

    /// The allocator these parameters describe, or an error that names what is wrong.
    pub fn allocator(&self, prefix: &str) -> Result<Allocator, ParamError> {
        let c = Checker::new(prefix);
        let controlled = dof_indices(&self.dofs, prefix, "dofs")?;
        c.positive("wrench_timeout_s", self.wrench_timeout_s)?;
        let invalid = |key: &str, e: String| ParamError::Invalid {
            name: c.name(key),
            reason: e,
        };
        let tam = self
            .resolved_tam()
            .map_err(|e| invalid("thruster_positions", e))?;
        let columns = tam.x.len();
        if self.thruster_names.len() != columns {
            return Err(invalid(
                "thruster_names",
                format!(
                    "{} names for a TAM of {columns} columns",
                    self.thruster_names.len()
                ),
            ));
        }
        if self.min_thrust.len() != self.max_thrust.len() {
            return Err(invalid(
                "min_thrust",
                format!(
                    "{} minimums for {} maximums",
                    self.min_thrust.len(),
                    self.max_thrust.len()
                ),
            ));
        }
        let limits: Vec<(f64, f64)> = self
            .min_thrust
            .iter()
            .copied()
            .zip(self.max_thrust.iter().copied())
            .collect();
        Allocator::new(&tam.rows(), controlled, &limits).map_err(|e| {
            let key = match e {
                AllocationError::LimitCount { .. } | AllocationError::Limits { .. } => "max_thrust",
                _ => "tam",
            };
            invalid(key, e.to_string())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_accelerometer_at_rest_or_turning_reads_no_body_acceleration() {
        // Level and still: it reads +g up, and the body does not accelerate.
        let level = UnitQuaternion::identity();
        let a = body_acceleration(
            Vector3::new(0.0, 0.0, GRAVITY),
            &level,
            Vector3::zeros(),
            Vector3::zeros(),
        );
        assert!(a.norm() < 1e-12, "{a}");
        // Pitched nose-down 0.3 rad in ENU (positive pitch about FLU y), still: gravity read
        // in the body frame, nothing left over.
        let pitched = UnitQuaternion::from_euler_angles(0.0, 0.3, 0.0);
        let f = pitched.inverse_transform_vector(&Vector3::new(0.0, 0.0, GRAVITY));
        let a = body_acceleration(f, &pitched, Vector3::zeros(), Vector3::zeros());
        assert!(a.norm() < 1e-12, "{a}");
        // Moving forward at 1 m/s while turning left at 0.5 rad/s: the specific force is the
        // centripetal 0.5 m/s² to the left (plus g), and dv/dt in the body is zero.
        let omega = Vector3::new(0.0, 0.0, 0.5);
        let v = Vector3::new(1.0, 0.0, 0.0);
        let f = Vector3::new(0.0, 0.5, GRAVITY);
        let a = body_acceleration(f, &level, omega, v);
        assert!(a.norm() < 1e-12, "{a}");
    }

    #[test]
    fn geometry_gives_force_and_lever_columns() {
        // One thruster 0.2 m to the left pushing forward, one 0.3 m below pushing up (FLU).
        let tam = tam_from_geometry(
            &[0.0, 0.2, 0.0, 0.0, 0.0, -0.3],
            &[2.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        )
        .unwrap();
        assert_eq!(tam.x, [1.0, 0.0]);
        assert_eq!(tam.z, [0.0, 1.0]);
        // r × d: (0, 0.2, 0) × (1, 0, 0) = (0, 0, -0.2); (0, 0, -0.3) × (0, 0, 1) = 0.
        assert_eq!(tam.rz, [-0.2, 0.0]);
        assert_eq!(tam.rx, [0.0, 0.0]);
        let e = tam_from_geometry(&[0.0; 3], &[0.0; 3]).unwrap_err();
        assert!(e.contains("not a position and a direction"), "{e}");
        let both = AllocatorParams {
            thruster_names: vec!["a".into()],
            tam: TamRows {
                x: vec![1.0],
                ..TamRows::default()
            },
            thruster_positions: vec![0.0; 3],
            thruster_directions: vec![1.0, 0.0, 0.0],
            ..AllocatorParams::default()
        };
        let e = both.validate("thruster_allocator").unwrap_err().to_string();
        assert!(
            e.contains("thruster_allocator.thruster_positions") && e.contains("not both"),
            "{e}"
        );
    }
}
