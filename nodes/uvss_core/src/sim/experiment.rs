//! The paper's experiment on one DOF: a velocity step from rest, in process.

use serde::{Deserialize, Serialize};

use super::metrics::Sample;
use super::DofChain;
use crate::control::thruster::{ThrusterControlParams, ThrusterController};
use crate::control::{VssController, VssParams};
use crate::params::{Checker, ParamError};
use crate::plant::{OneDofParams, OneDofPlant, Thruster, ThrusterParams};

/// Everything a one-DOF run needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofExperiment {
    pub vehicle: OneDofParams,
    pub thruster: ThrusterParams,
    pub thruster_control: ThrusterControlParams,
    pub velocity: VssParams,
    /// Control rate, Hz. Default 1000.
    pub control_rate_hz: f64,
    /// RK4 steps of the plant per control step.
    pub plant_substeps: u32,
    /// Length of the run, s.
    pub duration_s: f64,
    /// v_d of the step from rest at t = 0.
    pub setpoint: f64,
    /// ė from the measured acceleration (true) or from a difference of v (false).
    pub use_acceleration: bool,
    /// Constant disturbance force f, N.
    pub disturbance: f64,
}

impl DofExperiment {
    pub fn validate(&self) -> Result<(), ParamError> {
        self.vehicle.validate("vehicle")?;
        self.thruster.validate("thruster")?;
        self.thruster_control.validate("thruster_control")?;
        self.velocity.validate("velocity")?;
        let c = Checker::new("");
        c.positive("control_rate_hz", self.control_rate_hz)?;
        c.positive("duration_s", self.duration_s)?;
        c.finite("setpoint", self.setpoint)?;
        c.finite("disturbance", self.disturbance)?;
        if self.plant_substeps == 0 {
            return Err(ParamError::OutOfRange {
                name: "plant_substeps".into(),
                value: 0.0,
                bound: "at least 1".into(),
            });
        }
        Ok(())
    }

    /// Run the step and return one sample per control step, including t = 0.
    pub fn run(&self) -> Result<Vec<Sample>, ParamError> {
        self.validate()?;
        let mut plant =
            OneDofPlant::new(self.vehicle.clone(), Thruster::new(self.thruster.clone())?)?;
        let mut chain = DofChain {
            velocity: VssController::new(self.velocity.clone())?,
            thruster: ThrusterController::new(self.thruster_control.clone())?,
        };
        let dt = 1.0 / self.control_rate_hz;
        let steps = (self.duration_s * self.control_rate_hz).round() as usize;
        let mut samples = Vec::with_capacity(steps + 1);
        let mut command = 0.0;
        for k in 0..=steps {
            let v = plant.velocity();
            let a = plant.acceleration(command, self.disturbance);
            let reading = plant.thruster_reading();
            let feedback = super::feedback(&reading);
            let out = chain.step(
                self.setpoint,
                v,
                self.use_acceleration.then_some(a),
                &feedback,
                dt,
            );
            command = out.thruster.command;
            samples.push(Sample::of_step(k as f64 * dt, self.setpoint, v, &out.vss));
            plant.step(command, self.disturbance, dt, self.plant_substeps);
        }
        Ok(samples)
    }
}
