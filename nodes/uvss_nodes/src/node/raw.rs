//! Messages as their CDR bytes, undecoded: what the recorder stores and the player sends. Any
//! ROS 2 type goes through the same reader and writer; only the topic's type name differs.

use anyhow::{anyhow, Result};
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{MessageTypeName, Name, QosProfile};
use rustdds::no_key::{self, DataReader, DataWriter};
use rustdds::RepresentationIdentifier;
use uvss_bag::Qos;

use crate::node::shell::Shell;

/// One message: the 4-byte encapsulation header (representation, options), then the body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawCdr(pub Vec<u8>);

/// (De)serializer adapter that copies bytes: plain CDR, either byte order, in; little-endian
/// CDR out.
pub struct RawAdapter;

/// The adapter's error: a sample the player cannot send as it is.
#[derive(Debug)]
pub struct RawError(String);

impl std::fmt::Display for RawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RawError {}

const ENCODINGS: [RepresentationIdentifier; 2] = [
    RepresentationIdentifier::CDR_LE,
    RepresentationIdentifier::CDR_BE,
];

impl no_key::DeserializerAdapter<RawCdr> for RawAdapter {
    type Error = RawError;
    type Decoded = RawCdr;

    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &ENCODINGS
    }

    fn transform_decoded(decoded: RawCdr) -> RawCdr {
        decoded
    }
}

/// The decoder of [`RawAdapter`]: puts the header RustDDS took off back in front. RTPS 2.3
/// senders set the options to zero and receivers ignore them, so `00 00` is what was sent by
/// every RTPS 2.3 writer.
#[derive(Clone)]
pub struct RawDecoder;

impl<'de> no_key::Decode<'de, RawCdr> for RawDecoder {
    type Error = RawError;

    fn decode_bytes(
        self,
        input: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<RawCdr, RawError> {
        let id = if encoding == RepresentationIdentifier::CDR_LE {
            1
        } else {
            0
        };
        let mut out = Vec::with_capacity(input.len() + 4);
        out.extend_from_slice(&[0, id, 0, 0]);
        out.extend_from_slice(input);
        Ok(RawCdr(out))
    }
}

impl no_key::DefaultDecoder<RawCdr> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

impl no_key::SerializerAdapter<RawCdr> for RawAdapter {
    type Error = RawError;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }

    fn to_bytes(value: &RawCdr) -> Result<rustdds::bytes::Bytes, RawError> {
        match value.0.get(..2) {
            Some([0, 1]) => Ok(rustdds::bytes::Bytes::copy_from_slice(&value.0[4..])),
            _ => Err(RawError(
                "only little-endian plain CDR (header 00 01) can be sent".into(),
            )),
        }
    }
}

/// Samples a raw reader keeps until taken: a burst of several seconds at 1 kHz, and a bound on
/// memory when the taker cannot keep up.
pub const READER_DEPTH: usize = 5000;

/// A reader handing over the CDR bytes it received.
pub type RawReader = DataReader<RawCdr, RawAdapter>;

/// The ROS profile of a recorded QoS; readers keep the last [`READER_DEPTH`] samples.
pub fn profile(q: &Qos, reader: bool) -> QosProfile {
    let p = QosProfile::subscription_default()
        .durability(if q.transient_local {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        })
        .history(match (reader, q.depth) {
            (true, _) => History::KeepLast {
                depth: READER_DEPTH,
            },
            (false, Some(depth)) => History::KeepLast {
                depth: depth as usize,
            },
            (false, None) => History::KeepAll,
        });
    if q.reliable {
        p.reliability_reliable(WhenFull::DEFAULT)
    } else {
        p.reliability(Reliability::BestEffort)
    }
}

/// `pkg/msg/Type` as ros2-client's type name.
fn type_name(full: &str) -> Result<MessageTypeName> {
    match full.split('/').collect::<Vec<_>>().as_slice() {
        [pkg, "msg", name] => Ok(MessageTypeName::new(pkg, name)),
        _ => Err(anyhow!("`{full}` is not a pkg/msg/Type name")),
    }
}

fn topic(shell: &Shell, name: &str, full_type: &str, qos: &QosProfile) -> Result<rustdds::Topic> {
    let ros_name = Name::parse(name).map_err(|e| anyhow!("topic name `{name}`: {e:?}"))?;
    shell
        .node
        .borrow()
        .create_topic(&ros_name, type_name(full_type)?, qos)
        .map_err(|e| anyhow!("topic {name}: {e:?}"))
}

/// A reader of absolute topic `name` of type `pkg/msg/Type` handing over the bytes received.
pub fn reader(shell: &Shell, name: &str, full_type: &str, qos: &Qos) -> Result<RawReader> {
    let profile = profile(qos, true);
    let topic = topic(shell, name, full_type, &profile)?;
    let subscriber = shell
        .context
        .domain_participant()
        .create_subscriber(&(&profile).into())
        .map_err(|e| anyhow!("subscriber for {name}: {e:?}"))?;
    subscriber
        .create_datareader_no_key::<RawCdr, RawAdapter>(&topic, Some((&profile).into()))
        .map_err(|e| anyhow!("reader of {name}: {e:?}"))
}

/// A writer of absolute topic `name` sending recorded bytes as they are.
pub fn writer(
    shell: &Shell,
    name: &str,
    full_type: &str,
    qos: &Qos,
) -> Result<DataWriter<RawCdr, RawAdapter>> {
    let profile = profile(qos, false);
    let topic = topic(shell, name, full_type, &profile)?;
    let publisher = shell
        .context
        .domain_participant()
        .create_publisher(&(&profile).into())
        .map_err(|e| anyhow!("publisher for {name}: {e:?}"))?;
    publisher
        .create_datawriter_no_key::<RawCdr, RawAdapter>(&topic, Some((&profile).into()))
        .map_err(|e| anyhow!("writer of {name}: {e:?}"))
}

/// Nanoseconds of a DDS timestamp (seconds and 2⁻³² fractions).
pub fn timestamp_ns(t: rustdds::Timestamp) -> u64 {
    let ticks = t.to_ticks();
    (ticks >> 32) * 1_000_000_000 + (((ticks & 0xffff_ffff) * 1_000_000_000) >> 32)
}

/// Readers matched to `writer` so far, from its status events; `known` carries the count
/// between calls (events report changes).
pub fn matched_readers(writer: &DataWriter<RawCdr, RawAdapter>, known: &mut i32) -> usize {
    use rustdds::{DataWriterStatus, StatusEvented};
    while let Some(status) = writer.try_recv_status() {
        if let DataWriterStatus::PublicationMatched { current, .. } = status {
            *known = current.count();
        }
    }
    (*known).max(0) as usize
}
