//! The paper's experiment: v_d = −1 m/s from rest in surge, for each vehicle, drag law and
//! thruster kind.

use serde::{Deserialize, Serialize};

use super::experiment::DofExperiment;
use super::metrics::{step_metrics, Sample, StepMetrics};
use super::sensing::Sensing;
use crate::control::thruster::{ThrusterControlMode, ThrusterControlParams};
use crate::params::ParamError;
use crate::presets::{paper, DragLaw, PaperVehicle, VehicleSet};

/// What drives the thrust.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThrusterCase {
    /// The first-order model the law assumes.
    Ideal,
    /// Realistic rotor physics under the adaptive thruster controller.
    Adaptive,
    /// The same physics under a fixed nominal inversion.
    Nonadaptive,
}

impl ThrusterCase {
    pub const ALL: [ThrusterCase; 3] = [Self::Ideal, Self::Adaptive, Self::Nonadaptive];
    pub fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Adaptive => "adaptive",
            Self::Nonadaptive => "nonadaptive",
        }
    }
}

impl PaperVehicle {
    pub fn name(self) -> &'static str {
        match self {
            Self::Light => "light",
            Self::Heavy => "heavy",
        }
    }
}

impl DragLaw {
    pub fn name(self) -> &'static str {
        match self {
            Self::Quadratic => "quadratic",
            Self::Linear => "linear",
        }
    }
}

/// One case of the paper table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaperCase {
    pub vehicle: PaperVehicle,
    pub drag: DragLaw,
    pub thruster: ThrusterCase,
}

impl PaperCase {
    /// Every case, in table order.
    pub fn all() -> Vec<PaperCase> {
        let mut v = Vec::new();
        for drag in [DragLaw::Quadratic, DragLaw::Linear] {
            for thruster in ThrusterCase::ALL {
                for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
                    v.push(PaperCase {
                        vehicle,
                        drag,
                        thruster,
                    });
                }
            }
        }
        v
    }

    pub fn file_stem(&self) -> String {
        format!(
            "{}_{}_{}",
            self.vehicle.name(),
            self.drag.name(),
            self.thruster.name()
        )
    }

    /// The surge experiment of this case on `set` (which must be the matching paper vehicle,
    /// possibly with user parameters), measured as `sensing` says.
    pub fn experiment(
        &self,
        set: &VehicleSet,
        control_rate_hz: f64,
        sensing: &Sensing,
    ) -> DofExperiment {
        let (thruster, thruster_control) = match self.thruster {
            ThrusterCase::Ideal => (
                set.ideal_thrusters[0].clone(),
                ThrusterControlParams {
                    mode: ThrusterControlMode::PassThrough,
                    t_d_s: set.ideal_thrusters[0].t_d_s,
                    k_d: set.ideal_thrusters[0].k_d,
                    ..ThrusterControlParams::default()
                },
            ),
            ThrusterCase::Adaptive => (
                set.real_thrusters[0].clone(),
                set.thruster_control[0].clone(),
            ),
            ThrusterCase::Nonadaptive => (
                set.real_thrusters[0].clone(),
                ThrusterControlParams {
                    mode: ThrusterControlMode::Nonadaptive,
                    ..set.thruster_control[0].clone()
                },
            ),
        };
        DofExperiment {
            vehicle: set.vehicle.one_dof(0),
            thruster,
            thruster_control,
            velocity: set.velocity[0].clone(),
            control_rate_hz,
            plant_substeps: 4,
            duration_s: 5.0,
            setpoint: -1.0,
            use_acceleration: true,
            disturbance: 0.0,
            sensing: sensing.clone(),
        }
    }

    /// The built-in vehicle of this case.
    pub fn default_set(&self) -> VehicleSet {
        paper(self.vehicle, self.drag)
    }
}

/// Result of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperRun {
    pub case: PaperCase,
    pub samples: Vec<Sample>,
    pub metrics: StepMetrics,
}

/// Run one case; the tail window for static error is the last 2 s (|e| after 3 s of 5).
pub fn run_case(
    case: PaperCase,
    set: &VehicleSet,
    control_rate_hz: f64,
    sensing: &Sensing,
) -> Result<PaperRun, ParamError> {
    let samples = case.experiment(set, control_rate_hz, sensing).run()?;
    let metrics = step_metrics(&samples, 2.0).ok_or_else(|| ParamError::File {
        source_name: case.file_stem(),
        reason: "the run produced no step".into(),
    })?;
    Ok(PaperRun {
        case,
        samples,
        metrics,
    })
}
