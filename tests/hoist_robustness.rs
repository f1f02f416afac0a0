//! Robustness studies on a hoisting pendulum (issue 22 item 7): every perturbed plant flies its
//! own hoist over each command's own T. A sweep point at factor f is checked against the same
//! command flown on the problem file edited by hand (`plant.hoist.to` set to
//! l₀ + (1 + f)(l_end − l₀) for `hoist_end`; `plant.cable_length` and `plant.hoist.to` both
//! scaled by 1 + f for `cable_length`), as is a Monte Carlo sample from its drawn factors; and
//! a Monte Carlo and a frontier run end to end, byte-identical on 1 and 2 threads.

use psc::internals::command::Command;
use psc::internals::problem::{MonteCarloSpec, ValidProblem, load_problem};
use psc::internals::robustness::monte_carlo::draw;
use psc::internals::run::{design, prepare, run_problem};
use psc::internals::sim::integrate_final;
use serde_json::{Value, json};

mod common;
use common::{files, run_ok, tmp};

/// A pendulum hoisting from `l0` to `l1` (the hoist in a window of the move for `linear`), one
/// smooth design, and the given robustness block.
fn problem(l0: f64, l1: f64, linear: bool, robustness: Value) -> Value {
    let hoist = if linear {
        json!({"to": l1, "start": 0.1, "duration": 0.7, "shape": "linear"})
    } else {
        json!({"to": l1})
    };
    json!({
        "name": "hoist-robustness",
        "plant": {"kind": "pendulum", "cable_length": l0, "damping_ratio": 0.01, "hoist": hoist},
        "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
        "designs": [{"label": "smooth", "smoothness": "smooth", "tau": 1.2, "extra_degrees": 2}],
        "robustness": robustness
    })
}

fn load(v: &Value) -> ValidProblem {
    load_problem(&v.to_string()).unwrap_or_else(|e| panic!("{e}"))
}

/// Vib% of TORB of `cmd` on the (hoisting) simulation plant of `edited`, flown by the
/// nonlinear integrator as the sweeps fly it, TORB over its own T on the same plant.
fn vib_pct_on(edited: &Value, cmd: &Command) -> f64 {
    let setup = prepare(&load(edited)).unwrap();
    assert!(
        !setup.sim_plant.is_time_invariant(),
        "the edited plant hoists"
    );
    let amp = |c: &Command| {
        let x = integrate_final(&setup.sim_plant, &setup.sim_ss, c, true, setup.opts).unwrap();
        setup.amplitude.measure(&setup.sim_plant, &x)
    };
    100.0 * amp(cmd) / amp(&setup.torb_cmd)
}

/// The nominal design's command.
fn command_of(p: &Value) -> Command {
    let problem = load(p);
    let setup = prepare(&problem).unwrap();
    let solved = design(&setup, &problem.designs[0]).unwrap();
    solved.command().expect("a command").clone()
}

/// The problem's Monte Carlo block.
fn mc_spec(p: &ValidProblem) -> &MonteCarloSpec {
    let r = p.robustness.as_ref().expect("a robustness block");
    r.monte_carlo.as_ref().expect("a Monte Carlo block")
}

fn edited(p: &Value, l0: f64, l1: f64) -> Value {
    let mut e = p.clone();
    e["plant"]["cable_length"] = json!(l0);
    e["plant"]["hoist"]["to"] = json!(l1);
    e.as_object_mut().unwrap().remove("robustness");
    e
}

/// Each point of `p`'s hoist-end and cable-length sweeps (5 points each over ±0.2, plant
/// hoisting from `l0` to `l1`) equals the nominal command flown on the problem edited by hand.
fn check_sweeps(p: &Value, l0: f64, l1: f64) {
    let result = run_problem(&load(p)).unwrap();
    let rob = result.designs[0].robustness.as_ref().unwrap();
    let cmd = command_of(p);
    let he = rob.hoist_end.as_ref().unwrap();
    let cl = rob.cable_length.as_ref().unwrap();
    assert_eq!((he.points.len(), cl.points.len()), (5, 5));
    let close = |sweep: f64, direct: f64, what: String| {
        assert!(sweep.is_finite() && sweep > 0.0, "{what}: {sweep}");
        let ok = (sweep - direct).abs() <= 1e-12 * direct.max(1.0);
        assert!(ok, "{what} ({l0} → {l1}): sweep {sweep} vs edited {direct}");
    };
    for pt in &he.points {
        let f = pt[0];
        let end = if f == 0.0 {
            l1
        } else {
            l0 + (1.0 + f) * (l1 - l0)
        };
        close(
            pt[1],
            vib_pct_on(&edited(p, l0, end), &cmd),
            format!("hoist_end {f}"),
        );
    }
    for pt in &cl.points {
        let f = pt[0];
        let e = edited(p, l0 * (1.0 + f), l1 * (1.0 + f));
        close(pt[1], vib_pct_on(&e, &cmd), format!("cable_length {f}"));
    }
    // The hoist matters: the ends of the hoist-end sweep differ from its nominal point by
    // more than integration noise, and the two sweeps share their nominal point.
    let mid = he.points[2][1];
    for end in [he.points[0][1], he.points[4][1]] {
        assert!((end - mid).abs() > 1e-3 * mid, "{:?}", he.points);
    }
    assert!((cl.points[2][1] - mid).abs() <= 1e-12 * mid);
}

/// On a hoisting pendulum, lowering (smooth hoist) and raising (linear hoist in a window).
#[test]
fn sweep_points_are_the_edited_problems() {
    for (l0, l1, linear) in [(0.3, 0.6, false), (0.6, 0.3, true)] {
        let sweep = json!({"range": [-0.2, 0.2], "points": 5});
        let robustness = json!({"hoist_end": sweep, "cable_length": sweep});
        check_sweeps(&problem(l0, l1, linear, robustness), l0, l1);
    }
}

/// The same on a hoisting tank: the tank's perturbations carry its hoist and the hoist-end
/// factor too.
#[test]
fn tank_sweep_points_are_the_edited_problems() {
    let (l0, l1) = (0.3, 0.5);
    let sweep = json!({"range": [-0.2, 0.2], "points": 5});
    let mut p = problem(
        l0,
        l1,
        false,
        json!({"hoist_end": sweep, "cable_length": sweep}),
    );
    p["plant"] = json!({"kind": "suspended_tank",
        "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
        "liquid": {"depth": 0.025, "density": 1000.0, "damping_ratio": 0.01},
        "cable_length": l0, "modes": 1, "hoist": {"to": l1}});
    p["designs"][0]["tau"] = json!(1.6);
    load_problem(&p.to_string()).unwrap();
    check_sweeps(&p, l0, l1);
}

/// Monte Carlo samples drawing the cable length and the hoist's end: each of the first
/// samples equals the command flown on the problem edited with that sample's lengths,
/// (1 + f_c)·l₀ and (1 + f_c)·(l₀ + (1 + f_h)(l_end − l₀)).
#[test]
fn monte_carlo_samples_are_the_edited_problems() {
    let (l0, l1) = (0.3, 0.6);
    let mc = json!({"samples": 6, "seed": 11, "cable_length": {"normal": 0.05},
                    "hoist_end": {"uniform": 0.3}});
    let p = problem(l0, l1, false, json!({"monte_carlo": mc}));
    let problem = load(&p);
    let result = run_problem(&problem).unwrap();
    let out = result.designs[0]
        .robustness
        .as_ref()
        .and_then(|r| r.monte_carlo.as_ref());
    let out = out.expect("a Monte Carlo report");
    let cmd = command_of(&p);
    let spec = mc_spec(&problem);
    for (i, v) in out.vib_pct.iter().enumerate() {
        let s = draw(spec, i);
        let fh = s.hoist_end_factor.expect("drawn");
        assert!(fh != 0.0 && fh.abs() <= 0.3 && s.cable_factor.abs() <= 0.15);
        let c = 1.0 + s.cable_factor;
        let e = edited(&p, l0 * c, (l0 + (1.0 + fh) * (l1 - l0)) * c);
        let direct = vib_pct_on(&e, &cmd);
        assert!(
            (v - direct).abs() <= 1e-12 * direct.max(1.0),
            "sample {i}: {v} vs {direct}"
        );
    }
}

/// Every finite number of a JSON value (and no null where a number was due: NaN would be null).
fn all_numbers(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Number(n) => out.push(n.as_f64().unwrap()),
        Value::Array(a) => a.iter().for_each(|x| all_numbers(x, out)),
        Value::Object(o) => o.values().for_each(|x| all_numbers(x, out)),
        _ => {}
    }
}

/// A Monte Carlo and a frontier on a hoisting pendulum, through the binary: exit 0, finite
/// numbers, the hoist-end widths in the frontier and the same bytes on 1 and 2 threads.
#[test]
fn monte_carlo_and_frontier_run_on_a_hoisting_pendulum() {
    let mut p = problem(
        0.3,
        0.6,
        false,
        json!({"cable_length": {"range": [-0.2, 0.2], "points": 9},
               "hoist_end": {"range": [-0.5, 0.5], "points": 11},
               "tolerance_pct": 30.0,
               "monte_carlo": {"samples": 24, "seed": 3, "cable_length": {"uniform": 0.1},
                               "hoist_end": {"normal": 0.1},
                               "damping_ratio": {"uniform": [0.0, 0.05]}}}),
    );
    p["baselines"] = json!(["zv"]);
    p["frontier"] = json!({"tau": {"range": [1.0, 1.6], "points": 4}});
    let dir = tmp("hoist-mc-frontier");
    let file = dir.join("hoist-robustness.json");
    std::fs::write(&file, p.to_string()).unwrap();
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("out{threads}"));
        run_ok(&[
            "run".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--threads".as_ref(),
            threads.as_ref(),
        ]);
        outs.push(files(&out));
    }
    assert_eq!(outs[0], outs[1], "1 and 2 threads give the same files");
    let (_, json_bytes) = outs[0]
        .iter()
        .find(|(n, _)| n == "hoist-robustness.json")
        .expect("the result JSON");
    let r: Value = serde_json::from_slice(json_bytes).unwrap();
    let mut nums = Vec::new();
    all_numbers(&r, &mut nums);
    assert!(nums.iter().all(|x| x.is_finite()));
    let mc = &r["designs"][0]["robustness"]["monte_carlo"];
    assert_eq!(mc["samples"], json!(24));
    let (p50, max) = (mc["p50"].as_f64().unwrap(), mc["max"].as_f64().unwrap());
    assert!(p50 > 0.0 && max >= p50);
    // The Monte Carlo CSV lists each sample's drawn hoist-end factor.
    let (_, csv) = outs[0]
        .iter()
        .find(|(n, _)| n == "hoist-robustness-monte-carlo.csv")
        .expect("the Monte Carlo CSV");
    let csv = String::from_utf8(csv.clone()).unwrap();
    let mut lines = csv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("sample,depth_factor,cable_factor,damping_ratio,hoist_end_factor,smooth,")
    );
    let problem = load(&p);
    let spec = mc_spec(&problem);
    for (i, line) in lines.enumerate() {
        let cell: f64 = line.split(',').nth(4).unwrap().parse().unwrap();
        let drawn = draw(spec, i).hoist_end_factor.unwrap();
        assert!(
            (cell - drawn).abs() <= 1e-12,
            "sample {i}: {cell} vs {drawn}"
        );
    }
    // The designs and frontier CSVs carry the hoist-end width as their last column.
    for (name, rows) in [
        ("hoist-robustness.csv", 4),
        ("hoist-robustness-frontier.csv", 6),
    ] {
        let (_, bytes) = outs[0].iter().find(|(n, _)| n == name).expect(name);
        let text = String::from_utf8(bytes.clone()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].ends_with(",hoist_end_width"), "{name}");
        assert_eq!(lines.len(), rows, "{name}");
        for l in &lines[1..] {
            let cell = l.rsplit(',').next().unwrap();
            // TORB is not swept; a frontier point without a command has no width.
            let unswept = l.starts_with("torb,") || l.split(',').nth(4) == Some("infeasible");
            if unswept {
                assert_eq!(cell, "", "{name}: {l}");
                continue;
            }
            let w: f64 = cell.parse().unwrap_or_else(|_| panic!("{name}: {l}"));
            assert!((0.0..=1.0).contains(&w), "{name}: {l}");
        }
    }
    let smooth = r["designs"][0]["robustness"]["hoist_end"]["width"]
        .as_f64()
        .unwrap();
    let (_, bytes) = outs[0]
        .iter()
        .find(|(n, _)| n == "hoist-robustness.csv")
        .unwrap();
    let row = String::from_utf8(bytes.clone()).unwrap();
    let row = row.lines().nth(2).unwrap().to_string();
    assert_eq!(
        row.rsplit(',').next().unwrap().parse::<f64>().unwrap(),
        smooth
    );
    let f = &r["frontier"];
    for param in ["cable_length", "hoist_end"] {
        let set = f["pareto"][param]
            .as_array()
            .expect("a Pareto set per swept parameter");
        assert!(!set.is_empty());
        for pt in set {
            assert!(pt["width"].as_f64().unwrap() >= 0.0);
        }
    }
    assert!(f["pareto"].get("frequency").is_none());
    let points = f["families"][0]["points"].as_array().unwrap();
    let ok: Vec<&Value> = points.iter().filter(|p| p["status"] == "ok").collect();
    assert!(!ok.is_empty(), "{points:?}");
    for p in ok {
        assert!(p["widths"]["hoist_end"].as_f64().is_some(), "{p}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `width_target` on a hoisting pendulum reads the cable-length band (its frequency band is
/// undefined): the τ it picks reaches the target, and the grid point before it does not.
#[test]
fn width_target_reads_the_cable_length_band_on_a_hoist() {
    let sweep =
        json!({"tolerance_pct": 40.0, "cable_length": {"range": [-0.3, 0.3], "points": 13}});
    let mut p = problem(0.3, 0.6, false, sweep);
    p["designs"] =
        json!([{"label": "smooth", "smoothness": "smooth", "tau": "min", "width_target": 0.55}]);
    let result = run_problem(&load(&p)).unwrap();
    let d = &result.designs[0];
    let tau = d.tau.expect("a τ reaches the target");
    let width =
        |r: &psc::internals::robustness::RobustnessOut| r.cable_length.as_ref().unwrap().width;
    assert!(width(d.robustness.as_ref().unwrap()) >= 0.55, "{tau}");
    p["designs"] = json!([{"label": "smooth", "smoothness": "smooth", "tau": ((tau - 0.01) * 100.0).round() / 100.0}]);
    let before = run_problem(&load(&p)).unwrap();
    let b = &before.designs[0];
    assert!(
        b.robustness.as_ref().is_none_or(|r| width(r) < 0.55),
        "τ − 0.01 also reaches it"
    );
}
