//! A small Levenberg–Marquardt solver for nonlinear least squares, min ½‖r(p)‖², over psc's
//! nalgebra (argmin-math 0.5's nalgebra backend pins nalgebra ≤ 0.34, a second copy in the
//! build; its Vec backend has no inverse for the Gauss–Newton step).
//!
//! Marquardt's scaling: each step solves (JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr by Cholesky; λ shrinks
//! (÷3) after a step that lowers the cost and grows (×4) after one that does not. It stops when
//! the accepted step is below `step_tol` relative to the parameters, when the cost is zero, when
//! λ has grown past 1e16 (no descent is left at machine precision), or after `max_iter` steps.

use nalgebra::{DMatrix, DVector};

/// A least-squares problem: residuals r(p) and their Jacobian ∂r/∂p.
pub trait Residuals {
    /// r(p), or `None` where the model cannot be evaluated (the step is then rejected).
    fn residuals(&self, p: &DVector<f64>) -> Option<DVector<f64>>;
    /// ∂r/∂p at p (rows: residuals, columns: parameters).
    fn jacobian(&self, p: &DVector<f64>) -> Option<DMatrix<f64>>;
}

/// Settings of [`levenberg_marquardt`].
#[derive(Debug, Clone, Copy)]
pub struct LmOptions {
    /// Most accepted-or-rejected steps.
    pub max_iter: usize,
    /// Stop when every |δ_i| ≤ step_tol·(|p_i| + step_tol).
    pub step_tol: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            max_iter: 500,
            step_tol: 1e-12,
        }
    }
}

/// The minimiser and what the covariance needs.
#[derive(Debug, Clone)]
pub struct LmFit {
    /// The parameters found.
    pub params: DVector<f64>,
    /// r at `params`.
    pub residuals: DVector<f64>,
    /// J at `params`.
    pub jacobian: DMatrix<f64>,
    /// Steps taken.
    pub iterations: usize,
}

impl LmFit {
    /// Residual sum of squares.
    pub fn rss(&self) -> f64 {
        self.residuals.norm_squared()
    }

    /// The covariance s²(JᵀJ)⁻¹ with s² = RSS/(m − n), the usual asymptotic covariance of a
    /// least-squares estimate under independent equal-variance noise; `None` when JᵀJ is
    /// singular or there are no degrees of freedom left.
    pub fn covariance(&self) -> Option<DMatrix<f64>> {
        let (m, n) = self.jacobian.shape();
        if m <= n {
            return None;
        }
        let s2 = self.rss() / (m - n) as f64;
        let jtj = self.jacobian.transpose() * &self.jacobian;
        // scale to unit diagonal before inverting (the columns differ by orders of magnitude)
        let d = DVector::from_fn(n, |i, _| jtj[(i, i)].sqrt());
        if d.iter().any(|&x| !(x.is_finite() && x > 0.0)) {
            return None;
        }
        let scaled = DMatrix::from_fn(n, n, |i, j| jtj[(i, j)] / (d[i] * d[j]));
        let inv = scaled.cholesky()?.inverse();
        Some(DMatrix::from_fn(n, n, |i, j| {
            s2 * inv[(i, j)] / (d[i] * d[j])
        }))
    }
}

/// Minimises ½‖r(p)‖² from `p0`; `Err` when r or J cannot be evaluated at `p0`.
///
/// ```
/// use nalgebra::{DMatrix, DVector};
/// use psc::internals::identify::lm::{levenberg_marquardt, LmOptions, Residuals};
/// // Rosenbrock as least squares: r = (10 (p1 − p0²), 1 − p0); minimum at (1, 1).
/// struct Rosen;
/// impl Residuals for Rosen {
///     fn residuals(&self, p: &DVector<f64>) -> Option<DVector<f64>> {
///         Some(DVector::from_vec(vec![10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]]))
///     }
///     fn jacobian(&self, p: &DVector<f64>) -> Option<DMatrix<f64>> {
///         Some(DMatrix::from_row_slice(2, 2, &[-20.0 * p[0], 10.0, -1.0, 0.0]))
///     }
/// }
/// let fit = levenberg_marquardt(&Rosen, DVector::from_vec(vec![-1.2, 1.0]), LmOptions::default()).unwrap();
/// assert!((fit.params[0] - 1.0).abs() < 1e-10 && (fit.params[1] - 1.0).abs() < 1e-10);
/// ```
pub fn levenberg_marquardt(
    problem: &dyn Residuals,
    p0: DVector<f64>,
    opts: LmOptions,
) -> Result<LmFit, String> {
    let mut p = p0;
    let mut r = problem
        .residuals(&p)
        .ok_or("the model cannot be evaluated at the start values")?;
    let mut j = problem
        .jacobian(&p)
        .ok_or("the model's Jacobian cannot be evaluated at the start values")?;
    let mut cost = r.norm_squared();
    let n = p.len();
    let mut lambda = 1e-3;
    let mut iterations = 0;
    while iterations < opts.max_iter && cost > 0.0 && lambda < 1e16 {
        iterations += 1;
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        let mut a = jtj.clone();
        for i in 0..n {
            let d = if jtj[(i, i)] > 0.0 { jtj[(i, i)] } else { 1.0 };
            a[(i, i)] += lambda * d;
        }
        let Some(ch) = a.cholesky() else {
            lambda *= 4.0;
            continue;
        };
        let delta = -ch.solve(&g);
        let trial = &p + &delta;
        let evaluated = problem
            .residuals(&trial)
            .filter(|rt| rt.iter().all(|x| x.is_finite()));
        match evaluated {
            Some(rt) if rt.norm_squared() < cost => {
                let small = delta
                    .iter()
                    .zip(trial.iter())
                    .all(|(d, x)| d.abs() <= opts.step_tol * (x.abs() + opts.step_tol));
                let Some(jt) = problem.jacobian(&trial) else {
                    lambda *= 4.0;
                    continue;
                };
                p = trial;
                cost = rt.norm_squared();
                r = rt;
                j = jt;
                lambda = (lambda / 3.0).max(1e-12);
                if small {
                    break;
                }
            }
            _ => lambda *= 4.0,
        }
    }
    Ok(LmFit {
        params: p,
        residuals: r,
        jacobian: j,
        iterations,
    })
}

/// Central-difference Jacobian of `f` at `p`, step h_i = rel·max(|p_i|, floor).
pub fn central_jacobian(
    f: &dyn Fn(&DVector<f64>) -> Option<DVector<f64>>,
    p: &DVector<f64>,
    rel: f64,
    floor: f64,
) -> Option<DMatrix<f64>> {
    let mut cols = Vec::with_capacity(p.len());
    for i in 0..p.len() {
        let h = rel * p[i].abs().max(floor);
        let (mut up, mut down) = (p.clone(), p.clone());
        up[i] += h;
        down[i] -= h;
        cols.push((f(&up)? - f(&down)?) / (up[i] - down[i]));
    }
    Some(DMatrix::from_columns(&cols))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = c0 + c1 x + c2 x²: LM must land on the normal-equation solution and report the
    /// textbook covariance s² (XᵀX)⁻¹.
    struct Quadratic {
        x: Vec<f64>,
        y: Vec<f64>,
    }
    impl Residuals for Quadratic {
        fn residuals(&self, p: &DVector<f64>) -> Option<DVector<f64>> {
            Some(DVector::from_iterator(
                self.x.len(),
                self.x
                    .iter()
                    .zip(&self.y)
                    .map(|(x, y)| p[0] + p[1] * x + p[2] * x * x - y),
            ))
        }
        fn jacobian(&self, _: &DVector<f64>) -> Option<DMatrix<f64>> {
            Some(DMatrix::from_fn(self.x.len(), 3, |i, k| {
                self.x[i].powi(k as i32)
            }))
        }
    }

    #[test]
    fn linear_least_squares_matches_the_normal_equations() {
        let x: Vec<f64> = (0..40).map(|i| i as f64 * 0.1).collect();
        // deterministic "noise"
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, x)| 1.0 - 2.0 * x + 0.5 * x * x + 0.01 * ((i * 7919) % 13) as f64)
            .collect();
        let q = Quadratic { x, y };
        let fit = levenberg_marquardt(
            &q,
            DVector::from_vec(vec![5.0, 5.0, 5.0]),
            LmOptions::default(),
        )
        .unwrap();
        let xm = q.jacobian(&fit.params).unwrap();
        let yv = DVector::from_vec(q.y.clone());
        let xtx = xm.transpose() * &xm;
        let beta = xtx
            .clone()
            .cholesky()
            .unwrap()
            .solve(&(xm.transpose() * &yv));
        for k in 0..3 {
            assert!((fit.params[k] - beta[k]).abs() < 1e-10, "{k}");
        }
        let r = &xm * &beta - &yv;
        let s2 = r.norm_squared() / 37.0;
        let cov = xtx.try_inverse().unwrap() * s2;
        let got = fit.covariance().unwrap();
        for i in 0..3 {
            for k in 0..3 {
                assert!((got[(i, k)] - cov[(i, k)]).abs() <= 1e-9 * cov[(i, i)].abs().max(1e-30));
            }
        }
    }

    /// y = a e^{−b x} from exact data, Jacobian by central differences: back to (a, b).
    #[test]
    fn exponential_decay_with_a_numerical_jacobian() {
        struct Decay(Vec<f64>, Vec<f64>);
        impl Decay {
            fn r(&self, p: &DVector<f64>) -> Option<DVector<f64>> {
                Some(DVector::from_iterator(
                    self.0.len(),
                    self.0
                        .iter()
                        .zip(&self.1)
                        .map(|(x, y)| p[0] * (-p[1] * x).exp() - y),
                ))
            }
        }
        impl Residuals for Decay {
            fn residuals(&self, p: &DVector<f64>) -> Option<DVector<f64>> {
                self.r(p)
            }
            fn jacobian(&self, p: &DVector<f64>) -> Option<DMatrix<f64>> {
                central_jacobian(&|q| self.r(q), p, 1e-6, 1e-3)
            }
        }
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.05).collect();
        let y = x.iter().map(|x| 3.0 * (-1.7 * x).exp()).collect();
        let fit = levenberg_marquardt(
            &Decay(x, y),
            DVector::from_vec(vec![1.0, 0.2]),
            LmOptions::default(),
        )
        .unwrap();
        assert!((fit.params[0] - 3.0).abs() < 1e-9 && (fit.params[1] - 1.7).abs() < 1e-9);
        assert!(fit.rss() < 1e-20);
    }
}
