//! Plants: the suspended tank (Graham–Rodriguez sloshing modes coupled to the pendulum),
//! generic M, C, K, B matrices, decoupled modal data and the plain pendulum.
//!
//! Every plant yields its linear model M Θ̈ + C Θ̇ + K Θ = B ü (Eq. 1) and a right-hand side
//! of its nonlinear equations (the tank's Eq. 18; generic plants have none and use Eq. 1).
//! State vectors are x = [Θ; Θ̇] (2N entries).
//!
//! **The plant in one place.** Everything that differs by plant kind is a method of
//! [`PlantKind`], implemented once per kind in its own file (`tank.rs`, `modal.rs`,
//! `matrices.rs`, `pendulum.rs`); [`Plant`] is the closed set of kinds and forwards each method to its kind.
//! No code outside this folder matches on the kind. A new kind is its `problem::PlantSpec`
//! variant (and its validation), one file here implementing [`PlantKind`], and one line each
//! in [`Plant`], `each_kind!`, `into_plant!` and [`Plant::from_spec`].

use crate::problem::{PlantSpec, SimulationSpec};
use std::borrow::Cow;

pub mod hoist;
mod linear;
mod matrices;
mod modal;
mod nonlinear;
mod pendulum;
mod tank;

pub(crate) use linear::linear_rhs;
pub use linear::{LinearModel, StateSpace, UndampedModes};
pub use modal::ModalPlant;
pub(crate) use nonlinear::TankLanes;
pub use pendulum::PendulumPlant;
pub use tank::{TankParams, TankPlant, perturbed_tank};

/// Which physical quantity a sweep perturbs: the value is nominal × (1 + factor).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    /// Liquid depth h (tanks).
    Depth,
    /// Cable length l (tanks).
    CableLength,
    /// Every natural frequency: K → (1+f)² K, C → (1+f) C (same mode shapes and damping ratios).
    Frequency,
    /// The hoist's change of length: l_end → l₀ + (1+f)(l_end − l₀), l₀ kept (hoisting plants;
    /// [`hoist::Hoist::perturbed`]).
    HoistEnd,
}

impl Parameter {
    /// The name in problem and result files.
    pub fn name(self) -> &'static str {
        match self {
            Parameter::Depth => "depth",
            Parameter::CableLength => "cable_length",
            Parameter::Frequency => "frequency",
            Parameter::HoistEnd => "hoist_end",
        }
    }
}

/// Relative changes of the physical parameters a plant kind may carry: the value becomes
/// nominal × (1 + factor); a zero factor leaves its parameter bit for bit as it is, and a
/// kind without the parameter ignores its factor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Factors {
    /// Liquid depth h.
    pub depth: f64,
    /// Cable length l (on a hoisting plant the whole profile: l₀ and l_end).
    pub cable_length: f64,
    /// The hoist's change of length l_end − l₀ (hoisting plants, [`hoist::Hoist::perturbed`]).
    pub hoist_end: f64,
}

/// Everything a plant is built from, by value: two plants with equal keys have equal models
/// (prepared design data is cached under it). Compared as f64 (a NaN never matches).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantKey {
    /// The kind ([`PlantKind::kind`]).
    pub kind: &'static str,
    /// Every parameter, in the kind's own order.
    pub values: Vec<f64>,
}

/// The kind-specific part of a result file's `plant` summary: tanks fill every field, other
/// kinds leave what they lack `None`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct KindSummary {
    /// Lateral sloshing frequencies ω_i (rad/s, Eq. 26e).
    pub lateral_frequencies: Option<Vec<f64>>,
    /// The pendulum estimate sqrt(g / l_eff) (rad/s).
    pub pendulum_frequency: Option<f64>,
    /// Sloshing masses m_i (kg per unit depth, Eq. 26a).
    pub sloshing_masses: Option<Vec<f64>>,
    /// The liquid mass m_f (kg per unit depth).
    pub liquid_mass: Option<f64>,
}

/// What differs by plant kind: implemented once per kind in its own file under `plant/`.
/// Defaults serve a linear, time-invariant plant with no physical parameters.
pub trait PlantKind: Clone + Into<Plant> {
    /// The `kind` of the plant in problem and result files.
    fn kind(&self) -> &'static str;

    /// The linear model M, C, K, B (at rest; for a time-invariant plant at every t).
    fn linear(&self) -> &LinearModel;

    /// M, C, K, B at time t of a command of duration `duration` (s): the same model at every t
    /// for every plant kind so far (a hoisting plant's varies).
    fn linear_at(&self, _t: f64, _duration: f64) -> Cow<'_, LinearModel> {
        Cow::Borrowed(self.linear())
    }

    /// The times in (0, duration) where the model of [`PlantKind::linear_at`] has kinks: stage
    /// boundaries for an integrator (none for a time-invariant plant).
    fn model_kinks(&self, _duration: f64) -> Vec<f64> {
        Vec::new()
    }

    /// Whether the model is the same at every t ([`PlantKind::linear_at`]).
    fn is_time_invariant(&self) -> bool {
        true
    }

    /// The time-varying plant a command of duration `duration` flies, where the plant hoists
    /// (the pendulum, the tank): one interface, [`hoist::Hoisted`] (an `LtvModel` with the
    /// simulator's time-aware right-hand side and state jumps); `None`: time-invariant.
    fn hoisted(&self, _duration: f64) -> Option<hoist::Hoisted> {
        None
    }

    /// The plant at the hoist's end length l_end, without the hoist (the scale checks of the
    /// hoist's extreme lengths); every plant that does not hoist itself.
    fn at_end_length(&self) -> Plant {
        self.clone().into()
    }

    /// The plant designs are made on: a hoisting plant's at its length l(0), without the
    /// hoist (the design field `"hoist": "start"` of issue 22); every other plant itself.
    fn at_start_length(&self) -> Plant {
        self.clone().into()
    }

    /// The plant at the hoist's mean length l̄ = (l₀ + l_end)/2, without the hoist (the design
    /// field `"hoist": "mean"` of issue 22); every plant that does not hoist itself.
    fn at_mean_length(&self) -> Plant {
        self.clone().into()
    }

    /// The simulated plant: this one with `simulation.modes` / `damping_ratio` applied where
    /// the kind has them.
    fn simulation_plant(&self, _sim: &SimulationSpec) -> Plant {
        self.clone().into()
    }

    /// Whether a nonlinear model exists (else [`PlantKind::nonlinear_rhs`] is Eq. 1).
    fn has_nonlinear_model(&self) -> bool {
        false
    }

    /// Nonlinear right-hand side ẋ = f(x, ü); `ss` is the plant's own state space.
    #[inline]
    fn nonlinear_rhs(&self, ss: &StateSpace, x: &[f64], acc: f64, dx: &mut [f64]) {
        linear_rhs(ss, x, acc, dx)
    }

    /// What one simulation of this plant costs relative to a fixed-length plant of as many
    /// coordinates (the simulation work of `bounds`): 1 for every kind but a hoisting tank.
    fn simulation_cost_factor(&self) -> f64 {
        1.0
    }

    /// The undamped modes of the linear model.
    fn undamped_modes(&self) -> UndampedModes {
        self.linear().undamped_modes()
    }

    /// Frequencies used to weight velocities in the vibration amplitude (Eq. 25).
    fn vib_frequencies(&self) -> Vec<f64> {
        self.linear().natural_frequencies()
    }

    /// Damping ratio of each coordinate for the envelope amplitude.
    fn vib_damping_ratios(&self) -> Vec<f64>;

    /// Weights of each coordinate in Eq. 25.
    fn vib_weights(&self) -> Vec<f64> {
        vec![1.0; self.linear().coordinates()]
    }

    /// Whether the plant carries `parameter` (every plant scales its frequencies).
    fn has_parameter(&self, parameter: Parameter) -> bool {
        parameter == Parameter::Frequency
    }

    /// The plant rebuilt with the parameters it carries changed by `factors`.
    fn with_factors(&self, _factors: Factors) -> Plant {
        self.clone().into()
    }

    /// The plant with every natural frequency scaled by `s` (K → s² K, C → s C): by default a
    /// `matrices` plant of the scaled model (time-invariant: validation refuses frequency
    /// perturbations of a hoisting plant, whose frequencies change during the move).
    fn with_frequency_scale(&self, s: f64) -> Plant {
        Plant::Matrices(self.linear().scaled(s))
    }

    /// The plant with every damped mode's damping ratio set to `zeta` (unchanged where the
    /// kind has no damping ratio).
    fn with_damping_ratio(&self, _zeta: f64) -> Plant {
        self.clone().into()
    }

    /// Everything the plant is built from ([`PlantKey`]).
    fn key(&self) -> PlantKey;

    /// The kind-specific fields of the result file's plant summary.
    fn summary(&self) -> KindSummary {
        KindSummary::default()
    }

    /// `Some(n)` when coordinate 0 is the swing angle θ and 1..=n are sloshing modes q_i (the
    /// tank): its metrics, figures and trajectories show θ and Σ q_i.
    fn sloshing_modes(&self) -> Option<usize> {
        None
    }

    /// The coordinate that is the swing angle θ, where the kind has one (the tank's 0, the
    /// pendulum's 0): its metrics report the peak swing.
    fn swing_coordinate(&self) -> Option<usize> {
        self.sloshing_modes().map(|_| 0)
    }

    /// The response columns of a trajectory file (after t, u, u̇, ü).
    fn response_labels(&self) -> String {
        generic_response_labels(self.linear().coordinates())
    }

    /// The damping ratio the baselines' shapers are designed for on coupled mode `k`, with the
    /// problem field that gives it; `None`: ζ = 0.
    fn shaper_damping(&self, _k: usize) -> Option<(f64, String)> {
        None
    }

    /// The problem field that sets the stiffness, for messages.
    fn stiffness_path(&self) -> &'static str;

    /// The problem field that sets how the input excites the plant, for messages.
    fn excitation_path(&self) -> &'static str;

    /// What to change when the linear model has no positive definite stiffness.
    fn stiffness_advice(&self) -> String {
        "must give a positive definite stiffness".into()
    }
}

/// The response columns of a plant without named coordinates: the first coordinate and the sum
/// of the others.
fn generic_response_labels(n: usize) -> String {
    match n {
        1 => "x_1".to_string(),
        2 => "x_1,x_2".to_string(),
        _ => format!("x_1,sum_x_2_to_x_{n}"),
    }
}

/// The plant as the rest of psc sees it: one of the kinds, each a [`PlantKind`].
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // built once per problem, never copied in hot loops
pub enum Plant {
    /// A suspended liquid tank (nonlinear Eq. 18, linear Eq. 19).
    Tank(TankPlant),
    /// A linear model given by its matrices.
    Matrices(LinearModel),
    /// Decoupled modes ψ̈ + 2ζωψ̇ + ω²ψ = p ü.
    Modal(ModalPlant),
    /// A point mass on a cable: l θ̈ + 2ζω l θ̇ + g sin θ = ü cos θ.
    Pendulum(PendulumPlant),
}

/// `$body` with `$p` bound to the plant's kind, for every kind (the one match on the kind that
/// the forwarding methods share).
macro_rules! each_kind {
    ($plant:expr, $p:ident => $body:expr) => {
        match $plant {
            Plant::Tank($p) => $body,
            Plant::Matrices($p) => $body,
            Plant::Modal($p) => $body,
            Plant::Pendulum($p) => $body,
        }
    };
}

/// `From<kind> for Plant` for every kind.
macro_rules! into_plant {
    ($($variant:ident($ty:ty)),*) => {
        $(impl From<$ty> for Plant {
            fn from(p: $ty) -> Plant {
                Plant::$variant(p)
            }
        })*
    };
}

into_plant!(
    Tank(TankPlant),
    Matrices(LinearModel),
    Modal(ModalPlant),
    Pendulum(PendulumPlant)
);

/// Why a linear model has no positive stiffness ([`Plant::stiffness_fault`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum StiffnessFault {
    /// An entry of M, C, K or B is not finite (the scales overflow f64).
    NonFinite,
    /// M or K is not positive definite.
    NotPositiveDefinite,
    /// Natural frequency k is not finite and > 0.
    Frequency(usize, f64),
}

/// The plant's undamped modes (damping is left out: for the sensitivity objectives and the
/// closed-form rows of undamped plants).
pub fn undamped_modes(plant: &Plant) -> UndampedModes {
    each_kind!(plant, p => p.undamped_modes())
}

impl Plant {
    /// Builds the design plant from a spec that `problem::load_problem` validated (infallible:
    /// every rule the model relies on, e.g. a positive definite M, is checked there).
    ///
    /// ```
    /// use psc::internals::plant::Plant;
    /// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
    /// let problem = psc::internals::problem::load_problem(&text).unwrap();
    /// let plant = Plant::from_spec(&problem.plant);
    /// let tank = plant.as_tank().unwrap();
    /// // First lateral sloshing mode of the rectangular tank: ω² = g k tanh(k h), k = π/W.
    /// let k = std::f64::consts::PI / 0.25;
    /// assert!((tank.lateral_frequencies[0] - (9.81 * k * (k * 0.025).tanh()).sqrt()).abs() < 1e-12);
    /// // The coupled swing and sloshing frequencies (Eq. 2), as results/paper-table3.json records.
    /// let w = plant.vib_frequencies();
    /// assert!((w[0] - 3.796737521815259).abs() < 1e-9 && (w[1] - 7.6930732995818625).abs() < 1e-9);
    /// ```
    pub fn from_spec(spec: &PlantSpec) -> Plant {
        match spec {
            PlantSpec::SuspendedTank {
                container,
                liquid,
                cable_length,
                gravity,
                modes,
                hoist,
            } => TankPlant::new(TankParams::from_spec(
                container,
                liquid,
                *cable_length,
                *gravity,
                *modes,
            ))
            .with_hoist(hoist.as_ref().map(hoist::Hoist::from_spec))
            .into(),
            PlantSpec::Matrices { m, c, k, b } => matrices::from_spec(m, c.as_deref(), k, b).into(),
            PlantSpec::Modal {
                frequencies,
                damping_ratios,
                participation,
            } => ModalPlant::new(
                frequencies,
                damping_ratios.as_deref(),
                participation.as_deref(),
            )
            .into(),
            PlantSpec::Pendulum {
                cable_length,
                gravity,
                damping_ratio,
                hoist,
            } => PendulumPlant::new(*cable_length, *gravity, *damping_ratio)
                .with_hoist(hoist.as_ref().map(hoist::Hoist::from_spec))
                .into(),
        }
    }

    /// The tank, where the plant is one (for what only a tank has: the grey-box fit of its
    /// parameters, its energy).
    pub fn as_tank(&self) -> Option<&TankPlant> {
        match self {
            Plant::Tank(t) => Some(t),
            _ => None,
        }
    }

    /// The kind ([`PlantKind::kind`]): `suspended_tank`, `matrices`, `modal` or `pendulum`.
    pub fn kind(&self) -> &'static str {
        each_kind!(self, p => p.kind())
    }

    /// The simulated plant ([`PlantKind::simulation_plant`]).
    pub(crate) fn simulation_plant(&self, sim: &SimulationSpec) -> Plant {
        each_kind!(self, p => p.simulation_plant(sim))
    }

    /// The linear model M, C, K, B ([`PlantKind::linear`]).
    pub fn linear(&self) -> &LinearModel {
        each_kind!(self, p => p.linear())
    }

    /// M, C, K, B at time t of a command of duration `duration` ([`PlantKind::linear_at`]).
    pub fn linear_at(&self, t: f64, duration: f64) -> Cow<'_, LinearModel> {
        each_kind!(self, p => p.linear_at(t, duration))
    }

    /// The model's kinks in (0, duration) ([`PlantKind::model_kinks`]).
    pub fn model_kinks(&self, duration: f64) -> Vec<f64> {
        each_kind!(self, p => p.model_kinks(duration))
    }

    /// Whether the model is the same at every t ([`PlantKind::is_time_invariant`]).
    pub fn is_time_invariant(&self) -> bool {
        each_kind!(self, p => p.is_time_invariant())
    }

    /// The plant at its start length, without a hoist ([`PlantKind::at_start_length`]).
    pub fn at_start_length(&self) -> Plant {
        each_kind!(self, p => p.at_start_length())
    }

    /// The plant at the hoist's mean length, without a hoist ([`PlantKind::at_mean_length`]).
    pub fn at_mean_length(&self) -> Plant {
        each_kind!(self, p => p.at_mean_length())
    }

    /// The hoisted plant of a command of duration `duration` ([`PlantKind::hoisted`]).
    pub fn hoisted(&self, duration: f64) -> Option<hoist::Hoisted> {
        each_kind!(self, p => p.hoisted(duration))
    }

    /// The plant at the hoist's end length, without a hoist ([`PlantKind::at_end_length`]).
    pub fn at_end_length(&self) -> Plant {
        each_kind!(self, p => p.at_end_length())
    }

    /// One simulation's cost relative to a fixed-length plant ([`PlantKind::simulation_cost_factor`]).
    pub(crate) fn simulation_cost_factor(&self) -> f64 {
        each_kind!(self, p => p.simulation_cost_factor())
    }

    /// Number of coordinates N.
    pub fn coordinates(&self) -> usize {
        self.linear().coordinates()
    }

    /// Whether a nonlinear model exists ([`PlantKind::has_nonlinear_model`]).
    pub(crate) fn has_nonlinear_model(&self) -> bool {
        each_kind!(self, p => p.has_nonlinear_model())
    }

    /// Frequencies used to weight velocities in the vibration amplitude (Eq. 25): the coupled
    /// natural frequencies (ascending) for tanks and matrices, each mode's own ω for modal plants.
    pub fn vib_frequencies(&self) -> Vec<f64> {
        each_kind!(self, p => p.vib_frequencies())
    }

    /// Whether the linear model has positive stiffness: finite entries, M and K positive
    /// definite and every natural frequency finite and > 0 (what a rest-to-rest design and
    /// Eq. 25 need).
    pub(crate) fn has_positive_stiffness(&self) -> bool {
        self.stiffness_fault().is_none()
    }

    /// What keeps the linear model from positive stiffness, if anything (the one diagnosis
    /// behind [`Plant::has_positive_stiffness`] and the input bounds' messages).
    pub(crate) fn stiffness_fault(&self) -> Option<StiffnessFault> {
        let l = self.linear();
        let finite = |m: &nalgebra::DMatrix<f64>| m.iter().all(|x| x.is_finite());
        if !(finite(&l.m) && finite(&l.k) && finite(&l.c) && l.b.iter().all(|x| x.is_finite())) {
            return Some(StiffnessFault::NonFinite);
        }
        if l.k.clone().cholesky().is_none() || l.m.clone().cholesky().is_none() {
            return Some(StiffnessFault::NotPositiveDefinite);
        }
        let w = self.vib_frequencies();
        w.iter()
            .position(|x| !(x.is_finite() && *x > 0.0))
            .map(|k| StiffnessFault::Frequency(k, w[k]))
    }

    /// Damping ratio of each coordinate for the envelope amplitude: a modal plant's own; a
    /// tank's liquid damping for each q_i and 0 for θ (the pendulum is undamped); for `matrices`
    /// the coordinate's own C_kk / (2 sqrt(K_kk M_kk)), capped below 1.
    pub(crate) fn vib_damping_ratios(&self) -> Vec<f64> {
        each_kind!(self, p => p.vib_damping_ratios())
    }

    /// Weights of each coordinate in Eq. 25: 1 for θ, 1/h for each q_i of a tank; 1 otherwise.
    pub(crate) fn vib_weights(&self) -> Vec<f64> {
        each_kind!(self, p => p.vib_weights())
    }

    /// Nonlinear right-hand side ẋ = f(x, ü): Eq. 18a/18b for a tank, Eq. 1 otherwise.
    #[inline]
    pub(crate) fn nonlinear_rhs(&self, ss: &StateSpace, x: &[f64], acc: f64, dx: &mut [f64]) {
        each_kind!(self, p => p.nonlinear_rhs(ss, x, acc, dx))
    }

    /// Whether the plant carries `parameter` ([`PlantKind::has_parameter`]): depth and cable
    /// length on tanks, the frequencies everywhere.
    pub fn has_parameter(&self, parameter: Parameter) -> bool {
        each_kind!(self, p => p.has_parameter(parameter))
    }

    /// The plant rebuilt with relative parameter changes ([`PlantKind::with_factors`]).
    pub fn with_factors(&self, factors: Factors) -> Plant {
        each_kind!(self, p => p.with_factors(factors))
    }

    /// The plant with one parameter perturbed by a relative `factor` (depth, cable length and
    /// the hoist's end: where the kind has them, else unchanged; frequency: every plant).
    ///
    /// ```
    /// use psc::internals::{plant::{Parameter, Plant}, problem::PlantSpec};
    /// let plant = Plant::from_spec(&PlantSpec::Modal {
    ///     frequencies: vec![2.0, 5.0], damping_ratios: None, participation: None });
    /// let w = plant.perturbed(Parameter::Frequency, 0.1).vib_frequencies();
    /// assert!((w[0] - 2.2).abs() < 1e-12 && (w[1] - 5.5).abs() < 1e-12);
    /// // depth and cable length exist on tanks only: other plants are unchanged
    /// assert_eq!(plant.perturbed(Parameter::Depth, 0.1).vib_frequencies(), vec![2.0, 5.0]);
    /// ```
    pub fn perturbed(&self, parameter: Parameter, factor: f64) -> Plant {
        match parameter {
            Parameter::Depth => self.with_factors(Factors {
                depth: factor,
                ..Factors::default()
            }),
            Parameter::CableLength => self.with_factors(Factors {
                cable_length: factor,
                ..Factors::default()
            }),
            Parameter::HoistEnd => self.with_factors(Factors {
                hoist_end: factor,
                ..Factors::default()
            }),
            Parameter::Frequency => each_kind!(self, p => p.with_frequency_scale(1.0 + factor)),
        }
    }

    /// The plant with every damped mode's damping ratio set to `zeta`
    /// ([`PlantKind::with_damping_ratio`]).
    pub fn with_damping_ratio(&self, zeta: f64) -> Plant {
        each_kind!(self, p => p.with_damping_ratio(zeta))
    }

    /// Everything the plant is built from ([`PlantKey`]).
    pub fn key(&self) -> PlantKey {
        each_kind!(self, p => p.key())
    }

    /// The kind-specific fields of the result file's plant summary.
    pub fn summary(&self) -> KindSummary {
        each_kind!(self, p => p.summary())
    }

    /// `Some(n)`: coordinate 0 is θ and 1..=n are sloshing modes ([`PlantKind::sloshing_modes`]).
    pub fn sloshing_modes(&self) -> Option<usize> {
        each_kind!(self, p => p.sloshing_modes())
    }

    /// The swing angle's coordinate ([`PlantKind::swing_coordinate`]).
    pub fn swing_coordinate(&self) -> Option<usize> {
        each_kind!(self, p => p.swing_coordinate())
    }

    /// The response columns of a trajectory file ([`PlantKind::response_labels`]).
    pub fn response_labels(&self) -> String {
        each_kind!(self, p => p.response_labels())
    }

    /// The baselines' damping ratio on mode `k` and its field ([`PlantKind::shaper_damping`]).
    pub(crate) fn shaper_damping(&self, k: usize) -> Option<(f64, String)> {
        each_kind!(self, p => p.shaper_damping(k))
    }

    /// The field that sets the stiffness ([`PlantKind::stiffness_path`]).
    pub(crate) fn stiffness_path(&self) -> &'static str {
        each_kind!(self, p => p.stiffness_path())
    }

    /// The field that sets the excitation ([`PlantKind::excitation_path`]).
    pub(crate) fn excitation_path(&self) -> &'static str {
        each_kind!(self, p => p.excitation_path())
    }

    /// What to change when K is not positive definite ([`PlantKind::stiffness_advice`]).
    pub(crate) fn stiffness_advice(&self) -> String {
        each_kind!(self, p => p.stiffness_advice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The labels of a plant without named coordinates, by count.
    #[test]
    fn generic_labels_name_the_first_coordinate_and_the_rest() {
        assert_eq!(generic_response_labels(1), "x_1");
        assert_eq!(generic_response_labels(2), "x_1,x_2");
        assert_eq!(generic_response_labels(4), "x_1,sum_x_2_to_x_4");
    }

    /// Today's plants are time-invariant and kink-free: the model at any t is the model.
    #[test]
    fn todays_plants_are_time_invariant() {
        let plants = [
            Plant::from(TankPlant::new(TankParams::paper(2))),
            Plant::from(ModalPlant::new(&[2.0, 5.0], None, None)),
        ];
        for p in &plants {
            assert!(p.is_time_invariant());
            assert!(p.model_kinks(3.0).is_empty());
            let (a, b) = (p.linear_at(1.7, 3.0), p.linear());
            assert_eq!(a.k, b.k);
            assert_eq!(a.m, b.m);
        }
    }
}
