//! Small numeric helpers shared by every module (the bottom of the module DAG).

use std::ops::{Add, Mul, Sub};

pub(crate) mod lanes;

/// Largest |x| of the values (0 for none); NaN entries are skipped, as `f64::max` does.
///
/// ```
/// assert_eq!(psc::internals::numeric::max_abs(&[1.0, -3.5, 2.0]), 3.5);
/// assert_eq!(psc::internals::numeric::max_abs(&[f64::NAN, -2.0]), 2.0);
/// ```
pub fn max_abs<'a>(xs: impl IntoIterator<Item = &'a f64>) -> f64 {
    xs.into_iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// k_sin.c: sin x = x + x³ (S1 + x² r), r = S2 + x² (S3 + x² (S4 + x² (S5 + x² S6))).
const SIN_KERNEL: [f64; 6] = [
    f64::from_bits(0xBFC5_5555_5555_5549), // -1.66666666666666324348e-1
    f64::from_bits(0x3F81_1111_1110_F8A6), // 8.33333333332248946124e-3
    f64::from_bits(0xBF2A_01A0_19C1_61D5), // -1.98412698298579493134e-4
    f64::from_bits(0x3EC7_1DE3_57B1_FE7D), // 2.75573137070700676789e-6
    f64::from_bits(0xBE5A_E5E6_8A2B_9CEB), // -2.50507602534068634195e-8
    f64::from_bits(0x3DE5_D93A_5ACF_D57C), // 1.58969099521155010221e-10
];
/// k_cos.c: cos x = w + (((1 − w) − x²/2) + x² r), w = 1 − x²/2,
/// r = x² (C1 + x² (C2 + x² C3)) + x⁸ (C4 + x² (C5 + x² C6)).
const COS_KERNEL: [f64; 6] = [
    f64::from_bits(0x3FA5_5555_5555_554C), // 4.16666666666666019037e-2
    f64::from_bits(0xBF56_C16C_16C1_5177), // -1.38888888888741095749e-3
    f64::from_bits(0x3EFA_01A0_19CB_1590), // 2.48015872894767294178e-5
    f64::from_bits(0xBE92_7E4F_809C_52AD), // -2.75573143513906633035e-7
    f64::from_bits(0x3E21_EE9E_BDB4_B1C4), // 2.08757232129817482790e-9
    f64::from_bits(0xBDA8_FAE9_BE88_38D4), // -1.13596475577881948265e-11
];

/// sin x and cos x: the minimax kernels of fdlibm (Sun Microsystems, 1993: `k_sin.c`,
/// `k_cos.c`; error below 1 ulp) where |x| ≤ π/4, `f64::sin_cos` beyond. The tank's
/// right-hand side takes its sin θ, cos θ from here, one value or four lanes at a time through
/// [`sin_cos_kernel`], so a simulation's digits do not depend on the platform's libm for the
/// angles a crane swings through.
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if in_kernel_range(x) {
        sin_cos_kernel(x)
    } else {
        x.sin_cos()
    }
}

/// Whether [`sin_cos_kernel`] gives sin x, cos x: |x| ≤ π/4 (false for NaN).
#[inline]
pub(crate) fn in_kernel_range(x: f64) -> bool {
    x.abs() <= std::f64::consts::FRAC_PI_4
}

/// fdlibm's kernels of sin and cos (their `y = 0` forms) on |x| ≤ π/4, in any type with the
/// IEEE +, −, × of `f64` lane by lane (`f64` itself, or four lanes side by side): each lane is
/// bit for bit [`sin_cos`] of that lane. Outside |x| ≤ π/4 the result is not sin, cos.
#[inline(always)]
pub(crate) fn sin_cos_kernel<T>(x: T) -> (T, T)
where
    T: Copy + From<f64> + Add<Output = T> + Sub<Output = T> + Mul<Output = T>,
{
    let k = |c: f64| T::from(c);
    let z = x * x;
    let v = z * x;
    let r = k(SIN_KERNEL[1])
        + z * (k(SIN_KERNEL[2])
            + z * (k(SIN_KERNEL[3]) + z * (k(SIN_KERNEL[4]) + z * k(SIN_KERNEL[5]))));
    let sin = x + v * (k(SIN_KERNEL[0]) + z * r);
    let w = z * z;
    let r = z * (k(COS_KERNEL[0]) + z * (k(COS_KERNEL[1]) + z * k(COS_KERNEL[2])))
        + w * w * (k(COS_KERNEL[3]) + z * (k(COS_KERNEL[4]) + z * k(COS_KERNEL[5])));
    let hz = k(0.5) * z;
    let w = k(1.0) - hz;
    let cos = w + (((k(1.0) - w) - hz) + z * r);
    (sin, cos)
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

    /// The fdlibm constants are the published ones (words and decimals agree), and the kernel
    /// agrees with the platform's sin/cos to 1 ulp on 10⁶ points of [−π/4, π/4] (both are
    /// within 1 ulp of the true values), exactly on over 90 % of them (94.5 % here), and is
    /// odd/even; beyond π/4 it is the platform's.
    #[test]
    fn sin_cos_kernel_is_fdlibm_and_within_one_ulp() {
        // The published decimal values round to the words.
        #[allow(clippy::excessive_precision)]
        let published: [[f64; 6]; 2] = [
            [
                -1.66666666666666324348e-1,
                8.33333333332248946124e-3,
                -1.98412698298579493134e-4,
                2.75573137070700676789e-6,
                -2.50507602534068634195e-8,
                1.58969099521155010221e-10,
            ],
            [
                4.16666666666666019037e-2,
                -1.38888888888741095749e-3,
                2.48015872894767294178e-5,
                -2.75573143513906633035e-7,
                2.08757232129817482790e-9,
                -1.13596475577881948265e-11,
            ],
        ];
        assert_eq!([SIN_KERNEL, COS_KERNEL], published);
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let (mut worst, mut equal, count) = (0u64, 0usize, 1_000_000usize);
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for i in 0..count {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            // Every tenth point tiny (down to 1e-12) to cover the small-angle end.
            let x = if i % 10 == 0 {
                (u - 0.5) * 1e-12f64.powf(u)
            } else {
                (2.0 * u - 1.0) * std::f64::consts::FRAC_PI_4
            };
            let (s, c) = sin_cos(x);
            let d = ulps(s, x.sin()).max(ulps(c, x.cos()));
            worst = worst.max(d);
            equal += usize::from(d == 0);
            assert_eq!(sin_cos(-x), (-s, c), "x = {x}");
        }
        assert!(worst <= 1, "worst {worst} ulp");
        assert!(
            equal as f64 > 0.9 * count as f64,
            "{equal} of {count} equal"
        );
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for x in [0.8, -1.0, 3.0, 100.0] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
