//! Fuzzing by property test: the problem loader and the CLI argument handling never panic on
//! arbitrary input, the CLI never reports an internal failure (exit 1) for any input, and a
//! mutated problem that runs writes finite JSON whose designs meet their rows and a_max.
//! Default 256 cases each (128 for the runs of the binary); `PROPTEST_CASES=100000 cargo test
//! --release --test fuzz` runs a long campaign (see the README for how long it was run).

use proptest::prelude::*;
use psc::internals::problem::load_problem;
use std::io::Read as _;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

const VALID: &str = include_str!("../problems/paper-table3.json");

fn json_value() -> impl Strategy<Value = serde_json::Value> {
    let leaf = prop_oneof![
        Just(serde_json::Value::Null),
        any::<bool>().prop_map(serde_json::Value::Bool),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| serde_json::json!(x)),
        any::<i64>().prop_map(|x| serde_json::json!(x)),
        "[a-z_]{0,12}".prop_map(serde_json::Value::String),
        Just(serde_json::json!("min")),
    ];
    leaf.prop_recursive(4, 48, 6, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..6).prop_map(serde_json::Value::Array),
            proptest::collection::btree_map("[a-z_]{1,10}", inner, 0..6)
                .prop_map(|m| serde_json::Value::Object(m.into_iter().collect())),
        ]
    })
}

/// Every leaf path of a JSON value.
fn paths(v: &serde_json::Value, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(prefix.clone());
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let mut p = prefix.clone();
                p.push(k.clone());
                paths(x, p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let mut p = prefix.clone();
                p.push(i.to_string());
                paths(x, p, out);
            }
        }
        _ => {}
    }
}

fn set(v: &mut serde_json::Value, path: &[String], new: serde_json::Value) {
    match path.split_first() {
        None => *v = new,
        Some((k, rest)) => match v {
            serde_json::Value::Object(m) => {
                if let Some(x) = m.get_mut(k) {
                    set(x, rest, new);
                }
            }
            serde_json::Value::Array(a) => {
                if let Some(x) = k.parse::<usize>().ok().and_then(|i| a.get_mut(i)) {
                    set(x, rest, new);
                }
            }
            _ => {}
        },
    }
}

/// A valid problem with one field changed.
#[derive(Debug, Clone)]
struct Mutant {
    /// the changed field
    path: Vec<String>,
    /// its new value
    value: serde_json::Value,
    problem: serde_json::Value,
}

/// A valid problem with one field replaced by an arbitrary value or, for a number, scaled by
/// 10^u, u ∈ [−2, 2] (so that many mutants stay valid and run).
fn mutated_problem() -> impl Strategy<Value = Mutant> {
    let replace = json_value().prop_map(Ok);
    let scale = (-2.0f64..2.0).prop_map(|u| Err(10f64.powf(u)));
    (any::<prop::sample::Index>(), prop_oneof![replace, scale]).prop_map(|(pick, new)| {
        let mut problem: serde_json::Value = serde_json::from_str(VALID).unwrap();
        let mut all = Vec::new();
        paths(&problem, Vec::new(), &mut all);
        let path = pick.get(&all).clone();
        let old = get(&problem, &path).cloned().unwrap_or_default();
        let value = match (new, old.as_f64()) {
            (Ok(v), _) => v,
            (Err(f), Some(x)) => serde_json::json!(x * f),
            (Err(_), None) => old,
        };
        set(&mut problem, &path, value.clone());
        Mutant {
            path,
            value,
            problem,
        }
    })
}

fn get<'a>(v: &'a serde_json::Value, path: &[String]) -> Option<&'a serde_json::Value> {
    path.iter().try_fold(v, |v, k| match v {
        serde_json::Value::Object(m) => m.get(k),
        serde_json::Value::Array(a) => k.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    })
}

/// How `psc run FILE` ended: its exit code (None when killed by a signal or the time limit)
/// and its stdout.
struct Ran {
    code: Option<i32>,
    timed_out: bool,
    stdout: String,
    stderr: String,
}

/// Runs the psc binary on a problem text, in a child process (a panic or abort shows as an exit
/// code, not as a test crash) limited to `limit` of wall time.
fn run_binary(problem: &str, limit: Duration) -> Ran {
    static SEQ: AtomicUsize = AtomicUsize::new(0);
    let file = std::env::temp_dir().join(format!(
        "psc-fuzz-{}-{}.json",
        std::process::id(),
        SEQ.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::write(&file, problem).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_psc"))
        .arg("run")
        .arg(&file)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let read_all = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let out = read_all(Box::new(child.stdout.take().unwrap()));
    let err = read_all(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let (status, timed_out) = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break (Some(st), false);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break (None, true);
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let _ = std::fs::remove_file(&file);
    Ran {
        code: status.and_then(|s| s.code()),
        timed_out,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

/// Every number in a JSON value, with its path.
fn numbers(v: &serde_json::Value, path: String, out: &mut Vec<(String, Option<f64>)>) {
    match v {
        serde_json::Value::Number(x) => out.push((path, x.as_f64())),
        serde_json::Value::Null => out.push((path, None)),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numbers(x, format!("{path}[{i}]"), out);
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                numbers(x, format!("{path}.{k}"), out);
            }
        }
        _ => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn loader_never_panics_on_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = load_problem(&text);
    }

    #[test]
    fn loader_never_panics_on_json(v in json_value()) {
        let _ = load_problem(&v.to_string());
    }

    /// A valid problem with one field replaced by an arbitrary value or rescaled: loads or
    /// gives an error that names a path; never panics.
    #[test]
    fn loader_never_panics_on_mutated_problems(m in mutated_problem()) {
        if let Err(e) = load_problem(&m.problem.to_string()) {
            prop_assert!(!e.to_string().is_empty());
        }
    }

    #[test]
    fn cli_arguments_never_panic(args in proptest::collection::vec(
        prop_oneof![
            Just("run".to_string()), Just("batch".to_string()), Just("merge".to_string()),
            Just("--out".to_string()), Just("--threads".to_string()), Just("--shard".to_string()),
            Just("--quiet".to_string()), Just("--help".to_string()),
            "[ -~]{0,12}",
        ], 0..6)) {
        // Keep the fuzzer away from real work and real folders: no existing paths.
        prop_assume!(!args.iter().any(|a| std::path::Path::new(a).exists() && !a.is_empty()));
        let code = psc::internals::cli::main_with_args(&args);
        prop_assert!(code == 0 || code == 2, "exit {code} for {args:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// `psc run` on a mutated problem exits 0 or 2 — never 1 (internal failure), never a
    /// panic or signal; when it exits 0, its JSON holds only finite numbers and every "ok"
    /// design meets its exact rows to 1e-8 and |ü| ≤ a_max (1 + 1e-9).
    #[test]
    fn mutated_problems_run_or_are_refused(m in mutated_problem()) {
        let text = m.problem.to_string();
        let at = format!("{} = {}", m.path.join("."), m.value);
        let loaded = load_problem(&text).ok();
        let ran = run_binary(&text, Duration::from_secs(30));
        prop_assert!(!ran.timed_out, "psc run took over 30 s with {at}");
        prop_assert!(
            ran.code == Some(0) || ran.code == Some(2),
            "exit {:?} with {at}: {}", ran.code, ran.stderr
        );
        if ran.code == Some(0) {
            let out: serde_json::Value = serde_json::from_str(&ran.stdout).unwrap();
            let mut all = Vec::new();
            numbers(&out, String::new(), &mut all);
            for (path, x) in &all {
                prop_assert!(x.is_some_and(f64::is_finite), "{path} = {x:?} with {at}");
            }
            let a_max = loaded.as_ref().unwrap().limits.max_acceleration;
            for d in out["designs"].as_array().unwrap() {
                if d["status"] == "ok" {
                    let resid = d["row_residual"].as_f64().unwrap();
                    let acc = d["max_abs_acceleration"].as_f64().unwrap();
                    let label = &d["label"];
                    prop_assert!(resid <= 1e-8, "{label}: row residual {resid:e} with {at}");
                    prop_assert!(
                        acc <= a_max * (1.0 + 1e-9),
                        "{label}: max |ü| {acc} > {a_max} with {at}"
                    );
                }
            }
        }
    }
}
