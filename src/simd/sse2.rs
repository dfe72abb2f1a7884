//! The SSE2 backend: 4 `f32` / 2 `f64` lanes, the x86-64 baseline.
//!
//! No FMA: `mul_add` rounds twice, and `round_int` uses the same
//! magic-number addition as the scalar lanes, so this backend's results
//! equal the scalar backend's bit for bit.

use core::arch::x86_64::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use crate::lane::{load_short, sealed, store_short, InnerLoop, Lane, Pair, WideFn};
use crate::simd::Job;

/// 4 `f32` lanes in an SSE register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F32x4(__m128);
/// 2 `f64` lanes in an SSE register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F64x2(__m128d);
/// A lane mask of [`F32x4`] (all bits set where true).
#[derive(Clone, Copy, Debug)]
pub(crate) struct M32x4(__m128);
/// A lane mask of [`F64x2`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct M64x2(__m128d);

/// Evaluates SSE2 intrinsics.
macro_rules! sse2 {
    ($e:expr) => {
        // SAFETY: SSE2 is part of the x86-64 baseline (this module is only
        // compiled for x86-64), so the CPU has the instructions.
        unsafe { $e }
    };
}

macro_rules! ops {
    ($t:ident, $add:ident, $sub:ident, $mul:ident, $div:ident) => {
        impl Add for $t {
            type Output = Self;
            #[inline(always)]
            fn add(self, rhs: Self) -> Self {
                sse2!(Self($add(self.0, rhs.0)))
            }
        }
        impl Sub for $t {
            type Output = Self;
            #[inline(always)]
            fn sub(self, rhs: Self) -> Self {
                sse2!(Self($sub(self.0, rhs.0)))
            }
        }
        impl Mul for $t {
            type Output = Self;
            #[inline(always)]
            fn mul(self, rhs: Self) -> Self {
                sse2!(Self($mul(self.0, rhs.0)))
            }
        }
        impl Div for $t {
            type Output = Self;
            #[inline(always)]
            fn div(self, rhs: Self) -> Self {
                sse2!(Self($div(self.0, rhs.0)))
            }
        }
        impl sealed::Sealed for $t {}
    };
}

ops!(F32x4, _mm_add_ps, _mm_sub_ps, _mm_mul_ps, _mm_div_ps);
ops!(F64x2, _mm_add_pd, _mm_sub_pd, _mm_mul_pd, _mm_div_pd);

impl BitOr for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        sse2!(Self(_mm_or_ps(self.0, rhs.0)))
    }
}

impl BitAnd for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        sse2!(Self(_mm_and_ps(self.0, rhs.0)))
    }
}

impl BitOr for M64x2 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        sse2!(Self(_mm_or_pd(self.0, rhs.0)))
    }
}

impl BitAnd for M64x2 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        sse2!(Self(_mm_and_pd(self.0, rhs.0)))
    }
}

impl Lane for F32x4 {
    type Scalar = f32;
    type Mask = M32x4;
    /// The two `f64` halves as one [`Pair`], so their work interleaves.
    type Wide = Pair<F64x2>;
    const LANES: usize = 4;
    const FUSES_MUL_ADD: bool = false;

    #[inline(always)]
    fn splat(value: f32) -> Self {
        sse2!(Self(_mm_set1_ps(value)))
    }
    #[inline(always)]
    fn load(values: &[f32]) -> Self {
        let Some(values) = values.get(..4) else {
            return load_short(values);
        };
        // SAFETY: `values` has exactly 4 elements (the `get` above
        // checked it), and `loadu` has no alignment requirement.
        Self(unsafe { _mm_loadu_ps(values.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        let Some(out) = out.get_mut(..4) else {
            return store_short(self, out);
        };
        // SAFETY: `out` has exactly 4 elements, `storeu` is unaligned.
        unsafe { _mm_storeu_ps(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn store_stream(self, out: &mut [f32]) {
        let Some(out) = out.get_mut(..4) else {
            return store_short(self, out);
        };
        if out.as_ptr().align_offset(16) == 0 {
            // SAFETY: `out` has exactly 4 elements and is 16-byte
            // aligned, as the streaming store requires; the CPU has the
            // instruction (module invariant).
            unsafe { _mm_stream_ps(out.as_mut_ptr(), self.0) }
        } else {
            self.store(out);
        }
    }
    #[inline(always)]
    fn stream_fence() {
        // SAFETY: `sfence` has no preconditions; SSE is part of x86-64.
        unsafe { _mm_sfence() }
    }
    #[inline(always)]
    fn prefetch(values: &[f32], offset: usize) {
        // `wrapping_add`: the address may lie past the slice; a prefetch
        // never faults and never reads it in the abstract machine.
        let address = values.as_ptr().wrapping_add(offset).cast::<i8>();
        // SAFETY: a prefetch is only a hint; SSE is part of x86-64.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(address) }
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        a * b + c
    }
    #[inline(always)]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self {
        a * b - c
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> M32x4 {
        sse2!(M32x4(_mm_cmple_ps(self.0, rhs.0)))
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> M32x4 {
        sse2!(M32x4(_mm_cmplt_ps(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_lt(self, rhs: Self) -> M32x4 {
        sse2!(M32x4(_mm_cmpnlt_ps(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_le(self, rhs: Self) -> M32x4 {
        sse2!(M32x4(_mm_cmpnle_ps(self.0, rhs.0)))
    }
    #[inline(always)]
    fn select(mask: M32x4, if_true: Self, if_false: Self) -> Self {
        sse2!(Self(_mm_or_ps(
            _mm_and_ps(mask.0, if_true.0),
            _mm_andnot_ps(mask.0, if_false.0)
        )))
    }
    #[inline(always)]
    fn max0(self) -> Self {
        sse2!(Self(_mm_max_ps(_mm_setzero_ps(), self.0)))
    }
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        sse2!(Self(_mm_max_ps(floor.0, self.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        sse2!(Self(_mm_sqrt_ps(self.0)))
    }
    #[inline(always)]
    fn round_int(self) -> Self {
        let magic = Self::splat(12_582_912.0); // 1.5·2^23
        (self + magic) - magic
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        sse2!({
            let bits = _mm_castps_si128(self.0);
            let biased = _mm_srli_epi32::<23>(bits);
            let e = _mm_cvtepi32_ps(_mm_sub_epi32(biased, _mm_set1_epi32(127)));
            let m = _mm_or_si128(
                _mm_and_si128(bits, _mm_set1_epi32(0x007f_ffff)),
                _mm_set1_epi32(0x3f80_0000),
            );
            (Self(e), Self(_mm_castsi128_ps(m)))
        })
    }
    #[inline(always)]
    fn scale_pow2(self, k: Self) -> Self {
        sse2!({
            let k_bits = _mm_slli_epi32::<23>(_mm_cvtps_epi32(k.0));
            Self(_mm_castsi128_ps(_mm_add_epi32(
                _mm_castps_si128(self.0),
                k_bits,
            )))
        })
    }
    #[inline(always)]
    fn map_wide<F: WideFn<Pair<F64x2>>>(self, f: &F) -> Self {
        let lo = sse2!(F64x2(_mm_cvtps_pd(self.0)));
        let hi = sse2!(F64x2(_mm_cvtps_pd(_mm_movehl_ps(self.0, self.0))));
        let Pair(lo, hi) = f.call(Pair(lo, hi));
        sse2!(Self(_mm_movelh_ps(_mm_cvtpd_ps(lo.0), _mm_cvtpd_ps(hi.0))))
    }
    #[inline(always)]
    fn map_lanes(self, f: impl Fn(f32) -> f32) -> Self {
        let mut lanes = [0.0; 4];
        self.store(&mut lanes);
        Self::load(&lanes.map(f))
    }
    #[inline(always)]
    fn run_inner<K: InnerLoop>(inner: K) {
        inner_f32x4(inner);
    }
    #[inline(always)]
    fn pow_accurate(self, exponent: f32) -> Self {
        crate::pow::accurate_f32(self, exponent)
    }
    #[inline(always)]
    fn pow_fast(self, exponent: f32) -> Self {
        crate::pow::fast_f32(self, exponent)
    }
}

/// `2^52 + 2^51`: added to an integral `f64` of magnitude < 2^51, its low
/// mantissa bits become the integer in two's complement.
const INT_MAGIC_F64: f64 = 6_755_399_441_055_744.0;

impl Lane for F64x2 {
    type Scalar = f64;
    type Mask = M64x2;
    type Wide = F64x2;
    const LANES: usize = 2;
    const FUSES_MUL_ADD: bool = false;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        sse2!(Self(_mm_set1_pd(value)))
    }
    #[inline(always)]
    fn load(values: &[f64]) -> Self {
        let Some(values) = values.get(..2) else {
            return load_short(values);
        };
        // SAFETY: `values` has exactly 2 elements; `loadu` is unaligned.
        Self(unsafe { _mm_loadu_pd(values.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        let Some(out) = out.get_mut(..2) else {
            return store_short(self, out);
        };
        // SAFETY: `out` has exactly 2 elements; `storeu` is unaligned.
        unsafe { _mm_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn store_stream(self, out: &mut [f64]) {
        let Some(out) = out.get_mut(..2) else {
            return store_short(self, out);
        };
        if out.as_ptr().align_offset(16) == 0 {
            // SAFETY: `out` has exactly 2 elements and is 16-byte
            // aligned, as the streaming store requires; the CPU has the
            // instruction (module invariant).
            unsafe { _mm_stream_pd(out.as_mut_ptr(), self.0) }
        } else {
            self.store(out);
        }
    }
    #[inline(always)]
    fn stream_fence() {
        // SAFETY: `sfence` has no preconditions; SSE is part of x86-64.
        unsafe { _mm_sfence() }
    }
    #[inline(always)]
    fn prefetch(values: &[f64], offset: usize) {
        // `wrapping_add`: the address may lie past the slice; a prefetch
        // never faults and never reads it in the abstract machine.
        let address = values.as_ptr().wrapping_add(offset).cast::<i8>();
        // SAFETY: a prefetch is only a hint; SSE is part of x86-64.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(address) }
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        a * b + c
    }
    #[inline(always)]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self {
        a * b - c
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> M64x2 {
        sse2!(M64x2(_mm_cmple_pd(self.0, rhs.0)))
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> M64x2 {
        sse2!(M64x2(_mm_cmplt_pd(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_lt(self, rhs: Self) -> M64x2 {
        sse2!(M64x2(_mm_cmpnlt_pd(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_le(self, rhs: Self) -> M64x2 {
        sse2!(M64x2(_mm_cmpnle_pd(self.0, rhs.0)))
    }
    #[inline(always)]
    fn select(mask: M64x2, if_true: Self, if_false: Self) -> Self {
        sse2!(Self(_mm_or_pd(
            _mm_and_pd(mask.0, if_true.0),
            _mm_andnot_pd(mask.0, if_false.0)
        )))
    }
    #[inline(always)]
    fn max0(self) -> Self {
        sse2!(Self(_mm_max_pd(_mm_setzero_pd(), self.0)))
    }
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        sse2!(Self(_mm_max_pd(floor.0, self.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        sse2!(Self(_mm_sqrt_pd(self.0)))
    }
    #[inline(always)]
    fn round_int(self) -> Self {
        let magic = Self::splat(6_755_399_441_055_744.0); // 1.5·2^52
        (self + magic) - magic
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        sse2!({
            let bits = _mm_castpd_si128(self.0);
            // The biased exponent placed in the mantissa of 2^52 converts
            // int64 → f64 without AVX-512's cvtepi64.
            let biased = _mm_or_si128(
                _mm_srli_epi64::<52>(bits),
                _mm_castpd_si128(_mm_set1_pd(4_503_599_627_370_496.0)),
            );
            let e = _mm_sub_pd(
                _mm_castsi128_pd(biased),
                _mm_set1_pd(4_503_599_627_370_496.0 + 1023.0),
            );
            let m = _mm_or_si128(
                _mm_and_si128(bits, _mm_set1_epi64x(0x000f_ffff_ffff_ffff)),
                _mm_set1_epi64x(0x3ff0_0000_0000_0000),
            );
            (Self(e), Self(_mm_castsi128_pd(m)))
        })
    }
    #[inline(always)]
    fn scale_pow2(self, k: Self) -> Self {
        sse2!({
            let magic = _mm_set1_pd(INT_MAGIC_F64);
            let k_int = _mm_sub_epi64(
                _mm_castpd_si128(_mm_add_pd(k.0, magic)),
                _mm_castpd_si128(magic),
            );
            let k_bits = _mm_slli_epi64::<52>(k_int);
            Self(_mm_castsi128_pd(_mm_add_epi64(
                _mm_castpd_si128(self.0),
                k_bits,
            )))
        })
    }
    #[inline(always)]
    fn map_wide<F: WideFn<F64x2>>(self, f: &F) -> Self {
        f.call(self)
    }
    #[inline(always)]
    fn map_lanes(self, f: impl Fn(f64) -> f64) -> Self {
        let mut lanes = [0.0; 2];
        self.store(&mut lanes);
        Self::load(&lanes.map(f))
    }
    #[inline(always)]
    fn run_inner<K: InnerLoop>(inner: K) {
        inner_f64x2(inner);
    }
    #[inline(always)]
    fn pow_accurate(self, exponent: f64) -> Self {
        crate::pow::accurate_f64(self, exponent)
    }
    #[inline(always)]
    fn pow_fast(self, exponent: f64) -> Self {
        crate::pow::fast_f64(self, exponent)
    }
}

/// Runs `job` on 4 `f32` lanes. SSE2 is always present on x86-64.
#[inline(never)]
pub(crate) fn run_f32<J: Job<f32>>(job: J) -> J::Output {
    job.run::<F32x4>()
}

/// Runs `job` on 2 `f64` lanes.
#[inline(never)]
pub(crate) fn run_f64<J: Job<f64>>(job: J) -> J::Output {
    job.run::<F64x2>()
}

/// [`Lane::run_inner`]'s function for [`F32x4`].
#[inline(never)]
fn inner_f32x4<K: InnerLoop>(inner: K) {
    inner.run();
}

/// [`Lane::run_inner`]'s function for [`F64x2`].
#[inline(never)]
fn inner_f64x2<K: InnerLoop>(inner: K) {
    inner.run();
}
