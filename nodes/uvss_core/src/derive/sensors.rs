//! The `sensors` block of a vehicle description: the rates and noise of the odometry and the IMU,
//! and the control rate and multirate law that follow from them.
//!
//! ```yaml
//! sensors:
//!   odometry: {rate_hz: 50, velocity_noise: 0.005, angular_velocity_noise: 0.002}
//!   imu: {rate_hz: 200, acceleration_noise: 0.02, angular_velocity_noise: 0.002}
//! ```
//!
//! σ per sample, SI units. Without the block the odometry is a simulator's: exact, at
//! `control_rate_hz`, and the law runs once per message. With it:
//! - the control step is each odometry message, or each IMU message where there is an IMU;
//! - every velocity controller runs the multirate law (`docs/sensing.md`) at 1 kHz between
//!   messages, its predictor modelled on the DOF's description (inertia, drags, the first-order
//!   actuator with K_d = 1) and told the noise of what measures it: the odometry's velocity, the
//!   IMU's acceleration in a linear DOF and its angular velocity in a rotational one;
//! - the vehicle interface's estimator of dv/dt is told the odometry's noise.

use serde::{Deserialize, Serialize};

use super::{first_failed, DofDescription};
use crate::control::{MultirateParams, PredictorParams, VssParams};
use crate::params::ParamError;
use crate::presets::LOOP_GAIN;

/// The odometry: twist at `rate_hz`, σ per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OdometrySensor {
    pub rate_hz: f64,
    /// m/s.
    #[serde(default)]
    pub velocity_noise: f64,
    /// rad/s.
    #[serde(default)]
    pub angular_velocity_noise: f64,
}

/// The IMU (sensor_msgs/Imu): specific force and angular velocity at `rate_hz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuSensor {
    pub rate_hz: f64,
    /// m/s².
    #[serde(default)]
    pub acceleration_noise: f64,
    /// rad/s.
    #[serde(default)]
    pub angular_velocity_noise: f64,
    /// σ of the accelerometer's offset, m/s²: its bias and the difference between local and
    /// standard gravity (up to 0.03 m/s²). The law finds the offset from the odometry; 0 trusts
    /// the accelerometer as unbiased.
    #[serde(default = "ImuSensor::default_acceleration_bias")]
    pub acceleration_bias: f64,
}

impl ImuSensor {
    fn default_acceleration_bias() -> f64 {
        0.02
    }
}

/// The `sensors` block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    pub odometry: OdometrySensor,
    #[serde(default)]
    pub imu: Option<ImuSensor>,
}

/// The smallest σ the predictor is told: a measurement is never trusted as exact.
const NOISE_FLOOR: [f64; 2] = [1e-5, 1e-4];

/// The smallest σ of a measured acceleration, m/s²: however quiet the accelerometer, the part of
/// its offset not yet found remains, and a filter that trusts it further carries that offset
/// into the velocity for seconds between two odometry messages.
const ACCELEROMETER_FLOOR: f64 = 3e-3;

/// How fast the predictor's unexplained jerk fades in a hold, s: a fifth of a second lets the
/// step's own transient (T_d = 0.1 s and the sliding line's 1/C) pass at full q.
const QUIET_TIME_S: f64 = 0.2;

impl Sensors {
    /// Check every value; errors name the key under `sensors`.
    pub fn validate(&self, source: &str) -> Result<(), ParamError> {
        let o = &self.odometry;
        let mut checks = vec![
            ("odometry.rate_hz", o.rate_hz, o.rate_hz > 0.0),
            (
                "odometry.velocity_noise",
                o.velocity_noise,
                o.velocity_noise >= 0.0,
            ),
            (
                "odometry.angular_velocity_noise",
                o.angular_velocity_noise,
                o.angular_velocity_noise >= 0.0,
            ),
        ];
        if let Some(i) = &self.imu {
            checks.extend([
                ("imu.rate_hz", i.rate_hz, i.rate_hz > 0.0),
                (
                    "imu.acceleration_noise",
                    i.acceleration_noise,
                    i.acceleration_noise >= 0.0,
                ),
                (
                    "imu.angular_velocity_noise",
                    i.angular_velocity_noise,
                    i.angular_velocity_noise >= 0.0,
                ),
                (
                    "imu.acceleration_bias",
                    i.acceleration_bias,
                    i.acceleration_bias >= 0.0,
                ),
            ]);
        }
        first_failed(source, "sensors.", &checks, |key| key.ends_with("rate_hz"))
    }

    /// The rate of the control messages: the IMU's where there is one, else the odometry's.
    pub fn control_rate_hz(&self) -> f64 {
        self.imu
            .as_ref()
            .map_or(self.odometry.rate_hz, |i| i.rate_hz)
    }

    /// σ of the odometry's velocity in DOF `i` (0–2 linear, 3–5 rotational).
    pub fn velocity_noise(&self, i: usize) -> f64 {
        if i < 3 {
            self.odometry.velocity_noise
        } else {
            self.odometry.angular_velocity_noise
        }
    }

    /// The velocity controller of DOF `i`, described by `dof`, with actuator time constant
    /// `t_d_s`: the multirate law, and C's start. Where the IMU's accelerometer measures the
    /// DOF's dv/dt (a linear DOF) the predictor follows the step from its first milliseconds, and
    /// C starts at half the slope of the model's degenerate trajectory, √a/2 with
    /// a = K_d·k_u1/(T_d·m), the loop gain `derive` gives every DOF: a tuning that starts at 1/s
    /// is still short of μ_max when a small step freezes it. Elsewhere C starts as without
    /// sensors: with odometry alone the identification needs the step's first part, and a
    /// rotational DOF's dv/dt is the filter's, from the gyro's noisy rates, on which a fast start
    /// overshoots (`docs/sensing.md` has each measured).
    pub fn velocity_params(&self, i: usize, dof: &DofDescription, t_d_s: f64) -> VssParams {
        let base = super::velocity_params(dof, t_d_s);
        let c_initial = if self.imu.is_some() && i < 3 {
            base.c_initial.max(0.5 * LOOP_GAIN.sqrt()).min(base.c_max)
        } else {
            base.c_initial
        };
        VssParams {
            c_initial,
            multirate: Some(self.multirate(i, dof, t_d_s)),
            ..base
        }
    }

    /// The multirate law of DOF `i`, described by `dof`, with actuator time constant `t_d_s`.
    pub fn multirate(&self, i: usize, dof: &DofDescription, t_d_s: f64) -> MultirateParams {
        let linear = i < 3;
        // In a rotational DOF the IMU measures the velocity itself, fast: the odometry's σ
        // then matters little, and the IMU's ω noise is what the predictor hears most.
        let velocity_noise = match (&self.imu, linear) {
            (Some(imu), false) => imu.angular_velocity_noise,
            _ => self.velocity_noise(i),
        };
        let (acceleration_noise, acceleration_bias) = match (&self.imu, linear) {
            (Some(imu), true) => (
                imu.acceleration_noise.max(ACCELEROMETER_FLOOR),
                imu.acceleration_bias,
            ),
            _ => (0.0, 0.0),
        };
        let defaults = PredictorParams::default();
        let velocity_noise = velocity_noise.max(NOISE_FLOOR[0]);
        let acceleration_noise = acceleration_noise.max(NOISE_FLOOR[1]);
        MultirateParams {
            predictor: PredictorParams {
                inertia: dof.inertia,
                linear_drag: dof.linear_drag,
                quadratic_drag: dof.quadratic_drag,
                actuator_time_constant_s: t_d_s,
                actuator_gain: 1.0,
                velocity_noise,
                acceleration_noise,
                acceleration_bias,
                // The acceleration is a regressor of the identification: its noise times m.
                // The jerk a step makes scales with the step: so does what the model may miss.
                jerk_density: defaults.jerk_density * dof.typical_step.powi(2),
                // With noisy sensors a fixed q caps the filter's memory, and the static error
                // at about the information floor of one memory's samples: in a hold let it grow.
                quiet_time_s: QUIET_TIME_S,
                force_noise: defaults
                    .force_noise
                    .min(0.01 * dof.max_force)
                    .max(10.0 * dof.inertia * acceleration_noise),
                ..defaults
            },
            ..MultirateParams::default()
        }
    }
}
