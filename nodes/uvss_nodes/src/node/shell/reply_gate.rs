//! A service reply waits until its client can receive it.
//!
//! A client sends its request as soon as its request writer has matched the server; the server
//! discovers the client's reply reader on its own schedule, sometimes later. A reliable volatile
//! writer sends a reader nothing written before they matched, so a reply written in that gap
//! never arrives and the call times out (a parameter call to a composed velocity controller,
//! once in a CI run). ROS 2's rmw layers hold the reply until the client's reader is there;
//! this is that rule for the parameter services ros2-client serves for every node.

use std::time::Duration;

use futures::{future::BoxFuture, StreamExt};
use ros2_client::{service::ReplyWriter, MessageInfo};

/// How long a reply waits for its client's reader before it is written anyway (and lost if the
/// reader is still not there): discovery on one host takes milliseconds.
pub const REPLY_WAIT: Duration = Duration::from_secs(1);

/// The DDS participant a GUID or a GID belongs to: its first twelve bytes.
const PREFIX_LEN: usize = 12;

/// Resolves once `replies` is matched with a reader of the participant that wrote `request`
/// (the request's DDS writer: the client's request id is the client's to choose), or after
/// [`REPLY_WAIT`].
pub fn until_client_listens<'a>(
    request: &'a MessageInfo,
    replies: &'a dyn ReplyWriter,
) -> BoxFuture<'a, ()> {
    let gid = request.publisher_gid();
    let client = gid.as_bytes()[..PREFIX_LEN].to_vec();
    Box::pin(async move {
        let listening = || {
            replies
                .matched_readers()
                .iter()
                .any(|reader| reader.to_bytes()[..PREFIX_LEN] == client[..])
        };
        // Each match is followed by a status event, and a check after every event sees it.
        let mut events = replies.status_events();
        let matched = async {
            while !listening() {
                if events.next().await.is_none() {
                    return;
                }
            }
        };
        let _ = tokio::time::timeout(REPLY_WAIT, matched).await;
    })
}
