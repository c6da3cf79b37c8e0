//! `uvss bag`: info, analyze, plot, export and recover (pure, from `uvss_bag`), and play (DDS,
//! from `uvss_nodes`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use uvss_bag::analyze::{analyze, samples, table, tuning_series};
use uvss_bag::info::BagInfo;
use uvss_bag::Bag;

use crate::plot;

/// Open `path`, saying so on stderr when the file is large enough to take a while.
fn open(path: &Path) -> Result<Bag> {
    let bag = Bag::open(path)?;
    if bag.len() > 8 << 20 {
        eprintln!(
            "reading {} ({:.0} MB)…",
            bag.file.display(),
            bag.len() as f64 / 1e6
        );
    }
    Ok(bag)
}

pub fn info(path: &Path, json: bool) -> Result<()> {
    let info = BagInfo::of(&open(path)?)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&info)?);
    } else {
        print!("{info}");
    }
    Ok(())
}

pub fn analyze_cmd(path: &Path, json: bool) -> Result<()> {
    let reports = analyze(&open(path)?)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    } else {
        print!("{}", table(&reports));
    }
    Ok(())
}

/// Figures per DOF like the paper's Fig. 1–3 (μ, C, e) and v against v_d, as PNG and SVG.
pub fn plot_cmd(path: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let bag = open(path)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    for (topic, states) in tuning_series(&bag)? {
        let dof = states.first().map_or("dof".to_string(), |s| s.dof.clone());
        eprintln!("plotting {topic} ({} samples)", states.len());
        let s = samples(&states);
        let series =
            |label: &'static str,
             color: [u8; 3],
             get: fn(&uvss_core::sim::metrics::Sample) -> f64| plot::Series {
                label,
                color,
                points: s.iter().map(|x| (x.t, get(x))).collect(),
            };
        let red = [200, 30, 30];
        let blue = [30, 60, 200];
        let figures: Vec<(&str, String, &str, Vec<plot::Series>)> = vec![
            (
                "mu",
                format!("Fig. 1: mu during self-tuning ({dof})"),
                "mu",
                vec![series("mu", red, |x| x.mu)],
            ),
            (
                "c",
                format!("Fig. 2: slope C during self-tuning ({dof})"),
                "C, 1/s",
                vec![series("C", red, |x| x.c)],
            ),
            (
                "e",
                format!("Fig. 3: velocity error e ({dof})"),
                "e",
                vec![series("e", red, |x| x.e)],
            ),
            (
                "velocity",
                format!("velocity against setpoint ({dof})"),
                "v",
                vec![series("v", red, |x| x.v), series("v_d", blue, |x| x.v_d)],
            ),
        ];
        for (stem, title, y_label, lines) in figures {
            for ext in ["png", "svg"] {
                let file = out.join(format!("{stem}_{dof}.{ext}"));
                plot::line_plot(&file, &title, "t, s", y_label, &lines)?;
                written.push(file);
            }
        }
    }
    Ok(written)
}

pub fn export(path: &Path, topic: &str, out: Option<&Path>) -> Result<()> {
    let bag = open(path)?;
    let rows = match out {
        Some(file) => {
            let f = std::fs::File::create(file)
                .with_context(|| format!("cannot create {}", file.display()))?;
            let mut w = std::io::BufWriter::new(f);
            let n = uvss_bag::export::export_csv(&bag, topic, &mut w)?;
            std::io::Write::flush(&mut w).with_context(|| format!("writing {}", file.display()))?;
            n
        }
        None => uvss_bag::export::export_csv(&bag, topic, &mut std::io::stdout().lock())?,
    };
    eprintln!("{rows} rows of {topic}");
    Ok(())
}

pub fn recover(file: &Path, out: Option<&Path>) -> Result<()> {
    let source = uvss_bag::read::mcap_file(file)?;
    let out = match out {
        Some(o) => o.to_path_buf(),
        None => {
            let stem = source.file_stem().and_then(|s| s.to_str()).unwrap_or("bag");
            source.with_file_name(format!("{stem}_recovered"))
        }
    };
    let r = uvss_bag::recover::recover(&source, &out)?;
    println!(
        "recovered {} messages of {} topics into {}",
        r.summary.messages,
        r.summary.topics.len(),
        out.display()
    );
    if let Some(why) = r.stopped_by {
        println!("reading stopped at the damaged end of the file: {why}");
    }
    Ok(())
}
