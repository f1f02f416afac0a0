//! The plant's rules: dimensions and ratios of a tank, modal frequencies and participation,
//! and M, C, K, B of a `matrices` plant (square, symmetric, positive definite).

use super::super::{HoistSpec, MAX_COORDINATES, MAX_MODES, PlantSpec};
use crate::error::InputError;

use super::super::checks::*;

/// Relative tolerance of the symmetry test, times the largest absolute entry.
const SYMMETRY_RTOL: f64 = 1e-9;
/// A Cholesky pivot at or below this, times the largest absolute entry, counts as singular.
const PIVOT_RTOL: f64 = 1e-12;

/// What later rules need to know about the plant.
pub(super) struct PlantInfo {
    pub(super) kind: &'static str,
    /// Nominal (depth, container height) of a tank plant.
    pub(super) tank: Option<(f64, f64)>,
    /// Coordinates / modes of the design plant (N).
    pub(super) coordinates: usize,
    /// Whether the plant flies a hoist that changes its length.
    pub(super) hoists: bool,
}

impl PlantInfo {
    pub(super) fn tank_only(&self, path: &str, value: String, hint: &str) -> Check {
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

    /// A rule for plants with a cable: a suspended tank or a pendulum.
    pub(super) fn cable_only(&self, path: &str, value: String, hint: &str) -> Check {
        if self.tank.is_some() || self.kind == "pendulum" {
            return Ok(());
        }
        fail(
            path,
            value,
            format!(
                "only allowed for a plant with a cable, suspended_tank or pendulum (this plant is `{}`){hint}",
                self.kind
            ),
        )
    }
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

pub(super) fn validate_plant(plant: &PlantSpec) -> Result<PlantInfo, InputError> {
    match plant {
        PlantSpec::SuspendedTank {
            container,
            liquid,
            cable_length,
            gravity,
            modes,
            hoist,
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
            if let Some(h) = hoist {
                validate_hoist(h)?;
                length_ratio("plant.hoist.to", h.to, w, LENGTH_RATIO)?;
                wired_hoist(h, *cable_length)?;
            }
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
                hoists: false,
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
                hoists: false,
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
                hoists: false,
            })
        }
        PlantSpec::Pendulum {
            cable_length,
            gravity,
            damping_ratio,
            hoist,
        } => {
            positive("plant.cable_length", *cable_length)?;
            positive("plant.gravity", *gravity)?;
            check_in("plant.damping_ratio", *damping_ratio, FRACTION)?;
            if let Some(h) = hoist {
                validate_hoist(h)?;
            }
            Ok(PlantInfo {
                kind: "pendulum",
                tank: None,
                coordinates: 1,
                hoists: hoist.is_some_and(|h| h.to != *cable_length),
            })
        }
    }
}

/// `plant.hoist`: a positive end length, and a window [start, start + duration] inside the
/// command's [0, 1] (fractions of its T) with a positive duration. The plant's own bounds on
/// the end length (a tank's cable/W) are its kind's. `Hoist::profile` relies on these rules.
fn validate_hoist(h: &HoistSpec) -> Check {
    positive("plant.hoist.to", h.to)?;
    check_in("plant.hoist.start", h.start, FRACTION)?;
    check_in("plant.hoist.duration", h.duration, HOIST_DURATION)?;
    if h.start + h.duration > 1.0 {
        let allowed = format!(
            "plant.hoist.start + plant.hoist.duration must be ≤ 1 (the hoist ends by the \
             command's end; start = {})",
            num(h.start)
        );
        return fail("plant.hoist.duration", num(h.duration), allowed);
    }
    Ok(())
}

/// Fractions of T a hoist may last: (0, 1].
const HOIST_DURATION: Interval = interval(0.0, false, 1.0, true);

/// A hoist that changes the length is not flown yet: the plant and the simulator are still
/// the fixed-length ones, and accepting it would report a fixed-length plant's numbers. A hoist
/// to the plant's own cable length is no hoist and runs as today's plant.
fn wired_hoist(h: &HoistSpec, from: f64) -> Check {
    if h.to == from {
        return Ok(());
    }
    fail(
        "plant.hoist.to",
        num(h.to),
        format!(
            "must equal plant.cable_length ({}) for now: the simulator flies a pendulum's hoist, \
             but the suspended tank's (HoistedTank) is not yet wired into its plant and the \
             simulator (issue 22)",
            num(from)
        ),
    )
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
