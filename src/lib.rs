//! psc — polynomial shaped commands for multi-mode systems (Alshaya & Almujarrab 2021).
//!
//! Pipeline: [`problem`] (JSON schema + validation) → [`plant`] (tank model, linear and
//! nonlinear equations, modal data) → [`design`] (rows, objectives, convex program, τ search)
//! → [`command`] (basis, profile, manoeuvre, baselines) → [`sim`] (integrator, metrics) →
//! [`robustness`] (sweeps, widths) → [`report`] (JSON, Markdown, CSV, SVG) → [`cli`].

// Index loops mirror the paper's sums (Σ_i m_i l_i …) and keep several arrays in step.
#![allow(clippy::needless_range_loop)]

pub mod cli;
pub mod command;
pub mod design;
pub mod error;
pub mod plant;
pub mod problem;
pub mod report;
pub mod robustness;
pub mod run;
pub mod sim;
