//! psc — polynomial shaped commands for multi-mode systems (Alshaya & Almujarrab 2021).
//!
//! # Architecture
//!
//! The modules in data-path order; each uses only modules above it, so the graph has no
//! cycle, and nothing above [`files`] touches the file system or knows about the command
//! line (`tests/architecture.rs` checks all three, and that this table is the README's).
//!
//! | module | holds |
//! |---|---|
//! | [`interrupt`](internals::interrupt) | the process-wide cancel flag (Ctrl-C from Python) and progress counters |
//! | [`numeric`](internals::numeric) | small shared helpers (`max_abs`), fdlibm's sin/cos kernels (`sin_cos`, one value or a lane vector), so that the digits of a swing angle do not depend on the platform's libm, and `numeric/lanes.rs`: the SIMD lane types (AVX-512, AVX, portable) and their run-time dispatch, the one module that uses `std::arch` |
//! | [`error`](internals::error) | `Error`, what a run fails with: `Input` (`InputError`: the JSON path, the value found and what is allowed), `Simulation` (`SimError`), `Io` (the path and the OS error), `Internal` |
//! | [`problem`](internals::problem) | the problem-file schema (SI units), strict parsing with JSON paths, the rules |
//! | [`plant`](internals::plant) | everything that differs by plant kind (`PlantKind`, one file per kind): tank model (Eq. 26), M, C, K, B (Eq. 19), modes (Eq. 2), the nonlinear Eq. 18 |
//! | [`command`](internals::command) | the Legendre basis and its exact integrals, manoeuvre pieces (Eq. 24), TORB, classical shapers |
//! | [`design`](internals::design) | exact residual rows, `objectives/` (one file each), `program/` (clarabel and the warm-start active-set solver), the τ grid |
//! | [`sim`](internals::sim) | DOP853 integrator, Eq. 25 and the envelope amplitude, metrics |
//! | [`reference`](internals::reference) | TORB and the step reference of every Vib%, perturbed plants, the per-problem `Setup` |
//! | [`robustness`](internals::robustness) | sweeps and grids of Vib%, insensitivity widths, Monte Carlo statistics (`robustness/monte_carlo.rs`) |
//! | [`bounds`](internals::bounds) | input bounds that need the built plant (stiffness, dimensionless scales) |
//! | [`result`](internals::result) | the result JSON contract (plain data) |
//! | [`search`](internals::search) | the τ policy: fixed, `"min"`, `"exact_min"` (bisection to 1e-9 s), `scan`, `width_target` |
//! | [`frontier`](internals::frontier) | the time–robustness frontier: Pareto sets, shortest times, which points carry units |
//! | [`model`](internals::model) | the typed model between the stages (`SolvedDesign`, `SolvedProblem`: the commands themselves, enums for objective and basis); the result contract is built from it at the edge |
//! | [`files`](internals::files) | capped reads, durable atomic writes, the output folder's manifest |
//! | [`shard`](internals::shard) | which work units a shard computes, the shard file, its fingerprint and merge checks |
//! | [`study`](internals::study) | studies as one trait (the robustness block, the frontier): work units, assembly, files; the one output-file registry |
//! | [`run`](internals::run) | one problem from spec to result and the simulated responses (orchestration only) |
//! | [`identify`](internals::identify) | modes (free decay) and tank parameters (grey-box) from a measured record, with 95 % intervals; its own Levenberg–Marquardt (uses `plant`, `sim`, `command`, `problem`, and `run` to design a named command; nothing in the design path uses it) |
//! | [`report`](internals::report) | JSON, Markdown, CSV and SVG renderings of a run (figures draw its `run::Responses`); sampled trajectories (`export`) |
//! | [`batch`](internals::batch) | many problem files: collisions, isolated runs, outputs, shard and merge |
//! | [`cli`](internals::cli) | argument parsing (clap) and dispatch |
//!
//! Where a change goes: a new objective adds one file in `design/objectives/` implementing
//! `Objective` and touches three: its `problem::ObjectiveSpec` variant (`problem/mod.rs`), its
//! rules (`problem/validate/designs.rs`) and its arm in `objective_from_spec`
//! (`design/objectives/mod.rs`), plus `bounds.rs` if it costs more than one solve; a new plant kind touches three files
//! and adds one: its `problem::PlantSpec` variant (`problem/mod.rs`), its validation
//! (`problem/validate/plant.rs`), one new file under `plant/` implementing `plant::PlantKind` (its
//! parameters and perturbations, M, C, K, B (at t), its nonlinear right-hand side if it has one,
//! amplitude weights, summary, labels, baselines' damping) and one line each in `plant/mod.rs`
//! (the `Plant` variant, `each_kind!`, `into_plant!`, `Plant::from_spec`) — nothing outside `plant/` matches on
//! the kind (`tests/architecture_plant.rs` checks it); a new shaper touches two files: its `command::shapers::ShaperKind` variant with its impulses (`command/shapers.rs`) and its name in `problem::BASELINE_NAMES` (`problem/mod.rs`). A new output format is
//! 2 files: a variant of `study::OutputFile` (its file name, once: `report::write_all` writes
//! it and batches refuse collisions from the same registry; a per-problem CSV names its
//! `table` and so reaches the binding's `to_dataframe`) and its renderer in `report/` with its
//! arm in `report::render` (`report/mod.rs`). A new study is about 6 files: its problem field
//! and rules (`problem/mod.rs`, `problem/validate/`), an implementation of `study::Study`
//! listed in `study::studies` (which commands it evaluates, how many work units each, how to
//! evaluate them and assemble merged unit values, which `OutputFile`s it writes), where its
//! output is held and written (`model.rs`, `result.rs`) and its renderers (`report/`); the
//! run, shards, `psc merge`, the binding's tables and the batch's collision check loop over
//! the studies and need no change. A new perturbation inside the robustness block (one more
//! kind of sweep per command) is instead a part of `robustness::SweepShape` (its units and
//! assembly, `robustness.rs`), its field of `RobustnessOut`, its caps in `bounds.rs` and its
//! renderers.
//!
//! # Use from Rust
//!
//! [`prelude`] holds what a program needs: load (and validate) a problem, run it, read the
//! result. This example is the README's (a test checks that the two are the same text):
//!
//! ```rust
//! use psc::prelude::*;
//!
//! fn main() -> Result<(), Error> {
//!     // The paper's Table 3 unsmooth command: n = 1, smallest manoeuvre time on the 0.01 s grid.
//!     let problem: ValidProblem = load_problem(
//!         r#"{
//!         "name": "table3",
//!         "plant": {"kind": "suspended_tank",
//!                   "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
//!                   "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 1},
//!         "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
//!         "designs": [{"label": "unsmooth", "smoothness": "unsmooth", "tau": "min"}]
//!     }"#,
//!     )?;
//!     let result: ProblemResult = run_problem(&problem)?;
//!     let d: &DesignResult = &result.designs[0];
//!     assert_eq!(d.status, DesignStatus::Ok);
//!     assert!((d.manoeuvre_time.unwrap() - 3.32).abs() < 1e-9); // T = τ + d/v_f (s)
//!     let a = d.coefficients.as_ref().unwrap(); // monomial a_k, t in s (output only)
//!     assert!((a[0] - 0.8596).abs() < 1e-4 && (a[4] - 8.769).abs() < 2e-3);
//!
//!     // To change a loaded problem, take it out, edit it, and validate it again.
//!     let mut edited: Problem = problem.into_inner();
//!     edited.limits.distance = 0.09; // shorter than v_f²/a_max = 0.1 m
//!     let e: InputError = ValidProblem::new(edited).unwrap_err();
//!     assert_eq!(e.path, "limits.max_velocity");
//!     Ok(())
//! }
//! ```

// Index loops mirror the paper's sums (Σ_i m_i l_i …) and keep several arrays in step.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

/// Declares psc's modules (those of the table above, in name order), hidden at the crate root
/// where psc's own code names them (`crate::plant`), and re-exports each in `internals`.
macro_rules! modules {
    ($($name:ident),* $(,)?) => {
        $(#[doc(hidden)] pub mod $name;)*
        /// The modules themselves, for psc's own integration tests, benches and Python binding (and
        /// for anyone who needs more than [`prelude`]): not a stable interface. Each is the module of
        /// the table above, e.g. `psc::internals::plant`. (The modules are also declared at the crate
        /// root, hidden, because `crate::plant` is how psc's own code names them; code outside the
        /// crate goes through `psc::prelude` or this module, which `tests/architecture.rs` checks.)
        #[doc(hidden)]
        pub mod internals {
            $(pub use crate::$name;)*
        }
    };
}

modules!(
    batch, bounds, cli, command, design, error, files, frontier, identify, interrupt, model,
    numeric, plant, problem, reference, report, result, robustness, run, search, shard, sim, study,
);

/// What a Rust program needs: [`load_problem`](problem::load_problem) (parse and validate),
/// [`ValidProblem`](problem::ValidProblem), [`run_problem`](run::run_problem), the result
/// types it reads and the input error. Everything else stays in its module.
pub mod prelude {
    pub use crate::error::{Error, InputError};
    pub use crate::problem::{Problem, ValidProblem, load_problem};
    pub use crate::result::{
        BaselineResult, DesignResult, DesignStatus, MetricsOut, ProblemResult,
    };
    pub use crate::run::run_problem;
}
