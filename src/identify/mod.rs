//! Identification from a measured record (`psc identify`): the modes of a free decay
//! ([`decay`]), or the physical parameters of a problem's tank by psc's own simulator
//! ([`greybox`]), each with 95 % intervals, so that the band of a robust design comes from the
//! rig rather than a guess.
//!
//! - [`record`]: the CSV and its checks (row and column of every refusal);
//! - [`spectrum`]: the matrix pencil start, the power spectrum, and the half-power and
//!   log-decrement damping estimates (independent routes, and the warning about peak/√2);
//! - [`lm`]: the Levenberg–Marquardt solver both fits use;
//! - [`decay`]: the sum of damped sinusoids, K by `--modes` or BIC.
//!
//! Pure computation: the caller reads the files and writes the outputs. Uses `plant`, `sim`,
//! `command`, `problem` and (to design the command a grey-box record names) `run`; nothing in
//! the design path uses it.

pub mod decay;
pub mod greybox;
pub mod lm;
pub mod record;
pub mod spectrum;

use crate::error::InputError;
use decay::{DecayFit, MIN_SAMPLES_PER_PERIOD, fit_decay};
use record::{Record, TIME_COLUMN, parse_record};
use serde::Serialize;

/// Columns of an export that are inputs, never free-decay signals.
pub const INPUT_COLUMNS: [&str; 3] = ["u_m", "u_dot_m_per_s", "u_ddot_m_per_s2"];

/// What a free-decay identification fits.
#[derive(Debug, Clone, Default)]
pub struct DecayOptions {
    /// Signal columns (default: every column but `t_s` and the input columns).
    pub signals: Vec<String>,
    /// First retained time (s).
    pub from: Option<f64>,
    /// Last retained time (s).
    pub to: Option<f64>,
    /// K, or `None` for BIC.
    pub modes: Option<usize>,
}

/// The retained window of the record.
#[derive(Debug, Clone, Serialize)]
pub struct Window {
    /// Retained samples.
    pub samples: usize,
    /// Mean sample step (s).
    pub dt_s: f64,
    /// First retained time: amplitudes and phases refer to it (s).
    pub t_first_s: f64,
    /// Last retained time (s).
    pub t_last_s: f64,
}

/// One signal's free-decay fit.
#[derive(Debug, Clone, Serialize)]
pub struct SignalFit {
    /// The column.
    pub column: String,
    /// How K was chosen: `"given"` or `"bic"`.
    pub modes_chosen_by: &'static str,
    /// The fit.
    #[serde(flatten)]
    pub fit: DecayFit,
    /// The retained samples (for the plot).
    #[serde(skip)]
    pub y: Vec<f64>,
}

/// The result of `psc identify RECORD.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct FreeDecay {
    /// `"free_decay"`.
    pub kind: &'static str,
    /// The retained window.
    pub window: Window,
    /// One fit per signal, in the order asked.
    pub signals: Vec<SignalFit>,
    /// A `modal` plant from the first signal's modes (ω_n, ζ), ready for a problem file
    /// (`participation` left out: see `note`).
    pub modal_plant: serde_json::Value,
    /// What the fragment lacks.
    pub note: &'static str,
    /// The retained times (for the plot).
    #[serde(skip)]
    pub t: Vec<f64>,
}

/// What `psc identify` found.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Identified {
    /// Modes of a free decay.
    FreeDecay(FreeDecay),
    /// Tank parameters by the grey-box fit.
    GreyBox(greybox::GreyBox),
}

/// The note on the modal fragment.
pub const PARTICIPATION_NOTE: &str = "a free decay gives frequencies and damping, not the participation factors B of the input: the fragment leaves participation at its default (1 per mode); set it from the rig's forced response or use the grey-box route (--plant)";

/// The signals to fit: those given, else every non-input column.
fn signal_names(r: &Record, given: &[String]) -> Vec<String> {
    if !given.is_empty() {
        return given.to_vec();
    }
    r.names
        .iter()
        .filter(|n| n.as_str() != TIME_COLUMN && !INPUT_COLUMNS.contains(&n.as_str()))
        .cloned()
        .collect()
}

/// Identifies the modes of a free decay in the record `text` (CSV); every refusal names the
/// row and/or column.
pub fn identify_free_decay(text: &str, opts: &DecayOptions) -> Result<FreeDecay, InputError> {
    let required: Vec<&str> = opts.signals.iter().map(String::as_str).collect();
    let r = parse_record(text, &required, record::MIN_ROWS)?;
    let names = signal_names(&r, &opts.signals);
    if names.is_empty() {
        return Err(InputError::new(
            "columns",
            r.names.join(","),
            "the record has no signal column besides t_s and the inputs (name one with --signal)",
        ));
    }
    if let Some(k) = opts.modes
        && !(1..=decay::MAX_MODES).contains(&k)
    {
        return Err(InputError::new(
            "--modes",
            k.to_string(),
            format!("must be 1 to {}", decay::MAX_MODES),
        ));
    }
    let (a, b) = r.window(opts.from, opts.to)?;
    let t = r.t[a..b].to_vec();
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let span = t[t.len() - 1] - t[0];
    let mut signals = Vec::new();
    for name in &names {
        let y = r.column(name)?[a..b].to_vec();
        let col = || format!("column {name}");
        let (lo, hi) = y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        if hi - lo <= 1e-12 * hi.abs().max(lo.abs()) {
            return Err(InputError::new(
                col(),
                lo.to_string(),
                "is constant over the retained rows: nothing decays",
            ));
        }
        let fit = fit_decay(&t, &y, opts.modes)
            .map_err(|e| InputError::new(col(), "", format!("cannot be fitted: {e}")))?;
        for (k, m) in fit.modes.iter().enumerate() {
            let z = m.damping_ratio.value;
            if !(z > 0.0 && z < 1.0) {
                return Err(InputError::new(
                    col(),
                    format!("ζ = {z}"),
                    format!(
                        "mode {} ({:.4} Hz) is not a decaying oscillation (0 < ζ < 1): is the record a free decay?",
                        k + 1,
                        m.f_n_hz.value
                    ),
                ));
            }
        }
        let fastest = fit.modes.last().map_or(0.0, |m| m.f_d_hz.value);
        let per_period = 1.0 / (fastest * dt);
        if per_period < MIN_SAMPLES_PER_PERIOD {
            return Err(InputError::new(
                col(),
                format!("{per_period:.1} samples per period"),
                format!(
                    "the fastest mode ({fastest:.4} Hz) needs at least {MIN_SAMPLES_PER_PERIOD} samples per period: sample at ≥ {:.4} Hz",
                    MIN_SAMPLES_PER_PERIOD * fastest
                ),
            ));
        }
        let slowest = fit.modes.first().map_or(0.0, |m| m.f_d_hz.value);
        if span * slowest < 1.0 {
            return Err(InputError::new(
                col(),
                format!("{span} s"),
                format!(
                    "the retained record is shorter than one period of its slowest mode ({slowest:.4} Hz, {:.4} s)",
                    1.0 / slowest
                ),
            ));
        }
        signals.push(SignalFit {
            column: name.clone(),
            modes_chosen_by: if opts.modes.is_some() { "given" } else { "bic" },
            fit,
            y,
        });
    }
    let first = &signals[0].fit.modes;
    Ok(FreeDecay {
        kind: "free_decay",
        window: Window {
            samples: t.len(),
            dt_s: dt,
            t_first_s: t[0],
            t_last_s: t[t.len() - 1],
        },
        modal_plant: serde_json::json!({
            "kind": "modal",
            "frequencies": first.iter().map(|m| m.omega_n_rad_per_s.value).collect::<Vec<_>>(),
            "damping_ratios": first.iter().map(|m| m.damping_ratio.value).collect::<Vec<_>>(),
        }),
        note: PARTICIPATION_NOTE,
        signals,
        t,
    })
}
