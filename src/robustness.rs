//! Robustness: Vib% of TORB (Eq. 25 at the end of the manoeuvre) of a command designed on the
//! nominal plant, applied to perturbed plants — liquid depth and cable length (nonlinear Eq. 18,
//! as in Figure 11), all natural frequencies scaled together (linear model), and a 2-D
//! depth × cable grid — and the insensitivity width of each sweep; random plants and the
//! statistics of Vib% over them in [`monte_carlo`] (issue 12).

use crate::command::Command;
use crate::error::Error;
use crate::plant::{Plant, StateSpace};
use crate::problem::{RobustnessSpec, SweepSpec};
pub use crate::reference::{Parameter, perturbed};
use crate::reference::{Reference, ReferenceKind, Setup};
use crate::sim::{self, SimError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub mod monte_carlo;
pub use monte_carlo::MonteCarloOut;

/// One robustness sweep of a command: Vib% against one parameter, and its insensitivity width.
#[derive(Debug, Clone, Serialize)]
pub struct SweepOut {
    /// [relative factor, Vib% of TORB]; points where TORB itself leaves no residual (0/0) are omitted.
    pub points: Vec<[f64; 2]>,
    /// Width of the contiguous band around nominal with Vib% ≤ tolerance, as a fraction of nominal.
    pub width: f64,
    /// The band's edges (relative factors), located by linear interpolation between points.
    pub band: [f64; 2],
    /// True where the band reaches the end of the swept range (the width is then a lower bound).
    pub open: bool,
    /// Factors whose Vib% is relative to the step amplitude, not TORB's (TORB leaves almost
    /// no residual there: see `reference`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub step_reference_factors: Vec<f64>,
}

/// Vib% over the depth × cable-length grid.
#[derive(Debug, Clone, Serialize)]
pub struct GridOut {
    /// Relative depth changes (columns).
    pub depth_factors: Vec<f64>,
    /// Relative cable-length changes (rows).
    pub cable_factors: Vec<f64>,
    /// Vib% of TORB, indexed `[cable][depth]`.
    pub vib_pct: Vec<Vec<f64>>,
    /// [cable, depth] indices of cells whose Vib% is relative to the step amplitude.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub step_reference_cells: Vec<[usize; 2]>,
}

/// The robustness of one command: its sweeps and grid.
#[derive(Debug, Clone, Serialize)]
pub struct RobustnessOut {
    /// The Vib% tolerance of the widths.
    pub tolerance_pct: f64,
    /// Against the liquid depth.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<SweepOut>,
    /// Against the cable length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cable_length: Option<SweepOut>,
    /// Against every natural frequency.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frequency: Option<SweepOut>,
    /// Against the hoist's change of length (hoisting plants).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hoist_end: Option<SweepOut>,
    /// Over depth × cable length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridOut>,
    /// Over random plants (`robustness.monte_carlo`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub monte_carlo: Option<MonteCarloOut>,
}

/// One perturbed plant and the reference on it (shared by every command of a problem).
pub struct SweepPoint {
    /// The perturbed plant.
    pub plant: Plant,
    /// Its state space.
    pub ss: StateSpace,
    /// Whether it is simulated nonlinearly (Eq. 18).
    pub nonlinear: bool,
    /// TORB's Vib.Amp on this plant, or the step amplitude where TORB's vanishes.
    pub reference: Reference,
}

/// The value of one work unit: Vib% on one perturbed plant, and what it is relative to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UnitValue {
    /// Vib% (of TORB, or of the step amplitude where `step`).
    pub vib_pct: f64,
    /// True where the reference is the step amplitude.
    pub step: bool,
}

/// The factors of a robustness block, derived from the problem alone (no simulation): the
/// layout of the work units that `evaluate`, sharded batches and `psc merge` share.
#[derive(Debug, Clone)]
pub struct SweepShape {
    /// The Vib% tolerance of the widths.
    pub tolerance_pct: f64,
    /// The swept parameters and their factors, in unit order.
    pub sweeps: Vec<(Parameter, Vec<f64>)>,
    /// (depth factors, cable factors).
    pub grid: Option<(Vec<f64>, Vec<f64>)>,
    /// The Monte Carlo seed and samples (drawn here: they depend on the problem alone).
    pub monte_carlo: Option<(u64, Vec<monte_carlo::Sample>)>,
}

impl SweepShape {
    /// The layout of a problem's robustness block.
    pub fn new(spec: &RobustnessSpec) -> SweepShape {
        let list: [(Parameter, &Option<SweepSpec>); 4] = [
            (Parameter::Depth, &spec.depth),
            (Parameter::CableLength, &spec.cable_length),
            (Parameter::Frequency, &spec.frequency),
            (Parameter::HoistEnd, &spec.hoist_end),
        ];
        let sweeps = list
            .iter()
            .filter_map(|(p, s)| s.as_ref().map(|s| (*p, factors(s.range, s.points))))
            .collect();
        let grid = spec.grid.as_ref().map(|g| {
            let dr = g
                .depth_range
                .or(spec.depth.as_ref().map(|d| d.range))
                .unwrap_or([-0.3, 0.3]);
            let cr = g
                .cable_range
                .or(spec.cable_length.as_ref().map(|d| d.range))
                .unwrap_or([-0.5, 0.5]);
            (factors(dr, g.depth_points), factors(cr, g.cable_points))
        });
        let monte_carlo = spec
            .monte_carlo
            .as_ref()
            .map(|m| (m.seed, monte_carlo::samples(m)));
        SweepShape {
            tolerance_pct: spec.tolerance_pct,
            sweeps,
            grid,
            monte_carlo,
        }
    }

    /// Work units per command: every sweep point, then the grid row by row ([cable][depth]),
    /// then the Monte Carlo samples.
    pub(crate) fn unit_count(&self) -> usize {
        self.sweep_unit_count()
            + self.grid.as_ref().map_or(0, |(d, c)| d.len() * c.len())
            + self.monte_carlo.as_ref().map_or(0, |m| m.1.len())
    }

    /// Work units of the 1-D sweeps alone: the first units of the layout, which frontier
    /// points evaluate.
    pub(crate) fn sweep_unit_count(&self) -> usize {
        self.sweeps.iter().map(|s| s.1.len()).sum()
    }

    /// The widths of one command's 1-D sweeps from the values of the first
    /// [`Self::sweep_unit_count`] units: (parameter, width, open), exactly as [`Self::assemble`]
    /// reads them.
    pub(crate) fn sweep_widths(&self, values: &[UnitValue]) -> Vec<(Parameter, f64, bool)> {
        assert_eq!(
            values.len(),
            self.sweep_unit_count(),
            "one value per sweep unit"
        );
        self.sweep_outs(values)
            .map(|(param, s)| (param, s.width, s.open))
            .collect()
    }

    /// Each 1-D sweep's report, in layout order, from the values of (at least) the first
    /// [`Self::sweep_unit_count`] units.
    fn sweep_outs<'a>(
        &'a self,
        values: &'a [UnitValue],
    ) -> impl Iterator<Item = (Parameter, SweepOut)> + 'a {
        let mut k = 0;
        self.sweeps.iter().map(move |(param, fs)| {
            let vals = &values[k..k + fs.len()];
            k += fs.len();
            let points: Vec<[f64; 2]> = fs.iter().zip(vals).map(|(f, v)| [*f, v.vib_pct]).collect();
            let step_reference_factors = fs
                .iter()
                .zip(vals)
                .filter(|(_, v)| v.step)
                .map(|(f, _)| *f)
                .collect();
            let (width, band, open) = band_width(&points, self.tolerance_pct);
            let s = SweepOut {
                points,
                width,
                band,
                open,
                step_reference_factors,
            };
            (*param, s)
        })
    }

    /// Builds the report of one command from the values of all its units.
    pub(crate) fn assemble(&self, values: &[UnitValue]) -> RobustnessOut {
        assert_eq!(values.len(), self.unit_count(), "one value per work unit");
        let mut out = RobustnessOut {
            tolerance_pct: self.tolerance_pct,
            depth: None,
            cable_length: None,
            frequency: None,
            hoist_end: None,
            grid: None,
            monte_carlo: None,
        };
        for (param, s) in self.sweep_outs(values) {
            let s = Some(s);
            match param {
                Parameter::Depth => out.depth = s,
                Parameter::CableLength => out.cable_length = s,
                Parameter::Frequency => out.frequency = s,
                Parameter::HoistEnd => out.hoist_end = s,
            }
        }
        let mut k = self.sweep_unit_count();
        if let Some((df, cf)) = &self.grid {
            let cell = |ic: usize, id: usize| values[k + ic * df.len() + id];
            let z = (0..cf.len())
                .map(|ic| (0..df.len()).map(|id| cell(ic, id).vib_pct).collect())
                .collect();
            let step_reference_cells = (0..cf.len())
                .flat_map(|ic| (0..df.len()).map(move |id| [ic, id]))
                .filter(|&[ic, id]| cell(ic, id).step)
                .collect();
            out.grid = Some(GridOut {
                depth_factors: df.clone(),
                cable_factors: cf.clone(),
                vib_pct: z,
                step_reference_cells,
            });
            k += df.len() * cf.len();
        }
        if let Some((seed, samples)) = &self.monte_carlo {
            let vals = &values[k..k + samples.len()];
            out.monte_carlo = Some(monte_carlo::summarize(*seed, self.tolerance_pct, vals));
        }
        out
    }
}

/// The perturbed plants of a problem's robustness block, in unit order: every sweep point and
/// grid cell built, each Monte Carlo sample as its TORB reference (its plant is rebuilt from
/// `base` in the unit that simulates it).
pub struct SweepPlan {
    /// The layout of the units.
    pub shape: SweepShape,
    points: Vec<SweepPoint>,
    /// Each Monte Carlo sample's TORB reference and whether it is simulated nonlinearly.
    samples: Vec<(Reference, bool)>,
    /// The simulation plant the samples perturb.
    base: Plant,
    opts: sim::SimOptions,
    amplitude: sim::Amplitude,
}

/// The units in parallel groups of up to `sim::LANES` (simulated side by side), smaller when
/// there are too few units to keep every thread busy (a grown band asks for two at a time).
fn lane_chunks(units: &[usize]) -> rayon::slice::Chunks<'_, usize> {
    let size = units
        .len()
        .div_ceil(rayon::current_num_threads().max(1))
        .clamp(1, sim::LANES);
    units.par_chunks(size)
}

/// `points` factors evenly spaced over `range`, with 0 (nominal) snapped exactly when it is on the grid.
///
/// ```
/// assert_eq!(psc::internals::robustness::factors([-0.2, 0.2], 5), vec![-0.2, -0.1, 0.0, 0.1, 0.2]);
/// ```
pub fn factors(range: [f64; 2], points: usize) -> Vec<f64> {
    (0..points)
        .map(|i| {
            let f = range[0] + (range[1] - range[0]) * i as f64 / (points - 1) as f64;
            if f.abs() < 1e-12 {
                0.0
            } else {
                (f * 1e12).round() / 1e12
            }
        })
        .collect()
}

/// One work unit's perturbed plant: what it is, where it comes from, how it is simulated.
pub(crate) struct UnitPlant {
    pub plant: Plant,
    pub nonlinear: bool,
    /// The problem field that makes it (`robustness.depth.range`, `robustness.grid`, …).
    pub field: String,
    /// Its perturbation in words, for messages.
    pub at: String,
}

impl SweepShape {
    /// Every work unit's perturbed plant of `base` (the simulation plant), in unit order, built
    /// one at a time as the iterator is advanced (a check that stops at the first bad plant
    /// holds one plant, not all of them): the one construction `SweepPlan` simulates and
    /// `bounds` checks.
    pub(crate) fn unit_plants<'a>(
        &'a self,
        base: &'a Plant,
    ) -> impl Iterator<Item = UnitPlant> + 'a {
        let sweeps = self.sweeps.iter().flat_map(move |(param, fs)| {
            fs.iter().map(move |&f| {
                let plant = perturbed(base, *param, f);
                UnitPlant {
                    nonlinear: *param != Parameter::Frequency && plant.has_nonlinear_model(),
                    plant,
                    field: format!("robustness.{}.range", param.name()),
                    at: format!("at factor {f}"),
                }
            })
        });
        let grid = self.grid.iter().flat_map(move |(df, cf)| {
            cf.iter().flat_map(move |&fc| {
                df.iter().map(move |&fd| {
                    let plant = perturbed(
                        &perturbed(base, Parameter::CableLength, fc),
                        Parameter::Depth,
                        fd,
                    );
                    UnitPlant {
                        nonlinear: plant.has_nonlinear_model(),
                        plant,
                        field: "robustness.grid".into(),
                        at: format!("at depth factor {fd}, cable factor {fc}"),
                    }
                })
            })
        });
        let samples = self
            .monte_carlo
            .iter()
            .flat_map(|m| 0..m.1.len())
            .map(move |i| self.sample_unit(base, i));
        sweeps.chain(grid).chain(samples)
    }

    /// The units before the Monte Carlo samples: every sweep point and grid cell.
    fn fixed_unit_count(&self) -> usize {
        self.sweep_unit_count() + self.grid.as_ref().map_or(0, |(d, c)| d.len() * c.len())
    }

    /// Monte Carlo sample `i`'s unit plant on `base` (the one construction of a sample's
    /// plant: the stiffness check, TORB's reference and every simulation build it here).
    fn sample_unit(&self, base: &Plant, i: usize) -> UnitPlant {
        crate::interrupt::check();
        let s = &self.monte_carlo.as_ref().expect("a Monte Carlo block").1[i];
        let plant = monte_carlo::sample_plant(base, s);
        let mut zeta = s
            .damping_ratio
            .map_or(String::new(), |z| format!(", damping ratio {z}"));
        if let Some(h) = s.hoist_end_factor {
            zeta.push_str(&format!(", hoist-end factor {h}"));
        }
        UnitPlant {
            nonlinear: plant.has_nonlinear_model(),
            plant,
            field: "robustness.monte_carlo".into(),
            at: format!(
                "at sample {i} (depth factor {}, cable factor {}{zeta})",
                s.depth_factor, s.cable_factor
            ),
        }
    }
}

/// A unit's plant with its state space, built for one simulation.
fn built(u: UnitPlant) -> (Plant, StateSpace, bool) {
    crate::interrupt::check();
    let ss = u.plant.linear().state_space();
    (u.plant, ss, u.nonlinear)
}

impl SweepPlan {
    /// Builds every sweep and grid plant and simulates TORB on it (in parallel); a Monte Carlo
    /// sample's plant is built for TORB's reference and again in each unit that simulates it,
    /// `sim::LANES` at a time per thread, so memory holds the sweep and grid plants and only
    /// the samples (not one plant per sample). Their stiffness was checked by `run::prepare`
    /// (`bounds`).
    pub fn new(setup: &Setup, spec: &RobustnessSpec) -> Result<SweepPlan, Error> {
        let shape = SweepShape::new(spec);
        let fixed = shape.fixed_unit_count();
        let jobs: Vec<UnitPlant> = shape.unit_plants(&setup.sim_plant).take(fixed).collect();
        let built_fixed: Vec<(Plant, StateSpace, bool)> = jobs.into_par_iter().map(built).collect();
        // TORB on every plant, the nonlinear ones `sim::LANES` at a time side by side.
        let all: Vec<usize> = (0..built_fixed.len()).collect();
        let torb = lane_chunks(&all)
            .map(|idx| {
                let pts: Vec<_> = idx
                    .iter()
                    .map(|&i| (&built_fixed[i].0, &built_fixed[i].1, built_fixed[i].2))
                    .collect();
                setup.references_on(&pts)
            })
            .collect::<Vec<_>>();
        let mut points = Vec::with_capacity(built_fixed.len());
        for ((plant, ss, nonlinear), reference) in
            built_fixed.into_iter().zip(torb.into_iter().flatten())
        {
            points.push(SweepPoint {
                plant,
                ss,
                nonlinear,
                reference: reference?,
            });
        }
        let count = shape.monte_carlo.as_ref().map_or(0, |m| m.1.len());
        let all: Vec<usize> = (0..count).collect();
        let torb = lane_chunks(&all)
            .map(|idx| {
                let units: Vec<_> = idx
                    .iter()
                    .map(|&k| built(shape.sample_unit(&setup.sim_plant, k)))
                    .collect();
                let pts: Vec<_> = units.iter().map(|(p, ss, nl)| (p, ss, *nl)).collect();
                let refs = setup.references_on(&pts);
                refs.into_iter()
                    .zip(&units)
                    .map(|(r, u)| r.map(|r| (r, u.2)))
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>();
        let samples = torb.into_iter().flatten().collect::<Result<Vec<_>, _>>()?;
        Ok(SweepPlan {
            shape,
            points,
            samples,
            base: setup.sim_plant.clone(),
            opts: setup.opts,
            amplitude: setup.amplitude,
        })
    }

    /// The value of the selected units (others: not computed, None). A Monte Carlo unit
    /// builds its sample's plant here and drops it with its lane group.
    pub(crate) fn unit_values(
        &self,
        cmd: &Command,
        select: &(dyn Fn(usize) -> bool + Sync),
    ) -> Result<Vec<Option<UnitValue>>, SimError> {
        let fixed = self.points.len();
        let total = fixed + self.samples.len();
        let selected: Vec<usize> = (0..total).filter(|&i| select(i)).collect();
        let values = lane_chunks(&selected)
            .map(|idx| {
                let owned: Vec<Option<(Plant, StateSpace, bool)>> = idx
                    .iter()
                    .map(|&i| {
                        (i >= fixed).then(|| built(self.shape.sample_unit(&self.base, i - fixed)))
                    })
                    .collect();
                let units: Vec<(&Plant, &StateSpace, bool, Reference)> = idx
                    .iter()
                    .zip(&owned)
                    .map(|(&i, o)| match o {
                        Some((plant, ss, nl)) => (plant, ss, *nl, self.samples[i - fixed].0),
                        None => {
                            let p = &self.points[i];
                            (&p.plant, &p.ss, p.nonlinear, p.reference)
                        }
                    })
                    .collect();
                let pts: Vec<_> = units.iter().map(|u| (u.0, u.1, u.2)).collect();
                sim::simulate_final_many(&pts, cmd, self.opts)
                    .into_iter()
                    .zip(&units)
                    .map(|(x, u)| {
                        x.map(|x| UnitValue {
                            vib_pct: u.3.pct(self.amplitude.measure(u.0, &x)),
                            step: u.3.kind == ReferenceKind::Step,
                        })
                    })
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>();
        let mut out = vec![None; total];
        for (&i, v) in selected.iter().zip(values.into_iter().flatten()) {
            out[i] = Some(v?);
        }
        Ok(out)
    }

    /// The band of sweep `sweep` for one command, exactly as [`band_width`] reads it off the
    /// full sweep (width, edges, open), but grown outward from the nominal point: each side
    /// stops at its first point above the tolerance, so a narrow band costs a few simulations.
    /// Each round simulates the next points of both open sides in parallel.
    pub fn band(&self, sweep: usize, cmd: &Command) -> Result<(f64, [f64; 2], bool), SimError> {
        let offset: usize = self.shape.sweeps[..sweep].iter().map(|s| s.1.len()).sum();
        let fs = &self.shape.sweeps[sweep].1;
        // Positions in ascending factor order, as `band_width` sorts them.
        let mut order: Vec<usize> = (0..fs.len()).collect();
        order.sort_by(|&a, &b| fs[a].total_cmp(&fs[b]));
        let Some(i0) =
            (0..order.len()).min_by(|&a, &b| fs[order[a]].abs().total_cmp(&fs[order[b]].abs()))
        else {
            return Ok(band_width(&[], self.shape.tolerance_pct));
        };
        let tol_in = self.shape.tolerance_pct * (1.0 + 1e-6);
        let per_side = rayon::current_num_threads().div_ceil(2).max(1);
        let mut points: Vec<[f64; 2]> = Vec::new();
        let mut eval = |positions: &[usize]| -> Result<Vec<f64>, SimError> {
            let units: Vec<usize> = positions.iter().map(|&p| offset + order[p]).collect();
            let values = self.unit_values(cmd, &|i| units.contains(&i))?;
            Ok(positions
                .iter()
                .zip(&units)
                .map(|(&p, &u)| {
                    let v = values[u].expect("selected unit").vib_pct;
                    points.push([fs[order[p]], v]);
                    v
                })
                .collect())
        };
        if eval(&[i0])?[0] <= tol_in {
            // The next position to simulate on each side, while that side is still inside.
            let (mut up, mut down) = (Some(i0 + 1), i0.checked_sub(1));
            loop {
                let ups: Vec<usize> = up.map_or(Vec::new(), |u| {
                    (u..(u + per_side).min(order.len())).collect()
                });
                let downs: Vec<usize> = down.map_or(Vec::new(), |d| {
                    (d.saturating_sub(per_side - 1)..=d).rev().collect()
                });
                if ups.is_empty() && downs.is_empty() {
                    break;
                }
                let values = eval(&[ups.as_slice(), downs.as_slice()].concat())?;
                let (vu, vd) = values.split_at(ups.len());
                up = (!ups.is_empty() && vu.iter().all(|v| *v <= tol_in))
                    .then(|| ups[ups.len() - 1] + 1);
                down = if !downs.is_empty() && vd.iter().all(|v| *v <= tol_in) {
                    downs[downs.len() - 1].checked_sub(1)
                } else {
                    None
                };
            }
        }
        Ok(band_width(&points, self.shape.tolerance_pct))
    }

    /// Every sweep of one command.
    pub fn evaluate(&self, cmd: &Command) -> Result<RobustnessOut, SimError> {
        let values = self.unit_values(cmd, &|_| true)?;
        Ok(self
            .shape
            .assemble(&values.into_iter().flatten().collect::<Vec<_>>()))
    }
}

/// Width of the contiguous band around factor 0 where Vib% ≤ tol; edges by linear interpolation.
/// Returns (width, [lo, hi], open) — open when the band reaches an end of the sweep. A point
/// counts as inside up to tol (1 + 1e-6): EI shapers sit exactly at their tolerance at the design
/// frequency, where integration noise (~1e-9) must not decide the band.
///
/// ```
/// // Vib% = 100 |f| on f = −0.2 … 0.2: the 5% band is |f| ≤ 0.05, width 0.1, inside the sweep.
/// let points: Vec<[f64; 2]> = psc::internals::robustness::factors([-0.2, 0.2], 9)
///     .into_iter().map(|f| [f, 100.0 * f.abs()]).collect();
/// let (width, [lo, hi], open) = psc::internals::robustness::band_width(&points, 5.0);
/// assert!((width - 0.1).abs() < 1e-12 && (lo + 0.05).abs() < 1e-12 && (hi - 0.05).abs() < 1e-12);
/// assert!(!open);
/// // With a 50% band it reaches both ends of the sweep: open, width ≥ 0.4.
/// assert_eq!(psc::internals::robustness::band_width(&points, 50.0), (0.4, [-0.2, 0.2], true));
/// ```
pub fn band_width(points: &[[f64; 2]], tol: f64) -> (f64, [f64; 2], bool) {
    let tol_in = tol * (1.0 + 1e-6);
    let mut pts = points.to_vec();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let Some(i0) = (0..pts.len()).min_by(|&a, &b| pts[a][0].abs().total_cmp(&pts[b][0].abs()))
    else {
        return (0.0, [0.0, 0.0], false);
    };
    if pts[i0][1] > tol_in {
        return (0.0, [0.0, 0.0], false);
    }
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] + (tol - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
    let mut open = false;
    let mut hi = pts[pts.len() - 1][0];
    match (i0 + 1..pts.len()).find(|&i| pts[i][1] > tol_in) {
        Some(i) => hi = cross(pts[i - 1], pts[i]),
        None => open = true,
    }
    let mut lo = pts[0][0];
    match (0..i0).rev().find(|&i| pts[i][1] > tol_in) {
        Some(i) => lo = cross(pts[i + 1], pts[i]),
        None => open = true,
    }
    (hi - lo, [lo, hi], open)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Monte Carlo plan keeps only the sweep plants (issue 24, item 8), and each sample's
    /// unit, whose plant is rebuilt when simulated, still gives TORB exactly 100 % of itself
    /// (or is on the step reference), the same as a plant built once and held.
    #[test]
    fn monte_carlo_units_hold_their_sample_not_its_plant() {
        let text = r#"{"name": "mc",
          "plant": {"kind": "suspended_tank",
                    "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
                    "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 2},
          "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
          "designs": [{"label": "smooth", "smoothness": "smooth", "tau": 1.6}],
          "robustness": {"depth": {"range": [-0.2, 0.2], "points": 3},
                         "monte_carlo": {"samples": 9, "seed": 3, "depth": {"normal": 0.1},
                                         "damping_ratio": {"uniform": [0.0, 0.02]}}}}"#;
        let problem = crate::problem::load_problem(text).unwrap();
        let setup = crate::run::prepare(&problem).unwrap();
        let plan = SweepPlan::new(&setup, problem.robustness.as_ref().unwrap()).unwrap();
        assert_eq!((plan.points.len(), plan.samples.len()), (3, 9));
        let values = plan.unit_values(&setup.torb_cmd, &|_| true).unwrap();
        assert_eq!(values.len(), 12);
        for v in values.iter().map(|v| v.unwrap()) {
            assert!(v.step || (v.vib_pct - 100.0).abs() < 1e-9, "{v:?}");
        }
        // Only the samples, in any selection: the same values as the full evaluation.
        let some = plan.unit_values(&setup.torb_cmd, &|i| i % 4 == 1).unwrap();
        for (i, v) in some.iter().enumerate() {
            assert_eq!(*v, (i % 4 == 1).then(|| values[i].unwrap()));
        }
    }

    #[test]
    fn band_width_interpolates_edges() {
        let pts = [[-0.2, 9.0], [-0.1, 3.0], [0.0, 0.0], [0.1, 4.0], [0.2, 6.0]];
        let (w, band, open) = band_width(&pts, 5.0);
        assert!((band[0] - (-0.1 - 2.0 / 6.0 * 0.1)).abs() < 1e-12);
        assert!((band[1] - 0.15).abs() < 1e-12);
        assert!((w - (band[1] - band[0])).abs() < 1e-15 && !open);
        let (w0, _, _) = band_width(&[[-0.1, 1.0], [0.0, 7.0], [0.1, 1.0]], 5.0);
        assert_eq!(w0, 0.0);
        let (_, _, open) = band_width(&[[-0.1, 1.0], [0.0, 0.0], [0.1, 1.0]], 5.0);
        assert!(open);
    }

    #[test]
    fn factors_snap_nominal() {
        let f = factors([-0.3, 0.3], 61);
        assert_eq!(f[30], 0.0);
        assert_eq!(f[0], -0.3);
        assert_eq!(f[60], 0.3);
    }
}
