//! Figures of one problem, as SVG text (see [`super::svg`]): the commands and responses of
//! every design against TORB (the paper's Figures 3–8), Vib% of TORB against a parameter
//! change (Figure 11), and the 2-D depth × cable-length grid of one design.
//!
//! Everything is deterministic: same result → same bytes.

use super::svg::{Panel, Series, heat_map, line_plot};
use crate::command::Command;
use crate::model::SolvedProblem;
use crate::reference::Setup;
use crate::result::{DesignStatus, ProblemResult};
use crate::robustness::{RobustnessOut, SweepOut};
use crate::run::{ResponsePoints, Responses};

/// Samples of the command panels (a), (b) over the plotted horizon.
const COMMAND_SAMPLES: usize = 1000;
/// Offset from a piece boundary at which both sides of a jump are sampled (s).
const EDGE: f64 = 1e-9;

/// One command of the figure: legend label, the command, dashed or not, its simulated response.
struct Drawn<'a> {
    label: String,
    cmd: Command,
    dashed: bool,
    response: &'a ResponsePoints,
}

/// Sample times on [0, horizon]: an even grid plus both sides of every piece boundary.
fn command_times(cmd: &Command, horizon: f64) -> Vec<f64> {
    let mut t: Vec<f64> = (0..=COMMAND_SAMPLES)
        .map(|i| horizon * i as f64 / COMMAND_SAMPLES as f64)
        .collect();
    for p in &cmd.pieces {
        if p.t1 - p.t0 > 4.0 * EDGE {
            t.push(p.t0 + EDGE);
            t.push(p.t1 - EDGE);
        }
    }
    t.retain(|x| (0.0..=horizon).contains(x));
    t.sort_by(f64::total_cmp);
    t.dedup();
    t
}

/// Figures 3–8: ü, u̇, the swing angle θ and the free-surface motion at the wall Σ q_i of
/// every design that has a command (status other than "infeasible") against TORB (dashed).
/// Responses are the run's nonlinear simulations (Eq. 18) on the simulation plant, each command
/// followed by rest until a common horizon so that the residual vibration shows (nothing is
/// simulated here). Non-tank plants show the first coordinate and the sum of the others instead.
pub(crate) fn command_figure(
    setup: &Setup,
    result: &SolvedProblem,
    responses: &Responses,
) -> Result<String, String> {
    let mut drawn = vec![Drawn {
        label: format!("TORB (T = {:.2} s)", setup.torb_cmd.duration()),
        cmd: setup.torb_cmd.clone(),
        dashed: true,
        response: &responses.torb,
    }];
    for (d, response) in result.designs.iter().zip(&responses.designs) {
        if d.status == DesignStatus::Infeasible {
            continue;
        }
        if let Some(cmd) = d.command() {
            let response = response.as_ref().ok_or_else(|| {
                format!(
                    "figure of {}: {} was not simulated",
                    result.name, d.spec.label
                )
            })?;
            drawn.push(Drawn {
                label: format!("{} (T = {:.2} s)", d.spec.label, cmd.duration()),
                cmd: cmd.clone(),
                dashed: false,
                response,
            });
        }
    }
    let t_h = responses.horizon;

    let tank = setup.sim_plant.sloshing_modes().is_some();
    let n = setup.sim_plant.coordinates();
    let mut acc = Vec::new();
    let mut vel = Vec::new();
    let mut first = Vec::new();
    let mut rest = Vec::new();
    for d in &drawn {
        let cmd = d.cmd.followed_by_rest(t_h);
        let times = command_times(&cmd, t_h);
        let series = |points: Vec<(f64, f64)>| Series {
            label: d.label.clone(),
            points,
            dashed: d.dashed,
            markers: false,
        };
        // at rest before t = 0, so that a jump at the start draws vertically too
        let mut a = vec![(0.0, 0.0)];
        a.extend(times.iter().map(|&t| (t, cmd.acceleration(t))));
        acc.push(series(a));
        vel.push(series(
            times.iter().copied().zip(cmd.velocity_at(&times)).collect(),
        ));
        let samples = d
            .response
            .as_ref()
            .map_err(|e| format!("figure of {}: {e}", result.name))?;
        let (s0, s1) = if tank {
            (180.0 / std::f64::consts::PI, 1e3)
        } else {
            (1.0, 1.0)
        };
        first.push(series(
            samples.iter().map(|(t, x)| (*t, s0 * x[0])).collect(),
        ));
        rest.push(series(
            samples
                .iter()
                .map(|(t, x)| (*t, s1 * x[1..n].iter().sum::<f64>()))
                .collect(),
        ));
    }
    let t_label = "t (s)".to_string();
    let mut panels = vec![
        Panel {
            title: "(a) jib acceleration".into(),
            x_label: t_label.clone(),
            y_label: "ü (m/s²)".into(),
            series: acc,
            ..Panel::default()
        },
        Panel {
            title: "(b) jib velocity".into(),
            x_label: t_label.clone(),
            y_label: "u̇ (m/s)".into(),
            series: vel,
            ..Panel::default()
        },
    ];
    let model = if setup.sim_plant.has_nonlinear_model() {
        "nonlinear"
    } else {
        "linear"
    };
    if tank {
        panels.push(Panel {
            title: format!("(c) swing angle θ ({model} simulation, n = {})", n - 1),
            x_label: t_label.clone(),
            y_label: "θ (deg)".into(),
            series: first,
            ..Panel::default()
        });
        panels.push(Panel {
            title: format!("(d) free-surface motion at the wall, Σ qᵢ ({model} simulation)"),
            x_label: t_label,
            y_label: "Σ qᵢ (mm)".into(),
            series: rest,
            ..Panel::default()
        });
    } else {
        panels.push(Panel {
            title: format!("(c) first coordinate ({model} simulation)"),
            x_label: t_label.clone(),
            y_label: "x₁ (model units)".into(),
            series: first,
            ..Panel::default()
        });
        if n > 1 {
            let (what, y_label) = if n == 2 {
                ("second coordinate".to_string(), "x₂ (model units)")
            } else {
                (
                    format!("sum of coordinates 2…{n}"),
                    "Σ xₖ, k ≥ 2 (model units)",
                )
            };
            panels.push(Panel {
                title: format!("(d) {what} ({model} simulation)"),
                x_label: t_label,
                y_label: y_label.into(),
                series: rest,
                ..Panel::default()
            });
        }
    }
    let caption = format!(
        "{}: designs vs TORB (simulation plant; at rest after T)",
        result.name
    );
    Ok(line_plot(&caption, &panels))
}

/// The swept parameters: key, panel title, x-axis label, accessor.
pub(super) type SweepOf = fn(&RobustnessOut) -> Option<&SweepOut>;
/// The first three are the fixed width columns of the designs CSV; the hoist's end (issue 22)
/// is drawn and listed in the sweeps CSV where swept.
pub(super) const SWEEPS: [(&str, &str, &str, SweepOf); 4] = [
    ("depth", "liquid depth h", "depth change (%)", |r| {
        r.depth.as_ref()
    }),
    (
        "cable_length",
        "cable length l",
        "cable-length change (%)",
        |r| r.cable_length.as_ref(),
    ),
    (
        "frequency",
        "natural frequencies",
        "frequency change (%)",
        |r| r.frequency.as_ref(),
    ),
    (
        "hoist_end",
        "hoist end length l_end − l₀",
        "change of l_end − l₀ (%)",
        |r| r.hoist_end.as_ref(),
    ),
];

/// The Vib% axis and the heat-map colours stop at this multiple of the tolerance, so that
/// the tolerance band stays readable next to TORB-like values.
const Y_CLIP: f64 = 4.0;

/// Every (owner kind, label, τ, robustness) of a result: designs first, then baselines.
pub(super) fn owners(result: &ProblemResult) -> Vec<(bool, &str, Option<f64>, &RobustnessOut)> {
    let mut v: Vec<(bool, &str, Option<f64>, &RobustnessOut)> = result
        .designs
        .iter()
        .filter_map(|d| Some((false, d.label.as_str(), d.tau, d.robustness.as_ref()?)))
        .collect();
    v.extend(
        result
            .baselines
            .iter()
            .filter_map(|b| Some((true, b.label.as_str(), None, b.robustness.as_ref()?))),
    );
    v
}

/// Figure 11: Vib% of TORB against the relative change of each swept parameter (one panel
/// per parameter), a line per design (solid) and baseline (dashed) with its width of the
/// tolerance band in the legend; the band [0, tolerance] is shaded and the y axis is clipped
/// so that it stays readable. `None` when nothing was swept.
pub(crate) fn robustness_figure(result: &ProblemResult) -> Option<String> {
    let owners = owners(result);
    let tol = owners.first()?.3.tolerance_pct;
    let mut panels = Vec::new();
    for (_, what, x_label, get) in SWEEPS {
        let series: Vec<Series> = owners
            .iter()
            .filter_map(|&(baseline, label, tau, r)| {
                let s = get(r)?;
                let tau = tau.map_or(String::new(), |t| format!(" τ={t:.2} s"));
                let at_least = if s.open { "≥ " } else { "" };
                Some(Series {
                    label: format!(
                        "{label}{tau}: {}% width {at_least}{:.3}",
                        r.tolerance_pct, s.width
                    ),
                    points: s.points.iter().map(|p| (100.0 * p[0], p[1])).collect(),
                    dashed: baseline,
                    markers: false,
                })
            })
            .collect();
        if series.is_empty() {
            continue;
        }
        let data_max = series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(|y| y.is_finite())
            .fold(0.0, f64::max);
        let y_max = (1.05 * data_max).clamp(2.0 * tol, Y_CLIP * tol);
        let clipped = if data_max > y_max {
            format!(" (y clipped at {}%)", Y_CLIP * tol)
        } else {
            String::new()
        };
        panels.push(Panel {
            title: format!("({}) {what}{clipped}", (b'a' + panels.len() as u8) as char),
            x_label: x_label.into(),
            y_label: "Vib% of TORB".into(),
            series,
            band: Some((0.0, tol)),
            y_range: Some((0.0, y_max)),
        });
    }
    if panels.is_empty() {
        return None;
    }
    let caption = format!(
        "{}: robustness, Vib% of TORB vs relative parameter change (shaded: the {tol}% band; width: the relative range around nominal inside it, ≥ where it reaches the end of the sweep)",
        result.name
    );
    Some(line_plot(&caption, &panels))
}

/// The frontier: width of the tolerance band against manoeuvre time T, one panel per swept
/// parameter; a line per family through its `ok` points (broken where a τ is infeasible or
/// fails its check), the baselines as markers, the Pareto front dashed. `None` without a
/// frontier.
pub(crate) fn frontier_figure(result: &ProblemResult) -> Option<String> {
    use crate::frontier::PARAMETERS;
    let f = result.frontier.as_ref()?;
    let mut panels = Vec::new();
    for p in PARAMETERS {
        let Some(front) = f.pareto.get(p) else {
            continue;
        };
        let mut series: Vec<Series> = f
            .families
            .iter()
            .map(|fam| Series {
                label: format!("{} ({}, +{})", fam.label, fam.smoothness, fam.extra_degrees),
                points: fam
                    .points
                    .iter()
                    .map(|pt| {
                        let w = pt.widths.as_ref().and_then(|w| w.get(p));
                        match (pt.status, pt.manoeuvre_time, w) {
                            (crate::result::DesignStatus::Ok, Some(t), Some(w)) => (t, w),
                            _ => (f64::NAN, f64::NAN),
                        }
                    })
                    .collect(),
                dashed: false,
                markers: false,
            })
            .collect();
        // After the families (black with the paper's six), before the baselines' markers.
        // A staircase: up to the next Pareto point's T, the widest width reachable is this one's.
        let mut stairs = Vec::new();
        for (i, q) in front.iter().enumerate() {
            if i > 0 {
                stairs.push((q.manoeuvre_time, front[i - 1].width));
            }
            stairs.push((q.manoeuvre_time, q.width));
        }
        series.push(Series {
            label: "Pareto front (widest width reachable by T)".into(),
            points: stairs,
            dashed: true,
            markers: false,
        });
        series.extend(f.baselines.iter().filter_map(|b| {
            let w = b.widths.get(p)?;
            Some(Series {
                label: format!("{} (shaper)", b.label),
                points: vec![(b.manoeuvre_time, w)],
                dashed: false,
                markers: true,
            })
        }));
        let y_max = series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.1))
            .filter(|y| y.is_finite())
            .fold(0.0, f64::max);
        panels.push(Panel {
            title: format!(
                "({}) {}",
                (b'a' + panels.len() as u8) as char,
                p.name().replace('_', " ")
            ),
            x_label: "manoeuvre time T (s)".into(),
            y_label: format!("{}% width", f.tolerance_pct),
            series,
            band: None,
            y_range: Some((0.0, (1.1 * y_max).max(0.05))),
        });
    }
    if panels.is_empty() {
        return None;
    }
    let caption = format!(
        "{}: time-robustness frontier, width of the {}% band around nominal (fraction of nominal) vs manoeuvre time; each family solved at τ = {} … {} s ({} points)",
        result.name,
        f.tolerance_pct,
        f.taus.first().copied().unwrap_or(0.0),
        f.taus.last().copied().unwrap_or(0.0),
        f.taus.len()
    );
    Some(line_plot(&caption, &panels))
}

/// The empirical CDF of each command's Monte Carlo Vib% of TORB (a step line per design, solid,
/// and baseline, dashed; its fraction within tolerance in the legend) with the tolerance as a
/// vertical line; Vib% is clipped at 4 × the tolerance. `None` without Monte Carlo reports.
pub(crate) fn monte_carlo_figure(result: &ProblemResult) -> Option<String> {
    let owners: Vec<_> = owners(result)
        .into_iter()
        .filter_map(|(b, l, tau, r)| Some((b, l, tau, r.tolerance_pct, r.monte_carlo.as_ref()?)))
        .collect();
    let &(_, _, _, tol, first) = owners.first()?;
    let cap = Y_CLIP * tol;
    let mut clipped = false;
    let mut series: Vec<Series> = owners
        .iter()
        .map(|&(baseline, label, tau, _, m)| {
            let mut v = m.vib_pct.clone();
            v.sort_by(f64::total_cmp);
            let n = v.len() as f64;
            // A step per sample: up from i/n to (i + 1)/n at the i-th smallest Vib%.
            let mut points = vec![(0.0, 0.0)];
            for (i, &x) in v.iter().enumerate() {
                clipped |= x > cap;
                let x = x.min(cap);
                points.push((x, i as f64 / n));
                points.push((x, (i + 1) as f64 / n));
            }
            let tau = tau.map_or(String::new(), |t| format!(" τ={t:.2} s"));
            Series {
                label: format!(
                    "{label}{tau}: {:.1}% within {tol}%",
                    100.0 * m.within_tolerance
                ),
                points,
                dashed: baseline,
                markers: false,
            }
        })
        .collect();
    series.push(Series {
        label: format!("tolerance {tol}%"),
        points: vec![(tol, 0.0), (tol, 1.0)],
        dashed: true,
        markers: false,
    });
    let note = if clipped {
        format!(" (Vib% clipped at {cap}%)")
    } else {
        String::new()
    };
    let panel = Panel {
        title: format!(
            "(a) empirical CDF over {} random plants{note}",
            first.samples
        ),
        x_label: "Vib% of TORB".into(),
        y_label: "fraction of samples".into(),
        series,
        band: None,
        y_range: Some((0.0, 1.0)),
    };
    let caption = format!(
        "{}: Monte Carlo robustness, fraction of {} random plants (seed {}) with Vib% of TORB at most x; the dashed vertical line is the {tol}% tolerance",
        result.name, first.samples, first.seed
    );
    Some(line_plot(&caption, &[panel]))
}

/// Heat map of Vib% of TORB over the depth × cable-length grid of one design, with the
/// tolerance contour. `None` when the design has no grid.
pub(crate) fn grid_figure(result: &ProblemResult, design_index: usize) -> Option<String> {
    let d = result.designs.get(design_index)?;
    let r = d.robustness.as_ref()?;
    let g = r.grid.as_ref()?;
    let pct = |v: &[f64]| v.iter().map(|f| 100.0 * f).collect::<Vec<f64>>();
    let tau = d.tau.map_or(String::new(), |t| format!(", τ = {t:.2} s"));
    let cap = Y_CLIP * r.tolerance_pct;
    let data_max = g
        .vib_pct
        .iter()
        .flatten()
        .filter(|z| z.is_finite())
        .fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    let (z, note) = if data_max > cap {
        let z = g
            .vib_pct
            .iter()
            .map(|row| row.iter().map(|&v| if v > cap { cap } else { v }).collect())
            .collect();
        (z, format!(" (colours saturate at {cap}%)"))
    } else {
        (g.vib_pct.clone(), String::new())
    };
    let caption = format!(
        "{}: {}{tau}, Vib% of TORB over depth and cable-length changes{note}",
        result.name, d.label
    );
    Some(heat_map(
        &caption,
        "depth change (%)",
        "cable-length change (%)",
        &pct(&g.depth_factors),
        &pct(&g.cable_factors),
        &z,
        "Vib% of TORB",
        Some(r.tolerance_pct),
    ))
}

#[cfg(test)]
pub(super) mod fixtures {
    //! A real result (paper Table 3, run once) and synthetic robustness data on top of it.
    use crate::command::torb_steps;
    use crate::reference::Setup;
    use crate::robustness::{GridOut, RobustnessOut, SweepOut};
    use crate::run::{ProblemResult, ProblemRun, run_problem_with};
    use crate::shard::Selection;
    use std::sync::OnceLock;

    /// The run of paper Table 3 (every unit, as a batch computes it).
    pub fn table3_run() -> &'static ProblemRun {
        static CELL: OnceLock<ProblemRun> = OnceLock::new();
        CELL.get_or_init(|| {
            let text = include_str!("../../problems/paper-table3.json");
            let problem = crate::problem::load_problem(text).expect("paper-table3 loads");
            run_problem_with(&problem, 0, Selection::All).unwrap()
        })
    }

    pub fn table3() -> (&'static Setup, &'static ProblemResult) {
        let run = table3_run();
        (&run.setup, &run.result)
    }

    /// A V-shaped sweep: Vib% = 100 |f| / (1 + 10 |f|) · scale, with its 5% width.
    fn sweep(scale: f64) -> SweepOut {
        let points: Vec<[f64; 2]> = (-6..=6)
            .map(|i| {
                let f = i as f64 * 0.05;
                [f, scale * 100.0 * f.abs() / (1.0 + 10.0 * f.abs())]
            })
            .collect();
        // 100 s |f| / (1 + 10 |f|) = 5  →  |f| = 5 / (100 s − 50)
        let half = 5.0 / (100.0 * scale - 50.0);
        SweepOut {
            points,
            width: 2.0 * half,
            band: [-half, half],
            open: false,
            step_reference_factors: Vec::new(),
        }
    }

    fn robustness(scale: f64, grid: bool) -> RobustnessOut {
        let depth_factors: Vec<f64> = (-3..=3).map(|i| i as f64 * 0.1).collect();
        let cable_factors: Vec<f64> = (-5..=5).map(|i| i as f64 * 0.1).collect();
        let vib_pct = cable_factors
            .iter()
            .map(|c| {
                depth_factors
                    .iter()
                    .map(|d| scale * 60.0 * (d * d + 0.3 * c * c).sqrt())
                    .collect()
            })
            .collect();
        RobustnessOut {
            tolerance_pct: 5.0,
            depth: Some(sweep(scale)),
            cable_length: Some(sweep(0.7 * scale)),
            frequency: (scale > 1.0).then(|| sweep(1.3 * scale)),
            hoist_end: None,
            grid: grid.then_some(GridOut {
                depth_factors,
                cable_factors,
                vib_pct,
                step_reference_cells: Vec::new(),
            }),
            // 40 samples 0.2·scale·j%, j = 0..39 (permuted): scale 1 puts 26 (j ≤ 25) within 5%.
            monte_carlo: Some(crate::robustness::monte_carlo::summarize(
                7,
                5.0,
                &(0..40)
                    .map(|i| crate::robustness::UnitValue {
                        vib_pct: scale * 8.0 * ((i * 17) % 40) as f64 / 40.0,
                        step: false,
                    })
                    .collect::<Vec<_>>(),
            )),
        }
    }

    /// Table 3 with robustness on every design, and two baselines ("zv, shaped" and "ei").
    pub(crate) fn with_robustness() -> ProblemResult {
        let (setup, r) = table3();
        let mut r = r.clone();
        for (i, d) in r.designs.iter_mut().enumerate() {
            d.robustness = Some(robustness(1.0 + 0.5 * i as f64, i == 0));
        }
        for (label, scale) in [("zv, shaped", 1.2), ("ei", 0.9)] {
            let mut b = r.torb.clone();
            b.label = label.into();
            b.steps = torb_steps(&setup.problem.limits);
            b.robustness = Some(robustness(scale, false));
            r.baselines.push(b);
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{table3, with_robustness};
    use super::*;

    #[test]
    fn command_figure_has_every_design() {
        let (setup, r) = table3();
        let responses = &super::fixtures::table3_run().responses;
        let model = &super::fixtures::table3_run().model;
        let before = crate::sim::SAMPLED_RUNS.with(|c| c.get());
        let s = command_figure(setup, model, responses).unwrap();
        assert_eq!(
            crate::sim::SAMPLED_RUNS.with(|c| c.get()),
            before,
            "the figure draws the run's simulations and simulates nothing"
        );
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        let torb = format!(">TORB (T = {:.2} s)</text>", setup.torb_cmd.duration());
        assert!(s.contains(&torb), "legend {torb}");
        let mut shown = 0;
        for d in r
            .designs
            .iter()
            .filter(|d| d.status != DesignStatus::Infeasible)
        {
            let l = format!(
                ">{} (T = {:.2} s)</text>",
                d.label,
                d.manoeuvre_time.unwrap()
            );
            assert!(s.contains(&l), "legend {l}");
            shown += 1;
        }
        assert!(shown >= 3, "Table 3 has three feasible designs");
        assert!(s.contains("θ (deg)") && s.contains("Σ qᵢ (mm)"));
        assert_eq!(s.matches(r#"<g id="panel-"#).count(), 4);
        assert!(s.contains(&r.name));
        assert_eq!(
            s,
            command_figure(setup, model, responses).unwrap(),
            "deterministic"
        );
    }

    /// A run simulates each command once (TORB, every solved design, every baseline) and hands
    /// the responses to the report, which simulates only the exports, once each, when their
    /// files are written (so no run holds them all); a merge (`Selection::Nothing`) draws the
    /// same figure.
    #[test]
    fn one_simulation_per_command_none_in_the_report() {
        let mut v: serde_json::Value =
            serde_json::from_str(include_str!("../../problems/paper-table3.json")).unwrap();
        v["baselines"] = serde_json::json!(["zv"]);
        v["export"] = serde_json::json!({"rate_hz": 100}); // 1/dt: the response itself
        v["designs"][1]["export"] = serde_json::json!({"rate_hz": 333});
        v["designs"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"label": "short", "smoothness": "smooth", "tau": 0.5}));
        let p = crate::problem::load_problem(&v.to_string()).unwrap();
        let count = || crate::sim::SAMPLED_RUNS.with(|c| c.get());
        // one worker thread: every simulation of the run is counted on it
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let (run, sims) = pool.install(|| {
            let before = count();
            let run = crate::run::run_problem_with(&p, 0, crate::shard::Selection::Nothing);
            (run.unwrap(), count() - before)
        });
        let r = &run.result;
        let solved = r
            .designs
            .iter()
            .filter(|d| d.basis_coefficients.is_some())
            .count();
        assert_eq!((solved, r.designs.len(), r.baselines.len()), (3, 4, 1));
        assert_eq!(sims, 1 + solved + r.baselines.len());
        assert!(
            run.responses.designs[3].is_none(),
            "infeasible: no response"
        );
        assert!(crate::run::export_points(&run.setup, 3, &run.model.designs[3]).is_none());
        // the 1/dt export is the design's own response (not thinned at this length) to T
        let drawn = run.responses.designs[0].as_ref().unwrap().as_ref().unwrap();
        let export = crate::run::export_points(&run.setup, 0, &run.model.designs[0]);
        let export = export.unwrap().unwrap();
        assert!(drawn.len() < crate::run::DRAWN_POINTS);
        assert!(export.samples.len() < drawn.len());
        for ((t, x), (te, xe)) in drawn.iter().zip(export.times.iter().zip(&export.samples)) {
            assert_eq!((*t, [x[0], x[1]]), (*te, *xe)); // one mode: Σ q_i = q_1
        }
        let dir = std::env::temp_dir().join(format!("psc-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (written, sims) = pool.install(|| {
            let before = count();
            let written = super::super::write_all(&dir, &run, false).unwrap();
            (written, count() - before)
        });
        let trajectories = written.iter().filter(|f| f.ends_with("-trajectory.csv"));
        assert_eq!(
            trajectories.count(),
            solved,
            "design 1 at 333 Hz, the others at 1/dt"
        );
        assert_eq!(sims, solved, "the report simulates each export once");
        let figure = std::fs::read_to_string(dir.join("paper-table3-command.svg")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let all = super::fixtures::table3_run();
        let plain = command_figure(&all.setup, &all.model, &all.responses).unwrap();
        assert_eq!(
            figure, plain,
            "baselines and infeasible designs are not drawn"
        );
    }

    #[test]
    fn command_figure_generic_plant() {
        let text = r#"{"name":"modal-two","plant":{"kind":"modal","frequencies":[4.0,9.0,15.0]},
            "limits":{"distance":0.6,"max_velocity":0.3,"max_acceleration":0.9},
            "designs":[{"label":"smooth","smoothness":"smooth","tau":"min"}]}"#;
        let p = crate::problem::load_problem(text).expect("valid modal problem");
        let run = crate::run::run_problem_with(&p, 0, crate::shard::Selection::All).unwrap();
        let s = command_figure(&run.setup, &run.model, &run.responses).unwrap();
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert!(s.contains("x₁ (model units)") && s.contains("sum of coordinates 2…3"));
        assert!(s.contains("linear simulation") && !s.contains("θ (deg)"));
        assert_eq!(s.matches(r#"<g id="panel-"#).count(), 4);
        assert!(legend_text(&s).contains("smooth (T = "));
    }

    #[test]
    fn command_samples_both_sides_of_jumps() {
        let (setup, _) = table3();
        let t = setup.torb_cmd.duration();
        let cmd = setup.torb_cmd.followed_by_rest(1.2 * t);
        let times = command_times(&cmd, 1.2 * t);
        for p in &setup.torb_cmd.pieces {
            assert!(times.contains(&(p.t0 + EDGE)) && times.contains(&(p.t1 - EDGE)));
        }
        assert!(times.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(times[0], 0.0);
        assert_eq!(*times.last().unwrap(), 1.2 * t);
        // the rest after T: zero acceleration and velocity
        assert_eq!(cmd.acceleration(1.1 * t), 0.0);
        assert!(cmd.velocity_at(&[1.1 * t])[0].abs() < 1e-12);
    }

    #[test]
    fn thinning_keeps_ends() {
        use crate::sim::thinned_indices as thinned;
        assert!(thinned(0, 2000).is_empty());
        assert_eq!(thinned(3, 2000), vec![0, 1, 2]);
        let idx = thinned(10_001, 2000);
        assert!(idx.len() <= 2000 + 1);
        assert_eq!((idx[0], *idx.last().unwrap()), (0, 10_000));
    }

    /// The legend entries of an SVG, wrapped lines joined by a space.
    fn legend_text(svg: &str) -> String {
        let mut out = String::new();
        for g in svg.split(r#"<g class="legend">"#).skip(1) {
            let g = &g[..g.find("</g>").unwrap()];
            for t in g.split("fill=\"#222222\">").skip(1) {
                out.push_str(&t[..t.find("</text>").unwrap()]);
                out.push(' ');
            }
        }
        out
    }

    #[test]
    fn robustness_figure_panels_and_legends() {
        let (_, plain) = table3();
        assert!(robustness_figure(plain).is_none());
        let r = with_robustness();
        let s = robustness_figure(&r).expect("swept");
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        // depth, cable length; frequency only where scale > 1 (designs 1, 2 and zv)
        assert_eq!(s.matches(r#"<g id="panel-"#).count(), 3);
        for d in &r.designs {
            let w = d.robustness.as_ref().unwrap().depth.as_ref().unwrap().width;
            let l = format!("{} τ={:.2} s: 5% width {w:.3}", d.label, d.tau.unwrap());
            assert!(legend_text(&s).contains(&l), "legend {l}");
        }
        assert!(legend_text(&s).contains("zv, shaped: 5% width"));
        assert!(legend_text(&s).contains("ei: 5% width"));
        assert_eq!(s.matches(r#"class="band""#).count(), 3);
        assert!(s.contains("stroke-dasharray"));
        assert_eq!(s, robustness_figure(&r).unwrap(), "deterministic");
    }

    #[test]
    fn monte_carlo_figure_draws_each_cdf_and_the_tolerance() {
        assert!(monte_carlo_figure(table3().1).is_none());
        let r = with_robustness();
        let s = monte_carlo_figure(&r).expect("Monte Carlo reports");
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        let legend = legend_text(&s);
        // Design 0 (scale 1): 26 of 40 samples at ≤ 5%.
        let d0 = &r.designs[0];
        assert!(
            legend.contains(&format!(
                "{} τ={:.2} s: 65.0% within 5%",
                d0.label,
                d0.tau.unwrap()
            )),
            "{legend}"
        );
        assert!(legend.contains("ei: ") && legend.contains("tolerance 5%"));
        assert_eq!(s.matches(r#"<g id="panel-"#).count(), 1);
        // The largest value, 8 · 2 · 39/40 = 15.6%, stays below the 20% clip.
        assert!(!s.contains("clipped"));
        // A polyline per command and the tolerance line.
        assert_eq!(
            s.matches("<polyline").count(),
            r.designs.len() + r.baselines.len() + 1
        );
        assert_eq!(s, monte_carlo_figure(&r).unwrap(), "deterministic");
    }

    #[test]
    fn grid_figure_only_with_grid() {
        let r = with_robustness();
        let s = grid_figure(&r, 0).expect("design 0 has a grid");
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert!(s.contains(r#"class="contour""#));
        assert!(s.contains("depth change (%)") && s.contains("cable-length change (%)"));
        assert_eq!(s, grid_figure(&r, 0).unwrap());
        assert!(grid_figure(&r, 1).is_none());
        assert!(grid_figure(&r, 99).is_none());
        assert!(grid_figure(table3().1, 0).is_none());
    }
}
