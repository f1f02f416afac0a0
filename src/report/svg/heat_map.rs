//! Heat maps: grid cells coloured by z (viridis), an optional iso-line by marching squares,
//! and a colour bar.

use std::fmt::Write as _;

use super::ticks::{Map, Ticks, finite_extent, sane_range, tick_labels, ticks};
use super::writer::{
    Area, WIDTH, caption_block, clip_path, esc, frame, label_width, left_margin, n, rect_box,
    svg_open, x_axis, y_axis,
};

/// Colour of non-finite or missing cells.
const NAN_GREY: &str = "#bdbdbd";
/// Height of the plot area (px).
const PLOT_H: f64 = 380.0;
/// Width of the colour bar (px).
const BAR_W: f64 = 16.0;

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

/// A heat map of z over a regular x × y grid (`z[iy][ix]`), with a colour bar and labelled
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
    let pt = cap_h + 8.0;
    let pb = pt + PLOT_H;
    let height = pb + if contour.is_some() { 62.0 } else { 46.0 };
    svg_open(&mut out, height);
    out.push_str(&body);

    let grid = Grid { xs, ys, z };
    let ex = edges(xs);
    let ey = edges(ys);
    let ext = |e: &[f64]| finite_extent(e.iter().copied());
    let (Some((x0, x1)), Some((y0, y1))) = (ext(&ex), ext(&ey)) else {
        no_data(&mut out, pt, pb);
        out.push_str("</svg>\n");
        return out;
    };
    let xt = ticks(x0, x1, false);
    let yt = ticks(y0, y1, false);
    let zs = z_scale(&grid);
    let f = layout(&xt, &yt, &zs.ticks, pt, pb);

    cells(&mut out, &grid, (&ex, &ey), &f, &zs);
    if let Some(level) = contour {
        contour_path(&mut out, &grid, level, &f);
    }
    frame(&mut out, f.a);
    x_axis(&mut out, &xt, f.mx, pb, None, x_label);
    y_axis(&mut out, &yt, f.my, f.a.pl, None, y_label);
    colour_bar(&mut out, &zs, &f, z_label);
    if let Some(level) = contour {
        contour_note(&mut out, level, &zs, &f, z_label);
    }
    out.push_str("</svg>\n");
    out
}

/// The z values `z[iy][ix]` over cell centres `xs`, `ys`.
struct Grid<'a> {
    xs: &'a [f64],
    ys: &'a [f64],
    z: &'a [Vec<f64>],
}

impl Grid<'_> {
    /// z at cell `(ix, iy)`; NaN where non-finite or missing (ragged `z`).
    fn at(&self, ix: usize, iy: usize) -> f64 {
        match self.z.get(iy).and_then(|r| r.get(ix)) {
            Some(v) if v.is_finite() => *v,
            _ => f64::NAN,
        }
    }
}

/// The colour scale: the finite z range (widened if degenerate) and its ticks.
struct ZScale {
    lo: f64,
    hi: f64,
    /// every finite z is the same value (drawn in the middle colour)
    constant: bool,
    /// some cell is non-finite or missing
    any_nan: bool,
    ticks: Ticks,
}

impl ZScale {
    /// Fill colour of a cell with value `v`.
    fn colour(&self, v: f64) -> String {
        if !v.is_finite() {
            NAN_GREY.to_string()
        } else if self.constant {
            viridis(0.5)
        } else {
            viridis((v - self.lo) / (self.hi - self.lo))
        }
    }
}

/// Scans the grid for the finite z range and missing cells.
fn z_scale(grid: &Grid) -> ZScale {
    let mut zmin = f64::INFINITY;
    let mut zmax = f64::NEG_INFINITY;
    let mut any_nan = false;
    for iy in 0..grid.ys.len() {
        for ix in 0..grid.xs.len() {
            let v = grid.at(ix, iy);
            if v.is_finite() {
                zmin = zmin.min(v);
                zmax = zmax.max(v);
            } else {
                any_nan = true;
            }
        }
    }
    let constant = zmin.is_finite() && zmin == zmax;
    let (lo, hi) = sane_range(zmin, zmax);
    ZScale {
        lo,
        hi,
        constant,
        any_nan,
        ticks: ticks(lo, hi, false),
    }
}

/// Placement of the plot area and the colour bar.
struct Layout {
    a: Area,
    /// left edge of the colour bar
    bx: f64,
    mx: Map,
    my: Map,
}

/// Plot area between the y tick labels and the colour bar (whose tick labels and rotated
/// z label take the right margin).
fn layout(xt: &Ticks, yt: &Ticks, zt: &Ticks, pt: f64, pb: f64) -> Layout {
    let pl = left_margin(label_width(yt));
    let zlab_w = label_width(zt);
    let pr = (WIDTH - 20.0 - 14.0 - zlab_w - 8.0 - BAR_W - 18.0).floor();
    Layout {
        a: Area { pl, pt, pr, pb },
        bx: pr + 18.0,
        mx: Map {
            d0: xt.lo,
            d1: xt.hi,
            p0: pl,
            p1: pr,
        },
        my: Map {
            d0: yt.lo,
            d1: yt.hi,
            p0: pb,
            p1: pt,
        },
    }
}

/// The "no data" note of a grid without finite cell edges.
fn no_data(out: &mut String, pt: f64, pb: f64) {
    let _ = writeln!(
        out,
        r##"<text x="{}" y="{}" font-size="12" text-anchor="middle" fill="#666666">no data</text>"##,
        n(WIDTH / 2.0),
        n(0.5 * (pt + pb))
    );
}

/// One rect per cell over a grey background, clipped to the plot area.
fn cells(out: &mut String, grid: &Grid, (ex, ey): (&[f64], &[f64]), f: &Layout, zs: &ZScale) {
    clip_path(out, "hm-clip", f.a);
    let _ = writeln!(out, r##"<rect {} fill="{NAN_GREY}"/>"##, f.a.rect());
    let _ = writeln!(
        out,
        r#"<g clip-path="url(#hm-clip)" shape-rendering="crispEdges">"#
    );
    for iy in 0..grid.ys.len() {
        let (ya, yb) = (f.my.at(ey[iy]), f.my.at(ey[iy + 1]));
        for ix in 0..grid.xs.len() {
            let (xa, xb) = (f.mx.at(ex[ix]), f.mx.at(ex[ix + 1]));
            let c = zs.colour(grid.at(ix, iy));
            let _ = writeln!(
                out,
                r#"<rect {} fill="{c}"/>"#,
                rect_box(xa.min(xb), ya.min(yb), (xb - xa).abs(), (yb - ya).abs())
            );
        }
    }
    let _ = writeln!(out, "</g>");
}

/// The z = level iso-line, white over a dark halo; nothing if it does not cross the grid.
fn contour_path(out: &mut String, grid: &Grid, level: f64, f: &Layout) {
    let segs = contour_segments(grid.xs, grid.ys, &|ix, iy| grid.at(ix, iy), level);
    if segs.is_empty() {
        return;
    }
    let mut d = String::new();
    for (a, b) in &segs {
        let _ = write!(
            d,
            "M{} {}L{} {}",
            n(f.mx.at(a.0)),
            n(f.my.at(a.1)),
            n(f.mx.at(b.0)),
            n(f.my.at(b.1))
        );
    }
    let _ = writeln!(
        out,
        r##"<g class="contour" clip-path="url(#hm-clip)" fill="none" stroke-linecap="round"><path d="{d}" stroke="#000000" stroke-opacity="0.55" stroke-width="3.20"/><path d="{d}" stroke="#ffffff" stroke-width="1.50"/></g>"##
    );
}

/// Map from z to pixels along the colour bar.
fn bar_map(zs: &ZScale, f: &Layout) -> Map {
    Map {
        d0: zs.lo,
        d1: zs.hi,
        p0: f.a.pb,
        p1: f.a.pt,
    }
}

/// The colour bar (gradient stops at the viridis anchors), its ticks and labels, the rotated
/// z label and, if any cell is missing, the grey "NaN" swatch below it.
fn colour_bar(out: &mut String, zs: &ZScale, f: &Layout, z_label: &str) {
    let Area { pt, pb, .. } = f.a;
    let bx = f.bx;
    let _ = writeln!(
        out,
        r#"<linearGradient id="hm-viridis" x1="0" y1="1" x2="0" y2="0">"#
    );
    if zs.constant {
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
        rect_box(bx, pt, BAR_W, pb - pt)
    );
    let mz = bar_map(zs, f);
    for (v, l) in zs.ticks.values.iter().zip(tick_labels(&zs.ticks)) {
        let y = mz.at(*v);
        let _ = writeln!(
            out,
            r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#444444" stroke-width="1"/>"##,
            n(bx + BAR_W),
            n(bx + BAR_W + 4.0),
            y = n(y)
        );
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="10" fill="#333333">{}</text>"##,
            n(bx + BAR_W + 6.0),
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
    if zs.any_nan {
        let _ = writeln!(
            out,
            r##"<rect x="{}" y="{}" width="{}" height="9.00" fill="{NAN_GREY}" stroke="#444444" stroke-width="0.8"/><text x="{}" y="{}" font-size="10" fill="#333333">NaN</text>"##,
            n(bx),
            n(pb + 8.0),
            n(BAR_W),
            n(bx + BAR_W + 6.0),
            n(pb + 16.0)
        );
    }
}

/// The contour level marked on the colour bar (if inside the z range) and the note below
/// the plot naming it.
fn contour_note(out: &mut String, level: f64, zs: &ZScale, f: &Layout, z_label: &str) {
    let bx = f.bx;
    if level.is_finite() && level >= zs.lo && level <= zs.hi {
        let y = bar_map(zs, f).at(level);
        let _ = writeln!(
            out,
            r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#000000" stroke-opacity="0.55" stroke-width="3.20"/><line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#ffffff" stroke-width="1.50"/>"##,
            n(bx - 3.0),
            n(bx + BAR_W + 3.0),
            n(bx - 3.0),
            n(bx + BAR_W + 3.0),
            y = n(y)
        );
    }
    let note = format!("white line: {z_label} = {level}");
    let _ = writeln!(
        out,
        r##"<text x="{}" y="{}" font-size="10" text-anchor="end" fill="#333333">{}</text>"##,
        n(f.a.pr),
        n(f.a.pb + 50.0),
        esc(&note)
    );
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn deterministic() {
        let (xs, ys, z) = demo_grid();
        assert_eq!(
            heat_map("h", "x", "y", &xs, &ys, &z, "z", Some(0.5)),
            heat_map("h", "x", "y", &xs, &ys, &z, "z", Some(0.5))
        );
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
