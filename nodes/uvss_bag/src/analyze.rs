//! `uvss bag analyze`: every velocity step of every DOF in a bag, from its `TuningState` topics,
//! with the step response and the tuning of C and μ.

use serde::Serialize;
use uvss_core::sim::metrics::{split_steps, step_metrics, Sample};
use uvss_msgs::{Header, Time, TuningState};

use crate::cdr::Value;
use crate::read::Bag;
use crate::BagError;

/// The tuning state series as metric samples (time from the header stamp). A sample is
/// `stopped` once this step's adaptation has run and ended.
pub fn samples(states: &[TuningState]) -> Vec<Sample> {
    let mut tuned = false;
    let mut setpoint = f64::NAN;
    states
        .iter()
        .map(|m| {
            if m.setpoint != setpoint {
                tuned = false;
                setpoint = m.setpoint;
            }
            tuned |= m.tuning;
            Sample {
                t: m.header.stamp.seconds(),
                v_d: m.setpoint,
                v: m.velocity,
                e: m.error,
                e_dot: m.error_rate,
                s: m.s,
                g: m.relay,
                c: m.c,
                mu: m.mu,
                u: m.u,
                tau: m.thrust,
                cycles: m.cycles,
                tuning: m.tuning,
                stopped: tuned && !m.tuning,
            }
        })
        .collect()
}

/// A decoded `uvss_msgs/msg/TuningState`, field by field; `None` if a field is missing.
pub fn tuning_state(v: &Value) -> Option<TuningState> {
    let f = |k: &str| v.field(k).and_then(Value::as_f64);
    let header = v.field("header")?;
    let stamp = header.field("stamp")?;
    let stamp_f = |k: &str| stamp.field(k).and_then(Value::as_f64);
    Some(TuningState {
        header: Header {
            stamp: Time {
                sec: stamp_f("sec")? as i32,
                nanosec: stamp_f("nanosec")? as u32,
            },
            frame_id: header.field("frame_id")?.as_str()?.to_string(),
        },
        dof: v.field("dof")?.as_str()?.to_string(),
        setpoint: f("setpoint")?,
        velocity: f("velocity")?,
        error: f("error")?,
        error_rate: f("error_rate")?,
        s: f("s")?,
        relay: f("relay")? as i8,
        c: f("c")?,
        mu: f("mu")?,
        mu_max: f("mu_max")?,
        t_hyperbolic: f("t_hyperbolic")?,
        t_other: f("t_other")?,
        cycles: f("cycles")? as u32,
        tuning: f("tuning")? != 0.0,
        u: f("u")?,
        thrust: f("thrust")?,
    })
}

/// One velocity step of one DOF.
#[derive(Debug, Clone, Serialize)]
pub struct StepReport {
    pub topic: String,
    pub dof: String,
    /// Time of the step (header stamp), s.
    pub t_step: f64,
    pub setpoint: f64,
    /// v_d − v at the step.
    pub step: f64,
    pub rise_time: f64,
    pub settle_time: f64,
    pub overshoot: f64,
    pub static_error: f64,
    /// C when adaptation stopped (the end of the step if it never did).
    pub c_frozen: f64,
    pub mu_final: f64,
    pub mu_max: f64,
    pub cycles: u32,
    /// From the step until μ first came within 0.05 of μ_max, s; NaN if it never did.
    pub t_mu_within_005: f64,
    pub samples: usize,
}

/// The message type the velocity controllers publish their tuning in.
pub const TUNING_STATE: &str = "uvss_msgs/msg/TuningState";

/// The tuning series of each `TuningState` topic in `bag`: `(topic, states)`.
pub fn tuning_series(bag: &Bag) -> Result<Vec<(String, Vec<TuningState>)>, BagError> {
    tuning_series_with(bag, &mut |_| {})
}

/// [`tuning_series`], calling `read(n)` after each topic's `n` messages are decoded (progress).
pub fn tuning_series_with(
    bag: &Bag,
    read: &mut dyn FnMut(u64),
) -> Result<Vec<(String, Vec<TuningState>)>, BagError> {
    let topics: Vec<_> = bag
        .topics()?
        .into_iter()
        .filter(|t| t.type_name == TUNING_STATE)
        .collect();
    let names: Vec<String> = topics.iter().map(|t| t.name.clone()).collect();
    // Each message kept as its TuningState only: the decoded trees of a whole bag were most of
    // the analysis's memory and time.
    let mut series: Vec<Vec<TuningState>> = vec![Vec::new(); topics.len()];
    bag.for_each_decoded(&names, true, |i, _, v| {
        let state = tuning_state(&v).ok_or_else(|| {
            BagError::Invalid(bag.file.clone(), format!("{}: not a TuningState", names[i]))
        })?;
        series[i].push(state);
        Ok(())
    })?;
    let mut out = Vec::new();
    for (t, mut states) in topics.iter().zip(series) {
        // A lockstep step sent again is published again: one state per control step.
        states.sort_by_key(|m| m.header.stamp.nanos());
        states.dedup_by_key(|m| m.header.stamp.nanos());
        read(t.count);
        out.push((t.name.clone(), states));
    }
    Ok(out)
}

/// Every step of every DOF in `bag`.
pub fn analyze(bag: &Bag) -> Result<Vec<StepReport>, BagError> {
    Ok(analyze_series(&tuning_series(bag)?))
}

/// Every step of every DOF in tuning series read by [`tuning_series`].
pub fn analyze_series(series: &[(String, Vec<TuningState>)]) -> Vec<StepReport> {
    let mut reports = Vec::new();
    for (topic, states) in series {
        let all = samples(states);
        let steps = split_steps(&all);
        // The steps are contiguous and the last runs to the end: index of each one's start.
        let mut start = all.len() - steps.iter().map(|s| s.len()).sum::<usize>();
        for step in steps {
            let i0 = start;
            start += step.len();
            let duration = step.last().map_or(0.0, |l| l.t) - step[0].t;
            let Some(m) = step_metrics(step, (duration / 3.0).min(2.0)) else {
                continue;
            };
            let first = step.iter().position(|x| x.stopped);
            let c_frozen = first.map_or(m.c_final, |i| step[i].c);
            let mu_max = states.get(i0).map_or(f64::NAN, |s| s.mu_max);
            let t_mu = step
                .iter()
                .find(|x| (x.mu - mu_max).abs() <= 0.05)
                .map_or(f64::NAN, |x| x.t - step[0].t);
            reports.push(StepReport {
                dof: states.get(i0).map(|s| s.dof.clone()).unwrap_or_default(),
                topic: topic.clone(),
                t_step: step[0].t,
                setpoint: step[0].v_d,
                step: m.step,
                rise_time: m.rise_time,
                settle_time: m.settle_time,
                overshoot: m.overshoot,
                static_error: m.static_error,
                c_frozen,
                mu_final: m.mu_final,
                mu_max,
                cycles: m.cycles,
                t_mu_within_005: t_mu,
                samples: step.len(),
            });
        }
    }
    reports
}

/// Column heads of the step table.
pub const TABLE_HEADER: [&str; 12] = [
    "dof",
    "t step",
    "setpoint",
    "rise",
    "2 % settling",
    "overshoot",
    "static error",
    "C frozen",
    "μ final",
    "μ_max",
    "cycles",
    "μ within 0.05",
];

/// One report as the step table's cells, formatted.
pub fn table_row(r: &StepReport) -> [String; 12] {
    [
        r.dof.clone(),
        format!("{:.3} s", r.t_step),
        format!("{:.3}", r.setpoint),
        format!("{:.3} s", r.rise_time),
        format!("{:.3} s", r.settle_time),
        format!("{:.2} %", 100.0 * r.overshoot),
        format!("{:.3} %", 100.0 * r.static_error),
        format!("{:.3}", r.c_frozen),
        format!("{:.3}", r.mu_final),
        format!("{:.2}", r.mu_max),
        r.cycles.to_string(),
        format!("{:.3} s", r.t_mu_within_005),
    ]
}

/// The reports as a Markdown table.
pub fn table(reports: &[StepReport]) -> String {
    let row = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
    let mut s = row(&TABLE_HEADER.map(String::from));
    s += &format!("|{}\n", "---|".repeat(TABLE_HEADER.len()));
    for r in reports {
        s += &row(&table_row(r));
    }
    s
}
