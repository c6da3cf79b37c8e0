//! The commands of one plant step as they come: which are in, whether a realtime tick waits out
//! the rest of the period, and the latency account of the run.

use super::*;

/// The six commands of the current step: which have come since its feedback went out, and
/// whether a realtime tick is waiting out the rest of the step's period.
pub(super) struct StepCommands {
    pub(super) arrived: [bool; 6],
    pub(super) published_at: Instant,
    pub(super) waiting: bool,
}

/// What a realtime tick does with the current step (the pacer's `Paced::Tick` is the tick).
#[derive(Debug, PartialEq)]
pub(super) enum Verdict {
    /// Every command is in: advance.
    Advance,
    /// The tick was due less than a period after the step's feedback, so the plant's own
    /// wake-up for the step was late (on a VM, 28 of a run's 31 misses were such ticks,
    /// most under 320 µs after the feedback): wait for the commands until then, so that the controllers get their
    /// period. The end is before the next tick, so the pace holds.
    WaitUntil(Instant),
    /// The period is over without these DOFs' commands: the step is missed.
    Missed(String),
}

impl StepCommands {
    pub(super) fn new(published_at: Instant) -> Self {
        Self {
            arrived: [false; 6],
            published_at,
            waiting: false,
        }
    }

    pub(super) fn all_in(&self) -> bool {
        self.arrived.iter().all(|a| *a)
    }

    /// DOF `i`'s command of this step came; false if it had already.
    pub(super) fn arrive(&mut self, i: usize) -> bool {
        !std::mem::replace(&mut self.arrived[i], true)
    }

    /// The DOFs whose command has not come, named; `None` when all have.
    pub(super) fn late(&self) -> Option<String> {
        let late: Vec<&str> = (0..6)
            .filter(|i| !self.arrived[*i])
            .map(|i| DOF_NAMES[i])
            .collect();
        (!late.is_empty()).then(|| late.join(", "))
    }

    /// A tick due `at`, with `period` per step. Only a tick due after the feedback went out can
    /// wait: one due before it (the loop was stalled) belongs to a period already over.
    pub(super) fn tick(&mut self, at: Instant, period: Duration) -> Verdict {
        let period_end = self.published_at + period;
        match self.late() {
            None => Verdict::Advance,
            Some(_) if self.published_at < at && at < period_end => {
                self.waiting = true;
                Verdict::WaitUntil(period_end)
            }
            Some(late) => Verdict::Missed(late),
        }
    }
}

/// When the current step ends: its deadline in lockstep (and for realtime's step 0), or the
/// pacer's next tick or asked-for wake-up in realtime (after a stall the pacer goes on from now
/// rather than replaying the missed ticks). `None`: the deadline.
pub(super) async fn due(
    pacer: &mut Option<crate::node::pacer::Pacer>,
    deadline: std::pin::Pin<&mut tokio::time::Sleep>,
) -> Option<crate::node::pacer::Paced> {
    match pacer {
        Some(p) => Some(p.next().await),
        None => {
            deadline.await;
            None
        }
    }
}

/// Feedback publish → command arrival, in nanoseconds (three significant digits): a histogram,
/// so that an unbounded run keeps constant memory (a list of every latency grew by 173 MB an hour
/// at 1 kHz).
pub(super) fn latency_histogram() -> Result<hdrhistogram::Histogram<u64>> {
    hdrhistogram::Histogram::new_with_bounds(1, 3_600_000_000_000, 3)
        .map_err(|e| anyhow!("latency histogram: {e}"))
}

/// The `q` quantile of `h` in microseconds; NaN when nothing was recorded.
pub(super) fn quantile_us(h: &hdrhistogram::Histogram<u64>, q: f64) -> f64 {
    if h.is_empty() {
        return f64::NAN;
    }
    h.value_at_quantile(q) as f64 / 1e3
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD: Duration = Duration::from_millis(1);

    #[test]
    fn a_tick_soon_after_the_feedback_waits_out_the_period() {
        let published = Instant::now();
        let mut step = StepCommands::new(published);
        assert!(
            step.arrive(0) && !step.arrive(0),
            "a repeat is not a new arrival"
        );
        // The plant woke late for this step: the next tick comes 100 µs after its feedback.
        let early = published + Duration::from_micros(100);
        assert_eq!(
            step.tick(early, PERIOD),
            Verdict::WaitUntil(published + PERIOD)
        );
        assert!(step.waiting);
        for i in 1..6 {
            step.arrive(i);
        }
        assert!(step.all_in() && step.late().is_none());
    }

    #[test]
    fn a_tick_a_period_after_the_feedback_misses_the_late_dofs() {
        let published = Instant::now();
        let mut step = StepCommands::new(published);
        for i in 0..4 {
            step.arrive(i);
        }
        let late = published + PERIOD + Duration::from_micros(1);
        assert_eq!(
            step.tick(late, PERIOD),
            Verdict::Missed("pitch, yaw".to_string())
        );
        for i in [4, 5] {
            step.arrive(i);
        }
        assert_eq!(step.tick(late, PERIOD), Verdict::Advance);
    }

    #[test]
    fn a_tick_due_before_the_feedback_went_out_does_not_wait() {
        // The loop was stalled: the tick handled now was due before this step's feedback.
        let due = Instant::now();
        let mut step = StepCommands::new(due + Duration::from_micros(10));
        assert_eq!(
            step.tick(due, PERIOD),
            Verdict::Missed("surge, sway, heave, roll, pitch, yaw".to_string())
        );
        assert!(!step.waiting);
    }
}
