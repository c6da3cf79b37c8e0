//! The paper's experiment on one DOF: a velocity step from rest, in process.

use serde::{Deserialize, Serialize};

use super::metrics::Sample;
use super::sensing::{gaussian, LawKind, OdometryClock, Sensing};
use crate::control::estimate::{AccelerationEstimator, EstimatorParams};
use crate::control::thruster::{ThrusterControlParams, ThrusterController};
use crate::control::{Measurement, VelocityLaw, VssOutput, VssParams};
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
        let s = &self.sensing;
        let mut plant =
            OneDofPlant::new(self.vehicle.clone(), Thruster::new(self.thruster.clone())?)?;
        let mut law = VelocityLaw::new(VssParams {
            multirate: (s.law == LawKind::Multirate).then(|| s.multirate_params()),
            ..self.velocity.clone()
        })?;
        let mut plain = PlainSensing::new(self);
        let mut thruster = ThrusterController::new(self.thruster_control.clone())?;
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
                let measured = match &mut plain {
                    Some(p) => p.complete(measured, dt),
                    None => measured,
                };
                let out = law.step(&measured, dt);
                (u, outputs) = (out.u, out.substeps);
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

/// What the plain law is given of a sensing without dv/dt or between odometry: the last
/// velocity held, and dv/dt from the constant-acceleration Kalman estimator where the odometry
/// is noisy and no IMU measures it (as the vehicle interface does).
struct PlainSensing {
    estimator: Option<AccelerationEstimator>,
    velocity: f64,
}

impl PlainSensing {
    fn new(x: &DofExperiment) -> Option<Self> {
        (x.sensing.law == LawKind::Plain).then(|| Self {
            estimator: (x.sensing.imu.is_none() && x.sensing.velocity_noise > 0.0).then(|| {
                AccelerationEstimator::new(EstimatorParams {
                    velocity_noise: x.sensing.velocity_noise,
                    ..EstimatorParams::default()
                })
            }),
            velocity: 0.0,
        })
    }

    fn complete(&mut self, m: Measurement, dt_s: f64) -> Measurement {
        self.velocity = m.velocity.unwrap_or(self.velocity);
        let acceleration = match (&mut self.estimator, m.velocity) {
            (Some(est), Some(v)) => Some(est.update(v, dt_s)),
            _ => m.acceleration,
        };
        Measurement {
            velocity: Some(self.velocity),
            acceleration,
            ..m
        }
    }
}
