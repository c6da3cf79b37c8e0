//! Figures of stacked or gridded panels sharing one time axis, drawn with `plotters` into PNG
//! (text from DejaVu Sans compiled into the binary: a bare machine has no fonts) and SVG.
//! What to draw is built in [`crate::figures`]; this module only lays it out.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// A figure: a title over `panels`, laid out `columns` wide, all on one time axis.
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub panels: Vec<Panel>,
    pub columns: usize,
    /// Pixels, width × height.
    pub size: (u32, u32),
}

/// One set of axes.
#[derive(Default)]
pub struct Panel {
    pub title: Option<String>,
    pub y_label: String,
    pub lines: Vec<Line>,
    /// Horizontal reference lines, e.g. μ_max.
    pub levels: Vec<Marker>,
    /// Vertical markers, e.g. where adaptation froze.
    pub marks: Vec<Marker>,
}

/// A curve; gaps (non-finite values) split it.
pub struct Line {
    pub label: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64)>,
    /// Drawn pale: shown for completeness, not to be read as meaningful.
    pub faint: bool,
}

/// A labelled horizontal level (y) or vertical mark (x).
#[derive(Clone)]
pub struct Marker {
    pub label: String,
    pub at: f64,
    pub color: RGBColor,
}

pub const RED: RGBColor = RGBColor(200, 30, 30);
pub const BLUE: RGBColor = RGBColor(30, 70, 200);
pub const GREEN: RGBColor = RGBColor(20, 140, 60);
pub const ORANGE: RGBColor = RGBColor(230, 120, 0);
const FONT: &str = "sans-serif";

/// Points per curve kept for drawing: each bucket keeps its minimum and maximum, so that no
/// peak or chattering envelope is lost at any length of record.
const BUCKETS: usize = 1500;

fn font_registered() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded DejaVu Sans font did not load"))
    }
}

/// Write `figure` as `<stem>.png` and `<stem>.svg`.
pub fn write(figure: &Figure, stem: &Path) -> Result<Vec<PathBuf>> {
    let png_file = stem.with_extension("png");
    let svg_file = stem.with_extension("svg");
    std::fs::write(&png_file, png(figure)?)
        .with_context(|| format!("cannot write {}", png_file.display()))?;
    std::fs::write(&svg_file, svg(figure)?)
        .with_context(|| format!("cannot write {}", svg_file.display()))?;
    Ok(vec![png_file, svg_file])
}

/// The figure as an SVG document.
pub fn svg(figure: &Figure) -> Result<String> {
    font_registered()?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.size).into_drawing_area();
        draw(&root, figure).map_err(|e| anyhow!("drawing {}: {e}", figure.title))?;
        root.present()
            .map_err(|e| anyhow!("drawing {}: {e}", figure.title))?;
    }
    Ok(text)
}

/// The figure as a PNG image.
pub fn png(figure: &Figure) -> Result<Vec<u8>> {
    font_registered()?;
    let (w, h) = figure.size;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, figure.size).into_drawing_area();
        draw(&root, figure).map_err(|e| anyhow!("drawing {}: {e}", figure.title))?;
        root.present()
            .map_err(|e| anyhow!("drawing {}: {e}", figure.title))?;
    }
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(&rgb)?;
    writer.finish()?;
    Ok(out)
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, figure: &Figure) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let body = root.titled(&figure.title, (FONT, 22))?;
    let columns = figure.columns.max(1);
    let rows = figure.panels.len().div_ceil(columns);
    let cells = body.split_evenly((rows.max(1), columns));
    let x_range = x_range(&figure.panels);
    for (i, (panel, cell)) in figure.panels.iter().zip(&cells).enumerate() {
        // The time axis is labelled once per column, under the bottom panel.
        let bottom = i + columns >= figure.panels.len();
        draw_panel(
            cell,
            panel,
            x_range,
            bottom.then_some(figure.x_label.as_str()),
        )?;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    (x0, x1): (f64, f64),
    x_label: Option<&str>,
) -> DrawResult<DB> {
    let (y0, y1) = y_range(panel);
    // Room above the data for the legend in the upper right corner, a line per entry.
    let entries = panel.lines.len() + panel.levels.len() + usize::from(!panel.marks.is_empty());
    let y1 = y1 + (y1 - y0) * 0.12 * entries as f64;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(6)
        .x_label_area_size(if x_label.is_some() { 42 } else { 24 })
        .y_label_area_size(72);
    if let Some(title) = &panel.title {
        builder.caption(title, (FONT, 15));
    }
    let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(panel.y_label.as_str())
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 14))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215));
    if let Some(label) = x_label {
        mesh.x_desc(label);
    }
    mesh.draw()?;
    for line in &panel.lines {
        // One pixel wide: plotters' bitmap backend draws wider lines of many short steep
        // segments (chattering) with spikes beyond the data (seen in Fig. 1).
        let style = if line.faint {
            pale(line.color).stroke_width(1)
        } else {
            line.color.stroke_width(1)
        };
        let mut labelled = false;
        for run in finite_runs(&line.points) {
            let series = chart.draw_series(LineSeries::new(decimate(run), style))?;
            if !labelled {
                series
                    .label(line.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
                labelled = true;
            }
        }
    }
    for level in &panel.levels {
        let style = level.color.stroke_width(1);
        chart
            .draw_series(LineSeries::new([(x0, level.at), (x1, level.at)], style))?
            .label(level.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
    }
    // One legend entry per kind of mark, however many steps froze.
    let mut listed: Vec<&str> = Vec::new();
    for mark in &panel.marks {
        let style = mark.color.stroke_width(1);
        let drawn = chart.draw_series(LineSeries::new([(mark.at, y0), (mark.at, y1)], style))?;
        if !listed.contains(&mark.label.as_str()) {
            listed.push(&mark.label);
            drawn.label(mark.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x + 11, y - 6), (x + 11, y + 6)], style)
            });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()?;
    Ok(())
}

/// A tick label: as plotters would print it, but never "-0".
fn tick(v: f64) -> String {
    let text = format!("{}", (v * 1e6).round() / 1e6);
    match text.as_str() {
        "-0" => "0".into(),
        _ => text,
    }
}

/// `c` blended two thirds of the way to white: a line shown but not to be read as meaningful.
fn pale(c: RGBColor) -> RGBColor {
    let blend = |v: u8| v + ((255 - v) as f32 * 0.65) as u8;
    RGBColor(blend(c.0), blend(c.1), blend(c.2))
}

/// The time span of every line of every panel.
fn x_range(panels: &[Panel]) -> (f64, f64) {
    let xs = panels
        .iter()
        .flat_map(|p| &p.lines)
        .flat_map(|l| l.points.iter().map(|p| p.0));
    padded(span(xs), 0.0)
}

/// The value span of a panel's lines and levels, with a margin.
fn y_range(panel: &Panel) -> (f64, f64) {
    let ys = panel
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .chain(panel.levels.iter().map(|l| l.at));
    padded(span(ys), 0.06)
}

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// `(lo, hi)` widened by `margin` of its width; a point or nothing becomes a unit-wide span.
fn padded((lo, hi): (f64, f64), margin: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = (hi - lo) * margin;
    (lo - pad, hi + pad)
}

/// The stretches of `points` between non-finite values.
fn finite_runs(points: &[(f64, f64)]) -> impl Iterator<Item = &[(f64, f64)]> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|run| !run.is_empty())
}

/// At most about 2 × [`BUCKETS`] points: each bucket's minimum and maximum, in time order.
fn decimate(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if points.len() <= 2 * BUCKETS {
        return points.to_vec();
    }
    let per = points.len().div_ceil(BUCKETS);
    let mut out = Vec::with_capacity(2 * BUCKETS + 1);
    for bucket in points.chunks(per) {
        let lo = bucket.iter().min_by(|a, b| a.1.total_cmp(&b.1));
        let hi = bucket.iter().max_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some(&lo), Some(&hi)) = (lo, hi) {
            if lo.0 <= hi.0 {
                out.extend([lo, hi]);
            } else {
                out.extend([hi, lo]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_peak() {
        let points: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64, if i == 54_321 { 9.0 } else { (i % 7) as f64 }))
            .collect();
        let kept = decimate(&points);
        assert!(kept.len() <= 2 * BUCKETS);
        assert!(kept.contains(&(54_321.0, 9.0)));
        assert!(kept.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn gaps_split_a_line() {
        let p = [
            (0.0, f64::NAN),
            (1.0, 1.0),
            (2.0, f64::NAN),
            (3.0, 2.0),
            (4.0, 3.0),
        ];
        let runs: Vec<_> = finite_runs(&p).collect();
        assert_eq!(runs, vec![&p[1..2], &p[3..5]]);
    }

    #[test]
    fn ranges_ignore_non_finite_values() {
        assert_eq!(
            padded(span([f64::NAN, 1.0, 3.0].into_iter()), 0.0),
            (1.0, 3.0)
        );
        assert_eq!(padded(span([f64::NAN].into_iter()), 0.0), (0.0, 1.0));
        assert_eq!(padded(span([2.0].into_iter()), 0.1), (1.5, 2.5));
    }
}
