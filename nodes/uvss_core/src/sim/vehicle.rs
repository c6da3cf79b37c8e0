//! The 6-DOF vehicle with a velocity controller and a thruster controller per DOF, in process.

use nalgebra::Vector6;

use super::{ChainOutput, DofChain};
use crate::control::thruster::{ThrusterControlParams, ThrusterController};
use crate::control::VssController;
use crate::params::ParamError;
use crate::plant::{SixDofPlant, Thruster, ThrusterParams, VehicleState};
use crate::presets::VehicleSet;

/// The whole vehicle stepped in lockstep at the control rate.
#[derive(Debug, Clone)]
pub struct VehicleSim {
    pub plant: SixDofPlant,
    pub chains: [DofChain; 6],
    commands: [f64; 6],
    dt_s: f64,
    substeps: u32,
    t_s: f64,
}

impl VehicleSim {
    /// `thrusters` and `thruster_control` are per DOF (ideal with pass-through, or real with
    /// adaptive or nonadaptive control).
    pub fn new(
        set: &VehicleSet,
        thrusters: &[ThrusterParams; 6],
        thruster_control: &[ThrusterControlParams; 6],
        control_rate_hz: f64,
        substeps: u32,
    ) -> Result<Self, ParamError> {
        let mut th = Vec::with_capacity(6);
        for t in thrusters {
            th.push(Thruster::new(t.clone())?);
        }
        let th: [Thruster; 6] = th.try_into().map_err(|_| ParamError::File {
            source_name: "thrusters".into(),
            reason: "six thrusters expected".into(),
        })?;
        let mut chains = Vec::with_capacity(6);
        for (velocity, thruster) in set.velocity.iter().zip(thruster_control) {
            chains.push(DofChain {
                velocity: VssController::new(velocity.clone())?,
                thruster: ThrusterController::new(thruster.clone())?,
            });
        }
        let chains: [DofChain; 6] = chains.try_into().map_err(|_| ParamError::File {
            source_name: "controllers".into(),
            reason: "six controllers expected".into(),
        })?;
        Ok(Self {
            plant: SixDofPlant::new(set.vehicle.clone(), th)?,
            chains,
            commands: [0.0; 6],
            dt_s: 1.0 / control_rate_hz,
            substeps,
            t_s: 0.0,
        })
    }

    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    pub fn state(&self) -> VehicleState {
        self.plant.state()
    }

    /// One control step towards body-velocity `setpoint` (FRD); returns each DOF's output.
    pub fn step(&mut self, setpoint: &Vector6<f64>) -> [ChainOutput; 6] {
        let nu = self.plant.state().velocity;
        let accel = self.plant.acceleration(&self.commands);
        let outputs: [ChainOutput; 6] = std::array::from_fn(|i| {
            let feedback = super::feedback(&self.plant.thruster_reading(i));
            self.chains[i].step(setpoint[i], nu[i], Some(accel[i]), &feedback, self.dt_s)
        });
        for (c, o) in self.commands.iter_mut().zip(&outputs) {
            *c = o.thruster.command;
        }
        self.plant.step(&self.commands, self.dt_s, self.substeps);
        self.t_s += self.dt_s;
        outputs
    }
}
