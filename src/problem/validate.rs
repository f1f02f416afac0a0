//! The rules of a parsed problem file: [`validate_problem`] checks the physics and the
//! structure; the first error wins and names the path, the value found (as JSON text) and
//! what is allowed. Parsing (with JSON-path recovery) is in `parse`.

use super::{
    BaselineSpec, DEFAULT_DT, DesignSpec, EXPORT_RATE_HZ, FrontierSpec, MAX_COORDINATES,
    MAX_DESIGNS, MAX_EXPORT_SAMPLES, MAX_EXTRA_DEGREES, MAX_FRONTIER_POINTS, MAX_MODES,
    MONTE_CARLO_COLUMNS, ObjectiveSpec, PlantSpec, Problem, RobustnessSpec, SimulationSpec,
    SweepSpec, TauKeyword, TauSpec, label_file_part,
};
use super::{
    MAX_MONTE_CARLO_DAMPING, MAX_MONTE_CARLO_SAMPLES, MAX_NORMAL_SD, MAX_UNIFORM_HALF_WIDTH,
    MonteCarloSpec, RatioSpread, Spread,
};
use crate::error::InputError;

use super::checks::*;

/// Longest `name` (it becomes a file stem).
const MAX_NAME_LEN: usize = 100;
/// Longest design label.
const MAX_LABEL_LEN: usize = 64;
/// Relative tolerance of the symmetry test, times the largest absolute entry.
const SYMMETRY_RTOL: f64 = 1e-9;
/// A Cholesky pivot at or below this, times the largest absolute entry, counts as singular.
const PIVOT_RTOL: f64 = 1e-12;

const BASELINES: &[&str] = &super::BASELINE_NAMES;
const ENERGY_MEASURES: &[&str] = &["acceleration", "jerk"];
const DERIVATIVE_PARAMETERS: &[&str] = &["frequencies", "depth", "cable_length"];

/// Physical and structural validation; the first error wins.
///
/// ```
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
/// let problem = psc::problem::load_problem(&text).unwrap();
/// let mut p = problem.clone();
/// assert!(psc::problem::validate_problem(&p).is_ok());
/// // A PSC cruises at v_f: v_f²/a_max = 0.3²/0.9 = 0.1 m must fit in the move.
/// p.limits.distance = 0.09;
/// let e = psc::problem::validate_problem(&p).unwrap_err();
/// assert_eq!((e.path.as_str(), e.value.as_str()), ("limits.max_velocity", "0.3"));
/// ```
pub fn validate_problem(p: &Problem) -> Check {
    validate_name(&p.name)?;
    let plant = validate_plant(&p.plant)?;
    positive("limits.distance", p.limits.distance)?;
    positive("limits.max_velocity", p.limits.max_velocity)?;
    positive("limits.max_acceleration", p.limits.max_acceleration)?;
    let l = &p.limits;
    let reach = l.max_velocity * l.max_velocity / l.max_acceleration;
    if !(reach.is_finite() && reach <= l.distance) {
        let allowed = format!(
            "v_f²/a_max = {} m exceeds limits.distance = {} m: no acceleration stage reaches v_f within the move (a PSC cruises at v_f, so τ ≥ v_f/a_max, and the two stages cover v_f τ ≤ d, so τ ≤ d/v_f)",
            num(reach),
            num(l.distance)
        );
        return fail("limits.max_velocity", num(l.max_velocity), allowed);
    }
    validate_max_jerk(p)?;
    let dt = validate_simulation(&p.simulation, &plant)?;
    check_opt("check.max_vib_pct", p.check.max_vib_pct, POSITIVE)?;
    check_opt(
        "check.max_linear_residual",
        p.check.max_linear_residual,
        POSITIVE,
    )?;
    validate_designs(&p.designs, &plant, dt)?;
    validate_exports(p)?;
    if let Some(r) = &p.robustness {
        validate_robustness(r, &plant)?;
    }
    if let Some(f) = &p.frontier {
        validate_frontier(p, f, dt)?;
    }
    validate_baselines(&p.baselines, plant.coordinates)
}

/// `limits.max_jerk` / (a_max²/v_f): the jerk of a ramp to a_max in the shortest stage
/// τ = v_f/a_max is the scale (2.7 m/s³ for the paper's limits).
const JERK_RATIO: Interval = interval(1e-6, true, 1e6, true);

/// `limits.max_jerk`: positive, within [`JERK_RATIO`] of a_max²/v_f, and only where no design
/// is unsmooth (an unsmooth ü steps at its stage ends, where the jerk is unbounded).
fn validate_max_jerk(p: &Problem) -> Check {
    let l = &p.limits;
    let Some(j) = l.max_jerk else {
        return Ok(());
    };
    let path = "limits.max_jerk";
    positive(path, j)?;
    let scale = l.max_acceleration * l.max_acceleration / l.max_velocity;
    ratio(path, j, scale, "(a_max²/v_f)", JERK_RATIO)?;
    let unsmooth = p
        .designs
        .iter()
        .position(|d| d.smoothness == super::Smoothness::Unsmooth);
    if let Some(i) = unsmooth {
        let allowed = format!(
            "limits.max_jerk = {} m/s³ cannot hold for the unsmooth design {}: its ü steps at the stage ends, where the jerk is unbounded (use \"semismooth\" or \"smooth\", or drop limits.max_jerk)",
            num(j),
            json(&p.designs[i].label)
        );
        return fail(
            format!("designs[{i}].smoothness"),
            json("unsmooth"),
            allowed,
        );
    }
    Ok(())
}

/// Smallest spacing of a frontier's τ values (s): they are rounded to 1e-9 s, and closer
/// points would be the same design.
pub(crate) const MIN_FRONTIER_STEP: f64 = 1e-6;

/// `frontier`: needs designs (the families) and a 1-D robustness sweep (the widths); τ range
/// 0 < first < last ≤ 1000 s with first ≥ simulation.dt, 2 to [`MAX_FRONTIER_POINTS`] points.
fn validate_frontier(p: &Problem, f: &FrontierSpec, dt: f64) -> Check {
    if p.designs.is_empty() {
        return fail(
            "frontier",
            json(f),
            "needs at least one design: each design is a family solved at every τ of the range",
        );
    }
    let swept = p
        .robustness
        .as_ref()
        .is_some_and(|r| r.depth.is_some() || r.cable_length.is_some() || r.frequency.is_some());
    if !swept {
        return fail(
            "frontier",
            json(f),
            "needs robustness.depth, robustness.cable_length or robustness.frequency: the frontier's widths are read off those sweeps",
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

// ---------------------------------------------------------------------------------------
// Plant.

/// What later rules need to know about the plant.
struct PlantInfo {
    kind: &'static str,
    /// Nominal (depth, container height) of a tank plant.
    tank: Option<(f64, f64)>,
    /// Coordinates / modes of the design plant (N).
    coordinates: usize,
}

impl PlantInfo {
    fn tank_only(&self, path: &str, value: String, hint: &str) -> Check {
        if self.tank.is_some() {
            return Ok(());
        }
        fail(
            path,
            value,
            format!(
                "only allowed for a suspended_tank plant (this plant is `{}`){hint}",
                self.kind
            ),
        )
    }
}

fn validate_name(name: &str) -> Check {
    let bad = |allowed: &str| {
        fail(
            "name",
            json(name),
            format!("{allowed} (it becomes the output file stem)"),
        )
    };
    if name.is_empty() {
        return bad("must not be empty");
    }
    if name.chars().count() > MAX_NAME_LEN {
        return bad(&format!("must be at most {MAX_NAME_LEN} characters"));
    }
    if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'))
    {
        return bad("must use only the characters A-Z a-z 0-9 . _ -");
    }
    if name.starts_with('.') {
        return bad("must not start with '.'");
    }
    Ok(())
}

/// A tank length over the width W: [`ratio`], with a hint where the two look like metres and
/// millimetres (the ratio ~1000× out of range, back in it ×1000 or ÷1000).
fn length_ratio(path: &str, x: f64, w: f64, range: Interval) -> Check {
    ratio(path, x, w, "W = plant.container.width", range).map_err(|mut e| {
        let r = x / w;
        if range.contains(r * 1e3) || range.contains(r / 1e3) {
            let (mm, v) = if x > w {
                (path, x)
            } else {
                ("plant.container.width", w)
            };
            e.allowed.push_str(&format!(
                "; lengths are in metres: is {mm} = {} in millimetres ({} m)?",
                num(v),
                num(v / 1e3)
            ));
        }
        e
    })
}

fn validate_plant(plant: &PlantSpec) -> Result<PlantInfo, InputError> {
    match plant {
        PlantSpec::SuspendedTank {
            container,
            liquid,
            cable_length,
            gravity,
            modes,
        } => {
            positive("plant.container.width", container.width)?;
            positive("plant.container.height", container.height)?;
            positive("plant.container.mass", container.mass)?;
            check_in("plant.container.inertia", container.inertia, NON_NEGATIVE)?;
            let (depth, height) = (liquid.depth, container.height);
            if !(depth > 0.0 && depth < height) {
                let allowed = format!("must be > 0 and < plant.container.height ({})", num(height));
                return fail("plant.liquid.depth", num(depth), allowed);
            }
            positive("plant.liquid.density", liquid.density)?;
            check_in("plant.liquid.damping_ratio", liquid.damping_ratio, FRACTION)?;
            positive("plant.cable_length", *cable_length)?;
            positive("plant.gravity", *gravity)?;
            count_in("plant.modes", *modes, 1, MAX_MODES)?;
            let w = container.width;
            length_ratio("plant.container.height", container.height, w, LENGTH_RATIO)?;
            length_ratio("plant.liquid.depth", depth, w, DEPTH_RATIO)?;
            length_ratio("plant.cable_length", *cable_length, w, LENGTH_RATIO)?;
            // Liquid mass per unit depth ρ W h (kg/m, the model's m_f).
            let mf = liquid.density * w * depth;
            ratio(
                "plant.container.mass",
                container.mass,
                mf,
                "the liquid mass ρ·W·h",
                MASS_RATIO,
            )?;
            if container.inertia > 0.0 {
                ratio(
                    "plant.container.inertia",
                    container.inertia,
                    container.mass * w * w,
                    "m_c·W²",
                    MASS_RATIO,
                )?;
            }
            Ok(PlantInfo {
                kind: "suspended_tank",
                tank: Some((depth, height)),
                coordinates: modes + 1,
            })
        }
        PlantSpec::Matrices { m, c, k, b } => {
            let n = m.len();
            if !(1..=MAX_COORDINATES).contains(&n) {
                let allowed = format!(
                    "must have 1 to {MAX_COORDINATES} rows (one per coordinate), found {n}"
                );
                return fail("plant.M", "", allowed);
            }
            square("plant.M", m, n)?;
            square("plant.K", k, n)?;
            if let Some(c) = c {
                square("plant.C", c, n)?;
            }
            same_length("plant.B", b.len(), n, "coordinate (N from plant.M)")?;
            each_in("plant.B", b, ENTRY)?;
            if b.iter().all(|&x| x == 0.0) {
                return fail(
                    "plant.B",
                    json(b),
                    "must not be all zero: no coordinate would be excited",
                );
            }
            symmetric("plant.M", m)?;
            positive_definite("plant.M", m, "")?;
            symmetric("plant.K", k)?;
            let why = ": a rest-to-rest design needs a non-singular K (no rigid-body mode)";
            positive_definite("plant.K", k, why)?;
            Ok(PlantInfo {
                kind: "matrices",
                tank: None,
                coordinates: n,
            })
        }
        PlantSpec::Modal {
            frequencies,
            damping_ratios,
            participation,
        } => {
            let n = frequencies.len();
            if !(1..=MAX_COORDINATES).contains(&n) {
                let allowed = format!("must list 1 to {MAX_COORDINATES} frequencies, found {n}");
                return fail("plant.frequencies", "", allowed);
            }
            each_in("plant.frequencies", frequencies, FREQUENCY)?;
            if let Some(z) = damping_ratios {
                same_length("plant.damping_ratios", z.len(), n, "frequency")?;
                each_in("plant.damping_ratios", z, FRACTION)?;
            }
            if let Some(p) = participation {
                same_length("plant.participation", p.len(), n, "frequency")?;
                each_in("plant.participation", p, ENTRY)?;
                if p.iter().all(|&x| x == 0.0) {
                    return fail(
                        "plant.participation",
                        json(p),
                        "must not be all zero: no mode would be excited",
                    );
                }
            }
            Ok(PlantInfo {
                kind: "modal",
                tank: None,
                coordinates: n,
            })
        }
        PlantSpec::Pendulum {
            cable_length,
            gravity,
            damping_ratio,
        } => {
            positive("plant.cable_length", *cable_length)?;
            positive("plant.gravity", *gravity)?;
            check_in("plant.damping_ratio", *damping_ratio, FRACTION)?;
            Ok(PlantInfo {
                kind: "pendulum",
                tank: None,
                coordinates: 1,
            })
        }
    }
}

/// An N×N matrix with finite entries.
fn square(path: &str, a: &[Vec<f64>], n: usize) -> Check {
    if a.len() != n {
        return fail(
            path,
            "",
            format!(
                "must have {n} rows (N = {n} from plant.M), found {}",
                a.len()
            ),
        );
    }
    for (i, row) in a.iter().enumerate() {
        let row_path = format!("{path}[{i}]");
        if row.len() != n {
            let allowed = format!(
                "must have {n} entries (N = {n} from plant.M), found {}",
                row.len()
            );
            return fail(row_path, json(row), allowed);
        }
        each_in(&row_path, row, ENTRY)?;
    }
    Ok(())
}

fn max_abs(a: &[Vec<f64>]) -> f64 {
    crate::numeric::max_abs(a.iter().flatten())
}

fn symmetric(path: &str, a: &[Vec<f64>]) -> Check {
    let tol = SYMMETRY_RTOL * max_abs(a);
    let pairs = (0..a.len()).flat_map(|i| (i + 1..a.len()).map(move |j| (i, j)));
    for (i, j) in pairs {
        let (upper, lower) = (a[i][j], a[j][i]);
        if (upper - lower).abs() > tol {
            let allowed = format!(
                "must equal {path}[{j}][{i}] ({}): the matrix must be symmetric",
                num(lower)
            );
            return fail(format!("{path}[{i}][{j}]"), num(upper), allowed);
        }
    }
    Ok(())
}

/// The first Cholesky pivot that is not clearly positive: (index, pivot).
fn cholesky_failure(a: &[Vec<f64>]) -> Option<(usize, f64)> {
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let tol = PIVOT_RTOL * max_abs(a);
    // Rows of the lower factor L, built one at a time: L[i][..=i].
    let mut l: Vec<Vec<f64>> = Vec::with_capacity(a.len());
    for (i, row) in a.iter().enumerate() {
        let mut li = Vec::with_capacity(i + 1);
        for (j, lj) in l.iter().enumerate() {
            li.push((row[j] - dot(&li, &lj[..j])) / lj[j]);
        }
        let d = row[i] - dot(&li, &li);
        if d.is_nan() || d <= tol {
            return Some((i, d));
        }
        li.push(d.sqrt());
        l.push(li);
    }
    None
}

fn positive_definite(path: &str, a: &[Vec<f64>], why: &str) -> Check {
    match cholesky_failure(a) {
        None => Ok(()),
        Some((j, d)) => {
            let allowed = format!(
                "must be positive definite (Cholesky pivot {j} is {}){why}",
                num(d)
            );
            fail(path, "", allowed)
        }
    }
}

// ---------------------------------------------------------------------------------------
// Simulation, designs, objectives.

/// Returns the effective output step.
fn validate_simulation(s: &SimulationSpec, plant: &PlantInfo) -> Result<f64, InputError> {
    if let Some(m) = s.modes {
        plant.tank_only("simulation.modes", m.to_string(), "")?;
        count_in("simulation.modes", m, 1, MAX_MODES)?;
    }
    let dt = s.dt.unwrap_or(DEFAULT_DT);
    check_in("simulation.dt", dt, interval(1e-6, true, 1.0, true))?;
    check_opt("simulation.rtol", s.rtol, RTOL)?;
    check_opt("simulation.atol", s.atol, ATOL)?;
    if let Some(z) = s.damping_ratio {
        plant.tank_only("simulation.damping_ratio", num(z), "")?;
        check_in("simulation.damping_ratio", z, FRACTION)?;
    }
    Ok(dt)
}

fn validate_designs(designs: &[DesignSpec], plant: &PlantInfo, dt: f64) -> Check {
    if designs.is_empty() {
        return fail("designs", "", "must list at least one design");
    }
    if designs.len() > MAX_DESIGNS {
        return fail(
            "designs",
            "",
            format!(
                "must list at most {MAX_DESIGNS} designs, found {} (split the problem)",
                designs.len()
            ),
        );
    }
    for (i, d) in designs.iter().enumerate() {
        validate_design(&format!("designs[{i}]"), d, plant, dt)?;
    }
    no_duplicates(
        designs
            .iter()
            .enumerate()
            .map(|(i, d)| (format!("designs[{i}].label"), d.label.as_str())),
    )?;
    // Labels name figure files: two that map to the same file name (case-insensitively, as on
    // macOS and Windows) would overwrite each other.
    let stems: Vec<String> = designs
        .iter()
        .map(|d| label_file_part(&d.label).to_ascii_lowercase())
        .collect();
    for (i, s) in stems.iter().enumerate() {
        if let Some(j) = stems[..i].iter().position(|t| t == s) {
            return fail(
                format!("designs[{i}].label"),
                json(&designs[i].label),
                format!(
                    "names the same figure file as designs[{j}].label ({}): `{}` (labels become file names with characters outside A-Z a-z 0-9 . _ - replaced by _, compared case-insensitively)",
                    json(&designs[j].label),
                    label_file_part(&designs[i].label)
                ),
            );
        }
    }
    Ok(())
}

fn validate_design(at: &str, d: &DesignSpec, plant: &PlantInfo, dt: f64) -> Check {
    let label = format!("{at}.label");
    if d.label.is_empty() {
        return fail(label, "\"\"", "must not be empty");
    }
    if d.label.chars().count() > MAX_LABEL_LEN {
        return fail(
            label,
            json(&d.label),
            format!("must be at most {MAX_LABEL_LEN} characters"),
        );
    }
    if d.label.chars().any(|c| c == '|' || c.is_control()) {
        return fail(
            label,
            json(&d.label),
            "must not contain `|`, a newline or another control character (labels are cells of the Markdown tables)",
        );
    }
    let lower = d.label.to_lowercase();
    if MONTE_CARLO_COLUMNS.contains(&lower.as_str()) || lower.ends_with(" (shaper)") {
        return fail(
            label,
            json(&d.label),
            format!(
                "must not be one of the Monte Carlo CSV's own columns ({}) or end in ` (shaper)` (the baselines' columns)",
                MONTE_CARLO_COLUMNS.join(", ")
            ),
        );
    }
    let is_min = d.tau == TauSpec::Keyword(TauKeyword::Min);
    if d.width_target.is_some() && d.tau == TauSpec::Keyword(TauKeyword::ExactMin) {
        return fail(
            format!("{at}.tau"),
            "\"exact_min\"",
            "width_target needs \"tau\": \"min\" (the band is searched on the grid only)",
        );
    }
    if let TauSpec::Seconds(tau) = d.tau {
        let path = format!("{at}.tau");
        check_in(&path, tau, interval(0.0, false, 1000.0, true))?;
        if tau < dt {
            let allowed = format!(
                "must be ≥ simulation.dt ({}): the command needs at least one sample",
                num(dt)
            );
            return fail(path, num(tau), allowed);
        }
    }
    check_opt(
        &format!("{at}.tau_grid"),
        d.tau_grid,
        interval(1e-6, true, 10.0, true),
    )?;
    if d.extra_degrees > MAX_EXTRA_DEGREES {
        let allowed = format!("must be at most {MAX_EXTRA_DEGREES}");
        return fail(
            format!("{at}.extra_degrees"),
            d.extra_degrees.to_string(),
            allowed,
        );
    }
    let min_only = "only allowed with \"tau\": \"min\"";
    if let Some(w) = d.width_target {
        let path = format!("{at}.width_target");
        if !is_min {
            return fail(
                path,
                num(w),
                format!("{min_only} (the τ search stops at the target width)"),
            );
        }
        check_in(&path, w, interval(0.0, false, 2.0, true))?;
    }
    match &d.objective {
        Some(o) => validate_objective(&format!("{at}.objective"), o, plant, d, at),
        None => Ok(()),
    }
}

/// `export.rate_hz` (problem and designs) in [`EXPORT_RATE_HZ`], and each exported design's
/// rows T·rate_hz at most [`MAX_EXPORT_SAMPLES`] over its longest manoeuvre: τ + d/v_f for a
/// fixed τ, 2 d/v_f (τ up to d/v_f) for a search.
fn validate_exports(p: &Problem) -> Check {
    let rate = interval(EXPORT_RATE_HZ[0], true, EXPORT_RATE_HZ[1], true);
    if let Some(e) = &p.export {
        check_in("export.rate_hz", e.rate_hz, rate)?;
    }
    let d_v = p.limits.distance / p.limits.max_velocity;
    for (i, d) in p.designs.iter().enumerate() {
        let (path, e) = match (&d.export, &p.export) {
            (Some(e), _) => (format!("designs[{i}].export.rate_hz"), e),
            (None, Some(e)) => ("export.rate_hz".to_string(), e),
            (None, None) => continue,
        };
        check_in(&path, e.rate_hz, rate)?;
        let (longest, how) = match d.tau {
            TauSpec::Seconds(tau) => (tau + d_v, "τ + d/v_f"),
            TauSpec::Keyword(_) => (2.0 * d_v, "2 d/v_f, the longest manoeuvre of the τ search"),
        };
        let rows = longest * e.rate_hz;
        if rows > MAX_EXPORT_SAMPLES {
            return fail(
                path,
                num(e.rate_hz),
                format!(
                    "designs[{i}] would export up to T·rate_hz = {} rows (T ≤ {how} = {} s); at most {MAX_EXPORT_SAMPLES:e} (lower the rate)",
                    num(rows),
                    num(longest)
                ),
            );
        }
    }
    Ok(())
}

fn objective_kind(o: &ObjectiveSpec) -> &'static str {
    match o {
        ObjectiveSpec::Energy { .. } => "energy",
        ObjectiveSpec::Derivative { .. } => "derivative",
        ObjectiveSpec::Fictitious { .. } => "fictitious",
        ObjectiveSpec::PeakElevation { .. } => "peak_elevation",
        ObjectiveSpec::Minimax { .. } => "minimax",
    }
}

fn validate_objective(
    at: &str,
    o: &ObjectiveSpec,
    plant: &PlantInfo,
    d: &DesignSpec,
    design_at: &str,
) -> Check {
    let kind = objective_kind(o);
    let field = |name: &str| format!("{at}.{name}");
    match o {
        ObjectiveSpec::Energy { measure } => {
            return measure
                .as_deref()
                .map_or(Ok(()), |m| one_of(&field("measure"), m, ENERGY_MEASURES));
        }
        ObjectiveSpec::Derivative {
            parameters: Some(ps),
            ..
        } => {
            let path = field("parameters");
            non_empty(&path, ps, "parameter")?;
            for (k, p) in ps.iter().enumerate() {
                let item = format!("{path}[{k}]");
                one_of(&item, p, DERIVATIVE_PARAMETERS)?;
                if p != "frequencies" {
                    plant.tank_only(&item, json(p), "; use \"frequencies\"")?;
                }
            }
            no_duplicates(
                ps.iter()
                    .enumerate()
                    .map(|(k, p)| (format!("{path}[{k}]"), p.as_str())),
            )?;
        }
        ObjectiveSpec::Derivative {
            parameters: None, ..
        } => {}
        ObjectiveSpec::Fictitious {
            delta,
            modes,
            v_tol,
        } => {
            check_in(&field("delta"), *delta, HALF_WIDTH)?;
            check_in(&field("v_tol"), *v_tol, FRACTION)?;
            if let Some(ms) = modes {
                let path = field("modes");
                non_empty(&path, ms, "mode index")?;
                let n = plant.coordinates;
                if let Some((k, m)) = ms.iter().enumerate().find(|(_, m)| **m >= n) {
                    let allowed = format!(
                        "must be a mode index below {n} (0-based; the plant has {n} modes)"
                    );
                    return fail(format!("{path}[{k}]"), m.to_string(), allowed);
                }
            }
        }
        ObjectiveSpec::PeakElevation { max_surface } => {
            plant.tank_only(&field("kind"), json(kind), "")?;
            check_opt(&field("max_surface"), *max_surface, POSITIVE)?;
        }
        ObjectiveSpec::Minimax {
            depth,
            cable_length,
            points,
        } => {
            plant.tank_only(&field("kind"), json(kind), "")?;
            if depth.is_none() && cable_length.is_none() {
                return fail(
                    at,
                    "",
                    "minimax needs `depth` and/or `cable_length` (relative half-widths of the band)",
                );
            }
            check_opt(&field("depth"), *depth, HALF_WIDTH)?;
            check_opt(&field("cable_length"), *cable_length, HALF_WIDTH)?;
            count_in(&field("points"), *points, 2, 41)?;
        }
    }
    if d.extra_degrees == 0 {
        let allowed = format!(
            "objective `{kind}` needs extra_degrees ≥ 1: the minimal PSC has no free coefficient"
        );
        return fail(format!("{design_at}.extra_degrees"), "0", allowed);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Robustness sweeps and baselines.

fn validate_robustness(r: &RobustnessSpec, plant: &PlantInfo) -> Check {
    check_in(
        "robustness.tolerance_pct",
        r.tolerance_pct,
        interval(0.0, false, 100.0, true),
    )?;
    let hint = format!("; a `{}` plant may only sweep `frequency`", plant.kind);
    if let Some(s) = &r.depth {
        plant.tank_only("robustness.depth", json(s), &hint)?;
        sweep("robustness.depth", s)?;
        depth_fits("robustness.depth.range", s.range, plant, "")?;
    }
    if let Some(s) = &r.cable_length {
        plant.tank_only("robustness.cable_length", json(s), &hint)?;
        sweep("robustness.cable_length", s)?;
    }
    if let Some(s) = &r.frequency {
        sweep("robustness.frequency", s)?;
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
        validate_monte_carlo(m, plant)?;
    }
    Ok(())
}

fn validate_monte_carlo(m: &MonteCarloSpec, plant: &PlantInfo) -> Check {
    let at = "robustness.monte_carlo";
    count_in(
        &format!("{at}.samples"),
        m.samples,
        1,
        MAX_MONTE_CARLO_SAMPLES,
    )?;
    if m.depth.is_none() && m.cable_length.is_none() && m.damping_ratio.is_none() {
        return fail(
            at,
            json(m),
            "must draw at least one of depth, cable_length, damping_ratio",
        );
    }
    let hint = if plant.kind == "modal" {
        "; a `modal` plant may only draw `damping_ratio`"
    } else {
        "; a `matrices` plant has nothing to draw"
    };
    for (name, s) in [("depth", m.depth), ("cable_length", m.cable_length)] {
        let Some(s) = s else { continue };
        let path = format!("{at}.{name}");
        plant.tank_only(&path, json(&s), hint)?;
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
/// `Design.sweep`), under a problem file's sweep bounds: `parameter` (`depth`, `cable_length`
/// or `frequency`) is one the plant has, every factor is finite in (−0.95, 3] and the deepest
/// depth stays below the container's height. Errors name `factors[i]`.
///
/// ```
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
/// let p = psc::problem::load_problem(&text).unwrap();
/// assert!(psc::problem::validate_factors(&p, "depth", &[-0.5, 0.0, 3.0]).is_ok());
/// let e = psc::problem::validate_factors(&p, "frequency", &[0.1, 1e8]).unwrap_err();
/// assert_eq!(e.path, "factors[1]");
/// assert_eq!(e.value.parse::<f64>().unwrap(), 1e8);
/// assert!(psc::problem::validate_factors(&p, "depth", &[f64::NAN]).is_err());
/// ```
pub fn validate_factors(p: &Problem, parameter: &str, factors: &[f64]) -> Check {
    let plant = validate_plant(&p.plant)?;
    if parameter != "frequency" {
        let hint = format!("; a `{}` plant may only sweep `frequency`", plant.kind);
        plant.tank_only("parameter", format!("{parameter:?}"), &hint)?;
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
fn validate_baselines(baselines: &[BaselineSpec], n: usize) -> Check {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::load_problem;

    const PAPER: &str = r#"{ "name": "paper-table3",
  "plant": { "kind": "suspended_tank", "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
             "liquid": {"depth": 0.025, "density": 1000.0, "damping_ratio": 0.0}, "cable_length": 0.3, "gravity": 9.81, "modes": 1 },
  "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
  "simulation": {"modes": 1, "dt": 0.01},
  "designs": [ {"label": "unsmooth", "smoothness": "unsmooth", "tau": "min"},
               {"label": "semismooth", "smoothness": "semismooth", "tau": 1.23},
               {"label": "smooth", "smoothness": "smooth", "tau": "min", "tau_grid": 0.01, "scan": true} ] }"#;

    fn paper() -> Problem {
        load_problem(PAPER).expect("the paper problem is valid")
    }

    fn error_of(p: &Problem) -> String {
        validate_problem(p)
            .expect_err("should be rejected")
            .to_string()
    }

    fn modal() -> Problem {
        let mut p = paper();
        p.plant = PlantSpec::Modal {
            frequencies: vec![2.0, 5.0],
            damping_ratios: None,
            participation: None,
        };
        p.simulation = SimulationSpec::default();
        p
    }

    #[test]
    fn paper_problem_loads() {
        let p = paper();
        assert_eq!(p.name, "paper-table3");
        assert_eq!(p.designs.len(), 3);
        assert_eq!(p.designs[1].tau, TauSpec::Seconds(1.23));
        assert!(p.designs[2].scan);
    }

    #[test]
    fn depth_above_height() {
        let mut p = paper();
        if let PlantSpec::SuspendedTank { liquid, .. } = &mut p.plant {
            liquid.depth = 0.6;
        }
        assert_eq!(
            error_of(&p),
            "plant.liquid.depth = 0.6: must be > 0 and < plant.container.height (0.5)"
        );
    }

    #[test]
    fn non_finite_numbers() {
        let mut p = paper();
        p.limits.distance = f64::NAN;
        assert_eq!(
            error_of(&p),
            "limits.distance = NaN: must be a finite number"
        );
        let mut p = paper();
        p.simulation.rtol = Some(f64::INFINITY);
        assert_eq!(
            error_of(&p),
            "simulation.rtol = inf: must be a finite number"
        );
    }

    #[test]
    fn duplicate_labels_and_baselines() {
        let mut p = paper();
        p.designs[2].label = "unsmooth".into();
        assert_eq!(
            error_of(&p),
            "designs[2].label = \"unsmooth\": duplicates designs[0].label"
        );
        let mut p = paper();
        p.baselines = vec!["zv".into(), "ei".into(), "zv".into()];
        assert_eq!(
            error_of(&p),
            "baselines[2] = \"zv\": duplicates baselines[0]"
        );
    }

    #[test]
    fn objectives_need_free_coefficients() {
        let mut p = paper();
        p.designs[0].objective = Some(ObjectiveSpec::Fictitious {
            delta: 0.1,
            modes: None,
            v_tol: 0.0,
        });
        assert!(error_of(&p).starts_with(
            "designs[0].extra_degrees = 0: objective `fictitious` needs extra_degrees ≥ 1"
        ));
        p.designs[0].extra_degrees = 2;
        assert!(validate_problem(&p).is_ok());
        p.designs[0].objective = Some(ObjectiveSpec::Energy { measure: None });
        p.designs[0].extra_degrees = 0;
        assert!(validate_problem(&p).is_ok());
    }

    #[test]
    fn modal_plant_rules() {
        let p = modal();
        assert!(validate_problem(&p).is_ok());
        let mut q = modal();
        q.simulation.modes = Some(2);
        assert!(
            error_of(&q)
                .starts_with("simulation.modes = 2: only allowed for a suspended_tank plant")
        );
        let mut q = modal();
        q.plant = PlantSpec::Modal {
            frequencies: vec![2.0, 5.0],
            damping_ratios: None,
            participation: Some(vec![0.0, 0.0]),
        };
        assert!(error_of(&q).starts_with("plant.participation = [0.0,0.0]: must not be all zero"));
    }

    #[test]
    fn matrices_need_spd() {
        let mut p = modal();
        let spd = vec![vec![2.0, -1.0], vec![-1.0, 2.0]];
        p.plant = PlantSpec::Matrices {
            m: spd.clone(),
            c: None,
            k: spd.clone(),
            b: vec![1.0, 0.0],
        };
        assert!(validate_problem(&p).is_ok());
        p.plant = PlantSpec::Matrices {
            m: spd.clone(),
            c: None,
            k: vec![vec![1.0, 1.0], vec![1.0, 1.0]],
            b: vec![1.0, 0.0],
        };
        assert!(error_of(&p).starts_with("plant.K: must be positive definite"));
        p.plant = PlantSpec::Matrices {
            m: vec![vec![2.0, 0.5], vec![0.0, 2.0]],
            c: None,
            k: spd,
            b: vec![1.0, 0.0],
        };
        assert!(error_of(&p).starts_with("plant.M[0][1] = 0.5: must equal plant.M[1][0] (0)"));
    }

    #[test]
    fn parse_errors_name_paths() {
        let nested = PAPER.replace(
            "\"damping_ratio\": 0.0}",
            "\"damping_ratio\": 0.0, \"foo\": 1}",
        );
        let e = load_problem(&nested).unwrap_err().to_string();
        assert!(
            e.starts_with("plant.liquid.foo: unknown field `foo`, expected one of"),
            "{e}"
        );
        let e = load_problem(&PAPER.replace("\"depth\": 0.025", "\"depth\": \"deep\""))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "plant.liquid.depth = \"deep\": invalid type: string \"deep\", expected a number"
            ),
            "{e}"
        );
        let e = load_problem(&PAPER.replace("\"tau\": 1.23", "\"tau\": \"max\""))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "designs[1].tau = \"max\": must be a number of seconds (a fixed τ), \"min\""
            ) && e.contains("\"exact_min\"")
                && e.contains("width_target"),
            "{e}"
        );
        let e = load_problem("{\"name\": ").unwrap_err().to_string();
        assert!(e.contains("line 1 column"), "{e}");
        let e = load_problem("[]").unwrap_err().to_string();
        assert_eq!(
            e,
            "(root): must be a JSON object (the problem), found an array"
        );
    }
}
