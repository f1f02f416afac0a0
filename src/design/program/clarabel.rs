//! The clarabel interface: the reduced program as cones (norm rows as second-order cones
//! with epigraph variables) and one interior-point solve.

use super::{Cone, Reduced, Solved, SolverReport};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use nalgebra::DVector;

/// clarabel's iteration limit.
const CLARABEL_MAX_ITER: u32 = 300;

/// clarabel's solution (status Solved or AlmostSolved).
pub(super) struct Conic {
    /// The point in the reduced variables.
    pub(super) y: DVector<f64>,
    /// The duals of the rows as clarabel numbers them: the program's rows first, then per
    /// norm row its cones and its sum row.
    pub(super) z: Vec<f64>,
    /// Where each norm row's sum row is among clarabel's rows.
    pub(super) sum_rows: Vec<usize>,
    pub(super) report: SolverReport,
}

/// Why clarabel gave no solution: the two failure cases of [`Solved`].
pub(super) enum Failure {
    Infeasible { report: SolverReport },
    Trouble { report: SolverReport },
}

impl From<Failure> for Solved {
    fn from(f: Failure) -> Solved {
        match f {
            Failure::Infeasible { report } => Solved::Infeasible { report },
            Failure::Trouble { report } => Solved::Trouble { report },
        }
    }
}

impl Reduced {
    /// Solves with clarabel alone: its solution, or why there is none.
    pub(super) fn clarabel(&self) -> Result<Conic, Failure> {
        let n = self.n;
        // Epigraph variables t_ij ≥ ‖u_ij‖ of the norm rows follow the reduced variables.
        let nt: usize = self.norm_rows.iter().map(|r| r.norms.len()).sum();
        let nall = n + nt;
        // A and P as sparse entries: the rows are dense only in the n reduced variables and
        // each norm has its own epigraph column, so nothing of size rows × (n + nt) is formed
        // (a 41 × 41 minimax band has 10⁴ epigraph columns and 3·10⁴ cone rows).
        let mut a = Triplets::default();
        for r in &self.rows {
            a.push_row(r.iter().copied(), &[]);
        }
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
            let first = tv;
            for (u, w) in &nr.norms {
                a.push_row([], &[(tv, -1.0)]);
                rhs.push(0.0);
                for i in 0..u.nrows() {
                    // s_i = w_i − U_i v
                    a.push_row(u.row(i).iter().copied(), &[]);
                    rhs.push(w[i]);
                }
                cones.push(SecondOrderConeT(1 + u.nrows()));
                tv += 1;
            }
            sum_rows.push(a.rows);
            let epigraphs: Vec<(usize, f64)> = (first..tv).map(|t| (t, 1.0)).collect();
            a.push_row(nr.g.iter().copied(), &epigraphs);
            rhs.push(nr.b);
            cones.push(NonnegativeConeT(1));
        }
        let a_rows = a.rows;
        let a = a.csc(a_rows, nall);
        let mut p = Triplets::default();
        for i in 0..n {
            p.push_row(self.pu.row(i).iter().copied(), &[]);
        }
        let p = p.csc(nall, nall);
        let mut q = self.q.as_slice().to_vec();
        q.resize(nall, 0.0);
        // Without iterative refinement first (a third faster on these small dense KKT
        // systems); anything short of Solved or PrimalInfeasible is solved again with
        // clarabel's defaults.
        let attempt = |refine: bool| {
            let settings = DefaultSettingsBuilder::default()
                .verbose(false)
                .max_iter(CLARABEL_MAX_ITER)
                .iterative_refinement_enable(refine)
                .build()
                .expect("static clarabel settings are valid");
            let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings)?;
            // Stops between interior-point iterations when the run is cancelled.
            solver.set_termination_callback(|_: &_| crate::interrupt::requested());
            solver.solve();
            crate::interrupt::check();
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
                return Err(Failure::Trouble {
                    report: SolverReport {
                        status: format!("setup error: {e}"),
                        iterations: 0,
                        objective: f64::NAN,
                        solve_time_s: 0.0,
                    },
                });
            }
        };
        let sol = &solver.solution;
        let report = SolverReport {
            status: format!("{:?}", sol.status),
            iterations: sol.iterations,
            objective: sol.obj_val,
            solve_time_s: sol.solve_time,
        };
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Conic {
                y: DVector::from_column_slice(&sol.x[..n]),
                z: sol.z.clone(),
                sum_rows,
                report,
            }),
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Err(Failure::Infeasible { report })
            }
            _ => Err(Failure::Trouble { report }),
        }
    }
}

/// A sparse matrix assembled row by row as (row, column, value) entries.
#[derive(Default)]
struct Triplets {
    rows: usize,
    entries: Vec<(usize, usize, f64)>,
}

impl Triplets {
    /// Appends a row: the nonzeros of `dense` (columns 0, 1, …) and the nonzero `extra`
    /// entries (columns beyond those of `dense`).
    fn push_row(&mut self, dense: impl IntoIterator<Item = f64>, extra: &[(usize, f64)]) {
        let i = self.rows;
        let nonzero = dense.into_iter().enumerate().filter(|&(_, v)| v != 0.0);
        self.entries.extend(nonzero.map(|(j, v)| (i, j, v)));
        self.entries.extend(extra.iter().map(|&(j, v)| (i, j, v)));
        self.rows += 1;
    }

    /// The m × n CSC matrix (m ≥ the rows pushed), entries column by column and row by row
    /// within a column: the order a scan of the dense matrix gives.
    fn csc(mut self, m: usize, n: usize) -> CscMatrix<f64> {
        self.entries.sort_unstable_by_key(|&(i, j, _)| (j, i));
        let mut colptr = vec![0usize; n + 1];
        for &(_, j, _) in &self.entries {
            colptr[j + 1] += 1;
        }
        for j in 0..n {
            colptr[j + 1] += colptr[j];
        }
        let rowval = self.entries.iter().map(|e| e.0).collect();
        let nzval = self.entries.iter().map(|e| e.2).collect();
        CscMatrix::new(m, n, colptr, rowval, nzval)
    }
}
