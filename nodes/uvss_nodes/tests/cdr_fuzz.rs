//! Decoding what the network sends: every message type a uvss node receives, decoded with the
//! CDR decoder ros2-client uses (RustDDS's), from seeded random bytes, every truncation and
//! single-bit flips of valid encodings. The decoder may refuse an input; it must not panic, and
//! valid encodings round-trip. Also the parameter-file parser on random text.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use rustdds::serialization::{deserialize_from_cdr_with_rep_id, to_writer_with_rep_id};
use rustdds::RepresentationIdentifier;
use serde::de::DeserializeOwned;
use serde::Serialize;
use uvss_msgs::*;

use uvss_core::rng::{fuzz_cases, Rng};

fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    let mut out = Vec::new();
    to_writer_with_rep_id(&mut out, value, RepresentationIdentifier::CDR_LE).unwrap();
    out
}

fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Option<T> {
    deserialize_from_cdr_with_rep_id::<T>(bytes, RepresentationIdentifier::CDR_LE)
        .ok()
        .map(|(v, _)| v)
}

fn must_not_panic<T: DeserializeOwned>(name: &str, bytes: &[u8]) {
    let result = std::panic::catch_unwind(|| {
        let _ = decode::<T>(bytes);
    });
    assert!(
        result.is_ok(),
        "{name}: the decoder panicked on {bytes:02x?}"
    );
}

fn fuzz<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(
    name: &str,
    sample: T,
    seed: u64,
) {
    let valid = encode(&sample);
    assert_eq!(
        decode::<T>(&valid).as_ref(),
        Some(&sample),
        "{name}: round trip"
    );
    for n in 0..valid.len() {
        must_not_panic::<T>(name, &valid[..n]);
    }
    let mut rng = Rng::new(seed);
    for _ in 0..fuzz_cases(2_000) {
        let mut flipped = valid.clone();
        let bit = rng.below(8 * flipped.len());
        flipped[bit / 8] ^= 1 << (bit % 8);
        must_not_panic::<T>(name, &flipped);
    }
    for _ in 0..fuzz_cases(10_000) {
        must_not_panic::<T>(name, &rng.bytes(256));
    }
}

fn header() -> Header {
    Header {
        stamp: Time { sec: 3, nanosec: 7 },
        frame_id: "base_link".into(),
    }
}

#[test]
fn every_received_message_type_survives_arbitrary_bytes() {
    let twist = Twist {
        linear: Vector3 {
            x: -1.0,
            y: 0.5,
            z: 0.25,
        },
        angular: Vector3 {
            x: 0.0,
            y: 0.1,
            z: 0.3,
        },
    };
    fuzz("Twist", twist, 1);
    fuzz(
        "TwistStamped",
        TwistStamped {
            header: header(),
            twist,
        },
        2,
    );
    fuzz(
        "PoseStamped",
        PoseStamped {
            header: header(),
            pose: Pose {
                position: Point {
                    x: 1.0,
                    y: 2.0,
                    z: 3.0,
                },
                orientation: Quaternion::default(),
            },
        },
        3,
    );
    fuzz(
        "Odometry",
        Odometry {
            header: header(),
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: Pose::default(),
                covariance: [0.5; 36],
            },
            twist: TwistWithCovariance {
                twist,
                covariance: [0.25; 36],
            },
        },
        4,
    );
    fuzz(
        "Clock",
        Clock {
            clock: Time { sec: 1, nanosec: 2 },
        },
        5,
    );
    fuzz(
        "DofFeedback",
        DofFeedback {
            header: header(),
            step: 9,
            velocity: -0.5,
            acceleration: 1.5,
            thrust: 300.0,
            rotor_speed: 20.0,
            velocity_measured: true,
            acceleration_measured: false,
            saturated: true,
        },
        6,
    );
    fuzz(
        "ControlSignal",
        ControlSignal {
            header: header(),
            step: 9,
            u: 12.5,
        },
        7,
    );
    fuzz(
        "ThrusterCommand",
        ThrusterCommand {
            header: header(),
            step: 9,
            command: 48.0,
            saturated: true,
        },
        8,
    );
    fuzz(
        "TuningState",
        TuningState {
            header: header(),
            dof: "surge".into(),
            c: 8.3,
            mu: 0.88,
            relay: -1,
            cycles: 3,
            tuning: true,
            ..TuningState::default()
        },
        9,
    );
    fuzz(
        "ThrusterState",
        ThrusterState {
            header: header(),
            dof: "yaw".into(),
            parameters: vec![1.0, 2.0, 3.0],
            adapting: true,
            ..ThrusterState::default()
        },
        10,
    );
    fuzz(
        "Log",
        Log {
            level: 30,
            name: "n".into(),
            msg: "m".into(),
            file: "f".into(),
            function: "g".into(),
            line: 4,
            ..Log::default()
        },
        11,
    );
}

#[test]
fn the_parameter_file_parser_survives_arbitrary_text() {
    let valid = uvss_core::param_file::render_vehicle_set(&uvss_core::presets::paper(
        uvss_core::presets::PaperVehicle::Light,
        uvss_core::presets::DragLaw::Quadratic,
    ))
    .unwrap();
    let defaults = uvss_core::presets::by_name("paper_light").unwrap();
    let mut rng = Rng::new(12);
    let mut inputs: Vec<String> = (0..valid.len())
        .step_by(97)
        .map(|n| valid[..n].to_string())
        .collect();
    for _ in 0..fuzz_cases(2_000) {
        let mut b = valid.clone().into_bytes();
        let at = rng.below(b.len());
        let alphabet = b" :-[]{}\n\t.e0x*&!|>'\"#%@";
        b[at] = alphabet[rng.below(alphabet.len())];
        inputs.push(String::from_utf8_lossy(&b).into_owned());
        inputs.push(String::from_utf8_lossy(&rng.bytes(200)).into_owned());
    }
    for text in &inputs {
        let result = std::panic::catch_unwind(|| {
            if let Ok(file) = uvss_core::param_file::ParamFile::parse("fuzz", text) {
                let _ = file.vehicle_set(&defaults);
                let _ = file.suite("plant_simulator");
            }
        });
        assert!(result.is_ok(), "the parameter parser panicked on {text:?}");
    }
}
