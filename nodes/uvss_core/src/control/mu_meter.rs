//! Measurement of μ, the share of a switching cycle spent on the hyperbolic structure.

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

#[derive(Debug, Clone, Copy, PartialEq)]
struct OpenInterval {
    start_s: f64,
    structure: Structure,
    /// The interval during which the loop reaches the sliding line after a setpoint step.
    reaching: bool,
}

/// Times every switch of g and derives μ = t_u+ / (t_u+ + t_u−).
///
/// The interval that follows a setpoint step (the reaching phase) never counts. After it, every
/// completed interval together with the previous one (of the other structure) gives a new μ.
/// A cycle is two completed intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct MuMeter {
    open: Option<OpenInterval>,
    /// Set by a setpoint step while no interval was open: the next interval is the reaching one.
    next_is_reaching: bool,
    last_hyperbolic_s: Option<f64>,
    last_other_s: Option<f64>,
    mu: Option<f64>,
    completed_intervals: u32,
    /// Lengths of the last completed intervals, newest last, for the windowed μ.
    recent: [(Structure, f64); WINDOW_INTERVALS],
    recent_len: usize,
}

/// Most intervals the windowed μ can span.
pub const WINDOW_INTERVALS: usize = 16;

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
    }

    /// g switched at `t_s` onto `structure`.
    pub fn on_switch(&mut self, t_s: f64, structure: Structure) {
        if let Some(open) = self.open {
            if !open.reaching {
                let length = (t_s - open.start_s).max(0.0);
                match open.structure {
                    Structure::Hyperbolic => self.last_hyperbolic_s = Some(length),
                    Structure::Other => self.last_other_s = Some(length),
                }
                self.completed_intervals += 1;
                if self.recent_len == WINDOW_INTERVALS {
                    self.recent.rotate_left(1);
                    self.recent_len -= 1;
                }
                self.recent[self.recent_len] = (open.structure, length);
                self.recent_len += 1;
                if let (Some(h), Some(o)) = (self.last_hyperbolic_s, self.last_other_s) {
                    if h + o > 0.0 {
                        self.mu = Some(h / (h + o));
                    }
                }
            }
        }
        let reaching = self.open.is_none() && self.next_is_reaching;
        self.next_is_reaching = false;
        self.open = Some(OpenInterval {
            start_s: t_s,
            structure,
            reaching,
        });
    }

    /// Last completed μ, `None` before the first completed pair of intervals.
    pub fn mu(&self) -> Option<f64> {
        self.mu
    }

    /// μ as the ratio of summed times over the last `cycles` completed cycles (at most
    /// `WINDOW_INTERVALS / 2`): the time-weighted share, which averages out the quantisation of
    /// intervals only a few samples long. `None` until that many cycles have completed.
    pub fn mu_windowed(&self, cycles: usize) -> Option<f64> {
        let n = (2 * cycles).clamp(2, WINDOW_INTERVALS);
        if self.recent_len < n {
            return self.mu;
        }
        let (mut h, mut total) = (0.0, 0.0);
        for (structure, length) in &self.recent[self.recent_len - n..self.recent_len] {
            if *structure == Structure::Hyperbolic {
                h += length;
            }
            total += length;
        }
        (total > 0.0).then(|| h / total)
    }

    /// μ for the tuner at time `t_s`: the windowed μ, or, past the degenerate slope where the
    /// hyperbolic interval never ends and the completed μ goes stale exactly when it matters, the
    /// μ computed with the open hyperbolic interval once it has outlasted the last completed one.
    pub fn mu_effective(&self, t_s: f64, window_cycles: usize) -> Option<f64> {
        self.mu?;
        let mu = self.mu_windowed(window_cycles)?;
        match (self.last_hyperbolic_s, self.last_other_s, self.open) {
            (Some(h), Some(o), Some(open))
                if !open.reaching && open.structure == Structure::Hyperbolic =>
            {
                let length = t_s - open.start_s;
                Some(if length > h {
                    length / (length + o)
                } else {
                    mu
                })
            }
            _ => Some(mu),
        }
    }

    /// True when the open interval is on the other structure and has outlasted the last completed
    /// one: s is being held outside the band, sliding is faltering, and μ says nothing new.
    pub fn other_overdue(&self, t_s: f64) -> bool {
        match (self.last_other_s, self.open) {
            (Some(o), Some(open)) => {
                !open.reaching && open.structure == Structure::Other && t_s - open.start_s > o
            }
            _ => false,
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

    #[test]
    fn structure_from_relay_and_error() {
        assert_eq!(Structure::of(1, -0.5), Structure::Hyperbolic);
        assert_eq!(Structure::of(-1, 0.5), Structure::Hyperbolic);
        assert_eq!(Structure::of(-1, -0.5), Structure::Other);
        assert_eq!(Structure::of(1, 0.5), Structure::Other);
    }

    #[test]
    fn reaching_interval_never_counts() {
        // Given switches at 0 (reaching starts), 1.0, 1.3 (hyp 0.3), 1.4 (other 0.1)
        let mut m = MuMeter::new();
        m.on_switch(0.0, Structure::Other);
        m.on_switch(1.0, Structure::Hyperbolic);
        assert_eq!(
            m.mu(),
            None,
            "the 1 s reaching interval is not a cycle time"
        );
        m.on_switch(1.3, Structure::Other);
        assert_eq!(m.mu(), None);
        m.on_switch(1.4, Structure::Hyperbolic);
        // then μ = 0.3 / 0.4
        assert!((m.mu().unwrap() - 0.75).abs() < 1e-12);
        assert_eq!(m.cycles(), 1);
        // and the next interval pairs with the previous one
        m.on_switch(1.6, Structure::Other);
        assert!((m.mu().unwrap() - 0.2 / 0.3).abs() < 1e-12);
    }

    #[test]
    fn open_interval_overrides_when_longer() {
        let mut m = MuMeter::new();
        m.on_switch(0.0, Structure::Other);
        m.on_switch(1.0, Structure::Hyperbolic);
        m.on_switch(1.3, Structure::Other);
        m.on_switch(1.4, Structure::Hyperbolic);
        // the open hyperbolic interval, 0.2 s long, has not outlasted the last one (0.3 s)
        assert!((m.mu_effective(1.6, 1).unwrap() - 0.75).abs() < 1e-12);
        // at 0.9 s it has: μ = 0.9 / (0.9 + 0.1)
        assert!((m.mu_effective(2.3, 1).unwrap() - 0.9).abs() < 1e-12);
        assert!(!m.other_overdue(2.3));
        // an overdue interval on the other structure does not change μ but is flagged
        m.on_switch(2.3, Structure::Other);
        assert!(!m.other_overdue(2.35));
        assert!(m.other_overdue(2.45));
        assert!((m.mu_effective(2.45, 1).unwrap() - 0.9).abs() < 1e-12);
    }

    #[test]
    fn restart_makes_the_open_interval_reaching() {
        let mut m = MuMeter::new();
        m.on_switch(0.0, Structure::Other);
        m.on_switch(1.0, Structure::Hyperbolic);
        m.on_switch(1.3, Structure::Other);
        m.on_switch(1.4, Structure::Hyperbolic);
        m.restart();
        assert_eq!(m.mu(), None);
        m.on_switch(5.0, Structure::Other);
        m.on_switch(5.2, Structure::Hyperbolic);
        assert_eq!(m.mu(), None, "the interval open at the step was reaching");
        m.on_switch(5.3, Structure::Other);
        m.on_switch(5.5, Structure::Hyperbolic);
        // other 5.0–5.2 and hyperbolic 5.2–5.3, then other 5.3–5.5: μ = 0.1 / 0.3
        assert!((m.mu().unwrap() - 1.0 / 3.0).abs() < 1e-12);
    }
}
