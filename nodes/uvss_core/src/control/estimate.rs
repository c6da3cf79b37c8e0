//! dv/dt from measured velocities: a Kalman filter on a constant-acceleration model.
//!
//! The law needs ė = −dv/dt clean (`shared/design/self-tuning.md`, §7: a plain difference of a
//! velocity with 1 mm/s of noise costs 14–23 % overshoot). Vehicles without an accelerometer the
//! controllers can use give only odometry, so the acceleration is estimated: state (v, a), a
//! driven by white jerk of spectral density q, v measured with standard deviation σ_v. Each
//! sample is a predict over the time since the last one (odometry need not come at a fixed rate)
//! and an update. The filter's bandwidth is about (q·Δt/σ_v²)^(1/4): with exact velocities
//! (σ_v small) it is the backward difference, with noisy ones it trades lag against noise, and
//! the lag is what the law feels (measure it against the control rate before trusting it).

use serde::{Deserialize, Serialize};

use crate::params::{Checker, ParamError};

/// Noise model of [`AccelerationEstimator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorParams {
    /// σ_v, standard deviation of the measured velocity, m/s or rad/s. Default 1e-4: a
    /// simulator's exact odometry.
    pub velocity_noise: f64,
    /// q, spectral density of the jerk, (m/s³)²·s. Default 1e4: accelerations that change
    /// within a few milliseconds, as a 0.1 s actuator's reaching phase makes them.
    pub jerk_density: f64,
}

impl Default for EstimatorParams {
    fn default() -> Self {
        Self {
            velocity_noise: 1e-4,
            jerk_density: 1e4,
        }
    }
}

impl EstimatorParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        c.positive("velocity_noise", self.velocity_noise)?;
        c.positive("jerk_density", self.jerk_density)
    }
}

/// The estimator of one DOF.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationEstimator {
    params: EstimatorParams,
    /// (v, a) and its covariance; `None` before the first sample.
    state: Option<([f64; 2], [[f64; 2]; 2])>,
}

impl AccelerationEstimator {
    pub fn new(params: EstimatorParams) -> Self {
        Self {
            params,
            state: None,
        }
    }

    /// Forget the history (the vehicle restarted, or the input went stale).
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Take velocity `v` measured `dt_s` after the previous sample; the estimated dv/dt.
    pub fn update(&mut self, v: f64, dt_s: f64) -> f64 {
        let r = self.params.velocity_noise.powi(2);
        let Some((x, p)) = self.state.as_mut() else {
            // Nothing is known of the acceleration yet: a wide prior on it.
            self.state = Some(([v, 0.0], [[r, 0.0], [0.0, 1e6]]));
            return 0.0;
        };
        let q = self.params.jerk_density;
        let dt = dt_s.max(0.0);
        // Predict: x ← F·x, P ← F·P·Fᵀ + Q, F = [[1, dt], [0, 1]].
        let x_pred = [x[0] + dt * x[1], x[1]];
        let fp = [
            [p[0][0] + dt * p[1][0], p[0][1] + dt * p[1][1]],
            [p[1][0], p[1][1]],
        ];
        let mut pp = [
            [fp[0][0] + dt * fp[0][1], fp[0][1]],
            [fp[1][0] + dt * fp[1][1], fp[1][1]],
        ];
        pp[0][0] += q * dt.powi(3) / 3.0;
        pp[0][1] += q * dt.powi(2) / 2.0;
        pp[1][0] += q * dt.powi(2) / 2.0;
        pp[1][1] += q * dt;
        // Update with the measured v (H = [1, 0]).
        let innovation = v - x_pred[0];
        let s = pp[0][0] + r;
        let k = [pp[0][0] / s, pp[1][0] / s];
        *x = [x_pred[0] + k[0] * innovation, x_pred[1] + k[1] * innovation];
        *p = [
            [(1.0 - k[0]) * pp[0][0], (1.0 - k[0]) * pp[0][1]],
            [pp[1][0] - k[1] * pp[0][0], pp[1][1] - k[1] * pp[0][1]],
        ];
        x[1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_velocities_give_the_acceleration_of_a_smooth_motion() {
        // v = sin(2t), sampled at 1 kHz and at 100 Hz: dv/dt = 2·cos(2t).
        for dt in [1e-3, 1e-2] {
            let mut est = AccelerationEstimator::new(EstimatorParams::default());
            let mut worst: f64 = 0.0;
            for k in 0..(4.0 / dt) as usize {
                let t = k as f64 * dt;
                let a = est.update((2.0 * t).sin(), dt);
                if t > 0.5 {
                    worst = worst.max((a - 2.0 * (2.0 * t).cos()).abs());
                }
            }
            // The backward difference's own error is dt·|d²v/dt²|/2 ≤ 2·dt.
            assert!(worst < 2.5 * dt + 1e-3, "dt {dt}: worst error {worst}");
        }
    }

    #[test]
    fn noise_is_traded_for_lag() {
        let rng = &mut crate::rng::Rng::new(7);
        let run = |params: EstimatorParams, rng: &mut crate::rng::Rng| {
            let mut est = AccelerationEstimator::new(params);
            let mut sq = 0.0;
            for k in 0..4000 {
                // Uniform noise of standard deviation 1 mm/s.
                let unit = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let a = est.update(0.5 + 1e-3 * 12f64.sqrt() * unit, 1e-3);
                if k > 1000 {
                    sq += a * a;
                }
            }
            (sq / 3000.0f64).sqrt()
        };
        let raw = run(EstimatorParams::default(), rng);
        let tuned = run(
            EstimatorParams {
                velocity_noise: 1e-3,
                jerk_density: 100.0,
            },
            rng,
        );
        assert!(tuned < raw / 3.0, "rms {tuned} vs {raw}");
    }
}
