//! psc — polynomial shaped commands for multi-mode systems (Alshaya & Almujarrab 2021).
//!
//! Pipeline: [`problem`] (JSON schema + validation) → [`plant`] (tank model, linear and
//! nonlinear equations, modal data) → [`design`] (rows, objectives, convex program, τ search)
//! → [`command`] (basis, profile, manoeuvre, baselines) → [`sim`] (integrator, metrics) →
//! [`robustness`] (sweeps, widths) → [`report`] (JSON, Markdown, CSV, SVG) → [`cli`].

pub mod error;
pub mod problem;
