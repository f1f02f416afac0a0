//! A small convex-program assembly in clarabel's form (A x + s = b, s ∈ K; minimise ½xᵀPx + qᵀx),
//! built in the coefficient space c and solved after eliminating the equality rows through a
//! null-space basis: c = c_p + Z y. The program then has only y and auxiliary variables.
//!
//! Besides cone blocks it holds *norm rows* Σ_i ‖u_i(x)‖₂ + g·x ≤ b (u_i affine), given to
//! clarabel as one second-order cone per norm (with an epigraph variable) and a linear row,
//! and *lazy rows* (cutting planes that join when violated). Between exchange rounds an
//! LP is re-solved by simplex pivots and a QP or norm-row program by Newton steps on its
//! active set, both from the previous optimum and both kept only when the KKT conditions
//! hold to rounding (so the point is the exact optimum of the convex program); otherwise
//! clarabel solves again.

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
}

/// A sparse row: (variable, coefficient) pairs and the right-hand side.
pub type Row = (Vec<(usize, f64)>, f64);

/// Σ_i ‖u_i‖₂ + g·x ≤ b, each u_i given by rows (a, β) with components β − a·x.
#[derive(Debug, Clone)]
pub struct NormRow {
    pub norms: Vec<Vec<Row>>,
    pub linear: Vec<(usize, f64)>,
    pub rhs: f64,
}

#[derive(Debug, Clone)]
pub struct Program {
    /// Number of variables; the first `coefficients` are the Legendre coefficients c.
    pub variables: usize,
    pub coefficients: usize,
    /// Symmetric quadratic term (full matrix, grown with the variables).
    p: Vec<(usize, usize, f64)>,
    q: Vec<f64>,
    blocks: Vec<(Cone, Vec<Row>)>,
    norm_rows: Vec<NormRow>,
    /// Rows a·x ≤ b held back until the solution violates them (cutting planes), with the
    /// initial subset that enters the first solve.
    lazy: Vec<(Row, bool)>,
}

/// What clarabel said.
#[derive(Debug, Clone)]
pub struct SolverReport {
    pub status: String,
    pub iterations: u32,
    pub objective: f64,
    pub solve_time_s: f64,
}

/// The verified active set of an exact solution and its multipliers: the warm start of the
/// next exchange round. Row indices are stable as blocks are appended.
#[derive(Debug, Clone)]
pub struct ActiveSet {
    /// Linear rows held with equality (an LP: the n rows of the simplex basis).
    rows: Vec<usize>,
    lambda: Vec<f64>,
    /// Norm rows held with equality.
    norms: Vec<usize>,
    eta: Vec<f64>,
    /// Norms of active norm rows at their apex, u_ji = 0 (row j, term i), held as linear
    /// equalities with multipliers μ (the subgradient: ‖μ‖ ≤ η_j).
    apex: Vec<(usize, usize)>,
    mu: Vec<DVector<f64>>,
    /// The solution in the reduced variables.
    v: DVector<f64>,
}

#[derive(Debug, Clone)]
pub enum Solved {
    /// `x` in the program's variables; `active` is set when the solution is exact (polished
    /// or warm-started) and can warm-start the next round.
    Optimal {
        x: Vec<f64>,
        report: SolverReport,
        active: Option<ActiveSet>,
    },
    Infeasible {
        report: SolverReport,
    },
    Trouble {
        report: SolverReport,
    },
}

impl Program {
    pub fn new(coefficients: usize) -> Program {
        Program {
            variables: coefficients,
            coefficients,
            p: Vec::new(),
            q: vec![0.0; coefficients],
            blocks: Vec::new(),
            norm_rows: Vec::new(),
            lazy: Vec::new(),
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
        if !rows.is_empty() {
            self.blocks.push((cone, rows));
        }
    }

    /// Σ_i ‖u_i‖₂ + g·x ≤ b (see [`NormRow`]).
    pub fn add_norm_row(&mut self, row: NormRow) {
        self.norm_rows.push(row);
    }

    /// Rows a·x ≤ b that are cutting planes: those with `initial` enter the first solve, the
    /// rest join once a solution violates them. The optimum of the relaxed program that meets
    /// every lazy row is the optimum of the whole program.
    pub fn add_lazy_rows(&mut self, rows: Vec<(Row, bool)>) {
        self.lazy.extend(rows);
    }

    /// The program with c = c_p + Z y substituted: dense rows in (y, auxiliaries).
    pub fn reduce(&self, cp: &DVector<f64>, z: &DMatrix<f64>) -> Reduced {
        let nc = self.coefficients;
        let k = z.ncols();
        let naux = self.variables - nc;
        let n = k + naux;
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
        let mut pu = DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            for i in 0..=j {
                pu[(i, j)] = 0.5 * (pnew[(i, j)] + pnew[(j, i)]);
            }
        }
        let mut red = Reduced {
            n,
            nc,
            k,
            pu,
            q: qnew,
            rows: Vec::new(),
            rhs: Vec::new(),
            blocks: Vec::new(),
            norm_rows: Vec::new(),
            lazy: Vec::new(),
            cp: cp.clone(),
            z_rows: (0..z.nrows())
                .map(|v| z.row(v).iter().copied().collect())
                .collect(),
            scales: Vec::new(),
            t,
            x0,
        };
        for (cone, rows) in &self.blocks {
            red.push_block(*cone, rows);
        }
        for nr in &self.norm_rows {
            let norms: Vec<(DMatrix<f64>, DVector<f64>)> = nr
                .norms
                .iter()
                .map(|comps| {
                    let reduced: Vec<(Vec<f64>, f64)> =
                        comps.iter().map(|r| red.reduce_row(r)).collect();
                    let u = DMatrix::from_fn(reduced.len(), n, |i, j| reduced[i].0[j]);
                    let w = DVector::from_iterator(reduced.len(), reduced.iter().map(|r| r.1));
                    (u, w)
                })
                .collect();
            let (g, b) = red.reduce_row(&(nr.linear.clone(), nr.rhs));
            let g = DVector::from_vec(g);
            let scale = 1.0
                + b.abs()
                + g.amax()
                + norms.iter().map(|(u, w)| u.amax() + w.amax()).sum::<f64>();
            red.norm_rows.push(ReducedNormRow { norms, g, b, scale });
        }
        let mut first = Vec::new();
        for (row, initial) in &self.lazy {
            let (r, b) = red.reduce_row(row);
            if *initial {
                first.push((r, b));
            } else {
                red.lazy.push((r, b));
            }
        }
        red.push_reduced(Cone::Nonneg, first);
        red
    }
}

/// A norm row in the reduced variables: Σ_i ‖w_i − U_i v‖ + g·v ≤ b.
#[derive(Debug, Clone)]
struct ReducedNormRow {
    norms: Vec<(DMatrix<f64>, DVector<f64>)>,
    g: DVector<f64>,
    b: f64,
    /// 1 + |b| + max|g| + Σ_i (max|U_i| + max|w_i|): the row's scale in feasibility tests.
    scale: f64,
}

impl ReducedNormRow {
    /// h(v) = Σ‖u_i‖ + g·v − b, its gradient, and (with `hessian`) Σ U_iᵀ(I − ûûᵀ)U_i/‖u_i‖.
    /// None where a norm vanishes (h is not differentiable there).
    /// Terms for which `apex(i)` holds are left out (they are zero there).
    fn eval(
        &self,
        v: &DVector<f64>,
        hessian: bool,
        apex: impl Fn(usize) -> bool,
    ) -> Option<(f64, DVector<f64>, Option<DMatrix<f64>>)> {
        let n = v.len();
        let mut h = self.g.dot(v) - self.b;
        let mut grad = self.g.clone();
        let mut hess = hessian.then(|| DMatrix::zeros(n, n));
        for (i, (u, w)) in self.norms.iter().enumerate() {
            if apex(i) {
                continue;
            }
            let r = w - u * v;
            let norm = r.norm();
            if norm <= 1e-14 * (1.0 + w.amax() + u.amax() * v.amax()) {
                return None;
            }
            h += norm;
            let rhat = &r / norm;
            let ut_r = u.transpose() * &rhat;
            grad -= &ut_r;
            if let Some(hm) = hess.as_mut() {
                // Uᵀ(I − r̂r̂ᵀ)U / ‖r‖
                let utu = u.transpose() * u;
                *hm += (utu - &ut_r * ut_r.transpose()) / norm;
            }
        }
        Some((h, grad, hess))
    }

    /// h(v) = Σ‖u_i‖ + g·v − b.
    fn value(&self, v: &DVector<f64>) -> f64 {
        self.g.dot(v) - self.b
            + self
                .norms
                .iter()
                .map(|(u, w)| (w - u * v).norm())
                .sum::<f64>()
    }
}

/// A program in the reduced variables y (c = c_p + Z y) and the auxiliaries, rows dense,
/// grown by blocks between exchange rounds (row indices stay stable, so an active set of one
/// round is a warm start of the next).
#[derive(Debug, Clone)]
pub struct Reduced {
    n: usize,
    nc: usize,
    k: usize,
    /// Upper triangle of the symmetric P.
    pu: DMatrix<f64>,
    q: DVector<f64>,
    rows: Vec<Vec<f64>>,
    rhs: Vec<f64>,
    /// (cone, number of rows) in row order.
    blocks: Vec<(Cone, usize)>,
    norm_rows: Vec<ReducedNormRow>,
    /// Lazy rows not yet in the program.
    lazy: Vec<(Vec<f64>, f64)>,
    cp: DVector<f64>,
    /// Z row by row (the reduction of sparse rows reads whole rows of Z).
    z_rows: Vec<Vec<f64>>,
    /// `scale` of every row, in row order.
    scales: Vec<f64>,
    t: DMatrix<f64>,
    x0: DVector<f64>,
}

impl Reduced {
    fn reduce_row(&self, (entries, b): &Row) -> (Vec<f64>, f64) {
        let mut r = vec![0.0; self.n];
        let mut b = *b;
        for &(v, a) in entries {
            if v < self.nc {
                b -= a * self.cp[v];
                for (rc, zv) in r.iter_mut().zip(&self.z_rows[v]) {
                    *rc += a * zv;
                }
            } else {
                r[v - self.nc + self.k] += a;
            }
        }
        (r, b)
    }

    fn push_reduced(&mut self, cone: Cone, rows: Vec<(Vec<f64>, f64)>) {
        if rows.is_empty() {
            return;
        }
        self.blocks.push((cone, rows.len()));
        for (r, b) in rows {
            self.scales.push(Self::scale(&r, b));
            self.rows.push(r);
            self.rhs.push(b);
        }
    }

    /// Appends a block of rows given in the program's variables.
    pub fn push_block(&mut self, cone: Cone, rows: &[Row]) {
        let reduced = rows.iter().map(|r| self.reduce_row(r)).collect();
        self.push_reduced(cone, reduced);
    }

    /// Row scale used by the feasibility tests: 1 + |b| + max |a|.
    fn scale(r: &[f64], b: f64) -> f64 {
        1.0 + b.abs() + r.iter().fold(0.0f64, |m, a| m.max(a.abs()))
    }

    fn slack(r: &[f64], b: f64, y: &DVector<f64>) -> f64 {
        b - r.iter().zip(y.iter()).map(|(a, x)| a * x).sum::<f64>()
    }

    fn rel_slack(&self, i: usize, y: &DVector<f64>) -> f64 {
        Self::slack(&self.rows[i], self.rhs[i], y) / self.scales[i]
    }

    /// The program's variables x = T y + x0 of a reduced solution y.
    fn expand(&self, y: &DVector<f64>) -> Vec<f64> {
        (&self.t * y + &self.x0).as_slice().to_vec()
    }

    /// y of a point x in the program's variables: the coefficient part through Zᵀ (Z has
    /// orthonormal columns), the auxiliaries as they are.
    fn reduce_point(&self, x: &[f64]) -> DVector<f64> {
        let nc = self.nc;
        let mut y = DVector::zeros(self.n);
        for (v, zv) in self.z_rows.iter().enumerate() {
            let d = x[v] - self.cp[v];
            for (yc, z) in y.iter_mut().zip(zv) {
                *yc += d * z;
            }
        }
        for (a, xa) in x[nc..].iter().enumerate() {
            y[self.k + a] = *xa;
        }
        y
    }

    /// Moves every lazy row that x (a solution in the program's variables) violates by more
    /// than `tol` of the row scale into the program, as one Nonneg block in their original
    /// order; returns how many joined.
    pub fn add_violated_lazy(&mut self, x: &[f64], tol: f64) -> usize {
        let y = self.reduce_point(x);
        let (joined, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut self.lazy)
            .into_iter()
            .partition(|(r, b)| Self::slack(r, *b, &y) < -tol * Self::scale(r, *b));
        self.lazy = kept;
        let n = joined.len();
        self.push_reduced(Cone::Nonneg, joined);
        n
    }

    fn is_zero(&self, i: usize) -> bool {
        let mut start = 0;
        for (c, len) in &self.blocks {
            if i < start + len {
                return *c == Cone::Zero;
            }
            start += len;
        }
        false
    }

    fn is_lp(&self) -> bool {
        self.pu.amax() == 0.0 && self.norm_rows.is_empty()
    }

    fn objective(&self, y: &DVector<f64>) -> f64 {
        let mut quad = 0.0;
        for j in 0..self.n {
            for i in 0..=j {
                let v = self.pu[(i, j)] * y[i] * y[j];
                quad += if i == j { v } else { 2.0 * v };
            }
        }
        0.5 * quad + self.q.dot(y)
    }

    /// Solves with clarabel; LP, QP and norm-row solutions are then made exact on their
    /// active set where the KKT conditions can be verified.
    pub fn solve(&self) -> Solved {
        let n = self.n;
        // Epigraph variables t_ij ≥ ‖u_ij‖ of the norm rows follow the reduced variables.
        let nt: usize = self.norm_rows.iter().map(|r| r.norms.len()).sum();
        let nall = n + nt;
        let pad = |r: &[f64]| {
            let mut v = r.to_vec();
            v.resize(nall, 0.0);
            v
        };
        let mut rows: Vec<Vec<f64>> = self.rows.iter().map(|r| pad(r)).collect();
        let mut rhs = self.rhs.clone();
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        for (cone, len) in &self.blocks {
            cones.push(match cone {
                Cone::Zero => ZeroConeT(*len),
                Cone::Nonneg => NonnegativeConeT(*len),
            });
        }
        let mut sum_rows = Vec::with_capacity(self.norm_rows.len());
        let mut tv = n;
        for nr in &self.norm_rows {
            let mut sum = pad(nr.g.as_slice());
            for (u, w) in &nr.norms {
                let mut r0 = vec![0.0; nall];
                r0[tv] = -1.0;
                rows.push(r0);
                rhs.push(0.0);
                for i in 0..u.nrows() {
                    // s_i = w_i − U_i v
                    let mut ri = vec![0.0; nall];
                    for j in 0..n {
                        ri[j] = u[(i, j)];
                    }
                    rows.push(ri);
                    rhs.push(w[i]);
                }
                cones.push(SecondOrderConeT(1 + u.nrows()));
                sum[tv] = 1.0;
                tv += 1;
            }
            sum_rows.push(rows.len());
            rows.push(sum);
            rhs.push(nr.b);
            cones.push(NonnegativeConeT(1));
        }
        let a = csc_from_rows(&rows, nall);
        let mut pu = DMatrix::zeros(nall, nall);
        pu.view_mut((0, 0), (n, n)).copy_from(&self.pu);
        let p = csc_from_dense(&pu);
        let mut q = self.q.as_slice().to_vec();
        q.resize(nall, 0.0);
        // Without iterative refinement first (a third faster on these small dense KKT
        // systems); anything short of Solved or PrimalInfeasible is solved again with
        // clarabel's defaults.
        let attempt = |refine: bool| {
            let settings = DefaultSettingsBuilder::default()
                .verbose(false)
                .max_iter(300)
                .iterative_refinement_enable(refine)
                .build()
                .expect("static clarabel settings are valid");
            let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings)?;
            solver.solve();
            Ok::<_, clarabel::solver::SolverError>(solver)
        };
        let solver = match attempt(false) {
            Ok(s)
                if matches!(
                    s.solution.status,
                    SolverStatus::Solved | SolverStatus::PrimalInfeasible
                ) =>
            {
                Ok(s)
            }
            _ => attempt(true),
        };
        let solver = match solver {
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
        let sol = &solver.solution;
        let mut report = SolverReport {
            status: format!("{:?}", sol.status),
            iterations: sol.iterations,
            objective: sol.obj_val,
            solve_time_s: sol.solve_time,
        };
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let y = DVector::from_column_slice(&sol.x[..n]);
                let polished = if self.is_lp() {
                    self.lp_basis(self.basis_from_duals(&y, &sol.z), 4 * n)
                } else {
                    // clarabel's active set: every zero-cone row, and the rows and norm rows
                    // it holds with equality (slack ≤ 1e-7 of the row scale); multipliers
                    // from its duals.
                    let rows: Vec<usize> = (0..self.rows.len())
                        .filter(|&i| self.is_zero(i) || self.rel_slack(i, &y) <= 1e-7)
                        .collect();
                    let lambda = rows.iter().map(|&i| sol.z[i]).collect();
                    let norms: Vec<usize> = (0..self.norm_rows.len())
                        .filter(|&j| {
                            let nr = &self.norm_rows[j];
                            nr.value(&y) >= -1e-7 * nr.scale
                        })
                        .collect();
                    let eta = norms.iter().map(|&j| sol.z[sum_rows[j]]).collect();
                    // A sum of norms is minimised group-sparse: terms clarabel leaves at
                    // ~0 (below 1e-6 of the row's largest) are at their apex.
                    let mut apex = Vec::new();
                    for &j in &norms {
                        let sizes: Vec<f64> = self.norm_rows[j]
                            .norms
                            .iter()
                            .map(|(u, w)| (w - u * &y).norm())
                            .collect();
                        let big = sizes.iter().fold(0.0f64, |m, v| m.max(*v));
                        for (i, sz) in sizes.iter().enumerate() {
                            if *sz <= 1e-6 * big {
                                apex.push((j, i));
                            }
                        }
                    }
                    let mu = apex
                        .iter()
                        .map(|&(j, i)| DVector::zeros(self.norm_rows[j].norms[i].0.nrows()))
                        .collect();
                    self.newton(
                        ActiveSet {
                            rows,
                            lambda,
                            norms,
                            eta,
                            apex,
                            mu,
                            v: y.clone(),
                        },
                        20,
                    )
                };
                match polished {
                    Some(active) => {
                        report.objective = self.objective(&active.v);
                        Solved::Optimal {
                            x: self.expand(&active.v),
                            report,
                            active: Some(active),
                        }
                    }
                    None => Solved::Optimal {
                        x: self.expand(&y),
                        report,
                        active: None,
                    },
                }
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Solved::Infeasible { report }
            }
            _ => Solved::Trouble { report },
        }
    }

    /// Warm start from the previous round's exact solution (rows appended since then join
    /// as they are violated): the exact optimum when the steps end primal and dual feasible,
    /// else None (solve with clarabel instead). `report` is carried over from the last
    /// clarabel solve with the objective of the new point.
    pub fn warm_solve(&self, warm: ActiveSet, report: &SolverReport) -> Option<Solved> {
        let active = if self.is_lp() {
            self.lp_basis(warm.rows, 4 * self.n)?
        } else {
            self.newton(warm, 40)?
        };
        let mut report = report.clone();
        report.objective = self.objective(&active.v);
        Some(Solved::Optimal {
            x: self.expand(&active.v),
            report,
            active: Some(active),
        })
    }

    /// A vertex basis of an LP from clarabel's point y and duals z: the rows its multipliers
    /// support (largest first), then the rest by slack, n linearly independent rows.
    fn basis_from_duals(&self, y: &DVector<f64>, z: &[f64]) -> Vec<usize> {
        let zmax = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut order: Vec<usize> = (0..self.rows.len()).collect();
        let key = |i: usize| {
            (
                self.is_zero(i),
                z[i] > 1e-7 * zmax,
                z[i],
                self.rel_slack(i, y),
            )
        };
        order.sort_by(|&a, &b| {
            let (ka, kb) = (key(a), key(b));
            kb.0.cmp(&ka.0)
                .then(kb.1.cmp(&ka.1))
                .then(if ka.1 && kb.1 {
                    kb.2.total_cmp(&ka.2)
                } else {
                    ka.3.total_cmp(&kb.3)
                })
                .then(a.cmp(&b))
        });
        independent_rows(&self.rows, &order, self.n)
    }

    /// Simplex steps on an LP (P = 0, linear rows only) from a basis of n rows held with
    /// equality: y = B⁻¹ b_B, multipliers λ = −B⁻ᵀ q. A violated row enters by a dual simplex
    /// step (the leaving row keeps λ ≥ 0: a cut added to an optimal basis); a negative
    /// multiplier leaves by a primal simplex step (ratio test on the slacks). At most `steps`
    /// pivots; the basis is returned only once primal feasible (every row to 1e-12 of its
    /// scale), dual feasible (λ ≥ −1e-9 on inequality rows) and solved to 1e-10: then y is an
    /// exact optimum. None on anything else.
    fn lp_basis(&self, mut basis: Vec<usize>, steps: usize) -> Option<ActiveSet> {
        let n = self.n;
        let (rows, rhs) = (&self.rows, &self.rhs);
        if basis.len() != n {
            return None;
        }
        for _ in 0..=steps {
            let b = DMatrix::from_fn(n, n, |r, c| rows[basis[r]][c]);
            let lu = b.clone().lu();
            let lut = b.transpose().lu();
            let bb = DVector::from_iterator(n, basis.iter().map(|&i| rhs[i]));
            let y = lu.solve(&bb)?;
            let lambda = lut.solve(&(-&self.q))?;
            if y.iter().chain(lambda.iter()).any(|v| !v.is_finite()) {
                return None;
            }
            let err = (&b * &y - &bb)
                .amax()
                .max((b.transpose() * &lambda + &self.q).amax());
            let scale = 1.0 + bb.amax() + self.q.amax() + b.amax() * (y.amax() + lambda.amax());
            if err > 1e-10 * scale {
                return None;
            }
            let entering = (0..rows.len())
                .filter(|i| !basis.contains(i))
                .map(|i| (i, self.rel_slack(i, &y)))
                .filter(|&(_, sl)| sl < -1e-12)
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            let negative = (0..n)
                .filter(|&w| !self.is_zero(basis[w]))
                .map(|w| (w, lambda[w]))
                .filter(|&(_, l)| l < -1e-9)
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            match (entering, negative) {
                (None, None) => {
                    let strong: Vec<DVector<f64>> = (0..n)
                        .filter(|&w| self.is_zero(basis[w]) || lambda[w] > 1e-9 * scale)
                        .map(|w| DVector::from_column_slice(&rows[basis[w]]))
                        .collect();
                    if !unique_optimum(&DMatrix::zeros(n, n), &strong) {
                        return None;
                    }
                    return Some(ActiveSet {
                        rows: basis,
                        lambda: lambda.as_slice().to_vec(),
                        norms: Vec::new(),
                        eta: Vec::new(),
                        apex: Vec::new(),
                        mu: Vec::new(),
                        v: y,
                    });
                }
                (Some((i, _)), None) => {
                    // Dual simplex: a_i = Bᵀu; λ − θu stays ≥ 0 up to the first ratio.
                    let u = lut.solve(&DVector::from_column_slice(&rows[i]))?;
                    let leave = (0..n)
                        .filter(|&w| !self.is_zero(basis[w]) && u[w] > 1e-12)
                        .map(|w| (w, lambda[w].max(0.0) / u[w]))
                        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))?;
                    basis[leave.0] = i;
                }
                (None, Some((w, _))) => {
                    // Primal simplex: row w leaves its bound along B d = −e_w.
                    let mut e = DVector::zeros(n);
                    e[w] = -1.0;
                    let d = lu.solve(&e)?;
                    let enter = (0..rows.len())
                        .filter(|i| !basis.contains(i))
                        .filter_map(|i| {
                            let ad: f64 = rows[i].iter().zip(d.iter()).map(|(a, x)| a * x).sum();
                            (ad > 1e-12 * self.scales[i])
                                .then(|| (i, Self::slack(&rows[i], rhs[i], &y).max(0.0) / ad))
                        })
                        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))?;
                    basis[w] = enter.0;
                }
                (Some(_), Some(_)) => return None, // neither primal nor dual feasible
            }
        }
        None
    }

    /// Newton steps on the KKT system of the active set (a QP, or a program with norm rows):
    /// P v + q + Σ λ_i a_i + Σ η_j ∇h_j(v) + Σ U_jiᵀ μ_ji = 0 with the active linear rows and
    /// norm rows h_j held with equality and apex terms u_ji = 0, Hessian P + Σ η_j ∇²h_j. A
    /// step that would cross a row or norm row that holds is cut at it (ratio test) and that
    /// row joins; once Newton has converged the most negative multiplier leaves, or else the
    /// most violated row joins, at most `changes` times in all. Returned only when the KKT
    /// residual is at rounding level (1e-12 of its scale), every row and norm row holds to
    /// 1e-12 of its scale, every inequality multiplier is ≥ −1e-9 and every apex multiplier
    /// is in its ball ‖μ_ji‖ ≤ η_j: then v is the exact optimum of the convex program.
    fn newton(&self, mut act: ActiveSet, changes: usize) -> Option<ActiveSet> {
        let n = self.n;
        let (rows, rhs) = (&self.rows, &self.rhs);
        for i in (0..rows.len()).filter(|&i| self.is_zero(i)) {
            if !act.rows.contains(&i) {
                act.rows.push(i);
                act.lambda.push(0.0);
            }
        }
        let pfull = DMatrix::from_fn(n, n, |i, j| {
            if i <= j {
                self.pu[(i, j)]
            } else {
                self.pu[(j, i)]
            }
        });
        let mut changed = 0;
        // Newton steps since the active set last changed: Newton converges quadratically from
        // a good point, so a set that needs more than 12 is the wrong one.
        let mut newton_steps = 0;
        loop {
            let (kr, kn) = (act.rows.len(), act.norms.len());
            let ka: usize = act
                .apex
                .iter()
                .map(|&(j, i)| self.norm_rows[j].norms[i].0.nrows())
                .sum();
            let kc = kr + kn + ka;
            if kc > n || changed > changes || newton_steps > 12 {
                return None;
            }
            let is_apex = |j: usize, i: usize| act.apex.contains(&(j, i));
            let mut h = pfull.clone();
            let mut jac = DMatrix::zeros(kc, n);
            let mut cons = DVector::zeros(kc);
            for (a, &i) in act.rows.iter().enumerate() {
                for j in 0..n {
                    jac[(a, j)] = rows[i][j];
                }
                cons[a] = -Self::slack(&rows[i], rhs[i], &act.v);
            }
            for (b, &j) in act.norms.iter().enumerate() {
                let (hv, grad, hess) = self.norm_rows[j].eval(&act.v, true, |i| is_apex(j, i))?;
                jac.set_row(kr + b, &grad.transpose());
                cons[kr + b] = hv;
                h += hess.expect("requested") * act.eta[b].max(0.0);
            }
            // Apex terms: U v − w = 0.
            let mut at = kr + kn;
            for &(j, i) in &act.apex {
                let (u, w) = &self.norm_rows[j].norms[i];
                jac.view_mut((at, 0), u.shape()).copy_from(u);
                cons.rows_mut(at, u.nrows()).copy_from(&(u * &act.v - w));
                at += u.nrows();
            }
            let grad_f = &pfull * &act.v + &self.q;
            let mult = DVector::from_iterator(
                kc,
                act.lambda
                    .iter()
                    .chain(act.eta.iter())
                    .copied()
                    .chain(act.mu.iter().flat_map(|m| m.iter().copied())),
            );
            let stat = &grad_f + jac.transpose() * &mult;
            let scale = 1.0
                + self.q.amax()
                + pfull.amax() * act.v.amax()
                + jac.amax() * mult.amax().max(1.0);
            let converged = stat.amax() <= 1e-12 * scale
                && cons.amax() <= 1e-12 * (1.0 + jac.amax() * act.v.amax());
            if converged {
                changed += 1;
                newton_steps = 0;
                // Drop the most negative multiplier ...
                let worst_dual = act
                    .rows
                    .iter()
                    .enumerate()
                    .filter(|(_, i)| !self.is_zero(**i))
                    .map(|(a, _)| (a, act.lambda[a], false))
                    .chain(act.eta.iter().enumerate().map(|(b, &e)| (b, e, true)))
                    .min_by(|x, y| x.1.total_cmp(&y.1));
                if let Some((a, l, is_norm)) = worst_dual
                    && l < -1e-9
                {
                    self.remove_constraint(&mut act, if is_norm { kr + a } else { a }, kr);
                    continue;
                }
                // ... an apex term whose multiplier leaves its ball would move off the apex:
                // not handled here (clarabel's point stands) ...
                for (a, &(j, _)) in act.apex.iter().enumerate() {
                    let eta = act
                        .norms
                        .iter()
                        .position(|&k| k == j)
                        .map_or(0.0, |b| act.eta[b]);
                    if act.mu[a].norm() > eta * (1.0 + 1e-9) + 1e-12 {
                        return None;
                    }
                }
                // ... else add the most violated row or norm row, or stop: optimal. At a
                // vertex (n constraints) the new one replaces the first constraint whose
                // multiplier the dual ratio test drives to zero (a dual simplex step).
                let Some((i, is_norm)) = self.most_violated(&act) else {
                    // Only a unique optimum is kept (see `unique_optimum`).
                    let mut strong = Vec::new();
                    for (a, &i) in act.rows.iter().enumerate() {
                        if self.is_zero(i) || act.lambda[a] > 1e-9 * scale {
                            strong.push(jac.row(a).transpose());
                        }
                    }
                    for b in 0..kn {
                        if act.eta[b] > 1e-9 * scale {
                            strong.push(jac.row(kr + b).transpose());
                        }
                    }
                    for a in kr + kn..kc {
                        strong.push(jac.row(a).transpose()); // apex equalities
                    }
                    return unique_optimum(&h, &strong).then_some(act);
                };
                let (g, viol) = if is_norm {
                    let (hv, g, _) = self.norm_rows[i].eval(&act.v, false, |_| false)?;
                    (g, hv)
                } else {
                    (
                        DVector::from_column_slice(&rows[i]),
                        -Self::slack(&rows[i], rhs[i], &act.v),
                    )
                };
                // The constraint that leaves, if any: at a vertex by the dual ratio test (a
                // dual simplex step); elsewhere by a Goldfarb–Idnani step: with
                // [H Jᵀ; J 0][z; ρ] = [g; 0], moving v − t z (t ≥ 0) keeps the active set,
                // lowers the new constraint by t gᵀz and changes the multipliers by −tρ; the
                // first multiplier that reaches zero before the new constraint holds leaves.
                let leave = if kc == n {
                    let u = jac.transpose().lu().solve(&g)?;
                    Some(
                        (0..kr + kn)
                            .filter(|&c| c >= kr || !self.is_zero(act.rows[c]))
                            .filter(|&c| u[c] > 1e-12 * u.amax())
                            .map(|c| (c, mult[c].max(0.0) / u[c]))
                            .min_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)))?
                            .0,
                    )
                } else {
                    let sol = kkt_matrix(&h, &jac)
                        .lu()
                        .solve(&stack2(&g, &DVector::zeros(kc)))?;
                    let z = sol.rows(0, n).into_owned();
                    let rho = sol.rows(n, kc).into_owned();
                    let gz = g.dot(&z);
                    if gz.is_nan()
                        || gz <= 1e-14 * g.norm_squared()
                        || sol.iter().any(|v| !v.is_finite())
                    {
                        None // no curvature along the step: let Newton find the new point
                    } else {
                        let full = viol / gz;
                        let partial = (0..kr + kn)
                            .filter(|&c| c >= kr || !self.is_zero(act.rows[c]))
                            .filter(|&c| rho[c] > 0.0)
                            .map(|c| (c, mult[c].max(0.0) / rho[c]))
                            .min_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
                        let (t, leave) = match partial {
                            Some((c, t2)) if t2 < full => (t2, Some(c)),
                            _ => (full, None),
                        };
                        act.v -= &z * t;
                        for a in 0..kr {
                            act.lambda[a] -= t * rho[a];
                        }
                        for b in 0..kn {
                            act.eta[b] -= t * rho[kr + b];
                        }
                        let mut at = kr + kn;
                        for m in act.mu.iter_mut() {
                            let d = m.len();
                            *m -= rho.rows(at, d) * t;
                            at += d;
                        }
                        if let Some(c) = leave {
                            self.remove_constraint(&mut act, c, kr);
                        }
                        add_constraint(&mut act, i, is_norm, t);
                        continue;
                    }
                };
                if let Some(c) = leave {
                    self.remove_constraint(&mut act, c, kr);
                }
                add_constraint(&mut act, i, is_norm, 0.0);
                continue;
            }
            // Newton step: [H Jᵀ; J 0] [dv; μ⁺] = [−∇f; −c].
            newton_steps += 1;
            let kkt = kkt_matrix(&h, &jac);
            let r = stack2(&(-&grad_f), &(-&cons));
            let sol = kkt.clone().lu().solve(&r)?;
            if sol.iter().any(|v| !v.is_finite())
                || (&kkt * &sol - &r).amax() > 1e-9 * (1.0 + r.amax() + kkt.amax() * sol.amax())
            {
                return None;
            }
            let dv = sol.rows(0, n).into_owned();
            // Ratio test: the first row or norm row that holds now and would be crossed. At a
            // vertex (n constraints) the step is the new vertex, feasible or not: the dual
            // steps above restore feasibility.
            let mut alpha = 1.0f64;
            let mut blocking: Option<(usize, bool)> = None;
            let free = kc < n;
            for i in (0..rows.len()).filter(|i| free && !act.rows.contains(i)) {
                let slack = Self::slack(&rows[i], rhs[i], &act.v);
                let ad: f64 = rows[i].iter().zip(dv.iter()).map(|(a, x)| a * x).sum();
                let sc = self.scales[i];
                if slack >= -1e-12 * sc && ad > 1e-14 * sc {
                    let ai = slack.max(0.0) / ad;
                    if ai < alpha {
                        alpha = ai;
                        blocking = Some((i, false));
                    }
                }
            }
            for j in (0..self.norm_rows.len()).filter(|j| free && !act.norms.contains(j)) {
                let nr = &self.norm_rows[j];
                if nr.value(&act.v) > 1e-12 * nr.scale {
                    continue; // already violated: joins as a violation, not by the ratio test
                }
                if nr.value(&(&act.v + &dv * alpha)) > 0.0 {
                    // bisect the crossing in [0, alpha]
                    let (mut lo, mut hi) = (0.0, alpha);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if nr.value(&(&act.v + &dv * mid)) > 0.0 {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    alpha = lo;
                    blocking = Some((j, true));
                }
            }
            act.v += &dv * alpha;
            for a in 0..kr {
                act.lambda[a] = sol[n + a];
            }
            for b in 0..kn {
                act.eta[b] = sol[n + kr + b];
            }
            let mut at = n + kr + kn;
            for m in act.mu.iter_mut() {
                let d = m.len();
                m.copy_from(&sol.rows(at, d));
                at += d;
            }
            if let Some((i, is_norm)) = blocking
                && alpha < 1.0
            {
                changed += 1;
                newton_steps = 0;
                add_constraint(&mut act, i, is_norm, 0.0);
            }
        }
    }

    /// Removes constraint c of the active set (c < kr: a linear row, else norm row c − kr with
    /// its apex terms).
    fn remove_constraint(&self, act: &mut ActiveSet, c: usize, kr: usize) {
        if c < kr {
            act.rows.remove(c);
            act.lambda.remove(c);
        } else {
            let j = act.norms.remove(c - kr);
            act.eta.remove(c - kr);
            while let Some(p) = act.apex.iter().position(|&(k, _)| k == j) {
                act.apex.remove(p);
                act.mu.remove(p);
            }
        }
    }

    /// The most violated row (false) or norm row (true) outside the active set, by more than
    /// 1e-12 of its scale.
    fn most_violated(&self, act: &ActiveSet) -> Option<(usize, bool)> {
        let worst_row = (0..self.rows.len())
            .filter(|i| !act.rows.contains(i))
            .map(|i| (i, self.rel_slack(i, &act.v), false));
        let worst_norm = (0..self.norm_rows.len())
            .filter(|j| !act.norms.contains(j))
            .map(|j| {
                let nr = &self.norm_rows[j];
                (j, -nr.value(&act.v) / nr.scale, true)
            });
        worst_row
            .chain(worst_norm)
            .filter(|&(_, s, _)| s < -1e-12)
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(i, _, is_norm)| (i, is_norm))
    }
}

/// Whether an optimum with Hessian H and strongly active constraint gradients `strong`
/// (multiplier above 1e-9 of the scale, or equalities) is unique: H positive definite on the
/// null space of those gradients (the second-order sufficient condition with strict
/// complementarity). A flat optimal face (singular P, or an LP vertex with zero
/// multipliers) fails it; an active-set method would stop at an arbitrary point of the face,
/// and exchange points would chase peaks that move from round to round, so clarabel's
/// central point is kept instead.
fn unique_optimum(h: &DMatrix<f64>, strong: &[DVector<f64>]) -> bool {
    let n = h.nrows();
    // Null space of the gradients from the eigenvectors of GᵀG with tiny eigenvalues
    // (singular values below 1e-7 of the largest).
    let mut gtg = DMatrix::<f64>::zeros(n, n);
    for g in strong {
        gtg += g * g.transpose();
    }
    let eig = gtg.symmetric_eigen();
    let top = eig.eigenvalues.amax();
    let null: Vec<usize> = (0..n)
        .filter(|&i| eig.eigenvalues[i] <= 1e-14 * top.max(f64::MIN_POSITIVE))
        .collect();
    if null.is_empty() {
        return true;
    }
    let basis = DMatrix::from_fn(n, null.len(), |r, c| eig.eigenvectors[(r, null[c])]);
    let reduced = basis.transpose() * h * &basis;
    let reduced = (&reduced + reduced.transpose()) * 0.5;
    let min = reduced.symmetric_eigen().eigenvalues.min();
    min > 1e-9 * (1.0 + h.amax())
}

/// The KKT matrix [H Jᵀ; J 0].
fn kkt_matrix(h: &DMatrix<f64>, jac: &DMatrix<f64>) -> DMatrix<f64> {
    let (kc, n) = jac.shape();
    let mut kkt = DMatrix::zeros(n + kc, n + kc);
    kkt.view_mut((0, 0), (n, n)).copy_from(h);
    kkt.view_mut((n, 0), (kc, n)).copy_from(jac);
    kkt.view_mut((0, n), (n, kc)).copy_from(&jac.transpose());
    kkt
}

/// [a; b].
fn stack2(a: &DVector<f64>, b: &DVector<f64>) -> DVector<f64> {
    DVector::from_iterator(a.len() + b.len(), a.iter().chain(b.iter()).copied())
}

/// Row (`is_norm` false) or norm row i joins the active set with multiplier `mult`.
fn add_constraint(act: &mut ActiveSet, i: usize, is_norm: bool, mult: f64) {
    if is_norm {
        act.norms.push(i);
        act.eta.push(mult);
    } else {
        act.rows.push(i);
        act.lambda.push(mult);
    }
}

/// The rows of `order` (in that order) that are linearly independent of those kept before
/// them (modified Gram–Schmidt, relative tolerance 1e-10), at most n.
fn independent_rows(rows: &[Vec<f64>], order: &[usize], n: usize) -> Vec<usize> {
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut kept = Vec::new();
    for &i in order {
        if kept.len() == n {
            break;
        }
        let mut v = DVector::from_column_slice(&rows[i]);
        let norm = v.norm();
        for b in &basis {
            let d = b.dot(&v);
            v.axpy(-d, b, 1.0);
        }
        let rest = v.norm();
        if rest > 1e-10 * norm {
            basis.push(v / rest);
            kept.push(i);
        }
    }
    kept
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
        match p.reduce(&cp, &z).solve() {
            Solved::Optimal { x, .. } => {
                assert!(
                    (x[0] - 1.0).abs() < 1e-15 && (x[1] + 1.0).abs() < 1e-15,
                    "{x:?}"
                );
            }
            other => panic!("{other:?}"),
        }
    }

    /// A deterministic pseudo-random stream in [−1, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
        fn row(&mut self, n: usize) -> Vec<(usize, f64)> {
            (0..n).map(|j| (j, self.next())).collect()
        }
    }

    enum Kind {
        Lp,
        Qp,
        Norms,
    }

    /// A random bounded program in n variables: `kind` objective, rows |a_k·x| ≤ 1 (the
    /// first `first` of them in the initial program), for `Norms` also min r with
    /// Σ_i ‖U_i x + w_i‖ ≤ r over 4 norm rows of 3 norms each.
    fn random_program(
        kind: &Kind,
        seed: u64,
        n: usize,
        first: usize,
        rows: usize,
    ) -> (Program, Vec<Row>) {
        let mut g = Lcg(seed);
        let nv = n;
        let mut p = Program::new(nv);
        match kind {
            Kind::Lp => {
                for j in 0..n {
                    p.add_linear(j, g.next());
                }
            }
            Kind::Qp => {
                for j in 0..n {
                    p.add_quadratic(j, j, 0.2 + g.next().abs());
                    p.add_linear(j, 3.0 * g.next());
                }
                p.add_quadratic(0, 1, 0.1);
            }
            Kind::Norms => {
                let r = p.add_variable();
                p.add_linear(r, 1.0);
                for _ in 0..4 {
                    let norms = (0..3)
                        .map(|_| vec![(g.row(n), g.next()), (g.row(n), g.next())])
                        .collect();
                    p.add_norm_row(NormRow {
                        norms,
                        linear: vec![(r, -1.0)],
                        rhs: 0.0,
                    });
                }
            }
        }
        let mut all = Vec::new();
        for _ in 0..rows {
            let a = g.row(n);
            let minus: Vec<(usize, f64)> = a.iter().map(|&(j, v)| (j, -v)).collect();
            all.push((a, 1.0));
            all.push((minus, 1.0));
        }
        p.add_block(Cone::Nonneg, all[..2 * first].to_vec());
        (p, all[2 * first..].to_vec())
    }

    /// Cuts added to an exactly solved LP, QP or norm-row program and re-solved from the
    /// previous active set (simplex pivots / Newton steps) give the optimum that clarabel
    /// finds from scratch for the whole program; a warm start that is accepted is exact (KKT
    /// to rounding), so it agrees with the polished cold solution to 1e-9.
    #[test]
    fn warm_starts_match_cold_solves() {
        let n = 6;
        for kind in [Kind::Lp, Kind::Qp, Kind::Norms] {
            let mut warm_ok = 0;
            let cases = 40;
            for seed in 0..cases {
                let (p, cuts) = random_program(&kind, seed, n, 12, 30);
                let cp = DVector::zeros(n);
                let z = DMatrix::identity(n, n);
                let mut red = p.reduce(&cp, &z);
                let (active, report) = match red.solve() {
                    Solved::Optimal { active, report, .. } => (active, report),
                    other => panic!("seed {seed}: {other:?}"),
                };
                let Some(active) = active else { continue };
                red.push_block(Cone::Nonneg, &cuts);
                let cold = match red.solve() {
                    Solved::Optimal { x, .. } => x,
                    other => panic!("seed {seed}: {other:?}"),
                };
                if let Some(Solved::Optimal { x, active, .. }) = red.warm_solve(active, &report) {
                    assert!(active.is_some());
                    let err = x
                        .iter()
                        .zip(&cold)
                        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                    assert!(
                        err < 1e-7,
                        "seed {seed}: warm vs cold {err:.3e}\n{x:?}\n{cold:?}"
                    );
                    warm_ok += 1;
                }
            }
            println!("warm starts accepted: {warm_ok} of {cases}");
            assert!(
                warm_ok >= cases * 3 / 4,
                "only {warm_ok} of {cases} warm starts"
            );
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
