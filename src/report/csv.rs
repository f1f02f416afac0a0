//! CSV tables of one problem: a row per command (TORB, designs, baselines) and the sweep
//! points in long format.
//!
//! Numbers are written in their shortest round-trip form ([`number`]), so a reader gets the
//! exact doubles back and the output is deterministic: plain decimals, but exponent notation
//! (`9.992007221626409e-16`, `1e21`) where |x| < 1e-5 or |x| ≥ 1e21 (JavaScript's
//! `Number.prototype.toString` thresholds, with Rust's 1e-5 below); manoeuvre times with
//! their binary noise removed ([`crate::result::time_out`]); missing values are empty cells.
//! Fields holding a comma, quote or line break are quoted as in RFC 4180 (quotes doubled);
//! lines end with `\n`.

use super::plots::SWEEPS;
use crate::result::{BaselineResult, MetricsOut, ProblemResult};
use crate::robustness::RobustnessOut;

/// Header of [`designs_csv`].
pub(crate) const DESIGNS_HEADER: &str = "kind,label,status,smoothness,objective,tau_s,manoeuvre_time_s,max_abs_acceleration,q_rms_mm,peak_surface_mm,peak_swing_rad,vib_amp,vib_pct_of_torb,depth_width,cable_width,frequency_width";

/// Header of [`sweep_csv`].
pub(crate) const SWEEP_HEADER: &str = "owner,label,parameter,factor,vib_pct";

/// One text field, quoted when it must be.
fn text(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One number in its shortest round-trip form: exponent notation where 0 < |x| < 1e-5 or
/// |x| ≥ 1e21 (mantissa digits as `{:e}` gives them), plain decimals otherwise.
pub(crate) fn number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e21).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), number)
}

/// A time cell (s): [`num`] of [`crate::result::time_out`].
fn time(v: Option<f64>) -> String {
    num(v.map(crate::result::time_out))
}

fn push_row(out: &mut String, cells: &[String]) {
    out.push_str(&cells.join(","));
    out.push('\n');
}

/// The metric cells q_rms_mm … vib_pct_of_torb.
fn metric_cells(m: Option<&MetricsOut>) -> [String; 5] {
    [
        num(m.and_then(|m| m.q_rms_mm)),
        num(m.and_then(|m| m.peak_surface_mm)),
        num(m.and_then(|m| m.peak_swing)),
        num(m.map(|m| m.vib_amp)),
        num(m.map(|m| m.vib_pct_of_torb)),
    ]
}

/// The width cells depth_width, cable_width, frequency_width.
fn width_cells(r: Option<&RobustnessOut>) -> [String; 3] {
    std::array::from_fn(|i| num(r.and_then(SWEEPS[i].3).map(|s| s.width)))
}

/// The `hoist_end_width` cell after the three widths, where some command swept the hoist's end.
fn hoist_end_cell(hoist_end: bool, r: Option<&RobustnessOut>) -> Option<String> {
    hoist_end.then(|| num(r.and_then(|r| r.hoist_end.as_ref()).map(|s| s.width)))
}

fn baseline_row(out: &mut String, kind: &str, b: &BaselineResult, hoist_end: bool) {
    let mut cells = vec![
        kind.to_string(),
        text(&b.label),
        "ok".to_string(),
        String::new(),
        String::new(),
        String::new(),
        time(Some(b.manoeuvre_time)),
        num(Some(b.max_abs_acceleration)),
    ];
    cells.extend(metric_cells(Some(&b.metrics)));
    cells.extend(width_cells(b.robustness.as_ref()));
    cells.extend(hoist_end_cell(hoist_end, b.robustness.as_ref()));
    push_row(out, &cells);
}

/// A row for TORB (`kind` torb), each design (design) and each baseline (baseline), under
/// [`DESIGNS_HEADER`] (and a last column `hoist_end_width` where the hoist's end was swept).
pub fn designs_csv(result: &ProblemResult) -> String {
    let hoist_end = std::iter::once(&result.torb.robustness)
        .chain(result.designs.iter().map(|d| &d.robustness))
        .chain(result.baselines.iter().map(|b| &b.robustness))
        .any(|r| r.as_ref().is_some_and(|r| r.hoist_end.is_some()));
    let mut out = String::from(DESIGNS_HEADER);
    if hoist_end {
        out.push_str(",hoist_end_width");
    }
    out.push('\n');
    baseline_row(&mut out, "torb", &result.torb, hoist_end);
    for d in &result.designs {
        let mut cells = vec![
            "design".to_string(),
            text(&d.label),
            text(d.status.name()),
            text(&d.smoothness),
            text(&d.objective),
            num(d.tau),
            time(d.manoeuvre_time),
            num(d.max_abs_acceleration),
        ];
        cells.extend(metric_cells(d.metrics.as_ref()));
        cells.extend(width_cells(d.robustness.as_ref()));
        cells.extend(hoist_end_cell(hoist_end, d.robustness.as_ref()));
        push_row(&mut out, &cells);
    }
    for b in &result.baselines {
        baseline_row(&mut out, "baseline", b, hoist_end);
    }
    out
}

/// Every sweep point of every design and baseline (TORB too, if it was swept), in long
/// format under [`SWEEP_HEADER`]: owner (torb, design or baseline), label, parameter
/// (depth, cable_length, frequency or hoist_end), relative factor (nominal × (1 + factor)), Vib% of
/// TORB. `None` when nothing was swept.
pub fn sweep_csv(result: &ProblemResult) -> Option<String> {
    let mut owners: Vec<(&str, &str, Option<&RobustnessOut>)> =
        vec![("torb", &result.torb.label, result.torb.robustness.as_ref())];
    owners.extend(
        result
            .designs
            .iter()
            .map(|d| ("design", d.label.as_str(), d.robustness.as_ref())),
    );
    owners.extend(
        result
            .baselines
            .iter()
            .map(|b| ("baseline", b.label.as_str(), b.robustness.as_ref())),
    );
    let mut out = String::from(SWEEP_HEADER);
    out.push('\n');
    let mut any = false;
    for (owner, label, r) in owners {
        for (key, _, _, get) in SWEEPS {
            let Some(s) = r.and_then(get) else { continue };
            for p in &s.points {
                any = true;
                push_row(
                    &mut out,
                    &[
                        owner.to_string(),
                        text(label),
                        key.to_string(),
                        num(Some(p[0])),
                        num(Some(p[1])),
                    ],
                );
            }
        }
    }
    any.then_some(out)
}

/// Header of [`frontier_csv`].
pub(crate) const FRONTIER_HEADER: &str = "kind,label,tau_s,manoeuvre_time_s,status,max_abs_acceleration,vib_pct_of_torb,depth_width,cable_width,frequency_width,open,pareto";

/// The frontier: a row per (family, τ) point (`kind` family) and per baseline (baseline),
/// under [`FRONTIER_HEADER`] (and a last column `hoist_end_width` where the hoist's end was
/// swept); `open` lists the parameters whose band reaches the sweep's end
/// (`;`-separated), `pareto` those whose Pareto set holds the point.
pub fn frontier_csv(result: &ProblemResult) -> Option<String> {
    use crate::frontier::PARAMETERS;
    use crate::result::{ParetoPoint, Widths};
    let f = result.frontier.as_ref()?;
    let sets: Vec<(&str, &Vec<ParetoPoint>)> = [
        ("depth", &f.pareto.depth),
        ("cable_length", &f.pareto.cable_length),
        ("frequency", &f.pareto.frequency),
        ("hoist_end", &f.pareto.hoist_end),
    ]
    .into_iter()
    .filter_map(|(n, s)| s.as_ref().map(|s| (n, s)))
    .collect();
    let on_front = |label: &str, tau: Option<f64>| -> String {
        let names: Vec<&str> = sets
            .iter()
            .filter(|(_, s)| s.iter().any(|p| p.label == label && p.tau == tau))
            .map(|(n, _)| *n)
            .collect();
        text(&names.join(";"))
    };
    let width_cells = |w: Option<&Widths>| -> Vec<String> {
        // The header's three width columns (the hoist end's is last, where swept).
        let mut cells: Vec<String> = PARAMETERS[..3]
            .iter()
            .map(|&p| num(w.and_then(|w| w.get(p))))
            .collect();
        cells.push(text(&w.map_or(String::new(), |w| w.open.join(";"))));
        cells
    };
    let hoist_end = f.pareto.hoist_end.is_some();
    let hoist_end_cell = |w: Option<&Widths>| {
        hoist_end.then(|| num(w.and_then(|w| w.get(crate::reference::Parameter::HoistEnd))))
    };
    let mut out = String::from(FRONTIER_HEADER);
    if hoist_end {
        out.push_str(",hoist_end_width");
    }
    out.push('\n');
    for fam in &f.families {
        for p in &fam.points {
            let mut cells = vec![
                "family".to_string(),
                text(&fam.label),
                num(Some(p.tau)),
                time(p.manoeuvre_time),
                text(p.status.name()),
                num(p.max_abs_acceleration),
                num(p.vib_pct_of_torb),
            ];
            cells.extend(width_cells(p.widths.as_ref()));
            cells.push(on_front(&fam.label, Some(p.tau)));
            cells.extend(hoist_end_cell(p.widths.as_ref()));
            push_row(&mut out, &cells);
        }
    }
    for b in &f.baselines {
        let metrics = result.baselines.iter().find(|r| r.label == b.label);
        let mut cells = vec![
            "baseline".to_string(),
            text(&b.label),
            String::new(),
            time(Some(b.manoeuvre_time)),
            "ok".to_string(),
            num(metrics.map(|m| m.max_abs_acceleration)),
            num(metrics.map(|m| m.metrics.vib_pct_of_torb)),
        ];
        cells.extend(width_cells(Some(&b.widths)));
        cells.push(on_front(&b.label, None));
        cells.extend(hoist_end_cell(Some(&b.widths)));
        push_row(&mut out, &cells);
    }
    Some(out)
}

/// One row per Monte Carlo sample: its index, the drawn factors (damping_ratio empty where it
/// is not drawn; `hoist_end_factor` only where it is drawn) and the Vib% of TORB of every command with a Monte Carlo report (designs by
/// label, then baselines as `<label> (shaper)`). `None` without `robustness.monte_carlo`.
pub fn monte_carlo_csv(setup: &crate::reference::Setup, result: &ProblemResult) -> Option<String> {
    let spec = setup.problem.robustness.as_ref()?;
    let (_, samples) = crate::robustness::SweepShape::new(spec).monte_carlo?;
    let cols: Vec<(String, &[f64])> = super::plots::owners(result)
        .into_iter()
        .filter_map(|(baseline, label, _, r)| {
            let m = r.monte_carlo.as_ref()?;
            let name = if baseline {
                format!("{label} (shaper)")
            } else {
                label.to_string()
            };
            Some((name, m.vib_pct.as_slice()))
        })
        .collect();
    if cols.is_empty() {
        return None;
    }
    let mut out = crate::problem::MONTE_CARLO_COLUMNS.join(",");
    let hoist_end = spec.monte_carlo.as_ref().is_some_and(|m| m.hoist_end.is_some());
    if hoist_end {
        out.push(',');
        out.push_str(crate::problem::HOIST_END_COLUMN);
    }
    for (name, _) in &cols {
        out.push(',');
        out.push_str(&text(name));
    }
    out.push('\n');
    for (i, smp) in samples.iter().enumerate() {
        let mut cells = vec![
            i.to_string(),
            num(Some(smp.depth_factor)),
            num(Some(smp.cable_factor)),
            num(smp.damping_ratio),
        ];
        if hoist_end {
            cells.push(num(smp.hoist_end_factor));
        }
        cells.extend(cols.iter().map(|(_, v)| num(v.get(i).copied())));
        push_row(&mut out, &cells);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::super::plots::fixtures::{table3, with_robustness};
    use super::*;

    /// Splits one RFC 4180 line into fields (no embedded line breaks here).
    fn fields(line: &str) -> Vec<String> {
        let mut out = Vec::new();
        let mut cur = String::new();
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                ('"', _) => quoted = !quoted,
                (',', false) => out.push(std::mem::take(&mut cur)),
                (c, _) => cur.push(c),
            }
        }
        out.push(cur);
        out
    }

    #[test]
    fn quoting() {
        assert_eq!(text("plain"), "plain");
        assert_eq!(text("a,b"), "\"a,b\"");
        assert_eq!(text("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(fields("a,\"b,c\",\"d\"\"e\","), ["a", "b,c", "d\"e", ""]);
        assert_eq!(num(None), "");
        assert_eq!(num(Some(0.1 + 0.2)), "0.30000000000000004");
    }

    #[test]
    fn exponent_form_outside_1e_minus_5_to_1e21() {
        let eps = f64::EPSILON * 4.5; // 9.992007221626409e-16
        for (x, s) in [
            (eps, "9.992007221626409e-16"),
            (-eps, "-9.992007221626409e-16"),
            (1e-5, "0.00001"),
            (9.999999999999999e-6, "9.999999999999999e-6"),
            (1e21, "1e21"),
            (1.5e22, "1.5e22"),
            (999999999999999900000.0, "999999999999999900000"),
            (0.0, "0"),
            (1.25, "1.25"),
        ] {
            assert_eq!(number(x), s);
        }
        // round trip, in either form
        for x in [
            eps,
            3.0e-300,
            1e-5 * (1.0 - f64::EPSILON),
            7.0e25,
            123.456,
            f64::MAX,
        ] {
            assert_eq!(number(x).parse::<f64>().unwrap(), x);
        }
    }

    #[test]
    fn designs_rows_plain() {
        let (_, r) = table3();
        let s = designs_csv(r);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], DESIGNS_HEADER);
        let cols = DESIGNS_HEADER.split(',').count();
        assert_eq!(cols, 16);
        assert_eq!(lines.len(), 1 + 1 + r.designs.len() + r.baselines.len());
        for l in &lines[1..] {
            assert_eq!(fields(l).len(), cols, "{l}");
        }
        let torb = fields(lines[1]);
        assert_eq!(torb[0], "torb");
        assert_eq!(
            torb[6].parse::<f64>().unwrap(),
            crate::result::time_out(r.torb.manoeuvre_time)
        );
        assert_eq!(
            torb[12].parse::<f64>().unwrap(),
            r.torb.metrics.vib_pct_of_torb
        );
        for (d, l) in r.designs.iter().zip(&lines[2..]) {
            let f = fields(l);
            assert_eq!((f[0].as_str(), f[1].as_str()), ("design", d.label.as_str()));
            assert_eq!(f[4], d.objective);
            // exact round trip
            assert_eq!(f[5].parse::<f64>().ok(), d.tau);
            assert_eq!(
                f[6].parse::<f64>().ok(),
                d.manoeuvre_time.map(crate::result::time_out)
            );
            assert_eq!(
                f[8].parse::<f64>().ok(),
                d.metrics.as_ref().and_then(|m| m.q_rms_mm)
            );
            assert_eq!(&f[13..], ["", "", ""], "no sweeps, empty widths");
        }
        assert!(sweep_csv(r).is_none());
        assert_eq!(s, designs_csv(r));
    }

    #[test]
    fn designs_rows_with_robustness_and_baselines() {
        let mut r = with_robustness();
        r.designs[0].label = "smooth \"v2\", wide".into();
        let s = designs_csv(&r);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines.len(), 1 + 1 + r.designs.len() + 2);
        assert!(lines[2].starts_with("design,\"smooth \"\"v2\"\", wide\","));
        let f = fields(lines[2]);
        assert_eq!(f.len(), 16);
        assert_eq!(f[1], "smooth \"v2\", wide");
        let w = r.designs[0].robustness.as_ref().unwrap();
        assert_eq!(
            f[13].parse::<f64>().unwrap(),
            w.depth.as_ref().unwrap().width
        );
        assert_eq!(f[15], "", "design 0 has no frequency sweep");
        let zv = fields(lines[lines.len() - 2]);
        assert_eq!(zv.len(), 16);
        assert_eq!((zv[0].as_str(), zv[1].as_str()), ("baseline", "zv, shaped"));
        assert!(lines[lines.len() - 2].starts_with("baseline,\"zv, shaped\",ok,,,,"));
        assert!(!zv[15].is_empty());
    }

    #[test]
    fn sweep_rows() {
        let r = with_robustness();
        let s = sweep_csv(&r).expect("swept");
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], SWEEP_HEADER);
        let expected: usize = r
            .designs
            .iter()
            .filter_map(|d| d.robustness.as_ref())
            .chain(r.baselines.iter().filter_map(|b| b.robustness.as_ref()))
            .map(|rb| {
                [&rb.depth, &rb.cable_length, &rb.frequency]
                    .iter()
                    .filter_map(|s| s.as_ref())
                    .map(|s| s.points.len())
                    .sum::<usize>()
            })
            .sum();
        assert_eq!(lines.len(), 1 + expected);
        for l in &lines[1..] {
            assert_eq!(fields(l).len(), 5, "{l}");
        }
        let d0 = &r.designs[0];
        let p = d0
            .robustness
            .as_ref()
            .unwrap()
            .depth
            .as_ref()
            .unwrap()
            .points[3];
        assert_eq!(
            lines[4],
            format!("design,{},depth,{},{}", d0.label, p[0], p[1])
        );
        assert!(s.contains("baseline,\"zv, shaped\",frequency,"));
        assert_eq!(Some(s), sweep_csv(&r));
    }
}
