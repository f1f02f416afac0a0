//! `export`: the sampled command of every design with a solution, for the experiment.

use psc::internals::command::Command;
use psc::internals::problem::load_problem;
use psc::internals::run::run_problem_with;
use psc::internals::shard::Selection;
use psc::internals::sim::{self, SimOptions};
use psc::internals::study::output_files;
use serde_json::{Value, json};
use std::path::PathBuf;

mod common;
use common::tmp;

fn table3(edit: impl FnOnce(&mut Value)) -> psc::internals::problem::ValidProblem {
    let text = std::fs::read_to_string(format!(
        "{}/problems/paper-table3.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    edit(&mut v);
    load_problem(&v.to_string()).unwrap()
}

fn rows(text: &str) -> (String, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn trajectories_are_sampled_exactly_and_end_at_rest() {
    let problem = table3(|v| {
        v["export"] = json!({"rate_hz": 1000});
        v["designs"][1]["export"] = json!({"rate_hz": 333}); // off the 1 kHz grid
        // a design without a solution writes no file
        v["designs"]
            .as_array_mut()
            .unwrap()
            .push(json!({"label": "too/short", "smoothness": "smooth", "tau": 0.5}));
    });
    let run = run_problem_with(&problem, 0, Selection::All).unwrap();
    let dir = tmp("table3");
    let written = psc::internals::report::write_all(&dir, &run, false).unwrap();
    let listed = output_files(&problem);
    let d = problem.limits.distance;
    let mut seen = 0;
    for (k, design) in run.result.designs.iter().enumerate() {
        let file = format!(
            "paper-table3-{}-trajectory.csv",
            design.label.replace('/', "_")
        );
        assert!(listed.contains(&file), "{file} not in output_files");
        if design.basis_coefficients.is_none() {
            assert!(!written.contains(&file) && !dir.join(&file).exists());
            continue;
        }
        seen += 1;
        assert!(written.contains(&file), "{file} not reported as written");
        let rate = if k == 1 { 333.0 } else { 1000.0 };
        let (header, rows) = rows(&std::fs::read_to_string(dir.join(&file)).unwrap());
        assert_eq!(
            header,
            "t_s,u_m,u_dot_m_per_s,u_ddot_m_per_s2,theta_rad,sum_q_m"
        );
        let t_end = design.manoeuvre_time.unwrap();
        let on_grid = ((t_end * rate).round() - t_end * rate).abs() <= 1e-9;
        let grid_rows = (t_end * rate + 1e-9).floor() as usize + 1;
        assert_eq!(rows.len(), grid_rows + usize::from(!on_grid), "{file}");
        for (i, r) in rows.iter().enumerate().take(grid_rows) {
            assert_eq!(r[0], i as f64 / rate, "{file}: row {i} is not at k / rate");
        }
        let last = rows.last().unwrap();
        if !on_grid {
            assert_eq!(last[0], t_end, "{file}: last row at T");
        }
        assert!(
            (last[1] - d).abs() <= 1e-9 * d,
            "{file}: u(T) = {}",
            last[1]
        );
        assert_eq!(last[2], 0.0, "{file}: u̇(T)");
        assert_eq!(last[3], 0.0, "{file}: ü(T)");
        // the basis, evaluated independently: ü directly, u̇ by Gauss quadrature
        let c = design.basis_coefficients.as_ref().unwrap();
        let cmd = Command::psc(c, design.tau.unwrap(), design.cruise_time.unwrap());
        // (the last grid row is evaluated at T when T is on the grid: T = τ + d/v_f may lie an
        // ulp past k/rate, where an unsmooth ü is still −ü(τ) ≠ 0)
        let mut times: Vec<f64> = rows[..grid_rows].iter().map(|r| r[0]).collect();
        if on_grid {
            times[grid_rows - 1] = t_end;
        }
        let v = cmd.velocity_at(&times);
        for (i, r) in rows[..grid_rows].iter().enumerate() {
            assert!(
                (r[3] - cmd.acceleration(times[i])).abs() <= 1e-12,
                "{file}: ü row {i}"
            );
            assert!((r[2] - v[i]).abs() <= 1e-12, "{file}: u̇ row {i}");
        }
        // monotone position from 0 to d (u̇ ≥ 0 for these commands)
        assert_eq!(rows[0][1], 0.0);
        assert!(rows.windows(2).all(|w| w[1][1] >= w[0][1] - 1e-15));
        // position: trapezoid of the exported velocity agrees to O(h²)
        let trap: f64 = rows
            .windows(2)
            .map(|w| 0.5 * (w[1][0] - w[0][0]) * (w[0][2] + w[1][2]))
            .sum();
        assert!((trap - d).abs() < 1e-5, "{file}: ∫u̇ = {trap}");
        // the response: the nonlinear simulation at the problem's dt on shared sample times
        let traj = sim::simulate(
            &run.setup.sim_plant,
            &run.setup.sim_ss,
            &cmd,
            true,
            SimOptions {
                dt: 0.01,
                ..run.setup.opts
            },
        )
        .unwrap();
        let scale = traj.states.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
        let step = (rate / 100.0).round() as usize;
        if k != 1 {
            for (j, x) in traj.states.iter().enumerate() {
                let r = &rows[j * step];
                assert!((r[4] - x[0]).abs() <= 1e-8 * scale, "{file}: θ at {}", r[0]);
                assert!(
                    (r[5] - x[1]).abs() <= 1e-8 * scale,
                    "{file}: Σq at {}",
                    r[0]
                );
            }
        }
        assert!((last[4] - traj.final_state[0]).abs() <= 1e-8 * scale);
    }
    assert_eq!(seen, 3);
}

#[test]
fn generic_plants_name_their_coordinates() {
    let text = r#"{"name": "modal-export",
        "plant": {"kind": "modal", "frequencies": [4.0, 9.0, 15.0]},
        "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
        "export": {"rate_hz": 50},
        "designs": [{"label": "s", "smoothness": "smooth", "tau": 1.6}]}"#;
    let problem = load_problem(text).unwrap();
    let run = run_problem_with(&problem, 0, Selection::All).unwrap();
    let dir = tmp("modal");
    psc::internals::report::write_all(&dir, &run, false).unwrap();
    let text = std::fs::read_to_string(dir.join("modal-export-s-trajectory.csv")).unwrap();
    let (header, rows) = rows(&text);
    assert_eq!(
        header,
        "t_s,u_m,u_dot_m_per_s,u_ddot_m_per_s2,x_1,sum_x_2_to_x_3"
    );
    assert!(rows.iter().all(|r| r.len() == 6));
    let t_end = run.result.designs[0].manoeuvre_time.unwrap();
    assert_eq!(rows.last().unwrap()[0], (t_end * 50.0).round() / 50.0);
}

#[test]
fn batches_refuse_a_trajectory_file_another_problem_writes() {
    let problem = |name: &str, export: bool| {
        let e = if export {
            r#", "export": {"rate_hz": 100}"#
        } else {
            ""
        };
        load_problem(&format!(
            r#"{{"name": "{name}", "plant": {{"kind": "modal", "frequencies": [4.0]}},
            "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}}{e},
            "designs": [{{"label": "b", "smoothness": "smooth", "tau": 1.6}}]}}"#
        ))
        .unwrap()
    };
    let loaded =
        |ps: Vec<psc::internals::problem::ValidProblem>| -> Vec<psc::internals::batch::Loaded> {
            ps.into_iter()
                .enumerate()
                .map(|(i, p)| psc::internals::batch::Loaded {
                    label: format!("{i}.json"),
                    path: PathBuf::from(format!("{i}.json")),
                    problem: Ok(p),
                })
                .collect()
        };
    let clash = loaded(vec![problem("a", true), problem("A-b-trajectory", false)]);
    let err = psc::internals::batch::check_collisions(&clash).unwrap_err();
    assert!(err.to_lowercase().contains("a-b-trajectory.csv"), "{err}");
    // without export the names do not meet
    let apart = loaded(vec![problem("a", false), problem("A-b-trajectory", false)]);
    psc::internals::batch::check_collisions(&apart).unwrap();
}

#[test]
fn a_plain_run_prints_the_same_json_without_simulating_the_exports() {
    // `psc run` without --out runs the problem with its `export`s removed (no file is written,
    // so the 100 kHz simulation and its 3.6·10⁵ rows are skipped): what makes that safe is that
    // the printed JSON is byte for byte the one of the problem without `export`. It says on
    // stderr that no file was written.
    let dir = tmp("plain-run");
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(format!(
        "{}/problems/paper-table3.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut v: Value = serde_json::from_str(&base).unwrap();
    let plain = dir.join("plain.json");
    std::fs::write(&plain, v.to_string()).unwrap();
    v["export"] = json!({"rate_hz": 100000});
    let exported = dir.join("exported.json");
    std::fs::write(&exported, v.to_string()).unwrap();
    let a = common::run_ok(&["run", exported.to_str().unwrap()]);
    let b = common::run_ok(&["run", plain.to_str().unwrap()]);
    assert_eq!(a.stdout, b.stdout);
    assert!(common::stderr(&a).contains("written only with --out"));
    // with --out the same export is written and ends at the distance
    let out = dir.join("out");
    common::run_ok(&[
        "run",
        exported.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, rows) =
        rows(&std::fs::read_to_string(out.join("paper-table3-smooth-trajectory.csv")).unwrap());
    assert!(rows.len() > 300_000);
    assert!((rows.last().unwrap()[1] - 0.6).abs() <= 1e-9 * 0.6);
}
