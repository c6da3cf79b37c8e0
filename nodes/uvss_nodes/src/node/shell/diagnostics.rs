//! The node's status on `/diagnostics`.

use super::*;

impl Shell {
    /// The node's `/diagnostics` reporter.
    pub fn diagnostics(&mut self) -> Result<Diagnostics> {
        let name = format!(
            "{}/{}",
            self.resolver.namespace().trim_end_matches('/'),
            self.name
        );
        Ok(Diagnostics {
            publisher: self.publisher("/diagnostics")?,
            name,
        })
    }
}

/// This node's status on `/diagnostics` (`diagnostic_msgs/msg/DiagnosticArray`), one
/// `DiagnosticStatus` named after the node, as a ROS 2 diagnostic updater publishes it.
pub struct Diagnostics {
    publisher: Counted<uvss_msgs::DiagnosticArray>,
    name: String,
}

/// How often nodes report on `/diagnostics`.
pub const DIAGNOSTICS_PERIOD: std::time::Duration = std::time::Duration::from_secs(1);

impl Diagnostics {
    /// Wait until every recorder of `/diagnostics` listens (see [`Shell::wait_for_readers`]).
    pub async fn wait_for_recorders(&self, shell: &Shell) {
        shell.wait_for_readers(&self.publisher, 0).await;
    }

    /// Whether the recorders of `/diagnostics`, all in other processes, listen: a status
    /// published before that is counted as sent and is in no bag. (The launcher's own
    /// subscription to `/diagnostics` is no recorder.)
    pub fn recorders_outside_listen(&self, shell: &Shell) -> bool {
        self.publisher.outside_readers() >= shell.recorders_of(&self.publisher)
    }

    /// A timer of [`DIAGNOSTICS_PERIOD`] whose first tick is one period away.
    pub fn interval() -> tokio::time::Interval {
        let mut i = tokio::time::interval_at(
            tokio::time::Instant::now() + DIAGNOSTICS_PERIOD,
            DIAGNOSTICS_PERIOD,
        );
        i.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        i
    }

    /// Publish `level` (`DiagnosticStatus::OK` …) with `message` and `values`, stamped `stamp`;
    /// the node's count of rejected inputs is always among the values.
    pub async fn publish(
        &self,
        shell: &Shell,
        stamp: uvss_msgs::Time,
        level: u8,
        message: &str,
        values: &[(&str, String)],
    ) {
        let mut kv: Vec<uvss_msgs::KeyValue> = values
            .iter()
            .map(|(k, v)| uvss_msgs::KeyValue {
                key: (*k).to_string(),
                value: v.clone(),
            })
            .collect();
        kv.push(uvss_msgs::KeyValue {
            key: "rejected_inputs".into(),
            value: shell.rejected().to_string(),
        });
        let status = uvss_msgs::DiagnosticStatus {
            level,
            name: self.name.clone(),
            message: message.to_string(),
            hardware_id: String::new(),
            values: kv,
        };
        let _ = self
            .publisher
            .publish(uvss_msgs::DiagnosticArray {
                header: uvss_msgs::Header {
                    stamp,
                    frame_id: String::new(),
                },
                status: vec![status],
            })
            .await;
    }
}
