//! The one-DOF vehicle of the paper: m·dv/dt + F_v(v) + f = τ (eqs. 2 and 9).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::integrator::rk4;
use super::thruster::{Thruster, ThrusterReading};
use crate::params::{Checker, ParamError};

/// One DOF of a vehicle: apparent mass and viscous drag F_v = d_lin·v + d_quad·v|v|.
/// The paper's eqs. 1–2 use linear drag, eqs. 8–9 quadratic drag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OneDofParams {
    /// m: apparent mass (rigid body plus added mass), kg or kg·m².
    pub mass: f64,
    /// d_lin: linear drag, N·s/m.
    pub linear_damping: f64,
    /// d_quad: quadratic drag, N·s²/m².
    pub quadratic_damping: f64,
}

impl OneDofParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        c.positive("mass", self.mass)?;
        c.non_negative("linear_damping", self.linear_damping)?;
        c.non_negative("quadratic_damping", self.quadratic_damping)?;
        Ok(())
    }

    #[inline]
    pub fn drag(&self, v: f64) -> f64 {
        self.linear_damping * v + self.quadratic_damping * v * v.abs()
    }
}

/// The one-DOF vehicle driven by one thruster. State: v, and the thruster's two states.
#[derive(Debug, Clone)]
pub struct OneDofPlant {
    params: OneDofParams,
    thruster: Thruster,
    state: Vector3<f64>,
}

impl OneDofPlant {
    pub fn new(params: OneDofParams, thruster: Thruster) -> Result<Self, ParamError> {
        params.validate("")?;
        Ok(Self {
            params,
            thruster,
            state: Vector3::zeros(),
        })
    }

    fn derivative(&self, x: &Vector3<f64>, command: f64, disturbance: f64) -> Vector3<f64> {
        let thrust = self.thruster.thrust(x[1], x[2]);
        let (dx, dlag) = self.thruster.derivative(x[1], x[2], command);
        let dv = (thrust - self.params.drag(x[0]) - disturbance) / self.params.mass;
        Vector3::new(dv, dx, dlag)
    }

    /// Advance `dt_s` in `substeps` RK4 steps, thruster command and disturbance f held.
    pub fn step(&mut self, command: f64, disturbance: f64, dt_s: f64, substeps: u32) {
        let command = self.thruster.limit_command(command);
        let h = dt_s / f64::from(substeps.max(1));
        for _ in 0..substeps.max(1) {
            self.state = rk4(&self.state, h, |x| self.derivative(x, command, disturbance));
        }
    }

    pub fn velocity(&self) -> f64 {
        self.state[0]
    }

    /// dv/dt now, as an accelerometer would read it, under the command being applied.
    pub fn acceleration(&self, command: f64, disturbance: f64) -> f64 {
        let command = self.thruster.limit_command(command);
        self.derivative(&self.state, command, disturbance)[0]
    }

    pub fn thruster_reading(&self) -> ThrusterReading {
        self.thruster.reading(self.state[1], self.state[2])
    }

    pub fn thruster(&self) -> &Thruster {
        &self.thruster
    }
}
