//! End states of one command on many tanks side by side: one [`Stepper`] over lanes of the
//! widest register the CPU has (`numeric::lanes`: eight lanes with AVX-512, four with AVX or
//! the portable vectors), each lane bit for bit the one-by-one [`integrate_final`](super::integrate_final).

use super::stepper::Stepper;
use super::{SimError, SimOptions, simulate_final};
use crate::command::Command;
use crate::numeric::lanes::{self, Lane, Width, WithLanes};
use crate::plant::{Plant, StateSpace, TankLanes};

/// The most simulations [`simulate_final_many`] runs side by side (the widest register's
/// lanes); callers group their points by it.
pub(crate) const LANES: usize = lanes::MAX_WIDTH;

/// The end states of one command on `V::WIDTH` tanks of equal mode count: each bit for bit
/// [`integrate_final`](super::integrate_final)'s (nonlinear). None where the plants cannot share lanes or a lane fails
/// (the caller then runs [`integrate_final`](super::integrate_final) per plant, which reports the failure).
#[inline(always)]
fn integrate_final_lanes<V: Lane>(
    plants: &[&Plant],
    cmd: &Command,
    opts: SimOptions,
) -> Option<Vec<Vec<f64>>> {
    let f = TankLanes::<V>::new(plants)?;
    let dim = 2 * plants[0].coordinates();
    let mut y = vec![V::from(0.0); dim];
    let mut integ = Stepper::<V>::new(dim, opts);
    let mut t = 0.0f64;
    for p in &cmd.pieces {
        for (piece, t0, t1) in [(None, t, p.t0), (Some(p), t.max(p.t0), p.t1)] {
            integ.advance(&f, piece, t0, t1, &mut y).ok()?;
        }
        t = t.max(p.t1);
    }
    let lanes: Vec<[f64; lanes::MAX_WIDTH]> = y.iter().map(|v| v.to_array()).collect();
    Some(
        (0..V::WIDTH)
            .map(|l| lanes.iter().map(|a| a[l]).collect())
            .collect(),
    )
}

impl<V: Lane> super::stepper::Rhs<V> for TankLanes<V> {
    #[inline(always)]
    fn eval(&self, u: V, x: &[V], dx: &mut [V]) {
        self.rhs(x, u, dx);
    }
}

/// [`integrate_final_lanes`] as an operation for [`lanes::dispatch`].
struct Group<'a> {
    plants: &'a [&'a Plant],
    cmd: &'a Command,
    opts: SimOptions,
}

impl WithLanes for Group<'_> {
    type Output = Option<Vec<Vec<f64>>>;
    #[inline(always)]
    fn run<V: Lane>(self) -> Self::Output {
        integrate_final_lanes::<V>(self.plants, self.cmd, self.opts)
    }
}

/// The end state of one command on many plants (`(plant, state space, nonlinear)`): nonlinear
/// tank points side by side in groups of the detected width's lanes ([`super::lane_width`]),
/// bit for bit [`integrate_final`](super::integrate_final) one by one; every other point one
/// by one (the linear closed form where the simulation is linear).
pub fn simulate_final_many(
    points: &[(&Plant, &StateSpace, bool)],
    cmd: &Command,
    opts: SimOptions,
) -> Vec<Result<Vec<f64>, SimError>> {
    simulate_final_many_at(Width::detected(), points, cmd, opts)
}

/// [`simulate_final_many`] at one width. A short last group is padded with copies of its last
/// plant; a group of one runs alone.
fn simulate_final_many_at(
    width: Width,
    points: &[(&Plant, &StateSpace, bool)],
    cmd: &Command,
    opts: SimOptions,
) -> Vec<Result<Vec<f64>, SimError>> {
    let one = |&(plant, ss, nonlinear): &(&Plant, &StateSpace, bool)| {
        simulate_final(plant, ss, cmd, nonlinear, opts)
    };
    let lanes_ok = points.len() > 1
        && points.iter().all(|(p, _, nonlinear)| {
            *nonlinear && p.has_nonlinear_model() && p.is_time_invariant()
        });
    if !lanes_ok {
        return points.iter().map(one).collect();
    }
    let w = width.lanes();
    let mut out = Vec::with_capacity(points.len());
    for group in points.chunks(w) {
        if group.len() == 1 {
            out.push(one(&group[0]));
            continue;
        }
        let plants: Vec<&Plant> = (0..w).map(|l| group[l.min(group.len() - 1)].0).collect();
        let op = Group {
            plants: &plants,
            cmd,
            opts,
        };
        match lanes::dispatch(width, op) {
            Some(states) => out.extend(states.into_iter().take(group.len()).map(Ok)),
            None => out.extend(group.iter().map(one)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{TankParams, TankPlant, perturbed_tank};
    use crate::sim::integrate_final;

    /// Side by side, each lane is bit for bit the one-by-one simulation at every width this
    /// CPU has: tanks of different depths and cable lengths (so the lanes take different step
    /// sequences), damped and undamped, a PSC and TORB, groups of 2 to 17 (padded last
    /// groups); mixed or linear points go one by one.
    #[test]
    fn lanes_match_one_by_one() {
        let base = TankPlant::new(TankParams {
            damping_ratio: 0.01,
            ..TankParams::paper(3)
        });
        let plants: Vec<Plant> = (0..16)
            .map(|i| perturbed_tank(&base, 0.04 * i as f64 - 0.3, 0.3 - 0.06 * i as f64))
            .chain([Plant::Tank(TankPlant::new(TankParams::paper(3)))])
            .collect();
        let ss: Vec<StateSpace> = plants.iter().map(|p| p.linear().state_space()).collect();
        let lim = crate::problem::Limits {
            distance: 0.6,
            max_velocity: 0.3,
            max_acceleration: 0.9,
            max_jerk: None,
        };
        let cmds = [
            Command::psc(&[0.4, -0.3, 0.2, 0.1, -0.05, 0.02], 1.3, 0.7),
            crate::command::torb(&lim),
        ];
        let opts = SimOptions::default();
        let widths: Vec<Width> = [Width::Portable, Width::Avx, Width::Avx512]
            .into_iter()
            .filter(|w| w.available())
            .collect();
        assert!(widths.contains(&Width::detected()));
        for cmd in &cmds {
            let alone: Vec<Vec<f64>> = plants
                .iter()
                .zip(&ss)
                .map(|(p, s)| integrate_final(p, s, cmd, true, opts).unwrap())
                .collect();
            for &width in &widths {
                // The side-by-side route itself runs (it is not the one-by-one fallback).
                let refs: Vec<&Plant> = plants[..width.lanes()].iter().collect();
                let op = Group {
                    plants: &refs,
                    cmd,
                    opts,
                };
                let side = lanes::dispatch(width, op).expect("lanes ran");
                assert_eq!(side, alone[..width.lanes()].to_vec(), "{width:?}");
                for count in [2, 3, 4, 5, 9, 10, 17] {
                    let pts: Vec<_> = (0..count).map(|i| (&plants[i], &ss[i], true)).collect();
                    let many = simulate_final_many_at(width, &pts, cmd, opts);
                    for (i, x) in many.iter().enumerate() {
                        assert_eq!(x.as_ref().unwrap(), &alone[i], "{width:?} {count} {i}");
                    }
                }
                let linear: Vec<_> = (0..3).map(|i| (&plants[i], &ss[i], i != 1)).collect();
                let many = simulate_final_many_at(width, &linear, cmd, opts);
                for ((p, s, nl), x) in linear.iter().zip(many) {
                    assert_eq!(x.unwrap(), simulate_final(p, s, cmd, *nl, opts).unwrap());
                }
            }
        }
    }
}
