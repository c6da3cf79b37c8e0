//! A publisher's samples reach the readers of its own participant in-process only: RustDDS
//! (the fourth patch, `vendor/rustdds/PATCHED.md`) sends them to other participants' readers
//! alone, and counts its own participant's reliable readers as having acknowledged them, so a
//! reliable publisher is not held up by readers that are sent nothing.

#![allow(clippy::unwrap_used)]

use std::time::{Duration, Instant};

use futures::StreamExt;
use uvss_bag::Qos;
use uvss_msgs::{Twist, Vector3};
use uvss_nodes::node::raw;
use uvss_nodes::node::shell::Shell;

const TOPIC: &str = "/in_process/cmd_vel";
const TYPE: &str = "geometry_msgs/msg/Twist";
/// More than a reliable writer holds unacknowledged before it blocks (RustDDS: 8,192 without a
/// resource limit).
const SAMPLES: usize = 8_192 + 100;

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

/// A reader of another participant (each thread has its own): how many samples it took until
/// the last one (its cache keeps the newest [`raw::READER_DEPTH`], so a burst may overrun it).
fn outside_reader(ready: std::sync::mpsc::Sender<()>) -> usize {
    runtime().block_on(async {
        let (shell, _) = Shell::start("in_process_outside", vec![]).unwrap();
        let reader = raw::reader(&shell, TOPIC, TYPE, &Qos::DEFAULT).unwrap();
        ready.send(()).unwrap();
        let mut samples = reader.async_sample_stream();
        let mut got = 0;
        loop {
            match tokio::time::timeout(Duration::from_secs(30), samples.next()).await {
                Ok(Some(Ok(s))) => {
                    got += 1;
                    // Plain CDR: 4 bytes of header, then linear.x.
                    let x = f64::from_le_bytes(s.value().0[4..12].try_into().unwrap());
                    if x == (SAMPLES - 1) as f64 {
                        return got;
                    }
                }
                Ok(Some(Err(e))) => panic!("outside reader: {e:?}"),
                Ok(None) | Err(_) => panic!("the outside reader got {got} samples, not the last"),
            }
        }
    })
}

#[test]
fn a_publisher_sends_nothing_to_its_own_participant_and_is_not_held_up_by_it() {
    std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    let (ready, is_ready) = std::sync::mpsc::channel();
    let outside = std::thread::spawn(move || outside_reader(ready));
    is_ready.recv().unwrap();
    runtime().block_on(async {
        let (mut shell, _) = Shell::start("in_process_publisher", vec![]).unwrap();
        let publisher = shell.publisher::<Twist>(TOPIC).unwrap();
        // The spinner takes the match events the publisher's reader count comes from.
        shell.spawn_spinner().unwrap();
        // A reliable DDS reader beside the publisher, in its participant, unknown to the
        // in-process bus: before the patch it got every sample over DDS.
        let mut own = raw::reader(&shell, TOPIC, TYPE, &Qos::DEFAULT).unwrap();
        let t0 = Instant::now();
        while publisher.outside_readers() < 2 {
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "readers never matched"
            );
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        for k in 0..SAMPLES {
            let m = Twist {
                linear: Vector3 {
                    x: k as f64,
                    y: 0.0,
                    z: 0.0,
                },
                angular: Vector3::default(),
            };
            let sent = tokio::time::timeout(Duration::from_secs(30), publisher.publish(m)).await;
            assert_eq!(sent, Ok(true), "publish {k} held up");
        }
        assert!(outside.join().unwrap() > 0);
        let looped = own
            .take(SAMPLES, rustdds::ReadCondition::any())
            .unwrap()
            .len();
        assert_eq!(looped, 0, "samples sent to the publisher's own participant");
    });
}
