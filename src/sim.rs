//! Simulation: an adaptive Dormand–Prince 8(5,3) integrator (DOP853) and the metrics of a manoeuvre.
//!
//! Hand-written because the public ODE crates pin a stale nalgebra or ship a wrong DOP853
//! interpolant. Steps never cross a piece boundary of the command (hard breakpoints) and land
//! on every output sample, so no interpolant is involved at all.
//!
//! Runs that need only the end state (sweep, grid and reference points) take free steps
//! (`integrate_final`: only the command's piece boundaries stop them, as in the Python
//! reference's `solve_ivp`), or the closed form where the model is linear (`linear_final`);
//! `simulate_final_many` runs the nonlinear ones of one command four tanks at a time side by
//! side, each lane bit for bit its one-by-one result. The hot loop (stage sums, stage
//! accelerations, the tank's right-hand side) keeps every floating-point operation and its
//! order from the straightforward form (lanes are IEEE +, −, ×, ÷ without fusion; sin θ, cos θ
//! come from `numeric::sin_cos`), so speed work here must not move a digit of `results/`.

use crate::command::{Command, Piece};
use crate::plant::{Plant, StateSpace};
pub use crate::problem::Amplitude;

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

// Dormand–Prince 8(5,3) tableau (Hairer, Nørsett & Wanner, DOP853): 12 stages, the 13th
// evaluation f(t + h, y_new) is first-same-as-last and feeds the two error estimators.
#[allow(clippy::excessive_precision)] // the published digits, kept as printed
const C: [f64; 12] = [
    0.0,
    0.526001519587677318785587544488e-01,
    0.789002279381515978178381316732e-01,
    0.118350341907227396726757197510,
    0.281649658092772603273242802490,
    0.333333333333333333333333333333,
    0.25,
    0.307692307692307692307692307692,
    0.651282051282051282051282051282,
    0.6,
    0.857142857142857142857142857142,
    1.0,
];
#[allow(clippy::excessive_precision)] // the published digits, kept as printed
const A: [[f64; 12]; 13] = [
    [0.0; 12],
    [
        5.26001519587677318785587544488e-2,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
    ],
    [
        1.97250569845378994544595329183e-2,
        5.91751709536136983633785987549e-2,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
    ],
    [
        2.95875854768068491816892993775e-2,
        0.,
        8.87627564304205475450678981324e-2,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
    ],
    [
        2.41365134159266685502369798665e-1,
        0.,
        -8.84549479328286085344864962717e-1,
        9.24834003261792003115737966543e-1,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
    ],
    [
        3.7037037037037037037037037037e-2,
        0.,
        0.,
        1.70828608729473871279604482173e-1,
        1.25467687566822425016691814123e-1,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
    ],
    [
        3.7109375e-2,
        0.,
        0.,
        1.70252211019544039314978060272e-1,
        6.02165389804559606850219397283e-2,
        -1.7578125e-2,
        0.,
        0.,
        0.,
        0.,
        0.,
        0.,
    ],
    [
        3.70920001185047927108779319836e-2,
        0.,
        0.,
        1.70383925712239993810214054705e-1,
        1.07262030446373284651809199168e-1,
        -1.53194377486244017527936158236e-2,
        8.27378916381402288758473766002e-3,
        0.,
        0.,
        0.,
        0.,
        0.,
    ],
    [
        6.24110958716075717114429577812e-1,
        0.,
        0.,
        -3.36089262944694129406857109825,
        -8.68219346841726006818189891453e-1,
        2.75920996994467083049415600797e1,
        2.01540675504778934086186788979e1,
        -4.34898841810699588477366255144e1,
        0.,
        0.,
        0.,
        0.,
    ],
    [
        4.77662536438264365890433908527e-1,
        0.,
        0.,
        -2.48811461997166764192642586468,
        -5.90290826836842996371446475743e-1,
        2.12300514481811942347288949897e1,
        1.52792336328824235832596922938e1,
        -3.32882109689848629194453265587e1,
        -2.03312017085086261358222928593e-2,
        0.,
        0.,
        0.,
    ],
    [
        -9.3714243008598732571704021658e-1,
        0.,
        0.,
        5.18637242884406370830023853209,
        1.09143734899672957818500254654,
        -8.14978701074692612513997267357,
        -1.85200656599969598641566180701e1,
        2.27394870993505042818970056734e1,
        2.49360555267965238987089396762,
        -3.0467644718982195003823669022,
        0.,
        0.,
    ],
    [
        2.27331014751653820792359768449,
        0.,
        0.,
        -1.05344954667372501984066689879e1,
        -2.00087205822486249909675718444,
        -1.79589318631187989172765950534e1,
        2.79488845294199600508499808837e1,
        -2.85899827713502369474065508674,
        -8.87285693353062954433549289258,
        1.23605671757943030647266201528e1,
        6.43392746015763530355970484046e-1,
        0.,
    ],
    // The eighth-order weights b (row 12 of the extended tableau).
    [
        5.42937341165687622380535766363e-2,
        0.,
        0.,
        0.,
        0.,
        4.45031289275240888144113950566,
        1.89151789931450038304281599044,
        -5.8012039600105847814672114227,
        3.1116436695781989440891606237e-1,
        -1.52160949662516078556178806805e-1,
        2.01365400804030348374776537501e-1,
        4.47106157277725905176885569043e-2,
    ],
];
/// Fifth-order error weights (13 entries: the 12 stages and the FSAL evaluation).
#[allow(clippy::excessive_precision)] // the published digits, kept as printed
const E5: [f64; 13] = [
    0.1312004499419488073250102996e-1,
    0.,
    0.,
    0.,
    0.,
    -0.1225156446376204440720569753e1,
    -0.4957589496572501915214079952,
    0.1664377182454986536961530415e1,
    -0.3503288487499736816886487290,
    0.3341791187130174790297318841,
    0.8192320648511571246570742613e-1,
    -0.2235530786388629525884427845e-1,
    0.,
];
/// Third-order error weights: b minus the third-order weights (0.2440…, 0.7338…, 0.0220…).
#[allow(clippy::excessive_precision)] // the published digits, kept as printed
const E3: [f64; 13] = [
    5.42937341165687622380535766363e-2 - 0.244094488188976377952755905512,
    0.,
    0.,
    0.,
    0.,
    4.45031289275240888144113950566,
    1.89151789931450038304281599044,
    -5.8012039600105847814672114227,
    3.1116436695781989440891606237e-1 - 0.733846688281611857341361741547,
    -1.52160949662516078556178806805e-1,
    2.01365400804030348374776537501e-1,
    4.47106157277725905176885569043e-2 - 0.220588235294117647058823529412e-1,
    0.,
];

/// The nonzero entries of each row of [`A`] (column indices, ascending) and their count: the
/// stage sums visit only these, in the order of the row.
const STAGE_TERMS: ([[usize; 12]; 13], [usize; 13]) = {
    let mut cols = [[0usize; 12]; 13];
    let mut count = [0usize; 13];
    let mut s = 0;
    while s < 13 {
        let mut j = 0;
        while j < 12 {
            if A[s][j] != 0.0 {
                cols[s][count[s]] = j;
                count[s] += 1;
            }
            j += 1;
        }
        s += 1;
    }
    (cols, count)
};

/// The evaluations that enter the error estimates (every other weight of [`E5`] and [`E3`] is 0).
const ERROR_TERMS: [usize; 8] = [0, 5, 6, 7, 8, 9, 10, 11];

/// A right-hand side ẋ = f(u(t), x): a state equation driven by one forcing u(t).
pub(crate) trait Rhs {
    /// u(t) at each of the times (all inside one smooth piece of the forcing).
    fn forcing<const N: usize>(&self, times: &[f64; N]) -> [f64; N];
    /// ẋ at the state x under the forcing value u.
    fn eval(&self, u: f64, x: &[f64], dx: &mut [f64]);
}

struct PlantRhs<'a> {
    plant: &'a Plant,
    ss: &'a StateSpace,
    piece: Option<&'a Piece>,
    nonlinear: bool,
}

impl<'a> PlantRhs<'a> {
    fn new(
        plant: &'a Plant,
        ss: &'a StateSpace,
        piece: Option<&'a Piece>,
        nonlinear: bool,
    ) -> PlantRhs<'a> {
        PlantRhs {
            plant,
            ss,
            piece,
            nonlinear,
        }
    }
}

impl Rhs for PlantRhs<'_> {
    /// ü at the times: [`piece_forcing`].
    #[inline]
    fn forcing<const N: usize>(&self, times: &[f64; N]) -> [f64; N] {
        piece_forcing(self.piece, times)
    }

    #[inline]
    fn eval(&self, u: f64, x: &[f64], dx: &mut [f64]) {
        if self.nonlinear {
            self.plant.nonlinear_rhs(self.ss, x, u, dx);
        } else {
            crate::plant::linear_rhs(self.ss, x, u, dx);
        }
    }
}

/// ü of one piece (0 outside every piece) at the times: [`Piece::acceleration`]'s arithmetic,
/// the polynomial's Clenshaw recurrences of all the times run side by side.
#[inline]
fn piece_forcing<const N: usize>(piece: Option<&Piece>, times: &[f64; N]) -> [f64; N] {
    use crate::command::{Shape, basis};
    match piece.map(|p| (p, &p.shape)) {
        None => [0.0; N],
        Some((_, Shape::Constant(v))) => [*v; N],
        Some((
            p,
            Shape::Polynomial {
                coefficients,
                tau,
                sign,
            },
        )) => {
            let s = times.map(|t| (t - p.t0) / tau);
            basis::eval_many(coefficients, &s).map(|v| sign * v)
        }
    }
}

/// Stage S of a step: out = y + h Σ_j a_Sj k_j over the nonzero a_Sj in their order, element
/// by element (the same arithmetic as one axpy loop per term), four elements at a time in
/// registers; the terms are constants of S, so the loop over them unrolls.
#[inline(always)]
fn stage_sum<const S: usize>(y: &[f64], k: &[f64], h: f64, out: &mut [f64]) {
    const { assert!(S >= 1 && S < 13) };
    let dim = y.len();
    let terms = STAGE_TERMS.1[S];
    let cols = &STAGE_TERMS.0[S];
    let mut ha = [0.0; 12];
    let mut rows: [&[f64]; 12] = [&[]; 12];
    for idx in 0..terms {
        ha[idx] = h * A[S][cols[idx]];
        rows[idx] = &k[cols[idx] * dim..][..dim];
    }
    let (ha, rows) = (&ha[..terms], &rows[..terms]);
    let out = &mut out[..dim];
    let mut i = 0;
    while i + 4 <= dim {
        let mut acc = [y[i], y[i + 1], y[i + 2], y[i + 3]];
        for (row, &a) in rows.iter().zip(ha) {
            let kj = &row[i..i + 4];
            for l in 0..4 {
                acc[l] += a * kj[l];
            }
        }
        out[i..i + 4].copy_from_slice(&acc);
        i += 4;
    }
    for i in i..dim {
        let mut acc = y[i];
        for (row, &a) in rows.iter().zip(ha) {
            acc += a * row[i];
        }
        out[i] = acc;
    }
}

/// Below this error estimate DOP853's step factor 0.9 err^(-1/8) exceeds 1 (0.9⁸, less a
/// margin of 1e-6 relative that covers the rounding of the power).
const GROWS_BELOW: f64 = 0.430_467_21 * (1.0 - 1e-6);
/// Below this one it exceeds 10, the largest factor ((0.9/10)⁸, the same margin).
const MAX_FACTOR_BELOW: f64 = 4.304_672_1e-9 * (1.0 - 1e-6);

/// The factor of the next step after an accepted one: 0.9 err^(-1/8) clamped to [0.2, 10]
/// (10 for err = 0); the power is taken only where the clamp does not decide.
#[inline]
fn accept_factor(err: f64) -> f64 {
    if err < MAX_FACTOR_BELOW {
        10.0
    } else {
        (0.9 * err.powf(-1.0 / 8.0)).clamp(0.2, 10.0)
    }
}

/// DOP853's error norm of a step of size h from the squared sums of the fifth- and third-order
/// estimates over n components (0 where both vanish).
#[inline]
fn error_norm(h: f64, e5: f64, e3: f64, n: usize) -> f64 {
    if e5 == 0.0 && e3 == 0.0 {
        0.0
    } else {
        h * e5 / (((e5 + 0.01 * e3) * n as f64).sqrt())
    }
}

/// The step size after an attempt of size `h` with error norm `err` (accepted where ≤ 1; `last`:
/// it ended the span; `current`: the step size before it, kept where a last step would grow it;
/// a capped step stays at h_max). A NaN error estimate (non-finite stages) gives NaN, which the
/// integrators' guard stops.
#[inline]
fn next_step(h: f64, err: f64, last: bool, h_max: f64, current: f64) -> f64 {
    if err <= 1.0 {
        if !last && h >= h_max && err <= GROWS_BELOW {
            // Capped: h·fac ≥ h = h_max, which the next step cuts back to h_max.
            h
        } else {
            let fac = accept_factor(err);
            if !last || fac < 1.0 { h * fac } else { current }
        }
    } else if err.is_finite() {
        h * (0.9 * err.powf(-1.0 / 8.0)).clamp(0.2, 1.0)
    } else {
        f64::NAN
    }
}

/// Reusable work space of the integrator (no allocation per step).
pub(crate) struct Integrator {
    /// The 13 stage derivatives, stage s at [s·dim, (s+1)·dim).
    k: Vec<f64>,
    y_new: Vec<f64>,
    tmp: Vec<f64>,
    h: f64,
    /// Longest step (∞ unless set).
    pub h_max: f64,
    pub steps: usize,
    pub rejected: usize,
    opts: SimOptions,
}

impl Integrator {
    pub fn new(dim: usize, opts: SimOptions) -> Integrator {
        Integrator {
            k: vec![0.0; 13 * dim],
            y_new: vec![0.0; dim],
            tmp: vec![0.0; dim],
            h: 0.0,
            h_max: f64::INFINITY,
            steps: 0,
            rejected: 0,
            opts,
        }
    }

    /// Advances y from t0 to t1 (f smooth on [t0, t1]); the step size carries over between calls.
    /// Error control as in DOP853: the fifth-order estimate, damped by the third-order one.
    /// Fails (instead of running on) when the steps of one simulation exceed [`MAX_STEPS`] or
    /// the state or the step size stopped being finite.
    pub(crate) fn advance<F: Rhs>(
        &mut self,
        f: &F,
        t0: f64,
        t1: f64,
        y: &mut [f64],
    ) -> Result<(), SimError> {
        let n = y.len();
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(());
        }
        if self.h <= 0.0 {
            self.h = (1e-3f64).min(span);
        }
        let mut t = t0;
        f.eval(f.forcing(&[t])[0], y, &mut self.k[..n]);
        loop {
            crate::interrupt::check();
            if self.steps + self.rejected >= MAX_STEPS {
                return Err(SimError::TooManySteps { t });
            }
            if !(self.h.is_finite() && self.h > 0.0) || y.iter().any(|v| !v.is_finite()) {
                return Err(SimError::NonFinite { t });
            }
            self.h = self.h.min(self.h_max);
            let remaining = t1 - t;
            let last = self.h >= remaining * (1.0 - 1e-12);
            let h = if last { remaining } else { self.h };
            // The forcing at the 12 stage times t + c_s h (the last at t + h exactly).
            let times: [f64; 12] =
                std::array::from_fn(|i| if i == 11 { t + h } else { t + C[i + 1] * h });
            let u = f.forcing(&times);
            // Stage s: y + h Σ_j a_sj k_j, then k_s = f(u_s, ·); the last row (the eighth-order
            // weights) is y_new.
            macro_rules! stage {
                ($s:literal) => {{
                    let (done, rest) = self.k.split_at_mut($s * n);
                    let out = if $s == 12 {
                        &mut self.y_new
                    } else {
                        &mut self.tmp
                    };
                    stage_sum::<$s>(y, done, h, out);
                    f.eval(u[$s - 1], out, &mut rest[..n]);
                }};
            }
            stage!(1);
            stage!(2);
            stage!(3);
            stage!(4);
            stage!(5);
            stage!(6);
            stage!(7);
            stage!(8);
            stage!(9);
            stage!(10);
            stage!(11);
            stage!(12);
            let (mut e5, mut e3) = (0.0, 0.0);
            for i in 0..n {
                let (mut err5, mut err3) = (0.0, 0.0);
                for &s in &ERROR_TERMS {
                    let ks = self.k[s * n + i];
                    err5 += E5[s] * ks;
                    err3 += E3[s] * ks;
                }
                let sc = self.opts.atol + self.opts.rtol * y[i].abs().max(self.y_new[i].abs());
                e5 += (err5 / sc).powi(2);
                e3 += (err3 / sc).powi(2);
            }
            let err = error_norm(h, e5, e3, n);
            self.h = next_step(h, err, last, self.h_max, self.h);
            if err <= 1.0 {
                self.steps += 1;
                t = if last { t1 } else { t + h };
                y.copy_from_slice(&self.y_new);
                self.k.copy_within(12 * n..13 * n, 0); // FSAL: k[12] = f(t + h, y_new)
                if last {
                    return Ok(());
                }
            } else {
                self.rejected += 1;
            }
        }
    }
}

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
fn stops_of(cmd: &Command, samples: &[f64]) -> Vec<f64> {
    let mut stops: Vec<f64> = samples.to_vec();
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
    samples: Vec<f64>,
    integ: Integrator,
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
    ) -> Sampler<'a> {
        #[cfg(test)]
        SAMPLED_RUNS.with(|c| c.set(c.get() + 1));
        let dim = 2 * plant.coordinates();
        Sampler {
            plant,
            ss,
            nonlinear,
            states: Vec::with_capacity(samples.len()),
            samples,
            integ: Integrator::new(dim, opts),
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
                let rhs = PlantRhs::new(self.plant, self.ss, piece, self.nonlinear);
                self.integ.advance(&rhs, t, stop, &mut self.y)?;
                self.t = stop;
            }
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
            steps: self.integ.steps,
            rejected: self.integ.rejected,
        }
    }
}

/// Simulates the plant from rest under the command, with outputs on the dt grid.
/// `nonlinear` selects Eq. 18 (tank) instead of Eq. 19.
///
/// ```
/// use psc::{command::Command, plant::Plant, problem::PlantSpec, sim};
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
    let stops = stops_of(cmd, &samples);
    let mut s = Sampler::new(plant, ss, nonlinear, opts, samples);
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
/// use psc::{command::Command, plant::Plant, problem::PlantSpec, sim};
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
    let own_stops = stops_of(cmd, &own);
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
    let stops = stops_of(&longer, &samples);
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
    let mut s = Sampler::new(plant, ss, nonlinear, opts, samples);
    s.run(cmd, &own_stops)?;
    let k = s.states.len().min(own.len());
    let manoeuvre = s.trajectory(0, k);
    let rest = s
        .run(&longer, &stops[own_stops.len()..])
        .map(|()| s.trajectory(k, s.states.len()));
    Ok(Continued { manoeuvre, rest })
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
    } else {
        linear_final(ss, cmd)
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
    let dim = 2 * plant.coordinates();
    let mut y = vec![0.0; dim];
    let mut integ = Integrator::new(dim, opts);
    if !nonlinear {
        integ.h_max = opts.dt;
    }
    let mut t = 0.0f64;
    for p in &cmd.pieces {
        for (piece, t0, t1) in [(None, t, p.t0), (Some(p), t.max(p.t0), p.t1)] {
            integ.advance(&PlantRhs::new(plant, ss, piece, nonlinear), t0, t1, &mut y)?;
        }
        t = t.max(p.t1);
    }
    Ok(y)
}

/// Simulations run side by side by [`simulate_final_many`].
pub(crate) use crate::plant::LANES;
use crate::plant::{Lanes, TankLanes};

/// Stage S of a step of every lane: [`stage_sum`] with each lane's own step size, one
/// [`Lanes`] per coordinate.
#[inline(always)]
fn stage_sum_lanes<const S: usize>(y: &[Lanes], k: &[Lanes], h: Lanes, out: &mut [Lanes]) {
    const { assert!(S >= 1 && S < 13) };
    let dim = y.len();
    let terms = STAGE_TERMS.1[S];
    let cols = &STAGE_TERMS.0[S];
    let mut ha = [Lanes::ZERO; 12];
    let mut rows: [&[Lanes]; 12] = [&[]; 12];
    for idx in 0..terms {
        ha[idx] = h * Lanes::splat(A[S][cols[idx]]);
        rows[idx] = &k[cols[idx] * dim..][..dim];
    }
    let (ha, rows) = (&ha[..terms], &rows[..terms]);
    for (i, (o, yi)) in out[..dim].iter_mut().zip(y).enumerate() {
        let mut acc = *yi;
        for (row, &a) in rows.iter().zip(ha) {
            acc += a * row[i];
        }
        *o = acc;
    }
}

/// [`LANES`] copies of the [`Integrator`] over one tank each, stepping in rounds: every round
/// makes one step attempt (accepted or rejected) of every lane still inside the span, with
/// that lane's own step size and error control — lane by lane the scalar integrator's
/// arithmetic (free steps, no cap), so each lane's end state is bit for bit the scalar one.
struct LaneIntegrator {
    k: Vec<Lanes>,
    y_new: Vec<Lanes>,
    tmp: Vec<Lanes>,
    h: [f64; LANES],
    attempts: [usize; LANES],
    opts: SimOptions,
}

impl LaneIntegrator {
    fn new(dim: usize, opts: SimOptions) -> Self {
        LaneIntegrator {
            k: vec![Lanes::ZERO; 13 * dim],
            y_new: vec![Lanes::ZERO; dim],
            tmp: vec![Lanes::ZERO; dim],
            h: [0.0; LANES],
            attempts: [0; LANES],
            opts,
        }
    }

    /// [`Integrator::advance`] of every lane over [t0, t1] under one piece of the command.
    fn advance(
        &mut self,
        f: &TankLanes,
        piece: Option<&Piece>,
        t0: f64,
        t1: f64,
        y: &mut [Lanes],
    ) -> Result<(), SimError> {
        const L: usize = LANES;
        let n = y.len();
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(());
        }
        for h in &mut self.h {
            if *h <= 0.0 {
                *h = (1e-3f64).min(span);
            }
        }
        let mut t = [t0; L];
        let u0 = piece_forcing(piece, &[t0])[0];
        f.rhs(y, Lanes::splat(u0), &mut self.k[..n]);
        let mut active = [true; L];
        let mut last = [false; L];
        let mut hs = [0.0; L];
        let (atol, rtol) = (Lanes::splat(self.opts.atol), Lanes::splat(self.opts.rtol));
        while active.iter().any(|a| *a) {
            crate::interrupt::check();
            for l in 0..L {
                if !active[l] {
                    hs[l] = 0.0;
                    continue;
                }
                if self.attempts[l] >= MAX_STEPS {
                    return Err(SimError::TooManySteps { t: t[l] });
                }
                if !(self.h[l].is_finite() && self.h[l] > 0.0)
                    || y.iter().any(|v| !v.as_array()[l].is_finite())
                {
                    return Err(SimError::NonFinite { t: t[l] });
                }
                let remaining = t1 - t[l];
                last[l] = self.h[l] >= remaining * (1.0 - 1e-12);
                hs[l] = if last[l] { remaining } else { self.h[l] };
            }
            // The forcing at the 12 stage times of every lane, one Clenshaw run over all 48.
            let times: [f64; 12 * L] = std::array::from_fn(|m| {
                let (l, i) = (m / 12, m % 12);
                if i == 11 {
                    t[l] + hs[l]
                } else {
                    t[l] + C[i + 1] * hs[l]
                }
            });
            let forced = piece_forcing(piece, &times);
            let u: [Lanes; 12] =
                std::array::from_fn(|i| Lanes::from(std::array::from_fn(|l| forced[l * 12 + i])));
            let h = Lanes::from(hs);
            macro_rules! stage {
                ($s:literal) => {{
                    let (done, rest) = self.k.split_at_mut($s * n);
                    let out = if $s == 12 {
                        &mut self.y_new
                    } else {
                        &mut self.tmp
                    };
                    stage_sum_lanes::<$s>(y, done, h, out);
                    f.rhs(out, u[$s - 1], &mut rest[..n]);
                }};
            }
            stage!(1);
            stage!(2);
            stage!(3);
            stage!(4);
            stage!(5);
            stage!(6);
            stage!(7);
            stage!(8);
            stage!(9);
            stage!(10);
            stage!(11);
            stage!(12);
            let (mut e5, mut e3) = (Lanes::ZERO, Lanes::ZERO);
            for i in 0..n {
                let (mut err5, mut err3) = (Lanes::ZERO, Lanes::ZERO);
                for &s in &ERROR_TERMS {
                    let ks = self.k[s * n + i];
                    err5 += Lanes::splat(E5[s]) * ks;
                    err3 += Lanes::splat(E3[s]) * ks;
                }
                let sc = atol + rtol * y[i].abs().max(self.y_new[i].abs());
                let (r5, r3) = (err5 / sc, err3 / sc);
                e5 += r5 * r5;
                e3 += r3 * r3;
            }
            let (e5, e3) = (e5.to_array(), e3.to_array());
            let mut accepted = [false; L];
            for l in 0..L {
                if !active[l] {
                    continue;
                }
                self.attempts[l] += 1;
                let h = hs[l];
                let err = error_norm(h, e5[l], e3[l], n);
                self.h[l] = next_step(h, err, last[l], f64::INFINITY, self.h[l]);
                if err <= 1.0 {
                    accepted[l] = true;
                    t[l] = if last[l] { t1 } else { t[l] + h };
                    if last[l] {
                        active[l] = false;
                    }
                }
            }
            // Accepted lanes take y_new and (FSAL) k_0 = k_12.
            let (k0, k12) = self.k.split_at_mut(12 * n);
            if accepted == [true; L] {
                y.copy_from_slice(&self.y_new);
                k0[..n].copy_from_slice(&k12[..n]);
            } else if accepted.iter().any(|a| *a) {
                for i in 0..n {
                    let (yi, yn) = (y[i].as_mut_array(), self.y_new[i].as_array());
                    let (ki, kn) = (k0[i].as_mut_array(), k12[i].as_array());
                    for l in (0..L).filter(|&l| accepted[l]) {
                        yi[l] = yn[l];
                        ki[l] = kn[l];
                    }
                }
            }
        }
        Ok(())
    }
}

/// The end states of one command on [`LANES`] tanks of equal mode count by
/// [`LaneIntegrator`]: each bit for bit [`integrate_final`]'s (nonlinear). None where the
/// plants cannot share lanes or a lane fails (the caller then runs [`integrate_final`] per
/// plant, which reports the failure).
fn integrate_final_lanes(
    plants: [&Plant; LANES],
    cmd: &Command,
    opts: SimOptions,
) -> Option<[Vec<f64>; LANES]> {
    let f = TankLanes::new(plants)?;
    let dim = 2 * plants[0].coordinates();
    let mut y = vec![Lanes::ZERO; dim];
    let mut integ = LaneIntegrator::new(dim, opts);
    let mut t = 0.0f64;
    for p in &cmd.pieces {
        for (piece, t0, t1) in [(None, t, p.t0), (Some(p), t.max(p.t0), p.t1)] {
            integ.advance(&f, piece, t0, t1, &mut y).ok()?;
        }
        t = t.max(p.t1);
    }
    Some(std::array::from_fn(|l| {
        y.iter().map(|v| v.as_array()[l]).collect()
    }))
}

/// [`simulate_final`] of one command on many plants: nonlinear tank points [`LANES`] at a time
/// side by side (bit for bit the one-by-one results), every other point one by one. A short
/// last group is padded with copies of its last plant.
pub(crate) fn simulate_final_many(
    points: &[(&Plant, &StateSpace, bool)],
    cmd: &Command,
    opts: SimOptions,
) -> Vec<Result<Vec<f64>, SimError>> {
    let one = |&(plant, ss, nonlinear): &(&Plant, &StateSpace, bool)| {
        simulate_final(plant, ss, cmd, nonlinear, opts)
    };
    let lanes_ok = points.len() > 1
        && points
            .iter()
            .all(|(p, _, nonlinear)| *nonlinear && p.has_nonlinear_model());
    if !lanes_ok {
        return points.iter().map(one).collect();
    }
    let mut out = Vec::with_capacity(points.len());
    for group in points.chunks(LANES) {
        let plants: [&Plant; LANES] = std::array::from_fn(|l| group[l.min(group.len() - 1)].0);
        match integrate_final_lanes(plants, cmd, opts) {
            Some(states) => out.extend(states.into_iter().take(group.len()).map(Ok)),
            None => out.extend(group.iter().map(one)),
        }
    }
    out
}

/// The exact end state of the linear model ẋ = A x + b ü (Eq. 19) from rest, piece by piece:
/// x ← e^{Ah} x + (response of the piece from rest). A constant piece's response is
/// ∫₀^h e^{As} ds b ü (one exponential of the augmented matrix [[A, b], [0, 0]] h); a
/// polynomial stage's is sign · R c with the residual rows R of `design::rows` (closed form on
/// undamped plants, converged quadrature otherwise). No ODE solve, no step control.
pub(crate) fn linear_final(ss: &StateSpace, cmd: &Command) -> Result<Vec<f64>, SimError> {
    use crate::command::Shape;
    use crate::design::rows;
    use nalgebra::{DMatrix, DVector};
    let ns = ss.b.len();
    // (h, e^{Ah}, ∫₀^h e^{As} ds b): TORB and shaped commands repeat their piece lengths.
    let mut propagators: Vec<(f64, DMatrix<f64>, DVector<f64>)> = Vec::new();
    let mut propagator = |h: f64| -> (DMatrix<f64>, DVector<f64>) {
        if let Some((_, e, g)) = propagators.iter().find(|(k, _, _)| *k == h) {
            return (e.clone(), g.clone());
        }
        let mut aug = DMatrix::zeros(ns + 1, ns + 1);
        aug.view_mut((0, 0), (ns, ns)).copy_from(&(&ss.a * h));
        aug.view_mut((0, ns), (ns, 1)).copy_from(&(&ss.b * h));
        let full = aug.exp();
        let e = full.view((0, 0), (ns, ns)).into_owned();
        let g = full.view((0, ns), (ns, 1)).column(0).into_owned();
        propagators.push((h, e.clone(), g.clone()));
        (e, g)
    };
    // (τ, h, coefficients, R c): the deceleration stage repeats the acceleration stage.
    let mut stages: Vec<(f64, f64, &[f64], DVector<f64>)> = Vec::new();
    let mut x = DVector::zeros(ns);
    let mut t = 0.0f64;
    for p in &cmd.pieces {
        if p.t0 > t {
            x = propagator(p.t0 - t).0 * &x;
        }
        let h = p.t1 - p.t0.max(t);
        if h > 0.0 {
            let (e, g) = propagator(h);
            x = match &p.shape {
                Shape::Constant(v) => e * &x + g * *v,
                Shape::Polynomial {
                    coefficients,
                    tau,
                    sign,
                } => {
                    let known = stages.iter().find(|(k, l, c, _)| {
                        *k == *tau && *l == h && *c == coefficients.as_slice()
                    });
                    let rc = match known {
                        Some((_, _, _, rc)) => rc.clone(),
                        None => {
                            let m = coefficients.len() - 1;
                            let r = if h == *tau {
                                rows::residual_rows(ss, *tau, m)
                            } else {
                                rows::response_rows(ss, *tau, h, m)
                            };
                            let rc = r * DVector::from_column_slice(coefficients);
                            stages.push((*tau, h, coefficients, rc.clone()));
                            rc
                        }
                    };
                    e * &x + rc * *sign
                }
            };
        }
        t = t.max(p.t1);
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(SimError::NonFinite { t });
    }
    Ok(x.iter().copied().collect())
}

impl Amplitude {
    /// The vibration amplitude of the state x = [Θ; Θ̇].
    ///
    /// ```
    /// use psc::{plant::Plant, problem::PlantSpec, sim::Amplitude};
    /// let plant = Plant::from_spec(&PlantSpec::Modal {
    ///     frequencies: vec![2.0], damping_ratios: None, participation: None });
    /// // ψ = 0.3, ψ̇ = 0.8: sqrt(0.3² + (0.8/2)²) = 0.5 either way on an undamped mode.
    /// assert!((Amplitude::Eq25.measure(&plant, &[0.3, 0.8]) - 0.5).abs() < 1e-15);
    /// assert_eq!(Amplitude::Envelope.measure(&plant, &[0.3, 0.8]), Amplitude::Eq25.measure(&plant, &[0.3, 0.8]));
    /// ```
    pub fn measure(self, plant: &Plant, x: &[f64]) -> f64 {
        let n = plant.coordinates();
        let w = plant.vib_frequencies();
        let weights = plant.vib_weights();
        match self {
            Amplitude::Eq25 => (0..n)
                .map(|k| weights[k] * (x[k] * x[k] + (x[n + k] / w[k]).powi(2)).sqrt())
                .sum(),
            Amplitude::Envelope => {
                let zeta = plant.vib_damping_ratios();
                (0..n)
                    .map(|k| {
                        let wd = w[k] * (1.0 - zeta[k] * zeta[k]).sqrt();
                        let v = (x[n + k] + zeta[k] * w[k] * x[k]) / wd;
                        weights[k] * (x[k] * x[k] + v * v).sqrt()
                    })
                    .sum()
            }
        }
    }

    /// The name in problem files (`amplitude`).
    pub fn name(self) -> &'static str {
        match self {
            Amplitude::Eq25 => "eq25",
            Amplitude::Envelope => "envelope",
        }
    }
}

/// Most integrator steps (accepted and rejected) of one simulation. Validation bounds
/// ρ̄·T (the stiffness of the manoeuvre) so that accepted problems stay far below it.
pub(crate) const MAX_STEPS: usize = 2_000_000;

/// Most output samples T/dt of one simulation (validation keeps TORB's T/dt ≤
/// `problem::MAX_TORB_SAMPLES`, far below this even for the longest shaper).
pub(crate) const MAX_SAMPLES: usize = 10_000_000;

/// Why a simulation stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// More than `MAX_STEPS` steps before the end of the command.
    TooManySteps {
        /// Where it stopped (s).
        t: f64,
    },
    /// The state or the step size stopped being finite.
    NonFinite {
        /// Where it stopped (s).
        t: f64,
    },
    /// T/dt output samples exceed `MAX_SAMPLES`.
    TooManySamples {
        /// T/dt.
        samples: f64,
    },
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::TooManySteps { t } => write!(
                f,
                "the simulation needed more than {MAX_STEPS} integrator steps (stopped at t = {t} s): the plant is too stiff for this manoeuvre"
            ),
            SimError::TooManySamples { samples } => write!(
                f,
                "the command needs {samples} output samples T/dt, more than {MAX_SAMPLES}"
            ),
            SimError::NonFinite { t } => write!(
                f,
                "the simulation stopped being finite at t = {t} s (the plant's scales overflow f64)"
            ),
        }
    }
}

impl std::error::Error for SimError {}

/// A simulation that could not be completed is reported as bad input: validation bounds the
/// scales that make it happen, so reaching it means the input sits outside what psc can
/// integrate.
impl From<SimError> for crate::error::InputError {
    fn from(e: SimError) -> Self {
        crate::error::InputError::new(
            "(problem)",
            "",
            format!("cannot be simulated: {e}; see the README's input bounds"),
        )
    }
}

/// Residual vibration amplitude at the end of the manoeuvre (Eq. 25):
/// Σ_k w_k sqrt(x_k² + (ẋ_k/ω_n,k)²), with w = 1 for θ and 1/h for each q_i of a tank.
pub fn vib_amp(plant: &Plant, x: &[f64]) -> f64 {
    Amplitude::Eq25.measure(plant, x)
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

/// Metrics of a simulated manoeuvre, Vib.Amp by Eq. 25.
pub fn metrics(plant: &Plant, traj: &Trajectory) -> Metrics {
    metrics_with(plant, traj, Amplitude::Eq25)
}

/// [`metrics`] with Vib.Amp measured by `amplitude`.
pub(crate) fn metrics_with(plant: &Plant, traj: &Trajectory, amplitude: Amplitude) -> Metrics {
    let vib = amplitude.measure(plant, &traj.final_state);
    let residual_state = crate::numeric::max_abs(&traj.final_state);
    match plant.sloshing_modes() {
        Some(n) => {
            let surf: Vec<f64> = traj
                .states
                .iter()
                .map(|x| x[1..=n].iter().sum::<f64>())
                .collect();
            let q = (surf.iter().map(|s| s * s).sum::<f64>() / surf.len() as f64).sqrt();
            let peak = crate::numeric::max_abs(&surf);
            let swing = traj.states.iter().fold(0.0f64, |a, x| a.max(x[0].abs()));
            Metrics {
                q_rms_mm: Some(q * 1e3),
                peak_surface_mm: Some(peak * 1e3),
                peak_swing: Some(swing),
                vib_amp: vib,
                residual_state,
            }
        }
        None => Metrics {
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
        fn forcing<const N: usize>(&self, _times: &[f64; N]) -> [f64; N] {
            [0.0; N]
        }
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
        let mut integ = Integrator::new(2, SimOptions::default());
        integ.advance(&Oscillator(w), 0.0, 3.0, &mut y).unwrap();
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
        let limits = crate::problem::Limits {
            distance: 0.6,
            max_velocity: 0.3,
            max_acceleration: 0.9,
            max_jerk: None,
        };
        let ctx = DesignContext {
            plant: &plant,
            ss: &ss,
            tau: 2.0,
            degree: 16,
            smoothness: crate::problem::Smoothness::Smooth,
            limits: &limits,
        };
        let DesignOutcome::Ok(sol) = solve_at(&ctx, objective_from_spec(None).as_ref()) else {
            panic!("no design")
        };
        let cmd = Command::psc(&sol.coefficients, sol.tau, sol.cruise_time(0.3));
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

    /// Side by side, each lane is bit for bit the one-by-one simulation: tanks of different
    /// depths and cable lengths (so the lanes take different step sequences), damped and
    /// undamped, a PSC and TORB, groups of 2 to 9 (padded last groups); mixed or linear points
    /// go one by one.
    #[test]
    fn lanes_match_one_by_one() {
        use crate::plant::perturbed_tank;
        let base = TankPlant::new(TankParams {
            damping_ratio: 0.01,
            ..TankParams::paper(3)
        });
        let plants: Vec<Plant> = (0..9)
            .map(|i| perturbed_tank(&base, 0.07 * i as f64 - 0.3, 0.3 - 0.11 * i as f64))
            .chain([Plant::Tank(TankPlant::new(TankParams::paper(3)))])
            .collect();
        let ss: Vec<StateSpace> = plants.iter().map(|p| p.linear().state_space()).collect();
        let lim = crate::problem::Limits {
            distance: 0.6,
            max_velocity: 0.3,
            max_acceleration: 0.9,
            max_jerk: None,
        };
        let cmds = [
            Command::psc(&[0.4, -0.3, 0.2, 0.1, -0.05, 0.02], 1.3, 0.7),
            crate::command::torb(&lim),
        ];
        let opts = SimOptions::default();
        for cmd in &cmds {
            // The side-by-side route itself runs (it is not the one-by-one fallback).
            assert!(
                integrate_final_lanes(std::array::from_fn(|l| &plants[l]), cmd, opts).is_some()
            );
            for count in [2, 3, 4, 5, 9, 10] {
                let pts: Vec<_> = (0..count).map(|i| (&plants[i], &ss[i], true)).collect();
                let many = simulate_final_many(&pts, cmd, opts);
                for ((p, s, _), x) in pts.iter().zip(&many) {
                    let one = simulate_final(p, s, cmd, true, opts).unwrap();
                    assert_eq!(x.as_ref().unwrap(), &one);
                }
            }
            let linear: Vec<_> = (0..3).map(|i| (&plants[i], &ss[i], i != 1)).collect();
            for ((p, s, nl), x) in linear.iter().zip(simulate_final_many(&linear, cmd, opts)) {
                assert_eq!(x.unwrap(), simulate_final(p, s, cmd, *nl, opts).unwrap());
            }
        }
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
            integ
                .advance(&rhs, k as f64 * 0.1, (k + 1) as f64 * 0.1, &mut y)
                .unwrap();
        }
        let e1 = t.energy(&y);
        assert!(((e1 - e0) / e0.abs()).abs() < 1e-9, "{e0} → {e1}");
        assert!(y.iter().any(|v| v.abs() > 1e-3)); // it really moved
    }
}
