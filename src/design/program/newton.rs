//! The QP and norm-row warm start: Newton and Goldfarb–Idnani steps on the active set.

use super::kkt::{kkt_matrix, stack2, unique_optimum};
use super::{ActiveSet, Reduced, TOL};
use nalgebra::{DMatrix, DVector};

/// Newton steps allowed on one active set before it counts as the wrong one.
const NEWTON_STEPS: usize = 12;
/// Bisection steps that locate where a step crosses a norm row.
const BISECTIONS: usize = 60;

/// The KKT system of an active set at its point (constraints in the order λ rows, η norm
/// rows, apex components).
struct Linearised {
    /// Active linear rows, norm rows, and all constraint rows.
    kr: usize,
    kn: usize,
    kc: usize,
    /// Hessian of the Lagrangian, P + Σ η_j ∇²h_j.
    h: DMatrix<f64>,
    /// The active constraints' gradients (rows) and values.
    jac: DMatrix<f64>,
    cons: DVector<f64>,
    /// ∇f = P v + q.
    grad_f: DVector<f64>,
    /// The multipliers (λ, η, μ).
    mult: DVector<f64>,
    /// The scale of the stationarity residual.
    scale: f64,
    /// Whether the KKT system holds to `kkt_residual`.
    converged: bool,
}

/// What a change of the active set at a KKT point did.
enum Change {
    /// A constraint left or joined.
    Changed,
    /// None was needed: the point is the (unique) optimum.
    Optimal,
}

impl Reduced {
    /// Newton steps on the KKT system of the active set (a QP, or a program with norm rows):
    /// P v + q + Σ λ_i a_i + Σ η_j ∇h_j(v) + Σ U_jiᵀ μ_ji = 0 with the active linear rows and
    /// norm rows h_j held with equality and apex terms u_ji = 0, Hessian P + Σ η_j ∇²h_j. A
    /// step that would cross a row or norm row that holds is cut at it (ratio test) and that
    /// row joins; once Newton has converged the most negative multiplier leaves, or else the
    /// most violated row joins, at most `changes` times in all. Returned only when the KKT
    /// residual is at rounding level (`kkt_residual` of its scale), every row and norm row
    /// holds to `feasibility` of its scale, every inequality multiplier is
    /// ≥ −`dual_feasibility` and every apex multiplier is in its ball ‖μ_ji‖ ≤ η_j: then v
    /// is the exact optimum of the convex program.
    pub(super) fn newton(&self, mut act: ActiveSet, changes: usize) -> Option<ActiveSet> {
        self.hold_equalities(&mut act);
        let pfull = self.full_p();
        let mut changed = 0;
        // Newton steps since the active set last changed: Newton converges quadratically from
        // a good point, so a set that needs more than NEWTON_STEPS is the wrong one.
        let mut newton_steps = 0;
        loop {
            if self.active_count(&act) > self.n || changed > changes || newton_steps > NEWTON_STEPS
            {
                return None;
            }
            let lin = self.linearise(&act, &pfull)?;
            if lin.converged {
                changed += 1;
                newton_steps = 0;
                match self.change_active_set(&mut act, &lin)? {
                    Change::Changed => continue,
                    Change::Optimal => return Some(act),
                }
            }
            newton_steps += 1;
            if self.newton_step(&mut act, &lin)? {
                changed += 1;
                newton_steps = 0;
            }
        }
    }

    /// Step 1: every zero-cone row joins the active set (with multiplier 0) if not in it.
    fn hold_equalities(&self, act: &mut ActiveSet) {
        for i in (0..self.rows.len()).filter(|&i| self.is_zero(i)) {
            if !act.rows.contains(&i) {
                act.rows.push(i);
                act.lambda.push(0.0);
            }
        }
    }

    /// The full symmetric P from its upper triangle.
    fn full_p(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| {
            if i <= j {
                self.pu[(i, j)]
            } else {
                self.pu[(j, i)]
            }
        })
    }

    /// The number of active constraint rows: linear rows, norm rows and apex components.
    fn active_count(&self, act: &ActiveSet) -> usize {
        let ka: usize = act
            .apex
            .iter()
            .map(|&(j, i)| self.norm_rows[j].norms[i].0.nrows())
            .sum();
        act.rows.len() + act.norms.len() + ka
    }

    /// Step 2: the KKT system of the active set at its point, and whether it holds to
    /// rounding. None where an active norm vanishes (not differentiable there).
    fn linearise(&self, act: &ActiveSet, pfull: &DMatrix<f64>) -> Option<Linearised> {
        let n = self.n;
        let (rows, rhs) = (&self.rows, &self.rhs);
        let (kr, kn) = (act.rows.len(), act.norms.len());
        let kc = self.active_count(act);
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
        let grad_f = pfull * &act.v + &self.q;
        let mult = DVector::from_iterator(
            kc,
            act.lambda
                .iter()
                .chain(act.eta.iter())
                .copied()
                .chain(act.mu.iter().flat_map(|m| m.iter().copied())),
        );
        let stat = &grad_f + jac.transpose() * &mult;
        let scale =
            1.0 + self.q.amax() + pfull.amax() * act.v.amax() + jac.amax() * mult.amax().max(1.0);
        let converged = stat.amax() <= TOL.kkt_residual * scale
            && cons.amax() <= TOL.kkt_residual * (1.0 + jac.amax() * act.v.amax());
        Some(Linearised {
            kr,
            kn,
            kc,
            h,
            jac,
            cons,
            grad_f,
            mult,
            scale,
            converged,
        })
    }

    /// Step 3, at a KKT point of the active set: the most negative multiplier leaves, or else
    /// the most violated row or norm row joins, or else the point is optimal (kept only when
    /// unique). None where an apex multiplier has left its ball (a move off the apex is not
    /// handled: clarabel's point stands) or a step fails.
    fn change_active_set(&self, act: &mut ActiveSet, lin: &Linearised) -> Option<Change> {
        if self.drop_negative_multiplier(act, lin.kr) {
            return Some(Change::Changed);
        }
        if apex_multiplier_left_ball(act) {
            return None;
        }
        let Some((i, is_norm)) = self.most_violated(act) else {
            return self.unique_at(act, lin).then_some(Change::Optimal);
        };
        let (g, viol) = self.violated_gradient(act, i, is_norm)?;
        // The constraint that leaves, if any: at a vertex (n constraints) the new one replaces
        // the first whose multiplier the dual ratio test drives to zero (a dual simplex step);
        // elsewhere by a Goldfarb–Idnani step.
        let mult = if lin.kc == self.n {
            let c = self.vertex_leaving(act, lin, &g)?;
            self.remove_constraint(act, c, lin.kr);
            0.0
        } else {
            self.goldfarb_idnani(act, lin, &g, viol)?
        };
        add_constraint(act, i, is_norm, mult);
        Some(Change::Changed)
    }

    /// The inequality row or norm row with the most negative multiplier, below
    /// −`dual_feasibility`, leaves the active set; whether one did.
    fn drop_negative_multiplier(&self, act: &mut ActiveSet, kr: usize) -> bool {
        let worst_dual = act
            .rows
            .iter()
            .enumerate()
            .filter(|(_, i)| !self.is_zero(**i))
            .map(|(a, _)| (a, act.lambda[a], false))
            .chain(act.eta.iter().enumerate().map(|(b, &e)| (b, e, true)))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        match worst_dual {
            Some((a, l, is_norm)) if l < -TOL.dual_feasibility => {
                self.remove_constraint(act, if is_norm { kr + a } else { a }, kr);
                true
            }
            _ => false,
        }
    }

    /// Whether the optimum of the active set is unique (see [`unique_optimum`]): the
    /// gradients of the equalities, the apex terms and the strongly active constraints.
    fn unique_at(&self, act: &ActiveSet, lin: &Linearised) -> bool {
        let (kr, kn, jac) = (lin.kr, lin.kn, &lin.jac);
        let mut strong = Vec::new();
        for (a, &i) in act.rows.iter().enumerate() {
            if self.is_zero(i) || act.lambda[a] > TOL.strong_multiplier * lin.scale {
                strong.push(jac.row(a).transpose());
            }
        }
        for b in 0..kn {
            if act.eta[b] > TOL.strong_multiplier * lin.scale {
                strong.push(jac.row(kr + b).transpose());
            }
        }
        for a in kr + kn..lin.kc {
            strong.push(jac.row(a).transpose()); // apex equalities
        }
        unique_optimum(&lin.h, &strong)
    }

    /// The gradient of violated row or norm row i and its violation (its value above its
    /// bound). None where one of the norms vanishes.
    fn violated_gradient(
        &self,
        act: &ActiveSet,
        i: usize,
        is_norm: bool,
    ) -> Option<(DVector<f64>, f64)> {
        if is_norm {
            let (hv, g, _) = self.norm_rows[i].eval(&act.v, false, |_| false)?;
            Some((g, hv))
        } else {
            let (rows, rhs) = (&self.rows, &self.rhs);
            Some((
                DVector::from_column_slice(&rows[i]),
                -Self::slack(&rows[i], rhs[i], &act.v),
            ))
        }
    }

    /// The dual ratio test at a vertex for a new constraint with gradient g: the first
    /// inequality whose multiplier reaches zero as g enters. None where there is none.
    fn vertex_leaving(&self, act: &ActiveSet, lin: &Linearised, g: &DVector<f64>) -> Option<usize> {
        let u = lin.jac.transpose().lu().solve(g)?;
        (0..lin.kr + lin.kn)
            .filter(|&c| c >= lin.kr || !self.is_zero(act.rows[c]))
            .filter(|&c| u[c] > TOL.pivot * u.amax())
            .map(|c| (c, lin.mult[c].max(0.0) / u[c]))
            .min_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)))
            .map(|(c, _)| c)
    }

    /// A Goldfarb–Idnani step towards a violated constraint with gradient g and violation
    /// `viol`: with [H Jᵀ; J 0][z; ρ] = [g; 0], moving v − t z (t ≥ 0) keeps the active set,
    /// lowers the new constraint by t gᵀz and changes the multipliers by −tρ; the first
    /// multiplier that reaches zero before the new constraint holds leaves. Returns the new
    /// constraint's multiplier t (0 where there is no curvature along the step: Newton then
    /// finds the new point); None where the KKT solve fails.
    fn goldfarb_idnani(
        &self,
        act: &mut ActiveSet,
        lin: &Linearised,
        g: &DVector<f64>,
        viol: f64,
    ) -> Option<f64> {
        let (n, kr, kn, kc) = (self.n, lin.kr, lin.kn, lin.kc);
        let sol = kkt_matrix(&lin.h, &lin.jac)
            .lu()
            .solve(&stack2(g, &DVector::zeros(kc)))?;
        let z = sol.rows(0, n).into_owned();
        let rho = sol.rows(n, kc).into_owned();
        let gz = g.dot(&z);
        if gz.is_nan()
            || gz <= TOL.curvature * g.norm_squared()
            || sol.iter().any(|v| !v.is_finite())
        {
            return Some(0.0);
        }
        let full = viol / gz;
        let partial = (0..kr + kn)
            .filter(|&c| c >= kr || !self.is_zero(act.rows[c]))
            .filter(|&c| rho[c] > 0.0)
            .map(|c| (c, lin.mult[c].max(0.0) / rho[c]))
            .min_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
        let (t, leave) = match partial {
            Some((c, t2)) if t2 < full => (t2, Some(c)),
            _ => (full, None),
        };
        act.v -= &z * t;
        set_multipliers(act, |m, k| m - t * rho[k]);
        if let Some(c) = leave {
            self.remove_constraint(act, c, kr);
        }
        Some(t)
    }

    /// Step 4, away from a KKT point: a Newton step [H Jᵀ; J 0] [dv; μ⁺] = [−∇f; −c], cut
    /// at the first row or norm row it would cross, which then joins; whether one joined.
    /// None where the KKT solve fails or is inaccurate.
    fn newton_step(&self, act: &mut ActiveSet, lin: &Linearised) -> Option<bool> {
        let n = self.n;
        let kkt = kkt_matrix(&lin.h, &lin.jac);
        let r = stack2(&(-&lin.grad_f), &(-&lin.cons));
        let sol = kkt.clone().lu().solve(&r)?;
        if sol.iter().any(|v| !v.is_finite())
            || (&kkt * &sol - &r).amax()
                > TOL.newton_residual * (1.0 + r.amax() + kkt.amax() * sol.amax())
        {
            return None;
        }
        let dv = sol.rows(0, n).into_owned();
        // At a vertex (n constraints) the step is the new vertex, feasible or not: the dual
        // steps above restore feasibility.
        let (alpha, blocking) = if lin.kc < n {
            self.ratio_test(act, &dv)
        } else {
            (1.0, None)
        };
        act.v += &dv * alpha;
        set_multipliers(act, |_, k| sol[n + k]);
        match blocking {
            Some((i, is_norm)) if alpha < 1.0 => {
                add_constraint(act, i, is_norm, 0.0);
                Some(true)
            }
            _ => Some(false),
        }
    }

    /// The ratio test of a step dv: the largest α ≤ 1 for which v + α dv crosses no row or
    /// norm row outside the active set that holds now, and the one that blocks it (a norm
    /// row's crossing by bisection).
    fn ratio_test(&self, act: &ActiveSet, dv: &DVector<f64>) -> (f64, Option<(usize, bool)>) {
        let (rows, rhs) = (&self.rows, &self.rhs);
        let mut alpha = 1.0f64;
        let mut blocking: Option<(usize, bool)> = None;
        for i in (0..rows.len()).filter(|i| !act.rows.contains(i)) {
            let slack = Self::slack(&rows[i], rhs[i], &act.v);
            let ad: f64 = rows[i].iter().zip(dv.iter()).map(|(a, x)| a * x).sum();
            let sc = self.scales[i];
            if slack >= -TOL.feasibility * sc && ad > TOL.step_direction * sc {
                let ai = slack.max(0.0) / ad;
                if ai < alpha {
                    alpha = ai;
                    blocking = Some((i, false));
                }
            }
        }
        for j in (0..self.norm_rows.len()).filter(|j| !act.norms.contains(j)) {
            let nr = &self.norm_rows[j];
            if nr.value(&act.v) > TOL.feasibility * nr.scale {
                continue; // already violated: joins as a violation, not by the ratio test
            }
            if nr.value(&(&act.v + dv * alpha)) > 0.0 {
                // bisect the crossing in [0, alpha]
                let (mut lo, mut hi) = (0.0, alpha);
                for _ in 0..BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if nr.value(&(&act.v + dv * mid)) > 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                alpha = lo;
                blocking = Some((j, true));
            }
        }
        (alpha, blocking)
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
    /// `feasibility` of its scale.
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
            .filter(|&(_, s, _)| s < -TOL.feasibility)
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(i, _, is_norm)| (i, is_norm))
    }
}

/// Sets every multiplier of the active set, in the KKT order (λ, η, μ), from its old value
/// and its index in that order.
fn set_multipliers(act: &mut ActiveSet, f: impl Fn(f64, usize) -> f64) {
    let all = act
        .lambda
        .iter_mut()
        .chain(act.eta.iter_mut())
        .chain(act.mu.iter_mut().flat_map(|m| m.iter_mut()));
    for (k, m) in all.enumerate() {
        *m = f(*m, k);
    }
}

/// Whether an apex multiplier has left its ball ‖μ_ji‖ ≤ η_j (beyond `apex_ball_relative` and
/// `apex_ball_absolute`).
fn apex_multiplier_left_ball(act: &ActiveSet) -> bool {
    act.apex.iter().enumerate().any(|(a, &(j, _))| {
        let eta = act
            .norms
            .iter()
            .position(|&k| k == j)
            .map_or(0.0, |b| act.eta[b]);
        act.mu[a].norm() > eta * (1.0 + TOL.apex_ball_relative) + TOL.apex_ball_absolute
    })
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
