//! The τ search: the grid of candidate acceleration-stage lengths, the smallest feasible one
//! and the feasible runs along it.

use super::{DesignOutcome, DesignSolution, InfeasibleKind};
use crate::problem::Limits;

/// The τ grid k·Δ (k integer), from the first point with τ ≥ v_f/a_max (below it ∫ü = v_f is
/// impossible under |ü| ≤ a_max) up to `hi`.
pub fn tau_grid(grid: f64, lo: f64, hi: f64) -> Vec<f64> {
    let k0 = (lo / grid - 1e-9).ceil().max(1.0) as usize;
    let k1 = (hi / grid + 1e-9).floor() as usize;
    (k0..=k1).map(|k| round_grid(k as f64 * grid)).collect()
}

/// The runs of consecutive feasible points of an ordered set of candidates, as [first, last]
/// τ (s) each: `points` are (index among the candidates, τ) of the feasible ones, ascending;
/// two belong to one run when their indices are consecutive. A scan's candidates are the grid
/// points k·grid (index k), a frontier's its τ list.
pub fn feasible_runs(points: impl IntoIterator<Item = (usize, f64)>) -> Vec<[f64; 2]> {
    let mut runs: Vec<(usize, [f64; 2])> = Vec::new();
    for (i, tau) in points {
        match runs.last_mut() {
            Some((last, run)) if *last + 1 == i => {
                *last = i;
                run[1] = tau;
            }
            _ => runs.push((i, [tau, tau])),
        }
    }
    runs.into_iter().map(|(_, r)| r).collect()
}

/// The runs of a scan's feasible τ on the grid of step `grid` (s): see [`feasible_runs`].
pub fn grid_intervals(grid: f64, taus: &[f64]) -> Vec<[f64; 2]> {
    feasible_runs(taus.iter().map(|&t| ((t / grid).round() as usize, t)))
}

/// Rounds a grid value to 12 significant decimals so that 1.23 is 1.23, not 1.2300000000000002.
fn round_grid(t: f64) -> f64 {
    (t * 1e12).round() / 1e12
}

/// Result of a τ search.
#[derive(Debug, Clone)]
pub struct TauSearch {
    /// The chosen design (the smallest feasible τ on the grid).
    pub best: Option<DesignSolution>,
    /// Feasible grid points (τ, T) when scanning.
    pub feasible: Vec<(f64, f64)>,
    /// Why the first infeasible candidates failed (the last kind and reason seen below the
    /// minimum).
    pub last_reason: Option<(InfeasibleKind, String)>,
    /// Where the kind of failure changed along the grid (τ, kind, reason), at most four
    /// entries: e.g. rows, then max_acceleration for short τ.
    pub reason_changes: Vec<(f64, InfeasibleKind, String)>,
    /// Grid points tried.
    pub candidates: usize,
    /// The infeasible grid point just below `best` (None when `best` is the first candidate).
    pub below_best: Option<f64>,
}

/// Upper end of the τ search: beyond d/v_f the two stages alone cover v_f τ > d (any design,
/// damped or not: s_a + s_d = v_f τ).
pub fn tau_upper(limits: &Limits) -> f64 {
    limits.distance / limits.max_velocity
}

/// Smallest feasible τ on the grid; with `scan`, every feasible grid point.
pub fn search_tau<F>(grid: f64, limits: &Limits, scan: bool, mut solve: F) -> TauSearch
where
    F: FnMut(f64) -> DesignOutcome,
{
    let taus = tau_grid(
        grid,
        limits.max_velocity / limits.max_acceleration,
        tau_upper(limits),
    );
    let mut out = TauSearch {
        best: None,
        feasible: Vec::new(),
        last_reason: None,
        reason_changes: Vec::new(),
        candidates: 0,
        below_best: None,
    };
    for tau in taus {
        out.candidates += 1;
        match solve(tau) {
            DesignOutcome::Ok(sol) => {
                if scan {
                    out.feasible
                        .push((tau, sol.manoeuvre_time(limits.max_velocity)));
                }
                if out.best.is_none() {
                    out.best = Some(sol);
                    if !scan {
                        break;
                    }
                }
            }
            DesignOutcome::Infeasible { kind, reason, .. } => {
                if out.best.is_none() {
                    out.below_best = Some(tau);
                    let changed = out.reason_changes.last().is_none_or(|(_, k, _)| *k != kind);
                    if changed && out.reason_changes.len() < 4 {
                        out.reason_changes.push((tau, kind, reason.clone()));
                    }
                    out.last_reason = Some((kind, reason));
                }
            }
        }
    }
    out
}
