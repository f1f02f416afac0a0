//! Monte Carlo robustness checked from outside: an independent re-computation of the fraction
//! within tolerance (another generator, another simulation route), and the binary's output
//! byte-identical across thread counts and across a sharded run merged.

use psc::internals::command::Command;
use psc::internals::plant::StateSpace;
use psc::internals::plant::{Plant, TankPlant, perturbed_tank};
use psc::internals::robustness::monte_carlo::{samples, wilson};
use psc::internals::sim::{Amplitude, SimOptions, simulate};

mod common;
use common::{files, run_ok, tmp};

/// The paper plant (n = 5, h/W = 0.1, l/H = 0.6), the minimal smooth PSC at τ = 1.6 s and a ZV
/// shaper, with the issue's example distributions.
fn problem(name: &str, samples: usize, modes: usize) -> String {
    format!(
        r#"{{"name": "{name}",
            "plant": {{"kind": "suspended_tank",
                       "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
                       "liquid": {{"depth": 0.025, "density": 1000.0}}, "cable_length": 0.3, "modes": {modes}}},
            "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
            "designs": [{{"label": "minimal", "smoothness": "smooth", "tau": 1.6}}],
            "baselines": ["zv"],
            "robustness": {{"tolerance_pct": 5.0,
                "monte_carlo": {{"samples": {samples}, "seed": 7, "depth": {{"normal": 0.10}},
                                 "cable_length": {{"uniform": 0.20}}, "damping_ratio": {{"uniform": [0.0, 0.02]}}}}}}}}"#
    )
}

/// splitmix64 (Steele, Lea & Flood 2014): the test's own generator, nothing shared with psc.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform on (0, 1).
    fn uniform(&mut self) -> f64 {
        ((self.next() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal by Box–Muller, redrawn until |z| ≤ 3 (the documented truncation).
    fn truncated_normal(&mut self) -> f64 {
        loop {
            let (u, v) = (self.uniform(), self.uniform());
            let z = (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos();
            if z.abs() <= 3.0 {
                return z;
            }
        }
    }
}

/// The plant of one draw, built here: `perturbed_tank`, then the liquid damping ratio.
fn sampled_plant(nominal: &TankPlant, depth: f64, cable: f64, zeta: f64) -> (Plant, StateSpace) {
    let Plant::Tank(t) = perturbed_tank(nominal, depth, cable) else {
        unreachable!()
    };
    let mut params = t.params.clone();
    params.damping_ratio = zeta;
    let plant = Plant::Tank(TankPlant::new(params));
    let ss = plant.linear().state_space();
    (plant, ss)
}

/// Vib% of each command relative to TORB, from the end state of the sampled nonlinear
/// trajectory (`sim::simulate`, not the `simulate_final` psc's units use).
fn vib_pcts(plant: &Plant, ss: &StateSpace, torb: &Command, cmds: &[&Command]) -> Vec<f64> {
    let opts = SimOptions {
        dt: 0.01,
        rtol: 1e-10,
        atol: 1e-12,
    };
    let amp = |cmd: &Command| {
        let tr = simulate(plant, ss, cmd, true, opts).unwrap();
        Amplitude::Eq25.measure(plant, &tr.final_state)
    };
    let reference = amp(torb);
    cmds.iter().map(|c| 100.0 * amp(c) / reference).collect()
}

/// psc's Monte Carlo against an independent re-computation, for the minimal PSC and ZV on 400
/// samples. (1) psc's own draws, simulated on the route above, give psc's per-sample Vib% (first
/// 100 samples, to 1e-6): the sampled plants and their simulation are right. (2) 400 draws of the
/// same distributions by another generator (splitmix64, Box–Muller, rejection at ±3σ) give a
/// fraction within tolerance that agrees with psc's: each lies in the other's Wilson 95%
/// interval, or, since two honest estimates of equal size miss each other's interval about
/// 17% of the time, their difference is inside the two-proportion 99% bound
/// 2.576·sqrt(p̄(1 − p̄)·2/n).
#[test]
fn within_tolerance_agrees_with_an_independent_estimate() {
    let n = 400;
    let p = psc::internals::problem::load_problem(&problem("mc-independent", n, 5)).unwrap();
    let result = psc::internals::run::run_problem(&p).unwrap();
    let d = &result.designs[0];
    let minimal = Command::psc(
        d.basis_coefficients.as_ref().unwrap(),
        d.tau.unwrap(),
        d.cruise_time.unwrap(),
    );
    let zv = Command::from_steps(&result.baselines[0].steps);
    let torb = psc::internals::command::torb(&p.limits);
    let Plant::Tank(nominal) = Plant::from_spec(&p.plant) else {
        unreachable!()
    };
    let reports = [
        d.robustness.as_ref().unwrap().monte_carlo.as_ref().unwrap(),
        result.baselines[0]
            .robustness
            .as_ref()
            .unwrap()
            .monte_carlo
            .as_ref()
            .unwrap(),
    ];
    // (1) psc's draws on this route.
    let spec = p.robustness.as_ref().unwrap().monte_carlo.as_ref().unwrap();
    for (i, s) in samples(spec).iter().take(100).enumerate() {
        let (plant, ss) = sampled_plant(
            &nominal,
            s.depth_factor,
            s.cable_factor,
            s.damping_ratio.unwrap(),
        );
        let v = vib_pcts(&plant, &ss, &torb, &[&minimal, &zv]);
        for (k, m) in reports.iter().enumerate() {
            let want = m.vib_pct[i];
            assert!(
                (v[k] - want).abs() <= 1e-6 * want.abs().max(1.0),
                "sample {i}, command {k}: {} here, {want} in psc",
                v[k]
            );
        }
    }
    // (2) Independent draws.
    let mut rng = SplitMix(0x005e_ed0f_7e57);
    let mut inside = [0usize; 2];
    for _ in 0..n {
        let depth = 0.10 * rng.truncated_normal();
        let cable = 0.20 * (2.0 * rng.uniform() - 1.0);
        let zeta = 0.02 * rng.uniform();
        let (plant, ss) = sampled_plant(&nominal, depth, cable, zeta);
        let v = vib_pcts(&plant, &ss, &torb, &[&minimal, &zv]);
        for k in 0..2 {
            inside[k] += usize::from(v[k] <= 5.0);
        }
    }
    for (k, m) in reports.into_iter().enumerate() {
        assert_eq!(m.samples, n);
        let own = inside[k] as f64 / n as f64;
        let [lo, hi] = wilson(inside[k], n);
        let [plo, phi] = m.within_tolerance_ci95;
        let each_inside = (lo..=hi).contains(&m.within_tolerance) && (plo..=phi).contains(&own);
        let pooled = 0.5 * (own + m.within_tolerance);
        let bound = 2.576 * (pooled * (1.0 - pooled) * 2.0 / n as f64).sqrt();
        println!(
            "command {k}: psc {} [{plo:.4}, {phi:.4}], independent {own} [{lo:.4}, {hi:.4}], |difference| {:.4} (99% bound {bound:.4})",
            m.within_tolerance,
            (own - m.within_tolerance).abs()
        );
        assert!(
            each_inside || (own - m.within_tolerance).abs() <= bound,
            "command {k}: psc {} and independent {own} disagree",
            m.within_tolerance
        );
        // Neither estimate is degenerate: the comparison would pass vacuously at 0 or 1.
        assert!((0.05..0.95).contains(&own), "command {k}: {own}");
    }
}

/// `--threads 1` and `--threads 2` (separate processes) write byte-identical files, and
/// `--shard 1/3`, `2/3`, `3/3` merged give the unsharded files byte for byte: the samples are
/// work units like sweep points.
#[test]
fn monte_carlo_output_is_deterministic_and_shards_merge() {
    let input = tmp("in");
    std::fs::write(input.join("mc.json"), problem("mc-determinism", 60, 1)).unwrap();
    // Monte Carlo beside a sweep, a grid and a frontier (whose units follow the whole block).
    std::fs::write(
        input.join("mixed.json"),
        r#"{"name": "mc-mixed", "plant": {"kind": "suspended_tank",
            "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
            "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 1},
            "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
            "designs": [{"label": "minimal", "smoothness": "smooth", "tau": 1.6}], "baselines": ["zv"],
            "frontier": {"tau": {"range": [1.3, 2.0], "points": 3}},
            "robustness": {"depth": {"range": [-0.3, 0.3], "points": 11},
                "grid": {"depth_points": 3, "cable_points": 3},
                "monte_carlo": {"samples": 30, "seed": 7, "depth": {"normal": 0.1},
                                "damping_ratio": {"uniform": [0.0, 0.02]}}}}"#,
    )
    .unwrap();
    let os = |s: &str| std::ffi::OsString::from(s);
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = tmp(&format!("threads-{threads}"));
        run_ok(&[
            &os("batch"),
            input.as_os_str(),
            &os("--out"),
            out.as_os_str(),
            &os("--threads"),
            &os(threads),
            &os("--quiet"),
        ]);
        outs.push(files(&out));
    }
    assert_eq!(outs[0], outs[1], "1 and 2 threads differ");
    let names: Vec<&str> = outs[0].iter().map(|f| f.0.as_str()).collect();
    assert!(
        names.contains(&"mc-determinism-monte-carlo.csv"),
        "{names:?}"
    );
    assert!(
        names.contains(&"mc-determinism-monte-carlo.svg"),
        "{names:?}"
    );
    let csv = String::from_utf8(
        outs[0]
            .iter()
            .find(|f| f.0 == "mc-determinism-monte-carlo.csv")
            .unwrap()
            .1
            .clone(),
    )
    .unwrap();
    assert_eq!(csv.lines().count(), 61, "a header and one row per sample");
    assert!(
        csv.starts_with("sample,depth_factor,cable_factor,damping_ratio,minimal,zv (shaper)\n")
    );
    let mut shards = Vec::new();
    for k in 1..=3 {
        let d = tmp(&format!("shard-{k}"));
        run_ok(&[
            &os("batch"),
            input.as_os_str(),
            &os("--out"),
            d.as_os_str(),
            &os("--shard"),
            &os(&format!("{k}/3")),
            &os("--quiet"),
        ]);
        shards.push(d);
    }
    let merged = tmp("merged");
    let mut args = vec![os("merge")];
    args.extend(shards.iter().map(|d| d.clone().into_os_string()));
    args.extend([os("--out"), merged.clone().into_os_string(), os("--quiet")]);
    run_ok(&args.iter().map(|a| a.as_os_str()).collect::<Vec<_>>());
    assert_eq!(
        files(&merged),
        outs[1],
        "merged shards differ from the unsharded run"
    );
}

/// A damping range of one point at the plant's own ratio draws the nominal plant every time:
/// each sample's Vib% is the command's nominal Vib% on the simulation plant (tank and modal),
/// and another ratio is not (the sample plants really carry the drawn damping).
#[test]
fn a_point_distribution_reproduces_the_nominal_metrics() {
    let tank = r#""plant": {"kind": "suspended_tank",
        "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
        "liquid": {"depth": 0.025, "density": 1000.0, "damping_ratio": 0.01}, "cable_length": 0.3, "modes": 2}"#;
    let modal =
        r#""plant": {"kind": "modal", "frequencies": [4.0, 11.0], "damping_ratios": [0.05, 0.05]}"#;
    for (plant, zeta) in [(tank, 0.01), (modal, 0.05)] {
        let text = |z: f64| {
            format!(
                r#"{{"name": "point", {plant},
                "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
                "designs": [{{"label": "d", "smoothness": "smooth", "tau": "min"}}], "baselines": ["zv"],
                "robustness": {{"monte_carlo": {{"samples": 4, "seed": 3, "damping_ratio": {{"uniform": [{z}, {z}]}}}}}}}}"#
            )
        };
        let result = psc::internals::run::run_problem(
            &psc::internals::problem::load_problem(&text(zeta)).unwrap(),
        )
        .unwrap();
        let owners = [
            (
                &result.designs[0].metrics.as_ref().unwrap().vib_pct_of_torb,
                &result.designs[0].robustness,
            ),
            (
                &result.baselines[0].metrics.vib_pct_of_torb,
                &result.baselines[0].robustness,
            ),
        ];
        for (nominal, r) in owners {
            let m = r.as_ref().unwrap().monte_carlo.as_ref().unwrap();
            assert_eq!(m.vib_pct.len(), 4);
            for v in &m.vib_pct {
                assert!(
                    (v - nominal).abs() <= 1e-6 * nominal.max(1e-3),
                    "{v} vs nominal {nominal}"
                );
            }
            assert_eq!((m.p50, m.max), (m.vib_pct[0], m.vib_pct[0]));
        }
        let other = psc::internals::run::run_problem(
            &psc::internals::problem::load_problem(&text(4.0 * zeta)).unwrap(),
        )
        .unwrap();
        let m = other.baselines[0]
            .robustness
            .as_ref()
            .unwrap()
            .monte_carlo
            .as_ref()
            .unwrap();
        let nominal = result.baselines[0].metrics.vib_pct_of_torb;
        assert!(
            (m.mean - nominal).abs() > 1e-3 * nominal.max(1e-3),
            "{} vs {nominal}",
            m.mean
        );
    }
}
