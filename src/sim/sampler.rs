//! Sampled simulations: the stepper lands on every output sample and piece boundary (no
//! interpolant), and one integration can go on at rest past the command.

use super::stepper::{PlantRhs, Stepper};
use super::{Kinks, MAX_SAMPLES, SimError, SimOptions, Trajectory};
use crate::plant::hoist::Hoisted;
use crate::command::Command;
use crate::plant::{Plant, StateSpace};

/// The output samples j·dt ≤ `t_end` (to within 1e-9 dt).
fn sample_times(t_end: f64, dt: f64) -> Result<Vec<f64>, SimError> {
    let samples_f = (t_end / dt + 1e-9).floor();
    if !(samples_f.is_finite() && samples_f <= MAX_SAMPLES as f64) {
        return Err(SimError::TooManySamples { samples: samples_f });
    }
    Ok((0..=samples_f as usize).map(|j| j as f64 * dt).collect())
}

/// Where the integrator stops: every sample, piece boundary and the end of `cmd`, sorted,
/// stops within 1e-12 s of the one before merged into it.
fn stops_of(cmd: &Command, samples: &[f64], kinks: &[f64]) -> Vec<f64> {
    let mut stops: Vec<f64> = samples.to_vec();
    stops.extend_from_slice(kinks);
    for p in &cmd.pieces {
        stops.push(p.t0);
        stops.push(p.t1);
    }
    stops.push(cmd.duration());
    stops.sort_by(f64::total_cmp);
    stops.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    stops
}

#[cfg(test)]
thread_local! {
    /// Sampled simulations started on this thread (tests count them).
    pub(crate) static SAMPLED_RUNS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// One sampled integration from rest: it goes through a list of stops, recording the state
/// at every sample it lands on, and can be resumed with more stops (and another command that
/// extends the first).
struct Sampler<'a> {
    plant: &'a Plant,
    ss: &'a StateSpace,
    nonlinear: bool,
    /// The hoisted plant of the manoeuvre (`Plant::hoisted`), where the plant hoists.
    hoisted: Option<&'a Hoisted>,
    /// Its kinks, crossed (the state jumping) as the integration reaches them.
    kinks: Kinks<'a>,
    samples: Vec<f64>,
    integ: Stepper<f64>,
    y: Vec<f64>,
    states: Vec<Vec<f64>>,
    piece_idx: usize,
    t: f64,
}

impl<'a> Sampler<'a> {
    fn new(
        plant: &'a Plant,
        ss: &'a StateSpace,
        nonlinear: bool,
        opts: SimOptions,
        samples: Vec<f64>,
        hoisted: Option<&'a Hoisted>,
    ) -> Sampler<'a> {
        #[cfg(test)]
        SAMPLED_RUNS.with(|c| c.set(c.get() + 1));
        let dim = 2 * plant.coordinates();
        Sampler {
            plant,
            ss,
            nonlinear,
            hoisted,
            kinks: Kinks::new(hoisted),
            states: Vec::with_capacity(samples.len()),
            samples,
            integ: Stepper::new(dim, opts),
            y: vec![0.0; dim],
            piece_idx: 0,
            t: 0.0,
        }
    }

    /// Integrates under `cmd` through `stops` (all after the last one done).
    fn run(&mut self, cmd: &Command, stops: &[f64]) -> Result<(), SimError> {
        for &stop in stops {
            let t = self.t;
            if stop > t {
                while self.piece_idx + 1 < cmd.pieces.len()
                    && cmd.pieces[self.piece_idx].t1 <= t + 1e-12
                {
                    self.piece_idx += 1;
                }
                let piece = cmd
                    .pieces
                    .get(self.piece_idx)
                    .filter(|p| t + 1e-12 >= p.t0 && t < p.t1);
                let rhs = PlantRhs {
                    plant: self.plant,
                    ss: self.ss,
                    nonlinear: self.nonlinear,
                    hoisted: self.hoisted.map(|h| (h, 0.5 * (t + stop))),
                };
                self.integ.advance(&rhs, piece, t, stop, &mut self.y)?;
                self.t = stop;
            }
            self.kinks.cross(self.t, self.nonlinear, &mut self.y);
            while let Some(&s) = self.samples.get(self.states.len()) {
                if (s - self.t).abs() >= 1e-9 {
                    break;
                }
                self.states.push(self.y.clone());
            }
        }
        Ok(())
    }

    /// The samples `from..` recorded so far, the current state as the final one.
    fn trajectory(&self, from: usize, to: usize) -> Trajectory {
        Trajectory {
            times: self.samples[from..to].to_vec(),
            states: self.states[from..to].to_vec(),
            final_state: self.y.clone(),
            steps: self.integ.steps[0],
            rejected: self.integ.rejected[0],
        }
    }
}

/// Simulates the plant from rest under the command, with outputs on the dt grid.
/// `nonlinear` selects Eq. 18 (tank) instead of Eq. 19.
///
/// ```
/// use psc::internals::{command::Command, plant::Plant, problem::PlantSpec, sim};
/// // ψ̈ + ω²ψ = ü with ü = 1 on [0, 1): ψ(t) = (1 − cos ωt)/ω² while it lasts.
/// let plant = Plant::from_spec(&PlantSpec::Modal {
///     frequencies: vec![2.0], damping_ratios: None, participation: None });
/// let ss = plant.linear().state_space();
/// let cmd = Command::from_steps(&[(0.0, 1.0), (1.0, -1.0)]);
/// let tr = sim::simulate(&plant, &ss, &cmd, false, sim::SimOptions { dt: 0.25, ..Default::default() }).unwrap();
/// assert_eq!(tr.times, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
/// for (t, x) in tr.times.iter().zip(&tr.states) {
///     assert!((x[0] - (1.0 - (2.0 * t).cos()) / 4.0).abs() < 1e-10);
/// }
/// assert!((sim::vib_amp(&plant, &tr.final_state) - (1.0 - 2f64.cos()).hypot(2f64.sin()) / 4.0).abs() < 1e-10);
/// ```
pub fn simulate(
    plant: &Plant,
    ss: &StateSpace,
    cmd: &Command,
    nonlinear: bool,
    opts: SimOptions,
) -> Result<Trajectory, SimError> {
    let samples = sample_times(cmd.duration(), opts.dt)?;
    let stops = stops_of(cmd, &samples, &plant.model_kinks(cmd.duration()));
    let hoisted = plant.hoisted(cmd.duration());
    let mut s = Sampler::new(plant, ss, nonlinear, opts, samples, hoisted.as_ref());
    s.run(cmd, &stops)?;
    Ok(s.trajectory(0, s.states.len()))
}

/// A simulation that goes on at rest (ü = 0) after its command, to a later horizon.
#[derive(Debug, Clone)]
pub struct Continued {
    /// The command's own trajectory: exactly what [`simulate`] returns.
    pub manoeuvre: Trajectory,
    /// The samples after it, up to the horizon (`final_state`: the state there), or why the
    /// integration past the end of the command failed.
    pub rest: Result<Trajectory, SimError>,
}

impl Continued {
    /// Every sample (t, state) on [0, horizon], the manoeuvre's first (none when `rest` failed).
    pub fn samples(&self) -> Result<Vec<(f64, &[f64])>, SimError> {
        let rest = self.rest.as_ref().map_err(Clone::clone)?;
        Ok([&self.manoeuvre, rest]
            .into_iter()
            .flat_map(|tr| {
                tr.times
                    .iter()
                    .copied()
                    .zip(tr.states.iter().map(Vec::as_slice))
            })
            .collect())
    }

    /// [`Continued::samples`] thinned evenly to at most `most` + 1: every k-th sample,
    /// k = ⌈len/most⌉, and always the last; owned, so that the full trajectory can go.
    pub fn thinned(&self, most: usize) -> Result<Vec<(f64, Vec<f64>)>, SimError> {
        let all = self.samples()?;
        Ok(thinned_indices(all.len(), most)
            .into_iter()
            .map(|k| (all[k].0, all[k].1.to_vec()))
            .collect())
    }
}

/// Every `k`-th index of `0..len` so that at most `most` (+ the last) remain, always with the last.
pub(crate) fn thinned_indices(len: usize, most: usize) -> Vec<usize> {
    if len == 0 {
        return Vec::new();
    }
    let k = len.div_ceil(most.max(1)).max(1);
    let mut idx: Vec<usize> = (0..len).step_by(k).collect();
    if idx.last() != Some(&(len - 1)) {
        idx.push(len - 1);
    }
    idx
}

/// [`simulate`] of `cmd`, then of the plant at rest (ü = 0) up to `horizon` in the same
/// integration: the manoeuvre's trajectory is [`simulate`]'s (metrics at T are unchanged), and
/// its continuation is the sampled simulation of [`Command::followed_by_rest`] — one
/// integration instead of two.
///
/// ```
/// use psc::internals::{command::Command, plant::Plant, problem::PlantSpec, sim};
/// let plant = Plant::from_spec(&PlantSpec::Modal {
///     frequencies: vec![2.0], damping_ratios: None, participation: None });
/// let ss = plant.linear().state_space();
/// let cmd = Command::from_steps(&[(0.0, 1.0), (1.0, -1.0)]); // ü = 1 on [0, 1)
/// let opts = sim::SimOptions::default();
/// let c = sim::simulate_continued(&plant, &ss, &cmd, 3.0, false, opts).unwrap();
/// let alone = sim::simulate(&plant, &ss, &cmd, false, opts).unwrap();
/// assert_eq!(c.manoeuvre.final_state, alone.final_state);
/// // after the step: free oscillation ψ(t) = (cos ω(t−1) − cos ωt)/ω², ω = 2
/// let (t, x) = *c.samples().unwrap().last().unwrap();
/// assert_eq!(t, 3.0);
/// assert!((x[0] - ((2.0f64 * 2.0).cos() - (2.0f64 * 3.0).cos()) / 4.0).abs() < 1e-9);
/// ```
pub fn simulate_continued(
    plant: &Plant,
    ss: &StateSpace,
    cmd: &Command,
    horizon: f64,
    nonlinear: bool,
    opts: SimOptions,
) -> Result<Continued, SimError> {
    let own = sample_times(cmd.duration(), opts.dt)?;
    let kinks = plant.model_kinks(cmd.duration());
    let own_stops = stops_of(cmd, &own, &kinks);
    let longer = cmd.followed_by_rest(horizon);
    let samples = match sample_times(longer.duration(), opts.dt) {
        Ok(s) => s,
        Err(e) => {
            return Ok(Continued {
                manoeuvre: simulate(plant, ss, cmd, nonlinear, opts)?,
                rest: Err(e),
            });
        }
    };
    let stops = stops_of(&longer, &samples, &kinks);
    if !stops.starts_with(&own_stops) {
        // not one integration (never seen): simulate both, as if apart
        return Ok(Continued {
            manoeuvre: simulate(plant, ss, cmd, nonlinear, opts)?,
            rest: simulate(plant, ss, &longer, nonlinear, opts).map(|mut tr| {
                tr.times.drain(..own.len().min(tr.times.len()));
                tr.states.drain(..own.len().min(tr.states.len()));
                tr
            }),
        });
    }
    let hoisted = plant.hoisted(cmd.duration());
    let mut s = Sampler::new(plant, ss, nonlinear, opts, samples, hoisted.as_ref());
    s.run(cmd, &own_stops)?;
    let k = s.states.len().min(own.len());
    let manoeuvre = s.trajectory(0, k);
    let rest = s
        .run(&longer, &stops[own_stops.len()..])
        .map(|()| s.trajectory(k, s.states.len()));
    Ok(Continued { manoeuvre, rest })
}
