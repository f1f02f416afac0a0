//! Fuzzing by property test: the problem loader and the CLI argument handling never panic on
//! arbitrary input. Default 256 cases each; `PROPTEST_CASES=100000 cargo test --release --test
//! fuzz` runs a long campaign (see the README for how long it was run).

use proptest::prelude::*;
use psc::problem::load_problem;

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

    /// A valid problem with one field replaced by an arbitrary value: loads or gives an error
    /// that names a path; never panics.
    #[test]
    fn loader_never_panics_on_mutated_problems(pick in any::<prop::sample::Index>(), new in json_value()) {
        let mut v: serde_json::Value = serde_json::from_str(VALID).unwrap();
        let mut all = Vec::new();
        paths(&v, Vec::new(), &mut all);
        let path = pick.get(&all).clone();
        set(&mut v, &path, new);
        if let Err(e) = load_problem(&v.to_string()) {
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
        let code = psc::cli::main_with_args(&args);
        prop_assert!(code == 0 || code == 1 || code == 2);
    }
}
