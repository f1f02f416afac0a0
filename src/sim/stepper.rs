//! The DOP853 stepper, one for every lane type: `f64` (one simulation) or several f64 side by
//! side (`numeric::lanes`: one simulation per lane, each with its own step size and error
//! control). Lane by lane the arithmetic is the same IEEE operations in the same order, so a
//! lane's result is bit for bit the one-by-one result.

use super::tableau::{A, C, E3, E5, ERROR_TERMS, STAGE_TERMS};
use super::{MAX_STEPS, SimError, SimOptions};
use crate::command::Piece;
use crate::numeric::lanes::{Lane, MAX_WIDTH};
use crate::plant::hoist::Hoisted;
use crate::plant::{Plant, StateSpace};

/// A right-hand side ẋ = f(u, x) under a forcing value u, on values of the lane type `V`.
pub(crate) trait Rhs<V> {
    /// ẋ at the state x under the forcing value u.
    fn eval(&self, u: V, x: &[V], dx: &mut [V]);

    /// ẋ at time t (a time-varying plant's); by default [`Rhs::eval`], which ignores t.
    #[inline(always)]
    fn eval_at(&self, _t: V, u: V, x: &[V], dx: &mut [V]) {
        self.eval(u, x, dx)
    }
}

/// A plant's right-hand side: Eq. 18 (`nonlinear`, where the plant has it) or the linear model.
pub(super) struct PlantRhs<'a> {
    pub(super) plant: &'a Plant,
    pub(super) ss: &'a StateSpace,
    pub(super) nonlinear: bool,
    /// The hoisted plant of this command (`Plant::hoisted`), flown instead where present, and
    /// a time inside the span being integrated (which holds no kink of the hoist): at the
    /// span's ends l̇ is the limit from inside.
    pub(super) hoisted: Option<(&'a Hoisted, f64)>,
}

impl Rhs<f64> for PlantRhs<'_> {
    #[inline]
    fn eval(&self, u: f64, x: &[f64], dx: &mut [f64]) {
        if self.nonlinear {
            self.plant.nonlinear_rhs(self.ss, x, u, dx);
        } else {
            crate::plant::linear_rhs(self.ss, x, u, dx);
        }
    }

    #[inline]
    fn eval_at(&self, t: f64, u: f64, x: &[f64], dx: &mut [f64]) {
        match &self.hoisted {
            Some((h, inside)) => h.rhs(t, *inside, self.nonlinear, x, u, dx),
            None => self.eval(u, x, dx),
        }
    }
}

/// [t0, t1] cut at the `kinks` inside it (stage boundaries of the integrator).
pub(super) fn spans(t0: f64, t1: f64, kinks: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(1 + kinks.len());
    let mut a = t0;
    for &k in kinks {
        if k > a && k < t1 {
            out.push((a, k));
            a = k;
        }
    }
    out.push((a, t1));
    out
}

/// ü of one piece (0 outside every piece) at the times: [`Piece::acceleration`]'s arithmetic,
/// the polynomial's Clenshaw recurrences of all the times run side by side.
#[inline(always)]
fn piece_forcing<V: Lane, const N: usize>(piece: Option<&Piece>, times: &[V; N]) -> [V; N] {
    use crate::command::{Shape, basis};
    match piece.map(|p| (p, &p.shape)) {
        None => [V::from(0.0); N],
        Some((_, Shape::Constant(v))) => [V::from(*v); N],
        Some((
            p,
            Shape::Polynomial {
                coefficients,
                tau,
                sign,
            },
        )) => {
            // Loops rather than `array::map`, whose closure would be compiled outside the
            // caller's `#[target_feature]` (numeric::lanes).
            let (t0, tau, sign) = (V::from(p.t0), V::from(*tau), V::from(*sign));
            let mut s = *times;
            for v in &mut s {
                *v = (*v - t0) / tau;
            }
            let mut u = match V::BLOCK {
                2 => basis::eval_many::<V, N, 2>(coefficients, &s),
                4 => basis::eval_many::<V, N, 4>(coefficients, &s),
                6 => basis::eval_many::<V, N, 6>(coefficients, &s),
                _ => basis::eval_many::<V, N, 8>(coefficients, &s),
            };
            for v in &mut u {
                *v = sign * *v;
            }
            u
        }
    }
}

/// Stage S of a step: out = y + h Σ_j a_Sj k_j over the nonzero a_Sj in their order, element
/// by element (the same arithmetic as one axpy loop per term); the terms are constants of S,
/// so the loop over them unrolls.
#[inline(always)]
fn stage_sum<V: Lane, const S: usize>(y: &[V], k: &[V], h: V, out: &mut [V]) {
    const { assert!(S >= 1 && S < 13) };
    let dim = y.len();
    let terms = STAGE_TERMS.1[S];
    let cols = &STAGE_TERMS.0[S];
    let mut ha = [V::from(0.0); 12];
    let mut rows: [&[V]; 12] = [&[]; 12];
    for idx in 0..terms {
        ha[idx] = h * V::from(A[S][cols[idx]]);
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

/// Below this error estimate DOP853's step factor 0.9 err^(-1/8) exceeds 1 (0.9⁸, less a
/// margin of 1e-6 relative that covers the rounding of the power).
pub(super) const GROWS_BELOW: f64 = 0.430_467_21 * (1.0 - 1e-6);
/// Below this one it exceeds 10, the largest factor ((0.9/10)⁸, the same margin).
pub(super) const MAX_FACTOR_BELOW: f64 = 4.304_672_1e-9 * (1.0 - 1e-6);

/// The factor of the next step after an accepted one: 0.9 err^(-1/8) clamped to [0.2, 10]
/// (10 for err = 0); the power is taken only where the clamp does not decide.
#[inline]
pub(super) fn accept_factor(err: f64) -> f64 {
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
/// stepper's guard stops.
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

/// DOP853 on `V::WIDTH` simulations at once, with reusable work space (no allocation per
/// step). It steps in rounds: every round makes one step attempt (accepted or rejected) of
/// every lane still inside the span, with that lane's own step size and error control, so
/// each lane is the one-by-one integration of its own system.
pub(crate) struct Stepper<V> {
    /// The 13 stage derivatives, stage s at [s·dim, (s+1)·dim).
    k: Vec<V>,
    y_new: Vec<V>,
    tmp: Vec<V>,
    /// Each lane's step size.
    h: [f64; MAX_WIDTH],
    /// Longest step (∞ unless set).
    pub h_max: f64,
    /// Each lane's accepted steps.
    pub steps: [usize; MAX_WIDTH],
    /// Each lane's rejected steps.
    pub rejected: [usize; MAX_WIDTH],
    opts: SimOptions,
}

impl<V: Lane> Stepper<V> {
    /// Work space for states of `dim` coordinates.
    #[inline(always)]
    pub(crate) fn new(dim: usize, opts: SimOptions) -> Stepper<V> {
        Stepper {
            k: vec![V::from(0.0); 13 * dim],
            y_new: vec![V::from(0.0); dim],
            tmp: vec![V::from(0.0); dim],
            h: [0.0; MAX_WIDTH],
            h_max: f64::INFINITY,
            steps: [0; MAX_WIDTH],
            rejected: [0; MAX_WIDTH],
            opts,
        }
    }

    /// Advances every lane's y from t0 to t1 under one piece of the command (f smooth on
    /// [t0, t1]); the step sizes carry over between calls. Error control as in DOP853: the
    /// fifth-order estimate, damped by the third-order one. Fails (instead of running on)
    /// when a lane's steps exceed [`MAX_STEPS`] or its state or step size stopped being finite.
    #[inline(always)]
    pub(crate) fn advance<F: Rhs<V>>(
        &mut self,
        f: &F,
        piece: Option<&Piece>,
        t0: f64,
        t1: f64,
        y: &mut [V],
    ) -> Result<(), SimError> {
        let w = V::WIDTH;
        let n = y.len();
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(());
        }
        for h in &mut self.h[..w] {
            if *h <= 0.0 {
                *h = (1e-3f64).min(span);
            }
        }
        let mut t = [t0; MAX_WIDTH];
        f.eval_at(
            V::from(t0),
            piece_forcing(piece, &[V::from(t0)])[0],
            y,
            &mut self.k[..n],
        );
        let mut active = [false; MAX_WIDTH];
        active[..w].fill(true);
        let mut last = [false; MAX_WIDTH];
        let mut hs = [0.0; MAX_WIDTH];
        let (atol, rtol) = (V::from(self.opts.atol), V::from(self.opts.rtol));
        while active[..w].iter().any(|a| *a) {
            crate::interrupt::check();
            let mut finite = [true; MAX_WIDTH];
            for v in y.iter() {
                let a = v.to_array();
                for l in 0..w {
                    finite[l] &= a[l].is_finite();
                }
            }
            for l in 0..w {
                if !active[l] {
                    hs[l] = 0.0;
                    continue;
                }
                if self.steps[l] + self.rejected[l] >= MAX_STEPS {
                    return Err(SimError::TooManySteps { t: t[l] });
                }
                if !(self.h[l].is_finite() && self.h[l] > 0.0 && finite[l]) {
                    return Err(SimError::NonFinite { t: t[l] });
                }
                self.h[l] = self.h[l].min(self.h_max);
                let remaining = t1 - t[l];
                last[l] = self.h[l] >= remaining * (1.0 - 1e-12);
                hs[l] = if last[l] { remaining } else { self.h[l] };
            }
            // The forcing at the 12 stage times t + c_s h (the last at t + h exactly).
            let (tl, h) = (V::from_fn(|l| t[l]), V::from_fn(|l| hs[l]));
            let mut times = [tl; 12];
            for (i, v) in times.iter_mut().enumerate() {
                *v = if i == 11 {
                    tl + h
                } else {
                    tl + V::from(C[i + 1]) * h
                };
            }
            let u = piece_forcing(piece, &times);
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
                    stage_sum::<V, $s>(y, done, h, out);
                    f.eval_at(times[$s - 1], u[$s - 1], out, &mut rest[..n]);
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
            let zero = V::from(0.0);
            let (mut e5, mut e3) = (zero, zero);
            for i in 0..n {
                let (mut err5, mut err3) = (zero, zero);
                for &s in &ERROR_TERMS {
                    let ks = self.k[s * n + i];
                    err5 += V::from(E5[s]) * ks;
                    err3 += V::from(E3[s]) * ks;
                }
                let sc = atol + rtol * y[i].abs().max(self.y_new[i].abs());
                let (r5, r3) = (err5 / sc, err3 / sc);
                e5 += r5 * r5;
                e3 += r3 * r3;
            }
            let (e5, e3) = (e5.to_array(), e3.to_array());
            let mut accepted = [false; MAX_WIDTH];
            for l in 0..w {
                if !active[l] {
                    continue;
                }
                let h = hs[l];
                let err = error_norm(h, e5[l], e3[l], n);
                self.h[l] = next_step(h, err, last[l], self.h_max, self.h[l]);
                if err <= 1.0 {
                    self.steps[l] += 1;
                    accepted[l] = true;
                    t[l] = if last[l] { t1 } else { t[l] + h };
                    if last[l] {
                        active[l] = false;
                    }
                } else {
                    self.rejected[l] += 1;
                }
            }
            // Accepted lanes take y_new and (FSAL) k_0 = k_12 = f(t + h, y_new).
            let (k0, k12) = self.k.split_at_mut(12 * n);
            if accepted[..w].iter().all(|a| *a) {
                y.copy_from_slice(&self.y_new);
                k0[..n].copy_from_slice(&k12[..n]);
            } else if accepted[..w].iter().any(|a| *a) {
                let pick = |old: V, new: V| {
                    let (old, new) = (old.to_array(), new.to_array());
                    V::from_fn(|l| if accepted[l] { new[l] } else { old[l] })
                };
                for i in 0..n {
                    y[i] = pick(y[i], self.y_new[i]);
                    k0[i] = pick(k0[i], k12[i]);
                }
            }
        }
        Ok(())
    }
}
