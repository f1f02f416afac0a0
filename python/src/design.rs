//! One design as a Python object: `design`, `Design` (the command as functions of time,
//! simulate, sweep) and the checks on a `result=` handed in.

use crate::compute::{Progress, compute};
use crate::convert::{field, file_of, json_loads, load, source, strip_timings, times};
use crate::errors::{Fail, InternalError};
use numpy::ndarray::{Array2, ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn};
use psc_core::internals::command::Command;
use psc_core::internals::error::{Error as CoreError, InputError as CoreInputError};
use psc_core::internals::problem::{RobustnessSpec, SweepSpec};
use psc_core::internals::reference::{Parameter, Setup};
use psc_core::internals::robustness::{SweepPlan, factors as sweep_factors};
use psc_core::internals::sim::{SimOptions, simulate};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// Most factors one `sweep` may evaluate.
const MAX_SWEEP_FACTORS: usize = 10_001;

/// One design of a problem, usable as a function of time: the whole rest-to-rest manoeuvre
/// (acceleration stage, cruise, deceleration stage) on [0, manoeuvre_time], at rest outside.
/// Made by psc.design().
#[pyclass(frozen, module = "psc")]
pub(crate) struct Design {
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
    own: psc_core::internals::sim::Trajectory,
    duration: f64,
    rest: Option<psc_core::internals::sim::Trajectory>,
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
        "hoist_end" => Ok(Parameter::HoistEnd),
        _ => Err(PyValueError::new_err(format!(
            "parameter = {name:?}: must be 'depth', 'cable_length', 'frequency' or 'hoist_end'"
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
                s.clone()
            } else {
                none()
            },
            hoist_end: if param == Parameter::HoistEnd {
                s
            } else {
                none()
            },
            grid: None,
            tolerance_pct: psc_core::internals::run::DEFAULT_CHECK_VIB_PCT,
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
            Parameter::HoistEnd => out.hoist_end,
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
    fn label(&self) -> PyResult<&str> {
        crate::errors::guard("Design.label", || Ok(self.label.as_str()))
    }

    /// 'ok', 'infeasible' or 'check_failed'.
    #[getter]
    fn status(&self) -> PyResult<String> {
        crate::errors::guard("Design.status", || Ok(self.status_text()))
    }

    /// True when the design has a command (status 'ok' or 'check_failed').
    #[getter]
    fn feasible(&self) -> PyResult<bool> {
        crate::errors::guard("Design.feasible", || Ok(self.command.is_some()))
    }

    /// Manoeuvre time T = 2 τ + t_c = τ + d/v_f (s), or None without a command.
    #[getter]
    fn manoeuvre_time(&self) -> PyResult<Option<f64>> {
        crate::errors::guard("Design.manoeuvre_time", || {
            Ok(self.command.as_ref().map(Command::duration))
        })
    }

    /// The design's entry of the result contract (a dict, as in run(problem)['designs'],
    /// without robustness, which run computes for the whole problem).
    #[getter]
    fn result<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard("Design.result", || json_loads(py, &self.result))
    }

    /// acceleration(t) -> ndarray: jib acceleration ü(t) (m/s²) at the times t (s, any shape;
    /// float64 out, same shape). Zero outside [0, T].
    fn acceleration<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard("Design.acceleration", || {
            self.map_times(t, |c, ts| ts.iter().map(|&x| c.acceleration(x)).collect())
        })
    }

    /// velocity(t) -> ndarray: jib velocity u̇(t) (m/s), exact integration of ü.
    fn velocity<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard("Design.velocity", || {
            self.map_times(t, |c, ts| c.velocity_at(ts))
        })
    }

    /// position(t) -> ndarray: jib position u(t) − u(0) (m), exact integration of u̇; the
    /// distance d at and after T.
    fn position<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        crate::errors::guard("Design.position", || {
            self.map_times(t, |c, ts| c.position_at(ts))
        })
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
    /// (the whole state [θ, q, θ̇, q̇], len × 2N); on a hoisting plant also 'cable_length'
    /// (l(t) in m, len: l₀ at t = 0, l_end from the hoist's end on; the key is absent on a
    /// plant that does not hoist). dt must be 1e-6 to 1 s (as simulation.dt)
    /// and t_end/dt at most 1e6 outputs (as an export's rows): psc.InputError naming `dt` or
    /// `t_end` otherwise.
    #[pyo3(signature = (dt=None, nonlinear=true, t_end=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        dt: Option<f64>,
        nonlinear: bool,
        t_end: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard("Design.simulate", || {
            let cmd = self.command()?;
            let mut opts: SimOptions = self.setup.opts;
            if let Some(dt) = dt {
                opts.dt = dt;
            }
            let duration = cmd.duration();
            let t_end = t_end.unwrap_or(duration);
            if !(t_end.is_finite() && t_end >= duration) {
                return Err(PyValueError::new_err(format!(
                    "t_end = {t_end}: must be a number of seconds ≥ T = {duration} s (the manoeuvre time)"
                )));
            }
            // Bounded output: the step of `simulation.dt`, at most as many rows as an export.
            psc_core::internals::problem::validate_sampling(opts.dt, t_end)
                .map_err(|e| Fail::Input(e, None))?;
            let setup = &self.setup;
            let samples = compute(py, &Progress::None, || {
                let (plant, ss) = (&setup.sim_plant, &setup.sim_ss);
                let sim_err =
                    |e: psc_core::internals::sim::SimError| Fail::from(CoreError::from(e));
                let own = if t_end > duration {
                    let c = psc_core::internals::sim::simulate_continued(
                        plant, ss, cmd, t_end, nonlinear, opts,
                    )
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
            if let Some(h) = setup.sim_plant.hoisted(duration) {
                let l: Vec<f64> = samples.iter().map(|s| h.length(s.0)).collect();
                d.set_item("cable_length", PyArray1::from_vec(py, l))?;
            }
            Ok(d)
        })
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
        crate::errors::guard("Design.sweep", || {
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
            psc_core::internals::problem::validate_factors(&setup.problem, parameter, &fs)
                .map_err(|e| Fail::Input(e, None))?;
            let cmd = self.command()?;
            let v = compute(py, &Progress::None, || {
                psc_core::internals::bounds::check_factor_plants(&setup.sim_plant, param, &fs)
                    .map_err(|e| Fail::Input(e, None))?;
                sweep_values(setup, cmd, param, &fs)
            })?;
            Ok(PyArray1::from_vec(py, v))
        })
    }

    fn __repr__(&self) -> PyResult<String> {
        crate::errors::guard("Design.__repr__", || {
            Ok(match &self.command {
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
            })
        })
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
        let shape = "result= must be what run(problem) returned: a dict whose 'designs' is a \
                     list of dicts, each with a 'label'";
        let designs = result
            .get_item("designs")
            .and_then(|ds| ds.try_iter()?.collect::<PyResult<Vec<_>>>())
            .map_err(|_| bad("result.designs".into(), String::new(), shape))?;
        for (i, d) in designs.into_iter().enumerate() {
            let own = d.get_item("label").and_then(|l| l.extract::<String>());
            if own.map_err(|_| bad(format!("result.designs[{i}].label"), String::new(), shape))?
                != label
            {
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
        spec: &psc_core::internals::problem::DesignSpec,
    ) -> Result<(), CoreInputError> {
        use psc_core::internals::problem::TauSpec;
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
                psc_core::internals::design::tau_upper(l),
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
pub(crate) fn design(
    py: Python<'_>,
    problem: &Bound<'_, PyAny>,
    label: &str,
    result: Option<&Bound<'_, PyAny>>,
) -> PyResult<Design> {
    crate::errors::guard("design", || {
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
                let setup = psc_core::internals::run::prepare(&p)
                    .map_err(|e| Fail::run(e, file.clone()))?;
                let (text, command) = match given {
                    Some(g) => {
                        g.check(&setup, &spec).map_err(|e| Fail::Input(e, None))?;
                        // The one way back from a result handed in: its design entry's command.
                        let v: serde_json::Value = serde_json::from_str(&g.text)
                            .map_err(|e| Fail::Internal(e.to_string()))?;
                        let command = psc_core::internals::model::command_from_json(&v);
                        (g.text, command)
                    }
                    None => {
                        let d = psc_core::internals::run::design(&setup, &spec)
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
    })
}

/// sweep(problem, label, parameter, factors) -> ndarray
///
/// design(problem, label).sweep(parameter, factors): Vib% of TORB of one design with a
/// parameter perturbed by each relative factor.
#[pyfunction]
pub(crate) fn sweep<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyAny>,
    label: &str,
    parameter: &str,
    factors: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    crate::errors::guard("sweep", || {
        design(py, problem, label, None)?.sweep(py, parameter, factors)
    })
}
