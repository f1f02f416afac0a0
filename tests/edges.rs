//! Trust at the edges (issue 10): merges that would mix problems, output files that would
//! overwrite each other, references that vanish, and the damped-mode amplitude. Each test
//! failed on the code before the fix.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{BIN, code, stderr, tmp};

fn psc(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().to_string())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// A small tank problem with a depth sweep (cheap to shard).
fn small(name: &str, depth: f64) -> String {
    format!(
        r#"{{"name": "{name}",
  "plant": {{"kind": "suspended_tank",
            "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
            "liquid": {{"depth": {depth}, "density": 1000.0}}, "cable_length": 0.3, "modes": 1}},
  "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
  "designs": [{{"label": "smooth", "smoothness": "smooth", "tau": 1.6}}],
  "robustness": {{"depth": {{"range": [-0.3, 0.3], "points": 7}}}},
  "baselines": ["zv"]}}"#
    )
}

/// `psc batch INPUT --out OUT`.
fn batch(input: &Path, out: &Path) -> Output {
    Command::new(BIN)
        .arg("batch")
        .arg(input)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs shard k of n of the problems in `input` into a fresh folder.
fn shard(input: &Path, k: usize, n: usize, tag: &str) -> PathBuf {
    let d = tmp(&format!("shard-{tag}-{k}-of-{n}"));
    let r = Command::new(BIN)
        .arg("batch")
        .arg(input)
        .arg("--out")
        .arg(&d)
        .args(["--shard", &format!("{k}/{n}"), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    d
}

fn merge(dirs: &[&PathBuf], out: &Path) -> Output {
    Command::new(BIN)
        .arg("merge")
        .args(dirs)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .output()
        .unwrap()
}

#[test]
fn merge_refuses_shards_that_do_not_form_one_set() {
    let a = tmp("merge-a");
    write(&a, "p.json", &small("p", 0.025));
    let b = tmp("merge-b");
    write(&b, "p.json", &small("p", 0.05)); // same layout, different problem
    let (a1, a2) = (shard(&a, 1, 2, "a"), shard(&a, 2, 2, "a"));
    let b2 = shard(&b, 2, 2, "b");
    let a3 = shard(&a, 2, 3, "a");

    let ok = tmp("merge-ok");
    let r = merge(&[&a1, &a2], &ok);
    assert_eq!(code(&r), 0, "{}", stderr(&r));

    // Two different problem sets with the same layout: refused, naming the shard and the cause.
    let out = tmp("merge-mixed");
    let r = merge(&[&a1, &b2], &out);
    assert_eq!(code(&r), 2);
    let e = stderr(&r);
    assert!(e.contains("fingerprint") && e.contains("differs"), "{e}");
    assert!(
        e.contains("p.json") && e.contains("changed problem file"),
        "{e}"
    );
    assert!(names(&out).is_empty(), "nothing written: {:?}", names(&out));

    // Missing, duplicated, and from another N.
    let r = merge(&[&a1], &out);
    assert_eq!(code(&r), 2);
    assert!(
        stderr(&r).contains("shard 2/2 is missing"),
        "{}",
        stderr(&r)
    );
    let r = merge(&[&a1, &a1, &a2], &out);
    assert_eq!(code(&r), 2);
    assert!(stderr(&r).contains("appears twice"), "{}", stderr(&r));
    let r = merge(&[&a1, &a3], &out);
    assert_eq!(code(&r), 2);
    assert!(
        stderr(&r).contains("shard 2 of 3") || stderr(&r).contains("one --shard K/N set"),
        "{}",
        stderr(&r)
    );

    // A shard file edited after it was written no longer matches its fingerprint.
    let f = a2.join("SHARD-2-of-2.json");
    let text = std::fs::read_to_string(&f).unwrap();
    std::fs::write(&f, text.replace("\"distance\":0.6", "\"distance\":0.61")).unwrap();
    let r = merge(&[&a1, &a2], &out);
    assert_eq!(code(&r), 2);
    assert!(
        stderr(&r).contains("does not match its contents"),
        "{}",
        stderr(&r)
    );
    assert!(names(&out).is_empty());
}

#[test]
fn problems_whose_outputs_collide_are_refused_before_anything_is_written() {
    let input = tmp("dup-in");
    write(&input, "a.json", &small("same", 0.025));
    write(&input, "b.json", &small("same", 0.05));
    let out = tmp("dup-out");
    let r = batch(&input, &out);
    assert_eq!(code(&r), 2);
    let e = stderr(&r);
    assert!(
        e.contains("a.json") && e.contains("b.json") && e.contains("same.json"),
        "{e}"
    );
    assert!(names(&out).is_empty());

    // Case-insensitive, and across kinds of file: "x-sweeps" writes x-sweeps.json, the
    // problem "X" writes x-sweeps.csv … and "x-command" vs X's figure.
    let input = tmp("dup-case");
    write(&input, "a.json", &small("Same", 0.025));
    write(&input, "b.json", &small("same", 0.05));
    let r = batch(&input, &out);
    assert_eq!(code(&r), 2, "{}", stderr(&r));

    // The batch's own files are reserved.
    let input = tmp("dup-summary");
    write(&input, "a.json", &small("SUMMARY", 0.025));
    let r = batch(&input, &out);
    assert_eq!(code(&r), 2);
    assert!(stderr(&r).contains("reserved"), "{}", stderr(&r));
    assert!(names(&out).is_empty());
}

#[test]
fn a_rerun_removes_the_files_of_the_old_run_and_only_those() {
    let input = tmp("stale-in");
    let a = write(&input, "a.json", &small("first", 0.025));
    let out = tmp("stale-out");
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let run = || {
        Command::new(BIN)
            .arg("batch")
            .arg(&input)
            .arg("--out")
            .arg(&out)
            .arg("--quiet")
            .output()
            .unwrap()
    };
    assert_eq!(code(&run()), 0);
    assert!(names(&out).contains(&"first.json".to_string()));
    std::fs::write(&a, small("second", 0.025)).unwrap();
    assert_eq!(code(&run()), 0);
    let n = names(&out);
    assert!(!n.iter().any(|f| f.starts_with("first")), "{n:?}");
    assert!(n.contains(&"second.json".to_string()) && n.contains(&"notes.txt".to_string()));
    let manifest = std::fs::read_to_string(out.join("MANIFEST.txt")).unwrap();
    assert!(manifest.contains("second.json") && !manifest.contains("first.json"));
}

#[test]
fn usage_and_file_errors_exit_2_with_a_clear_message() {
    let r = psc(&["batch", "problems", "--out", ""]);
    assert_eq!(code(&r), 2);
    assert!(stderr(&r).contains("--out"), "{}", stderr(&r));
    let r = psc(&[
        "batch",
        "problems",
        "--out",
        "/tmp/x",
        "--threads",
        "100000",
    ]);
    assert_eq!(code(&r), 2);
    assert!(stderr(&r).contains("--threads"), "{}", stderr(&r));
    let r = psc(&["run", "/dev/zero"]);
    assert_eq!(code(&r), 2);
    assert!(stderr(&r).contains("not a regular file"), "{}", stderr(&r));
    let r = psc(&["batch", "/dev/zero", "--out", "/tmp/x"]);
    assert_eq!(code(&r), 2);
    assert!(
        stderr(&r).contains("neither a regular file nor a folder"),
        "{}",
        stderr(&r)
    );
    // clap's conventions: `psc help run` and a suggestion for a typo.
    let r = psc(&["help", "run"]);
    assert_eq!(code(&r), 0);
    assert!(String::from_utf8_lossy(&r.stdout).contains("--out"));
    let r = psc(&["btach"]);
    assert_eq!(code(&r), 2);
    assert!(stderr(&r).contains("batch"), "{}", stderr(&r));
}

/// One mode at 10 Hz with d = 0.6, v = 0.3, a = 0.9: TORB's deceleration steps are exactly 20
/// periods apart, so TORB leaves no residual (7e-13). Vib% is then relative to the step
/// amplitude, and says so.
#[test]
fn vib_pct_stays_meaningful_where_torb_leaves_no_residual() {
    let text = r#"{"name": "modal10hz",
        "plant": {"kind": "modal", "frequencies": [62.83185307179586]},
        "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
        "designs": [{"label": "smooth", "smoothness": "smooth", "tau": "min"}],
        "robustness": {"frequency": {"range": [-0.3, 0.3], "points": 61}},
        "baselines": ["zv", "zvd", "ei", "mzv", "2hump_ei", "3hump_ei"]}"#;
    let p = psc::internals::problem::load_problem(text).unwrap();
    let r = psc::internals::run::run_problem(&p).unwrap();
    let torb = &r.torb.metrics;
    assert!(
        torb.vib_amp < 1e-11,
        "TORB leaves no residual: {}",
        torb.vib_amp
    );
    assert_eq!(
        torb.reference,
        Some(psc::internals::reference::ReferenceKind::Step)
    );
    let d = &r.designs[0];
    assert_eq!(d.status, "ok", "{:?}", d.reason);
    let check = d.check.as_ref().unwrap();
    assert!(check.passed && check.nonlinear_vib_pct_design_plant < 1e-6);
    for b in &r.baselines {
        // Every shaper cancels the mode it was designed on: no residual (was ZV 10.46%, EI 39.9%).
        assert!(
            b.metrics.vib_pct_of_torb < 1e-5,
            "{}: {}",
            b.label,
            b.metrics.vib_pct_of_torb
        );
        let f = b.robustness.as_ref().unwrap().frequency.as_ref().unwrap();
        assert!(f.width > 0.05, "{}: width {}", b.label, f.width);
        // TORB's residual vanishes wherever ω(1 + f) · 2 s is a multiple of 2π: f = k/20.
        let expect: Vec<f64> = (-6..=6).map(|k| k as f64 * 0.05).collect();
        assert_eq!(f.step_reference_factors.len(), expect.len(), "{}", b.label);
        for (a, e) in f.step_reference_factors.iter().zip(&expect) {
            assert!((a - e).abs() < 1e-9);
        }
    }
    // The same number through the closed form: ZV's residual on the mode is zero, so is its Vib%.
    let json = psc::internals::report::to_json(&r, false).unwrap();
    assert!(json.contains("\"reference\": \"step\""));
}

/// Where TORB is fine nothing is flagged (the committed results carry no `reference` field).
#[test]
fn committed_results_never_use_the_step_reference() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    for f in names(&dir).iter().filter(|f| f.ends_with(".json")) {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(
            !text.contains("\"reference\"") && !text.contains("step_reference"),
            "{f}"
        );
    }
}

#[test]
fn envelope_amplitude_equals_eq25_on_undamped_plants() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper-table3.json"),
    )
    .unwrap();
    let envelope = base.replacen('{', r#"{"amplitude": "envelope", "#, 1);
    let a =
        psc::internals::run::run_problem(&psc::internals::problem::load_problem(&base).unwrap())
            .unwrap();
    let b = psc::internals::run::run_problem(
        &psc::internals::problem::load_problem(&envelope).unwrap(),
    )
    .unwrap();
    for (x, y) in a.designs.iter().zip(&b.designs) {
        let (mx, my) = (x.metrics.as_ref().unwrap(), y.metrics.as_ref().unwrap());
        assert_eq!(mx.vib_amp, my.vib_amp);
        assert_eq!(mx.vib_pct_of_torb, my.vib_pct_of_torb);
    }
}

/// On a damped mode the envelope is the same at every phase of the free decay; Eq. 25 swings by
/// up to sqrt((1+ζ)/(1−ζ)).
#[test]
fn envelope_amplitude_is_phase_independent_on_a_damped_mode() {
    use psc::internals::plant::Plant;
    use psc::internals::sim::Amplitude;
    let (w, z) = (3.0f64, 0.2f64);
    let plant = Plant::from_spec(&psc::internals::problem::PlantSpec::Modal {
        frequencies: vec![w],
        damping_ratios: Some(vec![z]),
        participation: None,
    });
    let wd = w * (1.0 - z * z).sqrt();
    // x(t) = e^{−ζωt} cos(ω_d t): A(t) = e^{−ζωt}.
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for k in 0..200 {
        let t = k as f64 * 0.013;
        let e = (-z * w * t).exp();
        let x = e * (wd * t).cos();
        let v = e * (-z * w * (wd * t).cos() - wd * (wd * t).sin());
        let env = Amplitude::Envelope.measure(&plant, &[x, v]);
        assert!((env - e).abs() < 1e-12 * e, "t = {t}: {env} vs {e}");
        let ratio = Amplitude::Eq25.measure(&plant, &[x, v]) / e;
        lo = lo.min(ratio);
        hi = hi.max(ratio);
    }
    let spread = ((1.0 + z) / (1.0 - z)).sqrt();
    assert!(
        hi / lo > 0.95 * spread && hi / lo <= spread * (1.0 + 1e-9),
        "{}",
        hi / lo
    );
}

/// The collision check and `report::write_all` read one registry (`study::planned_files`):
/// every file a batch wrote must be one the check knew about.
#[test]
fn output_files_list_every_file_a_batch_writes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut known: Vec<String> = Vec::new();
    // problem files only: problems/records/ holds identification records, which batch skips
    for f in names(&root.join("problems"))
        .iter()
        .filter(|f| f.ends_with(".json"))
    {
        let text = std::fs::read_to_string(root.join("problems").join(f)).unwrap();
        known.extend(psc::internals::study::output_files(
            &psc::internals::problem::load_problem(&text).unwrap(),
        ));
    }
    for f in names(&root.join("results")) {
        if f == "SUMMARY.md" || f == "MANIFEST.txt" {
            continue;
        }
        assert!(
            known.contains(&f),
            "results/{f} is not in study::output_files"
        );
    }
}

/// A tank of `modes` sloshing modes (N = modes + 1 coordinates) with one minimax design over a
/// depth × cable band of `points`² samples and `extra` free coefficients; `tau` is its JSON.
fn minimax_problem(modes: usize, points: usize, extra: usize, tau: &str, grid: f64) -> String {
    format!(
        r#"{{"name": "cost",
  "plant": {{"kind": "suspended_tank",
            "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
            "liquid": {{"depth": 0.025, "density": 1000.0}}, "cable_length": 0.3, "modes": {modes}}},
  "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
  "designs": [{{"label": "mm", "smoothness": "smooth", "tau": {tau}, "tau_grid": {grid},
               "extra_degrees": {extra},
               "objective": {{"kind": "minimax", "depth": 0.2, "cable_length": 0.2, "points": {points}}}}}]}}"#
    )
}

/// The design-work cap (issue 24, item 9) by the README's cost model, computed here by hand:
/// a fixed-τ minimax solve costs points² × (modes + 1) × extra² units, at most 1.5e7. On
/// n = 20 (N = 21) with 41² band samples, 20 extra degrees cost 1681 · 21 · 400 = 1.412e7
/// (accepted), 21 cost 1681 · 21 · 441 = 1.557e7 (refused, naming the field and both numbers).
#[test]
fn design_work_cap_sits_between_its_neighbours() {
    let prepare = |text: &str| {
        let p = psc::internals::problem::load_problem(text).unwrap_or_else(|e| panic!("{e}"));
        psc::internals::run::prepare(&p)
            .map(|_| ())
            .map_err(|e| match e {
                psc::internals::error::Error::Input(e) => e,
                e => panic!("not bad input: {e}"),
            })
    };
    assert!(prepare(&minimax_problem(20, 41, 20, "1.6", 0.01)).is_ok());
    let e = prepare(&minimax_problem(20, 41, 21, "1.6", 0.01)).unwrap_err();
    assert_eq!(e.path, "designs[0].objective.points");
    let m = e.to_string();
    // 1681 · 21 · 441 = 15567741, at 6 significant digits.
    assert!(m.contains("cost 1.55677e7 solve units"), "{m}");
    assert!(m.contains("at most 1.5e7"), "{m}");
    // "exact_min" counts the grid's candidates and the bisections: on a 0.1 s grid from
    // v_f/a_max = 1/3 s to d/v_f = 2 s the candidates are 0.4 … 2.0 (17), and the bisection
    // from a 0.1 s bracket to 1e-9 s takes ⌈log2(1e8)⌉ = 27 steps (+1): 45 solves. With
    // 29² samples, N = 6, F = 8: 841 · 6 · 64 · 45 = 1.453e7 is accepted, 31² (961) gives
    // 1.661e7 and is refused.
    assert!(prepare(&minimax_problem(5, 29, 8, "\"exact_min\"", 0.1)).is_ok());
    let e = prepare(&minimax_problem(5, 31, 8, "\"exact_min\"", 0.1)).unwrap_err();
    assert_eq!(e.path, "designs[0].tau_grid", "{e}");
    assert!(e.to_string().contains("45 solves"), "{e}");
}

/// An infeasible fixed τ searches the grid for the smallest feasible τ only when that
/// search's worst case fits the design-work cap; otherwise the reason says it was skipped.
/// Here τ = 0.2 s < v_f/a_max is infeasible without a solve, and the 167-candidate search
/// of a 41² minimax on N = 6 with 8 free coefficients (167 × 645504 units) would not fit.
#[test]
fn a_fixed_tau_skips_an_unaffordable_fallback_search_and_says_so() {
    let p = psc::internals::problem::load_problem(&minimax_problem(5, 41, 8, "0.2", 0.01)).unwrap();
    let r = psc::internals::run::run_problem(&p).unwrap();
    let d = &r.designs[0];
    assert_eq!(d.status, psc::internals::result::DesignStatus::Infeasible);
    assert_eq!(d.smallest_feasible_tau, None);
    let reason = d.reason.as_deref().unwrap_or_default();
    assert!(
        reason.contains("was skipped: its 167 grid candidates"),
        "{reason}"
    );
}
