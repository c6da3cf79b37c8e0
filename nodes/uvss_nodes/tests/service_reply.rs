//! A service's reply reaches its client even when the server answered before it had matched
//! the client's reply reader (RustDDS's eighth patch, `vendor/rustdds/PATCHED.md`). A client
//! sends its request once its own side has matched the server; the server's discovery of the
//! client's reader can come later, and a volatile writer sends a newly matched reader nothing
//! written before the match: the reply was lost and the call timed out (a parameter service
//! call of a composed velocity controller, once in a CI run). Here the order is forced: the
//! reply is written before the client's reader exists.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use std::time::{Duration, Instant};

use rustdds::no_key::{DataReader, DataWriter};
use rustdds::{
    CDRDeserializerAdapter, CDRSerializerAdapter, DataWriterStatus, DomainParticipant, QosPolicies,
    RTPSEntity, ReadCondition, SampleIdentity, SequenceNumber, StatusEvented, TopicKind,
    WriteOptionsBuilder, GUID,
};

fn participant() -> DomainParticipant {
    common::loopback_participant()
}

fn qos() -> QosPolicies {
    common::reliable_volatile_qos(10)
}

fn write(writer: &DataWriter<u32, CDRSerializerAdapter<u32>>, value: u32, to: Option<GUID>) {
    let options = WriteOptionsBuilder::new()
        .related_sample_identity_opt(to.map(|writer_guid| SampleIdentity {
            writer_guid,
            sequence_number: SequenceNumber::from(1),
        }))
        .build();
    writer.write_with_options(value, options).unwrap();
}

#[test]
fn a_reply_written_before_the_client_reader_matched_reaches_it() {
    let server = participant();
    let client = participant();
    let reply_topic = |p: &DomainParticipant| {
        p.create_topic(
            "rr/reply_test/reply".to_string(),
            "u32".to_string(),
            &qos(),
            TopicKind::NoKey,
        )
        .unwrap()
    };
    let replies: DataWriter<u32, CDRSerializerAdapter<u32>> = server
        .create_publisher(&qos())
        .unwrap()
        .create_datawriter_no_key(&reply_topic(&server), None)
        .unwrap();
    // The client's request writer: the identity a reply names.
    let request_topic = client
        .create_topic(
            "rq/reply_test/request".to_string(),
            "u32".to_string(),
            &qos(),
            TopicKind::NoKey,
        )
        .unwrap();
    let requests: DataWriter<u32, CDRSerializerAdapter<u32>> = client
        .create_publisher(&qos())
        .unwrap()
        .create_datawriter_no_key(&request_topic, None)
        .unwrap();
    // A writer of a participant that is not there.
    let mut other = requests.guid().to_bytes();
    other[0] ^= 0xff;
    let someone_else = GUID::from_bytes(other);

    // Before the client's reply reader exists: a plain sample, the reply, a reply to another.
    write(&replies, 1, None);
    write(&replies, 2, Some(requests.guid()));
    write(&replies, 3, Some(someone_else));

    let mut reader: DataReader<u32, CDRDeserializerAdapter<u32>> = client
        .create_subscriber(&qos())
        .unwrap()
        .create_datareader_no_key(&reply_topic(&client), None)
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while !matches!(
        replies.try_recv_status(),
        Some(DataWriterStatus::PublicationMatched { .. })
    ) {
        assert!(
            Instant::now() < deadline,
            "the client's reader never matched"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // After the match: delivered as always.
    write(&replies, 4, None);

    let mut got = Vec::new();
    while got.len() < 2 {
        assert!(Instant::now() < deadline, "received only {got:?}");
        got.extend(
            reader
                .take(10, ReadCondition::any())
                .unwrap()
                .into_iter()
                .map(|s| s.into_value()),
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // The reply, kept for its client; the others written before the match were not for it.
    assert_eq!(got, vec![2, 4]);
}
