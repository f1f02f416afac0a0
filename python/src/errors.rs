//! The binding's errors: psc's four exception types, the Rust-side failure that becomes one
//! of them, and the one guard every entry point runs its body in, so that a panic inside psc
//! surfaces as psc.InternalError (an Exception), never as pyo3's PanicException.

use psc_core::internals::error::{Error as CoreError, InputError as CoreInputError};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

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

/// A failure on the Rust side, turned into a Python exception once the GIL is held again.
pub(crate) enum Fail {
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
    pub(crate) fn run(e: CoreError, file: Option<String>) -> Fail {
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

/// The message of a panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let text = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into());
    format!("internal error (a bug in psc, please report it): {text}")
}

/// The environment variable of the binding's panic test hook: set to an entry point's Python
/// name (`run`, `Design.position`, `Result.sweeps`, …), that entry point panics inside its
/// guard; set to `worker`, the worker thread of every computing call panics. Only
/// python/tests/test_panics.py sets it, to check that no panic escapes as PanicException.
const TEST_PANIC_VAR: &str = "PSC_TEST_PANIC";

/// The test hook: panics when [`TEST_PANIC_VAR`] names `at`.
pub(crate) fn test_panic_hook(at: &str) {
    if std::env::var_os(TEST_PANIC_VAR).is_some_and(|v| v == at) {
        panic!("test hook {TEST_PANIC_VAR}={at}: a deliberate panic in {at}");
    }
}

/// Runs the body of the entry point `name` (every #[pyfunction] and #[pymethods] item): a
/// panic inside it becomes psc.InternalError, an Exception (pyo3 would raise PanicException,
/// a BaseException that `except Exception` misses). `compute` does the same for its worker
/// thread, whose panics never reach this guard.
pub(crate) fn guard<R>(name: &str, body: impl FnOnce() -> PyResult<R>) -> PyResult<R> {
    let run = || {
        test_panic_hook(name);
        body()
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(r) => r,
        Err(payload) => Err(InternalError::new_err(panic_message(payload.as_ref()))),
    }
}
