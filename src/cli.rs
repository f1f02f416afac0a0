//! The `psc` command line: `run`, `batch`, `merge`. Exit codes: 0 success, 2 bad input,
//! 1 internal failure. Messages go to stderr, one line per problem, then detail.

use crate::error::InputError;
use crate::problem::{Problem, load_problem};
use crate::report;
use crate::run::{ProblemResult, run_problem};
use std::path::{Path, PathBuf};

pub const USAGE: &str = "usage:
  psc run PROBLEM.json [--out DIR]        design, simulate and print the result JSON (or write DIR/<name>.json, .md, …)
  psc batch PATH... --out DIR [--threads N] [--quiet]
                                         every problem file (a folder means its *.json), in parallel
  psc --help | --version";

/// Exit status of the binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    Ok = 0,
    Internal = 1,
    BadInput = 2,
}

/// Reads and validates one problem file.
pub fn load_file(path: &Path) -> Result<Problem, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(
            "(file)",
            path.display().to_string(),
            format!("cannot be read: {e}"),
        )
    })?;
    load_problem(&text)
}

/// Entry point used by `main`; returns the exit code.
pub fn main_with_args(args: &[String]) -> i32 {
    match dispatch(args) {
        Ok(code) => code as i32,
        Err((code, msg)) => {
            eprintln!("{msg}");
            code as i32
        }
    }
}

fn dispatch(args: &[String]) -> Result<Exit, (Exit, String)> {
    let bad = |m: String| (Exit::BadInput, format!("psc: {m}\n{USAGE}"));
    let Some(cmd) = args.first() else {
        return Err(bad("no command given".into()));
    };
    match cmd.as_str() {
        "--help" | "-h" | "help" => {
            println!("{USAGE}");
            Ok(Exit::Ok)
        }
        "--version" | "-V" => {
            println!("psc {}", env!("CARGO_PKG_VERSION"));
            Ok(Exit::Ok)
        }
        "run" => {
            let mut file = None;
            let mut out = None;
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--out" => {
                        out = Some(PathBuf::from(
                            it.next()
                                .ok_or_else(|| bad("--out needs a folder".into()))?,
                        ))
                    }
                    s if s.starts_with('-') => {
                        return Err(bad(format!("unknown option `{s}` for `run`")));
                    }
                    s => {
                        if file.replace(PathBuf::from(s)).is_some() {
                            return Err(bad("`run` takes one problem file".into()));
                        }
                    }
                }
            }
            let file = file.ok_or_else(|| bad("`run` needs a problem file".into()))?;
            let problem = load_file(&file).map_err(|e| {
                (
                    Exit::BadInput,
                    format!("{}: bad input\n  {e}", file.display()),
                )
            })?;
            let result = run_problem(&problem);
            match out {
                None => {
                    let json = report::to_json(&result)
                        .map_err(|e| (Exit::Internal, format!("psc: {e}")))?;
                    print!("{json}");
                    Ok(Exit::Ok)
                }
                Some(dir) => {
                    report::write_all(&dir, &problem, &result)
                        .map_err(|e| (Exit::Internal, format!("psc: {e}")))?;
                    eprintln!(
                        "{}: ok ({} designs) → {}",
                        file.display(),
                        result.designs.len(),
                        dir.display()
                    );
                    Ok(Exit::Ok)
                }
            }
        }
        "batch" => batch(&args[1..])
            .map_err(|m| (Exit::BadInput, format!("psc: {m}\n{USAGE}")))
            .and_then(|r| r),
        other => Err(bad(format!("unknown command `{other}`"))),
    }
}

/// `psc batch`: collects problem files, runs them in parallel, writes every result and SUMMARY.md.
fn batch(args: &[String]) -> Result<Result<Exit, (Exit, String)>, String> {
    let mut paths = Vec::new();
    let mut out = None;
    let mut threads = None;
    let mut quiet = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a folder")?)),
            "--threads" => {
                let v = it.next().ok_or("--threads needs a number")?;
                threads = Some(
                    v.parse::<usize>()
                        .ok()
                        .filter(|&n| n >= 1)
                        .ok_or(format!("--threads = {v}: must be a whole number ≥ 1"))?,
                );
            }
            "--quiet" | "-q" => quiet = true,
            s if s.starts_with('-') => return Err(format!("unknown option `{s}` for `batch`")),
            s => paths.push(PathBuf::from(s)),
        }
    }
    let out = out.ok_or("`batch` needs --out DIR")?;
    if paths.is_empty() {
        return Err("`batch` needs at least one problem file or folder".into());
    }
    let files = collect_files(&paths)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| format!("cannot start threads: {e}"))?;
    type Outcome = (PathBuf, Result<(Problem, ProblemResult), InputError>);
    let outcomes: Vec<Outcome> = pool.install(|| {
        use rayon::prelude::*;
        files
            .par_iter()
            .map(|f| {
                let r = load_file(f).map(|p| {
                    let res = run_problem(&p);
                    (p, res)
                });
                (f.clone(), r)
            })
            .collect()
    });
    let mut failed = 0;
    let mut rows = Vec::new();
    for (file, r) in &outcomes {
        match r {
            Ok((p, res)) => {
                if let Err(e) = report::write_all(&out, p, res) {
                    return Ok(Err((Exit::Internal, format!("psc: {e}"))));
                }
                if !quiet {
                    eprintln!("{}: ok ({} designs)", file.display(), res.designs.len());
                }
                rows.push(report::SummaryRow::Done(
                    file_label(file),
                    Box::new(res.clone()),
                ));
            }
            Err(e) => {
                failed += 1;
                eprintln!("{}: bad input\n  {e}", file.display());
                rows.push(report::SummaryRow::Failed(
                    file_label(file),
                    e.to_string(),
                ));
            }
        }
    }
    if let Err(e) = report::write_summary(&out, &rows) {
        return Ok(Err((Exit::Internal, format!("psc: {e}"))));
    }
    Ok(if failed > 0 {
        Err((
            Exit::BadInput,
            format!(
                "psc: {failed} of {} problem files failed (see SUMMARY.md)",
                files.len()
            ),
        ))
    } else {
        Ok(Exit::Ok)
    })
}

/// Files named directly, and the `*.json` of named folders (sorted, not recursive).
pub fn collect_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut inner: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| format!("{}: cannot list folder: {e}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "json") && f.is_file())
                .collect();
            inner.sort();
            files.extend(inner);
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            return Err(format!("{}: no such file or folder", p.display()));
        }
    }
    if files.is_empty() {
        return Err("no problem files found".into());
    }
    Ok(files)
}

/// A file's name without its folder, so that SUMMARY.md does not depend on how the batch was invoked.
fn file_label(file: &Path) -> String {
    file.file_name().map_or_else(|| file.display().to_string(), |n| n.to_string_lossy().to_string())
}
