//! Faults the launcher injects, each fired on an event of the run rather than after a wall-clock
//! delay: a sim time reached, or what nodes said. A test of a 100 ms watchdog timed in wall
//! seconds passes or fails with the machine's load; one that continues a stalled node once the
//! suite has reported the stall does not.

use std::collections::VecDeque;

/// A signal for a node, sent when `when` holds (faults fire in the order given).
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    pub when: FaultWhen,
    /// Node name, e.g. `velocity_controller_surge`.
    pub node: String,
    pub signal: FaultSignal,
}

#[derive(Debug, Clone, PartialEq)]
pub enum FaultWhen {
    /// The plant's sim time (the odometry's stamps) has reached this many seconds.
    SimTime(f64),
    /// Every `(node, text)` pair has been logged on `/rosout` since the fault before this one
    /// fired.
    Logged(Vec<(String, String)>),
    /// Every `(node, text)` pair has been the message of a `/diagnostics` status since the fault
    /// before this one fired.
    Diagnosed(Vec<(String, String)>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultSignal {
    /// SIGSTOP: the node stalls, its links go stale.
    Stop,
    /// SIGCONT after a stop.
    Continue,
    /// SIGKILL.
    Kill,
}

impl FaultSignal {
    pub fn signal(self) -> rustix::process::Signal {
        match self {
            FaultSignal::Stop => rustix::process::Signal::STOP,
            FaultSignal::Continue => rustix::process::Signal::CONT,
            FaultSignal::Kill => rustix::process::Signal::KILL,
        }
    }
}

impl std::fmt::Display for FaultWhen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FaultWhen::SimTime(s) => write!(f, "at sim time {s:.3} s"),
            FaultWhen::Logged(pairs) => write!(f, "after logged {}", quoted(pairs)),
            FaultWhen::Diagnosed(pairs) => write!(f, "after diagnosed {}", quoted(pairs)),
        }
    }
}

fn quoted(pairs: &[(String, String)]) -> String {
    let said: Vec<String> = pairs.iter().map(|(n, t)| format!("{n}: \"{t}\"")).collect();
    said.join(", ")
}

/// The faults still to fire, and which of the front one's `Said` pairs have been heard.
#[derive(Debug, Default)]
pub struct FaultSchedule {
    pending: VecDeque<Fault>,
    heard: Vec<bool>,
}

impl FaultSchedule {
    pub fn new(faults: &[Fault]) -> Self {
        let mut s = Self {
            pending: faults.iter().cloned().collect(),
            heard: Vec::new(),
        };
        s.reset_heard();
        s
    }

    fn reset_heard(&mut self) {
        self.heard = match self.pending.front().map(|f| &f.when) {
            Some(FaultWhen::Logged(pairs) | FaultWhen::Diagnosed(pairs)) => {
                vec![false; pairs.len()]
            }
            _ => Vec::new(),
        };
    }

    /// The faults due now that the sim time is `sim_s`, in order.
    pub fn at_sim_time(&mut self, sim_s: f64) -> Vec<Fault> {
        self.due(|when, _| matches!(when, FaultWhen::SimTime(t) if sim_s >= *t))
    }

    /// The faults due now that the node `name` (its rosout logger name) logged `text`.
    pub fn logged(&mut self, name: &str, text: &str) -> Vec<Fault> {
        self.heard(name, text, |when| match when {
            FaultWhen::Logged(pairs) => Some(pairs),
            _ => None,
        })
    }

    /// The faults due now that a `/diagnostics` status of the node `name` says `text`.
    pub fn diagnosed(&mut self, name: &str, text: &str) -> Vec<Fault> {
        self.heard(name, text, |when| match when {
            FaultWhen::Diagnosed(pairs) => Some(pairs),
            _ => None,
        })
    }

    fn heard(
        &mut self,
        name: &str,
        text: &str,
        pairs_of: impl Fn(&FaultWhen) -> Option<&Vec<(String, String)>>,
    ) -> Vec<Fault> {
        self.due(|when, heard| {
            let Some(pairs) = pairs_of(when) else {
                return false;
            };
            for (k, (node, want)) in pairs.iter().enumerate() {
                heard[k] |= said_by(name, node) && text.contains(want.as_str());
            }
            heard.iter().all(|h| *h)
        })
    }

    /// Pops the front fault while `ready` says it is due; a popped fault's successor is judged
    /// by the same event (two faults at one sim time fire together).
    fn due(&mut self, mut ready: impl FnMut(&FaultWhen, &mut [bool]) -> bool) -> Vec<Fault> {
        let mut fired = Vec::new();
        while let Some(front) = self.pending.front() {
            if !ready(&front.when, &mut self.heard) {
                break;
            }
            fired.extend(self.pending.pop_front());
            self.reset_heard();
        }
        fired
    }

    /// The faults that never fired.
    pub fn unfired(&self) -> impl Iterator<Item = &Fault> {
        self.pending.iter()
    }
}

/// `name` is `/ns/node` (diagnostics) or `ns.node` (rosout): the node's own name ends it.
fn said_by(name: &str, node: &str) -> bool {
    name.strip_suffix(node)
        .is_some_and(|head| head.is_empty() || head.ends_with('/') || head.ends_with('.'))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(when: FaultWhen) -> Fault {
        Fault {
            when,
            node: "plant_simulator".into(),
            signal: FaultSignal::Stop,
        }
    }

    #[test]
    fn faults_fire_in_order_on_their_events() {
        let said = |pairs: &[(&str, &str)]| {
            FaultWhen::Diagnosed(
                pairs
                    .iter()
                    .map(|(n, t)| (n.to_string(), t.to_string()))
                    .collect(),
            )
        };
        let mut s = FaultSchedule::new(&[
            fault(FaultWhen::SimTime(1.0)),
            fault(said(&[("vc_surge", "stale"), ("vc_sway", "stale")])),
            fault(FaultWhen::SimTime(0.5)),
        ]);
        // The second waits for the first, even if said early.
        assert!(s.diagnosed("/uuv/vc_surge", "feedback stale").is_empty());
        assert!(s.at_sim_time(0.999).is_empty());
        assert_eq!(s.at_sim_time(1.0).len(), 1);
        assert!(s.diagnosed("/uuv/vc_surge", "feedback stale").is_empty());
        assert!(s
            .diagnosed("/uuv/other_vc_sway", "feedback stale")
            .is_empty());
        assert!(s.diagnosed("/uuv/vc_sway", "fine").is_empty());
        // Logged is not diagnosed.
        assert!(s.logged("uuv.vc_sway", "feedback stale").is_empty());
        assert!(s.at_sim_time(2.0).is_empty());
        assert_eq!(s.diagnosed("/uuv/vc_sway", "feedback stale").len(), 1);
        // The one after it waits for the next sim time.
        assert_eq!(s.at_sim_time(2.0).len(), 1);
        assert_eq!(s.unfired().count(), 0);
    }
}
