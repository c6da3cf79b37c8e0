//! The velocity law at its own rate between a vehicle's slower, noisier measurements.
//!
//! The relay and the μ measurement need the rate: at 50 Hz a switching instant is known to
//! 20 ms and the heavy vehicle's short intervals last one or two samples (μ ≈ 0.5, 13 %
//! overshoot with exact measurements). The loop itself is not too fast for 50 Hz (1/C and T_d
//! span 5–10 samples). So at each control message the law runs on the [`Predictor`] at
//! `internal_rate_hz` through the interval until the next message is expected, and the vehicle
//! is sent the interval's mean control signal: what the law would have applied on average, had
//! it run at the internal rate on the real plant. Each measurement corrects the predictor before
//! the law's first sub-step, and the law's own clock follows the messages' stamps: an interval
//! longer than expected is finished on the prediction when its message comes; one shorter cuts
//! the next interval's emulation by the time the law ran ahead.
//!
//! A measurement at the internal rate or faster gives one sub-step per message with the
//! measured values themselves: the law as it is at 1 kHz, to the last bit.

use serde::{Deserialize, Serialize};

use super::predictor::{Prediction, Predictor, PredictorParams};
use super::vss::{VssController, VssInput, VssOutput, VssParams};
use crate::params::{Checker, ParamError};

/// How the law runs between measurements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MultirateParams {
    /// Rate of the law's sub-steps, Hz. Default 1000: the rate the tuning rule was made at.
    pub internal_rate_hz: f64,
    /// The relay's band is at least this many times the step that a measurement's noise gives
    /// s: noise that moves s across a band of Δs switches the relay, and μ measures the noise.
    pub noise_band_factor: f64,
    /// An interval longer than this is not emulated to its end (a dropout): the law holds its
    /// last sub-step's state and the next measurement restarts the prediction, s.
    pub max_interval_s: f64,
    pub predictor: PredictorParams,
}

impl Default for MultirateParams {
    fn default() -> Self {
        Self {
            internal_rate_hz: 1000.0,
            noise_band_factor: 2.0,
            max_interval_s: 0.5,
            predictor: PredictorParams::default(),
        }
    }
}

impl MultirateParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        c.positive("internal_rate_hz", self.internal_rate_hz)?;
        c.positive("max_interval_s", self.max_interval_s)?;
        c.non_negative("noise_band_factor", self.noise_band_factor)?;
        self.predictor.validate(&c.name("predictor"))
    }
}

/// What came in at one control message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    pub setpoint: f64,
    /// v, when a velocity was measured since the last message.
    pub velocity: Option<f64>,
    /// dv/dt, when an acceleration was measured since the last message.
    pub acceleration: Option<f64>,
    /// τ_d, the thrust delivered (measured or estimated by the thruster controller).
    pub thrust: f64,
    /// The actuator sat at its limit.
    pub saturated: bool,
}

/// One control message's result.
#[derive(Debug, Clone, PartialEq)]
pub struct MultirateOutput {
    /// The control signal to hold until the next message: the mean of the sub-steps'.
    pub u: f64,
    /// The law at the message's own instant, with the tuning state (C, μ, cycles, phase) of the
    /// last sub-step.
    pub at_message: VssOutput,
    /// Every sub-step's output, the message's first.
    pub substeps: Vec<VssOutput>,
    /// v, dv/dt and τ as the law saw them at the message.
    pub estimate: Prediction,
}

/// The self-tuning velocity law of one DOF, run between measurements. See the module docs.
#[derive(Debug, Clone)]
pub struct MultirateController {
    params: MultirateParams,
    law: VssController,
    predictor: Predictor,
    /// Clocks, s since the first message: of the messages, of the law's last sub-step, and of
    /// the predictor's state.
    t_messages_s: f64,
    t_law_s: f64,
    t_predictor_s: f64,
    /// The interval the next message is expected after, s.
    expected_interval_s: f64,
    /// The last sub-step's control signal, setpoint and saturation.
    last_u: f64,
    setpoint: f64,
    saturated: bool,
    substeps: Vec<VssOutput>,
}

impl MultirateController {
    pub fn new(law: VssController, params: MultirateParams) -> Result<Self, ParamError> {
        params.validate("")?;
        Ok(Self {
            predictor: Predictor::new(params.predictor.clone())?,
            expected_interval_s: 1.0 / params.internal_rate_hz,
            params,
            law,
            t_messages_s: 0.0,
            t_law_s: 0.0,
            t_predictor_s: 0.0,
            last_u: 0.0,
            setpoint: 0.0,
            saturated: false,
            substeps: Vec::new(),
        })
    }

    pub fn law(&self) -> &VssController {
        &self.law
    }

    pub fn law_mut(&mut self) -> &mut VssController {
        &mut self.law
    }

    pub fn predictor(&self) -> &Predictor {
        &self.predictor
    }

    /// The message `dt_s` seconds after the previous one.
    pub fn step(&mut self, m: &Measurement, dt_s: f64) -> MultirateOutput {
        let h = 1.0 / self.params.internal_rate_hz;
        let dt_s = if dt_s.is_finite() { dt_s.max(0.0) } else { 0.0 };
        // The first message starts every clock; its dt is the interval messages are expected at.
        if !self.substeps.is_empty() {
            self.t_messages_s += dt_s;
        }
        self.expected_interval_s = dt_s.clamp(h, self.params.max_interval_s);
        if m.setpoint != self.setpoint {
            self.predictor.manoeuvre();
        }
        self.setpoint = m.setpoint;
        self.saturated = m.saturated;
        if dt_s <= 1.5 * h && m.velocity.is_some() && m.acceleration.is_some() {
            return self.direct(m, dt_s);
        }
        self.catch_up(h);
        self.advance_predictor_to(self.t_messages_s);
        self.correct(m);
        let est = self.predictor.prediction();
        // The law's clock may have run ahead of the messages (an interval shorter than
        // expected): the message's sub-step then takes the smallest step the law accepts.
        let lag = (self.t_messages_s - self.t_law_s).max(0.1 * h);
        let at = self.law_step(est, lag);
        self.substeps.clear();
        self.substeps.push(at);
        let end = self.t_messages_s + self.expected_interval_s - h;
        let mut sum = at.u;
        while self.t_law_s + 0.5 * h < end {
            self.advance_predictor_to(self.t_law_s + h);
            let out = self.law_step(self.predictor.prediction(), h);
            sum += out.u;
            self.substeps.push(out);
        }
        self.advance_predictor_to(self.t_law_s + h);
        let last = *self.substeps.last().unwrap_or(&at);
        MultirateOutput {
            u: sum / self.substeps.len() as f64,
            at_message: VssOutput {
                c: last.c,
                mu: last.mu,
                mu_effective: last.mu_effective,
                t_hyperbolic_s: last.t_hyperbolic_s,
                t_other_s: last.t_other_s,
                cycles: last.cycles,
                phase: last.phase,
                sliding_losses: last.sliding_losses,
                ..at
            },
            substeps: self.substeps.clone(),
            estimate: est,
        }
    }

    /// A message at the internal rate with v and dv/dt measured: the law on them, one sub-step.
    fn direct(&mut self, m: &Measurement, dt_s: f64) -> MultirateOutput {
        let (v, a) = (m.velocity.unwrap_or(0.0), m.acceleration.unwrap_or(0.0));
        let out = self.law.step(
            &VssInput {
                setpoint: m.setpoint,
                velocity: v,
                acceleration: Some(a),
                thrust: m.thrust,
                saturated: m.saturated,
            },
            dt_s,
        );
        self.last_u = out.u;
        self.t_law_s = self.t_messages_s;
        self.t_predictor_s = self.t_messages_s;
        self.predictor.correct_thrust(m.thrust);
        self.predictor.correct_velocity(v);
        self.predictor.correct_acceleration(a);
        self.substeps.clear();
        self.substeps.push(out);
        MultirateOutput {
            u: out.u,
            at_message: out,
            substeps: self.substeps.clone(),
            estimate: Prediction {
                velocity: v,
                acceleration: a,
                thrust: m.thrust,
            },
        }
    }

    /// A message later than expected: the law runs on the prediction up to one sub-step before
    /// it (its signals are not applied: the vehicle holds the interval's mean), unless the gap
    /// is a dropout, over which C is not tuned and the law resumes at the message.
    fn catch_up(&mut self, h: f64) {
        let gap = self.t_messages_s - self.t_law_s;
        if gap > self.params.max_interval_s {
            self.law.stop_tuning();
            self.predictor.restart();
            self.t_law_s = self.t_messages_s - h;
            self.t_predictor_s = self.t_messages_s;
            return;
        }
        while self.t_messages_s - self.t_law_s > 1.5 * h {
            self.advance_predictor_to(self.t_law_s + h);
            self.law_step(self.predictor.prediction(), h);
        }
    }

    fn advance_predictor_to(&mut self, t_s: f64) {
        if t_s > self.t_predictor_s {
            self.predictor
                .predict(t_s - self.t_predictor_s, self.last_u);
            self.t_predictor_s = t_s;
        }
    }

    fn correct(&mut self, m: &Measurement) {
        self.predictor.correct_thrust(m.thrust);
        if let Some(v) = m.velocity {
            self.predictor.correct_velocity(v);
        }
        if let Some(a) = m.acceleration {
            // s = −a + C·(v_d − v): the step its estimate takes from the acceleration's noise.
            // (A velocity's noise reaches s through the filter's a far more than its size
            // suggests while m is uncertain; a band widened for it stops all switching.)
            let [k_v, k_a] = self.predictor.correct_acceleration(a);
            let s_noise = (k_a + self.law.c() * k_v).abs();
            self.law
                .set_noise_band(self.params.noise_band_factor * s_noise);
        }
        if m.velocity.is_some() || m.acceleration.is_some() {
            self.predictor
                .identify(m.acceleration.is_some(), m.velocity);
        }
    }

    fn law_step(&mut self, est: Prediction, dt_s: f64) -> VssOutput {
        let out = self.law.step(
            &VssInput {
                setpoint: self.setpoint,
                velocity: est.velocity,
                acceleration: Some(est.acceleration),
                thrust: est.thrust,
                saturated: self.saturated,
            },
            dt_s,
        );
        self.last_u = out.u;
        self.t_law_s += dt_s;
        out
    }
}

/// A velocity controller as its parameters ask: the law once per control message, or the law
/// between messages ([`VssParams::multirate`]).
#[derive(Debug, Clone)]
pub enum VelocityLaw {
    Plain(Box<VssController>),
    Multirate(Box<MultirateController>),
}

impl VelocityLaw {
    pub fn new(params: VssParams) -> Result<Self, ParamError> {
        let multirate = params.multirate.clone();
        let law = VssController::new(params)?;
        Ok(match multirate {
            Some(m) => Self::Multirate(Box::new(MultirateController::new(law, m)?)),
            None => Self::Plain(Box::new(law)),
        })
    }

    pub fn law(&self) -> &VssController {
        match self {
            Self::Plain(l) => l,
            Self::Multirate(m) => m.law(),
        }
    }

    pub fn law_mut(&mut self) -> &mut VssController {
        match self {
            Self::Plain(l) => l,
            Self::Multirate(m) => m.law_mut(),
        }
    }

    /// Replace the law's tunable parameters at run time; how it runs between messages is fixed
    /// when it starts.
    pub fn set_params(&mut self, params: VssParams) -> Result<(), ParamError> {
        if params.multirate != self.law().params().multirate {
            return Err(ParamError::Invalid {
                name: "multirate".into(),
                reason: "takes effect only when the controller starts".into(),
            });
        }
        self.law_mut().set_params(params)
    }

    /// The control message `dt_s` after the previous one. The plain law needs a velocity; a
    /// message without one repeats the last.
    pub fn step(&mut self, m: &Measurement, dt_s: f64) -> MultirateOutput {
        match self {
            Self::Multirate(c) => c.step(m, dt_s),
            Self::Plain(law) => {
                let input = VssInput {
                    setpoint: m.setpoint,
                    velocity: m.velocity.unwrap_or(0.0),
                    acceleration: m.acceleration,
                    thrust: m.thrust,
                    saturated: m.saturated,
                };
                let out = law.step(&input, dt_s);
                MultirateOutput {
                    u: out.u,
                    at_message: out,
                    substeps: vec![out],
                    estimate: Prediction {
                        velocity: input.velocity,
                        acceleration: input.acceleration.unwrap_or(f64::NAN),
                        thrust: m.thrust,
                    },
                }
            }
        }
    }
}
