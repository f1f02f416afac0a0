//! `psc identify` on synthetic records from psc's own simulator, with known truth: free decays
//! of a two-mode modal plant (frequencies, damping, amplitudes, coverage of the 95 %
//! intervals), and the grey-box fit of the paper's tank after a TORB move.

use psc::internals::command::{Command, torb};
use psc::internals::identify::decay::fit_decay;
use psc::internals::identify::greybox::identify_grey_box;
use psc::internals::identify::{DecayOptions, identify_free_decay};
use psc::internals::plant::Plant;
use psc::internals::problem::PlantSpec;
use psc::internals::sim::{self, SimOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;

const F: [f64; 2] = [0.8, 2.9];
const Z: [f64; 2] = [0.01, 0.04];
/// Start of the retained free decay (s): after the pulse, off its grid.
const T0: f64 = 1.03;

/// The modal plant's response to a pulse, sampled at 100 Hz to 20 s: times from T0, the sum
/// of both modal coordinates, and the truth (a, b) of each mode at T0 from the simulated state.
fn two_mode_decay() -> (Vec<f64>, Vec<f64>, [(f64, f64); 2]) {
    let w: Vec<f64> = F.iter().map(|f| 2.0 * PI * f).collect();
    let plant = Plant::from_spec(&PlantSpec::Modal {
        frequencies: w.clone(),
        damping_ratios: Some(Z.to_vec()),
        participation: Some(vec![1.0, 8.0]),
    });
    let ss = plant.linear().state_space();
    let cmd = Command::from_steps(&[(0.0, 1.0), (0.2, -2.0), (0.4, 1.0)]);
    let opts = SimOptions {
        dt: 0.01,
        ..SimOptions::default()
    };
    let c = sim::simulate_continued(&plant, &ss, &cmd, 21.0, false, opts).unwrap();
    let (mut t, mut y, mut x0) = (Vec::new(), Vec::new(), None);
    for (ti, x) in c.samples().unwrap() {
        if ti >= T0 - 1e-9 {
            x0.get_or_insert_with(|| x.to_vec());
            t.push(ti);
            y.push(x[0] + x[1]);
        }
    }
    let x0 = x0.unwrap();
    let truth = [0, 1].map(|k| {
        let s = Z[k] * w[k];
        let wd = w[k] * (1.0 - Z[k] * Z[k]).sqrt();
        (x0[k], (x0[2 + k] + s * x0[k]) / wd)
    });
    (t, y, truth)
}

fn noisy(y: &[f64], seed: u64) -> Vec<f64> {
    let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let n = Normal::new(0.0, 0.01 * peak).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    y.iter().map(|v| v + n.sample(&mut rng)).collect()
}

fn csv(t: &[f64], y: &[f64]) -> String {
    let mut s = String::from("t_s,x_sum\n");
    for (a, b) in t.iter().zip(y) {
        s.push_str(&format!("{a},{b}\n"));
    }
    s
}

#[test]
fn noise_free_two_modes_give_the_simulated_state() {
    let (t, y, truth) = two_mode_decay();
    let f = identify_free_decay(&csv(&t, &y), &DecayOptions::default()).unwrap();
    let s = &f.signals[0];
    assert_eq!(s.modes_chosen_by, "bic");
    assert_eq!(s.fit.modes.len(), 2, "BIC picks two modes");
    for (k, m) in s.fit.modes.iter().enumerate() {
        assert!(
            (m.f_n_hz.value / F[k] - 1.0).abs() < 1e-7,
            "{k}: {}",
            m.f_n_hz.value
        );
        assert!((m.damping_ratio.value / Z[k] - 1.0).abs() < 1e-5, "{k}");
        let (a, b) = truth[k];
        assert!((m.amplitude.value / a.hypot(b) - 1.0).abs() < 1e-5, "{k}");
        assert!((m.phase_rad.value - (-b).atan2(a)).abs() < 1e-5, "{k}");
        // ω_d = ω_n √(1 − ζ²) between the reported fields
        let wd = m.omega_n_rad_per_s.value * (1.0 - m.damping_ratio.value.powi(2)).sqrt();
        assert!((m.omega_d_rad_per_s.value / wd - 1.0).abs() < 1e-12);
    }
    assert!((f.window.t_first_s - T0).abs() < 1e-9);
    let spec: PlantSpec = serde_json::from_value(f.modal_plant.clone()).unwrap();
    let PlantSpec::Modal { frequencies, .. } = spec else {
        panic!()
    };
    assert!((frequencies[1] / (2.0 * PI * F[1]) - 1.0).abs() < 1e-7);
}

#[test]
fn one_percent_noise_frequency_to_0_2_percent_damping_to_10_percent() {
    let (t, y, _) = two_mode_decay();
    for seed in 0..5 {
        let f = identify_free_decay(&csv(&t, &noisy(&y, seed)), &DecayOptions::default()).unwrap();
        let modes = &f.signals[0].fit.modes;
        assert_eq!(modes.len(), 2, "seed {seed}: BIC picks two modes");
        for (k, m) in modes.iter().enumerate() {
            assert!(
                (m.f_n_hz.value / F[k] - 1.0).abs() < 2e-3,
                "seed {seed} mode {k}"
            );
            assert!(
                (m.damping_ratio.value / Z[k] - 1.0).abs() < 0.1,
                "seed {seed} mode {k}"
            );
        }
    }
}

/// 200 seeded replicates: each 95 % interval (f_n, ζ of both modes) covers the truth in
/// 90–99 % of them.
#[test]
fn ninety_five_percent_intervals_cover_the_truth() {
    let (t, y, truth) = two_mode_decay();
    let mut covered = [0usize; 6];
    let n = 200;
    for seed in 0..n {
        let f = fit_decay(&t, &noisy(&y, 1000 + seed), Some(2)).unwrap();
        for (k, m) in f.modes.iter().enumerate() {
            covered[3 * k] += m.f_n_hz.covers(F[k]) as usize;
            covered[3 * k + 1] += m.damping_ratio.covers(Z[k]) as usize;
            covered[3 * k + 2] += m.amplitude.covers(truth[k].0.hypot(truth[k].1)) as usize;
        }
    }
    for c in covered {
        let rate = c as f64 / n as f64;
        assert!((0.90..=0.99).contains(&rate), "coverage {covered:?}");
    }
}

/// The nonlinear response (time, state) of `truth` to `cmd`, sampled every `dt` over the first
/// 5 s (the command, then rest).
fn five_seconds(truth: &Plant, cmd: &Command, dt: f64) -> Vec<(f64, Vec<f64>)> {
    let ss = truth.linear().state_space();
    let opts = SimOptions {
        dt,
        ..SimOptions::default()
    };
    let c = sim::simulate_continued(truth, &ss, cmd, 5.0, true, opts).unwrap();
    c.samples()
        .unwrap()
        .into_iter()
        .map(|(t, x)| (t, x.to_vec()))
        .collect()
}

/// The paper's tank (Table 3 problem) with truth depth +6 % and cable −4 %: 5 s of θ and Σq
/// at 200 Hz after a TORB move, 1 % noise. Returns the record and the true (h, l).
fn table3_torb_record() -> (String, f64, f64) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json");
    let problem =
        psc::internals::problem::load_problem(&std::fs::read_to_string(path).unwrap()).unwrap();
    let Plant::Tank(tank) = Plant::from_spec(&problem.plant) else {
        panic!()
    };
    let (h, l) = (tank.params.depth * 1.06, tank.params.cable_length * 0.96);
    let truth = psc::internals::plant::perturbed_tank(&tank, 0.06, -0.04);
    let cmd = torb(&problem.limits);
    let dt = 0.005;
    let samples = five_seconds(&truth, &cmd, dt);
    let n = truth.coordinates();
    let theta: Vec<f64> = samples.iter().map(|s| s.1[0]).collect();
    let sq: Vec<f64> = samples.iter().map(|s| s.1[1..n].iter().sum()).collect();
    let (theta, sq) = (noisy(&theta, 7), noisy(&sq, 8));
    // ü as an integrating (anti-aliased) acquisition records it: the mean over each sample's
    // cell [t_k − dt/2, t_k + dt/2) (from 0 for the first), i.e. the jib velocity's change
    let mut rec = String::from("t_s,u_ddot_m_per_s2,theta_rad,sum_q_m\n");
    for k in 0..samples.len() {
        let t = k as f64 * dt;
        let (a, b) = ((t - 0.5 * dt).max(0.0), t + 0.5 * dt);
        let v = cmd.velocity_at(&[a, b]);
        let u = (v[1] - v[0]) / (b - a);
        rec.push_str(&format!("{t},{u},{},{}\n", theta[k], sq[k]));
    }
    (rec, h, l)
}

/// Grey-box on the paper's tank: depth and cable length within 1 %, inside their 95 % intervals.
#[test]
fn grey_box_recovers_depth_and_cable_length() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json");
    let text = std::fs::read_to_string(path).unwrap();
    let problem = psc::internals::problem::load_problem(&text).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let (rec, h, l) = table3_torb_record();
    let fit = ["depth".to_string(), "cable_length".to_string()];
    let g = identify_grey_box(&rec, &problem, &json, &fit, None, None).unwrap();
    for (p, want) in g.parameters.iter().zip([h, l]) {
        let e = &p.estimate;
        assert!(
            (e.value / want - 1.0).abs() < 0.01,
            "{}: {} vs {want}",
            p.parameter,
            e.value
        );
        assert!(e.covers(want), "{p:?} vs {want}");
    }
    // the written problem carries the fitted plant and the band, and is a valid problem
    let out = serde_json::to_string(&g.identified_problem).unwrap();
    let p2 = psc::internals::problem::load_problem(&out).unwrap();
    let PlantSpec::SuspendedTank { cable_length, .. } = p2.plant else {
        panic!()
    };
    assert_eq!(cable_length, g.parameters[1].estimate.value);
    assert!(out.contains("\"minimax\""));
}

/// The committed records of problems/records/ are these generators' output (regenerate with
/// PSC_WRITE_RECORDS=1 cargo test --release --test identify committed).
#[test]
fn committed_records_are_current() {
    let (t, y, _) = two_mode_decay();
    let (grey, _, _) = table3_torb_record();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/records");
    for (name, text) in [
        ("two-mode-decay.csv", csv(&t, &noisy(&y, 42))),
        ("table3-torb.csv", grey),
    ] {
        let path = dir.join(name);
        if std::env::var_os("PSC_WRITE_RECORDS").is_some() {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &text).unwrap();
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "{name}");
    }
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("psc-identify-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Bad records exit 2 with the row and column, and write nothing.
#[test]
fn bad_records_are_refused_and_nothing_is_written() {
    let (t, y, _) = two_mode_decay();
    let good = csv(&t, &y);
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let swap = |mut l: Vec<String>, i: usize, text: &str| {
        l[i] = text.to_string();
        l.join("\n") + "\n"
    };
    let sparse: String = std::iter::once("t_s,x_sum".to_string())
        .chain(t.iter().zip(&y).step_by(4).map(|(a, b)| format!("{a},{b}")))
        .collect::<Vec<_>>()
        .join("\n");
    let short: String = good.lines().take(60).collect::<Vec<_>>().join("\n");
    let constant: String = std::iter::once("t_s,x_sum".to_string())
        .chain(t.iter().map(|a| format!("{a},0.5")))
        .collect::<Vec<_>>()
        .join("\n");
    let t10 = &t[10];
    let cases: Vec<(String, Vec<&str>, &str)> = vec![
        (
            swap(lines.clone(), 11, &format!("{},1", t[9])),
            vec![],
            "row 12, column t_s",
        ),
        (
            swap(lines.clone(), 11, &format!("{},1", t10 + 0.004)),
            vec![],
            "uniform",
        ),
        (
            swap(lines.clone(), 5, &format!("{},NaN", t[4])),
            vec![],
            "row 6, column x_sum",
        ),
        (sparse, vec![], "samples per period"),
        (short, vec![], "shorter than one period"),
        (constant, vec![], "constant"),
        (
            good.clone(),
            vec!["--signal", "theta_rad"],
            "column theta_rad: is missing",
        ),
    ];
    lines.clear();
    for (k, (text, extra, want)) in cases.into_iter().enumerate() {
        let dir = temp_dir(&format!("bad{k}"));
        std::fs::create_dir_all(&dir).unwrap();
        let rec = dir.join("rec.csv");
        std::fs::write(&rec, text).unwrap();
        let out = dir.join("out");
        let mut args: Vec<String> = vec!["identify".into(), rec.display().to_string()];
        args.extend(extra.iter().map(|s| s.to_string()));
        args.extend(["--out".into(), out.display().to_string()]);
        assert_eq!(psc::internals::cli::main_with_args(&args), 2, "case {k}");
        assert!(!out.exists(), "case {k}: nothing written");
        // the message names the place: run the library for the text
        let text = std::fs::read_to_string(&rec).unwrap();
        let signals = extra
            .get(1)
            .map(|s| vec![s.to_string()])
            .unwrap_or_default();
        let opts = DecayOptions {
            signals,
            ..DecayOptions::default()
        };
        let e = identify_free_decay(&text, &opts).unwrap_err().to_string();
        assert!(e.contains(want), "case {k}: {e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
    // the size cap is checked before reading
    assert_eq!(
        psc::internals::identify::record::MAX_RECORD_BYTES,
        256 << 20
    );
}

/// A good record through the command line: JSON, Markdown and SVG in --out.
#[test]
fn cli_writes_json_markdown_and_the_plot() {
    let (t, y, _) = two_mode_decay();
    let dir = temp_dir("good");
    std::fs::create_dir_all(&dir).unwrap();
    let rec = dir.join("decay.csv");
    std::fs::write(&rec, csv(&t, &noisy(&y, 3))).unwrap();
    let out = dir.join("out");
    let args: Vec<String> = vec![
        "identify".into(),
        rec.display().to_string(),
        "--modes".into(),
        "2".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    assert_eq!(psc::internals::cli::main_with_args(&args), 0);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("decay-identify.json")).unwrap())
            .unwrap();
    let f = json["signals"][0]["modes"][1]["f_n_hz"]["value"]
        .as_f64()
        .unwrap();
    assert!((f / F[1] - 1.0).abs() < 2e-3);
    let svg = std::fs::read_to_string(out.join("decay-identify.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("power spectrum"));
    assert!(
        std::fs::read_to_string(out.join("decay-identify.md"))
            .unwrap()
            .contains("| 2 |")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A record without the input column, naming the design whose command was run: the Table 3
/// smooth design, re-designed by psc from the problem, on the tank with a 3 % longer cable.
#[test]
fn grey_box_from_a_named_design() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json");
    let text = std::fs::read_to_string(path).unwrap();
    let problem = psc::internals::problem::load_problem(&text).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let r = psc::internals::run::run_problem(&problem).unwrap();
    let d = r.designs.iter().find(|d| d.label == "smooth").unwrap();
    let cmd = Command::psc(
        d.basis_coefficients.as_ref().unwrap(),
        d.tau.unwrap(),
        d.cruise_time.unwrap(),
    );
    let Plant::Tank(tank) = Plant::from_spec(&problem.plant) else {
        panic!()
    };
    let truth = psc::internals::plant::perturbed_tank(&tank, 0.0, 0.03);
    let dt = 0.005;
    let samples = five_seconds(&truth, &cmd, dt);
    let theta = noisy(&samples.iter().map(|s| s.1[0]).collect::<Vec<_>>(), 11);
    let mut rec = String::from("t_s,theta_rad\n");
    for (k, th) in theta.iter().enumerate() {
        rec.push_str(&format!("{},{th}\n", k as f64 * dt));
    }
    let fit = ["cable_length".to_string()];
    let g = identify_grey_box(&rec, &problem, &json, &fit, None, Some("smooth")).unwrap();
    let want = tank.params.cable_length * 1.03;
    let e = &g.parameters[0].estimate;
    assert!(
        (e.value / want - 1.0).abs() < 0.01 && e.covers(want),
        "{e:?} vs {want}"
    );
    let bad = identify_grey_box(&rec, &problem, &json, &fit, None, Some("nope")).unwrap_err();
    assert_eq!(bad.path, "--design");
}
