//! The process's DDS participant and ROS 2 context: the domain, loopback-only discovery and
//! DDS Security, as the ROS 2 environment asks.

use super::*;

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
    pub(super) static NODES: RefCell<Vec<std::rc::Weak<RefCell<Node>>>> = const { RefCell::new(Vec::new()) };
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
pub(super) fn matched(count: impl Fn(&Node) -> usize) -> usize {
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
    crate::node::dds_log::install_from_env();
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
