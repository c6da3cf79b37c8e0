//! The recorder's bag writer on a thread of its own. Compressing a 1 MiB chunk takes a few
//! milliseconds; on a container's one thread that stalled every node with it (a composed
//! realtime run at 1 kHz missed about one step per chunk, 157 in 60 s). The node hands each
//! message over and goes on.

use std::path::Path;
use std::sync::mpsc;
use std::thread::JoinHandle;

use anyhow::{anyhow, Result};
use uvss_bag::write::{BagSummary, BagWriter, TopicId, TopicInfo};

enum Command {
    Add(TopicInfo, mpsc::Sender<Result<TopicId>>),
    Write {
        topic: TopicId,
        log_ns: u64,
        publish_ns: u64,
        data: Vec<u8>,
    },
    Flush,
}

/// A bag being written by a thread of its own.
pub struct BagThread {
    commands: mpsc::Sender<Command>,
    thread: JoinHandle<Result<BagSummary>>,
    /// Messages handed over per topic, by topic index.
    counts: Vec<(String, u64)>,
}

impl BagThread {
    /// Start a bag in `dir` (see [`BagWriter::create`]); errors in creating it come at once.
    pub fn create(dir: &Path) -> Result<Self> {
        let writer = BagWriter::create(dir)?;
        let (commands, rx) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("uvss bag writer".into())
            .spawn(move || write_all(writer, rx))
            .map_err(|e| anyhow!("cannot start the bag writer thread: {e}"))?;
        Ok(Self {
            commands,
            thread,
            counts: Vec::new(),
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

    /// Hand one message over (see [`BagWriter::write`]); `index` is the topic's position in
    /// the order topics were added.
    pub fn write(
        &mut self,
        index: usize,
        topic: TopicId,
        log_ns: u64,
        publish_ns: u64,
        data: Vec<u8>,
    ) -> Result<()> {
        self.commands
            .send(Command::Write {
                topic,
                log_ns,
                publish_ns,
                data,
            })
            .map_err(|_| self.gone())?;
        if let Some(c) = self.counts.get_mut(index) {
            c.1 += 1;
        }
        Ok(())
    }

    pub fn flush(&self) -> Result<()> {
        self.commands.send(Command::Flush).map_err(|_| self.gone())
    }

    /// Messages handed over so far per topic.
    pub fn counts(&self) -> &[(String, u64)] {
        &self.counts
    }

    /// Write everything handed over, then the summary and `metadata.yaml`.
    pub fn finish(self) -> Result<BagSummary> {
        drop(self.commands);
        self.thread
            .join()
            .map_err(|_| anyhow!("the bag writer thread panicked"))?
    }
}

fn write_all(mut writer: BagWriter, commands: mpsc::Receiver<Command>) -> Result<BagSummary> {
    for c in commands {
        match c {
            Command::Add(info, reply) => {
                let _ = reply.send(writer.add_topic(&info).map_err(Into::into));
            }
            Command::Write {
                topic,
                log_ns,
                publish_ns,
                data,
            } => writer.write(topic, log_ns, publish_ns, &data)?,
            Command::Flush => writer.flush()?,
        }
    }
    Ok(writer.finish()?)
}
