//! The ros2msg schemas and the CDR the suite writes are what the MCAP ecosystem reads: each
//! message type, encoded as RustDDS encodes it on the wire (with the 4-byte encapsulation
//! header a bag stores), decodes with mcap-ros2-support (`tests/peer/decode_ros2msg.py`) from
//! `uvss_msgs::ros2msg_schema` alone, to the values that were written.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use rustdds::serialization::to_writer_with_rep_id;
use rustdds::RepresentationIdentifier;
use serde::Serialize;
use uvss_msgs::*;

fn decoded_by_python<T: Serialize + RosMessage>(value: &T, test: &str) -> serde_json::Value {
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

fn header() -> Header {
    Header {
        stamp: Time {
            sec: 12,
            nanosec: 345,
        },
        frame_id: "odom".into(),
    }
}

#[test]
fn every_published_type_decodes_from_its_schema() {
    let t = TuningState {
        header: header(),
        dof: "yaw".into(),
        setpoint: 0.3,
        c: 7.5,
        mu: 0.91,
        relay: 1,
        cycles: 40,
        tuning: true,
        u: -3.25,
        thrust: 12.0,
        ..TuningState::default()
    };
    let j = decoded_by_python(&t, "tuning");
    assert_eq!(
        (
            j["dof"].as_str(),
            j["c"].as_f64(),
            j["mu"].as_f64(),
            j["relay"].as_i64(),
            j["cycles"].as_u64(),
            j["tuning"].as_bool()
        ),
        (
            Some("yaw"),
            Some(7.5),
            Some(0.91),
            Some(1),
            Some(40),
            Some(true)
        )
    );
    assert_eq!(j["header"]["stamp"]["nanosec"].as_u64(), Some(345));

    let s = ThrusterState {
        header: header(),
        dof: "surge".into(),
        voltage: 48.0,
        parameters: vec![0.1, 0.2, 0.3],
        adapting: true,
        ..ThrusterState::default()
    };
    let j = decoded_by_python(&s, "thruster");
    assert_eq!(j["parameters"], serde_json::json!([0.1, 0.2, 0.3]));
    assert_eq!(j["voltage"].as_f64(), Some(48.0));

    let mut cov = [0.0; 36];
    cov[35] = 9.0;
    let o = Odometry {
        header: header(),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point {
                    x: 1.0,
                    y: -2.0,
                    z: 0.5,
                },
                orientation: Quaternion::default(),
            },
            covariance: cov,
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3 {
                    x: -1.0,
                    y: 0.0,
                    z: 0.0,
                },
                angular: Vector3 {
                    x: 0.0,
                    y: 0.0,
                    z: 0.3,
                },
            },
            covariance: [0.0; 36],
        },
    };
    let j = decoded_by_python(&o, "odometry");
    assert_eq!(j["pose"]["pose"]["position"]["y"].as_f64(), Some(-2.0));
    assert_eq!(j["pose"]["covariance"][35].as_f64(), Some(9.0));
    assert_eq!(j["twist"]["twist"]["angular"]["z"].as_f64(), Some(0.3));
    assert_eq!(j["child_frame_id"].as_str(), Some("base_link"));

    let f = DofFeedback {
        header: header(),
        step: 12_000,
        velocity: -0.5,
        acceleration: 2.0,
        thrust: 100.0,
        rotor_speed: 30.0,
        velocity_measured: true,
        acceleration_measured: false,
        saturated: true,
    };
    let j = decoded_by_python(&f, "feedback");
    assert_eq!(
        (j["step"].as_u64(), j["rotor_speed"].as_f64()),
        (Some(12_000), Some(30.0))
    );
    assert_eq!(
        (
            j["velocity_measured"].as_bool(),
            j["acceleration_measured"].as_bool(),
            j["saturated"].as_bool()
        ),
        (Some(true), Some(false), Some(true))
    );

    let tf = TfMessage {
        transforms: vec![TransformStamped {
            header: header(),
            child_frame_id: "base_link".into(),
            transform: Transform::default(),
        }],
    };
    let j = decoded_by_python(&tf, "tf");
    assert_eq!(
        j["transforms"][0]["transform"]["rotation"]["w"].as_f64(),
        Some(1.0)
    );

    let c = Clock {
        clock: Time { sec: 4, nanosec: 2 },
    };
    assert_eq!(
        decoded_by_python(&c, "clock")["clock"]["sec"].as_i64(),
        Some(4)
    );
}
