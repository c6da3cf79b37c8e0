//! A service reply waits until its client can receive it.
//!
//! A client sends its request as soon as its request writer has matched the server; the server
//! discovers the client's reply reader on its own schedule, sometimes later. A reliable volatile
//! writer sends a reader nothing written before they matched, so a reply written in that gap
//! never arrives and the call times out (a parameter call to a composed velocity controller,
//! once in a CI run). ROS 2's rmw layers hold the reply until the client's reader is there;
//! this is that rule for the parameter services ros2-client serves for every node.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use futures::{future::BoxFuture, StreamExt};
use ros2_client::{service::ReplyWriter, MessageInfo};
use rustdds::GUID;

/// How long a reply waits for its client's reader before it is written anyway (and lost if the
/// reader is still not there): discovery on one host takes milliseconds.
pub const REPLY_WAIT: Duration = Duration::from_secs(1);

/// The DDS participant a GUID or a GID belongs to: its first twelve bytes.
const PREFIX_LEN: usize = 12;

/// Replies of this process written after [`REPLY_WAIT`] without their client's reader.
static UNHELD: AtomicU64 = AtomicU64::new(0);

/// How many replies of this process went out without their client's reader matched.
pub fn replies_without_reader() -> u64 {
    UNHELD.load(Ordering::Relaxed)
}

/// The reader a reply is for, as far as the request tells.
#[derive(Debug, PartialEq)]
enum Client {
    /// Fast DDS's clients name their reply reader in the request's related sample identity.
    Reader([u8; 16]),
    /// Any other client (ros2-client's, Cyclone DDS's): some reader of the participant whose
    /// writer sent the request. A second client of the same service in that participant
    /// already counts, so for such a client the reply is not held.
    Participant([u8; PREFIX_LEN]),
}

impl Client {
    fn of(request: &MessageInfo) -> Client {
        let writer = request.publisher_gid().to_bytes16();
        let mut participant = [0; PREFIX_LEN];
        participant.copy_from_slice(&writer[..PREFIX_LEN]);
        let named = request
            .related_request_id()
            .map(|id| id.writer_gid.to_bytes16());
        match named {
            Some(reader) if reader[..PREFIX_LEN] == participant && is_reader(&reader) => {
                Client::Reader(reader)
            }
            _ => Client::Participant(participant),
        }
    }

    fn is(&self, reader: &GUID) -> bool {
        let guid = reader.to_bytes();
        match self {
            Client::Reader(wanted) => guid == *wanted,
            Client::Participant(prefix) => guid[..PREFIX_LEN] == prefix[..],
        }
    }
}

/// Whether a GUID's entity kind (its last byte, RTPS 9.3.1.2) is a reader's, user or built-in.
fn is_reader(guid: &[u8; 16]) -> bool {
    matches!(guid[15], 0x04 | 0x07 | 0xc4 | 0xc7)
}

/// Resolves once `replies` is matched with the reader of the client that wrote `request` (the
/// request's DDS writer names its participant: the request id is the client's to choose), or
/// after [`REPLY_WAIT`], said on stderr and counted in [`replies_without_reader`].
pub fn until_client_listens<'a>(
    request: &'a MessageInfo,
    replies: &'a dyn ReplyWriter,
) -> BoxFuture<'a, ()> {
    let client = Client::of(request);
    Box::pin(async move {
        let listening = || replies.matched_readers().iter().any(|r| client.is(r));
        // Each match is followed by a status event, and a check after every event sees it.
        let mut events = replies.status_events();
        let matched = async {
            while !listening() {
                if events.next().await.is_none() {
                    return;
                }
            }
        };
        if tokio::time::timeout(REPLY_WAIT, matched).await.is_err() {
            UNHELD.fetch_add(1, Ordering::Relaxed);
            eprintln!(
                "a parameter service reply waited {} s for its client's reader ({client:?}) and \
                 went without it",
                REPLY_WAIT.as_secs_f64()
            );
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::{gid::Gid, RmwRequestId};

    fn info(writer: [u8; 16], related: Option<[u8; 16]>) -> MessageInfo {
        MessageInfo::new(
            None,
            None,
            1,
            Gid::from(writer),
            related.map(|r| RmwRequestId {
                writer_gid: Gid::from(r),
                sequence_number: 1,
            }),
        )
    }

    fn guid(prefix: u8, entity_kind: u8) -> [u8; 16] {
        let mut g = [prefix; 16];
        g[15] = entity_kind;
        g
    }

    #[test]
    fn a_request_naming_its_reply_reader_waits_for_that_reader() {
        let reader = guid(1, 0x04);
        let client = Client::of(&info(guid(1, 0x03), Some(reader)));
        assert_eq!(client, Client::Reader(reader));
        assert!(client.is(&GUID::from_bytes(reader)));
        assert!(!client.is(&GUID::from_bytes(guid(1, 0x07))));
    }

    #[test]
    fn any_other_request_waits_for_a_reader_of_its_participant() {
        // Itself (ros2-client), a writer, another participant's reader, nothing.
        for related in [
            Some(guid(1, 0x03)),
            Some(guid(1, 0x02)),
            Some(guid(2, 0x04)),
            None,
        ] {
            let client = Client::of(&info(guid(1, 0x03), related));
            assert_eq!(client, Client::Participant([1; PREFIX_LEN]), "{related:?}");
            assert!(client.is(&GUID::from_bytes(guid(1, 0x07))));
            assert!(!client.is(&GUID::from_bytes(guid(2, 0x04))));
        }
    }
}
