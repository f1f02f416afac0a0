//! The binary as users meet it: exit codes, no partial output, determinism across thread
//! counts, and committed results that match what the code writes now.

use std::path::PathBuf;
use std::process::Command;

mod common;
use common::{BIN, assert_ok, files, tmp};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let out = tmp("bad");
    let bad = root().join("tests/bad_inputs/01-malformed-json.json");
    let r = Command::new(BIN)
        .args(["run"])
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("bad input") && err.contains("line"), "{err}");
    assert!(files(&out).is_empty());
    let r = Command::new(BIN).args(["frobnicate"]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let r = Command::new(BIN)
        .args(["run", "/no/such/file.json"])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn batch_goes_on_past_a_bad_file_and_says_so() {
    let input = tmp("mixed-in");
    std::fs::copy(
        root().join("problems/paper-table3.json"),
        input.join("a-good.json"),
    )
    .unwrap();
    std::fs::copy(
        root().join("tests/bad_inputs/01-malformed-json.json"),
        input.join("b-bad.json"),
    )
    .unwrap();
    let out = tmp("mixed-out");
    let r = Command::new(BIN)
        .arg("batch")
        .arg(&input)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let names: Vec<String> = files(&out).into_iter().map(|f| f.0).collect();
    assert!(
        names.contains(&"paper-table3.json".to_string()),
        "{names:?}"
    );
    let summary = std::fs::read_to_string(out.join("SUMMARY.md")).unwrap();
    assert!(summary.contains("b-bad.json") && summary.contains("bad input"));
    assert!(!names.iter().any(|n| n.contains(".tmp")), "{names:?}");
}

#[test]
fn one_and_two_threads_write_identical_files() {
    let a = tmp("t1");
    let b = tmp("t2");
    let problems = [
        "problems/paper-table3.json",
        "problems/paper-table4-n3.json",
        "problems/robust-vs-minimal-hw01.json",
    ];
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let mut cmd = Command::new(BIN);
        cmd.arg("batch");
        for p in problems {
            if root().join(p).exists() {
                cmd.arg(root().join(p));
            }
        }
        let r = cmd
            .arg("--out")
            .arg(dir)
            .args(["--threads", threads, "--quiet"])
            .output()
            .unwrap();
        assert_ok(&r);
    }
    assert_eq!(files(&a), files(&b));
}

/// results/ is what `psc batch problems --out results` writes now, byte for byte.
#[test]
fn committed_results_are_current() {
    let out = tmp("results");
    let r = Command::new(BIN)
        .arg("batch")
        .arg(root().join("problems"))
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .current_dir(root())
        .output()
        .unwrap();
    assert_ok(&r);
    let fresh = files(&out);
    let committed = files(&root().join("results"));
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&fresh),
        names(&committed),
        "results/ lists other files: rerun `cargo run --release -- batch problems --out results`"
    );
    for ((name, a), (_, b)) in fresh.iter().zip(&committed) {
        assert!(
            a == b,
            "results/{name} is stale: rerun `cargo run --release -- batch problems --out results`"
        );
    }
}

/// `--shard 1/3`, `2/3`, `3/3` merged give the unsharded batch output byte for byte.
#[test]
fn shards_merge_to_the_unsharded_output() {
    let input = tmp("shard-in");
    for p in ["figure11-hw02.json", "paper-table3.json"] {
        std::fs::copy(root().join("problems").join(p), input.join(p)).unwrap();
    }
    let full = tmp("shard-full");
    let r = Command::new(BIN)
        .arg("batch")
        .arg(&input)
        .arg("--out")
        .arg(&full)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_ok(&r);
    let mut shard_dirs = Vec::new();
    for k in 1..=3 {
        let d = tmp(&format!("shard-{k}"));
        let r = Command::new(BIN)
            .arg("batch")
            .arg(&input)
            .arg("--out")
            .arg(&d)
            .args(["--shard", &format!("{k}/3"), "--quiet"])
            .output()
            .unwrap();
        assert_ok(&r);
        shard_dirs.push(d);
    }
    let merged = tmp("shard-merged");
    let r = Command::new(BIN)
        .arg("merge")
        .args(&shard_dirs)
        .arg("--out")
        .arg(&merged)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_ok(&r);
    assert_eq!(files(&full), files(&merged));
    // A missing shard is a clear error, not a partial output.
    let partial = tmp("shard-partial");
    let r = Command::new(BIN)
        .arg("merge")
        .args(&shard_dirs[..2])
        .arg("--out")
        .arg(&partial)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("shard 3/3 is missing"));
    assert!(files(&partial).is_empty());
}

/// Infeasible is a result, not a crash: clarabel's NaN objective on an infeasible solve never
/// reaches the output, and the reason names the objective's rows.
#[test]
fn infeasible_objectives_are_results() {
    let dir = tmp("infeasible");
    let file = dir.join("p.json");
    std::fs::write(
        &file,
        r#"{"name":"infeasible-objectives","plant":{"kind":"suspended_tank","container":{"width":0.25,"height":0.5,"mass":10.0,"inertia":0.01},
            "liquid":{"depth":0.025,"density":1000.0},"cable_length":0.3,"modes":5},
            "limits":{"distance":0.6,"max_velocity":0.3,"max_acceleration":0.9},
            "designs":[{"label":"fict","smoothness":"smooth","tau":1.6,"extra_degrees":8,"objective":{"kind":"fictitious","delta":0.1,"v_tol":0.02}},
                       {"label":"short","smoothness":"smooth","tau":0.5}]}"#,
    )
    .unwrap();
    let r = Command::new(BIN).arg("run").arg(&file).output().unwrap();
    assert_ok(&r);
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let d = &v["designs"];
    assert_eq!(d[0]["status"], "infeasible");
    assert!(d[0]["reason"].as_str().unwrap().contains("fictitious"));
    assert_eq!(d[1]["status"], "infeasible");
    assert!(d[1]["reason"].as_str().unwrap().contains("exceeds a_max"));
    assert_eq!(d[1]["smallest_feasible_tau"], 1.29);
}

/// A τ search that finds nothing says why along the grid, up to its end d/v_f (long cable,
/// short move: d = 0.3 m at v_f = 0.3 m/s leaves τ ≤ 1 s, well under the 2.5 s pendulum period),
/// and a fixed τ beyond d/v_f is refused for the cruise before any solve: the two stages alone
/// cover v_f τ = 0.36 m > d.
#[test]
fn failed_tau_search_explains_both_ends() {
    let p = psc::internals::problem::load_problem(
        r#"{"name":"long-cable","plant":{"kind":"suspended_tank","container":{"width":0.25,"height":0.5,"mass":10.0,"inertia":0.01},
            "liquid":{"depth":0.04,"density":1000.0,"damping_ratio":0.05},"cable_length":1.5,"modes":6},
            "limits":{"distance":0.3,"max_velocity":0.3,"max_acceleration":0.9},
            "designs":[{"label":"s","smoothness":"smooth","tau":"min"},{"label":"c","smoothness":"smooth","tau":1.2}]}"#,
    )
    .unwrap();
    let r = psc::internals::run::run_problem(&p).unwrap();
    let d = &r.designs[0];
    assert_eq!(d.status, "infeasible");
    let reason = d.reason.as_deref().unwrap();
    assert!(
        reason.contains("exceeds a_max") && reason.contains("grid up to 1 s"),
        "{reason}"
    );
    let c = &r.designs[1];
    assert_eq!(c.status, "infeasible");
    let reason = c.reason.as_deref().unwrap();
    assert!(
        reason.starts_with("tau = 1.2 s exceeds d/v_f = 1 s")
            && reason.contains("v_f·tau = 0.360000 m"),
        "{reason}"
    );
    assert!(c.solver.is_none(), "refused before any solve");
}
