//! Portable wide lanes and the wide vector types built on them.
//!
//! [`F32x4`], [`F32x8`], [`F32x16`], [`F64x2`], [`F64x4`], [`F64x8`] are
//! arrays with lane-by-lane arithmetic that LLVM vectorizes for whatever
//! target features the build enables (SSE2 on a default x86-64 build). They
//! need no `unsafe` and no run-time detection, so they are safe to use
//! anywhere; the crate's own batch API instead dispatches at run time to
//! register types (see [`crate::simd`]). Their `mul_add` is unfused, so
//! their results equal the scalar backend's bit for bit.
//!
//! [`Vec3x4`], [`Vec3x8`], [`Vec3x16`] (and `DVec3x2/4/8`) are
//! [`SoaVec3`]s of them: dot, reflect, normalize, select, and every model
//! through [`ShadingModel::terms_wide`](crate::ShadingModel::terms_wide).
//!
//! Bad input: everything is lane by lane and checks nothing, so a bad lane
//! changes only its own results: IEEE arithmetic (NaN propagates), the
//! [`Lane`] operations' documented special cases and "unspecified" values
//! outside their domains (never a panic: [`Lane::load`] and
//! [`Lane::store`] on a slice shorter than the lanes read zeros and write
//! what fits), and the models' outcomes of the [crate docs](crate#bad-input).
//!
//! ```
//! use shading::wide::Vec3x8;
//! use shading::{Light, Phong, PowTier, ShadingModel, Vec3};
//! let phong: Phong = Phong::new(0.5, 0.5, 32.0)?;
//! let normals = Vec3x8::splat(Vec3::Z);
//! let terms = phong.terms_wide(0.0, normals, normals, &Light::new(Vec3::Z), PowTier::Accurate);
//! assert_eq!(terms.total().to_array(), [1.0; 8]);
//! # Ok::<(), shading::Error>(())
//! ```

use core::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use crate::lane::{lanes_or_zero, sealed, store_lanes, InnerLoop, Lane, WideFn};

use crate::soa::SoaVec3;
use crate::vector::{DVec3, Vec3};

/// A lane-wise boolean of `N` lanes, the [`Lane::Mask`] of the portable lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaskN<const N: usize>(pub [bool; N]);

impl<const N: usize> BitOr for MaskN<N> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        Self(core::array::from_fn(|i| self.0[i] | rhs.0[i]))
    }
}

impl<const N: usize> BitAnd for MaskN<N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        Self(core::array::from_fn(|i| self.0[i] & rhs.0[i]))
    }
}

macro_rules! portable_lane {
    ($(#[$doc:meta])* $name:ident, $t:ident, $n:literal, $wide:ty, $accurate:path, $fast:path) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[repr(C, align(16))]
        pub struct $name(pub [$t; $n]);

        impl Default for $name {
            #[inline]
            fn default() -> Self {
                Self([0.0; $n])
            }
        }

        impl $name {
            /// The lanes as an array.
            #[inline(always)]
            #[must_use]
            pub fn to_array(self) -> [$t; $n] {
                self.0
            }

            #[inline(always)]
            fn map(self, f: impl Fn($t) -> $t) -> Self {
                Self(core::array::from_fn(|i| f(self.0[i])))
            }

            #[inline(always)]
            fn zip(self, rhs: Self, f: impl Fn($t, $t) -> $t) -> Self {
                Self(core::array::from_fn(|i| f(self.0[i], rhs.0[i])))
            }
        }

        impl From<[$t; $n]> for $name {
            #[inline(always)]
            fn from(lanes: [$t; $n]) -> Self {
                Self(lanes)
            }
        }

        impl From<$name> for [$t; $n] {
            #[inline(always)]
            fn from(lanes: $name) -> Self {
                lanes.0
            }
        }

        impl Add for $name {
            type Output = Self;
            #[inline(always)]
            fn add(self, rhs: Self) -> Self {
                self.zip(rhs, |a, b| a + b)
            }
        }
        impl Sub for $name {
            type Output = Self;
            #[inline(always)]
            fn sub(self, rhs: Self) -> Self {
                self.zip(rhs, |a, b| a - b)
            }
        }
        impl Mul for $name {
            type Output = Self;
            #[inline(always)]
            fn mul(self, rhs: Self) -> Self {
                self.zip(rhs, |a, b| a * b)
            }
        }
        impl Div for $name {
            type Output = Self;
            #[inline(always)]
            fn div(self, rhs: Self) -> Self {
                self.zip(rhs, |a, b| a / b)
            }
        }

        impl sealed::Sealed for $name {}

        impl Lane for $name {
            type Scalar = $t;
            type Mask = MaskN<$n>;
            type Wide = $wide;
            const LANES: usize = $n;
            const FUSES_MUL_ADD: bool = false;

            #[inline(always)]
            fn splat(value: $t) -> Self {
                Self([value; $n])
            }
            #[inline(always)]
            fn load(values: &[$t]) -> Self {
                Self(lanes_or_zero(values))
            }
            #[inline(always)]
            fn store(self, out: &mut [$t]) {
                store_lanes(&self.0, out);
            }
            #[inline(always)]
            fn mul_add(a: Self, b: Self, c: Self) -> Self {
                Self(core::array::from_fn(|i| a.0[i] * b.0[i] + c.0[i]))
            }
            #[inline(always)]
            fn mul_sub(a: Self, b: Self, c: Self) -> Self {
                Self(core::array::from_fn(|i| a.0[i] * b.0[i] - c.0[i]))
            }
            #[inline(always)]
            fn le(self, rhs: Self) -> MaskN<$n> {
                MaskN(core::array::from_fn(|i| self.0[i] <= rhs.0[i]))
            }
            #[inline(always)]
            fn lt(self, rhs: Self) -> MaskN<$n> {
                MaskN(core::array::from_fn(|i| self.0[i] < rhs.0[i]))
            }
            #[inline(always)]
            fn not_lt(self, rhs: Self) -> MaskN<$n> {
                MaskN(core::array::from_fn(|i| {
        self.0[i].partial_cmp(&rhs.0[i]) != Some(core::cmp::Ordering::Less)
    }))
            }
            #[inline(always)]
            fn not_le(self, rhs: Self) -> MaskN<$n> {
                MaskN(core::array::from_fn(|i| {
                    matches!(
                        self.0[i].partial_cmp(&rhs.0[i]),
                        Some(core::cmp::Ordering::Greater) | None
                    )
                }))
            }
            #[inline(always)]
            fn select(mask: MaskN<$n>, if_true: Self, if_false: Self) -> Self {
                Self(core::array::from_fn(|i| if mask.0[i] { if_true.0[i] } else { if_false.0[i] }))
            }
            #[inline(always)]
            fn max0(self) -> Self {
                self.map(<$t as Lane>::max0)
            }
            #[inline(always)]
            fn at_least(self, floor: Self) -> Self {
                self.zip(floor, <$t as Lane>::at_least)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                self.map(<$t as Lane>::sqrt)
            }
            #[inline(always)]
            fn round_int(self) -> Self {
                self.map(<$t as Lane>::round_int)
            }
            #[inline(always)]
            fn exponent_mantissa(self) -> (Self, Self) {
                let (mut e, mut m) = ([0.0; $n], [0.0; $n]);
                for i in 0..$n {
                    (e[i], m[i]) = <$t as Lane>::exponent_mantissa(self.0[i]);
                }
                (Self(e), Self(m))
            }
            #[inline(always)]
            fn scale_pow2(self, k: Self) -> Self {
                self.zip(k, <$t as Lane>::scale_pow2)
            }
            #[inline(always)]
            fn map_wide<F: WideFn<$wide>>(self, f: &F) -> Self {
                let mut wide = <$wide>::default();
                for i in 0..$n {
                    wide.0[i] = f64::from(self.0[i]);
                }
                let wide = f.call(wide);
                Self(core::array::from_fn(|i| wide.0[i] as $t))
            }
            #[inline(always)]
            fn map_lanes(self, f: impl Fn($t) -> $t) -> Self {
                self.map(f)
            }
            #[inline(always)]
            fn run_inner<K: InnerLoop>(inner: K) {
                inner.run();
            }
            #[inline(always)]
            fn pow_accurate(self, exponent: $t) -> Self {
                $accurate(self, exponent)
            }
            #[inline(always)]
            fn pow_fast(self, exponent: $t) -> Self {
                $fast(self, exponent)
            }
        }

        #[cfg(feature = "approx")]
        impl approx::AbsDiffEq for $name {
            type Epsilon = $t;
            #[inline]
            fn default_epsilon() -> $t {
                $t::EPSILON
            }
            #[inline]
            fn abs_diff_eq(&self, other: &Self, epsilon: $t) -> bool {
                (0..$n).all(|i| self.0[i].abs_diff_eq(&other.0[i], epsilon))
            }
        }

        #[cfg(feature = "approx")]
        impl approx::RelativeEq for $name {
            #[inline]
            fn default_max_relative() -> $t {
                $t::EPSILON
            }
            #[inline]
            fn relative_eq(&self, other: &Self, epsilon: $t, max_relative: $t) -> bool {
                (0..$n).all(|i| self.0[i].relative_eq(&other.0[i], epsilon, max_relative))
            }
        }

        #[cfg(feature = "approx")]
        impl approx::UlpsEq for $name {
            #[inline]
            fn default_max_ulps() -> u32 {
                4
            }
            #[inline]
            fn ulps_eq(&self, other: &Self, epsilon: $t, max_ulps: u32) -> bool {
                (0..$n).all(|i| self.0[i].ulps_eq(&other.0[i], epsilon, max_ulps))
            }
        }
    };
}

portable_lane!(
    /// 8 `f64` lanes, portable.
    F64x8, f64, 8, F64x8, crate::pow::accurate_f64, crate::pow::fast_f64
);
portable_lane!(
    /// 4 `f64` lanes, portable.
    F64x4, f64, 4, F64x4, crate::pow::accurate_f64, crate::pow::fast_f64
);
portable_lane!(
    /// 2 `f64` lanes, portable.
    F64x2, f64, 2, F64x2, crate::pow::accurate_f64, crate::pow::fast_f64
);
portable_lane!(
    /// 4 `f32` lanes, portable.
    F32x4, f32, 4, F64x4, crate::pow::accurate_f32, crate::pow::fast_f32
);
portable_lane!(
    /// 8 `f32` lanes, portable.
    F32x8, f32, 8, F64x8, crate::pow::accurate_f32, crate::pow::fast_f32
);

/// 16 `f32` lanes, portable. Its [`Lane::Wide`] is [`F64x8`], applied to
/// each half.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(16))]
pub struct F32x16(pub [f32; 16]);

// F32x16 differs from the macro's types only in `map_wide` (two halves), so
// it wraps two F32x8 for everything else.
impl F32x16 {
    #[inline(always)]
    fn halves(self) -> (F32x8, F32x8) {
        let mut lo = [0.0; 8];
        let mut hi = [0.0; 8];
        lo.copy_from_slice(&self.0[..8]);
        hi.copy_from_slice(&self.0[8..]);
        (F32x8(lo), F32x8(hi))
    }

    #[inline(always)]
    fn join(lo: F32x8, hi: F32x8) -> Self {
        Self(core::array::from_fn(|i| {
            if i < 8 {
                lo.0[i]
            } else {
                hi.0[i - 8]
            }
        }))
    }

    #[inline(always)]
    fn both(self, f: impl Fn(F32x8) -> F32x8) -> Self {
        let (lo, hi) = self.halves();
        Self::join(f(lo), f(hi))
    }

    #[inline(always)]
    fn both2(self, rhs: Self, f: impl Fn(F32x8, F32x8) -> F32x8) -> Self {
        let (a, b) = self.halves();
        let (c, d) = rhs.halves();
        Self::join(f(a, c), f(b, d))
    }

    /// The lanes as an array.
    #[inline(always)]
    #[must_use]
    pub fn to_array(self) -> [f32; 16] {
        self.0
    }
}

impl Default for F32x16 {
    #[inline]
    fn default() -> Self {
        Self([0.0; 16])
    }
}

impl From<[f32; 16]> for F32x16 {
    #[inline(always)]
    fn from(lanes: [f32; 16]) -> Self {
        Self(lanes)
    }
}

impl From<F32x16> for [f32; 16] {
    #[inline(always)]
    fn from(lanes: F32x16) -> Self {
        lanes.0
    }
}

impl Add for F32x16 {
    type Output = Self;
    #[inline(always)]
    fn add(self, rhs: Self) -> Self {
        self.both2(rhs, |a, b| a + b)
    }
}
impl Sub for F32x16 {
    type Output = Self;
    #[inline(always)]
    fn sub(self, rhs: Self) -> Self {
        self.both2(rhs, |a, b| a - b)
    }
}
impl Mul for F32x16 {
    type Output = Self;
    #[inline(always)]
    fn mul(self, rhs: Self) -> Self {
        self.both2(rhs, |a, b| a * b)
    }
}
impl Div for F32x16 {
    type Output = Self;
    #[inline(always)]
    fn div(self, rhs: Self) -> Self {
        self.both2(rhs, |a, b| a / b)
    }
}

impl sealed::Sealed for F32x16 {}

impl Lane for F32x16 {
    type Scalar = f32;
    type Mask = MaskN<16>;
    type Wide = F64x8;
    const LANES: usize = 16;
    const FUSES_MUL_ADD: bool = false;

    #[inline(always)]
    fn splat(value: f32) -> Self {
        Self([value; 16])
    }
    #[inline(always)]
    fn load(values: &[f32]) -> Self {
        Self(lanes_or_zero(values))
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        store_lanes(&self.0, out);
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        Self(core::array::from_fn(|i| a.0[i] * b.0[i] + c.0[i]))
    }
    #[inline(always)]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self {
        Self(core::array::from_fn(|i| a.0[i] * b.0[i] - c.0[i]))
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> MaskN<16> {
        MaskN(core::array::from_fn(|i| self.0[i] <= rhs.0[i]))
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> MaskN<16> {
        MaskN(core::array::from_fn(|i| self.0[i] < rhs.0[i]))
    }
    #[inline(always)]
    fn not_lt(self, rhs: Self) -> MaskN<16> {
        MaskN(core::array::from_fn(|i| {
            self.0[i].partial_cmp(&rhs.0[i]) != Some(core::cmp::Ordering::Less)
        }))
    }
    #[inline(always)]
    fn not_le(self, rhs: Self) -> MaskN<16> {
        MaskN(core::array::from_fn(|i| {
            matches!(
                self.0[i].partial_cmp(&rhs.0[i]),
                Some(core::cmp::Ordering::Greater) | None
            )
        }))
    }
    #[inline(always)]
    fn select(mask: MaskN<16>, if_true: Self, if_false: Self) -> Self {
        Self(core::array::from_fn(|i| {
            if mask.0[i] {
                if_true.0[i]
            } else {
                if_false.0[i]
            }
        }))
    }
    #[inline(always)]
    fn max0(self) -> Self {
        self.both(F32x8::max0)
    }
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        self.both2(floor, F32x8::at_least)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.both(F32x8::sqrt)
    }
    #[inline(always)]
    fn round_int(self) -> Self {
        self.both(F32x8::round_int)
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        let (lo, hi) = self.halves();
        let ((e0, m0), (e1, m1)) = (lo.exponent_mantissa(), hi.exponent_mantissa());
        (Self::join(e0, e1), Self::join(m0, m1))
    }
    #[inline(always)]
    fn scale_pow2(self, k: Self) -> Self {
        self.both2(k, F32x8::scale_pow2)
    }
    #[inline(always)]
    fn map_wide<F: WideFn<F64x8>>(self, f: &F) -> Self {
        self.both(|half| half.map_wide(f))
    }
    #[inline(always)]
    fn map_lanes(self, f: impl Fn(f32) -> f32) -> Self {
        Self(core::array::from_fn(|i| f(self.0[i])))
    }
    #[inline(always)]
    fn run_inner<K: InnerLoop>(inner: K) {
        inner.run();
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

/// 4 [`Vec3`]s, structure of arrays.
pub type Vec3x4 = SoaVec3<F32x4>;
/// 8 [`Vec3`]s, structure of arrays.
pub type Vec3x8 = SoaVec3<F32x8>;
/// 16 [`Vec3`]s, structure of arrays.
pub type Vec3x16 = SoaVec3<F32x16>;
/// 2 [`DVec3`]s, structure of arrays.
pub type DVec3x2 = SoaVec3<F64x2>;
/// 4 [`DVec3`]s, structure of arrays.
pub type DVec3x4 = SoaVec3<F64x4>;
/// 8 [`DVec3`]s, structure of arrays.
pub type DVec3x8 = SoaVec3<F64x8>;

macro_rules! soa_conversions {
    ($lane:ident, $vec:ty, $t:ty, $n:literal) => {
        impl SoaVec3<$lane> {
            /// From an array of vectors (lane `i` = `vectors[i]`).
            #[inline]
            #[must_use]
            pub fn from_array(vectors: [$vec; $n]) -> Self {
                Self::new(
                    $lane(core::array::from_fn(|i| vectors[i].x)),
                    $lane(core::array::from_fn(|i| vectors[i].y)),
                    $lane(core::array::from_fn(|i| vectors[i].z)),
                )
            }

            /// Back to an array of vectors.
            #[inline]
            #[must_use]
            pub fn to_array(self) -> [$vec; $n] {
                core::array::from_fn(|i| <$vec>::new(self.x.0[i], self.y.0[i], self.z.0[i]))
            }
        }

        impl From<[$vec; $n]> for SoaVec3<$lane> {
            #[inline]
            fn from(vectors: [$vec; $n]) -> Self {
                Self::from_array(vectors)
            }
        }

        impl From<SoaVec3<$lane>> for [$vec; $n] {
            #[inline]
            fn from(v: SoaVec3<$lane>) -> Self {
                v.to_array()
            }
        }
    };
}

soa_conversions!(F32x4, Vec3, f32, 4);
soa_conversions!(F32x8, Vec3, f32, 8);
soa_conversions!(F32x16, Vec3, f32, 16);
soa_conversions!(F64x2, DVec3, f64, 2);
soa_conversions!(F64x4, DVec3, f64, 4);
soa_conversions!(F64x8, DVec3, f64, 8);

#[cfg(feature = "approx")]
impl<L: Lane + approx::AbsDiffEq> approx::AbsDiffEq for SoaVec3<L>
where
    L::Epsilon: Copy,
{
    type Epsilon = L::Epsilon;
    #[inline]
    fn default_epsilon() -> L::Epsilon {
        L::default_epsilon()
    }
    #[inline]
    fn abs_diff_eq(&self, other: &Self, epsilon: L::Epsilon) -> bool {
        self.x.abs_diff_eq(&other.x, epsilon)
            && self.y.abs_diff_eq(&other.y, epsilon)
            && self.z.abs_diff_eq(&other.z, epsilon)
    }
}

#[cfg(feature = "approx")]
impl<L: Lane + approx::RelativeEq> approx::RelativeEq for SoaVec3<L>
where
    L::Epsilon: Copy,
{
    #[inline]
    fn default_max_relative() -> L::Epsilon {
        L::default_max_relative()
    }
    #[inline]
    fn relative_eq(&self, other: &Self, epsilon: L::Epsilon, max_relative: L::Epsilon) -> bool {
        self.x.relative_eq(&other.x, epsilon, max_relative)
            && self.y.relative_eq(&other.y, epsilon, max_relative)
            && self.z.relative_eq(&other.z, epsilon, max_relative)
    }
}

#[cfg(feature = "approx")]
impl<L: Lane + approx::UlpsEq> approx::UlpsEq for SoaVec3<L>
where
    L::Epsilon: Copy,
{
    #[inline]
    fn default_max_ulps() -> u32 {
        L::default_max_ulps()
    }
    #[inline]
    fn ulps_eq(&self, other: &Self, epsilon: L::Epsilon, max_ulps: u32) -> bool {
        self.x.ulps_eq(&other.x, epsilon, max_ulps)
            && self.y.ulps_eq(&other.y, epsilon, max_ulps)
            && self.z.ulps_eq(&other.z, epsilon, max_ulps)
    }
}
