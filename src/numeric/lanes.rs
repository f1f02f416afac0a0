//! Lanes: f64 values side by side in one register, and the run-time choice of the register.
//!
//! [`Lane`] is what the integrator and the tank's right-hand side are generic over: `f64`
//! itself (one lane), or several f64 whose +, −, ×, ÷, |·| and max are, lane by lane, the IEEE
//! operations of `f64` (never a fused multiply-add), so that every lane is bit for bit the
//! scalar arithmetic. [`dispatch`] runs a [`WithLanes`] operation at the widest width the CPU
//! has, chosen when the program runs (not when it is compiled):
//!
//! | width | type | where |
//! |---|---|---|
//! | 8 | `__m512d` (one zmm register) | x86-64 with AVX-512F |
//! | 4 | `__m256d` (one ymm register) | x86-64 with AVX |
//! | 4 | `wide::f64x4` (two SSE2 registers, or NEON, or plain f64) | every other CPU |
//!
//! This is the one module of psc that uses `std::arch` and `unsafe`. The audit, in full: an
//! AVX or AVX-512 intrinsic may only execute on a CPU that has the feature. The two x86 types
//! are private to this module, so no code outside it can name them; the only place they are
//! instantiated is [`dispatch`], inside a `#[target_feature]` function that it calls only after
//! `is_x86_feature_detected!` confirmed the feature (which also checks that the OS saves the
//! registers). Code generic over [`Lane`] that [`WithLanes::run`] calls must not move a value
//! of its `V` out of `run` (the `Output` type does not depend on `V`, so it cannot return one);
//! that is the contract of [`WithLanes`]. Every operation of the x86 types is
//! `#[inline(always)]`, and so must be the generic code `run` calls, so that it is compiled
//! inside the `#[target_feature]` function, with the wide registers.
//!
//! `PSC_SIMD=portable`, `avx` or `avx512` (environment) caps the width (for benchmarks and
//! tests; a width the CPU lacks is never used). The results do not depend on it.

use std::ops::{Add, AddAssign, Div, Mul, Sub};

/// The most lanes of any width (AVX-512: 8).
pub(crate) const MAX_WIDTH: usize = 8;

/// f64 values side by side: lane by lane the IEEE arithmetic of `f64`.
pub(crate) trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + AddAssign
    + From<f64>
{
    /// Lanes per value.
    const WIDTH: usize;
    /// Values per block of a recurrence run side by side (three live values each) that fit
    /// the registers: 2, 4, 6 or 8.
    const BLOCK: usize;
    /// |x| of every lane (`f64::abs`).
    fn abs(self) -> Self;
    /// `f64::max` of every lane (the other operand where one is NaN).
    fn max(self, other: Self) -> Self;
    /// The lanes, in `[..WIDTH]` (the rest 0).
    fn to_array(self) -> [f64; MAX_WIDTH];
    /// The value whose lane l is `f(l)`, l < WIDTH.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// [`super::sin_cos`] of every lane: the fdlibm kernel on all lanes at once where every
    /// lane is in its range, lane by lane otherwise.
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let a = self.to_array();
        if a[..Self::WIDTH].iter().all(|&x| super::in_kernel_range(x)) {
            super::sin_cos_kernel(self)
        } else {
            let sc = a.map(super::sin_cos);
            (Self::from_fn(|l| sc[l].0), Self::from_fn(|l| sc[l].1))
        }
    }
}

impl Lane for f64 {
    const WIDTH: usize = 1;
    const BLOCK: usize = 8;
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, other: f64) -> f64 {
        f64::max(self, other)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; MAX_WIDTH] {
        let mut a = [0.0; MAX_WIDTH];
        a[0] = self;
        a
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> f64 {
        f(0)
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        super::sin_cos(self)
    }
}

/// The portable four lanes: `wide` picks SSE2, NEON or plain f64 when psc is compiled.
impl Lane for wide::f64x4 {
    const WIDTH: usize = 4;
    const BLOCK: usize = 2; // two SSE2 registers each, 16 registers
    #[inline(always)]
    fn abs(self) -> Self {
        wide::f64x4::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        wide::f64x4::max(self, other)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; MAX_WIDTH] {
        let a = wide::f64x4::to_array(self);
        std::array::from_fn(|l| if l < 4 { a[l] } else { 0.0 })
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        wide::f64x4::from(std::array::from_fn::<f64, 4, _>(f))
    }
}

/// An operation generic over the lane type, run by [`dispatch`] at one width.
pub(crate) trait WithLanes {
    /// What it returns (independent of the lane type).
    type Output;
    /// The operation on lanes of type `V` (`#[inline(always)]`, and so everything it calls
    /// with `V`, so that it is compiled with the registers of its width).
    fn run<V: Lane>(self) -> Self::Output;
}

/// The register widths [`dispatch`] chooses from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Width {
    /// `wide::f64x4`: four lanes on any CPU.
    Portable,
    /// `__m256d`: four lanes in one AVX register.
    Avx,
    /// `__m512d`: eight lanes in one AVX-512 register.
    Avx512,
}

impl Width {
    /// Lanes of this width.
    pub(crate) fn lanes(self) -> usize {
        match self {
            Width::Avx512 => 8,
            Width::Avx | Width::Portable => 4,
        }
    }

    /// The name `PSC_SIMD` takes.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Width::Portable => "portable",
            Width::Avx => "avx",
            Width::Avx512 => "avx512",
        }
    }

    /// Whether this CPU runs the width.
    pub(crate) fn available(self) -> bool {
        match self {
            Width::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Width::Avx => std::arch::is_x86_feature_detected!("avx"),
            #[cfg(target_arch = "x86_64")]
            Width::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest width this CPU has, capped by `PSC_SIMD` (read once).
    pub(crate) fn detected() -> Width {
        static WIDTH: std::sync::OnceLock<Width> = std::sync::OnceLock::new();
        *WIDTH.get_or_init(|| {
            let cap = std::env::var("PSC_SIMD").ok();
            [Width::Avx512, Width::Avx, Width::Portable]
                .into_iter()
                .filter(|w| cap.as_deref().is_none_or(|c| *w <= Width::from_name(c)))
                .find(|w| w.available())
                .unwrap_or(Width::Portable)
        })
    }

    /// The width named `name` (an unknown name: no cap).
    fn from_name(name: &str) -> Width {
        match name {
            "portable" => Width::Portable,
            "avx" => Width::Avx,
            _ => Width::Avx512,
        }
    }
}

/// Runs `op` on lanes of `width`, or of [`Width::Portable`] where the CPU lacks `width`.
pub(crate) fn dispatch<O: WithLanes>(width: Width, op: O) -> O::Output {
    #[cfg(target_arch = "x86_64")]
    {
        if width == Width::Avx512 && Width::Avx512.available() {
            // SAFETY: the CPU has AVX-512F (checked on the line above).
            return unsafe { x86::on_avx512(op) };
        }
        if width == Width::Avx && Width::Avx.available() {
            // SAFETY: the CPU has AVX (checked on the line above).
            return unsafe { x86::on_avx(op) };
        }
    }
    let _ = width;
    op.run::<wide::f64x4>()
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The AVX and AVX-512 lanes. Every intrinsic here is sound only on a CPU with the
    //! feature; the types are instantiated only by `on_avx` and `on_avx512` (see the module
    //! docs above).
    use super::{Lane, MAX_WIDTH, WithLanes};
    use std::arch::x86_64::*;
    use std::ops::{Add, AddAssign, Div, Mul, Sub};

    /// Runs `op` with four lanes in one AVX register.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn on_avx<O: WithLanes>(op: O) -> O::Output {
        op.run::<Avx4>()
    }

    /// Runs `op` with eight lanes in one AVX-512 register.
    ///
    /// # Safety
    /// The CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn on_avx512<O: WithLanes>(op: O) -> O::Output {
        op.run::<Avx512x8>()
    }

    /// Four f64 in one AVX register.
    #[derive(Clone, Copy)]
    pub(super) struct Avx4(__m256d);

    /// Eight f64 in one AVX-512 register.
    #[derive(Clone, Copy)]
    pub(super) struct Avx512x8(__m512d);

    /// The binary operators of a lane type, each one intrinsic.
    macro_rules! binary {
        ($ty:ident, $($tr:ident $f:ident $intr:ident),*) => {$(
            impl $tr for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $f(self, o: $ty) -> $ty {
                    // SAFETY: values of this type exist only on a CPU with its feature.
                    $ty(unsafe { $intr(self.0, o.0) })
                }
            }
        )*
            impl AddAssign for $ty {
                #[inline(always)]
                fn add_assign(&mut self, o: $ty) {
                    *self = *self + o;
                }
            }
        };
    }
    binary!(Avx4, Add add _mm256_add_pd, Sub sub _mm256_sub_pd, Mul mul _mm256_mul_pd,
        Div div _mm256_div_pd);
    binary!(Avx512x8, Add add _mm512_add_pd, Sub sub _mm512_sub_pd, Mul mul _mm512_mul_pd,
        Div div _mm512_div_pd);

    impl From<f64> for Avx4 {
        #[inline(always)]
        fn from(v: f64) -> Avx4 {
            // SAFETY: as above (AVX).
            Avx4(unsafe { _mm256_set1_pd(v) })
        }
    }

    impl From<f64> for Avx512x8 {
        #[inline(always)]
        fn from(v: f64) -> Avx512x8 {
            // SAFETY: as above (AVX-512F).
            Avx512x8(unsafe { _mm512_set1_pd(v) })
        }
    }

    // SAFETY (every `unsafe` block below): values of these types exist only on a CPU with
    // their feature, and the loads and stores touch arrays of exactly WIDTH (or more) f64.
    impl Lane for Avx4 {
        const WIDTH: usize = 4;
        const BLOCK: usize = 4; // 16 ymm registers
        #[inline(always)]
        fn abs(self) -> Avx4 {
            Avx4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn max(self, other: Avx4) -> Avx4 {
            // vmaxpd(b, a) is b > a ? b : a: `f64::max` except where a is NaN (then b).
            unsafe {
                let r = _mm256_max_pd(other.0, self.0);
                let nan = _mm256_cmp_pd::<_CMP_UNORD_Q>(self.0, self.0);
                Avx4(_mm256_blendv_pd(r, other.0, nan))
            }
        }
        #[inline(always)]
        fn to_array(self) -> [f64; MAX_WIDTH] {
            let mut a = [0.0; MAX_WIDTH];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn from_fn(f: impl FnMut(usize) -> f64) -> Avx4 {
            let a: [f64; 4] = std::array::from_fn(f);
            Avx4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
    }

    impl Lane for Avx512x8 {
        const WIDTH: usize = 8;
        const BLOCK: usize = 6; // 32 zmm registers
        #[inline(always)]
        fn abs(self) -> Avx512x8 {
            Avx512x8(unsafe { _mm512_abs_pd(self.0) })
        }
        #[inline(always)]
        fn max(self, other: Avx512x8) -> Avx512x8 {
            // as Avx4::max
            unsafe {
                let r = _mm512_max_pd(other.0, self.0);
                let nan = _mm512_cmp_pd_mask::<_CMP_UNORD_Q>(self.0, self.0);
                Avx512x8(_mm512_mask_blend_pd(nan, r, other.0))
            }
        }
        #[inline(always)]
        fn to_array(self) -> [f64; MAX_WIDTH] {
            let mut a = [0.0; MAX_WIDTH];
            unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn from_fn(f: impl FnMut(usize) -> f64) -> Avx512x8 {
            let a: [f64; 8] = std::array::from_fn(f);
            Avx512x8(unsafe { _mm512_loadu_pd(a.as_ptr()) })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lane by lane, every operation of every width this CPU has is the f64 operation, bit
    /// for bit, on values that include NaN, ±0, ±∞, subnormals and ties of max, and sin, cos
    /// inside and outside the kernel's range.
    #[test]
    fn every_width_is_f64_lane_by_lane() {
        struct Check(Vec<[f64; 2]>);
        impl WithLanes for Check {
            type Output = usize;
            #[inline(always)]
            fn run<V: Lane>(self) -> usize {
                let w = V::WIDTH;
                let mut checked = 0;
                for chunk in self.0.chunks(w) {
                    let a = V::from_fn(|l| chunk[l % chunk.len()][0]);
                    let b = V::from_fn(|l| chunk[l % chunk.len()][1]);
                    type Op = fn(f64, f64) -> f64;
                    let ops: [(V, Op); 6] = [
                        (a + b, |x, y| x + y),
                        (a - b, |x, y| x - y),
                        (a * b, |x, y| x * y),
                        (a / b, |x, y| x / y),
                        (a.abs(), |x, _| x.abs()),
                        // as the stepper takes it: of two magnitudes (the max of +0 and −0
                        // is either, in f64 as in the registers)
                        (a.abs().max(b.abs()), |x, y| x.abs().max(y.abs())),
                    ];
                    for (v, f) in ops {
                        let got = v.to_array();
                        for l in 0..w {
                            let [x, y] = chunk[l % chunk.len()];
                            let want = f(x, y);
                            assert!(
                                got[l].to_bits() == want.to_bits()
                                    || (got[l].is_nan() && want.is_nan()),
                                "{x:e} {y:e}: {} vs {want:e}",
                                got[l]
                            );
                            checked += 1;
                        }
                    }
                    let (s, c) = a.sin_cos();
                    let (s, c) = (s.to_array(), c.to_array());
                    for l in 0..w {
                        let x = chunk[l % chunk.len()][0];
                        let (ws, wc) = super::super::sin_cos(x);
                        assert!(s[l].to_bits() == ws.to_bits() || x.is_nan(), "{x:e}");
                        assert!(c[l].to_bits() == wc.to_bits() || x.is_nan(), "{x:e}");
                    }
                }
                checked
            }
        }
        let special = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE / 3.0,
            1e300,
            0.7,
            3.0,
        ];
        let mut pairs = Vec::new();
        for &x in &special {
            for &y in &special {
                pairs.push([x, y]);
            }
        }
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..4000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4.0;
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let y = ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4.0;
            pairs.push([x, y]);
        }
        // runs of angles all inside the kernel's range (|x| ≤ π/4): the kernel on every lane
        for k in 0..400 {
            pairs.push([(k as f64 * 0.618_034).fract() * 1.5 - 0.75, 0.5 + k as f64]);
        }
        for width in [Width::Portable, Width::Avx, Width::Avx512] {
            if width.available() {
                assert_eq!(
                    dispatch(width, Check(pairs.clone())),
                    6 * pairs.len().next_multiple_of(width.lanes())
                );
            }
        }
        assert_eq!(Check(pairs.clone()).run::<f64>(), 6 * pairs.len());
    }

    #[test]
    fn detected_width_is_available() {
        let w = Width::detected();
        assert!(w.available());
        assert!(w.lanes() <= MAX_WIDTH);
    }
}
