//! The suspended tank: a container of liquid on a rigid cable, Graham–Rodriguez sloshing modes
//! (Eq. 26) coupled to the pendulum; linear Eq. 19, nonlinear Eq. 18 (in [`super::nonlinear`]).

use super::hoist::{Hoist, Hoisted, HoistedTank};
use super::linear::LinearModel;
use super::nonlinear::tank_rhs;
use super::{Factors, KindSummary, Parameter, Plant, PlantKey, PlantKind, StateSpace};
use crate::problem::{Container, Liquid, SimulationSpec};
use nalgebra::{DMatrix, DVector};

/// Equivalent mechanical model of a 2-D rectangular tank (Graham & Rodriguez, Eq. 26a–26i),
/// per unit depth (m_f = ρ W h), and its coupling to the pendulum (Eq. 15–19).
#[derive(Debug, Clone, PartialEq)]
pub struct TankParams {
    /// Container width W (m).
    pub width: f64,
    /// Container height H (m).
    pub height: f64,
    /// Container mass (kg).
    pub container_mass: f64,
    /// Container moment of inertia (kg m²).
    pub container_inertia: f64,
    /// Liquid depth h (m).
    pub depth: f64,
    /// Liquid density ρ (kg/m³).
    pub density: f64,
    /// Damping ratio of the sloshing modes.
    pub damping_ratio: f64,
    /// Cable length l (m).
    pub cable_length: f64,
    /// Gravity g (m/s²).
    pub gravity: f64,
    /// Sloshing modes n.
    pub modes: usize,
}

impl TankParams {
    /// The paper's Table 1 plant: W = 0.25 m, H = 0.5 m, m_c = 10 kg, I_c = 0.01 kg m², water
    /// h = 25 mm (h/W = 0.1), l = 0.3 m (l/H = 0.6), g = 9.81 m/s², undamped, `modes` sloshing modes.
    pub fn paper(modes: usize) -> TankParams {
        TankParams {
            width: 0.25,
            height: 0.5,
            container_mass: 10.0,
            container_inertia: 0.01,
            depth: 0.025,
            density: 1000.0,
            damping_ratio: 0.0,
            cable_length: 0.3,
            gravity: 9.81,
            modes,
        }
    }
}

/// Derived quantities of the tank model.
#[derive(Debug, Clone)]
pub struct TankPlant {
    /// The parameters it is built from.
    pub params: TankParams,
    /// m_f = ρ W h (kg per unit depth).
    pub liquid_mass: f64,
    /// Sloshing masses m_i (Eq. 26a).
    pub masses: Vec<f64>,
    /// Heights h_i of m_i above the liquid centre of mass (Eq. 26b).
    pub heights: Vec<f64>,
    /// Lateral sloshing frequencies ω_i (Eq. 26e).
    pub lateral_frequencies: Vec<f64>,
    /// Rigid liquid mass m_0 (Eq. 26f), its height h_0 (Eq. 26g) and inertia I_0 (Eq. 26h).
    pub m0: f64,
    /// h_0 (m).
    pub h0: f64,
    /// I_0 (kg m²).
    pub i0: f64,
    /// I_F of the whole liquid (Eq. 26i).
    pub i_f: f64,
    /// Lever arms from the jib: l_c = l + H/2, l_0 = l + H − h/2 + h_0, l_i = l + H − h/2 − h_i.
    pub lc: f64,
    /// l_0 (m).
    pub l0: f64,
    /// l_i (m), one per sloshing mode.
    pub li: Vec<f64>,
    /// I_eq and M_l of Eq. 18a.
    pub i_eq: f64,
    /// M_l (Eq. 18a).
    pub m_l: f64,
    /// I_eq − Σ m_i l_i²: the pivot of the arrowhead mass matrix of Eq. 18 at q = 0.
    pub(super) arrow_pivot: f64,
    /// The per-mode constants of Eq. 18, in mode order.
    pub(super) mode_terms: Vec<ModeTerms>,
    pub(super) linear: LinearModel,
    /// The hoist it flies (`None`: a fixed length; a zero-rate hoist is `None`, so it is bit
    /// for bit the fixed tank).
    hoist: Option<Hoist>,
}

/// The constant products of mode i in Eq. 18b, formed once per plant (each the same
/// floating-point product the right-hand side formed per evaluation before).
#[derive(Debug, Clone, Copy)]
pub(super) struct ModeTerms {
    /// m_i
    pub(super) mass: f64,
    /// ω_i²
    pub(super) omega2: f64,
    /// 2 ζ ω_i
    pub(super) zeta2_omega: f64,
    /// l_i m_i
    pub(super) lever_mass: f64,
    /// l_i
    pub(super) lever: f64,
}

impl TankPlant {
    /// Evaluates Eq. 26 and the linear model (Eq. 19) of the parameters.
    pub fn new(p: TankParams) -> TankPlant {
        use std::f64::consts::PI;
        let (w, h, g, n) = (p.width, p.depth, p.gravity, p.modes);
        let mf = p.density * w * h;
        let mut masses = Vec::with_capacity(n);
        let mut heights = Vec::with_capacity(n);
        let mut lateral = Vec::with_capacity(n);
        let mut sum5 = 0.0;
        for i in 1..=n {
            let k = (2 * i - 1) as f64;
            let th = (k * PI * h / w).tanh();
            masses.push(8.0 * mf * th / (PI.powi(3) * k.powi(3) * h / w));
            let x = k * PI * h / (2.0 * w);
            heights.push(h * (0.5 - x.tanh() / x));
            // ω_i² = k_i/m_i (Eq. 26c / 26a) = (π g / W) k tanh(k π h / W) (Eq. 26e)
            lateral.push((PI * g / w * k * th).sqrt());
            sum5 += x.tanh() / k.powi(5);
        }
        let m0 = mf - masses.iter().sum::<f64>();
        let h0 = -masses
            .iter()
            .zip(&heights)
            .map(|(m, hi)| m * hi)
            .sum::<f64>()
            / m0;
        let i_f = mf / 12.0 * (h * h - 3.0 * w * w + 768.0 * w.powi(3) / (PI.powi(5) * h) * sum5);
        let i0 = i_f
            - m0 * h0 * h0
            - masses
                .iter()
                .zip(&heights)
                .map(|(m, hi)| m * hi * hi)
                .sum::<f64>();
        let l = p.cable_length;
        let lc = l + p.height / 2.0;
        let l0 = l + p.height - h / 2.0 + h0;
        let li: Vec<f64> = heights
            .iter()
            .map(|hi| l + p.height - h / 2.0 - hi)
            .collect();
        let i_eq = p.container_inertia
            + p.container_mass * lc * lc
            + i0
            + m0 * l0 * l0
            + masses.iter().zip(&li).map(|(m, l)| m * l * l).sum::<f64>();
        let m_l = p.container_mass * lc
            + m0 * l0
            + masses.iter().zip(&li).map(|(m, l)| m * l).sum::<f64>();

        // Eq. 19a/19b in matrix form, Θ = [θ, q_1..q_n].
        let nn = n + 1;
        let mut mm = DMatrix::zeros(nn, nn);
        let mut cc = DMatrix::zeros(nn, nn);
        let mut kk = DMatrix::zeros(nn, nn);
        let mut bb = DVector::zeros(nn);
        mm[(0, 0)] = i_eq;
        kk[(0, 0)] = m_l * g;
        bb[0] = m_l;
        for i in 0..n {
            let (mi, l_i, wi) = (masses[i], li[i], lateral[i]);
            mm[(0, i + 1)] = -mi * l_i;
            mm[(i + 1, 0)] = -mi * l_i;
            mm[(i + 1, i + 1)] = mi;
            kk[(0, i + 1)] = -g * mi;
            kk[(i + 1, 0)] = -g * mi;
            kk[(i + 1, i + 1)] = wi * wi * mi;
            cc[(i + 1, i + 1)] = 2.0 * p.damping_ratio * wi * mi; // Eq. 26d
            bb[i + 1] = -mi;
        }
        let arrow_pivot = i_eq - masses.iter().zip(&li).map(|(m, l)| m * l * l).sum::<f64>();
        let zeta2 = 2.0 * p.damping_ratio;
        let mode_terms = (0..n)
            .map(|i| ModeTerms {
                mass: masses[i],
                omega2: lateral[i] * lateral[i],
                zeta2_omega: zeta2 * lateral[i],
                lever_mass: li[i] * masses[i],
                lever: li[i],
            })
            .collect();
        TankPlant {
            params: p,
            liquid_mass: mf,
            masses,
            heights,
            lateral_frequencies: lateral,
            m0,
            h0,
            i0,
            i_f,
            lc,
            l0,
            li,
            i_eq,
            m_l,
            arrow_pivot,
            mode_terms,
            linear: LinearModel {
                m: mm,
                c: cc,
                k: kk,
                b: bb,
            },
            hoist: None,
        }
    }

    /// This tank hoisted by `hoist` during each command (l(0) = `cable_length`); a hoist to
    /// its own length (zero rate) leaves it as it is.
    pub fn with_hoist(mut self, hoist: Option<Hoist>) -> TankPlant {
        self.hoist = hoist.filter(|h| h.to != self.params.cable_length);
        self
    }

    /// The hoist it flies, if any.
    pub fn hoist(&self) -> Option<&Hoist> {
        self.hoist.as_ref()
    }

    /// The same tank at cable length `l`, without a hoist.
    fn at_length(&self, l: f64) -> TankPlant {
        let mut p = self.params.clone();
        p.cable_length = l;
        TankPlant::new(p)
    }

    /// The pendulum estimate ω_0 = sqrt(g / l_eff), l_eff = l_c (jib to container centre of mass).
    pub(crate) fn pendulum_frequency(&self) -> f64 {
        (self.params.gravity / self.lc).sqrt()
    }

    /// Total mechanical energy (ü = 0): kinetic + gravity + spring. Conserved by Eq. 18 when ζ = 0.
    pub fn energy(&self, x: &[f64]) -> f64 {
        let n = self.params.modes;
        let g = self.params.gravity;
        let (th, dth) = (x[0], x[n + 1]);
        let rigid_inertia = self.params.container_inertia
            + self.params.container_mass * self.lc * self.lc
            + self.i0
            + self.m0 * self.l0 * self.l0;
        let mut e = 0.5 * rigid_inertia * dth * dth
            - (self.params.container_mass * self.lc + self.m0 * self.l0) * g * th.cos();
        for i in 0..n {
            let (m, l, w) = (self.masses[i], self.li[i], self.lateral_frequencies[i]);
            let (q, dq) = (x[1 + i], x[n + 2 + i]);
            e += 0.5 * m * ((dq - l * dth).powi(2) + (q * dth).powi(2))
                - m * g * (l * th.cos() + q * th.sin())
                + 0.5 * m * w * w * q * q;
        }
        e
    }
}

impl TankParams {
    /// The parameters of a `suspended_tank` spec's fields.
    pub(super) fn from_spec(
        container: &Container,
        liquid: &Liquid,
        cable_length: f64,
        gravity: f64,
        modes: usize,
    ) -> TankParams {
        TankParams {
            width: container.width,
            height: container.height,
            container_mass: container.mass,
            container_inertia: container.inertia,
            depth: liquid.depth,
            density: liquid.density,
            damping_ratio: liquid.damping_ratio,
            cable_length,
            gravity,
            modes,
        }
    }
}

/// A hoisting tank's simulation cost relative to a fixed-length tank's
/// ([`PlantKind::simulation_cost_factor`]).
const HOISTING_SIMULATION_COST: f64 = 20.0;

impl PlantKind for TankPlant {
    fn kind(&self) -> &'static str {
        "suspended_tank"
    }

    fn linear(&self) -> &LinearModel {
        &self.linear
    }

    fn simulation_plant(&self, sim: &SimulationSpec) -> Plant {
        let mut p = self.params.clone();
        if let Some(n) = sim.modes {
            p.modes = n;
        }
        if let Some(z) = sim.damping_ratio {
            p.damping_ratio = z;
        }
        TankPlant::new(p).with_hoist(self.hoist).into()
    }

    fn has_nonlinear_model(&self) -> bool {
        true
    }

    fn is_time_invariant(&self) -> bool {
        self.hoist.is_none()
    }

    /// On a hoisting tank its LTV model at t (H7: `HoistedTank::linear_at`).
    fn linear_at(&self, t: f64, duration: f64) -> std::borrow::Cow<'_, LinearModel> {
        match self.hoisted(duration) {
            Some(Hoisted::Tank(h)) => std::borrow::Cow::Owned(h.linear_at(t)),
            _ => std::borrow::Cow::Borrowed(&self.linear),
        }
    }

    /// The hoisted tank of a command of duration `duration` (validation keeps the profile
    /// valid for every positive duration).
    fn hoisted(&self, duration: f64) -> Option<Hoisted> {
        let h = self.hoist.as_ref()?;
        HoistedTank::new(self.params.clone(), h, duration)
            .ok()
            .map(Hoisted::Tank)
    }

    fn model_kinks(&self, duration: f64) -> Vec<f64> {
        self.hoisted(duration)
            .map_or_else(Vec::new, |h| h.profile().kinks())
    }

    fn at_start_length(&self) -> Plant {
        self.clone().with_hoist(None).into()
    }

    fn at_mean_length(&self) -> Plant {
        match &self.hoist {
            Some(h) => self.at_length(0.5 * (self.params.cable_length + h.to)).into(),
            None => self.clone().into(),
        }
    }

    fn at_end_length(&self) -> Plant {
        match &self.hoist {
            Some(h) => self.at_length(h.to).into(),
            None => self.clone().into(),
        }
    }

    /// The coupled natural frequencies (Eq. 2); on a hoisting tank those at the end length,
    /// where the residual vibration lives (as the pendulum's ω(l_end)).
    fn vib_frequencies(&self) -> Vec<f64> {
        match &self.hoist {
            Some(h) => self.at_length(h.to).linear.natural_frequencies(),
            None => self.linear.natural_frequencies(),
        }
    }

    /// Eq. 18a/18b.
    #[inline]
    fn nonlinear_rhs(&self, _ss: &StateSpace, x: &[f64], acc: f64, dx: &mut [f64]) {
        tank_rhs(self, x, acc, dx)
    }

    /// The liquid damping for each q_i and 0 for θ (the pendulum is undamped).
    fn vib_damping_ratios(&self) -> Vec<f64> {
        let mut z = vec![self.params.damping_ratio; self.params.modes + 1];
        z[0] = 0.0;
        z
    }

    /// 1 for θ, 1/h for each q_i.
    fn vib_weights(&self) -> Vec<f64> {
        let mut w = vec![1.0 / self.params.depth; self.params.modes + 1];
        w[0] = 1.0;
        w
    }

    /// A hoisting tank's right-hand side rebuilds the tank at l(t) on every evaluation and
    /// flies one sample at a time (no side-by-side lanes): measured 9, 17 and 18.5 times a
    /// fixed-length tank's Monte Carlo on n = 3, 8 and 20.
    fn simulation_cost_factor(&self) -> f64 {
        if self.hoist.is_some() {
            HOISTING_SIMULATION_COST
        } else {
            1.0
        }
    }

    /// Depth and cable length always; the frequencies only at a fixed length (a hoisting
    /// tank's change during the move), the hoist's end only on a hoisting tank.
    fn has_parameter(&self, parameter: Parameter) -> bool {
        match parameter {
            Parameter::Depth | Parameter::CableLength => true,
            Parameter::Frequency => self.hoist.is_none(),
            Parameter::HoistEnd => self.hoist.is_some(),
        }
    }

    /// Depth and cable length × (1 + factor); the hoist perturbed with them
    /// ([`Hoist::perturbed`]: a cable factor scales the whole profile, a hoist-end factor the
    /// length the hoist travels).
    fn with_factors(&self, f: Factors) -> Plant {
        let mut p = self.params.clone();
        p.depth *= 1.0 + f.depth;
        p.cable_length *= 1.0 + f.cable_length;
        TankPlant::new(p)
            .with_hoist(self.hoist.map(|h| h.perturbed(self.params.cable_length, f)))
            .into()
    }

    /// The liquid damping of every sloshing mode.
    fn with_damping_ratio(&self, zeta: f64) -> Plant {
        let mut p = self.params.clone();
        p.damping_ratio = zeta;
        TankPlant::new(p).with_hoist(self.hoist).into()
    }

    fn key(&self) -> PlantKey {
        let p = &self.params;
        let mut values = vec![
            p.width,
            p.height,
            p.container_mass,
            p.container_inertia,
            p.depth,
            p.density,
            p.damping_ratio,
            p.cable_length,
            p.gravity,
            p.modes as f64,
        ];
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
            lateral_frequencies: Some(self.lateral_frequencies.clone()),
            pendulum_frequency: Some(self.pendulum_frequency()),
            sloshing_masses: Some(self.masses.clone()),
            liquid_mass: Some(self.liquid_mass),
        }
    }

    fn sloshing_modes(&self) -> Option<usize> {
        Some(self.params.modes)
    }

    fn response_labels(&self) -> String {
        "theta_rad,sum_q_m".to_string()
    }

    /// `liquid.damping_ratio` on the sloshing modes (k ≥ 1); the pendulum mode k = 0 is
    /// undamped.
    fn shaper_damping(&self, k: usize) -> Option<(f64, String)> {
        (k > 0).then(|| {
            (
                self.params.damping_ratio,
                "plant.liquid.damping_ratio".into(),
            )
        })
    }

    fn stiffness_path(&self) -> &'static str {
        "plant"
    }

    fn excitation_path(&self) -> &'static str {
        "plant"
    }

    fn stiffness_advice(&self) -> String {
        format!(
            "the linearised tank on this cable has no positive stiffness (K of Eq. 19 is not positive definite: the liquid's restoring moment outweighs the pendulum's). A container of width {} m is too wide for cable length {} m with this fill; narrow the container, lengthen the cable or change the depth",
            self.params.width, self.params.cable_length
        )
    }
}

/// The tank rebuilt with liquid depth h(1 + depth_factor) and cable length l(1 + cable_factor)
/// (relative changes; a zero factor leaves its parameter bit for bit as it is). The one
/// tank perturbation of psc: robust objectives sample their bands with it. A hoist goes
/// with it, its profile scaled with the cable length (issue 22 item 7).
pub fn perturbed_tank(t: &TankPlant, depth_factor: f64, cable_factor: f64) -> Plant {
    t.with_factors(Factors {
        depth: depth_factor,
        cable_length: cable_factor,
        ..Factors::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hoisting tank: time-varying (its model at t the LTV model's), Vib% frequencies those of the tank built at l_end, the
    /// hoist in its key and kept by the rebuilt plants, scaled with a cable-length factor.
    #[test]
    fn a_hoisting_tank_carries_its_hoist() {
        let hoist = Hoist::to(0.6);
        let tank = TankPlant::new(paper_params(2)).with_hoist(Some(hoist));
        let at = |l: f64| {
            let mut p = paper_params(2);
            p.cable_length = l;
            Plant::from(TankPlant::new(p))
        };
        assert!(!tank.is_time_invariant());
        assert_eq!(tank.vib_frequencies(), at(0.6).vib_frequencies());
        assert_eq!(tank.at_end_length().key(), at(0.6).key());
        assert_eq!(tank.at_mean_length().key(), at(0.5 * (0.3 + 0.6)).key());
        assert_eq!(tank.at_start_length().key(), at(0.3).key());
        assert_ne!(tank.key(), at(0.3).key());
        assert_eq!(tank.model_kinks(2.0), vec![0.0, 2.0]);
        let scaled = tank.with_factors(Factors {
            depth: 0.0,
            cable_length: 0.1,
            ..Factors::default()
        });
        let end = scaled.at_end_length().key();
        assert!((end.values[7] - 0.66).abs() < 1e-15, "{end:?}");
        // The model at t is the LTV model's.
        use crate::plant::hoist::LtvModel;
        let plant = Plant::from(tank.clone());
        let (a, b) = plant.hoisted(2.0).unwrap().state_space(0.7);
        let ss = plant.linear_at(0.7, 2.0).state_space();
        assert_eq!((ss.a, ss.b), (a, b));
        assert_ne!(plant.linear_at(0.7, 2.0).c, plant.linear().c);
        let damped = tank.with_damping_ratio(0.05);
        assert!(!damped.is_time_invariant());
        // A zero-rate hoist is no hoist.
        let zero = TankPlant::new(paper_params(2)).with_hoist(Some(Hoist::to(0.3)));
        assert!(zero.is_time_invariant() && zero.hoist().is_none());
    }
    use crate::plant::linear_rhs;

    fn paper_params(modes: usize) -> TankParams {
        TankParams::paper(modes)
    }

    #[test]
    fn graham_rodriguez_masses_sum_below_liquid_mass() {
        // For a deep tank the first mode carries m_1/m_f = 8 tanh(π h/W)/(π³ h/W) (Eq. 26a), which gives
        // W = 1, h = 0.5 → f_1 = 0.84616 Hz, m_1/m_f = 0.47327.
        let mut p = paper_params(1);
        p.width = 1.0;
        p.depth = 0.5;
        p.height = 1.0;
        let t = TankPlant::new(p);
        let f1 = t.lateral_frequencies[0] / (2.0 * std::f64::consts::PI);
        assert!((f1 - 0.84616).abs() < 5e-6, "f1 = {f1}");
        assert!((t.masses[0] / t.liquid_mass - 0.47327).abs() < 5e-6);
    }

    #[test]
    fn paper_table2_frequencies() {
        // Lateral sloshing frequency (Eq. 26e) for h/W = 0.1 and the pendulum estimate.
        let t = TankPlant::new(paper_params(1));
        let expect =
            (std::f64::consts::PI * 9.81 / 0.25 * (std::f64::consts::PI * 0.1).tanh()).sqrt();
        assert!((t.lateral_frequencies[0] - expect).abs() < 1e-12);
        assert!((t.pendulum_frequency() - (9.81f64 / 0.55).sqrt()).abs() < 1e-12);
        let w = Plant::Tank(t).vib_frequencies();
        assert_eq!(w.len(), 2);
        // Coupled frequencies bracket the uncoupled ones (interlacing for this positive-definite pair).
        assert!(w[0] < 4.2233 && w[1] > 6.1239, "{w:?}");
    }

    /// The quadrature's spectral-radius bound holds (against the eigenvalues of A) for damped
    /// tanks and a heavily, non-proportionally damped matrices plant; it is tight when undamped.
    #[test]
    fn spectral_radius_bound_holds() {
        let mut cases: Vec<LinearModel> = [(3usize, 0.0), (5, 0.05), (2, 0.9)]
            .iter()
            .map(|&(n, z)| {
                let mut p = paper_params(n);
                p.damping_ratio = z;
                TankPlant::new(p).linear
            })
            .collect();
        cases.push(LinearModel {
            m: DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 1.0]),
            c: DMatrix::from_row_slice(2, 2, &[40.0, -3.0, 5.0, 0.5]),
            k: DMatrix::from_row_slice(2, 2, &[300.0, -20.0, -20.0, 90.0]),
            b: DVector::from_vec(vec![1.0, -0.5]),
        });
        for (i, l) in cases.iter().enumerate() {
            let ss = l.state_space();
            let rho =
                ss.a.complex_eigenvalues()
                    .iter()
                    .map(|x| x.norm())
                    .fold(0.0, f64::max);
            assert!(
                ss.spectral_radius >= rho * (1.0 - 1e-12),
                "case {i}: bound {} < {rho}",
                ss.spectral_radius
            );
            if l.c.amax() == 0.0 {
                assert!((ss.spectral_radius - rho).abs() < 1e-9 * rho);
            }
        }
    }

    #[test]
    fn nonlinear_rhs_linearises_to_eq19() {
        let t = TankPlant::new(paper_params(3));
        let plant = Plant::Tank(t);
        let ss = plant.linear().state_space();
        let x: Vec<f64> = (0..8)
            .map(|i| 1e-7 * (i as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let mut dn = vec![0.0; 8];
        let mut dl = vec![0.0; 8];
        plant.nonlinear_rhs(&ss, &x, 0.37, &mut dn);
        linear_rhs(&ss, &x, 0.37, &mut dl);
        for i in 0..8 {
            assert!(
                (dn[i] - dl[i]).abs() < 1e-11 * (1.0 + dl[i].abs()),
                "{i}: {} vs {}",
                dn[i],
                dl[i]
            );
        }
    }
}
