//! Placeholder: replaced by the validation module.
use super::Problem;
use crate::error::InputError;

pub fn load_problem(text: &str) -> Result<Problem, InputError> {
    let p: Problem = serde_json::from_str(text).map_err(|e| InputError::new("", "", e.to_string()))?;
    validate_problem(&p)?;
    Ok(p)
}

pub fn validate_problem(_p: &Problem) -> Result<(), InputError> {
    Ok(())
}
