//! Objectives: what the free coefficients are spent on. Each adds variables, rows, cones and
//! quadratic terms to the same program; the exact rows and |ü| ≤ a_max are added by the caller.
//!
//! One file per objective ([`energy`], [`derivative`], [`fictitious`], [`peak_elevation`],
//! [`minimax`]). Each is a `Staged` objective: what it derives from the design context
//! (rows, targets, sample blocks) is prepared once and handed to building, measuring and the
//! infeasibility hint; `Shared` (what [`objective_from_spec`] returns) keeps the last
//! context's data, so `measure` after `build` recomputes nothing.
//!
//! Shared pieces: `eq25_weighted` (the paper's Eq.-25 weighting of a block of state rows),
//! [`Plant::with_factors`] (the plant rebuilt with relative depth / cable changes),
//! [`undamped_modes`] and [`mode_integrals`] (closed-form modal residuals and their frequency
//! derivatives, by Gauss–Legendre quadrature in the Legendre basis).

pub mod derivative;
pub mod energy;
pub mod fictitious;
pub mod minimax;
pub mod peak_elevation;

use super::DesignContext;
use super::program::Program;
use super::rows;
use crate::plant::PlantKey;
use crate::problem::{ObjectiveSpec, Smoothness};
use nalgebra::{DMatrix, DVector};
use std::sync::{Arc, Mutex};

pub use crate::design::rows::mode_integrals;
pub use crate::plant::{UndampedModes, perturbed_tank, undamped_modes};
pub use derivative::{Derivative, frequency_derivative_rows, parameter_derivative_rows};
pub use energy::Energy;
pub use fictitious::{Fictitious, modal_residual_rows};
pub use minimax::Minimax;
pub use peak_elevation::{PeakElevation, stage_outputs, stage_states};

/// A design objective over the free coefficients: the terms it adds to the convex program, and its own measure of a solution.
pub trait Objective: Sync {
    /// Name written into results, e.g. `"energy"`.
    fn name(&self) -> String;
    /// Adds the objective's terms to the program (variables 0..=m are the coefficients c).
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String>;
    /// Equality rows beyond the exact PSC rows (e.g. zero-derivative rows).
    fn extra_equalities(&self, _ctx: &DesignContext) -> Option<(DMatrix<f64>, DVector<f64>)> {
        None
    }
    /// The measure the objective minimises, evaluated on a coefficient vector (SI units).
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64;
    /// Appended to the reason when the program is infeasible: which of the objective's own
    /// rows or cones made it so (None: the objective adds no hard constraint).
    fn infeasible_hint(&self, _ctx: &DesignContext) -> Option<String> {
        None
    }
}

/// An objective in two stages: what it derives from the design context alone
/// ([`Staged::prepare`]: rows, targets, sample blocks; an error where the objective does not
/// apply to the plant), and what building, measuring and the hints do with it. Every staged
/// objective is an [`Objective`]; by itself it prepares afresh on each call, inside
/// [`Shared`] once per context.
pub(crate) trait Staged: Sync {
    type Data: Send + Sync;
    fn name(&self) -> String;
    fn prepare(&self, ctx: &DesignContext) -> Result<Self::Data, String>;
    /// [`Objective::build`] on prepared data.
    fn build_with(
        &self,
        ctx: &DesignContext,
        data: &Self::Data,
        prog: &mut Program,
    ) -> Result<(), String>;
    /// [`Objective::extra_equalities`] on prepared data.
    fn extra_equalities_with(
        &self,
        _ctx: &DesignContext,
        _data: &Self::Data,
    ) -> Option<(DMatrix<f64>, DVector<f64>)> {
        None
    }
    /// [`Objective::measure`] on prepared data.
    fn measure_with(&self, ctx: &DesignContext, data: &Self::Data, c: &[f64]) -> f64;
    /// [`Objective::infeasible_hint`]; `data` is None where preparing failed.
    fn infeasible_hint_with(
        &self,
        _ctx: &DesignContext,
        _data: Option<&Self::Data>,
    ) -> Option<String> {
        None
    }
    /// The prepared data of `ctx`: computed here, kept by [`Shared`].
    fn data(&self, ctx: &DesignContext) -> Prepared<Self::Data> {
        Arc::new(self.prepare(ctx))
    }
}

/// Prepared data, or why the objective does not apply (shared between the calls of a design).
pub(crate) type Prepared<D> = Arc<Result<D, String>>;

impl<T: Staged> Objective for T {
    fn name(&self) -> String {
        Staged::name(self)
    }
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String> {
        match self.data(ctx).as_ref() {
            Ok(d) => self.build_with(ctx, d, prog),
            Err(e) => Err(e.clone()),
        }
    }
    fn extra_equalities(&self, ctx: &DesignContext) -> Option<(DMatrix<f64>, DVector<f64>)> {
        self.extra_equalities_with(ctx, self.data(ctx).as_ref().as_ref().ok()?)
    }
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64 {
        match self.data(ctx).as_ref() {
            Ok(d) => self.measure_with(ctx, d, c),
            Err(_) => f64::NAN,
        }
    }
    fn infeasible_hint(&self, ctx: &DesignContext) -> Option<String> {
        self.infeasible_hint_with(ctx, self.data(ctx).as_ref().as_ref().ok())
    }
}

/// A staged objective that keeps the data of the last design context it saw: `build`,
/// `extra_equalities`, `measure` and the hint of one design (one τ) prepare once.
pub(crate) struct Shared<T: Staged> {
    pub objective: T,
    last: Mutex<Option<(ContextKey, Prepared<T::Data>)>>,
}

impl<T: Staged> Shared<T> {
    pub fn new(objective: T) -> Shared<T> {
        Shared {
            objective,
            last: Mutex::new(None),
        }
    }
}

impl<T: Staged> Staged for Shared<T> {
    type Data = T::Data;
    fn name(&self) -> String {
        self.objective.name()
    }
    fn prepare(&self, ctx: &DesignContext) -> Result<T::Data, String> {
        self.objective.prepare(ctx)
    }
    fn build_with(
        &self,
        ctx: &DesignContext,
        d: &T::Data,
        prog: &mut Program,
    ) -> Result<(), String> {
        self.objective.build_with(ctx, d, prog)
    }
    fn extra_equalities_with(
        &self,
        ctx: &DesignContext,
        d: &T::Data,
    ) -> Option<(DMatrix<f64>, DVector<f64>)> {
        self.objective.extra_equalities_with(ctx, d)
    }
    fn measure_with(&self, ctx: &DesignContext, d: &T::Data, c: &[f64]) -> f64 {
        self.objective.measure_with(ctx, d, c)
    }
    fn infeasible_hint_with(&self, ctx: &DesignContext, d: Option<&T::Data>) -> Option<String> {
        self.objective.infeasible_hint_with(ctx, d)
    }
    fn data(&self, ctx: &DesignContext) -> Prepared<T::Data> {
        let key = ContextKey::new(ctx);
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((k, d)) = last.as_ref()
            && *k == key
        {
            return d.clone();
        }
        let d = Arc::new(self.objective.prepare(ctx));
        *last = Some((key, d.clone()));
        d
    }
}

/// Everything of a design context that prepared data depends on, by value (so a context
/// that differs in any of it never meets stale data).
#[derive(PartialEq)]
struct ContextKey {
    plant: PlantKey,
    a: DMatrix<f64>,
    b: DVector<f64>,
    tau: u64,
    degree: usize,
    smoothness: Smoothness,
    limits: [u64; 3],
    /// The stage, and a deceleration stage's s_a (bits).
    stage: Option<u64>,
}

impl ContextKey {
    fn new(ctx: &DesignContext) -> ContextKey {
        let l = ctx.limits;
        ContextKey {
            plant: ctx.plant.key(),
            a: ctx.ss.a.clone(),
            b: ctx.ss.b.clone(),
            tau: ctx.tau.to_bits(),
            degree: ctx.degree,
            smoothness: ctx.smoothness,
            limits: [l.distance, l.max_velocity, l.max_acceleration].map(f64::to_bits),
            stage: match ctx.stage {
                crate::design::Stage::Acceleration => None,
                crate::design::Stage::Deceleration { accel_distance } => {
                    Some(accel_distance.to_bits())
                }
            },
        }
    }
}

// ---------------------------------------------------------------------------------------
// Shared helpers.

/// Eq. 25 weighting of a block of state rows B (2N × (m+1), state x = [Θ; Θ̇]): row i becomes
/// w_i·B_i and row N+i becomes (w_i/ω_n,i)·B_{N+i}, so that for the state x = B c the paper's
/// vibration amplitude is Σ_i ‖((Wx)_i, (Wx)_{N+i})‖₂ ([`eq25_amplitude`]).
pub(crate) fn eq25_weighted(block: &DMatrix<f64>, weights: &[f64], freqs: &[f64]) -> DMatrix<f64> {
    let n = weights.len();
    assert_eq!(block.nrows(), 2 * n, "state block has 2N rows");
    let mut out = block.clone();
    for i in 0..n {
        out.row_mut(i).scale_mut(weights[i]);
        out.row_mut(n + i).scale_mut(weights[i] / freqs[i]);
    }
    out
}

/// Σ_i ‖(v_i, v_{N+i})‖₂ of an Eq.-25-weighted state v (2N entries): Vib.Amp of Eq. 25.
pub(crate) fn eq25_amplitude(weighted: &[f64]) -> f64 {
    let n = weighted.len() / 2;
    (0..n).map(|i| weighted[i].hypot(weighted[n + i])).sum()
}

/// Stage residual state of TORB on `plant`: a_max held for v_f/a_max seconds from rest at the
/// stage's start (on a hoisting plant over its own l(t), [`DesignContext::stage_rows_of`]).
fn torb_stage_state(plant: &crate::plant::Plant, ctx: &DesignContext) -> DVector<f64> {
    let a = ctx.limits.max_acceleration;
    let t1 = ctx.limits.max_velocity / a;
    ctx.stage_rows_of(plant, t1, 0).column(0) * a
}

fn stack_rows(blocks: &[DMatrix<f64>], cols: usize) -> DMatrix<f64> {
    let total = blocks.iter().map(|b| b.nrows()).sum();
    let mut out = DMatrix::zeros(total, cols);
    let mut r = 0;
    for b in blocks {
        out.view_mut((r, 0), b.shape()).copy_from(b);
        r += b.nrows();
    }
    out
}

/// Adds xᵀ G x (G symmetric, over the coefficients) to the objective, scaled to unit max entry.
fn add_gram(prog: &mut Program, g: &DMatrix<f64>) {
    let amax = g.amax();
    if amax == 0.0 {
        return;
    }
    for i in 0..g.nrows() {
        for j in i..g.ncols() {
            let v = 2.0 * g[(i, j)] / amax;
            if v != 0.0 {
                prog.add_quadratic(i, j, v);
            }
        }
    }
}

fn sparse_row(row: impl Iterator<Item = f64>) -> Vec<(usize, f64)> {
    row.enumerate().filter(|(_, v)| *v != 0.0).collect()
}

fn dot(row: impl Iterator<Item = f64>, c: &[f64]) -> f64 {
    row.zip(c).map(|(a, b)| a * b).sum()
}

/// Coefficients beyond the minimal count of the exact rows.
fn free_coefficients(ctx: &DesignContext) -> usize {
    // A deceleration stage's extra coefficient is spent on its distance row.
    let distance_row = usize::from(matches!(ctx.stage, crate::design::Stage::Deceleration { .. }));
    (ctx.degree + 1).saturating_sub(
        rows::minimal_coefficients(ctx.plant.coordinates(), ctx.smoothness) + distance_row,
    )
}

/// What objective `kind` needs of a tank (`found`: the plant has it), or why not.
fn needs_tank<T>(found: Option<T>, kind: &str) -> Result<T, String> {
    found.ok_or_else(|| format!("objective `{kind}` needs a suspended_tank plant"))
}

/// The objective a design spec asks for; none means ∫ü² (only used when there are free degrees).
pub fn objective_from_spec(spec: Option<&ObjectiveSpec>) -> Box<dyn Objective> {
    match spec {
        None => Box::new(Shared::new(Energy { jerk: false })),
        Some(ObjectiveSpec::Energy { measure }) => Box::new(Shared::new(Energy {
            jerk: measure.as_deref() == Some("jerk"),
        })),
        Some(ObjectiveSpec::Derivative {
            parameters,
            as_rows,
        }) => Box::new(Shared::new(Derivative {
            parameters: parameters
                .clone()
                .unwrap_or_else(|| vec!["frequencies".to_string()]),
            as_rows: *as_rows,
        })),
        Some(ObjectiveSpec::Fictitious {
            delta,
            modes,
            v_tol,
        }) => Box::new(Shared::new(Fictitious {
            delta: *delta,
            modes: modes.clone(),
            v_tol: *v_tol,
        })),
        Some(ObjectiveSpec::PeakElevation { max_surface }) => {
            Box::new(Shared::new(PeakElevation {
                max_surface: *max_surface,
            }))
        }
        Some(ObjectiveSpec::Minimax {
            depth,
            cable_length,
            points,
        }) => Box::new(Shared::new(Minimax::new(*depth, *cable_length, *points))),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::{DesignContext, Objective, Program, Shared, Staged};
    use crate::plant::{ModalPlant, Plant, TankParams, TankPlant};
    use crate::problem::{Limits, Smoothness};
    use std::sync::atomic::{AtomicUsize, Ordering};

    pub(crate) fn modal_plant(freqs: &[f64], p: &[f64]) -> Plant {
        ModalPlant::new(freqs, None, Some(p)).into()
    }

    pub(crate) fn paper_tank(modes: usize) -> TankPlant {
        TankPlant::new(TankParams::paper(modes))
    }

    /// Counts its preparations; its data is τ.
    struct Counting(AtomicUsize);

    impl Staged for Counting {
        type Data = f64;
        fn name(&self) -> String {
            "counting".into()
        }
        fn prepare(&self, ctx: &DesignContext) -> Result<f64, String> {
            self.0.fetch_add(1, Ordering::Relaxed);
            Ok(ctx.tau)
        }
        fn build_with(&self, _: &DesignContext, _: &f64, _: &mut Program) -> Result<(), String> {
            Ok(())
        }
        fn measure_with(&self, _: &DesignContext, tau: &f64, _: &[f64]) -> f64 {
            *tau
        }
    }

    /// Shared prepares once per context (build, equalities, measure and hint of one design
    /// share it) and again when anything of the context changes; a bare staged objective
    /// prepares on every call.
    #[test]
    fn shared_prepares_once_per_context() {
        let plant = Plant::Tank(paper_tank(2));
        let ss = plant.linear().state_space();
        let limits = Limits {
            distance: 0.6,
            max_velocity: 0.3,
            max_acceleration: 0.9,
            max_jerk: None,
        };
        let ctx = |tau: f64| DesignContext {
            plant: &plant,
            ss: &ss,
            tau,
            degree: 12,
            smoothness: Smoothness::Smooth,
            limits: &limits,
            stage: crate::design::Stage::Acceleration,
        };
        let shared = Shared::new(Counting(AtomicUsize::new(0)));
        let obj: &dyn Objective = &shared;
        let run = |tau: f64| {
            let c = ctx(tau);
            obj.extra_equalities(&c);
            obj.build(&c, &mut Program::new(13)).unwrap();
            obj.infeasible_hint(&c);
            obj.measure(&c, &[])
        };
        assert_eq!(run(1.6), 1.6);
        assert_eq!(shared.objective.0.load(Ordering::Relaxed), 1);
        assert_eq!(run(1.7), 1.7);
        assert_eq!(run(1.7), 1.7);
        assert_eq!(shared.objective.0.load(Ordering::Relaxed), 2);
        let mut other = limits.clone();
        other.max_acceleration = 1.0;
        let c = DesignContext {
            limits: &other,
            ..ctx(1.7)
        };
        obj.measure(&c, &[]);
        assert_eq!(shared.objective.0.load(Ordering::Relaxed), 3);
        let bare = Counting(AtomicUsize::new(0));
        let c = ctx(1.6);
        Objective::measure(&bare, &c, &[]);
        Objective::measure(&bare, &c, &[]);
        assert_eq!(bare.0.load(Ordering::Relaxed), 2);
    }
}
