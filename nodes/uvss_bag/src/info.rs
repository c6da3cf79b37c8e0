//! `uvss bag info`: files, size, duration, message counts and topics, like `ros2 bag info`.

use serde::Serialize;

use crate::read::Bag;
use crate::BagError;

#[derive(Debug, Clone, Serialize)]
pub struct TopicLine {
    pub name: String,
    #[serde(rename = "type")]
    pub type_name: String,
    pub count: u64,
    pub serialization_format: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct BagInfo {
    pub file: String,
    pub size_bytes: usize,
    pub profile: String,
    pub start_ns: u64,
    pub end_ns: u64,
    pub messages: u64,
    pub topics: Vec<TopicLine>,
}

impl BagInfo {
    pub fn of(bag: &Bag) -> Result<Self, BagError> {
        let stats = bag.stats()?;
        Ok(Self {
            file: bag
                .files()
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            size_bytes: bag.len(),
            profile: bag.profile()?,
            start_ns: stats.message_start_time,
            end_ns: stats.message_end_time,
            messages: stats.message_count,
            topics: bag
                .topics()?
                .into_iter()
                .map(|t| TopicLine {
                    name: t.name,
                    type_name: t.type_name,
                    count: t.count,
                    serialization_format: "cdr".into(),
                })
                .collect(),
        })
    }

    pub fn duration_s(&self) -> f64 {
        self.end_ns.saturating_sub(self.start_ns) as f64 * 1e-9
    }
}

impl std::fmt::Display for BagInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "Files:             {}", self.file)?;
        writeln!(
            f,
            "Bag size:          {:.1} KiB",
            self.size_bytes as f64 / 1024.0
        )?;
        writeln!(f, "Storage id:        mcap (profile {})", self.profile)?;
        writeln!(f, "Duration:          {:.9}s", self.duration_s())?;
        writeln!(f, "Start:             {:.9} s", self.start_ns as f64 * 1e-9)?;
        writeln!(f, "End:               {:.9} s", self.end_ns as f64 * 1e-9)?;
        writeln!(f, "Messages:          {}", self.messages)?;
        for (i, t) in self.topics.iter().enumerate() {
            let lead = if i == 0 {
                "Topic information: "
            } else {
                "                   "
            };
            writeln!(
                f,
                "{lead}Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
                t.name, t.type_name, t.count, t.serialization_format
            )?;
        }
        Ok(())
    }
}
