//! Shifted Legendre basis P̃_j(s) = P_j(2s − 1) on scaled time s = t/τ ∈ [0, 1].
//!
//! All design computations use these coefficients; monomial coefficients in seconds
//! (the paper's Eq. 5) are produced only as an output for comparison with Table 3.

use std::ops::{Add, Mul, Sub};

/// Human-readable name and interval of the basis, written into every result.
pub(crate) const BASIS_NAME: &str = "legendre on s = t/tau in [0, 1]";

/// Values P̃_0(s), …, P̃_m(s) (three-term recurrence).
pub fn values(s: f64, m: usize) -> Vec<f64> {
    let mut out = vec![0.0; m + 1];
    values_into(s, &mut out);
    out
}

/// Values P̃_0(s), …, P̃_{len−1}(s) written into `out`.
pub(crate) fn values_into(s: f64, out: &mut [f64]) {
    let x = 2.0 * s - 1.0;
    if out.is_empty() {
        return;
    }
    out[0] = 1.0;
    if out.len() > 1 {
        out[1] = x;
    }
    for j in 1..out.len().saturating_sub(1) {
        let (alpha, beta) = recurrence(j);
        out[j + 1] = alpha * x * out[j] - beta * out[j - 1];
    }
}

/// Values at many points: `out[(g, j)]` = P̃_j(points[g]), j < out.ncols(). The recurrence runs
/// across the points in the inner loop (independent lanes), the same arithmetic as
/// [`values_into`].
pub(crate) fn values_at(points: &[f64], out: &mut nalgebra::DMatrix<f64>) {
    let (g, cols) = out.shape();
    assert_eq!(g, points.len(), "one output row per point");
    if cols == 0 {
        return;
    }
    out.column_mut(0).fill(1.0);
    if cols > 1 {
        for (o, &s) in out.column_mut(1).iter_mut().zip(points) {
            *o = 2.0 * s - 1.0;
        }
    }
    let data = out.as_mut_slice();
    for j in 1..cols.saturating_sub(1) {
        let (alpha, beta) = recurrence(j);
        let (head, tail) = data.split_at_mut((j + 1) * g);
        let (prev, cur) = head.split_at(j * g);
        let prev = &prev[(j - 1) * g..];
        for (k, o) in tail[..g].iter_mut().enumerate() {
            let x = 2.0 * points[k] - 1.0;
            *o = alpha * x * cur[k] - beta * prev[k];
        }
    }
}

/// (2j+1)/(j+1) and j/(j+1): P_{j+1} = α x P_j − β P_{j−1}.
#[inline]
fn recurrence(j: usize) -> (f64, f64) {
    if j < TABLE {
        (RECURRENCE.0[j], RECURRENCE.1[j - 1])
    } else {
        let jf = j as f64;
        ((2.0 * jf + 1.0) / (jf + 1.0), jf / (jf + 1.0))
    }
}

/// First derivatives d/ds P̃_j(s), j = 0..=m (P'_{j+1} = P'_{j−1} + (2j+1) P_j, times 2).
pub(crate) fn derivatives(s: f64, m: usize) -> Vec<f64> {
    let p = values(s, m);
    let mut d = vec![0.0; m + 1];
    for j in 1..=m {
        let prev = if j >= 2 { d[j - 2] } else { 0.0 };
        d[j] = prev + 2.0 * (2.0 * (j as f64) - 1.0) * p[j - 1];
    }
    d
}

/// Degrees with precomputed recurrence coefficients (beyond them the coefficients are computed).
const TABLE: usize = 128;

/// (2j+1)/(j+1) and (j+1)/(j+2) of the Legendre recurrence, computed at compile time.
const RECURRENCE: ([f64; TABLE], [f64; TABLE]) = {
    let mut alpha = [0.0; TABLE];
    let mut beta = [0.0; TABLE];
    let mut j = 0;
    while j < TABLE {
        alpha[j] = (2.0 * j as f64 + 1.0) / (j as f64 + 1.0);
        beta[j] = (j as f64 + 1.0) / (j as f64 + 2.0);
        j += 1;
    }
    (alpha, beta)
};

/// (2j+1)/(j+1) and (j+1)/(j+2): Clenshaw's b_j = c_j + α_j x b_{j+1} − β_j b_{j+2}.
#[inline]
fn clenshaw_coefficients(j: usize) -> (f64, f64) {
    if j < TABLE {
        (RECURRENCE.0[j], RECURRENCE.1[j])
    } else {
        let jf = j as f64;
        ((2.0 * jf + 1.0) / (jf + 1.0), (jf + 1.0) / (jf + 2.0))
    }
}

/// p(s) = Σ c_j P̃_j(s) (Clenshaw, with the recurrence coefficients from a table).
///
/// ```
/// use psc::internals::command::basis;
/// // P̃₁(s) = 2s − 1, P̃₂(s) = 6s² − 6s + 1
/// let s = 0.3;
/// let p = basis::eval(&[0.5, 2.0, -1.0], s);
/// assert!((p - (0.5 + 2.0 * (2.0 * s - 1.0) - (6.0 * s * s - 6.0 * s + 1.0))).abs() < 1e-15);
/// let v = basis::values(s, 2);
/// assert!(v[0] == 1.0 && (v[1] - (2.0 * s - 1.0)).abs() < 1e-15 && (v[2] - (6.0 * s * s - 6.0 * s + 1.0)).abs() < 1e-15);
/// ```
pub fn eval(c: &[f64], s: f64) -> f64 {
    let x = 2.0 * s - 1.0;
    let (mut b1, mut b2) = (0.0, 0.0);
    for j in (0..c.len()).rev() {
        // P_{j+1} = α_j x P_j − β_{j−1}·… : Clenshaw b_j = c_j + α_j x b_{j+1} − β_j b_{j+2}
        let (alpha, beta) = clenshaw_coefficients(j);
        let b0 = c[j] + alpha * x * b1 - beta * b2;
        b2 = b1;
        b1 = b0;
    }
    b1
}

/// p(s_g) = Σ c_j P̃_j(s_g) at many points (`out[g]`): the Clenshaw recurrence of [`eval`]
/// run across the points in the inner loop, the same arithmetic point by point.
pub(crate) fn eval_at(c: &[f64], points: &[f64], out: &mut [f64]) {
    let g = points.len();
    assert_eq!(out.len(), g, "one output per point");
    let mut b1 = vec![0.0; g];
    let mut b2 = vec![0.0; g];
    for j in (0..c.len()).rev() {
        let (alpha, beta) = clenshaw_coefficients(j);
        for k in 0..g {
            let x = 2.0 * points[k] - 1.0;
            let b0 = c[j] + alpha * x * b1[k] - beta * b2[k];
            b2[k] = b1[k];
            b1[k] = b0;
        }
    }
    out.copy_from_slice(&b1);
}

/// p(s_g) = Σ c_j P̃_j(s_g) at N points held on the stack: the arithmetic of [`eval`] point by
/// point, the points in the inner loop so that the N recurrences run side by side (the
/// integrator's stage accelerations; N is the number of stages). `T` is `f64` or f64 lanes
/// (`numeric::lanes`) whose operations are those of `f64` lane by lane, so each point of each
/// lane is bit for bit [`eval`]'s arithmetic. The points go in blocks of B, whose three
/// recurrence values per point should fit the registers (`Lane::BLOCK`), the rest one by one.
#[inline(always)]
pub(crate) fn eval_many<T, const N: usize, const B: usize>(c: &[f64], s: &[T; N]) -> [T; N]
where
    T: Copy + From<f64> + Add<Output = T> + Sub<Output = T> + Mul<Output = T>,
{
    let mut out = [T::from(0.0); N];
    let mut chunks = out.chunks_exact_mut(B);
    for (o, s) in (&mut chunks).zip(s.chunks_exact(B)) {
        o.copy_from_slice(&eval_chunk::<T, B>(c, s.try_into().unwrap()));
    }
    let o = chunks.into_remainder();
    let s = &s[N - o.len()..];
    for (o, &s) in o.iter_mut().zip(s) {
        *o = eval_chunk::<T, 1>(c, &[s])[0];
    }
    out
}

/// [`eval_many`] of one block of M points.
#[inline(always)]
fn eval_chunk<T, const M: usize>(c: &[f64], s: &[T; M]) -> [T; M]
where
    T: Copy + From<f64> + Add<Output = T> + Sub<Output = T> + Mul<Output = T>,
{
    // Loops rather than `array::from_fn`, whose closure would be compiled outside the caller's
    // `#[target_feature]` (numeric::lanes).
    let mut x = [T::from(0.0); M];
    for k in 0..M {
        x[k] = T::from(2.0) * s[k] - T::from(1.0);
    }
    let (mut b1, mut b2) = ([T::from(0.0); M], [T::from(0.0); M]);
    for j in (0..c.len()).rev() {
        let (alpha, beta) = clenshaw_coefficients(j);
        let (cj, alpha, beta) = (T::from(c[j]), T::from(alpha), T::from(beta));
        for k in 0..M {
            let b0 = cj + alpha * x[k] * b1[k] - beta * b2[k];
            b2[k] = b1[k];
            b1[k] = b0;
        }
    }
    b1
}

/// Legendre coefficients of d/ds Σ c_j P̃_j.
pub(crate) fn derivative_coefficients(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    let mut d = vec![0.0; n.max(1)];
    // d_j = 2 (2j+1) Σ_{k > j, k − j odd} c_k
    for j in 0..n {
        let mut acc = 0.0;
        let mut k = j + 1;
        while k < n {
            acc += c[k];
            k += 2;
        }
        d[j] = 2.0 * (2.0 * j as f64 + 1.0) * acc;
    }
    if n > 0 {
        d.truncate(n - 1);
    }
    d
}

/// Legendre coefficients of the antiderivative ∫₀^s Σ c_j P̃_j(σ) dσ (one degree higher), exact:
/// ∫₀^s P̃_0 = (P̃_0 + P̃_1)/2 and ∫₀^s P̃_j = (P̃_{j+1} − P̃_{j−1}) / (2(2j+1)) for j ≥ 1 (both
/// vanish at s = 0 since P̃_k(0) = (−1)^k).
pub(crate) fn integral_coefficients(c: &[f64]) -> Vec<f64> {
    let mut d = vec![0.0; c.len() + 1];
    if let Some(&c0) = c.first() {
        d[0] += 0.5 * c0;
        d[1] += 0.5 * c0;
    }
    for (j, &cj) in c.iter().enumerate().skip(1) {
        let w = cj / (2.0 * (2.0 * j as f64 + 1.0));
        d[j + 1] += w;
        d[j - 1] -= w;
    }
    d
}

/// ∫₀¹ P̃_j(s) ds = δ_{j0}: the velocity row is τ c_0 = v_f (Eq. 21).
pub(crate) fn integral_row(m: usize) -> Vec<f64> {
    let mut r = vec![0.0; m + 1];
    r[0] = 1.0;
    r
}

/// ∫₀¹ (1 − s) P̃_j(s) ds: s_a = τ² Σ c_j r_j (Eq. 24); only j = 0 (1/2) and j = 1 (−1/6) survive.
pub(crate) fn distance_row(m: usize) -> Vec<f64> {
    let mut r = vec![0.0; m + 1];
    r[0] = 0.5;
    if m >= 1 {
        r[1] = -1.0 / 6.0;
    }
    r
}

/// ∫₀¹ P̃_j P̃_k ds = δ_jk / (2j + 1).
pub(crate) fn gram_diagonal(m: usize) -> Vec<f64> {
    (0..=m).map(|j| 1.0 / (2.0 * j as f64 + 1.0)).collect()
}

/// Gauss–Legendre nodes and weights on [0, 1] (Newton on the Legendre recurrence).
pub(crate) fn gauss_legendre01(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut xs = vec![0.0; n];
    let mut ws = vec![0.0; n];
    let nf = n as f64;
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for j in 1..n {
                let jf = j as f64;
                let p2 = ((2.0 * jf + 1.0) * x * p1 - jf * p0) / (jf + 1.0);
                p0 = p1;
                p1 = p2;
            }
            let (pn, pn1) = if n == 1 { (x, 1.0) } else { (p1, p0) };
            dp = nf * (x * pn - pn1) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        xs[i] = (1.0 - x) / 2.0;
        xs[n - 1 - i] = (1.0 + x) / 2.0;
        ws[i] = w / 2.0;
        ws[n - 1 - i] = w / 2.0;
    }
    (xs, ws)
}

/// Monomial coefficients b_k of Σ c_j P̃_j(s) in powers of s. Output only: the conversion
/// loses about log10((3+2√2)^m) digits, so nothing feeds these back into computation.
pub(crate) fn to_monomial_s(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    let mut out = vec![0.0; n];
    // P̃_j as monomials in s via P̃_{j+1} = ((2j+1)(2s−1)P̃_j − j P̃_{j−1})/(j+1).
    let mut prev: Vec<f64> = vec![1.0];
    let mut cur: Vec<f64> = vec![-1.0, 2.0];
    for (j, &cj) in c.iter().enumerate() {
        let pj: &Vec<f64> = if j == 0 { &prev } else { &cur };
        for (k, &v) in pj.iter().enumerate() {
            out[k] += cj * v;
        }
        if j >= 1 {
            let jf = j as f64;
            let mut next = vec![0.0; j + 2];
            for (k, &v) in cur.iter().enumerate() {
                next[k] -= (2.0 * jf + 1.0) * v / (jf + 1.0);
                next[k + 1] += 2.0 * (2.0 * jf + 1.0) * v / (jf + 1.0);
            }
            for (k, &v) in prev.iter().enumerate() {
                next[k] -= jf * v / (jf + 1.0);
            }
            prev = std::mem::replace(&mut cur, next);
        }
    }
    out
}

/// Monomial coefficients a_k of ü(t) = Σ a_k t^k with t in seconds (the paper's Eq. 5, Table 3).
pub(crate) fn to_monomial_seconds(c: &[f64], tau: f64) -> Vec<f64> {
    to_monomial_s(c)
        .iter()
        .enumerate()
        .map(|(k, b)| b / tau.powi(k as i32))
        .collect()
}

/// Local maxima of |Σ c_j P̃_j(s)| on [0, 1], endpoints included: the derivative is scanned
/// on 8(m+1) Chebyshev-spaced cells (its roots cluster towards the ends like the grid), and
/// every sign change is refined by the Illinois method to rounding.
pub(crate) fn local_extrema(c: &[f64]) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, eval(c, 0.0).abs()), (1.0, eval(c, 1.0).abs())];
    if c.len() <= 2 {
        return out;
    }
    let d = derivative_coefficients(c);
    let n = 8 * c.len();
    let node = |i: usize| 0.5 * (1.0 - (std::f64::consts::PI * i as f64 / n as f64).cos());
    let mut s0 = 0.0;
    let mut d0 = eval(&d, 0.0);
    for i in 1..=n {
        let s1 = if i == n { 1.0 } else { node(i) };
        let d1 = eval(&d, s1);
        if d0 != 0.0 && d1 != 0.0 && d0.signum() != d1.signum() {
            let s = illinois(&d, s0, d0, s1, d1);
            out.push((s, eval(c, s).abs()));
        } else if d1 == 0.0 && i < n {
            out.push((s1, eval(c, s1).abs()));
        }
        s0 = s1;
        d0 = d1;
    }
    out
}

/// Root of the polynomial `d` in [a, b] where it changes sign: Illinois steps (regula falsi
/// with halving of a stale end), a bisection step whenever they stall, until the bracket is at
/// rounding. Never leaves the bracket.
fn illinois(d: &[f64], mut a: f64, mut fa: f64, mut b: f64, mut fb: f64) -> f64 {
    let mut side = 0;
    let mut width = b - a;
    for it in 0..200 {
        if b - a <= 2.0 * f64::EPSILON * b.abs().max(1.0) {
            break;
        }
        let mut s = (a * fb - b * fa) / (fb - fa);
        // Bisect every fourth step unless the bracket halved meanwhile, and whenever the
        // secant lands outside: guaranteed linear convergence on top of the superlinear steps.
        let stalled = it % 4 == 3 && (b - a) > 0.5 * width;
        if !(s > a && s < b) || stalled {
            s = 0.5 * (a + b);
            width = b - a;
        }
        let fs = eval(d, s);
        if fs == 0.0 {
            return s;
        }
        if fs.signum() == fb.signum() {
            b = s;
            fb = fs;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = s;
            fa = fs;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    if fa.abs() < fb.abs() { a } else { b }
}

/// max_{s∈\[0,1\]} |Σ c_j P̃_j(s)| and its location s, exact to rounding (see `local_extrema`).
pub fn max_abs(c: &[f64]) -> (f64, f64) {
    let extrema = local_extrema(c);
    let max = extrema.iter().fold(
        f64::NEG_INFINITY,
        |m, &(_, v)| if v > m || v.is_nan() { v } else { m },
    );
    // Ties to rounding (a symmetric command peaks at s and 1 − s) report the earliest peak,
    // so the location does not flip with the last bit.
    let at = extrema
        .iter()
        .filter(|&&(_, v)| v.is_nan() || v >= max - 1e-12 * max.abs())
        .map(|&(s, _)| s)
        .fold(f64::INFINITY, f64::min);
    (max, if at.is_finite() { at } else { 0.0 })
}

#[cfg(test)]
mod tests {
    #[test]
    fn integral_coefficients_are_antiderivatives() {
        let c = [0.3, -1.2, 0.7, 0.25, -0.4, 0.9];
        let d = integral_coefficients(&c);
        assert_eq!(d.len(), c.len() + 1);
        assert!(eval(&d, 0.0).abs() < 1e-15);
        let back = derivative_coefficients(&d);
        for s in [0.0, 0.13, 0.5, 0.77, 1.0] {
            // d/ds of the antiderivative is the polynomial again
            assert!((eval(&back, s) - eval(&c, s)).abs() < 1e-13);
        }
        let (x, w) = gauss_legendre01(8);
        for s in [0.21, 0.6, 1.0] {
            let q: f64 = x
                .iter()
                .zip(&w)
                .map(|(xi, wi)| wi * s * eval(&c, xi * s))
                .sum();
            assert!((eval(&d, s) - q).abs() < 1e-14);
        }
    }

    use super::*;

    #[test]
    fn clenshaw_matches_recurrence() {
        let c = [0.3, -1.2, 0.7, 2.5, -0.4, 0.9];
        for i in 0..=20 {
            let s = i as f64 / 20.0;
            let v = values(s, 5);
            let direct: f64 = c.iter().zip(&v).map(|(a, b)| a * b).sum();
            assert!((eval(&c, s) - direct).abs() < 1e-14);
        }
    }

    /// The many-point recurrence is the single-point one, bit for bit, and both match the
    /// closed forms P̃_2 = 6s² − 6s + 1, P̃_3 = 20s³ − 30s² + 12s − 1; past the table (degree
    /// 128) the computed coefficients take over continuously (|P̃_j| ≤ 1 on [0, 1]).
    #[test]
    fn values_at_many_points_match_single_points() {
        let points: Vec<f64> = (0..37).map(|k| (k as f64 / 36.0).powf(1.3)).collect();
        for m in [0usize, 1, 2, 5, 24, 140] {
            let mut many = nalgebra::DMatrix::zeros(points.len(), m + 1);
            values_at(&points, &mut many);
            for (g, &s) in points.iter().enumerate() {
                let one = values(s, m);
                for j in 0..=m {
                    assert_eq!(many[(g, j)], one[j], "m = {m}, point {g}, degree {j}");
                    assert!(one[j].abs() <= 1.0 + 1e-12);
                }
                if m >= 3 {
                    let p2 = 6.0 * s * s - 6.0 * s + 1.0;
                    let p3 = 20.0 * s.powi(3) - 30.0 * s * s + 12.0 * s - 1.0;
                    assert!((one[2] - p2).abs() < 1e-14 && (one[3] - p3).abs() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn eval_at_many_points_matches_eval() {
        let c: Vec<f64> = (0..31)
            .map(|j| ((j * 5 % 7) as f64 - 3.0) / (1.0 + j as f64))
            .collect();
        let points: Vec<f64> = (0..23).map(|k| (k as f64 / 22.0).powi(2)).collect();
        let mut out = vec![0.0; points.len()];
        eval_at(&c, &points, &mut out);
        for (o, &s) in out.iter().zip(&points) {
            assert_eq!(*o, eval(&c, s));
        }
        // The stack version the integrator's stages use, bit for bit too (beyond the table).
        let long: Vec<f64> = (0..140).map(|j| 1.0 / (1.0 + j as f64)).collect();
        let s12: [f64; 12] = std::array::from_fn(|k| points[k * 2]);
        for c in [&c[..], &long[..], &[]] {
            let many = eval_many::<f64, 12, 8>(c, &s12);
            for (o, &s) in many.iter().zip(&s12) {
                assert_eq!(o.to_bits(), eval(c, s).to_bits());
            }
        }
    }

    #[test]
    fn endpoint_values_and_slopes() {
        let m = 12;
        let v0 = values(0.0, m);
        let v1 = values(1.0, m);
        let d0 = derivatives(0.0, m);
        let d1 = derivatives(1.0, m);
        for j in 0..=m {
            let jf = j as f64;
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            assert!((v1[j] - 1.0).abs() < 1e-13);
            assert!((v0[j] - sign).abs() < 1e-13);
            assert!((d1[j] - jf * (jf + 1.0)).abs() < 1e-10);
            assert!((d0[j] + sign * jf * (jf + 1.0)).abs() < 1e-10);
        }
    }

    #[test]
    fn derivative_coefficients_match_finite_difference() {
        let c = [0.1, 0.4, -0.3, 0.8, 0.2, -0.6, 0.05];
        let d = derivative_coefficients(&c);
        let h = 1e-6;
        for i in 1..10 {
            let s = i as f64 / 10.0;
            let fd = (eval(&c, s + h) - eval(&c, s - h)) / (2.0 * h);
            assert!((eval(&d, s) - fd).abs() < 1e-7, "{s}");
        }
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let (x, w) = gauss_legendre01(7);
        for k in 0..=13 {
            let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k)).sum();
            assert!((q - 1.0 / (k as f64 + 1.0)).abs() < 1e-15, "k = {k}");
        }
        let gram = gram_diagonal(6);
        for j in 0..=6 {
            let q: f64 = x
                .iter()
                .zip(&w)
                .map(|(x, w)| w * values(*x, 6)[j].powi(2))
                .sum();
            assert!((q - gram[j]).abs() < 1e-14);
        }
    }

    #[test]
    fn monomial_conversion_reproduces_values() {
        let c = [0.2, -0.5, 0.3, 0.1, -0.05];
        let b = to_monomial_s(&c);
        for i in 0..=10 {
            let s = i as f64 / 10.0;
            let mono: f64 = b
                .iter()
                .enumerate()
                .map(|(k, bk)| bk * s.powi(k as i32))
                .sum();
            assert!((mono - eval(&c, s)).abs() < 1e-13);
        }
        // P̃_2(s) = 6s² − 6s + 1
        let b2 = to_monomial_s(&[0.0, 0.0, 1.0]);
        assert_eq!(b2, vec![1.0, -6.0, 6.0]);
    }

    /// Deterministic uniform numbers in [−1, 1) (xorshift64 from `state`).
    fn uniform(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// The exact maximum never misses a peak that 200 001 samples see, and sampling never
    /// exceeds it: random polynomials of degree 2..40 (deterministic generator).
    #[test]
    fn max_abs_matches_dense_sampling() {
        let mut rand = uniform(0x9E3779B97F4A7C15);
        for deg in 2..=40 {
            for _ in 0..5 {
                let c: Vec<f64> = (0..=deg).map(|j| rand() / (1.0 + j as f64 * 0.1)).collect();
                let (m, _) = max_abs(&c);
                let dense = (0..=200_000)
                    .map(|i| eval(&c, i as f64 / 200_000.0).abs())
                    .fold(0.0, f64::max);
                assert!(
                    dense <= m * (1.0 + 1e-13),
                    "deg {deg}: sampled {dense} > exact {m}"
                );
                assert!(
                    m <= dense * (1.0 + 1e-6),
                    "deg {deg}: exact {m} far above sampled {dense}"
                );
            }
        }
    }

    /// Shifted-Legendre coefficients of the polynomial `f` of degree ≤ m, by collocation at
    /// m + 1 Chebyshev points (exact up to rounding for a polynomial of that degree).
    fn legendre_fit(f: impl Fn(f64) -> f64, m: usize) -> Vec<f64> {
        let pts: Vec<f64> = (0..=m)
            .map(|k| 0.5 * (1.0 - (std::f64::consts::PI * (k as f64 + 0.5) / (m + 1) as f64).cos()))
            .collect();
        let a = nalgebra::DMatrix::from_fn(m + 1, m + 1, |g, j| values(pts[g], m)[j]);
        let b = nalgebra::DVector::from_iterator(m + 1, pts.iter().map(|&s| f(s)));
        a.lu().solve(&b).unwrap().iter().copied().collect()
    }

    /// max |f| on [0, 1] found independently of [`max_abs`]: the best of 200 001 samples,
    /// refined by golden-section search on |f| within one sample spacing either side.
    /// Returns (value, location).
    fn sampled_max(c: &[f64]) -> (f64, f64) {
        let n = 200_000;
        let h = 1.0 / n as f64;
        let k = (0..=n)
            .max_by(|&a, &b| {
                let (fa, fb) = (eval(c, a as f64 * h).abs(), eval(c, b as f64 * h).abs());
                fa.total_cmp(&fb)
            })
            .unwrap();
        let (mut a, mut b) = (
            ((k as f64 - 1.0) * h).max(0.0),
            ((k as f64 + 1.0) * h).min(1.0),
        );
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            if eval(c, x1).abs() >= eval(c, x2).abs() {
                b = x2;
            } else {
                a = x1;
            }
        }
        let s = 0.5 * (a + b);
        (eval(c, s).abs(), s)
    }

    /// Interior maxima that the endpoints cannot supply: closed forms, and random polynomials
    /// whose largest |value| lies inside (checked by dense sampling) and beats both ends by
    /// 1 % at least. With only the endpoint values (no derivative-root search) every case
    /// fails; with unrefined grid roots the 1e-13 value tolerance fails.
    #[test]
    fn max_abs_finds_interior_extremum() {
        // ü = A (1 − (2s − 1)²) = A (2/3 − 2/3 P̃_2): zero at both ends, peak A at s = 1/2.
        for amp in [1.0, -0.37, 2.5e3] {
            let (m, s) = max_abs(&[2.0 * amp / 3.0, 0.0, -2.0 * amp / 3.0]);
            assert!((m - amp.abs()).abs() <= 1e-14 * amp.abs(), "{m} vs {amp}");
            assert!((s - 0.5).abs() < 1e-12, "at {s}");
        }
        // ü = s (1 − s)²: zero at both ends, peak 4/27 at s = 1/3 (asymmetric).
        let c = legendre_fit(|s| s * (1.0 - s).powi(2), 3);
        let (m, s) = max_abs(&c);
        assert!((m - 4.0 / 27.0).abs() < 1e-14, "{m}");
        assert!((s - 1.0 / 3.0).abs() < 1e-12, "at {s}");
        // ü = sin(7πs) e^{−s} truncated to degree 24: peaks inside, the largest near s ≈ 1/14.
        let c = legendre_fit(|s| (7.0 * std::f64::consts::PI * s).sin() * (-s).exp(), 24);
        let (m, s) = max_abs(&c);
        let (dense, at) = sampled_max(&c);
        assert!(s > 0.05 && s < 0.1, "at {s}");
        assert!((m - dense).abs() <= 1e-13 * dense, "{m} vs sampled {dense}");
        assert!((s - at).abs() < 1e-6, "at {s} vs sampled {at}");

        // Random polynomials of degree 3..16 (deterministic generator).
        let mut rand = uniform(0x2545F4914F6CDD1D);
        let mut interior = 0;
        for deg in 3..=16 {
            for _ in 0..6 {
                let c: Vec<f64> = (0..=deg).map(|j| rand() / (1.0 + j as f64 * 0.2)).collect();
                let (dense, at) = sampled_max(&c);
                let ends = eval(&c, 0.0).abs().max(eval(&c, 1.0).abs());
                if dense < 1.01 * ends {
                    continue; // the maximum is (nearly) at an end: not this test's case
                }
                interior += 1;
                let (m, s) = max_abs(&c);
                assert!(
                    (m - dense).abs() <= 1e-13 * dense,
                    "deg {deg}: {m} vs sampled {dense} at {at}"
                );
                assert!((s - at).abs() < 1e-6, "deg {deg}: at {s} vs sampled {at}");
                assert!(s > 0.0 && s < 1.0);
            }
        }
        assert!(
            interior >= 20,
            "only {interior} random cases with an interior maximum"
        );
    }

    /// The ends win where the interior extrema are smaller.
    #[test]
    fn max_abs_takes_endpoint_maxima() {
        let (m, s) = max_abs(&[0.6, 0.0, 1.0]); // 0.6 + P̃_2: 1.6 at both ends, 0.1 at s = 1/2
        assert!((m - 1.6).abs() < 1e-14 && s == 0.0);
        let (m, s) = max_abs(&[-0.4, 0.0, -1.0]); // −0.4 − P̃_2: −1.4 at both ends, 0.1 inside
        assert!((m - 1.4).abs() < 1e-14 && s == 0.0);
        // 0.2 P̃_3: interior extrema ±0.2/√5 at s = (1 ± 1/√5)/2, ±0.2 at the ends
        let (m3, s3) = max_abs(&[0.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0]);
        assert!((m3 - 0.2).abs() < 1e-14 && (s3 == 0.0 || s3 == 1.0));
    }
}
