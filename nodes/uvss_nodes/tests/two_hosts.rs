//! The split layout across two hosts: the test makes two network namespaces joined by a veth pair
//! with addresses of its own (no other interface, nothing else reachable), runs the plant
//! simulator in one and the thirteen controllers with the recorder in a container in the other,
//! DDS discovery over that link, and checks the realtime 1 kHz surge step from the bag the
//! controllers' host recorded against the paper's bounds.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use std::process::{Child, Command, Stdio};

use uvss_core::plant::DOF_NAMES;
use uvss_core::presets::{paper, DragLaw, PaperVehicle};
use uvss_nodes::host::{container_args, ComponentSpec};

/// Run `ip` with `args`; panics with its error.
fn ip(args: &[&str]) {
    let out = Command::new("ip").args(args).output().unwrap();
    assert!(
        out.status.success(),
        "ip {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Two namespaces `<tag>_sim` (10.213.7.1) and `<tag>_vc` (10.213.7.2) on a veth pair, removed
/// on drop.
struct Hosts {
    sim: String,
    vc: String,
}

impl Hosts {
    fn new(tag: &str) -> Self {
        let (sim, vc) = (format!("{tag}_sim"), format!("{tag}_vc"));
        for ns in [&sim, &vc] {
            let _ = Command::new("ip").args(["netns", "del", ns]).output();
            ip(&["netns", "add", ns]);
            ip(&["-n", ns, "link", "set", "lo", "up"]);
        }
        ip(&[
            "link", "add", "veth_sim", "netns", &sim, "type", "veth", "peer", "name", "veth_vc",
            "netns", &vc,
        ]);
        for (ns, dev, addr) in [
            (&sim, "veth_sim", "10.213.7.1/24"),
            (&vc, "veth_vc", "10.213.7.2/24"),
        ] {
            ip(&["-n", ns, "addr", "add", addr, "dev", dev]);
            ip(&["-n", ns, "link", "set", dev, "up", "multicast", "on"]);
            // Discovery's multicast goes over the link, the only way out of each host.
            ip(&["-n", ns, "route", "add", "224.0.0.0/4", "dev", dev]);
        }
        Hosts { sim, vc }
    }

    /// `program args` on host `ns`, DDS on every interface of that host (the veth alone).
    fn run(&self, ns: &str, program: &str, args: &[String], log: &std::path::Path) -> Child {
        Command::new("ip")
            .args(["netns", "exec", ns, program])
            .args(args)
            .env_remove("ROS_LOCALHOST_ONLY")
            .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(log).unwrap())
            .spawn()
            .unwrap()
    }
}

impl Hosts {
    /// UDP datagrams sent from host `ns` so far (its namespace's `/proc/net/snmp`).
    fn udp_datagrams_sent(&self, ns: &str) -> u64 {
        let out = Command::new("ip")
            .args(["netns", "exec", ns, "cat", "/proc/net/snmp"])
            .output()
            .unwrap();
        let snmp = String::from_utf8_lossy(&out.stdout);
        let mut udp = snmp.lines().filter(|l| l.starts_with("Udp:"));
        let (names, values) = (udp.next().unwrap(), udp.next().unwrap());
        let at = names
            .split_whitespace()
            .position(|n| n == "OutDatagrams")
            .unwrap();
        values.split_whitespace().nth(at).unwrap().parse().unwrap()
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for ns in [&self.sim, &self.vc] {
            let _ = Command::new("ip").args(["netns", "del", ns]).output();
        }
    }
}

/// A run whose plant missed more than this share of its steps tells of the machine, not of the
/// controllers: it did not carry the two processes at 1 kHz (CI once missed 3,044 of 6,000 steps
/// with feedback answered in 718 µs at p50, where this test's runs here answer in 300-450 µs and
/// miss 10-300). Such a run is made once more; a second such run fails the test, and so does a
/// counted run that missed more than [`MISS_CEILING`].
const OVERLOADED: f64 = 0.1;
/// The most a counted run may miss: 300 of 6,000 steps, the most seen on an unloaded machine.
const MISS_CEILING: f64 = 0.05;

#[test]
fn split_across_two_hosts_meets_the_paper_bounds_in_realtime() {
    let mut overloaded = Vec::new();
    for run in 0.. {
        let (plant, r) = run_split(run);
        let missed = plant["missed_steps"].as_f64().unwrap();
        let steps = plant["steps"].as_f64().unwrap();
        if missed > OVERLOADED * steps {
            common::note(&format!(
                "two_hosts run {run}: the machine did not keep up ({missed} of {steps} steps missed)"
            ));
            overloaded.push(plant);
            assert!(
                overloaded.len() < 2,
                "two of the runs overloaded: {overloaded:?}"
            );
            continue;
        }
        assert!(
            missed <= MISS_CEILING * steps,
            "missed {missed} of {steps} steps"
        );
        assert!(r.overshoot < 0.01, "overshoot {}", r.overshoot);
        assert!(r.static_error < 0.001, "static error {}", r.static_error);
        assert!((r.mu_final - 0.9).abs() <= 0.05, "μ final {}", r.mu_final);
        assert!((7.0..=9.5).contains(&r.c_frozen), "C {}", r.c_frozen);
        // A step's nine samples (six feedbacks, clock, odometry, tf) leave the plant's host
        // together: one datagram per destination (RustDDS's tenth patch), not one per sample.
        // Gathered: 2.3–2.5 a step on an idle machine, 2.9–3.0 beside two CPU-bound loops (the
        // plant's writers then become ready in more rounds); one per sample: 8.1.
        let per_step = plant["udp_datagrams_sent"].as_f64().unwrap() / steps;
        eprintln!("the plant's host sent {per_step:.2} UDP datagrams a step");
        assert!(
            per_step < 5.0,
            "the plant sent {per_step:.2} datagrams a step"
        );
        return;
    }
}

/// One realtime run of the split suite on two fresh hosts: the plant's closing figures and the
/// surge step's report from the controllers' bag.
fn run_split(run: usize) -> (serde_json::Value, uvss_bag::analyze::StepReport) {
    let set = paper(PaperVehicle::Light, DragLaw::Quadratic);
    let (params, dir) = common::params_file(&set, &format!("two-hosts-{run}"));
    let hosts = Hosts::new(&format!("uvss{}r{run}", std::process::id()));
    let ros = |extra: &[&str]| -> Vec<String> {
        let mut a = vec![
            "--ros-args".to_string(),
            "--params-file".into(),
            params.display().to_string(),
            "-p".into(),
            "run_mode:=realtime".into(),
        ];
        for e in extra {
            a.extend(["-p".to_string(), (*e).to_string()]);
        }
        a
    };
    let bag = dir.join("bag");
    let mut specs = vec![ComponentSpec {
        kind: "recorder".into(),
        args: [
            vec![
                "-o".to_string(),
                bag.display().to_string(),
                "surge/tuning_state".into(),
            ],
            ros(&[]),
        ]
        .concat(),
    }];
    for d in DOF_NAMES {
        specs.push(ComponentSpec {
            kind: "velocity_controller".into(),
            args: [vec!["--dof".to_string(), d.into()], ros(&[])].concat(),
        });
        specs.push(ComponentSpec {
            kind: "thruster_controller".into(),
            args: [
                vec!["--dof".to_string(), d.into()],
                ros(&["mode:=pass_through"]),
            ]
            .concat(),
        });
    }
    specs.push(ComponentSpec {
        kind: "spatial_attitude_controller".into(),
        args: [
            vec!["--wait-readers".to_string(), "6".into()],
            ros(&["schedule:=[\"surge=-1@0.5\"]"]),
        ]
        .concat(),
    });
    let bin = common::bin_dir();
    let mut controllers = hosts.run(
        &hosts.vc,
        bin.join("component_container").to_str().unwrap(),
        &container_args(&specs),
        &dir.join("controllers.log"),
    );
    let thrusters: Vec<String> = DOF_NAMES
        .iter()
        .map(|d| format!("thrusters.{d}.model:=first_order"))
        .collect();
    let thrusters: Vec<&str> = thrusters.iter().map(String::as_str).collect();
    let mut plant = hosts.run(
        &hosts.sim,
        bin.join("plant_simulator").to_str().unwrap(),
        &[vec!["--duration".to_string(), "6".into()], ros(&thrusters)].concat(),
        &dir.join("plant.log"),
    );
    let plant_status = plant.wait().unwrap();
    let sent = hosts.udp_datagrams_sent(&hosts.sim);
    let _ = Command::new("kill")
        .args(["-TERM", &controllers.id().to_string()])
        .status();
    let controllers_status = controllers.wait().unwrap();
    let plant_log = std::fs::read_to_string(dir.join("plant.log")).unwrap_or_default();
    assert!(plant_status.success(), "plant: {plant_log}");
    assert!(
        controllers_status.success(),
        "controllers: {}",
        std::fs::read_to_string(dir.join("controllers.log")).unwrap_or_default()
    );
    let done = plant_log
        .lines()
        .find(|l| l.contains("done:"))
        .unwrap_or_default();
    eprintln!("{done}");
    let report = uvss_bag::analyze::analyze(&uvss_bag::Bag::open(&bag).unwrap()).unwrap();
    let r = report.into_iter().find(|r| r.dof == "surge").unwrap();
    eprintln!("{r:?}");
    let figures = done
        .split_once("done: ")
        .expect("the plant logged no `done:` line")
        .1;
    let mut plant: serde_json::Value = serde_json::from_str(figures).unwrap();
    plant["udp_datagrams_sent"] = sent.into();
    (plant, r)
}
