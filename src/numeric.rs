//! Small numeric helpers shared by every module (the bottom of the module DAG).

/// Largest |x| of the values (0 for none); NaN entries are skipped, as `f64::max` does.
///
/// ```
/// assert_eq!(psc::numeric::max_abs(&[1.0, -3.5, 2.0]), 3.5);
/// assert_eq!(psc::numeric::max_abs(&[f64::NAN, -2.0]), 2.0);
/// ```
pub fn max_abs<'a>(xs: impl IntoIterator<Item = &'a f64>) -> f64 {
    xs.into_iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_abs_of_mixed_signs() {
        assert_eq!(max_abs(&[1.0, -3.5, 2.0]), 3.5);
        assert_eq!(max_abs(&[] as &[f64]), 0.0);
        assert_eq!(max_abs(&[f64::NAN, -2.0]), 2.0);
    }
}
