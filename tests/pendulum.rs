//! The plain pendulum plant (issue 22 item 1) end to end: a problem file under `tests/plants/`
//! is designed, and every design is checked by routes of this file's own — Simpson quadrature
//! of the command for the distance, a fixed-step RK4 of l θ̈ + 2ζω l θ̇ + g θ = ü (linear) and
//! of l θ̈ + 2ζω l θ̇ + g sin θ = ü cos θ (nonlinear) for the rest state and Vib%.

use psc::internals::command::Command;
use psc::internals::problem::load_problem;
use psc::internals::result::DesignStatus;
use psc::internals::run::run_problem;

const L: f64 = 0.3;
const G: f64 = 9.81;
const ZETA: f64 = 0.02;

/// The intervals of `cmd` with their ü: gaps between pieces (ü = 0) and the pieces.
fn stages(cmd: &Command) -> Vec<(f64, f64, Option<&psc::internals::command::Piece>)> {
    let mut out = Vec::new();
    let mut t = 0.0f64;
    for p in &cmd.pieces {
        if p.t0 > t {
            out.push((t, p.t0, None));
        }
        out.push((p.t0, p.t1, Some(p)));
        t = p.t1;
    }
    out
}

/// [x(T), v(T)] of the command by composite Simpson on each stage: v = ∫ü, x = ∫(T − t) ü.
fn end_motion(cmd: &Command) -> [f64; 2] {
    let big_t = cmd.duration();
    let (mut x, mut v) = (0.0, 0.0);
    for (a, b, p) in stages(cmd) {
        let Some(p) = p else { continue };
        let n = 20_000;
        let h = (b - a) / n as f64;
        for k in 0..=n {
            let t = a + k as f64 * h;
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            } * h
                / 3.0;
            let u = p.acceleration(t);
            v += w * u;
            x += w * (big_t - t) * u;
        }
    }
    [x, v]
}

/// [θ, θ̇] at T from rest by RK4 with 4 000 steps per stage.
fn swing_at_end(cmd: &Command, nonlinear: bool) -> [f64; 2] {
    swing(cmd, nonlinear).0
}

/// [θ, θ̇] at T from rest by RK4 with 4 000 steps per stage, and max |θ| over those steps.
fn swing(cmd: &Command, nonlinear: bool) -> ([f64; 2], f64) {
    let w = (G / L).sqrt();
    let f = |y: [f64; 2], acc: f64| -> [f64; 2] {
        let restoring = if nonlinear {
            acc * y[0].cos() - G * y[0].sin()
        } else {
            acc - G * y[0]
        };
        [y[1], restoring / L - 2.0 * ZETA * w * y[1]]
    };
    let mut y = [0.0, 0.0];
    let mut peak = 0.0f64;
    for (a, b, p) in stages(cmd) {
        let acc = |t: f64| p.map_or(0.0, |p| p.acceleration(t));
        let n = 4000;
        let h = (b - a) / n as f64;
        for k in 0..n {
            let t = a + k as f64 * h;
            let add = |y: [f64; 2], d: [f64; 2], s: f64| [y[0] + s * d[0], y[1] + s * d[1]];
            let k1 = f(y, acc(t));
            let k2 = f(add(y, k1, h / 2.0), acc(t + h / 2.0));
            let k3 = f(add(y, k2, h / 2.0), acc(t + h / 2.0));
            let k4 = f(add(y, k3, h), acc(t + h));
            for i in 0..2 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            peak = peak.max(y[0].abs());
        }
    }
    (y, peak)
}

/// Eq. 25 on the one coordinate: sqrt(θ² + (θ̇/ω)²).
fn amplitude(y: [f64; 2]) -> f64 {
    y[0].hypot(y[1] / (G / L).sqrt())
}

#[test]
fn pendulum_designs_move_exactly_d_and_end_at_rest() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/plants/pendulum.json");
    let problem = load_problem(&std::fs::read_to_string(path).unwrap()).unwrap();
    let r = run_problem(&problem).unwrap();
    assert_eq!(r.plant.kind, "pendulum");
    assert_eq!(r.plant.coordinates, 1);
    let w = (G / L).sqrt();
    assert!((r.plant.pendulum_frequency.unwrap() - w).abs() < 1e-14 * w);
    assert!((r.plant.natural_frequencies[0] - w).abs() < 1e-14 * w);

    let torb = psc::internals::command::torb(&problem.limits);
    let torb_lin = amplitude(swing_at_end(&torb, false));
    let torb_nl = amplitude(swing_at_end(&torb, true));
    // TORB leaves a real swing (so the ratios below mean something).
    assert!(torb_lin > 1e-3, "{torb_lin}");
    assert_eq!(r.designs.len(), 3);
    for d in &r.designs {
        assert_eq!(d.status, DesignStatus::Ok, "{}: {:?}", d.label, d.reason);
        let c = d.basis_coefficients.as_ref().unwrap();
        let cmd = Command::psc(c, d.tau.unwrap(), d.cruise_time.unwrap());
        let [x, v] = end_motion(&cmd);
        assert!((x - 0.6).abs() < 1e-9, "{}: distance {x}", d.label);
        assert!(v.abs() < 1e-9, "{}: end velocity {v}", d.label);
        // At rest on the linear plant it was designed for.
        let lin = amplitude(swing_at_end(&cmd, false));
        assert!(
            lin < 1e-8 * torb_lin,
            "{}: {lin:e} vs TORB {torb_lin:e}",
            d.label
        );
        // The reported Vib% is the nonlinear residual relative to TORB's, as computed here.
        let pct = 100.0 * amplitude(swing_at_end(&cmd, true)) / torb_nl;
        let reported = d.metrics.as_ref().unwrap().vib_pct_of_torb;
        println!(
            "{}: T = {:.4} s, linear residual {lin:.3e} (TORB {torb_lin:.3e}), Vib% {pct:.6} here, {reported:.6} reported",
            d.label,
            cmd.duration()
        );
        assert!(
            (pct - reported).abs() < 1e-6 + 1e-5 * pct,
            "{}: Vib% {pct} here, {reported} reported",
            d.label
        );
        // The swing is small, so the nonlinear residual stays well under 1 % of TORB's.
        assert!(pct < 1.0, "{}: {pct}", d.label);
        // The peak swing over the dt samples is this RK4's max |θ| over [0, T], less at most
        // what sampling can miss near the peak: |θ̈| (dt/2)²/2 with |θ̈| ≤ ω²|θ| + a_max/l.
        let (_, peak) = swing(&cmd, true);
        let reported = d.metrics.as_ref().unwrap().peak_swing.unwrap();
        let dt = r.simulation.dt;
        let miss = (w * w * peak + 0.9 / L) * dt * dt / 8.0;
        assert!(
            reported <= peak + 1e-9 && reported >= peak - miss - 1e-9 && peak > 1e-3,
            "{}: peak swing {reported} reported, {peak} here (sampling may miss {miss})",
            d.label
        );
    }
    // The ZV baseline, designed at ω with ζ = 0.02, also ends (almost) at rest on the linear plant.
    let zv = &r.baselines[0];
    let zv_cmd = Command::from_steps(&zv.steps);
    let [x, v] = end_motion(&zv_cmd);
    assert!((x - 0.6).abs() < 1e-9 && v.abs() < 1e-9, "{x} {v}");
    assert!(amplitude(swing_at_end(&zv_cmd, false)) < 1e-6 * torb_lin);
}
