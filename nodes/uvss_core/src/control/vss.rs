//! The self-tuning variable-structure velocity controller of one degree of freedom.
//!
//! Symbols, as in Filaretov & Ukhimets:
//! - v_d, v: setpoint and measured velocity of the DOF (m/s or rad/s);
//! - e = v_d − v, the velocity error; ė = de/dt;
//! - s = ė + C·e, the switching function; C (1/s) is the slope of the sliding line;
//! - g(s), the hysteresis relay of half-width Δs ([`Relay`]);
//! - τ_d, the thrust the thruster delivers (N or N·m);
//! - u = k_u1·|e|·g(s) + k_u2·τ_d, the control signal (eq. 5); k_u2 = 1/K_d cancels the
//!   thruster's own decay so that the thrust integrates k_u1·|e|·g and no static error remains;
//! - μ = t_u+ / (t_u+ + t_u−), the share of a switching cycle on the hyperbolic structure
//!   ([`MuMeter`]); μ → 1 as the sliding line approaches the degenerate trajectory.
//!
//! # The tuning rule
//!
//! The paper cites but does not print its rule for C. This controller implements the rule that a
//! numerical study found to converge within one step (`shared/design/self-tuning.md`, §4):
//!
//! - **Multiplicative integral law** dC/dt = γ·C·(μ_max − μ_eff), applied every control step as
//!   C ← C·exp(γ·(μ_max − μ_eff)·dt). C moves smoothly: a jump ΔC moves s by ΔC·e and, once that
//!   is comparable to Δs, forces spurious switches. The multiplicative form is fast at small C,
//!   where μ ≈ 0.5 hardly depends on C, and slow near the degenerate slope.
//! - **μ_eff** is the time share on the hyperbolic structure over the last completed cycles (at
//!   least `mu_window_cycles` of them and `mu_window_s` seconds), from the instants the relay
//!   actually changed, not from the interpolated crossings ([`MuMeter::mu_tuning`] says why: fed
//!   with interpolated instants of one-sample intervals the tuner is chaotic). While a
//!   hyperbolic interval is open, μ_eff is at least its length against the last other interval:
//!   past the degenerate slope that interval never ends and every completed μ goes stale.
//!   Increases of C fade out while an interval on the other structure outlasts the last one
//!   (s held outside the band: C rose faster than the loop can follow). Every piece is
//!   continuous in time, so a difference of 1e-13 in the plant state stays that small.
//! - **Freeze.** C adapts only while |e| > max(freeze_fraction·|e₀|, freeze_band_factor·Δs/C),
//!   e₀ the error right after the step. Late in the transient switching loses its meaning and μ
//!   drops towards 0.5; once |e| falls below the threshold C is frozen until the next step, and
//!   kept for it.
//! - **Back-off.** If the error changes sign during a step beyond the band Δs/C (the loop
//!   overshot: sliding was lost because C passed the degenerate slope, or the actuator is not the
//!   first-order one the law assumes), C is multiplied by `back_off_factor` once and frozen for the
//!   rest of the step. If |e| stops shrinking — no new minimum (by 1 %) for
//!   `stall_time_constants`/C seconds after sliding began, where a sliding mode would have cut |e|
//!   by e^(−stall_time_constants) — the loop is not sliding (typically an actuator weaker than
//!   its model leaves a static error above the freeze threshold, and μ measured there would drive
//!   C up without end); C is frozen for the rest of the step without a back-off. Both count as
//!   sliding-mode losses.
//! - **Implausible μ.** Thin-band theory gives μ ≈ (a + C² − b·C)/(2a) ≳ 0.5. A measured μ far
//!   below means the actuator, not the sliding line, sets the switching (a slow or weak
//!   thruster); raising C fast on it is how C runs away, so the rate uses max(μ, `mu_floor`).
//! - **Saturation.** A cycle in which the actuator sat at its limit (`VssInput::saturated`) is
//!   not the law's: C is not moved until the μ window holds no saturated cycle.
//! - **Noise band.** Where the measurements are noisy the relay's band may be wider than Δs
//!   ([`VssController::set_noise_band`]): overshoot is judged beyond the band as it is, the
//!   freeze by the designed Δs (a band widened for noise would freeze a small step at once).
//! - **Clamp** C to [c_min, c_max].
//!
//! The reported μ (per cycle, [`MuMeter::mu`]) uses switching instants interpolated between
//! samples (where s crossed ±Δs) when `subsample_switching` is on: at 1 kHz the heavy vehicle's
//! short intervals last a few samples.

use serde::{Deserialize, Serialize};

use super::mu_meter::{MuMeter, Structure, SwitchTime};
use super::multirate::MultirateParams;
use super::relay::Relay;
use crate::params::{Checker, ParamError};

/// Parameters of one velocity controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VssParams {
    /// k_u1: gain of the switching term, control units per (m/s). Paper: 100.
    pub k_u1: f64,
    /// k_u2: gain of the thrust feedback, 1/K_d of the thruster model. Paper: 0.02.
    pub k_u2: f64,
    /// Δs: half-width of the relay's hysteresis band, units of s (m/s²). Default 0.005: the steady
    /// limit cycle keeps |e| ≲ Δs/C, and 0.005 keeps that under 0.1 % of a 1 m/s step (the
    /// study's 0.01 does not for the heavy vehicle).
    pub delta_s: f64,
    /// μ_max: the share of the cycle on the hyperbolic structure that tuning aims for, in (0.5, 1).
    /// Paper: 0.9.
    pub mu_max: f64,
    /// C₀: slope of the sliding line before any tuning, 1/s. Study: 1.
    pub c_initial: f64,
    /// Lower clamp of C, 1/s.
    pub c_min: f64,
    /// Upper clamp of C, 1/s.
    pub c_max: f64,
    /// γ: gain of dC/dt = γ·C·(μ_max − μ_eff), 1/s. Default 9 (the study: 10); 0 turns tuning
    /// off. Above about 10 the heavy vehicle's C passes the degenerate slope before μ shows it.
    pub tuning_gain: f64,
    /// Adapt only while |e| exceeds this share of the step's initial error. Study: 0.02.
    pub freeze_fraction: f64,
    /// … and while |e| exceeds this many Δs/C. Study: 10.
    pub freeze_band_factor: f64,
    /// C is multiplied by this once when the error overshoots during a step, in (0, 1].
    pub back_off_factor: f64,
    /// The tuning rate uses max(μ, mu_floor): thin-band theory gives μ ≳ 0.5, and far below it
    /// the actuator, not the sliding line, sets the switching. In [0, 0.5).
    pub mu_floor: f64,
    /// Sliding counts as lost when |e| makes no new minimum for this many 1/C. Default 3.
    pub stall_time_constants: f64,
    /// A setpoint change larger than this starts a new step, units of v.
    pub step_threshold: f64,
    /// Interpolate switching instants between samples.
    pub subsample_switching: bool,
    /// The tuner uses μ over at least this many cycles (time-weighted), 1 to 8. Default 2: at
    /// 1 kHz early intervals last one or two samples and a single cycle's μ is mostly
    /// quantisation.
    pub mu_window_cycles: u32,
    /// … and over at least this long, s (whole cycles). Default 0.01: ten samples at 1 kHz.
    pub mu_window_s: f64,
    /// Run the law at its own rate between slower measurements ([`super::multirate`]); none:
    /// once per control message, as at 1 kHz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multirate: Option<MultirateParams>,
}

impl Default for VssParams {
    /// The paper's surge controller (k_u1 = 100, k_u2 = 0.02, μ_max = 0.9) with the study's tuning.
    fn default() -> Self {
        Self {
            k_u1: 100.0,
            k_u2: 0.02,
            delta_s: 0.005,
            mu_max: 0.9,
            c_initial: 1.0,
            c_min: 0.2,
            c_max: 40.0,
            tuning_gain: 9.0,
            freeze_fraction: 0.02,
            freeze_band_factor: 10.0,
            back_off_factor: 0.8,
            stall_time_constants: 3.0,
            mu_floor: 0.4,
            step_threshold: 1e-6,
            subsample_switching: true,
            mu_window_cycles: 2,
            mu_window_s: 0.01,
            multirate: None,
        }
    }
}

impl VssParams {
    /// Check every value; `prefix` names the block in error messages (e.g. `velocity_controller_surge`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        c.positive("k_u1", self.k_u1)?;
        c.non_negative("k_u2", self.k_u2)?;
        c.positive("delta_s", self.delta_s)?;
        c.open("mu_max", self.mu_max, 0.5, 1.0)?;
        c.positive("c_min", self.c_min)?;
        c.positive("c_max", self.c_max)?;
        c.less("c_min", self.c_min, "c_max", self.c_max)?;
        c.positive("c_initial", self.c_initial)?;
        if self.c_initial < self.c_min || self.c_initial > self.c_max {
            return Err(ParamError::OutOfRange {
                name: c.name("c_initial"),
                value: self.c_initial,
                bound: format!("within [c_min, c_max] = [{}, {}]", self.c_min, self.c_max),
            });
        }
        c.non_negative("tuning_gain", self.tuning_gain)?;
        c.open("freeze_fraction", self.freeze_fraction, 0.0, 1.0)?;
        c.non_negative("freeze_band_factor", self.freeze_band_factor)?;
        c.half_open("back_off_factor", self.back_off_factor, 0.0, 1.0)?;
        c.positive("stall_time_constants", self.stall_time_constants)?;
        if !(self.mu_floor >= 0.0 && self.mu_floor < 0.5) {
            return Err(ParamError::OutOfRange {
                name: c.name("mu_floor"),
                value: self.mu_floor,
                bound: "in [0, 0.5)".into(),
            });
        }
        c.positive("step_threshold", self.step_threshold)?;
        c.non_negative("mu_window_s", self.mu_window_s)?;
        if !(1..=8).contains(&self.mu_window_cycles) {
            return Err(ParamError::OutOfRange {
                name: c.name("mu_window_cycles"),
                value: f64::from(self.mu_window_cycles),
                bound: "an integer from 1 to 8".into(),
            });
        }
        if let Some(m) = &self.multirate {
            m.validate(&c.name("multirate"))?;
        }
        Ok(())
    }
}

/// What the controller measures at one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VssInput {
    /// v_d, setpoint velocity.
    pub setpoint: f64,
    /// v, measured velocity.
    pub velocity: f64,
    /// dv/dt when measured; otherwise ė is the backward difference of v.
    pub acceleration: Option<f64>,
    /// τ_d, thrust delivered by the thruster, as measured or estimated.
    pub thrust: f64,
    /// The actuator sat at its limit (rated thrust, or an allocator's scale below 1): the
    /// switching is not the law's, and C learns nothing from the cycles it falls in.
    pub saturated: bool,
}

/// Where the tuner is within the current step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TuningPhase {
    /// No step yet, or the step's sliding has not produced a μ yet.
    Waiting,
    /// C adapts.
    Adapting,
    /// |e| fell below the freeze threshold; C is kept for the next step.
    Frozen,
    /// Sliding was lost during this step; C is kept (after a back-off on overshoot).
    SlidingLost,
}

/// Everything one control step computed, published as the tuning state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VssOutput {
    /// u, the control signal.
    pub u: f64,
    pub e: f64,
    pub e_dot: f64,
    pub s: f64,
    /// g(s): −1, +1, or 0 before the first switch.
    pub g: i8,
    pub c: f64,
    /// Last completed μ; NaN before the first cycle of the step.
    pub mu: f64,
    /// μ the tuner used this step; NaN when none.
    pub mu_effective: f64,
    /// Last completed interval on the hyperbolic structure, s; NaN when none.
    pub t_hyperbolic_s: f64,
    /// Last completed interval on the other structure, s; NaN when none.
    pub t_other_s: f64,
    pub cycles: u32,
    pub phase: TuningPhase,
    /// τ_d used in the k_u2 term.
    pub thrust: f64,
    /// Sliding-mode losses since start.
    pub sliding_losses: u32,
    /// Steps since start in which the actuator was saturated.
    pub saturated_steps: u32,
}

impl VssOutput {
    pub fn tuning(&self) -> bool {
        self.phase == TuningPhase::Adapting
    }
}

/// The self-tuning sliding-mode velocity controller of one DOF. See the module docs.
#[derive(Debug, Clone)]
pub struct VssController {
    params: VssParams,
    relay: Relay,
    meter: MuMeter,
    c: f64,
    t_s: f64,
    previous: Option<Previous>,
    step: StepState,
    sliding_losses: u32,
    saturated_steps: u32,
    /// The μ meter's cycle count when the actuator was last saturated.
    saturated_in_cycle: Option<u32>,
}

#[derive(Debug, Clone, Copy)]
struct Previous {
    setpoint: f64,
    velocity: f64,
    s: f64,
}

#[derive(Debug, Clone, Copy)]
struct StepState {
    /// e right after the step; 0 before the first step.
    initial_error: f64,
    phase: TuningPhase,
    /// Sliding began: the reaching interval ended.
    sliding: bool,
    /// Smallest |e| of the step so far and when it was reached.
    min_error: f64,
    min_error_at_s: f64,
}

impl VssController {
    /// A controller with validated parameters.
    pub fn new(params: VssParams) -> Result<Self, ParamError> {
        params.validate("")?;
        Ok(Self::new_unchecked(params))
    }

    fn new_unchecked(params: VssParams) -> Self {
        Self {
            relay: Relay::new(params.delta_s),
            meter: MuMeter::new(),
            c: params.c_initial,
            t_s: 0.0,
            previous: None,
            step: StepState {
                initial_error: 0.0,
                phase: TuningPhase::Waiting,
                sliding: false,
                min_error: f64::INFINITY,
                min_error_at_s: 0.0,
            },
            sliding_losses: 0,
            saturated_steps: 0,
            saturated_in_cycle: None,
            params,
        }
    }

    pub fn params(&self) -> &VssParams {
        &self.params
    }

    /// Replace the tunable parameters at run time; C and the cycle history are kept.
    pub fn set_params(&mut self, params: VssParams) -> Result<(), ParamError> {
        params.validate("")?;
        self.relay
            .set_delta_s(params.delta_s.max(self.relay.delta_s()));
        self.c = self.c.clamp(params.c_min, params.c_max);
        self.params = params;
        Ok(())
    }

    /// Widen the relay's band to at least `delta_s` (the noise of s the measurements bring);
    /// the band is never narrower than the parameter Δs.
    pub fn set_noise_band(&mut self, delta_s: f64) {
        if delta_s.is_finite() {
            self.relay.set_delta_s(self.params.delta_s.max(delta_s));
        }
    }

    /// C, the current slope of the sliding line.
    pub fn c(&self) -> f64 {
        self.c
    }

    /// Resume with a previously reached C (for instance after a restart), clamped.
    pub fn set_c(&mut self, c: f64) {
        if c.is_finite() {
            self.c = c.clamp(self.params.c_min, self.params.c_max);
        }
    }

    /// Steps in which the actuator was saturated, since the start.
    pub fn saturated_steps(&self) -> u32 {
        self.saturated_steps
    }

    /// Steps in which sliding was lost, since the start.
    pub fn sliding_losses(&self) -> u32 {
        self.sliding_losses
    }

    /// Stop adapting C for the rest of this step (a watchdog saw stale inputs): C is kept, and
    /// the next setpoint step tunes again.
    pub fn stop_tuning(&mut self) {
        if matches!(
            self.step.phase,
            TuningPhase::Waiting | TuningPhase::Adapting
        ) {
            self.step.phase = TuningPhase::Frozen;
        }
    }

    /// One control step of length `dt_s` seconds, at the end of which `input` was sampled.
    pub fn step(&mut self, input: &VssInput, dt_s: f64) -> VssOutput {
        let p = &self.params;
        let t_prev = self.t_s;
        self.t_s += dt_s;
        let t = self.t_s;

        let e = input.setpoint - input.velocity;
        let new_step = match self.previous {
            Some(prev) => (input.setpoint - prev.setpoint).abs() > p.step_threshold,
            None => e.abs() > p.step_threshold,
        };
        if new_step {
            self.meter.restart();
            self.step = StepState {
                initial_error: e,
                phase: TuningPhase::Waiting,
                sliding: false,
                min_error: e.abs(),
                min_error_at_s: self.t_s,
            };
        }

        // ė = dv_d/dt − dv/dt; the setpoint is piecewise constant, so only v moves.
        let e_dot = match (input.acceleration, self.previous) {
            (Some(a), _) => -a,
            (None, Some(prev)) if dt_s > 0.0 => -(input.velocity - prev.velocity) / dt_s,
            _ => 0.0,
        };
        let s = e_dot + self.c * e;

        let g_before = self.relay.output();
        let g = self.relay.update(s);
        if g != g_before {
            let t_switch = match self.previous {
                Some(prev) if p.subsample_switching && g_before != 0 && s != prev.s => {
                    let threshold = self.relay.threshold_for(g);
                    let fraction = ((threshold - prev.s) / (s - prev.s)).clamp(0.0, 1.0);
                    t_prev + fraction * dt_s
                }
                _ => t,
            };
            if g_before != 0 && self.step.initial_error != 0.0 {
                // The first switch after the step ends the reaching interval.
                self.step.sliding = true;
            }
            self.meter.on_switch(
                SwitchTime {
                    crossing_s: t_switch,
                    applied_s: t,
                },
                Structure::of(g, e),
            );
        }

        if input.saturated {
            self.saturated_steps += 1;
            self.saturated_in_cycle = Some(self.meter.cycles());
        }
        self.tune(e, t, dt_s);

        let u = self.params.k_u1 * e.abs() * f64::from(g) + self.params.k_u2 * input.thrust;
        self.previous = Some(Previous {
            setpoint: input.setpoint,
            velocity: input.velocity,
            s,
        });
        VssOutput {
            u,
            e,
            e_dot,
            s,
            g,
            c: self.c,
            mu: self.meter.mu().unwrap_or(f64::NAN),
            mu_effective: self
                .meter
                .mu_tuning(
                    t,
                    self.params.mu_window_cycles as usize,
                    self.params.mu_window_s,
                )
                .unwrap_or(f64::NAN),
            t_hyperbolic_s: self.meter.last_hyperbolic_s().unwrap_or(f64::NAN),
            t_other_s: self.meter.last_other_s().unwrap_or(f64::NAN),
            cycles: self.meter.cycles(),
            phase: self.step.phase,
            thrust: input.thrust,
            sliding_losses: self.sliding_losses,
            saturated_steps: self.saturated_steps,
        }
    }

    /// The tuning rule of the module docs, for the step that ends at `t`.
    fn tune(&mut self, e: f64, t: f64, dt_s: f64) {
        let p = &self.params;
        let st = &mut self.step;
        if !matches!(st.phase, TuningPhase::Waiting | TuningPhase::Adapting) {
            return;
        }
        if st.initial_error == 0.0 || p.tuning_gain == 0.0 {
            return;
        }
        // Overshoot is judged beyond the relay's band as it is (widened for noise: noise is no
        // overshoot); the freeze by the designed band, which a noisy band would reach at once.
        let band = self.relay.delta_s() / self.c;
        let overshoot = e * st.initial_error < 0.0 && e.abs() > band;
        if overshoot {
            self.c = (self.c * p.back_off_factor).clamp(p.c_min, p.c_max);
            st.phase = TuningPhase::SlidingLost;
            self.sliding_losses += 1;
            return;
        }
        let freeze_at = (p.freeze_fraction * st.initial_error.abs())
            .max(p.freeze_band_factor * p.delta_s / self.c);
        if e.abs() < freeze_at {
            st.phase = TuningPhase::Frozen;
            return;
        }
        if e.abs() < 0.99 * st.min_error {
            st.min_error = e.abs();
            st.min_error_at_s = t;
        } else if st.sliding && t - st.min_error_at_s > p.stall_time_constants / self.c {
            st.phase = TuningPhase::SlidingLost;
            self.sliding_losses += 1;
            return;
        }
        // μ over cycles in which the actuator saturated measures the actuator, not the line.
        let clean = self
            .saturated_in_cycle
            .is_none_or(|c| self.meter.cycles() > c + p.mu_window_cycles);
        if !clean {
            return;
        }
        if let Some(mu) = self
            .meter
            .mu_tuning(t, p.mu_window_cycles as usize, p.mu_window_s)
        {
            st.phase = TuningPhase::Adapting;
            let mut rate = p.tuning_gain * (p.mu_max - mu.max(p.mu_floor));
            if rate > 0.0 {
                // C rising faster than the loop can follow holds s outside the band; raising it
                // further on a μ that only looks low would run away.
                rate *= self.meter.increase_allowance(t);
            }
            self.c = (self.c * (rate * dt_s).exp()).clamp(p.c_min, p.c_max);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{OneDofParams, OneDofPlant, Thruster, ThrusterParams};

    /// What acts on the paper's vehicle besides the law: the actuator, a bound on |u| at t (a
    /// thruster that weakens), an external force at t (N), and what the law is told of
    /// saturation at t.
    struct Conditions {
        thruster: ThrusterParams,
        limit: Box<dyn Fn(f64) -> f64>,
        force: Box<dyn Fn(f64) -> f64>,
        saturated: Box<dyn Fn(f64) -> bool>,
    }

    fn ideal() -> Conditions {
        Conditions {
            thruster: ThrusterParams::default(),
            limit: Box::new(|_| f64::INFINITY),
            force: Box::new(|_| 0.0),
            saturated: Box::new(|_| false),
        }
    }

    /// The paper's light surge step of −1 m/s at 1 kHz for `seconds` under `on`: `law`'s output
    /// at every step.
    fn surge_step(mut law: VssController, on: Conditions, seconds: f64) -> Vec<(f64, VssOutput)> {
        let Conditions {
            thruster,
            limit,
            force,
            saturated,
        } = on;
        let mut plant = OneDofPlant::new(
            OneDofParams {
                mass: 700.0,
                linear_damping: 0.0,
                quadratic_damping: 500.0,
            },
            Thruster::new(thruster).unwrap(),
        )
        .unwrap();
        let (mut u, mut trace) = (0.0, Vec::new());
        for k in 0..(seconds * 1e3) as usize {
            let t = k as f64 * 1e-3;
            let out = law.step(
                &VssInput {
                    setpoint: -1.0,
                    velocity: plant.velocity(),
                    acceleration: Some(plant.acceleration(u, force(t))),
                    thrust: plant.thruster_reading().thrust,
                    saturated: saturated(t),
                },
                1e-3,
            );
            u = out.u.clamp(-limit(t), limit(t));
            plant.step(u, force(t), 1e-3, 4);
            trace.push((t, out));
        }
        trace
    }

    fn paper_law() -> VssController {
        VssController::new(VssParams::default()).unwrap()
    }

    /// The paper's step with the actuator reported saturated over `saturated` (s); the C after
    /// each 0.05 s.
    fn run(saturated: impl Fn(f64) -> bool + Clone + 'static) -> Vec<(f64, f64, bool)> {
        let on = Conditions {
            saturated: Box::new(saturated.clone()),
            ..ideal()
        };
        let trace = surge_step(paper_law(), on, 1.5);
        trace
            .iter()
            .step_by(50)
            .map(|(t, out)| (*t, out.c, saturated(*t)))
            .collect()
    }

    /// The step at which the phase first became `phase`, and C just before it.
    fn first(trace: &[(f64, VssOutput)], phase: TuningPhase) -> Option<(usize, f64)> {
        let k = trace.iter().position(|(_, o)| o.phase == phase)?;
        Some((k, trace[k.checked_sub(1)?].1.c))
    }

    #[test]
    fn an_actuator_that_weakens_while_sliding_freezes_c_without_a_back_off() {
        // From 0.3 s the thruster gives at most 100 N of the 500 N the step needs: |e| stops
        // shrinking far above the freeze threshold.
        let weak = Conditions {
            limit: Box::new(|t| if t < 0.3 { f64::INFINITY } else { 2.0 }),
            ..ideal()
        };
        let trace = surge_step(paper_law(), weak, 2.0);
        let (k, c_before) = first(&trace, TuningPhase::SlidingLost).expect("sliding lost");
        let last = trace.last().unwrap().1;
        assert!(trace[k].0 > 0.3, "lost at {} s", trace[k].0);
        assert_eq!(last.phase, TuningPhase::SlidingLost);
        assert_eq!(last.sliding_losses, 1);
        assert!(last.e.abs() > 0.3, "e {}", last.e);
        assert!(c_before > 1.0, "C {c_before} had been tuned");
        assert!(
            trace[k..].iter().all(|(_, o)| o.c == c_before),
            "C moved after the loss"
        );
    }

    #[test]
    fn an_overshoot_backs_c_off_once_and_freezes_it() {
        // A push of GUST N for 20 ms at 0.5 s (70 m/s², 0.07 m/s a sample) carries the error
        // across the freeze band between two samples, as a coarse or noisy measurement does,
        // while C is still adapting.
        let gust = Conditions {
            force: Box::new(|t| if (0.5..0.52).contains(&t) { GUST } else { 0.0 }),
            ..ideal()
        };
        let trace = surge_step(paper_law(), gust, 1.0);
        let (k, c_before) = first(&trace, TuningPhase::SlidingLost).expect("sliding lost");
        let at_loss = trace[k].1;
        assert!(at_loss.e > 0.0, "the error changed sign: e {}", at_loss.e);
        let backed_off = c_before * VssParams::default().back_off_factor;
        assert!(
            (at_loss.c - backed_off).abs() < 1e-12,
            "C {c_before} → {}",
            at_loss.c
        );
        assert!(trace[k..]
            .iter()
            .all(|(_, o)| o.c == at_loss.c && o.sliding_losses == 1));
    }
    const GUST: f64 = 50000.0;

    #[test]
    fn a_mu_far_below_one_half_raises_c_at_the_floors_rate() {
        // A thruster five times slower than the law's model: the actuator sets the switching and
        // μ falls far below 0.5. With the floor C rises more slowly than on the raw μ.
        let with_floor = |floor: f64| {
            let law = VssController::new(VssParams {
                mu_floor: floor,
                ..VssParams::default()
            })
            .unwrap();
            let slow = Conditions {
                thruster: ThrusterParams {
                    t_d_s: 0.5,
                    ..ThrusterParams::default()
                },
                ..ideal()
            };
            surge_step(law, slow, 0.6)
        };
        let (floored, raw) = (with_floor(0.4), with_floor(0.0));
        let low_mu = raw.iter().any(|(_, o)| o.mu_effective < 0.3);
        assert!(low_mu, "μ never fell below 0.3");
        let (c_floored, c_raw) = (floored.last().unwrap().1.c, raw.last().unwrap().1.c);
        assert!(
            c_floored < 0.9 * c_raw,
            "C {c_floored} with the floor, {c_raw} without"
        );
    }

    #[test]
    fn increases_of_c_fade_out_while_s_is_held_outside_the_band() {
        // e held at −0.5 and dv/dt chosen so that s is +1 (hyperbolic) or −1 (the other
        // structure): five cycles of 20 ms + 10 ms (μ 0.67, C rises), 20 ms hyperbolic, then the
        // other structure held for 60 ms, six times its last interval.
        let mut law = paper_law();
        let mut pattern: Vec<(bool, usize)> =
            (0..5).flat_map(|_| [(true, 20), (false, 10)]).collect();
        pattern.extend([(true, 20), (false, 60)]);
        let mut c = Vec::new();
        for (hyperbolic, ms) in pattern {
            for _ in 0..ms {
                let s = if hyperbolic { 1.0 } else { -1.0 };
                let out = law.step(
                    &VssInput {
                        setpoint: -1.0,
                        velocity: -0.5,
                        acceleration: Some(-0.5 * law.c() - s),
                        thrust: 0.0,
                        saturated: false,
                    },
                    1e-3,
                );
                c.push((out.c, out.phase));
            }
        }
        let held = c.len() - 60;
        assert!(c[held..].iter().all(|(_, p)| *p == TuningPhase::Adapting));
        let c: Vec<f64> = c.iter().map(|(c, _)| *c).collect();
        assert!(c[held] > 1.0, "C rose while switching: {}", c[held]);
        // Within one last interval C still rises, fading to nothing at twice it.
        assert!(c[held + 15] > c[held + 5] && c[held + 5] > c[held]);
        assert!(
            c[held + 21..].iter().all(|x| *x == c[held + 20]),
            "C rose on: {:?}",
            &c[held..]
        );
    }

    #[test]
    fn c_learns_nothing_while_the_actuator_is_saturated() {
        let free = run(|_| false);
        assert!(
            free.last().unwrap().1 > 7.0,
            "unsaturated C {:?}",
            free.last()
        );
        // Saturated from 0.2 s to 0.5 s: C moves before and after, never within (after the
        // cycles that began before it have passed).
        let trace = run(|t| (0.2..0.5).contains(&t));
        let within: Vec<f64> = trace
            .iter()
            .filter(|(t, _, _)| (0.25..0.5).contains(t))
            .map(|x| x.1)
            .collect();
        assert!(
            within.windows(2).all(|w| w[0] == w[1]),
            "C moved while saturated: {within:?}"
        );
        let before = trace.iter().find(|x| x.0 >= 0.2).unwrap().1;
        let end = trace.last().unwrap().1;
        assert!(
            before > 1.0 && end > before,
            "C {before} before, {end} at the end"
        );
        // Saturated throughout: C stays where it started.
        assert!(run(|_| true).iter().all(|x| x.1 == 1.0));
    }
}
