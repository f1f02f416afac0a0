//! Running psc off the GIL: a worker thread (and a thread pool) while the calling thread
//! watches for Ctrl-C and reports progress.

use crate::errors::{Fail, InternalError, panic_message, test_panic_hook};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::mpsc::{RecvTimeoutError, channel};
use std::time::Duration;

/// Most worker threads `threads=` may ask for (as `psc batch --threads`).
const MAX_THREADS: usize = psc_core::internals::cli::MAX_THREADS;

/// Runs `f` on a pool of `threads` workers (rayon), or on the global pool (one per core).
pub(crate) fn in_pool<R: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> R + Send,
) -> Result<R, Fail> {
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

/// How often the calling thread wakes to check for Ctrl-C and report progress.
pub(crate) const POLL: Duration = Duration::from_millis(50);

/// What to do with the library's progress counters while a call runs.
pub(crate) enum Progress<'py> {
    None,
    /// progress(done, total), called on the calling thread with the GIL held.
    Callback(Bound<'py, PyAny>),
    /// A tqdm bar (tqdm.auto) when tqdm is installed, else a line on sys.stderr.
    Bar(Option<Bound<'py, PyAny>>),
}

impl<'py> Progress<'py> {
    pub(crate) fn new(py: Python<'py>, arg: Option<&Bound<'py, PyAny>>) -> PyResult<Progress<'py>> {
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
/// flag (`psc_core::internals::interrupt`), which the integrator and clarabel poll, waits for the worker
/// to stop and raises the exception (KeyboardInterrupt). A panic inside psc is raised as
/// psc.InternalError. The cancel flag is process-wide: Ctrl-C stops every psc call running.
pub(crate) fn compute<'py, R: Send>(
    py: Python<'py>,
    progress: &Progress<'py>,
    work: impl FnOnce() -> Result<R, Fail> + Send,
) -> PyResult<R> {
    psc_core::internals::interrupt::reset();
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
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                test_panic_hook("worker");
                work()
            }));
            let _ = tx.send(r);
        });
        let mut shown = (usize::MAX, usize::MAX);
        loop {
            match py.detach(|| wait(Some(POLL))) {
                Ok(r) => {
                    let now = psc_core::internals::interrupt::progress();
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
            let now = psc_core::internals::interrupt::progress();
            let reported = if now != shown {
                shown = now;
                progress.report(py, now)
            } else {
                Ok(())
            };
            if let Err(e) = py.check_signals().and(reported) {
                psc_core::internals::interrupt::request();
                let _ = py.detach(|| wait(None));
                return Err(e);
            }
        }
    });
    progress.close(py);
    psc_core::internals::interrupt::reset();
    match outcome? {
        Ok(r) => r.map_err(PyErr::from),
        Err(payload) => Err(InternalError::new_err(panic_message(payload.as_ref()))),
    }
}
