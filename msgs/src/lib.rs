//! uvss message definitions. `msg/*.msg` is the source of truth (the ROS 2 interface package
//! `uvss_msgs`); the Rust types that mirror them field for field come with the node suite.

/// The `.msg` text of `uvss_msgs/msg/TuningState`, as MCAP schemas carry it.
pub const TUNING_STATE_MSG: &str = include_str!("../msg/TuningState.msg");
/// The `.msg` text of `uvss_msgs/msg/ThrusterState`.
pub const THRUSTER_STATE_MSG: &str = include_str!("../msg/ThrusterState.msg");

#[cfg(test)]
mod tests {
    #[test]
    fn fixed_fields_in_order() {
        let fields: Vec<&str> = super::TUNING_STATE_MSG
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .map(|l| l.split_whitespace().nth(1).unwrap_or(""))
            .collect();
        assert_eq!(
            fields,
            [
                "header",
                "dof",
                "setpoint",
                "velocity",
                "error",
                "error_rate",
                "s",
                "relay",
                "c",
                "mu",
                "mu_max",
                "t_hyperbolic",
                "t_other",
                "cycles",
                "tuning",
                "u",
                "thrust"
            ]
        );
    }
}
