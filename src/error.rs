//! Error types shared by every module: [`Error`], what a run can fail with (bad input, a
//! simulation that cannot be completed, the file system, a bug in psc), and its parts
//! [`InputError`] (the JSON path, the value found and what is allowed) and [`SimError`].

use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input: names the JSON path, the value found and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// JSON path, e.g. `plant.liquid.depth` or `designs[2].tau`.
    pub path: String,
    /// The offending value as written (JSON text), or empty when the field is missing.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl InputError {
    /// An error at `path` with the `value` found and what is `allowed`.
    pub fn new(
        path: impl Into<String>,
        value: impl Into<String>,
        allowed: impl Into<String>,
    ) -> Self {
        InputError {
            path: path.into(),
            value: value.into(),
            allowed: allowed.into(),
        }
    }
}

/// `path = value: allowed`, or `path: allowed` without a value.
///
/// ```
/// let e = psc::internals::error::InputError::new("limits.distance", "-1", "must be > 0");
/// assert_eq!(e.to_string(), "limits.distance = -1: must be > 0");
/// assert_eq!(psc::internals::error::InputError::new("plant", "", "is missing").to_string(), "plant: is missing");
/// ```
impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.value.is_empty() {
            write!(f, "{}: {}", self.path, self.allowed)
        } else {
            write!(f, "{} = {}: {}", self.path, self.value, self.allowed)
        }
    }
}

impl std::error::Error for InputError {}

/// Most integrator steps (accepted and rejected) of one simulation. Validation bounds
/// ρ̄·T (the stiffness of the manoeuvre) so that accepted problems stay far below it.
pub(crate) const MAX_STEPS: usize = 2_000_000;

/// Most output samples T/dt of one simulation (validation keeps TORB's T/dt ≤
/// `problem::MAX_TORB_SAMPLES`, far below this even for the longest shaper).
pub(crate) const MAX_SAMPLES: usize = 10_000_000;

/// Why a simulation stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// More than `MAX_STEPS` steps before the end of the command.
    TooManySteps {
        /// Where it stopped (s).
        t: f64,
    },
    /// The state or the step size stopped being finite.
    NonFinite {
        /// Where it stopped (s).
        t: f64,
    },
    /// T/dt output samples exceed `MAX_SAMPLES`.
    TooManySamples {
        /// T/dt.
        samples: f64,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::TooManySteps { t } => write!(
                f,
                "the simulation needed more than {MAX_STEPS} integrator steps (stopped at t = {t} s): the plant is too stiff for this manoeuvre"
            ),
            SimError::TooManySamples { samples } => write!(
                f,
                "the command needs {samples} output samples T/dt, more than {MAX_SAMPLES}"
            ),
            SimError::NonFinite { t } => write!(
                f,
                "the simulation stopped being finite at t = {t} s (the plant's scales overflow f64)"
            ),
        }
    }
}

impl std::error::Error for SimError {}

/// Why psc produced no result: every failure of a run, each kind with its own data (the
/// command line's exit code and the Python binding's exception class follow the kind).
///
/// ```
/// use psc::internals::error::{Error, InputError, SimError};
/// let e: Error = InputError::new("limits.distance", "-1", "must be > 0").into();
/// assert_eq!(e.to_string(), "limits.distance = -1: must be > 0");
/// let e: Error = SimError::NonFinite { t: 0.5 }.into();
/// assert!(e.to_string().starts_with("cannot be simulated: the simulation stopped being finite at t = 0.5 s"));
/// let io = std::io::Error::new(std::io::ErrorKind::PermissionDenied, "denied");
/// let e = Error::io("out/SUMMARY.md", "cannot write", &io);
/// assert_eq!(e.to_string(), "out/SUMMARY.md: cannot write: denied");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The input is at fault (exit 2): the structured error, its JSON path kept.
    Input(InputError),
    /// A simulation of an accepted problem could not be completed (exit 2: validation bounds
    /// the scales that make it happen, so the input sits outside what psc can integrate).
    Simulation(SimError),
    /// The file system refused (a full disk, a read-only folder, a path that is a file).
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What psc tried and the OS error, e.g. `cannot write: No space left on device`.
        message: String,
        /// The OS error's kind (`None` where psc itself refused the path).
        kind: Option<std::io::ErrorKind>,
    },
    /// psc is at fault (exit 1): a bug, or a result that cannot be rendered.
    Internal(String),
}

impl Error {
    /// The file system's error at `path`: what psc tried (`cannot write`) and the OS error.
    pub fn io(path: impl AsRef<Path>, what: &str, e: &std::io::Error) -> Error {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            message: format!("{what}: {e}"),
            kind: Some(e.kind()),
        }
    }
}

/// Each kind's own message: [`InputError`]'s `path = value: allowed`, `cannot be simulated:
/// …` for a simulation, `path: message` for the file system, an internal error's text.
impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(e) => e.fmt(f),
            Error::Simulation(e) => {
                write!(f, "cannot be simulated: {e}; see the README's input bounds")
            }
            Error::Io { path, message, .. } => write!(f, "{}: {message}", path.display()),
            Error::Internal(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::Input(e)
    }
}

impl From<SimError> for Error {
    fn from(e: SimError) -> Self {
        Error::Simulation(e)
    }
}

/// A number as every message prints it: 6 significant digits, trailing zeros dropped, in
/// exponent form outside [1e-4, 1e6) (non-finite values as Rust spells them).
///
/// ```
/// use psc::internals::error::message_number as n;
/// assert_eq!(n(1.7999999999999998), "1.8");
/// assert_eq!(n(0.000123456789), "0.000123457");
/// assert_eq!(n(-2.5e-9), "-2.5e-9");
/// assert_eq!(n(123456789.0), "1.23457e8");
/// assert_eq!(n(3.0), "3");
/// assert_eq!(n(f64::NAN), "NaN");
/// ```
pub fn message_number(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let r: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    if r == 0.0 || (1e-4..1e6).contains(&r.abs()) {
        format!("{r}")
    } else {
        format!("{r:e}")
    }
}
