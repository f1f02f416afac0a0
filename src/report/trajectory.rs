//! The sampled command of one design for the experiment (`export`): jib position, velocity and
//! acceleration over the whole manoeuvre, with the simulated response beside them, at exactly
//! the requested rate.
//!
//! Rows at t_k = k / rate_hz, k = 0..=⌊T·rate_hz⌋, and a last row exactly at T when T is not on
//! the grid (T·rate_hz within 1e-9 of an integer counts as on it: that row is printed at k /
//! rate_hz and evaluated at T). u, u̇ and ü come from the exact integrals of the Legendre basis
//! (`Command::kinematics_at`), so the file ends at rest at the distance; the response is the
//! simulation plant's (nonlinear Eq. 18 for tanks), integrated with its output samples on the
//! same grid. Numbers as in [`super::csv`]: shortest round-trip form, exponent notation outside
//! [1e-5, 1e21).

use crate::command::Command;
use crate::model::SolvedDesign;
use crate::plant::Plant;
use crate::reference::Setup;
use crate::run::{ExportPoints, ProblemRun};
use crate::sim::SimError;

/// The header of a trajectory file on `plant`: θ and Σ q_i for tanks, else the first
/// coordinate and the sum of the others ([`Plant::response_labels`]); on a hoisting plant
/// then the cable length l(t) (`cable_length_m`).
pub fn trajectory_header(plant: &Plant) -> String {
    let response = plant.response_labels();
    let hoist = if plant.is_time_invariant() {
        ""
    } else {
        ",cable_length_m"
    };
    format!("t_s,u_m,u_dot_m_per_s,u_ddot_m_per_s2,{response}{hoist}")
}

/// The sample times: k / rate_hz on the grid (printed) and the time each row is evaluated at
/// (the last one T).
pub(crate) fn sample_times(duration: f64, rate_hz: f64) -> (Vec<f64>, Vec<f64>) {
    let x = duration * rate_hz;
    let nearest = x.round();
    let on_grid = (x - nearest).abs() <= 1e-9;
    let last = if on_grid { nearest } else { x.floor() } as usize;
    let mut printed: Vec<f64> = (0..=last).map(|k| k as f64 / rate_hz).collect();
    let mut eval = printed.clone();
    if on_grid {
        eval[last] = duration;
    } else {
        printed.push(duration);
        eval.push(duration);
    }
    (printed, eval)
}

/// The trajectory file of a design with a solution (None without one), its response from
/// its own simulation ([`crate::run::export_points`]).
pub(crate) fn trajectory_csv(
    setup: &Setup,
    design: &SolvedDesign,
    rate_hz: f64,
    simulated: Option<&Result<ExportPoints, SimError>>,
) -> Option<Result<String, String>> {
    let rows = design_rows(setup, design, rate_hz, simulated)?;
    Some(rows.map(|rows| {
        let mut out = trajectory_header(&setup.sim_plant);
        out.push('\n');
        for row in rows {
            let cells: Vec<String> = row.iter().map(|&v| super::csv::number(v)).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }))
}

/// The rows of a design's trajectory file as numbers (columns as [`trajectory_header`]), from
/// the design's export simulation: what the file prints, for callers that want arrays (the Python
/// binding). `None` where the design has no command or no `export`.
pub fn trajectory_rows(run: &ProblemRun, design: usize) -> Option<Result<Vec<Vec<f64>>, String>> {
    let setup = &run.setup;
    let spec = setup.problem.designs.get(design)?;
    let rate_hz = crate::problem::export_of(&setup.problem, spec)?.rate_hz;
    let solved = run.model.designs.get(design)?;
    let simulated = crate::run::export_points(setup, design, solved);
    design_rows(setup, solved, rate_hz, simulated.as_ref())
}

/// The rows of a design with a solution (None without one).
fn design_rows(
    setup: &Setup,
    design: &SolvedDesign,
    rate_hz: f64,
    simulated: Option<&Result<ExportPoints, SimError>>,
) -> Option<Result<Vec<Vec<f64>>, String>> {
    let cmd = design.command()?;
    let label = &design.spec.label;
    Some(match simulated {
        Some(Ok(traj)) => rows(setup, label, cmd, rate_hz, traj),
        Some(Err(e)) => Err(format!("trajectory of {label}: {e}")),
        None => Err(format!("trajectory of {label}: not simulated")),
    })
}

/// t, u, u̇, ü and the response columns at each sample (the last exactly at T).
fn rows(
    setup: &Setup,
    label: &str,
    cmd: &Command,
    rate_hz: f64,
    traj: &ExportPoints,
) -> Result<Vec<Vec<f64>>, String> {
    let (printed, eval) = sample_times(cmd.duration(), rate_hz);
    let kin = cmd.kinematics_at(&eval);
    let n = setup.sim_plant.coordinates();
    let hoisted = setup.sim_plant.hoisted(cmd.duration());
    let last = printed.len() - 1;
    let mut out = Vec::with_capacity(printed.len());
    for (k, (t, q)) in printed.iter().zip(&kin).enumerate() {
        let x = if k == last {
            &traj.at_end
        } else {
            traj.samples
                .get(k)
                .ok_or_else(|| format!("trajectory of {label}: no simulated sample {k}"))?
        };
        let mut row = vec![*t, q.position, q.velocity, q.acceleration, x[0]];
        if n > 1 {
            row.push(x[1]);
        }
        if let Some(h) = &hoisted {
            row.push(h.length(eval[k]));
        }
        out.push(row);
    }
    Ok(out)
}
