//! Joining inputs that arrive on different topics into complete sets, one per control step.

use std::collections::BTreeMap;

/// Steps behind the newest one that mean a restart, not a late or repeated message.
const RESTART_GAP: u64 = 100;

/// Collects per-step inputs of type `T` and hands out complete sets in step order. A set older
/// than the newest complete one is dropped (in realtime mode a lost message must not stall the
/// node); steps already handed out are refused as stale.
#[derive(Debug, Clone)]
pub struct StepJoin<T> {
    pending: BTreeMap<u64, T>,
    done: Option<u64>,
    /// Sets dropped incomplete.
    pub dropped: u64,
}

impl<T: Default> Default for StepJoin<T> {
    fn default() -> Self {
        Self {
            pending: BTreeMap::new(),
            done: None,
            dropped: 0,
        }
    }
}

impl<T: Default> StepJoin<T> {
    /// The set of `step` to fill in; `None` when that step is already done.
    pub fn entry(&mut self, step: u64) -> Option<&mut T> {
        if self.done.is_some_and(|d| step <= d) {
            return None;
        }
        Some(self.pending.entry(step).or_default())
    }

    /// Start afresh if `step` lies far behind the newest one handed out: the plant restarted
    /// (its steps count from 0 again). True if it did.
    pub fn restart_if_behind(&mut self, step: u64) -> bool {
        if self.done.is_some_and(|d| step + RESTART_GAP < d) {
            self.pending.clear();
            self.done = None;
            return true;
        }
        false
    }

    /// The newest step handed out.
    pub fn last_done(&self) -> Option<u64> {
        self.done
    }

    /// The oldest complete set, dropping incomplete ones before it.
    pub fn take_ready(&mut self, complete: impl Fn(&T) -> bool) -> Option<(u64, T)> {
        let step = *self.pending.iter().find(|(_, v)| complete(v))?.0;
        let older: Vec<u64> = self.pending.range(..step).map(|(k, _)| *k).collect();
        self.dropped += older.len() as u64;
        for k in older {
            self.pending.remove(&k);
        }
        self.done = Some(step);
        self.pending.remove(&step).map(|v| (step, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restarted_plant_starts_the_join_afresh() {
        let mut j = StepJoin::<Two>::default();
        for k in 0..500 {
            j.entry(k).unwrap().0 = Some(1);
            j.entry(k).unwrap().1 = Some(2);
            assert_eq!(j.take_ready(full).map(|(s, _)| s), Some(k));
        }
        assert!(!j.restart_if_behind(499) && !j.restart_if_behind(450));
        assert!(j.entry(3).is_none());
        assert!(j.restart_if_behind(3));
        assert!(j.entry(3).is_some());
    }

    #[derive(Default)]
    struct Two(Option<i32>, Option<i32>);

    fn full(t: &Two) -> bool {
        t.0.is_some() && t.1.is_some()
    }

    #[test]
    fn hands_out_in_order_and_refuses_stale() {
        let mut j = StepJoin::<Two>::default();
        j.entry(1).unwrap().0 = Some(1);
        j.entry(0).unwrap().0 = Some(0);
        j.entry(0).unwrap().1 = Some(0);
        assert_eq!(j.take_ready(full).map(|(k, _)| k), Some(0));
        assert!(j.take_ready(full).is_none());
        assert!(j.entry(0).is_none(), "step 0 is done");
        j.entry(2).unwrap().0 = Some(2);
        j.entry(2).unwrap().1 = Some(2);
        assert_eq!(j.take_ready(full).map(|(k, _)| k), Some(2));
        assert_eq!(j.dropped, 1, "step 1 never completed");
    }
}
