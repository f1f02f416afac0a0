//! One problem: `run`, `run_json` and `solve` (`psc run FILE`).

use crate::compute::{Progress, compute, in_pool};
use crate::convert::{file_of, load, source};
use crate::errors::{Fail, InternalError};
use crate::result::SolveResult;
use psc_core::internals::batch::{self as core_batch, Failure};
use psc_core::internals::run::ProblemRun;
use psc_core::internals::shard::Selection;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// Loads and runs one problem on a worker thread (`compute`: Ctrl-C and progress), and with
/// `out` writes its files there as `psc run FILE --out DIR` does (`report::write_all`).
fn run_problem(
    py: Python<'_>,
    problem: &Bound<'_, PyAny>,
    threads: Option<usize>,
    timings: bool,
    out: Option<PathBuf>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<ProblemRun> {
    let src = source(problem)?;
    let progress = Progress::new(py, progress)?;
    compute(py, &progress, || -> Result<ProblemRun, Fail> {
        let p = load(&src)?;
        let run = in_pool(threads, || core_batch::run_caught(&p, 0, Selection::All))?.map_err(
            |f| match f {
                Failure::BadInput(e) => Fail::Input(e, file_of(&src)),
                Failure::Simulation(e) => Fail::run(e.into(), file_of(&src)),
                Failure::Internal(m) => Fail::Internal(m),
            },
        )?;
        if let Some(dir) = &out {
            psc_core::internals::report::write_all(dir, &run, timings).map_err(Fail::from)?;
        }
        Ok(run)
    })
}

/// run(problem, *, threads=None, timings=False, out=None, progress=None) -> dict
///
/// Designs, simulates and checks every design of one problem: the result contract of
/// `psc run FILE` (README "Result files"), as a dict parsed from the exact JSON text the command
/// line prints (see `run_json`). For numpy arrays of the series, use `solve`.
///
/// problem: a dict (numpy scalars and 1-D arrays allowed), a JSON string or a path (str or
///     os.PathLike) of a problem file; at most 4 MiB of JSON, as a file.
/// threads: worker threads for this call (1..=256; None: one per core). Results do not depend
///     on it.
/// timings: add clarabel's wall-clock solve times (`solve_time_s`; makes runs differ).
/// out: a folder: also write every file `psc run FILE --out DIR` writes (the result JSON,
///     Markdown, CSVs, SVG figures and each `export`'s trajectory CSV).
/// progress: None (quiet), True (a tqdm bar when tqdm is installed, else a line on stderr) or
///     a callable progress(done, total) called every 50 ms while it changes (work items:
///     designs, then robustness commands); an exception it raises stops the run.
///
/// Ctrl-C stops the run within a fraction of a second (KeyboardInterrupt). An infeasible
/// design is a result (status 'infeasible' with a reason), not an exception. Raises
/// psc.InputError (a ValueError with .path, .value, .allowed, .file) on bad input and
/// psc.InternalError (a RuntimeError) on an internal failure of psc. The GIL is released
/// while psc computes.
#[pyfunction]
#[pyo3(signature = (problem, *, threads=None, timings=false, out=None, progress=None))]
pub(crate) fn run<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyAny>,
    threads: Option<usize>,
    timings: bool,
    out: Option<PathBuf>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard("run", || {
        solve(py, problem, threads, timings, out, progress)?.to_dict(py)
    })
}

/// run_json(problem, *, threads=None, timings=False, out=None, progress=None) -> str
///
/// Like `run`, but returns the result JSON text itself: byte for byte what `psc run FILE`
/// prints on stdout (pretty-printed, closing newline).
#[pyfunction]
#[pyo3(signature = (problem, *, threads=None, timings=false, out=None, progress=None))]
pub(crate) fn run_json(
    py: Python<'_>,
    problem: &Bound<'_, PyAny>,
    threads: Option<usize>,
    timings: bool,
    out: Option<PathBuf>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    crate::errors::guard("run_json", || {
        Ok(solve(py, problem, threads, timings, out, progress)?.json)
    })
}

/// solve(problem, *, threads=None, timings=False, out=None, progress=None) -> psc.Result
///
/// `run` as a result object whose series are numpy float64 arrays, time- (or sample-) first:
/// sweeps, grids, Monte Carlo samples, frontier points, coefficients and the trajectories of
/// every `export`. `.to_dict()` is `run`'s dict; `.to_dataframe(table)` the tabulated reports
/// (pandas). Same arguments and exceptions as `run`.
#[pyfunction]
#[pyo3(signature = (problem, *, threads=None, timings=false, out=None, progress=None))]
pub(crate) fn solve(
    py: Python<'_>,
    problem: &Bound<'_, PyAny>,
    threads: Option<usize>,
    timings: bool,
    out: Option<PathBuf>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<SolveResult> {
    crate::errors::guard("solve", || {
        let run = run_problem(py, problem, threads, timings, out, progress)?;
        let json = psc_core::internals::report::to_json(&run.result, timings)
            .map_err(InternalError::new_err)?;
        Ok(SolveResult {
            run: Arc::new(run),
            json,
        })
    })
}
