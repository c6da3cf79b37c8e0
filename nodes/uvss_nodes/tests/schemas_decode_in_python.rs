//! The ros2msg schemas and the CDR the suite writes are what the MCAP ecosystem reads: every type
//! the suite publishes or records (each type of its topic table, and `/rosout`'s), filled with a
//! value of its own in every field and encoded as RustDDS encodes it on the wire (with the 4-byte
//! encapsulation header a bag stores), decodes with mcap-ros2-support
//! (`tests/peer/decode_ros2msg.py`) from `uvss_msgs::ros2msg_schema` alone, to the values that
//! were written, field for field.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;
mod sample;

use rustdds::serialization::to_writer_with_rep_id;
use rustdds::RepresentationIdentifier;
use serde::{de::DeserializeOwned, Serialize};
use uvss_msgs::*;

fn decoded_by_python<T: Serialize + RosMessage>(value: &T) -> serde_json::Value {
    let test = format!("{}-{}", T::PACKAGE, T::NAME);
    let dir = std::env::temp_dir().join(format!("uvss-schema-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let full = format!("{}/{}", T::PACKAGE, T::NAME);
    let schema = dir.join("schema.msg");
    std::fs::write(&schema, ros2msg_schema(&full).unwrap()).unwrap();
    let mut bytes = vec![0u8, 1, 0, 0];
    to_writer_with_rep_id(&mut bytes, value, RepresentationIdentifier::CDR_LE).unwrap();
    let data = dir.join("message.cdr");
    std::fs::write(&data, bytes).unwrap();
    let out = common::python_peer(
        "decode_ros2msg.py",
        &[&full, schema.to_str().unwrap(), data.to_str().unwrap()],
    );
    assert!(
        out.status.success(),
        "{full}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `T` with a value of its own in every field decodes in Python to those values; its
/// `pkg/msg/Type`.
fn round_trip<T: Serialize + DeserializeOwned + RosMessage>() -> String {
    let value: T = sample::value();
    let written = serde_json::to_value(&value).unwrap();
    let read = decoded_by_python(&value);
    assert_eq!(read, written, "{}/{}", T::PACKAGE, T::NAME);
    format!("{}/msg/{}", T::PACKAGE, T::NAME)
}

#[test]
fn every_published_type_decodes_from_its_schema_field_for_field() {
    let checked = [
        round_trip::<Twist>(),
        round_trip::<PoseStamped>(),
        round_trip::<TwistStamped>(),
        round_trip::<Odometry>(),
        round_trip::<Imu>(),
        round_trip::<Clock>(),
        round_trip::<WrenchStamped>(),
        round_trip::<Float64>(),
        round_trip::<Float64MultiArray>(),
        round_trip::<TfMessage>(),
        round_trip::<Log>(),
        round_trip::<TuningState>(),
        round_trip::<ThrusterState>(),
        round_trip::<ControlSignal>(),
        round_trip::<ThrusterCommand>(),
        round_trip::<DofFeedback>(),
        round_trip::<DiagnosticArray>(),
    ];
    let table = uvss_nodes::ros::topics::suite_topics();
    let rosout = uvss_nodes::ros::topics::rosout();
    for t in table.iter().chain([&rosout]) {
        assert!(
            checked.iter().any(|c| c == t.type_name),
            "{} ({}) is not checked",
            t.type_name,
            t.name
        );
    }
}
