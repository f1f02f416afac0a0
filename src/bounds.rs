//! Input bounds that need the built plant: positive stiffness, a mode the actuator excites,
//! and the dimensionless scales that keep every accepted problem finite and bounded in time and
//! memory. Each failure is bad input (exit 2) naming the field, the value and the bound.
//!
//! | quantity | bound | why |
//! |---|---|---|
//! | coupled natural frequencies | real and > 0 | a rest-to-rest design needs positive stiffness |
//! | modal participation Φᵀ B | not all zero | otherwise no mode is excited |
//! | TORB samples T/dt | ≤ `MAX_TORB_SAMPLES` | memory of the sampled path |
//! | fixed-τ samples (τ + d/v_f)/dt | ≤ 4 × `MAX_TORB_SAMPLES` | the same |
//! | τ candidates (d/v_f − v_f/a_max)/tau_grid | ≤ `MAX_TAU_CANDIDATES` | time of the τ search |
//! | ρ̄·T (ω_max + ‖L⁻¹CL⁻ᵀ‖_F, times the longest T) | ≤ `MAX_STIFFNESS_NUMBER` | integrator steps and quadrature panels |
//! | a hoisting plant at l_end | every check of this table, failures naming `plant.hoist.to` | the flown plant reaches that length |
//! | (2 max\|l̇\|/l_min + √(max\|l̈\|/l_min))·T of a hoist | ≤ `MAX_STIFFNESS_NUMBER` | the hoist's terms add this rate |
//! | v_f/a_max | ≥ `MIN_RAMP_FRACTION` · T_TORB | shorter ramps are impulses the integrator cannot resolve |
//! | ω_min·T_TORB | ≥ `MIN_SLOWNESS_NUMBER` | a slower mode is a rigid-body motion to the command; ψ̇/ω overflows |
//! | static deflection max \|K⁻¹B\|·a_max | in [1e-100, 1e100] | residuals and references stay normal doubles |
//! | (designs + baselines) × robustness units | ≤ `MAX_ROBUSTNESS_UNITS` | time of the sweeps |
//! | (designs + baselines + 1) × robustness units × simulated coordinates | ≤ `MAX_SIMULATION_WORK` | the same, on large plants |

use crate::design::tau_upper;
use crate::error::InputError;
use crate::plant::{Factors, Parameter, Plant};
use crate::problem::{
    DEFAULT_DT, DEFAULT_TAU_GRID, MAX_ROBUSTNESS_UNITS, MAX_SIMULATION_WORK, MAX_STIFFNESS_NUMBER,
    MAX_TAU_CANDIDATES, MAX_TORB_SAMPLES, MIN_SLOWNESS_NUMBER, ObjectiveSpec, Problem, TauSpec,
};
use crate::reference::{max_abs, step_state};
use crate::robustness::SweepShape;

/// A number in a message: [`crate::error::message_number`] (6 significant digits).
fn num(x: f64) -> String {
    crate::error::message_number(x)
}

fn fail(path: impl Into<String>, value: impl Into<String>, allowed: String) -> InputError {
    InputError::new(path, value, allowed)
}

/// Shortest acceleration ramp v_f/a_max as a fraction of TORB's manoeuvre time.
pub(crate) const MIN_RAMP_FRACTION: f64 = 1e-6;

/// TORB's manoeuvre time d/v_f + v_f/a_max (or 2 sqrt(d/a_max) without a cruise).
pub(crate) fn torb_time(p: &Problem) -> f64 {
    let l = &p.limits;
    let (d, v, a) = (l.distance, l.max_velocity, l.max_acceleration);
    if d >= v * v / a {
        d / v + v / a
    } else {
        2.0 * (d / a).sqrt()
    }
}

/// Checks the built design plant and the problem's scales.
pub(crate) fn check_scales(p: &Problem, plant: &Plant) -> Result<(), InputError> {
    check_stiffness(plant)?;
    check_excitation(p, plant)?;
    check_time_scales(p, plant)
}

/// Checks a hoisting plant (`flown`, the plant a problem file gives) at the hoist's extreme
/// lengths before anything is simulated: the plant at the end length l_end (without the hoist;
/// the start length is the design plant [`check_scales`] sees) passes the same checks, and the
/// hoist's own rates stay resolvable: (2 max|l̇| / l_min + √(max|l̈| / l_min))·T ≤
/// `MAX_STIFFNESS_NUMBER`, the rate the l̇ terms (2 l̇/l on θ̇) and the l̈ terms (l̈ Σ m q on
/// θ) add to ρ̄. It is a number of the hoist alone (the profile scales with T: l̇·T and l̈·T²
/// do not depend on it). Failures name `plant.hoist.to`. A plant without a hoist passes.
pub(crate) fn check_hoist_scales(p: &Problem, flown: &Plant) -> Result<(), InputError> {
    let Some(h) = flown.hoisted(1.0) else {
        return Ok(());
    };
    let profile = h.profile();
    let to = num(profile.to);
    let at_end = |e: InputError| {
        fail(
            "plant.hoist.to",
            to.clone(),
            format!(
                "the plant at the hoist's end length l_end = {to} m fails the check of {}: {}",
                e.path, e.allowed
            ),
        )
    };
    check_scales(p, &flown.at_end_length()).map_err(at_end)?;
    let l_min = profile.min_length();
    let rate = 2.0 * profile.max_rate() / l_min + (profile.max_acceleration() / l_min).sqrt();
    if rate.is_nan() || rate > MAX_STIFFNESS_NUMBER {
        return Err(fail(
            "plant.hoist.to",
            to.clone(),
            format!(
                "the hoist from {} m to {to} m over {} of T has (2 max|l̇|/l_min + √(max|l̈|/l_min))·T = {rate:.3e}, the rate its l̇ and l̈ terms add to the integrator's; at most {MAX_STIFFNESS_NUMBER:e} (hoist less far, or to a longer cable)",
                num(profile.from),
                num(profile.duration)
            ),
        ));
    }
    Ok(())
}

/// Checks the work of the problem and its perturbed plants once: the robustness work first
/// (counted from the problem alone, before any perturbed plant is built), then the minimax
/// bands' corners on the design plant (the objective perturbs it) and every robustness unit
/// on the simulation plant (the sweeps perturb it; one plant at a time).
pub(crate) fn check_perturbations(
    p: &Problem,
    plant: &Plant,
    sim_plant: &Plant,
) -> Result<(), InputError> {
    check_work(p, sim_plant.coordinates(), sim_plant.simulation_cost_factor())?;
    check_bands(p, plant)?;
    check_units(p, sim_plant)
}

fn check_stiffness(plant: &Plant) -> Result<(), InputError> {
    use crate::plant::StiffnessFault;
    match plant.stiffness_fault() {
        None => Ok(()),
        Some(StiffnessFault::NonFinite) => Err(fail(
            plant.stiffness_path(),
            "",
            "gives a linear model with non-finite entries (the scales overflow f64)".into(),
        )),
        Some(StiffnessFault::NotPositiveDefinite) => {
            Err(fail(plant.stiffness_path(), "", plant.stiffness_advice()))
        }
        Some(StiffnessFault::Frequency(k, w)) => Err(fail(
            plant.stiffness_path(),
            "",
            format!("natural frequency {k} is {w}: every frequency must be finite and > 0"),
        )),
    }
}

/// The perturbed tanks of robust objectives (the minimax band's corners; the derivative's
/// ±1e-5 steps lie well inside any band) must keep positive stiffness.
fn check_bands(p: &Problem, plant: &Plant) -> Result<(), InputError> {
    if !(plant.has_parameter(Parameter::Depth) || plant.has_parameter(Parameter::CableLength)) {
        return Ok(());
    }
    for (i, d) in p.designs.iter().enumerate() {
        let Some(ObjectiveSpec::Minimax {
            depth,
            cable_length,
            ..
        }) = &d.objective
        else {
            continue;
        };
        let (dh, dl) = (depth.unwrap_or(0.0), cable_length.unwrap_or(0.0));
        for (fd, fc) in [(-dh, -dl), (-dh, dl), (dh, -dl), (dh, dl)] {
            let factors = Factors {
                depth: fd,
                cable_length: fc,
                ..Factors::default()
            };
            if !plant.with_factors(factors).has_positive_stiffness() {
                return Err(fail(
                    format!("designs[{i}].objective"),
                    "",
                    format!(
                        "the band's corner (depth × (1 {fd:+}), cable × (1 {fc:+})) has no positive stiffness (K of Eq. 19 is not positive definite): narrow the band"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Every robustness unit's perturbed plant must keep positive stiffness.
fn check_units(p: &Problem, sim_plant: &Plant) -> Result<(), InputError> {
    let Some(r) = &p.robustness else {
        return Ok(());
    };
    stiff_units(&SweepShape::new(r), sim_plant)
}

/// Relative factors of one parameter evaluated outside a problem file (the Python binding's
/// `Design.sweep`), already within a sweep's bounds ([`crate::problem::validate_factors`]):
/// every perturbed plant must keep positive stiffness, as [`check_perturbations`] asks of a
/// problem file's sweeps.
pub fn check_factor_plants(
    sim_plant: &Plant,
    parameter: crate::reference::Parameter,
    factors: &[f64],
) -> Result<(), InputError> {
    let shape = SweepShape {
        tolerance_pct: 0.0,
        sweeps: vec![(parameter, factors.to_vec())],
        grid: None,
        monte_carlo: None,
    };
    stiff_units(&shape, sim_plant)
}

fn stiff_units(shape: &SweepShape, sim_plant: &Plant) -> Result<(), InputError> {
    // A perturbed plant of a hoisting plant flies its own hoist (issue 22 item 7): one that
    // lost it (a kind whose perturbations drop the hoist) would report fixed-length numbers.
    let hoists = !sim_plant.is_time_invariant();
    let lost = |u: &crate::robustness::UnitPlant| u.plant.is_time_invariant() == hoists;
    match shape
        .unit_plants(sim_plant)
        .find(|u| lost(u) || !u.plant.has_positive_stiffness())
    {
        Some(u) if lost(&u) => Err(fail(
            u.field.clone(),
            "",
            format!(
                "{} the perturbed `{}` plant does not fly plant.hoist: this study is not available on a hoisting `{}` plant yet",
                u.at,
                u.plant.kind(),
                sim_plant.kind()
            ),
        )),
        Some(u) => Err(fail(
            u.field.clone(),
            "",
            format!(
                "{} the perturbed tank has no positive stiffness (K of Eq. 19 is not positive definite): narrow the {}",
                u.at,
                if u.field == "robustness.monte_carlo" {
                    "spread"
                } else {
                    "swept range"
                }
            ),
        )),
        None => Ok(()),
    }
}

fn check_excitation(p: &Problem, plant: &Plant) -> Result<(), InputError> {
    let path = plant.excitation_path();
    let x = step_state(plant, p.limits.max_acceleration);
    let s = max_abs(&x);
    if !(s.is_finite() && s > 0.0) {
        return Err(fail(
            path,
            "",
            "must excite at least one mode: the static deflection K⁻¹ B a_max is zero (B = 0 in modal coordinates)".into(),
        ));
    }
    if !(1e-100..=1e100).contains(&s) {
        return Err(fail(
            path,
            "",
            format!(
                "gives a static deflection max |K⁻¹ B a_max| = {s:e}, outside [1e-100, 1e100]: rescale the units of M, K, B"
            ),
        ));
    }
    Ok(())
}

/// The longest manoeuvre any design can have: TORB's, and T = τ + d/v_f for the fixed τ's and
/// the end of the τ search (τ = d/v_f, T = 2 d/v_f).
fn longest_time(p: &Problem) -> f64 {
    let d_v = tau_upper(&p.limits);
    let tau_max = p
        .designs
        .iter()
        .map(|d| match d.tau {
            TauSpec::Seconds(t) => t,
            TauSpec::Keyword(_) => d_v,
        })
        .chain(p.frontier.as_ref().map(|f| f.tau.range[1]))
        .fold(0.0f64, f64::max);
    torb_time(p).max(tau_max + d_v)
}

fn check_time_scales(p: &Problem, plant: &Plant) -> Result<(), InputError> {
    let t = torb_time(p);
    let dt = p.simulation.dt.unwrap_or(DEFAULT_DT);
    let samples = t / dt;
    if samples.is_nan() || samples > MAX_TORB_SAMPLES {
        let l = &p.limits;
        let (path, value) = if p.simulation.dt.is_some() && t / DEFAULT_DT <= MAX_TORB_SAMPLES {
            ("simulation.dt".to_string(), num(dt))
        } else {
            (
                "limits".to_string(),
                format!(
                    "{{distance: {}, max_velocity: {}, max_acceleration: {}}}",
                    num(l.distance),
                    num(l.max_velocity),
                    num(l.max_acceleration)
                ),
            )
        };
        return Err(fail(
            path,
            value,
            format!(
                "TORB's manoeuvre time T = {t:.6e} s needs T/dt = {samples:.3e} output samples at dt = {dt} s; at most {MAX_TORB_SAMPLES:e} are allowed (shorten the move, raise max_velocity or dt)"
            ),
        ));
    }
    let ramp = p.limits.max_velocity / p.limits.max_acceleration;
    if ramp.is_nan() || ramp < MIN_RAMP_FRACTION * t {
        return Err(fail(
            "limits.max_acceleration",
            num(p.limits.max_acceleration),
            format!(
                "v_f/a_max = {ramp:.3e} s is below {MIN_RAMP_FRACTION:e} of TORB's T = {t:.4} s: the acceleration steps become impulses the integrator cannot resolve (lower max_acceleration)"
            ),
        ));
    }
    let longest = longest_time(p);
    if let Some(f) = &p.frontier {
        let tau = f.tau.range[1];
        let s = (tau + tau_upper(&p.limits)) / dt;
        if s > 4.0 * MAX_TORB_SAMPLES {
            return Err(fail(
                "frontier.tau.range",
                num(tau),
                format!(
                    "the longest manoeuvre τ + d/v_f needs {s:.3e} samples at dt = {dt} s; at most {:e}",
                    4.0 * MAX_TORB_SAMPLES
                ),
            ));
        }
    }
    for (i, d) in p.designs.iter().enumerate() {
        if let TauSpec::Seconds(tau) = d.tau {
            let s = (tau + tau_upper(&p.limits)) / dt;
            if s > 4.0 * MAX_TORB_SAMPLES {
                return Err(fail(
                    format!("designs[{i}].tau"),
                    num(tau),
                    format!(
                        "the manoeuvre τ + d/v_f needs {s:.3e} samples at dt = {dt} s; at most {:e}",
                        4.0 * MAX_TORB_SAMPLES
                    ),
                ));
            }
        }
        let searches = matches!(d.tau, TauSpec::Keyword(_)) || d.scan;
        let grid = d.tau_grid.unwrap_or(DEFAULT_TAU_GRID);
        let span = tau_upper(&p.limits) - p.limits.max_velocity / p.limits.max_acceleration;
        let candidates = span / grid;
        if searches && (candidates.is_nan() || candidates > MAX_TAU_CANDIDATES) {
            return Err(fail(
                format!("designs[{i}].tau_grid"),
                num(grid),
                format!(
                    "the τ search from v_f/a_max to d/v_f would try {candidates:.3e} grid points; at most {MAX_TAU_CANDIDATES:e} (use a coarser tau_grid, at least {:.3e} s)",
                    span / MAX_TAU_CANDIDATES
                ),
            ));
        }
    }
    let rho = plant.linear().state_space().spectral_radius;
    let w = plant.vib_frequencies();
    let w_min = w.iter().copied().fold(f64::INFINITY, f64::min);
    if (rho * longest).is_nan() || rho * longest > MAX_STIFFNESS_NUMBER {
        return Err(fail(
            plant.stiffness_path(),
            "",
            format!(
                "its fastest rate ρ̄ = {rho:.4e} rad/s (ω_max + ‖L⁻¹CL⁻ᵀ‖_F) over the longest manoeuvre T = {longest:.4} s gives ρ̄·T = {:.3e}; at most {MAX_STIFFNESS_NUMBER:e} (drop modes far above the command's bandwidth, or a damping that stiff)",
                rho * longest
            ),
        ));
    }
    if (w_min * t).is_nan() || w_min * t < MIN_SLOWNESS_NUMBER {
        return Err(fail(
            plant.stiffness_path(),
            "",
            format!(
                "its slowest natural frequency ω_min = {w_min:.4e} rad/s over TORB's T = {t:.4} s gives ω_min·T = {:.3e}; at least {MIN_SLOWNESS_NUMBER:e} (a slower mode is a rigid-body motion to this command)",
                w_min * t
            ),
        ));
    }
    Ok(())
}

/// Bounds the robustness block's simulations: their count (commands × units, and the
/// frontier's sweep points, ≤ [`MAX_ROBUSTNESS_UNITS`]) and their time, in coordinate
/// simulations: (commands + 1) × units × N, the `+ 1` TORB's reference on each perturbed
/// plant and N the simulation plant's coordinates (one simulation's cost grows about
/// linearly with N), times the plant's cost factor (a hoisting tank's 20), at most
/// [`MAX_SIMULATION_WORK`]. Counted from the problem alone.
fn check_work(p: &Problem, coordinates: usize, factor: f64) -> Result<(), InputError> {
    let Some(r) = &p.robustness else {
        return Ok(());
    };
    let shape = SweepShape::new(r);
    let units = shape.unit_count();
    let commands = p.designs.len() + p.baselines.len();
    let work = units * commands;
    let simulations = (commands + 1) as f64 * units as f64;
    let weighted = simulations * coordinates as f64 * factor;
    if weighted > MAX_SIMULATION_WORK {
        let (path, value) = match &r.monte_carlo {
            Some(m) => ("robustness.monte_carlo.samples", m.samples.to_string()),
            None => ("robustness", String::new()),
        };
        return Err(fail(
            path,
            value,
            format!(
                "({commands} commands + TORB's reference) × {units} sweep, grid and Monte Carlo units × {coordinates} simulated coordinates{} = {} coordinate simulations; at most {MAX_SIMULATION_WORK:e} per problem (≈ 60 s on one core: fewer samples or points, fewer simulation.modes, or split the problem: README, \"What each option costs\")",
                if factor == 1.0 {
                    String::new()
                } else {
                    format!(" × {} (a hoisting tank's simulation cost)", num(factor))
                },
                num(weighted)
            ),
        ));
    }
    if work > MAX_ROBUSTNESS_UNITS
        && let Some(m) = &r.monte_carlo
    {
        return Err(fail(
            "robustness.monte_carlo.samples",
            m.samples.to_string(),
            format!(
                "{commands} commands × {units} sweep, grid and Monte Carlo units = {work} simulations; at most {MAX_ROBUSTNESS_UNITS} per problem (fewer samples, or split the problem)"
            ),
        ));
    }
    if let Some(f) = &p.frontier {
        let points = p.designs.len() * f.tau.points;
        let frontier = points * shape.sweep_unit_count();
        if work + frontier > MAX_ROBUSTNESS_UNITS {
            return Err(fail(
                "frontier.tau.points",
                f.tau.points.to_string(),
                format!(
                    "{points} frontier points × {} sweep points = {frontier} simulations beside the robustness block's {work}; at most {MAX_ROBUSTNESS_UNITS} per problem (fewer τ points, designs or sweep points)",
                    shape.sweep_unit_count()
                ),
            ));
        }
    }
    if work > MAX_ROBUSTNESS_UNITS {
        return Err(fail(
            "robustness",
            "",
            format!(
                "{commands} commands × {units} sweep and grid points = {work} simulations; at most {MAX_ROBUSTNESS_UNITS} per problem (split the problem or use fewer points)"
            ),
        ));
    }
    Ok(())
}
