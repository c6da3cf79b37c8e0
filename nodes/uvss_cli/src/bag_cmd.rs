//! `uvss bag`: info, analyze, plot, report, export and recover (pure, from `uvss_bag`), and play
//! (DDS, from `uvss_nodes`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use uvss_bag::analyze::{
    analyze_series, samples, table, tuning_series_with, StepReport, TUNING_STATE,
};
use uvss_bag::info::BagInfo;
use uvss_bag::Bag;
use uvss_core::sim::metrics::Sample;
use uvss_msgs::TuningState;

use crate::plot::{self, Figure};
use crate::{figures, progress, report};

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
    let bag = open(path)?;
    let reports = analyze_series(&read_series(&bag)?);
    if json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    } else {
        print!("{}", table(&reports));
    }
    Ok(())
}

/// Tuning series of every DOF in the bag, with progress on a terminal.
fn read_series(bag: &Bag) -> Result<Vec<(String, Vec<TuningState>)>> {
    let total = bag
        .topics()?
        .iter()
        .filter(|t| t.type_name == TUNING_STATE)
        .map(|t| t.count)
        .sum();
    let bar = progress::bar(total, "reading");
    let series = tuning_series_with(bag, &mut |n| bar.inc(n))?;
    bar.finish_and_clear();
    Ok(series)
}

/// The bag's figures, `(file stem, figure)`: an overview of every DOF, then each stepped DOF's
/// step response and tuning.
fn bag_figures(
    name: &str,
    series: &[(String, Vec<TuningState>)],
    reports: &[StepReport],
) -> Vec<(String, Figure)> {
    // (dof, samples, μ_max, stepped) per tuning topic.
    let dofs: Vec<(String, Vec<Sample>, f64, bool)> = series
        .iter()
        .filter_map(|(topic, states)| {
            let first = states.first()?;
            let stepped = reports.iter().any(|r| &r.topic == topic);
            Some((first.dof.clone(), samples(states), first.mu_max, stepped))
        })
        .collect();
    let all: Vec<(&str, &[Sample])> = dofs
        .iter()
        .map(|(dof, samples, _, _)| (dof.as_str(), samples.as_slice()))
        .collect();
    let mut out = vec![(
        "overview".to_string(),
        figures::bag_overview(&format!("{name}: velocity of every DOF"), &all),
    )];
    for (dof, samples, mu_max, _) in dofs.iter().filter(|d| d.3) {
        out.push((dof.clone(), figures::dof_figure(dof, samples, *mu_max)));
    }
    out
}

/// A bag read for its figures: its name, step reports and figures.
struct Analysed {
    bag: Bag,
    name: String,
    reports: Vec<StepReport>,
    figures: Vec<(String, Figure)>,
}

impl Analysed {
    fn of(path: &Path) -> Result<Self> {
        let bag = open(path)?;
        let series = read_series(&bag)?;
        let reports = analyze_series(&series);
        // The bag's name as a title: its directory's or file's.
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let figures = bag_figures(&name, &series, &reports);
        Ok(Self {
            bag,
            name,
            reports,
            figures,
        })
    }

    /// `draw` of every figure, with progress on a terminal.
    fn drawn<T>(&self, mut draw: impl FnMut(&str, &Figure) -> Result<T>) -> Result<Vec<T>> {
        let bar = progress::bar(self.figures.len() as u64, "drawing");
        let mut out = Vec::new();
        for (stem, figure) in &self.figures {
            out.push(draw(stem, figure)?);
            bar.inc(1);
        }
        bar.finish_and_clear();
        Ok(out)
    }
}

/// Figures of the bag as PNG and SVG: an overview of every DOF, and per stepped DOF the
/// stacked v against v_d, e, μ with μ_max, and C.
pub fn plot_cmd(path: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let analysed = Analysed::of(path)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let written = analysed.drawn(|stem, figure| plot::write(figure, &out.join(stem)))?;
    Ok(written.into_iter().flatten().collect())
}

/// One self-contained HTML page of the bag: info, step table, figures. Returns the file written.
pub fn report_cmd(path: &Path, out: Option<&Path>) -> Result<PathBuf> {
    let analysed = Analysed::of(path)?;
    let info = BagInfo::of(&analysed.bag)?.to_string();
    let svgs = analysed.drawn(|_, figure| plot::svg(figure))?;
    let name = &analysed.name;
    let page = report::html(
        &format!("uvss bag report: {name}"),
        &info,
        &analysed.reports,
        &svgs,
    );
    let file = match out {
        Some(f) => f.to_path_buf(),
        None => path.with_file_name(format!("{name}_report.html")),
    };
    std::fs::write(&file, page).with_context(|| format!("cannot write {}", file.display()))?;
    Ok(file)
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
