//! The recorder's own command line: output, topics, split sizes, and the names it records under.

use super::*;

pub(super) struct Options {
    pub(super) output: PathBuf,
    pub(super) flush_interval: Duration,
    pub(super) split: uvss_bag::write::Split,
    pub(super) topics: Vec<String>,
    pub(super) pattern: Option<String>,
    pub(super) all: bool,
}

pub(super) fn parse_options(own: &[String]) -> Result<Options> {
    let mut o = Options {
        output: PathBuf::from(default_name(SystemTime::now())),
        flush_interval: Duration::from_secs(1),
        split: Default::default(),
        topics: Vec::new(),
        pattern: None,
        all: false,
    };
    let mut it = own.iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| anyhow!("{flag} needs a value"))
        };
        match a.as_str() {
            "-o" | "--output" => o.output = PathBuf::from(value(a)?),
            "-e" | "--regex" => o.pattern = Some(value(a)?),
            "-a" | "--all" => o.all = true,
            "--flush-interval" => {
                let s = number_in(a, &value(a)?, 0.0, 3600.0, "seconds")?;
                o.flush_interval = Duration::from_secs_f64(s);
            }
            // As `ros2 bag record`: a new file once the open one spans this many seconds or
            // holds this many bytes (checked at each flush).
            "-d" | "--max-bag-duration" => {
                let s = number_in(a, &value(a)?, 0.0, f64::INFINITY, "seconds")?;
                o.split.max_duration_ns = Some((s * 1e9) as u64);
            }
            "-b" | "--max-bag-size" => {
                let b = number_in(a, &value(a)?, 0.0, f64::INFINITY, "bytes")?;
                o.split.max_bytes = Some(b as u64);
            }
            s if s.starts_with('-') => bail!("unknown option {s}"),
            name => o.topics.push(name.to_string()),
        }
    }
    if o.topics.is_empty() && o.pattern.is_none() {
        o.all = true;
    }
    Ok(o)
}

/// What the recorder's arguments choose to record.
#[derive(Debug, Clone, PartialEq)]
pub enum TopicChoice {
    /// Nothing chosen: the recorder takes every suite topic, a launcher names those of the
    /// nodes it started.
    Default,
    /// `-a`: every topic it can.
    All,
    /// Names as given (relative or absolute) and a pattern over resolved names.
    Chosen {
        names: Vec<String>,
        pattern: Option<String>,
    },
}

/// What the recorder's arguments `own` choose (arguments it refuses choose nothing: the
/// recorder names them when it starts).
pub fn topic_choice(own: &[String]) -> TopicChoice {
    let Ok(o) = parse_options(own) else {
        return TopicChoice::Default;
    };
    if own.iter().any(|a| a == "-a" || a == "--all") {
        TopicChoice::All
    } else if o.topics.is_empty() && o.pattern.is_none() {
        TopicChoice::Default
    } else {
        TopicChoice::Chosen {
            names: o.topics,
            pattern: o.pattern,
        }
    }
}

/// The value `v` of option `flag`: a number in (`lo`, `hi`] of `unit`.
pub(super) fn number_in(flag: &str, v: &str, lo: f64, hi: f64, unit: &str) -> Result<f64> {
    v.parse()
        .ok()
        .filter(|x: &f64| x.is_finite() && *x > lo && *x <= hi)
        .ok_or_else(|| match hi.is_finite() {
            true => anyhow!("{flag} {v}: expected {unit} in ({lo}, {hi}]"),
            false => anyhow!("{flag} {v}: expected {unit}, more than {lo}"),
        })
}

/// `rosbag2_YYYY_MM_DD-HH_MM_SS` (UTC), as `ros2 bag record` names its bags.
pub(super) fn default_name(now: SystemTime) -> String {
    let secs = now
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let [y, m, d, hh, mm, ss] = uvss_bag::utc_fields(secs);
    format!("rosbag2_{y:04}_{m:02}_{d:02}-{hh:02}_{mm:02}_{ss:02}")
}

/// A discovered DDS topic as a ROS name and type: `rt/uuv/odometry`,
/// `nav_msgs::msg::dds_::Odometry_` → `/uuv/odometry`, `nav_msgs/msg/Odometry`.
pub(super) fn ros_topic(dds_name: &str, dds_type: &str) -> Option<(String, String)> {
    let name = format!("/{}", dds_name.strip_prefix("rt/")?);
    let (pkg, rest) = dds_type.split_once("::msg::dds_::")?;
    Some((name, format!("{pkg}/msg/{}", rest.strip_suffix('_')?)))
}
