//! `SoaVec3<L>`: three lanes of vector components, structure of arrays.

use core::ops::{Add, Sub};

use crate::kernel::Cosines;
use crate::lane::Lane;
use crate::real::Real;
use crate::vector::Vector3;

/// `LANES` 3-vectors stored as three lane values `x`, `y`, `z` (structure
/// of arrays): lane `i` of each holds vector `i`.
///
/// With the portable lanes of [`crate::wide`] these are the wide types
/// [`Vec3x4`](crate::wide::Vec3x4), [`Vec3x8`](crate::wide::Vec3x8),
/// [`Vec3x16`](crate::wide::Vec3x16) (and the `f64` ones), for writing
/// your own SIMD loops. Operations are lane by lane with the same
/// conventions and error bounds as the scalar helpers.
///
/// Bad input: nothing is checked (no unit assertions, unlike the scalar
/// helpers); every method is its formula in IEEE arithmetic, lane by lane,
/// so NaN propagates to the lanes it is in and no other.
///
/// ```
/// use shading::wide::{F32x4, Vec3x4};
/// use shading::Vec3;
/// let n = Vec3x4::splat(Vec3::Z);
/// let l = Vec3x4::from_array([Vec3::Z, Vec3::X, -Vec3::Z, Vec3::new(0.0, 0.6, 0.8)]);
/// assert_eq!(n.dot(l), F32x4::from([1.0, 0.0, -1.0, 0.8]));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct SoaVec3<L> {
    /// The `x` components.
    pub x: L,
    /// The `y` components.
    pub y: L,
    /// The `z` components.
    pub z: L,
}

impl<L: Lane> SoaVec3<L> {
    /// From the three component lanes.
    #[inline(always)]
    #[must_use]
    pub fn new(x: L, y: L, z: L) -> Self {
        Self { x, y, z }
    }

    /// Every lane set to `v`.
    #[inline(always)]
    #[must_use]
    pub fn splat<V: Vector3<Scalar = L::Scalar>>(v: V) -> Self {
        let [x, y, z] = v.to_array();
        Self::new(L::splat(x), L::splat(y), L::splat(z))
    }

    /// The dot product per lane, `x·x' + y·y' + z·z'` (the steps may fuse).
    /// Error: ≤ 3 ULP of `|a||b|` per lane.
    #[inline(always)]
    #[must_use]
    pub fn dot(self, rhs: Self) -> L {
        L::mul_add(self.z, rhs.z, L::mul_add(self.y, rhs.y, self.x * rhs.x))
    }

    /// The squared length per lane.
    #[inline(always)]
    #[must_use]
    pub fn length_squared(self) -> L {
        self.dot(self)
    }

    /// `self / |self|` per lane, as `self·(1/|self|)`: NaN for zero and
    /// non-finite vectors, zeros where `|self|²` overflows (as
    /// [`Vector3::normalize_or_nan`]).
    #[inline(always)]
    #[must_use]
    pub fn normalize(self) -> Self {
        let inv = L::splat(<L::Scalar as Real>::ONE) / self.length_squared().sqrt();
        self.scale(inv)
    }

    /// `self·s` per lane.
    #[inline(always)]
    #[must_use]
    pub fn scale(self, s: L) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }

    /// The paper's reflection per lane, `R = 2(N·L)N − L` with `self = L`
    /// (see [`crate::reflect`]). Precondition: `n` unit (not checked: the
    /// formula with the given `n`).
    #[inline(always)]
    #[must_use]
    pub fn reflect(self, n: Self) -> Self {
        let d = n.dot(self);
        let two_d = d + d;
        Self::new(
            L::mul_add(n.x, two_d, L::splat(<L::Scalar as Real>::ZERO) - self.x),
            L::mul_add(n.y, two_d, L::splat(<L::Scalar as Real>::ZERO) - self.y),
            L::mul_add(n.z, two_d, L::splat(<L::Scalar as Real>::ZERO) - self.z),
        )
    }

    /// The half vector `normalize(self + v)` per lane (NaN where `self = −v`).
    #[inline(always)]
    #[must_use]
    pub fn half_vector(self, v: Self) -> Self {
        (self + v).normalize()
    }

    /// Per lane `if mask { a } else { b }`.
    #[inline(always)]
    #[must_use]
    pub fn select(mask: L::Mask, a: Self, b: Self) -> Self {
        Self::new(
            L::select(mask, a.x, b.x),
            L::select(mask, a.y, b.y),
            L::select(mask, a.z, b.z),
        )
    }

    /// The three cosines every model depends on, with `self = N`.
    #[inline(always)]
    #[must_use]
    pub fn cosines(self, l: Self, v: Self) -> Cosines<L> {
        self.cosines_in_tier(l, v, false)
    }

    /// [`cosines`](Self::cosines), in the fast tier (`fast`) with
    /// `|L+V|²` computed as `MIN_POSITIVE + |L+V|²`: the constant is the
    /// addend of the first multiply-add of the dot product, which costs
    /// nothing on lanes that fuse (the product it replaces is one
    /// instruction as well), and makes the fast Blinn-Phong quotient's
    /// divisor normal, so that [`n_dot_h_squared`](crate::kernel::n_dot_h_squared)
    /// needs no compare against the normal range (one vector operation per
    /// register). The constant moves the exact sums by `MIN_POSITIVE`:
    /// relative to `|L+V|² ≥ 2^-100` (`f32`; `2^-966` for `f64`) at most
    /// `2^-26` (`2^-56`), well inside the dot product's own rounding, so
    /// the result differs from the unseeded one, if at all, by a rounding
    /// the constant tips, unless `L` and `V` are opposite to within about
    /// `2^-50` (`2^-483`). NaN and `+∞` propagate as before.
    #[inline(always)]
    #[must_use]
    pub(crate) fn cosines_in_tier(self, l: Self, v: Self, fast: bool) -> Cosines<L> {
        let h = l + v;
        let half_sum_len2 = if fast {
            let seed = L::splat(<L::Scalar as Real>::MIN_POSITIVE);
            L::mul_add(h.z, h.z, L::mul_add(h.y, h.y, L::mul_add(h.x, h.x, seed)))
        } else {
            h.dot(h)
        };
        Cosines {
            n_dot_l: self.dot(l),
            n_dot_v: self.dot(v),
            l_dot_v: l.dot(v),
            n_dot_half_sum: self.dot(h),
            half_sum_len2,
        }
    }
}

impl<L: Lane> Add for SoaVec3<L> {
    type Output = Self;
    /// Component-wise sum.
    #[inline(always)]
    fn add(self, rhs: Self) -> Self {
        Self::new(self.x + rhs.x, self.y + rhs.y, self.z + rhs.z)
    }
}

impl<L: Lane> Sub for SoaVec3<L> {
    type Output = Self;
    /// Component-wise difference.
    #[inline(always)]
    fn sub(self, rhs: Self) -> Self {
        Self::new(self.x - rhs.x, self.y - rhs.y, self.z - rhs.z)
    }
}
