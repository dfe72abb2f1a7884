//! The AVX-512F backend: 16 `f32` / 8 `f64` lanes in ZMM registers, mask
//! registers for compares, `getexp`/`getmant`/`scalef` for the exponent work.
//!
//! Explicit intrinsics keep 512-bit vectors: LLVM's tuning for this CPU
//! prefers 256-bit ones when auto-vectorizing, even inside
//! `#[target_feature(enable = "avx512f")]` functions. Every operation is
//! exact or correctly rounded like its AVX2 counterpart (and `mul_add`
//! fuses likewise), so both backends agree bit for bit, except
//! [`Lane::div_fast`] on `f32` (the fast tier's Blinn-Phong quotient): a
//! `rcp14` estimate refined by one Newton step here, a division on AVX2.
//!
//! # Safety invariant
//!
//! Values of this module's lane types are only created inside
//! [`run_f32`] / [`run_f64`], which enter the `#[target_feature]` functions
//! only after run-time detection (or the build's target features) confirmed
//! AVX-512F (with the OS saving ZMM state). Every `unsafe` block below
//! relies on that alone.

use core::arch::x86_64::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use crate::lane::{load_short, sealed, store_short, InnerLoop, Lane, Pair, WideFn};
use crate::real::Real;
use crate::simd::Job;

cpufeatures::new!(avx512f, "avx512f");

/// `true` if this CPU and OS support AVX-512F (cached; no CPUID when the
/// build enables it).
#[inline]
pub(crate) fn available() -> bool {
    avx512f::get()
}

/// Evaluates AVX-512F intrinsics.
macro_rules! avx512 {
    ($e:expr) => {
        // SAFETY: the module's safety invariant: these lane values exist only
        // after AVX-512F was detected, so the CPU has the instructions.
        unsafe { $e }
    };
}

/// 16 `f32` lanes in a ZMM register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F32x16(__m512);
/// 8 `f64` lanes in a ZMM register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F64x8(__m512d);
/// A mask register of 16 lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct M16(__mmask16);
/// A mask register of 8 lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct M8(__mmask8);

impl BitOr for M16 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl BitAnd for M16 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        Self(self.0 & rhs.0)
    }
}

impl BitOr for M8 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl BitAnd for M8 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        Self(self.0 & rhs.0)
    }
}

macro_rules! ops {
    ($t:ident, $add:ident, $sub:ident, $mul:ident, $div:ident) => {
        impl Add for $t {
            type Output = Self;
            #[inline(always)]
            fn add(self, rhs: Self) -> Self {
                avx512!(Self($add(self.0, rhs.0)))
            }
        }
        impl Sub for $t {
            type Output = Self;
            #[inline(always)]
            fn sub(self, rhs: Self) -> Self {
                avx512!(Self($sub(self.0, rhs.0)))
            }
        }
        impl Mul for $t {
            type Output = Self;
            #[inline(always)]
            fn mul(self, rhs: Self) -> Self {
                avx512!(Self($mul(self.0, rhs.0)))
            }
        }
        impl Div for $t {
            type Output = Self;
            #[inline(always)]
            fn div(self, rhs: Self) -> Self {
                avx512!(Self($div(self.0, rhs.0)))
            }
        }
        impl sealed::Sealed for $t {}
    };
}

ops!(
    F32x16,
    _mm512_add_ps,
    _mm512_sub_ps,
    _mm512_mul_ps,
    _mm512_div_ps
);
ops!(
    F64x8,
    _mm512_add_pd,
    _mm512_sub_pd,
    _mm512_mul_pd,
    _mm512_div_pd
);

const ROUND_NEAREST: i32 = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;

impl Lane for F32x16 {
    type Scalar = f32;
    type Mask = M16;
    /// The two `f64` halves as one [`Pair`], so their work interleaves.
    type Wide = Pair<F64x8>;
    const LANES: usize = 16;
    const FUSES_MUL_ADD: bool = true;
    const MASKED_MUL_ADD: bool = true;
    const FAST_SCALE_POW2: bool = true;

    #[inline(always)]
    fn splat(value: f32) -> Self {
        avx512!(Self(_mm512_set1_ps(value)))
    }
    #[inline(always)]
    fn load(values: &[f32]) -> Self {
        let Some(values) = values.get(..16) else {
            return load_short(values);
        };
        // SAFETY: `values` has exactly 16 elements, `loadu` is unaligned, and
        // AVX-512F is present (module invariant).
        Self(unsafe { _mm512_loadu_ps(values.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        let Some(out) = out.get_mut(..16) else {
            return store_short(self, out);
        };
        // SAFETY: `out` has exactly 16 elements, `storeu` is unaligned, and
        // AVX-512F is present (module invariant).
        unsafe { _mm512_storeu_ps(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn store_stream(self, out: &mut [f32]) {
        let Some(out) = out.get_mut(..16) else {
            return store_short(self, out);
        };
        if out.as_ptr().align_offset(64) == 0 {
            // SAFETY: `out` has exactly 16 elements and is 64-byte
            // aligned, as the streaming store requires; the CPU has the
            // instruction (module invariant).
            unsafe { _mm512_stream_ps(out.as_mut_ptr(), self.0) }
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
        avx512!(Self(_mm512_fmadd_ps(a.0, b.0, c.0)))
    }
    #[inline(always)]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self {
        avx512!(Self(_mm512_fmsub_ps(a.0, b.0, c.0)))
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> M16 {
        avx512!(M16(_mm512_cmp_ps_mask::<_CMP_LE_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> M16 {
        avx512!(M16(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_lt(self, rhs: Self) -> M16 {
        avx512!(M16(_mm512_cmp_ps_mask::<_CMP_NLT_UQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_le(self, rhs: Self) -> M16 {
        avx512!(M16(_mm512_cmp_ps_mask::<_CMP_NLE_UQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_lt_where(self, rhs: Self, gate: M16) -> M16 {
        avx512!(M16(_mm512_mask_cmp_ps_mask::<_CMP_NLT_UQ>(
            gate.0, self.0, rhs.0
        )))
    }
    #[inline(always)]
    fn square_where(self, mask: M16) -> Self {
        avx512!(Self(_mm512_maskz_mul_ps(mask.0, self.0, self.0)))
    }
    #[inline(always)]
    fn select(mask: M16, if_true: Self, if_false: Self) -> Self {
        avx512!(Self(_mm512_mask_blend_ps(mask.0, if_false.0, if_true.0)))
    }
    #[inline(always)]
    fn max0(self) -> Self {
        avx512!(Self(_mm512_max_ps(_mm512_setzero_ps(), self.0)))
    }
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        avx512!(Self(_mm512_max_ps(floor.0, self.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        avx512!(Self(_mm512_sqrt_ps(self.0)))
    }
    #[inline(always)]
    fn div_fast(self, divisor: Self) -> Self {
        // `rcp14`'s `2^-14` is architectural (AVX2's `rcpps` guarantees
        // only `1.5·2^-12`, too coarse for one step). The Newton step
        // refines the quotient, not the reciprocal: the same four
        // operations, and the remainder's FMA keeps the result within
        // `u + 2^-28` (see `Lane::div_fast`).
        avx512!({
            let estimate = _mm512_rcp14_ps(divisor.0);
            let quotient = _mm512_mul_ps(self.0, estimate);
            let remainder = _mm512_fnmadd_ps(divisor.0, quotient, self.0);
            Self(_mm512_fmadd_ps(remainder, estimate, quotient))
        })
    }
    #[inline(always)]
    fn round_int(self) -> Self {
        avx512!(Self(_mm512_roundscale_ps::<ROUND_NEAREST>(self.0)))
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        avx512!((
            Self(_mm512_getexp_ps(self.0)),
            Self(_mm512_getmant_ps::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_SRC>(
                self.0
            )),
        ))
    }
    #[inline(always)]
    fn scale_pow2(self, k: Self) -> Self {
        avx512!(Self(_mm512_scalef_ps(self.0, k.0)))
    }
    #[inline(always)]
    fn frexp_centered(self) -> (Self, Self) {
        avx512!({
            // getexp/getmant are exact for subnormals too; the split is
            // decided on the mantissa, as the default's.
            let e = _mm512_getexp_ps(self.0);
            let m = _mm512_getmant_ps::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_SRC>(self.0);
            let upper =
                _mm512_cmp_ps_mask::<_CMP_GE_OQ>(m, _mm512_set1_ps(<f32 as Real>::CENTRED_SPLIT));
            let m = _mm512_mask_mul_ps(m, upper, m, _mm512_set1_ps(0.5));
            let e = _mm512_mask_add_ps(e, upper, e, _mm512_set1_ps(1.0));
            (Self(e), Self(m))
        })
    }
    #[inline(always)]
    fn frexp(self) -> (Self, Self) {
        avx512!((
            Self(_mm512_getexp_ps(self.0)),
            Self(_mm512_getmant_ps::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_ZERO>(
                self.0
            )),
        ))
    }
    #[inline(always)]
    fn scale_pow2_floor(self, n: Self) -> Self {
        avx512!(Self(_mm512_scalef_ps(self.0, n.0)))
    }
    #[inline(always)]
    fn lookup16<const SHIFT: u32>(self, table: &[f32; 16]) -> Self {
        avx512!({
            // vpermps reads the low four bits of each index.
            let index =
                _mm512_srl_epi32(_mm512_castps_si512(self.0), _mm_cvtsi32_si128(SHIFT as i32));
            Self(_mm512_permutexvar_ps(index, Self::load(table).0))
        })
    }
    #[inline(always)]
    fn map_wide<F: WideFn<Pair<F64x8>>>(self, f: &F) -> Self {
        let (lo, hi) = avx512!((
            F64x8(_mm512_cvtps_pd(_mm512_castps512_ps256(self.0))),
            F64x8(_mm512_cvtps_pd(_mm256_castpd_ps(
                _mm512_extractf64x4_pd::<1>(_mm512_castps_pd(self.0))
            ))),
        ));
        let Pair(lo, hi) = f.call(Pair(lo, hi));
        avx512!({
            let lo = _mm256_castps_pd(_mm512_cvtpd_ps(lo.0));
            let hi = _mm256_castps_pd(_mm512_cvtpd_ps(hi.0));
            Self(_mm512_castpd_ps(_mm512_insertf64x4::<1>(
                _mm512_castpd256_pd512(lo),
                hi,
            )))
        })
    }
    #[inline(always)]
    fn map_lanes(self, f: impl Fn(f32) -> f32) -> Self {
        let mut lanes = [0.0; 16];
        self.store(&mut lanes);
        Self::load(&lanes.map(f))
    }
    #[inline(always)]
    fn run_inner<K: InnerLoop>(inner: K) {
        // Called through an opaque pointer: rustc emits no `noinline` for
        // `#[target_feature]` functions, and LLVM inlined the once-called
        // block driver (its 14 KiB of buffers then cost every call).
        let function: unsafe fn(K) = inner_f32x16::<K>;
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

impl Lane for F64x8 {
    type Scalar = f64;
    type Mask = M8;
    type Wide = F64x8;
    const LANES: usize = 8;
    const FUSES_MUL_ADD: bool = true;
    const MASKED_MUL_ADD: bool = true;
    const FAST_SCALE_POW2: bool = true;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        avx512!(Self(_mm512_set1_pd(value)))
    }
    #[inline(always)]
    fn load(values: &[f64]) -> Self {
        let Some(values) = values.get(..8) else {
            return load_short(values);
        };
        // SAFETY: `values` has exactly 8 elements, `loadu` is unaligned, and
        // AVX-512F is present (module invariant).
        Self(unsafe { _mm512_loadu_pd(values.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        let Some(out) = out.get_mut(..8) else {
            return store_short(self, out);
        };
        // SAFETY: `out` has exactly 8 elements, `storeu` is unaligned, and
        // AVX-512F is present (module invariant).
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn store_stream(self, out: &mut [f64]) {
        let Some(out) = out.get_mut(..8) else {
            return store_short(self, out);
        };
        if out.as_ptr().align_offset(64) == 0 {
            // SAFETY: `out` has exactly 8 elements and is 64-byte
            // aligned, as the streaming store requires; the CPU has the
            // instruction (module invariant).
            unsafe { _mm512_stream_pd(out.as_mut_ptr(), self.0) }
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
        avx512!(Self(_mm512_fmadd_pd(a.0, b.0, c.0)))
    }
    #[inline(always)]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self {
        avx512!(Self(_mm512_fmsub_pd(a.0, b.0, c.0)))
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> M8 {
        avx512!(M8(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> M8 {
        avx512!(M8(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_lt(self, rhs: Self) -> M8 {
        avx512!(M8(_mm512_cmp_pd_mask::<_CMP_NLT_UQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_le(self, rhs: Self) -> M8 {
        avx512!(M8(_mm512_cmp_pd_mask::<_CMP_NLE_UQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn not_lt_where(self, rhs: Self, gate: M8) -> M8 {
        avx512!(M8(_mm512_mask_cmp_pd_mask::<_CMP_NLT_UQ>(
            gate.0, self.0, rhs.0
        )))
    }
    #[inline(always)]
    fn square_where(self, mask: M8) -> Self {
        avx512!(Self(_mm512_maskz_mul_pd(mask.0, self.0, self.0)))
    }
    #[inline(always)]
    fn select(mask: M8, if_true: Self, if_false: Self) -> Self {
        avx512!(Self(_mm512_mask_blend_pd(mask.0, if_false.0, if_true.0)))
    }
    #[inline(always)]
    fn max0(self) -> Self {
        avx512!(Self(_mm512_max_pd(_mm512_setzero_pd(), self.0)))
    }
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        avx512!(Self(_mm512_max_pd(floor.0, self.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        avx512!(Self(_mm512_sqrt_pd(self.0)))
    }
    #[inline(always)]
    fn round_int(self) -> Self {
        avx512!(Self(_mm512_roundscale_pd::<ROUND_NEAREST>(self.0)))
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        avx512!((
            Self(_mm512_getexp_pd(self.0)),
            Self(_mm512_getmant_pd::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_SRC>(
                self.0
            )),
        ))
    }
    #[inline(always)]
    fn scale_pow2(self, k: Self) -> Self {
        avx512!(Self(_mm512_scalef_pd(self.0, k.0)))
    }
    #[inline(always)]
    fn frexp_centered(self) -> (Self, Self) {
        avx512!({
            // getexp/getmant are exact for subnormals too; the split is
            // decided on the mantissa, as the default's.
            let e = _mm512_getexp_pd(self.0);
            let m = _mm512_getmant_pd::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_SRC>(self.0);
            let upper =
                _mm512_cmp_pd_mask::<_CMP_GE_OQ>(m, _mm512_set1_pd(<f64 as Real>::CENTRED_SPLIT));
            let m = _mm512_mask_mul_pd(m, upper, m, _mm512_set1_pd(0.5));
            let e = _mm512_mask_add_pd(e, upper, e, _mm512_set1_pd(1.0));
            (Self(e), Self(m))
        })
    }
    #[inline(always)]
    fn frexp(self) -> (Self, Self) {
        avx512!((
            Self(_mm512_getexp_pd(self.0)),
            Self(_mm512_getmant_pd::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_ZERO>(
                self.0
            )),
        ))
    }
    #[inline(always)]
    fn scale_pow2_floor(self, n: Self) -> Self {
        avx512!(Self(_mm512_scalef_pd(self.0, n.0)))
    }
    #[inline(always)]
    fn lookup16<const SHIFT: u32>(self, table: &[f64; 16]) -> Self {
        avx512!({
            // vpermt2pd reads the low four bits of each index: three for the
            // entry, the fourth for the table's half.
            let index =
                _mm512_srl_epi64(_mm512_castpd_si512(self.0), _mm_cvtsi32_si128(SHIFT as i32));
            Self(_mm512_permutex2var_pd(
                Self::load(table).0,
                index,
                Self::load(&table[8..]).0,
            ))
        })
    }
    #[inline(always)]
    fn map_wide<F: WideFn<F64x8>>(self, f: &F) -> Self {
        f.call(self)
    }
    #[inline(always)]
    fn map_lanes(self, f: impl Fn(f64) -> f64) -> Self {
        let mut lanes = [0.0; 8];
        self.store(&mut lanes);
        Self::load(&lanes.map(f))
    }
    #[inline(always)]
    fn run_inner<K: InnerLoop>(inner: K) {
        // Called through an opaque pointer: rustc emits no `noinline` for
        // `#[target_feature]` functions, and LLVM inlined the once-called
        // block driver (its 14 KiB of buffers then cost every call).
        let function: unsafe fn(K) = inner_f64x8::<K>;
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

#[target_feature(enable = "avx512f")]
fn run_f32_enabled<J: Job<f32>>(job: J) -> J::Output {
    job.run::<F32x16>()
}

#[target_feature(enable = "avx512f")]
fn run_f64_enabled<J: Job<f64>>(job: J) -> J::Output {
    job.run::<F64x8>()
}

/// Runs `job` on 16 `f32` lanes (or gives it back without AVX-512F.
#[inline]
pub(crate) fn run_f32<J: Job<f32>>(job: J) -> Result<J::Output, J> {
    if !available() {
        return Err(job);
    }
    // SAFETY: AVX-512F was just detected.
    Ok(unsafe { run_f32_enabled(job) })
}

/// Runs `job` on 8 `f64` lanes (or gives it back without AVX-512F.
#[inline]
pub(crate) fn run_f64<J: Job<f64>>(job: J) -> Result<J::Output, J> {
    if !available() {
        return Err(job);
    }
    // SAFETY: AVX-512F was just detected.
    Ok(unsafe { run_f64_enabled(job) })
}

/// [`Lane::run_inner`]'s function for [`F32x16`].
#[target_feature(enable = "avx512f")]
#[inline(never)]
fn inner_f32x16<K: InnerLoop>(inner: K) {
    inner.run();
}

/// [`Lane::run_inner`]'s function for [`F64x8`].
#[target_feature(enable = "avx512f")]
#[inline(never)]
fn inner_f64x8<K: InnerLoop>(inner: K) {
    inner.run();
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::{available, F32x16, F64x8};
    use crate::lane::Lane;

    /// `frexp_centered` here (`getexp`/`getmant`) against the default's on
    /// the scalar lanes, bit for bit: the top binade (where `x·√2`
    /// overflows), both sides of the split, subnormals, and a spread of
    /// every binade.
    #[test]
    fn frexp_centered_matches_the_portable_lanes() {
        if !available() {
            std::println!("skipped: this CPU has no AVX-512F");
            return;
        }
        // SAFETY: AVX-512F was detected just above.
        unsafe { compare_frexp() }
    }

    #[target_feature(enable = "avx512f")]
    fn compare_frexp() {
        let split = <f32 as crate::Real>::CENTRED_SPLIT.to_bits();
        let mut bits: std::vec::Vec<u32> = (1..0x7f80_0000).step_by(4099).collect();
        bits.extend(0x7f7f_0000..0x7f80_0000);
        bits.extend(1..0x1000);
        bits.extend(
            (0..250).flat_map(|e| (split - 2..split + 2).map(move |b| b - 0x3f80_0000 + (e << 23))),
        );
        bits.resize(bits.len().next_multiple_of(16), 1);
        for chunk in bits.chunks_exact(16) {
            let x: std::vec::Vec<f32> = chunk.iter().map(|&b| f32::from_bits(b)).collect();
            let (e, m) = F32x16::load(&x).frexp_centered();
            let (mut es, mut ms) = ([0.0; 16], [0.0; 16]);
            e.store(&mut es);
            m.store(&mut ms);
            for i in 0..16 {
                let (want_e, want_m) = x[i].frexp_centered();
                assert_eq!(
                    (es[i].to_bits(), ms[i].to_bits()),
                    (want_e.to_bits(), want_m.to_bits()),
                    "{:e} ({:#010x})",
                    x[i],
                    chunk[i]
                );
            }
        }
        let mut bits: std::vec::Vec<u64> = (1..0x7ff0_0000_0000_0000)
            .step_by(0x0000_1000_0001_3001)
            .collect();
        bits.extend(0x7fef_ffff_ffff_0000..0x7ff0_0000_0000_0000);
        bits.extend(1..0x1000);
        bits.resize(bits.len().next_multiple_of(8), 1);
        for chunk in bits.chunks_exact(8) {
            let x: std::vec::Vec<f64> = chunk.iter().map(|&b| f64::from_bits(b)).collect();
            let (e, m) = F64x8::load(&x).frexp_centered();
            let (mut es, mut ms) = ([0.0; 8], [0.0; 8]);
            e.store(&mut es);
            m.store(&mut ms);
            for i in 0..8 {
                let (want_e, want_m) = x[i].frexp_centered();
                assert_eq!(
                    (es[i].to_bits(), ms[i].to_bits()),
                    (want_e.to_bits(), want_m.to_bits()),
                    "{:e} ({:#018x})",
                    x[i],
                    chunk[i]
                );
            }
        }
    }

    /// `div_fast` (the `rcp14` estimate and one Newton step) lane by lane
    /// against the `f64` quotient: within the documented `(u + 2^-28)·|q| +
    /// 2^-149/|d|` for normal divisors up to `2^126` and normal quotients
    /// up to `2^127`
    /// (divisors over every binade's mantissas, numerators over the
    /// `f32_probe` spread), exact where the quotient is an `f32` (products
    /// `k·d` over `d`, from `2^-124` on), NaN for a NaN operand.
    #[test]
    fn div_fast_is_within_its_bound() {
        if !available() {
            std::println!("skipped: this CPU has no AVX-512F");
            return;
        }
        // SAFETY: AVX-512F was detected just above.
        unsafe { check_div_fast() }
    }

    #[target_feature(enable = "avx512f")]
    fn check_div_fast() {
        let relative = f64::powi(2.0, -24) + f64::powi(2.0, -28);
        let normal = |x: f64| x.is_finite() && x.abs() >= f64::from(f32::MIN_POSITIVE);
        let numerators: std::vec::Vec<f32> = f32_probe()
            .into_iter()
            .filter(|x| x.is_finite())
            .step_by(97)
            .collect();
        let divisors = (0x0080_0000u32..0x7f00_0000)
            .step_by(65_537)
            .map(f32::from_bits);
        let (mut checked, mut worst) = (0usize, 0.0f64);
        for d in divisors.chain([1.0, 2.0, 3.0, 4.0, -0.75]) {
            for chunk in numerators.chunks_exact(16) {
                let mut got = [0.0f32; 16];
                F32x16::load(chunk)
                    .div_fast(F32x16::splat(d))
                    .store(&mut got);
                for (&n, &q) in chunk.iter().zip(&got) {
                    let exact = f64::from(n) / f64::from(d);
                    if !normal(exact) || exact.abs() > f64::powi(2.0, 127) {
                        continue;
                    }
                    let error = (f64::from(q) - exact).abs();
                    let bound = relative * exact.abs() + f64::powi(2.0, -149) / f64::from(d).abs();
                    assert!(
                        error <= bound,
                        "{n:e} / {d:e}: {q:e} ({error:e}, bound {bound:e})"
                    );
                    if n.abs() >= f32::powi(2.0, -113) {
                        worst = worst.max(error / exact.abs());
                    }
                    checked += 1;
                }
            }
            let multiples: [f32; 16] = core::array::from_fn(|k| (k as f32 + 1.0) * d);
            let mut got = [0.0f32; 16];
            F32x16::load(&multiples)
                .div_fast(F32x16::splat(d))
                .store(&mut got);
            for (k, (&n, &q)) in multiples.iter().zip(&got).enumerate() {
                // Exact from `|n| ≥ 2^-124` on: below, the remainder's
                // subnormal rounding may move the quotient by an ULP.
                if f64::from(n) == (k as f64 + 1.0) * f64::from(d)
                    && n.abs() >= 4.0 * f32::MIN_POSITIVE
                {
                    assert_eq!(q, k as f32 + 1.0, "{n:e} / {d:e}");
                }
            }
        }
        assert!(checked > 100_000, "{checked}");
        std::println!(
            "div_fast: {checked} quotients, max relative error {worst:e} for numerators from 2^-113 on \
             (relative bound {relative:e})"
        );
        let mut got = [0.0f32; 16];
        F32x16::splat(f32::NAN)
            .div_fast(F32x16::splat(2.0))
            .store(&mut got);
        assert!(got.iter().all(|q| q.is_nan()));
        F32x16::splat(1.0)
            .div_fast(F32x16::splat(f32::NAN))
            .store(&mut got);
        assert!(got.iter().all(|q| q.is_nan()));
    }

    /// Bit patterns of `f32`: a spread of every binade of both signs,
    /// subnormals, the top binade, ±0, ±∞ and a NaN, in whole registers.
    fn f32_probe() -> std::vec::Vec<f32> {
        let mut bits: std::vec::Vec<u32> = (1..0x7f80_0000).step_by(4099).collect();
        bits.extend(0x7f7f_f000..0x7f80_0000);
        bits.extend(1..0x1000);
        let negative: std::vec::Vec<u32> =
            bits.iter().step_by(7).map(|b| b | 0x8000_0000).collect();
        bits.extend(negative);
        bits.extend([0, 0x8000_0000, 0x7f80_0000, 0xff80_0000, 0x7fc0_0000]);
        bits.resize(bits.len().next_multiple_of(16), 1);
        bits.into_iter().map(f32::from_bits).collect()
    }

    /// The same for `f64`.
    fn f64_probe() -> std::vec::Vec<f64> {
        let mut bits: std::vec::Vec<u64> = (1..0x7ff0_0000_0000_0000)
            .step_by(0x0000_1000_0001_3001)
            .collect();
        bits.extend(0x7fef_ffff_ffff_f000..0x7ff0_0000_0000_0000);
        bits.extend(1..0x1000);
        let negative: std::vec::Vec<u64> = bits.iter().step_by(7).map(|b| b | (1 << 63)).collect();
        bits.extend(negative);
        bits.extend([0, 1 << 63, 0x7ff0 << 48, 0xfff0 << 48, 0x7ff8 << 48]);
        bits.resize(bits.len().next_multiple_of(8), 1);
        bits.into_iter().map(f64::from_bits).collect()
    }

    /// `frexp`, `scale_pow2_floor` and `lookup16` here (`getexp`/`getmant`,
    /// `scalef`, the permutes) against the defaults on the scalar lanes, bit
    /// for bit, on [`f32_probe`] and [`f64_probe`] (`m` is unspecified for
    /// NaN; `scale_pow2_floor` on `m ∈ [1, 2)` times a spread of exponents).
    #[test]
    fn exponent_ops_and_lookups_match_the_portable_lanes() {
        if !available() {
            std::println!("skipped: this CPU has no AVX-512F");
            return;
        }
        // SAFETY: AVX-512F was detected just above.
        unsafe {
            compare_f32_ops();
            compare_f64_ops();
        }
    }

    /// The bit-for-bit comparison of `frexp`, `lookup16` (both shifts) and
    /// `scale_pow2_floor` for one lane type against its scalar's defaults.
    macro_rules! compare_ops {
        ($name:ident, $lanes:ident, $t:ident, $n:literal, $probe:ident, $shift:literal, $span:literal, $step:literal) => {
            #[target_feature(enable = "avx512f")]
            fn $name() {
                let table: [$t; 16] = core::array::from_fn(|i| 1.0 + i as $t * 0.0625);
                let x = $probe();
                for (c, chunk) in x.chunks_exact($n).enumerate() {
                    let lanes = $lanes::load(chunk);
                    let (e, m) = lanes.frexp();
                    let (mut es, mut ms, mut lo, mut hi, mut sc) =
                        ([0.0 as $t; $n], [0.0; $n], [0.0; $n], [0.0; $n], [0.0; $n]);
                    e.store(&mut es);
                    m.store(&mut ms);
                    lanes.lookup16::<0>(&table).store(&mut lo);
                    lanes.lookup16::<$shift>(&table).store(&mut hi);
                    // n over ±span/2 in steps that hit fractions, both signs.
                    let ns: [$t; $n] = core::array::from_fn(|i| {
                        (c as $t * 0.37 + i as $t * $step) % $span - $span / 2.0
                    });
                    // Bases in [½, 2): the mantissas, every other one times
                    // 0.6 (the pow scales values in [0.978, 2)).
                    let bases: [$t; $n] = core::array::from_fn(|i| {
                        let m = if ms[i].is_finite() { ms[i] } else { 1.5 };
                        if i % 2 == 1 {
                            m * 0.6
                        } else {
                            m
                        }
                    });
                    $lanes::load(&bases)
                        .scale_pow2_floor($lanes::load(&ns))
                        .store(&mut sc);
                    for i in 0..$n {
                        let (want_e, want_m) = chunk[i].frexp();
                        let what = (chunk[i], chunk[i].to_bits());
                        assert_eq!(es[i].to_bits(), want_e.to_bits(), "frexp e of {what:?}");
                        if !chunk[i].is_nan() {
                            assert_eq!(ms[i].to_bits(), want_m.to_bits(), "frexp m of {what:?}");
                        }
                        assert_eq!(
                            lo[i],
                            chunk[i].lookup16::<0>(&table),
                            "lookup16 of {what:?}"
                        );
                        assert_eq!(
                            hi[i],
                            chunk[i].lookup16::<$shift>(&table),
                            "lookup16 of {what:?}"
                        );
                        assert_eq!(
                            sc[i].to_bits(),
                            bases[i].scale_pow2_floor(ns[i]).to_bits(),
                            "{}·2^⌊{}⌋",
                            bases[i],
                            ns[i]
                        );
                    }
                }
                for n in [$t::INFINITY, $t::NEG_INFINITY, $t::MAX, -$t::MAX, 1e9, -1e9] {
                    let mut got = [0.0 as $t; $n];
                    $lanes::splat(1.75)
                        .scale_pow2_floor($lanes::splat(n))
                        .store(&mut got);
                    assert_eq!(
                        got[0].to_bits(),
                        (1.75 as $t).scale_pow2_floor(n).to_bits(),
                        "1.75·2^⌊{n}⌋"
                    );
                }
                let mut got = [0.0 as $t; $n];
                $lanes::splat($t::NAN)
                    .scale_pow2_floor($lanes::splat($t::INFINITY))
                    .store(&mut got);
                assert_eq!(got[0], $t::INFINITY, "scalef(NaN, +∞)");
                assert_eq!(
                    $t::NAN.scale_pow2_floor($t::INFINITY),
                    $t::INFINITY,
                    "the default's"
                );
            }
        };
    }

    compare_ops!(compare_f32_ops, F32x16, f32, 16, f32_probe, 19, 600.0, 37.5);
    compare_ops!(compare_f64_ops, F64x8, f64, 8, f64_probe, 48, 4400.0, 301.5);
}
