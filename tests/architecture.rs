//! The architecture as `src/lib.rs` states it, checked against the source: the module graph
//! (built from the `crate::MODULE` and `super::` paths of every file) has no cycle and every
//! module uses only modules above it in lib.rs's table; nothing above `files` touches the file
//! system or the command line; no source file has more than 800 non-test lines; and the
//! README's copies of the table and of the Rust example are lib.rs's text.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Most lines of a source file before its `#[cfg(test)] mod tests`.
const MAX_LINES: usize = 800;

/// The files allowed over [`MAX_LINES`] for a while (a split under way elsewhere); none now.
/// The list is exact: a new offender fails, and so does an entry that is no longer one
/// (remove it).
const KNOWN_LONG: &[&str] = &[];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Every `.rs` file under `dir` (relative to the crate root), sorted.
fn rust_files(dir: &str) -> Vec<String> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(base, &path, out);
            } else if path.extension().is_some_and(|x| x == "rs") {
                let rel = path.strip_prefix(base).unwrap();
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let mut out = Vec::new();
    walk(&root(), &root().join(dir), &mut out);
    out.sort();
    out
}

/// The lines before the file's `#[cfg(test)]` (further attributes) `mod …`: its non-test code.
fn non_test_lines(text: &str) -> Vec<&str> {
    let lines: Vec<&str> = text.lines().collect();
    for (i, l) in lines.iter().enumerate() {
        if l.trim() == "#[cfg(test)]" {
            let next = lines[i + 1..].iter().find(|l| !l.trim().starts_with("#["));
            if next.is_some_and(|l| l.trim_start().starts_with("mod ")) {
                return lines[..i].to_vec();
            }
        }
    }
    lines
}

/// Non-test code without its comment lines (doc links name modules without using them).
fn code_lines(text: &str) -> Vec<&str> {
    non_test_lines(text)
        .into_iter()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect()
}

/// The top-level module a file of `src/` belongs to, and its module path
/// (`problem/validate/plant.rs` → [problem, validate, plant]); `None` for lib.rs and main.rs.
fn module_path(rel: &str) -> Option<Vec<String>> {
    let inner = rel.strip_prefix("src/")?.strip_suffix(".rs")?;
    if inner == "lib" || inner == "main" {
        return None;
    }
    let mut parts: Vec<String> = inner.split('/').map(str::to_string).collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    Some(parts)
}

/// The identifier at the start of `s`.
fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The top-level items named by `crate::X` (and `crate::{X, Y::…}`) and by `super::…::X`
/// paths that climb to the crate root.
fn used_roots(code: &str, path: &[String]) -> BTreeSet<String> {
    let mut used = BTreeSet::new();
    let starts_word = |at: usize| {
        at == 0
            || !code[..at]
                .chars()
                .next_back()
                .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    for (at, _) in code.match_indices("crate::") {
        if !starts_word(at) {
            continue;
        }
        let rest = &code[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // the names at depth 0 of the group
            let mut depth = 0;
            let mut item_start = true;
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && depth == 0 && !c.is_whitespace() => {
                        used.insert(ident(&group[i..]).to_string());
                        item_start = false;
                    }
                    _ => {}
                }
            }
        } else {
            used.insert(ident(rest).to_string());
        }
    }
    for (at, _) in code.match_indices("super::") {
        if !starts_word(at) || code[..at].ends_with("super::") {
            continue;
        }
        let mut rest = &code[at..];
        let mut up = 0;
        while let Some(r) = rest.strip_prefix("super::") {
            rest = r;
            up += 1;
        }
        if up == path.len() {
            used.insert(ident(rest).to_string());
        }
    }
    used
}

/// lib.rs's architecture table: the modules in order.
fn table_order() -> Vec<String> {
    read("src/lib.rs")
        .lines()
        .filter_map(|l| l.strip_prefix("//! | [`"))
        .map(|l| ident(l).to_string())
        .collect()
}

/// Module → the other top-level modules its non-test code uses.
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let files = rust_files("src");
    let modules: BTreeSet<String> = files
        .iter()
        .filter_map(|f| Some(module_path(f)?[0].clone()))
        .collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let Some(path) = module_path(f) else { continue };
        let code = code_lines(&read(f)).join("\n");
        let deps = graph.entry(path[0].clone()).or_default();
        for m in used_roots(&code, &path) {
            if modules.contains(&m) && m != path[0] {
                deps.insert(m);
            }
        }
    }
    graph
}

/// A cycle of `graph`, if it has one (depth-first search; the path from the back edge's head).
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(node.to_string(), 1);
        stack.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            match state.get(next.as_str()).copied().unwrap_or(0) {
                1 => {
                    let from = stack.iter().position(|s| s == next).unwrap();
                    let mut cycle = stack[from..].to_vec();
                    cycle.push(next.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(next, graph, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(node.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for node in graph.keys() {
        if state.get(node.as_str()).copied().unwrap_or(0) == 0
            && let Some(c) = visit(node, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn the_cycle_finder_finds_cycles() {
    let g = |edges: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    };
    assert_eq!(find_cycle(&g(&[("a", "b"), ("b", "c"), ("a", "c")])), None);
    let c = find_cycle(&g(&[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")])).unwrap();
    assert_eq!(c.len(), 4);
    assert_eq!(c.first(), c.last());
}

#[test]
fn paths_are_read_as_rust_resolves_them() {
    let p = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let code = "use crate::{error::InputError, problem::{Problem, x}};\nuse super::sim;\nlet a = supercrate::no; use super::super::plant::Plant;";
    let found = used_roots(code, &p(&["run"]));
    assert_eq!(found, ["error", "problem", "sim"].map(String::from).into());
    let found = used_roots(code, &p(&["problem", "validate"]));
    assert_eq!(
        found,
        ["error", "plant", "problem"].map(String::from).into()
    );
    assert_eq!(
        module_path("src/problem/validate/mod.rs"),
        Some(p(&["problem", "validate"]))
    );
    assert_eq!(module_path("src/lib.rs"), None);
    let text = "a\n#[cfg(test)]\nfn helper() {}\nb\n#[cfg(test)]\n#[allow(x)]\nmod tests {\n}\n";
    assert_eq!(
        non_test_lines(text),
        ["a", "#[cfg(test)]", "fn helper() {}", "b"]
    );
}

#[test]
fn the_module_graph_has_no_cycle_and_follows_the_table() {
    let graph = module_graph();
    assert!(graph.len() > 15, "{graph:?}");
    assert!(graph["run"].contains("problem") && graph["cli"].contains("batch"));
    if let Some(cycle) = find_cycle(&graph) {
        panic!("the module graph has a cycle: {}", cycle.join(" → "));
    }
    let order = table_order();
    // lib.rs declares its modules in one `modules!(a, b, …);` list.
    let lib = read("src/lib.rs");
    let list = lib
        .split_once("\nmodules!(")
        .and_then(|(_, rest)| rest.split_once(");"))
        .expect("lib.rs's modules!(…) list")
        .0;
    let declared: BTreeSet<String> = list
        .split(',')
        .map(|m| m.trim().to_string())
        .filter(|m| !m.is_empty())
        .collect();
    let listed: BTreeSet<String> = order.iter().cloned().collect();
    assert_eq!(
        listed.len(),
        order.len(),
        "a module listed twice: {order:?}"
    );
    assert_eq!(listed, declared, "lib.rs's table and its modules!(…) list");
    let files: BTreeSet<String> = graph.keys().cloned().collect();
    assert_eq!(listed, files, "lib.rs's table and the modules of src/");
    let rank = |m: &str| order.iter().position(|x| x == m).unwrap();
    let upward: Vec<String> = graph
        .iter()
        .flat_map(|(m, deps)| deps.iter().map(move |d| (m, d)))
        .filter(|(m, d)| rank(d) > rank(m))
        .map(|(m, d)| format!("{m} uses {d}"))
        .collect();
    assert!(
        upward.is_empty(),
        "a module may use only modules above it in lib.rs's table: {upward:?}"
    );
}

#[test]
fn nothing_above_files_touches_the_file_system_or_the_command_line() {
    let order = table_order();
    let files_at = order.iter().position(|m| m == "files").unwrap();
    let above: BTreeSet<String> = order[..files_at].iter().cloned().collect();
    let mut found = Vec::new();
    for f in rust_files("src") {
        let Some(path) = module_path(&f) else {
            continue;
        };
        let code = code_lines(&read(&f)).join("\n");
        let forbidden = ["std::fs", "std::env::args", "std::io::stdin", "clap"];
        for word in forbidden {
            if above.contains(&path[0]) && code.contains(word) {
                found.push(format!("{f}: {word}"));
            }
        }
        if path[0] != "cli" && code.contains("clap") {
            found.push(format!("{f}: clap outside cli"));
        }
    }
    assert!(found.is_empty(), "{found:?}");
}

#[test]
fn no_source_file_has_more_than_800_non_test_lines() {
    let mut long = Vec::new();
    let mut sizes = BTreeMap::new();
    for f in rust_files("src")
        .into_iter()
        .chain(rust_files("python/src"))
    {
        let n = non_test_lines(&read(&f)).len();
        if n > MAX_LINES {
            long.push(f.clone());
        }
        sizes.insert(f, n);
    }
    assert!(sizes.len() > 40, "{sizes:?}");
    let new: Vec<String> = long
        .iter()
        .filter(|f| !KNOWN_LONG.contains(&f.as_str()))
        .map(|f| format!("{f} ({} lines)", sizes[f]))
        .collect();
    assert!(
        new.is_empty(),
        "over {MAX_LINES} non-test lines (split the file): {new:?}"
    );
    let stale: Vec<&&str> = KNOWN_LONG
        .iter()
        .filter(|f| !long.iter().any(|l| l == *f))
        .collect();
    assert!(
        stale.is_empty(),
        "in KNOWN_LONG but not over {MAX_LINES} lines (remove them): {stale:?}"
    );
}

/// lib.rs's crate documentation, without the `//! ` of each line.
fn crate_doc() -> Vec<String> {
    read("src/lib.rs")
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .map(|l| l.strip_prefix(' ').unwrap_or(l).to_string())
        .collect()
}

/// The lines from the first that starts with `first` to the first (after it) that `end`
/// accepts, without trailing blank lines.
fn section(lines: &[String], first: &str, end: impl Fn(&str) -> bool) -> Vec<String> {
    let from = lines
        .iter()
        .position(|l| l.starts_with(first))
        .unwrap_or_else(|| panic!("no line starts with {first:?}"));
    let to = (from + 1..lines.len())
        .find(|&i| end(&lines[i]))
        .unwrap_or(lines.len());
    let mut s = lines[from..to].to_vec();
    while s.last().is_some_and(|l| l.trim().is_empty()) {
        s.pop();
    }
    s
}

/// Rustdoc's links as the README writes them: [`x`] and [`x`](mod@x) become `x`.
fn unlinked(line: &str) -> String {
    let mut out = String::new();
    let mut rest = line;
    while let Some(at) = rest.find("[`") {
        out.push_str(&rest[..at]);
        let after = &rest[at + 1..];
        let Some(close) = after.find("`]") else {
            out.push_str(&rest[at..]);
            return out;
        };
        out.push_str(&after[..close + 1]);
        rest = &after[close + 2..];
        if rest.starts_with('(')
            && let Some(end) = rest.find(')')
        {
            rest = &rest[end + 1..];
        }
    }
    out.push_str(rest);
    out
}

#[test]
fn the_readme_architecture_is_lib_rs() {
    assert_eq!(
        unlinked("| [`reference`](mod@reference) | x [`files`] y |"),
        "| `reference` | x `files` y |"
    );
    let doc: Vec<String> = crate_doc().iter().map(|l| unlinked(l)).collect();
    let readme: Vec<String> = read("README.md").lines().map(str::to_string).collect();
    let first = "The modules in data-path order";
    let lib = section(&doc, first, |l| l.starts_with('#'));
    let md = section(&readme, first, |l| l.starts_with("## "));
    assert!(lib.len() > 20 && lib.iter().any(|l| l.starts_with("Where a change goes")));
    assert_eq!(md, lib, "README.md's Architecture and src/lib.rs's differ");
}

#[test]
fn the_readme_rust_example_is_the_crate_doc_test() {
    let fence = |l: &str| l == "```";
    let lib = section(&crate_doc(), "```rust", fence);
    let readme: Vec<String> = read("README.md").lines().map(str::to_string).collect();
    let md = section(&readme, "```rust", fence);
    assert!(lib.iter().any(|l| l.contains("use psc::prelude::*;")));
    assert!(lib.iter().any(|l| l.contains("run_problem(&problem)")));
    assert_eq!(md, lib, "README.md's Rust example and src/lib.rs's differ");
    let blocks = readme.iter().filter(|l| l.starts_with("```rust")).count();
    assert_eq!(
        blocks, 1,
        "the README's one Rust example is the one checked"
    );
}

/// Where `text` names `psc::X` (not as part of a longer path such as `mpsc::`), the X.
fn crate_roots_named(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    // The binding names the crate psc_core (its extension module is called psc).
    let rest_of = |s: &str| {
        let a = s.find("psc::").map(|i| (i, 5));
        let b = s.find("psc_core::").map(|i| (i, 10));
        [a, b].into_iter().flatten().min()
    };
    while let Some((at, len)) = rest_of(rest) {
        let before = rest[..at].chars().next_back();
        let after = &rest[at + len..];
        if !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '{')
                .collect();
            out.push(name);
        }
        rest = after;
    }
    out
}

/// Code outside the crate (integration tests, benches, the binding, doc tests, the README)
/// reaches psc through `psc::prelude` or the hidden `psc::internals`, never a module at the
/// root: the facade stays small while the internals stay reachable.
#[test]
fn outside_code_uses_the_prelude_or_internals() {
    assert_eq!(
        crate_roots_named(
            "use psc::prelude::*; std::sync::mpsc::channel; psc::run::x psc_core::sim"
        ),
        ["prelude", "run", "sim"]
    );
    let mut files: Vec<String> = ["tests", "benches", "python/src"]
        .iter()
        .flat_map(|d| rust_files(d))
        .collect();
    files.push("README.md".into());
    files.retain(|f| f != "tests/architecture.rs"); // this file's own examples
    let mut bad = Vec::new();
    for f in &files {
        for (i, line) in read(f).lines().enumerate() {
            for name in crate_roots_named(line) {
                if name != "prelude" && name != "internals" {
                    bad.push(format!("{f}:{}: psc::{name}", i + 1));
                }
            }
        }
    }
    for f in rust_files("src") {
        for (i, line) in read(&f).lines().enumerate() {
            let t = line.trim_start();
            if !(t.starts_with("///") || t.starts_with("//!")) {
                continue;
            }
            for name in crate_roots_named(t) {
                if name != "prelude" && name != "internals" {
                    bad.push(format!("{f}:{}: psc::{name} (doc test)", i + 1));
                }
            }
        }
    }
    assert!(bad.is_empty(), "paths past the facade: {bad:?}");
}
