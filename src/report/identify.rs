//! The files of `psc identify`: `<record>-identify.json` (complete), `<record>-identify.md`,
//! `<record>-identify.svg` (the record, the fit and the residual; for a free decay also the
//! power spectrum with the identified peaks) and, for a grey-box fit, the identified problem
//! `<problem>-identified.json`. Everything is rendered before the first file is written.

use super::svg::{Panel, Series, line_plot};
use super::{first_null, write_atomic};
use crate::identify::greybox::GreyBox;
use crate::identify::spectrum::power_spectrum;
use crate::identify::{FreeDecay, Identified};
use std::fmt::Write as _;
use std::path::Path;

/// Most points drawn per curve.
const PLOT_POINTS: usize = 2000;
/// Frequencies of the spectrum panel.
const SPECTRUM_POINTS: usize = 400;
/// Most samples the plotted spectrum sums (the record is strided down to them).
const SPECTRUM_SAMPLES: usize = 20_000;

/// Pretty JSON of an identification; refuses a non-finite number.
pub fn identify_json(r: &Identified) -> Result<String, String> {
    let v = serde_json::to_value(r).map_err(|e| e.to_string())?;
    if let Some(path) = first_null(&v, String::new()) {
        return Err(format!("internal error: non-finite number at {path}"));
    }
    let mut s = serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?;
    s.push('\n');
    Ok(s)
}

fn every(len: usize) -> usize {
    len.div_ceil(PLOT_POINTS).max(1)
}

fn curve(label: &str, t: &[f64], y: &[f64], dashed: bool) -> Series {
    let k = every(t.len());
    Series {
        label: label.into(),
        points: t.iter().zip(y).step_by(k).map(|(&a, &b)| (a, b)).collect(),
        dashed,
        markers: false,
    }
}

fn decay_figure(f: &FreeDecay, stem: &str) -> String {
    let mut panels = Vec::new();
    for s in &f.signals {
        let res: Vec<f64> = s.y.iter().zip(&s.fit.fitted).map(|(y, m)| y - m).collect();
        panels.push(Panel {
            title: format!("({}) {}: record and fit", panels.len() + 1, s.column),
            x_label: "t (s)".into(),
            y_label: s.column.clone(),
            series: vec![
                curve("record", &f.t, &s.y, false),
                curve(
                    &format!("fit, {} modes", s.fit.modes.len()),
                    &f.t,
                    &s.fit.fitted,
                    true,
                ),
            ],
            ..Panel::default()
        });
        panels.push(Panel {
            title: format!(
                "({}) {}: residual (RMS {:.3e})",
                panels.len() + 1,
                s.column,
                s.fit.residual_rms
            ),
            x_label: "t (s)".into(),
            y_label: s.column.clone(),
            series: vec![curve("record − fit", &f.t, &res, false)],
            ..Panel::default()
        });
        let stride = f.t.len().div_ceil(SPECTRUM_SAMPLES).max(1);
        let ts: Vec<f64> = f.t.iter().step_by(stride).copied().collect();
        let ys: Vec<f64> = s.y.iter().step_by(stride).copied().collect();
        let nyquist_hz = 0.5 / (f.window.dt_s * stride as f64);
        let fastest = s.fit.modes.last().map_or(nyquist_hz, |m| m.f_d_hz.value);
        let top = (2.0 * fastest).min(nyquist_hz);
        let hz: Vec<f64> = (1..=SPECTRUM_POINTS)
            .map(|i| top * i as f64 / SPECTRUM_POINTS as f64)
            .collect();
        let w: Vec<f64> = hz.iter().map(|h| 2.0 * std::f64::consts::PI * h).collect();
        let p = power_spectrum(&ts, &ys, &w);
        let peak = p.iter().fold(f64::MIN_POSITIVE, |a, &b| a.max(b));
        let db = |x: f64| 10.0 * (x / peak).max(1e-12).log10();
        let at: Vec<f64> = s
            .fit
            .modes
            .iter()
            .map(|m| 2.0 * std::f64::consts::PI * m.f_d_hz.value)
            .collect();
        let marks = power_spectrum(&ts, &ys, &at);
        panels.push(Panel {
            title: format!("({}) {}: power spectrum", panels.len() + 1, s.column),
            x_label: "f (Hz)".into(),
            y_label: "dB of peak".into(),
            series: vec![
                Series {
                    label: "record".into(),
                    points: hz.iter().zip(&p).map(|(&h, &v)| (h, db(v))).collect(),
                    ..Series::default()
                },
                Series {
                    label: "identified f_d".into(),
                    points: s
                        .fit
                        .modes
                        .iter()
                        .zip(&marks)
                        .map(|(m, &v)| (m.f_d_hz.value, db(v)))
                        .collect(),
                    markers: true,
                    ..Series::default()
                },
            ],
            ..Panel::default()
        });
    }
    line_plot(
        &format!("{stem}: free-decay identification (dashed: the fitted sum of damped sinusoids)"),
        &panels,
    )
}

fn grey_figure(g: &GreyBox, stem: &str) -> String {
    let mut panels = Vec::new();
    for (c, (y, m)) in g.columns.iter().zip(&g.curves) {
        let res: Vec<f64> = y.iter().zip(m).map(|(a, b)| a - b).collect();
        panels.push(Panel {
            title: format!(
                "({}) {c}: record and simulation of the fitted plant",
                panels.len() + 1
            ),
            x_label: "t (s)".into(),
            y_label: c.clone(),
            series: vec![
                curve("record", &g.t, y, false),
                curve("fitted plant (nonlinear Eq. 18)", &g.t, m, true),
            ],
            ..Panel::default()
        });
        panels.push(Panel {
            title: format!("({}) {c}: residual", panels.len() + 1),
            x_label: "t (s)".into(),
            y_label: c.clone(),
            series: vec![curve("record − fit", &g.t, &res, false)],
            ..Panel::default()
        });
    }
    line_plot(
        &format!("{stem}: grey-box identification of {}", g.problem),
        &panels,
    )
}

fn ci(e: &crate::identify::decay::Estimate) -> String {
    format!("{:.6} [{:.6}, {:.6}]", e.value, e.ci95[0], e.ci95[1])
}

fn markdown(r: &Identified, stem: &str) -> String {
    let mut s = String::new();
    match r {
        Identified::FreeDecay(f) => {
            let _ = writeln!(
                s,
                "# {stem}: free decay\n\n{} samples, dt = {} s, t = {} … {} s; values with 95 % intervals.\n",
                f.window.samples, f.window.dt_s, f.window.t_first_s, f.window.t_last_s
            );
            for sig in &f.signals {
                let _ = writeln!(
                    s,
                    "## {} ({} modes, {}; residual RMS {:.4e})\n\n| mode | f_n (Hz) | f_d (Hz) | ζ | amplitude | phase (rad) |\n|---|---|---|---|---|---|",
                    sig.column,
                    sig.fit.modes.len(),
                    if sig.modes_chosen_by == "bic" {
                        "chosen by BIC"
                    } else {
                        "given"
                    },
                    sig.fit.residual_rms
                );
                for (k, m) in sig.fit.modes.iter().enumerate() {
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} | {} | {} |",
                        k + 1,
                        ci(&m.f_n_hz),
                        ci(&m.f_d_hz),
                        ci(&m.damping_ratio),
                        ci(&m.amplitude),
                        ci(&m.phase_rad)
                    );
                }
                s.push('\n');
            }
            let _ = writeln!(
                s,
                "Modal plant fragment: `{}`\n\nNote: {}.",
                f.modal_plant, f.note
            );
        }
        Identified::GreyBox(g) => {
            let _ = writeln!(
                s,
                "# {stem}: grey-box fit of {}\n\n{} samples of {}, dt = {} s.\n\n| parameter | nominal | fitted [95 % interval] |\n|---|---|---|",
                g.problem,
                g.samples,
                g.columns.join(", "),
                g.dt_s
            );
            for p in &g.parameters {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} |",
                    p.parameter,
                    p.nominal,
                    ci(&p.estimate)
                );
            }
            let _ = writeln!(
                s,
                "\nResidual RMS: {}.\n\nThe identified problem: `{}-identified.json`.",
                g.columns
                    .iter()
                    .zip(&g.residual_rms)
                    .map(|(c, r)| format!("{c} {r:.4e}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                g.problem
            );
        }
    }
    s
}

/// Renders every file of an identification (named from the record's `stem`) and writes them
/// into `dir`; nothing is written when any rendering fails. Returns the names written.
pub fn write_identification(
    dir: &Path,
    stem: &str,
    r: &Identified,
) -> Result<Vec<String>, crate::error::Error> {
    use crate::error::Error;
    let mut files = vec![
        (
            format!("{stem}-identify.json"),
            identify_json(r).map_err(Error::Internal)?,
        ),
        (format!("{stem}-identify.md"), markdown(r, stem)),
    ];
    match r {
        Identified::FreeDecay(f) => {
            files.push((format!("{stem}-identify.svg"), decay_figure(f, stem)))
        }
        Identified::GreyBox(g) => {
            files.push((format!("{stem}-identify.svg"), grey_figure(g, stem)));
            let mut p = serde_json::to_string_pretty(&g.identified_problem)
                .map_err(|e| Error::Internal(e.to_string()))?;
            p.push('\n');
            files.push((format!("{}-identified.json", g.problem), p));
        }
    }
    for (name, text) in &files {
        write_atomic(&dir.join(name), text)?;
    }
    Ok(files.into_iter().map(|f| f.0).collect())
}
