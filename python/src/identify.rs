//! `psc.identify`: the library's `identify` (the same functions `psc identify` calls), with
//! arrays in and out. Arrays are written into the record text with Rust's shortest round-trip
//! numbers, so they pass exactly the checks a CSV record passes.

use numpy::{IntoPyArray, PyReadonlyArray1};
use psc_core::internals::error::InputError as CoreInputError;
use psc_core::internals::identify::greybox::identify_grey_box;
use psc_core::internals::identify::record::MAX_RECORD_BYTES;
use psc_core::internals::identify::{DecayOptions, Identified, identify_free_decay};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

fn input_error(py: Python<'_>, e: CoreInputError, file: Option<String>) -> PyErr {
    let err = crate::errors::InputError::new_err(e.to_string());
    let v = err.value(py);
    let _ = v.setattr("path", e.path);
    let _ = v.setattr("value", e.value);
    let _ = v.setattr("allowed", e.allowed);
    let _ = v.setattr("file", file);
    err
}

/// Text of a path (str or os.PathLike), or the string itself when it holds a newline.
fn text_of(obj: &Bound<'_, PyAny>, cap: u64, what: &str) -> PyResult<(String, Option<String>)> {
    let py = obj.py();
    if let Ok(s) = obj.cast::<PyString>() {
        let s: String = s.extract()?;
        if s.contains('\n') || s.trim_start().starts_with('{') {
            return Ok((s, None));
        }
    }
    let path: PathBuf = py
        .import("os")?
        .call_method1("fspath", (obj,))
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "{what} must be a path (str or os.PathLike) or its text"
            ))
        })?
        .extract()?;
    let shown = path.display().to_string();
    let meta = std::fs::metadata(&path)
        .map_err(|e| PyValueError::new_err(format!("{shown}: cannot be read: {e}")))?;
    if !meta.is_file() || meta.len() > cap {
        return Err(PyValueError::new_err(format!(
            "{shown}: must be a regular file of at most {cap} bytes"
        )));
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| PyValueError::new_err(format!("{shown}: cannot be read: {e}")))?;
    Ok((text, Some(shown)))
}

/// Identifies modes of a free decay (`identify(t, y, modes=None)` or `identify(record)`) or,
/// with `plant=` and `fit=`, the tank parameters of a problem (`identify(record, plant=problem,
/// fit=["depth", "cable_length"])`; `design=` names the problem's design whose command was run
/// when the record has no `u_ddot_m_per_s2`). Returns the JSON `psc identify` prints, as a dict, with
/// numpy arrays added: `t` and, per signal, `fitted` (free decay); `t` and `fitted`
/// {column: array} (grey-box).
#[pyfunction]
#[pyo3(signature = (record, y=None, *, modes=None, signals=None, t_from=None, t_to=None, plant=None, fit=None, design=None))]
#[allow(clippy::too_many_arguments)]
pub fn identify<'py>(
    py: Python<'py>,
    record: &Bound<'py, PyAny>,
    y: Option<PyReadonlyArray1<'py, f64>>,
    modes: Option<usize>,
    signals: Option<Vec<String>>,
    t_from: Option<f64>,
    t_to: Option<f64>,
    plant: Option<&Bound<'py, PyAny>>,
    fit: Option<Vec<String>>,
    design: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard("identify", || {
        let (text, file) = match &y {
            Some(y) => {
                let t: PyReadonlyArray1<'py, f64> = record.extract().map_err(|_| {
                    PyTypeError::new_err(
                        "with y, the first argument must be the 1-D array of times t (s)",
                    )
                })?;
                let (t, y) = (t.as_slice()?, y.as_slice()?);
                if t.len() != y.len() {
                    return Err(PyValueError::new_err(format!(
                        "t has {} samples, y {}",
                        t.len(),
                        y.len()
                    )));
                }
                let mut s = String::from("t_s,y\n");
                for (a, b) in t.iter().zip(y) {
                    s.push_str(&format!("{a},{b}\n"));
                }
                (s, None)
            }
            None => text_of(record, MAX_RECORD_BYTES, "record")?,
        };
        let found = match plant {
            None => {
                if fit.is_some() {
                    return Err(PyValueError::new_err(
                        "fit= needs plant= (the problem whose tank is fitted)",
                    ));
                }
                let opts = DecayOptions {
                    signals: signals.unwrap_or_default(),
                    from: t_from,
                    to: t_to,
                    modes,
                };
                py.detach(|| identify_free_decay(&text, &opts))
                    .map(Identified::FreeDecay)
                    .map_err(|e| input_error(py, e, file.clone()))?
            }
            Some(p) => {
                let fit = fit.ok_or_else(|| {
                    PyValueError::new_err("plant= needs fit= (the parameters to fit)")
                })?;
                if modes.is_some() || signals.is_some() || t_from.is_some() {
                    return Err(PyValueError::new_err(
                        "modes=, signals= and t_from= are for free decays; a grey-box record starts at t = 0",
                    ));
                }
                let ptext = if p.is_instance_of::<PyDict>() {
                    py.import("json")?
                        .call_method1("dumps", (p,))?
                        .extract::<String>()?
                } else {
                    text_of(p, 4 << 20, "plant")?.0
                };
                let problem = psc_core::internals::problem::load_problem(&ptext)
                    .map_err(|e| input_error(py, e, None))?;
                let json: serde_json::Value = serde_json::from_str(&ptext)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                py.detach(|| {
                    identify_grey_box(&text, &problem, &json, &fit, t_to, design.as_deref())
                })
                .map(Identified::GreyBox)
                .map_err(|e| input_error(py, e, file.clone()))?
            }
        };
        let out = psc_core::internals::report::identify::identify_json(&found)
            .map_err(PyRuntimeError::new_err)?;
        let d = py.import("json")?.call_method1("loads", (out,))?;
        match &found {
            Identified::FreeDecay(f) => {
                d.set_item("t", f.t.clone().into_pyarray(py))?;
                for (k, s) in f.signals.iter().enumerate() {
                    d.get_item("signals")?
                        .get_item(k)?
                        .set_item("fitted", s.fit.fitted.clone().into_pyarray(py))?;
                }
            }
            Identified::GreyBox(g) => {
                d.set_item("t", g.t.clone().into_pyarray(py))?;
                let fitted = PyDict::new(py);
                for (c, (_, m)) in g.columns.iter().zip(&g.curves) {
                    fitted.set_item(c, m.clone().into_pyarray(py))?;
                }
                d.set_item("fitted", fitted)?;
            }
        }
        Ok(d)
    })
}
