//! The run's progress on the launcher's terminal or log.

/// The run's progress as the plant reports it on `/diagnostics`: sim time, real-time factor,
/// missed steps. On a terminal one status line rewritten each second; otherwise a line every
/// ten seconds (for logs).
pub(super) struct Progress {
    enabled: bool,
    terminal: bool,
    rate_hz: f64,
    /// The plant's newest (step, missed steps, wall seconds when it came).
    pub plant: Option<(u64, u64, f64)>,
    /// Wall seconds and step of the first report, for the real-time factor.
    first: Option<(f64, u64)>,
    shown: u64,
}

impl Progress {
    pub fn new(enabled: bool, rate_hz: f64) -> Self {
        use std::io::IsTerminal;
        Self {
            enabled,
            terminal: std::io::stderr().is_terminal(),
            rate_hz,
            plant: None,
            first: None,
            shown: 0,
        }
    }

    pub fn show(&mut self) {
        let Some((step, missed, wall_s)) = self.plant else {
            return;
        };
        let (t0, k0) = *self.first.get_or_insert((wall_s, step));
        self.shown += 1;
        if !self.enabled || (!self.terminal && self.shown % 10 != 1) {
            return;
        }
        let sim = step as f64 / self.rate_hz;
        let rtf = if wall_s > t0 {
            (step - k0) as f64 / self.rate_hz / (wall_s - t0)
        } else {
            f64::NAN
        };
        let share = if step > 0 {
            100.0 * missed as f64 / step as f64
        } else {
            0.0
        };
        let line = format!(
            "sim {sim:.1} s | real-time factor {rtf:.2} | missed steps {missed} ({share:.2} %)"
        );
        if self.terminal {
            eprint!("\r{line}   ");
        } else {
            eprintln!("{line}");
        }
    }

    pub fn finish(&self) {
        if self.enabled && self.terminal && self.shown > 0 {
            eprintln!();
        }
    }
}
