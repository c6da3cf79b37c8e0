//! Step-response and tuning metrics of one recorded DOF, shared by `uvss paper`, the tests and
//! (later) bag analysis.

use serde::Serialize;

use crate::control::{TuningPhase, VssOutput};

/// One sample of a DOF's time series, as recorded at each control step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    pub t: f64,
    pub v_d: f64,
    pub v: f64,
    pub e: f64,
    pub e_dot: f64,
    pub s: f64,
    pub g: i8,
    pub c: f64,
    pub mu: f64,
    pub u: f64,
    pub tau: f64,
    pub cycles: u32,
    /// True while C adapts.
    pub tuning: bool,
    /// True once adaptation has stopped for this step (frozen or sliding lost).
    pub stopped: bool,
}

impl Sample {
    /// The sample of control step at `t` with setpoint `v_d` and velocity `v`; τ is the thrust
    /// the controller used.
    pub fn of_step(t: f64, v_d: f64, v: f64, out: &VssOutput) -> Self {
        Self {
            t,
            v_d,
            v,
            e: out.e,
            e_dot: out.e_dot,
            s: out.s,
            g: out.g,
            c: out.c,
            mu: out.mu,
            u: out.u,
            tau: out.thrust,
            cycles: out.cycles,
            tuning: out.tuning(),
            stopped: matches!(out.phase, TuningPhase::Frozen | TuningPhase::SlidingLost),
        }
    }
}

/// A DOF's time series as CSV, one row per sample, with a header of the field names.
pub fn samples_csv(samples: &[Sample]) -> String {
    use std::fmt::Write;
    let mut s = String::from("t,v_d,v,e,e_dot,s,g,c,mu,u,tau,cycles,tuning,stopped\n");
    for x in samples {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            x.t,
            x.v_d,
            x.v,
            x.e,
            x.e_dot,
            x.s,
            x.g,
            x.c,
            x.mu,
            x.u,
            x.tau,
            x.cycles,
            u8::from(x.tuning),
            u8::from(x.stopped)
        );
    }
    s
}

/// Metrics of one step, from its start `t0` to the end of the series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// v_d − v at the step.
    pub step: f64,
    /// C at the end.
    pub c_final: f64,
    /// Median μ of the last 10 completed cycles before adaptation stopped; NaN if none.
    pub mu_final: f64,
    /// Largest excursion past the setpoint, as a fraction of |step|.
    pub overshoot: f64,
    /// |e| at the end, as a fraction of |step|.
    pub static_error: f64,
    /// Largest |e| over the last `tail_s` seconds, as a fraction of |step|.
    pub tail_error: f64,
    /// Time from the step until |e| stays within 2 % of |step|, s.
    pub settle_time: f64,
    /// Time from the step until v first reaches 90 % of the step, s (10–90 would need a rest start).
    pub rise_time: f64,
    /// Completed switching cycles when adaptation stopped.
    pub cycles: u32,
}

fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Metrics of the step that starts at `samples[0]`; `tail_s` is the window of `tail_error`.
pub fn step_metrics(samples: &[Sample], tail_s: f64) -> Option<StepMetrics> {
    let first = samples.first()?;
    let last = samples.last()?;
    let t0 = first.t;
    let v_d = first.v_d;
    let step = v_d - first.v;
    let size = step.abs();
    if size == 0.0 {
        return None;
    }
    let dir = step.signum();

    let mut overshoot: f64 = 0.0;
    let mut settle = 0.0;
    let mut rise = f64::NAN;
    let mut cycle_mu = Vec::new();
    let mut last_cycles = 0;
    let mut cycles_at_stop = None;
    for x in samples {
        let past = (x.v - v_d) * dir; // > 0: beyond the setpoint
        overshoot = overshoot.max(past / size);
        if (x.v_d - x.v).abs() > 0.02 * size {
            settle = x.t - t0;
        }
        if rise.is_nan() && (x.v - first.v) * dir >= 0.9 * size {
            rise = x.t - t0;
        }
        if x.stopped && cycles_at_stop.is_none() {
            cycles_at_stop = Some(x.cycles);
        }
        if cycles_at_stop.is_none() && x.cycles != last_cycles && x.mu.is_finite() {
            cycle_mu.push(x.mu);
        }
        last_cycles = x.cycles;
    }
    let tail_error = samples
        .iter()
        .filter(|x| x.t >= last.t - tail_s)
        .map(|x| (x.v_d - x.v).abs() / size)
        .fold(0.0, f64::max);
    let n = cycle_mu.len();
    let mut tail: Vec<f64> = cycle_mu[n.saturating_sub(10)..].to_vec();
    Some(StepMetrics {
        step,
        c_final: last.c,
        mu_final: median(&mut tail),
        overshoot,
        static_error: (last.v_d - last.v).abs() / size,
        tail_error,
        settle_time: settle,
        rise_time: rise,
        cycles: cycles_at_stop.unwrap_or(last.cycles),
    })
}

/// The series cut where the setpoint changes: one slice per velocity step, each starting at
/// the first sample of its new setpoint. Samples before the first change (e.g. at rest) are not
/// a step unless the series starts away from its setpoint by more than 5 % of the largest
/// setpoint it holds (a noisy velocity at rest is not a step).
pub fn split_steps(samples: &[Sample]) -> Vec<&[Sample]> {
    let mut starts: Vec<usize> = Vec::new();
    let largest = samples.iter().map(|x| x.v_d.abs()).fold(0.0, f64::max);
    if samples
        .first()
        .is_some_and(|x| (x.v_d - x.v).abs() > 0.05 * largest)
    {
        starts.push(0);
    }
    for i in 1..samples.len() {
        if samples[i].v_d != samples[i - 1].v_d {
            starts.push(i);
        }
    }
    starts
        .iter()
        .enumerate()
        .map(|(n, &a)| &samples[a..starts.get(n + 1).copied().unwrap_or(samples.len())])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_cut_at_setpoint_changes() {
        let mk = |v_d: f64, v: f64| Sample {
            v_d,
            v,
            ..Sample::default()
        };
        let s = vec![
            mk(0.0, 0.0),
            mk(0.0, 0.0),
            mk(-1.0, 0.0),
            mk(-1.0, -0.5),
            mk(0.5, -1.0),
        ];
        let steps = split_steps(&s);
        assert_eq!(
            steps.iter().map(|x| x.len()).collect::<Vec<_>>(),
            vec![2, 1]
        );
        assert_eq!(steps[0][0].v_d, -1.0);
        assert_eq!(
            split_steps(&s[2..]).len(),
            2,
            "a series that starts off its setpoint is a step"
        );
        let noisy = [
            mk(0.0, 0.004),
            mk(0.0, -0.003),
            mk(0.5, 0.002),
            mk(0.5, 0.4),
        ];
        assert_eq!(split_steps(&noisy).len(), 1, "noise at rest is no step");
    }

    #[test]
    fn overshoot_settling_and_median() {
        // Given a step from 0 to −1 that overshoots to −1.1 at t = 1 and then sits at −1
        let mut s = Vec::new();
        for k in 0..=300 {
            let t = k as f64 * 0.01;
            let v = if t < 1.0 {
                -t * 1.1
            } else if t < 1.5 {
                -1.1
            } else {
                -1.0
            };
            s.push(Sample {
                t,
                v_d: -1.0,
                v,
                c: 5.0,
                mu: 0.8 + 0.01 * (k / 10) as f64,
                cycles: k / 10,
                stopped: t > 2.0,
                ..Sample::default()
            });
        }
        let m = step_metrics(&s, 1.0).unwrap();
        assert!((m.overshoot - 0.1).abs() < 1e-12);
        assert!((m.settle_time - 1.49).abs() < 1e-9);
        assert!((m.rise_time - 0.82).abs() < 1e-9, "{}", m.rise_time);
        assert_eq!(m.static_error, 0.0);
        // cycles 1..=20 were recorded before the stop at t=2.0; the last 10 carry μ 1.01..1.0 + ...
        assert_eq!(m.cycles, 20);
        assert!(
            (m.mu_final - (0.8 + 0.01 * 15.5)).abs() < 1e-9,
            "{}",
            m.mu_final
        );
    }
}
