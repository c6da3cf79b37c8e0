//! Logging to the console and `/rosout`, and the count of refused inputs.

use super::*;

impl Shell {
    /// An input refused (non-finite, out of range, undecodable): warn on `/rosout`, naming it,
    /// with the running count.
    /// A flood of one kind is warned about once a second (each warning carries the count);
    /// every rejection is counted, and the count is on `/diagnostics`.
    pub fn reject(&self, what: &str) {
        self.rejected.set(self.rejected.get() + 1);
        // The kind: the whole text while few kinds have been seen; past that the topic and
        // field without the value, so that a sender varying values cannot flood /rosout.
        let mut warned = self.reject_warned.borrow_mut();
        let kind = if warned.len() < 64 {
            what.to_string()
        } else {
            what.split(" = ").next().unwrap_or(what).to_string()
        };
        let now = std::time::Instant::now();
        let due = warned
            .get(&kind)
            .is_none_or(|t| now.duration_since(*t) >= std::time::Duration::from_secs(1));
        if due {
            warned.insert(kind, now);
            drop(warned);
            self.warn(&format!(
                "{what} (rejected inputs: {})",
                self.rejected.get()
            ));
        }
    }

    /// Inputs refused so far.
    pub fn rejected(&self) -> u64 {
        self.rejected.get()
    }

    pub fn info(&self, msg: &str) {
        crate::node::dds_log::console("INFO", &self.name, msg);
        ros2_client::rosout!(
            *self.node.borrow(),
            ros2_client::ros2::LogLevel::Info,
            "{msg}"
        );
    }

    /// A part rebuilt from changed parameters (`rebuilt`) takes the place of the old one in
    /// `slot`, said with `taken`; or the change is refused, naming why.
    pub fn replace_on_change<T, E: std::fmt::Display>(
        &self,
        slot: &mut T,
        rebuilt: Result<T, E>,
        taken: &str,
    ) {
        match rebuilt {
            Ok(new) => {
                *slot = new;
                self.info(taken);
            }
            Err(e) => self.warn(&format!("parameter change refused: {e}")),
        }
    }

    pub fn warn(&self, msg: &str) {
        crate::node::dds_log::console("WARN", &self.name, msg);
        ros2_client::rosout!(
            *self.node.borrow(),
            ros2_client::ros2::LogLevel::Warn,
            "{msg}"
        );
    }

    pub fn error(&self, msg: &str) {
        crate::node::dds_log::console("ERROR", &self.name, msg);
        ros2_client::rosout!(
            *self.node.borrow(),
            ros2_client::ros2::LogLevel::Error,
            "{msg}"
        );
    }
}
