//! A small convex-program assembly in clarabel's form (A x + s = b, s ∈ K; minimise ½xᵀPx + qᵀx),
//! built in the coefficient space c and solved after eliminating the equality rows through a
//! null-space basis: c = c_p + Z y. The program then has only y and auxiliary variables.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use nalgebra::{DMatrix, DVector};

/// One cone block of rows: Σ_k a_k x_k + s = b with s in the cone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cone {
    /// s = 0.
    Zero,
    /// s ≥ 0, i.e. a·x ≤ b row by row.
    Nonneg,
    /// (s_0, s_1..) with s_0 ≥ ‖s_1..‖₂; the block has exactly `dim` rows.
    Soc(usize),
}

/// A sparse row: (variable, coefficient) pairs and the right-hand side.
pub type Row = (Vec<(usize, f64)>, f64);

#[derive(Debug, Clone)]
pub struct Program {
    /// Number of variables; the first `coefficients` are the Legendre coefficients c.
    pub variables: usize,
    pub coefficients: usize,
    /// Symmetric quadratic term (full matrix, grown with the variables).
    p: Vec<(usize, usize, f64)>,
    q: Vec<f64>,
    blocks: Vec<(Cone, Vec<Row>)>,
}

/// What clarabel said.
#[derive(Debug, Clone)]
pub struct SolverReport {
    pub status: String,
    pub iterations: u32,
    pub objective: f64,
    pub solve_time_s: f64,
}

#[derive(Debug, Clone)]
pub enum Solved {
    Optimal { x: Vec<f64>, report: SolverReport },
    Infeasible { report: SolverReport },
    Trouble { report: SolverReport },
}

impl Program {
    pub fn new(coefficients: usize) -> Program {
        Program {
            variables: coefficients,
            coefficients,
            p: Vec::new(),
            q: vec![0.0; coefficients],
            blocks: Vec::new(),
        }
    }

    /// A new auxiliary variable (epigraph variables and the like); returns its index.
    pub fn add_variable(&mut self) -> usize {
        self.variables += 1;
        self.q.push(0.0);
        self.variables - 1
    }

    /// Adds v·x_i x_j to ½xᵀPx (both triangles are kept symmetric).
    pub fn add_quadratic(&mut self, i: usize, j: usize, v: f64) {
        if i == j {
            self.p.push((i, i, v));
        } else {
            self.p.push((i, j, v));
            self.p.push((j, i, v));
        }
    }

    pub fn add_linear(&mut self, i: usize, v: f64) {
        self.q[i] += v;
    }

    pub fn add_block(&mut self, cone: Cone, rows: Vec<Row>) {
        if let Cone::Soc(d) = cone {
            assert_eq!(d, rows.len(), "second-order cone block size");
        }
        if !rows.is_empty() {
            self.blocks.push((cone, rows));
        }
    }

    /// Solves with c = c_p + Z y substituted.
    pub fn solve(&self, cp: &DVector<f64>, z: &DMatrix<f64>) -> Solved {
        let nc = self.coefficients;
        let k = z.ncols();
        let naux = self.variables - nc;
        let n = k + naux;
        let map = |v: usize| v - nc + k; // auxiliary variable → new index
        // Quadratic part.
        let mut pfull = DMatrix::<f64>::zeros(self.variables, self.variables);
        for &(i, j, v) in &self.p {
            pfull[(i, j)] += v;
        }
        let mut t = DMatrix::<f64>::zeros(self.variables, n); // x_old = T x_new + x0
        t.view_mut((0, 0), (nc, k)).copy_from(z);
        for a in 0..naux {
            t[(nc + a, k + a)] = 1.0;
        }
        let mut x0 = DVector::<f64>::zeros(self.variables);
        x0.rows_mut(0, nc).copy_from(cp);
        let pnew = t.transpose() * &pfull * &t;
        let qold = DVector::from_column_slice(&self.q);
        let qnew = t.transpose() * (qold + &pfull * &x0);
        // Rows.
        let mut dense_rows: Vec<Vec<f64>> = Vec::new();
        let mut rhs = Vec::new();
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        for (cone, rows) in &self.blocks {
            for (entries, b) in rows {
                let mut r = vec![0.0; n];
                let mut b = *b;
                for &(v, a) in entries {
                    if v < nc {
                        b -= a * cp[v];
                        for col in 0..k {
                            r[col] += a * z[(v, col)];
                        }
                    } else {
                        r[map(v)] += a;
                    }
                }
                dense_rows.push(r);
                rhs.push(b);
            }
            cones.push(match cone {
                Cone::Zero => ZeroConeT(rows.len()),
                Cone::Nonneg => NonnegativeConeT(rows.len()),
                Cone::Soc(d) => SecondOrderConeT(*d),
            });
        }
        let a = csc_from_rows(&dense_rows, n);
        let mut pu = DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            for i in 0..=j {
                pu[(i, j)] = 0.5 * (pnew[(i, j)] + pnew[(j, i)]);
            }
        }
        let p = csc_from_dense(&pu);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(300)
            .build()
            .expect("static clarabel settings are valid");
        let mut solver = match DefaultSolver::new(&p, qnew.as_slice(), &a, &rhs, &cones, settings) {
            Ok(s) => s,
            Err(e) => {
                return Solved::Trouble {
                    report: SolverReport {
                        status: format!("setup error: {e}"),
                        iterations: 0,
                        objective: f64::NAN,
                        solve_time_s: 0.0,
                    },
                };
            }
        };
        solver.solve();
        let sol = &solver.solution;
        let report = SolverReport {
            status: format!("{:?}", sol.status),
            iterations: sol.iterations,
            objective: sol.obj_val,
            solve_time_s: sol.solve_time,
        };
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let mut y = DVector::from_column_slice(&sol.x);
                if let Some(polished) = polish(&pu, &qnew, &dense_rows, &rhs, &self.blocks, &y) {
                    y = polished;
                }
                let x = &t * y + x0;
                Solved::Optimal {
                    x: x.as_slice().to_vec(),
                    report,
                }
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Solved::Infeasible { report }
            }
            _ => Solved::Trouble { report },
        }
    }
}

/// Active-set polishing of a QP with only linear rows (no second-order cone): the rows that
/// clarabel's solution holds with equality (slack ≤ 1e-7 of the row scale) and every zero-cone
/// row become equalities of the KKT system P y + q + Aᵀλ = 0, A_act y = b_act, solved exactly.
/// A few primal active-set steps follow (drop a negative multiplier, add a violated row); the
/// polished point is kept only once it is primal feasible (every row to 1e-12 relative) and dual
/// feasible (λ ≥ −1e-9 on the inequality rows), else clarabel's point (accurate to its 1e-8
/// tolerances) stands. Flat optima thus come out to rounding instead of solver tolerance.
fn polish(
    pu: &DMatrix<f64>,
    q: &DVector<f64>,
    rows: &[Vec<f64>],
    rhs: &[f64],
    blocks: &[(Cone, Vec<Row>)],
    y: &DVector<f64>,
) -> Option<DVector<f64>> {
    if blocks.iter().any(|(c, _)| matches!(c, Cone::Soc(_))) {
        return None;
    }
    let n = y.len();
    let mut zero = Vec::with_capacity(rows.len());
    for (c, b) in blocks {
        zero.extend(std::iter::repeat_n(*c == Cone::Zero, b.len()));
    }
    let scale = |i: usize| 1.0 + rhs[i].abs() + rows[i].iter().fold(0.0f64, |m, a| m.max(a.abs()));
    let slack = |i: usize, v: &DVector<f64>| {
        rhs[i]
            - rows[i]
                .iter()
                .zip(v.iter())
                .map(|(a, x)| a * x)
                .sum::<f64>()
    };
    let mut active: Vec<usize> = (0..rows.len())
        .filter(|&i| zero[i] || slack(i, y) <= 1e-7 * scale(i))
        .collect();
    // A few primal active-set steps from clarabel's estimate: drop the most negative
    // multiplier, or add the most violated row, and re-solve the KKT system.
    for _ in 0..10 {
        if active.len() > n {
            return None;
        }
        let k = active.len();
        let mut kkt = DMatrix::<f64>::zeros(n + k, n + k);
        let mut r = DVector::<f64>::zeros(n + k);
        for i in 0..n {
            for j in 0..n {
                // pu holds the upper triangle of the symmetric P
                kkt[(i, j)] = if i <= j { pu[(i, j)] } else { pu[(j, i)] };
            }
            r[i] = -q[i];
        }
        for (a, &i) in active.iter().enumerate() {
            for j in 0..n {
                kkt[(n + a, j)] = rows[i][j];
                kkt[(j, n + a)] = rows[i][j];
            }
            r[n + a] = rhs[i];
        }
        let sol = kkt.full_piv_lu().solve(&r)?;
        if sol.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let yp = sol.rows(0, n).into_owned();
        let worst_dual = active
            .iter()
            .enumerate()
            .filter(|(_, i)| !zero[**i])
            .map(|(a, _)| (a, sol[n + a]))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((a, l)) = worst_dual
            && l < -1e-9
        {
            active.remove(a);
            continue;
        }
        let worst_primal = (0..rows.len())
            .filter(|i| !active.contains(i))
            .map(|i| (i, slack(i, &yp) / scale(i)))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        match worst_primal {
            Some((i, sl)) if sl < -1e-12 => active.push(i),
            _ => return Some(yp),
        }
    }
    None
}

fn csc_from_rows(rows: &[Vec<f64>], n: usize) -> CscMatrix<f64> {
    let m = rows.len();
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for (i, r) in rows.iter().enumerate() {
            if r[j] != 0.0 {
                rowval.push(i);
                nzval.push(r[j]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

fn csc_from_dense(a: &DMatrix<f64>) -> CscMatrix<f64> {
    let rows: Vec<Vec<f64>> = (0..a.nrows())
        .map(|i| a.row(i).iter().copied().collect())
        .collect();
    csc_from_rows(&rows, a.ncols())
}

/// Particular solution and orthonormal null-space basis of E c = f (r × n, r ≤ n), from the
/// Householder QR of [Eᵀ 0] (n × n): Eᵀ = Q₁R₁, so c_p = Q₁ R₁⁻ᵀ f and Z = Q₂.
/// Backward stable (nalgebra's SVD was seen to stall on these rows). Rows that are linearly
/// dependent at this τ are reported as an error, as is a system with more rows than unknowns
/// whose least-squares residual exceeds `tol`.
pub fn eliminate(
    e: &DMatrix<f64>,
    f: &DVector<f64>,
    tol: f64,
) -> Result<(DVector<f64>, DMatrix<f64>), String> {
    let (r, n) = e.shape();
    if r > n {
        return Err(format!(
            "{r} equality rows for only {n} coefficients: add extra_degrees"
        ));
    }
    let mut et = DMatrix::<f64>::zeros(n, n);
    et.view_mut((0, 0), (n, r)).copy_from(&e.transpose());
    let qr = et.qr();
    let q = qr.q();
    let rr = qr.r();
    let rmax = (0..r).map(|i| rr[(i, i)].abs()).fold(0.0, f64::max);
    if let Some(i) = (0..r).find(|&i| rr[(i, i)].abs() <= 1e-13 * (n as f64) * rmax) {
        return Err(format!(
            "the equality rows are linearly dependent at this tau (pivot {i} of {r} is {:.3e} of the largest)",
            rr[(i, i)].abs() / rmax
        ));
    }
    // R₁ᵀ y = f by forward substitution (R₁ = leading r × r block of R).
    let mut y = DVector::<f64>::zeros(r);
    for i in 0..r {
        let mut acc = f[i];
        for k in 0..i {
            acc -= rr[(k, i)] * y[k];
        }
        y[i] = acc / rr[(i, i)];
    }
    let cp = q.columns(0, r) * y;
    let resid = (e * &cp - f).amax();
    if resid.is_nan() || resid > tol {
        return Err(format!(
            "the equality rows cannot be met to {tol:.1e} (residual {resid:.3e})"
        ));
    }
    Ok((cp, q.columns(r, n - r).into_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½(x₀² + x₁²) + x₁ subject to x₀ ≥ 1 (and a slack row x₀ + x₁ ≤ 5): the optimum
    /// (1, −1) comes out to rounding after polishing, not to clarabel's 1e-8 tolerance.
    #[test]
    fn polishing_reaches_the_exact_qp_optimum() {
        let mut p = Program::new(2);
        p.add_quadratic(0, 0, 1.0);
        p.add_quadratic(1, 1, 1.0);
        p.add_linear(1, 1.0);
        p.add_block(
            Cone::Nonneg,
            vec![(vec![(0, -1.0)], -1.0), (vec![(0, 1.0), (1, 1.0)], 5.0)],
        );
        let cp = DVector::zeros(2);
        let z = DMatrix::identity(2, 2);
        match p.solve(&cp, &z) {
            Solved::Optimal { x, .. } => {
                assert!(
                    (x[0] - 1.0).abs() < 1e-15 && (x[1] + 1.0).abs() < 1e-15,
                    "{x:?}"
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn eliminate_gives_exact_rows_and_orthonormal_null_space() {
        let e = DMatrix::from_row_slice(2, 4, &[1.0, 2.0, 0.5, -1.0, 0.0, 1.0, 3.0, 2.0]);
        let f = DVector::from_vec(vec![0.3, -1.2]);
        let (cp, z) = eliminate(&e, &f, 1e-12).unwrap();
        assert!((&e * &cp - &f).amax() < 1e-15);
        assert_eq!(z.ncols(), 2);
        assert!((&e * &z).amax() < 1e-15);
        assert!((z.transpose() * &z - DMatrix::<f64>::identity(2, 2)).amax() < 1e-15);
        let dep = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0]);
        assert!(eliminate(&dep, &DVector::from_vec(vec![1.0, 2.0]), 1e-12).is_err());
    }
}
