//! Opening a bag, a rosbag2 directory (split into several files or not) or a bare `.mcap`
//! file, and streaming its messages.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::cdr::{Decoder, Value};
use crate::BagError;

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// A recorded topic.
#[derive(Debug, Clone, PartialEq)]
pub struct BagTopic {
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// The channel's `offered_qos_profiles`, empty if none.
    pub qos_yaml: String,
    /// The `ros2msg` schema text.
    pub schema: String,
    pub count: u64,
}

/// One recorded message.
#[derive(Debug, Clone)]
pub struct BagMessage<'a> {
    /// Which file of the bag it is in (0 unless split): channel ids are per file.
    pub file_index: usize,
    pub channel: Arc<mcap::Channel<'a>>,
    pub log_ns: u64,
    pub publish_ns: u64,
    pub data: Vec<u8>,
}

impl BagMessage<'_> {
    pub fn topic(&self) -> &str {
        &self.channel.topic
    }
}

/// An open bag: the bytes of each of its MCAP files, in recording order.
pub struct Bag {
    /// The first file (the only one unless the recording was split).
    pub file: PathBuf,
    parts: Vec<Part>,
}

/// One MCAP file of a bag.
struct Part {
    file: PathBuf,
    data: Vec<u8>,
}

/// The MCAP file of bag `path`: the file itself, or in a directory the first one metadata.yaml
/// names (else its only `.mcap`).
pub fn mcap_file(path: &Path) -> Result<PathBuf, BagError> {
    Ok(mcap_files(path)?.remove(0))
}

/// The MCAP files of bag `path` in recording order: the file itself, or in a directory those
/// metadata.yaml names (a split recording has several), else its only `.mcap`.
pub fn mcap_files(path: &Path) -> Result<Vec<PathBuf>, BagError> {
    if !path.exists() {
        return Err(BagError::Missing(path.to_path_buf()));
    }
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let meta = path.join("metadata.yaml");
    if meta.exists() {
        let text = std::fs::read_to_string(&meta).map_err(|e| BagError::io(&meta, e))?;
        let y: serde_yaml::Value = serde_yaml::from_str(&text)
            .map_err(|e| BagError::Invalid(meta.clone(), e.to_string()))?;
        let names: Vec<PathBuf> = y["rosbag2_bagfile_information"]["relative_file_paths"]
            .as_sequence()
            .map(|files| {
                files
                    .iter()
                    .filter_map(|f| f.as_str())
                    .map(|f| path.join(Path::new(f).file_name().unwrap_or_default()))
                    .collect()
            })
            .unwrap_or_default();
        if names.is_empty() {
            return Err(BagError::Invalid(meta, "no relative_file_paths".into()));
        }
        return Ok(names);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| BagError::io(path, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    match files.len() {
        1 => Ok(files),
        0 => Err(BagError::Invalid(
            path.to_path_buf(),
            "no metadata.yaml and no .mcap file".into(),
        )),
        _ => Err(BagError::Invalid(
            path.to_path_buf(),
            "no metadata.yaml and several .mcap files".into(),
        )),
    }
}

impl Bag {
    /// Open bag `path` (directory or `.mcap`): finished MCAP files.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        let bag = Self::open_unchecked(path)?;
        for p in &bag.parts {
            if !p.data.ends_with(MAGIC) || p.data.len() < 2 * MAGIC.len() + 21 {
                return Err(BagError::Unfinished(p.file.clone()));
            }
        }
        Ok(bag)
    }

    /// Open even an unfinished file (for `recover`); only the leading magic is checked.
    pub fn open_unchecked(path: &Path) -> Result<Self, BagError> {
        let mut parts = Vec::new();
        for file in mcap_files(path)? {
            if !file.exists() {
                return Err(BagError::Missing(file));
            }
            let data = std::fs::read(&file).map_err(|e| BagError::io(&file, e))?;
            if !data.starts_with(MAGIC) {
                return Err(BagError::NotMcap(file));
            }
            parts.push(Part { file, data });
        }
        Ok(Self {
            file: parts[0].file.clone(),
            parts,
        })
    }

    /// Size of the MCAP files, bytes.
    pub fn len(&self) -> usize {
        self.parts.iter().map(|p| p.data.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The MCAP files, in recording order.
    pub fn files(&self) -> Vec<&Path> {
        self.parts.iter().map(|p| p.file.as_path()).collect()
    }

    /// The `profile` of the (first file's) MCAP header.
    pub fn profile(&self) -> Result<String, BagError> {
        let first = &self.parts[0];
        let mut records = mcap::read::LinearReader::new(&first.data)
            .map_err(|e| BagError::mcap(&first.file, e))?;
        match records.next() {
            Some(Ok(mcap::records::Record::Header(h))) => Ok(h.profile),
            Some(Err(e)) => Err(BagError::mcap(&first.file, e)),
            _ => Err(BagError::Invalid(
                first.file.clone(),
                "no header record".into(),
            )),
        }
    }

    /// Every message in file order; the first damaged record ends the stream with its error.
    pub fn messages(
        &self,
    ) -> Result<impl Iterator<Item = Result<BagMessage<'_>, BagError>> + '_, BagError> {
        self.stream(false)
    }

    /// As [`Self::messages`], but not requiring the end of the file (for `recover`).
    pub fn messages_lenient(
        &self,
    ) -> Result<impl Iterator<Item = Result<BagMessage<'_>, BagError>> + '_, BagError> {
        self.stream(true)
    }

    fn stream(
        &self,
        lenient: bool,
    ) -> Result<impl Iterator<Item = Result<BagMessage<'_>, BagError>> + '_, BagError> {
        Ok(self
            .parts
            .iter()
            .enumerate()
            .flat_map(move |(file_index, part)| Messages {
                part,
                file_index,
                reader: mcap::sans_io::LinearReader::new_with_options(
                    mcap::sans_io::LinearReaderOptions::default()
                        .with_skip_end_magic(lenient)
                        // A damaged length field must be an error, not an allocation of exabytes.
                        .with_record_length_limit(RECORD_LENGTH_LIMIT),
                ),
                fed: 0,
                channels: mcap::read::ChannelAccumulator::default(),
                lenient,
                past_data_end: false,
                done: false,
            }))
    }

    /// The summary section of each file, in order.
    fn summaries(&self) -> Result<Vec<mcap::Summary>, BagError> {
        self.parts
            .iter()
            .map(|p| {
                mcap::Summary::read(&p.data)
                    .map_err(|e| BagError::mcap(&p.file, e))?
                    .ok_or_else(|| BagError::Unfinished(p.file.clone()))
            })
            .collect()
    }

    /// The statistics of the whole bag (every file's summed; times from first to last). Channel
    /// ids are per file, so a split bag's per-channel counts are left empty: [`Bag::topics`]
    /// counts by topic.
    pub fn stats(&self) -> Result<mcap::records::Statistics, BagError> {
        let mut all: Option<mcap::records::Statistics> = None;
        for s in self.summaries()? {
            let s = s.stats.unwrap_or_default();
            if s.message_count == 0 && all.is_some() {
                continue; // an empty file has no times to take
            }
            all = Some(match all {
                None => s,
                Some(a) => mcap::records::Statistics {
                    message_count: a.message_count + s.message_count,
                    message_start_time: a.message_start_time.min(s.message_start_time),
                    message_end_time: a.message_end_time.max(s.message_end_time),
                    chunk_count: a.chunk_count + s.chunk_count,
                    channel_message_counts: BTreeMap::new(),
                    ..a
                },
            });
        }
        Ok(all.unwrap_or_default())
    }

    /// Every topic with its type, QoS, schema and message count (over every file), by name.
    pub fn topics(&self) -> Result<Vec<BagTopic>, BagError> {
        let mut topics: BTreeMap<String, BagTopic> = BTreeMap::new();
        for summary in self.summaries()? {
            let counts = summary
                .stats
                .as_ref()
                .map(|s| s.channel_message_counts.clone())
                .unwrap_or_default();
            for (id, ch) in &summary.channels {
                let count = counts.get(id).copied().unwrap_or(0);
                let entry = topics
                    .entry(ch.topic.clone())
                    .or_insert_with(|| topic_of(ch));
                entry.count += count;
            }
        }
        Ok(topics.into_values().collect())
    }

    /// Check `wanted` topic names against the bag's, listing what it has when one is not there.
    pub fn check_topics(&self, wanted: &[String]) -> Result<(), BagError> {
        let names: Vec<String> = self.topics()?.into_iter().map(|t| t.name).collect();
        for w in wanted {
            if !names.contains(w) {
                return Err(BagError::UnknownTopic {
                    topic: w.clone(),
                    available: names,
                });
            }
        }
        Ok(())
    }

    /// Every message of `topic` decoded from its schema: `(log time ns, value)`; the first
    /// message that does not decode is an error.
    pub fn decoded(&self, topic: &str) -> Result<Vec<(u64, Value)>, BagError> {
        let mut all = self.decoded_many(&[topic.to_string()])?;
        Ok(all.pop().unwrap_or_default())
    }

    /// [`Self::decoded`] of several topics, in one pass over the file (each pass decompresses
    /// every chunk).
    pub fn decoded_many(&self, topics: &[String]) -> Result<Vec<Vec<(u64, Value)>>, BagError> {
        Ok(self
            .decode_topics(topics, true)?
            .into_iter()
            .map(|(v, _)| v)
            .collect())
    }

    /// Every message of `topic` that decodes, and how many did not (a hostile peer's junk is
    /// recorded as received).
    pub fn decoded_lenient(&self, topic: &str) -> Result<(Vec<(u64, Value)>, u64), BagError> {
        let mut all = self.decode_topics(&[topic.to_string()], false)?;
        Ok(all.pop().unwrap_or_default())
    }

    fn decode_topics(&self, topics: &[String], strict: bool) -> Result<Vec<Decoded>, BagError> {
        let mut out: Vec<Decoded> = vec![(Vec::new(), 0); topics.len()];
        let undecodable = self.for_each_decoded(topics, strict, |i, log_ns, v| {
            out[i].0.push((log_ns, v));
            Ok(())
        })?;
        for (o, n) in out.iter_mut().zip(undecodable) {
            o.1 = n;
        }
        Ok(out)
    }

    /// Call `each(topic index, log time ns, value)` for every message of `topics` in one pass,
    /// as it is decoded (nothing is held: a caller that keeps a few fields needs no memory for
    /// the rest); how many messages of each topic did not decode. `strict`: the first message
    /// that does not decode is an error instead.
    pub fn for_each_decoded(
        &self,
        topics: &[String],
        strict: bool,
        mut each: impl FnMut(usize, u64, Value) -> Result<(), BagError>,
    ) -> Result<Vec<u64>, BagError> {
        self.check_topics(topics)?;
        let mut undecodable = vec![0; topics.len()];
        // (File, channel id) → index of its topic and its decoder, made at its first message.
        let mut channels: std::collections::HashMap<(usize, u16), Option<(usize, Decoder)>> =
            std::collections::HashMap::new();
        for m in self.messages()? {
            let m = m?;
            let entry = match channels.entry((m.file_index, m.channel.id)) {
                std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::hash_map::Entry::Vacant(e) => {
                    let wanted = topics.iter().position(|t| t == m.topic());
                    let made = match wanted {
                        Some(i) => {
                            let t = topic_of(&m.channel);
                            let d = Decoder::new(&t.type_name, &t.schema)
                                .map_err(|e| BagError::Invalid(self.file.clone(), e.to_string()))?;
                            Some((i, d))
                        }
                        None => None,
                    };
                    e.insert(made)
                }
            };
            let Some((i, d)) = entry.as_ref() else {
                continue;
            };
            match d.decode(&m.data) {
                Ok(v) => each(*i, m.log_ns, v)?,
                Err(e) if strict => {
                    return Err(BagError::Invalid(
                        self.file.clone(),
                        format!("{} at {} ns: {e}", topics[*i], m.log_ns),
                    ))
                }
                Err(_) => undecodable[*i] += 1,
            }
        }
        Ok(undecodable)
    }
}

/// One topic's decoded messages (log time ns, value) and how many did not decode.
type Decoded = (Vec<(u64, Value)>, u64);

/// Longest record a bag may hold: far beyond any message, far below a damaged length.
const RECORD_LENGTH_LIMIT: usize = 256 << 20;

/// The messages of one file of a bag in file order, from MCAP's sans-io reader.
struct Messages<'a> {
    part: &'a Part,
    file_index: usize,
    reader: mcap::sans_io::LinearReader,
    /// Bytes of the file handed to the reader so far.
    fed: usize,
    channels: mcap::read::ChannelAccumulator<'static>,
    lenient: bool,
    past_data_end: bool,
    done: bool,
}

impl<'a> Iterator for Messages<'a> {
    type Item = Result<BagMessage<'a>, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::records::Record;
        if self.done {
            return None;
        }
        let err = |e| Some(Err(BagError::mcap(&self.part.file, e)));
        while let Some(event) = self.reader.next_event() {
            let event = match event {
                Ok(e) => e,
                Err(e) => {
                    self.done = true;
                    return err(e);
                }
            };
            match event {
                mcap::sans_io::LinearReadEvent::ReadRequest(need) => {
                    let rest = &self.part.data[self.fed..];
                    let n = need.min(rest.len());
                    self.reader.insert(n).copy_from_slice(&rest[..n]);
                    self.reader.notify_read(n);
                    self.fed += n;
                }
                mcap::sans_io::LinearReadEvent::Record { data, opcode } => {
                    let record = match mcap::parse_record(opcode, data) {
                        Ok(r) => r,
                        Err(e) => {
                            self.done = true;
                            return err(e);
                        }
                    };
                    if self.past_data_end {
                        continue;
                    }
                    let added = match record {
                        Record::Schema { header, data } => self
                            .channels
                            .add_schema(header, std::borrow::Cow::Owned(data.into_owned())),
                        Record::Channel(chan) => self.channels.add_channel(chan),
                        Record::Message { header, data } => {
                            let Some(channel) = self.channels.get(header.channel_id) else {
                                self.done = true;
                                return err(mcap::McapError::UnknownChannel(
                                    header.sequence,
                                    header.channel_id,
                                ));
                            };
                            return Some(Ok(BagMessage {
                                file_index: self.file_index,
                                channel,
                                log_ns: header.log_time,
                                publish_ns: header.publish_time,
                                data: data.into_owned(),
                            }));
                        }
                        Record::DataEnd(_) => {
                            if self.lenient {
                                self.done = true;
                                return None;
                            }
                            self.past_data_end = true;
                            Ok(())
                        }
                        _ => Ok(()),
                    };
                    if let Err(e) = added {
                        self.done = true;
                        return err(e);
                    }
                }
            }
        }
        self.done = true;
        None
    }
}

/// The topic description of an MCAP channel (count 0).
pub fn topic_of(ch: &mcap::Channel<'_>) -> BagTopic {
    let (type_name, schema) = ch
        .schema
        .as_ref()
        .map(|s| {
            (
                s.name.clone(),
                String::from_utf8_lossy(&s.data).into_owned(),
            )
        })
        .unwrap_or_default();
    BagTopic {
        name: ch.topic.clone(),
        type_name,
        qos_yaml: ch
            .metadata
            .get("offered_qos_profiles")
            .cloned()
            .unwrap_or_default(),
        schema,
        count: 0,
    }
}
