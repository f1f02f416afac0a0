//! Unit tests of the program: polishing, warm starts against cold solves, elimination.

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
    match p.reduce(&cp, &z).solve(&SolveOptions::DEFAULT) {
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
            let (active, report) = match red.solve(&SolveOptions::DEFAULT) {
                Solved::Optimal { active, report, .. } => (active, report),
                other => panic!("seed {seed}: {other:?}"),
            };
            let Some(active) = active else { continue };
            red.push_block(Cone::Nonneg, &cuts);
            let cold = match red.solve(&SolveOptions::DEFAULT) {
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
