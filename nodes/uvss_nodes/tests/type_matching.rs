//! A reader matches a writer only when both the topic name and the type name agree (RustDDS's
//! eighth patch, `vendor/rustdds/PATCHED.md`). Matched by name alone, every ros2-client node's
//! spinner, which reads `/clock` as `builtin_interfaces/Time`, took a simulator's
//! `rosgraph_msgs/Clock` at the control rate.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use std::time::{Duration, Instant};

use rustdds::no_key::DataReader;
use rustdds::{
    CDRDeserializerAdapter, CDRSerializerAdapter, DomainParticipant, QosPolicies, ReadCondition,
    TopicKind,
};

const CLOCK: &str = "rosgraph_msgs::msg::dds_::Clock_";
const TIME: &str = "builtin_interfaces::msg::dds_::Time_";

fn participant() -> DomainParticipant {
    common::loopback_participant()
}

fn qos() -> QosPolicies {
    common::reliable_volatile_qos(100)
}

fn reader(p: &DomainParticipant, type_name: &str) -> DataReader<u32, CDRDeserializerAdapter<u32>> {
    let topic = p
        .create_topic(
            "rt/clock".into(),
            type_name.into(),
            &qos(),
            TopicKind::NoKey,
        )
        .unwrap();
    p.create_subscriber(&qos())
        .unwrap()
        .create_datareader_no_key(&topic, None)
        .unwrap()
}

fn take(r: &mut DataReader<u32, CDRDeserializerAdapter<u32>>) -> Vec<u32> {
    let samples = r.take(100, ReadCondition::any()).unwrap();
    samples.into_iter().map(|s| s.into_value()).collect()
}

#[test]
fn a_reader_of_another_type_on_the_topic_gets_nothing() {
    let simulator = participant();
    let (same, other) = (participant(), participant());
    let mut clock_reader = reader(&same, CLOCK);
    let mut time_reader = reader(&other, TIME);
    let topic = simulator
        .create_topic("rt/clock".into(), CLOCK.into(), &qos(), TopicKind::NoKey)
        .unwrap();
    let writer = simulator
        .create_publisher(&qos())
        .unwrap()
        .create_datawriter_no_key::<u32, CDRSerializerAdapter<u32>>(&topic, None)
        .unwrap();
    // Both readers known to the simulator's participant before anything is written.
    let deadline = Instant::now() + Duration::from_secs(30);
    while simulator.count_discovered_readers("rt/clock", |_| true) < 2 {
        assert!(
            Instant::now() < deadline,
            "the readers were never discovered"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // Written until the reader of the same type has had twenty samples (those written before
    // its match, a few milliseconds after its discovery, do not reach it: volatile).
    let (mut got, mut n) = (Vec::new(), 0u32);
    while got.len() < 20 {
        assert!(
            Instant::now() < deadline,
            "the clock reader got only {got:?}"
        );
        n += 1;
        writer.write(n, None).unwrap();
        std::thread::sleep(Duration::from_millis(10));
        got.extend(take(&mut clock_reader));
    }
    assert!(got.windows(2).all(|w| w[0] < w[1]), "out of order: {got:?}");
    assert_eq!(take(&mut time_reader), Vec::<u32>::new());
}
