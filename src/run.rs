//! One problem from file to result: build the plants and references, design every command,
//! simulate it (linear and nonlinear), apply the baselines and compute the selected robustness
//! units. Orchestration only: the typed model is [`crate::model`] (the result contract,
//! [`crate::result`], is built from it), the references [`crate::reference`], the τ policy
//! [`crate::search`], the studies and their work units [`crate::study`].

use crate::command::shapers::{self, Shaper, ShaperKind};
use crate::command::{self, Command};
use crate::design::{self, DesignOutcome, DesignSolution};
use crate::error::{Error, InputError};
use crate::model::{
    Basis, Commanded, DesignObjective, SolvedBaseline, SolvedDesign, SolvedFrontier, SolvedProblem,
};
use crate::plant::Plant;
use crate::reference::{Baseline, Reference, ReferenceKind, Setup, max_abs};
pub use crate::result::*;
use crate::robustness::{SweepPlan, UnitValue};
use crate::search::{SearchReport, design_degree, solve_spec};
use crate::shard::Selection;
use crate::sim::{Continued, Metrics, SimError, SimOptions, Trajectory};

/// Default Vib% tolerance of the nonlinear check (the paper's 5% band).
pub const DEFAULT_CHECK_VIB_PCT: f64 = 5.0;
/// Default tolerance of the linear check, relative to TORB's residual.
pub(crate) const DEFAULT_CHECK_LINEAR: f64 = 1e-6;

fn metrics_out(m: &Metrics, reference: Reference) -> MetricsOut {
    MetricsOut {
        q_rms_mm: m.q_rms_mm,
        peak_surface_mm: m.peak_surface_mm,
        peak_swing: m.peak_swing,
        vib_amp: m.vib_amp,
        vib_pct_of_torb: reference.pct(m.vib_amp),
        reference: reference.kind.flag(),
    }
}

/// Nonlinear metrics of a command on the simulation plant, Vib% relative to TORB there.
fn metrics(setup: &Setup, cmd: &Command) -> Result<MetricsOut, SimError> {
    Ok(measured(setup, &setup.simulate(cmd)?))
}

fn measured(setup: &Setup, traj: &crate::sim::Trajectory) -> MetricsOut {
    let m = crate::sim::metrics_with(&setup.sim_plant, traj, setup.amplitude);
    metrics_out(&m, setup.torb_vib_sim)
}

/// [`metrics`] from a simulation that goes on at rest to `horizon`, handed back for the figures.
fn metrics_and_response(
    setup: &Setup,
    cmd: &Command,
    horizon: f64,
) -> Result<(MetricsOut, Continued), SimError> {
    let c = setup.simulate_continued(cmd, horizon)?;
    Ok((measured(setup, &c.manoeuvre), c))
}

/// Builds the design plant of a validated problem and checks its physics and scales.
pub fn prepare(problem: &crate::problem::ValidProblem) -> Result<Setup, Error> {
    // A hoisting plant: designs (and the baselines' shapers) at l(0), flown with TORB on the
    // hoisted simulation plant (issue 22's `"hoist": "start"`).
    let flown = Plant::from_spec(&problem.plant);
    let plant = flown.at_start_length();
    crate::bounds::check_scales(problem, &plant)?;
    crate::bounds::check_hoist_scales(problem, &flown)?;
    let sim_plant = flown.simulation_plant(&problem.simulation);
    crate::bounds::check_scales(problem, &sim_plant).map_err(|e| {
        InputError::new(
            format!("simulation (its plant: {})", e.path),
            e.value,
            e.allowed,
        )
    })?;
    crate::search::check_design_work(problem, &plant, &sim_plant, &flown)?;
    crate::bounds::check_perturbations(problem, &plant, &sim_plant)?;
    let n = plant.vib_frequencies().len();
    let baselines = problem
        .baselines
        .iter()
        .enumerate()
        .map(|(i, b)| baseline_plan(&plant, i, b, n, !flown.is_time_invariant()))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Setup::new(problem, plant, sim_plant, baselines)?.with_hoisting(&flown)?)
}

/// Types `baselines[i]` on a plant of `n` coupled modes: the shaper exists at every chosen
/// mode's damping ratio, and its impulses Π k_i stay within [`shapers::MAX_IMPULSES`].
fn baseline_plan(
    plant: &Plant,
    i: usize,
    b: &crate::problem::BaselineSpec,
    n: usize,
    hoists: bool,
) -> Result<Baseline, InputError> {
    use crate::problem::HoistDesign;
    let at = format!("baselines[{i}]");
    let hoist = match (b.hoist(), hoists) {
        (Some(h), false) => {
            return Err(InputError::new(
                format!("{at}.hoist"),
                format!("{:?}", h.name()),
                "only allowed on a hoisting plant (a plant.hoist whose `to` differs from the cable length)",
            ));
        }
        (Some(HoistDesign::Aware), true) => {
            return Err(InputError::new(
                format!("{at}.hoist"),
                "\"aware\"",
                "must be \"mean\" or \"start\": a shaper is designed at the frequencies of one fixed length",
            ));
        }
        (h, true) => Some(h.unwrap_or(HoistDesign::Mean)),
        (None, false) => None,
    };
    let kind_path = match b {
        crate::problem::BaselineSpec::Name(_) => at.clone(),
        crate::problem::BaselineSpec::Chosen(_) => format!("{at}.kind"),
    };
    let name = b.kind();
    let kind = ShaperKind::parse(name)
        .ok_or_else(|| InputError::new(&kind_path, format!("{name:?}"), "is not a shaper"))?;
    let modes: Vec<usize> = b
        .modes()
        .map_or_else(|| (0..n).collect(), <[usize]>::to_vec);
    if let Some(top) = kind.max_damping_ratio() {
        for &m in &modes {
            if let Some((z, field)) = plant.shaper_damping(m)
                && z > top
            {
                let allowed = format!(
                    "{name} exists for damping ratios up to {top} (beyond, its upper outer zero leaves 10·ω: see the README), but {field} = {z} gives mode {m} ζ = {z}: choose \"modes\" without mode {m}, or another shaper"
                );
                return Err(InputError::new(&kind_path, format!("{name:?}"), allowed));
            }
        }
    }
    let count = shapers::impulse_product(modes.iter().map(|_| kind.impulse_count()));
    if count.is_none_or(|c| c > shapers::MAX_IMPULSES) {
        let count = count.map_or_else(|| "more than 2^64".to_string(), |c| c.to_string());
        let allowed = format!(
            "{name} on {} modes has {}^{} = {count} impulses, more than {} (the cap of a convolved shaper): design it on fewer modes, e.g. {{\"kind\": \"{name}\", \"modes\": [0, 1]}}",
            modes.len(),
            kind.impulse_count(),
            modes.len(),
            shapers::MAX_IMPULSES
        );
        return Err(InputError::new(&at, format!("{:?}", b.label()), allowed));
    }
    Ok(Baseline {
        kind,
        label: b.label().to_string(),
        all_modes: modes.len() == n && modes.iter().enumerate().all(|(k, &m)| k == m),
        modes,
        hoist,
    })
}

/// Runs one validated problem: every design, its checks, the baselines and the robustness
/// sweeps. Bad input that needs the built plant (stiffness, scales) is an `Err`; an infeasible
/// design is an `Ok` result with its reason.
///
/// ```
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table4-n1.json")).unwrap();
/// let problem = psc::internals::problem::load_problem(&text).unwrap();
/// let result = psc::internals::run::run_problem(&problem).unwrap();
/// // Table 4, n = 1: the feasible manoeuvre times on the 0.01 s grid start at 3.32 s (unsmooth).
/// let unsmooth = result.designs.iter().find(|d| d.smoothness == "unsmooth").unwrap();
/// assert_eq!(unsmooth.feasible_range.unwrap()[0], 3.32);
/// ```
pub fn run_problem(problem: &crate::problem::ValidProblem) -> Result<ProblemResult, Error> {
    run_problem_with(problem, 0, Selection::All).map(|r| r.result)
}

/// A problem's result, the setup and the typed model that produced it, the simulated
/// responses the figures draw and, for a shard, the values of its units: (command, unit, value).
pub struct ProblemRun {
    /// The plants and references the run used.
    pub setup: Setup,
    /// What the stages produced: the designs, their commands, the baselines, the frontier.
    pub model: SolvedProblem,
    /// The result (the JSON contract), built from `model`.
    pub result: ProblemResult,
    /// A shard's unit values (empty for `Selection::All` and `Nothing`).
    pub units: Vec<(usize, usize, UnitValue)>,
    /// The simulated responses the figures draw.
    pub responses: Responses,
}

/// Most samples of a response kept for the figures (longer ones are thinned evenly).
pub const DRAWN_POINTS: usize = 2000;

/// The samples (t, state) of one response that the figures draw (at most [`DRAWN_POINTS`]
/// and the last), or why the simulation past T failed.
pub type ResponsePoints = Result<Vec<(f64, Vec<f64>)>, SimError>;

/// The nonlinear responses on the simulation plant that the command figure draws: the run's
/// own metric simulations of TORB and of every design with a command, each continued at rest
/// (ü = 0) to one horizon so that the residual vibration shows, thinned to what is drawn
/// (a batch keeps them until its files are written). Not part of the result JSON.
pub struct Responses {
    /// The common end of every response ([`Setup`]'s response horizon of the longest command).
    pub horizon: f64,
    /// TORB's.
    pub torb: ResponsePoints,
    /// One per design of the result, in its order; `None` where the design has no command.
    pub designs: Vec<Option<ResponsePoints>>,
}

/// The response columns of an exported trajectory: per sample, and at T, the first
/// coordinate and the sum of the others (θ and Σ q_i on a tank; 0 for a one-coordinate plant).
#[derive(Debug, Clone, PartialEq)]
pub struct ExportPoints {
    /// Sample times k / rate_hz ≤ T (s).
    pub times: Vec<f64>,
    /// [x_1, Σ x_k, k ≥ 2] at each sample.
    pub samples: Vec<[f64; 2]>,
    /// The same at T.
    pub at_end: [f64; 2],
}

impl ExportPoints {
    fn of(tr: &Trajectory, n: usize) -> ExportPoints {
        let cols = |x: &[f64]| [x[0], x[1..n].iter().sum::<f64>()];
        ExportPoints {
            times: tr.times.clone(),
            samples: tr.states.iter().map(|x| cols(x)).collect(),
            at_end: cols(&tr.final_state),
        }
    }
}

/// The trajectory a design's `export` asks for (`None` without an export or a command): its
/// own simulation at the export rate, the same samples as its response when the rate is the
/// simulation's dt ([`crate::sim::Continued::manoeuvre`] is exactly what
/// [`crate::sim::simulate`] returns). Simulated when its file is written, one design at a
/// time, so a run never holds more than one export (up to 10⁶ rows each).
pub fn export_points(
    setup: &Setup,
    design: usize,
    solved: &SolvedDesign,
) -> Option<Result<ExportPoints, SimError>> {
    let spec = setup.problem.designs.get(design)?;
    let rate_hz = crate::problem::export_of(&setup.problem, spec)?.rate_hz;
    let cmd = solved.command()?;
    let opts = SimOptions {
        dt: 1.0 / rate_hz,
        ..setup.opts
    };
    let n = setup.sim_plant.coordinates();
    Some(
        crate::sim::simulate(&setup.sim_plant, &setup.sim_ss, cmd, true, opts)
            .map(|tr| ExportPoints::of(&tr, n)),
    )
}

/// Runs one validated problem (batch index `index`), computing the selected robustness units.
pub fn run_problem_with(
    problem: &crate::problem::ValidProblem,
    index: usize,
    selection: Selection,
) -> Result<ProblemRun, Error> {
    use rayon::prelude::*;
    let setup = prepare(problem)?;
    crate::interrupt::plan(problem.designs.len());
    let solved: Vec<Pending> = problem
        .designs
        .par_iter()
        .map(|d| {
            let s = solve_design(&setup, d);
            crate::interrupt::done(1);
            s
        })
        .collect::<Result<_, _>>()?;
    // The responses are simulated to one horizon after the longest command (TORB included).
    let horizon = setup.response_horizon(
        solved
            .iter()
            .filter_map(|s| Some(s.solved.as_ref()?.1.duration()))
            .fold(setup.torb_cmd.duration(), f64::max),
    );
    let (designs, design_responses): (Vec<SolvedDesign>, Vec<Option<Continued>>) = solved
        .into_par_iter()
        .map(|p| finish_design(&setup, p, Some(horizon)))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let baselines: Vec<SolvedBaseline> = setup
        .baselines
        .iter()
        .map(|b| run_baseline(&setup, b))
        .collect::<Result<_, _>>()?;
    let (torb_metrics, torb_response) = metrics_and_response(&setup, &setup.torb_cmd, horizon)?;
    let mut model = problem_result(&setup, torb_metrics, designs, baselines);
    if let Some(f) = &problem.frontier {
        model.frontier = Some(run_frontier(&setup, f)?);
    }
    let responses = Responses {
        horizon,
        torb: torb_response.thinned(DRAWN_POINTS),
        designs: design_responses
            .iter()
            .map(|r| r.as_ref().map(|c| c.thinned(DRAWN_POINTS)))
            .collect(),
    };
    let mut units = Vec::new();
    if let Some(spec) = &problem.robustness
        && selection != Selection::Nothing
    {
        let plan = SweepPlan::new(&setup, spec)?;
        units = crate::study::compute(problem, &plan, &mut model, index, selection)?;
    }
    Ok(ProblemRun {
        setup,
        result: model.result(),
        model,
        units,
        responses,
    })
}

fn problem_result(
    setup: &Setup,
    torb_metrics: MetricsOut,
    designs: Vec<SolvedDesign>,
    baselines: Vec<SolvedBaseline>,
) -> SolvedProblem {
    let problem = &setup.problem;
    SolvedProblem {
        name: problem.name.clone(),
        plant: plant_summary(&setup.plant),
        simulation: SimulationSummary {
            coordinates: setup.sim_plant.coordinates(),
            modes: setup.sim_plant.sloshing_modes(),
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
            modes: None,
            hoist: None,
            manoeuvre_time: setup.torb_cmd.duration(),
            max_abs_acceleration: setup.torb_cmd.max_abs_acceleration(),
            metrics: MetricsOut {
                // 100 by definition where TORB is the reference (its re-simulation to the
                // response horizon agrees with the reference's only to ~1e-11)
                vib_pct_of_torb: match setup.torb_vib_sim.kind {
                    ReferenceKind::Torb => 100.0,
                    ReferenceKind::Step => torb_metrics.vib_pct_of_torb,
                },
                ..torb_metrics
            },
            linear_residual: setup.torb_linear_residual,
            check: end_check(&setup.torb_cmd, &problem.limits),
            impulses: Vec::new(),
            design_frequencies: Vec::new(),
            steps: command::torb_steps(&problem.limits),
            robustness: None,
        },
        designs,
        baselines,
        frontier: None,
    }
}

/// Residual-vibration tolerance of the EI family of shapers.
pub(crate) const SHAPER_V_TOL: f64 = 0.05;

/// A classical shaper designed on every natural frequency of the design plant (multi-mode by
/// convolution), applied to TORB. Damping ratios: a modal plant's own; a tank's liquid damping
/// for its sloshing-dominated modes (all but the first); zero otherwise.
pub(crate) fn run_baseline(setup: &Setup, b: &Baseline) -> Result<SolvedBaseline, SimError> {
    // Elsewhere than on a hoisting plant `plant_for` is the setup's plant whatever it is asked.
    let dp = setup.plant_for(b.hoist.unwrap_or(crate::problem::HoistDesign::Start));
    let all = dp.plant.vib_frequencies();
    let freqs: Vec<f64> = b.modes.iter().map(|&m| all[m]).collect();
    let zeta = |m: usize| dp.plant.shaper_damping(m).map_or(0.0, |z| z.0);
    let parts: Vec<Shaper> = b
        .modes
        .iter()
        .map(|&m| Shaper::design(b.kind, all[m], zeta(m), SHAPER_V_TOL))
        .collect();
    let shaper = Shaper::convolve_all(&parts)
        .expect("run::prepare caps the impulses (shapers::MAX_IMPULSES)");
    let steps = shaper.shape_steps(&command::torb_steps(&setup.problem.limits));
    let cmd = Command::from_steps(&steps);
    let lin = crate::sim::simulate_final(dp.plant, dp.ss, &cmd, false, setup.opts)?;
    let out = BaselineResult {
        label: b.label.clone(),
        hoist: b.hoist.map(|h| h.name().to_string()),
        modes: (!b.all_modes).then(|| b.modes.clone()),
        manoeuvre_time: cmd.duration(),
        max_abs_acceleration: cmd.max_abs_acceleration(),
        metrics: metrics(setup, &cmd)?,
        linear_residual: max_abs(&lin),
        check: end_check(&cmd, &setup.problem.limits),
        impulses: shaper
            .amplitudes
            .iter()
            .zip(&shaper.times)
            .map(|(a, t)| [*a, *t])
            .collect(),
        design_frequencies: freqs,
        steps,
        robustness: None,
    };
    Ok(SolvedBaseline { out, command: cmd })
}

pub(crate) fn plant_summary(plant: &Plant) -> PlantSummary {
    let s = plant.summary();
    PlantSummary {
        kind: plant.kind().into(),
        coordinates: plant.coordinates(),
        natural_frequencies: plant.vib_frequencies(),
        lateral_frequencies: s.lateral_frequencies,
        pendulum_frequency: s.pendulum_frequency,
        sloshing_masses: s.sloshing_masses,
        liquid_mass: s.liquid_mass,
    }
}

/// A design with nothing solved yet (status `ok` until the outcome says otherwise).
fn unsolved(
    setup: &Setup,
    spec: &crate::problem::DesignSpec,
    search: SearchReport,
) -> SolvedDesign {
    SolvedDesign {
        spec: spec.clone(),
        objective: DesignObjective::of(spec),
        basis: Basis::Legendre,
        coefficient_count: design_degree(&setup.plant, spec) + 1,
        hoist: setup
            .hoisting
            .as_ref()
            .map(|_| spec.hoist.unwrap_or_default()),
        status: DesignStatus::Ok,
        reason: None,
        search,
        solver: None,
        commanded: None,
        robustness: None,
    }
}

/// Where a command ends, by quadrature ([`Command::end_state`]): u(T) − d and u̇(T).
pub(crate) fn end_check(cmd: &Command, limits: &crate::problem::Limits) -> EndCheck {
    let (u, v) = cmd.end_state();
    EndCheck {
        distance_error_m: u - limits.distance,
        end_velocity: v,
    }
}

/// Largest |u(T) − d| a design may leave, relative to d.
pub(crate) const DISTANCE_RTOL: f64 = 1e-9;

/// The simulated check of a solved design: its linear residual on the design plant relative
/// to TORB's, its nonlinear Vib% there (the metrics' own when the plants agree), and where it
/// ends (quadrature).
fn check_design(
    setup: &Setup,
    spec: &crate::problem::DesignSpec,
    cmd: &Command,
    metrics: &MetricsOut,
) -> Result<(CheckOut, f64), SimError> {
    let dp = setup.design_plant(spec);
    // Integrated, not the closed form: the closed form goes through the same residual rows as
    // the design, and this check is meant to be the independent route.
    let lin_res = max_abs(&crate::sim::integrate_final(
        dp.plant, dp.ss, cmd, false, setup.opts,
    )?);
    let nl_design = if dp.is_sim {
        metrics.vib_amp
    } else {
        setup.amplitude.measure(
            dp.plant,
            &crate::sim::simulate_final(dp.plant, dp.ss, cmd, true, setup.opts)?,
        )
    };
    let check = &setup.problem.check;
    let max_vib = check.max_vib_pct.unwrap_or(DEFAULT_CHECK_VIB_PCT);
    let max_lin = check.max_linear_residual.unwrap_or(DEFAULT_CHECK_LINEAR);
    let lin_rel = lin_res / dp.torb_linear.amplitude;
    let nl_pct = dp.torb_vib.pct(nl_design);
    let step =
        dp.torb_linear.kind == ReferenceKind::Step || dp.torb_vib.kind == ReferenceKind::Step;
    let end = end_check(cmd, &setup.problem.limits);
    let distance_ok = end.distance_error_m.abs() <= DISTANCE_RTOL * setup.problem.limits.distance;
    Ok((
        CheckOut {
            end,
            linear_residual_rel: lin_rel,
            nonlinear_vib_pct_design_plant: nl_pct,
            max_vib_pct: max_vib,
            max_linear_residual: max_lin,
            passed: lin_rel <= max_lin && nl_pct <= max_vib && distance_ok,
            reference: step.then_some(ReferenceKind::Step),
        },
        lin_res,
    ))
}

/// Designs one command of a problem (τ policy, solve, simulated check); its simulation ends at
/// T. The typed model: [`SolvedDesign::result`] is its result.
pub fn design(setup: &Setup, spec: &crate::problem::DesignSpec) -> Result<SolvedDesign, Error> {
    Ok(finish_design(setup, solve_design(setup, spec)?, None)?.0)
}

/// [`design()`]'s result.
pub fn run_design(setup: &Setup, spec: &crate::problem::DesignSpec) -> Result<DesignResult, Error> {
    Ok(design(setup, spec)?.result())
}

/// A design before its simulation, and its solution and command where it has one.
struct Pending {
    design: SolvedDesign,
    solved: Option<(DesignSolution, Command)>,
}

/// The τ policy and the solve of one design (an infeasible one is complete here).
fn solve_design(setup: &Setup, spec: &crate::problem::DesignSpec) -> Result<Pending, Error> {
    let s = solve_spec(setup, spec)?;
    Ok(pending(setup, unsolved(setup, spec, s.search), s.outcome))
}

/// A design and its solution and command, from the outcome of its solve (an infeasible one is
/// complete here).
fn pending(setup: &Setup, mut design: SolvedDesign, outcome: DesignOutcome) -> Pending {
    let sol: DesignSolution = match outcome {
        DesignOutcome::Ok(s) => s,
        DesignOutcome::Infeasible { reason, solver, .. } => {
            design.status = DesignStatus::Infeasible;
            design.reason = Some(reason);
            design.solver = solver;
            return Pending {
                design,
                solved: None,
            };
        }
    };
    let v_f = setup.problem.limits.max_velocity;
    let cmd = sol.command(v_f);
    Pending {
        design,
        solved: Some((sol, cmd)),
    }
}

/// The simulation (to `horizon` where given) and the check of a solved design, and its numbers.
fn finish_design(
    setup: &Setup,
    pending: Pending,
    horizon: Option<f64>,
) -> Result<(SolvedDesign, Option<Continued>), SimError> {
    let Pending { mut design, solved } = pending;
    let Some((sol, cmd)) = solved else {
        return Ok((design, None));
    };
    let v_f = setup.problem.limits.max_velocity;
    let (metrics, response) = match horizon {
        Some(h) => metrics_and_response(setup, &cmd, h).map(|(m, c)| (m, Some(c)))?,
        None => (metrics(setup, &cmd)?, None),
    };
    let (check, lin_res) = check_design(setup, &design.spec, &cmd, &metrics)?;
    if !check.passed {
        let d = setup.problem.limits.distance;
        let distance = if check.end.distance_error_m.abs() > DISTANCE_RTOL * d {
            format!(
                ", and it ends at u(T) = {:.12} m, {:+.3e} m from d = {d} m (allowed {DISTANCE_RTOL:.0e}·d), u̇(T) = {:.3e} m/s",
                d + check.end.distance_error_m,
                check.end.distance_error_m,
                check.end.end_velocity
            )
        } else {
            String::new()
        };
        design.status = DesignStatus::CheckFailed;
        design.reason = Some(format!(
            "simulated check failed: linear residual {:.3e} of TORB's (allowed {:.1e}), nonlinear Vib% {:.3} on the design plant (allowed {}){distance}",
            check.linear_residual_rel,
            check.max_linear_residual,
            check.nonlinear_vib_pct_design_plant,
            check.max_vib_pct
        ));
    }
    design.solver = sol.solver.clone();
    design.commanded = Some(Commanded {
        cruise_time: sol.cruise_time(v_f),
        manoeuvre_time: sol.manoeuvre_time(v_f),
        solution: sol,
        command: cmd,
        metrics,
        check,
        linear_residual: lin_res,
    });
    Ok((design, response))
}

/// Every design of the problem solved at each τ of the frontier (in parallel), simulated and
/// checked as a design is; widths, baselines and Pareto sets are filled in later
/// ([`crate::frontier::complete`]).
fn run_frontier(
    setup: &Setup,
    spec: &crate::problem::FrontierSpec,
) -> Result<SolvedFrontier, Error> {
    use rayon::prelude::*;
    let taus = spec.tau.taus();
    let designs = &setup.problem.designs;
    let jobs: Vec<(usize, f64)> = (0..designs.len())
        .flat_map(|d| taus.iter().map(move |&t| (d, t)))
        .collect();
    let points: Vec<(FrontierPoint, Option<Command>)> = jobs
        .par_iter()
        .map(|&(d, tau)| {
            let spec = &designs[d];
            let outcome = crate::search::solve_fixed(setup, spec, tau);
            let unsolved = unsolved(setup, spec, SearchReport::default());
            let (solved, _) = finish_design(setup, pending(setup, unsolved, outcome), None)?;
            Ok((
                solved.frontier_point(tau),
                solved.commanded.map(|c| c.command),
            ))
        })
        .collect::<Result<_, Error>>()?;
    let (points, commands): (Vec<FrontierPoint>, Vec<Option<Command>>) = points.into_iter().unzip();
    let mut points = points.into_iter();
    let families = designs
        .iter()
        .map(|spec| {
            let points: Vec<FrontierPoint> = points.by_ref().take(taus.len()).collect();
            let feasible_intervals = design::feasible_runs(
                points
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| p.status != DesignStatus::Infeasible)
                    .map(|(i, p)| (i, p.tau)),
            );
            unsolved(setup, spec, SearchReport::default()).family(points, feasible_intervals)
        })
        .collect();
    let out = FrontierOut {
        tolerance_pct: setup
            .problem
            .robustness
            .as_ref()
            .map_or(5.0, |r| r.tolerance_pct),
        taus,
        families,
        baselines: Vec::new(),
        pareto: ParetoOut::default(),
    };
    Ok(SolvedFrontier {
        out,
        commands: commands.into_iter().flatten().collect(),
    })
}
