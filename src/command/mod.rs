//! Commands: the polynomial basis, the PSC profile and rest-to-rest manoeuvre, and baselines
//! (the time-optimal rigid-body bang–coast–bang command and classical input shapers).

pub mod basis;

use crate::problem::Limits;

/// How ü behaves on one piece of a command.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// ü = value.
    Constant(f64),
    /// ü(t) = sign · Σ c_j P̃_j((t − t0)/τ).
    Polynomial {
        /// Legendre coefficients of ü on the stage (m/s²).
        coefficients: Vec<f64>,
        /// Stage length τ (s): s = (t − t0)/τ.
        tau: f64,
        /// +1 for the acceleration stage, −1 for the deceleration stage.
        sign: f64,
    },
}

/// One smooth piece [t0, t1] of ü; piece boundaries are hard breakpoints for the integrator.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Start (s).
    pub t0: f64,
    /// End (s).
    pub t1: f64,
    /// ü on the piece.
    pub shape: Shape,
}

impl Piece {
    /// ü(t) on this piece (t in [t0, t1]).
    pub fn acceleration(&self, t: f64) -> f64 {
        match &self.shape {
            Shape::Constant(v) => *v,
            Shape::Polynomial {
                coefficients,
                tau,
                sign,
            } => sign * basis::eval(coefficients, (t - self.t0) / tau),
        }
    }
}

/// A jib acceleration command ü(t) on [0, T], contiguous pieces, at rest before and after.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// The pieces in time order, from t = 0 to T.
    pub pieces: Vec<Piece>,
}

impl Command {
    /// Manoeuvre time T.
    pub fn duration(&self) -> f64 {
        self.pieces.last().map_or(0.0, |p| p.t1)
    }

    /// ü(t): the piece that holds t, zero before 0 and from T on.
    pub fn acceleration(&self, t: f64) -> f64 {
        self.pieces
            .iter()
            .find(|p| t >= p.t0 && t < p.t1)
            .map_or(0.0, |p| p.acceleration(t))
    }

    /// Rest-to-rest PSC manoeuvre: acceleration stage ü on [0, τ], cruise of t_c, deceleration
    /// stage −ü on [τ + t_c, 2τ + t_c]. The two stages cover v_f τ together (s_a and
    /// v_f τ − s_a), so a move of d has t_c = d/v_f − τ and T = τ + d/v_f for any ü.
    ///
    /// ```
    /// use psc::internals::command::Command;
    /// // A constant stage ü = v/τ (the Legendre P̃₀ alone): τ = 0.5 s, v = 0.3 m/s, cruise 1.5 s.
    /// let cmd = Command::psc(&[0.6], 0.5, 1.5);
    /// assert_eq!(cmd.duration(), 2.5);
    /// assert_eq!((cmd.acceleration(0.2), cmd.acceleration(1.0), cmd.acceleration(2.2)), (0.6, 0.0, -0.6));
    /// let v = cmd.velocity_at(&[0.5, 2.5]);
    /// assert!((v[0] - 0.3).abs() < 1e-15 && v[1].abs() < 1e-15);
    /// // distance: 2 · v τ/2 + v · 1.5 = 0.6 m
    /// assert!((cmd.position_at(&[2.5])[0] - 0.6).abs() < 1e-15);
    /// ```
    pub fn psc(coefficients: &[f64], tau: f64, cruise_time: f64) -> Command {
        Command::stages(coefficients, coefficients, tau, cruise_time)
    }

    /// A rest-to-rest manoeuvre whose stages have their own coefficients: ü_a on [0, τ], the
    /// cruise of t_c, and −ü_d on [τ + t_c, 2τ + t_c] (a hoist-aware design; it moves d where
    /// the first moments of ü_a and ü_d agree, the design's distance row). [`Command::psc`]
    /// is ü_a = ü_d.
    pub fn stages(accel: &[f64], decel: &[f64], tau: f64, cruise_time: f64) -> Command {
        let poly = |coefficients: &[f64], sign: f64| Shape::Polynomial {
            coefficients: coefficients.to_vec(),
            tau,
            sign,
        };
        let mut pieces = vec![Piece {
            t0: 0.0,
            t1: tau,
            shape: poly(accel, 1.0),
        }];
        if cruise_time > 0.0 {
            pieces.push(Piece {
                t0: tau,
                t1: tau + cruise_time,
                shape: Shape::Constant(0.0),
            });
        }
        pieces.push(Piece {
            t0: tau + cruise_time,
            t1: 2.0 * tau + cruise_time,
            shape: poly(decel, -1.0),
        });
        Command { pieces }
    }

    /// Piecewise-constant command from steps (time, jump in ü): e.g. bang–coast–bang, or its
    /// convolution with an impulse shaper. Equal times are merged, zero-length pieces dropped.
    pub fn from_steps(steps: &[(f64, f64)]) -> Command {
        let mut s = steps.to_vec();
        s.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut pieces = Vec::new();
        let mut level = 0.0;
        let mut t_prev = 0.0;
        for (t, jump) in s {
            if t > t_prev + 1e-12 {
                pieces.push(Piece {
                    t0: t_prev,
                    t1: t,
                    shape: Shape::Constant(level),
                });
                t_prev = t;
            }
            level += jump;
        }
        Command { pieces }
    }

    /// The command followed by rest (ü = 0) up to `horizon` (unchanged when it ends later), so
    /// that a simulation shows the free response after T.
    pub fn followed_by_rest(&self, horizon: f64) -> Command {
        let mut c = self.clone();
        let t_end = c.duration();
        if horizon > t_end {
            c.pieces.push(Piece {
                t0: t_end,
                t1: horizon,
                shape: Shape::Constant(0.0),
            });
        }
        c
    }

    /// Largest |ü| over the command.
    pub fn max_abs_acceleration(&self) -> f64 {
        self.pieces
            .iter()
            .map(|p| match &p.shape {
                Shape::Constant(v) => v.abs(),
                Shape::Polynomial { coefficients, .. } => basis::max_abs(coefficients).0,
            })
            .fold(0.0, f64::max)
    }

    /// Velocity u̇(t) at the sample times, by exact integration of each piece (Gauss–Legendre,
    /// exact for the polynomial pieces).
    pub fn velocity_at(&self, times: &[f64]) -> Vec<f64> {
        let (x, w) = basis::gauss_legendre01(24);
        let integral = |p: &Piece, a: f64, b: f64| -> f64 {
            x.iter()
                .zip(&w)
                .map(|(xi, wi)| wi * (b - a) * p.acceleration(a + xi * (b - a)))
                .sum()
        };
        times
            .iter()
            .map(|&t| {
                self.pieces
                    .iter()
                    .filter(|p| p.t0 < t)
                    .map(|p| integral(p, p.t0, p.t1.min(t)))
                    .sum()
            })
            .collect()
    }

    /// The end state (u(T), u̇(T)) from rest at u = 0, by Gauss–Legendre quadrature of ü over
    /// each piece: u(T) = ∫₀^T (T − t) ü(t) dt and u̇(T) = ∫₀^T ü dt, with ⌈m/2⌉ + 1 nodes
    /// on a piece of degree m (exact for the degree-(m + 1) integrand). A route independent of
    /// [`Command::kinematics_at`] (the Legendre antiderivatives) and of the cruise formula: the
    /// check that a command moves exactly d and ends at rest.
    ///
    /// ```
    /// use psc::internals::command::Command;
    /// // ü = 0.6 on [0, 0.5] s, cruise 1.5 s, −0.6 on [2, 2.5] s: d = 0.3 · (0.5 + 1.5) = 0.6 m.
    /// let (u, v) = Command::psc(&[0.6], 0.5, 1.5).end_state();
    /// assert!((u - 0.6).abs() < 1e-15 && v.abs() < 1e-15);
    /// ```
    pub fn end_state(&self) -> (f64, f64) {
        let t_end = self.duration();
        let (mut u, mut v) = (0.0, 0.0);
        for p in &self.pieces {
            let degree = match &p.shape {
                Shape::Constant(_) => 0,
                Shape::Polynomial { coefficients, .. } => coefficients.len().saturating_sub(1),
            };
            let (x, w) = basis::gauss_legendre01(degree.div_ceil(2) + 1);
            let h = p.t1 - p.t0;
            for (xi, wi) in x.iter().zip(&w) {
                let t = p.t0 + xi * h;
                let a = wi * h * p.acceleration(t);
                u += (t_end - t) * a;
                v += a;
            }
        }
        (u, v)
    }

    /// Position u(t) at the sample times (from u(0) = 0), exact: `Command::kinematics_at`.
    /// After the last piece the jib stays where the command leaves it (at rest).
    pub fn position_at(&self, times: &[f64]) -> Vec<f64> {
        self.kinematics_at(times)
            .iter()
            .map(|k| k.position)
            .collect()
    }
}

/// The jib's state at one time: position u (m), velocity u̇ (m/s), acceleration ü (m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Kinematics {
    pub position: f64,
    pub velocity: f64,
    pub acceleration: f64,
}

impl Command {
    /// u, u̇ and ü at ascending sample times, from rest at u = 0: each piece integrated
    /// exactly (constant pieces in closed form, polynomial pieces through the Legendre
    /// antiderivatives of [`basis::integral_coefficients`]), no quadrature. At and after T the
    /// command is at rest where its pieces leave it (ü = 0).
    pub(crate) fn kinematics_at(&self, times: &[f64]) -> Vec<Kinematics> {
        let integrals: Vec<PieceIntegral> = self.pieces.iter().map(PieceIntegral::new).collect();
        // (u, u̇) at the start of every piece, and the state at the end.
        let mut starts = Vec::with_capacity(self.pieces.len());
        let (mut u, mut v) = (0.0, 0.0);
        let mut t_prev = 0.0;
        for (p, q) in self.pieces.iter().zip(&integrals) {
            // a gap before the piece is rest at constant velocity (ü = 0)
            u += v * (p.t0 - t_prev);
            starts.push((u, v));
            let (du, dv) = q.increments(p.t1);
            u += v * (p.t1 - p.t0) + du;
            v += dv;
            t_prev = p.t1;
        }
        times
            .iter()
            .map(|&t| match self.pieces.iter().position(|p| t < p.t1) {
                Some(k) => {
                    let p = &self.pieces[k];
                    let (u0, v0) = starts[k];
                    if t >= p.t0 {
                        let (du, dv) = integrals[k].increments(t);
                        Kinematics {
                            position: u0 + v0 * (t - p.t0) + du,
                            velocity: v0 + dv,
                            acceleration: p.acceleration(t),
                        }
                    } else {
                        // before the piece: coasting at the state it starts from
                        Kinematics {
                            position: u0 - v0 * (p.t0 - t),
                            velocity: v0,
                            acceleration: 0.0,
                        }
                    }
                }
                None => Kinematics {
                    position: u + v * (t - t_prev).max(0.0),
                    velocity: v,
                    acceleration: 0.0,
                },
            })
            .collect()
    }
}

/// One piece's exact integrals: ü's Legendre antiderivatives once and twice (polynomial
/// pieces) or the constant.
struct PieceIntegral {
    t0: f64,
    t1: f64,
    shape: IntegralShape,
}

enum IntegralShape {
    Constant(f64),
    Polynomial {
        velocity: Vec<f64>,
        position: Vec<f64>,
        /// Both antiderivatives at s = 0 (zero but for rounding), subtracted so that each
        /// piece starts exactly where the previous one ended.
        at_zero: (f64, f64),
        tau: f64,
        sign: f64,
    },
}

impl PieceIntegral {
    fn new(p: &Piece) -> PieceIntegral {
        let shape = match &p.shape {
            Shape::Constant(a) => IntegralShape::Constant(*a),
            Shape::Polynomial {
                coefficients,
                tau,
                sign,
            } => {
                let velocity = basis::integral_coefficients(coefficients);
                let position = basis::integral_coefficients(&velocity);
                let at_zero = (basis::eval(&position, 0.0), basis::eval(&velocity, 0.0));
                IntegralShape::Polynomial {
                    velocity,
                    position,
                    at_zero,
                    tau: *tau,
                    sign: *sign,
                }
            }
        };
        PieceIntegral {
            t0: p.t0,
            t1: p.t1,
            shape,
        }
    }

    /// (∫∫ü, ∫ü) from the piece's start t0 to t: the position change beyond u̇(t0)(t − t0),
    /// and the velocity change.
    fn increments(&self, t: f64) -> (f64, f64) {
        let h = t - self.t0;
        match &self.shape {
            IntegralShape::Constant(a) => (0.5 * a * h * h, a * h),
            IntegralShape::Polynomial {
                velocity,
                position,
                at_zero,
                tau,
                sign,
            } => {
                // A stage ends at s = 1 exactly: (t1 − t0)/τ can be 1 ± 1 ulp once t0 = τ + t_c
                // is rounded, and the deceleration stage must undo the acceleration's ∫ü exactly.
                let s = if t >= self.t1 { 1.0 } else { h / tau };
                (
                    sign * tau * tau * (basis::eval(position, s) - at_zero.0),
                    sign * tau * (basis::eval(velocity, s) - at_zero.1),
                )
            }
        }
    }
}

/// Time-optimal rigid-body command (TORB): bang–coast–bang at a_max and v_f. When the distance
/// is too short to reach v_f it is bang–bang with peak velocity sqrt(d a_max).
pub(crate) fn torb_steps(limits: &Limits) -> Vec<(f64, f64)> {
    let a = limits.max_acceleration;
    let v = limits.max_velocity;
    let d = limits.distance;
    let (t1, tc) = if d >= v * v / a {
        (v / a, d / v - v / a)
    } else {
        ((d / a).sqrt(), 0.0)
    };
    vec![(0.0, a), (t1, -a), (t1 + tc, -a), (2.0 * t1 + tc, a)]
}

/// TORB, the time-optimal rigid-body (bang–coast–bang) command of the limits.
pub fn torb(limits: &Limits) -> Command {
    Command::from_steps(&torb_steps(limits))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torb_paper_time() {
        let l = Limits {
            distance: 0.6,
            max_velocity: 0.3,
            max_acceleration: 0.9,
            max_jerk: None,
        };
        let c = torb(&l);
        assert!((c.duration() - (2.0 + 1.0 / 3.0)).abs() < 1e-12);
        let v = c.velocity_at(&[c.duration(), 1.0]);
        assert!(v[0].abs() < 1e-12 && (v[1] - 0.3).abs() < 1e-12);
        let k = c.kinematics_at(&[0.0, 1.0, c.duration(), c.duration() + 1.0]);
        assert!((k[1].velocity - 0.3).abs() < 1e-15 && k[1].acceleration == 0.0);
        assert!((k[2].position - 0.6).abs() < 1e-15 && k[2].velocity.abs() < 1e-15);
        assert!((k[3].position - k[2].position).abs() < 1e-15 && k[3].acceleration == 0.0);
        // Bang–coast–bang: 0.05 m at the end of the bang (t = 1/3 s), the distance at T.
        let u = c.position_at(&[0.0, 1.0 / 3.0, c.duration(), c.duration() + 1.0]);
        assert!(u[0].abs() < 1e-15 && (u[1] - 0.05).abs() < 1e-12);
        assert!((u[2] - 0.6).abs() < 1e-12 && (u[3] - 0.6).abs() < 1e-12);
    }

    #[test]
    fn kinematics_integrate_polynomial_pieces_exactly() {
        // ü = P̃_0 … P̃_6 mix on τ = 1.3 with a cruise: compare with dense Gauss quadrature of
        // the velocity (velocity_at) and with the closed-form s_a = τ²(c_0/2 − c_1/6).
        let c = [0.4, -0.1, 0.3, 0.05, -0.2, 0.07, 0.01];
        let (tau, tc) = (1.3, 0.5);
        let cmd = Command::psc(&c, tau, tc);
        let times: Vec<f64> = (0..=40).map(|k| k as f64 * cmd.duration() / 40.0).collect();
        let k = cmd.kinematics_at(&times);
        let v = cmd.velocity_at(&times);
        for (a, b) in k.iter().zip(&v) {
            assert!((a.velocity - b).abs() < 1e-14, "{} vs {b}", a.velocity);
        }
        let s_a = tau * tau * (c[0] / 2.0 - c[1] / 6.0);
        let at = cmd.kinematics_at(&[tau, cmd.duration()]);
        assert!((at[0].position - s_a).abs() < 1e-15);
        assert!((at[0].velocity - tau * c[0]).abs() < 1e-15);
        // the deceleration stage −ü covers v τ − s_a: d = v (τ + t_c) with v = τ c_0
        let d = tau * c[0] * (tau + tc);
        assert!((at[1].position - d).abs() < 1e-14 && at[1].velocity.abs() < 1e-15);
        // position against Simpson quadrature of the exact velocity on the first stage
        let n = 2000;
        let h = tau / n as f64;
        let ts: Vec<f64> = (0..=n).map(|i| i as f64 * h).collect();
        let vs = cmd.velocity_at(&ts);
        let simpson: f64 = (0..n / 2)
            .map(|i| h / 3.0 * (vs[2 * i] + 4.0 * vs[2 * i + 1] + vs[2 * i + 2]))
            .sum();
        assert!((simpson - at[0].position).abs() < 1e-12);
    }

    #[test]
    fn end_state_by_quadrature_is_exact_for_asymmetric_stages() {
        // Degree 0..=30 stages, odd coefficients included (s_a ≠ v τ/2): u(T) = v (τ + t_c)
        // with v = τ c_0, whatever the shape, and u̇(T) = 0; the fewest nodes still exact.
        for m in 0..=30usize {
            let c: Vec<f64> = (0..=m)
                .map(|j| 0.3 / (1.0 + j as f64) * (-0.7f64).powi(j as i32))
                .collect();
            let (tau, tc) = (1.1, 0.35);
            let (u, v) = Command::psc(&c, tau, tc).end_state();
            let d = tau * c[0] * (tau + tc);
            assert!((u - d).abs() < 1e-14, "m = {m}: {u} vs {d}");
            assert!(v.abs() < 1e-15, "m = {m}: {v}");
        }
    }
}
pub mod shapers;
