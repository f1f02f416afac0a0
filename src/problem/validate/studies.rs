//! The rules of the studies and comparisons: `robustness` (sweeps, grid, Monte Carlo),
//! `frontier`, `baselines`, and the binding's relative factors.

use super::super::{
    BaselineSpec, FrontierSpec, PlantSpec, MAX_FRONTIER_POINTS, MAX_MONTE_CARLO_DAMPING,
    MAX_MONTE_CARLO_SAMPLES, MAX_NORMAL_SD, MAX_UNIFORM_HALF_WIDTH, MonteCarloSpec, Problem,
    RatioSpread, RobustnessSpec, Spread, SweepSpec,
};
use super::MAX_LABEL_LEN;
use super::plant::{PlantInfo, validate_plant};

use super::super::checks::*;

const BASELINES: &[&str] = &super::super::BASELINE_NAMES;

/// Smallest spacing of a frontier's τ values (s): they are rounded to 1e-9 s, and closer
/// points would be the same design.
pub(crate) const MIN_FRONTIER_STEP: f64 = 1e-6;

/// `frontier`: needs designs (the families) and a 1-D robustness sweep (the widths); τ range
/// 0 < first < last ≤ 1000 s with first ≥ simulation.dt, 2 to [`MAX_FRONTIER_POINTS`] points.
pub(super) fn validate_frontier(p: &Problem, f: &FrontierSpec, dt: f64) -> Check {
    if p.designs.is_empty() {
        return fail(
            "frontier",
            json(f),
            "needs at least one design: each design is a family solved at every τ of the range",
        );
    }
    let swept = p.robustness.as_ref().is_some_and(|r| {
        r.depth.is_some()
            || r.cable_length.is_some()
            || r.frequency.is_some()
            || r.hoist_end.is_some()
    });
    if !swept {
        return fail(
            "frontier",
            json(f),
            "needs robustness.depth, robustness.cable_length, robustness.frequency or robustness.hoist_end: the frontier's widths are read off those sweeps",
        );
    }
    count_in("frontier.tau.points", f.tau.points, 2, MAX_FRONTIER_POINTS)?;
    let [a, b] = f.tau.range;
    let path = "frontier.tau.range";
    check_in(&format!("{path}[0]"), a, interval(0.0, false, 1000.0, true))?;
    check_in(&format!("{path}[1]"), b, interval(0.0, false, 1000.0, true))?;
    if a >= b {
        return fail(
            path,
            format!("[{}, {}]", num(a), num(b)),
            "must be [first, last] with first < last (s)",
        );
    }
    let step = (b - a) / (f.tau.points - 1) as f64;
    if step < MIN_FRONTIER_STEP {
        let allowed = format!(
            "must be at least (points − 1) × {} s = {:.6} s wide for {} points: its τ values would be {step:.3e} s apart, closer than the frontier's resolution of {} s (they would be one design)",
            num(MIN_FRONTIER_STEP),
            MIN_FRONTIER_STEP * (f.tau.points - 1) as f64,
            f.tau.points,
            num(MIN_FRONTIER_STEP)
        );
        // full precision: at 6 digits the two ends of a too-narrow range read the same
        return fail(path, format!("[{a}, {b}]"), allowed);
    }
    if a < dt {
        let allowed = format!(
            "must start at τ ≥ simulation.dt ({}): every command needs at least one sample",
            num(dt)
        );
        return fail(path, format!("[{}, {}]", num(a), num(b)), allowed);
    }
    Ok(())
}

/// (l₀, l_end) of a plant that hoists (`plant.hoist.to` ≠ `plant.cable_length`).
pub(super) fn hoist_lengths(spec: &PlantSpec) -> Option<(f64, f64)> {
    let (l0, hoist) = match spec {
        PlantSpec::Pendulum {
            cable_length,
            hoist,
            ..
        }
        | PlantSpec::SuspendedTank {
            cable_length,
            hoist,
            ..
        } => (*cable_length, hoist.as_ref()?),
        _ => return None,
    };
    (hoist.to != l0).then_some((l0, hoist.to))
}

/// What a kind may sweep, for the refusals' hints ("; a `pendulum` plant may sweep …").
fn sweepable(kind: &str) -> String {
    match kind {
        "suspended_tank" => {
            "; a `suspended_tank` plant may sweep `depth`, `cable_length` and `frequency` (a hoisting one: not `frequency`)".into()
        }
        "pendulum" => {
            "; a `pendulum` plant may sweep `cable_length` and `frequency` (a hoisting one: `cable_length` and `hoist_end`)".into()
        }
        _ => format!("; a `{kind}` plant may only sweep `frequency`"),
    }
}

/// A frequency perturbation is undefined on a hoisting plant (issue 22 item 7): ω(t) changes
/// during the move, so "every natural frequency × (1 + f)" names no plant.
fn not_hoisting(path: &str, value: String, lengths: Option<(f64, f64)>) -> Check {
    let Some((l0, l1)) = lengths else {
        return Ok(());
    };
    fail(
        path,
        value,
        format!(
            "a frequency perturbation is not defined on a hoisting plant: its frequency √(g/l(t)) changes during the move (plant.cable_length = {} m → plant.hoist.to = {} m); perturb `cable_length` (the whole profile) or `hoist_end` (the hoist's end length) instead",
            num(l0),
            num(l1)
        ),
    )
}

/// A hoist-end perturbation: only on a hoisting plant, and every factor in `[a, b]` keeps the
/// perturbed end length l₀ + (1 + f)(l_end − l₀) above 5 % of l_end (the bound every
/// relative perturbation keeps) — the perturbed hoist stays a hoist of positive length.
fn hoist_end_fits(path: &str, value: String, [a, b]: [f64; 2], lengths: Option<(f64, f64)>) -> Check {
    let Some((l0, l1)) = lengths else {
        return fail(
            path,
            value,
            "only allowed on a hoisting plant (plant.hoist with plant.hoist.to ≠ plant.cable_length): a hoist_end factor scales the length the hoist travels, l_end − l₀",
        );
    };
    for f in [a, b] {
        let end = l0 + (1.0 + f) * (l1 - l0);
        if !end.is_finite() || end <= 0.05 * l1 {
            let allowed = format!(
                "at factor {} the hoist's end length l₀ + (1 + f)(l_end − l₀) = {} + {}·({} − {}) = {} m must stay above 5 % of plant.hoist.to ({} m): narrow the {}",
                num(f),
                num(l0),
                num(1.0 + f),
                num(l1),
                num(l0),
                num(end),
                num(0.05 * l1),
                if path.contains("monte_carlo") {
                    "spread (a normal one reaches ±3σ)"
                } else {
                    "range"
                }
            );
            return fail(path, value, allowed);
        }
    }
    Ok(())
}

pub(super) fn validate_robustness(
    r: &RobustnessSpec,
    plant: &PlantInfo,
    lengths: Option<(f64, f64)>,
) -> Check {
    check_in(
        "robustness.tolerance_pct",
        r.tolerance_pct,
        interval(0.0, false, 100.0, true),
    )?;
    let lengths = lengths.filter(|_| plant.hoists);
    let hint = sweepable(plant.kind);
    if let Some(s) = &r.depth {
        plant.tank_only("robustness.depth", json(s), &hint)?;
        sweep("robustness.depth", s)?;
        depth_fits("robustness.depth.range", s.range, plant, "")?;
    }
    if let Some(s) = &r.cable_length {
        plant.cable_only("robustness.cable_length", json(s), &hint)?;
        sweep("robustness.cable_length", s)?;
    }
    if let Some(s) = &r.frequency {
        not_hoisting("robustness.frequency", json(s), lengths)?;
        sweep("robustness.frequency", s)?;
    }
    if let Some(s) = &r.hoist_end {
        hoist_end_fits("robustness.hoist_end", json(s), [0.0, 0.0], lengths)?;
        sweep("robustness.hoist_end", s)?;
        let range = format!("[{}, {}]", num(s.range[0]), num(s.range[1]));
        hoist_end_fits("robustness.hoist_end.range", range, s.range, lengths)?;
    }
    if let Some(g) = &r.grid {
        plant.tank_only("robustness.grid", json(g), &hint)?;
        count_in("robustness.grid.depth_points", g.depth_points, 2, 201)?;
        count_in("robustness.grid.cable_points", g.cable_points, 2, 201)?;
        if let Some(range) = g.depth_range {
            relative_range("robustness.grid.depth_range", range)?;
        }
        if let Some(range) = g.cable_range {
            relative_range("robustness.grid.cable_range", range)?;
        }
        let sweep_range = r.depth.as_ref().map(|s| s.range);
        let effective = g.depth_range.or(sweep_range).unwrap_or([-0.3, 0.3]);
        let note = " (the grid's depth range defaults to the depth sweep's, else [-0.3, 0.3])";
        depth_fits("robustness.grid.depth_range", effective, plant, note)?;
    }
    if let Some(m) = &r.monte_carlo {
        validate_monte_carlo(m, plant, lengths)?;
    }
    Ok(())
}

fn validate_monte_carlo(
    m: &MonteCarloSpec,
    plant: &PlantInfo,
    lengths: Option<(f64, f64)>,
) -> Check {
    let at = "robustness.monte_carlo";
    count_in(
        &format!("{at}.samples"),
        m.samples,
        1,
        MAX_MONTE_CARLO_SAMPLES,
    )?;
    if m.depth.is_none()
        && m.cable_length.is_none()
        && m.damping_ratio.is_none()
        && m.hoist_end.is_none()
    {
        return fail(
            at,
            json(m),
            "must draw at least one of depth, cable_length, damping_ratio, hoist_end",
        );
    }
    let hint = match plant.kind {
        "modal" => "; a `modal` plant may only draw `damping_ratio`",
        "pendulum" => {
            "; a `pendulum` plant may draw `cable_length`, `damping_ratio` and (hoisting) `hoist_end`"
        }
        _ => "; a `matrices` plant has nothing to draw",
    };
    let draws = [
        ("depth", m.depth),
        ("cable_length", m.cable_length),
        ("hoist_end", m.hoist_end),
    ];
    for (name, s) in draws {
        let Some(s) = s else { continue };
        let path = format!("{at}.{name}");
        match name {
            "depth" => plant.tank_only(&path, json(&s), hint)?,
            "cable_length" => plant.cable_only(&path, json(&s), hint)?,
            _ => hoist_end_fits(&path, json(&s), [0.0, 0.0], lengths)?,
        }
        let (key, x, hi, what) = match s {
            Spread::Normal(x) => (
                "normal",
                x,
                MAX_NORMAL_SD,
                "relative standard deviation (truncated at ±3σ)",
            ),
            Spread::Uniform(x) => ("uniform", x, MAX_UNIFORM_HALF_WIDTH, "relative half-width"),
        };
        let allowed = format!(
            "a {what} must be in (0, {}] (the {name} stays ≥ 10 % of nominal)",
            bound(hi)
        );
        if !(x.is_finite() && x > 0.0 && x <= hi) {
            return fail(format!("{path}.{key}"), num(x), allowed);
        }
        let reach = match s {
            Spread::Normal(x) => 3.0 * x,
            Spread::Uniform(x) => x,
        };
        if name == "hoist_end" {
            hoist_end_fits(&path, json(&s), [-reach, reach], lengths)?;
        }
        if let (Some((depth, height)), "depth") = (plant.tank, name) {
            let deepest = depth * (1.0 + reach);
            if deepest >= height {
                let allowed = format!(
                    "the deepest drawn depth {}·(1 + {}) = {} must stay below plant.container.height ({})",
                    num(depth),
                    num(reach),
                    num(deepest),
                    num(height)
                );
                return fail(path, json(&s), allowed);
            }
        }
    }
    if let Some(RatioSpread::Uniform([a, b])) = m.damping_ratio {
        let path = format!("{at}.damping_ratio");
        if plant.kind == "matrices" {
            return fail(
                path,
                json(&m.damping_ratio),
                "only allowed for a suspended_tank (liquid damping of every sloshing mode) or modal (every mode's ratio) plant; a `matrices` plant has no damping ratio to draw",
            );
        }
        let ok =
            a.is_finite() && b.is_finite() && 0.0 <= a && a <= b && b <= MAX_MONTE_CARLO_DAMPING;
        if !ok {
            return fail(
                format!("{path}.uniform"),
                format!("[{}, {}]", num(a), num(b)),
                format!(
                    "must be [a, b] with 0 ≤ a ≤ b ≤ {} (absolute damping ratios)",
                    bound(MAX_MONTE_CARLO_DAMPING)
                ),
            );
        }
    }
    Ok(())
}

fn sweep(at: &str, s: &SweepSpec) -> Check {
    relative_range(&format!("{at}.range"), s.range)?;
    count_in(&format!("{at}.points"), s.points, 3, 2001)
}

/// The smallest (exclusive) and largest relative factor of a sweep: the parameter stays
/// above 5 % of nominal and at most 4 × nominal.
const RELATIVE_FACTORS: (f64, f64) = (-0.95, 3.0);

/// Relative factors [a, b] around the nominal 0.
fn relative_range(path: &str, [a, b]: [f64; 2]) -> Check {
    finite(&format!("{path}[0]"), a)?;
    finite(&format!("{path}[1]"), b)?;
    let (lo, hi) = RELATIVE_FACTORS;
    if lo < a && a < 0.0 && 0.0 < b && b <= hi {
        return Ok(());
    }
    let value = format!("[{}, {}]", num(a), num(b));
    fail(
        path,
        value,
        "must be [a, b] with -0.95 < a < 0 < b ≤ 3 (relative factors; the nominal 0 must lie inside)",
    )
}

/// Relative factors evaluated one by one outside a problem file (the Python binding's
/// `Design.sweep`), under a problem file's sweep bounds: `parameter` (`depth`, `cable_length`,
/// `frequency` or `hoist_end`) is one the plant has (no frequency on a hoisting plant), every
/// factor is finite in (−0.95, 3], the deepest depth stays below the container's height and
/// the hoist's perturbed end length above 5 % of its own. Errors name `factors[i]`.
///
/// ```
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
/// let p = psc::internals::problem::load_problem(&text).unwrap();
/// assert!(psc::internals::problem::validate_factors(&p, "depth", &[-0.5, 0.0, 3.0]).is_ok());
/// let e = psc::internals::problem::validate_factors(&p, "frequency", &[0.1, 1e8]).unwrap_err();
/// assert_eq!(e.path, "factors[1]");
/// assert_eq!(e.value.parse::<f64>().unwrap(), 1e8);
/// assert!(psc::internals::problem::validate_factors(&p, "depth", &[f64::NAN]).is_err());
/// ```
pub fn validate_factors(p: &Problem, parameter: &str, factors: &[f64]) -> Check {
    let plant = validate_plant(&p.plant)?;
    let lengths = hoist_lengths(&p.plant).filter(|_| plant.hoists);
    let name = format!("{parameter:?}");
    match parameter {
        "frequency" => not_hoisting("parameter", name, lengths)?,
        "cable_length" => plant.cable_only("parameter", name, &sweepable(plant.kind))?,
        "hoist_end" => hoist_end_fits("parameter", name, [0.0, 0.0], lengths)?,
        _ => {
            let hint = sweepable(plant.kind);
            plant.tank_only("parameter", name, &hint)?;
        }
    }
    let (lo, hi) = RELATIVE_FACTORS;
    for (i, &f) in factors.iter().enumerate() {
        let path = format!("factors[{i}]");
        finite(&path, f)?;
        if !(lo < f && f <= hi) {
            let allowed = format!(
                "a relative factor must be in ({}, {}], as a problem file's sweep range",
                num(lo),
                num(hi)
            );
            return fail(path, num(f), allowed);
        }
    }
    if parameter == "depth"
        && let Some((i, &deepest)) = factors.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))
    {
        depth_fits(&format!("factors[{i}]"), [deepest, deepest], &plant, "")?;
    }
    if parameter == "hoist_end" {
        for (i, &f) in factors.iter().enumerate() {
            hoist_end_fits(&format!("factors[{i}]"), num(f), [f, f], lengths)?;
        }
    }
    Ok(())
}

/// The deepest swept depth must stay inside the container.
fn depth_fits(path: &str, [a, b]: [f64; 2], plant: &PlantInfo, note: &str) -> Check {
    let Some((depth, height)) = plant.tank else {
        return Ok(());
    };
    let deepest = depth * (1.0 + b);
    if deepest < height {
        return Ok(());
    }
    let allowed = format!(
        "the deepest swept depth {}·(1 + {}) = {} must stay below plant.container.height ({}){note}",
        num(depth),
        num(b),
        num(deepest),
        num(height)
    );
    fail(path, format!("[{}, {}]", num(a), num(b)), allowed)
}

/// `baselines`: a known shaper, modes in range and distinct, labels distinct and short (the
/// damping range of the EI family and the impulse cap need the shapers: `run::prepare`).
pub(super) fn validate_baselines(baselines: &[BaselineSpec], n: usize) -> Check {
    for (i, b) in baselines.iter().enumerate() {
        let at = format!("baselines[{i}]");
        let kind_path = match b {
            BaselineSpec::Name(_) => at.clone(),
            BaselineSpec::Chosen(_) => format!("{at}.kind"),
        };
        one_of(&kind_path, b.kind(), BASELINES)?;
        if let BaselineSpec::Chosen(c) = b
            && let Some(l) = &c.label
        {
            let path = format!("{at}.label");
            if l.is_empty() {
                return fail(path, "\"\"", "must not be empty (or be omitted)");
            }
            if l.chars().count() > MAX_LABEL_LEN {
                let allowed = format!("must be at most {MAX_LABEL_LEN} characters");
                return fail(path, json(l), allowed);
            }
        }
        if let Some(ms) = b.modes() {
            let path = format!("{at}.modes");
            non_empty(&path, ms, "mode index")?;
            for (k, &m) in ms.iter().enumerate() {
                if m >= n {
                    let allowed =
                        format!("must be < N = {n} (0-based over the plant's {n} coupled modes)");
                    return fail(format!("{path}[{k}]"), m.to_string(), allowed);
                }
                if let Some(first) = ms[..k].iter().position(|&x| x == m) {
                    let allowed = format!("duplicates {path}[{first}]");
                    return fail(format!("{path}[{k}]"), m.to_string(), allowed);
                }
            }
        }
    }
    no_duplicates(baselines.iter().enumerate().map(|(i, b)| match b {
        BaselineSpec::Chosen(c) if c.label.is_some() => {
            (format!("baselines[{i}].label"), b.label())
        }
        _ => (format!("baselines[{i}]"), b.label()),
    }))
}
