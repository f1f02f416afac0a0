//! psc — polynomial shaped commands for multi-mode systems (Alshaya & Almujarrab 2021).
//!
//! # Architecture
//!
//! The modules in data-path order; each may use only those above it (a DAG, no cycles), and
//! nothing above [`files`] touches the file system or knows about the command line.
//!
//! | module | holds |
//! |---|---|
//! | [`interrupt`] | the process-wide cancel flag (Ctrl-C from Python) and progress counters |
//! | [`numeric`] | small shared helpers (`max_abs`) |
//! | [`error`] | `InputError`: the JSON path, the value found and what is allowed |
//! | [`problem`] | the problem-file schema (SI units), strict parsing with JSON paths, the rules |
//! | [`plant`] | tank model (Eq. 26), M, C, K, B (Eq. 19), modes (Eq. 2), the nonlinear Eq. 18 |
//! | [`command`] | the Legendre basis and its exact integrals, manoeuvre pieces (Eq. 24), TORB, classical shapers |
//! | [`design`] | exact residual rows, `objectives/` (one file each), `program/` (clarabel and the warm-start active-set solver), the τ grid |
//! | [`sim`] | DOP853 integrator, Eq. 25 and the envelope amplitude, metrics |
//! | [`reference`](mod@reference) | TORB and the step reference of every Vib%, perturbed plants, the per-problem `Setup` |
//! | [`robustness`] | sweeps and grids of Vib%, insensitivity widths, Monte Carlo statistics (`robustness/monte_carlo.rs`) |
//! | [`bounds`] | input bounds that need the built plant (stiffness, dimensionless scales) |
//! | [`search`] | the τ policy: fixed, `"min"`, `"exact_min"` (bisection to 1e-9 s), `scan`, `width_target` |
//! | [`result`] | the result JSON contract (plain data) |
//! | [`model`] | the typed model between the stages (`SolvedDesign`, `SolvedProblem`: the commands themselves, enums for objective and basis); the result contract is built from it at the edge |
//! | [`frontier`] | the time–robustness frontier: Pareto sets, shortest times, which points carry units |
//! | [`shard`] | which work units a shard computes, the shard file, its fingerprint and merge checks |
//! | [`study`] | studies as one trait (the robustness block, the frontier): work units, assembly, files; the one output-file registry |
//! | [`run`] | one problem from spec to result and the simulated responses (orchestration only) |
//! | [`identify`] | modes (free decay) and tank parameters (grey-box) from a measured record, with 95 % intervals; its own Levenberg–Marquardt (uses `plant`, `sim`, `command`, `problem`, and `run` to design a named command; nothing in the design path uses it) |
//! | [`files`] | capped reads, durable atomic writes, the output folder's manifest |
//! | [`report`] | JSON, Markdown, CSV and SVG renderings of a run (figures draw its `run::Responses`); sampled trajectories (`export`) |
//! | [`batch`] | many problem files: collisions, isolated runs, outputs, shard and merge |
//! | [`cli`] | argument parsing (clap) and dispatch |
//!
//! Where a change goes: a new objective is a file in `design/objectives/` implementing
//! `Objective` plus a variant of `problem::ObjectiveSpec`; a new plant kind is a `problem::PlantSpec`
//! variant and a `plant::Plant` variant (M, C, K, B and, if it has one, its nonlinear
//! right-hand side); a new shaper is a `command::shapers::ShaperKind`. A new output format is
//! 2 files: a variant of `study::OutputFile` (its file name, once: `report::render_all` writes
//! it and batches refuse collisions from the same registry; a per-problem CSV names its
//! `table` and so reaches the binding's `to_dataframe`) and its renderer in `report/` with its
//! arm in `report::render` (`report/mod.rs`). A new study is about 6 files: its problem field
//! and rules (`problem/mod.rs`, `problem/validate.rs`), an implementation of `study::Study`
//! listed in `study::studies` (which commands it evaluates, how many work units each, how to
//! evaluate them and assemble merged unit values, which `OutputFile`s it writes), where its
//! output is held and written (`model.rs`, `result.rs`) and its renderers (`report/`); the
//! run, shards, `psc merge`, the binding's tables and the batch's collision check loop over
//! the studies and need no change. A new perturbation inside the robustness block (one more
//! kind of sweep per command) is instead a part of `robustness::SweepShape` (its units and
//! assembly, `robustness.rs`), its field of `RobustnessOut`, its caps in `bounds.rs` and its
//! renderers.
//!
//! ```
//! // The paper's Table 3 unsmooth command: n = 1, smallest manoeuvre time on the 0.01 s grid.
//! let problem = psc::problem::load_problem(r#"{
//!     "name": "table3",
//!     "plant": {"kind": "suspended_tank",
//!               "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
//!               "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 1},
//!     "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
//!     "designs": [{"label": "unsmooth", "smoothness": "unsmooth", "tau": "min"}]
//! }"#).unwrap();
//! let result = psc::run::run_problem(&problem).unwrap();
//! let d = &result.designs[0];
//! assert_eq!(d.status, psc::result::DesignStatus::Ok);
//! assert!((d.manoeuvre_time.unwrap() - 3.32).abs() < 1e-9);
//! let a = d.coefficients.as_ref().unwrap(); // monomial a_k, t in s (output only)
//! assert!((a[0] - 0.8596).abs() < 1e-4 && (a[4] - 8.769).abs() < 2e-3);
//! ```

// Index loops mirror the paper's sums (Σ_i m_i l_i …) and keep several arrays in step.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

pub mod batch;
pub mod bounds;
pub mod cli;
pub mod command;
pub mod design;
pub mod error;
pub mod files;
pub mod frontier;
pub mod identify;
pub mod interrupt;
pub mod model;
pub mod numeric;
pub mod plant;
pub mod problem;
pub mod reference;
pub mod report;
pub mod result;
pub mod robustness;
pub mod run;
pub mod search;
pub mod shard;
pub mod sim;
pub mod study;
