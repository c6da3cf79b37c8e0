//! ROS 2 name resolution: relative names live in the node's namespace, `~/x` in the node's
//! private namespace, and `-r from:=to` remaps match the name as written or as resolved.

/// The node's namespace and remap rules.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolver {
    namespace: String,
    node: String,
    remaps: Vec<(String, String)>,
}

/// Join a namespace and a name with exactly one slash.
fn join(ns: &str, name: &str) -> String {
    let ns = ns.trim_end_matches('/');
    format!("{ns}/{name}")
}

impl Resolver {
    /// `namespace` absolute (`/uuv`, or `/` for the root), `node` the node's base name.
    pub fn new(namespace: &str, node: &str, remaps: Vec<(String, String)>) -> Self {
        let mut ns = if namespace.starts_with('/') {
            namespace.to_string()
        } else {
            format!("/{namespace}")
        };
        if ns.len() > 1 {
            ns = ns.trim_end_matches('/').to_string();
        }
        Self {
            namespace: ns,
            node: node.to_string(),
            remaps,
        }
    }

    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    fn expand(&self, name: &str) -> String {
        if name.starts_with('/') {
            name.to_string()
        } else if let Some(private) = name.strip_prefix("~/") {
            join(&join(&self.namespace, &self.node), private)
        } else {
            join(&self.namespace, name)
        }
    }

    /// The absolute topic name for `name` as the code writes it.
    pub fn resolve(&self, name: &str) -> String {
        let expanded = self.expand(name);
        for (from, to) in &self.remaps {
            if from == name || self.expand(from) == expanded {
                return self.expand(to);
            }
        }
        expanded
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_absolute_private_and_remapped() {
        let r = Resolver::new(
            "/uuv",
            "velocity_controller_surge",
            vec![
                ("cmd_vel".into(), "/teleop/cmd_vel".into()),
                ("/uuv/odometry".into(), "nav/odom".into()),
            ],
        );
        assert_eq!(r.resolve("velocity_setpoint"), "/uuv/velocity_setpoint");
        assert_eq!(r.resolve("/clock"), "/clock");
        assert_eq!(
            r.resolve("~/status"),
            "/uuv/velocity_controller_surge/status"
        );
        assert_eq!(r.resolve("cmd_vel"), "/teleop/cmd_vel");
        assert_eq!(
            r.resolve("odometry"),
            "/uuv/nav/odom",
            "a remap of the resolved name"
        );
        assert_eq!(Resolver::new("/", "n", vec![]).resolve("x"), "/x");
    }
}
