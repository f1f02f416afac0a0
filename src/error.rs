//! Error types shared by every module.

use std::fmt;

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
