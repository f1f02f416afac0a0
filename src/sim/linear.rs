//! The exact end state of the linear model (no ODE solve).

use super::SimError;
use crate::command::Command;
use crate::plant::StateSpace;

/// The exact end state of the linear model ẋ = A x + b ü (Eq. 19) from rest, piece by piece:
/// x ← e^{Ah} x + (response of the piece from rest). A constant piece's response is
/// ∫₀^h e^{As} ds b ü (one exponential of the augmented matrix [[A, b], [0, 0]] h); a
/// polynomial stage's is sign · R c with the residual rows R of `design::rows` (closed form on
/// undamped plants, converged quadrature otherwise). No ODE solve, no step control.
pub(crate) fn linear_final(ss: &StateSpace, cmd: &Command) -> Result<Vec<f64>, SimError> {
    use crate::command::Shape;
    use crate::design::rows;
    use nalgebra::{DMatrix, DVector};
    let ns = ss.b.len();
    // (h, e^{Ah}, ∫₀^h e^{As} ds b): TORB and shaped commands repeat their piece lengths.
    let mut propagators: Vec<(f64, DMatrix<f64>, DVector<f64>)> = Vec::new();
    let mut propagator = |h: f64| -> (DMatrix<f64>, DVector<f64>) {
        if let Some((_, e, g)) = propagators.iter().find(|(k, _, _)| *k == h) {
            return (e.clone(), g.clone());
        }
        let mut aug = DMatrix::zeros(ns + 1, ns + 1);
        aug.view_mut((0, 0), (ns, ns)).copy_from(&(&ss.a * h));
        aug.view_mut((0, ns), (ns, 1)).copy_from(&(&ss.b * h));
        let full = aug.exp();
        let e = full.view((0, 0), (ns, ns)).into_owned();
        let g = full.view((0, ns), (ns, 1)).column(0).into_owned();
        propagators.push((h, e.clone(), g.clone()));
        (e, g)
    };
    // (τ, h, coefficients, R c): the deceleration stage repeats the acceleration stage.
    let mut stages: Vec<(f64, f64, &[f64], DVector<f64>)> = Vec::new();
    let mut x = DVector::zeros(ns);
    let mut t = 0.0f64;
    for p in &cmd.pieces {
        if p.t0 > t {
            x = propagator(p.t0 - t).0 * &x;
        }
        let h = p.t1 - p.t0.max(t);
        if h > 0.0 {
            let (e, g) = propagator(h);
            x = match &p.shape {
                Shape::Constant(v) => e * &x + g * *v,
                Shape::Polynomial {
                    coefficients,
                    tau,
                    sign,
                } => {
                    let known = stages.iter().find(|(k, l, c, _)| {
                        *k == *tau && *l == h && *c == coefficients.as_slice()
                    });
                    let rc = match known {
                        Some((_, _, _, rc)) => rc.clone(),
                        None => {
                            let m = coefficients.len() - 1;
                            let r = if h == *tau {
                                rows::residual_rows(ss, *tau, m)
                            } else {
                                rows::response_rows(ss, *tau, h, m)
                            };
                            let rc = r * DVector::from_column_slice(coefficients);
                            stages.push((*tau, h, coefficients, rc.clone()));
                            rc
                        }
                    };
                    e * &x + rc * *sign
                }
            };
        }
        t = t.max(p.t1);
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(SimError::NonFinite { t });
    }
    Ok(x.iter().copied().collect())
}
