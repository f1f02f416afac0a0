//! A batch of problem files: load them, refuse output collisions before anything runs, run
//! every problem in isolation (one bad or failing problem never takes down the others), and
//! write each problem's files, SUMMARY.md and the folder's manifest; or one shard of the work;
//! or the merge of a shard set.

use crate::error::{Error, InputError, SimError};
use crate::files::{self, MANIFEST, write_atomic};
use crate::problem::{MAX_FILE_BYTES, ValidProblem, load_problem};
use crate::report;
use crate::run::{ProblemRun, run_problem_with};
use crate::shard::{self, ReadShard, Selection, ShardFile};
use crate::study::output_files;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Names a problem may not take: the batch's own files.
pub(crate) const RESERVED_NAMES: &[&str] = &["SUMMARY", "MANIFEST"];

/// Reads and validates one problem file.
pub fn load_file(path: &Path) -> Result<ValidProblem, InputError> {
    let text = files::read_capped(path, MAX_FILE_BYTES)
        .map_err(|e| InputError::new("(file)", path.display().to_string(), e))?;
    load_problem(&text)
}

/// One problem file of a batch.
pub struct Loaded {
    /// The file's name without its folder (SUMMARY.md does not depend on how psc was called).
    pub label: String,
    /// The file as named on the command line (or in the shard).
    pub path: PathBuf,
    /// The validated problem, or why the file is not one.
    pub problem: Result<ValidProblem, InputError>,
}

/// Why a problem produced no result.
#[derive(Debug, Clone)]
pub enum Failure {
    /// The input is at fault (exit 2): the structured error, its JSON path kept.
    BadInput(InputError),
    /// A simulation of the accepted problem could not be completed (exit 2, as bad input:
    /// validation bounds the scales that make it happen; see the README's input bounds).
    Simulation(SimError),
    /// psc is at fault (exit 1): a panic or an output that cannot be written.
    Internal(String),
}

/// What became of one problem.
pub enum Outcome {
    /// The run, with its result and the responses its figures draw.
    Done(Box<ProblemRun>),
    /// No result: bad input, a simulation that failed or an internal failure.
    Failed(Failure),
}

/// Files named directly, and the `*.json` of named folders (sorted, not recursive).
pub fn collect_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut found = Vec::new();
    for p in paths {
        if p.is_dir() {
            found.extend(
                files::list_folder(p, |f| f.extension().is_some_and(|x| x == "json"))
                    .map_err(|e| e.to_string())?,
            );
        } else if p.is_file() {
            found.push(p.clone());
        } else if p.exists() {
            return Err(format!(
                "{}: is neither a regular file nor a folder",
                p.display()
            ));
        } else {
            return Err(format!("{}: no such file or folder", p.display()));
        }
    }
    if found.is_empty() {
        return Err("no problem files found".into());
    }
    Ok(once_each(found))
}

/// The files in order, each once: a file named twice (`p.json p.json`, or a file and its
/// folder) runs once, at its first place. Files are compared by what they are (the same file
/// under two spellings is one file).
fn once_each(found: Vec<PathBuf>) -> Vec<PathBuf> {
    let mut seen = std::collections::HashSet::new();
    let named = found.len();
    let once: Vec<PathBuf> = found
        .into_iter()
        .filter(|p| seen.insert(p.canonicalize().unwrap_or_else(|_| p.clone())))
        .collect();
    if once.len() < named {
        eprintln!(
            "psc: {} of the {named} problem files named are the same file named again: each file runs once",
            named - once.len()
        );
    }
    once
}

/// A file's name without its folder.
fn file_label(file: &Path) -> String {
    file.file_name().map_or_else(
        || file.display().to_string(),
        |n| n.to_string_lossy().to_string(),
    )
}

/// Loads every problem file (bad ones are kept with their error).
///
/// ```
/// let dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/problems"));
/// let loaded = psc::internals::batch::load_all(&[dir]).unwrap();
/// assert!(loaded.iter().all(|l| l.problem.is_ok()), "every committed problem is valid");
/// assert!(loaded.windows(2).all(|w| w[0].label < w[1].label), "sorted by file name");
/// assert!(loaded.iter().any(|l| l.label == "paper-table3.json"));
/// assert!(psc::internals::batch::load_all(&["no/such/folder".into()]).is_err());
/// ```
pub fn load_all(inputs: &[PathBuf]) -> Result<Vec<Loaded>, String> {
    Ok(collect_files(inputs)?
        .into_iter()
        .map(|path| Loaded {
            label: file_label(&path),
            problem: load_file(&path),
            path,
        })
        .collect())
}

/// Refuses, before anything runs, a batch in which two problems would write the same file
/// (names are compared case-insensitively, as macOS and Windows folders do) or a problem would
/// overwrite the batch's own SUMMARY.md or MANIFEST.txt.
pub fn check_collisions(loaded: &[Loaded]) -> Result<(), String> {
    // Lower-cased output file → (problem file, problem name).
    let mut owner: HashMap<String, (String, String)> = HashMap::new();
    for l in loaded {
        let Ok(p) = &l.problem else { continue };
        let here = l.path.display().to_string();
        if let Some(r) = RESERVED_NAMES
            .iter()
            .find(|r| r.eq_ignore_ascii_case(&p.name))
        {
            let ext = if *r == "SUMMARY" { "md" } else { "txt" };
            return Err(format!(
                "{here}: name = {:?} is reserved for the batch's own {r}.{ext}: choose another name",
                p.name
            ));
        }
        for f in output_files(p) {
            let key = f.to_ascii_lowercase();
            if let Some((other, other_name)) = owner.get(&key)
                && *other != here
            {
                return Err(format!(
                    "{other} and {here} would both write {f} (problem names {other_name:?} and {:?}): give each problem its own `name`",
                    p.name
                ));
            }
            owner.insert(key, (here.clone(), p.name.clone()));
        }
    }
    Ok(())
}

/// The message of a panic payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if payload.is::<crate::interrupt::Cancelled>() {
        return "cancelled".into();
    }
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

impl Failure {
    /// The failure of a run's [`Error`]: bad input and simulations keep their data; the file
    /// system's and psc's own errors are internal failures (a run writes no file).
    pub fn of(e: Error) -> Failure {
        match e {
            Error::Input(e) => Failure::BadInput(e),
            Error::Simulation(e) => Failure::Simulation(e),
            e @ (Error::Io { .. } | Error::Internal(_)) => Failure::Internal(e.to_string()),
        }
    }

    /// The message a batch's SUMMARY.md and the command line print: `bad input: …`,
    /// `cannot be simulated: …`, or the internal error's text.
    pub fn message(&self) -> String {
        match self {
            Failure::BadInput(e) => format!("bad input: {e}"),
            Failure::Simulation(e) => Error::Simulation(e.clone()).to_string(),
            Failure::Internal(e) => e.clone(),
        }
    }
}

/// Runs `work`, catching a panic inside: the run, or why there is none (its bad input, the
/// structured error for callers such as the Python binding, a simulation that failed, or an
/// internal failure).
fn caught(work: impl FnOnce() -> Result<ProblemRun, Error>) -> Result<ProblemRun, Failure> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)) {
        Ok(run) => run.map_err(Failure::of),
        Err(p) => Err(Failure::Internal(format!(
            "internal error (a bug in psc, please report it): {}",
            panic_text(p.as_ref())
        ))),
    }
}

/// Runs one problem, catching a panic inside (see `caught`).
pub fn run_caught(
    problem: &ValidProblem,
    index: usize,
    selection: Selection,
) -> Result<ProblemRun, Failure> {
    caught(|| run_problem_with(problem, index, selection))
}

/// Runs one problem; a panic inside becomes an internal failure of this problem alone.
pub(crate) fn run_isolated(problem: &ValidProblem, index: usize, selection: Selection) -> Outcome {
    outcome(run_caught(problem, index, selection))
}

/// The outcome of `work`, with a panic caught and reported as an internal failure.
#[cfg(test)]
fn isolated(work: impl FnOnce() -> Result<ProblemRun, Error>) -> Outcome {
    outcome(caught(work))
}

fn outcome(r: Result<ProblemRun, Failure>) -> Outcome {
    match r {
        Ok(run) => Outcome::Done(Box::new(run)),
        Err(f) => Outcome::Failed(f),
    }
}

/// Runs every loaded problem in parallel (results in input order).
pub fn run_all<F: Fn() + Sync>(loaded: &[Loaded], selection: Selection, tick: F) -> Vec<Outcome> {
    use rayon::prelude::*;
    loaded
        .par_iter()
        .enumerate()
        .map(|(i, l)| {
            let o = match &l.problem {
                Ok(p) => run_isolated(p, i, selection),
                Err(e) => Outcome::Failed(Failure::BadInput(e.clone())),
            };
            tick();
            o
        })
        .collect()
}

/// Counts of a finished batch.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct Tally {
    pub total: usize,
    pub bad_input: usize,
    pub simulation: usize,
    pub internal: usize,
}

/// Every file a batch of these problems may write into its folder: each problem's
/// [`output_files`], SUMMARY.md and MANIFEST.txt.
pub fn planned_outputs(loaded: &[Loaded]) -> Vec<String> {
    loaded
        .iter()
        .filter_map(|l| l.problem.as_ref().ok())
        .flat_map(|p| output_files(p))
        .chain(["SUMMARY.md".to_string(), MANIFEST.to_string()])
        .collect()
}

/// Refuses, before anything runs, a batch whose outputs in `out` would replace or remove one
/// of its own input files (`psc batch DIR --out DIR`).
pub fn check_out(out: &Path, outputs: &[String], inputs: &[PathBuf]) -> Result<(), String> {
    files::inputs_in_the_way(out, outputs, inputs)
}

/// Writes every finished problem's files, then SUMMARY.md and MANIFEST.txt, under the
/// folder's lock ([`files::lock_folder`]: a second writer waits). A problem whose files cannot
/// be rendered becomes an internal failure in the summary; the others are written all the
/// same. An `Err` is the file system's (the path and the OS error: a full disk, a read-only
/// folder, an `--out` that is a file); the manifest written first still lists every file the
/// batch may have written, so the next batch into the folder cleans them up.
pub fn write_outputs(
    out: &Path,
    loaded: &[Loaded],
    outcomes: &mut [Outcome],
    timings: bool,
) -> Result<Vec<String>, Error> {
    let _lock = files::lock_folder(out)?;
    files::begin_manifest(out, &planned_outputs(loaded))?;
    let mut written = Vec::new();
    for o in outcomes.iter_mut() {
        if let Outcome::Done(run) = o {
            match report::write_problem(out, run, timings) {
                Ok(names) => written.extend(names),
                Err(report::WriteError::Render(e)) => *o = Outcome::Failed(Failure::Internal(e)),
                Err(report::WriteError::Io(e)) => return Err(e),
            }
        }
    }
    let rows: Vec<report::SummaryRow> = loaded
        .iter()
        .zip(outcomes.iter())
        .map(|(l, o)| match o {
            Outcome::Done(r) => {
                report::SummaryRow::Done(l.label.clone(), Box::new(r.result.clone()))
            }
            Outcome::Failed(f) => report::SummaryRow::Failed(l.label.clone(), f.message()),
        })
        .collect();
    report::write_summary(out, &rows)?;
    written.push("SUMMARY.md".into());
    written.push(MANIFEST.into());
    files::replace_manifest(out, &written)?;
    Ok(written)
}

/// Counts the outcomes.
pub(crate) fn tally(outcomes: &[Outcome]) -> Tally {
    let mut t = Tally {
        total: outcomes.len(),
        ..Tally::default()
    };
    for o in outcomes {
        match o {
            Outcome::Failed(Failure::BadInput(_)) => t.bad_input += 1,
            Outcome::Failed(Failure::Simulation(_)) => t.simulation += 1,
            Outcome::Failed(Failure::Internal(_)) => t.internal += 1,
            Outcome::Done(_) => {}
        }
    }
    t
}

/// Writes shard K of N: every problem (so that merge needs nothing else) and its unit values.
pub fn write_shard(
    out: &Path,
    k: usize,
    n: usize,
    loaded: &[Loaded],
    outcomes: &[Outcome],
) -> Result<(), Error> {
    let sources: Vec<shard::Source> = loaded
        .iter()
        .map(|l| {
            (
                l.label.as_str(),
                l.problem
                    .as_ref()
                    .map(ValidProblem::problem)
                    .map_err(|e| e.to_string()),
            )
        })
        .collect();
    let units = outcomes
        .iter()
        .map(|o| match o {
            Outcome::Done(r) => r.units.clone(),
            Outcome::Failed(_) => Vec::new(),
        })
        .collect();
    let file = ShardFile::new(k, n, &sources, units);
    let text = serde_json::to_string(&file).map_err(|e| Error::Internal(e.to_string()))?;
    let _lock = files::lock_folder(out)?;
    write_atomic(&out.join(ShardFile::file_name(k, n)), &text)
}

/// Merges a complete shard set: checks its integrity, recomputes the designs of every problem
/// and fills in the robustness units from the shards. Returns the loaded problems and their
/// outcomes, ready for [`write_outputs`].
pub fn merge(inputs: &[PathBuf]) -> Result<(Vec<Loaded>, Vec<Outcome>), String> {
    let shards: Vec<ReadShard> = shard::read_shards(&shard::shard_paths(inputs)?)?;
    shard::check_set(&shards)?;
    let base = &shards[0].file;
    let loaded: Vec<Loaded> = base
        .problems
        .iter()
        .map(|p| Loaded {
            label: p.file.clone(),
            path: PathBuf::from(&p.file),
            problem: match (&p.problem, &p.error) {
                (Some(pr), _) => ValidProblem::new(pr.clone()),
                (None, e) => Err(InputError::new(
                    "(file)",
                    p.file.clone(),
                    e.clone().unwrap_or_default(),
                )),
            },
        })
        .collect();
    let mut outcomes = run_all(&loaded, Selection::Nothing, || {});
    for (i, o) in outcomes.iter_mut().enumerate() {
        let Outcome::Done(run) = o else { continue };
        let Some(spec) = &run.setup.problem.robustness else {
            continue;
        };
        crate::study::merge(&run.setup.problem, spec, &mut run.model, &shards, i)
            .map_err(|e| format!("{}: {e}", loaded[i].label))?;
        run.result = run.model.result();
    }
    Ok((loaded, outcomes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_is_an_internal_failure_of_that_problem_alone() {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let o = isolated(|| panic!("boom {}", 7));
        std::panic::set_hook(prev);
        match o {
            Outcome::Failed(Failure::Internal(m)) => assert!(m.contains("boom 7"), "{m}"),
            _ => panic!("expected an internal failure"),
        }
        let o = isolated(|| Err(InputError::new("plant", "", "bad").into()));
        let Outcome::Failed(Failure::BadInput(e)) = o else {
            panic!("expected bad input")
        };
        assert_eq!(
            (e.path.as_str(), e.to_string()),
            ("plant", "plant: bad".into())
        );
    }

    #[test]
    fn a_simulation_failure_is_its_own_failure_not_bad_input() {
        let o = isolated(|| Err(SimError::TooManySteps { t: 1.25 }.into()));
        let Outcome::Failed(f) = o else {
            panic!("expected a failure")
        };
        assert!(matches!(f, Failure::Simulation(SimError::TooManySteps { t }) if t == 1.25));
        let t = tally(&[Outcome::Failed(f.clone())]);
        assert_eq!((t.bad_input, t.simulation, t.internal), (0, 1, 0));
        assert_eq!(
            f.message(),
            format!(
                "cannot be simulated: the simulation needed more than {} integrator steps (stopped at t = 1.25 s): the plant is too stiff for this manoeuvre; see the README's input bounds",
                crate::error::MAX_STEPS
            )
        );
        // SUMMARY.md's row says so, and the bad input beside it keeps its own words.
        let dir = std::env::temp_dir().join(format!("psc-batch-sim-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let bad = InputError::new("limits.distance", "-1", "must be > 0");
        let loaded: Vec<Loaded> = ["s.json", "b.json"]
            .iter()
            .map(|n| Loaded {
                label: n.to_string(),
                path: PathBuf::from(n),
                problem: Err(bad.clone()),
            })
            .collect();
        let mut outcomes = vec![
            Outcome::Failed(f.clone()),
            Outcome::Failed(Failure::BadInput(bad)),
        ];
        write_outputs(&dir, &loaded, &mut outcomes, false).unwrap();
        let summary = std::fs::read_to_string(dir.join("SUMMARY.md")).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let row = |file: &str| {
            summary
                .lines()
                .find(|l| l.starts_with(&format!("| {file} ")))
                .unwrap()
                .to_string()
        };
        assert!(
            row("s.json")
                .starts_with("| s.json | – | cannot be simulated: the simulation needed more than"),
            "{summary}"
        );
        assert!(!row("s.json").contains("bad input"), "{summary}");
        assert!(
            row("b.json").contains("| bad input: limits.distance = -1: must be > 0 |"),
            "{summary}"
        );
        // Neither the file system's nor psc's own errors are bad input; both keep their text.
        let io = std::io::Error::other("disk full");
        let f = Failure::of(Error::io("out/p.json", "cannot write", &io));
        assert!(matches!(&f, Failure::Internal(m) if m == "out/p.json: cannot write: disk full"));
    }
}
