//! The recorder's bag writer on a thread of its own. Compressing a 1 MiB chunk takes a few
//! milliseconds; on a container's one thread that stalled every node with it (a composed
//! realtime run at 1 kHz missed about one step per chunk, 157 in 60 s). The node hands each
//! message over and goes on, a batch at a time: a send per message woke the writer thread
//! 34,000 times a second, and the futex calls were most of the recorder's CPU (`perf record`).
//! A batch is one buffer of bytes that goes back and forth between the two threads and keeps
//! its capacity: with a buffer per message, the writer thread freed what the node's thread had
//! allocated, and glibc's arena lock between the two was a sixth of the container's time.

use std::ops::Range;
use std::path::Path;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;

use anyhow::{anyhow, Result};
use uvss_bag::write::{BagSummary, BagWriter, Split, TopicId, TopicInfo};

/// One message to write: its bytes are `bytes` of its [`Batch`].
struct Message {
    topic: TopicId,
    log_ns: u64,
    publish_ns: u64,
    bytes: Range<usize>,
}

/// Emptied batches kept for reuse at most; the writer frees the others. A backlog (the writer
/// starved of CPU for a while) makes a batch per take, and kept, every one of them would stay
/// allocated after the writer caught up: a container under `heaptrack` held 790 MB of them.
const IDLE_BATCHES: usize = 4;

/// Messages and their bytes, end to end.
#[derive(Default)]
struct Batch {
    messages: Vec<Message>,
    bytes: Vec<u8>,
}

impl Batch {
    fn clear(&mut self) {
        self.messages.clear();
        self.bytes.clear();
    }
}

enum Command {
    Add(TopicInfo, mpsc::Sender<Result<TopicId>>),
    /// Write the batch and send it back, emptied, for reuse.
    Write(Batch),
    /// Flush; the messages handed over before it.
    Flush(u64),
}

/// A bag being written by a thread of its own.
pub struct BagThread {
    commands: mpsc::Sender<Command>,
    thread: JoinHandle<Result<BagSummary>>,
    /// Messages handed over per topic, by topic index.
    counts: Vec<(String, u64)>,
    /// Messages given to [`BagThread::write`] since the last [`BagThread::hand_over`].
    pending: Batch,
    /// Batches the writer has written, to be filled again, and how many wait there.
    emptied: mpsc::Receiver<Batch>,
    idle: Arc<AtomicUsize>,
    /// Messages handed over in all.
    handed: u64,
    /// Messages in the file as of the writer's last completed flush: what a SIGKILL spares.
    flushed: Arc<AtomicU64>,
}

impl BagThread {
    /// Start a bag in `dir` (see [`BagWriter::create`]), split as `split` says; errors in
    /// creating it come at once.
    pub fn create(dir: &Path, split: Split) -> Result<Self> {
        let mut writer = BagWriter::create(dir)?;
        writer.set_split(split);
        let (commands, rx) = mpsc::channel();
        let (give_back, emptied) = mpsc::channel();
        let flushed = Arc::new(AtomicU64::new(0));
        let flushed_by_writer = flushed.clone();
        let idle = Arc::new(AtomicUsize::new(0));
        let returned = Reuse {
            give_back,
            idle: idle.clone(),
        };
        let thread = std::thread::Builder::new()
            .name("uvss bag writer".into())
            .spawn(move || {
                yield_to_the_nodes();
                write_all(writer, rx, &returned, &flushed_by_writer)
            })
            .map_err(|e| anyhow!("cannot start the bag writer thread: {e}"))?;
        Ok(Self {
            commands,
            thread,
            counts: Vec::new(),
            pending: Batch::default(),
            emptied,
            idle,
            handed: 0,
            flushed,
        })
    }

    /// A writer that stopped has failed: its error, when it is taken at [`BagThread::finish`].
    fn gone(&self) -> anyhow::Error {
        anyhow!("the bag writer stopped (its error follows when the bag is finished)")
    }

    pub fn add_topic(&mut self, info: &TopicInfo) -> Result<TopicId> {
        let (tx, rx) = mpsc::channel();
        self.commands
            .send(Command::Add(info.clone(), tx))
            .map_err(|_| self.gone())?;
        let id = rx.recv().map_err(|_| self.gone())??;
        self.counts.push((info.name.clone(), 0));
        Ok(id)
    }

    /// Queue one message (see [`BagWriter::write`]) for the next [`BagThread::hand_over`];
    /// `index` is the topic's position in the order topics were added.
    pub fn write(
        &mut self,
        index: usize,
        topic: TopicId,
        log_ns: u64,
        publish_ns: u64,
        data: &[u8],
    ) {
        let start = self.pending.bytes.len();
        self.pending.bytes.extend_from_slice(data);
        self.pending.messages.push(Message {
            topic,
            log_ns,
            publish_ns,
            bytes: start..self.pending.bytes.len(),
        });
        if let Some(c) = self.counts.get_mut(index) {
            c.1 += 1;
        }
    }

    /// Give the queued messages to the writer thread.
    pub fn hand_over(&mut self) -> Result<()> {
        if self.pending.messages.is_empty() {
            return Ok(());
        }
        let next = match self.emptied.try_recv() {
            Ok(batch) => {
                self.idle.fetch_sub(1, Ordering::Relaxed);
                batch
            }
            Err(_) => Batch::default(),
        };
        let batch = std::mem::replace(&mut self.pending, next);
        self.handed += batch.messages.len() as u64;
        self.commands
            .send(Command::Write(batch))
            .map_err(|_| self.gone())
    }

    /// Hand over what is queued and have the writer flush it to the file.
    pub fn flush(&mut self) -> Result<()> {
        self.hand_over()?;
        self.commands
            .send(Command::Flush(self.handed))
            .map_err(|_| self.gone())
    }

    /// Messages in the file as of the last flush the writer completed.
    pub fn flushed(&self) -> u64 {
        self.flushed.load(Ordering::Relaxed)
    }

    /// Messages handed over so far per topic.
    pub fn counts(&self) -> &[(String, u64)] {
        &self.counts
    }

    /// Write everything handed over, then the summary and `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagSummary> {
        self.hand_over()?;
        drop(self.commands);
        self.thread
            .join()
            .map_err(|_| anyhow!("the bag writer thread panicked"))?
    }
}

/// Lower this thread's scheduling priority (normal scheduling if it inherited realtime from the
/// container's thread, then nice 10; Linux's nice is per thread, and zstd's
/// compression workers, started from this thread, inherit it), so that on a loaded machine the
/// container's nodes run before the bag's compression, which can wait. A failure changes only
/// the timing, so it is ignored.
fn yield_to_the_nodes() {
    crate::node::priority::make_this_thread_normal();
    let _ = rustix::process::setpriority_process(None, 10);
}

/// The way back for emptied batches: at most [`IDLE_BATCHES`] wait there.
struct Reuse {
    give_back: mpsc::Sender<Batch>,
    idle: Arc<AtomicUsize>,
}

impl Reuse {
    fn offer(&self, batch: Batch) {
        if self.idle.load(Ordering::Relaxed) >= IDLE_BATCHES {
            return;
        }
        self.idle.fetch_add(1, Ordering::Relaxed);
        // The node may have stopped taking them back (it is finishing): then it goes.
        if self.give_back.send(batch).is_err() {
            self.idle.fetch_sub(1, Ordering::Relaxed);
        }
    }
}

fn write_all(
    mut writer: BagWriter,
    commands: mpsc::Receiver<Command>,
    returned: &Reuse,
    flushed: &AtomicU64,
) -> Result<BagSummary> {
    for c in commands {
        match c {
            Command::Add(info, reply) => {
                let _ = reply.send(writer.add_topic(&info).map_err(Into::into));
            }
            Command::Write(mut batch) => {
                for m in &batch.messages {
                    let data = &batch.bytes[m.bytes.clone()];
                    writer.write(m.topic, m.log_ns, m.publish_ns, data)?;
                }
                batch.clear();
                returned.offer(batch);
            }
            Command::Flush(handed) => {
                writer.flush()?;
                flushed.store(handed, Ordering::Relaxed);
            }
        }
    }
    Ok(writer.finish()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_most_a_few_emptied_batches_wait_for_reuse() {
        let (give_back, emptied) = mpsc::channel();
        let reuse = Reuse {
            give_back,
            idle: Arc::new(AtomicUsize::new(0)),
        };
        // A backlog of 100 written while the node took none back.
        for _ in 0..100 {
            reuse.offer(Batch::default());
        }
        assert_eq!(emptied.try_iter().count(), IDLE_BATCHES);
    }
}
