//! What every uvss node does the same way: the ROS command line, parameter files, the DDS
//! participant (domain, loopback-only), names and remaps, QoS, logging to `/rosout`, signals.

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

use crate::intra::{self, Queue, QueueStream, TopicHandle};
use crate::names::Resolver;
use crate::ros_args::{self, RosArgs};

/// The namespace of the suite when the command line names none.
pub const DEFAULT_NAMESPACE: &str = "/uuv";

/// What `ros2 topic pub` and `ros2 topic echo` use: reliable, volatile, keep-last 10.
pub fn reliable_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// What a node's reliable subscriptions request: reliable and volatile, matching every ROS 2
/// publisher that `ros2 topic pub` or a driver makes, and a history deep enough that a burst
/// (a flood of bad commands, a backlog after a stall) is taken whole, each message checked and
/// counted, instead of overwritten unseen in the reader's keep-last 10.
pub fn reader_qos() -> QosProfile {
    reliable_qos().history(History::KeepLast {
        depth: READER_DEPTH,
    })
}

/// Messages a node's reliable reader keeps until taken.
pub const READER_DEPTH: usize = 5000;

/// The QoS of the suite's internal per-step topics (acceleration, thruster telemetry, control
/// signals, thruster commands): best-effort, keep-last 10. On loopback nothing is lost but to
/// overload, and lockstep covers a loss with its timeout; reliability would double the packets
/// per step (data plus acknowledgements) on the suite's critical path.
pub fn internal_qos() -> QosProfile {
    best_effort_qos()
}

/// Best-effort keep-last 10: a reader with it matches best-effort and reliable writers alike
/// (simulators and `ros2 bag play` publish `/clock` either way).
pub fn best_effort_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .history(History::KeepLast { depth: 10 })
}

/// The DDS domain from `ROS_DOMAIN_ID` (0 when unset), refusing what ROS 2 refuses.
pub fn domain_id() -> Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => match v.trim().parse::<u16>() {
            Ok(d) if d <= 232 => Ok(d),
            _ => Err(anyhow!(
                "ROS_DOMAIN_ID={v}: must be an integer from 0 to 232"
            )),
        },
    }
}

/// True when the ROS environment asks for loopback-only discovery: `ROS_LOCALHOST_ONLY=1`
/// (Humble) or `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (Jazzy).
pub fn localhost_only() -> bool {
    std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v.trim() == "1")
        || std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .is_ok_and(|v| v.trim().eq_ignore_ascii_case("LOCALHOST"))
}

/// The DDS Security keystore, as ROS 2 spells it: `ROS_SECURITY_ENABLE=true` and
/// `ROS_SECURITY_KEYSTORE=DIR` (a directory made by `launch-scripts/make-keystore.sh`:
/// identity_ca.cert.pem, permissions_ca.cert.pem, cert.pem, key.pem, governance.p7s,
/// permissions.p7s; key.pem unencrypted as in SROS2). `None` when security is off.
pub fn security_keystore() -> Result<Option<std::path::PathBuf>> {
    let enabled =
        std::env::var("ROS_SECURITY_ENABLE").is_ok_and(|v| v.trim().eq_ignore_ascii_case("true"));
    if !enabled {
        return Ok(None);
    }
    let dir = std::env::var("ROS_SECURITY_KEYSTORE")
        .map_err(|_| anyhow!("ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is not set"))?;
    let dir = std::path::PathBuf::from(dir);
    for f in [
        "identity_ca.cert.pem",
        "permissions_ca.cert.pem",
        "cert.pem",
        "key.pem",
        "governance.p7s",
        "permissions.p7s",
    ] {
        if !dir.join(f).exists() {
            bail!(
                "ROS_SECURITY_KEYSTORE={}: no {f} (make one with launch-scripts/make-keystore.sh)",
                dir.display()
            );
        }
    }
    Ok(Some(dir))
}

#[cfg(feature = "security")]
fn secure(
    builder: DomainParticipantBuilder,
    dir: &std::path::Path,
) -> Result<DomainParticipantBuilder> {
    let password = std::fs::read_to_string(dir.join("password")).unwrap_or_default();
    Ok(builder.builtin_security(
        rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(
            dir,
            password.trim().to_string(),
        ),
    ))
}

#[cfg(not(feature = "security"))]
fn secure(_: DomainParticipantBuilder, _: &std::path::Path) -> Result<DomainParticipantBuilder> {
    // Fail closed, as ROS 2's Enforce strategy does.
    bail!("ROS_SECURITY_ENABLE=true, but this build has no DDS Security: build with `--features security`")
}

thread_local! {
    /// The process's ROS 2 context per DDS domain: one participant for every node its host
    /// runs (a container's nodes share it, as rclcpp's do).
    static CONTEXTS: RefCell<std::collections::HashMap<u16, Context>> = RefCell::default();
    /// The nodes on that context. ros2-client gives each node's spinner a share of the
    /// participant's match events, not the events of its own endpoints, so a publisher's matched
    /// readers are the sum over all the nodes.
    static NODES: RefCell<Vec<std::rc::Weak<RefCell<Node>>>> = const { RefCell::new(Vec::new()) };
}

/// The process's ROS 2 context on `ROS_DOMAIN_ID` (see [`new_context`]), made at the first
/// call on this thread for that domain.
pub fn context() -> Result<Context> {
    let domain = domain_id()?;
    if let Some(c) = CONTEXTS.with(|c| c.borrow().get(&domain).cloned()) {
        return Ok(c);
    }
    let c = new_context()?;
    CONTEXTS.with(|slot| slot.borrow_mut().insert(domain, c.clone()));
    Ok(c)
}

/// Let go of this thread's context on `ROS_DOMAIN_ID`: the next [`context`] makes a fresh
/// participant, and this one closes with its last user. RustDDS keeps one sample cache per
/// topic and participant, so a reader made later on the same participant was handed what an
/// earlier one had received: a second launch in one process saw the first's last odometry (sim
/// time 3 s) at once, and fired its 3 s fault at the start.
pub fn release_context() {
    if let Ok(domain) = domain_id() {
        CONTEXTS.with(|c| c.borrow_mut().remove(&domain));
    }
}

/// Matched DDS endpoints of one endpoint over every node of this process's context, `count`
/// asking one node.
fn matched(count: impl Fn(&Node) -> usize) -> usize {
    NODES.with(|nodes| {
        let mut nodes = nodes.borrow_mut();
        nodes.retain(|n| n.strong_count() > 0);
        nodes
            .iter()
            .filter_map(std::rc::Weak::upgrade)
            .map(|n| count(&n.borrow()))
            .sum()
    })
}

/// A ROS 2 context on a fresh participant, restricted to 127.0.0.1 when the environment says so,
/// with DDS Security when it is enabled.
pub fn new_context() -> Result<Context> {
    // RustDDS's event loops must survive a stop and continue of this process.
    let _ = uvss_poll_retry::linked();
    crate::dds_log::install_from_env();
    let mut builder = DomainParticipantBuilder::new(domain_id()?);
    if localhost_only() {
        builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]);
    }
    if let Some(dir) = security_keystore()? {
        builder = secure(builder, &dir)?;
    }
    let participant = builder
        .build()
        .context("cannot create the DDS participant")?;
    Context::from_domain_participant(participant).context("cannot create the ROS 2 context")
}

/// Typed parameters that the parameter services may change at run time.
pub struct LiveParams<T> {
    /// The values the node started with.
    pub initial: T,
    update: Arc<Mutex<Option<T>>>,
    /// Set with `update`: whether there is one to take.
    pending: Arc<std::sync::atomic::AtomicBool>,
}

impl<T> LiveParams<T> {
    /// A validated change accepted since the last call, if any.
    pub fn take_update(&self) -> Option<T> {
        // Asked every turn of a node's loop; a change is rare.
        if !self.pending.load(std::sync::atomic::Ordering::Relaxed)
            || !self
                .pending
                .swap(false, std::sync::atomic::Ordering::Acquire)
        {
            return None;
        }
        self.update.lock().ok().and_then(|mut u| u.take())
    }
}

fn to_parameter(v: &serde_yaml::Value) -> Option<ParameterValue> {
    use serde_yaml::Value as V;
    Some(match v {
        V::Bool(b) => ParameterValue::Boolean(*b),
        V::Number(n) if n.is_i64() || n.is_u64() => ParameterValue::Integer(n.as_i64()?),
        V::Number(n) => ParameterValue::Double(n.as_f64()?),
        V::String(s) => ParameterValue::String(s.clone()),
        V::Sequence(items) if items.iter().all(|i| i.is_number()) && !items.is_empty() => {
            ParameterValue::DoubleArray(items.iter().filter_map(|i| i.as_f64()).collect())
        }
        V::Sequence(items) => ParameterValue::StringArray(
            items
                .iter()
                .filter_map(|i| i.as_str().map(String::from))
                .collect(),
        ),
        _ => return None,
    })
}

fn from_parameter(v: &ParameterValue) -> serde_yaml::Value {
    use serde_yaml::Value as V;
    match v {
        ParameterValue::Boolean(b) => V::Bool(*b),
        ParameterValue::Integer(i) => V::Number((*i).into()),
        ParameterValue::Double(d) => V::Number((*d).into()),
        ParameterValue::String(s) => V::String(s.clone()),
        ParameterValue::DoubleArray(a) => {
            V::Sequence(a.iter().map(|d| V::Number((*d).into())).collect())
        }
        ParameterValue::IntegerArray(a) => {
            V::Sequence(a.iter().map(|i| V::Number((*i).into())).collect())
        }
        ParameterValue::BooleanArray(a) => V::Sequence(a.iter().map(|b| V::Bool(*b)).collect()),
        ParameterValue::StringArray(a) => {
            V::Sequence(a.iter().map(|s| V::String(s.clone())).collect())
        }
        ParameterValue::ByteArray(_) | ParameterValue::NotSet => V::Null,
    }
}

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

/// How long a publisher trusts its last look at the readers outside the process: a reader
/// that appears is served from at most this much later (asking the node costs a lock).
const OUTSIDE_CHECK: std::time::Duration = std::time::Duration::from_millis(2);

/// In-process queues keep the last this many messages per subscriber: far more than a node on
/// the host's one thread falls behind by.
const INTRA_DEPTH: usize = 1000;

/// A publisher that counts what it sends. A message goes to the subscribers in this process
/// first (see [`crate::intra`]) and to DDS only while a reader outside the process is matched.
pub struct Counted<M: serde::Serialize> {
    /// The resolved topic name.
    pub name: String,
    inner: Publisher<M>,
    count: Rc<Cell<u64>>,
    topic: TopicHandle<M>,
    context: Context,
    /// When the readers outside were last counted (coarse clock), and whether there were any.
    outside: Cell<(std::time::Duration, bool)>,
}

/// The CDR bytes of `m` as a DDS sample carries them: the little-endian encapsulation header,
/// then the body.
pub fn cdr_bytes<M: serde::Serialize>(m: &M) -> Option<Vec<u8>> {
    // One buffer, sized for the suite's messages at once (growing it was a few % of a recording
    // container's time); CDR aligns relative to the body, which the serializer counts itself.
    let mut out = Vec::with_capacity(4 + 2 * std::mem::size_of::<M>());
    out.extend_from_slice(&[0, 1, 0, 0]);
    cdr_encoding::to_writer::<M, byteorder::LittleEndian, _>(&mut out, m).ok()?;
    Some(out)
}

impl<M: RosMessage + Clone + 'static> Counted<M> {
    /// Publish `m`: to this process's subscribers, and over DDS when someone outside listens;
    /// false if DDS refused it.
    pub async fn publish(&self, m: M) -> bool {
        self.topic.deliver(&m, cdr_bytes);
        let sent = !self.outside_listens() || self.inner.async_publish(m).await.is_ok();
        if sent {
            self.count.set(self.count.get() + 1);
        }
        sent
    }

    /// Matched DDS readers outside this process.
    pub fn outside_readers(&self) -> usize {
        let matched = matched(|n| self.inner.get_subscription_count(n));
        let mut outside = matched.saturating_sub(self.topic.local_dds_readers());
        if outside == 0 && self.outside.get().1 {
            // ros2-client keeps the matches per node, filled by whichever node's spinner took
            // the participant's match event, so a node that ended (a plant done with its run)
            // took its share with it: the last tuning state of a run never reached the
            // launcher. A drop to none is checked in the discovery data.
            outside = self.discovered_outside_readers();
        }
        self.outside
            .set((crate::node_util::coarse_now(), outside > 0));
        outside
    }

    /// Readers of this topic and type in other participants, from the discovery data (RustDDS
    /// matches a reader by topic and type name; a reader of another type on the name is not
    /// one).
    fn discovered_outside_readers(&self) -> usize {
        let dds_name = format!("rt{}", self.name);
        let dds_type = format!("{}::msg::dds_::{}_", M::PACKAGE, M::NAME);
        let participant = self.context.domain_participant();
        let own = rustdds::RTPSEntity::guid(&participant).prefix;
        participant.count_discovered_readers(&dds_name, |r| {
            *r.subscription_topic_data.type_name() == dds_type
                && r.reader_proxy.remote_reader_guid.prefix != own
        })
    }

    fn outside_listens(&self) -> bool {
        let (at, any) = self.outside.get();
        // Asked on every publish: the coarse clock costs a few ns where `Instant::now` costs
        // tens, which were the largest single cost of a composed lockstep step (`perf record`).
        if crate::node_util::coarse_now().saturating_sub(at) < OUTSIDE_CHECK {
            any
        } else {
            self.outside_readers() > 0
        }
    }

    /// Readers of this topic: subscribers in this process and matched readers outside it.
    pub fn readers(&self) -> usize {
        self.topic.local_subscribers() + self.outside_readers()
    }
}

impl<M: serde::Serialize> Drop for Counted<M> {
    fn drop(&mut self) {
        self.topic.remove_publisher();
    }
}

impl<M: 'static> Drop for Sub<M> {
    fn drop(&mut self) {
        self.topic.remove_dds_reader();
    }
}

/// A subscription: messages published in this process arrive through its in-process queue,
/// messages from outside through DDS (a DDS sample of a writer in this process is dropped: its
/// clone came in-process).
pub struct Sub<M: 'static> {
    inner: Subscription<M>,
    local: Rc<Queue<M>>,
    topic: TopicHandle<M>,
    seen: intra::Dedup,
}

impl<M: 'static + serde::de::DeserializeOwned> Sub<M> {
    /// Every message, in-process and from DDS, as ros2-client's stream gives them (the
    /// message info left out).
    pub fn async_stream(
        &self,
    ) -> impl futures::stream::FusedStream<Item = ros2_client::ReadResult<(M, ())>> + '_ {
        let dds = self.inner.async_stream().filter_map(|r| {
            futures::future::ready(match r {
                Ok((_, info)) if intra::is_own_writer(&info.publisher_gid()) => None,
                Ok((_, info))
                    if !self
                        .seen
                        .fresh(info.publisher_gid(), info.sequence_number()) =>
                {
                    None
                }
                Ok((m, _)) => Some(Ok((m, ()))),
                Err(e) => Some(Err(e)),
            })
        });
        // Each side polled only when it was woken: polling RustDDS's reader takes its cache
        // lock and the time of day, a cost every in-process message would pay otherwise.
        let local = QueueStream(Rc::clone(&self.local)).map(|m| Ok((m, ())));
        crate::merge::merge([local.boxed_local(), dds.boxed_local()])
    }

    /// Publishers of this topic: in this process, and matched DDS writers outside it.
    pub fn publishers(&self) -> usize {
        let matched = matched(|n| self.inner.get_publisher_count(n));
        self.topic.local_publishers() + matched.saturating_sub(self.topic.local_dds_writers())
    }

    /// In-process messages pushed out unread by newer ones.
    pub fn overwritten(&self) -> u64 {
        self.local.overwritten()
    }
}

/// The stream type of [`Sub::async_stream`], for nodes that keep several.
pub type SubStream<'a, M> =
    std::pin::Pin<Box<dyn Stream<Item = ros2_client::ReadResult<(M, ())>> + 'a>>;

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
        let recorders = crate::node_util::count_flag(&own, "--wait-recorders")?;
        let recorded = crate::node_util::flag_value(&own, "--wait-recorders-for")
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
        let node_options = options(&params, &name)?.enable_rosout(true);
        // Before the participant exists: its DDS threads, started from this thread, inherit the
        // realtime priority. A process's samples to and from other processes go through them:
        // at normal priority the split layout missed 79.6 % of its steps, 0.6 % with them at it.
        let refused = (suite.run_mode == uvss_core::param_file::RunMode::Realtime)
            .then(|| crate::priority::make_this_thread_realtime(suite.thread_priority).err())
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

    fn topic<M: RosMessage>(&self, name: &str, qos: &QosProfile) -> Result<rustdds::Topic> {
        let resolved = self.resolver.resolve(name);
        let ros_name =
            Name::parse(&resolved).map_err(|e| anyhow!("topic name `{resolved}`: {e:?}"))?;
        self.node
            .borrow()
            .create_topic(&ros_name, MessageTypeName::new(M::PACKAGE, M::NAME), qos)
            .map_err(|e| anyhow!("topic {resolved}: {e:?}"))
    }

    /// A reliable publisher on `name` (resolved and remapped).
    pub fn publisher<M: RosMessage + Clone + 'static>(&mut self, name: &str) -> Result<Counted<M>> {
        self.publisher_with(name, reliable_qos())
    }

    /// A publisher with its own QoS.
    pub fn publisher_with<M: RosMessage + Clone + 'static>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<Counted<M>> {
        let topic = self.topic::<M>(name, &qos)?;
        let inner = self
            .node
            .borrow_mut()
            .create_publisher(&topic, Some(qos))
            .map_err(|e| anyhow!("publisher on {name}: {e:?}"))?;
        let count = Rc::new(Cell::new(0));
        let name = self.resolver.resolve(name);
        let handle = TopicHandle::<M>::open(&name, &type_name::<M>())?;
        handle.add_publisher(inner.gid());
        // Its samples reach this process's readers in-process (`Counted::publish`): DDS need
        // not send them to this participant's own readers, which drop such copies.
        rustdds::in_process::deliver_in_process(inner.guid());
        self.published
            .borrow_mut()
            .push((name.clone(), Rc::clone(&count)));
        Ok(Counted {
            name,
            inner,
            count,
            topic: handle,
            context: self.context.clone(),
            // Counted at the first publish.
            // Zero: due at once.
            outside: Cell::new((std::time::Duration::ZERO, false)),
        })
    }

    /// A reliable subscription on `name`.
    pub fn subscription<M: RosMessage + 'static>(&mut self, name: &str) -> Result<Sub<M>> {
        self.subscription_with(name, reader_qos())
    }

    /// A subscription with its own QoS (e.g. [`best_effort_qos`] for `/clock`).
    pub fn subscription_with<M: RosMessage + 'static>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<Sub<M>> {
        let topic = self.topic::<M>(name, &qos)?;
        let inner = self
            .node
            .borrow_mut()
            .create_subscription(&topic, Some(qos))
            .map_err(|e| anyhow!("subscription on {name}: {e:?}"))?;
        let handle = TopicHandle::<M>::open(&self.resolver.resolve(name), &type_name::<M>())?;
        handle.add_dds_reader();
        Ok(Sub {
            inner,
            local: handle.subscribe(INTRA_DEPTH),
            topic: handle,
            seen: intra::Dedup::default(),
        })
    }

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

    /// The recorders that record `publisher`'s topic.
    pub fn recorders_of<M: RosMessage + Clone + 'static>(&self, publisher: &Counted<M>) -> usize {
        match &self.recorded {
            Some(re) if !re.is_match(&publisher.name) => 0,
            _ => self.recorders,
        }
    }

    /// True once `publisher` has `readers` matched readers plus the recorders of its topic.
    pub fn has_readers<M: RosMessage + Clone + 'static>(
        &self,
        publisher: &Counted<M>,
        readers: usize,
    ) -> bool {
        publisher.readers() >= readers + self.recorders_of(publisher)
    }

    /// Wait until `publisher` has at least `readers` matched readers, plus the recorders of its
    /// topic: the first sample of a volatile topic reaches only readers matched when it is
    /// written. Polls the match count.
    pub async fn wait_for_readers<M: RosMessage + Clone + 'static>(
        &self,
        publisher: &Counted<M>,
        readers: usize,
    ) {
        // Until stopped too: a recorder that failed in the same container never listens, and
        // its container, stopping its other nodes, waited for this one for good.
        let mut stop = std::pin::pin!(shutdown_signal());
        while !self.has_readers(publisher, readers) {
            tokio::select! {
                _ = &mut stop => return,
                _ = tokio::time::sleep(std::time::Duration::from_millis(5)) => {}
            }
        }
    }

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
        crate::dds_log::console("INFO", &self.name, msg);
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
        crate::dds_log::console("WARN", &self.name, msg);
        ros2_client::rosout!(
            *self.node.borrow(),
            ros2_client::ros2::LogLevel::Warn,
            "{msg}"
        );
    }

    pub fn error(&self, msg: &str) {
        crate::dds_log::console("ERROR", &self.name, msg);
        ros2_client::rosout!(
            *self.node.borrow(),
            ros2_client::ros2::LogLevel::Error,
            "{msg}"
        );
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

/// `pkg/msg/Type` of `M`.
fn type_name<M: RosMessage>() -> String {
    format!("{}/msg/{}", M::PACKAGE, M::NAME)
}

/// Resolves when this node is to stop: SIGINT or SIGTERM, or its container's shutdown.
pub async fn shutdown_signal() {
    crate::host::stopped(crate::host::Stage::Nodes).await
}

#[cfg(test)]
mod tests {
    #[test]
    fn cdr_bytes_align_the_body_after_its_header() {
        #[derive(serde::Serialize)]
        struct Unaligned {
            frame: String,
            value: f64,
        }
        let m = Unaligned {
            frame: "ab".into(),
            value: 1.5,
        };
        let body = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&m).unwrap();
        let bytes = super::cdr_bytes(&m).unwrap();
        assert_eq!(bytes[..4], [0, 1, 0, 0]);
        assert_eq!(
            bytes[4..],
            body[..],
            "f64 at 8 of the body, 12 of the sample"
        );
    }
}
