//! v and dv/dt of one DOF between measurements, from the model the law assumes, corrected by
//! every measurement that comes in.
//!
//! The law needs s = ė + C·e at its own rate (`shared/design/self-tuning.md`, §7–8); a vehicle
//! gives velocities at 2–50 Hz and, where it has an IMU, accelerations at 100–1000 Hz, both
//! noisy. Between them the predictor runs the plant the law is designed for:
//!
//!   T_d·dτ/dt + τ = K_d·u            (the thruster, made first-order by its controller)
//!   m·dv/dt + d₁·v + d₂·v|v| + f = τ  (the DOF; f a bias: buoyancy, a current, a tether)
//!
//! as a Kalman filter on x = (v, a). The model enters only through the change of a: over a
//! sub-step h, m·Δa = Δτ − (d₁ + 2·d₂·|v|)·Δv, so a bias f and any slowly varying force cancel,
//! and the error of m and d scales only what changes between two measurements. Where it is off,
//! white jerk of density q covers it. A measured velocity (σ_v) or acceleration (σ_a) is an
//! update; a measured thrust replaces the model's τ.
//!
//! m, d₁, d₂ and f are identified online from the corrected states by recursive least squares on
//! τ = m·a + d₁·v + d₂·v|v| + f, starting from the description's values: the paper's heavy
//! vehicle runs on the light vehicle's description (53 % off in m), and the self-tuning of C
//! still has to find its slope. The covariance of the estimate is kept below its prior, so that
//! forgetting without excitation (a held setpoint) cannot wind it up; the process noise takes
//! m's uncertainty as far as the residuals bear it out (`identification`).

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use super::drift::AccelerationDrift;
use super::identification::Identification;
use crate::params::{Checker, ParamError};

/// The model and noise of one DOF's predictor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PredictorParams {
    /// m: apparent mass (added mass included), kg or kg·m², as the description gives it.
    pub inertia: f64,
    /// d₁: linear drag, N·s/m.
    pub linear_drag: f64,
    /// d₂: quadratic drag, N·s²/m².
    pub quadratic_drag: f64,
    /// T_d of the first-order thruster, s.
    pub actuator_time_constant_s: f64,
    /// K_d of the first-order thruster, N per control unit.
    pub actuator_gain: f64,
    /// σ_v of a measured velocity, m/s or rad/s.
    pub velocity_noise: f64,
    /// σ_a of a measured acceleration, m/s² or rad/s².
    pub acceleration_noise: f64,
    /// q: density of the jerk the model does not explain, (m/s³)²·s.
    pub jerk_density: f64,
    /// How fast the unexplained jerk fades after a manoeuvre, s; 0: it does not. A manoeuvre is
    /// a setpoint change ([`Predictor::manoeuvre`]) or a measurement beyond `manoeuvre_gate`.
    /// In a held setpoint the model explains nearly all of a's change, so q falls as
    /// 1/(1 + t/T)² (to `quiet_floor`·q): the filter's memory grows with the hold, and its
    /// estimate's noise falls below what a fixed q allows (`docs/sensing.md`).
    pub quiet_time_s: f64,
    /// The share of q left in a long hold, in (0, 1].
    pub quiet_floor: f64,
    /// A measurement whose innovation exceeds this many of its standard deviations is a
    /// manoeuvre the model missed (a push, a current): q returns to its full density.
    pub manoeuvre_gate: f64,
    /// σ of a measured acceleration's offset (an accelerometer's bias, or its idea of g) before
    /// anything is measured, m/s²: the offset is then found from the velocities
    /// ([`AccelerationDrift`]) and taken off each acceleration. 0: none.
    pub acceleration_bias: f64,
    /// Over how long the velocities find that offset, s (the time constant of their weights).
    pub bias_window_s: f64,
    /// Identify m, d₁, d₂ and f online.
    pub identify: bool,
    /// σ of the identification's residual τ − (m·a + d₁·v + d₂·v|v| + f), N: how much one sample
    /// moves the estimate. The acceleration is a regressor, so its noise times m belongs here
    /// (about 10·m·σ_a; smaller makes the estimate follow the noise).
    pub force_noise: f64,
    /// Forgetting factor of the identification per measurement, in (0, 1].
    pub forgetting: f64,
}

impl Default for PredictorParams {
    /// The paper's light vehicle in surge, exact measurements.
    fn default() -> Self {
        Self {
            inertia: 700.0,
            linear_drag: 0.0,
            quadratic_drag: 500.0,
            actuator_time_constant_s: 0.1,
            actuator_gain: 50.0,
            velocity_noise: 1e-5,
            acceleration_noise: 1e-4,
            jerk_density: 1e-4,
            quiet_time_s: 0.0,
            quiet_floor: 1e-3,
            manoeuvre_gate: 5.0,
            acceleration_bias: 0.0,
            bias_window_s: 10.0,
            identify: true,
            force_noise: 1.0,
            forgetting: 0.995,
        }
    }
}

impl PredictorParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        c.positive("inertia", self.inertia)?;
        c.non_negative("linear_drag", self.linear_drag)?;
        c.non_negative("quadratic_drag", self.quadratic_drag)?;
        c.positive("actuator_time_constant_s", self.actuator_time_constant_s)?;
        c.positive("actuator_gain", self.actuator_gain)?;
        c.positive("velocity_noise", self.velocity_noise)?;
        c.positive("acceleration_noise", self.acceleration_noise)?;
        c.positive("jerk_density", self.jerk_density)?;
        c.non_negative("quiet_time_s", self.quiet_time_s)?;
        c.half_open("quiet_floor", self.quiet_floor, 0.0, 1.0)?;
        c.positive("manoeuvre_gate", self.manoeuvre_gate)?;
        c.non_negative("acceleration_bias", self.acceleration_bias)?;
        c.positive("bias_window_s", self.bias_window_s)?;
        c.positive("force_noise", self.force_noise)?;
        c.half_open("forgetting", self.forgetting, 0.0, 1.0)
    }
}

/// What the predictor knows of the DOF now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    pub velocity: f64,
    pub acceleration: f64,
    /// τ, the thrust the model holds.
    pub thrust: f64,
}

/// The predictor of one DOF. See the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Predictor {
    params: PredictorParams,
    /// (v, a) and its covariance.
    x: Vector2<f64>,
    p: Matrix2<f64>,
    drift: AccelerationDrift,
    thrust: f64,
    started: bool,
    plant: Identification,
    window: Window,
    /// Time since the last manoeuvre, s.
    quiet_s: f64,
    /// P of the same filter with the full q throughout: what P returns to at a manoeuvre.
    p_full: Matrix2<f64>,
    /// Running mean of the innovations, each in its own standard deviations.
    innovation_mean: f64,
}

/// Integrals since the last measured velocity that closed an identification window: without a
/// measured acceleration, m·Δv + d₁·∫v + d₂·∫v|v| + f·T = ∫τ identifies the plant from
/// velocities alone.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Window {
    /// The measured velocity the window started at; `None` before the first.
    start: Option<f64>,
    length_s: f64,
    thrust: f64,
    velocity: f64,
    drag: f64,
}

impl Window {
    /// Shortest window, s: over a shorter one the velocity's noise swamps its change.
    const LENGTH_S: f64 = 0.1;
    /// A window counts when its Δv exceeds this many times the noise of a Δv.
    const EXCITATION: f64 = 4.0;

    fn restart(&mut self, v: f64) {
        *self = Self {
            start: Some(v),
            ..Self::default()
        };
    }
}

impl Predictor {
    pub fn new(params: PredictorParams) -> Result<Self, ParamError> {
        params.validate("")?;
        Ok(Self {
            plant: Identification::new(&params),
            p: Self::prior(),
            drift: AccelerationDrift::new(
                params.acceleration_bias,
                params.velocity_noise,
                params.acceleration_noise,
                params.bias_window_s,
            ),
            params,
            x: Vector2::zeros(),
            thrust: 0.0,
            started: false,
            window: Window::default(),
            quiet_s: 0.0,
            p_full: Self::prior(),
            innovation_mean: 0.0,
        })
    }

    /// Nothing known of v and a.
    fn prior() -> Matrix2<f64> {
        Matrix2::from_diagonal(&Vector2::new(1.0, 1e2))
    }

    pub fn params(&self) -> &PredictorParams {
        &self.params
    }

    pub fn prediction(&self) -> Prediction {
        Prediction {
            velocity: self.x[0],
            acceleration: self.x[1],
            thrust: self.thrust,
        }
    }

    /// A velocity has been measured since the start or the last restart.
    pub fn started(&self) -> bool {
        self.started
    }

    /// The identified (m, d₁, d₂, f).
    pub fn identified(&self) -> [f64; 4] {
        self.plant.theta()
    }

    /// Advance `h` seconds with control signal `u` held.
    pub fn predict(&mut self, h: f64, u: f64) {
        if !(h > 0.0 && h.is_finite() && u.is_finite()) {
            return;
        }
        let p = &self.params;
        let [m, d1, d2, _] = self.plant.theta();
        let target = p.actuator_gain * u;
        let thrust = target + (self.thrust - target) * (-h / p.actuator_time_constant_s).exp();
        let slope = d1 + 2.0 * d2 * self.x[0].abs();
        // m·Δa = Δτ − slope·Δv, Δv ≈ h·(a + Δa/2), solved for Δa.
        let da = (thrust - self.thrust - slope * h * self.x[1]) / (m + 0.5 * slope * h);
        let a_new = self.x[1] + da;
        let v_mid = self.x[0] + 0.25 * h * (self.x[1] + a_new);
        self.x[0] += 0.5 * h * (self.x[1] + a_new);
        self.x[1] = a_new;
        let w = &mut self.window;
        w.length_s += h;
        w.thrust += 0.5 * h * (self.thrust + thrust);
        w.velocity += h * v_mid;
        w.drag += h * v_mid * v_mid.abs();
        self.thrust = thrust;
        self.drift.advance(h);
        // P ← F·P·Fᵀ + Q with F = [[1, h], [0, 1 − slope·h/m]].
        let f = Matrix2::new(1.0, h, 0.0, 1.0 - slope * h / m);
        // White jerk, plus what the uncertainty of the identified m leaves in Δa = Δτ/m (as far as
        // the residuals bear that uncertainty out).
        let da_var = (self.plant.inertia_variance() / (m * m)) * da * da;
        self.quiet_s += h;
        let q = p.jerk_density * self.jerk_share();
        self.p = f * self.p * f.transpose() + process_noise(q, h, da_var);
        if self.fades() {
            self.p_full =
                f * self.p_full * f.transpose() + process_noise(p.jerk_density, h, da_var);
        }
    }

    /// The share of q the time since the last manoeuvre leaves.
    fn jerk_share(&self) -> f64 {
        let p = &self.params;
        if !self.fades() {
            return 1.0;
        }
        (1.0 + self.quiet_s / p.quiet_time_s)
            .powi(-2)
            .max(p.quiet_floor)
    }

    /// The vehicle manoeuvres (a new setpoint, or a push the model missed): the filter is again
    /// the one of the full q, its covariance what that one's is now.
    pub fn manoeuvre(&mut self) {
        self.quiet_s = 0.0;
        if self.fades() {
            self.p = self.p_full;
        }
    }

    /// The unexplained jerk fades in a hold (`quiet_time_s` > 0).
    fn fades(&self) -> bool {
        self.params.quiet_time_s > 0.0
    }

    /// Forget v and dv/dt (not the identified plant): the next measured velocity starts afresh.
    pub fn restart(&mut self) {
        self.started = false;
        self.window = Window::default();
        self.p = Self::prior();
        self.p_full = self.p;
        self.quiet_s = 0.0;
    }

    /// A measured velocity; the part of its noise that reaches (v, a): gain × σ.
    pub fn correct_velocity(&mut self, v: f64) -> [f64; 2] {
        if !v.is_finite() {
            return [0.0; 2];
        }
        self.drift.velocity(v, self.x[1]);
        if !self.started {
            self.x[0] = v;
            self.x[1] = 0.0;
            self.started = true;
            return [0.0; 2];
        }
        let sigma = self.params.velocity_noise;
        // Only a velocity tells a manoeuvre: an acceleration carries its offset's residual.
        if self.fades() {
            self.detect_manoeuvre(v - self.x[0], self.p[(0, 0)] + sigma * sigma);
        }
        self.update(Vector2::new(1.0, 0.0), v, sigma)
    }

    /// A measured acceleration, less its estimated offset; the part of its noise that reaches
    /// (v, a).
    pub fn correct_acceleration(&mut self, a: f64) -> [f64; 2] {
        if !a.is_finite() {
            return [0.0; 2];
        }
        self.drift.acceleration(a);
        let a = a - self.drift.offset();
        self.update(Vector2::new(0.0, 1.0), a, self.params.acceleration_noise)
    }

    /// The measured acceleration's estimated offset, m/s².
    pub fn acceleration_offset(&self) -> f64 {
        self.drift.offset()
    }

    /// A measured thrust replaces the model's.
    pub fn correct_thrust(&mut self, thrust: f64) {
        if thrust.is_finite() {
            self.thrust = thrust;
        }
    }

    /// One identification sample after the measurements of a message: from the corrected
    /// (v, a) and the thrust when an acceleration was measured; otherwise, once a window has
    /// passed, from the measured velocity `v` against the window's start, if the velocity
    /// changed over it by more than its noise could.
    pub fn identify(&mut self, acceleration_measured: bool, v: Option<f64>) {
        if !(self.params.identify && self.started) {
            return;
        }
        let (forgetting, noise) = (self.params.forgetting, self.params.force_noise);
        if acceleration_measured {
            // No evidence from these samples: m's whole spread stays in the process noise, and
            // with it the room the velocities need to correct an accelerometer whose offset is
            // not yet found (auv-sim-bench's heave: 14 % overshoot, 4 % static error without).
            let (v, a) = (self.x[0], self.x[1]);
            self.plant
                .update([a, v, v * v.abs(), 1.0], self.thrust, forgetting, noise);
            return;
        }
        let Some(v) = v.filter(|v| v.is_finite()) else {
            return;
        };
        let w = self.window;
        match w.start {
            Some(start) if w.length_s >= Window::LENGTH_S => {
                // A window's residual is an impulse: the unexplained force over its length,
                // and the velocity's noise, which enters Δv twice, times m. Weighted so, a
                // window of a held setpoint would fit m to how the law answers the noise (its
                // thrust follows the noise at the window's start): only a window whose Δv the
                // noise could not make (4σ) counts.
                let dv_noise = std::f64::consts::SQRT_2 * self.params.velocity_noise;
                if (v - start).abs() > Window::EXCITATION * dv_noise {
                    let sigma_measured = self.plant.theta()[0] * dv_noise;
                    let sigma = (noise * w.length_s).hypot(sigma_measured);
                    let phi = [v - start, w.velocity, w.drag, w.length_s];
                    self.plant.weigh(phi, w.thrust, forgetting, sigma_measured);
                    self.plant.update(phi, w.thrust, forgetting, sigma);
                }
                self.window.restart(v);
            }
            Some(_) => {}
            None => self.window.restart(v),
        }
    }

    /// Kalman update with the measurement `z` = H·x of standard deviation `sigma`; returns
    /// gain × σ, the standard deviation of the step the measurement's noise gives (v, a).
    fn update(&mut self, h: Vector2<f64>, z: f64, sigma: f64) -> [f64; 2] {
        let innovation = z - h.dot(&self.x);
        let k = corrected(&mut self.p, h, sigma);
        if self.fades() {
            corrected(&mut self.p_full, h, sigma);
        }
        self.x += k * innovation;
        [k[0] * sigma, k[1] * sigma]
    }

    fn detect_manoeuvre(&mut self, innovation: f64, expected: f64) {
        const WEIGHT: f64 = 0.1;
        let normalised = innovation / expected.sqrt();
        self.innovation_mean += WEIGHT * (normalised - self.innovation_mean);
        let mean_sd = (WEIGHT / (2.0 - WEIGHT)).sqrt();
        let gate = self.params.manoeuvre_gate;
        if normalised.abs() > gate || self.innovation_mean.abs() > gate * mean_sd {
            self.manoeuvre();
            self.innovation_mean = 0.0;
        }
    }
}

/// Q over a sub-step `h` of white jerk of density `q` and a variance `da_var` of the model's Δa.
fn process_noise(q: f64, h: f64, da_var: f64) -> Matrix2<f64> {
    let q01 = q * h * h / 2.0 + 0.5 * h * da_var;
    Matrix2::new(
        q * h.powi(3) / 3.0 + 0.25 * h * h * da_var,
        q01,
        q01,
        q * h + da_var,
    )
}

/// P after a measurement H·x of standard deviation `sigma`; returns the Kalman gain.
fn corrected(p: &mut Matrix2<f64>, h: Vector2<f64>, sigma: f64) -> Vector2<f64> {
    let ph = *p * h;
    let k = ph / (h.dot(&ph) + sigma * sigma);
    *p -= k * ph.transpose();
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{OneDofParams, OneDofPlant, Thruster, ThrusterParams};

    fn plant(mass: f64, drag: f64) -> OneDofPlant {
        OneDofPlant::new(
            OneDofParams {
                mass,
                linear_damping: 0.0,
                quadratic_damping: drag,
            },
            Thruster::new(ThrusterParams::default()).unwrap(),
        )
        .unwrap()
    }

    /// Drive the plant with a chirp-like u, measuring v and a every `every` ms; return the worst
    /// acceleration error of the prediction between measurements after the first second.
    fn worst_error(params: PredictorParams, truth: &mut OneDofPlant, every: usize) -> f64 {
        let mut pred = Predictor::new(params).unwrap();
        let mut worst: f64 = 0.0;
        let h = 1e-3;
        for k in 0..4000 {
            let t = k as f64 * h;
            let u = 8.0 * (3.0 * t).sin() + 4.0 * (11.0 * t).sin();
            if k % every == 0 {
                pred.correct_thrust(truth.thruster_reading().thrust);
                pred.correct_velocity(truth.velocity());
                pred.correct_acceleration(truth.acceleration(u, 0.0));
                pred.identify(true, None);
            } else if t > 1.0 {
                worst =
                    worst.max((pred.prediction().acceleration - truth.acceleration(u, 0.0)).abs());
            }
            pred.predict(h, u);
            truth.step(u, 0.0, h, 4);
        }
        worst
    }

    #[test]
    fn an_exact_model_predicts_between_measurements() {
        let worst = worst_error(
            PredictorParams {
                identify: false,
                ..PredictorParams::default()
            },
            &mut plant(700.0, 500.0),
            20,
        );
        assert!(worst < 2e-3, "worst acceleration error {worst}");
    }

    #[test]
    fn identification_finds_a_vehicle_twice_as_heavy() {
        let wrong = PredictorParams {
            identify: false,
            ..PredictorParams::default()
        };
        let without = worst_error(wrong.clone(), &mut plant(1500.0, 1000.0), 20);
        let with = worst_error(
            PredictorParams {
                identify: true,
                ..wrong
            },
            &mut plant(1500.0, 1000.0),
            20,
        );
        assert!(
            with < without / 4.0,
            "with identification {with}, without {without}"
        );
        let mut pred = Predictor::new(PredictorParams::default()).unwrap();
        let mut truth = plant(1500.0, 1000.0);
        for k in 0..4000 {
            let u = 8.0 * (3e-3 * k as f64).sin();
            if k % 20 == 0 {
                pred.correct_thrust(truth.thruster_reading().thrust);
                pred.correct_velocity(truth.velocity());
                pred.correct_acceleration(truth.acceleration(u, 0.0));
                pred.identify(true, None);
            }
            pred.predict(1e-3, u);
            truth.step(u, 0.0, 1e-3, 4);
        }
        let m = pred.identified()[0];
        assert!((m - 1500.0).abs() < 75.0, "identified m {m}");
    }

    /// Run `ms` milliseconds, the velocity measured every 5 ms with 2 mm/s of seeded noise and
    /// nothing else; `law(k, v)` at each measurement gives the u held until the next.
    fn on_noisy_velocities(
        pred: &mut Predictor,
        truth: &mut OneDofPlant,
        seed: u64,
        ms: usize,
        mut law: impl FnMut(usize, f64) -> f64,
    ) {
        let mut rng = crate::rng::Rng::new(seed);
        let mut u = 0.0;
        for k in 0..ms {
            if k % 5 == 0 {
                let v = truth.velocity() + crate::sim::sensing::gaussian(&mut rng, 0.002);
                u = law(k, v);
                pred.correct_thrust(truth.thruster_reading().thrust);
                pred.correct_velocity(v);
                pred.identify(false, Some(v));
            }
            pred.predict(1e-3, u);
            truth.step(u, 0.0, 1e-3, 4);
        }
    }

    #[test]
    fn a_held_setpoint_leaves_the_described_plant() {
        // At rest, a law answers the velocity's noise: windows of Δv against ∫τ would fit m to
        // that answer (it drove m to its clamp over 1 s on the Shoebox's yaw).
        let params = PredictorParams {
            velocity_noise: 0.002,
            ..PredictorParams::default()
        };
        let mut pred = Predictor::new(params).unwrap();
        on_noisy_velocities(&mut pred, &mut plant(700.0, 500.0), 7, 5000, |_, v| {
            -400.0 * v
        });
        let m = pred.identified()[0];
        assert!((m - 700.0).abs() < 1e-9, "identified m {m}");
    }

    #[test]
    fn velocities_alone_identify_the_mass() {
        // 50 Hz velocities, no acceleration: the windows of ∫τ against Δv find m.
        let mut pred = Predictor::new(PredictorParams::default()).unwrap();
        let mut truth = plant(1500.0, 1000.0);
        for k in 0..8000 {
            let u = 8.0 * (3e-3 * k as f64).sin();
            if k % 20 == 0 {
                pred.correct_thrust(truth.thruster_reading().thrust);
                pred.correct_velocity(truth.velocity());
                pred.identify(false, Some(truth.velocity()));
            }
            pred.predict(1e-3, u);
            truth.step(u, 0.0, 1e-3, 4);
        }
        let [m, _, d2, _] = pred.identified();
        assert!((m - 1500.0).abs() < 150.0, "identified m {m}");
        assert!(d2 > 500.0, "identified d₂ {d2}");
    }

    #[test]
    fn velocity_windows_find_the_mass_within_a_step() {
        // A window weighs by its velocity's noise (2 mm/s here) and by the force unexplained
        // over its length: the first second of a step finds the inertia of a small DOF (a
        // yaw of 17 kg·m² described as 10), while the step's tuning still needs it.
        let mut pred = Predictor::new(PredictorParams {
            inertia: 10.0,
            quadratic_drag: 4.0,
            velocity_noise: 0.002,
            ..PredictorParams::default()
        })
        .unwrap();
        on_noisy_velocities(&mut pred, &mut plant(17.0, 4.0), 3, 1000, |k, _| {
            if k < 300 {
                0.4
            } else {
                0.1
            }
        });
        let m = pred.identified()[0];
        assert!((m - 17.0).abs() < 1.7, "identified m {m}");
    }

    /// A hold at u = 4 for 8 s, then an unmodelled push of 100 N for 1 s, velocities every
    /// 20 ms with 5 mm/s of seeded noise: the RMS error of the estimated v over the hold's last
    /// 2 s, and the worst from 0.3 s into the push to its end.
    fn hold_then_push(quiet_time_s: f64) -> (f64, f64) {
        let params = PredictorParams {
            velocity_noise: 0.005,
            identify: false,
            quiet_time_s,
            ..PredictorParams::default()
        };
        let mut pred = Predictor::new(params).unwrap();
        let mut truth = plant(700.0, 500.0);
        let mut rng = crate::rng::Rng::new(3);
        let (mut hold_sq, mut hold_n, mut pushed) = (0.0, 0, 0.0_f64);
        for k in 0..9000 {
            let disturbance = if k >= 8000 { 100.0 } else { 0.0 };
            if k % 20 == 0 {
                pred.correct_thrust(truth.thruster_reading().thrust);
                pred.correct_velocity(
                    truth.velocity() + crate::sim::sensing::gaussian(&mut rng, 0.005),
                );
            }
            pred.predict(1e-3, 4.0);
            truth.step(4.0, disturbance, 1e-3, 4);
            let error = pred.prediction().velocity - truth.velocity();
            if (6000..8000).contains(&k) {
                hold_sq += error * error;
                hold_n += 1;
            } else if k >= 8300 {
                pushed = pushed.max(error.abs());
            }
        }
        ((hold_sq / hold_n as f64).sqrt(), pushed)
    }

    #[test]
    fn a_hold_lengthens_the_memory_and_a_push_shortens_it() {
        let (fixed, fixed_push) = hold_then_push(0.0);
        let (quiet, quiet_push) = hold_then_push(0.2);
        assert!(
            quiet < fixed / 2.0,
            "hold RMS: quiet {quiet}, fixed q {fixed}"
        );
        // The push (0.14 m/s² unexplained) is found as a manoeuvre: the estimate follows it.
        assert!(
            quiet_push < 2.0 * fixed_push.max(0.005),
            "in the push: quiet {quiet_push}, fixed q {fixed_push}"
        );
    }
}
