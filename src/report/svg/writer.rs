//! SVG element writing shared by all figures: escaping, number format, the document
//! header, rect geometry, the wrapped caption and the axes.

use std::fmt::Write as _;

use super::ticks::{Map, Ticks, tick_labels};

/// Figure width (px).
pub(super) const WIDTH: f64 = 720.0;
const FONT: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";
/// Approximate advance of one character, as a fraction of the font size.
const CHAR_W: f64 = 0.6;

/// XML-escapes text and attribute values.
pub(super) fn esc(s: &str) -> String {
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
pub(super) fn n(v: f64) -> String {
    let v = if v.is_nan() { 0.0 } else { v.clamp(-1e6, 1e6) };
    let s = format!("{v:.2}");
    if s == "-0.00" { "0.00".to_string() } else { s }
}

/// Approximate width (px) of `s` at font size `size`.
pub(super) fn text_w(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * CHAR_W
}

/// Greedy word wrap at `max` characters.
pub(super) fn wrap(s: &str, max: usize) -> Vec<String> {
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

/// The `<svg>` element and white background of a figure `height` px tall.
pub(super) fn svg_open(out: &mut String, height: f64) {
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
pub(super) fn rect_box(x: f64, y: f64, w: f64, h: f64) -> String {
    format!(
        r#"x="{}" y="{}" width="{}" height="{}""#,
        n(x),
        n(y),
        n(w),
        n(h)
    )
}

/// Writes the wrapped caption, returns the height it takes.
pub(super) fn caption_block(out: &mut String, caption: &str) -> f64 {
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
pub(super) fn x_axis(
    out: &mut String,
    t: &Ticks,
    m: Map,
    pb: f64,
    grid_top: Option<f64>,
    label: &str,
) {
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
pub(super) fn y_axis(
    out: &mut String,
    t: &Ticks,
    m: Map,
    pl: f64,
    grid_right: Option<f64>,
    label: &str,
) {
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

/// Edges of a plot area (px): left, top, right, bottom.
#[derive(Clone, Copy)]
pub(super) struct Area {
    pub(super) pl: f64,
    pub(super) pt: f64,
    pub(super) pr: f64,
    pub(super) pb: f64,
}

impl Area {
    /// The area's `x y width height` attributes.
    pub(super) fn rect(&self) -> String {
        rect_box(self.pl, self.pt, self.pr - self.pl, self.pb - self.pt)
    }
}

/// A clip path named `id` to the plot area.
pub(super) fn clip_path(out: &mut String, id: &str, a: Area) {
    let _ = writeln!(
        out,
        r#"<clipPath id="{id}"><rect {}/></clipPath>"#,
        a.rect()
    );
}

/// The frame drawn around a plot area.
pub(super) fn frame(out: &mut String, a: Area) {
    let _ = writeln!(
        out,
        r##"<rect {} fill="none" stroke="#444444" stroke-width="1"/>"##,
        a.rect()
    );
}

/// Width (px) of the widest tick label of `t` (font size 10).
pub(super) fn label_width(t: &Ticks) -> f64 {
    tick_labels(t)
        .iter()
        .map(|s| text_w(s, 10.0))
        .fold(0.0, f64::max)
}

/// Left margin that fits y tick labels `label_w` px wide and the rotated axis label.
pub(super) fn left_margin(label_w: f64) -> f64 {
    (label_w + 36.0).max(56.0).ceil()
}
