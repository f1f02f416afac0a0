//! Criterion benches of the psc hot paths (see benches/README.md for the numbers and targets).
//!
//! Run: `cargo bench --bench psc` (short: `cargo bench --bench psc -- --warm-up-time 1 --measurement-time 3`).
//! Filter one group: `cargo bench --bench psc -- exact_design`.
//!
//! Every input is built from the paper's plant (Table 1) through the public API; the feasible
//! τ of each exact design is found once with `"tau": "min"` outside the timed loop.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use psc::internals::command::Command;
use psc::internals::design::{
    self, DesignContext, DesignOutcome, DesignSolution, objective_from_spec, rows,
};
use psc::internals::plant::{Plant, TankParams, TankPlant};
use psc::internals::problem::{Smoothness, ValidProblem, load_problem};
use psc::internals::reference::Setup;
use psc::internals::run::{self, prepare};
use psc::internals::search::solve_spec;
use psc::internals::sim::{self, SimOptions};
use std::hint::black_box;

const SMOOTHNESS: [(Smoothness, &str); 3] = [
    (Smoothness::Unsmooth, "unsmooth"),
    (Smoothness::Semismooth, "semismooth"),
    (Smoothness::Smooth, "smooth"),
];

/// The paper's plant with `modes` sloshing modes (design and simulation), one design.
fn problem_json(modes: usize, design: &str) -> String {
    format!(
        r#"{{ "name": "bench",
  "plant": {{ "kind": "suspended_tank",
             "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
             "liquid": {{"depth": 0.025, "density": 1000.0, "damping_ratio": 0.0}},
             "cable_length": 0.3, "gravity": 9.81, "modes": {modes} }},
  "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
  "simulation": {{"modes": {modes}, "dt": 0.01}},
  "designs": [ {design} ] }}"#
    )
}

fn load(modes: usize, design: &str) -> ValidProblem {
    let text = problem_json(modes, design);
    load_problem(&text).unwrap_or_else(|e| panic!("bench problem rejected: {e:?}\n{text}"))
}

fn paper_params(modes: usize) -> TankParams {
    TankParams::paper(modes)
}

/// Smallest feasible τ on the 0.01 s grid of the minimal (square) design.
fn min_tau_design(modes: usize, smooth: &str) -> (Setup, DesignSolution) {
    let p = load(
        modes,
        &format!(r#"{{"label": "d", "smoothness": "{smooth}", "tau": "min"}}"#),
    );
    let setup = prepare(&p).unwrap();
    let out = solve_spec(&setup, &p.designs[0]).unwrap().outcome;
    match out {
        DesignOutcome::Ok(sol) => (setup, sol),
        DesignOutcome::Infeasible { reason, .. } => {
            panic!("n = {modes} {smooth}: no feasible tau: {reason}")
        }
    }
}

/// Exact design (square system, no free degrees) at a fixed feasible τ.
fn exact_design(c: &mut Criterion) {
    let mut g = c.benchmark_group("exact_design");
    for modes in [1usize, 5, 9] {
        for (smoothness, name) in SMOOTHNESS {
            let (setup, sol) = min_tau_design(modes, name);
            let spec = &setup.problem.designs[0];
            let degree = psc::internals::search::design_degree(&setup.plant, spec);
            let objective = objective_from_spec(None);
            let ctx = DesignContext {
                plant: &setup.plant,
                ss: &setup.ss,
                tau: sol.tau,
                degree,
                smoothness,
                limits: &setup.problem.limits,
                stage: psc::internals::design::Stage::Acceleration,
            };
            eprintln!(
                "exact_design n={modes} {name}: tau = {} s, {} coefficients",
                sol.tau,
                degree + 1
            );
            g.bench_function(BenchmarkId::new(name, format!("n{modes}")), |b| {
                b.iter(|| {
                    let out = design::solve_at(black_box(&ctx), objective.as_ref());
                    assert!(matches!(out, DesignOutcome::Ok(_)));
                    out
                })
            });
        }
    }
    g.finish();
}

/// `"tau": "min"` search (n = 1, smooth): the grid scan up to the first feasible τ.
fn tau_min_search(c: &mut Criterion) {
    let p = load(1, r#"{"label": "d", "smoothness": "smooth", "tau": "min"}"#);
    let setup = prepare(&p).unwrap();
    let mut g = c.benchmark_group("tau_min_search");
    g.sample_size(20);
    g.bench_function("n1_smooth", |b| {
        b.iter(|| solve_spec(black_box(&setup), &p.designs[0]))
    });
    g.finish();
}

/// The residual rows R(τ) alone (n = 5, smooth minimal degree, τ = 1.6 s).
fn residual_rows(c: &mut Criterion) {
    let plant = Plant::Tank(TankPlant::new(paper_params(5)));
    let ss = plant.linear().state_space();
    let m = rows::minimal_coefficients(plant.coordinates(), Smoothness::Smooth) - 1;
    let mut g = c.benchmark_group("residual_rows");
    g.bench_function(format!("n5_m{m}"), |b| {
        b.iter(|| rows::residual_rows(black_box(&ss), black_box(1.6), m))
    });
    g.finish();
}

/// The exact LTV rest rows of one stage of a hoisting tank (n = 5, 0.3 → 0.6 m smooth hoist
/// over T = 3.6 s, smooth minimal degree, the acceleration stage [0, 1.6] s): what a hoist-aware
/// design pays per stage and per perturbed plant (README, "What each option costs").
fn ltv_stage_rows(c: &mut Criterion) {
    use psc::internals::design::ltv_rows;
    use psc::internals::plant::hoist::Hoist;
    let plant = Plant::Tank(TankPlant::new(paper_params(5)).with_hoist(Some(Hoist::to(0.6))));
    let hoisted = plant.hoisted(3.6).expect("a hoisting tank");
    let m = rows::minimal_coefficients(plant.coordinates(), Smoothness::Smooth) - 1;
    let mut g = c.benchmark_group("ltv_stage_rows");
    g.bench_function(format!("n5_m{m}"), |b| {
        b.iter(|| ltv_rows::stage_rows(black_box(&hoisted), 0.0, 1.6, m))
    });
    g.finish();
}

/// One full nonlinear manoeuvre (Eq. 18, DOP 5(4), rtol 1e-10, dt 0.01), n = 5 smooth PSC.
fn nonlinear_sim(c: &mut Criterion) {
    let (setup, sol) = min_tau_design(5, "smooth");
    let cmd = sol.command(0.3);
    let traj = sim::simulate(&setup.plant, &setup.ss, &cmd, true, SimOptions::default()).unwrap();
    eprintln!(
        "nonlinear_sim n=5 smooth tau = {}: T = {:.3} s, {} steps, {} rejected",
        sol.tau,
        cmd.duration(),
        traj.steps,
        traj.rejected
    );
    let mut g = c.benchmark_group("nonlinear_sim");
    g.bench_function("n5_smooth", |b| {
        b.iter(|| {
            sim::simulate(
                black_box(&setup.plant),
                &setup.ss,
                black_box(&cmd),
                true,
                SimOptions::default(),
            )
        })
    });
    g.finish();
}

/// Floating-point operations (+, −, ×, ÷) of one DOP853 step attempt on the tank with `n`
/// modes (state dimension 2(n + 1)) under a polynomial stage of degree `m`, counted from the
/// code of `sim::stepper` and `plant::nonlinear` (max and |·| not counted; the per-lane step
/// control, ~10 operations and one `powf`, neither).
fn flops_per_attempt(n: usize, m: usize) -> usize {
    let dim = 2 * (n + 1);
    // Nonzero a_sj of the 12 stage rows of DOP853 (row 12: the eighth-order weights):
    // out = y + Σ (h a_sj) k_j costs terms·(2 dim + 1).
    let stage_terms = [1, 2, 2, 3, 3, 4, 5, 6, 7, 8, 9, 8];
    let stage_sums: usize = stage_terms.iter().map(|t| t * (2 * dim + 1)).sum();
    // The 12 stage times t + c h (11 ×, 12 +); per stage s = (t − t0)/τ, x = 2s − 1, Clenshaw
    // b_j = c_j + α x b_{j+1} − β b_{j+2} over the m + 1 coefficients (5 each), and the sign.
    let forcing = 23 + 12 * (2 + 2 + 5 * (m + 1) + 1);
    // Eq. 18: sin, cos from fdlibm's kernels (34), θ̇² and g s − ü c (4), 15 per mode, r_θ
    // (13) and θ̈ (3).
    let rhs = 12 * (34 + 4 + 15 * n + 13 + 3);
    // Error estimates: per coordinate 2 × 8 multiply-adds, the scale (2), two quotients and
    // their squares summed (4).
    let error = dim * (32 + 2 + 2 + 4);
    stage_sums + forcing + rhs + error
}

/// The nonlinear end-state run of a sweep point (free steps, `sim::integrate_final`) on the
/// n = 5 tank under the minimal smooth PSC: one run alone, and one run's share of a group run
/// side by side (`sim::simulate_final_many`, one tank per lane of the register this CPU has),
/// beside the arithmetic of one run.
fn nonlinear_end_state(c: &mut Criterion) {
    let (setup, sol) = min_tau_design(5, "smooth");
    let cmd = sol.command(0.3);
    let opts = SimOptions::default();
    let (_, steps, rejected) =
        sim::integrate_final_counted(&setup.plant, &setup.ss, &cmd, true, opts).unwrap();
    let m = sol.coefficients.len() - 1;
    let flops = (steps + rejected) * flops_per_attempt(5, m);
    let (width, lanes) = sim::lane_width();
    eprintln!(
        "nonlinear_end_state n=5 smooth tau = {}: degree {m}, {steps} steps + {rejected} rejected, \
         {} flops per attempt, {flops} flops per run; lanes: {width} ({lanes})",
        sol.tau,
        flops_per_attempt(5, m)
    );
    let mut g = c.benchmark_group("nonlinear_end_state");
    g.bench_function("n5_smooth_one", |b| {
        b.iter(|| {
            sim::integrate_final(
                black_box(&setup.plant),
                &setup.ss,
                black_box(&cmd),
                true,
                opts,
            )
        })
    });
    let points: Vec<_> = (0..lanes)
        .map(|_| (&setup.plant, &setup.ss, true))
        .collect();
    g.throughput(criterion::Throughput::Elements(lanes as u64));
    g.bench_function(format!("n5_smooth_side_by_side_{width}"), |b| {
        b.iter(|| sim::simulate_final_many(black_box(&points), black_box(&cmd), opts))
    });
    g.finish();
}

/// `run_problem` on problems/paper-table3.json (three τ scans, checks, TORB, metrics).
fn run_problem_table3(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json");
    let text = std::fs::read_to_string(path).expect("problems/paper-table3.json");
    let problem = load_problem(&text).expect("paper-table3.json is valid");
    let mut g = c.benchmark_group("run_problem");
    g.sample_size(10);
    g.bench_function("paper_table3", |b| {
        b.iter(|| run::run_problem(black_box(&problem)))
    });
    g.finish();
}

/// Robust objectives: n = 5, 8 extra degrees, smooth, τ = 1.6 s, one SOCP/LP/QP design each
/// (`solve_spec`, exchange rounds included): the designs of problems/robust-vs-minimal-hw01.json
/// except the minimal one, read from the committed file.
fn robust_objectives(c: &mut Criterion) {
    let mut g = c.benchmark_group("robust_design");
    g.sample_size(50);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/robust-vs-minimal-hw01.json"
    );
    let p = load_problem(&std::fs::read_to_string(path).expect("robust-vs-minimal-hw01.json"))
        .expect("robust-vs-minimal-hw01.json is valid");
    let setup = prepare(&p).unwrap();
    for spec in p.designs.iter().filter(|d| d.objective.is_some()) {
        let name = spec.label.as_str();
        let out = solve_spec(&setup, spec).unwrap().outcome;
        match &out {
            DesignOutcome::Ok(s) => eprintln!(
                "robust_design {name} ({}): ok, objective value {:?}, clarabel {:?}",
                objective_from_spec(spec.objective.as_ref()).name(),
                s.objective_value,
                s.solver.as_ref().map(|r| (&r.status, r.iterations))
            ),
            DesignOutcome::Infeasible { reason, .. } => {
                eprintln!("robust_design {name}: INFEASIBLE ({reason}); timing the failure path")
            }
        }
        g.bench_function(format!("n5_extra8_smooth_tau1.6/{name}"), |b| {
            b.iter(|| solve_spec(black_box(&setup), spec))
        });
    }
    g.finish();
}

/// Figure-11 style robustness sweep: one n = 5 smooth design simulated (nonlinear) on 61
/// depths (±30 %) and 61 cable lengths (±50 %), plant construction and Vib.Amp included,
/// 2 × 61 simulations in parallel with rayon.
fn figure11_sweep(c: &mut Criterion) {
    use rayon::prelude::*;
    let (_, sol) = min_tau_design(5, "smooth");
    let cmd = sol.command(0.3);
    let cases: Vec<TankParams> = (0..61)
        .map(|k| {
            let f = -0.3 + 0.6 * k as f64 / 60.0;
            let mut p = paper_params(5);
            p.depth *= 1.0 + f;
            p
        })
        .chain((0..61).map(|k| {
            let f = -0.5 + 1.0 * k as f64 / 60.0;
            let mut p = paper_params(5);
            p.cable_length *= 1.0 + f;
            p
        }))
        .collect();
    let sweep = |cases: &[TankParams], cmd: &Command| -> Vec<f64> {
        cases
            .par_iter()
            .map(|p| {
                let plant = Plant::Tank(TankPlant::new(p.clone()));
                let ss = plant.linear().state_space();
                let traj = sim::simulate(&plant, &ss, cmd, true, SimOptions::default()).unwrap();
                sim::vib_amp(&plant, &traj.final_state)
            })
            .collect()
    };
    let v = sweep(&cases, &cmd);
    let worst = v.iter().cloned().fold(0.0f64, f64::max);
    eprintln!(
        "figure11_sweep: {} simulations on {} rayon threads, worst Vib.Amp {worst:.3e}",
        v.len(),
        rayon::current_num_threads()
    );
    let mut g = c.benchmark_group("figure11_sweep");
    g.sample_size(10);
    g.bench_function("2x61_n5_smooth", |b| {
        b.iter(|| sweep(black_box(&cases), black_box(&cmd)))
    });
    g.finish();
}

/// `psc batch problems` without the file writing: every problem of problems/, in parallel
/// (rayon, as the batch runs them), result JSON rendered.
fn batch_problems(c: &mut Criterion) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/problems");
    let files =
        psc::internals::batch::collect_files(&[std::path::PathBuf::from(dir)]).expect("problems/");
    let problems: Vec<_> = files
        .iter()
        .map(|f| load_problem(&std::fs::read_to_string(f).unwrap()).expect("problems/ are valid"))
        .collect();
    let mut g = c.benchmark_group("batch");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(60));
    g.bench_function("problems", |b| {
        b.iter(|| {
            use rayon::prelude::*;
            problems
                .par_iter()
                .map(|p| {
                    psc::internals::report::to_json(&run::run_problem(p).unwrap(), false)
                        .unwrap()
                        .len()
                })
                .sum::<usize>()
        })
    });
    g.finish();
}

/// `psc run problems/frontier-hw01.json` without the file writes: the frontier of 15 τ × 6
/// families (minimal + five robust objectives, n = 5), each point designed, simulated, checked
/// and given its two 61-point sweep widths, beside the problem's own designs, ZV/ZVD/EI and
/// their sweeps.
fn frontier(c: &mut Criterion) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/frontier-hw01.json"
    ))
    .unwrap();
    let p = load_problem(&text).unwrap();
    let r = run::run_problem(&p).unwrap();
    let f = r.frontier.as_ref().unwrap();
    eprintln!(
        "frontier: {} families × {} τ, {} points with a command, on {} rayon threads",
        f.families.len(),
        f.taus.len(),
        psc::internals::frontier::commanded_points(f).len(),
        rayon::current_num_threads()
    );
    let mut g = c.benchmark_group("frontier");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(40));
    g.bench_function("hw01_15tau_6families_2x61", |b| {
        b.iter(|| run::run_problem(black_box(&p)).unwrap())
    });
    g.finish();
}

/// Monte Carlo robustness (`robustness.monte_carlo`) of the n = 5 smooth minimal PSC at τ = 1.6 s
/// on 2000 random plants (the issue's distributions: depth normal 10 %, cable uniform ±20 %,
/// damping uniform [0, 0.02]): `plan` = the draws, 2000 plants and TORB simulated on each
/// (`SweepPlan::new`); `evaluate` = the design simulated on all 2000 and the statistics. Both
/// in parallel with rayon.
fn monte_carlo(c: &mut Criterion) {
    let mut p = load(5, r#"{"label": "d", "smoothness": "smooth", "tau": 1.6}"#).into_inner();
    p.robustness = Some(
        serde_json::from_str(
            r#"{"tolerance_pct": 5.0, "monte_carlo": {"samples": 2000, "seed": 7,
                "depth": {"normal": 0.10}, "cable_length": {"uniform": 0.20},
                "damping_ratio": {"uniform": [0.0, 0.02]}}}"#,
        )
        .unwrap(),
    );
    let p = ValidProblem::new(p).unwrap();
    let setup = prepare(&p).unwrap();
    let out = solve_spec(&setup, &p.designs[0]).unwrap().outcome;
    let DesignOutcome::Ok(sol) = out else {
        panic!("tau = 1.6 s is feasible")
    };
    let cmd = sol.command(0.3);
    let spec = p.robustness.clone().unwrap();
    let plan = psc::internals::robustness::SweepPlan::new(&setup, &spec).unwrap();
    let m = plan.evaluate(&cmd).unwrap().monte_carlo.unwrap();
    eprintln!(
        "monte_carlo: {} samples on {} rayon threads, within 5%: {} (p95 {:.2}%)",
        m.samples,
        rayon::current_num_threads(),
        m.within_tolerance,
        m.p95
    );
    let mut g = c.benchmark_group("monte_carlo");
    g.sample_size(10);
    g.bench_function("n5_smooth_2000/plan", |b| {
        b.iter(|| {
            psc::internals::robustness::SweepPlan::new(black_box(&setup), black_box(&spec)).unwrap()
        })
    });
    g.bench_function("n5_smooth_2000/evaluate", |b| {
        b.iter(|| plan.evaluate(black_box(&cmd)).unwrap())
    });
    g.finish();
}

criterion_group!(
    benches,
    frontier,
    batch_problems,
    exact_design,
    tau_min_search,
    residual_rows,
    ltv_stage_rows,
    nonlinear_sim,
    nonlinear_end_state,
    run_problem_table3,
    robust_objectives,
    figure11_sweep,
    monte_carlo
);
criterion_main!(benches);
