//! Minimal line plots: axes, ticks, a title and a legend, laid out once and drawn either into a
//! PNG (glyphs from an 8×8 bitmap font, no system fonts needed) or as SVG.

use std::path::Path;

use anyhow::{Context, Result};
use font8x8::UnicodeFonts;

const W: usize = 800;
const H: usize = 480;
const LEFT: usize = 80;
const RIGHT: usize = 20;
const TOP: usize = 40;
const BOTTOM: usize = 50;

/// One curve: label, RGB colour, points.
pub struct Series<'a> {
    pub label: &'a str,
    pub color: [u8; 3],
    pub points: Vec<(f64, f64)>,
}

/// Where a plot is drawn: pixel coordinates, origin top left.
trait Surface {
    fn line(&mut self, a: (i64, i64), b: (i64, i64), c: [u8; 3]);
    /// Text whose top-left corner is at (x, y), 8 px per character.
    fn text(&mut self, x: i64, y: i64, s: &str, c: [u8; 3]);
    fn polyline(&mut self, points: &[(i64, i64)], c: [u8; 3]) {
        for w in points.windows(2) {
            self.line(w[0], w[1], c);
        }
    }
}

struct Canvas {
    px: Vec<u8>,
}

/// SVG elements, in drawing order.
struct Svg {
    body: String,
}

fn rgb(c: [u8; 3]) -> String {
    format!("rgb({},{},{})", c[0], c[1], c[2])
}

impl Surface for Svg {
    fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3]) {
        self.body += &format!(
            "<line x1=\"{x0}\" y1=\"{y0}\" x2=\"{x1}\" y2=\"{y1}\" stroke=\"{}\"/>\n",
            rgb(c)
        );
    }

    fn text(&mut self, x: i64, y: i64, s: &str, c: [u8; 3]) {
        let escaped = s
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;");
        self.body += &format!(
            "<text x=\"{x}\" y=\"{}\" fill=\"{}\" font-family=\"monospace\" font-size=\"12\">{escaped}</text>\n",
            y + 9,
            rgb(c)
        );
    }

    fn polyline(&mut self, points: &[(i64, i64)], c: [u8; 3]) {
        let pts: Vec<String> = points.iter().map(|(x, y)| format!("{x},{y}")).collect();
        self.body += &format!(
            "<polyline fill=\"none\" stroke-width=\"1.5\" stroke=\"{}\" points=\"{}\"/>\n",
            rgb(c),
            pts.join(" ")
        );
    }
}

impl Canvas {
    fn new() -> Self {
        Self {
            px: vec![255; W * H * 3],
        }
    }

    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < W && (y as usize) < H {
            let i = (y as usize * W + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }
}

impl Surface for Canvas {
    fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3]) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        loop {
            self.set(x, y, c);
            self.set(x, y + 1, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    fn text(&mut self, x: i64, y: i64, s: &str, c: [u8; 3]) {
        for (n, ch) in s.chars().enumerate() {
            let glyph = font8x8::BASIC_FONTS.get(ch).unwrap_or([0; 8]);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        self.set(x + n as i64 * 8 + col, y + row as i64, c);
                    }
                }
            }
        }
    }
}

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(t);
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Plot `series` into `path`: SVG if it ends in `.svg`, else PNG.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    if path.extension().is_some_and(|e| e == "svg") {
        let mut svg = Svg {
            body: String::new(),
        };
        draw(&mut svg, title, x_label, y_label, series);
        let doc = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" viewBox=\"0 0 {W} {H}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n{}</svg>\n",
            svg.body
        );
        return std::fs::write(path, doc)
            .with_context(|| format!("cannot write {}", path.display()));
    }
    let mut c = Canvas::new();
    draw(&mut c, title, x_label, y_label, series);
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), W as u32, H as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc
        .write_header()
        .with_context(|| format!("writing {}", path.display()))?;
    w.write_image_data(&c.px)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

fn draw(c: &mut impl Surface, title: &str, x_label: &str, y_label: &str, series: &[Series]) {
    let finite = |v: f64| v.is_finite();
    let pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| finite(*x) && finite(*y));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if y1 - y0 < 1e-9 {
        y0 -= 0.5;
        y1 += 0.5;
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let pw = (W - LEFT - RIGHT) as f64;
    let ph = (H - TOP - BOTTOM) as f64;
    let map = |x: f64, y: f64| {
        (
            LEFT as i64 + ((x - x0) / (x1 - x0) * pw) as i64,
            TOP as i64 + ((y1 - y) / (y1 - y0) * ph) as i64,
        )
    };
    let black = [0, 0, 0];
    let grey = [220, 220, 220];
    for t in nice_ticks(x0, x1) {
        let (x, _) = map(t, y0);
        c.line((x, TOP as i64), (x, (H - BOTTOM) as i64), grey);
        let label = fmt_tick(t);
        c.text(
            x - 4 * label.len() as i64,
            (H - BOTTOM + 8) as i64,
            &label,
            black,
        );
    }
    for t in nice_ticks(y0, y1) {
        let (_, y) = map(x0, t);
        c.line((LEFT as i64, y), ((W - RIGHT) as i64, y), grey);
        let label = fmt_tick(t);
        c.text(
            LEFT as i64 - 8 - 8 * label.len() as i64,
            y - 4,
            &label,
            black,
        );
    }
    let (bl, br, bt, bb) = (
        LEFT as i64,
        (W - RIGHT) as i64,
        TOP as i64,
        (H - BOTTOM) as i64,
    );
    c.line((bl, bt), (br, bt), black);
    c.line((bl, bb), (br, bb), black);
    c.line((bl, bt), (bl, bb), black);
    c.line((br, bt), (br, bb), black);
    c.text(LEFT as i64, 14, title, black);
    c.text(
        (W / 2) as i64 - 4 * x_label.len() as i64,
        (H - 20) as i64,
        x_label,
        black,
    );
    c.text(8, 14 + 12, y_label, black);
    for (n, s) in series.iter().enumerate() {
        let points: Vec<(i64, i64)> = s
            .points
            .iter()
            .filter(|(x, y)| finite(*x) && finite(*y))
            .map(|&(x, y)| map(x, y))
            .collect();
        c.polyline(&points, s.color);
        let ly = TOP as i64 + 10 + 14 * n as i64;
        c.line((br - 170, ly + 4), (br - 140, ly + 4), s.color);
        c.text(br - 130, ly, s.label, black);
    }
}
