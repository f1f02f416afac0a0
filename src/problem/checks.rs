//! The small checks every rule is built from: intervals of allowed reals, counts, lists,
//! names, and how values are written in messages.

use crate::error::InputError;
use serde::Serialize;

pub(super) type Check = Result<(), InputError>;

pub(super) fn fail<T>(
    path: impl Into<String>,
    value: impl Into<String>,
    allowed: impl Into<String>,
) -> Result<T, InputError> {
    Err(InputError::new(path, value, allowed))
}

/// A value as JSON text (non-finite floats as Rust prints them, since JSON has no spelling).
pub(super) fn json<T: Serialize + ?Sized>(x: &T) -> String {
    serde_json::to_string(x).unwrap_or_default()
}

/// A number in a message: [`crate::error::message_number`] (6 significant digits).
pub(super) fn num(x: f64) -> String {
    crate::error::message_number(x)
}

/// An interval of allowed reals; an infinite `hi` means unbounded above.
#[derive(Clone, Copy)]
pub(super) struct Interval {
    lo: f64,
    lo_closed: bool,
    hi: f64,
    hi_closed: bool,
}

pub(super) const fn interval(lo: f64, lo_closed: bool, hi: f64, hi_closed: bool) -> Interval {
    Interval {
        lo,
        lo_closed,
        hi,
        hi_closed,
    }
}

pub(super) const POSITIVE: Interval = interval(0.0, false, f64::INFINITY, false);
pub(super) const NON_NEGATIVE: Interval = interval(0.0, true, f64::INFINITY, false);
/// Damping ratios and similar fractions: [0, 1).
pub(super) const FRACTION: Interval = interval(0.0, true, 1.0, false);
/// Relative integrator tolerance: [1e-14, 1e-6] (below 1e-14 rounding decides the steps).
pub(super) const RTOL: Interval = interval(1e-14, true, 1e-6, true);
/// Absolute integrator tolerance: [1e-20, 1e-6].
pub(super) const ATOL: Interval = interval(1e-20, true, 1e-6, true);
/// Magnitudes of the entries of M, C, K, B and participations: |x| ≤ 1e100 (SI units;
/// larger or smaller scales overflow the products the design forms).
pub(super) const ENTRY: Interval = interval(-1e100, true, 1e100, true);
/// Natural frequencies of a modal plant (rad/s): [1e-100, 1e100] (ω² stays a normal double).
pub(super) const FREQUENCY: Interval = interval(1e-100, true, 1e100, true);
/// Ratios of the tank's lengths to the container width W (dimensionless).
pub(super) const LENGTH_RATIO: Interval = interval(1e-3, true, 1e3, true);
/// Liquid depth over container width h/W: [1e-3, 10] (a film thinner than 0.1% of W has no
/// sloshing mode a crane command can shape; the Graham–Rodriguez sums lose digits).
pub(super) const DEPTH_RATIO: Interval = interval(1e-3, true, 10.0, true);
/// Ratios of the masses and inertias to the liquid mass (dimensionless).
pub(super) const MASS_RATIO: Interval = interval(1e-6, true, 1e6, true);
/// Relative band half-widths of robust objectives: (0, 0.9).
pub(super) const HALF_WIDTH: Interval = interval(0.0, false, 0.9, false);

impl Interval {
    pub(super) fn contains(self, x: f64) -> bool {
        let above = if self.lo_closed {
            x >= self.lo
        } else {
            x > self.lo
        };
        let below = if self.hi_closed {
            x <= self.hi
        } else {
            x < self.hi
        };
        above && below
    }

    fn describe(self) -> String {
        if self.hi.is_infinite() {
            let op = if self.lo_closed { "≥" } else { ">" };
            format!("must be {op} {}", bound(self.lo))
        } else {
            let open = if self.lo_closed { '[' } else { '(' };
            let close = if self.hi_closed { ']' } else { ')' };
            format!(
                "must be in {open}{}, {}{close}",
                bound(self.lo),
                bound(self.hi)
            )
        }
    }
}

/// An interval bound as people write it: `0`, `1000`, `0.9`, `1e-6`.
pub(super) fn bound(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{x}")
    } else {
        num(x)
    }
}

pub(super) fn finite(path: &str, x: f64) -> Check {
    if x.is_finite() {
        Ok(())
    } else {
        fail(path, num(x), "must be a finite number")
    }
}

pub(super) fn check_in(path: &str, x: f64, range: Interval) -> Check {
    finite(path, x)?;
    if range.contains(x) {
        Ok(())
    } else {
        fail(path, num(x), range.describe())
    }
}

pub(super) fn positive(path: &str, x: f64) -> Check {
    check_in(path, x, POSITIVE)
}

/// x / scale must lie in `range` (a dimensionless bound); `what` names the scale.
pub(super) fn ratio(path: &str, x: f64, scale: f64, what: &str, range: Interval) -> Check {
    let r = x / scale;
    if r.is_finite() && range.contains(r) {
        return Ok(());
    }
    let allowed = format!(
        "{path} / {what} = {} {} (dimensionless bound)",
        num(r),
        range.describe()
    );
    fail(path, num(x), allowed)
}

pub(super) fn check_opt(path: &str, x: Option<f64>, range: Interval) -> Check {
    x.map_or(Ok(()), |x| check_in(path, x, range))
}

/// Every entry of a list: `path[i]`.
pub(super) fn each_in(path: &str, xs: &[f64], range: Interval) -> Check {
    xs.iter()
        .enumerate()
        .try_for_each(|(i, &x)| check_in(&format!("{path}[{i}]"), x, range))
}

pub(super) fn count_in(path: &str, n: usize, lo: usize, hi: usize) -> Check {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        fail(
            path,
            n.to_string(),
            format!("must be an integer from {lo} to {hi}"),
        )
    }
}

pub(super) fn one_of(path: &str, s: &str, allowed: &[&str]) -> Check {
    if allowed.contains(&s) {
        return Ok(());
    }
    let list: Vec<String> = allowed.iter().map(json).collect();
    fail(path, json(s), format!("must be one of {}", list.join(", ")))
}

/// Rejects the second occurrence of a string; items are (path, value).
pub(super) fn no_duplicates<'a>(items: impl IntoIterator<Item = (String, &'a str)>) -> Check {
    let mut seen: Vec<(String, &str)> = Vec::new();
    for (path, s) in items {
        if let Some((first, _)) = seen.iter().find(|(_, t)| *t == s) {
            return fail(path, json(s), format!("duplicates {first}"));
        }
        seen.push((path, s));
    }
    Ok(())
}

/// A list that, when given, must not be empty.
pub(super) fn non_empty<T: Serialize>(path: &str, xs: &[T], what: &str) -> Check {
    if xs.is_empty() {
        fail(
            path,
            "[]",
            format!("must list at least one {what} (or be omitted)"),
        )
    } else {
        Ok(())
    }
}

/// A list that must have one entry per coordinate/mode.
pub(super) fn same_length(path: &str, len: usize, n: usize, what: &str) -> Check {
    if len == n {
        Ok(())
    } else {
        fail(
            path,
            "",
            format!("must have {n} entries, one per {what}, found {len}"),
        )
    }
}
