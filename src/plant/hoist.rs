//! Hoisting during the move (issue 22): a prescribed cable length l(t), and the linear
//! time-varying (LTV) models of the plain pendulum and of the suspended tank with it.
//!
//! Sign convention (the tank's Eq. 15–18a): the jib is at u, the load at u − l sin θ, so a
//! positive jib acceleration swings the load to positive θ. The Lagrangian of a point mass m
//! at (u − l sin θ, −l cos θ) gives
//!
//!   l θ̈ + 2 l̇ θ̇ + g sin θ = +ü cos θ,        linear: l θ̈ + 2 l̇ θ̇ + g θ = +ü,
//!
//! the pendulum row of Eq. 19a (I_eq θ̈ + M_l g θ = +M_l ü) for one point mass. Damping is a
//! ratio of the current frequency, c(t) = 2ζω(t), ω(t) = √(g/l(t)), acting on θ̇:
//! θ̈ + (2 l̇/l + c) θ̇ + ω² θ = ü/l. The tank's equations with l(t) and the modelling
//! assumptions are derived in `docs/hoisting.md`.
//!
//! Both hoisting kinds fly through one interface, [`Hoisted`] (what `Plant::hoisted` returns):
//! an [`LtvModel`] for the exact rows and the linear end state, and a time-aware right-hand
//! side (linear and nonlinear) with the state jumps at the kinks for the simulator, which
//! sees nothing else of the kind.

use super::{Factors, LinearModel, Plant, TankParams, TankPlant};
use nalgebra::{DMatrix, DVector};

/// The time law of the hoist in normalised phase σ ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoistShape {
    /// The quintic 10σ³ − 15σ⁴ + 6σ⁵: zero rate and zero acceleration at both ends.
    Smooth,
    /// σ: constant rate, kinks at both ends where l̈ is impulsive (stage boundaries).
    Linear,
}

impl HoistShape {
    /// shape(σ), shape'(σ), shape''(σ) for σ ∈ [0, 1] (the linear shape's regular part).
    fn eval(self, s: f64) -> (f64, f64, f64) {
        match self {
            HoistShape::Smooth => (
                s * s * s * (10.0 + s * (-15.0 + 6.0 * s)),
                30.0 * s * s * (1.0 - s) * (1.0 - s),
                60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
            ),
            HoistShape::Linear => (s, 1.0, 0.0),
        }
    }
}

/// The hoist as a problem file states it, before it meets a command: `to` (m, required),
/// `start` and `duration` as fractions of the command's manoeuvre time T (defaults 0 and 1),
/// `shape` (default smooth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hoist {
    /// End length l_end (m).
    pub to: f64,
    /// Start as a fraction of T.
    pub start: f64,
    /// Duration as a fraction of T.
    pub duration: f64,
    /// The time law.
    pub shape: HoistShape,
}

impl Hoist {
    /// A hoist to `to` over the whole manoeuvre, smooth.
    pub fn to(to: f64) -> Hoist {
        Hoist {
            to,
            start: 0.0,
            duration: 1.0,
            shape: HoistShape::Smooth,
        }
    }

    /// The hoist of a problem file's `plant.hoist`.
    pub fn from_spec(h: &crate::problem::HoistSpec) -> Hoist {
        Hoist {
            to: h.to,
            start: h.start,
            duration: h.duration,
            shape: match h.shape {
                crate::problem::HoistShapeSpec::Smooth => HoistShape::Smooth,
                crate::problem::HoistShapeSpec::Linear => HoistShape::Linear,
            },
        }
    }

    /// The hoist's part of a plant key: to, start, duration, shape (0 smooth, 1 linear).
    pub fn key_values(&self) -> [f64; 4] {
        let shape = match self.shape {
            HoistShape::Smooth => 0.0,
            HoistShape::Linear => 1.0,
        };
        [self.to, self.start, self.duration, shape]
    }

    /// The same hoist over the window [start, start + duration] (fractions of T).
    pub fn with_window(self, start: f64, duration: f64) -> Hoist {
        Hoist {
            start,
            duration,
            ..self
        }
    }

    /// The hoist of a plant whose nominal start length is `from` (m), perturbed by `f` (issue
    /// 22 item 7), the one place every plant kind perturbs its hoist: `hoist_end` changes the
    /// length the hoist travels, l_end → l₀ + (1 + f.hoist_end)(l_end − l₀) with l₀ kept, and
    /// `cable_length` then scales the whole profile (l₀ and l_end alike, as the plant's own
    /// length l₀ → (1 + f.cable_length) l₀). A zero factor leaves `to` bit for bit; window and
    /// shape are kept.
    ///
    /// ```
    /// use psc::internals::plant::{Factors, hoist::Hoist};
    /// let h = Hoist::to(0.6);
    /// let f = Factors { hoist_end: 0.2, ..Factors::default() };
    /// assert!((h.perturbed(0.3, f).to - (0.3 + 1.2 * 0.3)).abs() < 1e-15);
    /// let f = Factors { cable_length: -0.1, ..Factors::default() };
    /// assert_eq!(h.perturbed(0.3, f).to, 0.6 * 0.9);
    /// assert_eq!(h.perturbed(0.3, Factors::default()), h);
    /// ```
    pub fn perturbed(&self, from: f64, f: Factors) -> Hoist {
        let to = if f.hoist_end == 0.0 {
            self.to
        } else {
            from + (1.0 + f.hoist_end) * (self.to - from)
        };
        Hoist {
            to: to * (1.0 + f.cable_length),
            ..*self
        }
    }

    /// The profile of one command: from the plant's cable length `from` over that command's
    /// manoeuvre time `period` (s). Errors name the field and the allowed range.
    pub fn profile(&self, from: f64, period: f64) -> Result<HoistProfile, String> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(from) {
            return Err(format!("cable_length: {from} must be finite and > 0"));
        }
        if !positive(self.to) {
            return Err(format!("hoist.to: {} must be finite and > 0 m", self.to));
        }
        if !(self.start.is_finite() && (0.0..1.0).contains(&self.start)) {
            return Err(format!("hoist.start: {} must be in [0, 1)", self.start));
        }
        if !(positive(self.duration) && self.start + self.duration <= 1.0) {
            return Err(format!(
                "hoist.duration: {} must be > 0 with start + duration <= 1 (start = {})",
                self.duration, self.start
            ));
        }
        if !positive(period) {
            return Err(format!("manoeuvre time: {period} must be finite and > 0 s"));
        }
        Ok(HoistProfile {
            from,
            to: self.to,
            start: self.start * period,
            duration: self.duration * period,
            shape: self.shape,
        })
    }
}

/// l(t) = l₀ + (l_end − l₀)·shape((t − t_s)/D), constant before t_s and after t_s + D (times in
/// seconds from the command's start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoistProfile {
    /// l₀ (m).
    pub from: f64,
    /// l_end (m).
    pub to: f64,
    /// Start time t_s (s).
    pub start: f64,
    /// Duration D (s), > 0.
    pub duration: f64,
    /// The time law.
    pub shape: HoistShape,
}

impl HoistProfile {
    /// A constant length l (a zero-rate hoist).
    pub fn constant(l: f64) -> HoistProfile {
        HoistProfile {
            from: l,
            to: l,
            start: 0.0,
            duration: 1.0,
            shape: HoistShape::Smooth,
        }
    }

    /// (l, l̇, l̈) at t. At the linear shape's kinks the rate is the right limit and l̈ its
    /// regular part (zero): the impulses are [`HoistProfile::rate_jump`].
    pub fn state(&self, t: f64) -> (f64, f64, f64) {
        let delta = self.to - self.from;
        let s = (t - self.start) / self.duration;
        if s < 0.0 || delta == 0.0 {
            return (self.from, 0.0, 0.0);
        }
        if s >= 1.0 {
            return (self.to, 0.0, 0.0);
        }
        let (f, df, ddf) = self.shape.eval(s);
        let d = self.duration;
        (self.from + delta * f, delta * df / d, delta * ddf / (d * d))
    }

    /// (l, l̇, l̈) at t on the smooth piece of the profile that holds `inside` (a time of the
    /// integrator's current stage, which never crosses a kink): at a kink the one-sided limit
    /// from that piece's side, elsewhere [`HoistProfile::state`].
    pub fn state_on(&self, t: f64, inside: f64) -> (f64, f64, f64) {
        let delta = self.to - self.from;
        let (s, si) = (
            (t - self.start) / self.duration,
            (inside - self.start) / self.duration,
        );
        if delta == 0.0 || si <= 0.0 || si >= 1.0 {
            return self.state(t);
        }
        let (f, df, ddf) = self.shape.eval(s.clamp(0.0, 1.0));
        let d = self.duration;
        (self.from + delta * f, delta * df / d, delta * ddf / (d * d))
    }

    /// l(t) (m).
    pub fn length(&self, t: f64) -> f64 {
        self.state(t).0
    }

    /// l̇(t) (m/s).
    pub fn rate(&self, t: f64) -> f64 {
        self.state(t).1
    }

    /// l̈(t) (m/s²), its regular part (see [`HoistProfile::state`]).
    pub fn acceleration(&self, t: f64) -> f64 {
        self.state(t).2
    }

    /// The times where l(t) is not smooth, t_s and t_s + D (for both shapes: the quintic's
    /// third derivative jumps there): the integrator's stage boundaries. None for a zero-rate
    /// hoist.
    pub fn kinks(&self) -> Vec<f64> {
        if self.to == self.from {
            Vec::new()
        } else {
            vec![self.start, self.start + self.duration]
        }
    }

    /// l̇(t⁺) − l̇(t⁻) at a kink t: ±(l_end − l₀)/D for the linear shape, 0 for the smooth one
    /// and away from the kinks. l̈ holds the impulse (this jump) δ(t − t_k) there.
    pub fn rate_jump(&self, t: f64) -> f64 {
        if self.shape != HoistShape::Linear {
            return 0.0;
        }
        let v = (self.to - self.from) / self.duration;
        if t == self.start {
            v
        } else if t == self.start + self.duration {
            -v
        } else {
            0.0
        }
    }

    /// max |l̇| (m/s): (15/8)|Δ|/D smooth, |Δ|/D linear.
    pub fn max_rate(&self) -> f64 {
        let v = (self.to - self.from).abs() / self.duration;
        match self.shape {
            HoistShape::Smooth => 1.875 * v,
            HoistShape::Linear => v,
        }
    }

    /// max |l̈| of the regular part (m/s²): (10/√3)|Δ|/D² smooth, 0 linear (whose l̈ is two
    /// impulses, [`HoistProfile::rate_jump`]).
    pub fn max_acceleration(&self) -> f64 {
        match self.shape {
            HoistShape::Smooth => {
                10.0 / 3f64.sqrt() * (self.to - self.from).abs() / (self.duration * self.duration)
            }
            HoistShape::Linear => 0.0,
        }
    }

    /// min l(t) over the command (both shapes are monotone): min(l₀, l_end).
    pub fn min_length(&self) -> f64 {
        self.from.min(self.to)
    }
}

/// A linear time-varying plant ẋ = A(t) x + b(t) ü, x = [Θ; Θ̇], with jumps x⁺ = J x⁻ at
/// isolated kinks (what the integrator of `design::ltv_rows` needs).
pub trait LtvModel {
    /// Number of states 2N.
    fn states(&self) -> usize;
    /// A(t) and b(t) at a time t that is not a kink.
    fn state_space(&self, t: f64) -> (DMatrix<f64>, DVector<f64>);
    /// The times where A(t) is not smooth (each a stage boundary of the integrator).
    fn kinks(&self) -> Vec<f64>;
    /// The jump x(t⁺) = J x(t⁻) at a kink t; None where the state is continuous.
    fn jump(&self, t: f64) -> Option<DMatrix<f64>>;
    /// An estimate of max |λ(A(t))| (1/s): sets the integrator's step.
    fn rate_bound(&self, t: f64) -> f64;
}

/// The plain pendulum (a point mass on a cable) with a hoist:
/// l θ̈ + 2 l̇ θ̇ + l c(t) θ̇ + g θ = ü, c(t) = 2ζω(t), x = [θ, θ̇].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoistedPendulum {
    /// g (m/s²).
    pub gravity: f64,
    /// ζ: c(t) = 2ζω(t).
    pub damping_ratio: f64,
    /// l(t).
    pub hoist: HoistProfile,
}

impl HoistedPendulum {
    /// A pendulum of rest length `cable_length` hoisted by `hoist` over a manoeuvre of
    /// `period` s.
    pub fn new(
        cable_length: f64,
        gravity: f64,
        damping_ratio: f64,
        hoist: &Hoist,
        period: f64,
    ) -> Result<HoistedPendulum, String> {
        Ok(HoistedPendulum {
            gravity,
            damping_ratio,
            hoist: hoist.profile(cable_length, period)?,
        })
    }

    /// ω(t) = √(g/l(t)) (rad/s).
    pub fn frequency(&self, t: f64) -> f64 {
        (self.gravity / self.hoist.length(t)).sqrt()
    }

    /// c(t) = 2ζω(t) (1/s).
    pub fn damping(&self, t: f64) -> f64 {
        2.0 * self.damping_ratio * self.frequency(t)
    }

    /// The nonlinear model l θ̈ + 2 l̇ θ̇ + l c θ̇ + g sin θ = ü cos θ: dx = [θ̇, θ̈] ([`Self::rhs`]
    /// at t, l(t) from the profile's piece that holds t).
    pub fn nonlinear_rhs(&self, t: f64, x: &[f64; 2], acc: f64) -> [f64; 2] {
        let mut dx = [0.0; 2];
        self.rhs(t, t, true, x, acc, &mut dx);
        dx
    }
}

impl HoistedPendulum {
    /// ẋ at time t, l(t) on the profile's piece that holds `inside`
    /// ([`HoistProfile::state_on`]): the nonlinear model (`nonlinear`, as
    /// [`HoistedPendulum::nonlinear_rhs`]) or the linear one l θ̈ + 2 l̇ θ̇ + l c θ̇ + g θ = ü,
    /// for the simulator.
    pub fn rhs(&self, t: f64, inside: f64, nonlinear: bool, x: &[f64], acc: f64, dx: &mut [f64]) {
        let (l, dl, _) = self.hoist.state_on(t, inside);
        // fdlibm's kernels, as the fixed-length pendulum and the tank: the digits of a swing
        // angle do not depend on the platform's libm.
        let (s, c) = if nonlinear {
            crate::numeric::sin_cos(x[0])
        } else {
            (x[0], 1.0)
        };
        let damping = 2.0 * self.damping_ratio * (self.gravity / l).sqrt();
        dx[0] = x[1];
        dx[1] = (acc * c - self.gravity * s - 2.0 * dl * x[1]) / l - damping * x[1];
    }
}

impl LtvModel for HoistedPendulum {
    fn states(&self) -> usize {
        2
    }

    fn state_space(&self, t: f64) -> (DMatrix<f64>, DVector<f64>) {
        let (l, dl, _) = self.hoist.state(t);
        let a = DMatrix::from_row_slice(
            2,
            2,
            &[
                0.0,
                1.0,
                -self.gravity / l,
                -(2.0 * dl / l + self.damping(t)),
            ],
        );
        (a, DVector::from_vec(vec![0.0, 1.0 / l]))
    }

    fn kinks(&self) -> Vec<f64> {
        self.hoist.kinks()
    }

    /// l̈ does not enter the pendulum's equation: the state is continuous at the kinks.
    fn jump(&self, _t: f64) -> Option<DMatrix<f64>> {
        None
    }

    fn rate_bound(&self, t: f64) -> f64 {
        let (l, dl, _) = self.hoist.state(t);
        self.frequency(t) + (2.0 * dl / l).abs() + self.damping(t).abs()
    }
}

/// The suspended tank with a hoist: its linear model at l(t) (`docs/hoisting.md`, Eq. H7):
///
///   M(l) Θ̈ + (C + l̇ C_l(l)) Θ̇ + (K(l) + l̈ E) Θ = B(l) ü,
///
/// M(l), C, K(l), B(l) the tank's own Eq. 19 at cable length l (a [`TankPlant`] built at that
/// length), C_l = the column [2 M_l(l), −2 m_1, …, −2 m_n] on θ̇ (the Coriolis-like l̇ terms)
/// and E the row e_θ [0, m_1, …, m_n] on q (the moment of the axial inertial force
/// −m_i l̈ on the offset sloshing masses). The sloshing stiffnesses k_i stay m_i ω_i² at
/// gravity g (the modelling assumption of `docs/hoisting.md`).
#[derive(Debug, Clone, PartialEq)]
pub struct HoistedTank {
    /// The tank at rest length l₀ (its `cable_length` is l₀ = `hoist.from`).
    pub params: TankParams,
    /// l(t).
    pub hoist: HoistProfile,
}

impl HoistedTank {
    /// The tank `params` hoisted by `hoist` over a manoeuvre of `period` s.
    pub fn new(params: TankParams, hoist: &Hoist, period: f64) -> Result<HoistedTank, String> {
        let hoist = hoist.profile(params.cable_length, period)?;
        Ok(HoistedTank { params, hoist })
    }

    /// The tank with cable length l(t) (Eq. 26 and Eq. 19 at that length).
    pub fn tank_at(&self, t: f64) -> TankPlant {
        let mut p = self.params.clone();
        p.cable_length = self.hoist.length(t);
        TankPlant::new(p)
    }

    /// The linear model at t: M(l), C + l̇ C_l, K(l) + l̈ E, B(l) (see the type's docs). At
    /// zero rate it is the tank's own Eq. 19 at l, entry for entry.
    pub fn linear_at(&self, t: f64) -> LinearModel {
        let (_, dl, ddl) = self.hoist.state(t);
        let tank = self.tank_at(t);
        let mut lin = Plant::Tank(tank.clone()).linear().clone();
        if dl != 0.0 {
            lin.c[(0, 0)] += 2.0 * tank.m_l * dl;
            for (i, m) in tank.masses.iter().enumerate() {
                lin.c[(i + 1, 0)] -= 2.0 * m * dl;
            }
        }
        if ddl != 0.0 {
            for (i, m) in tank.masses.iter().enumerate() {
                lin.k[(0, i + 1)] += m * ddl;
            }
        }
        lin
    }

    /// The nonlinear model with l(t) (`docs/hoisting.md`, H4/H5): the tank's Eq. 18 at l(t)
    /// (`tank_rhs` of the tank built at that length) plus the hoist's generalised forces
    /// f_θ = −2 M_l l̇ θ̇ − l̈ Σ m_i q_i and f_i = 2 m_i l̇ θ̇ through the same arrowhead mass
    /// matrix: y_i = f_i/m_i + l_i y_θ, (I_eq + Σ m q² − Σ m l²) y_θ = f_θ + Σ l_i f_i. At
    /// l̇ = l̈ = 0 it is Eq. 18 bit for bit. l̈ is the regular part (the linear shape's
    /// impulses are the state jumps of [`HoistedTank::jump_state`]).
    pub fn nonlinear_rhs(&self, t: f64, x: &[f64], acc: f64, dx: &mut [f64]) {
        self.rhs(t, t, true, x, acc, dx)
    }

    /// ẋ at time t, l(t) on the profile's piece that holds `inside`
    /// ([`HoistProfile::state_on`]), for the simulator: the nonlinear model (`nonlinear`, as
    /// [`HoistedTank::nonlinear_rhs`]) or the linear H6 solved through the same arrowhead
    /// mass matrix at q = 0: q̈_i = l_i θ̈ + ρ_i, ρ_i = g θ − ω_i² q_i − 2ζω_i q̇_i + 2 l̇ θ̇ − ü,
    /// (I_eq − Σ m l²) θ̈ = M_l (ü − g θ − 2 l̇ θ̇) + (g − l̈) Σ m q + Σ m_i l_i ρ_i.
    pub fn rhs(&self, t: f64, inside: f64, nonlinear: bool, x: &[f64], acc: f64, dx: &mut [f64]) {
        let (_, dl, ddl) = self.hoist.state_on(t, inside);
        let tank = self.tank_at(t);
        if !nonlinear {
            linear_tank_rhs(&tank, dl, ddl, x, acc, dx);
            return;
        }
        super::nonlinear::tank_rhs(&tank, x, acc, dx);
        if dl == 0.0 && ddl == 0.0 {
            return;
        }
        let n = self.params.modes;
        let (q, dth) = (&x[1..=n], x[n + 1]);
        let (mut sum_mq, mut sum_mqq, mut sum_mll) = (0.0, 0.0, 0.0);
        for ((m, l), q) in tank.masses.iter().zip(&tank.li).zip(q) {
            sum_mq += m * q;
            sum_mqq += m * q * q;
            sum_mll += m * l * l;
        }
        let per_mass = 2.0 * dl * dth; // f_i / m_i
        let f_th = -2.0 * tank.m_l * dl * dth - ddl * sum_mq;
        let f_l: f64 = tank
            .masses
            .iter()
            .zip(&tank.li)
            .map(|(m, l)| l * m * per_mass)
            .sum();
        let y_th = (f_th + f_l) / (tank.i_eq + sum_mqq - sum_mll);
        dx[n + 1] += y_th;
        for (i, l) in tank.li.iter().enumerate() {
            dx[n + 2 + i] += per_mass + l * y_th;
        }
    }
}

impl HoistedTank {
    /// The state jump at a kink t of the linear shape, in place: x(t⁺) from x(t⁻). There
    /// l̈ = [l̇] δ(t − t_k), and l̈ enters H4 only as the term l̈ Σ m_i q_i of the θ row (H5 has
    /// none; every other hoist term is bounded and integrates to nothing across t_k). So
    /// M(Θ) ΔΘ̇ = −[l̇] (Σ m_i q_i) e_θ with Θ continuous, M(Θ) the nonlinear arrowhead mass
    /// matrix [[I_eq + Σ m q², −m lᵀ], [−m l, diag(m)]] at l(t_k): Δθ̇ = y, Δq̇_i = l_i y,
    /// (I_eq + Σ m q² − Σ m l²) y = −[l̇] Σ m_i q_i. The linear model's jump
    /// ([`LtvModel::jump`], J = I − [l̇] M⁻¹E) is the same without Σ m q² (second order in q),
    /// so the two agree to first order (a test). `nonlinear = false` applies J.
    pub fn jump_state(&self, t: f64, nonlinear: bool, x: &mut [f64]) {
        if !nonlinear {
            if let Some(j) = self.jump(t) {
                let y = j * DVector::from_column_slice(x);
                x.copy_from_slice(y.as_slice());
            }
            return;
        }
        let jump = self.hoist.rate_jump(t);
        if jump == 0.0 {
            return;
        }
        let tank = self.tank_at(t);
        let n = self.params.modes;
        let (mut sum_mq, mut sum_mqq) = (0.0, 0.0);
        for (m, q) in tank.masses.iter().zip(&x[1..=n]) {
            sum_mq += m * q;
            sum_mqq += m * q * q;
        }
        let y = -jump * sum_mq / (tank.arrow_pivot + sum_mqq);
        x[n + 1] += y;
        for (i, l) in tank.li.iter().enumerate() {
            x[n + 2 + i] += l * y;
        }
    }
}

/// The linear H6 of the tank `tank` (built at l(t)) with rate `dl` and acceleration `ddl`
/// ([`HoistedTank::rhs`]).
fn linear_tank_rhs(tank: &TankPlant, dl: f64, ddl: f64, x: &[f64], acc: f64, dx: &mut [f64]) {
    let n = tank.params.modes;
    let g = tank.params.gravity;
    let (th, dth) = (x[0], x[n + 1]);
    let (mut sum_mq, mut sum_lmr) = (0.0, 0.0);
    for (i, t) in tank.mode_terms.iter().enumerate() {
        let (q, dq) = (x[1 + i], x[n + 2 + i]);
        sum_mq += t.mass * q;
        let rho = g * th - t.omega2 * q - t.zeta2_omega * dq + 2.0 * dl * dth - acc;
        sum_lmr += t.lever_mass * rho;
        dx[n + 2 + i] = rho;
    }
    let r_th = tank.m_l * (acc - g * th - 2.0 * dl * dth) + (g - ddl) * sum_mq;
    let ddth = (r_th + sum_lmr) / tank.arrow_pivot;
    dx[..=n].copy_from_slice(&x[n + 1..]);
    dx[n + 1] = ddth;
    for (i, t) in tank.mode_terms.iter().enumerate() {
        dx[n + 2 + i] += t.lever * ddth;
    }
}

/// A hoisting plant of one command, whatever its kind: what `Plant::hoisted` returns and all
/// the simulator and the exact rows see of it. An [`LtvModel`] (forwarding to its kind), with
/// the time-aware right-hand side and the state jumps at the kinks.
#[derive(Debug, Clone, PartialEq)]
pub enum Hoisted {
    /// The plain pendulum with a hoist.
    Pendulum(HoistedPendulum),
    /// The suspended tank with a hoist.
    Tank(HoistedTank),
}

/// `$body` with `$h` bound to the hoisted kind.
macro_rules! each_hoisted {
    ($hoisted:expr, $h:ident => $body:expr) => {
        match $hoisted {
            Hoisted::Pendulum($h) => $body,
            Hoisted::Tank($h) => $body,
        }
    };
}

impl Hoisted {
    /// l(t) of the command.
    pub fn profile(&self) -> &HoistProfile {
        each_hoisted!(self, h => &h.hoist)
    }

    /// The cable length l(t) (m): l₀ before the hoist, l_end after it.
    pub fn length(&self, t: f64) -> f64 {
        self.profile().length(t)
    }

    /// ẋ at time t, l(t) on the profile's piece that holds `inside` (a time of the
    /// integrator's current span, which holds no kink): the nonlinear model (`nonlinear`) or
    /// the linear one.
    pub fn rhs(&self, t: f64, inside: f64, nonlinear: bool, x: &[f64], acc: f64, dx: &mut [f64]) {
        each_hoisted!(self, h => h.rhs(t, inside, nonlinear, x, acc, dx))
    }

    /// The state jump at kink t, in place (x(t⁻) → x(t⁺)): the tank's at the linear shape's
    /// kinks ([`HoistedTank::jump_state`]); none for the pendulum, whose equation has no l̈.
    pub fn jump_state(&self, t: f64, nonlinear: bool, x: &mut [f64]) {
        match self {
            Hoisted::Pendulum(_) => {}
            Hoisted::Tank(h) => h.jump_state(t, nonlinear, x),
        }
    }
}

impl LtvModel for Hoisted {
    fn states(&self) -> usize {
        each_hoisted!(self, h => h.states())
    }

    fn state_space(&self, t: f64) -> (DMatrix<f64>, DVector<f64>) {
        each_hoisted!(self, h => h.state_space(t))
    }

    fn kinks(&self) -> Vec<f64> {
        each_hoisted!(self, h => h.kinks())
    }

    fn jump(&self, t: f64) -> Option<DMatrix<f64>> {
        each_hoisted!(self, h => h.jump(t))
    }

    fn rate_bound(&self, t: f64) -> f64 {
        each_hoisted!(self, h => h.rate_bound(t))
    }
}

impl LtvModel for HoistedTank {
    fn states(&self) -> usize {
        2 * (self.params.modes + 1)
    }

    fn state_space(&self, t: f64) -> (DMatrix<f64>, DVector<f64>) {
        let ss = self.linear_at(t).state_space();
        (ss.a, ss.b)
    }

    fn kinks(&self) -> Vec<f64> {
        self.hoist.kinks()
    }

    /// At a kink of the linear shape l̈ = [l̇] δ(t − t_k): M ΔΘ̇ = −[l̇] E Θ, so
    /// J = I + [[0, 0], [−[l̇] M⁻¹E, 0]].
    fn jump(&self, t: f64) -> Option<DMatrix<f64>> {
        let jump = self.hoist.rate_jump(t);
        if jump == 0.0 {
            return None;
        }
        let tank = self.tank_at(t);
        let n = self.params.modes + 1;
        let mut e = DMatrix::zeros(n, n);
        for (i, m) in tank.masses.iter().enumerate() {
            e[(0, i + 1)] = *m;
        }
        let minv_e = Plant::Tank(tank)
            .linear()
            .m
            .clone()
            .cholesky()
            .expect("the tank's M is positive definite")
            .solve(&e);
        let mut j = DMatrix::identity(2 * n, 2 * n);
        j.view_mut((n, 0), (n, n)).copy_from(&(minv_e * -jump));
        Some(j)
    }

    fn rate_bound(&self, t: f64) -> f64 {
        self.linear_at(t).state_space().spectral_radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The profile's rate and acceleration are the derivatives of its length (central
    /// differences), both shapes, lowering and raising, with start/duration fractions.
    #[test]
    fn profile_derivatives_match_differences() {
        for shape in [HoistShape::Smooth, HoistShape::Linear] {
            for (from, to) in [(0.3, 0.6), (0.6, 0.3)] {
                let hoist = Hoist {
                    shape,
                    ..Hoist::to(to)
                }
                .with_window(0.2, 0.5);
                let p = hoist.profile(from, 3.0).unwrap();
                let k = p.kinks();
                assert!((k[0] - 0.6).abs() < 1e-15 && (k[1] - 2.1).abs() < 1e-15);
                assert_eq!(p.length(0.0), from);
                assert_eq!(p.length(k[0]), from);
                assert_eq!(p.length(k[1]), to);
                assert_eq!(p.length(3.0), to);
                let h = 1e-5;
                for k in 1..40 {
                    let t = 0.6 + 1.5 * (k as f64 - 0.5) / 39.0;
                    let d1 = (p.length(t + h) - p.length(t - h)) / (2.0 * h);
                    let d2 = (p.rate(t + h) - p.rate(t - h)) / (2.0 * h);
                    assert!((d1 - p.rate(t)).abs() < 1e-8, "{shape:?} t={t}");
                    assert!((d2 - p.acceleration(t)).abs() < 1e-6, "{shape:?} t={t}");
                    assert!(p.rate(t).abs() <= p.max_rate() * (1.0 + 1e-12));
                    assert!(p.acceleration(t).abs() <= p.max_acceleration() * (1.0 + 1e-12));
                }
                // The smooth shape has zero rate and acceleration at both ends.
                if shape == HoistShape::Smooth {
                    for t in [0.6, 2.1 - 1e-12] {
                        assert!(p.rate(t).abs() < 1e-9 && p.acceleration(t).abs() < 1e-9);
                    }
                    // Its peak rate 15/8 Δ/D sits at mid-phase.
                    assert!((p.rate(1.35).abs() - 1.875 * 0.3 / 1.5).abs() < 1e-15);
                } else {
                    assert_eq!(p.rate_jump(k[0]), (to - from) / p.duration);
                    assert_eq!(p.rate_jump(k[1]), -(to - from) / p.duration);
                    assert_eq!(p.rate_jump(1.0), 0.0);
                }
            }
        }
    }

    #[test]
    fn profile_refuses_bad_fractions() {
        let mut h = Hoist::to(0.6);
        assert!(h.profile(0.3, 2.0).is_ok());
        h.duration = 0.9;
        h.start = 0.2;
        assert!(
            h.profile(0.3, 2.0)
                .unwrap_err()
                .starts_with("hoist.duration")
        );
        h.start = 1.0;
        assert!(h.profile(0.3, 2.0).unwrap_err().starts_with("hoist.start"));
        assert!(
            Hoist::to(-0.1)
                .profile(0.3, 2.0)
                .unwrap_err()
                .starts_with("hoist.to")
        );
    }

    /// At zero rate the tank's LTV model is its Eq. 19 at that length, entry for entry.
    #[test]
    fn zero_rate_tank_is_eq19() {
        let mut p = TankParams::paper(3);
        p.damping_ratio = 0.03;
        let tank = HoistedTank {
            params: p.clone(),
            hoist: HoistProfile::constant(p.cable_length),
        };
        let a = tank.linear_at(0.7);
        let b = Plant::Tank(TankPlant::new(p)).linear().clone();
        assert_eq!((a.m, a.c, a.k, a.b), (b.m, b.c, b.k, b.b));
    }

    /// A tank lowering from 0.3 m to 0.6 m over 2.5 s (smooth), sampled where l̇ and l̈ are
    /// both well away from zero.
    fn lowering_tank(modes: usize) -> (HoistedTank, f64) {
        let mut p = TankParams::paper(modes);
        p.damping_ratio = 0.04;
        (HoistedTank::new(p, &Hoist::to(0.6), 2.5).unwrap(), 0.6)
    }

    /// The nonlinear model obeys Lagrange's equations of the seed's Eq. 15–17 bodies with l(t),
    /// computed here from the positions alone: L = Σ ½ m |Ṗ|² + ½ (I_c + I_0) θ̇² − V with Ṗ
    /// from the analytic Jacobian of Eq. 15–17, ∂L/∂Θ̇ by central differences (exact: L is
    /// quadratic in Θ̇), its time derivative along the model's own Θ̈ by central differences
    /// in t, and −c_i q̇_i the dissipative force. Away from small angles (θ = 0.3).
    #[test]
    fn tank_nonlinear_obeys_lagrange_equations() {
        let (tank, t) = lowering_tank(2);
        let n = 2;
        let (l, dl, ddl) = tank.hoist.state(t);
        assert!(dl.abs() > 0.1 && ddl.abs() > 0.05, "{dl} {ddl}");
        let x = [0.3, 0.012, -0.005, -0.4, 0.03, 0.02];
        let (du, acc) = (0.2, 0.7);
        let mut dx = [0.0; 6];
        tank.nonlinear_rhs(t, &x, acc, &mut dx);
        let base = tank.tank_at(0.0);
        let p = &tank.params;
        let (hh, big_h, g) = (p.depth, p.height, p.gravity);
        // Lagrangian at coordinates c = [θ, q…], velocities v, length l, rate dl, jib speed du.
        let lagrangian = |c: &[f64], v: &[f64], l: f64, dl: f64, du: f64| {
            let (th, dth) = (c[0], v[0]);
            let (s, co) = th.sin_cos();
            // body: mass, lever beyond l, lateral offset q and its rate
            let mut bodies = vec![
                (p.container_mass, big_h / 2.0, 0.0, 0.0),
                (base.m0, big_h - hh / 2.0 + base.h0, 0.0, 0.0),
            ];
            for i in 0..n {
                bodies.push((
                    base.masses[i],
                    big_h - hh / 2.0 - base.heights[i],
                    c[1 + i],
                    v[1 + i],
                ));
            }
            let mut lag = 0.5 * (p.container_inertia + base.i0) * dth * dth;
            for (m, lever, q, dq) in bodies {
                let r = l + lever;
                // P = (u − r sin θ + q cos θ, −r cos θ − q sin θ)
                let vx = du - dl * s - r * co * dth + dq * co - q * s * dth;
                let vy = -dl * co + r * s * dth - dq * s - q * co * dth;
                let py = -r * co - q * s;
                lag += 0.5 * m * (vx * vx + vy * vy) - m * g * py;
            }
            for i in 0..n {
                lag -= 0.5
                    * base.masses[i]
                    * base.lateral_frequencies[i].powi(2)
                    * c[1 + i]
                    * c[1 + i];
            }
            lag
        };
        let (c, v) = (&x[..=n], &x[n + 1..]);
        let a = &dx[n + 1..];
        let momentum = |tt: f64, j: usize| {
            let h = tt - t;
            let ct: Vec<f64> = (0..=n)
                .map(|k| c[k] + h * v[k] + 0.5 * h * h * a[k])
                .collect();
            let vt: Vec<f64> = (0..=n).map(|k| v[k] + h * a[k]).collect();
            let (lt, dlt, _) = tank.hoist.state(tt);
            let d = 1e-3;
            let (mut vp, mut vm) = (vt.clone(), vt.clone());
            vp[j] += d;
            vm[j] -= d;
            (lagrangian(&ct, &vp, lt, dlt, du + h * acc)
                - lagrangian(&ct, &vm, lt, dlt, du + h * acc))
                / (2.0 * d)
        };
        for j in 0..=n {
            let h = 1e-4;
            let dp = (momentum(t + h, j) - momentum(t - h, j)) / (2.0 * h);
            let d = 1e-5;
            let (mut cp, mut cm) = (c.to_vec(), c.to_vec());
            cp[j] += d;
            cm[j] -= d;
            let dl_dc = (lagrangian(&cp, v, l, dl, du) - lagrangian(&cm, v, l, dl, du)) / (2.0 * d);
            let damping = if j == 0 {
                0.0
            } else {
                2.0 * p.damping_ratio * base.lateral_frequencies[j - 1] * base.masses[j - 1] * v[j]
            };
            let residual = dp - dl_dc + damping;
            let scale = if j == 0 {
                base.m_l * g
            } else {
                base.masses[j - 1] * g
            };
            assert!(
                residual.abs() < 1e-7 * scale,
                "coordinate {j}: {residual:e} of {scale:e}"
            );
        }
    }

    /// The nonlinear model with l(t) linearises to the LTV model of `linear_at` (two
    /// transcriptions of the same equations, H4/H5 and H7), where l̇ and l̈ are not zero.
    #[test]
    fn tank_nonlinear_linearises_to_ltv() {
        let (tank, t) = lowering_tank(3);
        let (a, b) = tank.state_space(t);
        // Central differences of f(x, ü) at rest: ∂f/∂x_j against A's column j, ∂f/∂ü against b.
        let f = |x: &[f64], acc: f64| {
            let mut d = vec![0.0; 8];
            tank.nonlinear_rhs(t, x, acc, &mut d);
            DVector::from_vec(d)
        };
        let h = 1e-6;
        for j in 0..=8 {
            let (mut xp, mut xm) = (vec![0.0; 8], vec![0.0; 8]);
            let (column, up, down) = if j < 8 {
                xp[j] = h;
                xm[j] = -h;
                (a.column(j).into_owned(), f(&xp, 0.0), f(&xm, 0.0))
            } else {
                (b.clone(), f(&xp, h), f(&xm, -h))
            };
            let fd = (up - down) / (2.0 * h);
            let err = (&fd - &column).amax();
            assert!(
                err < 1e-7 * (1.0 + column.amax()),
                "column {j}: {fd} vs {column}"
            );
        }
    }

    /// The simulator's linear right-hand side of the hoisted tank (H6 through the arrowhead)
    /// is A(t) x + b(t) ü of `linear_at`'s matrices (M⁻¹ by a general solve), where l̇ and l̈
    /// are not zero; and at a kink of the linear shape the nonlinear jump tends to the linear
    /// J x at small amplitude (its difference is of third order: Σ m q² in the pivot).
    #[test]
    fn tank_linear_rhs_and_jumps_match_the_ltv_model() {
        let (tank, t) = lowering_tank(3);
        let (a, b) = tank.state_space(t);
        let x = [0.02, 0.003, -0.001, 0.0005, -0.1, 0.02, 0.01, -0.004];
        let mut dx = [0.0; 8];
        tank.rhs(t, t, false, &x, 0.7, &mut dx);
        let want = &a * DVector::from_column_slice(&x) + &b * 0.7;
        for i in 0..8 {
            assert!((dx[i] - want[i]).abs() < 1e-12 * (1.0 + want[i].abs()), "{i}");
        }
        let mut p = TankParams::paper(2);
        p.cable_length = 0.6;
        let linear = Hoist {
            shape: HoistShape::Linear,
            ..Hoist::to(0.3)
        }
        .with_window(0.1, 0.8);
        let tank = HoistedTank::new(p, &linear, 3.0).unwrap();
        for k in tank.kinks() {
            let j = tank.jump(k).unwrap();
            for eps in [1e-2, 1e-4] {
                let x0 = [eps, 0.5 * eps, -0.3 * eps, 2.0 * eps, -eps, 0.1 * eps];
                let (mut lin, mut nl) = (x0, x0);
                tank.jump_state(k, false, &mut lin);
                tank.jump_state(k, true, &mut nl);
                let jx = &j * DVector::from_column_slice(&x0);
                for i in 0..6 {
                    assert!((lin[i] - jx[i]).abs() < 1e-15, "{i}");
                    // positions are continuous; the jump itself is first order in q
                    assert!((nl[i] - lin[i]).abs() < 10.0 * eps.powi(3), "{eps} {i}");
                }
                assert_eq!(&nl[..3], &x0[..3]);
                assert!((nl[3] - x0[3]).abs() > 1e-3 * eps, "it jumps");
            }
        }
        assert!(tank.jump(1.5).is_none());
    }

    /// At zero rate the hoisted nonlinear model is the tank's Eq. 18, bit for bit.
    #[test]
    fn zero_rate_nonlinear_is_eq18() {
        let p = TankParams::paper(2);
        let tank = HoistedTank {
            params: p.clone(),
            hoist: HoistProfile::constant(p.cable_length),
        };
        let plant = Plant::Tank(TankPlant::new(p));
        let ss = plant.linear().state_space();
        let x = [0.2, 0.01, -0.02, 0.3, -0.1, 0.05];
        let (mut d1, mut d2) = ([0.0; 6], [0.0; 6]);
        tank.nonlinear_rhs(0.4, &x, 0.6, &mut d1);
        plant.nonlinear_rhs(&ss, &x, 0.6, &mut d2);
        assert_eq!(d1, d2);
    }

    /// The pendulum's linearisation: the nonlinear right-hand side at small θ, θ̇ is A x + b ü.
    #[test]
    fn pendulum_nonlinear_linearises_to_ltv() {
        let pend = HoistedPendulum::new(0.3, 9.81, 0.05, &Hoist::to(0.6), 2.0).unwrap();
        let (a, b) = pend.state_space(0.8);
        let x = [1e-7, -3e-7];
        let dn = pend.nonlinear_rhs(0.8, &x, 0.4);
        for i in 0..2 {
            let dl = a[(i, 0)] * x[0] + a[(i, 1)] * x[1] + b[i] * 0.4;
            assert!((dn[i] - dl).abs() < 1e-12 * (1.0 + dl.abs()), "{i}");
        }
        // Sign: a positive jib acceleration from rest drives θ̈ = ü/l > 0.
        assert_eq!(dn[1].signum(), 1.0);
    }
}
