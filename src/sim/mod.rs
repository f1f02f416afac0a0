//! Simulation: an adaptive Dormand–Prince 8(5,3) integrator (DOP853) and the metrics of a manoeuvre.
//!
//! Hand-written because the public ODE crates pin a stale nalgebra or ship a wrong DOP853
//! interpolant. Steps never cross a piece boundary of the command (hard breakpoints) and land
//! on every output sample, so no interpolant is involved at all.
//!
//! Runs that need only the end state (sweep, grid and reference points) take free steps
//! (`integrate_final`: only the command's piece boundaries stop them, as in the Python
//! reference's `solve_ivp`), or the closed form where the model is linear (`linear_final`);
//! `simulate_final_many` runs the nonlinear ones of one command side by side, one tank per
//! lane of the widest register the CPU has (eight with AVX-512, four with AVX or without),
//! each lane bit for bit its one-by-one result. The hot loop (stage sums, stage
//! accelerations, the tank's right-hand side) is one generic routine for one tank and for
//! lanes, and keeps every floating-point operation and its order from the straightforward
//! form (lanes are IEEE +, −, ×, ÷ without fusion; sin θ, cos θ come from
//! `numeric::sin_cos`), so speed work here must not move a digit of `results/`.
//!
//! A hoisting plant is flown through the one interface `plant::hoist::Hoisted` that
//! `Plant::hoisted` returns (its time-aware right-hand side, its kinks as span ends and its
//! state jumps there, applied as each run reaches a kink, T included); the simulator names no
//! plant kind.
//!
//! | file | holds |
//! |---|---|
//! | `tableau.rs` | DOP853's coefficients and which are nonzero |
//! | `stepper.rs` | the one stepper, generic over the lane type (`f64` or `numeric::lanes`) |
//! | `sampler.rs` | sampled simulations (`simulate`, `simulate_continued`) |
//! | `lanes.rs` | end states of many tanks side by side (`simulate_final_many`) |
//! | `linear.rs` | the linear model's exact end state (`linear_final`) |
//! | `metrics.rs` | Eq. 25, the envelope amplitude, the metrics of a manoeuvre |

use crate::command::Command;
use crate::plant::hoist::{Hoisted, LtvModel};
use crate::plant::{Plant, StateSpace};
pub use crate::problem::Amplitude;

mod lanes;
mod linear;
mod metrics;
mod sampler;
mod stepper;
mod tableau;

pub(crate) use lanes::LANES;
pub use lanes::simulate_final_many;
pub(crate) use linear::linear_final;
pub(crate) use metrics::metrics_with;
pub use metrics::{Metrics, metrics, vib_amp};
pub use sampler::{Continued, simulate, simulate_continued};
#[cfg(test)]
pub(crate) use sampler::{SAMPLED_RUNS, thinned_indices};
use stepper::{PlantRhs, Stepper};

/// The register the side-by-side simulations use on this CPU, chosen when psc runs: its name
/// (`"avx512"`: eight lanes, `"avx"` or `"portable"`: four; `PSC_SIMD` caps it) and its lanes.
///
/// ```
/// let (name, lanes) = psc::internals::sim::lane_width();
/// assert!(["avx512", "avx", "portable"].contains(&name) && (lanes == 4 || lanes == 8));
/// ```
pub fn lane_width() -> (&'static str, usize) {
    let w = crate::numeric::lanes::Width::detected();
    (w.name(), w.lanes())
}

/// Integrator settings.
#[derive(Debug, Clone, Copy)]
pub struct SimOptions {
    /// Output sample step (s).
    pub dt: f64,
    /// Relative tolerance of the step control.
    pub rtol: f64,
    /// Absolute tolerance of the step control.
    pub atol: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            dt: crate::problem::DEFAULT_DT,
            rtol: 1e-10,
            atol: 1e-12,
        }
    }
}

/// States at the output samples t_j = j·dt ≤ T, and the final state at T.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Sample times j·dt (s).
    pub times: Vec<f64>,
    /// The state [Θ; Θ̇] at each sample.
    pub states: Vec<Vec<f64>>,
    /// The state at the end of the command.
    pub final_state: Vec<f64>,
    /// Accepted integrator steps.
    pub steps: usize,
    /// Rejected integrator steps.
    pub rejected: usize,
}

/// The state at the end of the command (no sampled path): the closed form of the linear model
/// ([`linear_final`]) where the simulation is linear (`nonlinear = false`, or a plant without
/// a nonlinear model), else the nonlinear integration with free steps ([`integrate_final`]).
pub(crate) fn simulate_final(
    plant: &Plant,
    ss: &StateSpace,
    cmd: &Command,
    nonlinear: bool,
    opts: SimOptions,
) -> Result<Vec<f64>, SimError> {
    if nonlinear && plant.has_nonlinear_model() {
        integrate_final(plant, ss, cmd, true, opts)
    } else if let Some(h) = plant.hoisted(cmd.duration()) {
        Ok(hoisted_linear_final(&h, cmd))
    } else {
        linear_final(ss, cmd)
    }
}

/// The linear end state of a hoisting plant: the LTV integrator of `design::ltv_rows` over the
/// command's spans (pieces and the gaps between them, each cut at the hoist's kinks: ü smooth
/// and no kink inside), the state jumping at every kink it reaches, T included (the end state
/// is x(T⁺), after the hoist stops).
fn hoisted_linear_final(h: &Hoisted, cmd: &Command) -> Vec<f64> {
    use crate::design::ltv_rows::{LtvOptions, propagate};
    let mut x = vec![0.0; h.states()];
    let mut kinks = Kinks::new(Some(h));
    let mut t = 0.0f64;
    for p in &cmd.pieces {
        for (piece, t0, t1) in [(None, t, p.t0), (Some(p), t.max(p.t0), p.t1)] {
            for (a, b) in stepper::spans(t0, t1, &kinks.times) {
                if b > a {
                    let acc = |s: f64| piece.map_or(0.0, |p| p.acceleration(s));
                    let x0 = nalgebra::DVector::from_column_slice(&x);
                    let y = propagate(h, a, b, &x0, &acc, LtvOptions::default());
                    x.copy_from_slice(y.as_slice());
                }
                kinks.cross(b, false, &mut x);
            }
        }
        t = t.max(p.t1);
    }
    kinks.cross(cmd.duration(), false, &mut x);
    x
}

/// The hoist's kinks of one command, in order, and the next one not yet crossed: a simulation
/// that reaches time t crosses every kink ≤ t (within the 1e-12 s its stops merge by),
/// applying the state jump there ([`Hoisted::jump_state`]). Empty for a time-invariant plant.
pub(super) struct Kinks<'a> {
    hoisted: Option<&'a Hoisted>,
    pub(super) times: Vec<f64>,
    next: usize,
}

impl<'a> Kinks<'a> {
    pub(super) fn new(hoisted: Option<&'a Hoisted>) -> Kinks<'a> {
        let mut times = hoisted.map_or_else(Vec::new, |h| h.kinks());
        times.sort_by(f64::total_cmp);
        Kinks {
            hoisted,
            times,
            next: 0,
        }
    }

    /// Applies the jumps of the kinks not yet crossed up to time `t` to `x`.
    pub(super) fn cross(&mut self, t: f64, nonlinear: bool, x: &mut [f64]) {
        while let Some(&k) = self.times.get(self.next) {
            if k > t + 1e-12 {
                break;
            }
            if let Some(h) = self.hoisted {
                h.jump_state(k, nonlinear, x);
            }
            self.next += 1;
        }
    }
}

/// The state at the end of the command by DOP853 with free step sizes: steps stop only at the
/// command's piece boundaries (hard breakpoints), never at output samples, and nothing is
/// stored on the way. Also the independent route of the linear checks (`nonlinear = false`).
///
/// Nonlinear runs take the steps DOP853's error control allows at rtol/atol, as the Python
/// reference's `solve_ivp` does: a near-zero residual (Vib% ~0.005) is then good to ~1e-5 of
/// itself (~1e-7 absolute in Vib%), where capping the steps at dt bought ~1e-9 at a third more
/// steps. The linear route (the independent check of the residual rows, one run per design)
/// keeps the cap at dt: its job is to resolve residuals of ~1e-11 of TORB's.
pub fn integrate_final(
    plant: &Plant,
    ss: &StateSpace,
    cmd: &Command,
    nonlinear: bool,
    opts: SimOptions,
) -> Result<Vec<f64>, SimError> {
    integrate_final_counted(plant, ss, cmd, nonlinear, opts).map(|(y, _, _)| y)
}

/// [`integrate_final`], and the accepted and rejected steps it took (the benches count the
/// arithmetic of a run from them).
pub fn integrate_final_counted(
    plant: &Plant,
    ss: &StateSpace,
    cmd: &Command,
    nonlinear: bool,
    opts: SimOptions,
) -> Result<(Vec<f64>, usize, usize), SimError> {
    let dim = 2 * plant.coordinates();
    let mut y = vec![0.0; dim];
    let mut integ = Stepper::<f64>::new(dim, opts);
    if !nonlinear {
        integ.h_max = opts.dt;
    }
    let hoisted = plant.hoisted(cmd.duration());
    let mut kinks = Kinks::new(hoisted.as_ref());
    let mut t = 0.0f64;
    for p in &cmd.pieces {
        for (piece, t0, t1) in [(None, t, p.t0), (Some(p), t.max(p.t0), p.t1)] {
            for (a, b) in stepper::spans(t0, t1, &kinks.times) {
                let rhs = PlantRhs {
                    plant,
                    ss,
                    nonlinear,
                    hoisted: hoisted.as_ref().map(|h| (h, 0.5 * (a + b))),
                };
                integ.advance(&rhs, piece, a, b, &mut y)?;
                kinks.cross(b, nonlinear, &mut y);
            }
        }
        t = t.max(p.t1);
    }
    kinks.cross(cmd.duration(), nonlinear, &mut y);
    Ok((y, integ.steps[0], integ.rejected[0]))
}

pub use crate::error::SimError;
pub(crate) use crate::error::{MAX_SAMPLES, MAX_STEPS};

#[cfg(test)]
mod tests {
    use super::stepper::{GROWS_BELOW, MAX_FACTOR_BELOW, Rhs, accept_factor};
    use super::*;
    use crate::plant::{LinearModel, TankParams, TankPlant};
    use nalgebra::{DMatrix, DVector};

    struct Oscillator(f64);
    impl Rhs<f64> for Oscillator {
        fn eval(&self, _u: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[1];
            dx[1] = -self.0 * self.0 * x[0];
        }
    }

    /// The shortcuts of the step factor give what the power gives: 10 below
    /// `MAX_FACTOR_BELOW`, more than 1 below `GROWS_BELOW`.
    #[test]
    fn step_factor_shortcuts_match_the_power() {
        let full = |err: f64| (0.9 * err.powf(-1.0 / 8.0)).clamp(0.2, 10.0);
        let mut err = 1e-300;
        while err < 10.0 {
            for e in [err, err * (1.0 + 1e-9), err * 1.37] {
                let f = accept_factor(e);
                assert_eq!(f, full(e), "{e:e}");
                if e < MAX_FACTOR_BELOW {
                    assert_eq!(full(e), 10.0);
                }
                if e <= GROWS_BELOW {
                    assert!(full(e) >= 1.0, "{e:e}");
                }
            }
            err *= 1.01;
        }
        for e in [MAX_FACTOR_BELOW, GROWS_BELOW] {
            let mut x = e;
            for _ in 0..1000 {
                x = x.next_down();
            }
            while x <= e {
                assert!(full(x) >= if e == GROWS_BELOW { 1.0 } else { 10.0 });
                x = x.next_up();
            }
        }
        assert_eq!(accept_factor(0.0), 10.0);
    }

    #[test]
    fn harmonic_oscillator_closed_form() {
        let w = 7.3;
        let mut y = vec![1.0, 0.0];
        let mut integ = Stepper::<f64>::new(2, SimOptions::default());
        integ
            .advance(&Oscillator(w), None, 0.0, 3.0, &mut y)
            .unwrap();
        assert!((y[0] - (w * 3.0).cos()).abs() < 1e-9, "{}", y[0]);
        assert!((y[1] + w * (w * 3.0).sin()).abs() < 1e-8);
    }

    /// A constant-acceleration stage on one undamped mode: ψ(t) = (p a/ω²)(1 − cos ωt).
    #[test]
    fn constant_acceleration_stage_closed_form() {
        let (w, p, a, t1) = (5.0, 0.8, 0.9, 1.7);
        let plant = Plant::Matrices(LinearModel {
            m: DMatrix::identity(1, 1),
            c: DMatrix::zeros(1, 1),
            k: DMatrix::from_element(1, 1, w * w),
            b: DVector::from_element(1, p),
        });
        let ss = plant.linear().state_space();
        let cmd = Command::from_steps(&[(0.0, a), (t1, -a)]);
        let traj = simulate(&plant, &ss, &cmd, false, SimOptions::default()).unwrap();
        let x = &traj.final_state;
        assert!((x[0] - p * a / (w * w) * (1.0 - (w * t1).cos())).abs() < 1e-10);
        assert!((x[1] - p * a / w * (w * t1).sin()).abs() < 1e-9);
        // Outputs at every dt sample, the last one at T.
        assert_eq!(traj.times.len(), 171);
    }

    /// The closed form of the linear model against DOP853 (free steps, tight tolerances) on
    /// undamped and damped modal plants, the tank's linear model (undamped and damped) and a
    /// non-proportionally damped `matrices` plant, under a PSC, TORB and a ZVD-shaped TORB.
    #[test]
    fn linear_closed_form_matches_the_integrator() {
        use crate::command::shapers::{Shaper, ShaperKind};
        use crate::problem::{Limits, PlantSpec};
        let modal = |zeta: Option<Vec<f64>>| {
            Plant::from_spec(&PlantSpec::Modal {
                frequencies: vec![2.0, 5.0, 11.0],
                damping_ratios: zeta,
                participation: Some(vec![1.0, -0.5, 0.3]),
            })
        };
        let damped_tank = TankParams {
            damping_ratio: 0.02,
            ..TankParams::paper(3)
        };
        let plants = [
            modal(None),
            modal(Some(vec![0.05, 0.1, 0.02])),
            Plant::Tank(TankPlant::new(TankParams::paper(3))),
            Plant::Tank(TankPlant::new(damped_tank)),
            Plant::Matrices(LinearModel {
                m: DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 1.0]),
                c: DMatrix::from_row_slice(2, 2, &[0.4, -0.1, -0.1, 0.05]),
                k: DMatrix::from_row_slice(2, 2, &[30.0, -8.0, -8.0, 12.0]),
                b: DVector::from_vec(vec![1.0, -0.4]),
            }),
        ];
        let lim = Limits {
            distance: 0.6,
            max_velocity: 0.3,
            max_acceleration: 0.9,
            max_jerk: None,
        };
        let torb = crate::command::torb_steps(&lim);
        let zvd = Shaper::design(ShaperKind::Zvd, 4.0, 0.05, 0.05).shape_steps(&torb);
        let cmds = [
            Command::psc(&[0.4, -0.3, 0.2, 0.1, -0.05, 0.02], 1.3, 0.7),
            Command::from_steps(&torb),
            Command::from_steps(&zvd),
        ];
        let tight = SimOptions {
            rtol: 1e-13,
            atol: 1e-16,
            ..SimOptions::default()
        };
        for (ip, plant) in plants.iter().enumerate() {
            let ss = plant.linear().state_space();
            for (ic, cmd) in cmds.iter().enumerate() {
                let exact = linear_final(&ss, cmd).unwrap();
                let num = integrate_final(plant, &ss, cmd, false, tight).unwrap();
                let scale = num.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let diff = exact
                    .iter()
                    .zip(&num)
                    .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
                assert!(scale > 1e-6, "plant {ip}, command {ic}: moved");
                assert!(
                    diff <= 1e-9 * scale,
                    "plant {ip}, command {ic}: {diff:e} of {scale:e}"
                );
                // simulate_final takes the closed form on every linear point.
                assert_eq!(
                    simulate_final(plant, &ss, cmd, false, tight).unwrap(),
                    exact
                );
            }
        }
    }

    /// A hoisting pendulum's linear end state comes from the LTV integrator, and the free-step
    /// DOP853 on the time-aware path agrees with it (smooth and kinked hoists).
    #[test]
    fn hoisted_linear_end_state_matches_the_integrator() {
        use crate::plant::PendulumPlant;
        use crate::plant::hoist::{Hoist, HoistShape};
        let tight = SimOptions {
            rtol: 1e-13,
            atol: 1e-16,
            ..SimOptions::default()
        };
        for (to, shape, start, dur) in [
            (0.6, HoistShape::Smooth, 0.0, 1.0),
            (0.2, HoistShape::Linear, 0.2, 0.5),
        ] {
            let hoist = Hoist {
                to,
                start,
                duration: dur,
                shape,
            };
            let plant: Plant = PendulumPlant::new(0.35, 9.81, 0.02)
                .with_hoist(Some(hoist))
                .into();
            let ss = plant.linear().state_space();
            let cmd = Command::psc(&[0.4, -0.3, 0.2, 0.1], 1.3, 0.7);
            let exact = simulate_final(&plant, &ss, &cmd, false, tight).unwrap();
            let num = integrate_final(&plant, &ss, &cmd, false, tight).unwrap();
            let closed = linear_final(&ss, &cmd).unwrap();
            let scale = num.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..2 {
                assert!(
                    (exact[i] - num[i]).abs() < 1e-10 * scale,
                    "{exact:?} {num:?}"
                );
            }
            // not the fixed-length closed form
            assert!((exact[0] - closed[0]).abs() > 1e-4 * scale);
        }
    }

    /// Free steps agree with the sample-landing integration of the same command.
    #[test]
    fn free_steps_match_the_sampled_path() {
        let plant = Plant::Tank(TankPlant::new(TankParams::paper(3)));
        let ss = plant.linear().state_space();
        let cmd = Command::psc(&[0.4, -0.3, 0.2, 0.1, -0.05, 0.02], 1.3, 0.7);
        let opts = SimOptions::default();
        let sampled = simulate(&plant, &ss, &cmd, true, opts).unwrap().final_state;
        let free = simulate_final(&plant, &ss, &cmd, true, opts).unwrap();
        let scale = sampled.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for (a, b) in sampled.iter().zip(&free) {
            assert!((a - b).abs() < 1e-8 * scale, "{a} vs {b}");
        }
    }

    /// Free steps resolve near-zero residuals: an exact n = 5 smooth PSC (Vib% ≪ 1 on its own
    /// tank by design: 0.010 %, what Eq. 18 adds) on its tank and on tanks 10 % and 30 % off;
    /// the end-state Vib% at the default rtol 1e-10 against the same free-step integration at
    /// rtol 1e-13 (steps far below dt), and against the sample-landing path: within 2e-5 of
    /// itself and 1e-6 absolute.
    #[test]
    fn free_steps_resolve_near_zero_residuals() {
        use crate::design::{DesignContext, DesignOutcome, objective_from_spec, solve_at};
        use crate::plant::perturbed_tank;
        let base = TankPlant::new(TankParams::paper(5));
        let plant = Plant::Tank(base.clone());
        let ss = plant.linear().state_space();
        let limits = crate::problem::Limits::paper();
        let ctx = DesignContext {
            plant: &plant,
            ss: &ss,
            tau: 2.0,
            degree: 16,
            smoothness: crate::problem::Smoothness::Smooth,
            limits: &limits,
            stage: crate::design::Stage::Acceleration,
        };
        let DesignOutcome::Ok(sol) = solve_at(&ctx, objective_from_spec(None).as_ref()) else {
            panic!("no design")
        };
        let cmd = sol.command(0.3);
        let torb = crate::command::torb(&limits);
        let opts = SimOptions::default();
        let tight = SimOptions {
            rtol: 1e-13,
            atol: 1e-15,
            ..opts
        };
        let mut smallest = f64::INFINITY;
        for (fd, fc) in [(0.0, 0.0), (0.1, -0.1), (-0.3, 0.3)] {
            let p = perturbed_tank(&base, fd, fc);
            let s = p.linear().state_space();
            let pct = |x: &[f64], reference: f64| 100.0 * vib_amp(&p, x) / reference;
            let reference = vib_amp(&p, &integrate_final(&p, &s, &torb, true, tight).unwrap());
            let free = pct(
                &simulate_final(&p, &s, &cmd, true, opts).unwrap(),
                reference,
            );
            let exact = pct(
                &integrate_final(&p, &s, &cmd, true, tight).unwrap(),
                reference,
            );
            let sampled = pct(
                &simulate(&p, &s, &cmd, true, opts).unwrap().final_state,
                reference,
            );
            for v in [free, sampled] {
                assert!(
                    (v - exact).abs() <= (2e-5 * exact).max(1e-12) && (v - exact).abs() < 1e-6,
                    "({fd}, {fc}): {v} vs {exact}"
                );
            }
            smallest = smallest.min(exact);
        }
        assert!(
            smallest < 0.02,
            "the nominal residual is near zero: {smallest}"
        );
    }

    /// One integration continued at rest gives bit for bit the two it replaces: the command's
    /// own simulation (the metrics) and the simulation of the command followed by rest (the
    /// figures), on and off the dt grid, and the manoeuvre even where the rest cannot be sampled.
    #[test]
    fn continued_is_both_simulations_at_once() {
        let plant = Plant::Tank(TankPlant::new(TankParams::paper(3)));
        let ss = plant.linear().state_space();
        let opts = SimOptions::default();
        for (cmd, horizon) in [
            (
                Command::psc(&[0.4, -0.3, 0.2, 0.1, -0.05, 0.02], 1.3, 0.7),
                4.6,
            ),
            (Command::psc(&[0.4, -0.3, 0.2], 1.2345, 0.0), 3.0001), // T, horizon off the grid
            (
                Command::from_steps(&[(0.0, 0.9), (0.5, -0.9), (1.5, -0.9), (2.0, 0.9)]),
                2.4,
            ),
        ] {
            let c = simulate_continued(&plant, &ss, &cmd, horizon, true, opts).unwrap();
            let alone = simulate(&plant, &ss, &cmd, true, opts).unwrap();
            assert_eq!(c.manoeuvre.times, alone.times);
            assert_eq!(c.manoeuvre.states, alone.states);
            assert_eq!(c.manoeuvre.final_state, alone.final_state);
            assert_eq!(c.manoeuvre.steps, alone.steps);
            let longer = simulate(&plant, &ss, &cmd.followed_by_rest(horizon), true, opts).unwrap();
            let samples = c.samples().unwrap();
            assert_eq!(samples.len(), longer.states.len());
            for ((t, x), (tl, xl)) in samples.iter().zip(longer.times.iter().zip(&longer.states)) {
                assert_eq!((*t, *x), (*tl, xl.as_slice()));
            }
            assert_eq!(c.rest.as_ref().unwrap().final_state, longer.final_state);
        }
        let cmd = Command::psc(&[0.4, -0.3, 0.2], 1.0, 0.0);
        let far = 1.0 + MAX_SAMPLES as f64 * opts.dt * 2.0;
        let c = simulate_continued(&plant, &ss, &cmd, far, true, opts).unwrap();
        assert!(matches!(c.rest, Err(SimError::TooManySamples { .. })));
        assert_eq!(
            c.manoeuvre.final_state,
            simulate(&plant, &ss, &cmd, true, opts).unwrap().final_state
        );
    }

    #[test]
    fn undamped_nonlinear_tank_conserves_energy() {
        let t = TankPlant::new(TankParams::paper(3));
        let e0_state = vec![0.3, 0.01, -0.004, 0.002, 0.0, 0.0, 0.05, 0.0];
        let plant = Plant::Tank(t.clone());
        let ss = plant.linear().state_space();
        let mut y = e0_state.clone();
        let e0 = t.energy(&y);
        let rhs = PlantRhs {
            plant: &plant,
            ss: &ss,
            nonlinear: true,
            hoisted: None,
        };
        let mut integ = Stepper::<f64>::new(8, SimOptions::default());
        for k in 0..50 {
            integ
                .advance(&rhs, None, k as f64 * 0.1, (k + 1) as f64 * 0.1, &mut y)
                .unwrap();
        }
        let e1 = t.energy(&y);
        assert!(((e1 - e0) / e0.abs()).abs() < 1e-9, "{e0} → {e1}");
        assert!(y.iter().any(|v| v.abs() > 1e-3)); // it really moved
    }
}
