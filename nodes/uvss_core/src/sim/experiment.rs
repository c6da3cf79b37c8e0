//! The paper's experiment on one DOF: a velocity step from rest, in process.

use serde::{Deserialize, Serialize};

use super::metrics::Sample;
use super::sensing::{gaussian, LawKind, OdometryClock, Sensing};
use crate::control::estimate::{AccelerationEstimator, EstimatorParams};
use crate::control::thruster::{ThrusterControlParams, ThrusterController};
use crate::control::{
    Measurement, MultirateController, VssController, VssInput, VssOutput, VssParams,
};
use crate::params::{Checker, ParamError};
use crate::plant::{OneDofParams, OneDofPlant, Thruster, ThrusterParams};
use crate::rng::Rng;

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
    /// What the controller measures, and which law runs on it.
    #[serde(default)]
    pub sensing: Sensing,
}

impl DofExperiment {
    pub fn validate(&self) -> Result<(), ParamError> {
        self.vehicle.validate("vehicle")?;
        self.thruster.validate("thruster")?;
        self.thruster_control.validate("thruster_control")?;
        self.velocity.validate("velocity")?;
        self.sensing.validate("sensing")?;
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

    /// Run the step and return one sample per tick of the plant (1 kHz, or the control rate if
    /// faster), including t = 0; v in the samples is the plant's, not the measured one.
    pub fn run(&self) -> Result<Vec<Sample>, ParamError> {
        self.validate()?;
        let mut plant =
            OneDofPlant::new(self.vehicle.clone(), Thruster::new(self.thruster.clone())?)?;
        let mut law = Law::new(self)?;
        let mut thruster = ThrusterController::new(self.thruster_control.clone())?;
        let s = &self.sensing;
        let tick_rate = [
            Some(1000.0),
            Some(self.control_rate_hz),
            s.imu.as_ref().map(|i| i.rate_hz),
        ]
        .into_iter()
        .flatten()
        .fold(0.0, f64::max);
        let tick = 1.0 / tick_rate;
        let imu_every = s
            .imu
            .as_ref()
            .map(|imu| ((tick_rate / imu.rate_hz).round() as u64).max(1));
        let mut odometry = OdometryClock::new(s, self.control_rate_hz, tick);
        let mut noise = Rng::new(s.seed);
        let ticks = (self.duration_s * tick_rate).round() as u64;
        let mut samples = Vec::with_capacity(ticks as usize + 1);
        let (mut command, mut u, mut last_message) = (0.0, 0.0, 0u64);
        let mut outputs: Vec<VssOutput> = Vec::new();
        for k in 0..=ticks {
            let v = plant.velocity();
            let a = plant.acceleration(command, self.disturbance);
            let feedback = super::feedback(&plant.thruster_reading());
            let odometry_due = odometry.due(k);
            let imu_due = imu_every.is_some_and(|n| k % n == 0);
            let message = if imu_every.is_some() {
                imu_due
            } else {
                odometry_due
            };
            if message {
                let dt = if k == 0 {
                    imu_every.unwrap_or(odometry.period_ticks()) as f64 * tick
                } else {
                    (k - last_message) as f64 * tick
                };
                last_message = k;
                let measured = Measurement {
                    setpoint: self.setpoint,
                    velocity: odometry_due.then(|| v + gaussian(&mut noise, s.velocity_noise)),
                    acceleration: match &s.imu {
                        Some(imu) => {
                            imu_due.then(|| a + gaussian(&mut noise, imu.acceleration_noise))
                        }
                        // A simulator's exact feedback carries dv/dt; noisy odometry does not.
                        None => (self.use_acceleration && s.velocity_noise == 0.0).then_some(a),
                    },
                    thrust: feedback.thrust,
                    saturated: false,
                };
                (u, outputs) = law.step(&measured, dt);
            }
            command = thruster.step(u, &feedback, tick).command;
            let i = ((k - last_message) as usize).min(outputs.len().saturating_sub(1));
            if let Some(out) = outputs.get(i) {
                // u as applied: the held mean of the multirate law's sub-steps.
                let sample = Sample::of_step(k as f64 * tick, self.setpoint, v, out);
                samples.push(Sample { u, ..sample });
            }
            plant.step(command, self.disturbance, tick, self.plant_substeps);
        }
        Ok(samples)
    }
}

/// The velocity law an experiment runs, on what its sensing measured.
enum Law {
    Multirate(Box<MultirateController>),
    Plain {
        law: Box<VssController>,
        estimator: Option<AccelerationEstimator>,
        velocity: f64,
    },
}

impl Law {
    fn new(x: &DofExperiment) -> Result<Self, ParamError> {
        let law = VssController::new(x.velocity.clone())?;
        Ok(match x.sensing.law {
            LawKind::Multirate => Self::Multirate(Box::new(MultirateController::new(
                law,
                x.sensing.multirate_params(),
            )?)),
            LawKind::Plain => Self::Plain {
                law: Box::new(law),
                // A noisy odometry without an IMU: dv/dt from the Kalman estimator.
                estimator: (x.sensing.imu.is_none() && x.sensing.velocity_noise > 0.0).then(|| {
                    AccelerationEstimator::new(EstimatorParams {
                        velocity_noise: x.sensing.velocity_noise,
                        ..EstimatorParams::default()
                    })
                }),
                velocity: 0.0,
            },
        })
    }

    /// The control signal to hold and the law's outputs, one per tick from the message on.
    fn step(&mut self, m: &Measurement, dt_s: f64) -> (f64, Vec<VssOutput>) {
        match self {
            Self::Multirate(c) => {
                let out = c.step(m, dt_s);
                (out.u, out.substeps)
            }
            Self::Plain {
                law,
                estimator,
                velocity,
            } => {
                let fresh = m.velocity;
                *velocity = fresh.unwrap_or(*velocity);
                let acceleration = match (estimator, fresh) {
                    (Some(est), Some(v)) => Some(est.update(v, dt_s)),
                    (Some(_), None) => m.acceleration,
                    (None, _) => m.acceleration,
                };
                let out = law.step(
                    &VssInput {
                        setpoint: m.setpoint,
                        velocity: *velocity,
                        acceleration,
                        thrust: m.thrust,
                        saturated: m.saturated,
                    },
                    dt_s,
                );
                (out.u, vec![out])
            }
        }
    }
}
