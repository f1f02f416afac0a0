//! `import psc`: a thin pyo3 layer over the psc library. Every number comes from the Rust
//! library (the same functions the `psc` command line calls); this file only converts
//! arguments and results and releases the GIL while psc computes.

use numpy::ndarray::{Array2, ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyReadonlyArrayDyn};
use psc_core::batch::{self as core_batch, Failure, Loaded, Outcome};
use psc_core::command::Command;
use psc_core::error::{Error as CoreError, InputError as CoreInputError};
use psc_core::problem::{RobustnessSpec, SweepSpec, ValidProblem, load_problem};
use psc_core::reference::{Parameter, Setup};
use psc_core::run::ProblemRun;
use result::SolveResult;

mod result;
use psc_core::robustness::{SweepPlan, factors as sweep_factors};
use psc_core::shard::{Selection, ShardFile};
use psc_core::sim::{SimOptions, simulate};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyCFunction, PyDict, PyList, PyString, PyTuple};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{RecvTimeoutError, channel};
use std::time::Duration;

mod identify;

create_exception!(
    psc,
    InputError,
    PyValueError,
    "Bad input: the same error the psc command line reports (exit 2). Attributes: `path` (JSON \
     path, e.g. 'plant.liquid.depth'), `value` (the offending value as JSON text, '' when \
     missing), `allowed` (what is allowed) and `file` (the problem file, or None). str(e) is the \
     library's message, `path = value: allowed`."
);
create_exception!(
    psc,
    SimulationError,
    InputError,
    "A simulation of an accepted problem that could not be completed (the command line's exit \
     2): an InputError (path '(problem)', `allowed` the message) so that code catching \
     InputError still catches it."
);
create_exception!(
    psc,
    InternalError,
    PyRuntimeError,
    "An internal failure of psc (a bug: no input may cause it; the command line's exit 1). A \
     panic inside psc is raised as this (an Exception, unlike pyo3's PanicException)."
);
create_exception!(
    psc,
    BatchError,
    PyValueError,
    "A batch or merge refused before anything ran (the command line's exit 2): no problem \
     files, two problems writing the same output file, a reserved name, a bad shard set."
);

/// Most worker threads `threads=` may ask for (as `psc batch --threads`).
const MAX_THREADS: usize = psc_core::cli::MAX_THREADS;
/// Most factors one `sweep` may evaluate.
const MAX_SWEEP_FACTORS: usize = 10_001;

/// A failure on the Rust side, turned into a Python exception once the GIL is held again.
enum Fail {
    Input(CoreInputError, Option<String>),
    /// A simulation that failed: its message and the problem file.
    Simulation(String, Option<String>),
    Internal(String),
    Value(String),
    Batch(String),
}

impl From<Fail> for PyErr {
    fn from(f: Fail) -> PyErr {
        match f {
            Fail::Input(e, file) => with_fields(InputError::new_err(e.to_string()), &e, file),
            Fail::Simulation(m, file) => {
                let e = CoreInputError::new("(problem)", "", m.clone());
                with_fields(SimulationError::new_err(m), &e, file)
            }
            Fail::Internal(m) => InternalError::new_err(m),
            Fail::Value(m) => PyValueError::new_err(m),
            Fail::Batch(m) => BatchError::new_err(m),
        }
    }
}

impl Fail {
    /// A run's error as its exception: psc.InputError, psc.SimulationError or
    /// psc.InternalError (the file system's errors too: a run writes no file).
    fn run(e: CoreError, file: Option<String>) -> Fail {
        match e {
            CoreError::Input(e) => Fail::Input(e, file),
            e @ CoreError::Simulation(_) => Fail::Simulation(e.to_string(), file),
            e => Fail::Internal(e.to_string()),
        }
    }
}

impl From<CoreError> for Fail {
    fn from(e: CoreError) -> Fail {
        Fail::run(e, None)
    }
}

/// `err` with InputError's attributes: path, value, allowed and file.
fn with_fields(err: PyErr, e: &CoreInputError, file: Option<String>) -> PyErr {
    Python::attach(|py| {
        let v = err.value(py);
        let set = || -> PyResult<()> {
            v.setattr("path", &e.path)?;
            v.setattr("value", &e.value)?;
            v.setattr("allowed", &e.allowed)?;
            v.setattr("file", file)?;
            Ok(())
        };
        match set() {
            Ok(()) => err,
            Err(e) => e,
        }
    })
}

/// Where a problem comes from.
enum Source {
    Text(String),
    File(PathBuf),
}

/// `json.dumps(obj)`, with numpy scalars and arrays written as the numbers and lists they
/// hold (`.tolist()`: np.int64(5) → 5, np.array([-0.3, 0.3]) → [-0.3, 0.3]).
fn dumps(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    let py = obj.py();
    let default = PyCFunction::new_closure(
        py,
        None,
        None,
        |args: &Bound<'_, PyTuple>, _kw: Option<&Bound<'_, PyDict>>| -> PyResult<Py<PyAny>> {
            let o = args.get_item(0)?;
            let numpy = o
                .get_type()
                .getattr("__module__")
                .and_then(|m| m.extract::<String>())
                .is_ok_and(|m| m == "numpy" || m.starts_with("numpy."));
            if numpy && o.hasattr("tolist")? {
                return Ok(o.call_method0("tolist")?.unbind());
            }
            Err(PyTypeError::new_err(format!(
                "Object of type {} is not JSON serializable",
                o.get_type().name()?
            )))
        },
    )?;
    let kw = PyDict::new(py);
    kw.set_item("default", default)?;
    py.import("json")?
        .call_method("dumps", (obj,), Some(&kw))?
        .extract()
}

/// A dict (or any mapping: serialised by `json.dumps`, numpy values as numbers), a JSON string (first non-blank
/// character `{`), or a path (str or os.PathLike).
fn source(obj: &Bound<'_, PyAny>) -> PyResult<Source> {
    let py = obj.py();
    if let Ok(s) = obj.cast::<PyString>() {
        let s: String = s.extract()?;
        return Ok(if s.trim_start().starts_with('{') {
            Source::Text(s)
        } else {
            Source::File(PathBuf::from(s))
        });
    }
    if obj.is_instance(&py.import("collections.abc")?.getattr("Mapping")?)? {
        return Ok(Source::Text(dumps(obj)?));
    }
    match py.import("os")?.call_method1("fspath", (obj,)) {
        Ok(p) => Ok(Source::File(p.extract::<PathBuf>()?)),
        Err(_) => Err(PyTypeError::new_err(
            "problem must be a dict, a JSON string or a path (str or os.PathLike)",
        )),
    }
}

/// Parses and validates a problem (a file the way `psc run FILE` reads it).
fn load(src: &Source) -> Result<ValidProblem, Fail> {
    match src {
        Source::Text(t) => load_problem(t).map_err(|e| Fail::Input(e, None)),
        Source::File(p) => {
            core_batch::load_file(p).map_err(|e| Fail::Input(e, Some(p.display().to_string())))
        }
    }
}

fn file_of(src: &Source) -> Option<String> {
    match src {
        Source::File(p) => Some(p.display().to_string()),
        Source::Text(_) => None,
    }
}

/// Runs `f` on a pool of `threads` workers (rayon), or on the global pool (one per core).
fn in_pool<R: Send>(threads: Option<usize>, f: impl FnOnce() -> R + Send) -> Result<R, Fail> {
    match threads {
        None => Ok(f()),
        Some(n) if (1..=MAX_THREADS).contains(&n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| Fail::Internal(format!("cannot start threads: {e}"))),
        Some(n) => Err(Fail::Value(format!(
            "threads = {n}: must be 1..={MAX_THREADS} (or None: one per core)"
        ))),
    }
}

/// The message of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let text = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into());
    format!("internal error (a bug in psc, please report it): {text}")
}

/// How often the calling thread wakes to check for Ctrl-C and report progress.
const POLL: Duration = Duration::from_millis(50);

/// What to do with the library's progress counters while a call runs.
enum Progress<'py> {
    None,
    /// progress(done, total), called on the calling thread with the GIL held.
    Callback(Bound<'py, PyAny>),
    /// A tqdm bar (tqdm.auto) when tqdm is installed, else a line on sys.stderr.
    Bar(Option<Bound<'py, PyAny>>),
}

impl<'py> Progress<'py> {
    fn new(py: Python<'py>, arg: Option<&Bound<'py, PyAny>>) -> PyResult<Progress<'py>> {
        let Some(arg) = arg else {
            return Ok(Progress::None);
        };
        if arg.is_none() || (arg.is_instance_of::<pyo3::types::PyBool>() && !arg.is_truthy()?) {
            return Ok(Progress::None);
        }
        if arg.is_instance_of::<pyo3::types::PyBool>() {
            let bar = py
                .import("tqdm.auto")
                .and_then(|m| {
                    let kw = PyDict::new(py);
                    kw.set_item("desc", "psc")?;
                    kw.set_item("unit", "item")?;
                    m.getattr("tqdm")?.call((), Some(&kw))
                })
                .ok();
            return Ok(Progress::Bar(bar));
        }
        if !arg.is_callable() {
            return Err(PyTypeError::new_err(
                "progress must be None, True/False or a callable progress(done, total)",
            ));
        }
        Ok(Progress::Callback(arg.clone()))
    }

    fn report(&self, py: Python<'py>, (done, total): (usize, usize)) -> PyResult<()> {
        match self {
            Progress::None => Ok(()),
            Progress::Callback(f) => f.call1((done, total)).map(|_| ()),
            Progress::Bar(Some(bar)) => {
                bar.setattr("total", total)?;
                bar.setattr("n", done)?;
                bar.call_method0("refresh").map(|_| ())
            }
            Progress::Bar(None) => {
                let line = format!("\rpsc: {done}/{total}");
                py.import("sys")?
                    .getattr("stderr")?
                    .call_method1("write", (line,))
                    .map(|_| ())
            }
        }
    }

    fn close(&self, py: Python<'py>) {
        match self {
            Progress::Bar(Some(bar)) => {
                let _ = bar.call_method0("close");
            }
            Progress::Bar(None) => {
                let _ = py
                    .import("sys")
                    .and_then(|s| s.getattr("stderr"))
                    .and_then(|e| e.call_method1("write", ("\n",)));
            }
            _ => {}
        }
    }
}

/// Runs `work` on a worker thread while the calling thread, with the GIL released between
/// checks, watches for Ctrl-C (`Python::check_signals`) and reports progress every 50 ms. On
/// an interrupt (or an exception from the progress callback) it sets the library's cancel
/// flag (`psc_core::interrupt`), which the integrator and clarabel poll, waits for the worker
/// to stop and raises the exception (KeyboardInterrupt). A panic inside psc is raised as
/// psc.InternalError. The cancel flag is process-wide: Ctrl-C stops every psc call running.
fn compute<'py, R: Send>(
    py: Python<'py>,
    progress: &Progress<'py>,
    work: impl FnOnce() -> Result<R, Fail> + Send,
) -> PyResult<R> {
    psc_core::interrupt::reset();
    let (tx, rx) = channel();
    // A Receiver is Send but not Sync: the closures that wait on it without the GIL borrow it.
    let rx = std::sync::Mutex::new(rx);
    let wait = |timeout: Option<Duration>| {
        let rx = rx.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        match timeout {
            Some(t) => rx.recv_timeout(t),
            None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
        }
    };
    let outcome = std::thread::scope(|scope| {
        scope.spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            let _ = tx.send(r);
        });
        let mut shown = (usize::MAX, usize::MAX);
        loop {
            match py.detach(|| wait(Some(POLL))) {
                Ok(r) => {
                    let now = psc_core::interrupt::progress();
                    if now != shown && r.is_ok() {
                        let _ = progress.report(py, now);
                    }
                    return Ok(r);
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(InternalError::new_err("the worker thread of psc vanished"));
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
            let now = psc_core::interrupt::progress();
            let reported = if now != shown {
                shown = now;
                progress.report(py, now)
            } else {
                Ok(())
            };
            if let Err(e) = py.check_signals().and(reported) {
                psc_core::interrupt::request();
                let _ = py.detach(|| wait(None));
                return Err(e);
            }
        }
    });
    progress.close(py);
    psc_core::interrupt::reset();
    match outcome? {
        Ok(r) => r.map_err(PyErr::from),
        Err(payload) => Err(InternalError::new_err(panic_message(payload.as_ref()))),
    }
}

fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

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
            psc_core::report::write_all(dir, &run, timings).map_err(Fail::from)?;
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
fn run<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyAny>,
    threads: Option<usize>,
    timings: bool,
    out: Option<PathBuf>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    solve(py, problem, threads, timings, out, progress)?.to_dict(py)
}

/// run_json(problem, *, threads=None, timings=False, out=None, progress=None) -> str
///
/// Like `run`, but returns the result JSON text itself: byte for byte what `psc run FILE`
/// prints on stdout (pretty-printed, closing newline).
#[pyfunction]
#[pyo3(signature = (problem, *, threads=None, timings=false, out=None, progress=None))]
fn run_json(
    py: Python<'_>,
    problem: &Bound<'_, PyAny>,
    threads: Option<usize>,
    timings: bool,
    out: Option<PathBuf>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    Ok(solve(py, problem, threads, timings, out, progress)?.json)
}

/// solve(problem, *, threads=None, timings=False, out=None, progress=None) -> psc.Result
///
/// `run` as a result object whose series are numpy float64 arrays, time- (or sample-) first:
/// sweeps, grids, Monte Carlo samples, frontier points, coefficients and the trajectories of
/// every `export`. `.to_dict()` is `run`'s dict; `.to_dataframe(table)` the tabulated reports
/// (pandas). Same arguments and exceptions as `run`.
#[pyfunction]
#[pyo3(signature = (problem, *, threads=None, timings=false, out=None, progress=None))]
fn solve(
    py: Python<'_>,
    problem: &Bound<'_, PyAny>,
    threads: Option<usize>,
    timings: bool,
    out: Option<PathBuf>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<SolveResult> {
    let run = run_problem(py, problem, threads, timings, out, progress)?;
    let json = psc_core::report::to_json(&run.result, timings).map_err(InternalError::new_err)?;
    Ok(SolveResult {
        run: Arc::new(run),
        json,
    })
}

/// One path or a sequence of paths (a problem dict or JSON text is refused: use `run`).
fn paths(obj: &Bound<'_, PyAny>) -> PyResult<Vec<PathBuf>> {
    let py = obj.py();
    let text = obj
        .extract::<String>()
        .is_ok_and(|s| s.trim_start().starts_with('{'));
    if text || obj.is_instance(&py.import("collections.abc")?.getattr("Mapping")?)? {
        return Err(PyTypeError::new_err(
            "batch and merge take problem files or folders (a path or a list of paths), not a \
             problem: run one problem dict or JSON text with psc.run(problem, out=DIR), or \
             write it to a .json file first",
        ));
    }
    let fspath = py.import("os")?.getattr("fspath")?;
    if let Ok(p) = fspath.call1((obj,)) {
        return Ok(vec![p.extract()?]);
    }
    obj.try_iter()?
        .map(|item| fspath.call1((item?,))?.extract())
        .collect()
}

/// (K, N) from "K/N" or a pair, 1 ≤ K ≤ N ≤ 1000000 (as `psc batch --shard K/N`).
fn shard_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(usize, usize)>> {
    let Some(obj) = obj else { return Ok(None) };
    let pair = if let Ok(s) = obj.extract::<String>() {
        s.split_once('/')
            .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)))
    } else {
        obj.extract::<(usize, usize)>().ok()
    };
    match pair {
        Some((k, n)) if k >= 1 && k <= n && n <= 1_000_000 => Ok(Some((k, n))),
        _ => Err(PyValueError::new_err(
            "shard must be 'K/N' or (K, N) with whole numbers 1 ≤ K ≤ N ≤ 1000000",
        )),
    }
}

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
fn batch<'py>(
    py: Python<'py>,
    paths: &Bound<'py, PyAny>,
    out: PathBuf,
    threads: Option<usize>,
    shard: Option<&Bound<'py, PyAny>>,
    timings: bool,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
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
}

/// merge(shard_dirs, out, *, timings=False) -> dict
///
/// What `psc merge SHARD_DIR... --out DIR` does: checks that the shards (folders or
/// SHARD-K-of-N.json files) form one complete set, recomputes the designs and writes the files
/// an unsharded batch writes (byte-identical to it). Returns the same summary as `batch`;
/// raises psc.BatchError on an incomplete or inconsistent shard set.
#[pyfunction]
#[pyo3(signature = (shard_dirs, out, *, timings=false))]
fn merge<'py>(
    py: Python<'py>,
    shard_dirs: &Bound<'py, PyAny>,
    out: PathBuf,
    timings: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let inputs = paths(shard_dirs)?;
    let summary = compute(py, &Progress::None, || -> Result<Summary, Fail> {
        let (loaded, mut outcomes) = core_batch::merge(&inputs).map_err(Fail::Batch)?;
        let written =
            core_batch::write_outputs(&out, &loaded, &mut outcomes, timings).map_err(Fail::from)?;
        Ok(summarise(&out, &loaded, &outcomes, written))
    })?;
    summary_dict(py, summary)
}

/// One design of a problem, usable as a function of time: the whole rest-to-rest manoeuvre
/// (acceleration stage, cruise, deceleration stage) on [0, manoeuvre_time], at rest outside.
/// Made by psc.design().
#[pyclass(frozen, module = "psc")]
struct Design {
    setup: Arc<Setup>,
    label: String,
    command: Option<Command>,
    /// The design's entry of the result contract (JSON text).
    result: String,
}

/// The samples (t, state) of a simulation to T and, where it went on, of its rest to t_end,
/// each with its end state appended where the grid missed the end (so T, and t_end, are
/// always the last time of their part).
fn with_ends(
    own: psc_core::sim::Trajectory,
    duration: f64,
    rest: Option<psc_core::sim::Trajectory>,
    t_end: f64,
) -> Vec<(f64, Vec<f64>)> {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    let mut out = Vec::new();
    for (tr, end) in std::iter::once((own, duration)).chain(rest.map(|r| (r, t_end))) {
        let final_state = tr.final_state;
        for (t, x) in tr.times.into_iter().zip(tr.states) {
            if !out.last().is_some_and(|l: &(f64, Vec<f64>)| close(l.0, t)) {
                out.push((t, x));
            }
        }
        match out.last_mut() {
            Some(last) if close(last.0, end) => *last = (end, final_state),
            _ => out.push((end, final_state)),
        }
    }
    out
}

/// Removes every `solve_time_s` (wall-clock: it would make results differ).
fn strip_timings(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(o) => {
            o.remove("solve_time_s");
            o.values_mut().for_each(strip_timings);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_timings),
        _ => {}
    }
}

/// float64 array of any shape (a scalar is a 0-d array).
fn times<'py>(t: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let py = t.py();
    if t.is_none() {
        return Err(PyTypeError::new_err(
            "times must be numbers (a float or an array of floats, s), not None",
        ));
    }
    let kw = PyDict::new(py);
    kw.set_item("dtype", "float64")?;
    py.import("numpy")?
        .call_method("asarray", (t,), Some(&kw))?
        .extract::<PyReadonlyArrayDyn<'py, f64>>()
        .map_err(PyErr::from)
}

impl Design {
    fn command(&self) -> PyResult<&Command> {
        self.command.as_ref().ok_or_else(|| {
            PyValueError::new_err(format!(
                "design {:?} has no command (its status is {}): see .result['reason']",
                self.label,
                self.status_text()
            ))
        })
    }

    fn status_text(&self) -> String {
        serde_json::from_str::<serde_json::Value>(&self.result)
            .ok()
            .and_then(|v| v.get("status").and_then(|s| s.as_str()).map(String::from))
            .unwrap_or_default()
    }

    /// Applies `f` to the flattened times; the output has the input's shape.
    fn map_times<'py>(
        &self,
        t: &Bound<'py, PyAny>,
        f: impl Fn(&Command, &[f64]) -> Vec<f64> + Send + Sync,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let py = t.py();
        let cmd = self.command()?;
        let arr = times(t)?;
        let view = arr.as_array();
        let shape = view.shape().to_vec();
        let flat: Vec<f64> = view.iter().copied().collect();
        let mut values = compute(py, &Progress::None, || Ok(f(cmd, &flat)))?;
        // NaN in, NaN out (the command itself is defined on every real t).
        for (v, t) in values.iter_mut().zip(&flat) {
            if t.is_nan() {
                *v = f64::NAN;
            }
        }
        let out = ArrayD::from_shape_vec(IxDyn(&shape), values)
            .map_err(|e| InternalError::new_err(e.to_string()))?;
        Ok(out.into_pyarray(py))
    }
}

fn parameter(name: &str) -> PyResult<Parameter> {
    match name {
        "depth" => Ok(Parameter::Depth),
        "cable_length" => Ok(Parameter::CableLength),
        "frequency" => Ok(Parameter::Frequency),
        _ => Err(PyValueError::new_err(format!(
            "parameter = {name:?}: must be 'depth', 'cable_length' or 'frequency'"
        ))),
    }
}

/// Vib% of TORB of `cmd` at each factor: one sweep plan over evenly spaced factors (as a
/// problem's robustness block), otherwise one plan per factor.
fn sweep_values(
    setup: &Setup,
    cmd: &Command,
    param: Parameter,
    fs: &[f64],
) -> Result<Vec<f64>, Fail> {
    let plan_spec = |range: [f64; 2], points: usize| {
        let s = Some(SweepSpec { range, points });
        let none = || None;
        RobustnessSpec {
            depth: if param == Parameter::Depth {
                s.clone()
            } else {
                none()
            },
            cable_length: if param == Parameter::CableLength {
                s.clone()
            } else {
                none()
            },
            frequency: if param == Parameter::Frequency {
                s
            } else {
                none()
            },
            grid: None,
            tolerance_pct: psc_core::run::DEFAULT_CHECK_VIB_PCT,
            monte_carlo: None,
        }
    };
    let points = |range: [f64; 2], points: usize| -> Result<Vec<[f64; 2]>, Fail> {
        let plan = SweepPlan::new(setup, &plan_spec(range, points)).map_err(Fail::from)?;
        let out = plan
            .evaluate(cmd)
            .map_err(|e| Fail::from(CoreError::from(e)))?;
        let s = match param {
            Parameter::Depth => out.depth,
            Parameter::CableLength => out.cable_length,
            Parameter::Frequency => out.frequency,
        };
        Ok(s.map(|s| s.points).unwrap_or_default())
    };
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs());
    let n = fs.len();
    let even = n >= 2
        && sweep_factors([fs[0], fs[n - 1]], n)
            .iter()
            .zip(fs)
            .all(|(a, b)| near(*a, *b));
    let found: Vec<[f64; 2]> = if even {
        points([fs[0], fs[n - 1]], n)?
    } else {
        let mut all = Vec::with_capacity(n);
        for &f in fs {
            all.extend(points([f, f], 2)?.into_iter().take(1));
        }
        all
    };
    // Points where TORB leaves no residual (0/0) are omitted by the library: NaN there.
    Ok(fs
        .iter()
        .map(|&f| {
            found
                .iter()
                .find(|p| near(p[0], f))
                .map_or(f64::NAN, |p| p[1])
        })
        .collect())
}

#[pymethods]
impl Design {
    /// The design's label in the problem.
    #[getter]
    fn label(&self) -> &str {
        &self.label
    }

    /// 'ok', 'infeasible' or 'check_failed'.
    #[getter]
    fn status(&self) -> String {
        self.status_text()
    }

    /// True when the design has a command (status 'ok' or 'check_failed').
    #[getter]
    fn feasible(&self) -> bool {
        self.command.is_some()
    }

    /// Manoeuvre time T = 2 τ + t_c = τ + d/v_f (s), or None without a command.
    #[getter]
    fn manoeuvre_time(&self) -> Option<f64> {
        self.command.as_ref().map(Command::duration)
    }

    /// The design's entry of the result contract (a dict, as in run(problem)['designs'],
    /// without robustness, which run computes for the whole problem).
    #[getter]
    fn result<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_loads(py, &self.result)
    }

    /// acceleration(t) -> ndarray: jib acceleration ü(t) (m/s²) at the times t (s, any shape;
    /// float64 out, same shape). Zero outside [0, T].
    fn acceleration<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.map_times(t, |c, ts| ts.iter().map(|&x| c.acceleration(x)).collect())
    }

    /// velocity(t) -> ndarray: jib velocity u̇(t) (m/s), exact integration of ü.
    fn velocity<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.map_times(t, |c, ts| c.velocity_at(ts))
    }

    /// position(t) -> ndarray: jib position u(t) − u(0) (m), exact integration of u̇; the
    /// distance d at and after T.
    fn position<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.map_times(t, |c, ts| c.position_at(ts))
    }

    /// simulate(dt=None, nonlinear=True, t_end=None) -> dict
    ///
    /// Simulates the manoeuvre from rest on the problem's simulation plant (the nonlinear
    /// Eq. 18 for tanks, or the linear Eq. 19 with nonlinear=False) with outputs every dt
    /// seconds (None: the problem's simulation.dt, 0.01 s by default), always with a last
    /// output exactly at T; with t_end > T it goes on at rest (ü = 0) to t_end (outputs on the
    /// same grid, the last exactly at t_end) to show the residual vibration. Returns numpy
    /// float64 arrays, time first: 't' (len), 'theta' (the first coordinate, rad, len), 'q'
    /// (the other coordinates, len × n: sloshing modes in m), 'q_sum' (Σ q_i, m, len) and 'x'
    /// (the whole state [θ, q, θ̇, q̇], len × 2N).
    #[pyo3(signature = (dt=None, nonlinear=true, t_end=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        dt: Option<f64>,
        nonlinear: bool,
        t_end: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let cmd = self.command()?;
        let mut opts: SimOptions = self.setup.opts;
        if let Some(dt) = dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "dt = {dt}: must be a positive number of seconds"
                )));
            }
            opts.dt = dt;
        }
        let duration = cmd.duration();
        let t_end = t_end.unwrap_or(duration);
        if !(t_end.is_finite() && t_end >= duration) {
            return Err(PyValueError::new_err(format!(
                "t_end = {t_end}: must be a number of seconds ≥ T = {duration} s (the manoeuvre time)"
            )));
        }
        let setup = &self.setup;
        let samples = compute(py, &Progress::None, || {
            let (plant, ss) = (&setup.sim_plant, &setup.sim_ss);
            let sim_err = |e: psc_core::sim::SimError| Fail::from(CoreError::from(e));
            let own = if t_end > duration {
                let c = psc_core::sim::simulate_continued(plant, ss, cmd, t_end, nonlinear, opts)
                    .map_err(sim_err)?;
                let rest = c.rest.map_err(sim_err)?;
                (c.manoeuvre, Some(rest))
            } else {
                (
                    simulate(plant, ss, cmd, nonlinear, opts).map_err(sim_err)?,
                    None,
                )
            };
            Ok(with_ends(own.0, duration, own.1, t_end))
        })?;
        let len = samples.len();
        let dim = samples
            .first()
            .map_or(2 * setup.sim_plant.coordinates(), |s| s.1.len());
        let n = dim / 2;
        let x = Array2::from_shape_fn((len, dim), |(j, i)| samples[j].1[i]);
        let q = Array2::from_shape_fn((len, n.saturating_sub(1)), |(j, i)| samples[j].1[i + 1]);
        let q_sum: Vec<f64> = samples.iter().map(|s| s.1[1..n].iter().sum()).collect();
        let theta: Vec<f64> = samples.iter().map(|s| s.1[0]).collect();
        let t: Vec<f64> = samples.iter().map(|s| s.0).collect();
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, t))?;
        d.set_item("theta", PyArray1::from_vec(py, theta))?;
        d.set_item("q", PyArray2::from_owned_array(py, q))?;
        d.set_item("q_sum", PyArray1::from_vec(py, q_sum))?;
        d.set_item("x", PyArray2::from_owned_array(py, x))?;
        Ok(d)
    }

    /// sweep(parameter, factors) -> ndarray
    ///
    /// Vib% of TORB (Eq. 25, relative to TORB on the same perturbed plant, as the problem's
    /// robustness sweeps) with `parameter` ('depth' or 'cable_length' of a tank, 'frequency')
    /// scaled by (1 + factor) for each factor: relative factors in (−0.95, 3], as a problem
    /// file's sweep range, a depth below the container's height (psc.InputError naming
    /// `factors[i]` otherwise). NaN where TORB itself leaves no residual. Evenly spaced factors are one sweep exactly as a robustness block computes it.
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        parameter: &str,
        factors: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let param = self::parameter(parameter)?;
        let fs: Vec<f64> = times(factors)?.as_array().iter().copied().collect();
        if fs.is_empty() || fs.len() > MAX_SWEEP_FACTORS {
            return Err(PyValueError::new_err(format!(
                "factors: {} given, must be 1..={MAX_SWEEP_FACTORS}",
                fs.len()
            )));
        }
        let setup = &self.setup;
        // A problem file's sweep bounds, and positive stiffness of every perturbed plant.
        psc_core::problem::validate_factors(&setup.problem, parameter, &fs)
            .map_err(|e| Fail::Input(e, None))?;
        let cmd = self.command()?;
        let v = compute(py, &Progress::None, || {
            psc_core::bounds::check_factor_plants(&setup.sim_plant, param, &fs)
                .map_err(|e| Fail::Input(e, None))?;
            sweep_values(setup, cmd, param, &fs)
        })?;
        Ok(PyArray1::from_vec(py, v))
    }

    fn __repr__(&self) -> String {
        match &self.command {
            Some(c) => format!(
                "<psc.Design {:?} status={} T={:.4} s>",
                self.label,
                self.status_text(),
                c.duration()
            ),
            None => format!(
                "<psc.Design {:?} status={}>",
                self.label,
                self.status_text()
            ),
        }
    }
}

/// A design's entry taken from a run() result (`design(..., result=)`), with what shows
/// which problem it belongs to.
struct Given {
    /// The entry as JSON text.
    text: String,
    /// Where it is in the result (`result.designs[i]`).
    at: String,
    name: Option<String>,
    frequencies: Option<Vec<f64>>,
    tau: Option<f64>,
}

impl Given {
    /// The entry labelled `label` of `result` (a run() dict); its τ, cruise time and
    /// coefficients must be finite numbers (τ > 0, cruise time ≥ 0).
    fn of(result: &Bound<'_, PyAny>, label: &str) -> PyResult<Given> {
        let py = result.py();
        let bad = |path: String, value: String, allowed: &str| {
            PyErr::from(Fail::Input(CoreInputError::new(path, value, allowed), None))
        };
        let designs = result.get_item("designs")?;
        for (i, d) in designs.try_iter()?.enumerate() {
            let d = d?;
            if d.get_item("label")?.extract::<String>()? != label {
                continue;
            }
            let at = format!("result.designs[{i}]");
            let number = |k: &str, ok: fn(f64) -> bool, allowed: &str| -> PyResult<Option<f64>> {
                let Some(v) = field(&d, k)? else {
                    return Ok(None);
                };
                match v.extract::<f64>() {
                    Ok(x) if ok(x) => Ok(Some(x)),
                    _ => Err(bad(format!("{at}.{k}"), v.repr()?.to_string(), allowed)),
                }
            };
            let tau = number(
                "tau",
                |x| x.is_finite() && x > 0.0,
                "τ must be a finite number of seconds > 0",
            )?;
            number(
                "cruise_time",
                |x| x.is_finite() && x >= 0.0,
                "the cruise time must be a finite number of seconds ≥ 0",
            )?;
            if let Some(c) = field(&d, "basis_coefficients")? {
                let ok = c
                    .extract::<Vec<f64>>()
                    .is_ok_and(|v| v.iter().all(|x| x.is_finite()));
                if !ok {
                    return Err(bad(
                        format!("{at}.basis_coefficients"),
                        c.repr()?.to_string(),
                        "must be a list of finite numbers",
                    ));
                }
            }
            let name = field(result, "name")?.and_then(|n| n.extract::<String>().ok());
            let frequencies = match field(result, "plant")? {
                Some(pl) => field(&pl, "natural_frequencies")?.and_then(|f| f.extract().ok()),
                None => None,
            };
            let text = py.import("json")?.call_method1("dumps", (d,))?.extract()?;
            return Ok(Given {
                text,
                at,
                name,
                frequencies,
                tau,
            });
        }
        Err(PyValueError::new_err(format!(
            "result has no design labelled {label:?}"
        )))
    }

    /// The entry must come from a run of this problem: its name, the design plant's natural
    /// frequencies, and a τ that this design can have (its fixed τ, or within the τ search's
    /// range v_f/a_max … d/v_f, `design::tau_upper`).
    fn check(
        &self,
        setup: &Setup,
        spec: &psc_core::problem::DesignSpec,
    ) -> Result<(), CoreInputError> {
        use psc_core::problem::TauSpec;
        let p = &setup.problem;
        let elsewhere = "result= must be what run(problem) returned for this problem";
        if self.name.as_deref() != Some(p.name.as_str()) {
            return Err(CoreInputError::new(
                "result.name",
                format!("{:?}", self.name.clone().unwrap_or_default()),
                format!("is not this problem's name {:?}: {elsewhere}", p.name),
            ));
        }
        let own = setup.plant.vib_frequencies();
        let same = self.frequencies.as_ref().is_some_and(|f| {
            f.len() == own.len()
                && f.iter()
                    .zip(&own)
                    .all(|(a, b)| (a - b).abs() <= 1e-9 * b.abs())
        });
        if !same {
            return Err(CoreInputError::new(
                "result.plant.natural_frequencies",
                format!("{:?}", self.frequencies.clone().unwrap_or_default()),
                format!("differ from this problem's plant ({own:?}): {elsewhere}"),
            ));
        }
        let Some(tau) = self.tau else { return Ok(()) };
        let l = &p.limits;
        let (lo, hi) = match spec.tau {
            TauSpec::Seconds(t) => (t, t),
            TauSpec::Keyword(_) => (
                l.max_velocity / l.max_acceleration,
                psc_core::design::tau_upper(l),
            ),
        };
        if tau < lo * (1.0 - 1e-9) || tau > hi * (1.0 + 1e-9) {
            return Err(CoreInputError::new(
                format!("{}.tau", self.at),
                format!("{tau}"),
                format!("is outside the τ this design can have ([{lo}, {hi}] s): {elsewhere}"),
            ));
        }
        Ok(())
    }
}

/// `d[k]`, or None where `d` has no `k`.
fn field<'py>(d: &Bound<'py, PyAny>, k: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(if d.contains(k)? {
        Some(d.get_item(k)?)
    } else {
        None
    })
}

/// design(problem, label, *, result=None) -> Design
///
/// One design of a problem as a psc.Design: acceleration(t), velocity(t), position(t),
/// simulate() and sweep(). Without `result` the design is computed (that design alone, as
/// run computes it); with `result` (the dict run(problem) returned) its coefficients, τ and
/// cruise time are taken from there, after checking that it belongs to this problem (its
/// name, the plant's natural frequencies, a τ this design can have) and holds finite numbers
/// (τ > 0): psc.InputError naming the field (`result.designs[i].tau`) otherwise. An
/// infeasible design is returned (feasible False, .result['reason']); evaluating it raises
/// ValueError. Raises psc.InputError on bad input, including a label the problem does not
/// have.
#[pyfunction]
#[pyo3(signature = (problem, label, *, result=None))]
fn design(
    py: Python<'_>,
    problem: &Bound<'_, PyAny>,
    label: &str,
    result: Option<&Bound<'_, PyAny>>,
) -> PyResult<Design> {
    let src = source(problem)?;
    let given = match result {
        Some(r) => Some(Given::of(r, label)?),
        None => None,
    };
    let file = file_of(&src);
    let (setup, text, command) = compute(
        py,
        &Progress::None,
        || -> Result<(Setup, String, Option<Command>), Fail> {
            let p = load(&src)?;
            let Some(spec) = p.designs.iter().find(|d| d.label == label).cloned() else {
                let labels: Vec<String> =
                    p.designs.iter().map(|d| format!("{:?}", d.label)).collect();
                return Err(Fail::Input(
                    CoreInputError::new(
                        "designs[].label",
                        format!("{label:?}"),
                        format!(
                            "is not a design of this problem (its labels: {})",
                            labels.join(", ")
                        ),
                    ),
                    file.clone(),
                ));
            };
            let setup = psc_core::run::prepare(&p).map_err(|e| Fail::run(e, file.clone()))?;
            let (text, command) = match given {
                Some(g) => {
                    g.check(&setup, &spec).map_err(|e| Fail::Input(e, None))?;
                    // The one way back from a result handed in: its design entry's command.
                    let v: serde_json::Value =
                        serde_json::from_str(&g.text).map_err(|e| Fail::Internal(e.to_string()))?;
                    let command = psc_core::model::command_from_json(&v);
                    (g.text, command)
                }
                None => {
                    let d = psc_core::run::design(&setup, &spec)
                        .map_err(|e| Fail::run(e, file.clone()))?;
                    let mut v = serde_json::to_value(d.result())
                        .map_err(|e| Fail::Internal(e.to_string()))?;
                    strip_timings(&mut v);
                    (v.to_string(), d.command().cloned())
                }
            };
            Ok((setup, text, command))
        },
    )?;
    Ok(Design {
        setup: Arc::new(setup),
        label: label.to_string(),
        command,
        result: text,
    })
}

/// sweep(problem, label, parameter, factors) -> ndarray
///
/// design(problem, label).sweep(parameter, factors): Vib% of TORB of one design with a
/// parameter perturbed by each relative factor.
#[pyfunction]
fn sweep<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyAny>,
    label: &str,
    parameter: &str,
    factors: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    design(py, problem, label, None)?.sweep(py, parameter, factors)
}

/// psc — polynomial shaped commands for a suspended liquid container (or any multi-mode linear
/// plant), from Python: a thin layer over the Rust library, the same numbers as the `psc`
/// command line. run/run_json (one problem, the result contract of `psc run`), batch/merge
/// (`psc batch`, `psc merge`), design (a design as functions of time, simulate, sweep).
/// Errors: InputError (ValueError; SimulationError is one), BatchError (ValueError),
/// InternalError (RuntimeError).
#[pymodule]
fn psc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("BatchError", py.get_type::<BatchError>())?;
    m.add_class::<Design>()?;
    m.add_class::<result::SolveResult>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(run_json, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    Ok(())
}
