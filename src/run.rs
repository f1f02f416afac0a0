//! One problem from file to result: design every command, simulate it (linear and nonlinear),
//! and collect the numbers the reports print. Plain data in, plain data out.

use crate::command::shapers::{Shaper, ShaperKind};
use crate::command::{self, Command, basis};
use crate::design::{
    self, DesignContext, DesignOutcome, DesignSolution, objective_from_spec, rows,
};
use crate::plant::{Plant, StateSpace};
use crate::problem::{DEFAULT_DT, DEFAULT_TAU_GRID, DesignSpec, Problem, TauSpec};
use crate::robustness::{RobustnessOut, SweepPlan};
use crate::sim::{self, Metrics, SimOptions};
use serde::Serialize;

/// Default Vib% tolerance of the nonlinear check (the paper's 5% band).
pub const DEFAULT_CHECK_VIB_PCT: f64 = 5.0;
/// Default tolerance of the linear check, relative to TORB's residual.
pub const DEFAULT_CHECK_LINEAR: f64 = 1e-6;

#[derive(Debug, Clone, Serialize)]
pub struct ProblemResult {
    pub name: String,
    pub psc_version: String,
    pub plant: PlantSummary,
    pub simulation: SimulationSummary,
    pub torb: BaselineResult,
    pub designs: Vec<DesignResult>,
    /// Classical input shapers applied to TORB (problem field `baselines`).
    pub baselines: Vec<BaselineResult>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PlantSummary {
    pub kind: String,
    pub coordinates: usize,
    /// Coupled natural frequencies (rad/s, ascending), Eq. 2.
    pub natural_frequencies: Vec<f64>,
    /// Lateral sloshing frequencies ω_i (rad/s), Eq. 26e (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_frequencies: Option<Vec<f64>>,
    /// sqrt(g / l_c) (rad/s) (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pendulum_frequency: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sloshing_masses: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liquid_mass: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SimulationSummary {
    pub coordinates: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes: Option<usize>,
    pub natural_frequencies: Vec<f64>,
    pub model: String,
    pub integrator: String,
    pub dt: f64,
    pub rtol: f64,
    pub atol: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct MetricsOut {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q_rms_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_surface_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_swing: Option<f64>,
    pub vib_amp: f64,
    pub vib_pct_of_torb: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct BaselineResult {
    pub label: String,
    pub manoeuvre_time: f64,
    pub max_abs_acceleration: f64,
    pub metrics: MetricsOut,
    /// Largest |state| at T of the linear model (Eq. 19) on the design plant.
    pub linear_residual: f64,
    /// Shaper impulses (amplitude, time in s) convolved with TORB; empty for TORB itself.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub impulses: Vec<[f64; 2]>,
    /// Frequencies (rad/s) the shaper was designed on.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub design_frequencies: Vec<f64>,
    /// The command as (time in s, jump in ü in m/s²) steps: `Command::from_steps` rebuilds it.
    pub steps: Vec<(f64, f64)>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robustness: Option<RobustnessOut>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SolverOut {
    pub status: String,
    pub iterations: u32,
    /// Clarabel's objective value; absent where it is not finite (infeasible solves).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective: Option<f64>,
    /// Wall-clock solve time (s): written only with `--timings`, since it would break byte-identical output.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solve_time_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct CheckOut {
    /// Linear residual at T (design plant, simulated) relative to TORB's.
    pub linear_residual_rel: f64,
    /// Nonlinear Vib% of TORB on the design plant.
    pub nonlinear_vib_pct_design_plant: f64,
    pub max_vib_pct: f64,
    pub max_linear_residual: f64,
    pub passed: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct TauSearchOut {
    pub grid: f64,
    pub candidates: usize,
    /// Every feasible τ on the grid (with `scan`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feasible_taus: Option<Vec<f64>>,
    /// Manoeuvre times T of the first and last feasible τ (with `scan`).
    #[serde(skip)]
    pub feasible_times: Option<[f64; 2]>,
}

#[derive(Debug, Clone, Serialize)]
pub struct DesignResult {
    pub label: String,
    /// "ok", "infeasible" (with `reason`) or "check_failed" (with `reason`).
    pub status: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub smoothness: String,
    pub objective: String,
    pub extra_degrees: usize,
    pub coefficient_count: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub smallest_feasible_tau: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub manoeuvre_time: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cruise_time: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_distance: Option<f64>,
    /// Monomial a_0..a_m of ü(t) = Σ a_k t^k, t in seconds (Eq. 5): output only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coefficients: Option<Vec<f64>>,
    pub basis: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub basis_coefficients: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_acceleration: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acceleration_bound: Option<String>,
    /// Largest |state| at T of the simulated linear model (Eq. 19) on the design plant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub linear_residual: Option<f64>,
    /// Largest |E c − f| of the scaled exact rows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub row_residual: Option<f64>,
    /// Nonlinear simulation (Eq. 18) on the simulation plant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metrics: Option<MetricsOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub check: Option<CheckOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feasible_range: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_search: Option<TauSearchOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solver: Option<SolverOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective_value: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robustness: Option<RobustnessOut>,
}

/// Everything shared by the designs of one problem.
pub struct Setup {
    pub problem: Problem,
    pub plant: Plant,
    pub ss: StateSpace,
    pub sim_plant: Plant,
    pub sim_ss: StateSpace,
    pub opts: SimOptions,
    pub torb_cmd: Command,
    /// TORB's Vib.Amp on the simulation plant (nonlinear) and on the design plant (nonlinear).
    pub torb_vib_sim: f64,
    pub torb_vib_design: f64,
    /// The simulation plant is the design plant (no `simulation.modes` / `damping_ratio` that
    /// differs): the design-plant nonlinear check then reuses the metrics' simulation.
    pub sim_is_design: bool,
    /// TORB's linear residual on the design plant.
    pub torb_linear: f64,
}

impl Setup {
    pub fn new(problem: &Problem) -> Setup {
        let plant = Plant::from_spec(&problem.plant).expect("validated plant");
        let ss = plant.linear().state_space();
        let sim_plant = plant.simulation_plant(&problem.simulation);
        let sim_ss = sim_plant.linear().state_space();
        let opts = SimOptions {
            dt: problem.simulation.dt.unwrap_or(DEFAULT_DT),
            rtol: problem.simulation.rtol.unwrap_or(1e-10),
            atol: problem.simulation.atol.unwrap_or(1e-12),
        };
        let torb_cmd = command::torb(&problem.limits);
        let torb_vib_sim = sim::vib_amp(
            &sim_plant,
            &sim::simulate(&sim_plant, &sim_ss, &torb_cmd, true, opts).final_state,
        );
        let sim_is_design = match (&plant, &sim_plant) {
            (Plant::Tank(a), Plant::Tank(b)) => a.params == b.params,
            _ => true, // other kinds simulate a clone of the design plant
        };
        let torb_vib_design = if sim_is_design {
            torb_vib_sim
        } else {
            sim::vib_amp(
                &plant,
                &sim::simulate(&plant, &ss, &torb_cmd, true, opts).final_state,
            )
        };
        let torb_linear = max_abs(&sim::simulate(&plant, &ss, &torb_cmd, false, opts).final_state);
        Setup {
            problem: problem.clone(),
            plant,
            ss,
            sim_plant,
            sim_ss,
            opts,
            torb_cmd,
            torb_vib_sim,
            torb_vib_design,
            sim_is_design,
            torb_linear,
        }
    }

    /// Nonlinear metrics of a command on the simulation plant, Vib% relative to TORB there.
    pub fn metrics(&self, cmd: &Command) -> MetricsOut {
        let traj = sim::simulate(&self.sim_plant, &self.sim_ss, cmd, true, self.opts);
        metrics_out(&sim::metrics(&self.sim_plant, &traj), self.torb_vib_sim)
    }
}

fn metrics_out(m: &Metrics, torb_vib: f64) -> MetricsOut {
    MetricsOut {
        q_rms_mm: m.q_rms_mm,
        peak_surface_mm: m.peak_surface_mm,
        peak_swing: m.peak_swing,
        vib_amp: m.vib_amp,
        vib_pct_of_torb: 100.0 * m.vib_amp / torb_vib,
    }
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |a, b| a.max(b.abs()))
}

/// Runs one validated problem.
pub fn run_problem(problem: &Problem) -> ProblemResult {
    run_problem_with(problem, 0, Selection::All).result
}

/// Which robustness work units a run computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// Every unit: the ordinary run.
    All,
    /// Shard k of n (1-based): unit u of the problem with batch index i is computed when
    /// (i + u) mod n = k − 1, where units count over the commands (designs with a solution, then
    /// baselines) × the sweep layout ([`SweepShape`]).
    Shard { k: usize, n: usize },
    /// None: designs and baselines only (what `psc merge` recomputes).
    Nothing,
}

/// A problem's result, the setup that produced it (figures re-simulate from it) and, for a
/// shard, the values of its units: (command, unit, Vib% or None where TORB leaves no residual).
pub struct ProblemRun {
    pub setup: Setup,
    pub result: ProblemResult,
    pub units: Vec<(usize, usize, Option<f64>)>,
}

/// The commands robustness is evaluated on, in unit order.
pub fn sweep_commands(result: &ProblemResult) -> Vec<Command> {
    let designs =
        result
            .designs
            .iter()
            .filter_map(|d| match (&d.basis_coefficients, d.tau, d.cruise_time) {
                (Some(c), Some(tau), Some(tc)) => Some(Command::psc(c, tau, tc)),
                _ => None,
            });
    designs
        .chain(
            result
                .baselines
                .iter()
                .map(|b| Command::from_steps(&b.steps)),
        )
        .collect()
}

/// Fills `robustness` of every design with a solution, then every baseline, from per-command reports.
pub fn attach_robustness(result: &mut ProblemResult, mut reports: Vec<RobustnessOut>) {
    reports.reverse();
    for d in result
        .designs
        .iter_mut()
        .filter(|d| d.basis_coefficients.is_some())
    {
        d.robustness = reports.pop();
    }
    for b in result.baselines.iter_mut() {
        b.robustness = reports.pop();
    }
}

/// Runs one validated problem (batch index `index`), computing the selected robustness units.
pub fn run_problem_with(problem: &Problem, index: usize, selection: Selection) -> ProblemRun {
    let setup = Setup::new(problem);
    let designs: Vec<DesignResult> = {
        use rayon::prelude::*;
        problem
            .designs
            .par_iter()
            .map(|d| run_design(&setup, d))
            .collect()
    };
    let baselines: Vec<BaselineResult> = problem
        .baselines
        .iter()
        .map(|name| {
            let kind = ShaperKind::parse(name).expect("validated baseline name");
            run_baseline(&setup, kind)
        })
        .collect();
    let mut result = problem_result(&setup, designs, baselines);
    let mut units = Vec::new();
    if let Some(spec) = &problem.robustness
        && selection != Selection::Nothing
    {
        let plan = SweepPlan::new(&setup, spec);
        let per = plan.shape.unit_count();
        let cmds = sweep_commands(&result);
        let values: Vec<Vec<Option<f64>>> = cmds
            .iter()
            .enumerate()
            .map(|(ci, cmd)| {
                let select = move |u: usize| match selection {
                    Selection::Shard { k, n } => (index + ci * per + u) % n == k - 1,
                    _ => true,
                };
                plan.unit_values(cmd, setup.opts, &select)
            })
            .collect();
        match selection {
            Selection::All => attach_robustness(
                &mut result,
                values.iter().map(|v| plan.shape.assemble(v)).collect(),
            ),
            Selection::Shard { k, n } => {
                for (ci, v) in values.iter().enumerate() {
                    for (u, x) in v.iter().enumerate() {
                        if (index + ci * per + u) % n == k - 1 {
                            units.push((ci, u, *x));
                        }
                    }
                }
            }
            Selection::Nothing => {}
        }
    }
    ProblemRun {
        setup,
        result,
        units,
    }
}

fn problem_result(
    setup: &Setup,
    designs: Vec<DesignResult>,
    baselines: Vec<BaselineResult>,
) -> ProblemResult {
    let problem = &setup.problem;
    ProblemResult {
        name: problem.name.clone(),
        psc_version: env!("CARGO_PKG_VERSION").to_string(),
        plant: plant_summary(&setup.plant),
        simulation: SimulationSummary {
            coordinates: setup.sim_plant.coordinates(),
            modes: match &setup.sim_plant {
                Plant::Tank(t) => Some(t.params.modes),
                _ => None,
            },
            natural_frequencies: setup.sim_plant.vib_frequencies(),
            model: if setup.sim_plant.has_nonlinear_model() {
                "nonlinear Eq. 18".into()
            } else {
                "linear Eq. 1 (no nonlinear model for this plant kind)".into()
            },
            integrator:
                "Dormand-Prince 8(5,3) (DOP853), adaptive, steps land on every sample and stage boundary"
                    .into(),
            dt: setup.opts.dt,
            rtol: setup.opts.rtol,
            atol: setup.opts.atol,
        },
        torb: BaselineResult {
            label: "torb".into(),
            manoeuvre_time: setup.torb_cmd.duration(),
            max_abs_acceleration: setup.torb_cmd.max_abs_acceleration(),
            metrics: setup.metrics(&setup.torb_cmd),
            linear_residual: setup.torb_linear,
            impulses: Vec::new(),
            design_frequencies: Vec::new(),
            steps: command::torb_steps(&problem.limits),
            robustness: None,
        },
        designs,
        baselines,
    }
}

/// Residual-vibration tolerance of the EI family of shapers.
pub const SHAPER_V_TOL: f64 = 0.05;

/// A classical shaper designed on every natural frequency of the design plant (multi-mode by
/// convolution), applied to TORB. Damping ratios: a modal plant's own; a tank's liquid damping
/// for its sloshing-dominated modes (all but the first); zero otherwise.
pub fn run_baseline(setup: &Setup, kind: ShaperKind) -> BaselineResult {
    let freqs = setup.plant.vib_frequencies();
    let zeta = |k: usize| -> f64 {
        match &setup.problem.plant {
            crate::problem::PlantSpec::Modal {
                damping_ratios: Some(z),
                ..
            } => z[k],
            crate::problem::PlantSpec::SuspendedTank { liquid, .. } if k > 0 => {
                liquid.damping_ratio
            }
            _ => 0.0,
        }
    };
    let mut shaper = Shaper::design(kind, freqs[0], zeta(0), SHAPER_V_TOL);
    for (k, &w) in freqs.iter().enumerate().skip(1) {
        shaper = shaper.convolve(&Shaper::design(kind, w, zeta(k), SHAPER_V_TOL));
    }
    let steps = shaper.shape_steps(&command::torb_steps(&setup.problem.limits));
    let cmd = Command::from_steps(&steps);
    let lin = sim::simulate(&setup.plant, &setup.ss, &cmd, false, setup.opts);
    BaselineResult {
        label: kind.name().to_string(),
        manoeuvre_time: cmd.duration(),
        max_abs_acceleration: cmd.max_abs_acceleration(),
        metrics: setup.metrics(&cmd),
        linear_residual: max_abs(&lin.final_state),
        impulses: shaper
            .amplitudes
            .iter()
            .zip(&shaper.times)
            .map(|(a, t)| [*a, *t])
            .collect(),
        design_frequencies: freqs,
        steps,
        robustness: None,
    }
}

pub fn plant_summary(plant: &Plant) -> PlantSummary {
    let (kind, lateral, pend, masses, mf) = match plant {
        Plant::Tank(t) => (
            "suspended_tank",
            Some(t.lateral_frequencies.clone()),
            Some(t.pendulum_frequency()),
            Some(t.masses.clone()),
            Some(t.liquid_mass),
        ),
        Plant::Matrices(_) => ("matrices", None, None, None, None),
        Plant::Modal { .. } => ("modal", None, None, None, None),
    };
    PlantSummary {
        kind: kind.into(),
        coordinates: plant.coordinates(),
        natural_frequencies: plant.vib_frequencies(),
        lateral_frequencies: lateral,
        pendulum_frequency: pend,
        sloshing_masses: masses,
        liquid_mass: mf,
    }
}

/// The polynomial degree m of a design (m + 1 coefficients).
pub fn design_degree(plant: &Plant, spec: &DesignSpec) -> usize {
    rows::minimal_coefficients(plant.coordinates(), spec.smoothness) + spec.extra_degrees - 1
}

/// Solves a design spec on the setup's plant: fixed τ or the τ search.
pub fn solve_spec(
    setup: &Setup,
    spec: &DesignSpec,
) -> (DesignOutcome, Option<TauSearchOut>, Option<f64>) {
    let objective = objective_from_spec(spec.objective.as_ref());
    let degree = design_degree(&setup.plant, spec);
    let limits = &setup.problem.limits;
    let solve = |tau: f64| {
        let ctx = DesignContext {
            plant: &setup.plant,
            ss: &setup.ss,
            tau,
            degree,
            smoothness: spec.smoothness,
            limits,
        };
        design::solve_at(&ctx, objective.as_ref())
    };
    let grid = spec.tau_grid.unwrap_or(DEFAULT_TAU_GRID);
    match spec.tau {
        TauSpec::Seconds(tau) => {
            let out = solve(tau);
            let infeasible = matches!(out, DesignOutcome::Infeasible { .. });
            // With `scan` the whole grid is searched anyway; otherwise only an infeasible τ
            // pays for a search, to report the smallest feasible one.
            let search = (spec.scan || infeasible)
                .then(|| design::search_tau(grid, limits, spec.scan, solve));
            let smallest = if infeasible {
                search.as_ref().and_then(|s| s.best.as_ref().map(|b| b.tau))
            } else {
                None
            };
            let info = search.filter(|_| spec.scan).map(|s| scan_info(grid, &s));
            (out, info, smallest)
        }
        TauSpec::Keyword(_) => {
            let search = match spec.width_target {
                None => design::search_tau(grid, limits, spec.scan, solve),
                Some(target) => {
                    // The shortest τ whose 5% band (depth for tanks, frequency otherwise) is at
                    // least `target` wide: a feasible design that misses the target counts as
                    // infeasible for the search, with the width it reached as the reason.
                    let (plan, param) = width_plan(setup);
                    let widest = std::cell::Cell::new((0.0f64, 0.0f64));
                    let out = design::search_tau(grid, limits, spec.scan, |tau| match solve(tau) {
                        DesignOutcome::Ok(sol) => {
                            let cmd = Command::psc(
                                &sol.coefficients,
                                sol.tau,
                                sol.cruise_time(limits.max_velocity),
                            );
                            let rob = plan.evaluate(&cmd, setup.opts);
                            let w = match param {
                                crate::robustness::Parameter::Depth => rob.depth,
                                _ => rob.frequency,
                            }
                            .map_or(0.0, |s| s.width);
                            if w > widest.get().0 {
                                widest.set((w, tau));
                            }
                            if w >= target {
                                DesignOutcome::Ok(sol)
                            } else {
                                DesignOutcome::Infeasible {
                                    reason: format!(
                                        "the {}% {} band is {w:.4} wide at tau = {} s, short of width_target = {target}",
                                        plan.shape.tolerance_pct,
                                        param.name(),
                                        design::fmt_s(tau)
                                    ),
                                    solver: None,
                                }
                            }
                        }
                        other => other,
                    });
                    let (w, t) = widest.get();
                    let mut out = out;
                    if out.best.is_none() && w > 0.0 {
                        out.last_reason = Some(format!(
                            "no tau reaches width_target = {target}: the widest {} band was {w:.4} at tau = {} s",
                            param.name(),
                            design::fmt_s(t)
                        ));
                    }
                    out
                }
            };
            let info = if spec.scan {
                scan_info(grid, &search)
            } else {
                TauSearchOut {
                    grid,
                    candidates: search.candidates,
                    feasible_taus: None,
                    feasible_times: None,
                }
            };
            let outcome = match search.best {
                Some(sol) => DesignOutcome::Ok(sol),
                None => DesignOutcome::Infeasible {
                    reason: {
                        let along: Vec<String> = search
                            .reason_changes
                            .iter()
                            .map(|(t, r)| format!("from tau = {} s: {r}", design::fmt_s(*t)))
                            .collect();
                        format!(
                            "no feasible tau on the {} s grid up to {} s; {}; last reason: {}",
                            design::fmt_s(grid),
                            design::fmt_s(design::tau_upper(limits)),
                            along.join("; "),
                            search.last_reason.unwrap_or_default()
                        )
                    },
                    solver: None,
                },
            };
            (outcome, Some(info), None)
        }
    }
}

/// What a scan found: every feasible τ and the manoeuvre times at both ends.
fn scan_info(grid: f64, search: &design::TauSearch) -> TauSearchOut {
    TauSearchOut {
        grid,
        candidates: search.candidates,
        feasible_taus: Some(search.feasible.iter().map(|f| f.0).collect()),
        feasible_times: match (search.feasible.first(), search.feasible.last()) {
            (Some(lo), Some(hi)) => Some([lo.1, hi.1]),
            _ => None,
        },
    }
}

/// The sweep behind `width_target`: the problem's own depth (tank) or frequency sweep and
/// tolerance where given, else ±30% on 61 points at 5%.
fn width_plan(setup: &Setup) -> (SweepPlan, crate::robustness::Parameter) {
    use crate::problem::{RobustnessSpec, SweepSpec};
    use crate::robustness::Parameter;
    let given = setup.problem.robustness.as_ref();
    let tank = matches!(setup.plant, Plant::Tank(_));
    let sweep = given
        .and_then(|r| {
            if tank {
                r.depth.clone()
            } else {
                r.frequency.clone()
            }
        })
        .unwrap_or(SweepSpec {
            range: [-0.3, 0.3],
            points: 61,
        });
    let spec = RobustnessSpec {
        depth: tank.then(|| sweep.clone()),
        cable_length: None,
        frequency: (!tank).then_some(sweep),
        grid: None,
        tolerance_pct: given.map_or(5.0, |r| r.tolerance_pct),
    };
    (
        SweepPlan::new(setup, &spec),
        if tank {
            Parameter::Depth
        } else {
            Parameter::Frequency
        },
    )
}

pub fn run_design(setup: &Setup, spec: &DesignSpec) -> DesignResult {
    let (outcome, search, smallest) = solve_spec(setup, spec);
    let objective = objective_from_spec(spec.objective.as_ref());
    let degree = design_degree(&setup.plant, spec);
    let mut r = DesignResult {
        label: spec.label.clone(),
        status: "ok".into(),
        reason: None,
        smoothness: spec.smoothness.name().into(),
        objective: if spec.extra_degrees == 0 && spec.objective.is_none() {
            "none (square system: the exact rows fix every coefficient)".into()
        } else {
            objective.name()
        },
        extra_degrees: spec.extra_degrees,
        coefficient_count: degree + 1,
        tau: None,
        smallest_feasible_tau: smallest,
        manoeuvre_time: None,
        cruise_time: None,
        accel_distance: None,
        coefficients: None,
        basis: basis::BASIS_NAME.into(),
        basis_coefficients: None,
        max_abs_acceleration: None,
        acceleration_bound: None,
        linear_residual: None,
        row_residual: None,
        metrics: None,
        check: None,
        feasible_range: None,
        tau_search: None,
        solver: None,
        objective_value: None,
        robustness: None,
    };
    if let Some([lo, hi]) = search.as_ref().and_then(|s| s.feasible_times) {
        r.feasible_range = Some([round_time(lo), round_time(hi)]);
    }
    let sol: DesignSolution = match outcome {
        DesignOutcome::Ok(s) => s,
        DesignOutcome::Infeasible { reason, solver } => {
            r.status = "infeasible".into();
            r.reason = Some(reason);
            r.solver = solver.map(solver_out);
            r.tau_search = search;
            return r;
        }
    };
    let v_f = setup.problem.limits.max_velocity;
    r.tau_search = search;
    let cmd = Command::psc(&sol.coefficients, sol.tau, sol.cruise_time(v_f));
    let lin = sim::simulate(&setup.plant, &setup.ss, &cmd, false, setup.opts);
    let lin_res = max_abs(&lin.final_state);
    let metrics = setup.metrics(&cmd);
    let nl_design = if setup.sim_is_design {
        metrics.vib_amp
    } else {
        sim::vib_amp(
            &setup.plant,
            &sim::simulate(&setup.plant, &setup.ss, &cmd, true, setup.opts).final_state,
        )
    };
    let check = &setup.problem.check;
    let max_vib = check.max_vib_pct.unwrap_or(DEFAULT_CHECK_VIB_PCT);
    let max_lin = check.max_linear_residual.unwrap_or(DEFAULT_CHECK_LINEAR);
    let lin_rel = lin_res / setup.torb_linear;
    let nl_pct = 100.0 * nl_design / setup.torb_vib_design;
    let passed = lin_rel <= max_lin && nl_pct <= max_vib;
    if !passed {
        r.status = "check_failed".into();
        r.reason = Some(format!(
            "simulated check failed: linear residual {lin_rel:.3e} of TORB's (allowed {max_lin:.1e}), nonlinear Vib% {nl_pct:.3} on the design plant (allowed {max_vib})"
        ));
    }
    r.check = Some(CheckOut {
        linear_residual_rel: lin_rel,
        nonlinear_vib_pct_design_plant: nl_pct,
        max_vib_pct: max_vib,
        max_linear_residual: max_lin,
        passed,
    });
    r.tau = Some(sol.tau);
    r.manoeuvre_time = Some(sol.manoeuvre_time(v_f));
    r.cruise_time = Some(sol.cruise_time(v_f));
    r.accel_distance = Some(sol.accel_distance);
    r.coefficients = Some(basis::to_monomial_seconds(&sol.coefficients, sol.tau));
    r.basis_coefficients = Some(sol.coefficients.clone());
    r.max_abs_acceleration = Some(sol.max_abs_acceleration);
    r.acceleration_bound = Some(sol.bound_assurance.clone());
    r.linear_residual = Some(lin_res);
    r.row_residual = Some(sol.row_residual);
    r.metrics = Some(metrics);
    r.solver = sol.solver.clone().map(solver_out);
    r.objective_value = sol.objective_value;
    r
}

/// Manoeuvre times on the grid are reported to 1e-9 s (binary noise removed).
fn round_time(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

fn solver_out(s: design::program::SolverReport) -> SolverOut {
    SolverOut {
        status: s.status,
        iterations: s.iterations,
        objective: s.objective.is_finite().then_some(s.objective),
        solve_time_s: Some(s.solve_time_s),
    }
}
