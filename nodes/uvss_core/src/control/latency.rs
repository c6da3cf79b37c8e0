//! A velocity measured in the past, carried to a later instant with the accelerometer's record.
//!
//! Odometry is older than the IMU message it is used with: an EKF or a DVL publishes its
//! velocity after the instant it stamps. Taken as it stands, an odometry velocity one 200 Hz IMU
//! period old is a·5 ms off while the vehicle accelerates (2 mm/s at 0.4 m/s²), and the
//! predictor takes that error into its dv/dt. The linear accelerations the IMU measured since
//! the odometry's stamp, integrated, carry its velocity to the control step's stamp.

use std::collections::VecDeque;

/// The body-frame linear accelerations (dv/dt, gravity and the rotating frame taken out) of the
/// last `span_ns` nanoseconds, by stamp.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationRecord {
    span_ns: u64,
    max_gap_ns: u64,
    samples: VecDeque<(u64, [f64; 3])>,
}

/// Seconds as nanoseconds, negative as 0 and too large as `u64::MAX`.
fn nanos(s: f64) -> u64 {
    (s.max(0.0) * 1e9) as u64
}

impl AccelerationRecord {
    /// A record that keeps `span_s` seconds, the oldest odometry it can carry forward, and
    /// carries nothing across two samples more than `max_gap_s` apart (an accelerometer that
    /// fell silent, or read nothing usable, is not interpolated over).
    pub fn new(span_s: f64, max_gap_s: f64) -> Self {
        Self {
            span_ns: nanos(span_s),
            max_gap_ns: nanos(max_gap_s),
            samples: VecDeque::new(),
        }
    }

    /// Add the acceleration measured at stamp `ns` (after every earlier one).
    pub fn push(&mut self, ns: u64, acceleration: [f64; 3]) {
        if self.samples.back().is_some_and(|(last, _)| *last >= ns) {
            return;
        }
        self.samples.push_back((ns, acceleration));
        // Keep one sample at or before the span's start, so that it can still be reached.
        while self.samples.len() > 2 && self.samples[1].0.saturating_add(self.span_ns) <= ns {
            self.samples.pop_front();
        }
    }

    /// Forget every sample (the inputs went stale).
    pub fn clear(&mut self) {
        self.samples.clear();
    }

    /// ∫ a dt from `from_ns` to `to_ns`, trapezoidal between the samples and linear within
    /// them; `None` when the record does not reach from `from_ns` to `to_ns` or has a gap
    /// between them.
    pub fn velocity_change(&self, from_ns: u64, to_ns: u64) -> Option<[f64; 3]> {
        let (first, _) = *self.samples.front()?;
        let (last, _) = *self.samples.back()?;
        if from_ns < first || to_ns > last || from_ns > to_ns {
            return None;
        }
        let mut change = [0.0; 3];
        for (a, b) in self.samples.iter().zip(self.samples.iter().skip(1)) {
            if a.0 >= to_ns {
                break;
            }
            let (lo, hi) = (a.0.max(from_ns), b.0.min(to_ns));
            if lo >= hi {
                continue;
            }
            if b.0 - a.0 > self.max_gap_ns {
                return None;
            }
            let span = (b.0 - a.0) as f64;
            let at = |ns: u64, i: usize| {
                let w = (ns - a.0) as f64 / span;
                a.1[i] + w * (b.1[i] - a.1[i])
            };
            let dt = (hi - lo) as f64 * 1e-9;
            for (i, c) in change.iter_mut().enumerate() {
                *c += 0.5 * (at(lo, i) + at(hi, i)) * dt;
            }
        }
        Some(change)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn a_linear_acceleration_is_integrated_exactly_between_and_within_samples() {
        // a = 2 + 4t m/s² sampled every 5 ms: v(t1) − v(t0) = 2·Δt + 2·(t1² − t0²).
        let mut record = AccelerationRecord::new(1.0, 0.1);
        for k in 0..=40 {
            let t = (k * 5) as f64 * 1e-3;
            record.push(k * 5 * MS, [2.0 + 4.0 * t, 0.0, -1.0]);
        }
        for (from, to) in [(20 * MS, 25 * MS), (22 * MS, 31 * MS), (0, 200 * MS)] {
            let (t0, t1) = (from as f64 * 1e-9, to as f64 * 1e-9);
            let want = 2.0 * (t1 - t0) + 2.0 * (t1 * t1 - t0 * t0);
            let got = record.velocity_change(from, to).unwrap();
            assert!(
                (got[0] - want).abs() < 1e-12,
                "{from}..{to}: {got:?} vs {want}"
            );
            assert!((got[2] + (t1 - t0)).abs() < 1e-12);
        }
        assert_eq!(record.velocity_change(30 * MS, 30 * MS), Some([0.0; 3]));
    }

    #[test]
    fn a_stamp_the_record_does_not_reach_gives_nothing() {
        let mut record = AccelerationRecord::new(0.1, 0.1);
        assert_eq!(record.velocity_change(0, 0), None);
        for k in 0..=100 {
            record.push(k * 5 * MS, [1.0; 3]);
        }
        // 0.1 s kept: back to 400 ms, not to 300 ms, and nothing after the newest sample.
        assert!(record.velocity_change(400 * MS, 500 * MS).is_some());
        assert_eq!(record.velocity_change(300 * MS, 500 * MS), None);
        assert_eq!(record.velocity_change(450 * MS, 505 * MS), None);
        // A sample not after the newest is left out.
        record.push(500 * MS, [9.0; 3]);
        assert_eq!(
            record.velocity_change(495 * MS, 500 * MS).map(|c| c[0]),
            Some(5e-3)
        );
        record.clear();
        assert_eq!(record.velocity_change(500 * MS, 500 * MS), None);
    }

    #[test]
    fn a_silence_of_the_accelerometer_is_not_carried_across() {
        let mut record = AccelerationRecord::new(1.0, 0.1);
        for k in 0..=20 {
            record.push(k * 5 * MS, [1.0; 3]);
        }
        // Silent from 100 to 300 ms: nothing across the gap, as before it and after it.
        for k in 60..=62 {
            record.push(k * 5 * MS, [1.0; 3]);
        }
        assert_eq!(record.velocity_change(95 * MS, 305 * MS), None);
        assert!(record.velocity_change(90 * MS, 100 * MS).is_some());
        assert!(record.velocity_change(300 * MS, 310 * MS).is_some());
        // Out of every bound: no overflow.
        let mut wide = AccelerationRecord::new(f64::INFINITY, f64::INFINITY);
        wide.push(u64::MAX - 1, [1.0; 3]);
        wide.push(u64::MAX, [1.0; 3]);
        assert!(wide.velocity_change(u64::MAX - 1, u64::MAX).is_some());
    }
}
