//! Exact damped extra-insensitive shapers: EI, two-hump EI and three-hump EI solved from their
//! defining conditions by Newton's method, continued in ζ from the undamped closed forms.
//!
//! Work in normalised units: the design frequency is 1 rad/s, so a time t is ω_m·t (rad) and
//! a frequency ratio r = ω/ω_m. On a mode of damping ratio ζ and ratio r the residual is
//! `V(r) = |W(r)|`, `W(r) = Σ_j A_j e^{p_j r}`, `p_j = ζ (t_j − t_N) + i √(1−ζ²) t_j`
//! (the form of [`super::Shaper::residual`], with Σ A = 1). "An exact zero at r" is `W(r) = 0`
//! (two real equations), "a hump at r" is `|W(r)| = V_tol` and `d|W|²/dr = 2 Re(W̄ W') = 0`.
//!
//! The unknowns are the amplitudes, the free times and the frequencies of the humps and zeros:
//!
//! * EI: times 0, t₂, T_d (T_d = 2π/√(1−ζ²), the damped period); Σ A = 1, `V(1) = V_tol`,
//!   zeros at r_l < 1 < r_h. 6 equations in A₁..A₃, t₂, r_l, r_h.
//! * Two-hump EI: times 0, t₂, t₃, t₄; Σ A = 1, a zero at r = 1, humps at r_a < 1 < r_b,
//!   zeros at r_l < r_a and r_h > r_b. 11 equations in A₁..A₄, t₂..t₄, r_a, r_b, r_l, r_h.
//! * Three-hump EI: times 0, t₂..t₅; Σ A = 1, a hump at r = 1 (`V(1) = V_tol`, zero slope),
//!   humps at r_a < 1 < r_b, zeros at z₁ < r_a < z₂ < 1 < z₃ < r_b < z₄. 15 equations in
//!   A₁..A₅, t₂..t₅, r_a, r_b, z₁..z₄.
//!
//! At ζ = 0 the closed forms (Singhose) satisfy every condition exactly (the tests check it).
//! The solution branch is followed in ζ in steps of at most [`STEP`]; it ends where the
//! continuation loses an outer zero (the Newton iteration no longer converges because the
//! outermost zero merges with its neighbouring hump / leaves the real axis): see
//! [`super::ShaperKind::max_damping_ratio`].

use super::ShaperKind;
use crate::numeric::max_abs;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Largest continuation step in ζ.
const STEP: f64 = 0.005;
/// Newton stops when the largest residual is at or below this.
const TOL: f64 = 1e-14;
/// Most Newton iterations per continuation step.
const MAX_ITER: usize = 40;
/// Smallest continuation step (s, halved from [`STEP`] on a failure) before giving up.
const MIN_STEP: f64 = 1e-7;

/// Where the unknowns sit in the vector `x`, and which conditions hold.
#[derive(Clone, Copy)]
struct Layout {
    kind: ShaperKind,
    /// Number of impulses.
    n: usize,
}

impl Layout {
    fn new(kind: ShaperKind) -> Layout {
        let n = match kind {
            ShaperKind::Ei => 3,
            ShaperKind::TwoHumpEi => 4,
            ShaperKind::ThreeHumpEi => 5,
            _ => unreachable!("exact_ei: {kind:?} is not an EI shaper"),
        };
        Layout { kind, n }
    }

    /// Number of free times (t₁ = 0 always; EI's last time is the damped period).
    fn free_times(&self) -> usize {
        match self.kind {
            ShaperKind::Ei => 1,
            _ => self.n - 1,
        }
    }

    /// Number of unknowns (= number of equations).
    fn len(&self) -> usize {
        self.n
            + self.free_times()
            + match self.kind {
                ShaperKind::Ei => 2,
                ShaperKind::TwoHumpEi => 4,
                _ => 6,
            }
    }

    /// (amplitudes, times) of `x` at damping ratio `zeta`.
    fn impulses(&self, x: &[f64], zeta: f64) -> (Vec<f64>, Vec<f64>) {
        let a = x[..self.n].to_vec();
        let mut t = Vec::with_capacity(self.n);
        t.push(0.0);
        t.extend_from_slice(&x[self.n..self.n + self.free_times()]);
        if self.kind == ShaperKind::Ei {
            t.push(2.0 * PI / (1.0 - zeta * zeta).sqrt());
        }
        (a, t)
    }

    /// The hump and zero frequency ratios of `x`: (humps, zeros).
    fn frequencies<'a>(&self, x: &'a [f64]) -> (&'a [f64], &'a [f64]) {
        let rest = &x[self.n + self.free_times()..];
        match self.kind {
            ShaperKind::Ei => (&rest[..0], rest),
            _ => (&rest[..2], &rest[2..]),
        }
    }
}

/// `W(r)` and `W'(r)` as (re, im) pairs.
fn w_and_slope(a: &[f64], t: &[f64], zeta: f64, r: f64) -> ([f64; 2], [f64; 2]) {
    let d = (1.0 - zeta * zeta).sqrt();
    let t_n = *t.last().unwrap();
    let (mut w, mut dw) = ([0.0; 2], [0.0; 2]);
    for (&aj, &tj) in a.iter().zip(t) {
        let (pr, pi) = (zeta * (tj - t_n), d * tj);
        let m = aj * (pr * r).exp();
        let (s, c) = (pi * r).sin_cos();
        let (er, ei) = (m * c, m * s);
        w[0] += er;
        w[1] += ei;
        // p·e^{pr}
        dw[0] += pr * er - pi * ei;
        dw[1] += pr * ei + pi * er;
    }
    (w, dw)
}

/// The conditions `F(x) = 0` at damping ratio `zeta` and tolerance `v_tol`.
fn residuals(l: &Layout, x: &[f64], zeta: f64, v_tol: f64) -> Vec<f64> {
    let (a, t) = l.impulses(x, zeta);
    let (humps, zeros) = l.frequencies(x);
    let mut f = Vec::with_capacity(l.len());
    f.push(a.iter().sum::<f64>() - 1.0);
    let hump = |f: &mut Vec<f64>, r: f64| {
        let (w, dw) = w_and_slope(&a, &t, zeta, r);
        f.push(w[0].hypot(w[1]) - v_tol);
        f.push(w[0] * dw[0] + w[1] * dw[1]);
    };
    let zero = |f: &mut Vec<f64>, r: f64| {
        let (w, _) = w_and_slope(&a, &t, zeta, r);
        f.push(w[0]);
        f.push(w[1]);
    };
    match l.kind {
        ShaperKind::Ei => {
            let (w, _) = w_and_slope(&a, &t, zeta, 1.0);
            f.push(w[0].hypot(w[1]) - v_tol);
        }
        ShaperKind::TwoHumpEi => zero(&mut f, 1.0),
        _ => hump(&mut f, 1.0),
    }
    for &r in humps {
        hump(&mut f, r);
    }
    for &r in zeros {
        zero(&mut f, r);
    }
    f
}

/// The undamped closed form (Singhose) with its hump and zero frequencies, as `x`.
fn closed_form(l: &Layout, v: f64) -> Vec<f64> {
    let mut x = Vec::with_capacity(l.len());
    match l.kind {
        ShaperKind::Ei => {
            let (a1, a2) = ((1.0 + v) / 4.0, (1.0 - v) / 2.0);
            // W = e^{iπr}(A₂ + 2A₁ cos πr): zeros where cos πr = −A₂/(2A₁).
            let rl = (-a2 / (2.0 * a1)).acos() / PI;
            x.extend([a1, a2, a1, PI, rl, 2.0 - rl]);
        }
        ShaperKind::TwoHumpEi => {
            let (a1, a2) = two_hump_amplitudes(v);
            // W = 2e^{i3πr/2}(A₁ cos 3θ + A₂ cos θ), θ = πr/2, x = cos θ: 4A₁x³ + (A₂ − 3A₁)x.
            let xz = ((3.0 * a1 - a2) / (4.0 * a1)).sqrt();
            let xh = ((3.0 * a1 - a2) / (12.0 * a1)).sqrt();
            let rz = 2.0 / PI * xz.acos();
            let rh = 2.0 / PI * xh.acos();
            x.extend([
                a1,
                a2,
                a2,
                a1,
                PI,
                2.0 * PI,
                3.0 * PI,
                rh,
                2.0 - rh,
                rz,
                2.0 - rz,
            ]);
        }
        _ => {
            let (a1, a2, a3) = three_hump_amplitudes(v);
            // W = e^{i2πr}(A₃ + 2A₂ y + 2A₁(2y² − 1)), y = cos πr.
            let (qa, qb, qc) = (4.0 * a1, 2.0 * a2, a3 - 2.0 * a1);
            let disc = (qb * qb - 4.0 * qa * qc).sqrt();
            let (y1, y2) = ((-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa));
            // Outer zeros from the root nearer −1 (cos πr = y1 < y2).
            let (ro, ri) = (y2.acos() / PI, y1.acos() / PI);
            let rh = (-a2 / (4.0 * a1)).acos() / PI;
            x.extend([a1, a2, a3, a2, a1, PI, 2.0 * PI, 3.0 * PI, 4.0 * PI]);
            x.extend([rh, 2.0 - rh, ro, ri, 2.0 - ri, 2.0 - ro]);
        }
    }
    x
}

/// Undamped two-hump EI amplitudes (A₁, A₂) of the symmetric sequence (A₁, A₂, A₂, A₁).
pub(super) fn two_hump_amplitudes(v: f64) -> (f64, f64) {
    let v2 = v * v;
    let x = (v2 * ((1.0 - v2).sqrt() + 1.0)).cbrt();
    let a1 = if x > 0.0 {
        (3.0 * x * x + 2.0 * x + 3.0 * v2) / (16.0 * x)
    } else {
        0.0 // v_tol = 0: limit is [0, 1/2, 1/2, 0] — a ZV in disguise
    };
    (a1, 0.5 - a1)
}

/// Undamped three-hump EI amplitudes (A₁, A₂, A₃) of (A₁, A₂, A₃, A₂, A₁).
pub(super) fn three_hump_amplitudes(v: f64) -> (f64, f64, f64) {
    let a1 = (1.0 + 3.0 * v + 2.0 * (2.0 * v * (v + 1.0)).sqrt()) / 16.0;
    let a2 = (1.0 - v) / 4.0;
    (a1, a2, 1.0 - 2.0 * (a1 + a2))
}

/// Newton's method from `x0` at `zeta`; `None` if it does not converge to [`TOL`] or leaves
/// the ordering the layout needs (times ascending, frequencies ordered and positive).
fn newton(l: &Layout, x0: &[f64], zeta: f64, v_tol: f64) -> Option<Vec<f64>> {
    let m = l.len();
    let mut x = x0.to_vec();
    let mut f = residuals(l, &x, zeta, v_tol);
    for _ in 0..MAX_ITER {
        if max_abs(&f) <= TOL {
            return ordered(l, &x, zeta).then_some(x);
        }
        // Central-difference Jacobian: its error only slows convergence, the conditions
        // themselves are evaluated exactly.
        let mut jac = DMatrix::<f64>::zeros(m, m);
        for k in 0..m {
            let h = 1e-7 * x[k].abs().max(1.0);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            let (fp, fm) = (
                residuals(l, &xp, zeta, v_tol),
                residuals(l, &xm, zeta, v_tol),
            );
            for i in 0..m {
                jac[(i, k)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let dx = jac.lu().solve(&DVector::from_vec(f.clone()))?;
        let f_old = max_abs(&f);
        let mut step = 1.0;
        loop {
            let xn: Vec<f64> = x.iter().zip(dx.iter()).map(|(a, d)| a - step * d).collect();
            let fn_ = residuals(l, &xn, zeta, v_tol);
            if max_abs(&fn_) < f_old || step < 1e-3 {
                x = xn;
                f = fn_;
                break;
            }
            step *= 0.5;
        }
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
    }
    (max_abs(&f) <= 1e-13 && ordered(l, &x, zeta)).then_some(x)
}

/// Times strictly ascending, amplitudes positive, hump and zero frequencies positive and in
/// the order of the layout.
fn ordered(l: &Layout, x: &[f64], zeta: f64) -> bool {
    let (a, t) = l.impulses(x, zeta);
    let (h, z) = l.frequencies(x);
    let asc = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]);
    let mut freqs: Vec<f64> = Vec::new();
    match l.kind {
        ShaperKind::Ei => freqs.extend([z[0], 1.0, z[1]]),
        ShaperKind::TwoHumpEi => freqs.extend([z[0], h[0], 1.0, h[1], z[1]]),
        _ => freqs.extend([z[0], h[0], z[1], 1.0, z[2], h[1], z[3]]),
    }
    a.iter().all(|&v| v > 0.0) && asc(&t) && freqs[0] > 0.0 && asc(&freqs)
}

/// The solved unknowns at `zeta` (continued from ζ = 0), or `None` where the continuation
/// fails (beyond the shaper's range).
fn solve(kind: ShaperKind, zeta: f64, v_tol: f64) -> Option<Vec<f64>> {
    let l = Layout::new(kind);
    let mut x = closed_form(&l, v_tol);
    if zeta == 0.0 {
        return Some(x);
    }
    // A fixed schedule (equal steps of at most STEP): the result is a function of ζ alone.
    let steps = (zeta / STEP).ceil().max(1.0) as usize;
    let mut prev: Option<(f64, Vec<f64>)> = None;
    let mut z = 0.0;
    for k in 1..=steps {
        let target = zeta * k as f64 / steps as f64;
        // Sub-steps (halved on failure) from z to target, secant predictor.
        while z < target {
            let mut h = target - z;
            loop {
                let zn = (z + h).min(target);
                let guess: Vec<f64> = match &prev {
                    Some((zp, xp)) if z > *zp => x
                        .iter()
                        .zip(xp)
                        .map(|(a, b)| a + (a - b) * (zn - z) / (z - zp))
                        .collect(),
                    _ => x.clone(),
                };
                if let Some(xn) = newton(&l, &guess, zn, v_tol) {
                    prev = Some((z, std::mem::replace(&mut x, xn)));
                    z = zn;
                    break;
                }
                h *= 0.5;
                if h < MIN_STEP {
                    return None;
                }
            }
        }
    }
    Some(x)
}

/// The exact damped EI-family shaper in normalised units: (amplitudes, times in rad of the
/// design frequency), or `None` beyond the range where the shaper exists.
pub(super) fn design(kind: ShaperKind, zeta: f64, v_tol: f64) -> Option<(Vec<f64>, Vec<f64>)> {
    let l = Layout::new(kind);
    solve(kind, zeta, v_tol).map(|x| l.impulses(&x, zeta))
}

#[cfg(test)]
mod tests {
    use super::*;

    const VT: f64 = 0.05;
    /// The range criterion of `ShaperKind::max_damping_ratio`: the upper outer zero stays at
    /// or below this ratio to ω_m.
    const OUTER_ZERO_MAX: f64 = 10.0;
    const KINDS: [ShaperKind; 3] = [
        ShaperKind::Ei,
        ShaperKind::TwoHumpEi,
        ShaperKind::ThreeHumpEi,
    ];

    #[test]
    fn closed_forms_meet_the_conditions() {
        for kind in KINDS {
            for v in [0.01, 0.05, 0.1] {
                let l = Layout::new(kind);
                let x = closed_form(&l, v);
                let f = residuals(&l, &x, 0.0, v);
                assert!(max_abs(&f) < 1e-14, "{kind:?} v={v}: {f:?}");
                assert!(ordered(&l, &x, 0.0), "{kind:?} {x:?}");
            }
        }
    }

    #[test]
    fn newton_returns_to_the_closed_form_at_zero_damping() {
        for kind in KINDS {
            let l = Layout::new(kind);
            let x = closed_form(&l, VT);
            let start: Vec<f64> = x
                .iter()
                .enumerate()
                .map(|(i, v)| v * (1.0 + 1e-3 * (i as f64 * 0.7).sin()))
                .collect();
            let y = newton(&l, &start, 0.0, VT).expect("converges");
            let err = x
                .iter()
                .zip(&y)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(err < 1e-12, "{kind:?}: {err}");
        }
    }

    /// Singhose's curve fits for V_tol = 5 % (Singhose, Seering & Singer 1997; the tables that
    /// Klipper's `shaper_defs.py` carries): per impulse the coefficients c₀..c₃ of
    /// `c₀ + c₁ζ + c₂ζ² + c₃ζ³`, times in the undamped period 1/f.
    const FIT_2HUMP_T: [[f64; 4]; 4] = [
        [0.0, 0.0, 0.0, 0.0],
        [0.49890, 0.16270, -0.54262, 6.16180],
        [0.99748, 0.18382, -1.58270, 8.17120],
        [1.49920, -0.09297, -0.28338, 1.85710],
    ];
    const FIT_2HUMP_A: [[f64; 4]; 4] = [
        [0.16054, 0.76699, 2.26560, -1.22750],
        [0.33911, 0.45081, -2.58080, 1.73650],
        [0.34089, -0.61533, -0.68765, 0.42261],
        [0.15997, -0.60246, 1.00280, -0.93145],
    ];
    const FIT_3HUMP_T: [[f64; 4]; 5] = [
        [0.0, 0.0, 0.0, 0.0],
        [0.49974, 0.23834, 0.44559, 12.4720],
        [0.99849, 0.29808, -2.36460, 23.3990],
        [1.49870, 0.10306, -2.01390, 17.0320],
        [1.99960, -0.28231, 0.61536, 5.40450],
    ];
    const FIT_3HUMP_A: [[f64; 4]; 5] = [
        [0.11275, 0.76632, 3.29160, -1.44380],
        [0.23698, 0.61164, -2.57850, 4.85220],
        [0.30008, -0.19062, -2.14560, 0.13744],
        [0.23775, -0.73297, 0.46885, -2.08650],
        [0.11244, -0.45439, 0.96382, -1.46000],
    ];

    fn poly(c: &[f64; 4], z: f64) -> f64 {
        c[0] + z * (c[1] + z * (c[2] + z * c[3]))
    }

    /// Worst |fit − exact| over ζ ∈ {0, 0.05, …, 0.2} of amplitudes and times (in periods):
    /// the fits' own constant terms are off by up to 2.5e-3 (the two-hump's third time
    /// 0.99748 against the exact undamped 1).
    const FIT_TOL: f64 = 3e-3;

    #[test]
    fn agrees_with_singhose_curve_fits() {
        for z in [0.0f64, 0.05, 0.1, 0.15, 0.2] {
            let d = (1.0 - z * z).sqrt();
            // EI (Singhose's fit in V_tol and ζ; t₂ in damped periods).
            let v = VT;
            let (a, t) = design(ShaperKind::Ei, z, VT).unwrap();
            let a1 = (0.24968 + 0.24961 * v)
                + ((0.80008 + 1.23328 * v) + (0.49599 + 3.17316 * v) * z) * z;
            let a3 = (0.25149 + 0.21474 * v)
                + ((-0.83249 + 1.41498 * v) + (0.85181 - 4.90094 * v) * z) * z;
            let t2 = 0.4999
                + (((0.46159 + 8.57843 * v) * v)
                    + (((4.26169 - 108.644 * v) * v) + ((1.75601 + 336.989 * v) * v) * z) * z)
                    * z;
            for (x, f) in a.iter().zip([a1, 1.0 - a1 - a3, a3]) {
                assert!((x - f).abs() < FIT_TOL, "EI ζ={z}: {a:?}");
            }
            assert!((t[1] * d / (2.0 * PI) - t2).abs() < FIT_TOL, "EI ζ={z} t₂");
            // The hump shapers (times in the undamped period).
            for (kind, ft, fa) in [
                (ShaperKind::TwoHumpEi, &FIT_2HUMP_T[..], &FIT_2HUMP_A[..]),
                (ShaperKind::ThreeHumpEi, &FIT_3HUMP_T[..], &FIT_3HUMP_A[..]),
            ] {
                let (a, t) = design(kind, z, VT).unwrap();
                for j in 0..a.len() {
                    assert!(
                        (a[j] - poly(&fa[j], z)).abs() < FIT_TOL,
                        "{kind:?} ζ={z} A{j}"
                    );
                    let mut c = ft[j];
                    let published = poly(&c, z);
                    if kind == ShaperKind::ThreeHumpEi && j == 4 {
                        // The published ζ² coefficient of the three-hump's last time has the
                        // wrong sign: with +0.61536 the fit is 1.2e-2 late at ζ = 0.1 and
                        // 4.9e-2 at ζ = 0.2; with −0.61536 it agrees to 5.6e-4.
                        c[2] = -c[2];
                        if z >= 0.1 {
                            assert!((t[j] / (2.0 * PI) - published).abs() > 1e-2);
                        }
                    }
                    let e = (t[j] / (2.0 * PI) - poly(&c, z)).abs();
                    assert!(e < FIT_TOL, "{kind:?} ζ={z} t{j}: {e}");
                }
            }
        }
    }

    /// Every condition holds to 1e-10 over the accepted range, and the range ends where the
    /// upper outer zero leaves 10·ω_m.
    #[test]
    fn conditions_hold_over_the_range() {
        for kind in KINDS {
            let l = Layout::new(kind);
            let top = kind.max_damping_ratio().unwrap();
            let n = (top / 0.05).round() as usize;
            let mut zs: Vec<f64> = (1..=n).map(|k| top * k as f64 / n as f64).collect();
            zs.push(0.1);
            for z in zs {
                let x = solve(kind, z, VT).unwrap_or_else(|| panic!("{kind:?} ζ={z}"));
                let f = residuals(&l, &x, z, VT);
                assert!(max_abs(&f) < 1e-10, "{kind:?} ζ={z}: {f:?}");
                assert!(ordered(&l, &x, z));
                let r_top = *l.frequencies(&x).1.last().unwrap();
                assert!(r_top <= OUTER_ZERO_MAX, "{kind:?} ζ={z}: r = {r_top}");
            }
            // 0.01 beyond: the outer zero has left 10·ω_m.
            let x = solve(kind, top + 0.01, VT).unwrap();
            assert!(
                *l.frequencies(&x).1.last().unwrap() > OUTER_ZERO_MAX,
                "{kind:?}"
            );
        }
    }
}
