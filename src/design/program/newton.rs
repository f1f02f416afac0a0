//! The QP and norm-row warm start: Newton and Goldfarb–Idnani steps on the active set.

use super::kkt::{kkt_matrix, stack2, unique_optimum};
use super::{ActiveSet, Reduced, TOL};
use nalgebra::{DMatrix, DVector};

/// Newton steps allowed on one active set before it counts as the wrong one.
const NEWTON_STEPS: usize = 12;
/// Bisection steps that locate where a step crosses a norm row.
const BISECTIONS: usize = 60;

impl Reduced {
    /// Newton steps on the KKT system of the active set (a QP, or a program with norm rows):
    /// P v + q + Σ λ_i a_i + Σ η_j ∇h_j(v) + Σ U_jiᵀ μ_ji = 0 with the active linear rows and
    /// norm rows h_j held with equality and apex terms u_ji = 0, Hessian P + Σ η_j ∇²h_j. A
    /// step that would cross a row or norm row that holds is cut at it (ratio test) and that
    /// row joins; once Newton has converged the most negative multiplier leaves, or else the
    /// most violated row joins, at most `changes` times in all. Returned only when the KKT
    /// residual is at rounding level (`kkt_residual` of its scale), every row and norm row
    /// holds to `feasibility` of its scale, every inequality multiplier is
    /// ≥ −`dual_feasibility` and every apex multiplier
    /// is in its ball ‖μ_ji‖ ≤ η_j: then v is the exact optimum of the convex program.
    pub(super) fn newton(&self, mut act: ActiveSet, changes: usize) -> Option<ActiveSet> {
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
        // a good point, so a set that needs more than NEWTON_STEPS is the wrong one.
        let mut newton_steps = 0;
        loop {
            let (kr, kn) = (act.rows.len(), act.norms.len());
            let ka: usize = act
                .apex
                .iter()
                .map(|&(j, i)| self.norm_rows[j].norms[i].0.nrows())
                .sum();
            let kc = kr + kn + ka;
            if kc > n || changed > changes || newton_steps > NEWTON_STEPS {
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
            let converged = stat.amax() <= TOL.kkt_residual * scale
                && cons.amax() <= TOL.kkt_residual * (1.0 + jac.amax() * act.v.amax());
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
                    && l < -TOL.dual_feasibility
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
                    if act.mu[a].norm()
                        > eta * (1.0 + TOL.apex_ball_relative) + TOL.apex_ball_absolute
                    {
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
                        if self.is_zero(i) || act.lambda[a] > TOL.strong_multiplier * scale {
                            strong.push(jac.row(a).transpose());
                        }
                    }
                    for b in 0..kn {
                        if act.eta[b] > TOL.strong_multiplier * scale {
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
                            .filter(|&c| u[c] > TOL.pivot * u.amax())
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
                        || gz <= TOL.curvature * g.norm_squared()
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
                || (&kkt * &sol - &r).amax()
                    > TOL.newton_residual * (1.0 + r.amax() + kkt.amax() * sol.amax())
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
                if slack >= -TOL.feasibility * sc && ad > TOL.step_direction * sc {
                    let ai = slack.max(0.0) / ad;
                    if ai < alpha {
                        alpha = ai;
                        blocking = Some((i, false));
                    }
                }
            }
            for j in (0..self.norm_rows.len()).filter(|j| free && !act.norms.contains(j)) {
                let nr = &self.norm_rows[j];
                if nr.value(&act.v) > TOL.feasibility * nr.scale {
                    continue; // already violated: joins as a violation, not by the ratio test
                }
                if nr.value(&(&act.v + &dv * alpha)) > 0.0 {
                    // bisect the crossing in [0, alpha]
                    let (mut lo, mut hi) = (0.0, alpha);
                    for _ in 0..BISECTIONS {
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
