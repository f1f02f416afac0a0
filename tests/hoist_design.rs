//! Hoist-aware designs (issue 22 items 4 and 6): a design for l(t) is exact on the hoisted
//! plant, checked by a classical RK4 of the linear pendulum
//! l θ̈ + 2 l̇ θ̇ + 2ζ√(g/l) l θ̇ + g θ = ü with l(t) written out in `support/hoisted_pendulum.rs`
//! (not psc's profile, not psc's rows), and by psc's own DOP853 at rtol 1e-13 (a second integrator, not the LTV
//! collocation that built the rows). Every command moves exactly d and ends at rest within
//! |ü| ≤ a_max; the fixed-length designs (`start`, `mean`) leave a residual that is measured.
//! The rules of `designs[i].hoist` and of the objectives that do not apply to a hoisting plant.

use psc::internals::command::Command;
use psc::internals::problem::load_problem;
use psc::internals::run::{design, prepare};
use psc::internals::sim::{SimOptions, integrate_final};

#[path = "support/hoisted_pendulum.rs"]
mod hoisted_pendulum;
use hoisted_pendulum::{Case as Hoist, G};

/// The problem file's `plant` of a hoisting pendulum.
fn plant_json(h: &Hoist) -> String {
    format!(
        r#"{{"kind": "pendulum", "cable_length": {}, "gravity": {G}, "damping_ratio": {},
            "hoist": {{"to": {}, "start": {}, "duration": {}, "shape": "{}"}}}}"#,
        h.l0,
        h.zeta,
        h.l1,
        h.start,
        h.duration,
        if h.smooth { "smooth" } else { "linear" }
    )
}

/// The linear end state [θ, θ̇] at T of `cmd` from rest, by the RK4 (steps ≤ 1e-4 s).
fn rk4(h: &Hoist, cmd: &Command) -> [f64; 2] {
    h.rk4_with(cmd, false, 1e-4)
}

/// Eq. 25 of a pendulum state at the end length: |(θ, θ̇/ω(l_end))|.
fn amplitude(h: &Hoist, x: [f64; 2]) -> f64 {
    x[0].hypot(x[1] / (G / h.l1).sqrt())
}

const DESIGNS: &str = r#"[
    {"label": "smooth", "smoothness": "smooth", "tau": "min"},
    {"label": "unsmooth", "smoothness": "unsmooth", "tau": "min"},
    {"label": "semismooth", "smoothness": "semismooth", "tau": 1.2},
    {"label": "minimax", "smoothness": "smooth", "tau": "min", "extra_degrees": 3,
     "objective": {"kind": "minimax", "cable_length": 0.2, "points": 5}},
    {"label": "derivative", "smoothness": "smooth", "tau": 1.1, "extra_degrees": 2,
     "objective": {"kind": "derivative", "parameters": ["cable_length"]}},
    {"label": "energy", "smoothness": "smooth", "tau": 1.3, "extra_degrees": 2},
    {"label": "start", "smoothness": "smooth", "tau": "min", "hoist": "start"},
    {"label": "mean", "smoothness": "smooth", "tau": "min", "hoist": "mean"}
]"#;

fn problem(h: &Hoist) -> String {
    format!(
        r#"{{"name": "hoist-design", "plant": {},
            "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
            "designs": {DESIGNS}}}"#,
        plant_json(h)
    )
}

fn hoists() -> Vec<Hoist> {
    let lowering = Hoist::lowering();
    vec![
        lowering,
        // raising on a linear ramp inside the manoeuvre (two kinks), damped
        Hoist {
            l0: 0.6,
            l1: 0.3,
            zeta: 0.02,
            start: 0.2,
            duration: 0.5,
            smooth: false,
        },
    ]
}

/// Every hoist-aware design is exact on the hoisted plant: its linear residual, by the RK4
/// here and by DOP853 at rtol 1e-13, is ≤ 1e-8 of TORB's there; it moves d, ends at rest and
/// keeps |ü| ≤ a_max on both stages; its stages have their own coefficients. The fixed-length
/// designs leave at least 1 % of TORB's residual.
#[test]
fn aware_designs_are_exact_on_the_hoisted_plant() {
    let tight = SimOptions {
        rtol: 1e-13,
        atol: 1e-16,
        ..SimOptions::default()
    };
    for h in hoists() {
        let p = load_problem(&problem(&h)).unwrap();
        let setup = prepare(&p).unwrap();
        let torb = setup.torb_cmd.clone();
        let torb_rk4 = amplitude(&h, rk4(&h, &torb));
        let flown = &setup.sim_plant;
        let torb_dop = integrate_final(flown, &setup.sim_ss, &torb, false, tight).unwrap();
        let torb_dop = amplitude(&h, [torb_dop[0], torb_dop[1]]);
        assert!(
            (torb_rk4 - torb_dop).abs() < 1e-8 * torb_rk4,
            "{torb_rk4} {torb_dop}"
        );
        for spec in &p.designs {
            let d = design(&setup, spec).unwrap();
            let cmd = d
                .command()
                .unwrap_or_else(|| panic!("{}: {:?}", spec.label, d.reason));
            let rk4 = amplitude(&h, rk4(&h, cmd)) / torb_rk4;
            let x = integrate_final(flown, &setup.sim_ss, cmd, false, tight).unwrap();
            let dop = amplitude(&h, [x[0], x[1]]) / torb_dop;
            let (u, v) = cmd.end_state();
            println!(
                "l {} -> {}: {:<10} T = {:.2} s  residual/TORB: RK4 {rk4:.3e}, DOP853 {dop:.3e}",
                h.l0,
                h.l1,
                spec.label,
                cmd.duration()
            );
            assert!(
                (u - 0.6).abs() < 1e-12 && v.abs() < 1e-12,
                "{}: {u} {v}",
                spec.label
            );
            let peak = (0..=20000)
                .map(|k| cmd.acceleration(cmd.duration() * k as f64 / 20000.0).abs())
                .fold(0.0, f64::max);
            assert!(peak <= 0.9 * (1.0 + 1e-9), "{}: {peak}", spec.label);
            let sol = &d.commanded.as_ref().unwrap().solution;
            if spec.hoist.is_none() {
                assert!(rk4 < 1e-8 && dop < 1e-8, "{}: {rk4:e} {dop:e}", spec.label);
                let dec = sol.deceleration.as_ref().expect("two stages");
                assert_eq!(dec.coefficients.len(), sol.coefficients.len() + 1);
                // s_a + s_d = v_f τ: the first moments agree (the distance row)
                assert!((dec.accel_distance - sol.accel_distance).abs() < 1e-13);
                let diff = dec.coefficients[2..sol.coefficients.len()]
                    .iter()
                    .zip(&sol.coefficients[2..])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(diff > 1e-3, "{}: stages alike ({diff:e})", spec.label);
            } else {
                assert!(sol.deceleration.is_none());
                assert!(rk4 > 1e-2, "{}: {rk4:e}", spec.label);
            }
        }
    }
}

/// The result file names what each design was made for and carries the deceleration stage.
#[test]
fn result_names_the_hoist_design_and_the_deceleration_stage() {
    let h = hoists()[0];
    let p = load_problem(&problem(&h)).unwrap();
    let r = psc::internals::run::run_problem(&p).unwrap();
    let json = serde_json::to_value(&r).unwrap();
    let designs = json["designs"].as_array().unwrap();
    for d in designs {
        let label = d["label"].as_str().unwrap();
        let hoist = d["hoist"].as_str().unwrap();
        assert_eq!(
            hoist,
            if ["start", "mean"].contains(&label) {
                label
            } else {
                "aware"
            }
        );
        assert_eq!(d["deceleration"].is_object(), hoist == "aware", "{label}");
        assert_eq!(d["status"], "ok", "{label}: {}", d["reason"]);
    }
    let dec = &designs[0]["deceleration"];
    let n = designs[0]["basis_coefficients"].as_array().unwrap().len();
    assert_eq!(dec["basis_coefficients"].as_array().unwrap().len(), n + 1);
    // The way back from a result file rebuilds both stages: the same end state as the
    // design's own command (moves d, ends at rest) and the same ü on the deceleration stage.
    let setup = prepare(&p).unwrap();
    let own = design(&setup, &p.designs[0]).unwrap();
    let own = own.command().unwrap();
    let back = psc::internals::model::command_from_json(&designs[0]).unwrap();
    let t = own.duration() - 0.3;
    assert!((back.acceleration(t) - own.acceleration(t)).abs() < 1e-12);
    let (u, v) = back.end_state();
    assert!((u - 0.6).abs() < 1e-12 && v.abs() < 1e-12, "{u} {v}");
}

fn refusal(plant: &str, design: &str) -> (String, String) {
    let text = format!(
        r#"{{"name": "x", "plant": {plant},
            "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
            "designs": [{design}]}}"#
    );
    match load_problem(&text) {
        Ok(_) => panic!("accepted: {design}"),
        Err(e) => (e.path.clone(), e.to_string()),
    }
}

/// `hoist` only on a hoisting plant; objectives defined by fixed frequencies are refused on a
/// hoist-aware design (and accepted on a `start` one); minimax over the cable on a pendulum.
#[test]
fn hoist_rules() {
    let fixed = r#"{"kind": "pendulum", "cable_length": 0.3}"#;
    let hoisting = plant_json(&hoists()[0]);
    let (path, msg) = refusal(
        fixed,
        r#"{"label": "a", "smoothness": "smooth", "tau": "min", "hoist": "mean"}"#,
    );
    assert_eq!(path, "designs[0].hoist", "{msg}");
    let fict = r#"{"label": "a", "smoothness": "smooth", "tau": "min", "extra_degrees": 2, "objective": {"kind": "fictitious"}}"#;
    let (path, msg) = refusal(&hoisting, fict);
    assert_eq!(path, "designs[0].objective.kind", "{msg}");
    assert!(msg.contains("hoist-aware"), "{msg}");
    let deriv = r#"{"label": "a", "smoothness": "smooth", "tau": "min", "extra_degrees": 2, "objective": {"kind": "derivative"}}"#;
    let (path, msg) = refusal(&hoisting, deriv);
    assert_eq!(path, "designs[0].objective.parameters", "{msg}");
    let ok = |plant: &str, design: &str| {
        let text = format!(
            r#"{{"name": "x", "plant": {plant},
                "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
                "designs": [{design}]}}"#
        );
        load_problem(&text).unwrap_or_else(|e| panic!("{design}: {e}"));
    };
    ok(
        &hoisting,
        &fict.replace(r#""tau": "min","#, r#""tau": "min", "hoist": "start","#),
    );
    ok(
        &hoisting,
        &deriv.replace(r#""tau": "min","#, r#""tau": "min", "hoist": "mean","#),
    );
    let minimax = r#"{"label": "a", "smoothness": "smooth", "tau": "min", "extra_degrees": 2, "objective": {"kind": "minimax", "cable_length": 0.1}}"#;
    ok(fixed, minimax);
    let (path, msg) = refusal(
        fixed,
        r#"{"label": "a", "smoothness": "smooth", "tau": "min", "extra_degrees": 2, "objective": {"kind": "minimax", "depth": 0.1}}"#,
    );
    assert_eq!(path, "designs[0].objective.depth", "{msg}");
}

/// On a hoisting tank (the paper's, n = 1 and n = 2) every hoist-aware design leaves ≤ 1e-8 of
/// TORB's linear residual, by DOP853 at rtol 1e-13 (tests/hoist_flight.rs checks that
/// integrator against an RK4 of the tank's equations with l(t) written in the test): smooth
/// lowering and a linear raising with kinks inside the move; minimal, minimax and derivative
/// over the cable, and peak elevation. Each moves d and ends at rest; the `start` design
/// leaves at least 1 % of TORB's residual.
#[test]
fn aware_designs_are_exact_on_a_hoisting_tank() {
    let tight = SimOptions {
        rtol: 1e-13,
        atol: 1e-16,
        ..SimOptions::default()
    };
    let designs = r#"[
        {"label": "smooth", "smoothness": "smooth", "tau": 1.4},
        {"label": "unsmooth", "smoothness": "unsmooth", "tau": "min"},
        {"label": "minimax", "smoothness": "smooth", "tau": 1.4, "extra_degrees": 3,
         "objective": {"kind": "minimax", "cable_length": 0.2, "depth": 0.1, "points": 3}},
        {"label": "derivative", "smoothness": "smooth", "tau": 1.4, "extra_degrees": 3,
         "objective": {"kind": "derivative", "parameters": ["cable_length", "depth"]}},
        {"label": "peak", "smoothness": "smooth", "tau": 1.4, "extra_degrees": 3,
         "objective": {"kind": "peak_elevation"}},
        {"label": "start", "smoothness": "smooth", "tau": 1.4, "hoist": "start"}]"#;
    let hoists = [
        (0.3, r#"{"to": 0.6}"#, 1, "1.4"),
        (
            0.6,
            r#"{"to": 0.3, "start": 0.1, "duration": 0.7, "shape": "linear"}"#,
            2,
            "2.0",
        ),
    ];
    for (l0, hoist, modes, tau) in hoists {
        let designs = designs.replace("1.4", tau);
        let text = format!(
            r#"{{"name": "tank-hoist", "plant": {{"kind": "suspended_tank",
                "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
                "liquid": {{"depth": 0.025, "density": 1000.0}}, "cable_length": {l0},
                "modes": {modes}, "hoist": {hoist}}},
                "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
                "designs": {designs}}}"#
        );
        let p = load_problem(&text).unwrap();
        let setup = prepare(&p).unwrap();
        let amp = |x: &[f64]| x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let (plant, ss) = (&setup.sim_plant, &setup.sim_ss);
        let torb = amp(&integrate_final(plant, ss, &setup.torb_cmd, false, tight).unwrap());
        for spec in &p.designs {
            let d = design(&setup, spec).unwrap();
            let cmd = d
                .command()
                .unwrap_or_else(|| panic!("{}: {:?}", spec.label, d.reason));
            let r = amp(&integrate_final(plant, ss, cmd, false, tight).unwrap()) / torb;
            println!(
                "tank from {l0}, n = {modes}: {:<10} residual/TORB {r:.3e}",
                spec.label
            );
            let (u, v) = cmd.end_state();
            assert!(
                (u - 0.6).abs() < 1e-12 && v.abs() < 1e-12,
                "{}: {u} {v}",
                spec.label
            );
            if spec.hoist.is_none() {
                assert!(r < 1e-8, "{}: {r:e}", spec.label);
            } else {
                assert!(r > 1e-2, "{}: {r:e}", spec.label);
            }
        }
    }
}

/// An infeasible fixed τ searches the grid for the smallest feasible τ only where that search
/// fits the design-work cap, counted with a hoist-aware design's LTV rows: on an n = 20
/// hoisting tank the 167 candidates would cost 6.4·10⁷ units, so the search is skipped and
/// the reason says so (it used to run, uncounted, for 44 s).
#[test]
fn an_unaffordable_fallback_search_is_skipped_on_a_hoisting_tank() {
    let text = r#"{"name": "fallback", "plant": {"kind": "suspended_tank",
        "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
        "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 20,
        "hoist": {"to": 0.6}},
        "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
        "designs": [{"label": "a", "smoothness": "smooth", "tau": 0.5}]}"#;
    let p = load_problem(text).unwrap();
    let setup = prepare(&p).unwrap();
    let d = design(&setup, &p.designs[0]).unwrap();
    let reason = d.reason.clone().unwrap_or_default();
    assert!(d.command().is_none(), "{reason}");
    assert!(
        reason.contains("the search for the smallest feasible τ was skipped"),
        "{reason}"
    );
    assert!(d.search.smallest_feasible_tau.is_none());
}
