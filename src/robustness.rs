//! Robustness: Vib% of TORB (Eq. 25 at the end of the manoeuvre) of a command designed on the
//! nominal plant, applied to perturbed plants — liquid depth and cable length (nonlinear Eq. 18,
//! as in Figure 11), all natural frequencies scaled together (linear model), and a 2-D
//! depth × cable grid — and the insensitivity width of each sweep.

use crate::command::Command;
use crate::plant::{LinearModel, Plant, StateSpace, TankPlant};
use crate::problem::{RobustnessSpec, SweepSpec};
use crate::run::Setup;
use crate::sim;
use rayon::prelude::*;
use serde::Serialize;

/// Which physical quantity a sweep perturbs: the value is nominal × (1 + factor).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    Depth,
    CableLength,
    /// Every natural frequency: K → (1+f)² K, C → (1+f) C (same mode shapes and damping ratios).
    Frequency,
}

impl Parameter {
    pub fn name(self) -> &'static str {
        match self {
            Parameter::Depth => "depth",
            Parameter::CableLength => "cable_length",
            Parameter::Frequency => "frequency",
        }
    }
}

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
}

#[derive(Debug, Clone, Serialize)]
pub struct GridOut {
    pub depth_factors: Vec<f64>,
    pub cable_factors: Vec<f64>,
    /// Vib% of TORB, indexed [cable][depth].
    pub vib_pct: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RobustnessOut {
    pub tolerance_pct: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<SweepOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cable_length: Option<SweepOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frequency: Option<SweepOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridOut>,
}

/// One perturbed plant and TORB's residual on it (shared by every command of a problem).
pub struct SweepPoint {
    pub factor: f64,
    pub plant: Plant,
    pub ss: StateSpace,
    pub nonlinear: bool,
    /// TORB's Vib.Amp on this plant; None where it vanishes (ratio undefined).
    pub torb_vib: Option<f64>,
}

/// The factors of a robustness block, derived from the problem alone (no simulation): the
/// layout of the work units that `evaluate`, sharded batches and `psc merge` share.
#[derive(Debug, Clone)]
pub struct SweepShape {
    pub tolerance_pct: f64,
    pub sweeps: Vec<(Parameter, Vec<f64>)>,
    /// (depth factors, cable factors).
    pub grid: Option<(Vec<f64>, Vec<f64>)>,
}

impl SweepShape {
    pub fn new(spec: &RobustnessSpec) -> SweepShape {
        let list: [(Parameter, &Option<SweepSpec>); 3] = [
            (Parameter::Depth, &spec.depth),
            (Parameter::CableLength, &spec.cable_length),
            (Parameter::Frequency, &spec.frequency),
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
        SweepShape {
            tolerance_pct: spec.tolerance_pct,
            sweeps,
            grid,
        }
    }

    /// Work units per command: every sweep point, then the grid row by row ([cable][depth]).
    pub fn unit_count(&self) -> usize {
        self.sweeps.iter().map(|s| s.1.len()).sum::<usize>()
            + self.grid.as_ref().map_or(0, |(d, c)| d.len() * c.len())
    }

    /// Builds the report of one command from the values of all its units (None: TORB's
    /// residual vanishes there, the point is left out; a grid cell then reads 0).
    pub fn assemble(&self, values: &[Option<f64>]) -> RobustnessOut {
        assert_eq!(values.len(), self.unit_count(), "one value per work unit");
        let mut out = RobustnessOut {
            tolerance_pct: self.tolerance_pct,
            depth: None,
            cable_length: None,
            frequency: None,
            grid: None,
        };
        let mut k = 0;
        for (param, fs) in &self.sweeps {
            let points: Vec<[f64; 2]> = fs
                .iter()
                .zip(&values[k..k + fs.len()])
                .filter_map(|(f, v)| v.map(|v| [*f, v]))
                .collect();
            k += fs.len();
            let (width, band, open) = band_width(&points, self.tolerance_pct);
            let s = Some(SweepOut {
                points,
                width,
                band,
                open,
            });
            match param {
                Parameter::Depth => out.depth = s,
                Parameter::CableLength => out.cable_length = s,
                Parameter::Frequency => out.frequency = s,
            }
        }
        if let Some((df, cf)) = &self.grid {
            let z = (0..cf.len())
                .map(|ic| {
                    (0..df.len())
                        .map(|id| values[k + ic * df.len() + id].unwrap_or(0.0))
                        .collect()
                })
                .collect();
            out.grid = Some(GridOut {
                depth_factors: df.clone(),
                cable_factors: cf.clone(),
                vib_pct: z,
            });
        }
        out
    }
}

/// All perturbed plants of a problem's robustness block, in unit order.
pub struct SweepPlan {
    pub shape: SweepShape,
    points: Vec<SweepPoint>,
}

/// `points` factors evenly spaced over `range`, with 0 (nominal) snapped exactly when it is on the grid.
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

/// The simulation plant with one parameter perturbed.
pub fn perturbed(base: &Plant, param: Parameter, factor: f64) -> Plant {
    match (param, base) {
        (Parameter::Depth, Plant::Tank(t)) => {
            let mut p = t.params.clone();
            p.depth *= 1.0 + factor;
            Plant::Tank(TankPlant::new(p))
        }
        (Parameter::CableLength, Plant::Tank(t)) => {
            let mut p = t.params.clone();
            p.cable_length *= 1.0 + factor;
            Plant::Tank(TankPlant::new(p))
        }
        (
            Parameter::Frequency,
            Plant::Modal {
                frequencies,
                linear,
            },
        ) => {
            let s = 1.0 + factor;
            Plant::Modal {
                frequencies: frequencies.iter().map(|w| w * s).collect(),
                linear: scaled(linear, s),
            }
        }
        (Parameter::Frequency, other) => Plant::Matrices(scaled(other.linear(), 1.0 + factor)),
        (_, other) => other.clone(),
    }
}

fn scaled(l: &LinearModel, s: f64) -> LinearModel {
    LinearModel {
        m: l.m.clone(),
        c: &l.c * s,
        k: &l.k * (s * s),
        b: l.b.clone(),
    }
}

impl SweepPlan {
    /// Builds every perturbed plant and simulates TORB on it (in parallel).
    pub fn new(setup: &Setup, spec: &RobustnessSpec) -> SweepPlan {
        let shape = SweepShape::new(spec);
        let base = &setup.sim_plant;
        let mut jobs: Vec<(Plant, f64, bool)> = Vec::with_capacity(shape.unit_count());
        for (param, fs) in &shape.sweeps {
            for &f in fs {
                let p = perturbed(base, *param, f);
                let nonlinear = *param != Parameter::Frequency && p.has_nonlinear_model();
                jobs.push((p, f, nonlinear));
            }
        }
        if let Some((df, cf)) = &shape.grid {
            for &fc in cf {
                for &fd in df {
                    let p = perturbed(
                        &perturbed(base, Parameter::CableLength, fc),
                        Parameter::Depth,
                        fd,
                    );
                    let nonlinear = p.has_nonlinear_model();
                    jobs.push((p, fd, nonlinear));
                }
            }
        }
        let points = jobs
            .into_par_iter()
            .map(|(plant, factor, nonlinear)| {
                let ss = plant.linear().state_space();
                let torb = sim::simulate(&plant, &ss, &setup.torb_cmd, nonlinear, setup.opts);
                let torb_vib = defined(sim::vib_amp(&plant, &torb.final_state), setup);
                SweepPoint {
                    factor,
                    plant,
                    ss,
                    nonlinear,
                    torb_vib,
                }
            })
            .collect();
        SweepPlan { shape, points }
    }

    /// Vib% of TORB of the command at the selected units (others: not computed, None).
    pub fn unit_values(
        &self,
        cmd: &Command,
        opts: sim::SimOptions,
        select: &(dyn Fn(usize) -> bool + Sync),
    ) -> Vec<Option<f64>> {
        (0..self.points.len())
            .into_par_iter()
            .map(|i| {
                if !select(i) {
                    return None;
                }
                let p = &self.points[i];
                let t = p.torb_vib?;
                let traj = sim::simulate(&p.plant, &p.ss, cmd, p.nonlinear, opts);
                Some(100.0 * sim::vib_amp(&p.plant, &traj.final_state) / t)
            })
            .collect()
    }

    /// Every sweep of one command.
    pub fn evaluate(&self, cmd: &Command, opts: sim::SimOptions) -> RobustnessOut {
        self.shape.assemble(&self.unit_values(cmd, opts, &|_| true))
    }
}

/// TORB's residual vanishes on a single undamped mode where ω t_1 or ω (t_1 + t_c) is a
/// multiple of 2π: there Vib% of TORB is 0/0. Such points (TORB's Vib.Amp below 1e-7 of its
/// nominal value) are left out of a sweep rather than reported as a spike.
fn defined(torb_vib: f64, setup: &Setup) -> Option<f64> {
    (torb_vib > 1e-7 * setup.torb_vib_sim).then_some(torb_vib)
}

/// Width of the contiguous band around factor 0 where Vib% ≤ tol; edges by linear interpolation.
/// Returns (width, [lo, hi], open) — open when the band reaches an end of the sweep. A point
/// counts as inside up to tol (1 + 1e-6): EI shapers sit exactly at their tolerance at the design
/// frequency, where integration noise (~1e-9) must not decide the band.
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
