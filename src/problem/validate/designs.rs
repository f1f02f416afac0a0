//! The rules of `simulation`, `designs` (labels, τ, degrees, objectives) and `export`.

use super::super::{
    DEFAULT_DT, DesignSpec, HoistDesign, EXPORT_RATE_HZ, MAX_DESIGNS, MAX_EXPORT_SAMPLES, MAX_EXTRA_DEGREES,
    MAX_MODES, MONTE_CARLO_COLUMNS, ObjectiveSpec, Problem, SimulationSpec, TauKeyword, TauSpec,
    label_file_part,
};
use super::MAX_LABEL_LEN;
use super::plant::PlantInfo;
use crate::error::InputError;

use super::super::checks::*;

const ENERGY_MEASURES: &[&str] = &["acceleration", "jerk"];
const DERIVATIVE_PARAMETERS: &[&str] = &["frequencies", "depth", "cable_length"];

/// Why the frequency derivative does not apply to a hoist-aware design.
const TIME_VARYING_FREQUENCIES: &str = "\"frequencies\" is not defined on a hoist-aware design: a hoisting plant's frequencies change during the move (use \"cable_length\" (or \"depth\"), or `\"hoist\": \"start\"`/`\"mean\"` on this design)";

/// Returns the effective output step.
pub(super) fn validate_simulation(
    s: &SimulationSpec,
    plant: &PlantInfo,
) -> Result<f64, InputError> {
    if let Some(m) = s.modes {
        plant.tank_only("simulation.modes", m.to_string(), "")?;
        count_in("simulation.modes", m, 1, MAX_MODES)?;
    }
    let dt = s.dt.unwrap_or(DEFAULT_DT);
    check_dt("simulation.dt", dt)?;
    check_opt("simulation.rtol", s.rtol, RTOL)?;
    check_opt("simulation.atol", s.atol, ATOL)?;
    if let Some(z) = s.damping_ratio {
        plant.tank_only("simulation.damping_ratio", num(z), "")?;
        check_in("simulation.damping_ratio", z, FRACTION)?;
    }
    Ok(dt)
}

/// An output step: 1 µs to 1 s.
fn check_dt(path: &str, dt: f64) -> Check {
    check_in(path, dt, interval(1e-6, true, 1.0, true))
}

/// The output step `dt` and end time `t_end` (s) of a simulation asked for outside a problem
/// file (the Python binding's `Design.simulate`): `dt` as `simulation.dt`, and at most
/// [`MAX_EXPORT_SAMPLES`] outputs t_end/dt, as an exported trajectory.
pub fn validate_sampling(dt: f64, t_end: f64) -> Check {
    check_dt("dt", dt)?;
    finite("t_end", t_end)?;
    let outputs = t_end / dt;
    if outputs > MAX_EXPORT_SAMPLES {
        return fail(
            "t_end",
            num(t_end),
            format!(
                "t_end/dt = {} outputs: at most {MAX_EXPORT_SAMPLES:e} (raise dt or lower t_end)",
                num(outputs)
            ),
        );
    }
    Ok(())
}

pub(super) fn validate_designs(designs: &[DesignSpec], plant: &PlantInfo, dt: f64) -> Check {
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
    if MONTE_CARLO_COLUMNS.contains(&lower.as_str())
        || lower == super::super::HOIST_END_COLUMN
        || lower.ends_with(" (shaper)")
    {
        return fail(
            label,
            json(&d.label),
            format!(
                "must not be one of the Monte Carlo CSV's own columns ({}, {}) or end in ` (shaper)` (the baselines' columns)",
                MONTE_CARLO_COLUMNS.join(", "),
                super::super::HOIST_END_COLUMN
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
    if let Some(h) = d.hoist
        && !plant.hoists
    {
        return fail(
            format!("{at}.hoist"),
            json(h.name()),
            "only allowed on a hoisting plant (a plant.hoist whose `to` differs from the cable length)",
        );
    }
    match &d.objective {
        Some(o) => validate_objective(&format!("{at}.objective"), o, plant, d, at),
        None => Ok(()),
    }
}

/// `export.rate_hz` (problem and designs) in [`EXPORT_RATE_HZ`], and each exported design's
/// rows T·rate_hz at most [`MAX_EXPORT_SAMPLES`] over its longest manoeuvre: τ + d/v_f for a
/// fixed τ, 2 d/v_f (τ up to d/v_f) for a search.
pub(super) fn validate_exports(p: &Problem) -> Check {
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
    // A design for the hoist itself (the default on a hoisting plant) sees a time-varying
    // plant: objectives defined by fixed frequencies do not apply there.
    let aware = plant.hoists && d.hoist.unwrap_or_default() == HoistDesign::Aware;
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
                if p == "cable_length" {
                    plant.cable_only(&item, json(p), "; use \"frequencies\"")?;
                } else if p != "frequencies" {
                    plant.tank_only(&item, json(p), "; use \"frequencies\"")?;
                }
                if p == "frequencies" && aware {
                    return fail(item, json(p), TIME_VARYING_FREQUENCIES);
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
        } => {
            if aware {
                return fail(
                    field("parameters"),
                    "[\"frequencies\"] (the default)",
                    TIME_VARYING_FREQUENCIES,
                );
            }
        }
        ObjectiveSpec::Fictitious {
            delta,
            modes,
            v_tol,
        } => {
            if aware {
                return fail(
                    field("kind"),
                    json(kind),
                    "is not defined on a hoist-aware design: its fictitious frequencies ω_i(1 ± Δ) \
                     belong to a time-invariant plant, and a hoisting plant's frequencies change \
                     during the move (use `minimax` or `derivative` over `cable_length`, or \
                     `\"hoist\": \"start\"`/`\"mean\"` on this design)",
                );
            }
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
            match depth {
                Some(dv) => plant.tank_only(&field("depth"), num(*dv), "")?,
                None => plant.cable_only(&field("kind"), json(kind), "")?,
            }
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
