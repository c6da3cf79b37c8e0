#![allow(clippy::unwrap_used)]
//! `uvss bag` at its process boundary, on the committed reference bag (`bags/paper_light`) as
//! golden data, on bad input, and on the bag `uvss demo` records over DDS.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn uvss(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uvss"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> Output {
    let out = uvss(args);
    assert!(
        out.status.success(),
        "uvss {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A refusal: exit code 2 (not a panic's 101) and a message naming `what`.
fn refused(args: &[&str], what: &str) -> String {
    let out = uvss(args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "uvss {args:?}: {err}");
    assert!(
        err.contains(what),
        "uvss {args:?} should name {what}: {err}"
    );
    err
}

fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bags/paper_light")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("uvss-bagcli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn analyze_of_the_reference_bag_is_its_golden_output() {
    let bag = reference();
    let golden: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(bag.with_file_name("paper_light.analyze.json")).unwrap(),
    )
    .unwrap();
    let file = bag.join("paper_light_0.mcap");
    for path in [&bag, &file] {
        let out = ok(&["bag", "analyze", path.to_str().unwrap(), "--json"]);
        let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(got, golden, "{}", path.display());
    }
    let table = ok(&["bag", "analyze", bag.to_str().unwrap()]);
    assert_eq!(
        String::from_utf8(table.stdout).unwrap(),
        std::fs::read_to_string(bag.with_file_name("paper_light.analyze.md")).unwrap()
    );
    // And the golden numbers are the paper's: inside the core issue's bounds.
    let r = &golden[0];
    assert!((r["mu_final"].as_f64().unwrap() - 0.9).abs() <= 0.05);
    assert!((7.5..9.5).contains(&r["c_frozen"].as_f64().unwrap()));
    assert!(r["overshoot"].as_f64().unwrap() < 0.005);
    assert!(r["settle_time"].as_f64().unwrap() < 1.0);
}

#[test]
fn info_export_and_plot_of_the_reference_bag() {
    let bag = reference();
    let out = ok(&["bag", "info", bag.to_str().unwrap(), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["profile"], "ros2");
    let topics = info["topics"].as_array().unwrap();
    assert_eq!(topics.len(), 9);
    let count = |name: &str| {
        topics.iter().find(|t| t["name"] == name).unwrap()["count"]
            .as_u64()
            .unwrap()
    };
    assert!(count("/uuv/surge/tuning_state") >= 4001);
    let text = String::from_utf8(ok(&["bag", "info", bag.to_str().unwrap()]).stdout).unwrap();
    assert!(text.contains("Topic: /uuv/odometry | Type: nav_msgs/msg/Odometry | Count: "));

    let dir = temp_dir("export");
    let csv = dir.join("odometry.csv");
    ok(&[
        "bag",
        "export",
        bag.to_str().unwrap(),
        "--topic",
        "/uuv/odometry",
        "--out",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("log_time_ns,header.stamp.sec,header.stamp.nanosec,header.frame_id,child_frame_id,pose.pose.position.x"));
    assert!(header.contains("pose.covariance.35") && header.ends_with("twist.covariance.35"));
    assert_eq!(text.lines().count() as u64, count("/uuv/odometry") + 1);
    let columns = header.split(',').count();
    assert!(text.lines().all(|l| l.split(',').count() == columns));
}

/// The text of every `<text>` element of an SVG document.
fn svg_texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            let text: String = n
                .descendants()
                .filter(|d| d.is_text())
                .filter_map(|d| d.text())
                .collect();
            text.trim().to_string()
        })
        .collect()
}

#[test]
fn figures_of_the_reference_bag_carry_units_mu_max_and_every_quantity() {
    let bag = reference();
    let plots = temp_dir("plots");
    let out = ok(&[
        "bag",
        "plot",
        bag.to_str().unwrap(),
        "--out",
        plots.to_str().unwrap(),
    ]);
    let listed = String::from_utf8(out.stdout).unwrap();
    for stem in ["overview", "surge"] {
        for ext in ["png", "svg"] {
            let f = plots.join(format!("{stem}.{ext}"));
            assert!(listed.contains(f.to_str().unwrap()), "{listed}");
        }
        let png = std::fs::read(plots.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
    let text = std::fs::read_to_string(plots.join("surge.svg")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let texts = svg_texts(&doc);
    // Axis labels with units, the μ_max line's and the freeze marker's legend entries.
    for label in [
        "t [s]",
        "v [m/s]",
        "e [m/s]",
        "μ [–]",
        "C [1/s]",
        "μ_max = 0.90",
        "adaptation froze",
    ] {
        assert!(
            texts.iter().any(|t| t == label),
            "no {label:?} in {texts:?}"
        );
    }
    // One series per quantity: a legend entry each, and a curve of the recorded length (the
    // μ_max level and the freeze marks are two-point lines, the legend's samples too).
    for series in ["v", "v_d", "e", "μ", "C"] {
        assert!(
            texts.iter().any(|t| t == series),
            "no legend entry {series:?}"
        );
    }
    let curves = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter(|n| {
            n.attribute("points")
                .is_some_and(|p| p.split(' ').count() > 1000)
        })
        .count();
    assert!(curves >= 5, "{curves} curves");
    // The μ_max line: a horizontal line in its legend entry's colour, across the μ panel.
    let green = "#148C3C";
    let level = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(green))
        .filter_map(|n| {
            let points: Vec<(f64, f64)> = n
                .attribute("points")?
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            (points.len() == 2 && points[0].1 == points[1].1).then(|| points[1].0 - points[0].0)
        })
        .fold(0.0, f64::max);
    assert!(
        level > 500.0,
        "no μ_max line across the panel (widest {level} px)"
    );
    // The overview: a panel per DOF of the bag, titled with it.
    let overview = std::fs::read_to_string(plots.join("overview.svg")).unwrap();
    let doc = roxmltree::Document::parse(&overview).unwrap();
    assert!(svg_texts(&doc).iter().any(|t| t == "surge"));
}

/// Debian's Chromium, headless, as root in a sandbox-less container; no network wanted.
fn chromium(profile: &Path, args: &[&str]) -> Output {
    let out = Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .output()
        .expect("chromium (Debian's package `chromium`; launch-scripts/check.sh installs it)");
    assert!(
        out.status.success(),
        "chromium {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn the_reference_bag_report_renders_in_chromium_with_its_numbers() {
    let bag = reference();
    let dir = temp_dir("report");
    let page = dir.join("report.html");
    ok(&[
        "bag",
        "report",
        bag.to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: nothing to fetch (the SVG namespace URIs are names, not fetches).
    for fetch in ["<script", "src=", "<link", "url(", "@import"] {
        assert!(!html.contains(fetch), "the page has {fetch}");
    }
    let url = format!("file://{}", page.display());

    // The page's text after Chromium parsed it holds the analysis.
    let dom = chromium(&dir.join("profile-dom"), &["--dump-dom", &url]);
    let dom = String::from_utf8(dom.stdout).unwrap();
    let golden: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(bag.with_file_name("paper_light.analyze.json")).unwrap(),
    )
    .unwrap();
    let r = &golden[0];
    for value in [
        format!("{:.3}", r["c_frozen"].as_f64().unwrap()),
        format!("{:.3}", r["mu_final"].as_f64().unwrap()),
        format!("{:.2} %", 100.0 * r["overshoot"].as_f64().unwrap()),
    ] {
        assert!(
            dom.contains(&format!("<td>{value}</td>")),
            "no {value} in the page"
        );
    }
    assert!(dom.contains("/uuv/surge/tuning_state"));

    // A screenshot that is not blank: most pixels white, and the figures' red and blue drawn.
    let shot = dir.join("shot.png");
    chromium(
        &dir.join("profile-shot"),
        &[
            "--window-size=1280,2400",
            &format!("--screenshot={}", shot.display()),
            &url,
        ],
    );
    let decoder = png::Decoder::new(std::fs::File::open(&shot).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    let count = |f: &dyn Fn(&[u8]) -> bool| pixels.iter().filter(|p| f(p)).count();
    let ink = count(&|p| p[0] < 200 || p[1] < 200 || p[2] < 200);
    // The figures' lines are a pixel wide and antialiased: reddish and bluish, not pure.
    let above = |a: u8, b: u8, by: u8| a > b.saturating_add(by);
    let red = count(&|p| p[0] > 150 && above(p[0], p[1], 60) && above(p[0], p[2], 60));
    let blue = count(&|p| p[2] > 150 && above(p[2], p[0], 60) && above(p[2], p[1], 40));
    assert!(
        ink > pixels.len() / 100 && red > 2000 && blue > 200,
        "{ink} inked, {red} red, {blue} blue of {} pixels",
        pixels.len()
    );
}

#[test]
fn bad_bags_are_refused_with_their_names() {
    let dir = temp_dir("bad");
    let missing = dir.join("missing");
    for cmd in ["info", "analyze"] {
        refused(&["bag", cmd, missing.to_str().unwrap()], "missing");
    }
    let text = dir.join("notes.mcap");
    std::fs::write(&text, "these are not the bytes you are looking for").unwrap();
    refused(&["bag", "info", text.to_str().unwrap()], "not an MCAP file");
    let bytes = std::fs::read(reference().join("paper_light_0.mcap")).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    for cmd in ["info", "analyze"] {
        refused(&["bag", cmd, cut.to_str().unwrap()], "uvss bag recover");
    }
    refused(
        &["bag", "recover", text.to_str().unwrap()],
        "not an MCAP file",
    );
    // Unknown topics name the ones the bag has; play refuses before it opens DDS.
    let bag = reference();
    let err = refused(
        &["bag", "export", bag.to_str().unwrap(), "--topic", "/nope"],
        "/nope",
    );
    assert!(
        err.contains("/uuv/odometry") && err.contains("/clock"),
        "{err}"
    );
    let err = refused(
        &[
            "bag",
            "play",
            bag.to_str().unwrap(),
            "--topics",
            "/uuv/odometry",
            "/nope",
        ],
        "/nope",
    );
    assert!(err.contains("/uuv/surge/tuning_state"), "{err}");
    refused(
        &["bag", "play", bag.to_str().unwrap(), "--rate", "0"],
        "--rate",
    );
}

#[test]
fn recover_of_a_cut_reference_bag_keeps_the_whole_chunks() {
    let dir = temp_dir("recover");
    let bytes = std::fs::read(reference().join("paper_light_0.mcap")).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let out = dir.join("saved");
    let said = ok(&[
        "bag",
        "recover",
        cut.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8(said.stdout)
        .unwrap()
        .contains("recovered"));
    let info: serde_json::Value =
        serde_json::from_slice(&ok(&["bag", "info", out.to_str().unwrap(), "--json"]).stdout)
            .unwrap();
    let n = info["messages"].as_u64().unwrap();
    assert!(n > 10_000 && n < 32_322, "{n} messages recovered");
}

#[test]
fn demo_records_every_message_and_its_analysis_meets_the_paper_bounds() {
    // DDS: the test command runs inside a loopback-only network namespace.
    let dir = temp_dir("demo");
    let out = ok(&[
        "demo",
        "--bags",
        dir.join("bags").to_str().unwrap(),
        "--logs",
        dir.join("logs").to_str().unwrap(),
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    let path = text
        .lines()
        .find_map(|l| l.strip_prefix("bag: "))
        .unwrap_or_else(|| panic!("no bag path in: {text}"));
    // Every message the nodes published is in the bag (the demo runs composed: the recorder
    // takes its container's topics in-process). Step for step equality of the recorded tuning
    // with the in-process core is `lockstep_reproduces_core`'s.
    let recording = text
        .lines()
        .find_map(|l| l.strip_prefix("recording: "))
        .unwrap_or_else(|| panic!("no recording line in: {text}"));
    let counts: Vec<u64> = recording
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .take(2)
        .collect();
    assert!(
        counts.len() == 2 && counts[0] == counts[1] && counts[0] > 100_000,
        "{recording}"
    );
    // The container's recorder finished the bag (metadata.yaml is written last, on finishing).
    assert!(
        std::path::Path::new(path).join("metadata.yaml").is_file(),
        "{path} not finished"
    );
    let out = ok(&["bag", "analyze", path, "--json"]);
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &r[0];
    assert_eq!(r["dof"], "surge");
    assert!((r["mu_final"].as_f64().unwrap() - 0.9).abs() <= 0.05);
    assert!((7.5..9.5).contains(&r["c_frozen"].as_f64().unwrap()));
    assert!(r["overshoot"].as_f64().unwrap() < 0.01);
    // The demo printed the analysis table too.
    assert!(text.contains("| dof | t step | setpoint | rise |"));
}
