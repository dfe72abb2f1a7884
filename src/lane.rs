//! The lane abstraction the shading kernels are written over.
//!
//! Every kernel in [`crate::kernel`] is generic over a [`Lane`]: a scalar
//! (`f32`, `f64`: one lane) or a SIMD register of several. Backends supply
//! only these operations; the shading logic exists once.

use core::ops::{Add, BitOr, Div, Mul, Sub};

use crate::real::Real;

/// One or more floating-point lanes the kernels compute on.
///
/// Implemented for `f32` and `f64` (one lane each) and, by the SIMD backends,
/// for register types. The operations are IEEE-754 lane by lane, rounded to
/// nearest, with the exceptions stated on each method.
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// The scalar in each lane.
    type Scalar: Real;
    /// A per-lane boolean.
    type Mask: Copy + BitOr<Output = Self::Mask>;
    /// The number of lanes.
    const LANES: usize;

    /// Every lane set to `value`.
    #[must_use]
    fn splat(value: Self::Scalar) -> Self;

    /// `a·b + c`. Fused (one rounding) on backends with FMA; a separate
    /// multiply and add (two roundings) on the others, including the scalar
    /// `f32`/`f64` lanes, where a software `fma` would cost ~20x. Rust never
    /// fuses `a * b + c` by itself, so every place where fusing is allowed
    /// says so by calling this.
    #[must_use]
    fn mul_add(a: Self, b: Self, c: Self) -> Self;

    /// Per lane `self ≤ rhs` (false if either is NaN).
    #[must_use]
    fn le(self, rhs: Self) -> Self::Mask;

    /// Per lane `if mask { if_true } else { if_false }`.
    #[must_use]
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;

    /// Per lane `self` if `self > 0`, else `+0`; NaN stays NaN; `-0` stays `-0`
    /// (x86's `maxps(0, x)`: the second operand wins on NaN, so every
    /// backend agrees bit for bit).
    #[must_use]
    fn max0(self) -> Self;

    /// The square root, correctly rounded.
    #[must_use]
    fn sqrt(self) -> Self;

    /// `self^exponent` for `self ∈ [0, 1]` (or NaN, or `-0`) and a finite
    /// `exponent ≥ 0`, within 1 ULP; `x^0 = 1` for every `x`, `0^e = 0` for
    /// `e > 0`.
    #[must_use]
    fn pow(self, exponent: Self::Scalar) -> Self;
}

macro_rules! impl_scalar_lane {
    ($t:ty) => {
        impl Lane for $t {
            type Scalar = $t;
            type Mask = bool;
            const LANES: usize = 1;

            #[inline(always)]
            fn splat(value: $t) -> Self {
                value
            }
            #[inline(always)]
            fn mul_add(a: Self, b: Self, c: Self) -> Self {
                a * b + c
            }
            #[inline(always)]
            fn le(self, rhs: Self) -> bool {
                self <= rhs
            }
            #[inline(always)]
            fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
                if mask {
                    if_true
                } else {
                    if_false
                }
            }
            #[inline(always)]
            fn max0(self) -> Self {
                if 0.0 > self {
                    0.0
                } else {
                    self
                }
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                Real::sqrt_real(self)
            }
            #[inline(always)]
            fn pow(self, exponent: $t) -> Self {
                Real::powf(self, exponent)
            }
        }
    };
}

impl_scalar_lane!(f32);
impl_scalar_lane!(f64);
