//! `uvss bag recover`: the readable prefix of an unfinished MCAP file (a recorder killed
//! between flushes) as a clean bag with summary and metadata.yaml.

use std::collections::HashMap;
use std::path::Path;

use crate::qos::Qos;
use crate::read::{topic_of, Bag};
use crate::write::{BagSummary, BagWriter, TopicInfo};
use crate::BagError;

/// What a recovery kept.
#[derive(Debug)]
pub struct Recovered {
    pub summary: BagSummary,
    /// Why reading stopped, if it stopped before the end of the file.
    pub stopped_by: Option<String>,
}

/// Copy every message of `file` up to the first damaged record into a new bag directory `out`.
pub fn recover(file: &Path, out: &Path) -> Result<Recovered, BagError> {
    let bag = Bag::open_unchecked(file)?;
    let mut writer = BagWriter::create(out)?;
    let mut ids = HashMap::new();
    let mut stopped_by = None;
    for m in bag.messages_lenient()? {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                stopped_by = Some(e.to_string());
                break;
            }
        };
        let id = match ids.get(&(m.file_index, m.channel.id)) {
            Some(&id) => id,
            None => {
                let t = topic_of(&m.channel);
                let info = TopicInfo {
                    qos: Qos::from_yaml(&t.qos_yaml).unwrap_or(Qos::DEFAULT),
                    name: t.name,
                    type_name: t.type_name,
                    schema: t.schema,
                };
                let id = writer.add_topic(&info)?;
                ids.insert((m.file_index, m.channel.id), id);
                id
            }
        };
        writer.write(id, m.log_ns, m.publish_ns, &m.data)?;
    }
    Ok(Recovered {
        summary: writer.finish()?,
        stopped_by,
    })
}
