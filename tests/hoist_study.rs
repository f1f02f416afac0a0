//! The committed hoisting study (issue 22): the README's table is the numbers in
//! `results/hoist-*.json`, and the study's claims hold there: every design ends at d, every
//! hoist-aware design is exact on the hoisted plant (linear residual ≤ 1e-12 of TORB's by the
//! integrated check), and on the nominal hoist it leaves under 1/50 of the fixed-length
//! designs' Vib%.

use serde_json::Value;

const PROBLEMS: [&str; 4] = [
    "hoist-pendulum-lowering",
    "hoist-pendulum-raising",
    "hoist-tank-lowering",
    "hoist-tank-raising",
];

fn result(name: &str) -> Value {
    let path = format!("{}/results/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// "0.123" or "≥ 0.123" (an open band) of a width.
fn width(band: &Value) -> String {
    let open = if band["open"].as_bool().unwrap() {
        "≥ "
    } else {
        ""
    };
    format!("{open}{:.3}", f(&band["width"]))
}

/// The table the README holds between its hoist-table markers, built from the results.
fn table() -> Vec<String> {
    let mut out = vec![
        "| problem | command | T (s) | Vib% of TORB | worst Vib% over ±20 % hoist end | hoist-end width (1 %) | cable width (1 %) | Q (mm) | peak swing (rad) |".to_string(),
        "|---|---|---|---|---|---|---|---|---|".to_string(),
    ];
    for name in PROBLEMS {
        let r = result(name);
        let commands = r["designs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| (d["label"].as_str().unwrap().to_string(), d))
            .chain(
                r["baselines"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|b| (format!("{} (shaper)", b["label"].as_str().unwrap()), b)),
            );
        for (label, c) in commands {
            let m = &c["metrics"];
            let rb = &c["robustness"];
            let worst = rb["hoist_end"]["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| f(&p[1]))
                .fold(f64::NEG_INFINITY, f64::max);
            let q = m
                .get("q_rms_mm")
                .map_or("–".to_string(), |q| format!("{:.3}", f(q)));
            out.push(format!(
                "| {} | {label} | {:.4} | {:.4} | {worst:.4} | {} | {} | {q} | {:.4} |",
                name.trim_start_matches("hoist-"),
                f(&c["manoeuvre_time"]),
                f(&m["vib_pct_of_torb"]),
                width(&rb["hoist_end"]),
                width(&rb["cable_length"]),
                f(&m["peak_swing"]),
            ));
        }
    }
    out
}

#[test]
fn readme_table_is_the_results() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme
        .find("<!-- hoist-table: generated from results/hoist-*.json -->")
        .expect("the README's hoist table");
    let end = readme[start..].find("<!-- /hoist-table -->").unwrap() + start;
    let held: Vec<String> = readme[start..end]
        .lines()
        .skip(1)
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect();
    assert_eq!(held, table());
}

#[test]
fn the_study_claims_hold_in_results() {
    for name in PROBLEMS {
        let r = result(name);
        let designs = r["designs"].as_array().unwrap();
        let vib = |label: &str| {
            let d = designs.iter().find(|d| d["label"] == label).unwrap();
            f(&d["metrics"]["vib_pct_of_torb"])
        };
        for d in designs {
            let label = d["label"].as_str().unwrap();
            assert_eq!(d["status"], "ok", "{name} {label}");
            assert!(f(&d["check"]["distance_error_m"]).abs() < 1e-9 * 0.6);
            if d["hoist"] == "aware" {
                let rel = f(&d["check"]["linear_residual_rel"]);
                assert!(rel < 1e-12, "{name} {label}: {rel:e}");
                assert!(d["deceleration"].is_object(), "{name} {label}");
            }
        }
        assert!(
            vib("aware") * 50.0 < vib("start").min(vib("mean")),
            "{name}"
        );
    }
}
