//! The QoS of a recorded topic, as rosbag2 stores it: `offered_qos_profiles`, a YAML string of a
//! list of profiles with integer enums (the form Humble and Jazzy both read).

use serde::Deserialize;

/// The parts of a DDS QoS profile that a recording keeps and a player offers again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    pub reliable: bool,
    pub transient_local: bool,
    /// Keep-last depth; `None` is keep-all.
    pub depth: Option<u32>,
}

impl Qos {
    /// ROS's default: reliable, volatile, keep-last 10.
    pub const DEFAULT: Qos = Qos {
        reliable: true,
        transient_local: false,
        depth: Some(10),
    };

    /// Sensor data: best effort, volatile, keep-last 10.
    pub const BEST_EFFORT: Qos = Qos {
        reliable: false,
        transient_local: false,
        depth: Some(10),
    };

    /// `offered_qos_profiles` for this one profile.
    pub fn to_yaml(&self) -> String {
        // rmw's "infinite" durations.
        let infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
        format!(
            "- history: {}\n  depth: {}\n  reliability: {}\n  durability: {}\n  deadline:{infinite}\n  lifespan:{infinite}\n  liveliness: 1\n  liveliness_lease_duration:{infinite}\n  avoid_ros_namespace_conventions: false",
            if self.depth.is_some() { 1 } else { 2 },
            self.depth.unwrap_or(0),
            if self.reliable { 1 } else { 2 },
            if self.transient_local { 1 } else { 2 },
        )
    }

    /// The first profile of an `offered_qos_profiles` string, integer or string enums; `None`
    /// when there is none or it is not YAML.
    pub fn from_yaml(text: &str) -> Option<Qos> {
        #[derive(Deserialize)]
        struct Profile {
            history: serde_yaml::Value,
            #[serde(default)]
            depth: u32,
            reliability: serde_yaml::Value,
            durability: serde_yaml::Value,
        }
        let profiles: Vec<Profile> = serde_yaml::from_str(text).ok()?;
        let p = profiles.into_iter().next()?;
        let is = |v: &serde_yaml::Value, n: u64, name: &str| {
            v.as_u64() == Some(n) || v.as_str().is_some_and(|s| s.eq_ignore_ascii_case(name))
        };
        Some(Qos {
            reliable: !is(&p.reliability, 2, "best_effort"),
            transient_local: is(&p.durability, 1, "transient_local"),
            depth: if is(&p.history, 2, "keep_all") {
                None
            } else {
                Some(p.depth.max(1))
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        for q in [
            Qos::DEFAULT,
            Qos::BEST_EFFORT,
            Qos {
                reliable: true,
                transient_local: true,
                depth: None,
            },
        ] {
            assert_eq!(Qos::from_yaml(&q.to_yaml()), Some(q));
        }
        let jazzy = "- history: keep_last\n  depth: 5\n  reliability: best_effort\n  durability: volatile\n";
        assert_eq!(
            Qos::from_yaml(jazzy),
            Some(Qos {
                reliable: false,
                transient_local: false,
                depth: Some(5)
            })
        );
        assert_eq!(Qos::from_yaml("[]"), None);
        assert_eq!(Qos::from_yaml(": :"), None);
    }
}
