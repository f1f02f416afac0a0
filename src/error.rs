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
/// let e = psc::error::InputError::new("limits.distance", "-1", "must be > 0");
/// assert_eq!(e.to_string(), "limits.distance = -1: must be > 0");
/// assert_eq!(psc::error::InputError::new("plant", "", "is missing").to_string(), "plant: is missing");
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
