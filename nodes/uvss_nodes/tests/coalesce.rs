//! RustDDS's tenth patch (`vendor/rustdds/src/coalesce.rs`): the RTPS messages of one
//! participant bound for one address, gathered into one datagram.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use rustdds::coalesce::{scan, Gathered, MAX_GATHERED};

const HEADER_LEN: usize = 20;
const INFO_TS: u8 = 0x09;
const INFO_DST: u8 = 0x0e;
const HEARTBEAT: u8 = 0x07;
const DATA: u8 = 0x15;
/// INFO_TS, little-endian and invalidating: what follows has no source timestamp.
const INFO_TS_INVALIDATE: [u8; 4] = [INFO_TS, 0x03, 0, 0];

/// An RTPS header: protocol version 2.4, vendor 1.18 (RustDDS), GUID prefix of `prefix`.
fn header(prefix: u8) -> Vec<u8> {
    let mut h = b"RTPS\x02\x04\x01\x12".to_vec();
    h.extend([prefix; 12]);
    h
}

/// A little-endian submessage of kind `id` around `body`.
fn submessage(id: u8, body: &[u8]) -> Vec<u8> {
    let mut s = vec![id, 0x01];
    s.extend(u16::try_from(body.len()).unwrap().to_le_bytes());
    s.extend(body);
    s
}

fn message(prefix: u8, submessages: &[Vec<u8>]) -> Vec<u8> {
    let mut m = header(prefix);
    for s in submessages {
        m.extend(s);
    }
    m
}

fn gathered(first: &[u8]) -> Gathered {
    Gathered::new(first, scan(first).unwrap())
}

#[test]
fn messages_of_one_participant_concatenate_under_one_header() {
    let a = message(
        1,
        &[submessage(INFO_TS, &[1; 8]), submessage(DATA, &[2; 24])],
    );
    let b = message(
        1,
        &[submessage(INFO_TS, &[3; 8]), submessage(DATA, &[4; 16])],
    );
    let mut g = gathered(&a);
    assert!(g.append(&b, scan(&b).unwrap()));
    assert_eq!(g.bytes(), [&a[..], &b[HEADER_LEN..]].concat());
    assert!(scan(g.bytes()).is_some(), "the result walks as one message");
}

#[test]
fn a_message_without_a_timestamp_after_one_with_is_preceded_by_an_invalidation() {
    let a = message(
        1,
        &[submessage(INFO_TS, &[1; 8]), submessage(DATA, &[2; 24])],
    );
    let heartbeat = message(1, &[submessage(HEARTBEAT, &[5; 28])]);
    let mut g = gathered(&a);
    assert!(g.append(&heartbeat, scan(&heartbeat).unwrap()));
    assert_eq!(
        g.bytes(),
        [&a[..], &INFO_TS_INVALIDATE, &heartbeat[HEADER_LEN..]].concat()
    );
    // Without a timestamp before it, nothing is inserted.
    let mut g = gathered(&heartbeat);
    assert!(g.append(&heartbeat, scan(&heartbeat).unwrap()));
    assert_eq!(
        g.bytes(),
        [&heartbeat[..], &heartbeat[HEADER_LEN..]].concat()
    );
}

#[test]
fn a_destination_a_submessage_to_the_end_or_a_torn_message_is_not_gathered() {
    let addressed = message(
        1,
        &[submessage(INFO_DST, &[9; 12]), submessage(DATA, &[2; 24])],
    );
    assert_eq!(scan(&addressed), None);
    let mut to_the_end = message(1, &[submessage(DATA, &[2; 24])]);
    to_the_end[HEADER_LEN + 2..HEADER_LEN + 4].copy_from_slice(&[0, 0]);
    assert_eq!(scan(&to_the_end), None);
    let mut torn = message(1, &[submessage(DATA, &[2; 24])]);
    torn.pop();
    assert_eq!(scan(&torn), None);
    assert_eq!(scan(b"RTPX"), None);
}

#[test]
fn another_participant_or_an_overfull_datagram_is_refused() {
    let a = message(1, &[submessage(DATA, &[2; 24])]);
    let mut g = gathered(&a);
    let other = message(2, &[submessage(DATA, &[2; 24])]);
    assert!(!g.append(&other, scan(&other).unwrap()));
    let big = message(1, &[submessage(DATA, &[2; MAX_GATHERED - 2 * HEADER_LEN])]);
    assert!(!g.append(&big, scan(&big).unwrap()));
    assert_eq!(g.bytes(), a);
}
