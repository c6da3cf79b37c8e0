//! Measurement of μ, the share of a switching cycle spent on the hyperbolic structure.

/// Rounding of sample times: far below any control period, far above f64 noise on seconds.
const TIME_EPSILON_S: f64 = 1e-9;

/// Which of the two linear structures the loop is on between two switches of g.
///
/// Because |e|·g(s) = e·sign(e·s), the closed loop d²e/dt² + b·de/dt + a·|e|·g = 0 is linear
/// between switches: with g = −sign(e) it is a saddle (the paper's "hyperbola", time t_u+), with
/// g = +sign(e) a focus (the "other" piece, time t_u−).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Structure {
    Hyperbolic,
    Other,
}

impl Structure {
    /// The structure selected by relay output `g` at error `e`.
    pub fn of(g: i8, e: f64) -> Self {
        if (g > 0 && e < 0.0) || (g < 0 && e > 0.0) {
            Structure::Hyperbolic
        } else {
            Structure::Other
        }
    }
}

/// When a switch of g happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchTime {
    /// When s crossed ±Δs, interpolated between samples: what a continuous relay would do.
    pub crossing_s: f64,
    /// When the new structure took effect: the sample at which g changed.
    pub applied_s: f64,
}

impl SwitchTime {
    /// A switch whose crossing and effect coincide (continuous time, or no interpolation).
    pub fn at(t_s: f64) -> Self {
        Self {
            crossing_s: t_s,
            applied_s: t_s,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct OpenInterval {
    start: SwitchTime,
    structure: Structure,
    /// The interval during which the loop reaches the sliding line after a setpoint step.
    reaching: bool,
}

/// Most intervals the tuning window can span.
pub const WINDOW_INTERVALS: usize = 64;

/// Times every switch of g and derives μ = t_u+ / (t_u+ + t_u−).
///
/// The interval that follows a setpoint step (the reaching phase) never counts. After it, every
/// completed interval together with the previous one (of the other structure) gives a new μ
/// ([`Self::mu`], from the interpolated crossing times). A cycle is two completed intervals.
///
/// The tuner reads a different estimate of the same quantity ([`Self::mu_tuning`]): the time
/// share on the hyperbolic structure over a window of whole cycles, from the times the
/// structures were actually applied. At 1 kHz most early intervals last one or two samples; a
/// μ from interpolated instants of such intervals amplifies differences of 1e-13 in the plant
/// state ten-thousandfold at every cycle, and a tuner fed with it is chaotic. The applied share
/// changes only when a sample's decision does, and over the window it is the equivalent-control
/// value r_O/(r_H + r_O) that the thin-band theory predicts.
#[derive(Debug, Clone, PartialEq)]
pub struct MuMeter {
    open: Option<OpenInterval>,
    /// Set by a setpoint step while no interval was open: the next interval is the reaching one.
    next_is_reaching: bool,
    last_hyperbolic_s: Option<f64>,
    last_other_s: Option<f64>,
    mu: Option<f64>,
    completed_intervals: u32,
    /// Applied lengths of the last completed intervals, newest last.
    recent: [(Structure, f64); WINDOW_INTERVALS],
    recent_len: usize,
    last_applied_other_s: Option<f64>,
}

impl Default for MuMeter {
    fn default() -> Self {
        Self::new()
    }
}

impl MuMeter {
    pub fn new() -> Self {
        Self {
            open: None,
            next_is_reaching: true,
            last_hyperbolic_s: None,
            last_other_s: None,
            mu: None,
            completed_intervals: 0,
            recent: [(Structure::Other, 0.0); WINDOW_INTERVALS],
            recent_len: 0,
            last_applied_other_s: None,
        }
    }

    /// A new setpoint step: forget the old cycle times; the interval now under way is reaching.
    pub fn restart(&mut self) {
        if let Some(open) = &mut self.open {
            open.reaching = true;
        }
        self.next_is_reaching = true;
        self.last_hyperbolic_s = None;
        self.last_other_s = None;
        self.mu = None;
        self.completed_intervals = 0;
        self.recent_len = 0;
        self.last_applied_other_s = None;
    }

    /// g switched at `at` onto `structure`.
    pub fn on_switch(&mut self, at: SwitchTime, structure: Structure) {
        if let Some(open) = self.open.filter(|o| !o.reaching) {
            let length = (at.crossing_s - open.start.crossing_s).max(0.0);
            let applied = (at.applied_s - open.start.applied_s).max(0.0);
            match open.structure {
                Structure::Hyperbolic => self.last_hyperbolic_s = Some(length),
                Structure::Other => {
                    self.last_other_s = Some(length);
                    self.last_applied_other_s = Some(applied);
                }
            }
            self.completed_intervals += 1;
            if let (Some(h), Some(o)) = (self.last_hyperbolic_s, self.last_other_s) {
                if h + o > 0.0 {
                    self.mu = Some(h / (h + o));
                }
            }
            if self.recent_len == WINDOW_INTERVALS {
                self.recent.rotate_left(1);
                self.recent_len -= 1;
            }
            self.recent[self.recent_len] = (open.structure, applied);
            self.recent_len += 1;
        }
        let reaching = self.open.is_none() && self.next_is_reaching;
        self.next_is_reaching = false;
        self.open = Some(OpenInterval {
            start: at,
            structure,
            reaching,
        });
    }

    /// Last completed μ, `None` before the first completed pair of intervals.
    pub fn mu(&self) -> Option<f64> {
        self.mu
    }

    /// Applied time share on the hyperbolic structure over the newest completed intervals: at
    /// least `cycles` cycles and at least `window_s` seconds, whole cycles only.
    fn mu_windowed(&self, cycles: usize, window_s: f64) -> Option<f64> {
        let min_intervals = (2 * cycles).clamp(2, WINDOW_INTERVALS);
        if self.recent_len < min_intervals {
            return None;
        }
        let (mut h, mut total, mut n) = (0.0, 0.0, 0);
        for (structure, length) in self.recent[..self.recent_len].iter().rev() {
            if *structure == Structure::Hyperbolic {
                h += length;
            }
            total += length;
            n += 1;
            // Interval lengths are differences of absolute sample times, exact only to rounding:
            // a window of exactly N control periods must not depend on when the step began.
            if n % 2 == 0 && n >= min_intervals && total >= window_s - TIME_EPSILON_S {
                break;
            }
        }
        if n % 2 == 1 {
            // Keep whole cycles: drop the oldest, unpaired interval.
            let (structure, length) = self.recent[self.recent_len - n];
            total -= length;
            if structure == Structure::Hyperbolic {
                h -= length;
            }
        }
        (total > 0.0).then(|| h / total)
    }

    /// μ for the tuner at sample time `t_s`: the windowed applied share, or, past the
    /// degenerate slope where the hyperbolic interval never ends and every completed μ goes
    /// stale exactly when it matters, the μ of the open hyperbolic interval against the last
    /// other one once that is larger. `None` until the first cycle of the step has completed.
    pub fn mu_tuning(&self, t_s: f64, cycles: usize, window_s: f64) -> Option<f64> {
        self.mu?;
        let mu = self.mu_windowed(cycles, window_s).or(self.mu)?;
        match (self.last_applied_other_s, self.open) {
            (Some(o), Some(open)) if !open.reaching && open.structure == Structure::Hyperbolic => {
                let length = t_s - open.start.applied_s;
                Some(mu.max(length / (length + o)))
            }
            _ => Some(mu),
        }
    }

    /// How much of an increase of C to allow, in [0, 1]: 1 normally, falling linearly to 0 as
    /// an open interval on the other structure grows from one to two times the last completed
    /// one. Such an interval means s is held outside the band (C rose faster than the loop can
    /// follow) and μ says nothing new.
    pub fn increase_allowance(&self, t_s: f64) -> f64 {
        match (self.last_applied_other_s, self.open) {
            (Some(o), Some(open))
                if !open.reaching && open.structure == Structure::Other && o > 0.0 =>
            {
                (2.0 - (t_s - open.start.applied_s) / o).clamp(0.0, 1.0)
            }
            _ => 1.0,
        }
    }

    pub fn last_hyperbolic_s(&self) -> Option<f64> {
        self.last_hyperbolic_s
    }

    pub fn last_other_s(&self) -> Option<f64> {
        self.last_other_s
    }

    /// Completed switching cycles (pairs of intervals) since the last restart.
    pub fn cycles(&self) -> u32 {
        self.completed_intervals / 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn switches(m: &mut MuMeter, list: &[(f64, Structure)]) {
        for (t, s) in list {
            m.on_switch(SwitchTime::at(*t), *s);
        }
    }

    use Structure::{Hyperbolic as H, Other as O};

    #[test]
    fn structure_from_relay_and_error() {
        assert_eq!(Structure::of(1, -0.5), H);
        assert_eq!(Structure::of(-1, 0.5), H);
        assert_eq!(Structure::of(-1, -0.5), O);
        assert_eq!(Structure::of(1, 0.5), O);
    }

    #[test]
    fn reaching_interval_never_counts() {
        // Given switches at 0 (reaching starts), 1.0, 1.3 (hyp 0.3), 1.4 (other 0.1)
        let mut m = MuMeter::new();
        switches(&mut m, &[(0.0, O), (1.0, H)]);
        assert_eq!(
            m.mu(),
            None,
            "the 1 s reaching interval is not a cycle time"
        );
        switches(&mut m, &[(1.3, O)]);
        assert_eq!(m.mu(), None);
        switches(&mut m, &[(1.4, H)]);
        // then μ = 0.3 / 0.4
        assert!((m.mu().unwrap() - 0.75).abs() < 1e-12);
        assert_eq!(m.cycles(), 1);
        // and the next interval pairs with the previous one
        switches(&mut m, &[(1.6, O)]);
        assert!((m.mu().unwrap() - 0.2 / 0.3).abs() < 1e-12);
    }

    #[test]
    fn tuning_mu_is_the_applied_share_and_the_open_interval_once_longer() {
        let mut m = MuMeter::new();
        switches(&mut m, &[(0.0, O), (1.0, H), (1.3, O), (1.4, H)]);
        // window of one cycle: 0.3 / 0.4; the open hyperbolic interval (0.2 s) is shorter
        assert!((m.mu_tuning(1.6, 1, 0.0).unwrap() - 0.75).abs() < 1e-12);
        // at 0.9 s it dominates: μ = 0.9 / (0.9 + 0.1)
        assert!((m.mu_tuning(2.3, 1, 0.0).unwrap() - 0.9).abs() < 1e-12);
        assert_eq!(m.increase_allowance(2.3), 1.0);
        // an overdue interval on the other structure throttles increases, continuously
        switches(&mut m, &[(2.3, O)]);
        assert_eq!(m.increase_allowance(2.35), 1.0);
        assert!((m.increase_allowance(2.45) - 0.5).abs() < 1e-9);
        assert_eq!(m.increase_allowance(2.6), 0.0);
    }

    #[test]
    fn tuning_mu_uses_applied_times_and_reported_mu_the_crossings() {
        // Crossings interpolated a quarter sample before the samples at which g became +1.
        let mut m = MuMeter::new();
        for (k, s) in [(0, O), (10, H), (13, O), (14, H), (17, O), (18, H)] {
            let t = f64::from(k) * 1e-3;
            m.on_switch(
                SwitchTime {
                    crossing_s: t - 2.5e-4 * f64::from(k % 2),
                    applied_s: t,
                },
                s,
            );
        }
        // applied: hyperbolic 3 + 3 ms, other 1 + 1 ms over two cycles
        assert!((m.mu_tuning(0.018, 2, 0.0).unwrap() - 0.75).abs() < 1e-12);
        // reported, last pair from crossings: hyp 16.75 − 14 = 2.75 ms, other 18 − 16.75 = 1.25 ms
        assert!((m.mu().unwrap() - 2.75 / 4.0).abs() < 1e-9);
    }

    #[test]
    fn time_window_spans_whole_cycles() {
        let mut m = MuMeter::new();
        // reaching, then cycles of hyp 3 ms / other 1 ms, then one of hyp 1 / other 1
        let mut t = 0.0;
        m.on_switch(SwitchTime::at(t), O);
        t += 0.01;
        for (h, o) in [(0.003, 0.001), (0.003, 0.001), (0.001, 0.001)] {
            m.on_switch(SwitchTime::at(t), H);
            t += h;
            m.on_switch(SwitchTime::at(t), O);
            t += o;
        }
        m.on_switch(SwitchTime::at(t), H);
        assert!((m.mu_tuning(t, 1, 0.0).unwrap() - 0.5).abs() < 1e-12);
        // 5 ms needs two cycles: (1 + 3) / (2 + 4)
        assert!((m.mu_tuning(t, 1, 0.005).unwrap() - 4.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn restart_makes_the_open_interval_reaching() {
        let mut m = MuMeter::new();
        switches(&mut m, &[(0.0, O), (1.0, H), (1.3, O), (1.4, H)]);
        m.restart();
        assert_eq!(m.mu(), None);
        switches(&mut m, &[(5.0, O), (5.2, H)]);
        assert_eq!(m.mu(), None, "the interval open at the step was reaching");
        switches(&mut m, &[(5.3, O), (5.5, H)]);
        // other 5.0–5.2 and hyperbolic 5.2–5.3, then other 5.3–5.5: μ = 0.1 / 0.3
        assert!((m.mu().unwrap() - 1.0 / 3.0).abs() < 1e-12);
    }
}
