//! What every uvss node does the same way: the ROS command line, parameter files, the DDS
//! participant (domain, loopback-only), names and remaps, QoS, logging to `/rosout`, signals.

use std::net::Ipv4Addr;

use anyhow::{anyhow, Context as _, Result};
use ros2_client::{
    qos::{Durability, History, Reliability, WhenFull},
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};
use rustdds::DomainParticipantBuilder;
use uvss_core::param_file::{ParamFile, SuiteParams};
use uvss_msgs::RosMessage;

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

/// A ROS 2 context on a fresh participant, restricted to 127.0.0.1 when the environment says so.
pub fn context() -> Result<Context> {
    let mut builder = DomainParticipantBuilder::new(domain_id()?);
    if localhost_only() {
        builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]);
    }
    let participant = builder
        .build()
        .context("cannot create the DDS participant")?;
    Context::from_domain_participant(participant).context("cannot create the ROS 2 context")
}

/// A running node with its resolved configuration.
pub struct Shell {
    pub node: Node,
    /// The node's base name (after `-r __node:=`).
    pub name: String,
    pub resolver: Resolver,
    /// Parameter files and `-p` overrides, merged.
    pub params: ParamFile,
    pub suite: SuiteParams,
    pub ros_args: RosArgs,
}

impl Shell {
    /// Parse the command line (`args` without the program name), read the parameters and start
    /// the node `default_name` (or its `__node` remap). Returns the program's own arguments.
    pub fn start(default_name: &str, args: Vec<String>) -> Result<(Shell, Vec<String>)> {
        let (own, ros) = ros_args::parse(&args)?;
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
        let node = context()?
            .new_node(node_name, NodeOptions::new().enable_rosout(true))
            .map_err(|e| anyhow!("cannot create node {name}: {e:?}"))?;
        Ok((
            Shell {
                node,
                name,
                resolver,
                params,
                suite,
                ros_args: ros,
            },
            own,
        ))
    }

    fn topic<M: RosMessage>(&self, name: &str, qos: &QosProfile) -> Result<rustdds::Topic> {
        let resolved = self.resolver.resolve(name);
        let ros_name =
            Name::parse(&resolved).map_err(|e| anyhow!("topic name `{resolved}`: {e:?}"))?;
        self.node
            .create_topic(&ros_name, MessageTypeName::new(M::PACKAGE, M::NAME), qos)
            .map_err(|e| anyhow!("topic {resolved}: {e:?}"))
    }

    /// A reliable publisher on `name` (resolved and remapped).
    pub fn publisher<M: RosMessage>(&mut self, name: &str) -> Result<Publisher<M>> {
        self.publisher_with(name, reliable_qos())
    }

    /// A publisher with its own QoS.
    pub fn publisher_with<M: RosMessage>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<Publisher<M>> {
        let topic = self.topic::<M>(name, &qos)?;
        self.node
            .create_publisher(&topic, Some(qos))
            .map_err(|e| anyhow!("publisher on {name}: {e:?}"))
    }

    /// A reliable subscription on `name`.
    pub fn subscription<M: RosMessage>(&mut self, name: &str) -> Result<Subscription<M>> {
        self.subscription_with(name, reliable_qos())
    }

    /// A subscription with its own QoS (e.g. [`best_effort_qos`] for `/clock`).
    pub fn subscription_with<M: RosMessage>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>> {
        let topic = self.topic::<M>(name, &qos)?;
        self.node
            .create_subscription(&topic, Some(qos))
            .map_err(|e| anyhow!("subscription on {name}: {e:?}"))
    }

    /// Run the node's spinner (graph, `/rosout`, parameter services) on the current runtime.
    pub fn spawn_spinner(&mut self) -> Result<()> {
        let spinner = self
            .node
            .spinner()
            .map_err(|e| anyhow!("cannot start the spinner: {e:?}"))?;
        tokio::spawn(async move {
            if let Err(e) = spinner.spin().await {
                eprintln!("spinner stopped: {e:?}");
            }
        });
        Ok(())
    }

    /// Wait until `publisher` has at least `readers` matched readers: the first sample of a
    /// volatile topic reaches only readers matched when it is written. Polls the match count.
    pub async fn wait_for_readers<M: serde::Serialize>(
        &self,
        publisher: &Publisher<M>,
        readers: usize,
    ) {
        while publisher.get_subscription_count(&self.node) < readers {
            tokio::time::sleep(std::time::Duration::from_millis(5)).await;
        }
    }

    pub fn info(&self, msg: &str) {
        eprintln!("[INFO] [{}]: {msg}", self.name);
        ros2_client::rosout!(self.node, ros2_client::ros2::LogLevel::Info, "{msg}");
    }

    pub fn warn(&self, msg: &str) {
        eprintln!("[WARN] [{}]: {msg}", self.name);
        ros2_client::rosout!(self.node, ros2_client::ros2::LogLevel::Warn, "{msg}");
    }

    pub fn error(&self, msg: &str) {
        eprintln!("[ERROR] [{}]: {msg}", self.name);
        ros2_client::rosout!(self.node, ros2_client::ros2::LogLevel::Error, "{msg}");
    }
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term => {}
    }
}

/// Run `main` on a single-threaded runtime and turn an error into exit code 2 with a message.
pub fn run_node(main: impl std::future::Future<Output = Result<()>>) -> std::process::ExitCode {
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    match runtime.block_on(main) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
