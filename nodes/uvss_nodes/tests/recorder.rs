#![allow(clippy::unwrap_used)]
//! The recorder and the player over real DDS: bags Python reads with every message, stored bytes
//! equal to the published CDR, crash recovery, a clean finish on SIGTERM, playback to a Cyclone
//! DDS peer with the recorded spacing, and a replayed `cmd_vel` reproducing a lockstep run.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{options, python_peer, run};
use uvss_bag::analyze::{samples, tuning_series};
use uvss_bag::{Bag, Qos};
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_msgs::{Twist, Vector3};
use uvss_nodes::bag::play::{play, PlayOptions};
use uvss_nodes::launch::Thrusters;
use uvss_nodes::node::raw::{self, RawCdr};
use uvss_nodes::node::shell::Shell;

fn paper_light() -> uvss_core::presets::VehicleSet {
    paper(PaperVehicle::Light, DragLaw::Quadratic)
}

fn cdr<T: serde::Serialize>(v: &T) -> Vec<u8> {
    let mut b = vec![0, 1, 0, 0];
    b.extend(cdr_encoding::to_vec::<T, byteorder::LittleEndian>(v).unwrap());
    b
}

fn twist(x: f64) -> Twist {
    Twist {
        linear: Vector3 { x, y: 0.0, z: 0.0 },
        angular: Vector3::default(),
    }
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("uvss-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The recorder binary, standalone, recording `/uuv/cmd_vel`; returns once it listens.
fn start_recorder(out: &Path, flush_s: f64) -> Child {
    let mut child = Command::new(env!("CARGO_BIN_EXE_recorder"))
        .args([
            "-o",
            out.to_str().unwrap(),
            "/uuv/cmd_vel",
            "--flush-interval",
        ])
        .arg(flush_s.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Its first log line says it records; its reader exists from then on.
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    while err.read_line(&mut line).unwrap() > 0 && !line.contains("recording") {
        line.clear();
    }
    assert!(line.contains("recording 1 topics"), "recorder said: {line}");
    std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
    child
}

fn signal(child: &Child, sig: rustix::process::Signal) {
    let pid = rustix::process::Pid::from_raw(child.id() as i32).unwrap();
    rustix::process::kill_process(pid, sig).unwrap();
}

/// A test node with a raw `cmd_vel` writer, waiting until the recorder's reader matched.
async fn cmd_vel_writer(
    test: &str,
) -> (Shell, rustdds::no_key::DataWriter<RawCdr, raw::RawAdapter>) {
    std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    let (shell, _) = Shell::start(test, vec![]).unwrap();
    let w = raw::writer(
        &shell,
        "/uuv/cmd_vel",
        "geometry_msgs/msg/Twist",
        &Qos::DEFAULT,
    )
    .unwrap();
    let mut known = 0;
    let t0 = Instant::now();
    while raw::matched_readers(&w, &mut known) < 1 {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the recorder never matched"
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    (shell, w)
}

fn cmd_vel_values(bag: &Bag) -> Vec<(u64, f64)> {
    bag.decoded("/uuv/cmd_vel")
        .unwrap()
        .into_iter()
        .map(|(t, v)| (t, v.get("linear.x").unwrap().as_f64().unwrap()))
        .collect()
}

#[test]
fn a_recorded_run_reads_in_python_with_every_message_and_the_published_bytes() {
    let mut opts = options(
        &paper_light(),
        "rec-python",
        1.5,
        &["surge=-1@0.2"],
        Thrusters::Ideal,
    );
    let dir = opts.log_dir.clone().unwrap().parent().unwrap().join("bag");
    opts.record = Some(dir.clone());
    // Every suite topic and /rosout, with a user's cmd_vel and goal pose from outside, so that
    // every type the suite speaks is in the bag for the Python readers to decode.
    opts.record_args = vec!["-a".into(), "/rosout".into()];
    opts.cmd_vel = vec![(0.1, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0])];
    opts.goal = Some([1.0, 0.0, 0.0, 0.0]);
    // In real time, so that the nodes' once-a-second /diagnostics are in the bag too.
    opts.run_mode = Some(uvss_core::param_file::RunMode::Realtime);
    opts.duration_s = 2.5;
    let report = run(&opts);
    let bag = Bag::open(&dir).unwrap();
    let topics = bag.topics().unwrap();
    // `-a`: every topic of the suite's table, an external vehicle's interface and allocator
    // included (empty here), and /rosout.
    assert_eq!(topics.len(), 42, "every topic of the table plus /rosout");
    // Every message every node published is in the bag (/rosout is ros2-client's own writer,
    // which the nodes do not count).
    for t in &topics {
        if t.name == "/rosout" {
            assert!(t.count > 0, "/rosout recorded");
            continue;
        }
        let sent = report.published.get(&t.name).copied().unwrap_or(0);
        // An external vehicle's interface and allocator are not in this run.
        let external = ["/uuv/wrench", "/uuv/imu", "/uuv/thrusters/"];
        let simulated = !external.iter().any(|e| t.name.starts_with(e));
        assert!(sent > 0 || !simulated, "{}: nothing published", t.name);
        assert_eq!(t.count, sent, "{}: recorded {} of {sent}", t.name, t.count);
    }
    assert!(report.published["/uuv/odometry"] >= 1500);
    assert_eq!(
        topics
            .iter()
            .find(|t| t.name == "/uuv/surge/tuning_state")
            .unwrap()
            .count,
        report.tuning_received[0]
    );
    // The stored bytes are the CDR the velocity controller published.
    let stored: Vec<(u64, Vec<u8>)> = bag
        .messages()
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.topic() == "/uuv/surge/tuning_state")
        .map(|m| (m.log_ns, m.data))
        .collect();
    for published in &report.tuning[0] {
        let bytes = cdr(published);
        assert!(
            stored.iter().any(|(_, b)| *b == bytes),
            "step {:?} not stored as sent",
            published.header.stamp
        );
    }
    // Python's readers, directory and bare file alike.
    let file = uvss_bag::read::mcap_file(&dir).unwrap();
    let out = python_peer(
        "read_bag.py",
        &[
            dir.to_str().unwrap(),
            "/uuv/surge/tuning_state",
            file.to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for reader in ["mcap_file", "rosbags_dir", "rosbags_file"] {
        let r = &json[reader];
        for t in &topics {
            assert_eq!(
                r["counts"][&t.name].as_u64().unwrap_or(0),
                t.count,
                "{reader} {}",
                t.name
            );
        }
        let rows = r["tuning"].as_array().unwrap();
        assert_eq!(rows.len() as u64, report.tuning_received[0]);
        for row in rows {
            let stamp = row[0].as_u64().unwrap();
            let sent = report.tuning[0]
                .iter()
                .find(|m| m.header.stamp.nanos() == stamp)
                .unwrap();
            assert_eq!(row[1].as_f64().unwrap(), sent.c, "{reader} c at {stamp}");
            assert_eq!(
                row[2].as_f64(),
                Some(sent.mu).filter(|m| !m.is_nan()),
                "{reader} mu at {stamp}"
            );
            assert_eq!(row[3].as_f64().unwrap(), sent.velocity);
            assert_eq!(row[4].as_f64().unwrap(), sent.setpoint);
            assert_eq!(row[5].as_u64().unwrap(), u64::from(sent.cycles));
            assert_eq!(row[6].as_bool().unwrap(), sent.tuning);
            assert_eq!(row[7].as_i64().unwrap(), i64::from(sent.relay));
            assert_eq!(row[8].as_str().unwrap(), "surge");
        }
    }
}

/// The recorder's newest `flushed_messages` on `/diagnostics`, once it is at least `at_least`.
async fn flushed_at_least(
    diagnostics: &uvss_nodes::node::shell::Sub<uvss_msgs::DiagnosticArray>,
    at_least: u64,
) -> u64 {
    use futures::StreamExt;
    let mut stream = std::pin::pin!(diagnostics.async_stream());
    let t0 = Instant::now();
    while let Some(Ok((m, _))) = stream.next().await {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "no flush of {at_least}"
        );
        let flushed = m
            .status
            .iter()
            .filter(|s| s.name.ends_with("/recorder"))
            .flat_map(|s| &s.values)
            .find(|kv| kv.key == "flushed_messages")
            .and_then(|kv| kv.value.parse::<u64>().ok());
        if let Some(n) = flushed.filter(|n| *n >= at_least) {
            return n;
        }
    }
    panic!("/diagnostics ended");
}

/// What a SIGKILL spares is what the recorder had flushed: every message of its last flush
/// report (`flushed_messages` on /diagnostics, written every `--flush-interval`) is recovered,
/// in order, and nothing the recorder never received appears.
#[test]
fn sigkill_spares_every_flushed_message_and_recover_saves_them() {
    let dir = temp_dir("rec-kill");
    let bag_dir = dir.join("bag");
    let mut recorder = start_recorder(&bag_dir, 0.25);
    let (flushed, published) = runtime().block_on(async {
        let (mut shell, w) = cmd_vel_writer("kill_publisher").await;
        let diagnostics = shell
            .subscription::<uvss_msgs::DiagnosticArray>("/diagnostics")
            .unwrap();
        let mut tick = tokio::time::interval(Duration::from_millis(1));
        let send = |k: u32| w.write(RawCdr(cdr(&twist(f64::from(k)))), None).unwrap();
        for k in 0..1500u32 {
            tick.tick().await;
            send(k);
        }
        assert!(w.async_wait_for_acknowledgments().await.unwrap());
        // Every one of them flushed (an event the recorder reports), then more that may not be.
        let flushed = flushed_at_least(&diagnostics, 1500).await;
        for k in 1500..1700u32 {
            send(k);
        }
        assert!(w.async_wait_for_acknowledgments().await.unwrap());
        signal(&recorder, rustix::process::Signal::KILL);
        (flushed, 1700)
    });
    recorder.wait().unwrap();
    let file = bag_dir.join("bag_0.mcap");
    assert!(matches!(
        Bag::open(&file),
        Err(uvss_bag::BagError::Unfinished(_))
    ));
    let out = dir.join("recovered");
    uvss_bag::recover::recover(&file, &out).unwrap();
    let values = cmd_vel_values(&Bag::open(&out).unwrap());
    // A prefix of what was published, in order, holding at least what was reported flushed.
    for (k, (_, x)) in values.iter().enumerate() {
        assert_eq!(*x, k as f64);
    }
    assert!(
        values.len() as u64 >= flushed && values.len() <= published,
        "recovered {} messages; {flushed} were flushed, {published} published",
        values.len()
    );
}

#[test]
fn sigterm_finishes_a_complete_bag_and_play_reaches_a_cyclone_peer_with_its_spacing() {
    let dir = temp_dir("rec-term");
    let bag_dir = dir.join("bag");
    let mut recorder = start_recorder(&bag_dir, 1.0);
    let sent_ns: Vec<u64> = runtime().block_on(async {
        let (_shell, w) = cmd_vel_writer("term_publisher").await;
        let mut tick = tokio::time::interval(Duration::from_millis(50));
        let mut sent = Vec::new();
        for k in 0..40u32 {
            tick.tick().await;
            sent.push(uvss_nodes::ros::stamp::wall_ns());
            w.async_write(RawCdr(cdr(&twist(f64::from(k)))), None)
                .await
                .unwrap();
        }
        // Every sample is in the recorder's reader before it is told to stop.
        assert!(w.async_wait_for_acknowledgments().await.unwrap());
        sent
    });
    signal(&recorder, rustix::process::Signal::TERM);
    assert!(recorder.wait().unwrap().success());
    assert!(bag_dir.join("metadata.yaml").exists());
    let bag = Bag::open(&bag_dir).unwrap();
    let values = cmd_vel_values(&bag);
    assert_eq!(
        values.iter().map(|v| v.1).collect::<Vec<_>>(),
        (0..40).map(f64::from).collect::<Vec<_>>()
    );
    // A log time is when the recorder took the sample: in order, and never before it was sent.
    for (k, ((log_ns, _), sent)) in values.iter().zip(&sent_ns).enumerate() {
        assert!(log_ns >= sent, "message {k} logged before it was sent");
        if k > 0 {
            assert!(
                *log_ns >= values[k - 1].0,
                "message {k} logged out of order"
            );
        }
    }
    let recorded_span = (values[39].0 - values[0].0) as f64 * 1e-9;

    // Play it to a Cyclone DDS subscriber, at rate 1 and 2, each on a domain of its own: a
    // reader of a process that just exited stays matched until its lease ends, and would
    // count as the reader the player waits for.
    for (rate, domain) in [(1.0, "21"), (2.0, "22")] {
        std::env::set_var("ROS_DOMAIN_ID", domain);
        let peer_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/peer/play_peer.py");
        let mut peer = Command::new("python3")
            .arg(peer_path)
            .args(["/uuv/cmd_vel", "40", "30"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut err = BufReader::new(peer.stderr.take().unwrap());
        let mut line = String::new();
        err.read_line(&mut line).unwrap();
        assert_eq!(line.trim(), "ready");
        let report = runtime()
            .block_on(play(
                &bag_dir,
                &PlayOptions {
                    rate,
                    topics: vec!["/uuv/cmd_vel".into()],
                    clock_hz: None,
                    wait_readers: 1,
                    ros_args: vec![],
                },
            ))
            .unwrap();
        assert_eq!(report.messages, 40);
        let out = peer.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "peer got: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        let got: Vec<(f64, f64)> = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(
            got.iter().map(|g| g.1).collect::<Vec<_>>(),
            (0..40).map(f64::from).collect::<Vec<_>>()
        );
        let span = got[39].0 - got[0].0;
        let want = recorded_span / rate;
        assert!(
            (span / want - 1.0).abs() <= 0.1,
            "rate {rate}: played over {span} s, recorded {want} s"
        );
        let mut gaps: Vec<f64> = got.windows(2).map(|w| w[1].0 - w[0].0).collect();
        let mut want_gaps: Vec<f64> = values
            .windows(2)
            .map(|w| (w[1].0 - w[0].0) as f64 * 1e-9 / rate)
            .collect();
        gaps.sort_by(f64::total_cmp);
        want_gaps.sort_by(f64::total_cmp);
        let (g, w) = (gaps[gaps.len() / 2], want_gaps[want_gaps.len() / 2]);
        assert!(
            (g / w - 1.0).abs() <= 0.1,
            "rate {rate}: median gap {g} s, recorded {w} s"
        );
    }
    std::env::remove_var("ROS_DOMAIN_ID");
}

#[test]
fn a_replayed_cmd_vel_sequence_reproduces_a_lockstep_run() {
    // The original: the launcher sends cmd_vel from outside three times (as `ros2 topic pub`
    // repeats), recorded.
    let mut first = options(&paper_light(), "rec-replay-a", 3.0, &[], Thrusters::Ideal);
    let bag_a = first.log_dir.clone().unwrap().parent().unwrap().join("bag");
    first.cmd_vel = [0.2, 0.4, 0.6]
        .iter()
        .map(|t| (*t, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
        .collect();
    first.record = Some(bag_a.clone());
    first.record_args = vec!["/uuv/cmd_vel".into(), "/uuv/surge/tuning_state".into()];
    run(&first);
    let a = Bag::open(&bag_a).unwrap();
    assert_eq!(
        a.topics()
            .unwrap()
            .iter()
            .find(|t| t.name == "/uuv/cmd_vel")
            .unwrap()
            .count,
        3
    );

    // A fresh suite with nothing scheduled, fed by `uvss bag play` of the recorded cmd_vel.
    let mut second = options(&paper_light(), "rec-replay-b", 3.0, &[], Thrusters::Ideal);
    let bag_b = second
        .log_dir
        .clone()
        .unwrap()
        .parent()
        .unwrap()
        .join("bag");
    second.record = Some(bag_b.clone());
    second.record_args = vec!["/uuv/surge/tuning_state".into()];
    // The player keeps wall-clock time; a lockstep suite free to run as fast as it can would
    // have run its 3 s before the recorded commands came, on a machine fast enough. Held to
    // the wall clock, its sim time keeps the player's pace.
    second.extra_params.push("real_time_factor:=1.0".into());
    let play_opts = PlayOptions {
        rate: 1.0,
        topics: vec!["/uuv/cmd_vel".into()],
        clock_hz: None,
        wait_readers: 1,
        ros_args: vec![],
    };
    let (launched, played) = runtime().block_on(async {
        tokio::join!(
            uvss_nodes::launch::launch(&second),
            play(&bag_a, &play_opts)
        )
    });
    let stats = launched.unwrap().plant_stats.unwrap_or_default();
    let factor: f64 = serde_json::from_str::<serde_json::Value>(&stats)
        .ok()
        .and_then(|s| s["real_time_factor"].as_f64())
        .unwrap_or(f64::NAN);
    assert!(
        factor <= 1.0,
        "held to the wall clock, ran at {factor}× ({stats})"
    );
    assert_eq!(played.unwrap().messages, 3);

    // The step starts at a different control step; from there the C and μ series agree.
    let series = |bag: &Path| {
        let (_, states) = tuning_series(&Bag::open(bag).unwrap()).unwrap().remove(0);
        let s = samples(&states);
        let start = s.iter().position(|x| x.v_d == -1.0).unwrap();
        s[start..].to_vec()
    };
    let (sa, sb) = (series(&bag_a), series(&bag_b));
    let n = sa.len().min(sb.len());
    assert!(n > 1500, "only {n} steps after the step");
    for k in 0..n {
        let same = |x: f64, y: f64| (x - y).abs() <= 1e-6 || (x.is_nan() && y.is_nan());
        assert!(
            same(sa[k].c, sb[k].c),
            "C at step {k}: {} vs {}",
            sa[k].c,
            sb[k].c
        );
        assert!(
            same(sa[k].mu, sb[k].mu),
            "mu at step {k}: {} vs {}",
            sa[k].mu,
            sb[k].mu
        );
    }
}
