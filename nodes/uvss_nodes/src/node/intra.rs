//! In-process delivery: the process's topic bus. A message published by a node reaches the
//! subscribers of its topic in the same process as a clone, in publish order, without DDS;
//! it goes to DDS as well only while a reader outside the process is matched (rclcpp's
//! intra-process rule, see [`crate::node::shell::Counted::publish`]).
//!
//! The bus belongs to the thread: a host runs all its nodes on one single-threaded runtime, so
//! delivery order is the order of the publish calls and lockstep stays deterministic.
//! Samples that come in over DDS from a writer of this process are dropped by the subscriber,
//! since their clone was delivered already.

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::collections::{HashMap, HashSet, VecDeque};
use std::pin::Pin;
use std::rc::{Rc, Weak};
use std::task::{Context, Poll, Waker};

use anyhow::{bail, Result};
use ros2_client::Gid;

/// A message as its CDR bytes (4-byte encapsulation header included), with the wall time at
/// which it was published, ns since the Unix epoch.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawSample {
    pub cdr: Vec<u8>,
    pub published_ns: u64,
}

/// A subscriber's queue: keep-last `depth`, as the DDS reader beside it.
pub struct Queue<M> {
    items: RefCell<VecDeque<M>>,
    depth: usize,
    waker: RefCell<Option<Waker>>,
    /// Messages pushed out unread by newer ones (keep-last overflow).
    overwritten: Cell<u64>,
}

impl<M> Queue<M> {
    fn new(depth: usize) -> Rc<Self> {
        Rc::new(Self {
            items: RefCell::new(VecDeque::new()),
            depth: depth.max(1),
            waker: RefCell::new(None),
            overwritten: Cell::new(0),
        })
    }

    fn push(&self, m: M) {
        let mut items = self.items.borrow_mut();
        if items.len() >= self.depth {
            items.pop_front();
            self.overwritten.set(self.overwritten.get() + 1);
        }
        items.push_back(m);
        drop(items);
        // Kept, not taken: the reader's next wait would otherwise clone it anew each message.
        if let Some(w) = self.waker.borrow().as_ref() {
            w.wake_by_ref();
        }
    }

    /// Take everything queued, oldest first.
    pub fn drain(&self) -> Vec<M> {
        self.items.borrow_mut().drain(..).collect()
    }

    /// Messages pushed out unread by newer ones.
    pub fn overwritten(&self) -> u64 {
        self.overwritten.get()
    }
}

/// The queue as a stream that never ends.
pub struct QueueStream<M>(pub Rc<Queue<M>>);

impl<M> futures::Stream for QueueStream<M> {
    type Item = M;

    fn poll_next(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<M>> {
        if let Some(m) = self.0.items.borrow_mut().pop_front() {
            return Poll::Ready(Some(m));
        }
        let mut waker = self.0.waker.borrow_mut();
        if !waker.as_ref().is_some_and(|w| w.will_wake(cx.waker())) {
            *waker = Some(cx.waker().clone());
        }
        Poll::Pending
    }
}

/// The typed subscribers of one topic.
type Subscribers<M> = RefCell<Vec<Weak<Queue<M>>>>;

/// One topic of the bus.
struct Slot {
    type_name: String,
    /// `Rc<Subscribers<M>>` for the topic's message type `M`.
    typed: Rc<dyn Any>,
    /// Subscribers of the serialized message (the recorder), with its CDR bytes.
    raw: Rc<RefCell<Vec<Weak<Queue<RawSample>>>>>,
    /// DDS readers and writers of this process on the topic: they match the process's own
    /// writers and readers, which must not count as listeners outside.
    dds_readers: Rc<Cell<usize>>,
    dds_writers: Rc<Cell<usize>>,
    publishers: Rc<Cell<usize>>,
}

#[derive(Default)]
struct Bus {
    slots: HashMap<String, Slot>,
    /// The DDS writers of this process's publishers, live or gone: their samples arrived
    /// intra-process.
    own_writers: HashSet<Gid>,
}

thread_local! {
    static BUS: RefCell<Bus> = RefCell::new(Bus::default());
}

/// A publisher's or subscriber's handle on its topic.
pub struct TopicHandle<M> {
    typed: Rc<Subscribers<M>>,
    raw: Rc<RefCell<Vec<Weak<Queue<RawSample>>>>>,
    dds_readers: Rc<Cell<usize>>,
    dds_writers: Rc<Cell<usize>>,
    publishers: Rc<Cell<usize>>,
}

impl<M: 'static> TopicHandle<M> {
    /// The topic `name` carrying `type_name`; an error if it was declared with another type.
    pub fn open(name: &str, type_name: &str) -> Result<Self> {
        BUS.with(|bus| {
            let mut bus = bus.borrow_mut();
            let slot = bus.slots.entry(name.to_string()).or_insert_with(|| Slot {
                type_name: type_name.to_string(),
                typed: Rc::new(Subscribers::<M>::default()),
                raw: Rc::default(),
                dds_readers: Rc::default(),
                dds_writers: Rc::default(),
                publishers: Rc::default(),
            });
            if slot.type_name != type_name {
                bail!(
                    "topic {name}: {type_name} here, but {} elsewhere in this process",
                    slot.type_name
                );
            }
            if slot.typed.is::<()>() {
                // Opened raw first (by the recorder): the first typed user gives it its type.
                slot.typed = Rc::new(Subscribers::<M>::default());
            }
            let Ok(typed) = Rc::clone(&slot.typed).downcast::<Subscribers<M>>() else {
                bail!("topic {name}: another Rust type for {type_name} in this process");
            };
            Ok(Self {
                typed,
                raw: Rc::clone(&slot.raw),
                dds_readers: Rc::clone(&slot.dds_readers),
                dds_writers: Rc::clone(&slot.dds_writers),
                publishers: Rc::clone(&slot.publishers),
            })
        })
    }

    /// A new subscriber of the typed messages, keeping the last `depth`.
    pub fn subscribe(&self, depth: usize) -> Rc<Queue<M>> {
        let q = Queue::new(depth);
        self.typed.borrow_mut().push(Rc::downgrade(&q));
        q
    }

    /// Hand `m` to every subscriber in the process; `serialize` is called once, and only when
    /// a raw subscriber listens.
    pub fn deliver(&self, m: &M, serialize: impl FnOnce(&M) -> Option<Vec<u8>>)
    where
        M: Clone,
    {
        let mut typed = self.typed.borrow_mut();
        typed.retain(|q| q.strong_count() > 0);
        for q in typed.iter().filter_map(Weak::upgrade) {
            q.push(m.clone());
        }
        drop(typed);
        let mut raw = self.raw.borrow_mut();
        raw.retain(|q| q.strong_count() > 0);
        // Usually one raw subscriber (the recorder): it takes the sample itself, not a copy.
        if let Some((last, others)) = raw.split_last() {
            if let Some(cdr) = serialize(m) {
                let sample = RawSample {
                    cdr,
                    published_ns: crate::ros::stamp::wall_ns(),
                };
                for q in others.iter().filter_map(Weak::upgrade) {
                    q.push(sample.clone());
                }
                if let Some(q) = last.upgrade() {
                    q.push(sample);
                }
            }
        }
    }

    /// Subscribers in this process, typed and raw.
    pub fn local_subscribers(&self) -> usize {
        let typed = self
            .typed
            .borrow()
            .iter()
            .filter(|q| q.strong_count() > 0)
            .count();
        typed
            + self
                .raw
                .borrow()
                .iter()
                .filter(|q| q.strong_count() > 0)
                .count()
    }

    /// DDS readers of this process on the topic.
    pub fn local_dds_readers(&self) -> usize {
        self.dds_readers.get()
    }

    /// DDS writers of this process on the topic.
    pub fn local_dds_writers(&self) -> usize {
        self.dds_writers.get()
    }

    /// Publishers in this process.
    pub fn local_publishers(&self) -> usize {
        self.publishers.get()
    }

    /// Count a publisher of this process, with its DDS writer `gid`.
    pub fn add_publisher(&self, gid: Gid) {
        self.publishers.set(self.publishers.get() + 1);
        self.dds_writers.set(self.dds_writers.get() + 1);
        BUS.with(|bus| bus.borrow_mut().own_writers.insert(gid));
    }

    /// Count a DDS reader of this process on the topic.
    pub fn add_dds_reader(&self) {
        self.dds_readers.set(self.dds_readers.get() + 1);
    }
}

impl<M> TopicHandle<M> {
    /// A publisher of this process is gone. Its GUID stays known as this process's: a sample it
    /// sent over DDS can still be in a reader's cache here (a recorder draining at shutdown took
    /// the last step of every thruster twice), and GUIDs are never reused.
    pub fn remove_publisher(&self) {
        self.publishers.set(self.publishers.get().saturating_sub(1));
        self.dds_writers
            .set(self.dds_writers.get().saturating_sub(1));
    }

    /// A DDS reader of this process on the topic is gone.
    pub fn remove_dds_reader(&self) {
        self.dds_readers
            .set(self.dds_readers.get().saturating_sub(1));
    }
}

/// A raw subscriber of topic `name` (any type): the CDR bytes, 4-byte header included, of
/// every message published on it in this process.
pub fn subscribe_raw(name: &str, type_name: &str, depth: usize) -> Result<Rc<Queue<RawSample>>> {
    BUS.with(|bus| {
        let mut bus = bus.borrow_mut();
        let slot = bus.slots.get_mut(name);
        let raw = match slot {
            Some(s) if s.type_name != type_name => bail!(
                "topic {name}: {type_name} asked for, but it carries {} in this process",
                s.type_name
            ),
            Some(s) => Rc::clone(&s.raw),
            None => {
                // No typed user yet: the slot waits for the first publisher to give it a type.
                let raw: Rc<RefCell<Vec<Weak<Queue<RawSample>>>>> = Rc::default();
                bus.slots.insert(
                    name.to_string(),
                    Slot {
                        type_name: type_name.to_string(),
                        typed: Rc::new(()),
                        raw: Rc::clone(&raw),
                        dds_readers: Rc::default(),
                        dds_writers: Rc::default(),
                        publishers: Rc::default(),
                    },
                );
                raw
            }
        };
        let q = Queue::new(depth);
        raw.borrow_mut().push(Rc::downgrade(&q));
        Ok(q)
    })
}

/// Count a raw DDS reader of this process on `name` (the recorder's).
pub fn add_raw_dds_reader(name: &str) {
    BUS.with(|bus| {
        if let Some(s) = bus.borrow().slots.get(name) {
            s.dds_readers.set(s.dds_readers.get() + 1);
        }
    });
}

/// DDS writers of this process on `name`, of any type.
pub fn local_dds_writers_of(name: &str) -> usize {
    BUS.with(|bus| {
        bus.borrow()
            .slots
            .get(name)
            .map_or(0, |s| s.dds_writers.get())
    })
}

/// True if `gid` is the DDS writer of a publisher in this process.
pub fn is_own_writer(gid: &Gid) -> bool {
    BUS.with(|bus| bus.borrow().own_writers.contains(gid))
}

/// One delivery per DDS sample. RustDDS keeps one cache per topic for all the readers of a
/// participant, and a sample sent to several of them (one datagram for the participant's
/// locator) lands in it once per reader, so that every reader of a shared participant saw a
/// best-effort sample as often as the participant had readers of its topic (a flood test counted
/// 1428 of 714). A reader keeps the newest sequence number of each writer and drops the rest.
#[derive(Default)]
pub struct Dedup(RefCell<HashMap<Gid, i64>>);

impl Dedup {
    /// True the first time `writer`'s sample `sequence_number` is seen (older ones are dropped
    /// too: a writer's samples arrive in order, and a late best-effort one may go).
    pub fn fresh(&self, writer: Gid, sequence_number: i64) -> bool {
        let mut newest = self.0.borrow_mut();
        match newest.get_mut(&writer) {
            Some(n) if sequence_number <= *n => false,
            Some(n) => {
                *n = sequence_number;
                true
            }
            None => {
                newest.insert(writer, sequence_number);
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_is_delivered_once() {
        let d = Dedup::default();
        let (a, b) = (
            Gid::from(rustdds::GUID::GUID_UNKNOWN),
            Gid::from(rustdds::GUID::new_participant_guid()),
        );
        assert!(d.fresh(a, 1) && !d.fresh(a, 1) && d.fresh(a, 2));
        assert!(d.fresh(b, 1), "another writer's numbers are its own");
        assert!(
            !d.fresh(a, 1),
            "an older sample after a newer one is dropped"
        );
    }

    #[test]
    fn in_process_delivery_keeps_publish_order_and_the_last_depth() {
        let topic = TopicHandle::<u32>::open("/t", "pkg/msg/T").unwrap_or_else(|e| panic!("{e}"));
        let q = topic.subscribe(3);
        for m in 0..5 {
            topic.deliver(&m, |_| None);
        }
        assert_eq!(q.drain(), [2, 3, 4]);
        assert_eq!(q.overwritten(), 2);
        assert!(
            TopicHandle::<f64>::open("/t", "pkg/msg/T").is_err(),
            "one Rust type per topic"
        );
        assert!(
            TopicHandle::<u32>::open("/t", "pkg/msg/U").is_err(),
            "one ROS type per topic"
        );
    }
}
