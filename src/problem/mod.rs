//! Problem files: the JSON schema (SI units everywhere) and its validation.
//!
//! Parsing is strict: unknown fields are rejected, and every error names the JSON
//! path, the value found and what is allowed. `load_problem` is the one entry point; it
//! returns a [`ValidProblem`], what a run takes.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Default gravitational acceleration (m/s²).
pub(crate) const DEFAULT_GRAVITY: f64 = 9.81;
/// Default output sample step of the simulator (s): the paper's actuator sampling.
pub(crate) const DEFAULT_DT: f64 = 0.01;
/// Default grid for the τ search (s).
pub const DEFAULT_TAU_GRID: f64 = 0.01;
/// Most sloshing modes a tank plant may retain.
pub(crate) const MAX_MODES: usize = 20;
/// Most coordinates of a `matrices` or `modal` plant.
pub(crate) const MAX_COORDINATES: usize = 40;
/// Most extra polynomial degrees of a design.
pub(crate) const MAX_EXTRA_DEGREES: usize = 24;
/// Largest problem file (bytes): refused before it is read.
pub(crate) const MAX_FILE_BYTES: u64 = 4 << 20;
/// Most designs in one problem.
pub(crate) const MAX_DESIGNS: usize = 200;
/// Most output samples T/dt of TORB (the longest design and shaper stay within a few times it).
pub(crate) const MAX_TORB_SAMPLES: f64 = 200_000.0;
/// Most candidates of a τ search, (d/v_f − v_f/a_max) / tau_grid.
pub(crate) const MAX_TAU_CANDIDATES: f64 = 20_000.0;
/// Largest ρ̄·T: the fastest rate of the plant (ω_max + ‖L⁻¹CL⁻ᵀ‖_F, rad/s) times TORB's
/// manoeuvre time. It bounds the integrator's steps (a few per radian) and the quadrature panels.
pub(crate) const MAX_STIFFNESS_NUMBER: f64 = 1e5;
/// Smallest ω_min·T: a mode whose period exceeds ~600 manoeuvre times is a rigid-body motion to
/// the command, and its Vib.Amp (ψ̇/ω) overflows.
pub(crate) const MIN_SLOWNESS_NUMBER: f64 = 1e-2;
/// Largest robustness work per problem: (designs + baselines) × sweep and grid points.
pub(crate) const MAX_ROBUSTNESS_UNITS: usize = 100_000;
/// Largest robustness time per problem in coordinate simulations (`bounds::check_work`:
/// (commands + 1) × units × simulated coordinates): one nonlinear simulation costs 17–26 µs
/// per coordinate on n = 20 (N = 21: 1000 Monte Carlo samples of one design, 2000
/// simulations, 0.70 s of CPU with `--threads 1` here, 1.1 s on a loaded machine) and ~19 µs
/// at N = 6, so the cap is 40–60 s on one core (README, "What each option costs"). n = 20 with
/// 10⁵ Monte Carlo samples of one design (~110 s) is refused.
pub(crate) const MAX_SIMULATION_WORK: f64 = 2.4e6;
/// Largest design work per problem in solve units (`search::solve_cost`: band samples ×
/// coordinates × free coefficients² per solve, summed over every solve the τ policies and the
/// frontier may make): about 60 s on one core at the ≤ 4 µs per unit measured on minimax
/// designs, frontiers and τ searches (README, "What each option costs").
pub(crate) const MAX_DESIGN_WORK: f64 = 1.5e7;

/// The JSON Schema (draft 2020-12) of problem files, generated from the types that parse them.
/// It checks structure and types; the numeric and physical rules are validation's.
pub(crate) fn json_schema() -> String {
    let schema = schemars::schema_for!(Problem);
    serde_json::to_string_pretty(&schema).unwrap_or_default()
}

/// The Monte Carlo CSV's columns before the commands' (design labels may not take them).
pub(crate) const MONTE_CARLO_COLUMNS: [&str; 4] =
    ["sample", "depth_factor", "cable_factor", "damping_ratio"];

/// The Monte Carlo CSV's column after [`MONTE_CARLO_COLUMNS`] where `hoist_end` is drawn
/// (design labels may not take it either).
pub(crate) const HOIST_END_COLUMN: &str = "hoist_end_factor";

/// A design label as part of a file name: characters outside [A-Za-z0-9._-] become '_'.
pub(crate) fn label_file_part(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The export settings of a design: its own `export`, else the problem's.
pub(crate) fn export_of<'a>(p: &'a Problem, d: &'a DesignSpec) -> Option<&'a ExportSpec> {
    d.export.as_ref().or(p.export.as_ref())
}

/// Smallest and largest `export.rate_hz` (Hz).
pub(crate) const EXPORT_RATE_HZ: [f64; 2] = [1.0, 100_000.0];
/// Most rows T·rate_hz of one exported trajectory.
pub(crate) const MAX_EXPORT_SAMPLES: f64 = 1_000_000.0;

/// `"export": {"rate_hz": 1000}`: the command and the simulated response sampled at t_k = k /
/// rate_hz for the experiment (problem-wide, or per design, the design's overriding).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExportSpec {
    /// Sample rate (Hz), in `EXPORT_RATE_HZ`.
    pub rate_hz: f64,
}

/// One problem file.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Problem {
    /// Output file stem: `<name>.json`, `<name>.md`, …
    pub name: String,
    /// Free text, copied nowhere (for the reader of the file).
    #[serde(default)]
    pub description: Option<String>,
    /// The design plant.
    pub plant: PlantSpec,
    /// The jib kinematics.
    pub limits: Limits,
    /// How commands are simulated (default: the design plant, dt = 0.01 s).
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// The commands to design.
    #[serde(default)]
    pub designs: Vec<DesignSpec>,
    /// Sweeps of Vib% of TORB against parameter changes.
    #[serde(default)]
    pub robustness: Option<RobustnessSpec>,
    /// Classical shapers applied to the bang–coast–bang command: a name ("zv", "mzv", "zvd",
    /// "zvdd", "ei", "2hump_ei", "3hump_ei") designed on every coupled mode, or
    /// `{"kind": "zvd", "modes": [0], "label": "zvd-swing"}` on chosen modes.
    #[serde(default)]
    #[schemars(schema_with = "baselines_schema")]
    pub baselines: Vec<BaselineSpec>,
    /// What "checked" means for a design.
    #[serde(default)]
    pub check: CheckSpec,
    /// Sampled trajectories of every design with a solution (`<name>-<label>-trajectory.csv`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export: Option<ExportSpec>,
    /// How residual states are measured: `"eq25"` (default, the paper's Eq. 25) or
    /// `"envelope"` (phase-independent on damped modes).
    #[serde(default, skip_serializing_if = "is_default_amplitude")]
    pub amplitude: Amplitude,
    /// The time–robustness frontier: every design solved at each τ of a range, with the widths
    /// of the `robustness` sweeps at each point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frontier: Option<FrontierSpec>,
}

/// One `baselines` entry: `"zvd"` (the shaper on every coupled mode, labelled `zvd`) or
/// `{"kind": "zvd", "modes": [0], "label": "zvd-swing"}`.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum BaselineSpec {
    /// A shaper name: convolved over every coupled mode, labelled by its name.
    Name(String),
    /// A shaper on chosen modes, with its own label.
    Chosen(BaselineChoice),
}

/// `{"kind": "zvd", "modes": [0], "label": "zvd-swing"}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BaselineChoice {
    /// The shaper: "zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei".
    pub kind: String,
    /// The modes it is designed on (0-based over the coupled modes, as `fictitious.modes`
    /// counts them: ascending frequency for tanks and matrices, listing order for modal
    /// plants); default every mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modes: Option<Vec<usize>>,
    /// Its label in the results (default: the kind).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// On a hoisting plant, the length whose frequencies the shaper is designed at: `mean`
    /// ((l₀ + l_end)/2, the default) or `start` (l(0)); only there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hoist: Option<HoistDesign>,
}

impl<'de> Deserialize<'de> for BaselineSpec {
    /// A string or an object; an object's own error (an unknown field, a wrong type) is
    /// kept rather than serde's "did not match any variant".
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::String(s) => Ok(BaselineSpec::Name(s)),
            v @ serde_json::Value::Object(_) => serde_json::from_value(v)
                .map(BaselineSpec::Chosen)
                .map_err(D::Error::custom),
            _ => Err(D::Error::custom(
                "must be a shaper name or {\"kind\": ..., \"modes\": [...], \"label\": ...}",
            )),
        }
    }
}

impl From<&str> for BaselineSpec {
    fn from(name: &str) -> Self {
        BaselineSpec::Name(name.into())
    }
}

impl BaselineSpec {
    /// The shaper's name.
    pub fn kind(&self) -> &str {
        match self {
            BaselineSpec::Name(s) => s,
            BaselineSpec::Chosen(c) => &c.kind,
        }
    }

    /// The chosen modes; `None`: every mode.
    pub fn modes(&self) -> Option<&[usize]> {
        match self {
            BaselineSpec::Name(_) => None,
            BaselineSpec::Chosen(c) => c.modes.as_deref(),
        }
    }

    /// The `hoist` it names, where it names one.
    pub fn hoist(&self) -> Option<HoistDesign> {
        match self {
            BaselineSpec::Name(_) => None,
            BaselineSpec::Chosen(c) => c.hoist,
        }
    }

    /// The label in the results: the given one, or the kind.
    pub fn label(&self) -> &str {
        match self {
            BaselineSpec::Chosen(BaselineChoice { label: Some(l), .. }) => l,
            _ => self.kind(),
        }
    }
}

/// The shaper names `baselines` accepts (the schema's enumeration; `command::shapers` parses
/// exactly these).
pub const BASELINE_NAMES: [&str; 7] = ["zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei"];

fn baselines_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "type": "array",
        "items": {"oneOf": [
            {"type": "string", "enum": BASELINE_NAMES},
            {"type": "object",
             "properties": {
                 "kind": {"type": "string", "enum": BASELINE_NAMES},
                 "modes": {"type": "array", "items": {"type": "integer", "minimum": 0}},
                 "label": {"type": "string"}
             },
             "required": ["kind"],
             "additionalProperties": false}
        ]},
        "default": []
    })
}

/// Most τ points of a frontier.
pub(crate) const MAX_FRONTIER_POINTS: usize = 201;

/// `"frontier": {"tau": {"range": [1.3, 2.0], "points": 15}}`: every design of the problem is a
/// family (its smoothness, extra degrees, objective) solved at each τ of the range; each
/// feasible point gets its manoeuvre time and the widths of the problem's 1-D `robustness`
/// sweeps. Baselines enter as points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrontierSpec {
    /// The τ values.
    pub tau: FrontierTauSpec,
}

/// The τ values of a frontier: `points` evenly spaced over `range` (s), both ends included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrontierTauSpec {
    /// [first, last] τ (s).
    pub range: [f64; 2],
    /// Number of τ values, in [2, 201].
    #[schemars(range(min = 2, max = MAX_FRONTIER_POINTS))]
    #[serde(deserialize_with = "count::count")]
    pub points: usize,
}

impl FrontierTauSpec {
    /// The τ values (s): evenly spaced, rounded to 1e-9 s so that 1.3 + k·0.05 reads 1.35.
    pub fn taus(&self) -> Vec<f64> {
        let [a, b] = self.range;
        (0..self.points)
            .map(|i| {
                let t = a + (b - a) * i as f64 / (self.points - 1) as f64;
                (t * 1e9).round() / 1e9
            })
            .collect()
    }
}

fn is_default_amplitude(a: &Amplitude) -> bool {
    *a == Amplitude::Eq25
}

/// How the residual state at T is turned into one vibration amplitude (problem field
/// `amplitude`). Both agree exactly on undamped coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Amplitude {
    /// Eq. 25: Σ_k w_k sqrt(x_k² + (ẋ_k/ω_k)²). On a damped coordinate it depends on the phase
    /// of the free decay it samples (by up to sqrt((1+ζ)/(1−ζ))).
    #[default]
    Eq25,
    /// The phase-independent amplitude of a damped free oscillation x = A e^{−ζωt} cos(ω_d t − φ):
    /// Σ_k w_k sqrt(x_k² + ((ẋ_k + ζ_k ω_k x_k)/ω_d,k)²), ω_d = ω sqrt(1 − ζ²), with ζ_k from
    /// `Plant::vib_damping_ratios`.
    Envelope,
}

/// The plant, tagged by `"kind"`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PlantSpec {
    /// Container on a rigid cable with Graham–Rodriguez sloshing modes (Eq. 18, 19, 26).
    SuspendedTank {
        /// The container.
        container: Container,
        /// The liquid.
        liquid: Liquid,
        /// Cable length l (m), jib to container top.
        cable_length: f64,
        /// Gravity g (m/s²), default 9.81.
        #[serde(default = "default_gravity")]
        gravity: f64,
        /// Retained sloshing modes n (N = n + 1 coordinates).
        #[serde(default = "default_modes", deserialize_with = "count::count")]
        #[schemars(range(min = 1, max = MAX_MODES))]
        modes: usize,
        /// The hoist during each command (issue 22), none by default.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        hoist: Option<HoistSpec>,
    },
    /// Generic M Θ̈ + C Θ̇ + K Θ = B ü (Eq. 1).
    Matrices {
        /// Mass matrix M (`"M"`), symmetric positive definite.
        #[serde(rename = "M")]
        m: Vec<Vec<f64>>,
        /// Damping matrix C (`"C"`), default zero.
        #[serde(rename = "C", default)]
        c: Option<Vec<Vec<f64>>>,
        /// Stiffness matrix K (`"K"`), symmetric positive definite.
        #[serde(rename = "K")]
        k: Vec<Vec<f64>>,
        /// Input vector B (`"B"`).
        #[serde(rename = "B")]
        b: Vec<f64>,
    },
    /// Decoupled modes ψ̈ + 2ζωψ̇ + ω²ψ = p ü.
    Modal {
        /// Natural frequencies ω (rad/s).
        frequencies: Vec<f64>,
        /// Damping ratios ζ, default zero.
        #[serde(default)]
        damping_ratios: Option<Vec<f64>>,
        /// Participation factors p, default one.
        #[serde(default)]
        participation: Option<Vec<f64>>,
    },
    /// A point mass on a rigid cable of fixed length: l θ̈ + 2ζω l θ̇ + g sin θ = ü cos θ,
    /// ω = sqrt(g/l) (the load at u − l sin θ, the tank's convention).
    Pendulum {
        /// Cable length l (m), pivot to the point mass.
        cable_length: f64,
        /// Gravity g (m/s²), default 9.81.
        #[serde(default = "default_gravity")]
        gravity: f64,
        /// Damping ratio ζ of the swing, default zero (c = 2ζω).
        #[serde(default)]
        damping_ratio: f64,
        /// The hoist during each command (issue 22), none by default.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        hoist: Option<HoistSpec>,
    },
}

/// A hoist of the cable during each command (`plant.hoist`): the length goes from the plant's
/// `cable_length` l₀ to `to` as l(t) = l₀ + (to − l₀)·shape((t/T − start)/duration), with
/// `start` and `duration` fractions of that command's manoeuvre time T.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HoistSpec {
    /// End length l_end (m), > 0 and inside the plant's bounds for its cable length.
    pub to: f64,
    /// Start as a fraction of T, in [0, 1), default 0.
    #[serde(default)]
    pub start: f64,
    /// Duration as a fraction of T, in (0, 1] with start + duration ≤ 1, default 1.
    #[serde(default = "default_hoist_duration")]
    pub duration: f64,
    /// The time law, default smooth.
    #[serde(default)]
    pub shape: HoistShapeSpec,
}

/// The time law of a hoist (`plant.hoist.shape`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HoistShapeSpec {
    /// The quintic 10σ³ − 15σ⁴ + 6σ⁵: zero rate and acceleration at both ends.
    #[default]
    Smooth,
    /// Constant rate: kinks at both ends where l̈ is impulsive.
    Linear,
}

fn default_hoist_duration() -> f64 {
    1.0
}

/// The container of a suspended tank.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Container {
    /// Width W (m), in the direction of motion.
    pub width: f64,
    /// Height H (m).
    pub height: f64,
    /// Mass m_c (kg).
    pub mass: f64,
    /// Moment of inertia I_c about its own centre of mass (kg m²).
    pub inertia: f64,
}

/// The liquid in the container.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Liquid {
    /// Filling depth h (m).
    pub depth: f64,
    /// Density ρ (kg/m³).
    pub density: f64,
    /// Liquid damping ratio ζ of every sloshing mode.
    #[serde(default)]
    pub damping_ratio: f64,
}

/// Jib kinematics.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Travel distance d (m).
    pub distance: f64,
    /// Cruise velocity v_f (m/s).
    pub max_velocity: f64,
    /// Acceleration bound a_max (m/s²).
    pub max_acceleration: f64,
    /// Optional jerk bound j_max (m/s³): |u⃛| ≤ j_max over both stages, enforced like a_max
    /// (smooth and semismooth designs only: an unsmooth ü steps at the stage ends, where its
    /// jerk is unbounded). j_max / (a_max²/v_f) in [1e-6, 1e6].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_jerk: Option<f64>,
}

#[cfg(test)]
impl Limits {
    /// The paper's limits (d = 0.6 m, v_f = 0.3 m/s, a_max = 0.9 m/s², no jerk bound).
    pub(crate) fn paper() -> Limits {
        Limits {
            distance: 0.6,
            max_velocity: 0.3,
            max_acceleration: 0.9,
            max_jerk: None,
        }
    }
}

/// How commands are simulated (problem field `simulation`).
#[derive(Debug, Clone, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Sloshing modes of the simulated tank (default: the design plant's).
    #[serde(default, deserialize_with = "count::option")]
    #[schemars(range(min = 1, max = MAX_MODES))]
    pub modes: Option<usize>,
    /// Output sample step (s), default 0.01.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Integrator relative tolerance, default 1e-10 (at most 1e-6).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Integrator absolute tolerance, default 1e-12 (at most 1e-6).
    #[serde(default)]
    pub atol: Option<f64>,
    /// Liquid damping ratio of the simulated tank (default: the design plant's).
    #[serde(default)]
    pub damping_ratio: Option<f64>,
}

/// What "checked" means for a design.
#[derive(Debug, Clone, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    /// Largest nonlinear Vib% of TORB on the design plant before a design is `check_failed` (default 5).
    #[serde(default)]
    pub max_vib_pct: Option<f64>,
    /// Largest linear residual relative to TORB's (default 1e-6).
    #[serde(default)]
    pub max_linear_residual: Option<f64>,
}

/// Which boundary rows a PSC satisfies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Smoothness {
    /// Eq. 20–21: rest-to-rest rows and the velocity row.
    Unsmooth,
    /// Adds ü(0) = ü(τ) = 0 (Eq. 22).
    Semismooth,
    /// Adds zero jerk at both ends (Eq. 23).
    Smooth,
}

impl Smoothness {
    /// Boundary rows beyond the velocity row.
    pub fn boundary_rows(self) -> usize {
        match self {
            Smoothness::Unsmooth => 0,
            Smoothness::Semismooth => 2,
            Smoothness::Smooth => 4,
        }
    }
    /// The name in problem and result files.
    pub fn name(self) -> &'static str {
        match self {
            Smoothness::Unsmooth => "unsmooth",
            Smoothness::Semismooth => "semismooth",
            Smoothness::Smooth => "smooth",
        }
    }
}

/// `"tau": 1.23` (seconds), `"tau": "min"` or `"tau": "exact_min"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum TauSpec {
    /// A fixed τ (s).
    Seconds(f64),
    /// A τ search.
    Keyword(TauKeyword),
}

/// The τ searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TauKeyword {
    /// The smallest feasible τ on the grid.
    Min,
    /// The smallest feasible τ to 1e-9 s: the grid's bracket refined by bisection.
    ExactMin,
}

/// One command to design (problem field `designs[]`).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Unique label: the design's name in every output.
    pub label: String,
    /// Unsmooth, semismooth or smooth.
    pub smoothness: Smoothness,
    /// A fixed τ or the τ search.
    pub tau: TauSpec,
    /// Grid of the τ search (s), default 0.01.
    #[serde(default)]
    pub tau_grid: Option<f64>,
    /// Also report the feasible manoeuvre-time range on the grid (Table 4); with a fixed τ the
    /// design stays at that τ and the range is reported beside it.
    #[serde(default)]
    pub scan: bool,
    /// Polynomial degrees beyond the minimal 2N+1 / 2N+3 / 2N+5 coefficients.
    #[serde(default, deserialize_with = "count::count")]
    pub extra_degrees: usize,
    /// What the free coefficients minimise (default ∫ü² where there are any).
    #[serde(default)]
    pub objective: Option<ObjectiveSpec>,
    /// With `"tau": "min"` and a robustness objective: the 5% depth-band width to reach.
    #[serde(default)]
    pub width_target: Option<f64>,
    /// This design's sampled trajectory (overrides the problem's `export`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export: Option<ExportSpec>,
    /// On a hoisting plant: design for the hoist (`aware`, the default), at the start length
    /// l(0) (`start`) or at the mean length (l₀ + l_end)/2 (`mean`); every design is flown on
    /// the hoisted plant. Only allowed where `plant.hoist` changes the length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hoist: Option<HoistDesign>,
}

/// What a design on a hoisting plant is made for (`designs[i].hoist`, issue 22 item 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HoistDesign {
    /// Exact for l(t): two stages with their own coefficients on the LTV plant.
    #[default]
    Aware,
    /// Exact at the fixed start length l(0), flown on the hoist.
    Start,
    /// Exact at the fixed mean length (l₀ + l_end)/2, flown on the hoist.
    Mean,
}

impl HoistDesign {
    /// The name in problem and result files.
    pub fn name(self) -> &'static str {
        match self {
            HoistDesign::Aware => "aware",
            HoistDesign::Start => "start",
            HoistDesign::Mean => "mean",
        }
    }
}

/// Robust objectives (issue 3), tagged by `"kind"`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectiveSpec {
    /// Minimise ∫ü² dt (`"measure": "acceleration"`, default) or ∫(dü/dt)² dt (`"jerk"`).
    Energy {
        /// `"acceleration"` (default) or `"jerk"`.
        #[serde(default)]
        measure: Option<String>,
    },
    /// Minimise the derivative of the residual with respect to the modelled frequencies
    /// and/or physical parameters ("frequencies", "depth", "cable_length").
    Derivative {
        /// Default `["frequencies"]`.
        #[serde(default)]
        parameters: Option<Vec<String>>,
        /// Zero derivatives as equality rows instead of minimising them.
        #[serde(default)]
        as_rows: bool,
    },
    /// Zero (or ≤ v_tol) residual at ω_i(1 ± Δ) next to the chosen modes (0-based, default all).
    Fictitious {
        /// Relative spread Δ, default 0.1.
        #[serde(default = "default_delta")]
        delta: f64,
        /// The modes that get targets (0-based), default all.
        #[serde(default, deserialize_with = "count::option_list")]
        modes: Option<Vec<usize>>,
        /// Residual allowed at each target (0: equality rows).
        #[serde(default)]
        v_tol: f64,
    },
    /// Minimise max_t |Σ q_i(t)| over the manoeuvre; optional hard cap (m).
    PeakElevation {
        /// Hard cap on |Σ q_i| (m).
        #[serde(default)]
        max_surface: Option<f64>,
    },
    /// Minimise the worst Eq.-25-weighted residual over a band of depth and/or cable length (relative half-widths).
    Minimax {
        /// Relative half-width of the depth band.
        #[serde(default)]
        depth: Option<f64>,
        /// Relative half-width of the cable-length band.
        #[serde(default)]
        cable_length: Option<f64>,
        /// Samples per band.
        #[serde(default = "default_points", deserialize_with = "count::count")]
        points: usize,
    },
}

/// Sweeps of Vib% of TORB (issue 4).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobustnessSpec {
    /// Sweep of the liquid depth (tanks).
    #[serde(default)]
    pub depth: Option<SweepSpec>,
    /// Sweep of the cable length (tanks).
    #[serde(default)]
    pub cable_length: Option<SweepSpec>,
    /// Sweep of every natural frequency (not on a hoisting plant).
    #[serde(default)]
    pub frequency: Option<SweepSpec>,
    /// Sweep of the hoist's change of length (hoisting plants): l_end → l₀ + (1 + f)(l_end − l₀).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hoist_end: Option<SweepSpec>,
    /// Depth × cable-length grid (tanks).
    #[serde(default)]
    pub grid: Option<GridSpec>,
    /// The Vib% band of the widths, default 5.
    #[serde(default = "default_tolerance_pct")]
    pub tolerance_pct: f64,
    /// Random plants drawn around nominal (issue 12): statistics of Vib% of TORB.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub monte_carlo: Option<MonteCarloSpec>,
}

/// Most samples of `robustness.monte_carlo`.
pub(crate) const MAX_MONTE_CARLO_SAMPLES: usize = 100_000;
/// Largest relative standard deviation of a normal factor (truncated at ±3σ: the parameter
/// stays ≥ 10 % of nominal).
pub(crate) const MAX_NORMAL_SD: f64 = 0.3;
/// Largest relative half-width of a uniform factor (the parameter stays ≥ 10 % of nominal).
pub(crate) const MAX_UNIFORM_HALF_WIDTH: f64 = 0.9;
/// Largest damping ratio a Monte Carlo sample may draw.
pub(crate) const MAX_MONTE_CARLO_DAMPING: f64 = 0.5;

/// `"monte_carlo": {"samples": 2000, "seed": 7, "depth": {"normal": 0.1}, "cable_length":
/// {"uniform": 0.2}, "damping_ratio": {"uniform": [0.0, 0.02]}}`: every sample draws, from its
/// own stream of (seed, sample index), depth, cable length, damping ratio and the hoist's end
/// in that order.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Number of random plants, 1 to 100000.
    #[serde(deserialize_with = "count::count")]
    pub samples: usize,
    /// Seed of the generator (ChaCha8, one stream per sample).
    #[serde(deserialize_with = "count::count")]
    pub seed: u64,
    /// Relative spread of the liquid depth: nominal × (1 + factor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<Spread>,
    /// Relative spread of the cable length: nominal × (1 + factor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cable_length: Option<Spread>,
    /// Absolute range of the damping ratio (tank: every sloshing mode's; modal: every mode's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<RatioSpread>,
    /// Relative spread of the hoist's change of length l_end − l₀ (hoisting plants), drawn
    /// after the others.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hoist_end: Option<Spread>,
}

/// A relative factor: `{"normal": σ}` (truncated to ±3σ) or `{"uniform": w}` (on [−w, w]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Spread {
    /// Normal with this relative standard deviation σ, truncated to ±3σ.
    Normal(f64),
    /// Uniform on [−w, w] (relative half-width w).
    Uniform(f64),
}

/// An absolute value: `{"uniform": [a, b]}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum RatioSpread {
    /// Uniform on [a, b].
    Uniform([f64; 2]),
}

/// Relative factors: the parameter is nominal × (1 + factor).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Smallest and largest relative factor.
    pub range: [f64; 2],
    /// Evenly spaced factors over the range.
    #[serde(deserialize_with = "count::count")]
    pub points: usize,
}

/// A depth × cable-length grid of Vib% of TORB.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Depth factors.
    #[serde(deserialize_with = "count::count")]
    pub depth_points: usize,
    /// Cable-length factors.
    #[serde(deserialize_with = "count::count")]
    pub cable_points: usize,
    /// Relative depth range, default the depth sweep's or [-0.3, 0.3].
    #[serde(default)]
    pub depth_range: Option<[f64; 2]>,
    /// Relative cable range, default the cable sweep's or [-0.5, 0.5].
    #[serde(default)]
    pub cable_range: Option<[f64; 2]>,
}

fn default_gravity() -> f64 {
    DEFAULT_GRAVITY
}
fn default_modes() -> usize {
    1
}
fn default_delta() -> f64 {
    0.1
}
fn default_points() -> usize {
    7
}
fn default_tolerance_pct() -> f64 {
    5.0
}

mod checks;
mod count;
mod parse;
mod valid;
mod validate;
pub use parse::load_problem;
pub use valid::ValidProblem;
pub use validate::{validate_factors, validate_problem, validate_sampling};
