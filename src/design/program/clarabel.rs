//! The clarabel interface: the reduced program as cones (norm rows as second-order cones
//! with epigraph variables) and one interior-point solve.

use super::{Cone, Reduced, Solved, SolverReport};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use nalgebra::{DMatrix, DVector};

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
                .max_iter(CLARABEL_MAX_ITER)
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
