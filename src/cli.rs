//! The `psc` command line: `run`, `batch` (optionally one shard of it) and `merge`.
//! Exit codes: 0 success, 2 bad input, 1 internal failure. Messages go to stderr, one line per
//! problem, then detail.

use crate::error::InputError;
use crate::problem::{Problem, load_problem, validate_problem};
use crate::report;
use crate::robustness::SweepShape;
use crate::run::{ProblemRun, Selection, attach_robustness, run_problem_with, sweep_commands};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

pub const USAGE: &str = "usage:
  psc run PROBLEM.json [--out DIR] [--timings]
                                      design, simulate and print the result JSON
                                      (with --out: write DIR/<name>.json, .md, .csv, .svg instead;
                                      --timings adds clarabel's wall-clock solve times)
  psc batch PATH... --out DIR [--threads N] [--quiet] [--shard K/N] [--timings]
                                      every problem file (a folder means its *.json), in parallel;
                                      with --shard, only the K-th of N parts of the work, written to
                                      DIR/SHARD-K-of-N.json for `psc merge`
  psc merge SHARD_DIR... --out DIR    join shard outputs into the files an unsharded batch writes
  psc --help | --version";

/// Exit status of the binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    Ok = 0,
    Internal = 1,
    BadInput = 2,
}

type Failure = (Exit, String);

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

fn usage_error(m: impl std::fmt::Display) -> Failure {
    (Exit::BadInput, format!("psc: {m}\n{USAGE}"))
}

fn internal(m: impl std::fmt::Display) -> Failure {
    (Exit::Internal, format!("psc: {m}"))
}

/// Parsed options shared by the commands.
#[derive(Default)]
struct Options {
    inputs: Vec<PathBuf>,
    out: Option<PathBuf>,
    threads: Option<usize>,
    quiet: bool,
    shard: Option<(usize, usize)>,
    timings: bool,
}

fn parse_options(cmd: &str, args: &[String]) -> Result<Options, Failure> {
    let mut o = Options::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| usage_error(format!("{name} needs a value")))
        };
        match a.as_str() {
            "--out" => o.out = Some(PathBuf::from(value("--out")?)),
            "--threads" if cmd == "batch" => {
                let v = value("--threads")?;
                o.threads = Some(v.parse::<usize>().ok().filter(|&n| n >= 1).ok_or_else(|| {
                    usage_error(format!("--threads = {v}: must be a whole number ≥ 1"))
                })?);
            }
            "--quiet" | "-q" if cmd != "run" => o.quiet = true,
            "--timings" => o.timings = true,
            "--shard" if cmd == "batch" => {
                let v = value("--shard")?;
                o.shard = Some(parse_shard(&v).ok_or_else(|| {
                    usage_error(format!(
                        "--shard = {v}: must be K/N with whole numbers 1 ≤ K ≤ N"
                    ))
                })?);
            }
            s if s.starts_with('-') => {
                return Err(usage_error(format!("unknown option `{s}` for `{cmd}`")));
            }
            s => o.inputs.push(PathBuf::from(s)),
        }
    }
    Ok(o)
}

fn parse_shard(v: &str) -> Option<(usize, usize)> {
    let (k, n) = v.split_once('/')?;
    let (k, n) = (
        k.trim().parse::<usize>().ok()?,
        n.trim().parse::<usize>().ok()?,
    );
    (k >= 1 && k <= n).then_some((k, n))
}

fn dispatch(args: &[String]) -> Result<Exit, Failure> {
    let Some(cmd) = args.first() else {
        return Err(usage_error("no command given"));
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
        "run" => run_cmd(parse_options("run", &args[1..])?),
        "batch" => batch_cmd(parse_options("batch", &args[1..])?),
        "merge" => merge_cmd(parse_options("merge", &args[1..])?),
        other => Err(usage_error(format!("unknown command `{other}`"))),
    }
}

fn run_cmd(o: Options) -> Result<Exit, Failure> {
    let [file] = o.inputs.as_slice() else {
        return Err(usage_error("`run` takes exactly one problem file"));
    };
    let problem = load_file(file).map_err(|e| {
        (
            Exit::BadInput,
            format!("{}: bad input\n  {e}", file.display()),
        )
    })?;
    let run = run_problem_with(&problem, 0, Selection::All);
    match o.out {
        None => {
            print!(
                "{}",
                report::to_json(&run.result, o.timings).map_err(internal)?
            );
            Ok(Exit::Ok)
        }
        Some(dir) => {
            report::write_all(&dir, &run.setup, &run.result, o.timings).map_err(internal)?;
            eprintln!(
                "{}: ok ({} designs) → {}",
                file.display(),
                run.result.designs.len(),
                dir.display()
            );
            Ok(Exit::Ok)
        }
    }
}

/// One problem of a batch: loaded (or not) and run.
type Loaded = (String, Result<Problem, InputError>);

fn load_all(inputs: &[PathBuf]) -> Result<Vec<Loaded>, Failure> {
    if inputs.is_empty() {
        return Err(usage_error(
            "`batch` needs at least one problem file or folder",
        ));
    }
    let files = collect_files(inputs).map_err(usage_error)?;
    Ok(files
        .iter()
        .map(|f| (file_label(f), load_file(f)))
        .collect())
}

/// An indicatif bar on stderr; hidden with `--quiet` or when stderr is not a terminal.
fn progress_bar(quiet: bool, total: usize) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total as u64);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} problems, {elapsed}")
    {
        bar.set_style(style);
    }
    bar
}

fn batch_cmd(o: Options) -> Result<Exit, Failure> {
    let out = o
        .out
        .clone()
        .ok_or_else(|| usage_error("`batch` needs --out DIR"))?;
    let loaded = load_all(&o.inputs)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads.unwrap_or(0))
        .build()
        .map_err(|e| internal(format!("cannot start threads: {e}")))?;
    let selection = match o.shard {
        Some((k, n)) => Selection::Shard { k, n },
        None => Selection::All,
    };
    let total = loaded.len();
    let bar = progress_bar(o.quiet, total);
    let runs: Vec<Option<ProblemRun>> = pool.install(|| {
        use rayon::prelude::*;
        loaded
            .par_iter()
            .enumerate()
            .map(|(i, (_, p))| {
                let r = p.as_ref().ok().map(|p| run_problem_with(p, i, selection));
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let failed = report_outcomes(&loaded, &runs, o.quiet);
    match o.shard {
        None => {
            for run in runs.iter().flatten() {
                report::write_all(&out, &run.setup, &run.result, o.timings).map_err(internal)?;
            }
            write_summary(&out, &loaded, &runs)?;
        }
        Some((k, n)) => {
            let shard = ShardFile {
                shard: [k, n],
                problems: loaded
                    .iter()
                    .zip(&runs)
                    .enumerate()
                    .map(|(index, ((file, p), run))| ShardProblem {
                        index,
                        file: file.clone(),
                        problem: p.as_ref().ok().cloned(),
                        error: p.as_ref().err().map(|e| e.to_string()),
                        units: run.as_ref().map(|r| r.units.clone()).unwrap_or_default(),
                    })
                    .collect(),
            };
            let text = serde_json::to_string(&shard).map_err(internal)?;
            report::write_atomic(&out.join(format!("SHARD-{k}-of-{n}.json")), &text)
                .map_err(internal)?;
        }
    }
    finish(failed, total)
}

fn report_outcomes(loaded: &[Loaded], runs: &[Option<ProblemRun>], quiet: bool) -> usize {
    let mut failed = 0;
    for ((file, p), run) in loaded.iter().zip(runs) {
        match (p, run) {
            (Ok(_), Some(r)) => {
                if !quiet {
                    eprintln!("{file}: ok ({} designs)", r.result.designs.len());
                }
            }
            (Err(e), _) => {
                failed += 1;
                eprintln!("{file}: bad input\n  {e}");
            }
            (Ok(_), None) => {}
        }
    }
    failed
}

fn finish(failed: usize, total: usize) -> Result<Exit, Failure> {
    if failed > 0 {
        Err((
            Exit::BadInput,
            format!("psc: {failed} of {total} problem files failed (see SUMMARY.md)"),
        ))
    } else {
        Ok(Exit::Ok)
    }
}

fn write_summary(
    out: &Path,
    loaded: &[Loaded],
    runs: &[Option<ProblemRun>],
) -> Result<(), Failure> {
    let rows: Vec<report::SummaryRow> = loaded
        .iter()
        .zip(runs)
        .map(|((file, p), run)| match (p, run) {
            (Ok(_), Some(r)) => report::SummaryRow::Done(file.clone(), Box::new(r.result.clone())),
            (Err(e), _) => report::SummaryRow::Failed(file.clone(), e.to_string()),
            (Ok(_), None) => report::SummaryRow::Failed(file.clone(), "not run".into()),
        })
        .collect();
    report::write_summary(out, &rows).map_err(internal)
}

/// What one shard writes: the problems (so that merge needs nothing else) and its unit values.
#[derive(Serialize, Deserialize)]
struct ShardFile {
    shard: [usize; 2],
    problems: Vec<ShardProblem>,
}

#[derive(Serialize, Deserialize)]
struct ShardProblem {
    index: usize,
    file: String,
    problem: Option<Problem>,
    error: Option<String>,
    /// (command, unit, Vib% of TORB or null where TORB leaves no residual).
    units: Vec<(usize, usize, Option<f64>)>,
}

fn merge_cmd(o: Options) -> Result<Exit, Failure> {
    let out = o
        .out
        .clone()
        .ok_or_else(|| usage_error("`merge` needs --out DIR"))?;
    if o.inputs.is_empty() {
        return Err(usage_error(
            "`merge` needs at least one shard folder or SHARD-K-of-N.json file",
        ));
    }
    let mut shard_files = Vec::new();
    for p in &o.inputs {
        if p.is_dir() {
            let mut inner: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| usage_error(format!("{}: cannot list folder: {e}", p.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    f.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("SHARD-"))
                })
                .collect();
            inner.sort();
            shard_files.extend(inner);
        } else {
            shard_files.push(p.clone());
        }
    }
    let mut shards: Vec<ShardFile> = Vec::new();
    for f in &shard_files {
        let text = std::fs::read_to_string(f)
            .map_err(|e| usage_error(format!("{}: cannot be read: {e}", f.display())))?;
        let s: ShardFile = serde_json::from_str(&text)
            .map_err(|e| usage_error(format!("{}: not a psc shard file: {e}", f.display())))?;
        shards.push(s);
    }
    let n = shards
        .first()
        .map(|s| s.shard[1])
        .ok_or_else(|| usage_error("no shard files found"))?;
    let mut seen = vec![false; n];
    for s in &shards {
        let [k, nn] = s.shard;
        if nn != n || k == 0 || k > n || seen[k - 1] {
            return Err(usage_error(format!(
                "shard {k}/{nn} does not fit a set of {n} shards (or appears twice)"
            )));
        }
        seen[k - 1] = true;
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(usage_error(format!("shard {}/{n} is missing", k + 1)));
    }
    let base = &shards[0];
    let loaded: Vec<Loaded> = base
        .problems
        .iter()
        .map(|p| {
            let problem = match (&p.problem, &p.error) {
                (Some(pr), _) => validate_problem(pr).map(|_| pr.clone()),
                (None, e) => Err(InputError::new(
                    "(file)",
                    p.file.clone(),
                    e.clone().unwrap_or_default(),
                )),
            };
            (p.file.clone(), problem)
        })
        .collect();
    let runs: Vec<Option<ProblemRun>> = {
        use rayon::prelude::*;
        loaded
            .par_iter()
            .enumerate()
            .map(|(i, (_, p))| {
                p.as_ref()
                    .ok()
                    .map(|p| run_problem_with(p, i, Selection::Nothing))
            })
            .collect()
    };
    let mut runs = runs;
    for (i, run) in runs.iter_mut().enumerate() {
        let Some(run) = run else { continue };
        let Some(spec) = &run.setup.problem.robustness else {
            continue;
        };
        let shape = SweepShape::new(spec);
        let per = shape.unit_count();
        let ncmd = sweep_commands(&run.result).len();
        let mut values: Vec<Vec<Option<Option<f64>>>> = vec![vec![None; per]; ncmd];
        for s in &shards {
            for &(c, u, v) in &s.problems[i].units {
                if c < ncmd && u < per {
                    values[c][u] = Some(v);
                }
            }
        }
        let mut reports = Vec::new();
        for (c, vals) in values.iter().enumerate() {
            if vals.iter().any(|v| v.is_none()) {
                return Err(internal(format!(
                    "{}: shards lack some robustness units of command {c}; were they run on the same problem files?",
                    loaded[i].0
                )));
            }
            reports.push(shape.assemble(&vals.iter().map(|v| v.unwrap()).collect::<Vec<_>>()));
        }
        attach_robustness(&mut run.result, reports);
    }
    let failed = report_outcomes(&loaded, &runs, o.quiet);
    for run in runs.iter().flatten() {
        report::write_all(&out, &run.setup, &run.result, o.timings).map_err(internal)?;
    }
    write_summary(&out, &loaded, &runs)?;
    finish(failed, loaded.len())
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
    file.file_name().map_or_else(
        || file.display().to_string(),
        |n| n.to_string_lossy().to_string(),
    )
}
