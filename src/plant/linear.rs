//! The linear model every plant yields: M Θ̈ + C Θ̇ + K Θ = B ü (Eq. 1), its first-order form
//! ẋ = A x + b ü and its undamped modes (Eq. 2–4).

use nalgebra::{DMatrix, DVector};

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

impl LinearModel {
    /// Number of coordinates N (Θ has N entries, the state 2N).
    pub fn coordinates(&self) -> usize {
        self.b.len()
    }

    /// The model with every natural frequency scaled by `s`: K → s² K, C → s C (same mode
    /// shapes and damping ratios).
    pub fn scaled(&self, s: f64) -> LinearModel {
        LinearModel {
            m: self.m.clone(),
            c: &self.c * s,
            k: &self.k * (s * s),
            b: self.b.clone(),
        }
    }

    /// The entries of M, C, K and B in one list, after N (a [`super::PlantKey`]'s values).
    pub(super) fn key_values(&self) -> Vec<f64> {
        let mut v = vec![self.coordinates() as f64];
        for m in [&self.m, &self.c, &self.k] {
            v.extend(m.iter());
        }
        v.extend(self.b.iter());
        v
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
    /// use psc::internals::{plant::Plant, problem::PlantSpec};
    /// // Two unit masses, springs 1–1–1: K = [[2, −1], [−1, 2]], ω² = 1 and 3.
    /// let plant = Plant::from_spec(&PlantSpec::Matrices {
    ///     m: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
    ///     c: None,
    ///     k: vec![vec![2.0, -1.0], vec![-1.0, 2.0]],
    ///     b: vec![1.0, 0.0],
    /// });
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
