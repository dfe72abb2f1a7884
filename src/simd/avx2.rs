//! The AVX2 + FMA backend: 8 `f32` / 4 `f64` lanes, fused `mul_add`.
//!
//! # Safety invariant
//!
//! Values of this module's lane types are only created inside
//! [`run_f32`] / [`run_f64`], which enter the `#[target_feature]` functions
//! only after run-time detection (or the build's target features) confirmed
//! AVX2 and FMA. Every `unsafe` block below relies on that alone: the
//! intrinsics are otherwise plain value operations.

use core::arch::x86_64::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use crate::lane::{load_short, sealed, store_short, InnerLoop, Lane, Pair, WideFn};
use crate::simd::Job;

cpufeatures::new!(avx2_fma, "avx2", "fma");

/// `true` if this CPU and OS support AVX2 and FMA (cached; no CPUID when
/// the build enables both).
#[inline]
pub(crate) fn available() -> bool {
    avx2_fma::get()
}

/// Evaluates AVX2/FMA intrinsics.
macro_rules! avx2 {
    ($e:expr) => {
        // SAFETY: the module's safety invariant: these lane values exist only
        // after AVX2 and FMA were detected, so the CPU has the instructions.
        unsafe { $e }
    };
}

/// 8 `f32` lanes in a YMM register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F32x8(__m256);
/// 4 `f64` lanes in a YMM register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F64x4(__m256d);
/// A lane mask of [`F32x8`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct M32x8(__m256);
/// A lane mask of [`F64x4`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct M64x4(__m256d);

macro_rules! ops {
    ($t:ident, $m:ident, $or:ident, $and:ident, $add:ident, $sub:ident, $mul:ident, $div:ident) => {
        impl Add for $t {
            type Output = Self;
            #[inline(always)]
            fn add(self, rhs: Self) -> Self {
                avx2!(Self($add(self.0, rhs.0)))
            }
        }
        impl Sub for $t {
            type Output = Self;
            #[inline(always)]
            fn sub(self, rhs: Self) -> Self {
                avx2!(Self($sub(self.0, rhs.0)))
            }
        }
        impl Mul for $t {
            type Output = Self;
            #[inline(always)]
            fn mul(self, rhs: Self) -> Self {
                avx2!(Self($mul(self.0, rhs.0)))
            }
        }
        impl Div for $t {
            type Output = Self;
            #[inline(always)]
            fn div(self, rhs: Self) -> Self {
                avx2!(Self($div(self.0, rhs.0)))
            }
        }
        impl BitOr for $m {
            type Output = Self;
            #[inline(always)]
            fn bitor(self, rhs: Self) -> Self {
                avx2!(Self($or(self.0, rhs.0)))
            }
        }
        impl BitAnd for $m {
            type Output = Self;
            #[inline(always)]
            fn bitand(self, rhs: Self) -> Self {
                avx2!(Self($and(self.0, rhs.0)))
            }
        }
        impl sealed::Sealed for $t {}
    };
}

ops!(
    F32x8,
    M32x8,
    _mm256_or_ps,
    _mm256_and_ps,
    _mm256_add_ps,
    _mm256_sub_ps,
    _mm256_mul_ps,
    _mm256_div_ps
);
ops!(
    F64x4,
    M64x4,
    _mm256_or_pd,
    _mm256_and_pd,
    _mm256_add_pd,
    _mm256_sub_pd,
    _mm256_mul_pd,
    _mm256_div_pd
);

const ROUND_NEAREST: i32 = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;

impl Lane for F32x8 {
    type Scalar = f32;
    type Mask = M32x8;
    /// The two `f64` halves as one [`Pair`], so their work interleaves.
    type Wide = Pair<F64x4>;
    const LANES: usize = 8;
    const FUSES_MUL_ADD: bool = true;

    #[inline(always)]
    fn splat(value: f32) -> Self {
        avx2!(Self(_mm256_set1_ps(value)))
    }
    #[inline(always)]
    fn load(values: &[f32]) -> Self {
        let Some(values) = values.get(..8) else {
            return load_short(values);
        };
        // SAFETY: `values` has exactly 8 elements, `loadu` is unaligned, and
        // AVX is present (module invariant).
        Self(unsafe { _mm256_loadu_ps(values.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        let Some(out) = out.get_mut(..8) else {
            return store_short(self, out);
        };
        // SAFETY: `out` has exactly 8 elements, `storeu` is unaligned, and
        // AVX is present (module invariant).
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn store_stream(self, out: &mut [f32]) {
        let Some(out) = out.get_mut(..8) else {
            return store_short(self, out);
        };
        if out.as_ptr().align_offset(32) == 0 {
            // SAFETY: `out` has exactly 8 elements and is 32-byte
            // aligned, as the streaming store requires; the CPU has the
            // instruction (module invariant).
            unsafe { _mm256_stream_ps(out.as_mut_ptr(), self.0) }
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
        avx2!(Self(_mm256_fmadd_ps(a.0, b.0, c.0)))
    }
    #[inline(always)]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self {
        avx2!(Self(_mm256_fmsub_ps(a.0, b.0, c.0)))
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> M32x8 {
        avx2!(M32x8(_mm256_cmp_ps::<_CMP_LE_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> M32x8 {
        avx2!(M32x8(_mm256_cmp_ps::<_CMP_LT_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_lt(self, rhs: Self) -> M32x8 {
        avx2!(M32x8(_mm256_cmp_ps::<_CMP_NLT_UQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_le(self, rhs: Self) -> M32x8 {
        avx2!(M32x8(_mm256_cmp_ps::<_CMP_NLE_UQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn select(mask: M32x8, if_true: Self, if_false: Self) -> Self {
        avx2!(Self(_mm256_blendv_ps(if_false.0, if_true.0, mask.0)))
    }
    #[inline(always)]
    fn max0(self) -> Self {
        avx2!(Self(_mm256_max_ps(_mm256_setzero_ps(), self.0)))
    }
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        avx2!(Self(_mm256_max_ps(floor.0, self.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        avx2!(Self(_mm256_sqrt_ps(self.0)))
    }
    #[inline(always)]
    fn round_int(self) -> Self {
        avx2!(Self(_mm256_round_ps::<ROUND_NEAREST>(self.0)))
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        avx2!({
            let bits = _mm256_castps_si256(self.0);
            let biased = _mm256_srli_epi32::<23>(bits);
            let e = _mm256_cvtepi32_ps(_mm256_sub_epi32(biased, _mm256_set1_epi32(127)));
            let m = _mm256_or_si256(
                _mm256_and_si256(bits, _mm256_set1_epi32(0x007f_ffff)),
                _mm256_set1_epi32(0x3f80_0000),
            );
            (Self(e), Self(_mm256_castsi256_ps(m)))
        })
    }
    #[inline(always)]
    fn lookup16<const SHIFT: u32>(self, table: &[f32; 16]) -> Self {
        avx2!({
            // vpermps reads the low three bits of each index; the fourth,
            // moved to the sign bit, picks the table's half.
            let index =
                _mm256_srl_epi32(_mm256_castps_si256(self.0), _mm_cvtsi32_si128(SHIFT as i32));
            let low = _mm256_permutevar8x32_ps(Self::load(table).0, index);
            let high = _mm256_permutevar8x32_ps(Self::load(&table[8..]).0, index);
            let upper_half = _mm256_castsi256_ps(_mm256_slli_epi32::<28>(index));
            Self(_mm256_blendv_ps(low, high, upper_half))
        })
    }
    #[inline(always)]
    fn scale_pow2(self, k: Self) -> Self {
        avx2!({
            let k_bits = _mm256_slli_epi32::<23>(_mm256_cvtps_epi32(k.0));
            Self(_mm256_castsi256_ps(_mm256_add_epi32(
                _mm256_castps_si256(self.0),
                k_bits,
            )))
        })
    }
    #[inline(always)]
    fn map_wide<F: WideFn<Pair<F64x4>>>(self, f: &F) -> Self {
        let (lo, hi) = avx2!((
            F64x4(_mm256_cvtps_pd(_mm256_castps256_ps128(self.0))),
            F64x4(_mm256_cvtps_pd(_mm256_extractf128_ps::<1>(self.0))),
        ));
        let Pair(lo, hi) = f.call(Pair(lo, hi));
        avx2!(Self(_mm256_set_m128(
            _mm256_cvtpd_ps(hi.0),
            _mm256_cvtpd_ps(lo.0)
        )))
    }
    #[inline(always)]
    fn map_lanes(self, f: impl Fn(f32) -> f32) -> Self {
        let mut lanes = [0.0; 8];
        self.store(&mut lanes);
        Self::load(&lanes.map(f))
    }
    #[inline(always)]
    fn run_inner<K: InnerLoop>(inner: K) {
        // Called through an opaque pointer: rustc emits no `noinline` for
        // `#[target_feature]` functions, and LLVM inlined the once-called
        // block driver (its 14 KiB of buffers then cost every call).
        let function: unsafe fn(K) = inner_f32x8::<K>;
        // SAFETY: a value of this lane type exists only after the CPU
        // features were detected (module invariant).
        unsafe { core::hint::black_box(function)(inner) }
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

/// `2^52 + 2^51`, see the SSE2 backend.
const INT_MAGIC_F64: f64 = 6_755_399_441_055_744.0;
/// `2^52`.
const TWO_52: f64 = 4_503_599_627_370_496.0;

impl Lane for F64x4 {
    type Scalar = f64;
    type Mask = M64x4;
    type Wide = F64x4;
    const LANES: usize = 4;
    const FUSES_MUL_ADD: bool = true;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        avx2!(Self(_mm256_set1_pd(value)))
    }
    #[inline(always)]
    fn load(values: &[f64]) -> Self {
        let Some(values) = values.get(..4) else {
            return load_short(values);
        };
        // SAFETY: `values` has exactly 4 elements, `loadu` is unaligned, and
        // AVX is present (module invariant).
        Self(unsafe { _mm256_loadu_pd(values.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        let Some(out) = out.get_mut(..4) else {
            return store_short(self, out);
        };
        // SAFETY: `out` has exactly 4 elements, `storeu` is unaligned, and
        // AVX is present (module invariant).
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn store_stream(self, out: &mut [f64]) {
        let Some(out) = out.get_mut(..4) else {
            return store_short(self, out);
        };
        if out.as_ptr().align_offset(32) == 0 {
            // SAFETY: `out` has exactly 4 elements and is 32-byte
            // aligned, as the streaming store requires; the CPU has the
            // instruction (module invariant).
            unsafe { _mm256_stream_pd(out.as_mut_ptr(), self.0) }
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
        avx2!(Self(_mm256_fmadd_pd(a.0, b.0, c.0)))
    }
    #[inline(always)]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self {
        avx2!(Self(_mm256_fmsub_pd(a.0, b.0, c.0)))
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> M64x4 {
        avx2!(M64x4(_mm256_cmp_pd::<_CMP_LE_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> M64x4 {
        avx2!(M64x4(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_lt(self, rhs: Self) -> M64x4 {
        avx2!(M64x4(_mm256_cmp_pd::<_CMP_NLT_UQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_le(self, rhs: Self) -> M64x4 {
        avx2!(M64x4(_mm256_cmp_pd::<_CMP_NLE_UQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn select(mask: M64x4, if_true: Self, if_false: Self) -> Self {
        avx2!(Self(_mm256_blendv_pd(if_false.0, if_true.0, mask.0)))
    }
    #[inline(always)]
    fn max0(self) -> Self {
        avx2!(Self(_mm256_max_pd(_mm256_setzero_pd(), self.0)))
    }
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        avx2!(Self(_mm256_max_pd(floor.0, self.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        avx2!(Self(_mm256_sqrt_pd(self.0)))
    }
    #[inline(always)]
    fn round_int(self) -> Self {
        avx2!(Self(_mm256_round_pd::<ROUND_NEAREST>(self.0)))
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        avx2!({
            let bits = _mm256_castpd_si256(self.0);
            let biased = _mm256_or_si256(
                _mm256_srli_epi64::<52>(bits),
                _mm256_castpd_si256(_mm256_set1_pd(TWO_52)),
            );
            let e = _mm256_sub_pd(_mm256_castsi256_pd(biased), _mm256_set1_pd(TWO_52 + 1023.0));
            let m = _mm256_or_si256(
                _mm256_and_si256(bits, _mm256_set1_epi64x(0x000f_ffff_ffff_ffff)),
                _mm256_set1_epi64x(0x3ff0_0000_0000_0000),
            );
            (Self(e), Self(_mm256_castsi256_pd(m)))
        })
    }
    #[inline(always)]
    fn scale_pow2(self, k: Self) -> Self {
        avx2!({
            let magic = _mm256_set1_pd(INT_MAGIC_F64);
            let k_int = _mm256_sub_epi64(
                _mm256_castpd_si256(_mm256_add_pd(k.0, magic)),
                _mm256_castpd_si256(magic),
            );
            let k_bits = _mm256_slli_epi64::<52>(k_int);
            Self(_mm256_castsi256_pd(_mm256_add_epi64(
                _mm256_castpd_si256(self.0),
                k_bits,
            )))
        })
    }
    #[inline(always)]
    fn lookup16<const SHIFT: u32>(self, table: &[f64; 16]) -> Self {
        let index = avx2!(_mm256_and_si256(
            _mm256_srl_epi64(_mm256_castpd_si256(self.0), _mm_cvtsi32_si128(SHIFT as i32)),
            _mm256_set1_epi64x(15),
        ));
        // SAFETY: AVX2 by the module's invariant; the gather reads
        // `table[i]` with every `i ∈ 0..16` (masked just above), inside the
        // borrowed array. (Four entries of a 16-entry table would take four
        // permutes and three blends; one gather is fewer instructions.)
        unsafe { Self(_mm256_i64gather_pd::<8>(table.as_ptr(), index)) }
    }
    #[inline(always)]
    fn map_wide<F: WideFn<F64x4>>(self, f: &F) -> Self {
        f.call(self)
    }
    #[inline(always)]
    fn map_lanes(self, f: impl Fn(f64) -> f64) -> Self {
        let mut lanes = [0.0; 4];
        self.store(&mut lanes);
        Self::load(&lanes.map(f))
    }
    #[inline(always)]
    fn run_inner<K: InnerLoop>(inner: K) {
        // Called through an opaque pointer: rustc emits no `noinline` for
        // `#[target_feature]` functions, and LLVM inlined the once-called
        // block driver (its 14 KiB of buffers then cost every call).
        let function: unsafe fn(K) = inner_f64x4::<K>;
        // SAFETY: a value of this lane type exists only after the CPU
        // features were detected (module invariant).
        unsafe { core::hint::black_box(function)(inner) }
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

#[target_feature(enable = "avx2,fma")]
fn run_f32_enabled<J: Job<f32>>(job: J) -> J::Output {
    job.run::<F32x8>()
}

#[target_feature(enable = "avx2,fma")]
fn run_f64_enabled<J: Job<f64>>(job: J) -> J::Output {
    job.run::<F64x4>()
}

/// Runs `job` on 8 `f32` lanes (or gives it back without AVX2 and FMA.
#[inline]
pub(crate) fn run_f32<J: Job<f32>>(job: J) -> Result<J::Output, J> {
    if !available() {
        return Err(job);
    }
    // SAFETY: AVX2 and FMA were just detected.
    Ok(unsafe { run_f32_enabled(job) })
}

/// Runs `job` on 4 `f64` lanes (or gives it back without AVX2 and FMA.
#[inline]
pub(crate) fn run_f64<J: Job<f64>>(job: J) -> Result<J::Output, J> {
    if !available() {
        return Err(job);
    }
    // SAFETY: AVX2 and FMA were just detected.
    Ok(unsafe { run_f64_enabled(job) })
}

/// [`Lane::run_inner`]'s function for [`F32x8`].
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
fn inner_f32x8<K: InnerLoop>(inner: K) {
    inner.run();
}

/// [`Lane::run_inner`]'s function for [`F64x4`].
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
fn inner_f64x4<K: InnerLoop>(inner: K) {
    inner.run();
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::{available, F32x8, F64x4};
    use crate::lane::Lane;

    /// `lookup16` here (`f32`: two permutes and a blend; `f64`: a gather)
    /// against the default on the scalar lanes, for indices from both
    /// shifts of a spread of bit patterns (NaN, ±∞ and subnormals among
    /// them).
    #[test]
    fn lookup16_matches_the_portable_lanes() {
        if !available() {
            std::println!("skipped: this CPU has no AVX2 and FMA");
            return;
        }
        // SAFETY: AVX2 and FMA were detected just above.
        unsafe { compare_lookups() }
    }

    #[target_feature(enable = "avx2,fma")]
    fn compare_lookups() {
        let table: [f32; 16] = core::array::from_fn(|i| 1.0 + i as f32 * 0.0625);
        let mut bits: std::vec::Vec<u32> = (0..=u32::MAX).step_by(65_521).collect();
        bits.extend([0, 0x8000_0000, 0x7f80_0000, 0xff80_0000, 0x7fc0_0000, 1, 15]);
        bits.resize(bits.len().next_multiple_of(8), 7);
        for chunk in bits.chunks_exact(8) {
            let x: std::vec::Vec<f32> = chunk.iter().map(|&b| f32::from_bits(b)).collect();
            let (mut lo, mut hi) = ([0.0f32; 8], [0.0f32; 8]);
            F32x8::load(&x).lookup16::<0>(&table).store(&mut lo);
            F32x8::load(&x).lookup16::<19>(&table).store(&mut hi);
            for i in 0..8 {
                assert_eq!(lo[i], x[i].lookup16::<0>(&table), "{:#010x}", chunk[i]);
                assert_eq!(hi[i], x[i].lookup16::<19>(&table), "{:#010x}", chunk[i]);
            }
        }
        let table: [f64; 16] = core::array::from_fn(|i| 1.0 + i as f64 * 0.0625);
        let mut bits: std::vec::Vec<u64> = (0..=u64::MAX).step_by(0x0000_f0f1_0f0f_0f0f).collect();
        bits.extend([0, 1 << 63, 0x7ff0 << 48, 0xfff0 << 48, 0x7ff8 << 48, 1, 15]);
        bits.resize(bits.len().next_multiple_of(4), 7);
        for chunk in bits.chunks_exact(4) {
            let x: std::vec::Vec<f64> = chunk.iter().map(|&b| f64::from_bits(b)).collect();
            let (mut lo, mut hi) = ([0.0f64; 4], [0.0f64; 4]);
            F64x4::load(&x).lookup16::<0>(&table).store(&mut lo);
            F64x4::load(&x).lookup16::<48>(&table).store(&mut hi);
            for i in 0..4 {
                assert_eq!(lo[i], x[i].lookup16::<0>(&table), "{:#018x}", chunk[i]);
                assert_eq!(hi[i], x[i].lookup16::<48>(&table), "{:#018x}", chunk[i]);
            }
        }
    }
}
