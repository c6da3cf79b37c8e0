//! Publishers and subscriptions: in-process first, DDS while a reader or writer outside the
//! process is matched, each message counted.

use super::participant::matched;
use super::*;

/// How long a publisher trusts its last look at the readers outside the process: a reader
/// that appears is served from at most this much later (asking the node costs a lock).
const OUTSIDE_CHECK: std::time::Duration = std::time::Duration::from_millis(2);

/// In-process queues keep the last this many messages per subscriber: far more than a node on
/// the host's one thread falls behind by.
const INTRA_DEPTH: usize = 1000;

/// A publisher that counts what it sends. A message goes to the subscribers in this process
/// first (see [`crate::node::intra`]) and to DDS only while a reader outside the process is matched.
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
            .set((crate::ros::node_util::coarse_now(), outside > 0));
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
        if crate::ros::node_util::coarse_now().saturating_sub(at) < OUTSIDE_CHECK {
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
        crate::node::merge::merge([local.boxed_local(), dds.boxed_local()])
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

impl Shell {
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
}

/// `pkg/msg/Type` of `M`.
fn type_name<M: RosMessage>() -> String {
    format!("{}/msg/{}", M::PACKAGE, M::NAME)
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
