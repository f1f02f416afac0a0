//! What every Vib% is measured against: TORB (the unshaped bang–coast–bang command) on the
//! nominal and on perturbed plants, and the step amplitude that stands in for TORB where TORB
//! itself leaves (almost) no residual. Also the perturbed plants of the robustness sweeps and
//! objectives.
//!
//! **Why a second reference.** TORB's residual vanishes on an undamped mode whose period divides
//! the time between its acceleration steps (one mode at 10 Hz with d = 0.6, v = 0.3, a = 0.9:
//! 7e-13). A Vib% "of TORB" is then 0/0 and reports noise (10%, 40%, or a correct design as
//! failed). The *step amplitude* V_step = Eq. 25 of the static deflection Θ_s = K⁻¹ B a_max
//! (zero rates) is the amplitude of the free oscillation one acceleration step of a_max starts
//! from rest; it vanishes only for B = 0 (refused as input). Wherever TORB's own amplitude on a
//! plant is below `STEP_REFERENCE_FRACTION` · V_step, Vib% on that plant is
//! 100 · Vib.Amp / V_step instead, and the number is flagged (`reference: "step"` on metrics
//! and checks, `step_reference_factors` / `step_reference_cells` on sweeps and grids).

use crate::command::shapers::ShaperKind;
use crate::command::{self, Command};
use crate::plant::{LinearModel, Plant, StateSpace};
use crate::problem::{DEFAULT_DT, Problem};
use crate::sim::{self, Amplitude, SimError, SimOptions};
use serde::Serialize;

/// TORB's amplitude below this fraction of the step amplitude counts as "no residual": Vib% on
/// that plant is measured against the step amplitude instead. (TORB's amplitude on one
/// undamped mode is V_step · |2 sin(ω t₁/2)| · |2 sin(ω (t₁ + t_c)/2)|, up to 4 V_step; on every
/// nominal and perturbed plant of the committed problems it stays above 0.6 V_step, so none of
/// them switches.)
pub(crate) const STEP_REFERENCE_FRACTION: f64 = 1e-3;

/// Which amplitude a Vib% divides by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    /// TORB's Vib.Amp on the same plant (the paper's definition).
    Torb,
    /// The step amplitude (TORB leaves less than `STEP_REFERENCE_FRACTION` of it).
    Step,
}

impl ReferenceKind {
    /// `Some(self)` where the reference is not TORB: what the outputs flag.
    pub(crate) fn flag(self) -> Option<ReferenceKind> {
        (self != ReferenceKind::Torb).then_some(self)
    }
}

/// A reference amplitude and where it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// The amplitude a Vib% divides by.
    pub amplitude: f64,
    /// Whose amplitude it is.
    pub kind: ReferenceKind,
}

impl Reference {
    /// TORB's amplitude, or the step amplitude where TORB's is below the documented fraction.
    pub(crate) fn choose(torb: f64, step: f64) -> Reference {
        if torb >= STEP_REFERENCE_FRACTION * step {
            Reference {
                amplitude: torb,
                kind: ReferenceKind::Torb,
            }
        } else {
            Reference {
                amplitude: step,
                kind: ReferenceKind::Step,
            }
        }
    }

    /// 100 · amplitude / reference.
    pub fn pct(&self, amplitude: f64) -> f64 {
        100.0 * amplitude / self.amplitude
    }
}

/// The static deflection Θ_s = K⁻¹ B a of the linear model (K is positive definite).
fn static_deflection(l: &LinearModel, a: f64) -> Vec<f64> {
    let b = &l.b * a;
    match l.k.clone().cholesky() {
        Some(ch) => ch.solve(&b).iter().copied().collect(),
        None => {
            l.k.clone()
                .lu()
                .solve(&b)
                .map_or_else(|| vec![f64::NAN; b.len()], |x| x.iter().copied().collect())
        }
    }
}

/// The state [Θ_s; 0] one acceleration step of `a` would oscillate about from rest.
pub(crate) fn step_state(plant: &Plant, a: f64) -> Vec<f64> {
    let mut x = static_deflection(plant.linear(), a);
    x.resize(2 * plant.coordinates(), 0.0);
    x
}

/// The step amplitude: Eq. 25 (or the envelope) of [`step_state`].
pub(crate) fn step_amplitude(plant: &Plant, a: f64, amplitude: Amplitude) -> f64 {
    amplitude.measure(plant, &step_state(plant, a))
}

/// Largest |x|.
pub fn max_abs(x: &[f64]) -> f64 {
    crate::numeric::max_abs(x)
}

// ---------------------------------------------------------------------------------------
// Perturbed plants.

pub use crate::plant::Parameter;

/// The plant with one parameter perturbed ([`Plant::perturbed`]: depth and cable length where
/// the kind has them, others unchanged; the frequencies of every plant).
pub fn perturbed(base: &Plant, param: Parameter, factor: f64) -> Plant {
    base.perturbed(param, factor)
}

// ---------------------------------------------------------------------------------------
// The nominal references of one problem.

/// Everything shared by the designs of one problem: the plants, the integrator settings, TORB
/// and the references on the simulation plant and on the design plant.
pub struct Setup {
    /// The validated problem.
    pub problem: Problem,
    /// The design plant.
    pub plant: Plant,
    /// Its state space.
    pub ss: StateSpace,
    /// The simulation plant (`simulation.modes` / `damping_ratio` applied).
    pub sim_plant: Plant,
    /// Its state space.
    pub sim_ss: StateSpace,
    /// Integrator settings of every simulation.
    pub opts: SimOptions,
    /// How a residual state is measured (Eq. 25 or the damped envelope).
    pub amplitude: Amplitude,
    /// TORB of the problem's limits.
    pub torb_cmd: Command,
    /// The reference of Vib% on the simulation plant (nonlinear TORB) and on the design plant.
    pub torb_vib_sim: Reference,
    /// The reference of Vib% on the design plant (the nonlinear check).
    pub torb_vib_design: Reference,
    /// The simulation plant is the design plant (no `simulation.modes` / `damping_ratio` that
    /// differs): the design-plant nonlinear check then reuses the metrics' simulation.
    pub sim_is_design: bool,
    /// TORB's linear residual max |x(T)| on the design plant (Eq. 19).
    pub torb_linear_residual: f64,
    /// The reference of the linear check: `torb_linear_residual`, or max |Θ_s| where TORB's
    /// is below the fraction of it.
    pub torb_linear: Reference,
    /// The problem's baselines, typed (`run::prepare` parses them).
    pub baselines: Vec<Baseline>,
    /// On a hoisting plant, the design plants of `"hoist": "mean"` and `"aware"` (in that
    /// order) with TORB's references there; `plant` above is `"start"`'s.
    pub hoisting: Option<Box<[DesignPlant; 2]>>,
}

/// A plant designs are made on, with TORB's references there (the design-plant checks).
#[derive(Debug, Clone)]
pub struct DesignPlant {
    /// The plant.
    pub plant: Plant,
    /// Its state space (at rest).
    pub ss: StateSpace,
    /// Nonlinear TORB's Vib% reference on it.
    pub torb_vib: Reference,
    /// TORB's linear residual reference on it.
    pub torb_linear: Reference,
    /// Whether it is the simulation plant (its nonlinear check is then the metrics').
    pub is_sim: bool,
}

/// The design plant of a design spec and its references ([`Setup::design_plant`]).
#[derive(Debug, Clone, Copy)]
pub struct DesignPlantRef<'a> {
    /// The plant.
    pub plant: &'a Plant,
    /// Its state space.
    pub ss: &'a StateSpace,
    /// Nonlinear TORB's Vib% reference on it.
    pub torb_vib: Reference,
    /// TORB's linear residual reference on it.
    pub torb_linear: Reference,
    /// Whether it is the simulation plant.
    pub is_sim: bool,
}

/// One baseline, typed: a shaper designed on chosen coupled modes.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    /// The shaper.
    pub kind: ShaperKind,
    /// Its label in the results.
    pub label: String,
    /// The coupled modes (0-based) it is designed on, ascending as given.
    pub modes: Vec<usize>,
    /// Whether `modes` is every coupled mode (the result then omits them).
    pub all_modes: bool,
    /// On a hoisting plant, the length it is designed at (`start` or `mean`); None elsewhere.
    pub hoist: Option<crate::problem::HoistDesign>,
}

/// A simulated TORB amplitude with its step-amplitude fallback on `plant`.
pub(crate) fn torb_reference(
    plant: &Plant,
    ss: &StateSpace,
    torb: &Command,
    nonlinear: bool,
    opts: SimOptions,
    amplitude: Amplitude,
    a_max: f64,
) -> Result<Reference, SimError> {
    let x = sim::simulate_final(plant, ss, torb, nonlinear, opts)?;
    Ok(Reference::choose(
        amplitude.measure(plant, &x),
        step_amplitude(plant, a_max, amplitude),
    ))
}

impl Setup {
    /// Simulates TORB on the design plant and on the simulation plant
    /// (`plant.simulation_plant(&problem.simulation)`), both built and checked by `run::prepare`.
    pub fn new(
        problem: &Problem,
        plant: Plant,
        sim_plant: Plant,
        baselines: Vec<Baseline>,
    ) -> Result<Setup, SimError> {
        let ss = plant.linear().state_space();
        let sim_ss = sim_plant.linear().state_space();
        let opts = SimOptions {
            dt: problem.simulation.dt.unwrap_or(DEFAULT_DT),
            rtol: problem.simulation.rtol.unwrap_or(1e-10),
            atol: problem.simulation.atol.unwrap_or(1e-12),
        };
        let amplitude = problem.amplitude;
        let a_max = problem.limits.max_acceleration;
        let torb_cmd = command::torb(&problem.limits);
        let torb_vib_sim =
            torb_reference(&sim_plant, &sim_ss, &torb_cmd, true, opts, amplitude, a_max)?;
        let sim_is_design = plant.key() == sim_plant.key();
        let torb_vib_design = if sim_is_design {
            torb_vib_sim
        } else {
            torb_reference(&plant, &ss, &torb_cmd, true, opts, amplitude, a_max)?
        };
        let torb_linear_residual =
            max_abs(&sim::simulate_final(&plant, &ss, &torb_cmd, false, opts)?);
        let torb_linear =
            Reference::choose(torb_linear_residual, max_abs(&step_state(&plant, a_max)));
        Ok(Setup {
            problem: problem.clone(),
            plant,
            ss,
            sim_plant,
            sim_ss,
            opts,
            amplitude,
            torb_cmd,
            torb_vib_sim,
            torb_vib_design,
            sim_is_design,
            torb_linear_residual,
            torb_linear,
            baselines,
            hoisting: None,
        })
    }

    /// This setup for the hoisting plant `flown` (the problem's plant with its hoist, design
    /// modes): the design plants of `"hoist": "mean"` and `"aware"` and TORB's references on
    /// them. Unchanged where `flown` does not hoist.
    pub fn with_hoisting(mut self, flown: &Plant) -> Result<Setup, SimError> {
        if flown.is_time_invariant() {
            return Ok(self);
        }
        let a_max = self.problem.limits.max_acceleration;
        let design_plant = |plant: Plant| -> Result<DesignPlant, SimError> {
            let ss = plant.linear().state_space();
            let torb_vib = torb_reference(
                &plant,
                &ss,
                &self.torb_cmd,
                true,
                self.opts,
                self.amplitude,
                a_max,
            )?;
            let residual = max_abs(&sim::simulate_final(
                &plant,
                &ss,
                &self.torb_cmd,
                false,
                self.opts,
            )?);
            let torb_linear = Reference::choose(residual, max_abs(&step_state(&plant, a_max)));
            let is_sim = plant.key() == self.sim_plant.key();
            Ok(DesignPlant {
                plant,
                ss,
                torb_vib,
                torb_linear,
                is_sim,
            })
        };
        let mean = design_plant(flown.at_mean_length())?;
        let aware = design_plant(flown.clone())?;
        self.hoisting = Some(Box::new([mean, aware]));
        Ok(self)
    }

    /// The plant `spec` is designed on, with TORB's references there: the setup's plant, or
    /// on a hoisting plant the one its `hoist` names (default `aware`).
    pub fn design_plant(&self, spec: &crate::problem::DesignSpec) -> DesignPlantRef<'_> {
        self.plant_for(spec.hoist.unwrap_or_default())
    }

    /// The design plant of `hoist` on a hoisting plant, the setup's plant on any other.
    pub fn plant_for(&self, hoist: crate::problem::HoistDesign) -> DesignPlantRef<'_> {
        use crate::problem::HoistDesign;
        fn at(d: &DesignPlant) -> DesignPlantRef<'_> {
            DesignPlantRef {
                plant: &d.plant,
                ss: &d.ss,
                torb_vib: d.torb_vib,
                torb_linear: d.torb_linear,
                is_sim: d.is_sim,
            }
        }
        match (&self.hoisting, hoist) {
            (Some(h), HoistDesign::Mean) => at(&h[0]),
            (Some(h), HoistDesign::Aware) => at(&h[1]),
            _ => DesignPlantRef {
                plant: &self.plant,
                ss: &self.ss,
                torb_vib: self.torb_vib_design,
                torb_linear: self.torb_linear,
                is_sim: self.sim_is_design,
            },
        }
    }

    /// The nonlinear simulation of a command on the simulation plant.
    pub fn simulate(&self, cmd: &Command) -> Result<sim::Trajectory, SimError> {
        sim::simulate(&self.sim_plant, &self.sim_ss, cmd, true, self.opts)
    }

    /// [`Setup::simulate`] continued at rest to `horizon` in the same integration.
    pub fn simulate_continued(
        &self,
        cmd: &Command,
        horizon: f64,
    ) -> Result<sim::Continued, SimError> {
        sim::simulate_continued(&self.sim_plant, &self.sim_ss, cmd, horizon, true, self.opts)
    }

    /// The common horizon the responses of commands up to `t_max` long are simulated (and
    /// drawn) to: `t_max` plus time for the free response, one period of the slowest simulated
    /// mode, between 20 % and 50 % of `t_max`.
    pub(crate) fn response_horizon(&self, t_max: f64) -> f64 {
        let w_min = self
            .sim_plant
            .vib_frequencies()
            .into_iter()
            .filter(|w| w.is_finite() && *w > 0.0)
            .fold(f64::INFINITY, f64::min);
        let tail = if w_min.is_finite() {
            2.0 * std::f64::consts::PI / w_min
        } else {
            0.0
        };
        t_max + tail.clamp(0.2 * t_max, (0.5 * t_max).max(1e-9))
    }

    /// The reference each perturbed plant's Vib% divides by (`(plant, state space, nonlinear)`):
    /// TORB simulated on it by [`sim::simulate_final_many`] (nonlinear tanks side by side, the
    /// same numbers as one by one), or its step amplitude.
    pub(crate) fn references_on(
        &self,
        points: &[(&Plant, &StateSpace, bool)],
    ) -> Vec<Result<Reference, SimError>> {
        let a_max = self.problem.limits.max_acceleration;
        sim::simulate_final_many(points, &self.torb_cmd, self.opts)
            .into_iter()
            .zip(points)
            .map(|(x, (plant, _, _))| {
                Ok(Reference::choose(
                    self.amplitude.measure(plant, &x?),
                    step_amplitude(plant, a_max, self.amplitude),
                ))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_amplitude_of_one_mode_is_its_static_deflection() {
        // ψ̈ + ω²ψ = p ü: Θ_s = p a / ω², Eq. 25 of [Θ_s, 0] is |Θ_s|.
        let spec = crate::problem::PlantSpec::Modal {
            frequencies: vec![2.0, 5.0],
            damping_ratios: None,
            participation: Some(vec![3.0, -1.0]),
        };
        let plant = Plant::from_spec(&spec);
        let v = step_amplitude(&plant, 0.5, Amplitude::Eq25);
        assert!((v - (3.0 * 0.5 / 4.0 + 0.5 / 25.0)).abs() < 1e-15);
    }

    #[test]
    fn reference_switches_below_the_fraction() {
        let r = Reference::choose(1.0, 2.0);
        assert_eq!(r.kind, ReferenceKind::Torb);
        assert_eq!(r.pct(0.5), 50.0);
        let r = Reference::choose(1e-13, 2.0);
        assert_eq!(r.kind, ReferenceKind::Step);
        assert_eq!(r.pct(0.5), 25.0);
    }

    #[test]
    fn torb_residual_of_one_mode_matches_the_closed_form() {
        // Undamped ψ̈ + ω²ψ = ü under TORB: steps +a at 0, −a at t1, −a at t1+tc, +a at T.
        // Residual amplitude = V_step |Σ_j s_j e^{iωt_j}| with V_step = a/ω².
        let plant = Plant::from_spec(&crate::problem::PlantSpec::Modal {
            frequencies: vec![3.0],
            damping_ratios: None,
            participation: None,
        });
        let ss = plant.linear().state_space();
        let lim = crate::problem::Limits {
            distance: 0.6,
            max_velocity: 0.3,
            max_acceleration: 0.9,
            max_jerk: None,
        };
        let torb = command::torb(&lim);
        let x = sim::simulate_final(&plant, &ss, &torb, false, SimOptions::default()).unwrap();
        let v = Amplitude::Eq25.measure(&plant, &x);
        let (re, im) = command::torb_steps(&lim)
            .iter()
            .fold((0.0, 0.0), |(re, im), (t, j)| {
                (re + j * (3.0 * t).cos(), im + j * (3.0 * t).sin())
            });
        let expect = (re * re + im * im).sqrt() / 9.0;
        assert!((v - expect).abs() < 1e-9 * expect, "{v} vs {expect}");
    }
}
