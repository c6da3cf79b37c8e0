//! What the run's recorder records: the topics its arguments choose, or by default those of the
//! nodes the launch starts, resolved as the nodes resolve them; and what holds each node's first
//! step until the recorder listens.

use super::*;
use crate::ros::topics::{topics_of, SuiteNode, SuiteTopic};

/// What a run's bag holds unless the user selects topics: the topics of the nodes the launch
/// starts, as `ros2 bag record -a` would see them, and no topic of a node it does not start.
pub(super) fn recorded_by_default(external: Option<&ExternalSetup>) -> Vec<SuiteTopic> {
    let controlled = external.map_or([true; 6], |e| e.controlled);
    let dofs: Vec<&str> = DOF_NAMES
        .iter()
        .zip(controlled)
        .filter_map(|(d, c)| c.then_some(*d))
        .collect();
    let mut nodes = vec![SuiteNode::SpatialAttitudeController];
    for d in &dofs {
        nodes.push(SuiteNode::VelocityController(d));
        nodes.push(SuiteNode::ThrusterController(d));
    }
    match external {
        Some(e) => {
            nodes.push(SuiteNode::VehicleInterface(&dofs));
            nodes.extend(e.thrusters.as_deref().map(SuiteNode::ThrusterAllocator));
        }
        None => nodes.push(SuiteNode::PlantSimulator),
    }
    topics_of(&nodes)
}

/// Names as the suite's nodes resolve them: in the run's namespace, with its remaps.
pub(super) fn suite_resolver(opts: &LaunchOptions) -> crate::ros::names::Resolver {
    let remaps = opts
        .remaps
        .iter()
        .filter_map(|r| r.split_once(":="))
        .map(|(from, to)| (from.to_string(), to.to_string()))
        .collect();
    let namespace = opts
        .namespace
        .as_deref()
        .unwrap_or(shell::DEFAULT_NAMESPACE);
    crate::ros::names::Resolver::new(namespace, "recorder", remaps)
}

/// The topics the run's recorder records, resolved: those its arguments chose, or by default
/// those of the nodes the launch starts; `None` when it records every topic it can (`-a`).
pub(super) fn recorded_names(
    opts: &LaunchOptions,
    external: Option<&ExternalSetup>,
) -> Option<Vec<String>> {
    use crate::components::recorder::{topic_choice, TopicChoice};
    let resolver = suite_resolver(opts);
    match topic_choice(&opts.record_args) {
        TopicChoice::All => None,
        TopicChoice::Default => Some(
            recorded_by_default(external)
                .iter()
                .map(|t| resolver.resolve(&t.name))
                .collect(),
        ),
        TopicChoice::Chosen { names, .. } => {
            Some(names.iter().map(|n| resolver.resolve(n)).collect())
        }
    }
}

/// [`recorded_names`] and the arguments' pattern as one regular expression, for the nodes'
/// wait for the recorder; `None` when it records every topic it can.
pub(super) fn recorded_pattern(
    opts: &LaunchOptions,
    external: Option<&ExternalSetup>,
) -> Option<String> {
    use crate::components::recorder::{topic_choice, TopicChoice};
    let names = recorded_names(opts, external)?;
    let mut parts: Vec<String> = names
        .iter()
        .map(|n| format!("^{}$", regex_lite::escape(n)))
        .collect();
    if let TopicChoice::Chosen {
        pattern: Some(re), ..
    } = topic_choice(&opts.record_args)
    {
        parts.push(format!("(?:{re})"));
    }
    Some(parts.join("|"))
}

/// What holds a publisher's first step until the recorder listens. Only when it records
/// everything, or with the pattern of what it records: a node cannot tell which of its topics
/// a selection leaves out (and would wait for ever on those).
pub(super) struct RecorderWait {
    pub(super) recording: bool,
    pub(super) recorded: Option<String>,
}

impl RecorderWait {
    pub(super) fn new(opts: &LaunchOptions, external: Option<&ExternalSetup>) -> Self {
        Self {
            recording: opts.record.is_some(),
            recorded: recorded_pattern(opts, external),
        }
    }

    /// `own`, a node's own arguments, with the wait added when the run records.
    pub(super) fn add(&self, mut own: Vec<String>) -> Vec<String> {
        if self.recording {
            own.extend(["--wait-recorders".to_string(), "1".to_string()]);
            if let Some(re) = &self.recorded {
                own.extend(["--wait-recorders-for".to_string(), re.clone()]);
            }
        }
        own
    }
}
