//! The scalar types the crate computes in: `f32` and `f64`.

use core::fmt::{Debug, Display};
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::lane::Lane;
use crate::vector::Vector3;

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A floating-point scalar the models are evaluated in: `f32` or `f64`.
///
/// Sealed: implemented for exactly `f32` and `f64`. The transcendental
/// functions come from the platform's libm through `std` when the `std`
/// feature is on and the `libm` feature is off, and from the `libm` crate
/// otherwise; both are within 1 ULP of the correctly rounded result
/// (glibc and musl/`libm` documented bounds).
pub trait Real:
    sealed::Sealed
    + Lane<Scalar = Self, Mask = bool>
    + crate::simd::Dispatch
    + crate::compiled::Compiled
    + Copy
    + Debug
    + Display
    + Default
    + PartialEq
    + PartialOrd
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// The accurate-tier `pow` on any lanes of this scalar type.
    #[doc(hidden)]
    #[must_use]
    fn pow_accurate_lanes<L: Lane<Scalar = Self>>(x: L, exponent: Self) -> L;

    /// The fast-tier `pow` polynomial path on any lanes of this scalar type.
    #[doc(hidden)]
    #[must_use]
    fn pow_fast_lanes<L: Lane<Scalar = Self>>(x: L, exponent: Self) -> L;

    /// The fast tier's table path for `exponent > 0` (`f32`; the polynomial
    /// path for `f64`), without the per-call checks of the exponent; `+0`
    /// where `gate` is clear.
    #[doc(hidden)]
    #[must_use]
    fn pow_table_lanes<L: Lane<Scalar = Self>>(x: L, exponent: Self, gate: L::Mask) -> L;

    /// The glam vector type with this scalar: `Vec3` for `f32`, `DVec3` for `f64`.
    type Vec3: Vector3<Scalar = Self>;
    /// The 16-byte aligned glam vector: `Vec3A` for `f32`; `DVec3` for `f64`
    /// (glam has no aligned `f64` variant).
    type Vec3A: Vector3<Scalar = Self>;

    /// `0`.
    const ZERO: Self;
    /// `1`.
    const ONE: Self;
    /// `2`.
    const TWO: Self;
    /// `π`.
    const PI: Self;
    /// `1/π`.
    const FRAC_1_PI: Self;
    /// `1/2`.
    const HALF: Self;
    /// `√2`.
    const SQRT_2: Self;
    /// The smallest positive normal value.
    const MIN_POSITIVE: Self;
    /// `+∞`.
    const INFINITY: Self;
    /// `MAX_EXP − 1`: `2^y` overflows for `y ≥` this plus 1; used as the
    /// overflow threshold of the batch `pow`.
    #[doc(hidden)]
    const MAX_EXP_POW2: Self;
    /// `log2` of the power of two that lifts every subnormal into the
    /// normal range (25 for `f32`, 54 for `f64`: the significand's digits
    /// plus one).
    #[doc(hidden)]
    const SUBNORMAL_SCALE_LOG2: Self;
    /// The least mantissa `m ∈ [1, 2)` whose product with `√2` (both
    /// rounded to `Self`) rounds to 2: [`Lane::frexp_centered`] halves the
    /// mantissas from here on, which is `e = floor(log2(x·√2))` decided
    /// without forming `x·√2` (that overflows in the top binade).
    #[doc(hidden)]
    const CENTRED_SPLIT: Self;
    /// The machine epsilon (`2^-23` for `f32`, `2^-52` for `f64`).
    const EPSILON: Self;

    /// Converts from `f64`, rounding to nearest.
    #[must_use]
    fn from_f64(value: f64) -> Self;
    /// Converts to `f64` exactly.
    #[must_use]
    fn to_f64(self) -> f64;
    /// The square root, correctly rounded; used by [`Lane::sqrt`].
    #[doc(hidden)]
    #[must_use]
    fn sqrt_real(self) -> Self;
    /// `self^exponent` within 1 ULP; `x^0 = 1` for every `x`, `0^e = 0` for `e > 0`.
    #[must_use]
    fn powf(self, exponent: Self) -> Self;
    /// `2^self` within 1 ULP.
    #[must_use]
    fn exp2(self) -> Self;
    /// The sine, within 1 ULP.
    #[must_use]
    fn sin(self) -> Self;
    /// The cosine, within 1 ULP.
    #[must_use]
    fn cos(self) -> Self;
    /// The arc cosine, within 1 ULP; NaN outside `[-1, 1]`.
    #[must_use]
    fn acos(self) -> Self;
    /// The absolute value.
    #[must_use]
    fn abs(self) -> Self;
    /// `true` unless NaN or ±∞.
    #[must_use]
    fn is_finite(self) -> bool;
    /// `true` for NaN.
    #[must_use]
    fn is_nan(self) -> bool;
    /// The four bits of the bit pattern from bit `shift` up, for
    /// [`Lane::lookup16`].
    #[doc(hidden)]
    #[must_use]
    fn nibble(self, shift: u32) -> usize;
}

/// The largest finite `T`: `(2 − ε)·2^(MAX_EXP − 1)`, exact in `f64`.
#[inline]
pub(crate) fn largest_finite<T: Real>() -> T {
    let top = f64::from_bits((T::MAX_EXP_POW2.to_f64() as u64 + 1023) << 52);
    T::from_f64((2.0 - T::EPSILON.to_f64()) * top)
}

macro_rules! impl_real {
    ($t:ident, $vec:ty, $veca:ty, $libm_suffix:ident, $centred_split:expr) => {
        impl Real for $t {
            type Vec3 = $vec;
            type Vec3A = $veca;

            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const TWO: Self = 2.0;
            const PI: Self = core::$t::consts::PI;
            const FRAC_1_PI: Self = core::$t::consts::FRAC_1_PI;
            const EPSILON: Self = $t::EPSILON;
            const SUBNORMAL_SCALE_LOG2: Self = ($t::MANTISSA_DIGITS + 1) as $t;
            const HALF: Self = 0.5;
            const SQRT_2: Self = core::$t::consts::SQRT_2;
            const MIN_POSITIVE: Self = $t::MIN_POSITIVE;
            const INFINITY: Self = $t::INFINITY;
            const MAX_EXP_POW2: Self = ($t::MAX_EXP - 1) as $t;
            const CENTRED_SPLIT: Self = $centred_split;

            #[inline(always)]
            fn pow_accurate_lanes<L: Lane<Scalar = Self>>(x: L, exponent: Self) -> L {
                impl_real!(@pow $t, accurate)(x, exponent)
            }
            #[inline(always)]
            fn pow_fast_lanes<L: Lane<Scalar = Self>>(x: L, exponent: Self) -> L {
                impl_real!(@pow $t, fast)(x, exponent)
            }
            #[inline(always)]
            fn pow_table_lanes<L: Lane<Scalar = Self>>(x: L, exponent: Self, gate: L::Mask) -> L {
                impl_real!(@pow $t, table)(x, exponent, gate)
            }
            #[inline]
            fn from_f64(value: f64) -> Self {
                value as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn sqrt_real(self) -> Self {
                impl_real!(@call $t, $libm_suffix, sqrt, self)
            }
            #[inline]
            fn powf(self, exponent: Self) -> Self {
                impl_real!(@call2 $t, $libm_suffix, powf, pow, self, exponent)
            }
            #[inline]
            fn exp2(self) -> Self {
                impl_real!(@call $t, $libm_suffix, exp2, self)
            }
            #[inline]
            fn sin(self) -> Self {
                impl_real!(@call $t, $libm_suffix, sin, self)
            }
            #[inline]
            fn cos(self) -> Self {
                impl_real!(@call $t, $libm_suffix, cos, self)
            }
            #[inline]
            fn acos(self) -> Self {
                impl_real!(@call $t, $libm_suffix, acos, self)
            }
            #[inline]
            fn abs(self) -> Self {
                $t::from_bits(self.to_bits() & !(-0.0 as $t).to_bits())
            }
            #[inline]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
            #[inline]
            fn is_nan(self) -> bool {
                $t::is_nan(self)
            }
            #[inline(always)]
            fn nibble(self, shift: u32) -> usize {
                // The mask keeps the value below 16, so the cast is exact.
                ((self.to_bits() >> shift) & 15) as usize
            }
        }
    };
    (@call $t:ident, $s:ident, $f:ident, $x:expr) => {{
        #[cfg(all(feature = "std", not(feature = "libm")))]
        {
            $t::$f($x)
        }
        #[cfg(not(all(feature = "std", not(feature = "libm"))))]
        {
            impl_real!(@libm $s, $f)($x)
        }
    }};
    (@call2 $t:ident, $s:ident, $f:ident, $libm_f:ident, $x:expr, $y:expr) => {{
        #[cfg(all(feature = "std", not(feature = "libm")))]
        {
            $t::$f($x, $y)
        }
        #[cfg(not(all(feature = "std", not(feature = "libm"))))]
        {
            impl_real!(@libm $s, $libm_f)($x, $y)
        }
    }};
    (@pow f32, accurate) => { crate::pow::accurate_f32 };
    (@pow f32, fast) => { crate::pow::fast_f32 };
    (@pow f64, accurate) => { crate::pow::accurate_f64 };
    (@pow f64, fast) => { crate::pow::fast_f64 };
    (@pow f32, table) => { crate::pow::table_f32 };
    (@pow f64, table) => { crate::pow::table_f64 };
    (@libm f, sqrt) => { libm::sqrtf };
    (@libm f, pow) => { libm::powf };
    (@libm f, exp2) => { libm::exp2f };
    (@libm f, sin) => { libm::sinf };
    (@libm f, cos) => { libm::cosf };
    (@libm f, acos) => { libm::acosf };
    (@libm d, sqrt) => { libm::sqrt };
    (@libm d, pow) => { libm::pow };
    (@libm d, exp2) => { libm::exp2 };
    (@libm d, sin) => { libm::sin };
    (@libm d, cos) => { libm::cos };
    (@libm d, acos) => { libm::acos };
}

// The splits: next above `f32`'s `√2`, next below `f64`'s (tests/pow.rs
// checks both against their definition).
impl_real!(f32, glam::Vec3, glam::Vec3A, f, f32::from_bits(0x3fb5_04f4));
impl_real!(
    f64,
    glam::DVec3,
    glam::DVec3,
    d,
    f64::from_bits(0x3ff6_a09e_667f_3bcc)
);

#[cfg(test)]
mod tests {
    #[test]
    fn largest_finite_is_max() {
        assert_eq!(super::largest_finite::<f32>(), f32::MAX);
        assert_eq!(super::largest_finite::<f64>(), f64::MAX);
    }
}
