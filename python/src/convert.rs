//! Python arguments in, Python values out: where a problem comes from (a dict, JSON text, a
//! path), arrays of times or factors, paths of a batch, shard specifications.

use crate::errors::Fail;
use numpy::PyReadonlyArrayDyn;
use psc_core::internals::batch as core_batch;
use psc_core::internals::problem::{ValidProblem, load_problem};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyCFunction, PyDict, PyString, PyTuple};
use std::path::PathBuf;

/// Where a problem comes from.
pub(crate) enum Source {
    Text(String),
    File(PathBuf),
}

/// `json.dumps(obj)`, with numpy scalars and arrays written as the numbers and lists they
/// hold (`.tolist()`: np.int64(5) → 5, np.array([-0.3, 0.3]) → [-0.3, 0.3]).
pub(crate) fn dumps(obj: &Bound<'_, PyAny>) -> PyResult<String> {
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
pub(crate) fn source(obj: &Bound<'_, PyAny>) -> PyResult<Source> {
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
pub(crate) fn load(src: &Source) -> Result<ValidProblem, Fail> {
    match src {
        Source::Text(t) => load_problem(t).map_err(|e| Fail::Input(e, None)),
        Source::File(p) => {
            core_batch::load_file(p).map_err(|e| Fail::Input(e, Some(p.display().to_string())))
        }
    }
}

pub(crate) fn file_of(src: &Source) -> Option<String> {
    match src {
        Source::File(p) => Some(p.display().to_string()),
        Source::Text(_) => None,
    }
}

pub(crate) fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// One path or a sequence of paths (a problem dict or JSON text is refused: use `run`).
pub(crate) fn paths(obj: &Bound<'_, PyAny>) -> PyResult<Vec<PathBuf>> {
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
pub(crate) fn shard_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(usize, usize)>> {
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

/// Removes every `solve_time_s` (wall-clock: it would make results differ).
pub(crate) fn strip_timings(v: &mut serde_json::Value) {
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
pub(crate) fn times<'py>(t: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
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

/// `d[k]`, or None where `d` has no `k`.
pub(crate) fn field<'py>(d: &Bound<'py, PyAny>, k: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(if d.contains(k)? {
        Some(d.get_item(k)?)
    } else {
        None
    })
}
