//! Plants: the suspended tank (Graham–Rodriguez sloshing modes coupled to the pendulum),
//! generic M, C, K, B matrices and decoupled modal data.
//!
//! Every plant yields its linear model M Θ̈ + C Θ̇ + K Θ = B ü (Eq. 1) and a right-hand side
//! of its nonlinear equations (the tank's Eq. 18; generic plants have none and use Eq. 1).
//! State vectors are x = [Θ; Θ̇] (2N entries).

use crate::error::InputError;
use crate::problem::{PlantSpec, SimulationSpec};
use nalgebra::{DMatrix, DVector};

pub mod hoist;
mod nonlinear;
use nonlinear::tank_rhs;
pub(crate) use nonlinear::{LANES, Lanes, TankLanes};

/// M Θ̈ + C Θ̇ + K Θ = B ü (Eq. 1).
#[derive(Debug, Clone)]
pub struct LinearModel {
    /// Mass matrix M.
    pub m: DMatrix<f64>,
    /// Damping matrix C.
    pub c: DMatrix<f64>,
    /// Stiffness matrix K.
    pub k: DMatrix<f64>,
    /// Input vector B.
    pub b: DVector<f64>,
}

/// ẋ = A x + b ü with A = [[0, I], [−M⁻¹K, −M⁻¹C]], b = [0; M⁻¹B].
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// System matrix A.
    pub a: DMatrix<f64>,
    /// Input vector b.
    pub b: DVector<f64>,
    /// An upper bound on max |λ(A)| (ω_max + ‖L⁻¹CL⁻ᵀ‖_F): sets the quadrature resolution of the
    /// residual rows; exact (ω_max) for undamped plants.
    pub spectral_radius: f64,
    /// The undamped modes when C = 0 exactly: the residual rows then have a closed form.
    pub modes: Option<UndampedModes>,
}

/// Undamped modes of M Θ̈ + K Θ = B ü (Eq. 2): with Θ = Φ ψ and Φᵀ M Φ = I each modal
/// coordinate obeys ψ̈_k + ω_k² ψ_k = p_k ü, p = Φᵀ B (Eq. 3–4).
#[derive(Debug, Clone)]
pub struct UndampedModes {
    /// ω_k (rad/s): ascending, except that a `modal` plant keeps its own order.
    pub omega: Vec<f64>,
    /// Mass-normalised mode shapes Φ (columns).
    pub shapes: DMatrix<f64>,
    /// p_k = Φ_kᵀ B.
    pub participation: Vec<f64>,
}

/// The plant's undamped modes (damping is left out: for the sensitivity objectives and the
/// closed-form rows of undamped plants).
pub fn undamped_modes(plant: &Plant) -> UndampedModes {
    match plant {
        Plant::Modal {
            frequencies,
            linear,
        } => UndampedModes {
            omega: frequencies.clone(),
            shapes: DMatrix::identity(frequencies.len(), frequencies.len()),
            participation: linear.b.iter().copied().collect(),
        },
        other => other.linear().undamped_modes(),
    }
}

impl LinearModel {
    /// Number of coordinates N (Θ has N entries, the state 2N).
    pub fn coordinates(&self) -> usize {
        self.b.len()
    }

    /// The first-order form ẋ = A x + b ü of the model.
    pub fn state_space(&self) -> StateSpace {
        let n = self.coordinates();
        let chol = self.cholesky();
        let mk = chol.solve(&self.k);
        let mc = chol.solve(&self.c);
        let mb = chol.solve(&self.b);
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        let mut b = DVector::zeros(2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            b[n + i] = mb[i];
            for j in 0..n {
                a[(n + i, j)] = -mk[(i, j)];
                a[(n + i, n + j)] = -mc[(i, j)];
            }
        }
        // Every eigenvalue obeys λ² + cλ + k = 0 with k = φ*K̃φ ≤ ω_max² and |c| = |φ*C̃φ| ≤ ‖C̃‖
        // (K̃, C̃ = L⁻¹(K, C)L⁻ᵀ, ‖φ‖ = 1), so |λ| ≤ ‖C̃‖_F + ω_max: a rigorous bound from the
        // symmetric eigenproblem alone (no non-symmetric eigen-solver on this path).
        let linv = inverse_factor(&chol);
        let undamped = self.modes_from(&linv);
        let omega_max = undamped.omega.iter().fold(0.0f64, |m, w| m.max(*w));
        let c_norm = (&linv * &self.c * linv.transpose()).norm();
        let spectral_radius = omega_max + c_norm;
        let modes = (self.c.amax() == 0.0).then_some(undamped);
        StateSpace {
            a,
            b,
            spectral_radius,
            modes,
        }
    }

    /// Undamped natural frequencies ω_n,i (rad/s, ascending) from (K − ω² M) Φ = 0 (Eq. 2).
    ///
    /// ```
    /// use psc::{plant::Plant, problem::PlantSpec};
    /// // Two unit masses, springs 1–1–1: K = [[2, −1], [−1, 2]], ω² = 1 and 3.
    /// let plant = Plant::from_spec(&PlantSpec::Matrices {
    ///     m: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
    ///     c: None,
    ///     k: vec![vec![2.0, -1.0], vec![-1.0, 2.0]],
    ///     b: vec![1.0, 0.0],
    /// }).unwrap();
    /// let w = plant.linear().natural_frequencies();
    /// assert!((w[0] - 1.0).abs() < 1e-12 && (w[1] - 3f64.sqrt()).abs() < 1e-12);
    /// ```
    pub fn natural_frequencies(&self) -> Vec<f64> {
        self.undamped_modes().omega
    }

    /// Mass-normalised undamped modes, ascending: the symmetric problem L⁻¹ K L⁻ᵀ = U Λ Uᵀ
    /// with M = L Lᵀ gives Φ = L⁻ᵀ U.
    pub fn undamped_modes(&self) -> UndampedModes {
        self.modes_from(&inverse_factor(&self.cholesky()))
    }

    /// M = L Lᵀ (M is validated symmetric positive definite).
    fn cholesky(&self) -> nalgebra::Cholesky<f64, nalgebra::Dyn> {
        self.m
            .clone()
            .cholesky()
            .expect("M is validated positive definite")
    }

    /// The undamped modes from L⁻¹ (see [`LinearModel::undamped_modes`]).
    fn modes_from(&self, linv: &DMatrix<f64>) -> UndampedModes {
        let n = self.coordinates();
        let ks = linv * &self.k * linv.transpose();
        let eig = ((&ks + ks.transpose()) * 0.5).symmetric_eigen();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let all = linv.transpose() * &eig.eigenvectors;
        let mut shapes = DMatrix::zeros(n, n);
        let mut omega = Vec::with_capacity(n);
        for (k, &i) in order.iter().enumerate() {
            shapes.set_column(k, &all.column(i));
            omega.push(eig.eigenvalues[i].max(0.0).sqrt());
        }
        let participation = (shapes.transpose() * &self.b).iter().copied().collect();
        UndampedModes {
            omega,
            shapes,
            participation,
        }
    }
}

/// L⁻¹ of a Cholesky factor (lower triangular, invertible for a positive definite M).
fn inverse_factor(chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>) -> DMatrix<f64> {
    chol.l()
        .try_inverse()
        .expect("Cholesky factor of a positive definite M is invertible")
}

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
    arrow_pivot: f64,
    /// The per-mode constants of Eq. 18, in mode order.
    mode_terms: Vec<ModeTerms>,
    linear: LinearModel,
}

/// The constant products of mode i in Eq. 18b, formed once per plant (each the same
/// floating-point product the right-hand side formed per evaluation before).
#[derive(Debug, Clone, Copy)]
struct ModeTerms {
    /// m_i
    mass: f64,
    /// ω_i²
    omega2: f64,
    /// 2 ζ ω_i
    zeta2_omega: f64,
    /// l_i m_i
    lever_mass: f64,
    /// l_i
    lever: f64,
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
        }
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

/// The tank rebuilt with liquid depth h(1 + depth_factor) and cable length l(1 + cable_factor)
/// (relative changes; a zero factor leaves its parameter bit for bit as it is). The one
/// tank perturbation of psc: robust objectives sample their bands with it.
pub fn perturbed_tank(t: &TankPlant, depth_factor: f64, cable_factor: f64) -> Plant {
    let mut p = t.params.clone();
    p.depth *= 1.0 + depth_factor;
    p.cable_length *= 1.0 + cable_factor;
    Plant::Tank(TankPlant::new(p))
}

/// The plant as the rest of psc sees it.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // built once per problem, never copied in hot loops
pub enum Plant {
    /// A suspended liquid tank (nonlinear Eq. 18, linear Eq. 19).
    Tank(TankPlant),
    /// A linear model given by its matrices.
    Matrices(LinearModel),
    /// Decoupled modes ψ̈ + 2ζωψ̇ + ω²ψ = p ü.
    Modal {
        /// ω of each mode (rad/s).
        frequencies: Vec<f64>,
        /// The diagonal model.
        linear: LinearModel,
    },
}

/// Why a linear model has no positive stiffness ([`Plant::stiffness_fault`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum StiffnessFault {
    /// An entry of M, C, K or B is not finite (the scales overflow f64).
    NonFinite,
    /// M or K is not positive definite.
    NotPositiveDefinite,
    /// Natural frequency k is not finite and > 0.
    Frequency(usize, f64),
}

impl Plant {
    /// Builds the design plant from a validated spec.
    ///
    /// ```
    /// use psc::plant::Plant;
    /// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
    /// let problem = psc::problem::load_problem(&text).unwrap();
    /// let Plant::Tank(tank) = Plant::from_spec(&problem.plant).unwrap() else { unreachable!() };
    /// // First lateral sloshing mode of the rectangular tank: ω² = g k tanh(k h), k = π/W.
    /// let k = std::f64::consts::PI / 0.25;
    /// assert!((tank.lateral_frequencies[0] - (9.81 * k * (k * 0.025).tanh()).sqrt()).abs() < 1e-12);
    /// // The coupled swing and sloshing frequencies (Eq. 2), as results/paper-table3.json records.
    /// let w = Plant::Tank(tank).vib_frequencies();
    /// assert!((w[0] - 3.796737521815259).abs() < 1e-9 && (w[1] - 7.6930732995818625).abs() < 1e-9);
    /// ```
    pub fn from_spec(spec: &PlantSpec) -> Result<Plant, InputError> {
        Ok(match spec {
            PlantSpec::SuspendedTank {
                container,
                liquid,
                cable_length,
                gravity,
                modes,
            } => Plant::Tank(TankPlant::new(TankParams {
                width: container.width,
                height: container.height,
                container_mass: container.mass,
                container_inertia: container.inertia,
                depth: liquid.depth,
                density: liquid.density,
                damping_ratio: liquid.damping_ratio,
                cable_length: *cable_length,
                gravity: *gravity,
                modes: *modes,
            })),
            PlantSpec::Matrices { m, c, k, b } => {
                let n = b.len();
                let mat = |rows: &Vec<Vec<f64>>| DMatrix::from_fn(n, n, |i, j| rows[i][j]);
                Plant::Matrices(LinearModel {
                    m: mat(m),
                    c: c.as_ref().map(mat).unwrap_or_else(|| DMatrix::zeros(n, n)),
                    k: mat(k),
                    b: DVector::from_column_slice(b),
                })
            }
            PlantSpec::Modal {
                frequencies,
                damping_ratios,
                participation,
            } => {
                let n = frequencies.len();
                let z = |i: usize| damping_ratios.as_ref().map_or(0.0, |d| d[i]);
                let p = |i: usize| participation.as_ref().map_or(1.0, |p| p[i]);
                Plant::Modal {
                    frequencies: frequencies.clone(),
                    linear: LinearModel {
                        m: DMatrix::identity(n, n),
                        c: DMatrix::from_fn(n, n, |i, j| {
                            if i == j {
                                2.0 * z(i) * frequencies[i]
                            } else {
                                0.0
                            }
                        }),
                        k: DMatrix::from_fn(n, n, |i, j| {
                            if i == j { frequencies[i].powi(2) } else { 0.0 }
                        }),
                        b: DVector::from_fn(n, |i, _| p(i)),
                    },
                }
            }
        })
    }

    /// The simulated plant: the design plant with `simulation.modes` / `damping_ratio` applied.
    pub(crate) fn simulation_plant(&self, sim: &SimulationSpec) -> Plant {
        match self {
            Plant::Tank(t) => {
                let mut p = t.params.clone();
                if let Some(n) = sim.modes {
                    p.modes = n;
                }
                if let Some(z) = sim.damping_ratio {
                    p.damping_ratio = z;
                }
                Plant::Tank(TankPlant::new(p))
            }
            other => other.clone(),
        }
    }

    /// The linear model M, C, K, B.
    pub fn linear(&self) -> &LinearModel {
        match self {
            Plant::Tank(t) => &t.linear,
            Plant::Matrices(l) => l,
            Plant::Modal { linear, .. } => linear,
        }
    }

    /// Number of coordinates N.
    pub fn coordinates(&self) -> usize {
        self.linear().coordinates()
    }

    /// Whether a nonlinear model exists (only the tank's Eq. 18).
    pub(crate) fn has_nonlinear_model(&self) -> bool {
        matches!(self, Plant::Tank(_))
    }

    /// Frequencies used to weight velocities in the vibration amplitude (Eq. 25): the coupled
    /// natural frequencies (ascending) for tanks and matrices, each mode's own ω for modal plants.
    pub fn vib_frequencies(&self) -> Vec<f64> {
        match self {
            Plant::Modal { frequencies, .. } => frequencies.clone(),
            _ => self.linear().natural_frequencies(),
        }
    }

    /// Whether the linear model has positive stiffness: finite entries, M and K positive
    /// definite and every natural frequency finite and > 0 (what a rest-to-rest design and
    /// Eq. 25 need).
    pub(crate) fn has_positive_stiffness(&self) -> bool {
        self.stiffness_fault().is_none()
    }

    /// What keeps the linear model from positive stiffness, if anything (the one diagnosis
    /// behind [`Plant::has_positive_stiffness`] and the input bounds' messages).
    pub(crate) fn stiffness_fault(&self) -> Option<StiffnessFault> {
        let l = self.linear();
        let finite = |m: &DMatrix<f64>| m.iter().all(|x| x.is_finite());
        if !(finite(&l.m) && finite(&l.k) && finite(&l.c) && l.b.iter().all(|x| x.is_finite())) {
            return Some(StiffnessFault::NonFinite);
        }
        if l.k.clone().cholesky().is_none() || l.m.clone().cholesky().is_none() {
            return Some(StiffnessFault::NotPositiveDefinite);
        }
        let w = self.vib_frequencies();
        w.iter()
            .position(|x| !(x.is_finite() && *x > 0.0))
            .map(|k| StiffnessFault::Frequency(k, w[k]))
    }

    /// Damping ratio of each coordinate for the envelope amplitude: a modal plant's own; a
    /// tank's liquid damping for each q_i and 0 for θ (the pendulum is undamped); for `matrices`
    /// the coordinate's own C_kk / (2 sqrt(K_kk M_kk)), capped below 1.
    pub(crate) fn vib_damping_ratios(&self) -> Vec<f64> {
        match self {
            Plant::Tank(t) => {
                let mut z = vec![t.params.damping_ratio; t.params.modes + 1];
                z[0] = 0.0;
                z
            }
            Plant::Modal {
                frequencies,
                linear,
            } => (0..frequencies.len())
                .map(|k| linear.c[(k, k)] / (2.0 * frequencies[k]))
                .collect(),
            Plant::Matrices(l) => (0..l.coordinates())
                .map(|k| {
                    (l.c[(k, k)] / (2.0 * (l.k[(k, k)] * l.m[(k, k)]).sqrt())).clamp(0.0, 0.999)
                })
                .collect(),
        }
    }

    /// Weights of each coordinate in Eq. 25: 1 for θ, 1/h for each q_i of a tank; 1 otherwise.
    pub(crate) fn vib_weights(&self) -> Vec<f64> {
        match self {
            Plant::Tank(t) => {
                let mut w = vec![1.0 / t.params.depth; t.params.modes + 1];
                w[0] = 1.0;
                w
            }
            _ => vec![1.0; self.coordinates()],
        }
    }

    /// Nonlinear right-hand side ẋ = f(x, ü): Eq. 18a/18b for a tank, Eq. 1 otherwise.
    #[inline]
    pub(crate) fn nonlinear_rhs(&self, ss: &StateSpace, x: &[f64], acc: f64, dx: &mut [f64]) {
        match self {
            Plant::Tank(t) => tank_rhs(t, x, acc, dx),
            _ => linear_rhs(ss, x, acc, dx),
        }
    }
}

/// ẋ = A x + b ü.
pub(crate) fn linear_rhs(ss: &StateSpace, x: &[f64], acc: f64, dx: &mut [f64]) {
    let n = x.len();
    for (i, d) in dx.iter_mut().enumerate() {
        let row = ss.a.row(i);
        let mut s = ss.b[i] * acc;
        for j in 0..n {
            s += row[j] * x[j];
        }
        *d = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
