//! psc — polynomial shaped commands for multi-mode systems (Alshaya & Almujarrab 2021).
//!
//! Pipeline: [`problem`] (JSON schema + validation) → [`plant`] (tank model, linear and
//! nonlinear equations, modal data) → [`design`] (rows, objectives, convex program, τ search)
//! → [`command`] (basis, profile, manoeuvre, baselines) → [`sim`] (integrator, metrics) →
//! [`robustness`] (sweeps, widths) → [`report`] (JSON, Markdown, CSV, SVG) → [`cli`].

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

pub mod batch;
pub mod bounds;
pub mod cli;
pub mod command;
pub mod design;
pub mod error;
pub mod files;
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
