//! Simulation: an adaptive Dormand–Prince 5(4) integrator and the metrics of a manoeuvre.
//!
//! Hand-written because the public ODE crates pin a stale nalgebra or ship a wrong DOP853
//! interpolant. Steps never cross a piece boundary of the command (hard breakpoints) and land
//! on every output sample, so no interpolant is involved at all.

use crate::command::{Command, Piece};
use crate::plant::{Plant, StateSpace};

/// Integrator settings.
#[derive(Debug, Clone, Copy)]
pub struct SimOptions {
    /// Output sample step (s).
    pub dt: f64,
    pub rtol: f64,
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
    pub times: Vec<f64>,
    pub states: Vec<Vec<f64>>,
    pub final_state: Vec<f64>,
    pub steps: usize,
    pub rejected: usize,
}

// Dormand–Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// b − b* (fifth minus fourth order weights).
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// A right-hand side ẋ = f(t, x).
pub trait Rhs {
    fn eval(&self, t: f64, x: &[f64], dx: &mut [f64]);
}

struct PlantRhs<'a> {
    plant: &'a Plant,
    ss: &'a StateSpace,
    piece: Option<&'a Piece>,
    nonlinear: bool,
}

impl Rhs for PlantRhs<'_> {
    fn eval(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let acc = self.piece.map_or(0.0, |p| p.acceleration(t));
        if self.nonlinear {
            self.plant.nonlinear_rhs(self.ss, x, acc, dx);
        } else {
            crate::plant::linear_rhs(self.ss, x, acc, dx);
        }
    }
}

/// Reusable work space of the integrator (no allocation per step).
pub struct Integrator {
    k: [Vec<f64>; 7],
    y_new: Vec<f64>,
    tmp: Vec<f64>,
    h: f64,
    pub steps: usize,
    pub rejected: usize,
    opts: SimOptions,
}

impl Integrator {
    pub fn new(dim: usize, opts: SimOptions) -> Integrator {
        Integrator {
            k: std::array::from_fn(|_| vec![0.0; dim]),
            y_new: vec![0.0; dim],
            tmp: vec![0.0; dim],
            h: 0.0,
            steps: 0,
            rejected: 0,
            opts,
        }
    }

    /// Advances y from t0 to t1 (f smooth on [t0, t1]); the step size carries over between calls.
    pub fn advance(&mut self, f: &dyn Rhs, t0: f64, t1: f64, y: &mut [f64]) {
        let n = y.len();
        let span = t1 - t0;
        if span <= 0.0 {
            return;
        }
        if self.h <= 0.0 {
            self.h = (1e-3f64).min(span);
        }
        let mut t = t0;
        f.eval(t, y, &mut self.k[0]);
        loop {
            let remaining = t1 - t;
            let last = self.h >= remaining * (1.0 - 1e-12);
            let h = if last { remaining } else { self.h };
            for s in 1..7 {
                for i in 0..n {
                    let mut acc = y[i];
                    for (j, a) in A[s][..s].iter().enumerate() {
                        acc += h * a * self.k[j][i];
                    }
                    self.tmp[i] = acc;
                }
                let (head, tail) = self.k.split_at_mut(s);
                let _ = head;
                f.eval(t + C[s] * h, &self.tmp, &mut tail[0]);
                if s == 6 {
                    self.y_new.copy_from_slice(&self.tmp);
                }
            }
            let mut err = 0.0;
            for i in 0..n {
                let mut e = 0.0;
                for (s, es) in E.iter().enumerate() {
                    e += es * self.k[s][i];
                }
                let sc = self.opts.atol + self.opts.rtol * y[i].abs().max(self.y_new[i].abs());
                err += (h * e / sc).powi(2);
            }
            let err = (err / n as f64).sqrt();
            if err <= 1.0 {
                self.steps += 1;
                t = if last { t1 } else { t + h };
                y.copy_from_slice(&self.y_new);
                let (first, rest) = self.k.split_at_mut(1);
                first[0].copy_from_slice(&rest[5]); // FSAL
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                if !last || fac < 1.0 {
                    self.h = h * fac;
                }
                if last {
                    return;
                }
            } else {
                self.rejected += 1;
                self.h = h * (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
            }
        }
    }
}

/// Simulates the plant from rest under the command, with outputs on the dt grid.
/// `nonlinear` selects Eq. 18 (tank) instead of Eq. 19.
pub fn simulate(
    plant: &Plant,
    ss: &StateSpace,
    cmd: &Command,
    nonlinear: bool,
    opts: SimOptions,
) -> Trajectory {
    let dim = 2 * plant.coordinates();
    let t_end = cmd.duration();
    let n_samples = (t_end / opts.dt + 1e-9).floor() as usize;
    let samples: Vec<f64> = (0..=n_samples).map(|j| j as f64 * opts.dt).collect();
    let mut stops: Vec<f64> = samples.clone();
    for p in &cmd.pieces {
        stops.push(p.t0);
        stops.push(p.t1);
    }
    stops.push(t_end);
    stops.sort_by(f64::total_cmp);
    stops.dedup_by(|a, b| (*a - *b).abs() < 1e-12);

    let mut y = vec![0.0; dim];
    let mut integ = Integrator::new(dim, opts);
    let mut states = Vec::with_capacity(samples.len());
    let mut next_sample = 0;
    let mut piece_idx = 0;
    let mut t = 0.0;
    for &stop in &stops {
        if stop > t {
            while piece_idx + 1 < cmd.pieces.len() && cmd.pieces[piece_idx].t1 <= t + 1e-12 {
                piece_idx += 1;
            }
            let piece = cmd
                .pieces
                .get(piece_idx)
                .filter(|p| t + 1e-12 >= p.t0 && t < p.t1);
            let rhs = PlantRhs {
                plant,
                ss,
                piece,
                nonlinear,
            };
            integ.advance(&rhs, t, stop, &mut y);
            t = stop;
        }
        while next_sample < samples.len() && (samples[next_sample] - t).abs() < 1e-9 {
            states.push(y.clone());
            next_sample += 1;
        }
    }
    Trajectory {
        times: samples[..states.len()].to_vec(),
        states,
        final_state: y,
        steps: integ.steps,
        rejected: integ.rejected,
    }
}

/// Residual vibration amplitude at the end of the manoeuvre (Eq. 25):
/// Σ_k w_k sqrt(x_k² + (ẋ_k/ω_n,k)²), with w = 1 for θ and 1/h for each q_i of a tank.
pub fn vib_amp(plant: &Plant, x: &[f64]) -> f64 {
    let n = plant.coordinates();
    let w = plant.vib_frequencies();
    let weights = plant.vib_weights();
    (0..n)
        .map(|k| weights[k] * (x[k] * x[k] + (x[n + k] / w[k]).powi(2)).sqrt())
        .sum()
}

/// Metrics of one simulated manoeuvre.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// Q: root mean square of Σ q_i over the dt samples on [0, T] (mm); tanks only.
    pub q_rms_mm: Option<f64>,
    /// Peak |Σ q_i| over the samples (mm): surface motion at the wall; tanks only.
    pub peak_surface_mm: Option<f64>,
    /// Peak |θ| over the samples (rad); tanks only.
    pub peak_swing: Option<f64>,
    /// Eq. 25 at T.
    pub vib_amp: f64,
    /// Largest |state| at T.
    pub residual_state: f64,
}

pub fn metrics(plant: &Plant, traj: &Trajectory) -> Metrics {
    let vib = vib_amp(plant, &traj.final_state);
    let residual_state = traj.final_state.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    match plant {
        Plant::Tank(t) => {
            let n = t.params.modes;
            let surf: Vec<f64> = traj
                .states
                .iter()
                .map(|x| x[1..=n].iter().sum::<f64>())
                .collect();
            let q = (surf.iter().map(|s| s * s).sum::<f64>() / surf.len() as f64).sqrt();
            let peak = surf.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let swing = traj.states.iter().fold(0.0f64, |a, x| a.max(x[0].abs()));
            Metrics {
                q_rms_mm: Some(q * 1e3),
                peak_surface_mm: Some(peak * 1e3),
                peak_swing: Some(swing),
                vib_amp: vib,
                residual_state,
            }
        }
        _ => Metrics {
            q_rms_mm: None,
            peak_surface_mm: None,
            peak_swing: None,
            vib_amp: vib,
            residual_state,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{LinearModel, TankParams, TankPlant};
    use nalgebra::{DMatrix, DVector};

    struct Oscillator(f64);
    impl Rhs for Oscillator {
        fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[1];
            dx[1] = -self.0 * self.0 * x[0];
        }
    }

    #[test]
    fn harmonic_oscillator_closed_form() {
        let w = 7.3;
        let mut y = vec![1.0, 0.0];
        let mut integ = Integrator::new(2, SimOptions::default());
        integ.advance(&Oscillator(w), 0.0, 3.0, &mut y);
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
        let traj = simulate(&plant, &ss, &cmd, false, SimOptions::default());
        let x = &traj.final_state;
        assert!((x[0] - p * a / (w * w) * (1.0 - (w * t1).cos())).abs() < 1e-10);
        assert!((x[1] - p * a / w * (w * t1).sin()).abs() < 1e-9);
        // Outputs at every dt sample, the last one at T.
        assert_eq!(traj.times.len(), 171);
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
            piece: None,
            nonlinear: true,
        };
        let mut integ = Integrator::new(8, SimOptions::default());
        for k in 0..50 {
            integ.advance(&rhs, k as f64 * 0.1, (k + 1) as f64 * 0.1, &mut y);
        }
        let e1 = t.energy(&y);
        assert!(((e1 - e0) / e0.abs()).abs() < 1e-9, "{e0} → {e1}");
        assert!(y.iter().any(|v| v.abs() > 1e-3)); // it really moved
    }
}
