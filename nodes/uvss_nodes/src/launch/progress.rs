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
        let Some(line) = self.next_line() else {
            return;
        };
        self.shown += 1;
        if !self.enabled || (!self.terminal && self.shown % 10 != 1) {
            return;
        }
        if self.terminal {
            eprint!("\r{line}   ");
        } else {
            eprintln!("{line}");
        }
    }

    /// The status line of the newest report; none before the first. The real-time factor is
    /// counted from the first report, or from the step the plant restarted at (its steps went
    /// back), and shown as "–" until wall time has passed since then.
    fn next_line(&mut self) -> Option<String> {
        let (step, missed, wall_s) = self.plant?;
        let (t0, k0) = match self.first {
            Some((t0, k0)) if step >= k0 && wall_s >= t0 => (t0, k0),
            _ => *self.first.insert((wall_s, step)),
        };
        let sim = step as f64 / self.rate_hz;
        let rtf = if wall_s > t0 {
            format!("{:.2}", (step - k0) as f64 / self.rate_hz / (wall_s - t0))
        } else {
            "–".to_string()
        };
        let share = if step > 0 {
            100.0 * missed as f64 / step as f64
        } else {
            0.0
        };
        Some(format!(
            "sim {sim:.1} s | real-time factor {rtf} | missed steps {missed} ({share:.2} %)"
        ))
    }

    /// The one line a run ended by a signal ends with.
    pub fn stopped_line(&self) -> String {
        match self.plant {
            Some((step, missed, _)) => format!(
                "stopped by a signal at sim {:.1} s (step {step}, missed steps {missed})",
                step as f64 / self.rate_hz
            ),
            None => "stopped by a signal before the plant's first report".to_string(),
        }
    }

    pub fn finish(&self) {
        if self.enabled && self.terminal && self.shown > 0 {
            eprintln!();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(p: &mut Progress, step: u64, wall_s: f64) -> Option<String> {
        p.plant = Some((step, 0, wall_s));
        p.next_line()
    }

    #[test]
    fn no_nan_at_the_start_and_none_after_a_restart() {
        let mut p = Progress::new(false, 1000.0);
        assert_eq!(p.next_line(), None, "nothing before the first report");
        let first = at(&mut p, 500, 10.0).unwrap();
        assert!(first.contains("real-time factor –"), "{first}");
        let line = at(&mut p, 2500, 11.0).unwrap();
        assert!(line.contains("real-time factor 2.00"), "{line}");
        // The plant respawned: its steps count from 0 again.
        let line = at(&mut p, 10, 12.0).unwrap();
        assert!(line.contains("real-time factor –"), "{line}");
        let line = at(&mut p, 1010, 13.0).unwrap();
        assert!(line.contains("real-time factor 1.00"), "{line}");
        for l in [first, line] {
            assert!(!l.contains("NaN") && !l.contains("inf"), "{l}");
        }
    }
}
