//! Thruster controllers: make a real thruster behave like the first-order model
//! T_d·dτ_m/dt + τ_m = K_d·u that the velocity law assumes (Filaretov et al. 1998 in the paper).
//!
//! # The adaptive law
//!
//! Measurements: the rotor speed Ω (every ESC reports it) and the delivered thrust T (a load cell,
//! or the vehicle's thrust estimate). Unknown: the rotor's inertia, motor gain and friction, and
//! the thrust map. Each control step k, with the velocity controller's u_k:
//!
//! 1. **Reference model**, discretised exactly for a held u: τ_m(k+1) = τ_m(k) +
//!    (1 − e^(−dt/T_d))·(K_d·u_k − τ_m(k)). The thrust the thruster must deliver at k+1 is
//!    therefore known at k, so the controller aims at it without a sample of lag.
//! 2. **Thrust map estimate.** Outside the dead zone T = c·(φ − δ) with φ = Ω|Ω|, linear in
//!    θ = (c, −c·δ). Recursive least squares with forgetting, one estimator per direction of
//!    rotation, fed with (φ_k, T_k) whenever |T_k| is above 1 % of the rated thrust.
//! 3. **Map inversion:** the rotor speed that gives τ_m(k+1), Ω_d(k+1) = sign(φ_d)·√|φ_d| with
//!    φ_d = (τ_m(k+1) − θ̂₂)/θ̂₁ on the side of sign(τ_m).
//! 4. **Rotor inverse dynamics.** The rotor obeys J·dΩ/dt = k_t·V − k₁·Ω − k₂·Ω|Ω|, i.e.
//!    V = ψᵀ·(dΩ/dt, Ω, Ω|Ω|) with ψ = (J, k₁, k₂)/k_t. The command is
//!    V_k = ψ̂ᵀ·(r_k, Ω_k, Ω_k|Ω_k|), r_k = (Ω_d(k+1) − Ω_d(k))/dt + κ·(Ω_d(k) − Ω_k)/dt:
//!    feed-forward of the desired speed's rate plus a speed correction of gain κ per step.
//! 5. **Thrust integral.** The thrust target of step 3 is τ_m(k+1) + z, with
//!    z ← z + k_z·dt·(τ_m(k) − T_k): whatever the estimates still get wrong (small thrusts below
//!    the estimation threshold, a drifting map) would leave a steady thrust error, and through
//!    the velocity law's k_u2 term a static velocity error. Not integrated while the voltage
//!    limit holds the rotor back.
//! 6. **Rotor estimate.** Every step the pair (V_{k−1} as applied, after the voltage limit;
//!    ((Ω_k − Ω_{k−1})/dt, Ω_{k−1}, Ω_{k−1}|Ω_{k−1}|)) is one exact linear regression sample for ψ;
//!    recursive least squares with forgetting, regressors scaled by the nominal values. Using the
//!    applied voltage keeps saturation from corrupting the estimate.
//!
//! With adaptation off (`nonadaptive`) the same inversion runs on the nominal parameters: that is
//! the "fixed nominal inversion" the adaptive controller is compared with.

use serde::{Deserialize, Serialize};

use crate::params::{Checker, ParamError};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThrusterControlMode {
    /// The thruster is the first-order model itself: u goes straight through.
    PassThrough,
    /// Adaptive inversion (module docs).
    Adaptive,
    /// The same inversion with the nominal parameters, no adaptation.
    Nonadaptive,
    /// The vehicle takes thrust in newtons (a wrench, or per-thruster thrust through an
    /// allocator) and delivers it at once: the command is the reference model's thrust
    /// τ_m(k+1) itself, held within ±`rated_thrust`. The actuator the law sees is then the
    /// first-order model exactly, whatever the vehicle is.
    ThrustDemand,
}

/// Parameters of one thruster controller. `nominal_*` is what the controller believes of the
/// thruster before it adapts; the real thruster may differ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThrusterControlParams {
    pub mode: ThrusterControlMode,
    /// T_d of the reference model, s. Paper: 0.1.
    pub t_d_s: f64,
    /// K_d of the reference model, N per control unit. Paper: 50.
    pub k_d: f64,
    /// Nominal rotor inertia J, kg·m².
    pub nominal_inertia: f64,
    /// Nominal motor torque per volt k_t, N·m/V.
    pub nominal_torque_gain: f64,
    /// Nominal linear rotor friction k₁, N·m·s/rad.
    pub nominal_k_v1: f64,
    /// Nominal quadratic rotor drag k₂, N·m·s²/rad².
    pub nominal_k_v2: f64,
    /// Nominal thrust coefficient c, N·s²/rad² (both directions).
    pub nominal_thrust_coefficient: f64,
    /// Rated thrust, N: scales the estimators and the estimation threshold.
    pub rated_thrust: f64,
    /// Voltage limit of the motor driver, V.
    pub voltage_limit: f64,
    /// κ: share of the speed error corrected per step, in (0, 1].
    pub speed_feedback: f64,
    /// Rate of the integral correction of the thrust error, 1/s (adaptive mode). Default 20.
    pub thrust_integral_rate: f64,
    /// RLS forgetting factor λ per step, in (0.9, 1].
    pub forgetting: f64,
    /// Initial RLS covariance of the scaled parameters (larger: faster first adaptation).
    pub initial_covariance: f64,
}

impl Default for ThrusterControlParams {
    fn default() -> Self {
        Self {
            mode: ThrusterControlMode::PassThrough,
            t_d_s: 0.1,
            k_d: 50.0,
            nominal_inertia: 1.0,
            nominal_torque_gain: 1.0,
            nominal_k_v1: 0.0,
            nominal_k_v2: 1.0,
            nominal_thrust_coefficient: 1.0,
            rated_thrust: 1.0,
            voltage_limit: f64::INFINITY,
            speed_feedback: 0.5,
            thrust_integral_rate: 20.0,
            forgetting: 0.999,
            initial_covariance: 100.0,
        }
    }
}

impl ThrusterControlParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        c.positive("t_d_s", self.t_d_s)?;
        c.positive("k_d", self.k_d)?;
        if self.mode == ThrusterControlMode::ThrustDemand {
            c.positive("rated_thrust", self.rated_thrust)?;
        }
        if matches!(
            self.mode,
            ThrusterControlMode::Adaptive | ThrusterControlMode::Nonadaptive
        ) {
            c.positive("nominal_inertia", self.nominal_inertia)?;
            c.positive("nominal_torque_gain", self.nominal_torque_gain)?;
            c.non_negative("nominal_k_v1", self.nominal_k_v1)?;
            c.non_negative("nominal_k_v2", self.nominal_k_v2)?;
            c.positive(
                "nominal_thrust_coefficient",
                self.nominal_thrust_coefficient,
            )?;
            c.positive("rated_thrust", self.rated_thrust)?;
            c.positive("voltage_limit", self.voltage_limit)?;
            c.half_open("speed_feedback", self.speed_feedback, 0.0, 1.0)?;
            c.non_negative("thrust_integral_rate", self.thrust_integral_rate)?;
            c.half_open("forgetting", self.forgetting, 0.9, 1.0)?;
            c.positive("initial_covariance", self.initial_covariance)?;
        }
        Ok(())
    }
}

/// What the thruster reports back each step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThrusterFeedback {
    /// Ω, rad/s (0 for a first-order thruster).
    pub rotor_speed: f64,
    /// Delivered thrust T, N.
    pub thrust: f64,
}

/// Number of adaptive estimates reported in [`ThrusterCommand::parameters`].
pub const ESTIMATE_COUNT: usize = 7;

/// Names of [`ThrusterCommand::parameters`], in order.
pub const ESTIMATE_NAMES: [&str; ESTIMATE_COUNT] = [
    "inertia_per_torque_gain",  // ψ₁ = J/k_t, V·s²/rad
    "k_v1_per_torque_gain",     // ψ₂ = k₁/k_t, V·s/rad
    "k_v2_per_torque_gain",     // ψ₃ = k₂/k_t, V·s²/rad²
    "thrust_coefficient_right", // ĉ for Ω > 0, N·s²/rad²
    "thrust_coefficient_left",  // ĉ for Ω < 0
    "dead_zone_right",          // δ̂ for Ω > 0, rad²/s²
    "dead_zone_left",           // δ̂ for Ω < 0
];

/// One step's output of a thruster controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrusterCommand {
    /// What goes to the thruster: u for pass-through, the thrust for thrust demand, the
    /// voltage otherwise.
    pub command: f64,
    /// τ_m(k+1), the reference model's thrust the command aims at.
    pub thrust_reference: f64,
    /// Thrust delivered now (the feedback passed on).
    pub thrust: f64,
    pub adapting: bool,
    pub parameters: [f64; ESTIMATE_COUNT],
    /// The reference model's thrust sits at ±`rated_thrust` (thrust-demand mode).
    pub saturated: bool,
}

/// Recursive least squares over `D` parameters with forgetting and a covariance cap.
#[derive(Debug, Clone, PartialEq)]
struct Rls<const D: usize> {
    theta: [f64; D],
    p: [[f64; D]; D],
    forgetting: f64,
    p_max: f64,
}

impl<const D: usize> Rls<D> {
    fn new(theta: [f64; D], p0: f64, forgetting: f64) -> Self {
        let mut p = [[0.0; D]; D];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = p0;
        }
        Self {
            theta,
            p,
            forgetting,
            p_max: p0,
        }
    }

    fn predict(&self, x: &[f64; D]) -> f64 {
        self.theta.iter().zip(x).map(|(t, x)| t * x).sum()
    }

    fn update(&mut self, x: &[f64; D], y: f64) {
        let px: [f64; D] = std::array::from_fn(|i| (0..D).map(|j| self.p[i][j] * x[j]).sum());
        let denom = self.forgetting + x.iter().zip(&px).map(|(a, b)| a * b).sum::<f64>();
        if !(denom.is_finite() && denom > 0.0) {
            return;
        }
        let err = y - self.predict(x);
        for (theta, px) in self.theta.iter_mut().zip(&px) {
            *theta += px * err / denom;
        }
        for i in 0..D {
            for j in 0..D {
                self.p[i][j] = (self.p[i][j] - px[i] * px[j] / denom) / self.forgetting;
            }
        }
        // Cap the covariance so that forgetting without excitation cannot wind it up.
        let trace: f64 = (0..D).map(|i| self.p[i][i]).sum();
        let cap = self.p_max * D as f64;
        if trace > cap {
            let k = cap / trace;
            self.p.iter_mut().flatten().for_each(|v| *v *= k);
        }
    }
}

/// The adaptive (or nominal) inversion of one rotor thruster. See the module docs.
#[derive(Debug, Clone, PartialEq)]
struct Inversion {
    adapt: bool,
    /// Scales: ψ = ψ_scaled ⊙ psi_nominal; φ in units of φ_scale; thrust in rated units.
    psi_nominal: [f64; 3],
    phi_scale: f64,
    rated: f64,
    rotor: Rls<3>,
    map_right: Rls<2>,
    map_left: Rls<2>,
    speed_target: f64,
    previous: Option<(f64, f64)>, // (Ω, V applied) of the last step
    /// τ_m the last command aimed at, and the integral correction of the thrust target.
    aimed: Option<f64>,
    thrust_integral: f64,
}

impl Inversion {
    fn new(p: &ThrusterControlParams, adapt: bool) -> Self {
        let kt = p.nominal_torque_gain;
        let psi_nominal = [
            p.nominal_inertia / kt,
            p.nominal_k_v1.max(1e-12) / kt,
            p.nominal_k_v2.max(1e-12) / kt,
        ];
        // Speed at which the nominal map gives the rated thrust.
        let phi_scale = p.rated_thrust / p.nominal_thrust_coefficient;
        let c_scaled = p.nominal_thrust_coefficient * phi_scale / p.rated_thrust; // = 1
        let map = Rls::new([c_scaled, 0.0], p.initial_covariance, p.forgetting);
        let mut rotor = Rls::new([1.0, 1.0, 1.0], p.initial_covariance, p.forgetting);
        if p.nominal_k_v1 <= 0.0 {
            rotor.theta[1] = 0.0;
        }
        Self {
            adapt,
            psi_nominal,
            phi_scale,
            rated: p.rated_thrust,
            rotor,
            map_right: map.clone(),
            map_left: map,
            speed_target: 0.0,
            previous: None,
            aimed: None,
            thrust_integral: 0.0,
        }
    }

    /// Rotor speed giving `thrust` by the current map estimate.
    fn speed_for(&self, thrust: f64) -> f64 {
        let t = thrust / self.rated;
        let phi = if t > 0.0 {
            let [c, b] = self.map_right.theta;
            ((t - b) / c.max(1e-6)).max(0.0)
        } else if t < 0.0 {
            let [c, b] = self.map_left.theta;
            ((t - b) / c.max(1e-6)).min(0.0)
        } else {
            0.0
        } * self.phi_scale;
        phi.signum() * phi.abs().sqrt()
    }

    fn rotor_regressor(&self, rate: f64, speed: f64) -> [f64; 3] {
        [
            rate * self.psi_nominal[0],
            speed * self.psi_nominal[1],
            speed * speed.abs() * self.psi_nominal[2],
        ]
    }

    fn step(
        &mut self,
        thrust_target: f64,
        fb: &ThrusterFeedback,
        dt_s: f64,
        p: &ThrusterControlParams,
    ) -> f64 {
        let speed = fb.rotor_speed;
        if self.adapt {
            if let Some((speed_prev, v_prev)) = self.previous {
                let x = self.rotor_regressor((speed - speed_prev) / dt_s, speed_prev);
                self.rotor.update(&x, v_prev);
            }
            let phi = speed * speed.abs() / self.phi_scale;
            let t = fb.thrust / self.rated;
            if t.abs() > 0.01 {
                if t > 0.0 && phi > 0.0 {
                    self.map_right.update(&[phi, 1.0], t);
                } else if t < 0.0 && phi < 0.0 {
                    self.map_left.update(&[phi, 1.0], t);
                }
            }
        }
        if self.adapt {
            // What the model and rotor estimates still get wrong (small thrusts below the
            // estimation threshold, a drifting map) shows as a steady thrust error; integrate it
            // out, but not while the voltage limit holds the rotor back.
            if let (Some(aimed), Some((_, v_prev))) = (self.aimed, self.previous) {
                let error = aimed - fb.thrust;
                let saturated = v_prev.abs() >= p.voltage_limit && error * v_prev > 0.0;
                if !saturated {
                    self.thrust_integral += p.thrust_integral_rate * dt_s * error;
                }
            }
            self.aimed = Some(thrust_target);
        }
        let target_next = self.speed_for(thrust_target + self.thrust_integral);
        if self.previous.is_none() {
            self.speed_target = speed;
        }
        let rate = (target_next - self.speed_target) / dt_s
            + p.speed_feedback * (self.speed_target - speed) / dt_s;
        let voltage = self
            .rotor
            .predict(&self.rotor_regressor(rate, speed))
            .clamp(-p.voltage_limit, p.voltage_limit);
        let voltage = if voltage.is_finite() { voltage } else { 0.0 };
        self.speed_target = target_next;
        self.previous = Some((speed, voltage));
        voltage
    }

    fn estimates(&self) -> [f64; ESTIMATE_COUNT] {
        let psi: [f64; 3] = std::array::from_fn(|i| self.rotor.theta[i] * self.psi_nominal[i]);
        let c = |m: &Rls<2>| m.theta[0] * self.rated / self.phi_scale;
        let delta = |m: &Rls<2>| -m.theta[1] / m.theta[0].max(1e-6) * self.phi_scale;
        [
            psi[0],
            psi[1],
            psi[2],
            c(&self.map_right),
            c(&self.map_left),
            delta(&self.map_right),
            delta(&self.map_left),
        ]
    }
}

/// The thruster controller of one DOF.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrusterController {
    params: ThrusterControlParams,
    /// τ_m, the reference model's state; `None` until the first step.
    reference: Option<f64>,
    inversion: Option<Inversion>,
}

impl ThrusterController {
    pub fn new(params: ThrusterControlParams) -> Result<Self, ParamError> {
        params.validate("")?;
        let inversion = match params.mode {
            ThrusterControlMode::PassThrough | ThrusterControlMode::ThrustDemand => None,
            ThrusterControlMode::Adaptive => Some(Inversion::new(&params, true)),
            ThrusterControlMode::Nonadaptive => Some(Inversion::new(&params, false)),
        };
        Ok(Self {
            params,
            reference: None,
            inversion,
        })
    }

    pub fn params(&self) -> &ThrusterControlParams {
        &self.params
    }

    /// One step: the velocity controller asks for `u`; the thruster reports `feedback`.
    pub fn step(&mut self, u: f64, feedback: &ThrusterFeedback, dt_s: f64) -> ThrusterCommand {
        let p = &self.params;
        let tau_m = *self.reference.get_or_insert(feedback.thrust);
        let alpha = 1.0 - (-dt_s / p.t_d_s).exp();
        let mut tau_next = tau_m + alpha * (p.k_d * u - tau_m);
        let mut saturated = false;
        // The demand a vehicle holds over the interval: the first-order thrust's mean over it,
        // so that the vehicle gets the impulse the law's model gives (the thrust at the
        // interval's end, held, would lead the model by an interval: 20 ms at 50 Hz).
        let mut demand = if dt_s > 0.0 {
            p.k_d * u + (tau_m - p.k_d * u) * alpha * p.t_d_s / dt_s
        } else {
            tau_m
        };
        if p.mode == ThrusterControlMode::ThrustDemand {
            // A saturated actuator's model state is the thrust it really delivers.
            let limit = |x: f64| x.clamp(-p.rated_thrust, p.rated_thrust);
            saturated = limit(tau_next) != tau_next || limit(demand) != demand;
            (tau_next, demand) = (limit(tau_next), limit(demand));
        }
        self.reference = Some(tau_next);
        let (command, adapting, parameters) = match &mut self.inversion {
            None if p.mode == ThrusterControlMode::ThrustDemand => {
                (demand, false, [f64::NAN; ESTIMATE_COUNT])
            }
            None => (u, false, [f64::NAN; ESTIMATE_COUNT]),
            Some(inv) => {
                let v = inv.step(tau_next, feedback, dt_s, p);
                (v, inv.adapt, inv.estimates())
            }
        };
        ThrusterCommand {
            command,
            thrust_reference: tau_next,
            thrust: feedback.thrust,
            adapting,
            parameters,
            saturated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thrust_demand_is_the_first_order_model_held_within_the_rating() {
        let params = ThrusterControlParams {
            mode: ThrusterControlMode::ThrustDemand,
            t_d_s: 0.1,
            k_d: 1.0,
            rated_thrust: 40.0,
            ..ThrusterControlParams::default()
        };
        let mut tc = ThrusterController::new(params).unwrap();
        let dt = 0.02;
        let mut thrust = 0.0;
        // ∫ 10·(1 − e^(−t/T_d)) dt from 0 to t.
        let impulse = |t: f64| 10.0 * (t - 0.1 * (1.0 - (-t / 0.1).exp()));
        for k in 0..50 {
            let out = tc.step(
                10.0,
                &ThrusterFeedback {
                    rotor_speed: 0.0,
                    thrust,
                },
                dt,
            );
            let (t0, t) = (k as f64 * dt, (k + 1) as f64 * dt);
            let exact = 10.0 * (1.0 - (-t / 0.1).exp());
            assert!((out.thrust_reference - exact).abs() < 1e-9, "step {k}");
            // Held over the interval, the demand gives the model's impulse.
            let mean = (impulse(t) - impulse(t0)) / dt;
            assert!(
                (out.command - mean).abs() < 1e-9,
                "step {k}: demand {}",
                out.command
            );
            thrust = out.thrust_reference;
        }
        let out = tc.step(
            1000.0,
            &ThrusterFeedback {
                rotor_speed: 0.0,
                thrust,
            },
            1.0,
        );
        assert_eq!(out.command, 40.0, "held at the rating");
    }
}
