//! Fossen's 6-DOF vehicle model: M·dν/dt + C(ν)·ν + D(ν)·ν + g(η) = τ.
//!
//! Frames and order: η = (x, y, z, φ, θ, ψ) in NED with ZYX Euler angles, ν = (u, v, w, p, q, r)
//! in the body frame FRD, DOFs ordered surge, sway, heave, roll, pitch, yaw. M = M_RB + M_A is
//! integrated as one matrix (never added mass as an explicit force, a known cause of instability).
//! A constant ocean current (NED) enters through the relative velocity ν_r = ν − ν_c in the
//! added-mass Coriolis and damping terms. Euler angles are singular at θ = ±90°, which these
//! vehicles never reach in service.
//!
//! Each DOF is driven by one (virtual) thruster: thruster i delivers the generalised force τ_i.

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::integrator::rk4;
use super::thruster::{Thruster, ThrusterReading};
use crate::params::{Checker, ParamError};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// The DOF names, in model order.
pub const DOF_NAMES: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// Rigid body, hydrodynamics and hydrostatics of a vehicle. Coefficients are positive
/// magnitudes: Fossen's X_u̇ = −`added_mass[0]`, X_u = −`linear_damping[0]`, X_u|u| = −`quadratic_damping[0]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Rigid-body mass, kg.
    pub mass: f64,
    /// Moments of inertia about the body origin, kg·m² (I_x, I_y, I_z; no products).
    pub inertia: [f64; 3],
    /// Added mass, diagonal, kg and kg·m².
    pub added_mass: [f64; 6],
    /// Linear damping, N·s/m and N·m·s/rad.
    pub linear_damping: [f64; 6],
    /// Quadratic damping, N·s²/m² and N·m·s²/rad².
    pub quadratic_damping: [f64; 6],
    /// Buoyancy B, N. Neutral when equal to mass·g.
    pub buoyancy: f64,
    /// Centre of gravity in the body frame, m.
    pub center_of_gravity: [f64; 3],
    /// Centre of buoyancy in the body frame, m (FRD: negative z is above).
    pub center_of_buoyancy: [f64; 3],
    /// Constant ocean current in NED, m/s.
    pub current: [f64; 3],
}

impl VehicleParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        c.positive("mass", self.mass)?;
        for (i, v) in self.inertia.iter().enumerate() {
            c.positive(&format!("inertia[{i}]"), *v)?;
        }
        for i in 0..6 {
            c.non_negative(&format!("added_mass[{i}]"), self.added_mass[i])?;
            c.non_negative(&format!("linear_damping[{i}]"), self.linear_damping[i])?;
            c.non_negative(
                &format!("quadratic_damping[{i}]"),
                self.quadratic_damping[i],
            )?;
        }
        c.non_negative("buoyancy", self.buoyancy)?;
        for i in 0..3 {
            c.finite(
                &format!("center_of_gravity[{i}]"),
                self.center_of_gravity[i],
            )?;
            c.finite(
                &format!("center_of_buoyancy[{i}]"),
                self.center_of_buoyancy[i],
            )?;
            c.finite(&format!("current[{i}]"), self.current[i])?;
        }
        Ok(())
    }

    /// M_RB + M_A.
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        let m = self.mass;
        let s_rg = skew(&Vector3::from(self.center_of_gravity));
        let mut mrb = Matrix6::zeros();
        mrb.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        mrb.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-m * s_rg));
        mrb.fixed_view_mut::<3, 3>(3, 0).copy_from(&(m * s_rg));
        mrb.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&Matrix3::from_diagonal(&Vector3::from(self.inertia)));
        mrb + Matrix6::from_diagonal(&Vector6::from(self.added_mass))
    }

    /// The one-DOF view of DOF `i` for a motion in that DOF alone: apparent mass and drag.
    pub fn one_dof(&self, i: usize) -> super::one_dof::OneDofParams {
        let rigid = if i < 3 {
            self.mass
        } else {
            self.inertia[i - 3]
        };
        super::one_dof::OneDofParams {
            mass: rigid + self.added_mass[i],
            linear_damping: self.linear_damping[i],
            quadratic_damping: self.quadratic_damping[i],
        }
    }
}

#[inline]
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation body → NED for ZYX Euler angles.
#[inline]
pub fn rotation(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    Matrix3::new(
        cp * ct,
        -sp * cf + cp * st * sf,
        sp * sf + cp * cf * st,
        sp * ct,
        cp * cf + sf * st * sp,
        -cp * sf + st * sp * cf,
        -st,
        ct * sf,
        ct * cf,
    )
}

const N: usize = 24;
type State = SVector<f64, N>;

/// The vehicle with its six thrusters. State: η (0..6), ν (6..12), thruster states (12..18),
/// lagged thrusts (18..24).
#[derive(Debug, Clone)]
pub struct SixDofPlant {
    params: VehicleParams,
    thrusters: [Thruster; 6],
    m_inv: Matrix6<f64>,
    added: Vector6<f64>,
    weight: f64,
    state: State,
}

/// Pose and velocity of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// η: NED position, m, and ZYX Euler angles, rad.
    pub pose: Vector6<f64>,
    /// ν: body velocity (FRD), m/s and rad/s.
    pub velocity: Vector6<f64>,
}

impl SixDofPlant {
    pub fn new(params: VehicleParams, thrusters: [Thruster; 6]) -> Result<Self, ParamError> {
        params.validate("")?;
        let m_inv = params
            .mass_matrix()
            .try_inverse()
            .ok_or(ParamError::OutOfRange {
                name: "mass".into(),
                value: params.mass,
                bound: "such that M_RB + M_A is invertible".into(),
            })?;
        Ok(Self {
            m_inv,
            added: Vector6::from(params.added_mass),
            weight: params.mass * GRAVITY,
            params,
            thrusters,
            state: State::zeros(),
        })
    }

    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    pub fn thruster(&self, i: usize) -> &Thruster {
        &self.thrusters[i]
    }

    /// Set pose and velocity (thrusters keep their state).
    pub fn set_state(&mut self, s: &VehicleState) {
        self.state.fixed_rows_mut::<6>(0).copy_from(&s.pose);
        self.state.fixed_rows_mut::<6>(6).copy_from(&s.velocity);
    }

    pub fn state(&self) -> VehicleState {
        VehicleState {
            pose: self.state.fixed_rows::<6>(0).into_owned(),
            velocity: self.state.fixed_rows::<6>(6).into_owned(),
        }
    }

    /// Generalised forces other than thrust, and dη/dt, at (η, ν).
    #[inline]
    fn dynamics(&self, eta: &Vector6<f64>, nu: &Vector6<f64>) -> (Vector6<f64>, Vector6<f64>) {
        let p = &self.params;
        let r = rotation(eta[3], eta[4], eta[5]);
        let v1 = Vector3::new(nu[0], nu[1], nu[2]);
        let w = Vector3::new(nu[3], nu[4], nu[5]);

        // Current in the body frame and its rate (constant in NED, rotating with the body).
        let current = Vector3::from(p.current);
        let vc = r.transpose() * current;
        let vc_dot = -w.cross(&vc);
        let vr1 = v1 - vc;

        // C_RB(ν)ν = [m(ω×v + ω×(ω×r_g)); m r_g×(ω×v) + ω×(I ω)].
        let rg = Vector3::from(p.center_of_gravity);
        let m = p.mass;
        let iw = Vector3::new(p.inertia[0] * w.x, p.inertia[1] * w.y, p.inertia[2] * w.z);
        let crb_f = m * (w.cross(&v1) + w.cross(&w.cross(&rg)));
        let crb_m = m * rg.cross(&w.cross(&v1)) + w.cross(&iw);

        // C_A(ν_r)ν_r with diagonal M_A: [−S(A₁₁ν_r1)ω; −S(A₁₁ν_r1)ν_r1 − S(A₂₂ω)ω].
        let a = &self.added;
        let p1 = Vector3::new(a[0] * vr1.x, a[1] * vr1.y, a[2] * vr1.z);
        let p2 = Vector3::new(a[3] * w.x, a[4] * w.y, a[5] * w.z);
        let ca_f = -p1.cross(&w);
        let ca_m = -p1.cross(&vr1) - p2.cross(&w);

        // Damping on the relative velocity.
        let nur = [vr1.x, vr1.y, vr1.z, w.x, w.y, w.z];
        let mut d = Vector6::zeros();
        for i in 0..6 {
            d[i] = p.linear_damping[i] * nur[i] + p.quadratic_damping[i] * nur[i] * nur[i].abs();
        }

        // Restoring forces g(η).
        let (sf, cf) = eta[3].sin_cos();
        let (st, ct) = eta[4].sin_cos();
        let wgt = self.weight;
        let b = p.buoyancy;
        let [xg, yg, zg] = p.center_of_gravity;
        let [xb, yb, zb] = p.center_of_buoyancy;
        let g = Vector6::new(
            (wgt - b) * st,
            -(wgt - b) * ct * sf,
            -(wgt - b) * ct * cf,
            -(yg * wgt - yb * b) * ct * cf + (zg * wgt - zb * b) * ct * sf,
            (zg * wgt - zb * b) * st + (xg * wgt - xb * b) * ct * cf,
            -(xg * wgt - xb * b) * ct * sf - (yg * wgt - yb * b) * st,
        );

        // M_A·dν_c/dt: the current's apparent acceleration in the rotating body frame.
        let ma_vc_dot = Vector6::new(
            a[0] * vc_dot.x,
            a[1] * vc_dot.y,
            a[2] * vc_dot.z,
            0.0,
            0.0,
            0.0,
        );

        let mut forces = -d - g + ma_vc_dot;
        for i in 0..3 {
            forces[i] -= crb_f[i] + ca_f[i];
            forces[i + 3] -= crb_m[i] + ca_m[i];
        }

        // η̇ = J(η)ν.
        let pos_dot = r * v1;
        let tt = st / ct;
        let ang_dot = Vector3::new(
            w.x + sf * tt * w.y + cf * tt * w.z,
            cf * w.y - sf * w.z,
            (sf * w.y + cf * w.z) / ct,
        );
        let eta_dot = Vector6::new(
            pos_dot.x, pos_dot.y, pos_dot.z, ang_dot.x, ang_dot.y, ang_dot.z,
        );
        (forces, eta_dot)
    }

    #[inline]
    fn derivative(&self, x: &State, commands: &[f64; 6]) -> State {
        let eta = x.fixed_rows::<6>(0).into_owned();
        let nu = x.fixed_rows::<6>(6).into_owned();
        let (mut forces, eta_dot) = self.dynamics(&eta, &nu);
        let mut out = State::zeros();
        for i in 0..6 {
            let th = &self.thrusters[i];
            forces[i] += th.thrust(x[12 + i], x[18 + i]);
            let (dx, dlag) = th.derivative(x[12 + i], x[18 + i], commands[i]);
            out[12 + i] = dx;
            out[18 + i] = dlag;
        }
        let nu_dot = self.m_inv * forces;
        out.fixed_rows_mut::<6>(0).copy_from(&eta_dot);
        out.fixed_rows_mut::<6>(6).copy_from(&nu_dot);
        out
    }

    fn limited(&self, commands: &[f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| self.thrusters[i].limit_command(commands[i]))
    }

    /// Advance `dt_s` in `substeps` RK4 steps with the thruster commands held.
    pub fn step(&mut self, commands: &[f64; 6], dt_s: f64, substeps: u32) {
        let commands = self.limited(commands);
        let h = dt_s / f64::from(substeps.max(1));
        for _ in 0..substeps.max(1) {
            self.state = rk4(&self.state, h, |x| self.derivative(x, &commands));
        }
    }

    /// dν/dt now under `commands`, as an IMU (corrected for gravity) would read it.
    pub fn acceleration(&self, commands: &[f64; 6]) -> Vector6<f64> {
        let commands = self.limited(commands);
        self.derivative(&self.state, &commands)
            .fixed_rows::<6>(6)
            .into_owned()
    }

    pub fn thruster_reading(&self, i: usize) -> ThrusterReading {
        self.thrusters[i].reading(self.state[12 + i], self.state[18 + i])
    }
}
