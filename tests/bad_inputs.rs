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
        let checked =
            psc::problem::load_problem(&text).and_then(|p| psc::run::prepare(&p).map(|_| p));
        match checked {
            Ok(_) => failures.push(format!(
                "{name}: accepted, expected an error containing `{expect}`"
            )),
            Err(e) => {
                let message = e.to_string();
                println!("{name}: {message}");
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
        if let Err(e) = psc::problem::load_problem(&text) {
            panic!("{}: {e}", file.display());
        }
    }
}
