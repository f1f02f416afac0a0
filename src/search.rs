//! The τ policy of a design: a fixed τ, the smallest feasible τ on the grid (`"min"`), the
//! smallest feasible τ to 1e-9 s (`"exact_min"`: the grid's bracket refined by bisection on
//! feasibility), the feasible range (`scan`), and the shortest τ whose robustness band reaches
//! `width_target`.

use crate::design::{
    self, DesignContext, DesignOutcome, InfeasibleKind, objective_from_spec, rows,
};
use crate::error::{Error, InputError};
use crate::plant::Plant;
use crate::problem::{
    DEFAULT_TAU_GRID, DesignSpec, Limits, MAX_DESIGN_WORK, ObjectiveSpec, Problem, TauKeyword,
    TauSpec,
};
use crate::reference::{Parameter, Setup};
use crate::result::TauSearchOut;
use crate::robustness::SweepPlan;
use crate::sim::SimError;

/// The polynomial degree m of a design (m + 1 coefficients).
pub fn design_degree(plant: &Plant, spec: &DesignSpec) -> usize {
    rows::minimal_coefficients(plant.coordinates(), spec.smoothness) + spec.extra_degrees - 1
}

/// What the τ policy saw beside its outcome.
#[derive(Debug, Clone, Default)]
pub struct SearchReport {
    /// For an infeasible fixed τ: the smallest feasible τ on the grid.
    pub smallest_feasible_tau: Option<f64>,
    /// What the τ search saw (with `scan`, or a keyword τ).
    pub tau_search: Option<TauSearchOut>,
}

/// A design spec solved by its τ policy: the outcome and what the search saw.
#[derive(Debug, Clone)]
pub struct SpecSolve {
    /// The design at the chosen τ, or why there is none.
    pub outcome: DesignOutcome,
    /// What the τ policy saw.
    pub search: SearchReport,
}

/// Solves a design spec on the setup's plant: fixed τ or the τ search. Fails only where a
/// simulation of the `width_target` sweep fails.
///
/// ```
/// use psc::internals::design::DesignOutcome;
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
/// let problem = psc::internals::problem::load_problem(&text).unwrap();
/// let setup = psc::internals::run::prepare(&problem).unwrap();
/// // "unsmooth", τ = "min": Table 3's smallest manoeuvre time on the 0.01 s grid is 3.32 s.
/// let solved = psc::internals::search::solve_spec(&setup, &problem.designs[0]).unwrap();
/// let DesignOutcome::Ok(sol) = solved.outcome else { panic!() };
/// assert!((sol.manoeuvre_time(problem.limits.max_velocity) - 3.32).abs() < 1e-9);
/// ```
pub fn solve_spec(setup: &Setup, spec: &DesignSpec) -> Result<SpecSolve, Error> {
    match spec.tau {
        TauSpec::Seconds(tau) => Ok(solve_fixed_tau(setup, spec, tau)),
        TauSpec::Keyword(keyword) => solve_keyword(setup, spec, keyword),
    }
}

/// A fixed τ; an infeasible one searches the grid for the smallest feasible τ (where that
/// fits the work cap), and `scan` searches it anyway.
fn solve_fixed_tau(setup: &Setup, spec: &DesignSpec, tau: f64) -> SpecSolve {
    let objective = objective_from_spec(spec.objective.as_ref());
    let limits = &setup.problem.limits;
    let solve = |tau: f64| solve_with(setup, spec, objective.as_ref(), tau);
    let grid = spec.tau_grid.unwrap_or(DEFAULT_TAU_GRID);
    let mut outcome = solve(tau);
    let infeasible = matches!(outcome, DesignOutcome::Infeasible { .. });
    // With `scan` the whole grid is searched anyway (and counted in the work cap);
    // otherwise only an infeasible τ pays for a search, to report the smallest
    // feasible one, and only when that search's worst case fits the cap.
    let fallback = grid_candidates(limits, grid) as f64 * setup_solve_cost(setup, spec);
    let affordable = spec.scan || fallback <= MAX_DESIGN_WORK;
    if infeasible
        && !affordable
        && let DesignOutcome::Infeasible { reason, .. } = &mut outcome
    {
        reason.push_str(&format!(
            " (the search for the smallest feasible τ was skipped: its {} grid candidates would cost {} solve units, above the cap of {MAX_DESIGN_WORK:e}; set a coarser tau_grid)",
            grid_candidates(limits, grid),
            crate::error::message_number(fallback)
        ));
    }
    let search = (spec.scan || (infeasible && affordable))
        .then(|| design::search_tau(grid, limits, spec.scan, solve));
    let smallest_feasible_tau = if infeasible {
        search.as_ref().and_then(|s| s.best.as_ref().map(|b| b.tau))
    } else {
        None
    };
    let tau_search = search.filter(|_| spec.scan).map(|s| scan_info(grid, &s));
    SpecSolve {
        outcome,
        search: SearchReport {
            smallest_feasible_tau,
            tau_search,
        },
    }
}

/// The judge of `width_target` along a τ search: a feasible design whose band misses the
/// target counts as infeasible for the search, with the width it reached as the reason. It
/// keeps the widest band seen and the first simulation failure (after which it evaluates
/// nothing more).
struct WidthTarget {
    plan: SweepPlan,
    param: Parameter,
    target: f64,
    /// The widest band seen and its τ (None: no feasible τ was evaluated).
    widest: Option<(f64, f64)>,
    failure: Option<SimError>,
}

impl WidthTarget {
    fn policy(reason: impl Into<String>) -> DesignOutcome {
        DesignOutcome::Infeasible {
            kind: InfeasibleKind::Policy,
            reason: reason.into(),
            solver: None,
        }
    }

    /// The search's view of the design at `tau`.
    fn judge(&mut self, tau: f64, outcome: DesignOutcome, v_f: f64) -> DesignOutcome {
        let sol = match outcome {
            DesignOutcome::Ok(_) if self.failure.is_some() => {
                return Self::policy("not evaluated (an earlier simulation failed)");
            }
            DesignOutcome::Ok(sol) => sol,
            other => return other,
        };
        let cmd = sol.command(v_f);
        // Only the band: grown from nominal, stopped at its edges.
        let w = match self.plan.band(0, &cmd) {
            Ok((w, _, _)) => w,
            Err(e) => {
                self.failure = Some(e);
                return Self::policy("simulation failed");
            }
        };
        if self.widest.is_none_or(|(best, _)| w > best) {
            self.widest = Some((w, tau));
        }
        if w >= self.target {
            DesignOutcome::Ok(sol)
        } else {
            Self::policy(format!(
                "the {}% {} band is {w:.4} wide at tau = {} s, short of width_target = {}",
                self.plan.shape.tolerance_pct,
                self.param.name(),
                design::fmt_s(tau),
                self.target
            ))
        }
    }

    /// Feasible designs that all miss the target: that is the whole reason.
    fn short_of_target(&self, limits: &Limits) -> Option<String> {
        self.widest.map(|(w, t)| {
            format!(
                "no tau up to {} s reaches width_target = {}; the widest {}% {} band is {w:.3} at tau = {} s",
                design::fmt_s(design::tau_upper(limits)),
                self.target,
                self.plan.shape.tolerance_pct,
                self.param.name(),
                design::fmt_s(t)
            )
        })
    }
}

/// `"min"` or `"exact_min"`: the grid search (judged by `width_target` where given), refined
/// by bisection for `"exact_min"`.
fn solve_keyword(
    setup: &Setup,
    spec: &DesignSpec,
    keyword: TauKeyword,
) -> Result<SpecSolve, Error> {
    let objective = objective_from_spec(spec.objective.as_ref());
    let limits = &setup.problem.limits;
    let solve = |tau: f64| solve_with(setup, spec, objective.as_ref(), tau);
    let grid = spec.tau_grid.unwrap_or(DEFAULT_TAU_GRID);
    let (mut search, short_of_target) = match spec.width_target {
        None => (design::search_tau(grid, limits, spec.scan, solve), None),
        Some(target) => {
            // The shortest τ whose 5% band (depth for tanks, frequency otherwise) is at
            // least `target` wide.
            let (plan, param) = width_plan(setup)?;
            let mut judge = WidthTarget {
                plan,
                param,
                target,
                widest: None,
                failure: None,
            };
            let v_f = limits.max_velocity;
            let out = design::search_tau(grid, limits, spec.scan, |tau| {
                judge.judge(tau, solve(tau), v_f)
            });
            if let Some(e) = judge.failure {
                return Err(e.into());
            }
            let short = judge.short_of_target(limits).filter(|_| out.best.is_none());
            (out, short)
        }
    };
    let exact = match (keyword, search.best.take()) {
        (TauKeyword::ExactMin, Some(first)) => {
            let e = exact_boundary(&search, first, limits, solve);
            search.best = Some(e.solution);
            Some((e.bracket, e.active_constraint, e.bisections))
        }
        (_, best) => {
            search.best = best;
            None
        }
    };
    let mut info = if spec.scan {
        scan_info(grid, &search)
    } else {
        TauSearchOut {
            grid,
            candidates: search.candidates,
            feasible_taus: None,
            feasible_intervals: None,
            feasible_times: None,
            bracket: None,
            active_constraint: None,
            bisections: None,
        }
    };
    if let Some((bracket, active, steps)) = exact {
        info.bracket = Some(bracket);
        info.active_constraint = Some(active);
        info.bisections = Some(steps);
    }
    let outcome = match search.best {
        Some(sol) => DesignOutcome::Ok(sol),
        None => WidthTarget::policy(
            short_of_target.unwrap_or_else(|| no_feasible_tau(&search, grid, limits)),
        ),
    };
    Ok(SpecSolve {
        outcome,
        search: SearchReport {
            smallest_feasible_tau: None,
            tau_search: Some(info),
        },
    })
}

/// Why a grid search found no feasible τ: the grid misses the range, or the reasons along it.
fn no_feasible_tau(search: &design::TauSearch, grid: f64, limits: &Limits) -> String {
    if search.candidates == 0 {
        return format!(
            "no tau on the {} s grid lies in the search range from v_f/a_max = {} s to {} s: the grid is coarser than the range (choose a smaller tau_grid)",
            design::fmt_s(grid),
            design::fmt_s(limits.max_velocity / limits.max_acceleration),
            design::fmt_s(design::tau_upper(limits))
        );
    }
    let along: Vec<String> = search
        .reason_changes
        .iter()
        .map(|(t, _, r)| format!("from tau = {} s: {r}", design::fmt_s(*t)))
        .chain(
            search
                .last_reason
                .as_ref()
                .map(|r| format!("last reason: {}", r.1)),
        )
        .collect();
    format!(
        "no feasible tau on the {} s grid up to {} s; {}",
        design::fmt_s(grid),
        design::fmt_s(design::tau_upper(limits)),
        along.join("; ")
    )
}

/// The design of `spec` at one τ on the setup's plant, with the given objective.
fn solve_with(
    setup: &Setup,
    spec: &DesignSpec,
    objective: &dyn design::objectives::Objective,
    tau: f64,
) -> DesignOutcome {
    // ∫ü dt = v_f over [0, τ] with |ü| ≤ a_max needs the mean v_f/τ ≤ a_max: say so in those
    // words before the rows fail on it (the τ search starts at v_f/a_max; a fixed τ may not)
    let l = &setup.problem.limits;
    if l.max_velocity / tau > l.max_acceleration * (1.0 + 1e-9) {
        use crate::error::message_number as n;
        return DesignOutcome::Infeasible {
            kind: design::InfeasibleKind::MaxAcceleration,
            reason: format!(
                "τ = {} s is too short: reaching v_f = {} m/s in τ needs a mean |ü| = v_f/τ = {} m/s², above a_max = {} m/s² (τ must be ≥ v_f/a_max = {} s)",
                n(tau),
                n(l.max_velocity),
                n(l.max_velocity / tau),
                n(l.max_acceleration),
                n(l.max_velocity / l.max_acceleration)
            ),
            solver: None,
        };
    }
    let dp = setup.design_plant(spec);
    let ctx = DesignContext {
        plant: dp.plant,
        ss: dp.ss,
        tau,
        degree: design_degree(dp.plant, spec),
        smoothness: spec.smoothness,
        limits: &setup.problem.limits,
        stage: crate::design::Stage::Acceleration,
    };
    design::solve_at(&ctx, objective)
}

/// The design of `spec` at a fixed τ, whatever its own `tau` says, and no search: a frontier
/// point.
pub(crate) fn solve_fixed(setup: &Setup, spec: &DesignSpec, tau: f64) -> DesignOutcome {
    let objective = objective_from_spec(spec.objective.as_ref());
    solve_with(setup, spec, objective.as_ref(), tau)
}

/// What a scan found: every feasible τ and the manoeuvre times at both ends.
fn scan_info(grid: f64, search: &design::TauSearch) -> TauSearchOut {
    TauSearchOut {
        grid,
        candidates: search.candidates,
        feasible_taus: Some(search.feasible.iter().map(|f| f.0).collect()),
        feasible_intervals: Some(design::grid_intervals(
            grid,
            &search.feasible.iter().map(|f| f.0).collect::<Vec<_>>(),
        )),
        feasible_times: match (search.feasible.first(), search.feasible.last()) {
            (Some(lo), Some(hi)) => Some([lo.1, hi.1]),
            _ => None,
        },
        bracket: None,
        active_constraint: None,
        bisections: None,
    }
}

/// The candidates of the τ grid search: the grid points from v_f/a_max to d/v_f.
fn grid_candidates(limits: &Limits, grid: f64) -> usize {
    design::tau_grid(
        grid,
        limits.max_velocity / limits.max_acceleration,
        design::tau_upper(limits),
    )
    .len()
}

/// The cost of one design solve of `spec` on `plant`, in solve units: S · N · max(F, 1)², with
/// S the minimax band's samples (1 for every other objective), N the plant's coordinates
/// (cones per band sample) and F the free coefficients (`extra_degrees`). Measured on one core
/// (README, "What each option costs"): minimax 41² on N = 6 with F = 8 takes 2.6 µs per unit,
/// on N = 21 with F = 20 2.5 µs and with F = 24 3.4 µs per unit; a 22-point frontier of the
/// N = 6 design 1.3 µs; energy solves in a τ search about 4 µs.
pub(crate) fn solve_cost(plant: &Plant, spec: &DesignSpec) -> f64 {
    let samples = match &spec.objective {
        Some(ObjectiveSpec::Minimax {
            depth,
            cable_length,
            points,
        }) => design::objectives::Minimax::new(*depth, *cable_length, *points)
            .factors()
            .len(),
        _ => 1,
    };
    let free = spec.extra_degrees.max(1) as f64;
    samples as f64 * plant.coordinates() as f64 * free * free
}

/// What exact LTV rows cost on a hoisting plant (`design::ltv_rows`: Gauss collocation, one LU
/// of size 16N per panel): solve units per panel, and the panels of one rows computation,
/// max(2, ρ̄ d/v_f) (ρ̄ the larger spectral radius at l₀ and l_end). Measured on one core at
/// 1.2·10⁻¹⁰ s per (16N)³ per panel and 3.3 µs per unit over τ searches of hoisting n = 3, 6
/// and 10 tanks (2, 9 and 43 ms per rows computation; the model gives 5, 13 and 63 ms).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LtvCost {
    /// Solve units of one collocation panel.
    per_panel: f64,
    /// Panels of one rows computation.
    panels: f64,
}

impl LtvCost {
    /// The cost on `flown`, where it hoists.
    pub(crate) fn of(flown: &Plant, limits: &Limits) -> Option<LtvCost> {
        if flown.is_time_invariant() {
            return None;
        }
        let rho = flown
            .linear()
            .state_space()
            .spectral_radius
            .max(flown.at_end_length().linear().state_space().spectral_radius);
        let size = 16.0 * flown.coordinates() as f64;
        Some(LtvCost {
            per_panel: size.powi(3) * LTV_SECONDS_PER_FLOP_UNIT / SECONDS_PER_SOLVE_UNIT,
            panels: (rho * limits.distance / limits.max_velocity).max(2.0),
        })
    }

    /// Panels of one hoist-aware solve of `spec` on `plant`, both stages: each stage's exact
    /// rows and each perturbed plant's (minimax: each sample and its TORB reference;
    /// derivative: two per physical parameter, one more with `as_rows`), and peak elevation's
    /// sampled marches (K samples to build, 4K to measure, K = max(100, 8(m + 2)) on the
    /// longer stage, each sample at least 2 panels: at most 10K + 2 panels of rows).
    fn panels_per_solve(self, plant: &Plant, spec: &DesignSpec) -> f64 {
        let rows = match &spec.objective {
            Some(ObjectiveSpec::Minimax {
                depth,
                cable_length,
                points,
            }) => {
                2 * design::objectives::Minimax::new(*depth, *cable_length, *points)
                    .factors()
                    .len()
            }
            Some(ObjectiveSpec::Derivative {
                parameters,
                as_rows,
            }) => 2 * parameters.as_ref().map_or(0, Vec::len) + usize::from(*as_rows),
            _ => 0,
        };
        let sampled = match &spec.objective {
            Some(ObjectiveSpec::PeakElevation { .. }) => {
                let k = 100.max(8 * (design_degree(plant, spec) + 2)) as f64;
                10.0 * k + 2.0 * self.panels
            }
            _ => 0.0,
        };
        2.0 * ((1 + rows) as f64 * self.panels + sampled)
    }
}

/// Seconds per (16N)³ of one collocation panel (nalgebra's LU and solves, measured).
const LTV_SECONDS_PER_FLOP_UNIT: f64 = 1.2e-10;
/// Seconds per solve unit (README, "What each option costs").
const SECONDS_PER_SOLVE_UNIT: f64 = 3.3e-6;

/// The cost of one solve of `spec` on `plant` as the work cap counts it: [`solve_cost`], and
/// for a hoist-aware design on a hoisting plant (`ltv`) its LTV rows
/// ([`LtvCost::panels_per_solve`]).
fn solve_cost_on(plant: &Plant, spec: &DesignSpec, ltv: Option<LtvCost>) -> f64 {
    solve_cost(plant, spec) + ltv_solve_cost(plant, spec, ltv)
}

/// The LTV part of [`solve_cost_on`]: 0 unless `spec` is hoist-aware on a hoisting plant.
fn ltv_solve_cost(plant: &Plant, spec: &DesignSpec, ltv: Option<LtvCost>) -> f64 {
    match ltv {
        Some(c) if spec.hoist.unwrap_or_default() == crate::problem::HoistDesign::Aware => {
            c.per_panel * c.panels_per_solve(plant, spec)
        }
        _ => 0.0,
    }
}

/// [`solve_cost_on`] on the plant the setup designs `spec` on.
fn setup_solve_cost(setup: &Setup, spec: &DesignSpec) -> f64 {
    let plant = setup.design_plant(spec).plant;
    solve_cost_on(plant, spec, LtvCost::of(plant, &setup.problem.limits))
}

/// The most solves the τ policy of `spec` makes: 1 for a fixed τ (an infeasible one searches
/// the grid only where that fits the cap), the grid's candidates for `"min"` and `scan` (plus
/// the fixed τ), and for `"exact_min"` also the bisection steps from the grid's bracket down to
/// [`EXACT_TAU_WIDTH`].
fn policy_solves(limits: &Limits, spec: &DesignSpec) -> usize {
    let grid = spec.tau_grid.unwrap_or(DEFAULT_TAU_GRID);
    let candidates = grid_candidates(limits, grid);
    let bisections = (grid / EXACT_TAU_WIDTH).log2().ceil().max(0.0) as usize + 1;
    match spec.tau {
        TauSpec::Seconds(_) => 1 + if spec.scan { candidates } else { 0 },
        TauSpec::Keyword(TauKeyword::Min) => candidates,
        TauSpec::Keyword(TauKeyword::ExactMin) => candidates + bisections,
    }
}

/// Solve units of one nonlinear simulation per simulated coordinate: ~20 µs per coordinate
/// (README, "What each option costs": Monte Carlo on n = 5 and n = 20) at ~3.3 µs per solve
/// unit.
const SIMULATION_UNITS_PER_COORDINATE: f64 = 6.0;

/// What `width_target` adds to each candidate of a design's τ search, in solve units: its
/// band's simulations (every point in the worst case: [`width_plan`]'s sweep, the problem's
/// depth or frequency sweep, else 61 points) on the simulation plant.
fn width_band_cost(p: &Problem, plant: &Plant, sim_plant: &Plant) -> f64 {
    let given = p.robustness.as_ref().and_then(|r| {
        if plant.has_parameter(Parameter::Depth) {
            r.depth.as_ref()
        } else {
            r.frequency.as_ref()
        }
    });
    let points = given.map_or(61, |s| s.points);
    points as f64 * sim_plant.coordinates() as f64 * SIMULATION_UNITS_PER_COORDINATE
}

/// Bounds the design work of a problem: Σ over designs of [`policy_solves`] × ([`solve_cost_on`],
/// a hoist-aware design's LTV rows included, plus, with `width_target`, its band's
/// simulations: [`width_band_cost`]), plus every
/// frontier point's solve (τ points × that design's cost), at most [`MAX_DESIGN_WORK`].
/// Refused as bad input naming the field that dominates.
pub(crate) fn check_design_work(
    p: &Problem,
    plant: &Plant,
    sim_plant: &Plant,
    flown: &Plant,
) -> Result<(), InputError> {
    use crate::error::message_number as n;
    let band = width_band_cost(p, plant, sim_plant);
    let ltv = LtvCost::of(flown, &p.limits);
    let costs: Vec<f64> = p
        .designs
        .iter()
        .map(|d| solve_cost_on(plant, d, ltv))
        .collect();
    let per_candidate: Vec<f64> = p
        .designs
        .iter()
        .zip(&costs)
        .map(|(d, c)| c + if d.width_target.is_some() { band } else { 0.0 })
        .collect();
    let works: Vec<f64> = p
        .designs
        .iter()
        .zip(&per_candidate)
        .map(|(d, c)| policy_solves(&p.limits, d) as f64 * c)
        .collect();
    let designs: f64 = works.iter().sum();
    let cap = MAX_DESIGN_WORK;
    if let Some(f) = &p.frontier {
        let frontier = f.tau.points as f64 * costs.iter().sum::<f64>();
        if designs + frontier > cap {
            return Err(InputError::new(
                "frontier.tau.points",
                f.tau.points.to_string(),
                format!(
                    "{} τ points × {} solve units per point (one solve of every design) = {} solve units beside the designs' own {}; at most {cap:e} per problem (≈ 60 s on one core; fewer τ points or lighter designs: README, \"What each option costs\")",
                    f.tau.points,
                    n(costs.iter().sum()),
                    n(frontier),
                    n(designs)
                ),
            ));
        }
    }
    if designs <= cap {
        return Ok(());
    }
    let (i, d) = p
        .designs
        .iter()
        .enumerate()
        .max_by(|a, b| works[a.0].total_cmp(&works[b.0]))
        .expect("a problem has designs");
    let solves = policy_solves(&p.limits, d);
    let field = if solves > 1 && per_candidate[i] * 2.0 <= cap {
        format!("designs[{i}].tau_grid")
    } else if matches!(d.objective, Some(ObjectiveSpec::Minimax { .. })) {
        format!("designs[{i}].objective.points")
    } else {
        format!("designs[{i}].extra_degrees")
    };
    let value = match field.rsplit('.').next() {
        Some("tau_grid") => n(d.tau_grid.unwrap_or(DEFAULT_TAU_GRID)),
        Some("points") => match &d.objective {
            Some(ObjectiveSpec::Minimax { points, .. }) => points.to_string(),
            _ => String::new(),
        },
        _ => d.extra_degrees.to_string(),
    };
    Err(InputError::new(
        field,
        value,
        format!(
            "the designs' solves cost {} solve units (design {i} alone: {solves} solves × {} units, units = band samples × coordinates × free coefficients²{}); at most {cap:e} per problem (≈ 60 s on one core: a coarser tau_grid, fewer minimax points or extra degrees, or fewer designs: README, \"What each option costs\")",
            n(designs),
            n(per_candidate[i]),
            if d.width_target.is_some() {
                format!(
                    ", of which width_target's band {} (points × simulated coordinates × {SIMULATION_UNITS_PER_COORDINATE} per simulation)",
                    n(band)
                )
            } else {
                String::new()
            } + &match ltv {
                Some(c) if ltv_solve_cost(plant, d, ltv) > 0.0 => format!(
                    ", of which the hoist-aware LTV rows {} ({} collocation panels of {} units each, {} panels a rows computation: both stages, and the objective's perturbed plants and samples)",
                    n(ltv_solve_cost(plant, d, ltv)),
                    n(c.panels_per_solve(plant, d)),
                    n(c.per_panel),
                    n(c.panels)
                ),
                _ => String::new(),
            }
        ),
    ))
}

/// Width of the `"exact_min"` bracket (s).
pub(crate) const EXACT_TAU_WIDTH: f64 = 1e-9;
/// Relative distance of max |ü| from a_max within which a_max counts as the active constraint.
pub(crate) const ACTIVE_ACCEL_RTOL: f64 = 1e-6;

/// The smallest feasible τ to [`EXACT_TAU_WIDTH`], refined from a grid search.
struct ExactBoundary {
    solution: design::DesignSolution,
    bracket: [f64; 2],
    active_constraint: String,
    bisections: usize,
}

/// Bisection on feasibility between the infeasible grid point below the first feasible one
/// (v_f/a_max when the first grid point is feasible: below it ∫ü = v_f is impossible under
/// |ü| ≤ a_max) and that feasible point, until the bracket is at most [`EXACT_TAU_WIDTH`] wide.
/// Feasibility is a step function of τ (and with free coefficients the program's answer), so
/// bisection needs only the yes/no of each solve; a feasible island narrower than the grid
/// below the first feasible grid point is not seen.
fn exact_boundary<F>(
    search: &design::TauSearch,
    first: design::DesignSolution,
    limits: &Limits,
    solve: F,
) -> ExactBoundary
where
    F: Fn(f64) -> DesignOutcome,
{
    let (mut lo, mut lo_reason) = match search.below_best {
        Some(t) => (t, search.last_reason.clone()),
        None => (limits.max_velocity / limits.max_acceleration, None),
    };
    let mut hi = first.tau;
    let mut best = first;
    let mut bisections = 0;
    while hi - lo > EXACT_TAU_WIDTH {
        let mid = 0.5 * (lo + hi);
        if !(mid > lo && mid < hi) {
            break; // no double between the ends
        }
        bisections += 1;
        match solve(mid) {
            DesignOutcome::Ok(sol) => {
                hi = mid;
                best = sol;
            }
            DesignOutcome::Infeasible { kind, reason, .. } => {
                lo = mid;
                lo_reason = Some((kind, reason));
            }
        }
    }
    let a_max = limits.max_acceleration;
    let jerk_active = limits.max_jerk.is_some_and(|j| {
        best.max_abs_jerk().0 >= j * (1.0 - ACTIVE_ACCEL_RTOL)
    });
    let active_constraint = if best.max_abs_acceleration >= a_max * (1.0 - ACTIVE_ACCEL_RTOL) {
        "max_acceleration".to_string()
    } else if jerk_active {
        "max_jerk".to_string()
    } else {
        // Not the cruise: τ ≤ d/v_f bounds τ from above, never a smallest τ.
        match lo_reason {
            None => "velocity (tau >= v_f/a_max)".to_string(),
            Some((kind, _)) => kind.name().to_string(),
        }
    };
    ExactBoundary {
        solution: best,
        bracket: [lo, hi],
        active_constraint,
        bisections,
    }
}

/// The sweep behind `width_target`: the problem's own depth (tank), cable-length (a hoisting
/// plant, whose frequency sweep is undefined) or frequency sweep and tolerance where given,
/// else ±30% on 61 points at 5%.
fn width_plan(setup: &Setup) -> Result<(SweepPlan, Parameter), Error> {
    use crate::problem::{RobustnessSpec, SweepSpec};
    let given = setup.problem.robustness.as_ref();
    let param = if setup.plant.has_parameter(Parameter::Depth) {
        Parameter::Depth
    } else if !setup.sim_plant.is_time_invariant() {
        Parameter::CableLength
    } else {
        Parameter::Frequency
    };
    let sweep = given
        .and_then(|r| match param {
            Parameter::Depth => r.depth.clone(),
            Parameter::CableLength => r.cable_length.clone(),
            _ => r.frequency.clone(),
        })
        .unwrap_or(SweepSpec {
            range: [-0.3, 0.3],
            points: 61,
        });
    let only = |p: Parameter| (param == p).then(|| sweep.clone());
    let spec = RobustnessSpec {
        depth: only(Parameter::Depth),
        cable_length: only(Parameter::CableLength),
        frequency: only(Parameter::Frequency),
        hoist_end: None,
        grid: None,
        tolerance_pct: given.map_or(5.0, |r| r.tolerance_pct),
        monte_carlo: None,
    };
    Ok((SweepPlan::new(setup, &spec)?, param))
}
