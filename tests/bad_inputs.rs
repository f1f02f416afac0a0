//! Corpus of invalid problem files: `tests/bad_inputs/NN-name.json`, each with a
//! `NN-name.expect` holding one line that the error's Display must contain.
//! Also: every shipped problem in `problems/*.json` must load.

use std::fs;
use std::path::{Path, PathBuf};

const MIN_CASES: usize = 45;

fn json_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.expect("readable directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
}

fn repo_dir(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(name)
}

#[test]
fn every_bad_input_is_rejected_with_its_message() {
    let cases = json_files(&repo_dir("tests/bad_inputs"));
    assert!(
        cases.len() >= MIN_CASES,
        "only {} bad-input cases, want at least {MIN_CASES}",
        cases.len()
    );
    let mut failures = Vec::new();
    for case in &cases {
        let name = case.file_name().unwrap().to_string_lossy().into_owned();
        let text = fs::read_to_string(case).unwrap_or_else(|e| panic!("{name}: {e}"));
        let expect_path = case.with_extension("expect");
        let expect = fs::read_to_string(&expect_path)
            .unwrap_or_else(|e| panic!("{}: {e}", expect_path.display()));
        let expect = expect.trim_end_matches(['\n', '\r']);
        assert!(!expect.is_empty(), "{name}: empty .expect file");
        // Rules that need the built plant (stiffness, scales) are checked by `prepare`.
        let checked = psc::internals::problem::load_problem(&text)
            .map_err(psc::internals::error::Error::from)
            .and_then(|p| psc::internals::run::prepare(&p).map(|_| p));
        match checked {
            Ok(_) => failures.push(format!(
                "{name}: accepted, expected an error containing `{expect}`"
            )),
            Err(e) => {
                let message = e.to_string();
                println!("{name}: {message}");
                if !matches!(e, psc::internals::error::Error::Input(_)) {
                    failures.push(format!("{name}: not bad input: {message}"));
                }
                if !message.contains(expect) {
                    failures.push(format!(
                        "{name}:\n  expected: {expect}\n  actual:   {message}"
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn every_expect_file_has_its_json() {
    let dir = repo_dir("tests/bad_inputs");
    let entries = fs::read_dir(&dir).expect("tests/bad_inputs exists");
    for entry in entries {
        let path = entry.expect("readable directory entry").path();
        if path.extension().is_some_and(|x| x == "expect") {
            assert!(
                path.with_extension("json").is_file(),
                "{} has no .json",
                path.display()
            );
        }
    }
}

#[test]
fn shipped_problems_load() {
    for file in json_files(&repo_dir("problems")) {
        let text = fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        if let Err(e) = psc::internals::problem::load_problem(&text) {
            panic!("{}: {e}", file.display());
        }
    }
}

/// Counts written as integral floats (as generated JSON often writes them) load as the same
/// problem; a position inside a field named by its path is never printed.
#[test]
fn integral_floats_are_counts_and_type_errors_have_no_position() {
    let text = fs::read_to_string(repo_dir("problems/paper-table3.json")).unwrap();
    let canonical = |t: &str| {
        let p = psc::internals::problem::load_problem(t).unwrap_or_else(|e| panic!("{e}"));
        serde_json::to_value(&p).unwrap()
    };
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["plant"]["modes"] = serde_json::json!(1.0);
    v["simulation"]["modes"] = serde_json::json!(1.0);
    v["designs"][1]["extra_degrees"] = serde_json::json!(0.0);
    let floats = serde_json::to_string(&v).unwrap();
    assert!(floats.contains("\"modes\":1.0"));
    assert_eq!(canonical(&floats), canonical(&text));
    v["plant"]["modes"] = serde_json::json!(1.5);
    let e = psc::internals::problem::load_problem(&serde_json::to_string(&v).unwrap()).unwrap_err();
    assert_eq!((e.path.as_str(), e.value.as_str()), ("plant.modes", "1.5"));
    assert!(e.allowed.contains("a whole number"), "{e}");
    assert!(!e.to_string().contains(" at line "), "{e}");
    assert!(!e.to_string().contains("usize"), "{e}");
}

/// The schema enumerates exactly the shaper names `baselines` accepts.
#[test]
fn schema_enumerates_the_baselines() {
    let names: Vec<&str> = psc::internals::command::shapers::ShaperKind::ALL
        .iter()
        .map(|k| k.name())
        .collect();
    let mut listed = psc::internals::problem::BASELINE_NAMES.to_vec();
    let mut parsed = names.clone();
    listed.sort();
    parsed.sort();
    assert_eq!(listed, parsed);
    for n in psc::internals::problem::BASELINE_NAMES {
        assert!(
            psc::internals::command::shapers::ShaperKind::parse(n).is_some(),
            "{n}"
        );
    }
}

/// The README's quick-start problem ("Your own study") loads, and it is the study it
/// describes: depth = (h/W)·W with h/W = 0.15, a 0.35 m cable.
#[test]
fn readme_quick_start_problem_loads() {
    let readme = fs::read_to_string(repo_dir("README.md")).unwrap();
    let section = &readme[readme.find("## Your own study").expect("the quick start")..];
    let start = section.find("```json\n").unwrap() + 8;
    let text = &section[start..start + section[start..].find("```").unwrap()];
    let p = psc::internals::problem::load_problem(text).unwrap_or_else(|e| panic!("{e}"));
    let v = serde_json::to_value(&p).unwrap();
    let (depth, width) = (
        v["plant"]["liquid"]["depth"].as_f64().unwrap(),
        v["plant"]["container"]["width"].as_f64().unwrap(),
    );
    assert!((depth / width - 0.15).abs() < 1e-12);
    assert_eq!(v["plant"]["cable_length"], 0.35);
}
