//! The time–robustness frontier (`"frontier"`), re-checked by other routes than the one psc
//! takes: every point's command against its rows (integrated linear model), |ü| ≤ a_max on a
//! dense grid with a Legendre evaluation written here, the travel distance by quadrature of
//! ü, the widths against the full sweeps (psc grows each band from nominal), the Pareto sets
//! by brute force; and sharded + merged runs against the unsharded one, byte for byte.

use psc::internals::frontier::PARAMETERS;
use psc::internals::result::{DesignStatus, FrontierOut, ParetoPoint};
use std::path::PathBuf;

mod common;
use common::{dense_max_abs_slope, files, run_ok, tmp};

/// The paper plant (h/W = 0.1, l/H = 0.6) with 3 modes, a minimal and an energy family, ZV,
/// two 21-point sweeps and 6 τ: small enough to re-check every point.
const PROBLEM: &str = r#"{
  "name": "frontier-check",
  "plant": {"kind": "suspended_tank",
            "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
            "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 3},
  "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
  "designs": [
    {"label": "minimal", "smoothness": "smooth", "tau": 1.6},
    {"label": "energy", "smoothness": "smooth", "tau": 1.6, "extra_degrees": 6,
     "objective": {"kind": "energy"}}
  ],
  "baselines": ["zv", "zvd"],
  "robustness": {"depth": {"range": [-0.3, 0.3], "points": 21},
                 "cable_length": {"range": [-0.5, 0.5], "points": 21}},
  "frontier": {"tau": {"range": [1.2, 1.95], "points": 6}}
}"#;

/// Shifted Legendre p(s) = Σ c_j P_j(2s − 1) by Bonnet's recurrence (not psc's Clenshaw).
fn legendre(c: &[f64], s: f64) -> f64 {
    let x = 2.0 * s - 1.0;
    let (mut p0, mut p1) = (1.0, x);
    let mut sum = c[0] + c.get(1).map_or(0.0, |c1| c1 * x);
    for (j, cj) in c.iter().enumerate().skip(2) {
        let k = (j - 1) as f64;
        let p2 = ((2.0 * k + 1.0) * x * p1 - k * p0) / (k + 1.0);
        sum += cj * p2;
        (p0, p1) = (p1, p2);
    }
    sum
}

/// ∫₀¹ f by composite 8-point Gauss–Legendre on `panels` panels.
fn gauss(f: impl Fn(f64) -> f64, panels: usize) -> f64 {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let h = 1.0 / panels as f64;
    (0..panels)
        .map(|k| {
            let mid = (k as f64 + 0.5) * h;
            X.iter()
                .zip(W)
                .map(|(x, w)| w * (f(mid + 0.5 * h * x) + f(mid - 0.5 * h * x)))
                .sum::<f64>()
                * 0.5
                * h
        })
        .sum()
}

fn frontier(result: &psc::internals::result::ProblemResult) -> &FrontierOut {
    result.frontier.as_ref().expect("a frontier")
}

#[test]
fn every_frontier_point_meets_its_rows_bound_distance_and_widths() {
    let problem = psc::internals::problem::load_problem(PROBLEM).unwrap();
    let result = psc::internals::run::run_problem(&problem).unwrap();
    let setup = psc::internals::run::prepare(&problem).unwrap();
    let plan =
        psc::internals::robustness::SweepPlan::new(&setup, problem.robustness.as_ref().unwrap())
            .unwrap();
    let f = frontier(&result);
    assert_eq!(f.taus, [1.2, 1.35, 1.5, 1.65, 1.8, 1.95]);
    let (d, v_f, a_max) = (0.6, 0.3, 0.9);
    let mut checked = 0;
    for fam in &f.families {
        assert_eq!(fam.points.len(), 6);
        for p in &fam.points {
            let Some(c) = &p.basis_coefficients else {
                assert_eq!(
                    p.status,
                    DesignStatus::Infeasible,
                    "{} τ {}",
                    fam.label,
                    p.tau
                );
                continue;
            };
            let tau = p.tau;
            // |ü| ≤ a_max on 20 001 points of the acceleration stage.
            let peak = (0..=20_000)
                .map(|i| legendre(c, i as f64 / 20_000.0).abs())
                .fold(0.0, f64::max);
            assert!(
                peak <= a_max * (1.0 + 1e-9),
                "{} τ {tau}: {peak}",
                fam.label
            );
            // ∫ü = v_f over the stage and the travel s_a + v_f t_c + s_d = d, where the
            // deceleration stage −ü, entered at v_f, covers s_d = ∫₀^τ (v_f − ∫₀^t ü) dt =
            // τ² ∫₀¹ s ü ds (s_a = s_d only for a symmetric ü).
            let v = tau * gauss(|s| legendre(c, s), 64);
            assert!((v - v_f).abs() < 1e-10, "{} τ {tau}: v = {v}", fam.label);
            let s_a = tau * tau * gauss(|s| (1.0 - s) * legendre(c, s), 64);
            let s_d = tau * tau * gauss(|s| s * legendre(c, s), 64);
            let t = p.manoeuvre_time.unwrap();
            let t_c = t - 2.0 * tau;
            let travel = s_a + v_f * t_c + s_d;
            assert!(
                (travel - d).abs() < 1e-9 * d,
                "{} τ {tau}: {travel}",
                fam.label
            );
            // The point's own check (psc's quadrature) says the same.
            let end = p.check.unwrap();
            assert!((end.distance_error_m - (travel - d)).abs() < 1e-9 * d);
            assert!(end.end_velocity.abs() < 1e-12, "{} τ {tau}", fam.label);
            // The rows: the integrated linear model at rest at T (relative to TORB's residual),
            // of the command the point's coefficients, τ and T give.
            let cmd = psc::internals::command::Command::psc(c, tau, t_c);
            let x = psc::internals::sim::integrate_final(
                &setup.plant,
                &setup.ss,
                &cmd,
                false,
                psc::internals::sim::SimOptions::default(),
            )
            .unwrap();
            let lin = psc::internals::reference::max_abs(&x) / setup.torb_linear_residual;
            assert!(lin < 1e-6, "{} τ {tau}: linear residual {lin:e}", fam.label);
            // The widths: the full sweeps give what the grown bands gave.
            let full = plan.evaluate(&cmd).unwrap();
            let w = p.widths.as_ref().unwrap();
            assert_eq!(w.depth, full.depth.as_ref().map(|s| s.width));
            assert_eq!(w.cable_length, full.cable_length.as_ref().map(|s| s.width));
            assert_eq!(w.frequency, None);
            checked += 1;
        }
    }
    assert!(checked >= 9, "only {checked} points with a command");
    // Baselines: their own robustness widths.
    assert_eq!(f.baselines.len(), 2);
    for (b, r) in f.baselines.iter().zip(&result.baselines) {
        assert_eq!(b.label, r.label);
        assert_eq!(b.manoeuvre_time, r.manoeuvre_time);
        let rb = r.robustness.as_ref().unwrap();
        assert_eq!(b.widths.depth, rb.depth.as_ref().map(|s| s.width));
    }
}

/// Whether `q` beats `p` in both manoeuvre time and width.
fn beats(q: &ParetoPoint, p: &ParetoPoint) -> bool {
    q.manoeuvre_time <= p.manoeuvre_time
        && q.width >= p.width
        && (q.manoeuvre_time < p.manoeuvre_time || q.width > p.width)
}

#[test]
fn pareto_sets_are_the_undominated_points() {
    let problem = psc::internals::problem::load_problem(PROBLEM).unwrap();
    let result = psc::internals::run::run_problem(&problem).unwrap();
    let f = frontier(&result);
    for p in PARAMETERS {
        let Some(set) = f.pareto.get(p) else {
            use psc::internals::reference::Parameter;
            assert!(
                matches!(p, Parameter::Frequency | Parameter::HoistEnd),
                "{p:?}"
            );
            continue;
        };
        // Every ok point and every baseline, collected here from the points themselves.
        let mut all = Vec::new();
        for fam in &f.families {
            for pt in fam.points.iter().filter(|pt| pt.status == DesignStatus::Ok) {
                all.push(ParetoPoint {
                    label: fam.label.clone(),
                    tau: Some(pt.tau),
                    manoeuvre_time: pt.manoeuvre_time.unwrap(),
                    width: pt.widths.as_ref().unwrap().get(p).unwrap(),
                });
            }
        }
        for b in &f.baselines {
            all.push(ParetoPoint {
                label: b.label.clone(),
                tau: None,
                manoeuvre_time: b.manoeuvre_time,
                width: b.widths.get(p).unwrap(),
            });
        }
        for q in &all {
            let undominated = !all.iter().any(|r| beats(r, q));
            assert_eq!(set.contains(q), undominated, "{p:?}: {q:?}");
        }
        assert!(!set.is_empty());
        for w in set.windows(2) {
            assert!(w[0].manoeuvre_time <= w[1].manoeuvre_time && w[0].width <= w[1].width);
        }
        // The shortest ok point is always on the front (nothing is shorter).
        let shortest = all
            .iter()
            .map(|q| q.manoeuvre_time)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(set[0].manoeuvre_time, shortest);
    }
}

#[test]
fn frontier_files_are_the_same_for_any_thread_count_and_sharding() {
    let input = tmp("in");
    std::fs::write(input.join("frontier-check.json"), PROBLEM).unwrap();
    let run = |out: &PathBuf, extra: &[&str]| {
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "batch".as_ref(),
            input.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--quiet".as_ref(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        run_ok(&args);
    };
    let one = tmp("threads1");
    run(&one, &["--threads", "1"]);
    let two = tmp("threads2");
    run(&two, &["--threads", "2"]);
    assert_eq!(files(&one), files(&two));
    let names: Vec<String> = files(&one).into_iter().map(|f| f.0).collect();
    for f in ["frontier-check-frontier.csv", "frontier-check-frontier.svg"] {
        assert!(names.iter().any(|n| n == f), "{f} missing from {names:?}");
    }
    // The CSV: a row per (family, τ) and per baseline; its pareto column names exactly the
    // sets of the JSON.
    let csv = std::fs::read_to_string(one.join("frontier-check-frontier.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2 * 6 + 2);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("frontier-check.json")).unwrap())
            .unwrap();
    let depth_front = json["frontier"]["pareto"]["depth"].as_array().unwrap();
    let on_front = rows.iter().filter(|r| r[11].contains("depth")).count();
    assert_eq!(on_front, depth_front.len());
    // The figure: a panel per swept parameter, a marker per baseline and panel.
    let svg = std::fs::read_to_string(one.join("frontier-check-frontier.svg")).unwrap();
    assert!(svg.contains("(a) depth") && svg.contains("(b) cable length"));
    assert!(svg.contains("Pareto front") && svg.contains("zvd (shaper)"));
    // ZV a circle, ZVD a square: in each panel and in its legend.
    assert_eq!(svg.matches(r#"r="3.50""#).count(), 2 * 2, "circles");
    assert_eq!(svg.matches("<polygon").count(), 2 * 2, "squares");
    let mut shards = Vec::new();
    for k in 1..=3 {
        let d = tmp(&format!("shard{k}"));
        run(&d, &["--shard", &format!("{k}/3")]);
        shards.push(d);
    }
    let merged = tmp("merged");
    let mut args: Vec<&std::ffi::OsStr> = vec!["merge".as_ref()];
    args.extend(shards.iter().map(|s| s.as_os_str()));
    args.extend(["--out".as_ref(), merged.as_os_str(), "--quiet".as_ref()]);
    run_ok(&args);
    assert_eq!(files(&one), files(&merged));
}

/// The committed frontiers pass through the committed robust-vs-minimal designs: at τ = 1.6 s
/// each family's point is that problem's design (same plant, same sweeps), to the last bit.
#[test]
fn committed_frontiers_meet_the_robust_vs_minimal_designs_at_their_tau() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("results");
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(root.join(name)).unwrap()).unwrap()
    };
    for h in ["01", "02", "04"] {
        let f = read(&format!("frontier-hw{h}.json"));
        let r = read(&format!("robust-vs-minimal-hw{h}.json"));
        let mut met = 0;
        for fam in f["frontier"]["families"].as_array().unwrap() {
            let d = r["designs"]
                .as_array()
                .unwrap()
                .iter()
                .find(|d| d["label"] == fam["label"])
                .unwrap();
            let p = fam["points"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p["tau"] == 1.6)
                .unwrap();
            assert_eq!(p["status"], d["status"], "hw{h} {}", fam["label"]);
            assert_eq!(p["basis_coefficients"], d["basis_coefficients"]);
            assert_eq!(p["manoeuvre_time"], d["manoeuvre_time"]);
            for param in ["depth", "cable_length"] {
                assert_eq!(
                    p["widths"][param], d["robustness"][param]["width"],
                    "hw{h} {} {param}",
                    fam["label"]
                );
            }
            met += 1;
        }
        assert_eq!(met, 6, "hw{h}");
    }
}

/// `psc batch` on one problem file `<name>.json` holding `text`; the output folder.
fn batch_one(name: &str, text: &str) -> PathBuf {
    let input = tmp(&format!("{name}-in"));
    std::fs::write(input.join(format!("{name}.json")), text).unwrap();
    let out = tmp(&format!("{name}-out"));
    run_ok(&[
        "batch".as_ref(),
        input.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--quiet".as_ref(),
    ]);
    out
}

/// Runs of consecutive grid points, by the gaps between the τ themselves (not their indices).
fn runs_by_gaps(taus: &[f64], step: f64) -> Vec<[f64; 2]> {
    let mut runs: Vec<[f64; 2]> = Vec::new();
    for &t in taus {
        match runs.last_mut() {
            Some(r) if t - r[1] < 1.5 * step => r[1] = t,
            _ => runs.push([t, t]),
        }
    }
    runs
}

/// Issue 19 §3: the unsmooth n = 3 design of Table 4 is infeasible at τ = 1.98 s inside its
/// feasible range. The scan's intervals are the runs of its feasible τ, the hull is the range,
/// and a frontier over 1.96–2.00 s (fixed-τ solves, another route) finds the same hole.
#[test]
fn feasible_intervals_are_the_runs_of_the_feasible_taus() {
    let text = r#"{
  "name": "hole",
  "plant": {"kind": "suspended_tank",
            "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
            "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 3},
  "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
  "designs": [{"label": "unsmooth-min", "smoothness": "unsmooth", "tau": "min",
               "tau_grid": 0.01, "scan": true}],
  "robustness": {"depth": {"range": [-0.2, 0.2], "points": 5}},
  "frontier": {"tau": {"range": [1.96, 2.0], "points": 5}}
}"#;
    let problem = psc::internals::problem::load_problem(text).unwrap();
    let result = psc::internals::run::run_problem(&problem).unwrap();
    let d = &result.designs[0];
    let search = d.tau_search.as_ref().unwrap();
    let taus = search.feasible_taus.as_ref().unwrap();
    let runs = search.feasible_intervals.as_ref().unwrap();
    assert_eq!(runs, &runs_by_gaps(taus, 0.01));
    assert!(runs.len() >= 2, "a hole: {runs:?}");
    assert!(runs.contains(&[1.99, 2.0]), "{runs:?}");
    // The hull: the first and last feasible τ, T = τ + d/v_f.
    let range = d.feasible_range.unwrap();
    assert!((range[0] - (runs[0][0] + 2.0)).abs() < 1e-9);
    assert!((range[1] - (runs.last().unwrap()[1] + 2.0)).abs() < 1e-9);
    let fam = &frontier(&result).families[0];
    let feasible: Vec<f64> = fam
        .points
        .iter()
        .filter(|p| p.status != DesignStatus::Infeasible)
        .map(|p| p.tau)
        .collect();
    assert_eq!(fam.feasible_intervals, runs_by_gaps(&feasible, 0.01));
    assert_eq!(fam.feasible_intervals, [[1.96, 1.97], [1.99, 2.0]]);
    // The Markdown lists both sets.
    let out = batch_one("hole", text);
    let md = std::fs::read_to_string(out.join("hole.md")).unwrap();
    let listed = |runs: &[[f64; 2]]| {
        runs.iter()
            .map(|[a, b]| format!("[{a:.3}, {b:.3}]"))
            .collect::<Vec<_>>()
            .join(" ∪ ")
    };
    assert!(
        md.contains(&format!("unsmooth-min: {}.", listed(runs))),
        "{md}"
    );
    assert!(
        md.contains("unsmooth-min: [1.960, 1.970] ∪ [1.990, 2.000]."),
        "{md}"
    );
}

/// Issue 19 §3: h/W = 0.15, cable 0.35 m, τ = 1.84 s. Fictitious rows on one sloshing mode
/// only leave the bands narrower than the minimal design's; the Markdown says so under the
/// table, for exactly the robust designs whose JSON widths are below the minimal's (energy is
/// not a robustness objective and is never warned about).
#[test]
fn the_markdown_warns_where_a_robust_design_is_narrower_than_the_minimal_one() {
    let design = |label: &str, extra: usize, objective: &str| {
        format!(
            r#"{{"label": "{label}", "smoothness": "smooth", "tau": 1.84, "extra_degrees": {extra}, "objective": {objective}}}"#
        )
    };
    let designs = [
        r#"{"label": "minimal", "smoothness": "smooth", "tau": 1.84}"#.to_string(),
        design("fict-1", 4, r#"{"kind": "fictitious", "modes": [1]}"#),
        design("fict-2", 4, r#"{"kind": "fictitious", "modes": [2]}"#),
        design("fict-3", 4, r#"{"kind": "fictitious", "modes": [3]}"#),
        design("deriv", 4, r#"{"kind": "derivative"}"#),
        design("energy", 8, r#"{"kind": "energy"}"#),
    ];
    let text = format!(
        r#"{{"name": "narrow",
  "plant": {{"kind": "suspended_tank",
            "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
            "liquid": {{"depth": 0.0375, "density": 1000.0}}, "cable_length": 0.35, "modes": 3}},
  "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
  "designs": [{}],
  "robustness": {{"depth": {{"range": [-0.3, 0.3], "points": 21}},
                 "cable_length": {{"range": [-0.5, 0.5], "points": 21}}}}}}"#,
        designs.join(", ")
    );
    let out = batch_one("narrow", &text);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("narrow.json")).unwrap()).unwrap();
    let md = std::fs::read_to_string(out.join("narrow.md")).unwrap();
    let designs = json["designs"].as_array().unwrap();
    let band = |d: &serde_json::Value, p: &str| {
        let s = &d["robustness"][p];
        let b = s["band"].as_array().unwrap();
        // The width is the band's length (its two ends, not the `width` field).
        (
            b[1].as_f64().unwrap() - b[0].as_f64().unwrap(),
            s["open"].as_bool().unwrap(),
        )
    };
    let minimal = &designs[0];
    let mut warned = Vec::new();
    for d in &designs[1..] {
        let label = d["label"].as_str().unwrap();
        let robust = label != "energy";
        let narrower = ["depth", "cable_length"].iter().any(|p| {
            let ((w, open), (wm, _)) = (band(d, p), band(minimal, p));
            w < wm && !open
        });
        let line = format!("Warning: robust design **{label}** (");
        assert_eq!(
            md.contains(&line),
            robust && narrower,
            "{label}: robust {robust}, narrower {narrower}\n{md}"
        );
        if robust && narrower {
            warned.push(label.to_string());
        }
    }
    // The case of the issue: some robust design here is narrower than the minimal one.
    assert!(!warned.is_empty(), "{md}");
    assert!(!md.contains("**fict-1**"), "{md}");
}

/// Issue 19 §3: every design and frontier point reports its peak |u⃛| = max |dü/ds| / τ, at
/// least the dense-grid maximum and within 1e-6 of it; only unsmooth ones flag ü's steps.
#[test]
fn max_abs_jerk_is_the_peak_of_the_derivative_and_steps_are_flagged() {
    let text = PROBLEM.replace(
        r#"{"label": "minimal", "smoothness": "smooth", "tau": 1.6},"#,
        r#"{"label": "minimal", "smoothness": "smooth", "tau": 1.6},
    {"label": "unsmooth", "smoothness": "unsmooth", "tau": 1.6},
    {"label": "semismooth", "smoothness": "semismooth", "tau": 1.6},"#,
    );
    let problem = psc::internals::problem::load_problem(&text).unwrap();
    let result = psc::internals::run::run_problem(&problem).unwrap();
    let check = |what: &str, c: &[f64], tau: f64, jerk: f64| {
        let dense = dense_max_abs_slope(c) / tau;
        assert!(
            jerk >= dense * (1.0 - 1e-12) && jerk <= dense * (1.0 + 1e-6),
            "{what}: {jerk} against dense {dense}"
        );
    };
    assert_eq!(result.designs.len(), 4);
    for d in &result.designs {
        check(
            &d.label,
            d.basis_coefficients.as_ref().unwrap(),
            d.tau.unwrap(),
            d.max_abs_jerk.unwrap(),
        );
        assert_eq!(d.jerk_steps, d.label == "unsmooth", "{}", d.label);
    }
    // An unsmooth ü starts at ü(0) ≠ 0: the step the flag stands for.
    let u = &result.designs[1];
    assert!(legendre(u.basis_coefficients.as_ref().unwrap(), 0.0).abs() > 1e-3);
    let mut points = 0;
    for fam in &frontier(&result).families {
        for p in fam.points.iter().filter(|p| p.basis_coefficients.is_some()) {
            check(
                &format!("{} τ {}", fam.label, p.tau),
                p.basis_coefficients.as_ref().unwrap(),
                p.tau,
                p.max_abs_jerk.unwrap(),
            );
            assert_eq!(p.jerk_steps, fam.smoothness == "unsmooth");
            points += 1;
        }
    }
    assert!(points >= 6, "{points}");
}
