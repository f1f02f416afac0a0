//! `psc.Result` (made by `psc.solve`): one problem's run, its series as numpy float64 arrays,
//! time- or sample-first (shape (len, k), as pandas and the CSVs are). Every number is the
//! library's own (the run's result and its export simulations); the tables of `to_dataframe`
//! are the library's CSV renderings (round-trip digits), parsed by pandas.

use crate::convert::json_loads;
use crate::errors::InternalError;
use numpy::PyArray1;
use numpy::PyArray2;
use numpy::ndarray::Array2;
use psc_core::internals::report::trajectory;
use psc_core::internals::robustness::{RobustnessOut, SweepShape};
use psc_core::internals::run::ProblemRun;
use psc_core::internals::study::OutputFile;
use pyo3::exceptions::{PyImportError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// The columns of each family's array in `Result.frontier`.
const FRONTIER_COLUMNS: [&str; 8] = [
    "tau_s",
    "manoeuvre_time_s",
    "max_abs_acceleration",
    "vib_pct_of_torb",
    "depth_width",
    "cable_width",
    "frequency_width",
    "hoist_end_width",
];

/// The columns of `Result.monte_carlo['samples']` (the last only where the hoist's end is
/// drawn).
const SAMPLE_COLUMNS: [&str; 4] = [
    "depth_factor",
    "cable_factor",
    "damping_ratio",
    "hoist_end_factor",
];

/// The tables of `to_dataframe`: the per-problem CSV files of the output registry.
fn tables() -> impl Iterator<Item = (&'static str, OutputFile)> {
    OutputFile::ALL
        .into_iter()
        .filter_map(|k| Some((k.table()?, k)))
}

/// The result of psc.solve(problem): `to_dict()` is psc.run's dict (the JSON contract, byte
/// for byte `psc run`), and the series are numpy float64 arrays, first axis the samples:
/// `sweeps`, `grids`, `monte_carlo`, `frontier`, `coefficients`, `trajectories`.
/// Commands are keyed by design label; baselines (classical shapers) as '<label> (shaper)',
/// as in the Monte Carlo CSV.
#[pyclass(frozen, module = "psc", name = "Result")]
pub(crate) struct SolveResult {
    pub(crate) run: Arc<ProblemRun>,
    /// The result JSON text (psc.run_json's).
    pub(crate) json: String,
}

fn rows(py: Python<'_>, rows: Vec<Vec<f64>>, width: usize) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let len = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    let a = Array2::from_shape_vec((len, width), flat)
        .map_err(|e| InternalError::new_err(e.to_string()))?;
    Ok(PyArray2::from_owned_array(py, a))
}

impl SolveResult {
    /// (key, robustness) of every command with a robustness report: designs by label, then
    /// baselines as '<label> (shaper)'.
    fn owners(&self) -> Vec<(String, &RobustnessOut)> {
        let r = &self.run.result;
        let designs = r
            .designs
            .iter()
            .filter_map(|d| Some((d.label.clone(), d.robustness.as_ref()?)));
        let baselines = r
            .baselines
            .iter()
            .filter_map(|b| Some((format!("{} (shaper)", b.label), b.robustness.as_ref()?)));
        designs.chain(baselines).collect()
    }
}

#[pymethods]
impl SolveResult {
    /// The problem's name.
    #[getter]
    fn name(&self) -> PyResult<&str> {
        crate::errors::guard("Result.name", || Ok(self.run.result.name.as_str()))
    }

    /// The design labels, in the problem's order.
    #[getter]
    fn labels(&self) -> PyResult<Vec<String>> {
        crate::errors::guard("Result.labels", || {
            Ok(self
                .run
                .result
                .designs
                .iter()
                .map(|d| d.label.clone())
                .collect())
        })
    }

    /// The result contract as a dict: exactly psc.run(problem).
    pub(crate) fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard("Result.to_dict", || json_loads(py, &self.json))
    }

    /// The result JSON text: exactly psc.run_json(problem).
    fn to_json(&self) -> PyResult<&str> {
        crate::errors::guard("Result.to_json", || Ok(self.json.as_str()))
    }

    /// {label: ndarray (k,)}: the basis (scaled Legendre) coefficients of every design with a
    /// command (`basis_coefficients` of the result).
    #[getter]
    fn coefficients<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard("Result.coefficients", || {
            let d = PyDict::new(py);
            for r in &self.run.result.designs {
                if let Some(c) = &r.basis_coefficients {
                    d.set_item(&r.label, PyArray1::from_slice(py, c))?;
                }
            }
            Ok(d)
        })
    }

    /// {command: {parameter: ndarray (points, 2)}}: each robustness sweep's [relative factor,
    /// Vib% of TORB] rows (parameters 'depth', 'cable_length', 'frequency').
    #[getter]
    fn sweeps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard("Result.sweeps", || {
            let out = PyDict::new(py);
            for (key, r) in self.owners() {
                let d = PyDict::new(py);
                let sweeps = [
                    ("depth", &r.depth),
                    ("cable_length", &r.cable_length),
                    ("frequency", &r.frequency),
                ];
                for (name, s) in sweeps {
                    if let Some(s) = s {
                        let pts = s.points.iter().map(|p| p.to_vec()).collect();
                        d.set_item(name, rows(py, pts, 2)?)?;
                    }
                }
                if !d.is_empty() {
                    out.set_item(key, d)?;
                }
            }
            Ok(out)
        })
    }

    /// {command: {'depth_factors': (m,), 'cable_factors': (k,), 'vib_pct': (k, m)}}: the
    /// depth × cable-length grid, rows the cable factors.
    #[getter]
    fn grids<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard("Result.grids", || {
            let out = PyDict::new(py);
            for (key, r) in self.owners() {
                let Some(g) = &r.grid else { continue };
                let d = PyDict::new(py);
                d.set_item("depth_factors", PyArray1::from_slice(py, &g.depth_factors))?;
                d.set_item("cable_factors", PyArray1::from_slice(py, &g.cable_factors))?;
                d.set_item(
                    "vib_pct",
                    rows(py, g.vib_pct.clone(), g.depth_factors.len())?,
                )?;
                out.set_item(key, d)?;
            }
            Ok(out)
        })
    }

    /// None, or {'samples': ndarray (N, 3) of the drawn [depth_factor, cable_factor,
    /// damping_ratio] (NaN where not drawn; (N, 4) with hoist_end_factor where the hoist's end
    /// is drawn), 'columns': their names, 'seed': int,
    /// 'vib_pct': {command: ndarray (N,)}}: every Monte Carlo sample, in index order.
    #[getter]
    fn monte_carlo<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        crate::errors::guard("Result.monte_carlo", || {
            let Some(spec) = &self.run.setup.problem.robustness else {
                return Ok(None);
            };
            let Some((seed, samples)) = SweepShape::new(spec).monte_carlo else {
                return Ok(None);
            };
            let d = PyDict::new(py);
            let hoist = samples.iter().any(|s| s.hoist_end_factor.is_some());
            let columns = if hoist { 4 } else { 3 };
            let drawn = samples
                .iter()
                .map(|s| {
                    let mut row = vec![
                        s.depth_factor,
                        s.cable_factor,
                        s.damping_ratio.unwrap_or(f64::NAN),
                    ];
                    if hoist {
                        row.push(s.hoist_end_factor.unwrap_or(f64::NAN));
                    }
                    row
                })
                .collect();
            d.set_item("samples", rows(py, drawn, columns)?)?;
            d.set_item("columns", SAMPLE_COLUMNS[..columns].to_vec())?;
            d.set_item("seed", seed)?;
            let values = PyDict::new(py);
            for (key, r) in self.owners() {
                if let Some(m) = &r.monte_carlo {
                    values.set_item(key, PyArray1::from_slice(py, &m.vib_pct))?;
                }
            }
            d.set_item("vib_pct", values)?;
            Ok(Some(d))
        })
    }

    /// None, or {family label: ndarray (points, 8)}: each frontier point's [τ, T, max |ü|,
    /// Vib% of TORB, depth, cable-length, frequency and hoist-end widths] (NaN where the point
    /// has none; columns in `frontier_columns`).
    #[getter]
    fn frontier<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        crate::errors::guard("Result.frontier", || {
            let Some(f) = &self.run.result.frontier else {
                return Ok(None);
            };
            let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
            let d = PyDict::new(py);
            for fam in &f.families {
                let pts = fam
                    .points
                    .iter()
                    .map(|p| {
                        let w = p.widths.as_ref();
                        vec![
                            p.tau,
                            // the JSON's and the CSV's T: binary noise removed
                            nan(p.manoeuvre_time.map(psc_core::internals::result::time_out)),
                            nan(p.max_abs_acceleration),
                            nan(p.vib_pct_of_torb),
                            nan(w.and_then(|w| w.depth)),
                            nan(w.and_then(|w| w.cable_length)),
                            nan(w.and_then(|w| w.frequency)),
                            nan(w.and_then(|w| w.hoist_end)),
                        ]
                    })
                    .collect();
                d.set_item(&fam.label, rows(py, pts, FRONTIER_COLUMNS.len())?)?;
            }
            Ok(Some(d))
        })
    }

    /// The column names of `frontier`'s arrays.
    #[getter]
    fn frontier_columns(&self) -> PyResult<Vec<&'static str>> {
        crate::errors::guard("Result.frontier_columns", || Ok(FRONTIER_COLUMNS.to_vec()))
    }

    /// {label: ndarray (len, k)}: the sampled trajectory of every design with an `export` and
    /// a command, the rows of its trajectory CSV (columns in `trajectory_columns`: t, u, u̇,
    /// ü, then the response), the last row at T.
    #[getter]
    fn trajectories<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard("Result.trajectories", || {
            let d = PyDict::new(py);
            let width = self.trajectory_columns()?.len();
            for (i, r) in self.run.result.designs.iter().enumerate() {
                if let Some(t) = trajectory::trajectory_rows(&self.run, i) {
                    let t = t.map_err(InternalError::new_err)?;
                    d.set_item(&r.label, rows(py, t, width)?)?;
                }
            }
            Ok(d)
        })
    }

    /// The column names of `trajectories`' arrays (the trajectory CSV's header).
    #[getter]
    fn trajectory_columns(&self) -> PyResult<Vec<String>> {
        crate::errors::guard("Result.trajectory_columns", || {
            Ok(trajectory::trajectory_header(&self.run.setup.sim_plant)
                .split(',')
                .map(String::from)
                .collect())
        })
    }

    /// to_dataframe(table='designs') -> pandas.DataFrame
    ///
    /// A tabulated report as a DataFrame: 'designs' (<name>.csv), 'sweeps'
    /// (<name>-sweeps.csv), 'frontier' (<name>-frontier.csv) or 'monte_carlo'
    /// (<name>-monte-carlo.csv), the same tables `--out` writes. Needs pandas (an optional
    /// dependency: ImportError without it); ValueError for a table this problem has not.
    #[pyo3(signature = (table="designs"))]
    fn to_dataframe<'py>(&self, py: Python<'py>, table: &str) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard("Result.to_dataframe", || {
            let result = &self.run.result;
            let Some((_, kind)) = tables().find(|(t, _)| *t == table) else {
                let names: Vec<String> = tables().map(|(t, _)| format!("'{t}'")).collect();
                return Err(PyValueError::new_err(format!(
                    "table = {table:?}: must be one of {}",
                    names.join(", ")
                )));
            };
            let text = psc_core::internals::report::render(&self.run, kind, None, false)
                .transpose()
                .map_err(InternalError::new_err)?;
            let Some(text) = text else {
                return Err(PyValueError::new_err(format!(
                    "table = {table:?}: problem {:?} has none (no robustness sweep, frontier or Monte Carlo block for it)",
                    result.name
                )));
            };
            let pandas = py.import("pandas").map_err(|_| {
                PyImportError::new_err(
                    "to_dataframe needs pandas (pip install pandas); the arrays need only numpy",
                )
            })?;
            let buf = py.import("io")?.getattr("StringIO")?.call1((text,))?;
            pandas.call_method1("read_csv", (buf,))
        })
    }

    fn __repr__(&self) -> PyResult<String> {
        crate::errors::guard("Result.__repr__", || {
            Ok(format!(
                "<psc.Result {:?}: {} designs>",
                self.run.result.name,
                self.run.result.designs.len()
            ))
        })
    }
}
