//! `import psc`: a thin pyo3 layer over the psc library. Every number comes from the Rust
//! library (the same functions the `psc` command line calls); the binding only converts
//! arguments and results and releases the GIL while psc computes.
//!
//! - `errors`: psc.InputError, InternalError, BatchError; `guard`, which every entry point
//!   runs its body in (a panic becomes psc.InternalError).
//! - `convert`: problems from dicts, JSON text or paths; times, paths and shard arguments.
//! - `compute`: a worker thread off the GIL, thread pools, Ctrl-C and progress.
//! - `problem`: run, run_json, solve. `batch`: batch, merge. `design`: design, sweep,
//!   psc.Design. `result`: psc.Result. `identify`: identify.

mod batch;
mod compute;
mod convert;
mod design;
mod errors;
mod identify;
mod problem;
mod result;

use errors::{BatchError, InputError, InternalError, SimulationError};
use pyo3::prelude::*;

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
    m.add_class::<design::Design>()?;
    m.add_class::<result::SolveResult>()?;
    m.add_function(wrap_pyfunction!(problem::run, m)?)?;
    m.add_function(wrap_pyfunction!(problem::solve, m)?)?;
    m.add_function(wrap_pyfunction!(problem::run_json, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::merge, m)?)?;
    m.add_function(wrap_pyfunction!(design::design, m)?)?;
    m.add_function(wrap_pyfunction!(design::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    Ok(())
}
