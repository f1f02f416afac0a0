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
        coefficients: Vec<f64>,
        tau: f64,
        sign: f64,
    },
}

/// One smooth piece [t0, t1] of ü; piece boundaries are hard breakpoints for the integrator.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    pub t0: f64,
    pub t1: f64,
    pub shape: Shape,
}

impl Piece {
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
    pub pieces: Vec<Piece>,
}

impl Command {
    /// Manoeuvre time T.
    pub fn duration(&self) -> f64 {
        self.pieces.last().map_or(0.0, |p| p.t1)
    }

    pub fn acceleration(&self, t: f64) -> f64 {
        self.pieces
            .iter()
            .find(|p| t >= p.t0 && t < p.t1)
            .map_or(0.0, |p| p.acceleration(t))
    }

    /// Rest-to-rest PSC manoeuvre (Eq. 24): acceleration stage ü on [0, τ], cruise of
    /// t_c = s_c / v_f, deceleration stage −ü on [τ + t_c, 2τ + t_c].
    pub fn psc(coefficients: &[f64], tau: f64, cruise_time: f64) -> Command {
        let poly = |sign: f64| Shape::Polynomial {
            coefficients: coefficients.to_vec(),
            tau,
            sign,
        };
        let mut pieces = vec![Piece {
            t0: 0.0,
            t1: tau,
            shape: poly(1.0),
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
            shape: poly(-1.0),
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

    /// Position u(t) − u(0) at the sample times, by exact integration of each piece: the
    /// velocity at the piece's start times the elapsed time plus ∫ (t − s) ü(s) ds
    /// (Gauss–Legendre, exact for the polynomial pieces, as in [`Command::velocity_at`]).
    /// After the last piece the jib coasts at the final velocity (zero for rest-to-rest).
    pub fn position_at(&self, times: &[f64]) -> Vec<f64> {
        let (x, w) = basis::gauss_legendre01(24);
        // (∫_a^b ü, ∫_a^b (b − s) ü(s) ds) of one piece.
        let moments = |p: &Piece, a: f64, b: f64| -> (f64, f64) {
            x.iter().zip(&w).fold((0.0, 0.0), |(dv, du), (xi, wi)| {
                let s = a + xi * (b - a);
                let g = wi * (b - a) * p.acceleration(s);
                (dv + g, du + g * (b - s))
            })
        };
        times
            .iter()
            .map(|&t| {
                let (mut v, mut u) = (0.0, 0.0);
                for p in self.pieces.iter().filter(|p| p.t0 < t) {
                    let b = p.t1.min(t);
                    let (dv, du) = moments(p, p.t0, b);
                    u += v * (b - p.t0) + du;
                    v += dv;
                }
                let end = self.duration();
                if t > end {
                    u += v * (t - end);
                }
                u
            })
            .collect()
    }
}

/// Time-optimal rigid-body command (TORB): bang–coast–bang at a_max and v_f. When the distance
/// is too short to reach v_f it is bang–bang with peak velocity sqrt(d a_max).
pub fn torb_steps(limits: &Limits) -> Vec<(f64, f64)> {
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
        };
        let c = torb(&l);
        assert!((c.duration() - (2.0 + 1.0 / 3.0)).abs() < 1e-12);
        let v = c.velocity_at(&[c.duration(), 1.0]);
        assert!(v[0].abs() < 1e-12 && (v[1] - 0.3).abs() < 1e-12);
        // Bang–coast–bang: 0.05 m at the end of the bang (t = 1/3 s), the distance at T.
        let u = c.position_at(&[0.0, 1.0 / 3.0, c.duration(), c.duration() + 1.0]);
        assert!(u[0].abs() < 1e-15 && (u[1] - 0.05).abs() < 1e-12);
        assert!((u[2] - 0.6).abs() < 1e-12 && (u[3] - 0.6).abs() < 1e-12);
    }
}
pub mod shapers;
