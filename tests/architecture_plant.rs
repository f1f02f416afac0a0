//! The plant in one place (issue 21 item 1): no source file outside `src/plant/` matches on
//! the plant kind (`Plant::<Variant>`, `matches!(…, Plant::…)`), and none outside `src/plant/`
//! and `src/problem/` (which parses and validates the spec) reads `PlantSpec::<Variant>`.
//! Test modules and comments (doc examples build specs) are not counted.

use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`, sorted.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The lines before the file's test module (a `#[cfg(test)]` line at column 0 followed by a
/// `mod`), comments left out.
fn code_lines(text: &str) -> Vec<&str> {
    let lines: Vec<&str> = text.lines().collect();
    let end = (0..lines.len())
        .find(|&i| {
            lines[i] == "#[cfg(test)]"
                && lines[i + 1..]
                    .iter()
                    .find(|l| !l.trim().is_empty())
                    .is_some_and(|l| l.contains("mod "))
        })
        .unwrap_or(lines.len());
    lines[..end]
        .iter()
        .copied()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect()
}

/// Whether `line` names a variant of `ty` (`ty::` after a non-identifier character, then an
/// upper-case letter).
fn names_variant(line: &str, ty: &str) -> bool {
    let pat = format!("{ty}::");
    line.match_indices(&pat).any(|(i, _)| {
        let before = line[..i].chars().next_back();
        let after = line[i + pat.len()..].chars().next();
        !before.is_some_and(|c| c.is_alphanumeric() || c == '_')
            && after.is_some_and(|c| c.is_ascii_uppercase())
    })
}

/// The files (relative to the crate root) whose code names a variant of `ty`.
fn files_naming(ty: &str) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found = Vec::new();
    for dir in ["src", "python/src"] {
        for f in sources(&root.join(dir)) {
            let text = std::fs::read_to_string(&f).unwrap();
            if code_lines(&text).iter().any(|l| names_variant(l, ty)) {
                let rel = f
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                found.push(rel);
            }
        }
    }
    found
}

#[test]
fn the_scanner_sees_a_match_and_skips_tests_and_comments() {
    let text = "fn a(p: &Plant) -> bool {\n    matches!(p, Plant::Tank(_))\n}\n";
    assert!(code_lines(text).iter().any(|l| names_variant(l, "Plant")));
    let commented = "/// let Plant::Tank(t) = p else { panic!() };\nfn a() {}\n";
    assert!(
        !code_lines(commented)
            .iter()
            .any(|l| names_variant(l, "Plant"))
    );
    let in_tests = "fn a() {}\n#[cfg(test)]\nmod tests {\n    fn b() { Plant::Tank(t); }\n}\n";
    assert!(
        !code_lines(in_tests)
            .iter()
            .any(|l| names_variant(l, "Plant"))
    );
    // A method or another type's path is no variant.
    assert!(!names_variant("Plant::from_spec(&s)", "Plant"));
    assert!(!names_variant("TankPlant::new(p)", "Plant"));
}

/// Asserts that the files naming a variant of `ty` include `src/plant/mod.rs` (the scan sees
/// what it looks for) and all lie under one of `allowed`.
fn assert_only_under(ty: &str, allowed: &[&str]) {
    let matching = files_naming(ty);
    println!("files naming a variant of {ty}: {}", matching.len());
    for f in &matching {
        println!("  {f}");
    }
    assert!(
        matching.contains(&"src/plant/mod.rs".to_string()),
        "{matching:?}"
    );
    let outside: Vec<&String> = matching
        .iter()
        .filter(|f| !allowed.iter().any(|a| f.starts_with(a)))
        .collect();
    assert!(
        outside.is_empty(),
        "{ty} variants named outside {allowed:?}: {outside:?}"
    );
}

#[test]
fn only_plant_matches_on_the_plant_kind() {
    // The dispatch, one file per kind and the tank's lanes (`nonlinear.rs`).
    assert_only_under("Plant", &["src/plant/"]);
}

#[test]
fn only_plant_and_problem_read_the_plant_spec() {
    assert_only_under("PlantSpec", &["src/plant/", "src/problem/"]);
}
