//! Writing a rosbag2 directory: `<dir>/<name>_0.mcap` (profile `ros2`, `ros2msg` schemas, `cdr`
//! messages, zstd chunks at level 1, message indexes), split into `<name>_1.mcap`, … as
//! `ros2 bag record --max-bag-duration / --max-bag-size` does when asked, and, when finished,
//! `<dir>/metadata.yaml`.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::qos::Qos;
use crate::BagError;

/// A topic to record.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// Absolute ROS name, `/uuv/odometry`.
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// The offered QoS.
    pub qos: Qos,
    /// The `ros2msg` schema text (the type's definition and its dependencies).
    pub schema: String,
}

/// A topic's handle in a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicId(usize);

struct Channel {
    info: TopicInfo,
    id: u16,
    count: u64,
}

/// When a recording goes on in a new file. An MCAP writer holds an index entry of every chunk
/// in memory until it writes the file's summary (about 1.2 KB a chunk for 35 topics; the
/// recorder ends a chunk every second): splitting bounds that over a recording of any length.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Split {
    /// Log-time span of one file, ns (`--max-bag-duration`).
    pub max_duration_ns: Option<u64>,
    /// Size of one file, bytes (`--max-bag-size`).
    pub max_bytes: Option<u64>,
}

/// One finished file of a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagFile {
    pub path: PathBuf,
    pub start_ns: u64,
    pub duration_ns: u64,
    pub messages: u64,
}

/// A bag being written.
pub struct BagWriter {
    mcap: mcap::Writer<BufWriter<File>>,
    dir: PathBuf,
    stem: String,
    file_name: String,
    channels: Vec<Channel>,
    schemas: BTreeMap<String, u16>,
    first_ns: Option<u64>,
    last_ns: u64,
    split: Split,
    /// The files finished so far.
    files: Vec<BagFile>,
    /// The open file's first log time and message count.
    file_first_ns: Option<u64>,
    file_messages: u64,
    /// The open file reached the size limit: the next message goes into a new one.
    full: bool,
}

/// The MCAP writer options every uvss bag uses.
pub(crate) fn mcap_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("uvss ", env!("CARGO_PKG_VERSION")))
        .compression(Some(mcap::Compression::Zstd))
        // Level 1, not zstd's default 3: the bag of a composed lockstep run is 2 % larger, and
        // its writer thread takes less of the core the suite shares with it.
        .compression_level(1)
        // 8 MiB: with the recorder's flush each second a realtime suite's chunk then ends at
        // the flush, one a second, where 1 MiB chunks made five; every chunk's index stays in
        // memory until the summary is written (a 30-minute bag: 9,000 of them).
        .chunk_size(Some(8 << 20))
}

/// The rosbag2 metadata of a finished bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagSummary {
    pub dir: PathBuf,
    /// The first file (the only one unless split).
    pub file: PathBuf,
    /// Every file, in order.
    pub files: Vec<BagFile>,
    pub messages: u64,
    pub start_ns: u64,
    pub duration_ns: u64,
    /// Per topic: info and message count.
    pub topics: Vec<(TopicInfo, u64)>,
}

impl BagWriter {
    /// Start a bag in directory `dir`, which must not exist or be empty (as `ros2 bag record`).
    pub fn create(dir: &Path) -> Result<Self, BagError> {
        if dir.exists()
            && std::fs::read_dir(dir)
                .map_err(|e| BagError::io(dir, e))?
                .next()
                .is_some()
        {
            return Err(BagError::Exists(dir.to_path_buf()));
        }
        std::fs::create_dir_all(dir).map_err(|e| BagError::io(dir, e))?;
        let stem = dir
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty())
            .unwrap_or("bag");
        let stem = stem.to_string();
        let file_name = format!("{stem}_0.mcap");
        let mcap = open_file(&dir.join(&file_name))?;
        Ok(Self {
            mcap,
            dir: dir.to_path_buf(),
            stem,
            file_name,
            channels: Vec::new(),
            schemas: BTreeMap::new(),
            first_ns: None,
            last_ns: 0,
            split: Split::default(),
            files: Vec::new(),
            file_first_ns: None,
            file_messages: 0,
            full: false,
        })
    }

    /// Go on in a new file whenever the open one reaches `split`'s limits: its duration at the
    /// message that would pass it, its size as of the last [`Self::flush`].
    pub fn set_split(&mut self, split: Split) {
        self.split = split;
    }

    fn path(&self) -> PathBuf {
        self.dir.join(&self.file_name)
    }

    /// Add a topic (its schema once per type); returns its handle.
    pub fn add_topic(&mut self, info: &TopicInfo) -> Result<TopicId, BagError> {
        let path = self.path();
        let id = add_channel(&mut self.mcap, &mut self.schemas, info)
            .map_err(|e| BagError::mcap(&path, e))?;
        self.channels.push(Channel {
            info: info.clone(),
            id,
            count: 0,
        });
        Ok(TopicId(self.channels.len() - 1))
    }

    /// Append one message: `data` is the CDR as received, encapsulation header included. A
    /// `log_ns` earlier than the last one is raised to it (MCAP wants them in order).
    pub fn write(
        &mut self,
        topic: TopicId,
        log_ns: u64,
        publish_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        let log_ns = log_ns.max(self.last_ns);
        let long = self.split.max_duration_ns.is_some_and(|d| {
            self.file_first_ns
                .is_some_and(|first| log_ns.saturating_sub(first) >= d)
        });
        if self.full || long {
            self.next_file()?;
        }
        let path = self.path();
        let channel = &mut self.channels[topic.0];
        let header = mcap::records::MessageHeader {
            channel_id: channel.id,
            sequence: channel.count as u32,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        self.mcap
            .write_to_known_channel(&header, data)
            .map_err(|e| BagError::mcap(&path, e))?;
        channel.count += 1;
        self.first_ns.get_or_insert(log_ns);
        self.file_first_ns.get_or_insert(log_ns);
        self.file_messages += 1;
        self.last_ns = log_ns;
        Ok(())
    }

    /// Close the open chunk and hand everything to the OS: a crash after this loses nothing
    /// written so far (see `recover`).
    pub fn flush(&mut self) -> Result<(), BagError> {
        let path = self.path();
        self.mcap.flush().map_err(|e| BagError::mcap(&path, e))?;
        if let Some(max) = self.split.max_bytes {
            let size = std::fs::metadata(&path)
                .map_err(|e| BagError::io(&path, e))?
                .len();
            self.full = self.file_messages > 0 && size >= max;
        }
        Ok(())
    }

    /// Finish the open file and start `<stem>_<n+1>.mcap` with every topic.
    fn next_file(&mut self) -> Result<(), BagError> {
        let file_name = format!("{}_{}.mcap", self.stem, self.files.len() + 1);
        let path = self.dir.join(&file_name);
        let mut mcap = open_file(&path)?;
        let mut schemas = BTreeMap::new();
        for c in &mut self.channels {
            c.id = add_channel(&mut mcap, &mut schemas, &c.info)
                .map_err(|e| BagError::mcap(&path, e))?;
        }
        let mut done = std::mem::replace(&mut self.mcap, mcap);
        self.schemas = schemas;
        let done_file = std::mem::replace(&mut self.file_name, file_name);
        let done_path = self.dir.join(done_file);
        done.finish().map_err(|e| BagError::mcap(&done_path, e))?;
        self.close_file(done_path);
        self.full = false;
        Ok(())
    }

    /// Note the file just finished at `path` and start counting the next.
    fn close_file(&mut self, path: PathBuf) {
        let start_ns = self.file_first_ns.take().unwrap_or(self.last_ns);
        self.files.push(BagFile {
            path,
            start_ns,
            duration_ns: self.last_ns - start_ns,
            messages: std::mem::take(&mut self.file_messages),
        });
    }

    /// Messages written so far per topic.
    pub fn counts(&self) -> Vec<(String, u64)> {
        self.channels
            .iter()
            .map(|c| (c.info.name.clone(), c.count))
            .collect()
    }

    /// Write the summary and `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagSummary, BagError> {
        let path = self.path();
        self.mcap.finish().map_err(|e| BagError::mcap(&path, e))?;
        self.close_file(path);
        let summary = BagSummary {
            dir: self.dir.clone(),
            file: self.files[0].path.clone(),
            files: self.files.clone(),
            messages: self.channels.iter().map(|c| c.count).sum(),
            start_ns: self.first_ns.unwrap_or(0),
            duration_ns: self.last_ns - self.first_ns.unwrap_or(self.last_ns),
            topics: self
                .channels
                .iter()
                .map(|c| (c.info.clone(), c.count))
                .collect(),
        };
        write_metadata(&summary)?;
        Ok(summary)
    }
}

/// A new MCAP file at `path` with the options every uvss bag uses.
fn open_file(path: &Path) -> Result<mcap::Writer<BufWriter<File>>, BagError> {
    let file = File::create(path).map_err(|e| BagError::io(path, e))?;
    mcap_options()
        .create(BufWriter::new(file))
        .map_err(|e| BagError::mcap(path, e))
}

/// Add `info`'s channel to `mcap`, and its schema unless `schemas` (type → id) has it.
fn add_channel(
    mcap: &mut mcap::Writer<BufWriter<File>>,
    schemas: &mut BTreeMap<String, u16>,
    info: &TopicInfo,
) -> Result<u16, mcap::McapError> {
    let schema_id = match schemas.get(&info.type_name) {
        Some(&id) => id,
        None => {
            let id = mcap.add_schema(&info.type_name, "ros2msg", info.schema.as_bytes())?;
            schemas.insert(info.type_name.clone(), id);
            id
        }
    };
    let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), info.qos.to_yaml())]);
    mcap.add_channel(schema_id, &info.name, "cdr", &metadata)
}

/// `metadata.yaml` of rosbag2 version 5 (what Humble writes; Jazzy and rosbags read it).
pub(crate) fn write_metadata(s: &BagSummary) -> Result<(), BagError> {
    let name_of = |p: &Path| {
        p.file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string()
    };
    let mut y =
        String::from("rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n");
    y += &format!(
        "  duration:\n    nanoseconds: {}\n  starting_time:\n    nanoseconds_since_epoch: {}\n  message_count: {}\n  topics_with_message_count:\n",
        s.duration_ns, s.start_ns, s.messages
    );
    for (t, count) in &s.topics {
        y += &format!(
            "    - topic_metadata:\n        name: {}\n        type: {}\n        serialization_format: cdr\n        offered_qos_profiles: {}\n      message_count: {count}\n",
            t.name,
            t.type_name,
            yaml_quoted(&t.qos.to_yaml()),
        );
    }
    y += "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n";
    for f in &s.files {
        y += &format!("    - {}\n", name_of(&f.path));
    }
    y += "  files:\n";
    for f in &s.files {
        y += &format!(
            "    - path: {}\n      starting_time:\n        nanoseconds_since_epoch: {}\n      duration:\n        nanoseconds: {}\n      message_count: {}\n",
            name_of(&f.path),
            f.start_ns,
            f.duration_ns,
            f.messages
        );
    }
    let path = s.dir.join("metadata.yaml");
    std::fs::write(&path, y).map_err(|e| BagError::io(&path, e))
}

/// A double-quoted YAML scalar of `s`.
fn yaml_quoted(s: &str) -> String {
    let mut out = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
