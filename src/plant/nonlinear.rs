//! The tank's nonlinear Eq. 18 as a right-hand side: one tank (`tank_rhs`) and [`LANES`] tanks
//! side by side ([`TankLanes`], each lane bit for bit the scalar arithmetic).

use super::{Plant, TankPlant};

/// Eq. 18a/18b solved for θ̈ and q̈_i: the mass matrix is an arrowhead
/// [[I_eq + Σ m q², −m lᵀ], [−m l, diag(m)]], eliminated in O(n).
pub(super) fn tank_rhs(t: &TankPlant, x: &[f64], acc: f64, dx: &mut [f64]) {
    let n = t.params.modes;
    let g = t.params.gravity;
    let (pos, vel) = x.split_at(n + 1);
    let (dpos, dvel) = dx.split_at_mut(n + 1);
    let (q, dq) = (&pos[1..], &vel[1..]);
    let th = pos[0];
    let dth = vel[0];
    let dth2 = dth * dth;
    let (s, c) = crate::numeric::sin_cos(th);
    let (mut sum_mq, mut sum_mqq, mut sum_mqdq, mut sum_lmr) = (0.0, 0.0, 0.0, 0.0);
    let common = g * s - acc * c;
    let ddq = &mut dvel[1..];
    for (((m, &q), &dq), ddq) in t.mode_terms.iter().zip(q).zip(dq).zip(ddq.iter_mut()) {
        let mq = m.mass * q;
        sum_mq += mq;
        sum_mqq += mq * q;
        sum_mqdq += mq * dq;
        // ρ_i = r_i / m_i of Eq. 18b, so that q̈_i = ρ_i + l_i θ̈
        let rho = common - m.zeta2_omega * dq - (m.omega2 - dth2) * q;
        sum_lmr += m.lever_mass * rho;
        *ddq = rho; // completed below once θ̈ is known
    }
    let r_th =
        t.m_l * acc * c - 2.0 * sum_mqdq * dth - (t.m_l * g - acc * sum_mq) * s + sum_mq * g * c;
    // (I_eq + Σ m q² − Σ m l²) θ̈ = r_θ + Σ l_i r_i
    let ddth = (r_th + sum_lmr) / (t.arrow_pivot + sum_mqq);
    dpos[0] = dth;
    dvel[0] = ddth;
    for (((dq_out, &dq), ddq), m) in dpos[1..]
        .iter_mut()
        .zip(dq)
        .zip(dvel[1..].iter_mut())
        .zip(&t.mode_terms)
    {
        *dq_out = dq;
        *ddq += m.lever * ddth;
    }
}

/// How many tanks [`TankLanes`] (and the side-by-side integrator of `sim`) carry at once.
pub(crate) const LANES: usize = 4;

/// One value per lane: an explicit 4-wide vector (two SSE2 registers on plain x86-64), whose
/// +, −, ×, ÷ are lane by lane the IEEE operations of `f64` (no fused multiply-add), so a lane
/// is bit for bit the scalar arithmetic. Explicit because LLVM vectorised `[f64; 4]` loops
/// across coordinates instead of lanes (gathers in the stage sums).
pub(crate) type Lanes = wide::f64x4;

/// [`LANES`] tanks of the same mode count side by side: Eq. 18 of each, lane l the arithmetic
/// of [`tank_rhs`] on tank l operation for operation (so each lane is bit for bit the scalar
/// result), laid out [coordinate] of [`Lanes`] so that the lanes' chains run in one register.
pub(crate) struct TankLanes {
    modes: usize,
    gravity: Lanes,
    m_l: Lanes,
    arrow_pivot: Lanes,
    /// Per mode: m, ω², 2ζω, l·m, l of every lane.
    terms: Vec<[Lanes; 5]>,
}

/// [`crate::numeric::sin_cos`] of every lane: the kernel on all four at once where every
/// |θ| ≤ π/4, lane by lane otherwise.
#[inline]
fn lanes_sin_cos(th: Lanes) -> (Lanes, Lanes) {
    let a = th.to_array();
    if a.iter().all(|&x| crate::numeric::in_kernel_range(x)) {
        crate::numeric::sin_cos_kernel(th)
    } else {
        let sc = a.map(crate::numeric::sin_cos);
        (Lanes::from(sc.map(|v| v.0)), Lanes::from(sc.map(|v| v.1)))
    }
}

impl TankLanes {
    /// None unless every plant is a tank with the same number of modes.
    pub(crate) fn new(plants: [&Plant; LANES]) -> Option<TankLanes> {
        let mut tanks = Vec::with_capacity(LANES);
        for p in plants {
            match p {
                Plant::Tank(t) => tanks.push(t),
                _ => return None,
            }
        }
        let modes = tanks[0].params.modes;
        if tanks.iter().any(|t| t.params.modes != modes) {
            return None;
        }
        let lanes =
            |f: &dyn Fn(&TankPlant) -> f64| Lanes::from(std::array::from_fn(|l| f(tanks[l])));
        let terms = (0..modes)
            .map(|i| {
                [
                    lanes(&|t| t.mode_terms[i].mass),
                    lanes(&|t| t.mode_terms[i].omega2),
                    lanes(&|t| t.mode_terms[i].zeta2_omega),
                    lanes(&|t| t.mode_terms[i].lever_mass),
                    lanes(&|t| t.mode_terms[i].lever),
                ]
            })
            .collect();
        Some(TankLanes {
            modes,
            gravity: lanes(&|t| t.params.gravity),
            m_l: lanes(&|t| t.m_l),
            arrow_pivot: lanes(&|t| t.arrow_pivot),
            terms,
        })
    }

    /// ẋ of every lane: `x[k]` holds coordinate k of every lane's state, `acc` their ü.
    #[inline]
    pub(crate) fn rhs(&self, x: &[Lanes], acc: Lanes, dx: &mut [Lanes]) {
        let n = self.modes;
        let g = self.gravity;
        let (pos, vel) = x.split_at(n + 1);
        let (dpos, dvel) = dx.split_at_mut(n + 1);
        let (th, dth) = (pos[0], vel[0]);
        let dth2 = dth * dth;
        let (s, c) = lanes_sin_cos(th);
        let zero = Lanes::ZERO;
        let (mut sum_mq, mut sum_mqq, mut sum_mqdq, mut sum_lmr) = (zero, zero, zero, zero);
        let common = g * s - acc * c;
        for (i, &[mass, omega2, zeta2_omega, lever_mass, _]) in self.terms.iter().enumerate() {
            let (q, dq) = (pos[1 + i], vel[1 + i]);
            let mq = mass * q;
            sum_mq += mq;
            sum_mqq += mq * q;
            sum_mqdq += mq * dq;
            let rho = common - zeta2_omega * dq - (omega2 - dth2) * q;
            sum_lmr += lever_mass * rho;
            dvel[1 + i] = rho;
        }
        let m_l = self.m_l;
        let r_th =
            m_l * acc * c - Lanes::splat(2.0) * sum_mqdq * dth - (m_l * g - acc * sum_mq) * s
                + sum_mq * g * c;
        let ddth = (r_th + sum_lmr) / (self.arrow_pivot + sum_mqq);
        dpos[0] = dth;
        dvel[0] = ddth;
        for (i, t) in self.terms.iter().enumerate() {
            dpos[1 + i] = vel[1 + i];
            dvel[1 + i] += t[4] * ddth;
        }
    }
}
