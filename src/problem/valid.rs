//! [`ValidProblem`]: a [`Problem`] that passed every rule, the only input of a run.

use super::Problem;
use super::validate::validate_problem;
use crate::error::InputError;
use serde::Serialize;

/// A [`Problem`] that passed [`validate_problem`]: what `run::run_problem` and `run::prepare`
/// take, so that a problem edited after loading cannot reach the plant builder (or any other
/// code that trusts the rules) unchecked.
///
/// Built only by validation: [`load_problem`](super::load_problem) or [`ValidProblem::new`].
/// It reads as a `Problem` (`Deref`); to edit one, take the problem out with
/// [`into_inner`](ValidProblem::into_inner) and validate the edit again.
///
/// ```
/// use psc::internals::problem::ValidProblem;
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
/// let valid = psc::internals::problem::load_problem(&text).unwrap();
/// assert_eq!(valid.limits.distance, 0.6); // read through Deref
/// let mut p = valid.into_inner();
/// p.limits.distance = 0.09; // shorter than v_f²/a_max = 0.1 m
/// let e = ValidProblem::new(p).unwrap_err();
/// assert_eq!((e.path.as_str(), e.value.as_str()), ("limits.max_velocity", "0.3"));
/// ```
#[derive(Debug, Clone, Serialize)]
#[serde(transparent)]
pub struct ValidProblem(Problem);

impl ValidProblem {
    /// Validates `problem` (the rules of [`validate_problem`]; the first error wins).
    pub fn new(problem: Problem) -> Result<Self, InputError> {
        validate_problem(&problem)?;
        Ok(Self(problem))
    }

    /// The problem, read-only (as `Deref` gives it).
    pub fn problem(&self) -> &Problem {
        &self.0
    }

    /// The problem, to edit (then [`ValidProblem::new`] again to run it).
    pub fn into_inner(self) -> Problem {
        self.0
    }

    /// The problem with every `export` removed (what `psc run` without `--out` computes).
    /// Still valid: the exports' rules constrain only the exports, and no other rule reads
    /// them.
    pub fn without_exports(&self) -> Self {
        let mut p = self.0.clone();
        p.export = None;
        for d in &mut p.designs {
            d.export = None;
        }
        debug_assert!(validate_problem(&p).is_ok());
        Self(p)
    }
}

impl std::ops::Deref for ValidProblem {
    type Target = Problem;
    fn deref(&self) -> &Problem {
        &self.0
    }
}

impl AsRef<Problem> for ValidProblem {
    fn as_ref(&self) -> &Problem {
        &self.0
    }
}

impl TryFrom<Problem> for ValidProblem {
    type Error = InputError;
    fn try_from(problem: Problem) -> Result<Self, InputError> {
        Self::new(problem)
    }
}

impl From<ValidProblem> for Problem {
    fn from(valid: ValidProblem) -> Problem {
        valid.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{PlantSpec, load_problem};

    const MATRICES: &str = r#"{"name": "two-mass",
      "plant": {"kind": "matrices", "M": [[1.0, 0.0], [0.0, 1.0]], "K": [[2.0, -1.0], [-1.0, 2.0]], "B": [1.0, 0.0]},
      "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
      "designs": [{"label": "a", "smoothness": "smooth", "tau": 1.5}]}"#;

    /// The edit that used to panic in the plant builder (B longer than the rows of M and K)
    /// is refused by validation, with the path the problem file would get.
    #[test]
    fn an_edit_is_validated_again() {
        let mut p = load_problem(MATRICES).unwrap().into_inner();
        let PlantSpec::Matrices { b, .. } = &mut p.plant else {
            panic!("a matrices plant")
        };
        b.push(0.0);
        let e = ValidProblem::new(p.clone()).unwrap_err();
        assert_eq!(e, validate_problem(&p).unwrap_err());
        assert!(e.path.starts_with("plant."), "{e}");
        assert!(ValidProblem::try_from(p).is_err());
    }

    #[test]
    fn reads_and_serializes_as_the_problem() {
        let v = load_problem(MATRICES).unwrap();
        assert_eq!(v.name, "two-mass");
        assert!(std::ptr::eq(v.problem(), &*v));
        assert_eq!(
            serde_json::to_value(&v).unwrap(),
            serde_json::to_value(v.problem()).unwrap()
        );
        let again = ValidProblem::new(v.clone().into_inner()).unwrap();
        assert_eq!(
            serde_json::to_string(&again).unwrap(),
            serde_json::to_string(&v).unwrap()
        );
    }

    #[test]
    fn without_exports_drops_every_export() {
        let text = MATRICES.replace(
            r#""tau": 1.5}]"#,
            r#""tau": 1.5, "export": {"rate_hz": 100.0}}], "export": {"rate_hz": 50.0}"#,
        );
        let v = load_problem(&text).unwrap();
        assert!(v.export.is_some() && v.designs[0].export.is_some());
        let w = v.without_exports();
        assert!(w.export.is_none() && w.designs.iter().all(|d| d.export.is_none()));
        assert!(validate_problem(&w).is_ok());
    }
}
