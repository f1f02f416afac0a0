//! The typed model between the stages: what the design, search and run stages produce, and
//! what the figures, the exports, the robustness studies and the binding read (the commands
//! themselves, never rebuilt from output fields). The result JSON contract ([`crate::result`])
//! is built from it once, at the edge ([`SolvedProblem::result`], [`SolvedDesign::result`]);
//! [`command_from_json`] is the one way back, for a result file a user hands in.

use crate::command::{Command, basis};
use crate::design::DesignSolution;
use crate::design::program::SolverReport;
use crate::problem::{DesignSpec, ObjectiveSpec, Smoothness};
use crate::result::{StageOut, 
    BaselineResult, CheckOut, DesignResult, DesignStatus, FrontierFamily, FrontierOut,
    FrontierPoint, MetricsOut, PlantSummary, ProblemResult, SimulationSummary, SolverOut,
};
use crate::robustness::RobustnessOut;
pub use crate::search::SearchReport;

/// The basis a design's coefficients are written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Basis {
    /// Scaled Legendre polynomials on s = t/τ ∈ [0, 1].
    Legendre,
}

impl Basis {
    /// The result's spelling (`basis`).
    pub fn name(self) -> &'static str {
        match self {
            Basis::Legendre => basis::BASIS_NAME,
        }
    }
}

/// What a design's free coefficients are spent on.
#[derive(Debug, Clone)]
pub enum DesignObjective {
    /// No extra degrees and no objective: the exact rows fix every coefficient.
    Square,
    /// The problem's objective (None: the default, least energy).
    Chosen(Option<ObjectiveSpec>),
}

impl DesignObjective {
    /// The objective of a design spec.
    pub fn of(spec: &DesignSpec) -> DesignObjective {
        if spec.extra_degrees == 0 && spec.objective.is_none() {
            DesignObjective::Square
        } else {
            DesignObjective::Chosen(spec.objective.clone())
        }
    }

    /// The result's spelling (`objective`).
    pub fn name(&self) -> String {
        match self {
            DesignObjective::Square => {
                "none (square system: the exact rows fix every coefficient)".into()
            }
            DesignObjective::Chosen(o) => crate::design::objective_from_spec(o.as_ref()).name(),
        }
    }
}

/// A solved design's command and its simulated numbers.
#[derive(Debug, Clone)]
pub struct Commanded {
    /// The solution at its τ.
    pub solution: DesignSolution,
    /// The command it gives.
    pub command: Command,
    /// Cruise time t_c (s).
    pub cruise_time: f64,
    /// Manoeuvre time T (s).
    pub manoeuvre_time: f64,
    /// The nonlinear metrics on the simulation plant.
    pub metrics: MetricsOut,
    /// The simulated check.
    pub check: CheckOut,
    /// Largest |state| at T of the simulated linear model on the design plant.
    pub linear_residual: f64,
}

/// One design, solved (or not) and checked.
#[derive(Debug, Clone)]
pub struct SolvedDesign {
    /// The design as the problem gives it.
    pub spec: DesignSpec,
    /// What its free coefficients are spent on.
    pub objective: DesignObjective,
    /// The basis of its coefficients.
    pub basis: Basis,
    /// Coefficients m + 1.
    pub coefficient_count: usize,
    /// On a hoisting plant, what the design is made for (`aware`, `start` or `mean`).
    pub hoist: Option<crate::problem::HoistDesign>,
    /// `ok`, `infeasible` or `check_failed`.
    pub status: DesignStatus,
    /// Why it is infeasible or failed its check.
    pub reason: Option<String>,
    /// What the τ policy saw.
    pub search: SearchReport,
    /// The solver's report (of the solution, or of the infeasible solve).
    pub solver: Option<SolverReport>,
    /// The command and its numbers, where the design has one.
    pub commanded: Option<Commanded>,
    /// Its robustness report, where the problem asks for one.
    pub robustness: Option<RobustnessOut>,
}

impl SolvedDesign {
    /// The design's command, where it has one.
    pub fn command(&self) -> Option<&Command> {
        self.commanded.as_ref().map(|c| &c.command)
    }

    /// The design's smoothness.
    pub fn smoothness(&self) -> Smoothness {
        self.spec.smoothness
    }

    /// The result contract of this design.
    pub fn result(&self) -> DesignResult {
        let c = self.commanded.as_ref();
        let sol = c.map(|c| &c.solution);
        let feasible_range = self
            .search
            .tau_search
            .as_ref()
            .and_then(|s| s.feasible_times)
            .map(|[lo, hi]| [round_time(lo), round_time(hi)]);
        DesignResult {
            label: self.spec.label.clone(),
            status: self.status,
            reason: self.reason.clone(),
            smoothness: self.smoothness().name().into(),
            objective: self.objective.name(),
            extra_degrees: self.spec.extra_degrees,
            coefficient_count: self.coefficient_count,
            tau: sol.map(|s| s.tau),
            smallest_feasible_tau: self.search.smallest_feasible_tau,
            manoeuvre_time: c.map(|c| c.manoeuvre_time),
            cruise_time: c.map(|c| c.cruise_time),
            accel_distance: sol.map(|s| s.accel_distance),
            coefficients: sol.map(|s| basis::to_monomial_seconds(&s.coefficients, s.tau)),
            basis: self.basis.name().into(),
            basis_coefficients: sol.map(|s| s.coefficients.clone()),
            hoist: self.hoist.map(|h| h.name().to_string()),
            deceleration: sol.and_then(|s| s.deceleration.as_deref()).map(|d| StageOut {
                coefficients: basis::to_monomial_seconds(&d.coefficients, d.tau),
                basis_coefficients: d.coefficients.clone(),
                max_abs_acceleration: d.max_abs_acceleration,
                max_abs_jerk: crate::design::max_abs_jerk(&d.coefficients, d.tau).0,
                row_residual: d.row_residual,
                objective_value: d.objective_value,
            }),
            max_abs_acceleration: sol.map(|s| s.max_abs_acceleration),
            max_abs_jerk: sol.map(|s| s.max_abs_jerk().0),
            jerk_steps: c.is_some() && self.smoothness() == Smoothness::Unsmooth,
            acceleration_bound: sol.map(|s| s.bound_assurance.clone()),
            linear_residual: c.map(|c| c.linear_residual),
            row_residual: sol.map(|s| s.row_residual),
            metrics: c.map(|c| c.metrics.clone()),
            check: c.map(|c| c.check.clone()),
            feasible_range,
            tau_search: self.search.tau_search.clone(),
            solver: self.solver.clone().map(solver_out),
            objective_value: sol.and_then(|s| s.objective_value),
            robustness: self.robustness.clone(),
        }
    }

    /// This design as a frontier point at `tau` (its own τ where it has a command).
    pub(crate) fn frontier_point(&self, tau: f64) -> FrontierPoint {
        let r = self.result();
        FrontierPoint {
            tau,
            status: r.status,
            reason: r.reason,
            manoeuvre_time: r.manoeuvre_time,
            basis: r.basis,
            basis_coefficients: r.basis_coefficients,
            max_abs_acceleration: r.max_abs_acceleration,
            max_abs_jerk: r.max_abs_jerk,
            jerk_steps: r.jerk_steps,
            vib_pct_of_torb: r.metrics.map(|m| m.vib_pct_of_torb),
            check: r.check.map(|c| c.end),
            widths: None,
        }
    }

    /// The frontier family of this design's spec, with its points.
    pub(crate) fn family(
        &self,
        points: Vec<FrontierPoint>,
        feasible_intervals: Vec<[f64; 2]>,
    ) -> FrontierFamily {
        FrontierFamily {
            label: self.spec.label.clone(),
            smoothness: self.smoothness().name().into(),
            objective: self.objective.name(),
            extra_degrees: self.spec.extra_degrees,
            points,
            feasible_intervals,
        }
    }
}

/// A classical shaper applied to TORB: its result and its command.
#[derive(Debug, Clone)]
pub struct SolvedBaseline {
    /// Its result (the contract: plain data, no optional command).
    pub out: BaselineResult,
    /// Its command.
    pub command: Command,
}

/// The frontier: its result and the commands of its commanded points, in unit order
/// ([`crate::frontier::commanded_points`]).
#[derive(Debug, Clone)]
pub struct SolvedFrontier {
    /// Its result (widths and Pareto sets filled in by `frontier::complete`).
    pub out: FrontierOut,
    /// The commands of the points that have one.
    pub commands: Vec<Command>,
}

/// One problem, every stage done: what [`ProblemResult`] is built from.
#[derive(Debug, Clone)]
pub struct SolvedProblem {
    /// The problem's name.
    pub name: String,
    /// The design plant.
    pub plant: PlantSummary,
    /// The simulation plant and the integrator.
    pub simulation: SimulationSummary,
    /// TORB.
    pub torb: BaselineResult,
    /// The designs, in problem order.
    pub designs: Vec<SolvedDesign>,
    /// The baselines, in problem order.
    pub baselines: Vec<SolvedBaseline>,
    /// The frontier (problem field `frontier`).
    pub frontier: Option<SolvedFrontier>,
}

impl SolvedProblem {
    /// The result contract of the problem.
    pub fn result(&self) -> ProblemResult {
        ProblemResult {
            name: self.name.clone(),
            psc_version: env!("CARGO_PKG_VERSION").to_string(),
            plant: self.plant.clone(),
            simulation: self.simulation.clone(),
            torb: self.torb.clone(),
            designs: self.designs.iter().map(SolvedDesign::result).collect(),
            baselines: self.baselines.iter().map(|b| b.out.clone()).collect(),
            frontier: self.frontier.as_ref().map(|f| f.out.clone()),
        }
    }

    /// The commands robustness is evaluated on, in unit order: every design with a command,
    /// then every baseline.
    pub fn robustness_commands(&self) -> Vec<&Command> {
        let designs = self.designs.iter().filter_map(SolvedDesign::command);
        designs
            .chain(self.baselines.iter().map(|b| &b.command))
            .collect()
    }

    /// The commands of the frontier's commanded points (empty without a frontier).
    pub fn frontier_commands(&self) -> &[Command] {
        self.frontier.as_ref().map_or(&[], |f| &f.commands)
    }

    /// Fills `robustness` of every design with a command, then every baseline, from
    /// per-command reports in [`Self::robustness_commands`] order.
    pub(crate) fn attach_robustness(&mut self, reports: Vec<RobustnessOut>) {
        let mut reports = reports.into_iter();
        for d in self.designs.iter_mut().filter(|d| d.commanded.is_some()) {
            d.robustness = reports.next();
        }
        for b in self.baselines.iter_mut() {
            b.out.robustness = reports.next();
        }
    }

    /// Completes the frontier, once robustness is attached: the commanded points' widths (in
    /// [`Self::frontier_commands`] order), the baselines and the Pareto sets.
    pub(crate) fn attach_frontier(&mut self, widths: Vec<crate::result::Widths>) {
        let baselines: Vec<BaselineResult> = self.baselines.iter().map(|b| b.out.clone()).collect();
        if let Some(f) = &mut self.frontier {
            crate::frontier::complete(&mut f.out, widths, &baselines);
        }
    }
}

/// The command of a design entry of a result JSON (`tau`, `cruise_time`,
/// `basis_coefficients` and a hoist-aware design's `deceleration.basis_coefficients`), where it
/// has one: the one way back from a result file a user hands
/// in (`psc.design(…, result=…)`); psc's own stages keep the command itself.
pub fn command_from_json(design: &serde_json::Value) -> Option<Command> {
    let num = |k: &str| design.get(k).and_then(serde_json::Value::as_f64);
    let coefficients: Vec<f64> =
        serde_json::from_value(design.get("basis_coefficients")?.clone()).ok()?;
    // A hoist-aware design's deceleration stage has coefficients of its own.
    let decel: Vec<f64> = match design.get("deceleration") {
        Some(d) => serde_json::from_value(d.get("basis_coefficients")?.clone()).ok()?,
        None => coefficients.clone(),
    };
    Some(Command::stages(
        &coefficients,
        &decel,
        num("tau")?,
        num("cruise_time")?,
    ))
}

/// Manoeuvre times on the grid are reported to 1e-9 s (binary noise removed).
fn round_time(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

/// The result's solver report: the objective only where finite.
fn solver_out(s: SolverReport) -> SolverOut {
    SolverOut {
        status: s.status,
        iterations: s.iterations,
        objective: s.objective.is_finite().then_some(s.objective),
        solve_time_s: Some(s.solve_time_s),
    }
}
