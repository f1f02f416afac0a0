//! A small dependency-free SVG writer: stacked line-plot panels and heat maps.
//!
//! Output is deterministic (same input → same bytes): coordinates are written with two
//! fixed decimals, element order follows input order, and no timestamps or random ids are
//! used. Colours: Okabe–Ito (colour-blind friendly) for series, a viridis approximation for
//! heat maps.

use std::fmt::Write as _;

/// One line of a panel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Data points `(x, y)`; a non-finite coordinate breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Draw dashed instead of solid.
    pub dashed: bool,
}

/// One plot panel (axes, lines, legend).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title above the axes.
    pub title: String,
    /// x axis label, with units, e.g. `"t (s)"`.
    pub x_label: String,
    /// y axis label, with units.
    pub y_label: String,
    /// The lines, drawn in order with palette colours `PALETTE[i % 8]`.
    pub series: Vec<Series>,
    /// optional horizontal band to shade (y_lo, y_hi), e.g. the 5% tolerance band
    pub band: Option<(f64, f64)>,
    /// optional fixed y range
    pub y_range: Option<(f64, f64)>,
}

/// Okabe–Ito palette, reordered so that the first colours read well on white (yellow last).
pub const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

/// Viridis anchor colours at t = 0, 1/8, …, 1 (linear interpolation in sRGB between them).
const VIRIDIS: [(u8, u8, u8); 9] = [
    (0x44, 0x01, 0x54),
    (0x47, 0x2d, 0x7b),
    (0x3b, 0x52, 0x8b),
    (0x2c, 0x72, 0x8e),
    (0x21, 0x91, 0x8c),
    (0x28, 0xae, 0x80),
    (0x5e, 0xc9, 0x62),
    (0xad, 0xdc, 0x30),
    (0xfd, 0xe7, 0x25),
];

const WIDTH: f64 = 720.0;
const PANEL_H: f64 = 260.0;
const FONT: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";
const NAN_GREY: &str = "#bdbdbd";
/// Approximate advance of one character, as a fraction of the font size.
const CHAR_W: f64 = 0.6;

// ---------------------------------------------------------------------------------------
// Ticks
// ---------------------------------------------------------------------------------------

/// A set of tick values `i·m·10^k` (m ∈ {1, 2, 5}).
#[derive(Debug, Clone)]
struct Ticks {
    values: Vec<f64>,
    step: f64,
    /// axis range covered (the tick hull in covering mode, the input range otherwise)
    lo: f64,
    hi: f64,
}

/// `x/s` rounded to the nearest integer when it is within 1e-9 of it.
fn quot(x: f64, s: f64) -> f64 {
    let q = x / s;
    if (q - q.round()).abs() < 1e-9 {
        q.round()
    } else {
        q
    }
}

/// `n·10^k` computed so that the result is the double nearest to the decimal value.
fn scaled(n: f64, k: i32) -> f64 {
    if k >= 0 {
        n * 10f64.powi(k)
    } else {
        n / 10f64.powi(-k)
    }
}

fn sane_range(lo: f64, hi: f64) -> (f64, f64) {
    let (mut lo, mut hi) = if lo.is_finite() && hi.is_finite() {
        (lo.min(hi), lo.max(hi))
    } else {
        (0.0, 1.0)
    };
    if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()).max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        lo -= d;
        hi += d;
    }
    (lo, hi)
}

/// 1-2-5 ticks; `cover`: ticks span the range (first ≤ lo, last ≥ hi) and the axis is
/// widened to them, otherwise only ticks inside `[lo, hi]`. Picks the smallest step that
/// gives at most 8 ticks (which gives at least 4 in covering mode).
fn ticks(lo: f64, hi: f64, cover: bool) -> Ticks {
    let (lo, hi) = sane_range(lo, hi);
    let span = hi - lo;
    let k0 = span.log10().floor() as i32 - 3;
    for k in k0..=k0 + 6 {
        for m in [1.0, 2.0, 5.0] {
            let step = scaled(m, k);
            let (i0, i1) = if cover {
                (quot(lo, step).floor(), quot(hi, step).ceil())
            } else {
                (quot(lo, step).ceil(), quot(hi, step).floor())
            };
            if i1 - i0 + 1.0 <= 8.0 {
                let values: Vec<f64> = (i0 as i64..=i1 as i64)
                    .map(|i| scaled(i as f64 * m, k))
                    .collect();
                let (alo, ahi) = if cover {
                    (values[0], values[values.len() - 1])
                } else {
                    (lo, hi)
                };
                return Ticks {
                    values,
                    step,
                    lo: alo,
                    hi: ahi,
                };
            }
        }
    }
    Ticks {
        values: vec![lo, hi],
        step: span,
        lo,
        hi,
    }
}

/// "Nice" tick values covering `[lo, hi]`: multiples of a 1-2-5 step (4–8 of them), the
/// first ≤ lo and the last ≥ hi. Each value is the double nearest its decimal (e.g. `0.3`,
/// not `0.30000000000000004`). Degenerate or non-finite ranges are widened.
pub fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    ticks(lo, hi, true).values
}

/// "Nice" tick values inside `[lo, hi]` (the axis keeps the given range): multiples of the
/// smallest 1-2-5 step that gives at most 8 ticks.
pub fn nice_ticks_within(lo: f64, hi: f64) -> Vec<f64> {
    ticks(lo, hi, false).values
}

/// Formats a tick value with as many decimals as the tick step needs (`step` = 0.5 → one
/// decimal); very large (≥ 1e6) or small-step (< 1e-5) values use exponent notation
/// (`2e-7`, `1.5e6`).
pub fn format_tick(value: f64, step: f64) -> String {
    let sci = value.abs() >= 1e6 || step_exp(step) < -5;
    fmt_tick(value, step, sci)
}

/// Decimal exponent of a step, robust to 0.1 = 9.99…e-2.
fn step_exp(step: f64) -> i32 {
    let step = step.abs();
    if step > 0.0 && step.is_finite() {
        (step.log10() + 1e-9).floor() as i32
    } else {
        0
    }
}

fn fmt_tick(value: f64, step: f64, sci: bool) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    let ke = step_exp(step);
    let mag = value.abs();
    let s = if sci {
        if mag < 0.5 * step.abs() {
            return "0".to_string();
        }
        let me = (mag.log10() + 1e-9).floor() as i32;
        let digits = (me - ke).clamp(0, 15) as usize;
        let t = format!("{:.*e}", digits, value);
        // trim mantissa zeros: "1.500e6" → "1.5e6"
        match t.split_once('e') {
            Some((mant, exp)) if mant.contains('.') => {
                let mant = mant.trim_end_matches('0').trim_end_matches('.');
                format!("{mant}e{exp}")
            }
            _ => t,
        }
    } else {
        let dec = (-ke).max(0) as usize;
        format!("{:.*}", dec, value)
    };
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Labels for a tick set, all in the same notation.
fn tick_labels(t: &Ticks) -> Vec<String> {
    let max = t.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sci = max >= 1e6 || step_exp(t.step) < -5;
    t.values.iter().map(|&v| fmt_tick(v, t.step, sci)).collect()
}

// ---------------------------------------------------------------------------------------
// Small helpers
// ---------------------------------------------------------------------------------------

/// XML-escapes text and attribute values.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' => {} // invalid in XML 1.0
            c => o.push(c),
        }
    }
    o
}

/// A coordinate with two fixed decimals (clamped to ±1e6 px, no "-0.00").
fn n(v: f64) -> String {
    let v = if v.is_nan() { 0.0 } else { v.clamp(-1e6, 1e6) };
    let s = format!("{v:.2}");
    if s == "-0.00" { "0.00".to_string() } else { s }
}

fn text_w(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * CHAR_W
}

/// Greedy word wrap at `max` characters.
fn wrap(s: &str, max: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for w in s.split_whitespace() {
        if !cur.is_empty() && cur.chars().count() + 1 + w.chars().count() > max {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(w);
    }
    if !cur.is_empty() || lines.is_empty() {
        lines.push(cur);
    }
    lines
}

/// Linear map from data `[d0, d1]` to pixels `[p0, p1]`.
#[derive(Clone, Copy)]
struct Map {
    d0: f64,
    d1: f64,
    p0: f64,
    p1: f64,
}

impl Map {
    fn at(&self, v: f64) -> f64 {
        self.p0 + (v - self.d0) / (self.d1 - self.d0) * (self.p1 - self.p0)
    }
}

fn svg_open(out: &mut String, height: f64) {
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="{FONT}">"#,
        w = WIDTH,
        h = n(height)
    );
    let _ = writeln!(
        out,
        r##"<rect x="0" y="0" width="{}" height="{}" fill="#ffffff"/>"##,
        WIDTH,
        n(height)
    );
}

/// `x=".." y=".." width=".." height=".."` of an SVG rect, numbers as [`n`] writes them.
fn rect_box(x: f64, y: f64, w: f64, h: f64) -> String {
    format!(
        r#"x="{}" y="{}" width="{}" height="{}""#,
        n(x),
        n(y),
        n(w),
        n(h)
    )
}

/// Writes the wrapped caption, returns the height it takes.
fn caption_block(out: &mut String, caption: &str) -> f64 {
    let lines = wrap(caption, ((WIDTH - 20.0) / (13.0 * CHAR_W)) as usize);
    for (i, l) in lines.iter().enumerate() {
        let _ = writeln!(
            out,
            r##"<text x="10.00" y="{}" font-size="13" font-weight="bold" fill="#222222">{}</text>"##,
            n(19.0 + 17.0 * i as f64),
            esc(l)
        );
    }
    14.0 + 17.0 * lines.len() as f64
}

/// x-axis ticks, labels and axis label below a plot area.
fn x_axis(out: &mut String, t: &Ticks, m: Map, pb: f64, grid_top: Option<f64>, label: &str) {
    for (v, l) in t.values.iter().zip(tick_labels(t)) {
        let x = m.at(*v);
        if let Some(top) = grid_top {
            let _ = writeln!(
                out,
                r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#e6e6e6" stroke-width="1"/>"##,
                n(top),
                n(pb),
                x = n(x)
            );
        }
        let _ = writeln!(
            out,
            r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#444444" stroke-width="1"/>"##,
            n(pb),
            n(pb + 4.0),
            x = n(x)
        );
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="10" text-anchor="middle" fill="#333333">{}</text>"##,
            n(x),
            n(pb + 15.0),
            esc(&l)
        );
    }
    let _ = writeln!(
        out,
        r##"<text x="{}" y="{}" font-size="11" text-anchor="middle" fill="#222222">{}</text>"##,
        n(0.5 * (m.p0 + m.p1)),
        n(pb + 32.0),
        esc(label)
    );
}

/// y-axis ticks, labels and rotated axis label left of a plot area.
fn y_axis(out: &mut String, t: &Ticks, m: Map, pl: f64, grid_right: Option<f64>, label: &str) {
    for (v, l) in t.values.iter().zip(tick_labels(t)) {
        let y = m.at(*v);
        if let Some(right) = grid_right {
            let colour = if *v == 0.0 { "#bbbbbb" } else { "#e6e6e6" };
            let _ = writeln!(
                out,
                r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="{colour}" stroke-width="1"/>"#,
                n(pl),
                n(right),
                y = n(y)
            );
        }
        let _ = writeln!(
            out,
            r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#444444" stroke-width="1"/>"##,
            n(pl - 4.0),
            n(pl),
            y = n(y)
        );
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="10" text-anchor="end" fill="#333333">{}</text>"##,
            n(pl - 6.0),
            n(y + 3.5),
            esc(&l)
        );
    }
    let mid = 0.5 * (m.p0 + m.p1);
    let _ = writeln!(
        out,
        r##"<text x="0" y="0" transform="translate(15.00,{}) rotate(-90)" font-size="11" text-anchor="middle" fill="#222222">{}</text>"##,
        n(mid),
        esc(label)
    );
}

// ---------------------------------------------------------------------------------------
// Line plot
// ---------------------------------------------------------------------------------------

struct PanelLayout {
    xt: Ticks,
    yt: Ticks,
}

fn finite_extent(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    vals.filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
}

/// x: the exact data extent; y: `y_range`, or the data extent (and band) padded by 4 %;
/// ticks inside.
fn layout_panel(p: &Panel) -> PanelLayout {
    let pts = || {
        p.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|q| q.0.is_finite() && q.1.is_finite())
    };
    let (x0, x1) = finite_extent(pts().map(|q| q.0)).unwrap_or((0.0, 1.0));
    let xt = ticks(x0, x1, false);
    let yt = match p.y_range {
        Some((a, b)) if a.is_finite() && b.is_finite() && a != b => ticks(a, b, false),
        _ => {
            let band = p.band.iter().flat_map(|&(a, b)| [a, b]);
            let ys = pts().map(|q| q.1).chain(band);
            let (y0, y1) = finite_extent(ys).unwrap_or((0.0, 1.0));
            let (y0, y1) = sane_range(y0, y1);
            let pad = 0.04 * (y1 - y0);
            ticks(y0 - pad, y1 + pad, false)
        }
    };
    PanelLayout { xt, yt }
}

/// Splits a series into runs of finite points, mapped to pixels.
fn pixel_runs(s: &Series, mx: Map, my: Map) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in &s.points {
        if x.is_finite() && y.is_finite() {
            cur.push((mx.at(x), my.at(y)));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Pixel samples along all series (vertices and 3 points per segment), for legend placement.
fn samples(runs: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let mut px = Vec::new();
    for run in runs {
        px.push(run[0]);
        for w in run.windows(2) {
            for k in 1..=4 {
                let f = k as f64 / 4.0;
                px.push((
                    w[0].0 + f * (w[1].0 - w[0].0),
                    w[0].1 + f * (w[1].1 - w[0].1),
                ));
            }
        }
    }
    px
}

/// Geometry of one panel's plot area.
#[derive(Clone, Copy)]
struct Area {
    pl: f64,
    pt: f64,
    pr: f64,
    pb: f64,
}

const LEGEND_ROW: f64 = 13.0;
const LEGEND_GAP: f64 = 3.0;
/// Legend label wrap width (characters).
const LEGEND_CHARS: usize = 32;

/// Wrapped legend labels and the legend box size.
fn legend_box(series: &[Series]) -> (Vec<Vec<String>>, f64, f64) {
    let lines: Vec<Vec<String>> = series
        .iter()
        .map(|s| wrap(&s.label, LEGEND_CHARS))
        .collect();
    let w = lines
        .iter()
        .flatten()
        .map(|l| text_w(l, 10.0))
        .fold(0.0, f64::max)
        + 42.0;
    let rows: usize = lines.iter().map(Vec::len).sum();
    let h = LEGEND_ROW * rows as f64 + LEGEND_GAP * series.len() as f64 + 6.0;
    (lines, w, h)
}

/// The inside corner (top-right, top-left, bottom-right, bottom-left, first wins ties)
/// whose legend box covers the fewest samples, with that count.
fn best_corner(w: f64, h: f64, a: Area, px: &[(f64, f64)]) -> ((f64, f64), usize) {
    let pad = 6.0;
    let corners = [
        (a.pr - pad - w, a.pt + pad),
        (a.pl + pad, a.pt + pad),
        (a.pr - pad - w, a.pb - pad - h),
        (a.pl + pad, a.pb - pad - h),
    ];
    let covered = |&(x, y): &(f64, f64)| {
        px.iter()
            .filter(|q| {
                q.0 >= x - 2.0 && q.0 <= x + w + 2.0 && q.1 >= y - 2.0 && q.1 <= y + h + 2.0
            })
            .count()
    };
    let mut best = (corners[0], covered(&corners[0]));
    for c in &corners[1..] {
        let k = covered(c);
        if k < best.1 {
            best = (*c, k);
        }
    }
    best
}

fn panel_maps(lay: &PanelLayout, a: Area) -> (Map, Map) {
    (
        Map {
            d0: lay.xt.lo,
            d1: lay.xt.hi,
            p0: a.pl,
            p1: a.pr,
        },
        Map {
            d0: lay.yt.lo,
            d1: lay.yt.hi,
            p0: a.pb,
            p1: a.pt,
        },
    )
}

/// Stack panels vertically in one SVG (width 720 px, 260 px per panel), with a caption line
/// at top (wrapped onto more lines if long).
///
/// Each panel: the x axis spans the data exactly, the y axis spans `y_range` or the data
/// (and band) plus 4 %; nice 1-2-5 ticks inside, light grid lines, the optional shaded band,
/// one polyline per series (broken at non-finite points; isolated points drawn as dots) and
/// a legend. The legend goes in the plot-area corner that covers no data; if some panel has
/// no such corner, every panel's legend moves to a column right of the plots (the plots
/// narrow so that the stacked x axes stay aligned).
pub fn line_plot(caption: &str, panels: &[Panel]) -> String {
    let mut out = String::new();
    let mut body = String::new();
    let cap_h = caption_block(&mut body, caption);
    let height = cap_h + PANEL_H * panels.len().max(1) as f64;
    svg_open(&mut out, height);
    out.push_str(&body);

    let layouts: Vec<PanelLayout> = panels.iter().map(layout_panel).collect();
    // Common left margin so that stacked x axes line up.
    let max_label = layouts
        .iter()
        .flat_map(|l| tick_labels(&l.yt))
        .map(|s| text_w(&s, 10.0))
        .fold(0.0, f64::max);
    let pl = (max_label + 36.0).max(56.0).ceil();
    let area = |i: usize, pr: f64| {
        let top = cap_h + PANEL_H * i as f64;
        Area {
            pl,
            pt: top + 28.0,
            pr,
            pb: top + PANEL_H - 46.0,
        }
    };
    let boxes: Vec<(Vec<Vec<String>>, f64, f64)> =
        panels.iter().map(|p| legend_box(&p.series)).collect();
    // Pass 1: does every legend fit in a free corner at full width?
    let full_pr = WIDTH - 16.0;
    let all_fit = panels.iter().enumerate().all(|(i, p)| {
        if p.series.is_empty() {
            return true;
        }
        let a = area(i, full_pr);
        let (mx, my) = panel_maps(&layouts[i], a);
        let runs: Vec<Vec<(f64, f64)>> = p
            .series
            .iter()
            .flat_map(|s| pixel_runs(s, mx, my))
            .collect();
        best_corner(boxes[i].1, boxes[i].2, a, &samples(&runs)).1 == 0
    });
    let col_w = boxes.iter().map(|b| b.1).fold(0.0, f64::max);
    let pr = if all_fit {
        full_pr
    } else {
        (WIDTH - 10.0 - col_w - 10.0).floor()
    };

    for (i, (p, lay)) in panels.iter().zip(&layouts).enumerate() {
        let a = area(i, pr);
        let Area { pl, pt, pr, pb } = a;
        let top = cap_h + PANEL_H * i as f64;
        let (mx, my) = panel_maps(lay, a);
        let _ = writeln!(out, r#"<g id="panel-{i}">"#);
        let _ = writeln!(
            out,
            r#"<clipPath id="clip-{i}"><rect {}/></clipPath>"#,
            rect_box(pl, pt, pr - pl, pb - pt)
        );
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="12" font-weight="bold" text-anchor="middle" fill="#222222">{}</text>"##,
            n(0.5 * (pl + pr)),
            n(top + 18.0),
            esc(&p.title)
        );
        x_axis(&mut out, &lay.xt, mx, pb, Some(pt), &p.x_label);
        y_axis(&mut out, &lay.yt, my, pl, Some(pr), &p.y_label);

        let _ = writeln!(out, r#"<g clip-path="url(#clip-{i})">"#);
        if let Some((ba, bb)) = p.band
            && !ba.is_nan()
            && !bb.is_nan()
        {
            let ya = my.at(ba).clamp(pt - 1.0, pb + 1.0);
            let yb = my.at(bb).clamp(pt - 1.0, pb + 1.0);
            let _ = writeln!(
                out,
                r##"<rect class="band" {} fill="#808080" fill-opacity="0.18" stroke="none"/>"##,
                rect_box(pl, ya.min(yb), pr - pl, (ya - yb).abs())
            );
        }
        let mut all_runs: Vec<Vec<(f64, f64)>> = Vec::new();
        for (si, s) in p.series.iter().enumerate() {
            let colour = PALETTE[si % PALETTE.len()];
            let dash = if s.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            for run in pixel_runs(s, mx, my) {
                if run.len() == 1 {
                    let _ = writeln!(
                        out,
                        r#"<circle cx="{}" cy="{}" r="1.80" fill="{colour}"/>"#,
                        n(run[0].0),
                        n(run[0].1)
                    );
                } else {
                    let pts: Vec<String> = run
                        .iter()
                        .map(|&(x, y)| format!("{},{}", n(x), n(y)))
                        .collect();
                    let _ = writeln!(
                        out,
                        r#"<polyline fill="none" stroke="{colour}" stroke-width="1.60" stroke-linejoin="round" stroke-linecap="round"{dash} points="{}"/>"#,
                        pts.join(" ")
                    );
                }
                all_runs.push(run);
            }
        }
        let _ = writeln!(out, "</g>");
        let _ = writeln!(
            out,
            r##"<rect {} fill="none" stroke="#444444" stroke-width="1"/>"##,
            rect_box(pl, pt, pr - pl, pb - pt)
        );
        if !p.series.is_empty() {
            let (lines, w, h) = &boxes[i];
            let at = if all_fit {
                best_corner(*w, *h, a, &samples(&all_runs)).0
            } else {
                (pr + 10.0, pt)
            };
            legend(&mut out, &p.series, lines, at, *w, *h);
        }
        let _ = writeln!(out, "</g>");
    }
    out.push_str("</svg>\n");
    out
}

fn legend(
    out: &mut String,
    series: &[Series],
    lines: &[Vec<String>],
    (x, y): (f64, f64),
    w: f64,
    h: f64,
) {
    let _ = writeln!(
        out,
        r##"<g class="legend"><rect {} fill="#ffffff" fill-opacity="0.85" stroke="#999999" stroke-width="0.8" rx="2"/>"##,
        rect_box(x, y, w, h)
    );
    let mut yy = y + 3.0 + 0.5 * LEGEND_GAP + 0.5 * LEGEND_ROW;
    for (i, (s, ls)) in series.iter().zip(lines).enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let dash = if s.dashed {
            r#" stroke-dasharray="6 4""#
        } else {
            ""
        };
        let _ = writeln!(
            out,
            r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="{colour}" stroke-width="1.80"{dash}/>"#,
            n(x + 6.0),
            n(x + 32.0),
            y = n(yy)
        );
        for (k, l) in ls.iter().enumerate() {
            let _ = writeln!(
                out,
                r##"<text x="{}" y="{}" font-size="10" fill="#222222">{}</text>"##,
                n(x + 37.0),
                n(yy + 3.5 + LEGEND_ROW * k as f64),
                esc(l)
            );
        }
        yy += LEGEND_ROW * ls.len() as f64 + LEGEND_GAP;
    }
    let _ = writeln!(out, "</g>");
}

// ---------------------------------------------------------------------------------------
// Heat map
// ---------------------------------------------------------------------------------------

/// Viridis approximation at `t ∈ [0, 1]` (clamped) as `#rrggbb`.
pub fn viridis(t: f64) -> String {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let f = t * (VIRIDIS.len() - 1) as f64;
    let i = (f.floor() as usize).min(VIRIDIS.len() - 2);
    let u = f - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |x: u8, y: u8| (x as f64 + u * (y as f64 - x as f64)).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        mix(a.0, b.0),
        mix(a.1, b.1),
        mix(a.2, b.2)
    )
}

/// Cell edges for cell centres `c` (midpoints; outer edges extended by half a spacing).
fn edges(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => vec![],
        1 => vec![c[0] - 0.5, c[0] + 0.5],
        k => {
            let mut e = Vec::with_capacity(k + 1);
            e.push(c[0] - 0.5 * (c[1] - c[0]));
            for w in c.windows(2) {
                e.push(0.5 * (w[0] + w[1]));
            }
            e.push(c[k - 1] + 0.5 * (c[k - 1] - c[k - 2]));
            e
        }
    }
}

/// Marching squares over cell centres: segments of the `z = level` iso-line, in data
/// coordinates. Cells with a non-finite corner are skipped; saddles are resolved with the
/// cell-centre average.
fn contour_segments(
    xs: &[f64],
    ys: &[f64],
    z: &dyn Fn(usize, usize) -> f64,
    level: f64,
) -> Vec<((f64, f64), (f64, f64))> {
    let mut segs = Vec::new();
    if xs.len() < 2 || ys.len() < 2 || !level.is_finite() {
        return segs;
    }
    for iy in 0..ys.len() - 1 {
        for ix in 0..xs.len() - 1 {
            // corners: 0 = (ix,iy), 1 = (ix+1,iy), 2 = (ix+1,iy+1), 3 = (ix,iy+1)
            let c = [
                (xs[ix], ys[iy], z(ix, iy)),
                (xs[ix + 1], ys[iy], z(ix + 1, iy)),
                (xs[ix + 1], ys[iy + 1], z(ix + 1, iy + 1)),
                (xs[ix], ys[iy + 1], z(ix, iy + 1)),
            ];
            if c.iter().any(|p| !p.2.is_finite()) {
                continue;
            }
            let above = c.map(|p| p.2 >= level);
            // edge e joins corners e and e+1 (mod 4): 0 bottom, 1 right, 2 top, 3 left
            let cross = |e: usize| -> Option<(f64, f64)> {
                let (a, b) = (c[e], c[(e + 1) % 4]);
                if above[e] == above[(e + 1) % 4] {
                    return None;
                }
                let t = (level - a.2) / (b.2 - a.2);
                Some((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)))
            };
            let hits: Vec<(usize, (f64, f64))> =
                (0..4).filter_map(|e| cross(e).map(|p| (e, p))).collect();
            match hits.len() {
                2 => segs.push((hits[0].1, hits[1].1)),
                4 => {
                    let centre = 0.25 * (c[0].2 + c[1].2 + c[2].2 + c[3].2);
                    let p = |e: usize| hits[e].1;
                    if (centre >= level) == above[0] {
                        // corner 0's class connects through the centre: cut off corners 1, 3
                        segs.push((p(0), p(1)));
                        segs.push((p(2), p(3)));
                    } else {
                        // cut off corners 0 and 2
                        segs.push((p(3), p(0)));
                        segs.push((p(1), p(2)));
                    }
                }
                _ => {}
            }
        }
    }
    segs
}

/// A heat map of z over a regular x × y grid (z[iy][ix]), with a colour bar and labelled
/// axes; `contour` draws the z = level iso-line (marching squares) if given.
///
/// `xs`, `ys` are cell centres (ascending); cells extend half-way to their neighbours.
/// Colours: viridis approximation over the finite z range; non-finite or missing cells
/// (ragged `z`) are grey and listed as "NaN" under the colour bar; a constant z is drawn
/// in the middle colour. The contour is drawn white over a dark halo and marked on the
/// colour bar.
#[allow(clippy::too_many_arguments)]
pub fn heat_map(
    caption: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    z: &[Vec<f64>],
    z_label: &str,
    contour: Option<f64>,
) -> String {
    let mut out = String::new();
    let mut body = String::new();
    let cap_h = caption_block(&mut body, caption);
    let plot_h = 380.0;
    let pt = cap_h + 8.0;
    let pb = pt + plot_h;
    let height = pb + if contour.is_some() { 62.0 } else { 46.0 };
    svg_open(&mut out, height);
    out.push_str(&body);

    let zat = |ix: usize, iy: usize| -> f64 {
        match z.get(iy).and_then(|r| r.get(ix)) {
            Some(v) if v.is_finite() => *v,
            _ => f64::NAN,
        }
    };
    let ex = edges(xs);
    let ey = edges(ys);
    let ext = |e: &[f64]| finite_extent(e.iter().copied());
    let (Some((x0, x1)), Some((y0, y1))) = (ext(&ex), ext(&ey)) else {
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="12" text-anchor="middle" fill="#666666">no data</text>"##,
            n(WIDTH / 2.0),
            n(0.5 * (pt + pb))
        );
        out.push_str("</svg>\n");
        return out;
    };
    let xt = ticks(x0, x1, false);
    let yt = ticks(y0, y1, false);
    let (x0, x1) = (xt.lo, xt.hi);
    let (y0, y1) = (yt.lo, yt.hi);

    let mut zmin = f64::INFINITY;
    let mut zmax = f64::NEG_INFINITY;
    let mut any_nan = false;
    for iy in 0..ys.len() {
        for ix in 0..xs.len() {
            let v = zat(ix, iy);
            if v.is_finite() {
                zmin = zmin.min(v);
                zmax = zmax.max(v);
            } else {
                any_nan = true;
            }
        }
    }
    let constant = zmin.is_finite() && zmin == zmax;
    let (zlo, zhi) = sane_range(zmin, zmax);
    let zt = ticks(zlo, zhi, false);
    let colour_of = |v: f64| -> String {
        if !v.is_finite() {
            NAN_GREY.to_string()
        } else if constant {
            viridis(0.5)
        } else {
            viridis((v - zlo) / (zhi - zlo))
        }
    };

    let max_label = tick_labels(&yt)
        .iter()
        .map(|s| text_w(s, 10.0))
        .fold(0.0, f64::max);
    let pl = (max_label + 36.0).max(56.0).ceil();
    let zlab_w = tick_labels(&zt)
        .iter()
        .map(|s| text_w(s, 10.0))
        .fold(0.0, f64::max);
    // colour bar: 16 px wide, then ticks, labels and the rotated z label
    let bar_w = 16.0;
    let pr = (WIDTH - 20.0 - 14.0 - zlab_w - 8.0 - bar_w - 18.0).floor();
    let bx = pr + 18.0;
    let mx = Map {
        d0: x0,
        d1: x1,
        p0: pl,
        p1: pr,
    };
    let my = Map {
        d0: y0,
        d1: y1,
        p0: pb,
        p1: pt,
    };

    let _ = writeln!(
        out,
        r#"<clipPath id="hm-clip"><rect {}/></clipPath>"#,
        rect_box(pl, pt, pr - pl, pb - pt)
    );
    let _ = writeln!(
        out,
        r##"<rect {} fill="{NAN_GREY}"/>"##,
        rect_box(pl, pt, pr - pl, pb - pt)
    );
    let _ = writeln!(
        out,
        r#"<g clip-path="url(#hm-clip)" shape-rendering="crispEdges">"#
    );
    for iy in 0..ys.len() {
        let (ya, yb) = (my.at(ey[iy]), my.at(ey[iy + 1]));
        for ix in 0..xs.len() {
            let (xa, xb) = (mx.at(ex[ix]), mx.at(ex[ix + 1]));
            let c = colour_of(zat(ix, iy));
            let _ = writeln!(
                out,
                r#"<rect {} fill="{c}"/>"#,
                rect_box(xa.min(xb), ya.min(yb), (xb - xa).abs(), (yb - ya).abs())
            );
        }
    }
    let _ = writeln!(out, "</g>");

    if let Some(level) = contour {
        let segs = contour_segments(xs, ys, &zat, level);
        if !segs.is_empty() {
            let mut d = String::new();
            for (a, b) in &segs {
                let _ = write!(
                    d,
                    "M{} {}L{} {}",
                    n(mx.at(a.0)),
                    n(my.at(a.1)),
                    n(mx.at(b.0)),
                    n(my.at(b.1))
                );
            }
            let _ = writeln!(
                out,
                r##"<g class="contour" clip-path="url(#hm-clip)" fill="none" stroke-linecap="round"><path d="{d}" stroke="#000000" stroke-opacity="0.55" stroke-width="3.20"/><path d="{d}" stroke="#ffffff" stroke-width="1.50"/></g>"##
            );
        }
    }
    let _ = writeln!(
        out,
        r##"<rect {} fill="none" stroke="#444444" stroke-width="1"/>"##,
        rect_box(pl, pt, pr - pl, pb - pt)
    );
    x_axis(&mut out, &xt, mx, pb, None, x_label);
    y_axis(&mut out, &yt, my, pl, None, y_label);

    // Colour bar (gradient stops at the viridis anchors).
    let _ = writeln!(
        out,
        r#"<linearGradient id="hm-viridis" x1="0" y1="1" x2="0" y2="0">"#
    );
    if constant {
        let _ = writeln!(
            out,
            r#"<stop offset="0" stop-color="{c}"/><stop offset="1" stop-color="{c}"/>"#,
            c = viridis(0.5)
        );
    } else {
        for i in 0..VIRIDIS.len() {
            let t = i as f64 / (VIRIDIS.len() - 1) as f64;
            let _ = writeln!(
                out,
                r#"<stop offset="{:.4}" stop-color="{}"/>"#,
                t,
                viridis(t)
            );
        }
    }
    let _ = writeln!(out, "</linearGradient>");
    let _ = writeln!(
        out,
        r##"<rect {} fill="url(#hm-viridis)" stroke="#444444" stroke-width="0.8"/>"##,
        rect_box(bx, pt, bar_w, pb - pt)
    );
    let mz = Map {
        d0: zlo,
        d1: zhi,
        p0: pb,
        p1: pt,
    };
    for (v, l) in zt.values.iter().zip(tick_labels(&zt)) {
        let y = mz.at(*v);
        let _ = writeln!(
            out,
            r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#444444" stroke-width="1"/>"##,
            n(bx + bar_w),
            n(bx + bar_w + 4.0),
            y = n(y)
        );
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="10" fill="#333333">{}</text>"##,
            n(bx + bar_w + 6.0),
            n(y + 3.5),
            esc(&l)
        );
    }
    let zl_x = WIDTH - 12.0;
    let _ = writeln!(
        out,
        r##"<text x="0" y="0" transform="translate({},{}) rotate(-90)" font-size="11" text-anchor="middle" fill="#222222">{}</text>"##,
        n(zl_x),
        n(0.5 * (pt + pb)),
        esc(z_label)
    );
    if any_nan {
        let _ = writeln!(
            out,
            r##"<rect x="{}" y="{}" width="{}" height="9.00" fill="{NAN_GREY}" stroke="#444444" stroke-width="0.8"/><text x="{}" y="{}" font-size="10" fill="#333333">NaN</text>"##,
            n(bx),
            n(pb + 8.0),
            n(bar_w),
            n(bx + bar_w + 6.0),
            n(pb + 16.0)
        );
    }
    if let Some(level) = contour {
        if level.is_finite() && level >= zlo && level <= zhi {
            let y = mz.at(level);
            let _ = writeln!(
                out,
                r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#000000" stroke-opacity="0.55" stroke-width="3.20"/><line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#ffffff" stroke-width="1.50"/>"##,
                n(bx - 3.0),
                n(bx + bar_w + 3.0),
                n(bx - 3.0),
                n(bx + bar_w + 3.0),
                y = n(y)
            );
        }
        let note = format!("white line: {z_label} = {level}");
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="10" text-anchor="end" fill="#333333">{}</text>"##,
            n(pr),
            n(pb + 50.0),
            esc(&note)
        );
    }
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo_panels() -> Vec<Panel> {
        let t: Vec<f64> = (0..=200).map(|i| i as f64 * 0.05).collect();
        vec![
            Panel {
                title: "Sway <θ> & slosh".into(),
                x_label: "t (s)".into(),
                y_label: "angle (rad)".into(),
                series: vec![
                    Series {
                        label: "unshaped".into(),
                        points: t.iter().map(|&x| (x, (2.0 * x).sin() * 0.1)).collect(),
                        dashed: true,
                    },
                    Series {
                        label: "ZV & ZVD".into(),
                        points: t
                            .iter()
                            .map(|&x| {
                                (
                                    x,
                                    if (4.0..4.5).contains(&x) {
                                        f64::NAN
                                    } else {
                                        0.02 * x.cos()
                                    },
                                )
                            })
                            .collect(),
                        dashed: false,
                    },
                ],
                band: Some((-0.05, 0.05)),
                y_range: None,
            },
            Panel {
                title: "Trolley".into(),
                x_label: "t (s)".into(),
                y_label: "x (m)".into(),
                series: vec![Series {
                    label: "position".into(),
                    points: t.iter().map(|&x| (x, x * x / 10.0)).collect(),
                    dashed: false,
                }],
                band: None,
                y_range: Some((0.0, 12.0)),
            },
        ]
    }

    #[test]
    fn line_plot_structure() {
        let s = line_plot("Caption with <tags> & ampersands", &demo_panels());
        assert!(s.starts_with("<svg"));
        assert!(s.ends_with("</svg>\n"));
        assert!(s.contains("Caption with &lt;tags&gt; &amp; ampersands"));
        assert!(s.contains("Sway &lt;θ&gt; &amp; slosh"));
        for l in ["unshaped", "ZV &amp; ZVD", "position"] {
            assert!(s.contains(&format!(">{l}</text>")), "legend {l}");
        }
        assert_eq!(s.matches(r#"class="band""#).count(), 1);
        assert!(s.contains("stroke-dasharray"));
        // NaN gap breaks the second series into two polylines: 1 + 2 + 1 polylines.
        assert_eq!(s.matches("<polyline").count(), 4);
        assert!(!s.contains("NaN") && !s.contains("inf"));
        // Balanced-ish markup
        assert_eq!(s.matches("<g").count(), s.matches("</g>").count());
    }

    #[test]
    fn crowded_legend_moves_to_column() {
        // Horizontal lines over the whole height: no free corner.
        let series = (0..12)
            .map(|k| Series {
                label: format!("s{k}"),
                points: vec![(0.0, k as f64), (1.0, k as f64)],
                dashed: false,
            })
            .collect();
        let p = Panel {
            series,
            ..Panel::default()
        };
        let s = line_plot("c", &[p]);
        let pat = r#"class="legend"><rect x=""#;
        let at = s.find(pat).unwrap() + pat.len();
        let x: f64 = s[at..].split('"').next().unwrap().parse().unwrap();
        assert!(x > 600.0, "legend at x = {x}");
        // ... and a sparse panel keeps it inside the full-width plot area.
        let s = line_plot("c", &demo_panels()[1..]);
        assert!(s.contains(r#"<clipPath id="clip-0"><rect x="56.00" y="59.00" width="648.00""#));
    }

    #[test]
    fn no_band_no_band_rect() {
        let mut p = demo_panels();
        p[0].band = None;
        let s = line_plot("x", &p);
        assert!(!s.contains(r#"class="band""#));
    }

    #[test]
    fn deterministic() {
        let p = demo_panels();
        assert_eq!(line_plot("c", &p), line_plot("c", &p));
        let (xs, ys, z) = demo_grid();
        assert_eq!(
            heat_map("h", "x", "y", &xs, &ys, &z, "z", Some(0.5)),
            heat_map("h", "x", "y", &xs, &ys, &z, "z", Some(0.5))
        );
    }

    #[test]
    fn ticks_are_nice() {
        let t = nice_ticks(0.0, 3.3);
        assert_eq!(t, vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]);
        let t = nice_ticks(-0.0123, 0.0456);
        assert_eq!(t, vec![-0.02, -0.01, 0.0, 0.01, 0.02, 0.03, 0.04, 0.05]);
        let labels: Vec<String> = t.iter().map(|&v| format_tick(v, 0.01)).collect();
        assert_eq!(
            labels,
            [
                "-0.02", "-0.01", "0.00", "0.01", "0.02", "0.03", "0.04", "0.05"
            ]
        );
        assert_eq!(nice_ticks(0.0, 1.0), vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(
            nice_ticks(0.3, 0.9),
            vec![0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
        );
        assert_eq!(nice_ticks(-120.0, 1130.0).len(), 8);
        assert_eq!(
            nice_ticks_within(0.3, 1.8),
            vec![0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8]
        );
        assert_eq!(
            nice_ticks_within(-1.0, 20.0),
            vec![0.0, 5.0, 10.0, 15.0, 20.0]
        );
        let tk = ticks(-1e-7, 1e-7, false);
        assert_eq!(tick_labels(&tk), ["-1e-7", "-5e-8", "0", "5e-8", "1e-7"]);
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(-0.0, 0.5), "0.0");
        assert_eq!(format_tick(2e-7, 1e-7), "2e-7");
        assert_eq!(format_tick(1.5e6, 5e5), "1.5e6");
        // 4–8 ticks over many ranges, step 1-2-5, covering
        for (lo, hi) in [
            (0.0, 1e-9),
            (1.0, 1.0001),
            (-3.0, 7.0),
            (0.01, 99.0),
            (5.0, 5.0),
            (-1e6, 3e7),
            (0.951, 1.055),
        ] {
            let t = nice_ticks(lo, hi);
            assert!((4..=8).contains(&t.len()), "{lo}..{hi}: {t:?}");
            assert!(
                t[0] <= lo.min(hi) && *t.last().unwrap() >= hi.max(lo),
                "{t:?}"
            );
            let step = t[1] - t[0];
            let mant = step / 10f64.powf(step.log10().floor());
            assert!(
                [1.0, 2.0, 5.0, 10.0]
                    .iter()
                    .any(|m| (mant - m).abs() < 1e-6),
                "{step}"
            );
        }
        // no float noise in labels
        for (lo, hi) in [(0.0, 0.7), (0.1, 0.35), (-0.0123, 0.0456)] {
            let tk = ticks(lo, hi, true);
            for l in tick_labels(&tk) {
                assert!(l.len() <= 6, "{l}");
            }
        }
    }

    fn demo_grid() -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
        let xs: Vec<f64> = (0..40).map(|i| 0.5 + i as f64 * 0.025).collect();
        let ys: Vec<f64> = (0..30).map(|i| i as f64 * 0.01).collect();
        let z = ys
            .iter()
            .map(|&y| {
                xs.iter()
                    .map(|&x| ((x - 1.0).powi(2) * 4.0 + y).min(1.0))
                    .collect()
            })
            .collect();
        (xs, ys, z)
    }

    #[test]
    fn heat_map_structure() {
        let (xs, ys, mut z) = demo_grid();
        z[3][5] = f64::NAN;
        let s = heat_map(
            "Residual & <V>",
            "ω/ω₀ (–)",
            "ζ (–)",
            &xs,
            &ys,
            &z,
            "V (–)",
            Some(0.05),
        );
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert!(s.contains("Residual &amp; &lt;V&gt;"));
        assert!(s.contains(NAN_GREY));
        assert!(s.contains(r#"class="contour""#));
        assert!(s.contains(">NaN</text>"));
        assert!(s.matches("<rect").count() >= xs.len() * ys.len());
        // constant z and ragged z do not panic and use the middle colour / grey
        let zc = vec![vec![2.0; xs.len()]; ys.len()];
        let s = heat_map("c", "x", "y", &xs, &ys, &zc, "z", Some(2.0));
        assert!(s.contains(&viridis(0.5)) && s.ends_with("</svg>\n"));
        let zr = vec![vec![1.0, 2.0]; 2];
        let s = heat_map("r", "x", "y", &xs, &ys, &zr, "z", None);
        assert!(s.contains(NAN_GREY));
        let s = heat_map("e", "x", "y", &[], &[], &[], "z", None);
        assert!(s.contains("no data") && s.ends_with("</svg>\n"));
    }

    #[test]
    fn viridis_anchors() {
        assert_eq!(viridis(0.0), "#440154");
        assert_eq!(viridis(1.0), "#fde725");
        assert_eq!(viridis(0.5), "#21918c");
        assert_eq!(viridis(f64::NAN), "#440154");
    }

    #[test]
    fn marching_squares_circle() {
        let xs: Vec<f64> = (0..21).map(|i| -1.0 + i as f64 * 0.1).collect();
        let ys = xs.clone();
        let z = |ix: usize, iy: usize| xs[ix].powi(2) + ys[iy].powi(2);
        let segs = contour_segments(&xs, &ys, &z, 0.25);
        assert!(!segs.is_empty());
        for (a, b) in segs {
            for p in [a, b] {
                let r = (p.0 * p.0 + p.1 * p.1).sqrt();
                assert!((r - 0.5).abs() < 0.02, "{r}");
            }
        }
    }
}
