#![allow(clippy::unwrap_used)]
//! A bag written by `BagWriter` reads back message for message; damaged and foreign files are
//! refused with errors naming them; an unfinished file is recovered up to its last flush.

use std::path::PathBuf;

use uvss_bag::analyze::tuning_state;
use uvss_bag::{Bag, BagError, BagWriter, Qos, TopicInfo};
use uvss_msgs::{Header, Time, TuningState};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("uvss_bag_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cdr<T: serde::Serialize>(v: &T) -> Vec<u8> {
    let mut b = vec![0, 1, 0, 0];
    b.extend(cdr_encoding::to_vec::<T, byteorder::LittleEndian>(v).unwrap());
    b
}

fn state(k: u32) -> TuningState {
    TuningState {
        header: Header {
            stamp: Time::from_nanos(u64::from(k) * 1_000_000),
            frame_id: "base_link".into(),
        },
        dof: "surge".into(),
        setpoint: if k < 10 { 0.0 } else { -1.0 },
        velocity: -0.001 * f64::from(k),
        error: 0.5,
        error_rate: -0.25,
        s: f64::from(k).sin(),
        relay: if k.is_multiple_of(2) { 1 } else { -1 },
        c: 1.0 + 0.01 * f64::from(k),
        mu: if k == 0 { f64::NAN } else { 0.8 },
        mu_max: 0.9,
        t_hyperbolic: 0.003,
        t_other: 0.001,
        cycles: k / 3,
        tuning: k > 10,
        u: -3.5,
        thrust: 12.0,
    }
}

fn topic() -> TopicInfo {
    TopicInfo {
        name: "/uuv/surge/tuning_state".into(),
        type_name: "uvss_msgs/msg/TuningState".into(),
        qos: Qos::DEFAULT,
        schema: uvss_msgs::ros2msg_schema("uvss_msgs/TuningState").unwrap(),
    }
}

#[test]
fn written_messages_read_back_with_their_values() {
    let dir = tmp("rt");
    let mut w = BagWriter::create(&dir).unwrap();
    let id = w.add_topic(&topic()).unwrap();
    for k in 0..200 {
        w.write(id, u64::from(k) * 1_000_000, 5, &cdr(&state(k)))
            .unwrap();
    }
    let summary = w.finish().unwrap();
    assert_eq!(summary.messages, 200);
    assert!(dir.join("metadata.yaml").exists());
    for path in [dir.clone(), summary.file.clone()] {
        let bag = Bag::open(&path).unwrap();
        assert_eq!(bag.profile().unwrap(), "ros2");
        let topics = bag.topics().unwrap();
        assert_eq!(topics.len(), 1);
        assert_eq!(topics[0].count, 200);
        assert_eq!(topics[0].qos_yaml, Qos::DEFAULT.to_yaml());
        let values = bag.decoded("/uuv/surge/tuning_state").unwrap();
        for (k, (t, v)) in values.iter().enumerate() {
            let got = tuning_state(v).unwrap();
            let want = state(k as u32);
            assert_eq!(*t, k as u64 * 1_000_000);
            // NaN != NaN: compare the CDR bytes.
            assert_eq!(cdr(&got), cdr(&want), "message {k}");
        }
    }
    let mut csv = Vec::new();
    let bag = Bag::open(&dir).unwrap();
    assert_eq!(
        uvss_bag::export::export_csv(&bag, "/uuv/surge/tuning_state", &mut csv).unwrap(),
        200
    );
    let csv = String::from_utf8(csv).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with(
        "log_time_ns,header.stamp.sec,header.stamp.nanosec,header.frame_id,dof,setpoint"
    ));
    assert_eq!(lines.count(), 200);
    match bag.decoded("/nope") {
        Err(BagError::UnknownTopic { available, .. }) => {
            assert_eq!(available, ["/uuv/surge/tuning_state"])
        }
        other => panic!("{other:?}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_files_are_named_errors() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("missing.mcap");
    assert!(matches!(Bag::open(&missing), Err(BagError::Missing(_))));
    let text = dir.join("text.mcap");
    std::fs::write(&text, "not an mcap file").unwrap();
    let e = Bag::open(&text).err().unwrap();
    assert!(matches!(e, BagError::NotMcap(_)));
    assert!(e.to_string().contains("text.mcap"));
    // A finished bag cut anywhere is refused as unfinished, never a panic.
    let good = tmp("cut_src");
    let mut w = BagWriter::create(&good).unwrap();
    let id = w.add_topic(&topic()).unwrap();
    for k in 0..50 {
        w.write(id, u64::from(k), 0, &cdr(&state(k))).unwrap();
    }
    let file = w.finish().unwrap().file;
    let bytes = std::fs::read(&file).unwrap();
    let cut = dir.join("cut.mcap");
    for n in [9, 100, bytes.len() / 2, bytes.len() - 1] {
        std::fs::write(&cut, &bytes[..n]).unwrap();
        assert!(
            matches!(Bag::open(&cut), Err(BagError::Unfinished(_))),
            "cut at {n}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&good);
}

#[test]
fn an_unfinished_file_recovers_to_its_last_flush() {
    let dir = tmp("crash");
    let mut w = BagWriter::create(&dir).unwrap();
    let id = w.add_topic(&topic()).unwrap();
    let file = dir.join(format!(
        "{}_0.mcap",
        dir.file_name().unwrap().to_str().unwrap()
    ));
    for k in 0..300 {
        w.write(id, u64::from(k), 0, &cdr(&state(k))).unwrap();
        if k == 199 {
            w.flush().unwrap();
        }
    }
    // The file as a SIGKILL would leave it: everything up to the flush, no summary.
    let crashed = std::fs::read(&file).unwrap();
    drop(w);
    let copy = tmp("crash_copy.mcap");
    std::fs::write(&copy, &crashed).unwrap();
    assert!(matches!(Bag::open(&copy), Err(BagError::Unfinished(_))));
    let out = tmp("recovered");
    let r = uvss_bag::recover::recover(&copy, &out).unwrap();
    assert_eq!(r.summary.messages, 200);
    let bag = Bag::open(&out).unwrap();
    let values = bag.decoded("/uuv/surge/tuning_state").unwrap();
    assert_eq!(values.len(), 200);
    for (k, (_, v)) in values.iter().enumerate() {
        assert_eq!(cdr(&tuning_state(v).unwrap()), cdr(&state(k as u32)));
    }
    for p in [dir, out, copy] {
        let _ = std::fs::remove_dir_all(&p);
        let _ = std::fs::remove_file(&p);
    }
}

#[test]
fn a_split_recording_reads_as_one_bag_here_and_in_python() {
    let dir = tmp("split");
    let mut w = BagWriter::create(&dir).unwrap();
    w.set_split(uvss_bag::write::Split {
        max_duration_ns: Some(1_000_000_000),
        max_bytes: None,
    });
    let t = w.add_topic(&topic()).unwrap();
    // 3 s of messages 10 ms apart, flushed every 0.5 s as the recorder flushes each second.
    let sent: Vec<TuningState> = (0..300).map(state).collect();
    for (k, m) in sent.iter().enumerate() {
        let ns = k as u64 * 10_000_000;
        w.write(t, ns, ns, &cdr(m)).unwrap();
        if (k + 1) % 50 == 0 {
            w.flush().unwrap();
        }
    }
    let summary = w.finish().unwrap();
    // A new file each time the open one spans a second: 0–1, 1–2, 2–2.99 s.
    let names: Vec<String> = summary
        .files
        .iter()
        .map(|f| f.path.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let stem = dir.file_name().unwrap().to_string_lossy().into_owned();
    let want: Vec<String> = (0..3).map(|i| format!("{stem}_{i}.mcap")).collect();
    assert_eq!(names, want);
    assert_eq!(
        summary.files.iter().map(|f| f.messages).collect::<Vec<_>>(),
        [100, 100, 100]
    );
    assert_eq!(summary.files[1].start_ns, 1_000_000_000);
    let meta = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    for n in &names {
        assert_eq!(
            meta.matches(n.as_str()).count(),
            2,
            "{n} in relative_file_paths and files"
        );
    }

    // Read back as one bag: every message in order, counts over every file.
    let bag = Bag::open(&dir).unwrap();
    assert_eq!(bag.files().len(), 3);
    assert_eq!(bag.topics().unwrap()[0].count, 300);
    let stats = bag.stats().unwrap();
    assert_eq!(
        (
            stats.message_count,
            stats.message_start_time,
            stats.message_end_time
        ),
        (300, 0, 2_990_000_000)
    );
    let back: Vec<TuningState> = bag
        .decoded(&topic().name)
        .unwrap()
        .iter()
        .map(|(_, v)| tuning_state(v).unwrap())
        .collect();
    assert_eq!(back.len(), 300);
    for (a, b) in back.iter().zip(&sent) {
        assert_eq!(
            (a.header.stamp, a.c, a.cycles),
            (b.header.stamp, b.c, b.cycles)
        );
    }

    // Python: rosbags on the directory and on the files, mcap on each file.
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/peer/read_bag.py");
    let mut args = vec![dir.to_str().unwrap().to_string(), topic().name];
    args.extend(
        summary
            .files
            .iter()
            .map(|f| f.path.to_str().unwrap().to_string()),
    );
    let out = std::process::Command::new("python3")
        .arg(script)
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for reader in ["mcap_file", "rosbags_dir", "rosbags_file"] {
        assert_eq!(json[reader]["counts"][&topic().name], 300, "{reader}");
        let rows = json[reader]["tuning"].as_array().unwrap();
        let stamps: Vec<u64> = rows.iter().map(|r| r[0].as_u64().unwrap()).collect();
        let want: Vec<u64> = sent.iter().map(|m| m.header.stamp.nanos()).collect();
        assert_eq!(stamps, want, "{reader}: every message once, in order");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
