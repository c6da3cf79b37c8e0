//! What the plant tells of its run: its `/diagnostics` status and its timing summary.

use super::*;

impl Run {
    /// The plant's `/diagnostics` status: level, message and values.
    pub(super) fn status(&mut self) -> (u8, String, Vec<(&'static str, String)>) {
        let zeroed: Vec<&str> = (0..6)
            .filter(|i| self.zeroed[*i])
            .map(|i| DOF_NAMES[i])
            .collect();
        let (level, message) = if !zeroed.is_empty() {
            let names = zeroed.join(", ");
            let message = format!("thrusters zeroed by the watchdog: {names}");
            (DiagnosticStatus::ERROR, message)
        } else if self.missed > self.missed_reported {
            let n = self.missed - self.missed_reported;
            let message = format!("{n} steps missed in the last period");
            (DiagnosticStatus::WARN, message)
        } else {
            (DiagnosticStatus::OK, "running".to_string())
        };
        self.missed_reported = self.missed;
        let values = vec![
            ("step", self.k.to_string()),
            ("missed_steps", self.missed.to_string()),
            ("resent_steps", self.resends.to_string()),
            ("watchdog_trips", self.watchdog_trips.to_string()),
            ("zeroed_thrusters", zeroed.join(" ")),
        ];
        (level, message, values)
    }

    /// The timing summary (JSON) of a run of `wall` seconds.
    pub(super) fn summary(&self, dt: f64, wall: f64, rejected: u64) -> String {
        let k = self.k;
        format!(
            "{{\"steps\": {k}, \"sim_seconds\": {:.6}, \"wall_seconds\": {wall:.6}, \"real_time_factor\": {:.4}, \"missed_steps\": {}, \"resent_steps\": {}, \"watchdog_trips\": {}, \"rejected_inputs\": {rejected}, \"latency_us_p50\": {:.1}, \"latency_us_p99\": {:.1}}}",
            k as f64 * dt,
            k as f64 * dt / wall,
            self.missed,
            self.resends,
            self.watchdog_trips,
            quantile_us(&self.latencies, 0.5),
            quantile_us(&self.latencies, 0.99),
        )
    }
}
