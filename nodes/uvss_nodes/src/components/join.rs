//! Joining inputs that arrive on different topics into complete sets, one per control step.

use std::collections::VecDeque;

/// Steps behind the newest one that mean a restart, not a late or repeated message.
const RESTART_GAP: u64 = 100;

/// Incomplete sets kept at most: inputs for steps that never complete (a hostile or confused
/// publisher numbering ahead) cannot grow the join without end; the oldest go first.
const MAX_PENDING: usize = 1024;

/// Collects per-step inputs of type `T` and hands out complete sets in step order. A set older
/// than the newest complete one is dropped (in realtime mode a lost message must not stall the
/// node); steps already handed out are refused as stale.
#[derive(Debug, Clone)]
pub struct StepJoin<T> {
    /// Sets by step, in step order. Usually one or two: a sorted queue that keeps its
    /// capacity (a map allocated and freed a node every control step).
    pending: VecDeque<(u64, T)>,
    done: Option<u64>,
    /// Sets dropped incomplete.
    pub dropped: u64,
}

impl<T: Default> Default for StepJoin<T> {
    fn default() -> Self {
        Self {
            pending: VecDeque::new(),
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
        let at = match self.pending.binary_search_by_key(&step, |(k, _)| *k) {
            Ok(at) => at,
            Err(at) => {
                self.pending.insert(at, (step, T::default()));
                if self.pending.len() > MAX_PENDING {
                    self.pending.pop_front();
                    self.dropped += 1;
                    return self.pending.get_mut(at.checked_sub(1)?).map(|(_, v)| v);
                }
                at
            }
        };
        self.pending.get_mut(at).map(|(_, v)| v)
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
        let at = self.pending.iter().position(|(_, v)| complete(v))?;
        self.dropped += at as u64;
        self.pending.drain(..at);
        let (step, set) = self.pending.pop_front()?;
        self.done = Some(step);
        Some((step, set))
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

    #[test]
    fn steps_that_never_complete_are_bounded() {
        let mut j = StepJoin::<Two>::default();
        for k in 1..=3 * MAX_PENDING as u64 {
            j.entry(k).unwrap().0 = Some(1);
        }
        assert!(j.entry(0).is_none(), "older than all it keeps: not kept");
        assert_eq!(j.pending.len(), MAX_PENDING);
        assert_eq!(j.dropped, 2 * MAX_PENDING as u64 + 1);
        j.entry(5000).unwrap().0 = Some(1);
        j.entry(5000).unwrap().1 = Some(1);
        assert_eq!(j.take_ready(full).map(|(k, _)| k), Some(5000));
        assert_eq!(j.dropped, 3 * MAX_PENDING as u64 + 1);
        assert!(j.pending.is_empty());
    }
}
