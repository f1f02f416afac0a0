//! Minimax objective: the worst Eq.-25 stage residual relative to TORB over a band of depths
//! and/or cable lengths, an SOCP with one norm row per sample of the band.

use super::{
    DesignContext, Program, Staged, dot, eq25_amplitude, eq25_weighted, needs_tank, sparse_row,
    torb_stage_state,
};
use crate::design::program::NormRow;
use crate::plant::{Factors, Parameter};
use nalgebra::DMatrix;

/// Minimise the worst Eq.-25 residual over a band of depths and/or cable lengths: relative
/// factors f ∈ linspace(−depth, depth, points) (likewise g for the cable; a points × points
/// grid when both are given), the tank rebuilt with h(1+f), l(1+g), its acceleration-stage
/// residual rows R_k. SOCP: minimise r subject to one norm row per sample k,
/// Σ_i ‖w_i (x_i, ẋ_i/ω_n,i)‖₂ / V_torb,k ≤ r (w_i, ω_n,i from the perturbed plant; clarabel
/// gets one second-order cone per coordinate), where V_torb,k is the Eq.-25 amplitude that
/// TORB's acceleration stage (a_max for v_f/a_max seconds) leaves on that plant. So r is the
/// worst stage Vib% of TORB over the band, /100; the measure is the same maximum.
///
/// Cost: S = points samples (points² with both parameters; validation caps points at 41, so
/// S ≤ 1681). Preparing builds one perturbed tank per sample (an N × N eigenproblem and its
/// closed-form residual rows) and keeps S blocks of 2N × (m+1) (4 MB at S = 1681, N = 6,
/// m + 1 = 25), which build and measure share. The SOCP has S norm rows of N cones: S·N
/// epigraph variables and S(3N + 1) cone rows, so the solver's work and memory grow with
/// S·N times the free coefficients when the conic form is assembled sparse.
pub struct Minimax {
    /// Relative depth range ±δ_h sampled (tanks).
    pub depth: Option<f64>,
    /// Relative cable-length range ±δ_l sampled (tanks).
    pub cable_length: Option<f64>,
    /// Samples per range.
    pub points: usize,
}

impl Minimax {
    /// The objective over the given ranges and samples per range.
    pub fn new(depth: Option<f64>, cable_length: Option<f64>, points: usize) -> Minimax {
        Minimax {
            depth,
            cable_length,
            points,
        }
    }

    /// The sampled (depth, cable) relative factors.
    pub fn factors(&self) -> Vec<(f64, f64)> {
        let lin = |half: Option<f64>| -> Vec<f64> {
            match half {
                None => vec![0.0],
                Some(hw) => {
                    let p = self.points.max(2);
                    (0..p)
                        .map(|k| -hw + 2.0 * hw * k as f64 / (p - 1) as f64)
                        .collect()
                }
            }
        };
        let (d, l) = (lin(self.depth), lin(self.cable_length));
        d.iter()
            .flat_map(|&f| l.iter().map(move |&g| (f, g)))
            .collect()
    }

    /// Eq.-25-weighted residual rows of each sample divided by its V_torb (2N × (m+1) each).
    pub(crate) fn sample_rows(&self, ctx: &DesignContext) -> Result<Vec<DMatrix<f64>>, String> {
        let plant = ctx.plant;
        if self.depth.is_some() {
            needs_tank(
                plant.has_parameter(Parameter::Depth).then_some(()),
                "minimax",
            )?;
        }
        if self.cable_length.is_some() && !plant.has_parameter(Parameter::CableLength) {
            return Err("objective `minimax` over `cable_length` needs a plant with a cable (suspended_tank or pendulum)".into());
        }
        Ok(self
            .factors()
            .into_iter()
            .map(|(f, g)| {
                let plant = plant.with_factors(Factors {
                    depth: f,
                    cable_length: g,
                    ..Factors::default()
                });
                let (w, om) = (plant.vib_weights(), plant.vib_frequencies());
                let wr = eq25_weighted(&ctx.stage_rows_of(&plant, ctx.tau, ctx.degree), &w, &om);
                let torb = eq25_weighted(
                    &DMatrix::from_column_slice(
                        2 * w.len(),
                        1,
                        torb_stage_state(&plant, ctx).as_slice(),
                    ),
                    &w,
                    &om,
                );
                wr / eq25_amplitude(torb.as_slice())
            })
            .collect())
    }
}

impl Staged for Minimax {
    /// The sample rows ([`Minimax::sample_rows`]).
    type Data = Vec<DMatrix<f64>>;
    fn name(&self) -> String {
        let mut band = Vec::new();
        if let Some(d) = self.depth {
            band.push(format!("depth +/-{}%", 100.0 * d));
        }
        if let Some(l) = self.cable_length {
            band.push(format!("cable length +/-{}%", 100.0 * l));
        }
        format!(
            "minimax (worst Eq.-25 stage residual relative to TORB over {}, {} points per parameter)",
            band.join(" x "),
            self.points
        )
    }
    fn prepare(&self, ctx: &DesignContext) -> Result<Vec<DMatrix<f64>>, String> {
        self.sample_rows(ctx)
    }
    fn build_with(
        &self,
        _ctx: &DesignContext,
        samples: &Vec<DMatrix<f64>>,
        prog: &mut Program,
    ) -> Result<(), String> {
        let r = prog.add_variable();
        prog.add_linear(r, 1.0);
        for s in samples {
            let n = s.nrows() / 2;
            prog.add_norm_row(NormRow {
                norms: (0..n)
                    .map(|i| {
                        vec![
                            (sparse_row(s.row(i).iter().copied()), 0.0),
                            (sparse_row(s.row(n + i).iter().copied()), 0.0),
                        ]
                    })
                    .collect(),
                linear: vec![(r, -1.0)],
                rhs: 0.0,
            });
        }
        Ok(())
    }
    fn measure_with(&self, _ctx: &DesignContext, samples: &Vec<DMatrix<f64>>, c: &[f64]) -> f64 {
        samples
            .iter()
            .map(|s| {
                let v: Vec<f64> = (0..s.nrows())
                    .map(|i| dot(s.row(i).iter().copied(), c))
                    .collect();
                eq25_amplitude(&v)
            })
            .fold(0.0, f64::max)
    }
}
