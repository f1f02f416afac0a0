//! The result contract: what `psc run` prints and `<name>.json` holds. Plain data, nothing
//! computed here; `run` fills it, `report` renders it.

use crate::reference::ReferenceKind;
use crate::robustness::RobustnessOut;
use serde::{Serialize, Serializer};

/// A time (s) as the outputs write it: within 1e-14 (relative) of a whole number of
/// nanoseconds, that multiple (the binary noise of a sum such as 2τ + t_c removed, so 3.12
/// rather than 3.119999999999999); any other time unchanged. Idempotent.
pub fn time_out(t: f64) -> f64 {
    let r = (t * 1e9).round() / 1e9;
    if (r - t).abs() <= 1e-14 * t.abs() {
        r
    } else {
        t
    }
}

fn ser_time<S: Serializer>(t: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(time_out(*t))
}

fn ser_opt_time<S: Serializer>(t: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match t {
        Some(t) => s.serialize_some(&time_out(*t)),
        None => s.serialize_none(),
    }
}

/// What became of a design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignStatus {
    /// Solved and checked by simulation.
    Ok,
    /// No command meets the rows and bounds (`reason` says which and where).
    Infeasible,
    /// Solved, but the simulated check failed (`reason` gives the numbers).
    CheckFailed,
}

impl DesignStatus {
    /// The JSON spelling: `ok`, `infeasible`, `check_failed`.
    pub fn name(self) -> &'static str {
        match self {
            DesignStatus::Ok => "ok",
            DesignStatus::Infeasible => "infeasible",
            DesignStatus::CheckFailed => "check_failed",
        }
    }
}

impl std::fmt::Display for DesignStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The result of one problem: the plant, the simulation, TORB, every design and baseline (the result JSON).
#[derive(Debug, Clone, Serialize)]
pub struct ProblemResult {
    /// The problem's name.
    pub name: String,
    /// The psc version that computed it.
    pub psc_version: String,
    /// The design plant.
    pub plant: PlantSummary,
    /// The simulation plant and the integrator.
    pub simulation: SimulationSummary,
    /// TORB, the reference of every Vib%.
    pub torb: BaselineResult,
    /// The designs, in problem order.
    pub designs: Vec<DesignResult>,
    /// Classical input shapers applied to TORB (problem field `baselines`).
    pub baselines: Vec<BaselineResult>,
    /// The time–robustness frontier (problem field `frontier`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frontier: Option<FrontierOut>,
}

/// The design plant in numbers.
#[derive(Debug, Clone, Serialize)]
pub struct PlantSummary {
    /// `suspended_tank`, `matrices` or `modal`.
    pub kind: String,
    /// Number of coordinates N.
    pub coordinates: usize,
    /// Coupled natural frequencies (rad/s, ascending), Eq. 2.
    pub natural_frequencies: Vec<f64>,
    /// Lateral sloshing frequencies ω_i (rad/s), Eq. 26e (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_frequencies: Option<Vec<f64>>,
    /// sqrt(g / l_c) (rad/s) (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pendulum_frequency: Option<f64>,
    /// Sloshing masses m_i (kg per unit depth), Eq. 26a (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sloshing_masses: Option<Vec<f64>>,
    /// Liquid mass m_f (kg per unit depth) (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liquid_mass: Option<f64>,
}

/// How commands were simulated.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationSummary {
    /// Number of coordinates of the simulation plant.
    pub coordinates: usize,
    /// Its sloshing modes (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes: Option<usize>,
    /// Its natural frequencies (rad/s, ascending).
    pub natural_frequencies: Vec<f64>,
    /// Nonlinear Eq. 18 or linear Eq. 1.
    pub model: String,
    /// The integrator.
    pub integrator: String,
    /// Output sample step (s).
    pub dt: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

/// The nonlinear metrics of a command on the simulation plant.
#[derive(Debug, Clone, Serialize)]
pub struct MetricsOut {
    /// Q: RMS of Σ q_i over [0, T] (mm) (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q_rms_mm: Option<f64>,
    /// Peak |Σ q_i| over [0, T] (mm) (tanks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_surface_mm: Option<f64>,
    /// Peak |θ| over [0, T] (rad) (tanks and pendulums).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_swing: Option<f64>,
    /// Vib.Amp at T (Eq. 25 or the envelope).
    pub vib_amp: f64,
    /// Vib.Amp relative to TORB's (%).
    pub vib_pct_of_torb: f64,
    /// `"step"` where TORB leaves almost no residual and Vib% is relative to the step
    /// amplitude instead (absent: relative to TORB).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceKind>,
}

/// TORB or a classical shaper applied to it.
#[derive(Debug, Clone, Serialize)]
pub struct BaselineResult {
    /// `torb`, the shaper's name or the baseline's `label`.
    pub label: String,
    /// The coupled modes (0-based) the shaper was designed on, where not every mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes: Option<Vec<usize>>,
    /// On a hoisting plant, the length the shaper is designed at: `mean` or `start`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hoist: Option<String>,
    /// Manoeuvre time T (s).
    #[serde(serialize_with = "ser_time")]
    pub manoeuvre_time: f64,
    /// Largest |ü| (m/s²).
    pub max_abs_acceleration: f64,
    /// Nonlinear metrics on the simulation plant.
    pub metrics: MetricsOut,
    /// Largest |state| at T of the linear model (Eq. 19) on the design plant.
    pub linear_residual: f64,
    /// Where the command ends (quadrature): `distance_error_m`, `end_velocity`.
    pub check: EndCheck,
    /// Shaper impulses (amplitude, time in s) convolved with TORB; empty for TORB itself.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub impulses: Vec<[f64; 2]>,
    /// Frequencies (rad/s) the shaper was designed on.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub design_frequencies: Vec<f64>,
    /// The command as (time in s, jump in ü in m/s²) steps: `Command::from_steps` rebuilds it.
    pub steps: Vec<(f64, f64)>,
    /// Robustness sweeps (with a `robustness` block).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robustness: Option<RobustnessOut>,
}

/// What the convex solver reported.
#[derive(Debug, Clone, Serialize)]
pub struct SolverOut {
    /// Clarabel's status, e.g. `Solved`.
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's objective value; absent where it is not finite (infeasible solves).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective: Option<f64>,
    /// Wall-clock solve time (s): written only with `--timings`, since it would break byte-identical output.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solve_time_s: Option<f64>,
}

/// Where a command ends, by Gauss–Legendre quadrature of ü over its pieces
/// ([`crate::command::Command::end_state`]), independent of the route that built it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EndCheck {
    /// u(T) − d (m), signed: a design with |error| > 1e-9·d is `check_failed`.
    pub distance_error_m: f64,
    /// u̇(T) (m/s): zero for a rest-to-rest command.
    pub end_velocity: f64,
}

/// The simulated check of a design.
#[derive(Debug, Clone, Serialize)]
pub struct CheckOut {
    /// Where the command ends: `distance_error_m` and `end_velocity`.
    #[serde(flatten)]
    pub end: EndCheck,
    /// Linear residual at T (design plant, simulated) relative to TORB's.
    pub linear_residual_rel: f64,
    /// Nonlinear Vib% of TORB on the design plant.
    pub nonlinear_vib_pct_design_plant: f64,
    /// The Vib% allowed.
    pub max_vib_pct: f64,
    /// The relative linear residual allowed.
    pub max_linear_residual: f64,
    /// Both within what is allowed, and the distance within 1e-9·d.
    pub passed: bool,
    /// `"step"` where the check's references are the step amplitude and deflection (TORB
    /// leaves almost no residual on the design plant).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceKind>,
}

/// What the τ search saw.
#[derive(Debug, Clone, Serialize)]
pub struct TauSearchOut {
    /// Grid step (s).
    pub grid: f64,
    /// Grid points tried.
    pub candidates: usize,
    /// Every feasible τ on the grid (with `scan`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feasible_taus: Option<Vec<f64>>,
    /// The feasible τ as a set (with `scan`): [first, last] τ (s) of each run of consecutive
    /// feasible grid points, ascending; more than one where `feasible_range` has holes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feasible_intervals: Option<Vec<[f64; 2]>>,
    /// Manoeuvre times T of the first and last feasible τ (with `scan`).
    #[serde(skip)]
    pub feasible_times: Option<[f64; 2]>,
    /// With `"tau": "exact_min"`: [infeasible, feasible] τ (s) of width ≤ 1e-9 s around the
    /// smallest feasible τ; the design is the one at the feasible end.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bracket: Option<[f64; 2]>,
    /// With `"tau": "exact_min"`: the constraint active at the boundary (`max_acceleration`,
    /// or the kind of the reason the infeasible end failed; never `cruise`, which bounds τ
    /// from above).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub active_constraint: Option<String>,
    /// With `"tau": "exact_min"`: the bisection steps (one design solve each).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bisections: Option<usize>,
}

/// The deceleration stage of a hoist-aware design (`designs[i].deceleration`).
#[derive(Debug, Clone, Serialize)]
pub struct StageOut {
    /// Monomial coefficients a_k of ü_d in t' = t − (T − τ) in seconds (output only; flown as
    /// −ü_d).
    pub coefficients: Vec<f64>,
    /// Legendre coefficients c_k of ü_d(s), s = t'/τ (m/s²).
    pub basis_coefficients: Vec<f64>,
    /// Exact max |ü| over the stage (m/s²).
    pub max_abs_acceleration: f64,
    /// Exact max |u⃛| over the stage (m/s³).
    pub max_abs_jerk: f64,
    /// Largest |E c − f| of its scaled equality rows (distance row included).
    pub row_residual: f64,
    /// The objective's measure on this stage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective_value: Option<f64>,
}

/// One designed command and everything known about it.
#[derive(Debug, Clone, Serialize)]
pub struct DesignResult {
    /// The design's label.
    pub label: String,
    /// `ok`, `infeasible` (with `reason`) or `check_failed` (with `reason`).
    pub status: DesignStatus,
    /// Why it is infeasible or failed its check.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Unsmooth, semismooth or smooth.
    pub smoothness: String,
    /// The objective's name.
    pub objective: String,
    /// Polynomial degrees beyond the minimal ones.
    pub extra_degrees: usize,
    /// Coefficients m + 1.
    pub coefficient_count: usize,
    /// Acceleration-stage length τ (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau: Option<f64>,
    /// For an infeasible fixed τ: the smallest feasible τ on the grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub smallest_feasible_tau: Option<f64>,
    /// Manoeuvre time T = 2τ + t_c = τ + d/v_f (s).
    #[serde(serialize_with = "ser_opt_time")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub manoeuvre_time: Option<f64>,
    /// Cruise time t_c = d/v_f − τ (s).
    #[serde(serialize_with = "ser_opt_time")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cruise_time: Option<f64>,
    /// Distance covered while accelerating (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_distance: Option<f64>,
    /// Monomial a_0..a_m of ü(t) = Σ a_k t^k, t in seconds (Eq. 5): output only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coefficients: Option<Vec<f64>>,
    /// The basis of `basis_coefficients`.
    pub basis: String,
    /// Legendre coefficients of ü(s), s = t/τ: the full-precision design.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub basis_coefficients: Option<Vec<f64>>,
    /// On a hoisting plant, what the design is made for: `aware` (exact for l(t), two
    /// stages), `start` (exact at l(0)) or `mean` (exact at (l₀ + l_end)/2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hoist: Option<String>,
    /// A hoist-aware design's deceleration stage, with its own coefficients (one more than
    /// the acceleration stage's): ü = −Σ c_k P̃_k((t − T + τ)/τ) on [T − τ, T].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deceleration: Option<StageOut>,
    /// Exact max |ü| (m/s²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_acceleration: Option<f64>,
    /// Exact max |u⃛| (m/s³) over the stages' interiors: the max of dü/ds over s ∈ [0, 1]
    /// from the roots of its derivative, divided by τ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_jerk: Option<f64>,
    /// `true` for an unsmooth design: its ü steps at the stage ends (an unbounded jerk there,
    /// outside `max_abs_jerk`).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub jerk_steps: bool,
    /// How |ü| ≤ a_max was assured.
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
    /// The simulated check.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub check: Option<CheckOut>,
    /// First and last feasible T on the grid (with `scan`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feasible_range: Option<[f64; 2]>,
    /// What the τ search saw.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_search: Option<TauSearchOut>,
    /// The solver's report (designs with free coefficients).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solver: Option<SolverOut>,
    /// The objective's own measure at the solution.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective_value: Option<f64>,
    /// Robustness sweeps (with a `robustness` block).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robustness: Option<RobustnessOut>,
}

/// Compares with the JSON spelling (`status == "ok"`).
impl PartialEq<&str> for DesignStatus {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

/// The time–robustness frontier (problem field `frontier`): every design as a family solved
/// at each τ of the range, the baselines as points, and the Pareto sets per parameter.
#[derive(Debug, Clone, Serialize)]
pub struct FrontierOut {
    /// The Vib% tolerance of the widths (the problem's `robustness.tolerance_pct`).
    pub tolerance_pct: f64,
    /// The τ values (s) every family is solved at.
    pub taus: Vec<f64>,
    /// One per design of the problem, in its order.
    pub families: Vec<FrontierFamily>,
    /// The problem's baselines as points.
    pub baselines: Vec<FrontierBaseline>,
    /// Per swept parameter, the points (families' `ok` ones and baselines) that no other point
    /// beats in both manoeuvre time (shorter or equal) and width (wider or equal), by T.
    pub pareto: ParetoOut,
}

/// One design of the problem, solved at every τ of the frontier.
#[derive(Debug, Clone, Serialize)]
pub struct FrontierFamily {
    /// The design's label.
    pub label: String,
    /// Its smoothness (`unsmooth`, `semismooth`, `smooth`).
    pub smoothness: String,
    /// What its extra degrees are spent on, as in the design's result.
    pub objective: String,
    /// Polynomial degrees beyond the minimal count.
    pub extra_degrees: usize,
    /// One per τ of the frontier, ascending.
    pub points: Vec<FrontierPoint>,
    /// The τ (s) where the family is feasible, as [first, last] of each run of consecutive
    /// frontier τ whose point is not `infeasible`.
    pub feasible_intervals: Vec<[f64; 2]>,
}

/// One (family, τ) point.
#[derive(Debug, Clone, Serialize)]
pub struct FrontierPoint {
    /// τ (s), the acceleration stage's duration.
    pub tau: f64,
    /// As a design's: `ok`, `infeasible` or `check_failed` (with `reason`).
    pub status: DesignStatus,
    /// Why the point is infeasible or failed its check.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// T = 2τ + t_c = τ + d/v_f (s).
    #[serde(serialize_with = "ser_opt_time")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub manoeuvre_time: Option<f64>,
    /// The basis of `basis_coefficients`.
    pub basis: String,
    /// The solution: ü on the acceleration stage in the basis.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub basis_coefficients: Option<Vec<f64>>,
    /// Exact max |ü| (m/s²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_acceleration: Option<f64>,
    /// Exact max |u⃛| (m/s³) over the stages' interiors, as a design's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_jerk: Option<f64>,
    /// `true` for an unsmooth family: ü steps at the stage ends.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub jerk_steps: bool,
    /// Nonlinear Vib% of TORB on the nominal simulation plant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vib_pct_of_torb: Option<f64>,
    /// Where the command ends (points with a command): `distance_error_m`, `end_velocity`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub check: Option<EndCheck>,
    /// Widths of the `robustness` sweeps (points with a command).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub widths: Option<Widths>,
}

/// The widths of the tolerance band around nominal of each 1-D sweep (fraction of nominal).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Widths {
    /// Of the depth sweep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
    /// Of the cable-length sweep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cable_length: Option<f64>,
    /// Of the frequency sweep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frequency: Option<f64>,
    /// Of the hoist-end sweep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hoist_end: Option<f64>,
    /// The parameters whose band reaches an end of the sweep (the width is a lower bound).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub open: Vec<String>,
}

/// A baseline of the frontier: its manoeuvre time and widths (from its `robustness`).
#[derive(Debug, Clone, Serialize)]
pub struct FrontierBaseline {
    /// The shaper (`zv`, `zvd`, …).
    pub label: String,
    /// Its T (s).
    #[serde(serialize_with = "ser_time")]
    pub manoeuvre_time: f64,
    /// Its widths.
    pub widths: Widths,
}

/// The Pareto sets of a frontier, per swept parameter.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ParetoOut {
    /// Of the depth widths.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<Vec<ParetoPoint>>,
    /// Of the cable-length widths.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cable_length: Option<Vec<ParetoPoint>>,
    /// Of the frequency widths.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frequency: Option<Vec<ParetoPoint>>,
    /// Of the hoist-end widths.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hoist_end: Option<Vec<ParetoPoint>>,
}

/// One point of a Pareto set: a family's (with its τ) or a baseline's (no τ).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParetoPoint {
    /// The family's or the baseline's label.
    pub label: String,
    /// τ (s) of a family's point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau: Option<f64>,
    /// T (s).
    #[serde(serialize_with = "ser_time")]
    pub manoeuvre_time: f64,
    /// The width of this set's parameter.
    pub width: f64,
}
