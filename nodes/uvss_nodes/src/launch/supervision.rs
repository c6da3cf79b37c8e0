//! Supervision of the suite's processes: what the launcher tells `/diagnostics` of deaths,
//! respawns and injected faults, the signals of a fault schedule, and the ordered stop.

use std::time::Duration;

use uvss_msgs::DiagnosticStatus;

use super::{Fault, Process};
use crate::node::shell::{Diagnostics, Shell};

/// What the launcher tells `/diagnostics` about the nodes it supervises: every death, respawn
/// and injected fault as it happens, and once a second a summary (ERROR while a node is dead).
#[derive(Default)]
pub(super) struct Supervision {
    /// Events not yet published, with their levels.
    pending: Vec<(u8, String)>,
    deaths: u64,
    respawns: u64,
    /// Nodes dead and not respawned.
    pub dead: std::collections::BTreeSet<String>,
}

impl Supervision {
    /// Note an event for the report and for `/diagnostics`.
    pub fn event(&mut self, events: &mut Vec<String>, level: u8, text: String) {
        events.push(text.clone());
        self.pending.push((level, text));
    }

    pub fn died(
        &mut self,
        events: &mut Vec<String>,
        at: f64,
        node: &str,
        status: impl std::fmt::Display,
    ) {
        self.deaths += 1;
        self.event(
            events,
            DiagnosticStatus::ERROR,
            format!("{at:.3} s: {node} died: {status}"),
        );
    }

    pub fn respawned(&mut self, events: &mut Vec<String>, at: f64, node: &str) {
        self.respawns += 1;
        self.event(
            events,
            DiagnosticStatus::OK,
            format!("{at:.3} s: {node} respawned"),
        );
    }

    pub fn summary(&self, nodes: usize) -> (u8, String) {
        if self.dead.is_empty() {
            (DiagnosticStatus::OK, format!("{nodes} nodes running"))
        } else {
            let dead: Vec<&str> = self.dead.iter().map(String::as_str).collect();
            (
                DiagnosticStatus::ERROR,
                format!("dead: {}", dead.join(", ")),
            )
        }
    }

    pub fn values(&self) -> Vec<(&'static str, String)> {
        vec![
            ("deaths", self.deaths.to_string()),
            ("respawns", self.respawns.to_string()),
        ]
    }

    /// Publish the pending events, each as its own status; kept until the run's recorder
    /// listens.
    pub async fn publish_pending(&mut self, diagnostics: &Diagnostics, shell: &Shell) {
        if self.pending.is_empty() || !diagnostics.recorders_outside_listen(shell) {
            return;
        }
        let values = self.values();
        for (level, text) in self.pending.drain(..) {
            diagnostics
                .publish(shell, crate::ros::stamp::wall(), level, &text, &values)
                .await;
        }
    }
}

/// Sends a fault's signal to the process its node runs in, and reports it.
pub(super) fn inject(
    fault: &Fault,
    processes: &[Process],
    supervision: &mut Supervision,
    events: &mut Vec<String>,
    failure: &mut Option<String>,
) {
    match processes
        .iter()
        .find(|p| p.plan.members.iter().any(|m| m.name == fault.node))
    {
        Some(p) => {
            signal(p, fault.signal.signal());
            let text = format!("{}: {:?} {}", fault.when, fault.signal, fault.node);
            supervision.event(events, DiagnosticStatus::WARN, text);
        }
        None => *failure = Some(format!("fault for {}: no such running node", fault.node)),
    }
}

fn signal(process: &Process, signal: rustix::process::Signal) {
    if let Some(pid) = process.pid() {
        let _ = rustix::process::kill_process(pid, signal);
    }
}

/// SIGTERM to every process: those without a recorder first, then those with one, once every
/// publisher outside them is gone, so that it drains what they sent and finishes the bag.
pub(super) async fn stop(processes: &mut [Process], failure: &mut Option<String>) {
    for recorders in [false, true] {
        let group = |p: &Process| p.plan.has("recorder") == recorders;
        for p in processes.iter().filter(|p| group(p)) {
            signal(p, rustix::process::Signal::TERM);
            // A process a fault left stopped handles its SIGTERM only once continued.
            signal(p, rustix::process::Signal::CONT);
        }
        let patience = Duration::from_secs(if recorders { 20 } else { 5 });
        for p in processes.iter_mut().filter(|p| group(p)) {
            match tokio::time::timeout(patience, p.child.wait()).await {
                Ok(Ok(status))
                    if !status.success() && failure.is_none() && status.code().is_some() =>
                {
                    *failure = Some(format!("{} exited with {status}", p.plan.name));
                }
                Ok(_) => {}
                Err(_) => {
                    let _ = p.child.start_kill();
                    failure.get_or_insert(format!(
                        "{} did not stop within {patience:?} of SIGTERM; killed",
                        p.plan.name
                    ));
                }
            }
        }
    }
}
