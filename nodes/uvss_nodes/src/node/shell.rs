//! What every uvss node does the same way, split by job: the ROS command line and parameter
//! files (here, with the node itself), QoS profiles (`qos`), the DDS participant and its domain,
//! loopback restriction and security (`participant`), parameters that change at run time
//! (`params`), publishers and subscriptions with their counting (`pubsub`), `/diagnostics`
//! (`diagnostics`), logging to the console and `/rosout` (`log`), and when a parameter service's
//! reply may be written (`reply_gate`).

mod diagnostics;
mod log;
mod params;
mod participant;
mod pubsub;
mod qos;
pub mod reply_gate;

pub use diagnostics::{Diagnostics, DIAGNOSTICS_PERIOD};
pub use params::LiveParams;
use params::{from_parameter, to_parameter};
use participant::NODES;
pub use participant::{
    context, domain_id, localhost_only, new_context, release_context, security_keystore,
};
pub use pubsub::{cdr_bytes, Counted, Sub, SubStream};
pub use qos::{best_effort_qos, internal_qos, reader_qos, reliable_qos, READER_DEPTH};

use std::cell::{Cell, RefCell};
use std::net::Ipv4Addr;
use std::rc::Rc;
use std::sync::{Arc, Mutex};

use anyhow::{anyhow, bail, Context as _, Result};
use futures::{Stream, StreamExt};
use ros2_client::{
    qos::{Durability, History, Reliability, WhenFull},
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher,
    QosProfile, Subscription,
};
use rustdds::DomainParticipantBuilder;
use uvss_core::param_file::{ParamFile, SuiteParams};
use uvss_msgs::RosMessage;

use crate::node::intra::{self, Queue, QueueStream, TopicHandle};
use crate::ros::names::Resolver;
use crate::ros::ros_args::{self, RosArgs};

/// The namespace of the suite when the command line names none.
pub const DEFAULT_NAMESPACE: &str = "/uuv";

/// A running node with its resolved configuration.
pub struct Shell {
    /// The ROS 2 node; shared with its publishers and subscriptions, which ask it for their
    /// matched DDS endpoints.
    pub node: Rc<RefCell<Node>>,
    /// The node's ROS 2 context (its DDS participant), for raw readers and writers.
    pub context: Context,
    /// The node's base name (after `-r __node:=`).
    pub name: String,
    pub resolver: Resolver,
    /// Parameter files and `-p` overrides, merged.
    pub params: ParamFile,
    pub suite: SuiteParams,
    pub ros_args: RosArgs,
    /// Recorders a publisher waits for before its first message (`--wait-recorders N`), so
    /// that a bag holds a run from its first step; only publishers whose topic matches
    /// `--wait-recorders-for REGEX` when that is given (a recorder recording a selection).
    pub recorders: usize,
    recorded: Option<regex_lite::Regex>,
    rejected: std::cell::Cell<u64>,
    /// When each kind of rejection was last warned about.
    reject_warned: std::cell::RefCell<std::collections::HashMap<String, std::time::Instant>>,
    /// Messages sent per topic, written to stderr when the node stops (`published: name=N …`)
    /// so that a launcher can check a recording against what was sent.
    published: std::cell::RefCell<Vec<(String, Rc<Cell<u64>>)>>,
}

impl Drop for Shell {
    fn drop(&mut self) {
        self.report_published();
    }
}

impl Shell {
    /// Messages published so far on each topic of this node's counted publishers.
    pub fn published_counts(&self) -> Vec<(String, u64)> {
        self.published
            .borrow()
            .iter()
            .map(|(name, n)| (name.clone(), n.get()))
            .collect()
    }

    /// Write the `published: topic=N …` line (also done when the shell is dropped).
    pub fn report_published(&self) {
        let counts: Vec<String> = self
            .published_counts()
            .iter()
            .map(|(name, n)| format!("{name}={n}"))
            .collect();
        if !counts.is_empty() {
            eprintln!("published: {}", counts.join(" "));
        }
    }
}

impl Shell {
    /// Parse the command line (`args` without the program name), read the parameters and start
    /// the node `default_name` (or its `__node` remap). Returns the program's own arguments.
    pub fn start(default_name: &str, args: Vec<String>) -> Result<(Shell, Vec<String>)> {
        Self::start_inner(default_name, args, |_, _| Ok(NodeOptions::new()))
    }

    /// Like [`Shell::start`], and declares the node's typed parameters `T` (read from the
    /// parameter files over `defaults`, checked by `validate`) on the ROS 2 parameter services:
    /// `ros2 param set` of any of them is checked the same way and, when valid, handed to the
    /// node through [`LiveParams::take_update`]; an invalid one is refused with the reason.
    pub fn start_with_params<T>(
        default_name: &str,
        args: Vec<String>,
        defaults: &T,
        validate: fn(&T, &str) -> Result<(), uvss_core::params::ParamError>,
    ) -> Result<(Shell, Vec<String>, LiveParams<T>)>
    where
        T: serde::Serialize + serde::de::DeserializeOwned + Clone + Send + 'static,
    {
        let mut typed: Option<LiveParams<T>> = None;
        let (shell, own) = Self::start_inner(default_name, args, |params, name| {
            let initial: T = params.typed(name, "", defaults)?;
            validate(&initial, name)?;
            let current = Arc::new(Mutex::new(initial.clone()));
            let update = Arc::new(Mutex::new(None));
            let mut options = NodeOptions::new();
            let tree = serde_yaml::to_value(&initial).map_err(|e| anyhow!("{name}: {e}"))?;
            for (key, value) in uvss_core::param_file::flatten_value(&tree) {
                if let Some(p) = to_parameter(&value) {
                    options = options.declare_parameter(&key, p);
                }
            }
            let node_name = name.to_string();
            let check = {
                let current = Arc::clone(&current);
                let node_name = node_name.clone();
                move |key: &str, value: &ParameterValue| -> Result<T, String> {
                    let base = current
                        .lock()
                        .map_err(|_| "parameter state poisoned".to_string())?
                        .clone();
                    let candidate =
                        uvss_core::param_file::with_value(&base, key, from_parameter(value))
                            .map_err(|e| format!("{node_name}.{e}"))?;
                    validate(&candidate, &node_name).map_err(|e| e.to_string())?;
                    Ok(candidate)
                }
            };
            let check2 = check.clone();
            let (current2, update2) = (Arc::clone(&current), Arc::clone(&update));
            let pending = Arc::new(std::sync::atomic::AtomicBool::new(false));
            let pending2 = Arc::clone(&pending);
            options = options
                .parameter_validator(Box::new(move |k, v| check(k, v).map(|_| ())))
                .parameter_set_action(Box::new(move |k, v| {
                    let new = check2(k, v)?;
                    if let Ok(mut c) = current2.lock() {
                        // ros2-client sets declared parameters to their values as the node
                        // starts: that is no change, and must not restart a controller.
                        if serde_yaml::to_value(&*c).ok() == serde_yaml::to_value(&new).ok() {
                            return Ok(());
                        }
                        *c = new.clone();
                    }
                    if let Ok(mut u) = update2.lock() {
                        *u = Some(new);
                        pending2.store(true, std::sync::atomic::Ordering::Release);
                    }
                    Ok(())
                }));
            typed = Some(LiveParams {
                initial,
                update,
                pending,
            });
            Ok(options)
        })?;
        let live = typed.ok_or_else(|| anyhow!("parameters were not read"))?;
        Ok((shell, own, live))
    }

    fn start_inner(
        default_name: &str,
        args: Vec<String>,
        options: impl FnOnce(&ParamFile, &str) -> Result<NodeOptions>,
    ) -> Result<(Shell, Vec<String>)> {
        let (mut own, ros) = ros_args::parse(&args)?;
        let recorders = crate::ros::node_util::count_flag(&own, "--wait-recorders")?;
        let recorded = crate::ros::node_util::flag_value(&own, "--wait-recorders-for")
            .map(|re| {
                regex_lite::Regex::new(re).map_err(|e| {
                    anyhow!("--wait-recorders-for {re}: not a regular expression: {e}")
                })
            })
            .transpose()?;
        for flag in ["--wait-recorders", "--wait-recorders-for"] {
            if let Some(i) = own.iter().position(|a| a == flag) {
                own.drain(i..(i + 2).min(own.len()));
            }
        }
        let name = ros
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let namespace = ros
            .namespace
            .clone()
            .unwrap_or_else(|| DEFAULT_NAMESPACE.to_string());
        let mut params = ParamFile::parse("the command line", "{}")?;
        for file in &ros.params_files {
            let text = std::fs::read_to_string(file)
                .with_context(|| format!("cannot read --params-file {file}"))?;
            params.merge(ParamFile::parse(file, &text)?);
        }
        for p in &ros.params {
            params.set(&name, &p.name, &p.value)?;
        }
        let suite = params.suite(&name)?;
        let resolver = Resolver::new(&namespace, &name, ros.remaps.clone());
        let node_name = NodeName::new(resolver.namespace(), &name)
            .map_err(|e| anyhow!("node name `{namespace}/{name}`: {e:?}"))?;
        let node_options = options(&params, &name)?
            .enable_rosout(true)
            .parameter_reply_gate(Arc::new(reply_gate::until_client_listens));
        // Before the participant exists: its DDS threads, started from this thread, inherit the
        // realtime priority. A process's samples to and from other processes go through them:
        // at normal priority the split layout missed 79.6 % of its steps, 0.6 % with them at it.
        let refused = (suite.run_mode == uvss_core::param_file::RunMode::Realtime)
            .then(|| crate::node::priority::make_this_thread_realtime(suite.thread_priority).err())
            .flatten();
        let context = context()?;
        let node = context
            .new_node(node_name, node_options)
            .map_err(|e| anyhow!("cannot create node {name}: {e:?}"))?;
        let node = Rc::new(RefCell::new(node));
        NODES.with(|n| n.borrow_mut().push(Rc::downgrade(&node)));
        let shell = Shell {
            node,
            context,
            name,
            resolver,
            params,
            suite,
            ros_args: ros,
            recorders,
            recorded,
            published: Default::default(),
            rejected: std::cell::Cell::new(0),
            reject_warned: Default::default(),
        };
        if let Some(e) = refused {
            shell.warn(&e);
        }
        Ok((shell, own))
    }

    /// Run the node's spinner (graph, `/rosout`, parameter services) on the current runtime.
    pub fn spawn_spinner(&mut self) -> Result<()> {
        let spinner = self
            .node
            .borrow_mut()
            .spinner()
            .map_err(|e| anyhow!("cannot start the spinner: {e:?}"))?;
        tokio::spawn(async move {
            if let Err(e) = spinner.spin().await {
                eprintln!("spinner stopped: {e:?}");
            }
        });
        Ok(())
    }
}

/// Resolves when this node is to stop: SIGINT or SIGTERM, or its container's shutdown.
pub async fn shutdown_signal() {
    crate::node::stop::stopped(crate::node::stop::Stage::Nodes).await
}
