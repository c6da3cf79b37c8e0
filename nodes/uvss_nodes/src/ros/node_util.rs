//! Small pieces the node binaries share.

use anyhow::{anyhow, Result};
use uvss_core::plant::DOF_NAMES;
use uvss_msgs::{Twist, Vector3};

/// The DOF named by `--dof NAME` in the program's own arguments.
pub fn dof_arg(args: &[String]) -> Result<usize> {
    let pos = args
        .iter()
        .position(|a| a == "--dof")
        .ok_or_else(|| anyhow!("missing --dof (one of {})", DOF_NAMES.join(", ")))?;
    let name = args
        .get(pos + 1)
        .ok_or_else(|| anyhow!("--dof needs a value (one of {})", DOF_NAMES.join(", ")))?;
    DOF_NAMES.iter().position(|d| d == name).ok_or_else(|| {
        anyhow!(
            "--dof {name}: unknown DOF (one of {})",
            DOF_NAMES.join(", ")
        )
    })
}

/// The value of `--name VALUE` among the program's own arguments.
pub fn flag_value<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

/// The count given by `--name N` among the program's own arguments (0 when absent).
pub fn count_flag(args: &[String], name: &str) -> Result<usize> {
    flag_value(args, name)
        .map(|v| {
            v.parse()
                .map_err(|_| anyhow!("{name} {v}: expected a count"))
        })
        .transpose()
        .map(|n| n.unwrap_or(0))
}

/// The node's own arguments among `args`: those outside `--ros-args`.
pub fn own_args(args: &[String]) -> Result<Vec<String>> {
    Ok(crate::ros::ros_args::parse(args)?.0)
}

/// A twist as six numbers: linear xyz, angular xyz.
pub fn twist_array(t: &Twist) -> [f64; 6] {
    [
        t.linear.x,
        t.linear.y,
        t.linear.z,
        t.angular.x,
        t.angular.y,
        t.angular.z,
    ]
}

/// Six numbers as a twist.
pub fn array_twist(v: &[f64; 6]) -> Twist {
    Twist {
        linear: Vector3 {
            x: v[0],
            y: v[1],
            z: v[2],
        },
        angular: Vector3 {
            x: v[3],
            y: v[4],
            z: v[5],
        },
    }
}

/// Names of the six components, for messages about them.
pub use uvss_core::control::spatial::TWIST_FIELDS;

/// A wrench as six numbers: force xyz, torque xyz.
pub fn wrench_array(w: &uvss_msgs::Wrench) -> [f64; 6] {
    twist_array(&Twist {
        linear: w.force,
        angular: w.torque,
    })
}

/// Six numbers as a wrench.
pub fn array_wrench(v: &[f64; 6]) -> uvss_msgs::Wrench {
    let t = array_twist(v);
    uvss_msgs::Wrench {
        force: t.linear,
        torque: t.angular,
    }
}

/// Names of a wrench's six components.
pub const WRENCH_FIELDS: [&str; 6] = [
    "force.x", "force.y", "force.z", "torque.x", "torque.y", "torque.z",
];

/// The first non-finite component of `v`, with its name.
pub fn first_non_finite(v: &[f64], names: &[&'static str]) -> Option<(&'static str, f64)> {
    v.iter()
        .zip(names)
        .find(|(x, _)| !x.is_finite())
        .map(|(x, n)| (*n, *x))
}

/// A realtime watchdog's view of one input: when it last came and whether it is stale now.
/// Off in lockstep and with `input_timeout_s` = 0.
#[derive(Debug, Clone)]
pub struct Staleness {
    timeout: std::time::Duration,
    enabled: bool,
    last: Option<std::time::Instant>,
}

impl Staleness {
    pub fn new(suite: &uvss_core::param_file::SuiteParams) -> Self {
        Self {
            timeout: std::time::Duration::from_secs_f64(suite.input_timeout_s),
            enabled: suite.run_mode == uvss_core::param_file::RunMode::Realtime
                && suite.input_timeout_s > 0.0,
            last: None,
        }
    }

    /// A watchdog that is always on, with its own timeout.
    pub fn always(timeout_s: f64) -> Self {
        Self {
            timeout: std::time::Duration::from_secs_f64(timeout_s),
            enabled: true,
            last: None,
        }
    }

    /// The input came now.
    pub fn seen(&mut self) {
        // Off (lockstep), the clock need not be read: this runs for every input.
        if self.enabled {
            self.last = Some(std::time::Instant::now());
        }
    }

    /// It came once, and not within the timeout since.
    pub fn is_stale(&self) -> bool {
        self.enabled && self.last.is_some_and(|t| t.elapsed() > self.timeout)
    }

    pub fn enabled(&self) -> bool {
        self.enabled
    }

    pub fn timeout(&self) -> std::time::Duration {
        self.timeout
    }

    /// A timer for checking, at a quarter of the timeout.
    pub fn timer(&self) -> tokio::time::Interval {
        tokio::time::interval(self.timeout.max(std::time::Duration::from_millis(4)) / 4)
    }
}

/// The monotonic clock at its coarse resolution (a scheduler tick, 1–4 ms): a few nanoseconds to
/// read where `Instant::now` costs tens, for caches consulted on every message.
pub fn coarse_now() -> std::time::Duration {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::MonotonicCoarse);
    std::time::Duration::new(
        t.tv_sec.max(0) as u64,
        t.tv_nsec.clamp(0, 999_999_999) as u32,
    )
}
