//! The plain pendulum: a point mass on a rigid cable of fixed length l under a moving pivot
//! (the classic crane model of most shaping papers; issue 22 item 1, no hoist yet).
//!
//! **Sign.** psc's convention is the tank's (Eq. 18a): the load hangs at u − l sin θ, so an
//! acceleration ü > 0 swings it back to θ > 0. The Lagrangian of the point mass,
//! T = ½ m ((u̇ − l θ̇ cos θ)² + (l θ̇ sin θ)²), V = −m g l cos θ, gives
//! l θ̈ + g sin θ = ü cos θ, and with the swing damping c = 2ζω (ω = sqrt(g/l))
//! θ̈ = (ü cos θ − g sin θ)/l − 2ζω θ̇. Linearised, l θ̈ + 2ζω l θ̇ + g θ = ü: M = [l],
//! C = [2ζω l], K = [g], B = [1] (the tank's I_eq = m l², M_l = m l divided by m l).

use super::hoist::{Hoist, Hoisted, HoistedPendulum};
use super::{Factors, KindSummary, LinearModel, Parameter, Plant, PlantKey, PlantKind, StateSpace};
use nalgebra::{DMatrix, DVector};

/// A point mass on a cable of length l (m) under gravity g (m/s²), swing damping ratio ζ.
#[derive(Debug, Clone)]
pub struct PendulumPlant {
    /// Cable length l (m), pivot to the point mass.
    pub cable_length: f64,
    /// Gravity g (m/s²).
    pub gravity: f64,
    /// Damping ratio ζ of the swing.
    pub damping_ratio: f64,
    /// 2ζω, formed once.
    zeta2_omega: f64,
    linear: LinearModel,
    /// The hoist it flies (`None`: a fixed length; a zero-rate hoist is `None`, so it is bit
    /// for bit the fixed pendulum).
    hoist: Option<Hoist>,
}

impl PendulumPlant {
    /// The pendulum of length `cable_length`, gravity `gravity` and damping ratio `damping_ratio`.
    pub fn new(cable_length: f64, gravity: f64, damping_ratio: f64) -> PendulumPlant {
        let omega = (gravity / cable_length).sqrt();
        let zeta2_omega = 2.0 * damping_ratio * omega;
        let one = |x: f64| DMatrix::from_element(1, 1, x);
        PendulumPlant {
            cable_length,
            gravity,
            damping_ratio,
            zeta2_omega,
            linear: LinearModel {
                m: one(cable_length),
                c: one(zeta2_omega * cable_length),
                k: one(gravity),
                b: DVector::from_element(1, 1.0),
            },
            hoist: None,
        }
    }

    /// This pendulum hoisted by `hoist` during each command (l(0) = `cable_length`); a hoist
    /// to its own length (zero rate) leaves it as it is.
    pub fn with_hoist(mut self, hoist: Option<Hoist>) -> PendulumPlant {
        self.hoist = hoist.filter(|h| h.to != self.cable_length);
        self
    }

    /// The hoist it flies, if any.
    pub fn hoist(&self) -> Option<&Hoist> {
        self.hoist.as_ref()
    }

    /// ω = sqrt(g / l) (rad/s).
    pub fn frequency(&self) -> f64 {
        (self.gravity / self.cable_length).sqrt()
    }
}

impl PlantKind for PendulumPlant {
    fn kind(&self) -> &'static str {
        "pendulum"
    }

    fn linear(&self) -> &LinearModel {
        &self.linear
    }

    fn has_nonlinear_model(&self) -> bool {
        true
    }

    fn is_time_invariant(&self) -> bool {
        self.hoist.is_none()
    }

    /// On a hoisting pendulum M = [l(t)], C = [2 l̇ + 2ζω(t) l], K = [g], B = [1] (H3).
    fn linear_at(&self, t: f64, duration: f64) -> std::borrow::Cow<'_, LinearModel> {
        match self.hoisted(duration) {
            Some(Hoisted::Pendulum(h)) => {
                let (l, dl, _) = h.hoist.state(t);
                let one = |x: f64| DMatrix::from_element(1, 1, x);
                std::borrow::Cow::Owned(LinearModel {
                    m: one(l),
                    c: one(2.0 * dl + h.damping(t) * l),
                    k: one(self.gravity),
                    b: DVector::from_element(1, 1.0),
                })
            }
            _ => std::borrow::Cow::Borrowed(&self.linear),
        }
    }

    /// The hoisted pendulum of a command of duration `duration` (validation keeps the profile
    /// valid for every positive duration).
    fn hoisted(&self, duration: f64) -> Option<Hoisted> {
        let h = self.hoist.as_ref()?;
        HoistedPendulum::new(
            self.cable_length,
            self.gravity,
            self.damping_ratio,
            h,
            duration,
        )
        .ok()
        .map(Hoisted::Pendulum)
    }

    fn at_end_length(&self) -> Plant {
        match &self.hoist {
            Some(h) => PendulumPlant::new(h.to, self.gravity, self.damping_ratio).into(),
            None => self.clone().into(),
        }
    }

    fn at_start_length(&self) -> Plant {
        self.clone().with_hoist(None).into()
    }

    fn at_mean_length(&self) -> Plant {
        match &self.hoist {
            Some(h) => PendulumPlant::new(
                0.5 * (self.cable_length + h.to),
                self.gravity,
                self.damping_ratio,
            )
            .into(),
            None => self.clone().into(),
        }
    }

    fn model_kinks(&self, duration: f64) -> Vec<f64> {
        self.hoisted(duration)
            .map_or_else(Vec::new, |h| h.profile().kinks())
    }

    /// θ̈ = (ü cos θ − g sin θ)/l − 2ζω θ̇ (scalar; the side-by-side lanes carry tanks only).
    #[inline]
    fn nonlinear_rhs(&self, _ss: &StateSpace, x: &[f64], acc: f64, dx: &mut [f64]) {
        let (th, dth) = (x[0], x[1]);
        let (s, c) = crate::numeric::sin_cos(th);
        dx[0] = dth;
        dx[1] = (acc * c - self.gravity * s) / self.cable_length - self.zeta2_omega * dth;
    }

    /// θ, its one coordinate.
    fn swing_coordinate(&self) -> Option<usize> {
        Some(0)
    }

    /// ω = sqrt(g / l) (also what the linear model's eigenproblem gives, to rounding).
    /// On a hoisting pendulum: ω at the end length.
    fn vib_frequencies(&self) -> Vec<f64> {
        match &self.hoist {
            Some(h) => vec![(self.gravity / h.to).sqrt()],
            None => vec![self.frequency()],
        }
    }

    fn vib_damping_ratios(&self) -> Vec<f64> {
        vec![self.damping_ratio]
    }

    /// The cable length always; the frequencies on a fixed length only (a hoisting
    /// pendulum's frequency changes during the move); the hoist's end where it hoists.
    fn has_parameter(&self, parameter: Parameter) -> bool {
        match parameter {
            Parameter::Depth => false,
            Parameter::CableLength => true,
            Parameter::Frequency => self.hoist.is_none(),
            Parameter::HoistEnd => self.hoist.is_some(),
        }
    }

    /// A cable-length perturbation scales the whole profile, a hoist-end one the length the
    /// hoist travels ([`Hoist::perturbed`], issue 22 item 7).
    fn with_factors(&self, f: Factors) -> Plant {
        let l = self.cable_length * (1.0 + f.cable_length);
        let hoist = self.hoist.map(|h| h.perturbed(self.cable_length, f));
        PendulumPlant::new(l, self.gravity, self.damping_ratio)
            .with_hoist(hoist)
            .into()
    }

    fn with_damping_ratio(&self, zeta: f64) -> Plant {
        PendulumPlant::new(self.cable_length, self.gravity, zeta)
            .with_hoist(self.hoist)
            .into()
    }

    fn key(&self) -> PlantKey {
        let mut values = vec![self.cable_length, self.gravity, self.damping_ratio];
        if let Some(h) = &self.hoist {
            values.extend(h.key_values());
        }
        PlantKey {
            kind: self.kind(),
            values,
        }
    }

    fn summary(&self) -> KindSummary {
        KindSummary {
            pendulum_frequency: Some(self.frequency()),
            ..KindSummary::default()
        }
    }

    fn response_labels(&self) -> String {
        "theta_rad".to_string()
    }

    fn shaper_damping(&self, _k: usize) -> Option<(f64, String)> {
        Some((self.damping_ratio, "plant.damping_ratio".into()))
    }

    fn stiffness_path(&self) -> &'static str {
        "plant.cable_length"
    }

    fn excitation_path(&self) -> &'static str {
        "plant"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hoisting pendulum's model at t gives the state space of its LTV model (H3).
    #[test]
    fn hoisting_model_at_t_is_the_ltv_model() {
        use crate::plant::hoist::LtvModel;
        let plant: Plant = PendulumPlant::new(0.3, 9.81, 0.04)
            .with_hoist(Some(Hoist::to(0.6)))
            .into();
        for t in [0.3, 1.1, 1.9] {
            let ss = plant.linear_at(t, 2.0).state_space();
            let (a, b) = plant.hoisted(2.0).unwrap().state_space(t);
            assert!((ss.a - a).amax() < 1e-14 && (ss.b - b).amax() < 1e-14, "{t}");
        }
        assert!(plant.at_end_length().is_time_invariant());
        assert_eq!(plant.at_end_length().vib_frequencies(), plant.vib_frequencies());
    }

    /// The linear model's eigenproblem gives ω² = g/l, and the one mode's participation is
    /// that of θ̈ + ω² θ = ü / l.
    #[test]
    fn linear_frequency_is_sqrt_g_over_l() {
        for (l, g) in [(0.3, 9.81), (2.5, 9.81), (0.05, 1.62)] {
            let p = PendulumPlant::new(l, g, 0.0);
            let w = p.linear().natural_frequencies()[0];
            assert!((w - (g / l).sqrt()).abs() < 1e-14 * w, "{l}: {w}");
            let modes = p.linear().undamped_modes();
            // Φ = 1/sqrt(l) (mass-normalised), p = Φ B.
            assert!((modes.participation[0] - 1.0 / l.sqrt()).abs() < 1e-14 / l.sqrt());
        }
    }

    /// At small amplitude the nonlinear right-hand side is the linear one to second order
    /// (sin θ = θ − θ³/6, cos θ = 1 − θ²/2), also with damping.
    #[test]
    fn nonlinear_rhs_linearises_to_the_linear_model() {
        let p = PendulumPlant::new(0.4, 9.81, 0.05);
        let ss = p.linear().state_space();
        for (th, dth, acc) in [(1e-6, -3e-6, 0.7), (-2e-6, 1e-6, -0.3), (1e-7, 0.0, 0.0)] {
            let (mut dn, mut dl) = ([0.0; 2], [0.0; 2]);
            p.nonlinear_rhs(&ss, &[th, dth], acc, &mut dn);
            crate::plant::linear_rhs(&ss, &[th, dth], acc, &mut dl);
            assert_eq!(dn[0], dl[0]);
            // The difference is ü θ²/2 /l + g θ³/6 /l plus rounding.
            let bound = (acc.abs() * th * th / 2.0 + 9.81 * th.abs().powi(3)) / 0.4 + 1e-15;
            assert!(
                (dn[1] - dl[1]).abs() <= bound * 2.0 + 1e-14 * dl[1].abs(),
                "{dn:?} {dl:?}"
            );
        }
        // Far from small amplitude they differ: sin θ ≠ θ.
        let (mut dn, mut dl) = ([0.0; 2], [0.0; 2]);
        p.nonlinear_rhs(&ss, &[1.0, 0.0], 0.0, &mut dn);
        crate::plant::linear_rhs(&ss, &[1.0, 0.0], 0.0, &mut dl);
        assert!((dn[1] - (-9.81 * 1f64.sin() / 0.4)).abs() < 1e-12);
        assert!((dl[1] - (-9.81 / 0.4)).abs() < 1e-12);
    }

    /// The sign convention is the tank's: a tank whose liquid and container size vanish is a
    /// point mass m_c on a cable of length l_c = l + H/2, and its Eq. 18a (with q = 0) gives the
    /// same θ̈ as this pendulum of length l_c (to the vanishing liquid's share).
    #[test]
    fn a_tank_without_liquid_swings_like_the_pendulum() {
        use crate::plant::{TankParams, TankPlant};
        let mut p = TankParams::paper(1);
        p.height = 1e-6;
        p.depth = 1e-9;
        p.container_inertia = 0.0;
        let tank = TankPlant::new(p);
        let pend = PendulumPlant::new(tank.lc, 9.81, 0.0);
        let (ts, ps) = (tank.linear().state_space(), pend.linear().state_space());
        for (th, dth, acc) in [(0.3, 0.5, 0.7), (-0.2, 0.1, -0.9), (0.05, -1.0, 0.0)] {
            let mut dt = [0.0; 4];
            tank.nonlinear_rhs(&ts, &[th, 0.0, dth, 0.0], acc, &mut dt);
            let mut dp = [0.0; 2];
            pend.nonlinear_rhs(&ps, &[th, dth], acc, &mut dp);
            assert!(
                (dt[2] - dp[1]).abs() < 1e-6 * dp[1].abs(),
                "{dt:?} vs {dp:?}"
            );
        }
        // ü > 0 from rest swings the load back: θ̈ > 0.
        let mut dp = [0.0; 2];
        pend.nonlinear_rhs(&ps, &[0.0, 0.0], 0.5, &mut dp);
        assert!(dp[1] > 0.0);
    }
}
