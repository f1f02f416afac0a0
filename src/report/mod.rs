//! Reports: the complete result JSON, a Markdown summary per problem, and SUMMARY.md.
//! Every file is written atomically (temporary file in the same folder, then rename).

pub mod csv;
pub mod identify;
pub mod plots;
pub mod svg;
pub mod trajectory;

pub use crate::files::write_atomic;
use crate::problem::export_of;
use crate::result::{DesignResult, DesignStatus, ProblemResult, Widths};
use crate::run::ProblemRun;
use crate::study::{OutputFile, planned_files};
use std::fmt::Write as _;
use std::path::Path;

/// Result JSON, pretty-printed; refuses to write a non-finite number (serde_json would write null).
/// Wall-clock solve times (`solve_time_s`) are kept only with `timings`: they would make the
/// output differ from run to run.
///
/// ```
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
/// let problem = psc::internals::problem::load_problem(&text).unwrap();
/// let result = psc::internals::run::run_problem(&problem).unwrap();
/// let text = psc::internals::report::to_json(&result, false).unwrap();
/// assert!(!text.contains("solve_time_s"), "timings only on request");
/// let back: serde_json::Value = serde_json::from_str(&text).unwrap();
/// assert_eq!(back["torb"]["manoeuvre_time"], 0.6 / 0.3 + 0.3 / 0.9); // TORB: d/v + v/a
/// // Table 3's designs are square (the rows fix every coefficient): no solver, nothing timed.
/// assert_eq!(psc::internals::report::to_json(&result, true).unwrap(), text);
/// ```
pub fn to_json(result: &ProblemResult, timings: bool) -> Result<String, String> {
    let mut v =
        serde_json::to_value(result).map_err(|e| format!("serialising {}: {e}", result.name))?;
    if !timings {
        strip_key(&mut v, "solve_time_s");
    }
    if let Some(path) = first_null(&v, String::new()) {
        return Err(format!(
            "internal error: non-finite number at {path} in result {}",
            result.name
        ));
    }
    let mut s = serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?;
    s.push('\n');
    Ok(s)
}

fn strip_key(v: &mut serde_json::Value, key: &str) {
    match v {
        serde_json::Value::Object(o) => {
            o.remove(key);
            o.values_mut().for_each(|x| strip_key(x, key));
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(|x| strip_key(x, key)),
        _ => {}
    }
}

fn first_null(v: &serde_json::Value, path: String) -> Option<String> {
    match v {
        serde_json::Value::Null => Some(path),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_null(x, format!("{path}[{i}]"))),
        serde_json::Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| first_null(x, format!("{path}.{k}"))),
        _ => None,
    }
}

/// All files of one problem, as [`crate::study::planned_files`] lists them (`<name>.json`,
/// `<name>.md`, `<name>.csv`, `<name>-command.svg`, every study's files, the exported
/// trajectories), each where it applies; the figures draw the run's own simulations
/// ([`crate::run::Responses`]). Returns the names written; an error is psc's (`Internal`) or
/// the file system's (`Io`).
pub fn write_all(
    dir: &Path,
    run: &ProblemRun,
    timings: bool,
) -> Result<Vec<String>, crate::error::Error> {
    write_problem(dir, run, timings).map_err(|e| match e {
        WriteError::Render(e) => crate::error::Error::Internal(e),
        WriteError::Io(e) => e,
    })
}

/// Why the files of a problem were not all written.
#[derive(Debug)]
pub(crate) enum WriteError {
    /// psc could not render one (an internal failure).
    Render(String),
    /// The file system refused one: the path and the OS error.
    Io(crate::error::Error),
}

/// [`write_all`]: each file is rendered and written before the next is rendered (an
/// exported trajectory is simulated only then), so the memory peak holds one file, not a
/// problem's exports (up to 10⁶ rows each). On an error (a render that fails, a full disk)
/// the files this call wrote are removed again: a problem's files are all written or none
/// (an older file it replaced is gone too, as it would be after a success).
pub(crate) fn write_problem(
    dir: &Path,
    run: &ProblemRun,
    timings: bool,
) -> Result<Vec<String>, WriteError> {
    let mut written = Vec::new();
    for f in planned_files(&run.setup.problem) {
        let Some(text) = render(run, f.kind, f.design, timings) else {
            continue;
        };
        let done = text
            .map_err(WriteError::Render)
            .and_then(|text| write_atomic(&dir.join(&f.name), &text).map_err(WriteError::Io));
        if let Err(e) = done {
            for name in &written {
                let _ = std::fs::remove_file(dir.join(name));
            }
            return Err(e);
        }
        written.push(f.name);
    }
    Ok(written)
}

/// One file of a problem (`design`: the design of a per-design kind); None where it does not
/// apply (a study without data, a design without a command). An error is psc's.
pub fn render(
    run: &ProblemRun,
    kind: OutputFile,
    design: Option<usize>,
    timings: bool,
) -> Option<Result<String, String>> {
    let (setup, result) = (&run.setup, &run.result);
    let design = design.unwrap_or(0);
    Some(match kind {
        OutputFile::Json => to_json(result, timings),
        OutputFile::Markdown => Ok(markdown(result)),
        OutputFile::DesignsCsv => Ok(csv::designs_csv(result)),
        OutputFile::CommandSvg => plots::command_figure(setup, &run.model, &run.responses),
        OutputFile::SweepsCsv => Ok(csv::sweep_csv(result)?),
        OutputFile::RobustnessSvg => Ok(plots::robustness_figure(result)?),
        OutputFile::FrontierCsv => Ok(csv::frontier_csv(result)?),
        OutputFile::FrontierSvg => Ok(plots::frontier_figure(result)?),
        OutputFile::MonteCarloCsv => Ok(csv::monte_carlo_csv(setup, result)?),
        OutputFile::MonteCarloSvg => Ok(plots::monte_carlo_figure(result)?),
        OutputFile::GridSvg => Ok(plots::grid_figure(result, design)?),
        OutputFile::Trajectory => {
            let spec = setup.problem.designs.get(design)?;
            let e = export_of(&setup.problem, spec)?;
            let solved = run.model.designs.get(design)?;
            let simulated = crate::run::export_points(setup, design, solved);
            trajectory::trajectory_csv(setup, solved, e.rate_hz, simulated.as_ref())?
        }
    })
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.digits$}"))
}

/// Markdown summary of one problem.
pub(crate) fn markdown(r: &ProblemResult) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", r.name);
    let _ = writeln!(
        s,
        "Plant: {} with {} coordinates; natural frequencies (rad/s): {}.",
        r.plant.kind,
        r.plant.coordinates,
        r.plant
            .natural_frequencies
            .iter()
            .map(|w| format!("{w:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        s,
        "Simulation: {} coordinates, {}, dt = {} s.\n",
        r.simulation.coordinates, r.simulation.model, r.simulation.dt
    );
    let _ = writeln!(
        s,
        "| design | status | smoothness | coefficients | τ (s) | T (s) | max abs ü (m/s²) | max abs u⃛ (m/s³) | Q (mm) | peak surface (mm) | peak swing (rad) | Vib% of TORB | T range (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let t = &r.torb;
    let _ = writeln!(
        s,
        "| TORB | ok | bang-coast-bang | – | – | {:.4} | {:.4} | 0 + steps | {} | {} | {} | 100 | – |",
        t.manoeuvre_time,
        t.max_abs_acceleration,
        opt(t.metrics.q_rms_mm, 3),
        opt(t.metrics.peak_surface_mm, 3),
        opt(t.metrics.peak_swing, 5)
    );
    for d in &r.designs {
        let m = d.metrics.as_ref();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {}{} | {} | {} | {} | {} | {} |",
            d.label,
            d.status,
            d.smoothness,
            d.coefficient_count,
            opt(d.tau, 2),
            opt(d.manoeuvre_time, 4),
            opt(d.max_abs_acceleration, 4),
            opt(d.max_abs_jerk, 3),
            if d.jerk_steps { " + steps" } else { "" },
            opt(m.and_then(|m| m.q_rms_mm), 3),
            opt(m.and_then(|m| m.peak_surface_mm), 3),
            opt(m.and_then(|m| m.peak_swing), 5),
            opt(m.map(|m| m.vib_pct_of_torb), 4),
            d.feasible_range
                .map_or("–".into(), |r| format!("[{:.2}, {:.2}]", r[0], r[1]))
        );
    }
    feasible_sets(&mut s, r);
    // A hoist-end column only where some command swept the hoist's end (issue 22).
    let hoist_end = r
        .designs
        .iter()
        .filter_map(|d| d.robustness.as_ref())
        .chain(r.baselines.iter().filter_map(|b| b.robustness.as_ref()))
        .any(|rb| rb.hoist_end.is_some());
    let widths = |rb: Option<&crate::robustness::RobustnessOut>| -> Option<String> {
        let rb = rb.filter(|rb| {
            rb.depth.is_some()
                || rb.cable_length.is_some()
                || rb.frequency.is_some()
                || rb.hoist_end.is_some()
        })?;
        let w = |s: &Option<crate::robustness::SweepOut>| {
            s.as_ref().map_or("–".to_string(), |s| {
                format!("{}{:.3}", if s.open { "≥ " } else { "" }, s.width)
            })
        };
        let extra = if hoist_end {
            format!(" | {}", w(&rb.hoist_end))
        } else {
            String::new()
        };
        Some(format!(
            "{} | {} | {}{extra}",
            w(&rb.depth),
            w(&rb.cable_length),
            w(&rb.frequency)
        ))
    };
    let rob_rows: Vec<String> = r
        .designs
        .iter()
        .filter_map(|d| {
            widths(d.robustness.as_ref())
                .map(|w| format!("| {} | {} | {} |", d.label, opt(d.manoeuvre_time, 4), w))
        })
        .chain(r.baselines.iter().filter_map(|b| {
            widths(b.robustness.as_ref())
                .map(|w| format!("| {} (shaper) | {:.4} | {} |", b.label, b.manoeuvre_time, w))
        }))
        .collect();
    if !rob_rows.is_empty() {
        let tol = r
            .designs
            .iter()
            .find_map(|d| d.robustness.as_ref())
            .map_or(5.0, |x| x.tolerance_pct);
        let (head, rule) = if hoist_end {
            (" hoist end |", "---|")
        } else {
            ("", "")
        };
        let _ = writeln!(
            s,
            "\nInsensitivity: width of the contiguous band around nominal with Vib% of TORB ≤ {tol}% (fraction of nominal; ≥ where the band reaches the end of the sweep).\n\n| command | T (s) | depth | cable length | frequency |{head}\n|---|---|---|---|---|{rule}"
        );
        for row in rob_rows {
            let _ = writeln!(s, "{row}");
        }
        for line in narrower_than_minimal(&r.designs) {
            let _ = writeln!(s, "\n{line}");
        }
    }
    monte_carlo_table(&mut s, r);
    if !r.baselines.is_empty() {
        let _ = writeln!(
            s,
            "\n| baseline | T (s) | Q (mm) | peak surface (mm) | Vib% of TORB |\n|---|---|---|---|---|"
        );
        for b in &r.baselines {
            let _ = writeln!(
                s,
                "| {} | {:.4} | {} | {} | {:.4} |",
                b.label,
                b.manoeuvre_time,
                opt(b.metrics.q_rms_mm, 3),
                opt(b.metrics.peak_surface_mm, 3),
                b.metrics.vib_pct_of_torb
            );
        }
    }
    if let Some(f) = &r.frontier {
        frontier_markdown(&mut s, f);
    }
    for d in r.designs.iter().filter(|d| d.reason.is_some()) {
        let _ = writeln!(
            s,
            "\n- **{}** ({}): {}",
            d.label,
            d.status,
            d.reason.as_deref().unwrap_or("")
        );
    }
    s
}

/// The objectives that spend extra degrees on robustness (the names begin with the kind).
const ROBUSTNESS_OBJECTIVES: [&str; 3] = ["derivative", "fictitious", "minimax"];

/// Warnings where a robust design (extra degrees spent on a robustness objective) has a
/// narrower band on a swept parameter than a minimal design (no extra degrees) of the same
/// problem at the same τ. Only closed bands of the robust design count (an open one is a lower
/// bound); the minimal one's may be open (its true width is at least that).
fn narrower_than_minimal(designs: &[DesignResult]) -> Vec<String> {
    use crate::frontier::PARAMETERS;
    let ok = |d: &&DesignResult| d.status == DesignStatus::Ok && d.robustness.is_some();
    let robust = designs.iter().filter(ok).filter(|d| {
        d.extra_degrees > 0
            && ROBUSTNESS_OBJECTIVES
                .iter()
                .any(|k| d.objective.starts_with(k))
    });
    let mut lines = Vec::new();
    for d in robust {
        for m in designs.iter().filter(ok).filter(|m| m.extra_degrees == 0) {
            let (Some(t), Some(tm)) = (d.tau, m.tau) else {
                continue;
            };
            if (t - tm).abs() > 1e-9 {
                continue;
            }
            let bands =
                |x: &DesignResult| Widths::of_report(x.robustness.as_ref().expect("filtered"));
            let (wd, wm) = (bands(d), bands(m));
            let narrower: Vec<String> = PARAMETERS
                .iter()
                .filter_map(|&p| {
                    let (a, b) = (wd.get(p)?, wm.get(p)?);
                    (a < b && !wd.is_open(p)).then(|| {
                        format!(
                            "{} {a:.3} against {}{b:.3}",
                            p.name().replace('_', " "),
                            if wm.is_open(p) { "≥ " } else { "" }
                        )
                    })
                })
                .collect();
            if !narrower.is_empty() {
                lines.push(format!(
                    "Warning: robust design **{}** ({} extra degrees) is narrower than the minimal design **{}** at τ = {t:.2} s: {}.",
                    d.label,
                    d.extra_degrees,
                    m.label,
                    narrower.join(", ")
                ));
            }
        }
    }
    lines
}

/// A τ set as "[a, b] ∪ [c, d]" (s).
fn intervals_text(runs: &[[f64; 2]]) -> String {
    if runs.is_empty() {
        return "none".into();
    }
    runs.iter()
        .map(|[a, b]| format!("[{a:.3}, {b:.3}]"))
        .collect::<Vec<_>>()
        .join(" ∪ ")
}

/// The feasible τ sets of the scanned designs, under the design table: the T range is their
/// hull, which hides holes.
fn feasible_sets(s: &mut String, r: &ProblemResult) {
    let sets: Vec<String> = r
        .designs
        .iter()
        .filter_map(|d| {
            let t = d.tau_search.as_ref()?;
            let runs = t.feasible_intervals.as_ref()?;
            Some(format!("{}: {}", d.label, intervals_text(runs)))
        })
        .collect();
    if !sets.is_empty() {
        let _ = writeln!(
            s,
            "
Feasible τ (s), runs of consecutive feasible grid points (the T range is their hull): {}.",
            sets.join("; ")
        );
    }
}

/// The frontier's tables: per swept parameter, the shortest manoeuvre time of each family
/// and baseline that reaches each of [`crate::frontier::REPORTED_WIDTHS`], and the Pareto set.
fn frontier_markdown(s: &mut String, f: &crate::result::FrontierOut) {
    use crate::frontier::{PARAMETERS, REPORTED_WIDTHS, shortest_time};
    let _ = writeln!(
        s,
        "\n## Frontier: width against manoeuvre time\n\nEvery design solved at τ = {} … {} s ({} points). The shortest manoeuvre time T (s) that reaches each width of the {}% band (fraction of nominal), with its τ; – where no τ of the range (or the shaper) reaches it.",
        f.taus.first().copied().unwrap_or(0.0),
        f.taus.last().copied().unwrap_or(0.0),
        f.taus.len(),
        f.tolerance_pct
    );
    let sets: Vec<String> = f
        .families
        .iter()
        .map(|fam| format!("{}: {}", fam.label, intervals_text(&fam.feasible_intervals)))
        .collect();
    let _ = writeln!(
        s,
        "\nFeasible τ (s), runs of consecutive frontier points that are not infeasible: {}.",
        sets.join("; ")
    );
    for p in PARAMETERS {
        let Some(front) = f.pareto.get(p) else {
            continue;
        };
        let head: Vec<String> = REPORTED_WIDTHS.iter().map(|w| format!("w ≥ {w}")).collect();
        let _ = writeln!(
            s,
            "\n### {}\n\n| command | {} |\n|---|{}",
            p.name().replace('_', " "),
            head.join(" | "),
            "---|".repeat(head.len())
        );
        for fam in &f.families {
            let cells: Vec<String> = REPORTED_WIDTHS
                .iter()
                .map(|&w| {
                    shortest_time(&fam.points, p, w)
                        .map_or("–".into(), |(t, tau)| format!("{t:.4} (τ {tau:.3})"))
                })
                .collect();
            let _ = writeln!(s, "| {} | {} |", fam.label, cells.join(" | "));
        }
        for b in &f.baselines {
            let Some(width) = b.widths.get(p) else {
                continue;
            };
            let cells: Vec<String> = REPORTED_WIDTHS
                .iter()
                .map(|&w| {
                    if width >= w {
                        format!("{:.4}", b.manoeuvre_time)
                    } else {
                        "–".into()
                    }
                })
                .collect();
            let _ = writeln!(s, "| {} (shaper) | {} |", b.label, cells.join(" | "));
        }
        let listed: Vec<String> = front
            .iter()
            .map(|q| {
                let tau = q.tau.map_or(String::new(), |t| format!(" τ {t:.3}"));
                format!(
                    "{}{tau}: T {:.4}, w {:.3}",
                    q.label, q.manoeuvre_time, q.width
                )
            })
            .collect();
        let _ = writeln!(s, "\nPareto set (by T): {}.", listed.join("; "));
    }
}

/// The Monte Carlo table: a row per design and baseline with a Monte Carlo report.
fn monte_carlo_table(s: &mut String, r: &ProblemResult) {
    let rows: Vec<_> = plots::owners(r)
        .into_iter()
        .filter_map(|(b, label, _, rb)| {
            Some((b, label, rb.tolerance_pct, rb.monte_carlo.as_ref()?))
        })
        .collect();
    let Some(&(_, _, tol, first)) = rows.first() else {
        return;
    };
    let _ = writeln!(
        s,
        "\nMonte Carlo: Vib% of TORB on {} random plants (seed {}); within: the fraction with Vib% ≤ {tol}% and its Wilson 95% interval; p50, p95: type-7 quantiles.\n\n| command | within {tol}% | 95% interval | mean | p50 | p95 | max | step reference |\n|---|---|---|---|---|---|---|---|",
        first.samples, first.seed
    );
    for (baseline, label, _, m) in rows {
        let _ = writeln!(
            s,
            "| {label}{} | {:.4} | [{:.4}, {:.4}] | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
            if baseline { " (shaper)" } else { "" },
            m.within_tolerance,
            m.within_tolerance_ci95[0],
            m.within_tolerance_ci95[1],
            m.mean,
            m.p50,
            m.p95,
            m.max,
            m.step_reference_samples
        );
    }
}

/// One line of SUMMARY.md.
pub enum SummaryRow {
    /// A problem file and its result.
    Done(String, Box<ProblemResult>),
    /// A problem file and why it has no result.
    Failed(String, String),
}

pub(crate) fn write_summary(dir: &Path, rows: &[SummaryRow]) -> Result<(), crate::error::Error> {
    let mut s = String::from(
        "# psc batch summary\n\n| problem | design | status | τ (s) | T (s) | max abs ü (m/s²) | Q (mm) | Vib% of TORB |\n|---|---|---|---|---|---|---|---|\n",
    );
    for row in rows {
        match row {
            SummaryRow::Done(_, r) => {
                for d in &r.designs {
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} | {} | {} | {} | {} |",
                        r.name,
                        d.label,
                        d.status,
                        opt(d.tau, 2),
                        opt(d.manoeuvre_time, 4),
                        opt(d.max_abs_acceleration, 4),
                        opt(d.metrics.as_ref().and_then(|m| m.q_rms_mm), 3),
                        opt(d.metrics.as_ref().map(|m| m.vib_pct_of_torb), 4)
                    );
                }
            }
            SummaryRow::Failed(file, e) => {
                let _ = writeln!(
                    s,
                    "| {file} | – | {} | – | – | – | – | – |",
                    e.replace('|', "\\|").replace('\n', " ")
                );
            }
        }
    }
    write_atomic(&dir.join("SUMMARY.md"), &s)
}
