#![allow(clippy::unwrap_used)]
//! What the bag tools read from files: the schema-driven CDR decoder for every type uvss knows,
//! the MCAP reader on damaged copies of the reference bag, and the `.msg` parser, on seeded
//! random and mutated input. Refusals are fine; a panic is a failure. `UVSS_FUZZ_SCALE=N` runs
//! N times as many cases.

use uvss_bag::cdr::Decoder;
use uvss_bag::Bag;
use uvss_core::rng::{fuzz_cases, Rng};

fn no_panic(what: &str, f: impl FnOnce() + std::panic::UnwindSafe) {
    assert!(std::panic::catch_unwind(f).is_ok(), "panicked on {what}");
}

#[test]
fn the_schema_decoder_survives_arbitrary_bytes_for_every_type() {
    let mut rng = Rng::new(21);
    let types: Vec<String> = uvss_msgs::STANDARD_DEFINITIONS
        .iter()
        .map(|(n, _)| n.to_string())
        .chain(
            uvss_msgs::DEFINITIONS
                .iter()
                .map(|(n, _)| format!("uvss_msgs/{n}")),
        )
        .collect();
    for t in &types {
        let schema = uvss_msgs::ros2msg_schema(t).unwrap();
        let full = t.replacen('/', "/msg/", 1);
        let d = Decoder::new(&full, &schema).unwrap();
        for _ in 0..fuzz_cases(3_000) {
            let mut b = vec![0, 1, 0, 0];
            b.extend(rng.bytes(300));
            no_panic(t, || {
                if let Ok(v) = d.decode(&b) {
                    let _ = v.flatten();
                }
            });
        }
    }
}

#[test]
fn the_bag_reader_survives_damaged_files() {
    let reference = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../bags/paper_light/paper_light_0.mcap");
    let good = std::fs::read(&reference).unwrap();
    let dir = std::env::temp_dir().join(format!("uvss-bagfuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("damaged.mcap");
    let mut rng = Rng::new(22);
    for case in 0..fuzz_cases(60) {
        let mut b = good.clone();
        match case % 3 {
            0 => b.truncate(rng.below(b.len())),
            1 => {
                for _ in 0..1 + rng.below(20) {
                    let i = rng.below(b.len());
                    b[i] ^= 1 << rng.below(8);
                }
            }
            _ => {
                let i = rng.below(b.len());
                let junk = rng.bytes(64);
                b.splice(i..(i + junk.len()).min(b.len()), junk);
            }
        }
        std::fs::write(&file, &b).unwrap();
        let path = file.clone();
        no_panic(&format!("damaged file case {case}"), move || {
            if let Ok(bag) = Bag::open(&path) {
                let _ = bag.topics();
                let _ = uvss_bag::analyze::analyze(&bag);
                let _ = bag.decoded("/uuv/odometry");
            }
            if let Ok(bag) = Bag::open_unchecked(&path) {
                if let Ok(messages) = bag.messages_lenient() {
                    for m in messages.take(50_000) {
                        if m.is_err() {
                            break;
                        }
                    }
                }
            }
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_msg_parser_survives_arbitrary_text() {
    let mut rng = Rng::new(23);
    let sample = uvss_msgs::ros2msg_schema("nav_msgs/Odometry").unwrap();
    for _ in 0..fuzz_cases(3_000) {
        let mut b = sample.clone().into_bytes();
        for _ in 0..1 + rng.below(8) {
            let i = rng.below(b.len());
            let alphabet = b" \n#=[]<>/:_aZ09MSG";
            b[i] = alphabet[rng.below(alphabet.len())];
        }
        let text = String::from_utf8_lossy(&b).into_owned();
        let random = String::from_utf8_lossy(&rng.bytes(200)).into_owned();
        no_panic("msg text", move || {
            for t in [&text, &random] {
                if let Ok(d) = Decoder::new("nav_msgs/msg/Odometry", t) {
                    let _ = d.decode(&[0, 1, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8]);
                }
            }
        });
    }
}
