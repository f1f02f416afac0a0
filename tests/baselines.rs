//! Baselines on chosen modes, the damping range of the EI family and the impulse cap, checked
//! through the library and the binary; shapers are re-checked from their impulses by the
//! residual formula written out here.

mod common;

use common::BIN;
use std::process::Command;

fn tank(n: usize, zeta: f64, baselines: &str) -> String {
    format!(
        r#"{{"name": "b",
        "plant": {{"kind": "suspended_tank",
                  "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
                  "liquid": {{"depth": 0.025, "density": 1000.0, "damping_ratio": {zeta}}},
                  "cable_length": 0.3, "modes": {n}}},
        "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
        "designs": [{{"label": "u", "smoothness": "unsmooth", "tau": 1.6}}],
        "baselines": {baselines}}}"#
    )
}

fn modal(baselines: &str) -> String {
    format!(
        r#"{{"name": "m",
        "plant": {{"kind": "modal", "frequencies": [3.0, 7.0], "damping_ratios": [0.1, 0.35]}},
        "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
        "designs": [{{"label": "u", "smoothness": "unsmooth", "tau": 1.6}}],
        "baselines": {baselines}}}"#
    )
}

/// V(ω, ζ) of impulses [A, t]: e^{−ζω t_N} |Σ A e^{ζω t} e^{iω_d t}| / Σ A.
fn residual(impulses: &[[f64; 2]], w: f64, z: f64) -> f64 {
    let t_n = impulses.last().unwrap()[1];
    let wd = w * (1.0 - z * z).sqrt();
    let (mut c, mut s, mut sum) = (0.0, 0.0, 0.0);
    for &[a, t] in impulses {
        let m = a * (z * w * (t - t_n)).exp();
        c += m * (wd * t).cos();
        s += m * (wd * t).sin();
        sum += a;
    }
    c.hypot(s) / sum
}

fn error_of(text: &str) -> String {
    match psc::internals::problem::load_problem(text) {
        Err(e) => e.to_string(),
        Ok(p) => match psc::internals::run::run_problem(&p) {
            Err(e) => e.to_string(),
            Ok(_) => "accepted".into(),
        },
    }
}

#[test]
fn a_baseline_on_chosen_modes_has_its_label_and_modes() {
    let text = tank(
        2,
        0.05,
        r#"["zvd", {"kind": "zvd", "modes": [0], "label": "zvd-swing"}, {"kind": "ei", "modes": [2, 0]}]"#,
    );
    let p = psc::internals::problem::load_problem(&text).unwrap();
    let r = psc::internals::run::run_problem(&p).unwrap();
    let w = &r.plant.natural_frequencies;
    assert_eq!(w.len(), 3);
    let all = &r.baselines[0];
    assert_eq!((all.label.as_str(), &all.modes), ("zvd", &None));
    assert_eq!(all.design_frequencies, *w);
    let json = serde_json::to_value(all).unwrap();
    assert!(
        json.get("modes").is_none(),
        "the string form's output is unchanged"
    );

    let swing = &r.baselines[1];
    assert_eq!(swing.label, "zvd-swing");
    assert_eq!(swing.modes, Some(vec![0]));
    assert_eq!(swing.design_frequencies, vec![w[0]]);
    assert_eq!(swing.impulses.len(), 3);
    // ZVD on the undamped pendulum mode: V and dV/dω vanish there, not on the sloshing modes.
    assert!(residual(&swing.impulses, w[0], 0.0) < 1e-12);
    assert!(residual(&swing.impulses, w[1], 0.05) > 1e-3);
    let json = serde_json::to_value(swing).unwrap();
    assert_eq!(json["modes"], serde_json::json!([0]));

    // EI on modes 2 and 0 (in the order given): 9 impulses, each factor's V(ω_m) = 5 %.
    let ei = &r.baselines[2];
    assert_eq!(
        (ei.label.as_str(), ei.modes.clone()),
        ("ei", Some(vec![2, 0]))
    );
    assert_eq!(ei.design_frequencies, vec![w[2], w[0]]);
    assert_eq!(ei.impulses.len(), 9);
    assert!((ei.impulses.iter().map(|i| i[0]).sum::<f64>() - 1.0).abs() < 1e-14);
}

#[test]
fn bad_baselines_name_the_path() {
    let e = error_of(&tank(
        5,
        0.0,
        r#"["zv", "ei", {"kind": "zvd", "modes": [7]}]"#,
    ));
    assert!(
        e.starts_with("baselines[2].modes[0] = 7: must be < N = 6"),
        "{e}"
    );
    let e = error_of(&tank(1, 0.0, r#"[{"kind": "zvd", "modes": [1, 1]}]"#));
    assert!(
        e.starts_with("baselines[0].modes[1] = 1: duplicates"),
        "{e}"
    );
    let e = error_of(&tank(1, 0.0, r#"[{"kind": "zvd", "modes": []}]"#));
    assert!(e.starts_with("baselines[0].modes = []"), "{e}");
    let e = error_of(&tank(1, 0.0, r#"[{"kind": "zz"}]"#));
    assert!(
        e.starts_with("baselines[0].kind = \"zz\": must be one of"),
        "{e}"
    );
    let e = error_of(&tank(1, 0.0, r#"["zvd", {"kind": "zv", "label": "zvd"}]"#));
    assert_eq!(e, "baselines[1].label = \"zvd\": duplicates baselines[0]");
    let e = error_of(&tank(1, 0.0, r#"[{"kind": "zv"}, "zv"]"#));
    assert_eq!(e, "baselines[1] = \"zv\": duplicates baselines[0]");
    let e = error_of(&tank(1, 0.0, r#"[{"kind": "zv", "mode": [0]}]"#));
    assert!(e.starts_with("baselines[0]") && e.contains("mode"), "{e}");
}

/// An EI-family shaper beyond its damping range is refused with the field that gives the ζ;
/// on the modes within range it is the exact damped shaper (V(ω_m) = 5 % on the damped mode).
#[test]
fn ei_family_damping_range() {
    let e = error_of(&modal(r#"["3hump_ei"]"#));
    assert!(
        e.starts_with("baselines[0] = \"3hump_ei\": 3hump_ei exists for damping ratios up to 0.3")
            && e.contains("plant.damping_ratios[1] = 0.35 gives mode 1")
            && e.contains("\"modes\""),
        "{e}"
    );
    let e = error_of(&tank(1, 0.45, r#"[{"kind": "2hump_ei", "modes": [1]}]"#));
    assert!(
        e.starts_with("baselines[0].kind = \"2hump_ei\"")
            && e.contains("plant.liquid.damping_ratio = 0.45"),
        "{e}"
    );
    // The pendulum mode of a tank is undamped: a 2-hump EI on it alone is accepted.
    let p = psc::internals::problem::load_problem(&tank(
        1,
        0.45,
        r#"[{"kind": "2hump_ei", "modes": [0]}]"#,
    ))
    .unwrap();
    assert!(psc::internals::run::run_problem(&p).is_ok());

    let text = modal(r#"[{"kind": "3hump_ei", "modes": [0]}, "ei"]"#);
    let r =
        psc::internals::run::run_problem(&psc::internals::problem::load_problem(&text).unwrap())
            .unwrap();
    let h3 = &r.baselines[0];
    assert_eq!(h3.impulses.len(), 5);
    let v = residual(&h3.impulses, 3.0, 0.1);
    assert!((v - 0.05).abs() < 1e-10, "3-hump EI V(ω_m) on ζ = 0.1: {v}");
    // Its humps: the largest V on the damped mode over 0.5–1.5 ω_m is the tolerance.
    let vmax = (0..=20000)
        .map(|i| residual(&h3.impulses, 3.0 * (0.5 + i as f64 / 20000.0), 0.1))
        .fold(0.0, f64::max);
    assert!((vmax - 0.05).abs() < 1e-6, "hump {vmax}");
    // EI on both modes (ζ = 0.1 and 0.35, both within its range): 3 × 3 impulses.
    assert_eq!(r.baselines[1].impulses.len(), 9);
}

#[test]
fn impulse_cap_refuses_huge_convolutions_quickly() {
    let dir = common::tmp("cap");
    let file = dir.join("b.json");
    std::fs::write(&file, tank(20, 0.0, r#"["3hump_ei"]"#)).unwrap();
    let t0 = std::time::Instant::now();
    let out = Command::new(BIN)
        .args(["run", file.to_str().unwrap(), "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("baselines[0]") && err.contains("5^21") && err.contains("\"modes\""),
        "{err}"
    );
    assert!(t0.elapsed().as_secs_f64() < 30.0);
    // ZV on 21 modes (2^21 impulses) too; on 15 of them (2^15) it is accepted.
    let e = error_of(&tank(20, 0.0, r#"["zv"]"#));
    assert!(
        e.contains("2^21 = 2097152 impulses, more than 32768"),
        "{e}"
    );
}

/// n = 5, ZVD: the convolution over the six coupled modes equals the brute-force product of
/// the six closed-form ZVDs (3^6 = 729 terms, coincident times summed).
#[test]
fn five_mode_zvd_is_the_full_product() {
    let p = psc::internals::problem::load_problem(&tank(5, 0.0, r#"["zvd"]"#)).unwrap();
    let r = psc::internals::run::run_problem(&p).unwrap();
    let w = &r.plant.natural_frequencies;
    let mut terms: Vec<(f64, f64)> = vec![(0.0, 1.0)];
    for &wk in w {
        let half = std::f64::consts::PI / wk;
        terms = terms
            .iter()
            .flat_map(|&(t, a)| {
                [
                    (t, a * 0.25),
                    (t + half, a * 0.5),
                    (t + 2.0 * half, a * 0.25),
                ]
            })
            .collect();
    }
    assert_eq!(terms.len(), 729);
    let b = &r.baselines[0];
    // Every impulse is the sum of the terms at its time; every term belongs to one impulse.
    let mut covered = 0;
    for &[a, t] in &b.impulses {
        let near: Vec<&(f64, f64)> = terms.iter().filter(|x| (x.0 - t).abs() < 1e-9).collect();
        covered += near.len();
        let sum: f64 = near.iter().map(|x| x.1).sum();
        assert!((sum - a).abs() < 1e-14, "at t = {t}: {sum} vs {a}");
    }
    assert_eq!(covered, 729);
    for &wk in w {
        assert!(residual(&b.impulses, wk, 0.0) < 1e-12);
    }
}
