//! Grey-box identification: the named physical parameters of a problem's suspended tank
//! (`depth`, `cable_length`, `damping_ratio`) fitted so that psc's own nonlinear simulation
//! (Eq. 18, on the problem's simulation plant) reproduces the record.
//!
//! The record starts at rest at t = 0, when the move starts, and holds the jib acceleration as
//! `u_ddot_m_per_s2`, or names with `design` the problem's design whose command was run (or
//! `torb`; the problem is then designed by [`crate::run::run_problem`]); a recorded command holds each sample on [t_k − dt/2, t_k + dt/2)
//! (a centred hold: exact for piecewise-constant commands up to dt/2 at each jump, second
//! order for smooth ones). The residuals are each signal column's misfit divided by that
//! column's peak, so θ (rad) and Σq (m) weigh alike; the covariance s²(JᵀJ)⁻¹ pools them
//! (noise proportional to each column's peak). The Jacobian is by central differences.

use super::decay::Estimate;
use super::lm::{LmOptions, Residuals, central_jacobian, levenberg_marquardt};
use super::record::{Record, STEP_TOLERANCE, TIME_COLUMN, parse_record};
use crate::command::Command;
use crate::error::InputError;
use crate::plant::{Plant, TankParams, TankPlant};
use crate::problem::{Problem, ValidProblem};
use crate::sim::{SimOptions, simulate};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The parameters `--fit` may name.
pub const FIT_PARAMETERS: [&str; 3] = ["depth", "cable_length", "damping_ratio"];
/// The input column.
pub const INPUT_COLUMN: &str = "u_ddot_m_per_s2";
/// The response columns a tank record may hold.
pub const TANK_COLUMNS: [&str; 2] = ["theta_rad", "sum_q_m"];
/// Monte Carlo samples of the written problem's damping band.
const MC_SAMPLES: usize = 500;
/// Unit of the damping ratio inside the fit (so that every parameter is O(1)).
const DAMPING_UNIT: f64 = 0.01;

/// One fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Fitted {
    /// `depth` (m), `cable_length` (m) or `damping_ratio`.
    pub parameter: String,
    /// The problem's value (the start of the fit).
    pub nominal: f64,
    /// The estimate with its 95 % interval.
    pub estimate: Estimate,
}

/// The result of `psc identify RECORD.csv --plant PROBLEM.json --fit …`.
#[derive(Debug, Clone, Serialize)]
pub struct GreyBox {
    /// `"grey_box"`.
    pub kind: &'static str,
    /// The problem's name.
    pub problem: String,
    /// The fitted signal columns.
    pub columns: Vec<String>,
    /// Samples per column.
    pub samples: usize,
    /// Sample step (s).
    pub dt_s: f64,
    /// The fitted parameters.
    pub parameters: Vec<Fitted>,
    /// RMS misfit of each column at the fit (its unit).
    pub residual_rms: Vec<f64>,
    /// LM steps.
    pub iterations: usize,
    /// The problem with the fitted plant, a `minimax` design over the ±1.96σ depth and cable
    /// bands, sweeps over them and, with `damping_ratio` fitted, a Monte Carlo damping band.
    pub identified_problem: serde_json::Value,
    /// Record times (for the plot).
    #[serde(skip)]
    pub t: Vec<f64>,
    /// Each column's record and fit (for the plot).
    #[serde(skip)]
    pub curves: Vec<(Vec<f64>, Vec<f64>)>,
}

struct Model<'a> {
    base: TankParams,
    sim_modes: Option<usize>,
    fit: &'a [usize],
    cmd: Command,
    dt: f64,
    samples: usize,
    columns: &'a [usize],
    data: &'a [Vec<f64>],
    scale: Vec<f64>,
}

impl Model<'_> {
    fn params(&self, p: &DVector<f64>) -> Option<TankParams> {
        let mut q = self.base.clone();
        for (k, &i) in self.fit.iter().enumerate() {
            match i {
                0 if p[k] > 0.0 => q.depth = self.base.depth * p[k],
                1 if p[k] > 0.0 => q.cable_length = self.base.cable_length * p[k],
                // slightly negative ζ is allowed so that differences can straddle ζ = 0
                2 if (-1.0..100.0).contains(&p[k]) => q.damping_ratio = p[k] * DAMPING_UNIT,
                _ => return None,
            }
        }
        if let Some(n) = self.sim_modes {
            q.modes = n;
        }
        Some(q)
    }

    /// [θ, Σq] (selected by `columns`) at each record sample.
    fn simulate(&self, p: &DVector<f64>) -> Option<Vec<Vec<f64>>> {
        let q = self.params(p)?;
        let n = q.modes + 1;
        let plant = Plant::from(TankPlant::new(q));
        let ss = plant.linear().state_space();
        let opts = SimOptions {
            dt: self.dt,
            ..SimOptions::default()
        };
        let tr = simulate(&plant, &ss, &self.cmd, true, opts).ok()?;
        if tr.states.len() < self.samples {
            return None;
        }
        Some(
            self.columns
                .iter()
                .map(|&c| {
                    tr.states[..self.samples]
                        .iter()
                        .map(|x| if c == 0 { x[0] } else { x[1..n].iter().sum() })
                        .collect()
                })
                .collect(),
        )
    }

    fn r(&self, p: &DVector<f64>) -> Option<DVector<f64>> {
        let sim = self.simulate(p)?;
        let mut r = Vec::with_capacity(self.samples * sim.len());
        for (k, s) in sim.iter().enumerate() {
            r.extend(
                s.iter()
                    .zip(&self.data[k])
                    .map(|(m, y)| (m - y) / self.scale[k]),
            );
        }
        r.iter()
            .all(|x| x.is_finite())
            .then(|| DVector::from_vec(r))
    }
}

impl Residuals for Model<'_> {
    fn residuals(&self, p: &DVector<f64>) -> Option<DVector<f64>> {
        self.r(p)
    }
    fn jacobian(&self, p: &DVector<f64>) -> Option<DMatrix<f64>> {
        central_jacobian(&|q| self.r(q), p, 1e-5, 1.0)
    }
}

/// The command of the record's `u_ddot_m_per_s2` column: each sample held on
/// [t_k − dt/2, t_k + dt/2) (from 0 for the first), at rest after the last.
pub fn held_command(t: &[f64], u: &[f64], dt: f64) -> Command {
    let mut steps = vec![(0.0, u[0])];
    for k in 1..u.len() {
        steps.push((t[k] - 0.5 * dt, u[k] - u[k - 1]));
    }
    steps.push((t[t.len() - 1] + 0.5 * dt, -u[u.len() - 1]));
    Command::from_steps(&steps)
}

/// The command of the problem's design `label` (designed here), or TORB for `torb` when no
/// design has that label.
fn design_command(problem: &ValidProblem, label: &str) -> Result<Command, InputError> {
    let labels: Vec<&str> = problem.designs.iter().map(|d| d.label.as_str()).collect();
    if !labels.contains(&label) {
        if label == "torb" {
            return Ok(crate::command::torb(&problem.limits));
        }
        return Err(InputError::new(
            "--design",
            label,
            format!(
                "must be torb or a design label of the problem ({})",
                labels.join(", ")
            ),
        ));
    }
    // A design that cannot be prepared or simulated is refused at the flag that asked for it
    // (its message says which kind of failure).
    let at_flag = |e: crate::error::Error| match e {
        crate::error::Error::Input(e) => e,
        e => InputError::new("--design", label, e.to_string()),
    };
    let setup = crate::run::prepare(problem).map_err(at_flag)?;
    let spec = problem
        .designs
        .iter()
        .find(|d| d.label == label)
        .ok_or_else(|| InputError::new("--design", label, "was not designed"))?;
    let d = crate::run::design(&setup, spec).map_err(at_flag)?;
    match d.command() {
        Some(cmd) => Ok(cmd.clone()),
        None => Err(InputError::new(
            "--design",
            label,
            format!("has no command (status {:?})", d.status),
        )),
    }
}

/// Fits the `fit` parameters of the problem's tank to the record `text`; the input is the
/// record's `u_ddot_m_per_s2` column, or the command of the problem's design `design`.
pub fn identify_grey_box(
    text: &str,
    problem: &ValidProblem,
    problem_json: &serde_json::Value,
    fit: &[String],
    to: Option<f64>,
    design: Option<&str>,
) -> Result<GreyBox, InputError> {
    let plant = Plant::from_spec(&problem.plant);
    let Some(tank) = plant.as_tank() else {
        return Err(InputError::new(
            "plant.kind",
            "",
            "the grey-box fit needs a suspended_tank plant (a modal or matrices plant: fit its free decay instead)",
        ));
    };
    let mut idx = Vec::new();
    for name in fit {
        let i = FIT_PARAMETERS
            .iter()
            .position(|p| p == name)
            .ok_or_else(|| {
                InputError::new(
                    "--fit",
                    name.as_str(),
                    format!("must name parameters among {}", FIT_PARAMETERS.join(",")),
                )
            })?;
        if idx.contains(&i) {
            return Err(InputError::new(
                "--fit",
                name.as_str(),
                "names a parameter twice",
            ));
        }
        idx.push(i);
    }
    if idx.is_empty() {
        return Err(InputError::new(
            "--fit",
            "",
            "must name at least one parameter",
        ));
    }
    let required: &[&str] = if design.is_some() {
        &[]
    } else {
        &[INPUT_COLUMN]
    };
    let r: Record = parse_record(text, required, super::record::MIN_ROWS)?;
    if design.is_some() && r.names.iter().any(|n| n == INPUT_COLUMN) {
        return Err(InputError::new(
            format!("column {INPUT_COLUMN}"),
            "",
            "the record holds the input and --design names one: give one of them",
        ));
    }
    let columns: Vec<usize> = (0..2)
        .filter(|&c| r.names.iter().any(|n| n == TANK_COLUMNS[c]))
        .collect();
    if columns.is_empty() {
        return Err(InputError::new(
            format!("column {}", TANK_COLUMNS.join(" or ")),
            "",
            format!("is missing (the header has {})", r.names.join(",")),
        ));
    }
    let (_, end) = r.window(None, to)?;
    let dt = r.dt();
    if r.t[0].abs() > STEP_TOLERANCE * dt {
        return Err(InputError::new(
            format!("row {}, column {TIME_COLUMN}", r.lines[0]),
            r.t[0].to_string(),
            "the grey-box record must start at t = 0, at rest, when the move starts",
        ));
    }
    let t = r.t[..end].to_vec();
    let cmd = match design {
        Some(label) => design_command(problem, label)?.followed_by_rest(t[t.len() - 1] + 0.5 * dt),
        None => held_command(&t, &r.column(INPUT_COLUMN)?[..end], dt),
    };
    let data: Vec<Vec<f64>> = columns
        .iter()
        .map(|&c| Ok(r.column(TANK_COLUMNS[c])?[..end].to_vec()))
        .collect::<Result<_, InputError>>()?;
    let scale: Vec<f64> = data
        .iter()
        .map(|d| crate::numeric::max_abs(d.iter()))
        .collect();
    for (k, s) in scale.iter().enumerate() {
        if *s <= 0.0 {
            return Err(InputError::new(
                format!("column {}", TANK_COLUMNS[columns[k]]),
                "0",
                "is zero throughout: nothing to fit",
            ));
        }
    }
    let mut base = tank.params.clone();
    if let Some(z) = problem.simulation.damping_ratio {
        base.damping_ratio = z;
    }
    let model = Model {
        base,
        sim_modes: problem.simulation.modes,
        fit: &idx,
        cmd,
        dt,
        samples: t.len(),
        columns: &columns,
        data: &data,
        scale,
    };
    let nominal = |i: usize| match i {
        0 => tank.params.depth,
        1 => tank.params.cable_length,
        _ => problem
            .simulation
            .damping_ratio
            .unwrap_or(tank.params.damping_ratio),
    };
    let p0 = DVector::from_iterator(
        idx.len(),
        idx.iter().map(|&i| {
            if i == 2 {
                nominal(2) / DAMPING_UNIT
            } else {
                1.0
            }
        }),
    );
    let bad_fit =
        |e: String| InputError::new("--fit", fit.join(","), format!("cannot be fitted: {e}"));
    let lm = levenberg_marquardt(
        &model,
        p0,
        LmOptions {
            max_iter: 100,
            step_tol: 1e-10,
        },
    )
    .map_err(bad_fit)?;
    let cov = lm.covariance().ok_or_else(|| {
        bad_fit("the parameters are not identifiable from this record (singular Jacobian)".into())
    })?;
    let parameters: Vec<Fitted> = idx
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let unit = match i {
                0 => tank.params.depth,
                1 => tank.params.cable_length,
                _ => DAMPING_UNIT,
            };
            Fitted {
                parameter: FIT_PARAMETERS[i].to_string(),
                nominal: nominal(i),
                estimate: Estimate::new(lm.params[k] * unit, cov[(k, k)] * unit * unit),
            }
        })
        .collect();
    let sim = model
        .simulate(&lm.params)
        .ok_or_else(|| bad_fit("the fitted plant cannot be simulated".into()))?;
    let residual_rms = sim
        .iter()
        .zip(&data)
        .map(|(s, d)| {
            (s.iter().zip(d).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / d.len() as f64).sqrt()
        })
        .collect();
    let identified_problem = identified(problem, problem_json, &parameters)?;
    Ok(GreyBox {
        kind: "grey_box",
        problem: problem.name.clone(),
        columns: columns
            .iter()
            .map(|&c| TANK_COLUMNS[c].to_string())
            .collect(),
        samples: t.len(),
        dt_s: dt,
        parameters,
        residual_rms,
        iterations: lm.iterations,
        identified_problem,
        t,
        curves: data.into_iter().zip(sim).collect(),
    })
}

/// The problem file with the fitted plant and the identified bands; checked by psc's own
/// problem rules before it is returned.
fn identified(
    problem: &Problem,
    json: &serde_json::Value,
    fitted: &[Fitted],
) -> Result<serde_json::Value, InputError> {
    use serde_json::json;
    let mut v = json.clone();
    v["name"] = json!(format!("{}-identified", problem.name));
    let mut band = serde_json::Map::new();
    let mut robustness = v.get("robustness").cloned().unwrap_or_else(|| json!({}));
    for f in fitted {
        let e = &f.estimate;
        match f.parameter.as_str() {
            "damping_ratio" => {
                v["plant"]["liquid"]["damping_ratio"] = json!(e.value.max(0.0));
                if v.get("simulation")
                    .and_then(|s| s.get("damping_ratio"))
                    .is_some()
                {
                    v["simulation"]["damping_ratio"] = json!(e.value.max(0.0));
                }
                robustness["monte_carlo"] = json!({
                    "samples": MC_SAMPLES, "seed": 1,
                    "damping_ratio": {"uniform": [e.ci95[0].max(0.0), e.ci95[1].max(1e-6)]}
                });
            }
            name => {
                if name == "depth" {
                    v["plant"]["liquid"]["depth"] = json!(e.value);
                } else {
                    v["plant"]["cable_length"] = json!(e.value);
                }
                // the band ±1.96σ, relative; at least 1e-3 so that the design has a band
                let w = (1.96 * e.std_error / e.value).max(1e-3);
                band.insert(name.to_string(), json!(w));
                robustness[name] =
                    json!({"range": [-(2.0 * w).max(0.05), (2.0 * w).max(0.05)], "points": 41});
            }
        }
    }
    if !band.is_empty()
        && let Some(first) = v["designs"].get(0).cloned()
    {
        let mut d = first;
        band.insert("kind".into(), json!("minimax"));
        d["label"] = json!("identified-band");
        d["objective"] = serde_json::Value::Object(band);
        let extra = d.get("extra_degrees").and_then(|x| x.as_u64()).unwrap_or(0);
        d["extra_degrees"] = json!(extra.max(2));
        if let Some(ds) = v["designs"].as_array_mut()
            && !ds.iter().any(|x| x["label"] == "identified-band")
        {
            ds.push(d);
        }
    }
    v["robustness"] = robustness;
    let text =
        serde_json::to_string(&v).map_err(|e| InputError::new("plant", "", e.to_string()))?;
    crate::problem::load_problem(&text).map_err(|e| {
        InputError::new(
            e.path,
            e.value,
            format!(
                "the identified problem breaks a problem rule: {}",
                e.allowed
            ),
        )
    })?;
    Ok(v)
}
