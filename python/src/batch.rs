//! Many problem files: `batch` and `merge` (`psc batch`, `psc merge`) and their summary.

use crate::compute::{Progress, compute, in_pool};
use crate::convert::{paths, shard_arg};
use crate::errors::Fail;
use psc_core::internals::batch::{self as core_batch, Failure, Loaded, Outcome};
use psc_core::internals::shard::{Selection, ShardFile};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// One problem file of a batch: (file name, path, status, design count, error message, the
/// JSON path of a bad input).
type FileStatus = (
    String,
    String,
    &'static str,
    Option<usize>,
    Option<String>,
    Option<String>,
);

/// What a batch or merge did, before it becomes a dict.
struct Summary {
    out: String,
    files: Vec<FileStatus>,
    written: Vec<String>,
}

fn summarise(
    out: &std::path::Path,
    loaded: &[Loaded],
    outcomes: &[Outcome],
    written: Vec<String>,
) -> Summary {
    let files = loaded
        .iter()
        .zip(outcomes)
        .map(|(l, o)| {
            let (status, designs, error, error_path) = match o {
                Outcome::Done(r) => ("ok", Some(r.result.designs.len()), None, None),
                Outcome::Failed(Failure::BadInput(e)) => {
                    ("bad_input", None, Some(e.to_string()), Some(e.path.clone()))
                }
                Outcome::Failed(f @ Failure::Simulation(_)) => {
                    ("simulation", None, Some(f.message()), None)
                }
                Outcome::Failed(Failure::Internal(e)) => ("internal", None, Some(e.clone()), None),
            };
            (
                l.label.clone(),
                l.path.display().to_string(),
                status,
                designs,
                error,
                error_path,
            )
        })
        .collect();
    Summary {
        out: out.display().to_string(),
        files,
        written,
    }
}

fn summary_dict<'py>(py: Python<'py>, s: Summary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let count = |want: &str| s.files.iter().filter(|f| f.2 == want).count();
    d.set_item("total", s.files.len())?;
    d.set_item("ok", count("ok"))?;
    d.set_item("bad_input", count("bad_input"))?;
    d.set_item("simulation", count("simulation"))?;
    d.set_item("internal", count("internal"))?;
    d.set_item("out", &s.out)?;
    let files = PyList::empty(py);
    for (label, path, status, designs, error, error_path) in &s.files {
        let f = PyDict::new(py);
        f.set_item("file", label)?;
        f.set_item("path", path)?;
        f.set_item("status", *status)?;
        f.set_item("designs", *designs)?;
        f.set_item("error", error.as_deref())?;
        f.set_item("error_path", error_path.as_deref())?;
        files.append(f)?;
    }
    d.set_item("files", files)?;
    d.set_item("written", &s.written)?;
    Ok(d)
}

/// batch(paths, out, *, threads=None, shard=None, timings=False) -> dict
///
/// What `psc batch PATH... --out DIR` does: runs every problem file (a folder means its
/// *.json, sorted) in parallel and writes each problem's files, SUMMARY.md and MANIFEST.txt
/// into `out` — or, with shard='K/N' (or (K, N)), only the K-th of N parts of the work,
/// written to out/SHARD-K-of-N.json for `merge`.
///
/// Returns a summary: {'total', 'ok', 'bad_input', 'simulation', 'internal': counts, 'out': str,
/// 'files': [{'file', 'path', 'status' ('ok' | 'bad_input' | 'simulation' | 'internal'), 'designs' (count or
/// None), 'error' (message or None), 'error_path' (a bad input's JSON path, as
/// psc.InputError.path, or None)}], 'written': [file names]}. A bad or failing problem file
/// is reported there (the others still run), as the command line does in SUMMARY.md.
/// Raises psc.BatchError before anything runs when no problem file is found or two problems
/// would write the same file (or one is named SUMMARY or MANIFEST), and psc.InternalError when
/// the summary or manifest cannot be written. The GIL is released while psc computes.
/// `progress` and Ctrl-C as in `run`. Raises TypeError for a problem dict or JSON text.
#[pyfunction]
#[pyo3(signature = (paths, out, *, threads=None, shard=None, timings=false, progress=None))]
pub(crate) fn batch<'py>(
    py: Python<'py>,
    paths: &Bound<'py, PyAny>,
    out: PathBuf,
    threads: Option<usize>,
    shard: Option<&Bound<'py, PyAny>>,
    timings: bool,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    crate::errors::guard("batch", || {
        let inputs = self::paths(paths)?;
        let shard = shard_arg(shard)?;
        let progress = Progress::new(py, progress)?;
        let summary = compute(py, &progress, || -> Result<Summary, Fail> {
            let loaded = core_batch::load_all(&inputs).map_err(Fail::Batch)?;
            core_batch::check_collisions(&loaded).map_err(Fail::Batch)?;
            let selection = match shard {
                Some((k, n)) => Selection::Shard { k, n },
                None => Selection::All,
            };
            let mut outcomes = in_pool(threads, || core_batch::run_all(&loaded, selection, || {}))?;
            let written = match shard {
                None => core_batch::write_outputs(&out, &loaded, &mut outcomes, timings)
                    .map_err(Fail::from)?,
                Some((k, n)) => {
                    core_batch::write_shard(&out, k, n, &loaded, &outcomes).map_err(Fail::from)?;
                    vec![ShardFile::file_name(k, n)]
                }
            };
            Ok(summarise(&out, &loaded, &outcomes, written))
        })?;
        summary_dict(py, summary)
    })
}

/// merge(shard_dirs, out, *, timings=False) -> dict
///
/// What `psc merge SHARD_DIR... --out DIR` does: checks that the shards (folders or
/// SHARD-K-of-N.json files) form one complete set, recomputes the designs and writes the files
/// an unsharded batch writes (byte-identical to it). Returns the same summary as `batch`;
/// raises psc.BatchError on an incomplete or inconsistent shard set.
#[pyfunction]
#[pyo3(signature = (shard_dirs, out, *, timings=false))]
pub(crate) fn merge<'py>(
    py: Python<'py>,
    shard_dirs: &Bound<'py, PyAny>,
    out: PathBuf,
    timings: bool,
) -> PyResult<Bound<'py, PyDict>> {
    crate::errors::guard("merge", || {
        let inputs = paths(shard_dirs)?;
        let summary = compute(py, &Progress::None, || -> Result<Summary, Fail> {
            let (loaded, mut outcomes) = core_batch::merge(&inputs).map_err(Fail::Batch)?;
            let written = core_batch::write_outputs(&out, &loaded, &mut outcomes, timings)
                .map_err(Fail::from)?;
            Ok(summarise(&out, &loaded, &outcomes, written))
        })?;
        summary_dict(py, summary)
    })
}
