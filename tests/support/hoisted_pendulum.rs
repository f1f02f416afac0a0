//! A hoisting pendulum written out for the tests, independent of psc's profile and rows:
//! l θ̈ + 2 l̇ θ̇ + 2ζ√(g/l) l θ̇ + g sin θ = ü cos θ (or its linearisation) with l(t) the
//! quintic or the linear ramp, and a classical RK4 of it (shared by `hoist_flight.rs` and
//! `hoist_design.rs`).
#![allow(dead_code)] // each test file uses part of it

use psc::internals::command::{Command, Piece};
use psc::internals::plant::hoist::{Hoist, HoistShape};
use psc::internals::plant::{PendulumPlant, Plant};

/// g (m/s²).
pub const G: f64 = 9.81;

/// l, l̇ of a hoist from l0 to l1 over [ts, ts + d] (s), outside it constant; `inside`: the
/// RK4 span holding t lies in the window (l̇ at the span's ends is the limit from its side).
pub fn length(l0: f64, l1: f64, ts: f64, d: f64, smooth: bool, t: f64, inside: bool) -> (f64, f64) {
    let s = ((t - ts) / d).clamp(0.0, 1.0);
    let (f, df) = if smooth {
        (
            10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
            30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4),
        )
    } else {
        (s, 1.0)
    };
    let dl = if inside { (l1 - l0) * df / d } else { 0.0 };
    (l0 + (l1 - l0) * f, dl)
}

/// The hoist to `to` over [start, start + duration] (fractions of T), smooth or linear.
pub fn hoist(to: f64, start: f64, duration: f64, smooth: bool) -> Hoist {
    let shape = if smooth {
        HoistShape::Smooth
    } else {
        HoistShape::Linear
    };
    Hoist {
        to,
        start,
        duration,
        shape,
    }
}

/// A pendulum hoisted from l0 to l1 over [start, start + duration] (fractions of T).
#[derive(Clone, Copy)]
pub struct Case {
    pub l0: f64,
    pub l1: f64,
    pub zeta: f64,
    pub start: f64,
    pub duration: f64,
    pub smooth: bool,
}

impl Case {
    /// 0.3 m → 0.6 m, smooth, over the whole manoeuvre, undamped.
    pub fn lowering() -> Case {
        Case {
            l0: 0.3,
            l1: 0.6,
            zeta: 0.0,
            start: 0.0,
            duration: 1.0,
            smooth: true,
        }
    }

    pub fn plant(&self) -> Plant {
        let hoist = hoist(self.l1, self.start, self.duration, self.smooth);
        PendulumPlant::new(self.l0, G, self.zeta)
            .with_hoist(Some(hoist))
            .into()
    }

    /// θ̈ of the nonlinear (or linear) model at t.
    pub fn accel(
        &self,
        period: f64,
        nonlinear: bool,
        t: f64,
        mid: f64,
        x: [f64; 2],
        u: f64,
    ) -> f64 {
        let (ts, d) = (self.start * period, self.duration * period);
        let inside = mid > ts && mid < ts + d;
        let (l, dl) = length(self.l0, self.l1, ts, d, self.smooth, t, inside);
        let c = 2.0 * self.zeta * (G / l).sqrt();
        let (s, co) = if nonlinear {
            (x[0].sin(), x[0].cos())
        } else {
            (x[0], 1.0)
        };
        (u * co - G * s - 2.0 * dl * x[1] - l * c * x[1]) / l
    }

    /// RK4 from rest through the command, its spans cut at the pieces and the hoist's ends,
    /// steps of at most 2e-4 s.
    pub fn rk4(&self, cmd: &Command, nonlinear: bool) -> [f64; 2] {
        self.rk4_with(cmd, nonlinear, 2e-4)
    }

    /// [`Case::rk4`] with steps of at most `step` s.
    pub fn rk4_with(&self, cmd: &Command, nonlinear: bool, step: f64) -> [f64; 2] {
        let period = cmd.duration();
        let mut cuts = vec![0.0, period];
        for p in &cmd.pieces {
            cuts.extend([p.t0, p.t1]);
        }
        cuts.extend([self.start * period, (self.start + self.duration) * period]);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        let mut x = [0.0f64; 2];
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mid = 0.5 * (a + b);
            let piece: Option<&Piece> = cmd.pieces.iter().find(|p| p.t0 <= mid && mid < p.t1);
            let u = |t: f64| piece.map_or(0.0, |p| p.acceleration(t));
            let n = ((b - a) / step).ceil().max(1.0) as usize;
            let h = (b - a) / n as f64;
            let f = |t: f64, x: [f64; 2]| [x[1], self.accel(period, nonlinear, t, mid, x, u(t))];
            for k in 0..n {
                let t = a + k as f64 * h;
                let k1 = f(t, x);
                let k2 = f(
                    t + h / 2.0,
                    [x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]],
                );
                let k3 = f(
                    t + h / 2.0,
                    [x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]],
                );
                let k4 = f(t + h, [x[0] + h * k3[0], x[1] + h * k3[1]]);
                for i in 0..2 {
                    x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
        }
        x
    }
}
