//! The simulator flies a pendulum's hoist (issue 22 item 5): psc's nonlinear and linear runs on
//! a hoisting pendulum against a classical RK4 written here, of
//! l θ̈ + 2 l̇ θ̇ + 2ζ√(g/l) l θ̇ + g sin θ = ü cos θ with l(t) the quintic or the linear ramp
//! written out below (not psc's profile); a zero-rate hoist is no hoist, bit for bit; and an
//! exact fixed-length command flown on the hoisted pendulum leaves a residual, measured
//! against TORB's.

use psc::internals::command::{Command, Piece};
use psc::internals::plant::{PendulumPlant, Plant};
use psc::internals::problem::{HoistSpec, PlantSpec};
use psc::internals::sim::{SimOptions, integrate_final, simulate, vib_amp};
use std::f64::consts::PI;

#[path = "support/hoisted_pendulum.rs"]
mod hoisted_pendulum;
use hoisted_pendulum::{Case, G, hoist, length};

/// 0.3 m → 0.6 m, smooth, over the whole manoeuvre, undamped.
fn lowering() -> Case {
    Case::lowering()
}

fn tight() -> SimOptions {
    SimOptions {
        rtol: 1e-12,
        atol: 1e-14,
        ..SimOptions::default()
    }
}

fn cases() -> Vec<Case> {
    vec![
        lowering(),
        // raising, linear ramp inside the manoeuvre (two kinks), damped
        Case {
            l0: 0.6,
            l1: 0.3,
            zeta: 0.03,
            start: 0.15,
            duration: 0.6,
            smooth: false,
        },
    ]
}

fn commands() -> Vec<Command> {
    vec![
        // steps (jumps of ü) with a free (ü = 0) cruise in the middle
        Command::from_steps(&[(0.0, 1.5), (0.5, -1.5), (1.5, -1.5), (2.0, 1.5)]),
        // a polynomial PSC
        Command::psc(&[0.6, -0.3, 0.2, 0.1], 1.1, 0.4),
    ]
}

/// psc's sampled run, its free-step end state and its end state without samples (linear: the
/// LTV integrator) of `plant` under every command match `rk4`, nonlinear and linear, to 1e-10
/// (about 1e-12 is seen: RK4 at 1e-4 s, psc at rtol 1e-12).
fn assert_matches_rk4(plant: &Plant, rk4: impl Fn(&Command, bool) -> Vec<f64>, what: &str) {
    use psc::internals::sim::simulate_final_many;
    let ss = plant.linear().state_space();
    let mut worst = 0.0f64;
    for (jc, cmd) in commands().iter().enumerate() {
        for nonlinear in [true, false] {
            let want = rk4(cmd, nonlinear);
            let tr = simulate(plant, &ss, cmd, nonlinear, tight()).unwrap();
            let free = integrate_final(plant, &ss, cmd, nonlinear, tight()).unwrap();
            let end = simulate_final_many(&[(plant, &ss, nonlinear)], cmd, tight())
                .pop()
                .unwrap()
                .unwrap();
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 1e-2, "{what}, command {jc}: it swings");
            for (route, got) in [
                ("sampled", &tr.final_state),
                ("free", &free),
                ("final", &end),
            ] {
                let d = max_diff(got, &want);
                worst = worst.max(d);
                assert!(
                    d < 1e-10,
                    "{what}, command {jc}, nonlinear {nonlinear}, {route}: {d:e}\n{got:?}\n{want:?}"
                );
            }
        }
    }
    eprintln!("{what}: psc against the RK4, at most {worst:e}");
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// psc's runs on the hoisting pendulum match the RK4.
#[test]
fn hoisted_pendulum_matches_rk4() {
    for (ic, case) in cases().iter().enumerate() {
        let plant = case.plant();
        let ss = plant.linear().state_space();
        assert_matches_rk4(
            &plant,
            |c, nl| case.rk4(c, nl).to_vec(),
            &format!("pendulum {ic}"),
        );
        // The hoist matters: a fixed pendulum ends elsewhere.
        let fixed: Plant = PendulumPlant::new(case.l0, G, case.zeta).into();
        let fss = fixed.linear().state_space();
        let cmd = &commands()[0];
        let a = integrate_final(&fixed, &fss, cmd, true, tight()).unwrap();
        let b = integrate_final(&plant, &ss, cmd, true, tight()).unwrap();
        assert!((a[0] - b[0]).abs() + (a[1] - b[1]).abs() > 1e-3);
    }
}

/// A hoist to the pendulum's own length (zero rate) is no hoist, bit for bit, through the
/// problem schema too.
#[test]
fn zero_rate_hoist_is_no_hoist_bit_for_bit() {
    assert_zero_rate_is_no_hoist(|hoist| PlantSpec::Pendulum {
        cable_length: 0.45,
        gravity: G,
        damping_ratio: 0.02,
        hoist,
    });
}

/// The plant of `spec` with a zero-rate hoist (to its own cable length 0.45 m, a linear
/// window) is the plant without one: same key, identical sampled states, end states and step
/// counts, nonlinear and linear.
fn assert_zero_rate_is_no_hoist(spec: impl Fn(Option<HoistSpec>) -> PlantSpec) {
    use psc::internals::problem::HoistShapeSpec;
    use psc::internals::sim::integrate_final_counted;
    let none = Plant::from_spec(&spec(None));
    let zero = Plant::from_spec(&spec(Some(HoistSpec {
        to: 0.45,
        start: 0.1,
        duration: 0.5,
        shape: HoistShapeSpec::Linear,
    })));
    assert!(zero.is_time_invariant());
    assert_eq!(none.key(), zero.key());
    let ss = none.linear().state_space();
    for cmd in commands() {
        for nonlinear in [true, false] {
            let a = simulate(&none, &ss, &cmd, nonlinear, tight()).unwrap();
            let b = simulate(&zero, &ss, &cmd, nonlinear, tight()).unwrap();
            assert_eq!(a.states, b.states);
            assert_eq!(a.final_state, b.final_state);
            assert_eq!((a.steps, a.rejected), (b.steps, b.rejected));
            assert_eq!(
                integrate_final_counted(&none, &ss, &cmd, nonlinear, tight()).unwrap(),
                integrate_final_counted(&zero, &ss, &cmd, nonlinear, tight()).unwrap()
            );
        }
    }
}

/// An exact fixed-length command (its acceleration and deceleration each last one period
/// 2π/ω(l₀), so the fixed pendulum ends at rest) flown on the hoisted pendulum leaves a
/// residual: measured against TORB's of the same move (both flown on the same hoisted
/// plant, each hoisting over its own T), and by the RK4 as the second route.
#[test]
fn fixed_length_command_leaves_a_residual_on_the_hoist() {
    let case = lowering();
    let plant = case.plant();
    let ss = plant.linear().state_space();
    let fixed: Plant = PendulumPlant::new(case.l0, G, 0.0).into();
    let fss = fixed.linear().state_space();
    // d = 0.6 m at a_max = 0.9 m/s²: TORB with v_max = 0.3 m/s accelerates for 1/3 s.
    let (a, v) = (0.9, 0.3);
    let torb = Command::from_steps(&[(0.0, a), (v / a, -a), (0.6 / v, -a), (0.6 / v + v / a, a)]);
    // The period-long design: the same cruise speed v, reached with a = v / P.
    let p = 2.0 * PI / (G / case.l0).sqrt();
    let ad = v / p;
    let design = Command::from_steps(&[(0.0, ad), (p, -ad), (0.6 / v, -ad), (0.6 / v + p, ad)]);
    let on_fixed = vib_amp(
        &fixed,
        &integrate_final(&fixed, &fss, &design, false, tight()).unwrap(),
    );
    let torb_fixed = vib_amp(
        &fixed,
        &integrate_final(&fixed, &fss, &torb, false, tight()).unwrap(),
    );
    assert!(
        on_fixed < 1e-8 * torb_fixed,
        "{on_fixed:e} vs {torb_fixed:e}"
    );
    let res = |cmd: &Command| {
        let x = integrate_final(&plant, &ss, cmd, false, tight()).unwrap();
        let y = case.rk4(cmd, false);
        assert!((x[0] - y[0]).abs() < 1e-8 && (x[1] - y[1]).abs() < 1e-8);
        // Eq. 25 at the end length: ω(l_end) weights the rate.
        let w = (G / case.l1).sqrt();
        assert!((vib_amp(&plant, &x) - x[0].hypot(x[1] / w)).abs() < 1e-14);
        x[0].hypot(x[1] / w)
    };
    let (r_design, r_torb) = (res(&design), res(&torb));
    let ratio = r_design / r_torb;
    eprintln!(
        "fixed-length design on the hoist: {r_design:e} rad, TORB {r_torb:e} rad, {:.3} %",
        100.0 * ratio
    );
    // About 22 % of TORB's (the RK4 above checks both end states to 1e-8).
    assert!((0.1..0.4).contains(&ratio), "{ratio:e}");
}

/// End to end: on a problem whose pendulum lowers from 0.3 m to 0.6 m, the designs are made at
/// l(0) (exact there: their check passes) and flown with TORB on the hoist; the reported Vib%
/// is the RK4's nonlinear residual of each (over its own T) relative to TORB's, ω at l_end.
#[test]
fn designs_at_the_start_length_fly_on_the_hoist() {
    use psc::internals::problem::load_problem;
    use psc::internals::result::DesignStatus;
    use psc::internals::run::run_problem;
    let text = r#"{ "name": "hoist-flight",
      "plant": {"kind": "pendulum", "cable_length": 0.3, "hoist": {"to": 0.6}},
      "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
      "designs": [{"label": "unsmooth", "smoothness": "unsmooth", "tau": "min", "hoist": "start"},
                  {"label": "smooth", "smoothness": "smooth", "tau": "min", "hoist": "start"}] }"#;
    let problem = load_problem(text).unwrap();
    let r = run_problem(&problem).unwrap();
    let case = lowering();
    let w_end = (G / case.l1).sqrt();
    let amp = |x: [f64; 2]| x[0].hypot(x[1] / w_end);
    let torb = psc::internals::command::torb(&problem.limits);
    let torb_nl = amp(case.rk4(&torb, true));
    for d in &r.designs {
        assert_eq!(d.status, DesignStatus::Ok, "{}: {:?}", d.label, d.reason);
        let c = d.basis_coefficients.as_ref().unwrap();
        let cmd = Command::psc(c, d.tau.unwrap(), d.cruise_time.unwrap());
        let pct = 100.0 * amp(case.rk4(&cmd, true)) / torb_nl;
        let reported = d.metrics.as_ref().unwrap().vib_pct_of_torb;
        eprintln!(
            "{}: Vib% on the hoist {pct:.6} here, {reported:.6} reported",
            d.label
        );
        assert!(
            (pct - reported).abs() < 1e-5 * pct,
            "{}: {pct} vs {reported}",
            d.label
        );
        // A fixed-length design leaves a real residual on the hoist (≈ 26 % of TORB's).
        assert!(pct > 5.0 && pct < 60.0, "{}: {pct}", d.label);
    }
}

// ---------------------------------------------------------------------------------------------
// The suspended tank flies its hoist (issue 22 items 3 and 5): psc's nonlinear and linear runs
// against an RK4 of the tank's equations with l(t) written out here (docs/hoisting.md H4/H5
// and their linearisation H6), solved through a general Gaussian elimination (not psc's
// arrowhead elimination), with the state jump at the linear shape's kinks derived here too.
// The liquid's constants (m_i, h_i, ω_i, m₀, h₀, I₀: Eq. 26, which do not depend on l) are
// read from psc's tank; the levers, I_eq(l), M_l(l) and every hoist term are this file's.

use psc::internals::plant::{TankParams, TankPlant};

/// The tank's length-independent constants and its hoist.
struct TankCase {
    p: TankParams,
    /// m_i, h_i, ω_i of the sloshing modes; m₀, h₀, I₀ of the rigid liquid.
    masses: Vec<f64>,
    heights: Vec<f64>,
    omegas: Vec<f64>,
    m0: f64,
    h0: f64,
    i0: f64,
    l1: f64,
    start: f64,
    duration: f64,
    smooth: bool,
}

/// x = A⁻¹ b by Gaussian elimination with partial pivoting.
#[allow(clippy::needless_range_loop)] // the textbook index form
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

impl TankCase {
    fn new(
        modes: usize,
        zeta: f64,
        l0: f64,
        l1: f64,
        start: f64,
        duration: f64,
        smooth: bool,
    ) -> TankCase {
        let mut p = TankParams::paper(modes);
        p.damping_ratio = zeta;
        p.cable_length = l0;
        let t = TankPlant::new(p.clone());
        TankCase {
            masses: t.masses.clone(),
            heights: t.heights.clone(),
            omegas: t.lateral_frequencies.clone(),
            m0: t.m0,
            h0: t.h0,
            i0: t.i0,
            p,
            l1,
            start,
            duration,
            smooth,
        }
    }

    fn plant(&self) -> Plant {
        let hoist = hoist(self.l1, self.start, self.duration, self.smooth);
        TankPlant::new(self.p.clone())
            .with_hoist(Some(hoist))
            .into()
    }

    /// l, l̇, l̈ at t (the regular part; `inside` as [`length`]).
    fn hoist(&self, period: f64, t: f64, inside: bool) -> (f64, f64, f64) {
        let (l0, l1) = (self.p.cable_length, self.l1);
        let (ts, d) = (self.start * period, self.duration * period);
        let (l, dl) = length(l0, l1, ts, d, self.smooth, t, inside);
        let s = ((t - ts) / d).clamp(0.0, 1.0);
        let ddl = if inside && self.smooth {
            (l1 - l0) * (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3)) / (d * d)
        } else {
            0.0
        };
        (l, dl, ddl)
    }

    /// The mass matrix of H4/H5 at length l (with Σ m q² on θ where `nonlinear`) and the
    /// levers l_i.
    #[allow(clippy::needless_range_loop)] // M's rows and columns by index
    fn mass_matrix(
        &self,
        l: f64,
        q: &[f64],
        nonlinear: bool,
    ) -> (Vec<Vec<f64>>, Vec<f64>, f64, f64) {
        let p = &self.p;
        let n = p.modes;
        let lc = l + p.height / 2.0;
        let lr = l + p.height - p.depth / 2.0 + self.h0;
        let li: Vec<f64> = self
            .heights
            .iter()
            .map(|h| l + p.height - p.depth / 2.0 - h)
            .collect();
        let mut i_eq =
            p.container_inertia + p.container_mass * lc * lc + self.i0 + self.m0 * lr * lr;
        let mut m_l = p.container_mass * lc + self.m0 * lr;
        for i in 0..n {
            i_eq += self.masses[i] * li[i] * li[i];
            m_l += self.masses[i] * li[i];
        }
        let mut a = vec![vec![0.0; n + 1]; n + 1];
        a[0][0] = i_eq;
        for i in 0..n {
            if nonlinear {
                a[0][0] += self.masses[i] * q[i] * q[i];
            }
            a[0][i + 1] = -self.masses[i] * li[i];
            a[i + 1][0] = -self.masses[i] * li[i];
            a[i + 1][i + 1] = self.masses[i];
        }
        (a, li, i_eq, m_l)
    }

    /// Θ̈ of H4/H5 (`nonlinear`) or H6 at t.
    fn accel(
        &self,
        period: f64,
        nonlinear: bool,
        t: f64,
        inside: bool,
        x: &[f64],
        u: f64,
    ) -> Vec<f64> {
        let n = self.p.modes;
        let g = self.p.gravity;
        let (l, dl, ddl) = self.hoist(period, t, inside);
        let (th, q, dth, dq) = (x[0], &x[1..=n], x[n + 1], &x[n + 2..]);
        let (a, _, _, m_l) = self.mass_matrix(l, q, nonlinear);
        let (s, c) = if nonlinear {
            (th.sin(), th.cos())
        } else {
            (th, 1.0)
        };
        let sum_mq: f64 = (0..n).map(|i| self.masses[i] * q[i]).sum();
        let mut b = vec![0.0; n + 1];
        // H4 with every term but the θ̈, q̈ ones on the right.
        b[0] = m_l * u * c + sum_mq * (g * c - ddl) - 2.0 * m_l * dl * dth;
        if nonlinear {
            let sum_mqdq: f64 = (0..n).map(|i| self.masses[i] * q[i] * dq[i]).sum();
            b[0] += -2.0 * sum_mqdq * dth - (m_l * g - u * sum_mq) * s;
        } else {
            b[0] -= m_l * g * s;
        }
        for i in 0..n {
            let m = self.masses[i];
            let (k, cc) = (
                m * self.omegas[i].powi(2),
                2.0 * self.p.damping_ratio * self.omegas[i] * m,
            );
            let centrifugal = if nonlinear { m * dth * dth } else { 0.0 };
            b[i + 1] =
                -m * u * c - cc * dq[i] - (k - centrifugal) * q[i] + 2.0 * m * dl * dth + m * g * s;
        }
        solve(a, b)
    }

    /// The state jump at a kink of the linear shape: integrating H4 across t_k, where
    /// l̈ = [l̇] δ, gives M(Θ) ΔΘ̇ = −[l̇] Σ m_i q_i e_θ.
    fn jump(&self, period: f64, t: f64, nonlinear: bool, x: &mut [f64]) {
        if self.smooth {
            return;
        }
        let (ts, d) = (self.start * period, self.duration * period);
        let v = (self.l1 - self.p.cable_length) / d;
        let rate_jump = if (t - ts).abs() < 1e-12 {
            v
        } else if (t - ts - d).abs() < 1e-12 {
            -v
        } else {
            return;
        };
        let n = self.p.modes;
        let (l, _, _) = self.hoist(period, t, false);
        let q = x[1..=n].to_vec();
        let (a, ..) = self.mass_matrix(l, &q, nonlinear);
        let mut b = vec![0.0; n + 1];
        b[0] = -rate_jump * (0..n).map(|i| self.masses[i] * q[i]).sum::<f64>();
        let dv = solve(a, b);
        for i in 0..=n {
            x[n + 1 + i] += dv[i];
        }
    }

    /// RK4 from rest through the command (spans cut at the pieces and the hoist's ends, the
    /// state jumping at the kinks, T included).
    fn rk4(&self, cmd: &Command, nonlinear: bool) -> Vec<f64> {
        self.rk4_with(cmd, nonlinear, true)
    }

    /// [`TankCase::rk4`], with the kinks' jumps or without them.
    fn rk4_with(&self, cmd: &Command, nonlinear: bool, jumps: bool) -> Vec<f64> {
        let period = cmd.duration();
        let dim = 2 * (self.p.modes + 1);
        let mut cuts = vec![0.0, period];
        for p in &cmd.pieces {
            cuts.extend([p.t0, p.t1]);
        }
        let (ts, te) = (self.start * period, (self.start + self.duration) * period);
        cuts.extend([ts, te]);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        let mut x = vec![0.0f64; dim];
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mid = 0.5 * (a + b);
            let inside = mid > ts && mid < te;
            let piece: Option<&Piece> = cmd.pieces.iter().find(|p| p.t0 <= mid && mid < p.t1);
            let u = |t: f64| piece.map_or(0.0, |p| p.acceleration(t));
            let f = |t: f64, x: &[f64]| {
                let mut d = x[dim / 2..].to_vec();
                d.extend(self.accel(period, nonlinear, t, inside, x, u(t)));
                d
            };
            let n = ((b - a) / 1e-4).ceil().max(1.0) as usize;
            let h = (b - a) / n as f64;
            let step = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
                x.iter().zip(k).map(|(a, b)| a + s * b).collect()
            };
            for k in 0..n {
                let t = a + k as f64 * h;
                let k1 = f(t, &x);
                let k2 = f(t + h / 2.0, &step(&x, &k1, h / 2.0));
                let k3 = f(t + h / 2.0, &step(&x, &k2, h / 2.0));
                let k4 = f(t + h, &step(&x, &k3, h));
                for i in 0..dim {
                    x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            if jumps {
                self.jump(period, b, nonlinear, &mut x);
            }
        }
        x
    }
}

/// The two tank hoists of issue 22: a smooth lowering 0.3 → 0.6 m over the manoeuvre, and a
/// linear raising 0.6 → 0.3 m inside it (kinks at 0.1 T and 0.9 T), damped, two modes; and a
/// linear lowering over the whole manoeuvre (its last kink, and jump, at T itself).
fn tank_cases() -> Vec<TankCase> {
    vec![
        TankCase::new(2, 0.0, 0.3, 0.6, 0.0, 1.0, true),
        TankCase::new(2, 0.02, 0.6, 0.3, 0.1, 0.8, false),
        TankCase::new(1, 0.01, 0.3, 0.6, 0.0, 1.0, false),
    ]
}

/// psc's runs on the hoisting tanks match the RK4.
#[test]
fn hoisted_tank_matches_rk4() {
    for (ic, case) in tank_cases().iter().enumerate() {
        let plant = case.plant();
        assert!(!plant.is_time_invariant());
        assert_matches_rk4(&plant, |c, nl| case.rk4(c, nl), &format!("tank {ic}"));
    }
}

/// The kinks' state jumps matter: the RK4 with its jumps left out ends far from psc's run
/// (which matches the RK4 with them, above), nonlinear and linear.
#[test]
fn tank_kink_jumps_are_flown() {
    for case in &tank_cases()[1..] {
        let plant = case.plant();
        let ss = plant.linear().state_space();
        kinks_matter(case, &plant, &ss);
    }
}

fn kinks_matter(case: &TankCase, plant: &Plant, ss: &psc::internals::plant::StateSpace) {
    for cmd in &commands() {
        for nonlinear in [true, false] {
            let got = integrate_final(plant, ss, cmd, nonlinear, tight()).unwrap();
            let with = case.rk4_with(cmd, nonlinear, true);
            let without = case.rk4_with(cmd, nonlinear, false);
            assert!(max_diff(&got, &with) < 1e-8);
            assert!(max_diff(&got, &without) > 1e-5, "{got:?} {without:?}");
        }
    }
}

/// A tank hoist to the tank's own length (zero rate) is no hoist: identical states and step
/// counts, nonlinear and linear, through the problem schema.
#[test]
fn zero_rate_tank_hoist_is_no_hoist_bit_for_bit() {
    use psc::internals::problem::{Container, Liquid};
    assert_zero_rate_is_no_hoist(|hoist| PlantSpec::SuspendedTank {
        container: Container {
            width: 0.25,
            height: 0.5,
            mass: 10.0,
            inertia: 0.01,
        },
        liquid: Liquid {
            depth: 0.025,
            density: 1000.0,
            damping_ratio: 0.01,
        },
        cable_length: 0.45,
        gravity: G,
        modes: 2,
        hoist,
    });
}

/// End to end through the binary: a problem file whose tank lowers 0.3 → 0.6 m (smooth) runs
/// with a design and a baseline, exit 0, every Vib% finite and positive.
#[test]
fn a_hoisting_tank_problem_runs_end_to_end() {
    let dir = std::env::temp_dir().join(format!("psc-hoist-flight-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("tank-hoist.json");
    std::fs::write(
        &file,
        r#"{ "name": "tank-hoist",
      "plant": {"kind": "suspended_tank",
                "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
                "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 2,
                "hoist": {"to": 0.6}},
      "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
      "designs": [{"label": "smooth", "smoothness": "smooth", "tau": "min"}],
      "baselines": ["zv"] }"#,
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_psc"))
        .arg("run")
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut seen = 0;
    for d in r["designs"]
        .as_array()
        .unwrap()
        .iter()
        .chain(r["baselines"].as_array().unwrap())
    {
        let v = d["metrics"]["vib_pct_of_torb"].as_f64().unwrap();
        assert!(v.is_finite() && v > 0.0, "{}: {v}", d["label"]);
        seen += 1;
    }
    assert_eq!(seen, 2);
    let _ = std::fs::remove_dir_all(&dir);
}
