//! The time–robustness frontier (problem field `frontier`): for a time budget, which command
//! is the most robust — extra degrees spent on robustness, a longer minimal command, or a
//! classical shaper? Every design of the problem is a *family* solved at each τ of a range
//! (`run` solves them); each point with a command gets the widths of the problem's 1-D
//! robustness sweeps; the baselines enter as points; per parameter the Pareto set holds the
//! points that no other point beats in both manoeuvre time and width.
//!
//! Plain data and pure functions over [`crate::result::FrontierOut`]: the work units of the
//! widths are the first `SweepShape::sweep_unit_count` units of each
//! point's command, after the robustness block's units (see [`crate::shard::Selection`]).

use crate::reference::Parameter;
use crate::result::{BaselineResult, FrontierOut, FrontierPoint, ParetoOut, ParetoPoint, Widths};
use crate::robustness::RobustnessOut;

/// The widths' parameters, in output order.
pub const PARAMETERS: [Parameter; 4] = [
    Parameter::Depth,
    Parameter::CableLength,
    Parameter::Frequency,
    Parameter::HoistEnd,
];

/// Widths whose "shortest T that reaches width w" the Markdown report lists.
pub const REPORTED_WIDTHS: [f64; 4] = [0.1, 0.2, 0.3, 0.5];

impl Widths {
    /// The width of one parameter's sweep, where it was swept.
    pub fn get(&self, p: Parameter) -> Option<f64> {
        match p {
            Parameter::Depth => self.depth,
            Parameter::CableLength => self.cable_length,
            Parameter::Frequency => self.frequency,
            Parameter::HoistEnd => self.hoist_end,
        }
    }

    /// Whether the band of `p` reaches an end of its sweep (the width is a lower bound).
    pub fn is_open(&self, p: Parameter) -> bool {
        self.open.iter().any(|o| o == p.name())
    }

    /// From (parameter, width, open) triples.
    pub(crate) fn from_bands(bands: &[(Parameter, f64, bool)]) -> Widths {
        let mut w = Widths::default();
        for &(p, width, open) in bands {
            match p {
                Parameter::Depth => w.depth = Some(width),
                Parameter::CableLength => w.cable_length = Some(width),
                Parameter::Frequency => w.frequency = Some(width),
                Parameter::HoistEnd => w.hoist_end = Some(width),
            }
            if open {
                w.open.push(p.name().to_string());
            }
        }
        w.open
            .sort_by_key(|o| PARAMETERS.iter().position(|p| p.name() == o));
        w
    }

    /// The widths of a command's robustness report.
    pub(crate) fn of_report(r: &RobustnessOut) -> Widths {
        let bands: Vec<(Parameter, f64, bool)> = [
            (Parameter::Depth, &r.depth),
            (Parameter::CableLength, &r.cable_length),
            (Parameter::Frequency, &r.frequency),
            (Parameter::HoistEnd, &r.hoist_end),
        ]
        .into_iter()
        .filter_map(|(p, s)| s.as_ref().map(|s| (p, s.width, s.open)))
        .collect();
        Widths::from_bands(&bands)
    }
}

impl ParetoOut {
    /// The Pareto set of one parameter, where it was swept.
    pub fn get(&self, p: Parameter) -> Option<&Vec<ParetoPoint>> {
        match p {
            Parameter::Depth => self.depth.as_ref(),
            Parameter::CableLength => self.cable_length.as_ref(),
            Parameter::Frequency => self.frequency.as_ref(),
            Parameter::HoistEnd => self.hoist_end.as_ref(),
        }
    }
}

/// The points that have a command, as (family, point) indices in unit order: family by family,
/// τ ascending.
pub fn commanded_points(f: &FrontierOut) -> Vec<(usize, usize)> {
    f.families
        .iter()
        .enumerate()
        .flat_map(|(fi, fam)| {
            fam.points
                .iter()
                .enumerate()
                .filter(|(_, p)| p.basis_coefficients.is_some())
                .map(move |(pi, _)| (fi, pi))
        })
        .collect()
}

/// Fills in the widths of the commanded points (one [`Widths`] each, in [`commanded_points`]
/// order), the baselines' points (from their robustness reports) and the Pareto sets.
pub(crate) fn complete(f: &mut FrontierOut, widths: Vec<Widths>, baselines: &[BaselineResult]) {
    let at = commanded_points(f);
    assert_eq!(
        at.len(),
        widths.len(),
        "one set of widths per commanded point"
    );
    for ((fi, pi), w) in at.into_iter().zip(widths) {
        f.families[fi].points[pi].widths = Some(w);
    }
    f.baselines = baselines
        .iter()
        .filter_map(|b| {
            Some(crate::result::FrontierBaseline {
                label: b.label.clone(),
                manoeuvre_time: b.manoeuvre_time,
                widths: Widths::of_report(b.robustness.as_ref()?),
            })
        })
        .collect();
    let mut pareto = ParetoOut::default();
    for p in PARAMETERS {
        let candidates = candidates(f, p);
        if candidates.is_empty() && !swept(f, p) {
            continue;
        }
        let set = Some(pareto_set(&candidates));
        *match p {
            Parameter::Depth => &mut pareto.depth,
            Parameter::CableLength => &mut pareto.cable_length,
            Parameter::Frequency => &mut pareto.frequency,
            Parameter::HoistEnd => &mut pareto.hoist_end,
        } = set;
    }
    f.pareto = pareto;
}

/// Whether any point of the frontier has a width of `p`.
fn swept(f: &FrontierOut, p: Parameter) -> bool {
    f.families
        .iter()
        .flat_map(|fam| &fam.points)
        .filter_map(|pt| pt.widths.as_ref())
        .chain(f.baselines.iter().map(|b| &b.widths))
        .any(|w| w.get(p).is_some())
}

/// Every point that may enter the Pareto set of `p`: the families' `ok` points and the
/// baselines, each with its width of `p`.
pub fn candidates(f: &FrontierOut, p: Parameter) -> Vec<ParetoPoint> {
    let families = f.families.iter().flat_map(|fam| {
        fam.points.iter().filter_map(move |pt| {
            if pt.status != crate::result::DesignStatus::Ok {
                return None;
            }
            Some(ParetoPoint {
                label: fam.label.clone(),
                tau: Some(pt.tau),
                manoeuvre_time: pt.manoeuvre_time?,
                width: pt.widths.as_ref()?.get(p)?,
            })
        })
    });
    let baselines = f.baselines.iter().filter_map(|b| {
        Some(ParetoPoint {
            label: b.label.clone(),
            tau: None,
            manoeuvre_time: b.manoeuvre_time,
            width: b.widths.get(p)?,
        })
    });
    families.chain(baselines).collect()
}

/// Whether `q` beats `p`: no longer, no narrower, and strictly better in one of the two.
fn dominates(q: &ParetoPoint, p: &ParetoPoint) -> bool {
    q.manoeuvre_time <= p.manoeuvre_time
        && q.width >= p.width
        && (q.manoeuvre_time < p.manoeuvre_time || q.width > p.width)
}

/// The points no other point dominates, by manoeuvre time (then wider first, then label).
pub fn pareto_set(points: &[ParetoPoint]) -> Vec<ParetoPoint> {
    let mut set: Vec<ParetoPoint> = points
        .iter()
        .filter(|p| !points.iter().any(|q| dominates(q, p)))
        .cloned()
        .collect();
    set.sort_by(|a, b| {
        a.manoeuvre_time
            .total_cmp(&b.manoeuvre_time)
            .then(b.width.total_cmp(&a.width))
            .then(a.label.cmp(&b.label))
            .then(a.tau.unwrap_or(-1.0).total_cmp(&b.tau.unwrap_or(-1.0)))
    });
    set
}

/// The shortest manoeuvre time among `points` (a family's, with their τ) whose width of `p`
/// is at least `w`: (T, τ) of the `ok` point with the smallest T.
pub fn shortest_time(points: &[FrontierPoint], p: Parameter, w: f64) -> Option<(f64, f64)> {
    points
        .iter()
        .filter(|pt| pt.status == crate::result::DesignStatus::Ok)
        .filter_map(|pt| {
            let width = pt.widths.as_ref()?.get(p)?;
            (width >= w).then_some((pt.manoeuvre_time?, pt.tau))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(label: &str, t: f64, w: f64) -> ParetoPoint {
        ParetoPoint {
            label: label.into(),
            tau: None,
            manoeuvre_time: t,
            width: w,
        }
    }

    #[test]
    fn pareto_keeps_exactly_the_undominated_points() {
        let pts = vec![
            pt("a", 3.0, 0.10),
            pt("b", 3.2, 0.25),
            pt("c", 3.2, 0.20), // beaten by b (same T, narrower)
            pt("d", 3.5, 0.24), // beaten by b (shorter and wider)
            pt("e", 4.0, 0.40),
            pt("f", 2.9, 0.05),
            pt("g", 4.0, 0.40), // ties e: both kept
        ];
        let set = pareto_set(&pts);
        let labels: Vec<&str> = set.iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["f", "a", "b", "e", "g"]);
        // Every point outside the set is dominated by one inside it; none inside by any.
        for p in &pts {
            let inside = set.contains(p);
            assert_eq!(inside, !pts.iter().any(|q| dominates(q, p)), "{}", p.label);
        }
        // Along the set, T and width both increase.
        for w in set.windows(2) {
            assert!(w[0].manoeuvre_time <= w[1].manoeuvre_time && w[0].width <= w[1].width);
        }
    }

    #[test]
    fn widths_keep_the_parameter_order_of_open_bands() {
        let w = Widths::from_bands(&[
            (Parameter::Frequency, 0.3, true),
            (Parameter::Depth, 0.1, true),
            (Parameter::CableLength, 0.2, false),
        ]);
        assert_eq!(w.open, ["depth", "frequency"]);
        assert_eq!(w.get(Parameter::CableLength), Some(0.2));
        assert!(w.is_open(Parameter::Depth) && !w.is_open(Parameter::CableLength));
    }
}
