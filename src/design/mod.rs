//! Design: exact rows, objectives, the convex program and the τ search.
//!
//! Every design is one convex program in the Legendre coefficients c of ü(s):
//! the exact PSC rows are equality rows (eliminated through a null-space basis), |ü| ≤ a_max
//! is enforced on an exchange grid until the exact maximum (roots of the jerk polynomial)
//! satisfies it (and, with `limits.max_jerk`, |u⃛| ≤ j_max the same way: its own exchange grid
//! and the exact maximum from the roots of the snap polynomial), and an [`Objective`] spends
//! the free coefficients.

pub mod ltv_rows;
pub mod objectives;
pub mod program;
pub mod rows;
mod tau_search;

use crate::command::basis;
use crate::plant::{Plant, StateSpace};
use crate::problem::{Limits, Smoothness};
use nalgebra::{DMatrix, DVector};
pub use objectives::{Objective, objective_from_spec};
pub use program::SolveOptions;
pub use tau_search::{
    TauSearch, feasible_runs, grid_intervals, search_tau, tau_grid, tau_upper,
};
use program::{Cone, Program, Solved, SolverReport};

/// Relative slack allowed on |ü| ≤ a_max in the final exact check.
pub const ACCEL_TOLERANCE: f64 = 1e-9;
/// The program enforces |ü(s_k)| ≤ a_max (1 − margin) so that solver tolerances never push
/// the final, exactly checked maximum over a_max.
const ACCEL_MARGIN: f64 = 1e-8;

/// Which stage of the manoeuvre a design context is for (issue 22 item 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stage {
    /// The acceleration stage [0, τ]. On a time-invariant plant the deceleration stage is −ü
    /// of the same coefficients, so this is the whole design.
    Acceleration,
    /// The deceleration stage [T − τ, T] of a hoist-aware design, flown as −ü_d with its own
    /// coefficients (one more than the acceleration stage's): its first moment is held to the
    /// acceleration stage's distance s_a (m), so that s_a + s_d = v_f τ and T = τ + d/v_f.
    Deceleration {
        /// s_a of the acceleration stage (m).
        accel_distance: f64,
    },
}

/// Everything an objective may need to add rows to the program.
#[derive(Clone, Copy)]
pub struct DesignContext<'a> {
    /// The design plant.
    pub plant: &'a Plant,
    /// Its state space.
    pub ss: &'a StateSpace,
    /// Acceleration-stage length τ (s).
    pub tau: f64,
    /// Highest Legendre degree m (m + 1 coefficients).
    pub degree: usize,
    /// Which boundary rows apply (Eq. 22, 23).
    pub smoothness: Smoothness,
    /// Distance, v_f and a_max.
    pub limits: &'a Limits,
    /// The stage designed: the acceleration stage, or a hoist-aware design's deceleration.
    pub stage: Stage,
}

impl DesignContext<'_> {
    /// T = 2τ + t_c = τ + d/v_f, as the command's pieces end (the hoist's period).
    pub fn manoeuvre_time(&self) -> f64 {
        let cruise = cruise_distance(self.tau, self.limits).unwrap_or(0.0);
        2.0 * self.tau + cruise / self.limits.max_velocity
    }

    /// Where the stage starts in the manoeuvre (s): 0, or T − τ for the deceleration.
    pub fn stage_start(&self) -> f64 {
        match self.stage {
            Stage::Acceleration => 0.0,
            Stage::Deceleration { .. } => self.manoeuvre_time() - self.tau,
        }
    }

    /// Whether the design plant hoists: the design is then made for l(t), stage by stage.
    pub fn hoist_aware(&self) -> bool {
        !self.plant.is_time_invariant()
    }

    /// The LTV model `plant` flies over this context's manoeuvre, where it hoists.
    pub fn hoisted(&self, plant: &Plant) -> Option<impl crate::plant::hoist::LtvModel + use<>> {
        plant.hoisted(self.manoeuvre_time())
    }

    /// The residual rows (2N × (m + 1)) of `plant` after `span` s from the stage's start, for
    /// ü = P̃_k(t'/span), t' the time in the stage, from rest: the exact Eq.-20 rows
    /// ([`rows::residual_rows`]) on a time-invariant plant, the adjoint rows of its LTV model
    /// over its own l(t) on a hoisting one ([`ltv_rows::stage_rows`]). The one route every
    /// objective's perturbed plants take, so each sees the hoist the design sees.
    pub fn stage_rows_of(&self, plant: &Plant, span: f64, m: usize) -> DMatrix<f64> {
        match self.hoisted(plant) {
            Some(h) => {
                let t0 = self.stage_start();
                ltv_rows::stage_rows(&h, t0, t0 + span, m)
            }
            None => rows::residual_rows(&plant.linear().state_space(), span, m),
        }
    }

    /// The exact rows of this stage: Eq. 20–23 on the design plant, with the hoist-aware
    /// rows of the LTV model where it hoists, and for a deceleration stage the distance row
    /// ∫₀¹ (1 − s) ü_d ds = s_a/τ² (s_a + s_d = v_f τ).
    pub fn exact_rows(&self) -> rows::ExactRows {
        let v_f = self.limits.max_velocity;
        if !self.hoist_aware() {
            return rows::exact_rows(self.ss, self.tau, self.smoothness, self.degree, v_f);
        }
        let residual = self.stage_rows_of(self.plant, self.tau, self.degree);
        let mut r = rows::exact_rows_from(residual, self.tau, self.smoothness, self.degree, v_f);
        if let Stage::Deceleration { accel_distance } = self.stage {
            let k = r.matrix.nrows();
            r.matrix = r.matrix.insert_row(k, 0.0);
            r.matrix
                .set_row(k, &nalgebra::RowDVector::from_vec(basis::distance_row(self.degree)));
            r.rhs = r.rhs.insert_row(k, accel_distance / (self.tau * self.tau));
        }
        r
    }
}

/// A solved design at one τ.
#[derive(Debug, Clone)]
pub struct DesignSolution {
    /// Acceleration-stage length τ (s).
    pub tau: f64,
    /// Legendre coefficients of ü(s) (m/s²), the full-precision solution.
    pub coefficients: Vec<f64>,
    /// Exact max |ü| over [0, τ] (m/s²).
    pub max_abs_acceleration: f64,
    /// Largest |E c − f| of the scaled equality rows.
    pub row_residual: f64,
    /// Residual state x(τ) = R(τ) c of the acceleration stage (design plant, from the rows).
    pub stage_residual: Vec<f64>,
    /// Distance covered while accelerating, s_a (m). The deceleration stage −ü covers
    /// v_f τ − s_a, so s_a + s_d = v_f τ whatever the coefficients.
    pub accel_distance: f64,
    /// Distance covered at v_f, s_c = d − v_f τ (m): the paper's d − 2 s_a (Eq. 24) only where
    /// s_a = v_f τ/2 (symmetric, undamped designs).
    pub cruise_distance: f64,
    /// Coefficients beyond those the exact rows fix (the objective's freedom).
    pub free_coefficients: usize,
    /// How |ü| ≤ a_max was assured.
    pub bound_assurance: String,
    /// The program's solver report (None for a square system).
    pub solver: Option<SolverReport>,
    /// The objective's own measure at the solution (None for a square system); of a
    /// hoist-aware design, the larger of its two stages'.
    pub objective_value: Option<f64>,
    /// A hoist-aware design's deceleration stage: its own coefficients c_d (flown as
    /// −Σ c_d,k P̃_k((t − T + τ)/τ)) and their numbers, `accel_distance` its own first moment
    /// τ² ∫(1 − s) ü_d ds (= s_a). None: the deceleration is −ü of `coefficients`.
    pub deceleration: Option<Box<DesignSolution>>,
}

impl DesignSolution {
    /// t_c = s_c / v_f.
    pub fn cruise_time(&self, v_f: f64) -> f64 {
        self.cruise_distance / v_f
    }
    /// T = 2τ + t_c = τ + d/v_f.
    pub fn manoeuvre_time(&self, v_f: f64) -> f64 {
        2.0 * self.tau + self.cruise_time(v_f)
    }
    /// The command: ü on [0, τ], the cruise, and −ü (or a hoist-aware design's own −ü_d) on
    /// [T − τ, T].
    pub fn command(&self, v_f: f64) -> crate::command::Command {
        let decel = self.deceleration.as_ref().map_or(&self.coefficients, |d| &d.coefficients);
        crate::command::Command::stages(&self.coefficients, decel, self.tau, self.cruise_time(v_f))
    }
    /// Exact max |u⃛| over both stages (m/s³) and where (s from the stage's start).
    pub fn max_abs_jerk(&self) -> (f64, f64) {
        let a = max_abs_jerk(&self.coefficients, self.tau);
        match &self.deceleration {
            Some(d) => {
                let b = max_abs_jerk(&d.coefficients, self.tau);
                if b.0 > a.0 { b } else { a }
            }
            None => a,
        }
    }
}

/// What a design at one τ gives: a solution, or why there is none.
#[derive(Debug, Clone)]
pub enum DesignOutcome {
    /// A solution that satisfies every row and |ü| ≤ a_max.
    Ok(DesignSolution),
    /// No design at this τ.
    Infeasible {
        /// Which constraint stops it.
        kind: InfeasibleKind,
        /// The explanation, with its numbers.
        reason: String,
        /// The solver's report where the program ran.
        solver: Option<SolverReport>,
    },
}

/// Why no design exists at a τ: the kind, typed (the `reason` beside it gives the numbers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InfeasibleKind {
    /// The exact rows (with an objective's equality rows) have no solution.
    Rows,
    /// The command the rows fix, or the best the program finds, exceeds a_max.
    MaxAcceleration,
    /// The command the rows fix, or the best the program finds, exceeds `limits.max_jerk`.
    MaxJerk,
    /// τ > d/v_f: the two stages alone cover v_f τ > d, no room for the cruise.
    Cruise,
    /// The convex program (rows, |ü| ≤ a_max, the objective's rows and cones) is infeasible.
    Program,
    /// The solver did not converge.
    Solver,
    /// The τ policy's own refusal: a width target not reached, no feasible τ on the grid.
    Policy,
}

impl InfeasibleKind {
    /// The name `tau_search.active_constraint` reports.
    pub fn name(self) -> &'static str {
        match self {
            InfeasibleKind::Rows => "rows",
            InfeasibleKind::MaxAcceleration => "max_acceleration",
            InfeasibleKind::MaxJerk => "max_jerk",
            InfeasibleKind::Cruise => "cruise",
            InfeasibleKind::Program => "program",
            InfeasibleKind::Solver => "solver",
            InfeasibleKind::Policy => "policy",
        }
    }
}

/// Solves one design at a fixed τ (with warm starts and polishing, [`SolveOptions::DEFAULT`]).
///
/// ```
/// use psc::internals::design::{DesignContext, DesignOutcome, objective_from_spec, solve_at};
/// use psc::internals::plant::Plant;
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
/// let problem = psc::internals::problem::load_problem(&text).unwrap();
/// let spec = &problem.designs[2]; // "smooth"
/// let plant = Plant::from_spec(&problem.plant);
/// let ss = plant.linear().state_space();
/// let ctx = DesignContext {
///     plant: &plant, ss: &ss, tau: 1.27,
///     degree: psc::internals::search::design_degree(&plant, spec),
///     smoothness: spec.smoothness, limits: &problem.limits,
///     stage: psc::internals::design::Stage::Acceleration,
/// };
/// let DesignOutcome::Ok(sol) = solve_at(&ctx, objective_from_spec(None).as_ref()) else { panic!() };
/// // The mean of ü over the stage is its Legendre c₀ = v_f/τ; Table 3's smooth T = 3.27 s.
/// assert!((sol.coefficients[0] - 0.3 / 1.27).abs() < 1e-12);
/// assert!((sol.manoeuvre_time(0.3) - 3.27).abs() < 1e-9);
/// assert!(sol.max_abs_acceleration <= 0.9);
/// ```
pub fn solve_at(ctx: &DesignContext, objective: &dyn Objective) -> DesignOutcome {
    solve_at_with(ctx, objective, &SolveOptions::DEFAULT)
}

/// Solves one design at a fixed τ, the program solved as `options` say. On a hoisting design
/// plant the two stages are designed in turn: the acceleration stage on l(t) over [0, τ], then
/// the deceleration stage on l(t) over [T − τ, T] with one more coefficient, spent on the
/// distance row that keeps s_a + s_d = v_f τ; the same objective spends each stage's freedom.
pub fn solve_at_with(
    ctx: &DesignContext,
    objective: &dyn Objective,
    options: &SolveOptions,
) -> DesignOutcome {
    let accel = solve_stage(ctx, objective, options);
    if !ctx.hoist_aware() || ctx.stage != Stage::Acceleration {
        return accel;
    }
    let mut sol = match accel {
        DesignOutcome::Ok(sol) => sol,
        DesignOutcome::Infeasible {
            kind,
            reason,
            solver,
        } => {
            return DesignOutcome::Infeasible {
                kind,
                reason: format!("acceleration stage [0, τ]: {reason}"),
                solver,
            };
        }
    };
    let decel_ctx = DesignContext {
        degree: ctx.degree + 1,
        stage: Stage::Deceleration {
            accel_distance: sol.accel_distance,
        },
        ..*ctx
    };
    match solve_stage(&decel_ctx, objective, options) {
        DesignOutcome::Ok(d) => {
            sol.max_abs_acceleration = sol.max_abs_acceleration.max(d.max_abs_acceleration);
            sol.row_residual = sol.row_residual.max(d.row_residual);
            sol.objective_value = match (sol.objective_value, d.objective_value) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
            sol.deceleration = Some(Box::new(d));
            DesignOutcome::Ok(sol)
        }
        DesignOutcome::Infeasible {
            kind,
            reason,
            solver,
        } => DesignOutcome::Infeasible {
            kind,
            reason: format!("deceleration stage [T − τ, T]: {reason}"),
            solver,
        },
    }
}

/// One stage's design at a fixed τ (the whole design on a time-invariant plant).
fn solve_stage(
    ctx: &DesignContext,
    objective: &dyn Objective,
    options: &SolveOptions,
) -> DesignOutcome {
    let Some(cruise) = cruise_distance(ctx.tau, ctx.limits) else {
        let lim = ctx.limits;
        return DesignOutcome::Infeasible {
            kind: InfeasibleKind::Cruise,
            reason: format!(
                "tau = {} s exceeds d/v_f = {} s: the acceleration and deceleration stages alone cover v_f·tau = {:.6} m, more than the distance d = {} m (no room for the cruise)",
                fmt_s(ctx.tau),
                fmt_s(tau_upper(lim)),
                lim.max_velocity * ctx.tau,
                lim.distance
            ),
            solver: None,
        };
    };
    let rows = ctx.exact_rows();
    let extra = with_objective_equalities(ctx, objective, &rows);
    let (e, f) = match &extra {
        Some((e, f)) => (e, f),
        None => (&rows.matrix, &rows.rhs),
    };
    let (cp, z) = match program::eliminate(e, f, 1e-9 * (1.0 + f.amax())) {
        Ok(v) => v,
        Err(reason) => {
            return DesignOutcome::Infeasible {
                kind: InfeasibleKind::Rows,
                reason: hinted(ctx, objective, reason),
                solver: None,
            };
        }
    };
    let (c, report, assurance) = if z.ncols() == 0 {
        // No free coefficient: the program's feasible set is the single point c_p, so the
        // direct solve is its exact solution; only the bound remains to be checked.
        (
            cp.as_slice().to_vec(),
            None,
            if ctx.limits.max_jerk.is_some() {
                "unique solution of the square system; exact max |ü| and max |u⃛| checked"
            } else {
                "unique solution of the square system; exact max |ü| checked"
            }
            .to_string(),
        )
    } else {
        match exchange(ctx, objective, &cp, &z, options) {
            Ok((c, report, assurance)) => (c, Some(report), assurance),
            Err((kind, reason, solver)) => {
                return DesignOutcome::Infeasible {
                    kind,
                    reason,
                    solver,
                };
            }
        }
    };
    let candidate = Candidate {
        c,
        report,
        assurance,
        free: z.ncols(),
        cruise,
    };
    checked_solution(ctx, objective, &rows, candidate)
}

/// The cruise s_c = d − v_f τ (m) for any design: the stages cover s_a and v_f τ − s_a. None
/// where it is negative (τ > d/v_f); 0 where it is negative only by rounding.
pub(crate) fn cruise_distance(tau: f64, limits: &Limits) -> Option<f64> {
    let cruise = limits.distance - limits.max_velocity * tau;
    if cruise >= 0.0 {
        Some(cruise)
    } else if cruise > -1e-12 * limits.distance {
        Some(0.0) // s_c = 0 up to rounding: the deceleration starts as the acceleration ends
    } else {
        None
    }
}

/// A command the program (or the square system) gives, before its final exact checks.
struct Candidate {
    c: Vec<f64>,
    report: Option<SolverReport>,
    assurance: String,
    free: usize,
    cruise: f64,
}

/// The exact rows with the objective's own equality rows appended, where it has any.
fn with_objective_equalities(
    ctx: &DesignContext,
    objective: &dyn Objective,
    rows: &rows::ExactRows,
) -> Option<(DMatrix<f64>, DVector<f64>)> {
    objective.extra_equalities(ctx).map(|(e2, f2)| {
        let f = &rows.rhs;
        (
            stack(&rows.matrix, &e2),
            DVector::from_iterator(f.len() + f2.len(), f.iter().chain(f2.iter()).copied()),
        )
    })
}

/// A reason for infeasibility with the objective's own hard rows named, where it has any.
fn hinted(ctx: &DesignContext, objective: &dyn Objective, reason: String) -> String {
    match objective.infeasible_hint(ctx) {
        Some(h) => format!("{reason}; {h}"),
        None => reason,
    }
}

/// The exchange's result: the coefficients, clarabel's last report and how |ü| ≤ a_max was
/// assured.
type Exchanged = (Vec<f64>, SolverReport, String);
/// Why a design is infeasible, with clarabel's report where it ran.
type Failure = (InfeasibleKind, String, Option<SolverReport>);

/// The exchange method on c = c_p + Z y: each round solves the program on the exchange grid,
/// then the lazy rows and the local maxima of |ü| it violates join, until none does (or 40
/// rounds). The coefficients, clarabel's report and how the bound was assured; why not (and
/// clarabel's report) where the program is infeasible or clarabel fails.
fn exchange(
    ctx: &DesignContext,
    objective: &dyn Objective,
    cp: &DVector<f64>,
    z: &DMatrix<f64>,
    options: &SolveOptions,
) -> Result<Exchanged, Failure> {
    let m = ctx.degree;
    let a_max = ctx.limits.max_acceleration;
    let bound = a_max * (1.0 - ACCEL_MARGIN);
    let mut grid = initial_grid(m);
    let mut prog = exchange_program(ctx, objective, cp, z, &grid, bound)
        .map_err(|reason| (InfeasibleKind::Program, reason, None))?;
    // |u⃛| = |dü/ds|/τ ≤ j_max: rows ±dü/ds(s_k) ≤ j_max τ (1 − margin) on a grid of its own.
    let jerk = ctx.limits.max_jerk.map(|j| {
        let j_tau = j * ctx.tau;
        let jerk_bound = j_tau * (1.0 - ACCEL_MARGIN);
        prog.push_block(
            Cone::Nonneg,
            &bound_rows(&grid, m, jerk_bound, slope_values),
        );
        (j_tau, jerk_bound)
    });
    let mut jerk_grid = if jerk.is_some() {
        grid.clone()
    } else {
        Vec::new()
    };
    let mut rounds = 0;
    let mut warm_rounds = 0;
    // The verified active set of the last round and clarabel's report (exact LP, QP and
    // norm-row solutions only).
    let mut warm: Option<(program::ActiveSet, SolverReport)> = None;
    loop {
        rounds += 1;
        let (solved, warmed) = solve_round(&prog, warm.take(), options);
        if warmed {
            warm_rounds += 1;
        }
        let (x, report, active) = match solved {
            Solved::Optimal { x, report, active } => (x, report, active),
            Solved::Infeasible { report } => {
                let reason = infeasible_program(ctx, objective, &report);
                return Err((InfeasibleKind::Program, reason, Some(report)));
            }
            Solved::Trouble { report } => {
                let reason = format!("solver did not converge: clarabel status {}", report.status);
                return Err((
                    InfeasibleKind::Solver,
                    hinted(ctx, objective, reason),
                    Some(report),
                ));
            }
        };
        let c = x[..=m].to_vec();
        // Lazy rows (cutting planes of the objective) the solution violates join; exact
        // (active-set) solutions are held to 1e-12, clarabel's to its 1e-8.
        let tol = if active.is_some() { 1e-12 } else { 1e-8 };
        let lazy_joined = prog.add_violated_lazy(&x, tol);
        let viol = new_exchange_points(&c, &grid, a_max, bound);
        let jerk_viol = match jerk {
            Some((j_tau, jerk_bound)) => new_exchange_points(
                &basis::derivative_coefficients(&c),
                &jerk_grid,
                j_tau,
                jerk_bound,
            ),
            None => Vec::new(),
        };
        if (viol.is_empty() && jerk_viol.is_empty() && lazy_joined == 0) || rounds >= 40 {
            let jerk_points = jerk.map(|_| jerk_grid.len());
            return Ok((
                c,
                report,
                assurance(grid.len(), jerk_points, rounds, warm_rounds),
            ));
        }
        prog.push_block(
            Cone::Nonneg,
            &bound_rows(&viol, m, bound, basis::values_into),
        );
        grid.extend(viol);
        if let Some((_, jerk_bound)) = jerk {
            prog.push_block(
                Cone::Nonneg,
                &bound_rows(&jerk_viol, m, jerk_bound, slope_values),
            );
            jerk_grid.extend(jerk_viol);
        }
        warm = active.filter(|_| options.warm_start).map(|a| (a, report));
    }
}

/// The first exchange grid: 2(m + 1) + 8 Chebyshev points on [0, 1].
fn initial_grid(m: usize) -> Vec<f64> {
    let npts = 2 * (m + 1) + 8;
    (0..npts)
        .map(|k| 0.5 * (1.0 - (std::f64::consts::PI * k as f64 / (npts - 1) as f64).cos()))
        .collect()
}

/// The first round's program, reduced to c = c_p + Z y: the objective's rows and cones (they
/// do not change between rounds, so they are built and reduced once) and |ü| ≤ `bound` on
/// `grid`. No distance row: the cruise d − v_f τ does not depend on the coefficients. The
/// objective's reason where it cannot build its rows.
fn exchange_program(
    ctx: &DesignContext,
    objective: &dyn Objective,
    cp: &DVector<f64>,
    z: &DMatrix<f64>,
    grid: &[f64],
    bound: f64,
) -> Result<program::Reduced, String> {
    let m = ctx.degree;
    let mut base = Program::new(m + 1);
    objective.build(ctx, &mut base)?;
    let mut prog = base.reduce(cp, z);
    prog.push_block(
        Cone::Nonneg,
        &bound_rows(grid, m, bound, basis::values_into),
    );
    Ok(prog)
}

/// One round's solve: by active-set steps from the last round's optimum where there is one
/// and they end exact, else by clarabel; and whether the warm start gave it.
fn solve_round(
    prog: &program::Reduced,
    warm: Option<(program::ActiveSet, SolverReport)>,
    options: &SolveOptions,
) -> (Solved, bool) {
    if let Some((active, report)) = warm
        && let Some(s) = prog.warm_solve(active, &report)
    {
        return (s, true);
    }
    (prog.solve(options), false)
}

/// The exchange points that join after a round with coefficients c. Every local maximum of
/// |ü| above the program's own bound that is not already an exchange point joins the grid
/// (so the optimum converges onto the true bound, not just below a_max (1 + tolerance));
/// near-active maxima (within 2% of the bound) join together with the violations: they are
/// the next round's likely violators. Each joins with two neighbours that pin the peak's
/// curvature, so the maximum cannot drift to an unconstrained point next round. Empty when
/// no maximum is violated.
fn new_exchange_points(c: &[f64], grid: &[f64], a_max: f64, bound: f64) -> Vec<f64> {
    let m = c.len() - 1;
    let fresh = |s: f64| grid.iter().all(|g| (g - s).abs() > 1e-9);
    let extrema = basis::local_extrema(c);
    let violated = extrema
        .iter()
        .any(|&(s, v)| v > a_max * (1.0 - 1e-9) && fresh(s));
    if !violated {
        return Vec::new();
    }
    let h = 0.25 / (m as f64 + 1.0).powi(2);
    extrema
        .iter()
        .filter(|&&(s, v)| v > 0.98 * bound && fresh(s))
        .flat_map(|&(s, _)| [s - h, s, s + h])
        .filter(|s| (0.0..=1.0).contains(s))
        .collect()
}

/// How the exchange assured |ü| ≤ a_max (and |u⃛| ≤ j_max on `jerk_points`, where bounded),
/// for the design's report.
fn assurance(
    points: usize,
    jerk_points: Option<usize>,
    rounds: usize,
    warm_rounds: usize,
) -> String {
    let warm_note = if warm_rounds > 0 {
        format!(", {warm_rounds} of them by active-set steps from the previous round's optimum")
    } else {
        String::new()
    };
    let jerk_note = jerk_points.map_or(String::new(), |n| {
        format!("; |u⃛| ≤ max_jerk on {n} exchange points, then the exact maximum from the roots of the snap polynomial")
    });
    format!(
        "|ü| ≤ a_max on {points} exchange points ({rounds} rounds{warm_note}), then the exact maximum from the roots of the jerk polynomial{jerk_note}"
    )
}

/// Why the exchange program is infeasible, naming its rows.
fn infeasible_program(
    ctx: &DesignContext,
    objective: &dyn Objective,
    report: &SolverReport,
) -> String {
    let lim = ctx.limits;
    let jerk = lim
        .max_jerk
        .map_or(String::new(), |j| format!(" and |u⃛| ≤ max_jerk = {j}"));
    hinted(
        ctx,
        objective,
        format!(
            "no command meets the exact rows with |ü| ≤ a_max = {}{jerk} at tau = {} s (clarabel: {})",
            lim.max_acceleration,
            fmt_s(ctx.tau),
            report.status
        ),
    )
}

/// The design of a candidate, once its exact max |ü| is within a_max: residuals, distances
/// and the objective's measure (for `free` > 0).
fn checked_solution(
    ctx: &DesignContext,
    objective: &dyn Objective,
    rows: &rows::ExactRows,
    candidate: Candidate,
) -> DesignOutcome {
    let Candidate {
        c,
        report,
        assurance,
        free,
        cruise,
    } = candidate;
    let m = ctx.degree;
    let lim = ctx.limits;
    let a_max = lim.max_acceleration;
    let (max_acc, s_at) = basis::max_abs(&c);
    let over_acc = || exceeds(("|ü|", "m/s²", "a_max"), (max_acc, s_at), a_max, ctx.tau);
    let over_jerk = || {
        let j_max = lim.max_jerk?;
        let peak = max_abs_jerk(&c, ctx.tau);
        exceeds(("|u⃛|", "m/s³", "limits.max_jerk"), peak, j_max, ctx.tau)
    };
    let over = over_acc()
        .map(|r| (InfeasibleKind::MaxAcceleration, r))
        .or_else(|| over_jerk().map(|r| (InfeasibleKind::MaxJerk, r)));
    if let Some((kind, reason)) = over {
        return DesignOutcome::Infeasible {
            kind,
            reason: hinted(ctx, objective, reason),
            solver: report,
        };
    }
    let cv = DVector::from_column_slice(&c);
    let row_residual = (&rows.matrix * &cv - &rows.rhs).amax();
    let stage = &rows.residual * &cv;
    let accel_distance = ctx.tau
        * ctx.tau
        * basis::distance_row(m)
            .iter()
            .zip(&c)
            .map(|(a, b)| a * b)
            .sum::<f64>();
    let objective_value = if free == 0 {
        None
    } else {
        Some(objective.measure(ctx, &c))
    };
    DesignOutcome::Ok(DesignSolution {
        tau: ctx.tau,
        coefficients: c,
        max_abs_acceleration: max_acc,
        row_residual,
        stage_residual: stage.as_slice().to_vec(),
        accel_distance,
        cruise_distance: cruise,
        free_coefficients: free,
        bound_assurance: assurance,
        solver: report,
        objective_value,
        deceleration: None,
    })
}

/// Exact max |u⃛| (m/s³) of a stage whose ü(s), s = t/τ, has Legendre coefficients `c`, and
/// where it peaks (s): u⃛ = (dü/ds)/τ, its max from the roots of d²ü/ds² (`basis::max_abs`).
/// The deceleration stage is −ü of the same shape, the cruise has none.
pub fn max_abs_jerk(c: &[f64], tau: f64) -> (f64, f64) {
    let d = basis::derivative_coefficients(c);
    if d.is_empty() {
        return (0.0, 0.0); // a constant ü
    }
    let (max, at) = basis::max_abs(&d);
    (max / tau, at)
}

/// d/ds P̃_j(s), j = 0..=m, into `out` (m + 1 entries): the rows of dü/ds.
fn slope_values(s: f64, out: &mut [f64]) {
    out.copy_from_slice(&basis::derivatives(s, out.len() - 1));
}

/// Why a peak (value, at s) exceeds its bound beyond the final check's slack, if it does:
/// "max |ü| = … m/s² at t = … s exceeds a_max = … m/s² at tau = … s"; `what` is the
/// quantity, its unit and the bound's name.
fn exceeds(what: (&str, &str, &str), peak: (f64, f64), bound: f64, tau: f64) -> Option<String> {
    let ((sym, unit, name), (max, s_at)) = (what, peak);
    (max.is_nan() || max > bound * (1.0 + ACCEL_TOLERANCE)).then(|| {
        format!(
            "max {sym} = {max:.6} {unit} at t = {:.4} s exceeds {name} = {bound} {unit} at tau = {} s",
            s_at * tau,
            fmt_s(tau)
        )
    })
}

/// The rows ±p(s_k) ≤ bound, two per exchange point s_k ∈ [0, 1], where `values` writes the
/// basis of p at s (ü: the Legendre values; dü/ds: their derivatives).
fn bound_rows(
    points: &[f64],
    m: usize,
    bound: f64,
    values: fn(f64, &mut [f64]),
) -> Vec<program::Row> {
    let mut out = Vec::with_capacity(2 * points.len());
    let mut v = vec![0.0; m + 1];
    for &s in points {
        values(s, &mut v);
        let plus: Vec<(usize, f64)> = v.iter().enumerate().map(|(j, &x)| (j, x)).collect();
        let minus: Vec<(usize, f64)> = plus.iter().map(|&(j, x)| (j, -x)).collect();
        out.push((plus, bound));
        out.push((minus, bound));
    }
    out
}

fn stack(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols());
    out.view_mut((0, 0), a.shape()).copy_from(a);
    out.view_mut((a.nrows(), 0), b.shape()).copy_from(b);
    out
}

/// τ formatted on the grid (no binary noise in messages).
pub(crate) fn fmt_s(t: f64) -> String {
    let r = format!("{t:.6}");
    let r = r.trim_end_matches('0');
    r.trim_end_matches('.').to_string()
}

