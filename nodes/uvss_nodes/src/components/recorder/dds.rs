//! Taking the DDS readers' samples into the bag: how often, and the sweep that does not trust
//! RustDDS's match events alone.

use super::*;

/// How often the readers are emptied. RustDDS's sample stream takes one sample per call and
/// each take scans the reader's whole cache, so a recorder that fell behind (caches full, 5,000
/// samples each) slowed down by the cache's depth and never caught up: in a 30-minute soak it
/// kept 2.9 % of the messages. A batch take per poll scans once for all that has arrived.
pub(super) const POLL_PERIOD: Duration = Duration::from_millis(1);

/// Whether a recorder's DDS reader is worth a take. A take locks the reader's cache and scans
/// it, and the recorder polls every reader each millisecond: in a composed suite, where every
/// publisher is in the process and nothing arrives over DDS, those takes were a share of the
/// container's thread between two control steps. So a reader is taken from while a writer
/// outside the process is matched, and once more after anything changed, until a take finds it
/// empty (samples of a writer that has gone stay in the cache). The matched count comes from the
/// reader's status events, which RustDDS drops once 16 wait untaken: a reader that matched many
/// writers of this process at start (`/diagnostics`: one per node) could miss the event that
/// counted the outside one, and then took nothing until the end, when its keep-last cache held
/// only the newest 5,000 samples (a 30-minute soak kept 315 of the launcher's 1,803). So every
/// reader is also taken from every [`SWEEP_POLLS`] polls whatever its count says.
#[derive(Default)]
pub(super) struct DdsReaderState {
    pub(super) matched: i32,
    pub(super) maybe_holding: bool,
    /// Not yet taken from: everything is unknown.
    pub(super) started: bool,
    /// Polls since the last take.
    pub(super) idle_polls: u32,
}

/// A reader is taken from at least this often (in polls of [`POLL_PERIOD`]): its cache of 5,000
/// then overflows only past 50,000 samples a second.
pub(super) const SWEEP_POLLS: u32 = 100;

impl DdsReaderState {
    pub(super) fn worth_taking(&mut self, reader: &raw::RawReader, topic: &str) -> bool {
        use rustdds::{DataReaderStatus, StatusEvented};
        while let Some(status) = reader.try_recv_status() {
            if let DataReaderStatus::SubscriptionMatched { current, .. } = status {
                self.matched = current.count();
                self.maybe_holding = true;
            }
        }
        let outside = self.writers_outside(topic);
        self.due(outside)
    }

    /// Whether this poll takes, given whether a writer outside is counted.
    pub(super) fn due(&mut self, outside: bool) -> bool {
        if !self.started {
            self.started = true;
            return true;
        }
        self.idle_polls += 1;
        let take = outside || self.maybe_holding || self.idle_polls >= SWEEP_POLLS;
        if take {
            self.idle_polls = 0;
        }
        take
    }

    /// Whether a DDS writer outside this process is matched (as of the last status seen).
    pub(super) fn writers_outside(&self, topic: &str) -> bool {
        (self.matched.max(0) as usize) > crate::node::intra::local_dds_writers_of(topic)
    }
}

/// Where a DDS reader's samples go: the bag's topic, and the count of unreadable takes.
pub(super) struct Destination<'a> {
    pub(super) writer: &'a mut BagThread,
    pub(super) unreadable: &'a mut u64,
    pub(super) index: usize,
    pub(super) topic: TopicId,
}

/// Take what `reader` holds into the bag, leaving out this process's own (they came
/// in-process) and repeats; how many samples were stored.
pub(super) fn take_dds(
    reader: &mut raw::RawReader,
    dds_state: &mut DdsReaderState,
    seen: &crate::node::intra::Dedup,
    to: Destination,
    log_ns: u64,
) -> usize {
    let batch = match reader.take(raw::READER_DEPTH, rustdds::ReadCondition::not_read()) {
        Ok(b) => b,
        Err(_) => {
            *to.unreadable += 1;
            return 0;
        }
    };
    dds_state.maybe_holding = !batch.is_empty();
    let mut taken = 0;
    for s in batch {
        let id = s.sample_info().sample_identity();
        let writer = id.writer_guid.into();
        if crate::node::intra::is_own_writer(&writer)
            || !seen.fresh(writer, id.sequence_number.into())
        {
            continue;
        }
        taken += 1;
        let publish_ns = s
            .sample_info()
            .source_timestamp()
            .map_or(log_ns, raw::timestamp_ns);
        to.writer
            .write(to.index, to.topic, log_ns, publish_ns, &s.value().0);
    }
    taken
}
