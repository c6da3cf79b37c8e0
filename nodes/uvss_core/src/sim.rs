//! Closed-loop simulation in process: the per-DOF controller chain, a one-DOF experiment and the
//! 6-DOF vehicle with six chains, all stepped in lockstep with zero-order hold.
//!
//! One control step k at t_k = k·dt: read v, dv/dt and the thruster's feedback; the velocity
//! controller computes u_k; the thruster controller turns it into the thruster command; the plant
//! integrates [t_k, t_k+1] with that command held. The node suite runs the same chain over DDS.

use crate::control::thruster::{ThrusterCommand, ThrusterController, ThrusterFeedback};
use crate::control::{VssController, VssInput, VssOutput};
use crate::plant::ThrusterReading;

pub mod experiment;
pub mod metrics;
pub mod paper;
pub mod sensing;
pub mod vehicle;

/// What a thruster's sensors tell its controller.
pub fn feedback(reading: &ThrusterReading) -> ThrusterFeedback {
    ThrusterFeedback {
        rotor_speed: reading.rotor_speed,
        thrust: reading.thrust,
    }
}

/// The velocity controller and thruster controller of one DOF.
#[derive(Debug, Clone)]
pub struct DofChain {
    pub velocity: VssController,
    pub thruster: ThrusterController,
}

/// What one DOF chain computed in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainOutput {
    pub vss: VssOutput,
    pub thruster: ThrusterCommand,
}

impl DofChain {
    /// One control step of this DOF.
    pub fn step(
        &mut self,
        setpoint: f64,
        velocity: f64,
        acceleration: Option<f64>,
        feedback: &ThrusterFeedback,
        dt_s: f64,
    ) -> ChainOutput {
        let vss = self.velocity.step(
            &VssInput {
                setpoint,
                velocity,
                acceleration,
                thrust: feedback.thrust,
                saturated: false,
            },
            dt_s,
        );
        let thruster = self.thruster.step(vss.u, feedback, dt_s);
        ChainOutput { vss, thruster }
    }
}
