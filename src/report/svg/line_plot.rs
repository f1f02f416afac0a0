//! Stacked line-plot panels: per-panel scales, polylines, the shaded band and a legend
//! placed in a free corner (or in a column right of the plots).

use std::fmt::Write as _;

use super::ticks::{Map, Ticks, finite_extent, sane_range, ticks};
use super::writer::{
    Area, WIDTH, caption_block, clip_path, esc, frame, label_width, left_margin, n, rect_box,
    svg_open, text_w, wrap, x_axis, y_axis,
};
use super::{PALETTE, Panel, Series};

/// Height of one panel (px).
const PANEL_H: f64 = 260.0;

/// The x and y tick sets of one panel.
struct PanelLayout {
    xt: Ticks,
    yt: Ticks,
}

/// x: the exact data extent (padded by 3 % where a series has markers, so that markers at
/// the ends are drawn whole); y: `y_range`, or the data extent (and band) padded by 4 %;
/// ticks inside.
fn layout_panel(p: &Panel) -> PanelLayout {
    let pts = || {
        p.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|q| q.0.is_finite() && q.1.is_finite())
    };
    let (mut x0, mut x1) = finite_extent(pts().map(|q| q.0)).unwrap_or((0.0, 1.0));
    if p.series.iter().any(|s| s.markers) {
        let pad = 0.03 * (x1 - x0);
        (x0, x1) = (x0 - pad, x1 + pad);
    }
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

/// Height of one legend text row (px).
const LEGEND_ROW: f64 = 13.0;
/// Gap between legend entries (px).
const LEGEND_GAP: f64 = 3.0;
/// Legend label wrap width (characters).
const LEGEND_CHARS: usize = 32;

/// Wrapped legend labels of each series, and the legend box width and height.
type LegendBox = (Vec<Vec<String>>, f64, f64);

/// Wrapped legend labels and the legend box size.
fn legend_box(series: &[Series]) -> LegendBox {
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

/// Data → pixel maps of a panel's x and y axes.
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
    let stack = Stack {
        cap_h,
        pl: left_margin(
            layouts
                .iter()
                .map(|l| label_width(&l.yt))
                .fold(0.0, f64::max),
        ),
    };
    let boxes: Vec<LegendBox> = panels.iter().map(|p| legend_box(&p.series)).collect();
    let full_pr = WIDTH - 16.0;
    let column = !legends_fit(panels, &layouts, &boxes, &stack, full_pr);
    let pr = if column {
        let col_w = boxes.iter().map(|b| b.1).fold(0.0, f64::max);
        (WIDTH - 10.0 - col_w - 10.0).floor()
    } else {
        full_pr
    };
    let legends = Legends { boxes, column };
    for (i, (p, lay)) in panels.iter().zip(&layouts).enumerate() {
        write_panel(
            &mut out,
            i,
            p,
            lay,
            stack.area(i, pr),
            stack.top(i),
            &legends,
        );
    }
    out.push_str("</svg>\n");
    out
}

/// Vertical stacking of the panels under the caption, with a left margin common to all so
/// that the stacked x axes line up.
struct Stack {
    cap_h: f64,
    pl: f64,
}

impl Stack {
    /// Top edge of panel `i`.
    fn top(&self, i: usize) -> f64 {
        self.cap_h + PANEL_H * i as f64
    }

    /// Plot area of panel `i` with right edge `pr`.
    fn area(&self, i: usize, pr: f64) -> Area {
        let top = self.top(i);
        Area {
            pl: self.pl,
            pt: top + 28.0,
            pr,
            pb: top + PANEL_H - 46.0,
        }
    }
}

/// Whether every panel's legend fits in a corner free of data at full plot width.
fn legends_fit(
    panels: &[Panel],
    layouts: &[PanelLayout],
    boxes: &[LegendBox],
    stack: &Stack,
    full_pr: f64,
) -> bool {
    panels.iter().enumerate().all(|(i, p)| {
        if p.series.is_empty() {
            return true;
        }
        let a = stack.area(i, full_pr);
        let (mx, my) = panel_maps(&layouts[i], a);
        let runs: Vec<Vec<(f64, f64)>> = p
            .series
            .iter()
            .flat_map(|s| pixel_runs(s, mx, my))
            .collect();
        best_corner(boxes[i].1, boxes[i].2, a, &samples(&runs)).1 == 0
    })
}

/// The legend boxes of all panels, and whether they go in a column right of the plots.
struct Legends {
    boxes: Vec<LegendBox>,
    column: bool,
}

/// One panel's group: title, axes, band, lines, frame and legend (in its best corner, or at
/// the top of the legend column).
fn write_panel(
    out: &mut String,
    i: usize,
    p: &Panel,
    lay: &PanelLayout,
    a: Area,
    top: f64,
    legends: &Legends,
) {
    let Area { pl, pt, pr, pb } = a;
    let (mx, my) = panel_maps(lay, a);
    let _ = writeln!(out, r#"<g id="panel-{i}">"#);
    clip_path(out, &format!("clip-{i}"), a);
    let _ = writeln!(
        out,
        r##"<text x="{}" y="{}" font-size="12" font-weight="bold" text-anchor="middle" fill="#222222">{}</text>"##,
        n(0.5 * (pl + pr)),
        n(top + 18.0),
        esc(&p.title)
    );
    x_axis(out, &lay.xt, mx, pb, Some(pt), &p.x_label);
    y_axis(out, &lay.yt, my, pl, Some(pr), &p.y_label);

    let _ = writeln!(out, r#"<g clip-path="url(#clip-{i})">"#);
    if let Some(band) = p.band {
        band_rect(out, band, my, a);
    }
    let runs = series_lines(out, &p.series, mx, my);
    let _ = writeln!(out, "</g>");
    frame(out, a);
    if !p.series.is_empty() {
        let (lines, w, h) = &legends.boxes[i];
        let at = if legends.column {
            (pr + 10.0, pt)
        } else {
            best_corner(*w, *h, a, &samples(&runs)).0
        };
        legend(out, &p.series, lines, at, *w, *h);
    }
    let _ = writeln!(out, "</g>");
}

/// The shaded band `(lo, hi)`, clamped to just outside the plot area; none if an end is NaN.
fn band_rect(out: &mut String, (ba, bb): (f64, f64), my: Map, a: Area) {
    if ba.is_nan() || bb.is_nan() {
        return;
    }
    let ya = my.at(ba).clamp(a.pt - 1.0, a.pb + 1.0);
    let yb = my.at(bb).clamp(a.pt - 1.0, a.pb + 1.0);
    let _ = writeln!(
        out,
        r##"<rect class="band" {} fill="#808080" fill-opacity="0.18" stroke="none"/>"##,
        rect_box(a.pl, ya.min(yb), a.pr - a.pl, (ya - yb).abs())
    );
}

/// Radius of a point marker (px), as written.
const MARKER_R: &str = "3.50";

/// Which marker shape series `i` draws: its rank among the series with markers.
fn marker_rank(series: &[Series], i: usize) -> usize {
    series[..i].iter().filter(|s| s.markers).count()
}

/// One point marker at `(x, y)` (px): circle, square, triangle, diamond by `shape` (cycling),
/// filled with `colour` and outlined dark so that light colours stay visible.
fn marker(out: &mut String, shape: usize, (x, y): (f64, f64), colour: &str) {
    let style = format!(r##"fill="{colour}" stroke="#222222" stroke-width="0.70""##);
    let r = 3.5;
    let poly = |pts: &[(f64, f64)]| {
        pts.iter()
            .map(|&(dx, dy)| format!("{},{}", n(x + dx), n(y + dy)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = match shape % 4 {
        0 => writeln!(
            out,
            r#"<circle cx="{}" cy="{}" r="{MARKER_R}" {style}/>"#,
            n(x),
            n(y)
        ),
        1 => writeln!(
            out,
            r#"<polygon points="{}" {style}/>"#,
            poly(&[(-r, -r), (r, -r), (r, r), (-r, r)])
        ),
        2 => writeln!(
            out,
            r#"<polygon points="{}" {style}/>"#,
            poly(&[(0.0, -1.2 * r), (1.1 * r, 0.8 * r), (-1.1 * r, 0.8 * r)])
        ),
        _ => writeln!(
            out,
            r#"<polygon points="{}" {style}/>"#,
            poly(&[
                (0.0, -1.3 * r),
                (1.1 * r, 0.0),
                (0.0, 1.3 * r),
                (-1.1 * r, 0.0)
            ])
        ),
    };
}

/// ` stroke-dasharray` attribute of a dashed series (empty for a solid one).
fn dash(s: &Series) -> &'static str {
    if s.dashed {
        r#" stroke-dasharray="6 4""#
    } else {
        ""
    }
}

/// Polylines (dots for isolated points) of all series; returns their pixel runs.
fn series_lines(out: &mut String, series: &[Series], mx: Map, my: Map) -> Vec<Vec<(f64, f64)>> {
    let mut all_runs: Vec<Vec<(f64, f64)>> = Vec::new();
    for (si, s) in series.iter().enumerate() {
        let colour = PALETTE[si % PALETTE.len()];
        let dash = dash(s);
        let shape = marker_rank(series, si);
        for run in pixel_runs(s, mx, my) {
            if s.markers {
                for &(x, y) in &run {
                    marker(out, shape, (x, y), colour);
                }
            } else if run.len() == 1 {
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
    all_runs
}

/// The legend box at `(x, y)`: a sample line and the wrapped label of each series.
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
        let dash = dash(s);
        if s.markers {
            marker(out, marker_rank(series, i), (x + 19.0, yy), colour);
        } else {
            let _ = writeln!(
                out,
                r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="{colour}" stroke-width="1.80"{dash}/>"#,
                n(x + 6.0),
                n(x + 32.0),
                y = n(yy)
            );
        }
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
                        markers: false,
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
                        markers: false,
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
                    markers: false,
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
                markers: false,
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
    }
}
