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
//!
//! Here: the program types, the [`SolveOptions`] switches and the `Tolerances`, and the
//! entry points (`Reduced::solve`, `Reduced::warm_solve`, [`eliminate`]); `clarabel` (the
//! conic form and the interior-point solve), `polish` (its solution made exact), `simplex`
//! (LP pivots), `newton` (QP and norm-row steps) and `kkt` (the KKT algebra they share).

mod clarabel;
mod kkt;
mod newton;
mod polish;
mod simplex;
#[cfg(test)]
mod tests;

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
pub(crate) type Row = (Vec<(usize, f64)>, f64);

/// Σ_i ‖u_i‖₂ + g·x ≤ b, each u_i given by rows (a, β) with components β − a·x.
#[derive(Debug, Clone)]
pub(crate) struct NormRow {
    pub norms: Vec<Vec<Row>>,
    pub linear: Vec<(usize, f64)>,
    pub rhs: f64,
}

/// A convex program in the coefficients and auxiliary variables: ½ xᵀPx + qᵀx over cones of linear rows (what clarabel solves).
#[derive(Debug, Clone)]
pub struct Program {
    /// Number of variables; the first `coefficients` are the Legendre coefficients c.
    pub variables: usize,
    /// Number of Legendre coefficients (the first variables).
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

/// The tolerances of the program's solvers, each relative to the scale named with it (a row's
/// scale is 1 + |b| + max |a|, see `Reduced::scale`). The exact (active-set) solutions are
/// held to rounding level, clarabel's solutions are read at its own accuracy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tolerances {
    /// A row or norm row holds while it is violated by at most this fraction of its scale.
    pub feasibility: f64,
    /// Newton has converged when the stationarity residual and the active constraints are
    /// within this fraction of their scales.
    pub kkt_residual: f64,
    /// An inequality multiplier is dual feasible down to −this.
    pub dual_feasibility: f64,
    /// A multiplier above this fraction of the KKT scale is strongly active (uniqueness test).
    pub strong_multiplier: f64,
    /// An apex multiplier is in its ball while ‖μ‖ ≤ η (1 + this) + `apex_ball_absolute`.
    pub apex_ball_relative: f64,
    /// The absolute part of the apex ball test.
    pub apex_ball_absolute: f64,
    /// Ratio tests: a pivot entry counts above this (absolute in the LP's dual ratio test,
    /// relative to the row scale in its primal one, to the largest entry in Newton's dual
    /// ratio test).
    pub pivot: f64,
    /// Newton's ratio test: a row is crossed by the step when a·dv exceeds this fraction of
    /// the row scale.
    pub step_direction: f64,
    /// A Goldfarb–Idnani step has curvature when gᵀz exceeds this times ‖g‖².
    pub curvature: f64,
    /// A norm vanishes (is not differentiable) below this fraction of its data's scale.
    pub vanishing_norm: f64,
    /// The LU solve of a simplex basis is accepted to this fraction of its scale.
    pub basis_residual: f64,
    /// A Newton step's KKT solve is accepted to this fraction of its scale.
    pub newton_residual: f64,
    /// A row is independent of the basis rows when this fraction of its norm is left after
    /// Gram–Schmidt.
    pub independence: f64,
    /// Eigenvalues of GᵀG below this fraction of the largest span the null space of the
    /// strongly active gradients G.
    pub null_space: f64,
    /// The Hessian is positive definite on that null space when its least eigenvalue there
    /// exceeds this times 1 + max |H|.
    pub positive_curvature: f64,
    /// clarabel holds a row or norm row with equality within this fraction of its scale.
    pub clarabel_active: f64,
    /// clarabel's duals support a row above this fraction of the largest dual.
    pub dual_support: f64,
    /// A norm of a norm row that clarabel leaves below this fraction of the row's largest is
    /// at its apex.
    pub apex: f64,
    /// Equality rows are linearly dependent when a pivot of their QR is below this times n
    /// times the largest.
    pub dependent_pivot: f64,
}

impl Tolerances {
    pub const DEFAULT: Tolerances = Tolerances {
        feasibility: 1e-12,
        kkt_residual: 1e-12,
        dual_feasibility: 1e-9,
        strong_multiplier: 1e-9,
        apex_ball_relative: 1e-9,
        apex_ball_absolute: 1e-12,
        pivot: 1e-12,
        step_direction: 1e-14,
        curvature: 1e-14,
        vanishing_norm: 1e-14,
        basis_residual: 1e-10,
        newton_residual: 1e-9,
        independence: 1e-10,
        null_space: 1e-14,
        positive_curvature: 1e-9,
        clarabel_active: 1e-7,
        dual_support: 1e-7,
        apex: 1e-6,
        dependent_pivot: 1e-13,
    };
}

/// How a program is solved. The default makes every solution exact where it can (KKT
/// polishing) and re-solves each exchange round from the previous round's optimum (warm
/// starts); clarabel alone is a complete path too, its solutions then at its own accuracy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SolveOptions {
    /// Each exchange round is first re-solved by active-set steps from the previous round's
    /// exact optimum (simplex pivots for an LP, Newton steps otherwise), and by clarabel only
    /// where they do not end exact. Off: clarabel solves every round.
    pub warm_start: bool,
    /// clarabel's solutions are made exact on the active set its duals point at, where the
    /// KKT conditions can be verified. Off: clarabel's point stands, and with no exact
    /// optimum there is nothing to warm-start from either (clarabel alone).
    pub polish: bool,
}

impl SolveOptions {
    /// Warm starts and polishing on: the behaviour of [`crate::design::solve_at`].
    pub const DEFAULT: SolveOptions = SolveOptions {
        warm_start: true,
        polish: true,
    };
    /// Polished clarabel solutions, no warm starts.
    pub const NO_WARM_START: SolveOptions = SolveOptions {
        warm_start: false,
        polish: true,
    };
    /// clarabel alone: no polishing, no warm starts.
    pub const CLARABEL_ONLY: SolveOptions = SolveOptions {
        warm_start: false,
        polish: false,
    };
}

impl Default for SolveOptions {
    fn default() -> SolveOptions {
        SolveOptions::DEFAULT
    }
}

/// The tolerances in use.
const TOL: &Tolerances = &Tolerances::DEFAULT;

/// Active-set changes allowed when polishing a clarabel solution and when warm-starting.
const POLISH_CHANGES: usize = 20;
const WARM_CHANGES: usize = 40;
/// Simplex pivots allowed per reduced variable.
const PIVOTS_PER_VARIABLE: usize = 4;

/// What clarabel said.
#[derive(Debug, Clone)]
pub struct SolverReport {
    /// Clarabel's status, e.g. `Solved`.
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Objective value at the solution.
    pub objective: f64,
    /// Wall-clock solve time (s).
    pub solve_time_s: f64,
}

/// The verified active set of an exact solution and its multipliers: the warm start of the
/// next exchange round. Row indices are stable as blocks are appended.
#[derive(Debug, Clone)]
pub(crate) struct ActiveSet {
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
pub(crate) enum Solved {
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
    /// An empty program in `coefficients` variables.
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
    pub(crate) fn add_variable(&mut self) -> usize {
        self.variables += 1;
        self.q.push(0.0);
        self.variables - 1
    }

    /// Adds v·x_i x_j to ½xᵀPx (both triangles are kept symmetric).
    pub(crate) fn add_quadratic(&mut self, i: usize, j: usize, v: f64) {
        if i == j {
            self.p.push((i, i, v));
        } else {
            self.p.push((i, j, v));
            self.p.push((j, i, v));
        }
    }

    pub(crate) fn add_linear(&mut self, i: usize, v: f64) {
        self.q[i] += v;
    }

    /// Adds rows in one cone (nothing when `rows` is empty).
    pub fn add_block(&mut self, cone: Cone, rows: Vec<Row>) {
        if !rows.is_empty() {
            self.blocks.push((cone, rows));
        }
    }

    /// Σ_i ‖u_i‖₂ + g·x ≤ b (see [`NormRow`]).
    pub(crate) fn add_norm_row(&mut self, row: NormRow) {
        self.norm_rows.push(row);
    }

    /// Rows a·x ≤ b that are cutting planes: those with `initial` enter the first solve, the
    /// rest join once a solution violates them. The optimum of the relaxed program that meets
    /// every lazy row is the optimum of the whole program.
    pub(crate) fn add_lazy_rows(&mut self, rows: Vec<(Row, bool)>) {
        self.lazy.extend(rows);
    }

    /// The program with c = c_p + Z y substituted: dense rows in (y, auxiliaries).
    pub(crate) fn reduce(&self, cp: &DVector<f64>, z: &DMatrix<f64>) -> Reduced {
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
            if norm <= TOL.vanishing_norm * (1.0 + w.amax() + u.amax() * v.amax()) {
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
pub(crate) struct Reduced {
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
    pub(crate) fn push_block(&mut self, cone: Cone, rows: &[Row]) {
        let reduced = rows.iter().map(|r| self.reduce_row(r)).collect();
        self.push_reduced(cone, reduced);
    }

    /// Row scale used by the feasibility tests: 1 + |b| + max |a|.
    fn scale(r: &[f64], b: f64) -> f64 {
        1.0 + b.abs() + crate::numeric::max_abs(r.iter())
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
    pub(crate) fn add_violated_lazy(&mut self, x: &[f64], tol: f64) -> usize {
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

    /// Solves with clarabel; with `options.polish`, LP, QP and norm-row solutions are then
    /// made exact on their active set where the KKT conditions can be verified.
    pub fn solve(&self, options: &SolveOptions) -> Solved {
        let conic = match self.clarabel() {
            Ok(c) => c,
            Err(failed) => return failed.into(),
        };
        let mut report = conic.report.clone();
        let polished = if options.polish {
            self.polish(&conic)
        } else {
            None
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
                x: self.expand(&conic.y),
                report,
                active: None,
            },
        }
    }

    /// Warm start from the previous round's exact solution (rows appended since then join
    /// as they are violated): the exact optimum when the steps end primal and dual feasible,
    /// else None (solve with clarabel instead). `report` is carried over from the last
    /// clarabel solve with the objective of the new point.
    pub(crate) fn warm_solve(&self, warm: ActiveSet, report: &SolverReport) -> Option<Solved> {
        let active = if self.is_lp() {
            self.lp_basis(warm.rows, PIVOTS_PER_VARIABLE * self.n)?
        } else {
            self.newton(warm, WARM_CHANGES)?
        };
        let mut report = report.clone();
        report.objective = self.objective(&active.v);
        Some(Solved::Optimal {
            x: self.expand(&active.v),
            report,
            active: Some(active),
        })
    }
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
    if let Some(i) = (0..r).find(|&i| rr[(i, i)].abs() <= TOL.dependent_pivot * (n as f64) * rmax) {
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
