//! The tank's nonlinear Eq. 18 as a right-hand side, one routine ([`eq18`]) generic over the
//! lane type: one tank (`tank_rhs`, `f64`) or several side by side ([`TankLanes`], each lane
//! bit for bit the scalar arithmetic, since the lanes' operations are those of `f64`).

use super::{Plant, TankPlant};
use crate::numeric::lanes::Lane;

/// The constants of Eq. 18 of one tank, or of every lane: g, m l, the arrow's pivot
/// I_eq − Σ m l², and per mode m, ω², 2ζω, l·m, l.
struct Eq18<V, T> {
    gravity: V,
    m_l: V,
    arrow_pivot: V,
    modes: usize,
    /// Mode i's m, ω², 2ζω, l·m, l.
    terms: T,
}

/// Eq. 18a/18b solved for θ̈ and q̈_i: the mass matrix is an arrowhead
/// [[I_eq + Σ m q², −m lᵀ], [−m l, diag(m)]], eliminated in O(n). `x[k]` holds coordinate
/// k (of every lane), `acc` the ü.
#[inline(always)]
fn eq18<V: Lane, T: Fn(usize) -> [V; 5]>(p: &Eq18<V, T>, x: &[V], acc: V, dx: &mut [V]) {
    let n = p.modes;
    let g = p.gravity;
    let (pos, vel) = x.split_at(n + 1);
    let (dpos, dvel) = dx.split_at_mut(n + 1);
    let (th, dth) = (pos[0], vel[0]);
    let dth2 = dth * dth;
    let (s, c) = th.sin_cos();
    let zero = V::from(0.0);
    let (mut sum_mq, mut sum_mqq, mut sum_mqdq, mut sum_lmr) = (zero, zero, zero, zero);
    let common = g * s - acc * c;
    for i in 0..n {
        let [mass, omega2, zeta2_omega, lever_mass, _] = (p.terms)(i);
        let (q, dq) = (pos[1 + i], vel[1 + i]);
        let mq = mass * q;
        sum_mq += mq;
        sum_mqq += mq * q;
        sum_mqdq += mq * dq;
        // ρ_i = r_i / m_i of Eq. 18b, so that q̈_i = ρ_i + l_i θ̈
        let rho = common - zeta2_omega * dq - (omega2 - dth2) * q;
        sum_lmr += lever_mass * rho;
        dvel[1 + i] = rho; // completed below once θ̈ is known
    }
    let m_l = p.m_l;
    let r_th = m_l * acc * c - V::from(2.0) * sum_mqdq * dth - (m_l * g - acc * sum_mq) * s
        + sum_mq * g * c;
    // (I_eq + Σ m q² − Σ m l²) θ̈ = r_θ + Σ l_i r_i
    let ddth = (r_th + sum_lmr) / (p.arrow_pivot + sum_mqq);
    dpos[0] = dth;
    dvel[0] = ddth;
    dpos[1..].copy_from_slice(&vel[1..]);
    for i in 0..n {
        dvel[1 + i] += (p.terms)(i)[4] * ddth;
    }
}

/// Mode i's constants of Eq. 18b in the order of [`Eq18::terms`].
#[inline]
fn mode_terms(t: &TankPlant, i: usize) -> [f64; 5] {
    let m = &t.mode_terms[i];
    [m.mass, m.omega2, m.zeta2_omega, m.lever_mass, m.lever]
}

/// [`eq18`] of one tank.
pub(super) fn tank_rhs(t: &TankPlant, x: &[f64], acc: f64, dx: &mut [f64]) {
    let p = Eq18 {
        gravity: t.params.gravity,
        m_l: t.m_l,
        arrow_pivot: t.arrow_pivot,
        modes: t.params.modes,
        terms: |i| mode_terms(t, i),
    };
    eq18(&p, x, acc, dx);
}

/// Tanks of the same mode count side by side, one per lane of `V`: [`eq18`] of each, laid out
/// [coordinate] of `V` so that the lanes' chains run in one register.
pub(crate) struct TankLanes<V> {
    gravity: V,
    m_l: V,
    arrow_pivot: V,
    /// Per mode: m, ω², 2ζω, l·m, l of every lane.
    terms: Vec<[V; 5]>,
}

impl<V: Lane> TankLanes<V> {
    /// None unless there is one plant per lane, every one a tank with the same number of modes.
    #[inline(always)]
    pub(crate) fn new(plants: &[&Plant]) -> Option<TankLanes<V>> {
        if plants.len() != V::WIDTH {
            return None;
        }
        let mut tanks = Vec::with_capacity(V::WIDTH);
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
        let lanes = |f: &dyn Fn(&TankPlant) -> f64| V::from_fn(|l| f(tanks[l]));
        let terms = (0..modes)
            .map(|i| std::array::from_fn(|k| V::from_fn(|l| mode_terms(tanks[l], i)[k])))
            .collect();
        Some(TankLanes {
            gravity: lanes(&|t| t.params.gravity),
            m_l: lanes(&|t| t.m_l),
            arrow_pivot: lanes(&|t| t.arrow_pivot),
            terms,
        })
    }

    /// ẋ of every lane: `x[k]` holds coordinate k of every lane's state, `acc` their ü.
    #[inline(always)]
    pub(crate) fn rhs(&self, x: &[V], acc: V, dx: &mut [V]) {
        let p = Eq18 {
            gravity: self.gravity,
            m_l: self.m_l,
            arrow_pivot: self.arrow_pivot,
            modes: self.terms.len(),
            terms: |i| self.terms[i],
        };
        eq18(&p, x, acc, dx);
    }
}
