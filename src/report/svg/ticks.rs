//! Axis scales: 1-2-5 tick sets, tick label formatting and the linear data → pixel map.

/// A set of tick values `i·m·10^k` (m ∈ {1, 2, 5}).
#[derive(Debug, Clone)]
pub(super) struct Ticks {
    pub(super) values: Vec<f64>,
    pub(super) step: f64,
    /// axis range covered (the tick hull in covering mode, the input range otherwise)
    pub(super) lo: f64,
    pub(super) hi: f64,
}

/// `x/s` rounded to the nearest integer when it is within 1e-9 of it.
fn quot(x: f64, s: f64) -> f64 {
    let q = x / s;
    if (q - q.round()).abs() < 1e-9 {
        q.round()
    } else {
        q
    }
}

/// `n·10^k` computed so that the result is the double nearest to the decimal value.
fn scaled(n: f64, k: i32) -> f64 {
    if k >= 0 {
        n * 10f64.powi(k)
    } else {
        n / 10f64.powi(-k)
    }
}

/// `[lo, hi]` ordered, with non-finite ends replaced by `[0, 1]` and a degenerate range widened.
pub(super) fn sane_range(lo: f64, hi: f64) -> (f64, f64) {
    let (mut lo, mut hi) = if lo.is_finite() && hi.is_finite() {
        (lo.min(hi), lo.max(hi))
    } else {
        (0.0, 1.0)
    };
    if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()).max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        lo -= d;
        hi += d;
    }
    (lo, hi)
}

/// 1-2-5 ticks; `cover`: ticks span the range (first ≤ lo, last ≥ hi) and the axis is
/// widened to them, otherwise only ticks inside `[lo, hi]`. Picks the smallest step that
/// gives at most 8 ticks (which gives at least 4 in covering mode).
pub(super) fn ticks(lo: f64, hi: f64, cover: bool) -> Ticks {
    let (lo, hi) = sane_range(lo, hi);
    let span = hi - lo;
    let k0 = span.log10().floor() as i32 - 3;
    for k in k0..=k0 + 6 {
        for m in [1.0, 2.0, 5.0] {
            let step = scaled(m, k);
            let (i0, i1) = if cover {
                (quot(lo, step).floor(), quot(hi, step).ceil())
            } else {
                (quot(lo, step).ceil(), quot(hi, step).floor())
            };
            if i1 - i0 + 1.0 <= 8.0 {
                let values: Vec<f64> = (i0 as i64..=i1 as i64)
                    .map(|i| scaled(i as f64 * m, k))
                    .collect();
                let (alo, ahi) = if cover {
                    (values[0], values[values.len() - 1])
                } else {
                    (lo, hi)
                };
                return Ticks {
                    values,
                    step,
                    lo: alo,
                    hi: ahi,
                };
            }
        }
    }
    Ticks {
        values: vec![lo, hi],
        step: span,
        lo,
        hi,
    }
}

/// "Nice" tick values covering `[lo, hi]`: multiples of a 1-2-5 step (4–8 of them), the
/// first ≤ lo and the last ≥ hi. Each value is the double nearest its decimal (e.g. `0.3`,
/// not `0.30000000000000004`). Degenerate or non-finite ranges are widened.
pub fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    ticks(lo, hi, true).values
}

/// "Nice" tick values inside `[lo, hi]` (the axis keeps the given range): multiples of the
/// smallest 1-2-5 step that gives at most 8 ticks.
pub fn nice_ticks_within(lo: f64, hi: f64) -> Vec<f64> {
    ticks(lo, hi, false).values
}

/// Formats a tick value with as many decimals as the tick step needs (`step` = 0.5 → one
/// decimal); very large (≥ 1e6) or small-step (< 1e-5) values use exponent notation
/// (`2e-7`, `1.5e6`).
pub fn format_tick(value: f64, step: f64) -> String {
    let sci = value.abs() >= 1e6 || step_exp(step) < -5;
    fmt_tick(value, step, sci)
}

/// Decimal exponent of a step, robust to 0.1 = 9.99…e-2.
fn step_exp(step: f64) -> i32 {
    let step = step.abs();
    if step > 0.0 && step.is_finite() {
        (step.log10() + 1e-9).floor() as i32
    } else {
        0
    }
}

fn fmt_tick(value: f64, step: f64, sci: bool) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    let ke = step_exp(step);
    let mag = value.abs();
    let s = if sci {
        if mag < 0.5 * step.abs() {
            return "0".to_string();
        }
        let me = (mag.log10() + 1e-9).floor() as i32;
        let digits = (me - ke).clamp(0, 15) as usize;
        let t = format!("{:.*e}", digits, value);
        // trim mantissa zeros: "1.500e6" → "1.5e6"
        match t.split_once('e') {
            Some((mant, exp)) if mant.contains('.') => {
                let mant = mant.trim_end_matches('0').trim_end_matches('.');
                format!("{mant}e{exp}")
            }
            _ => t,
        }
    } else {
        let dec = (-ke).max(0) as usize;
        format!("{:.*}", dec, value)
    };
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Labels for a tick set, all in the same notation.
pub(super) fn tick_labels(t: &Ticks) -> Vec<String> {
    let max = crate::numeric::max_abs(&t.values);
    let sci = max >= 1e6 || step_exp(t.step) < -5;
    t.values.iter().map(|&v| fmt_tick(v, t.step, sci)).collect()
}

/// Linear map from data `[d0, d1]` to pixels `[p0, p1]`.
#[derive(Clone, Copy)]
pub(super) struct Map {
    pub(super) d0: f64,
    pub(super) d1: f64,
    pub(super) p0: f64,
    pub(super) p1: f64,
}

impl Map {
    /// Pixel position of the data value `v`.
    pub(super) fn at(&self, v: f64) -> f64 {
        self.p0 + (v - self.d0) / (self.d1 - self.d0) * (self.p1 - self.p0)
    }
}

/// Smallest and largest finite value, if any.
pub(super) fn finite_extent(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    vals.filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice() {
        let t = nice_ticks(0.0, 3.3);
        assert_eq!(t, vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]);
        let t = nice_ticks(-0.0123, 0.0456);
        assert_eq!(t, vec![-0.02, -0.01, 0.0, 0.01, 0.02, 0.03, 0.04, 0.05]);
        let labels: Vec<String> = t.iter().map(|&v| format_tick(v, 0.01)).collect();
        assert_eq!(
            labels,
            [
                "-0.02", "-0.01", "0.00", "0.01", "0.02", "0.03", "0.04", "0.05"
            ]
        );
        assert_eq!(nice_ticks(0.0, 1.0), vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(
            nice_ticks(0.3, 0.9),
            vec![0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
        );
        assert_eq!(nice_ticks(-120.0, 1130.0).len(), 8);
        assert_eq!(
            nice_ticks_within(0.3, 1.8),
            vec![0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8]
        );
        assert_eq!(
            nice_ticks_within(-1.0, 20.0),
            vec![0.0, 5.0, 10.0, 15.0, 20.0]
        );
        let tk = ticks(-1e-7, 1e-7, false);
        assert_eq!(tick_labels(&tk), ["-1e-7", "-5e-8", "0", "5e-8", "1e-7"]);
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(-0.0, 0.5), "0.0");
        assert_eq!(format_tick(2e-7, 1e-7), "2e-7");
        assert_eq!(format_tick(1.5e6, 5e5), "1.5e6");
        // 4–8 ticks over many ranges, step 1-2-5, covering
        for (lo, hi) in [
            (0.0, 1e-9),
            (1.0, 1.0001),
            (-3.0, 7.0),
            (0.01, 99.0),
            (5.0, 5.0),
            (-1e6, 3e7),
            (0.951, 1.055),
        ] {
            let t = nice_ticks(lo, hi);
            assert!((4..=8).contains(&t.len()), "{lo}..{hi}: {t:?}");
            assert!(
                t[0] <= lo.min(hi) && *t.last().unwrap() >= hi.max(lo),
                "{t:?}"
            );
            let step = t[1] - t[0];
            let mant = step / 10f64.powf(step.log10().floor());
            assert!(
                [1.0, 2.0, 5.0, 10.0]
                    .iter()
                    .any(|m| (mant - m).abs() < 1e-6),
                "{step}"
            );
        }
        // no float noise in labels
        for (lo, hi) in [(0.0, 0.7), (0.1, 0.35), (-0.0123, 0.0456)] {
            let tk = ticks(lo, hi, true);
            for l in tick_labels(&tk) {
                assert!(l.len() <= 6, "{l}");
            }
        }
    }
}
