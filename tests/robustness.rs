//! Sweeps and classical-shaper baselines against published numbers and an independent
//! re-simulation of the reported coefficients.

use psc::internals::command::Command;
use psc::internals::plant::{Plant, TankPlant};
use psc::internals::problem::load_problem;
use psc::internals::robustness::band_width;
use psc::internals::run::run_problem;
use psc::internals::sim::{self, SimOptions};

/// A frequency sweep on one undamped modal plant reproduces the published 5% insensitivity of
/// the classical shapers (Singhose's published I(5%): ZV 0.064, MZV 0.104, ZVD 0.287, EI 0.399,
/// ZVDD 0.480, 2-hump EI 0.725, 3-hump EI 0.964) within ±0.005. Vib% of TORB is the sweep quantity;
/// points where TORB's own residual vanishes are left out.
#[test]
fn shaper_widths_match_published_values() {
    let p = load_problem(
        r#"{"name":"modal-shapers","plant":{"kind":"modal","frequencies":[6.0]},
            "limits":{"distance":0.6,"max_velocity":0.3,"max_acceleration":0.9},
            "designs":[{"label":"smooth","smoothness":"smooth","tau":"min"}],
            "robustness":{"frequency":{"range":[-0.5,0.5],"points":201}},
            "baselines":["zv","mzv","zvd","zvdd","ei","2hump_ei","3hump_ei"]}"#,
    )
    .unwrap();
    let r = run_problem(&p).unwrap();
    let published = [
        ("zv", 0.064),
        ("mzv", 0.104),
        ("zvd", 0.287),
        ("zvdd", 0.480),
        ("ei", 0.399),
        ("2hump_ei", 0.725),
        ("3hump_ei", 0.964),
    ];
    for (label, width) in published {
        let b = r.baselines.iter().find(|b| b.label == label).unwrap();
        let w = b
            .robustness
            .as_ref()
            .unwrap()
            .frequency
            .as_ref()
            .unwrap()
            .width;
        assert!((w - width).abs() <= 0.005, "{label}: {w} vs {width}");
        assert!(b.max_abs_acceleration <= 0.9 + 1e-12);
    }
}

/// Reported depth and cable widths agree with an independent re-simulation of the reported
/// coefficients (rebuilt from the JSON numbers, plants rebuilt from scratch) within 0.01.
#[test]
fn reported_widths_match_independent_resimulation() {
    let text = std::fs::read_to_string(format!(
        "{}/problems/figure11-hw01.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let p = load_problem(&text).unwrap();
    let r = run_problem(&p).unwrap();
    let json: serde_json::Value = serde_json::to_value(&r).unwrap();
    let base = match Plant::from_spec(&p.plant) {
        Plant::Tank(t) => t.params,
        _ => unreachable!(),
    };
    let opts = SimOptions::default();
    let lim = &p.limits;
    let torb = psc::internals::command::torb(lim);
    for d in json["designs"].as_array().unwrap() {
        let c: Vec<f64> = d["basis_coefficients"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let tau = d["tau"].as_f64().unwrap();
        let tc = d["cruise_time"].as_f64().unwrap();
        let cmd = Command::psc(&c, tau, tc);
        for (param, key) in [(0, "depth"), (1, "cable_length")] {
            let sweep = &d["robustness"][key];
            let pts: Vec<[f64; 2]> = sweep["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|pt| {
                    let f = pt[0].as_f64().unwrap();
                    let mut q = base.clone();
                    if param == 0 {
                        q.depth *= 1.0 + f;
                    } else {
                        q.cable_length *= 1.0 + f;
                    }
                    let plant = Plant::Tank(TankPlant::new(q));
                    let ss = plant.linear().state_space();
                    let v = sim::vib_amp(
                        &plant,
                        &sim::simulate(&plant, &ss, &cmd, true, opts)
                            .unwrap()
                            .final_state,
                    );
                    let t = sim::vib_amp(
                        &plant,
                        &sim::simulate(&plant, &ss, &torb, true, opts)
                            .unwrap()
                            .final_state,
                    );
                    [f, 100.0 * v / t]
                })
                .collect();
            let (w, _, _) = band_width(&pts, 5.0);
            let reported = sweep["width"].as_f64().unwrap();
            assert!(
                (w - reported).abs() <= 0.01,
                "{} {key}: {w} vs {reported}",
                d["label"]
            );
        }
    }
}

/// Figure 11: longer commands are more robust (the paper's main sensitivity finding).
#[test]
fn longer_commands_widen_the_depth_band() {
    let text = std::fs::read_to_string(format!(
        "{}/problems/figure11-hw01.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let r = run_problem(&load_problem(&text).unwrap()).unwrap();
    let w: Vec<f64> = r
        .designs
        .iter()
        .map(|d| d.robustness.as_ref().unwrap().depth.as_ref().unwrap().width)
        .collect();
    assert!(
        w.windows(2).all(|p| p[1] >= p[0]),
        "widths by increasing tau: {w:?}"
    );
    assert!(w.last().unwrap() > w.first().unwrap());
}

/// `"tau": "min"` with `width_target`: the chosen τ is the first grid point whose 5% depth band
/// reaches the target; one grid step earlier it does not (checked with fixed-τ runs).
#[test]
fn width_target_picks_the_shortest_tau_that_reaches_it() {
    let plant = r#""plant":{"kind":"suspended_tank","container":{"width":0.25,"height":0.5,"mass":10.0,"inertia":0.01},
        "liquid":{"depth":0.025,"density":1000.0},"cable_length":0.3,"modes":3},
        "limits":{"distance":0.6,"max_velocity":0.3,"max_acceleration":0.9}"#;
    let p = load_problem(&format!(
        r#"{{"name":"wt",{plant},"designs":[{{"label":"d","smoothness":"smooth","tau":"min","width_target":0.1}}]}}"#
    ))
    .unwrap();
    let r = run_problem(&p).unwrap();
    let d = &r.designs[0];
    assert_eq!(d.status, "ok", "{:?}", d.reason);
    let tau = d.tau.unwrap();
    let width_at = |t: f64| -> f64 {
        let q = load_problem(&format!(
            r#"{{"name":"wt-check",{plant},"designs":[{{"label":"d","smoothness":"smooth","tau":{t}}}],
                "robustness":{{"depth":{{"range":[-0.3,0.3],"points":61}}}}}}"#
        ))
        .unwrap();
        let res = run_problem(&q).unwrap();
        res.designs[0]
            .robustness
            .as_ref()
            .map_or(0.0, |rb| rb.depth.as_ref().unwrap().width)
    };
    assert!(width_at(tau) >= 0.1, "width at the chosen tau {tau}");
    let before = ((tau - 0.01) * 100.0).round() / 100.0;
    assert!(
        width_at(before) < 0.1,
        "tau {before} already reaches the target"
    );
}

/// The band grown from nominal (`SweepPlan::band`) is the full sweep's band, bit for bit, for
/// PSC commands (narrow, wide and closed bands), TORB (no band) and a shaped TORB, on depth
/// and cable sweeps whose nominal point is not on the grid, and on a modal frequency sweep.
#[test]
fn grown_band_is_the_full_sweeps_band() {
    use psc::internals::robustness::SweepPlan;
    let tank = r#""plant":{"kind":"suspended_tank","container":{"width":0.25,"height":0.5,"mass":10.0,"inertia":0.01},
        "liquid":{"depth":0.025,"density":1000.0},"cable_length":0.3,"modes":3},
        "limits":{"distance":0.6,"max_velocity":0.3,"max_acceleration":0.9},
        "robustness":{"depth":{"range":[-0.3,0.3],"points":61},"cable_length":{"range":[-0.45,0.5],"points":21}},"#;
    let modal = r#""plant":{"kind":"modal","frequencies":[3.0, 7.5],"damping_ratios":[0.02, 0.0]},
        "limits":{"distance":0.6,"max_velocity":0.3,"max_acceleration":0.9},
        "robustness":{"frequency":{"range":[-0.5,0.5],"points":41}},"#;
    for (head, sweeps) in [(tank, 2), (modal, 1)] {
        let p = load_problem(&format!(
            r#"{{"name":"band",{head}"designs":[
                {{"label":"a","smoothness":"smooth","tau":"min"}},
                {{"label":"b","smoothness":"smooth","tau":1.9}},
                {{"label":"c","smoothness":"semismooth","tau":1.6}}],
              "baselines":["zvd"]}}"#
        ))
        .unwrap();
        let r = run_problem(&p).unwrap();
        let setup = psc::internals::run::prepare(&p).unwrap();
        let plan = SweepPlan::new(&setup, p.robustness.as_ref().unwrap()).unwrap();
        let mut cmds: Vec<Command> = r
            .designs
            .iter()
            .filter(|d| d.status == "ok")
            .map(|d| {
                let c = d.basis_coefficients.as_ref().unwrap();
                Command::psc(c, d.tau.unwrap(), d.cruise_time.unwrap())
            })
            .collect();
        let why: Vec<_> = r.designs.iter().map(|d| (&d.label, &d.reason)).collect();
        assert_eq!(cmds.len(), 3, "{why:?}");
        cmds.push(Command::from_steps(&r.torb.steps));
        cmds.push(Command::from_steps(&r.baselines[0].steps));
        for cmd in &cmds {
            let full = plan.evaluate(cmd).unwrap();
            let outs = [&full.depth, &full.cable_length, &full.frequency];
            let outs: Vec<_> = outs.iter().filter_map(|s| s.as_ref()).collect();
            assert_eq!(outs.len(), sweeps);
            for (k, s) in outs.iter().enumerate() {
                assert_eq!(plan.band(k, cmd).unwrap(), (s.width, s.band, s.open));
            }
        }
    }
}

/// A `width_target` no τ reaches: the reason says so (and names the widest band), without the
/// unrelated infeasibilities of the short τ.
#[test]
fn unreachable_width_target_says_so() {
    let p = load_problem(
        r#"{"name":"wt-far","plant":{"kind":"suspended_tank","container":{"width":0.25,"height":0.5,"mass":10.0,"inertia":0.01},
            "liquid":{"depth":0.025,"density":1000.0},"cable_length":0.3,"modes":3},
            "limits":{"distance":0.6,"max_velocity":0.3,"max_acceleration":0.9},
            "designs":[{"label":"d","smoothness":"smooth","tau":"min","tau_grid":0.05,"width_target":0.9}]}"#,
    )
    .unwrap();
    let r = run_problem(&p).unwrap();
    let reason = r.designs[0].reason.clone().unwrap();
    assert!(
        reason.starts_with(
            "no tau up to 2 s reaches width_target = 0.9; the widest 5% depth band is "
        ),
        "{reason}"
    );
    assert!(!reason.contains("a_max"), "{reason}");
}
