//! Single-sample vector types and the reflection helpers.
//!
//! The crate's single-sample vectors are glam's: [`Vec3`], [`Vec3A`] (16-byte
//! aligned, SIMD-backed on x86) and [`DVec3`]. The [`Vector3`] trait lets the
//! helpers below and the models take any of them.
//!
//! # Conventions
//!
//! `N` (normal), `L` (to the light) and `V` (to the viewer) are unit vectors
//! pointing *away* from the surface point. The reflected light direction is
//! `R = 2(N·L)N − L` ([`reflect`]). glam's `Vec3::reflect(normal)` instead
//! reflects an *incident* direction `I` pointing *into* the surface,
//! `I − 2(I·N)N`, so `reflect(l, n) == (-l).reflect(n)`; [`reflect_incident`]
//! is that form, for code ported from GLSL or glam.

use core::ops::{Add, Mul, Neg, Sub};

pub use glam::{DVec3, Vec3, Vec3A};

use crate::real::Real;

mod sealed {
    pub trait Sealed {}
    impl Sealed for glam::Vec3 {}
    impl Sealed for glam::Vec3A {}
    impl Sealed for glam::DVec3 {}
}

/// A 3-component glam vector: [`Vec3`], [`Vec3A`] or [`DVec3`].
///
/// Sealed; the methods forward to glam's own.
///
/// # Bad input
/// Every method is IEEE arithmetic on the components, checks nothing and
/// never panics: NaN and `±∞` propagate (`0·∞` is NaN).
/// [`normalize_or_nan`](Self::normalize_or_nan) and
/// [`orthonormal_pair`](Self::orthonormal_pair) say what they do with
/// zero and non-unit vectors.
pub trait Vector3:
    sealed::Sealed
    + Copy
    + core::fmt::Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<<Self as Vector3>::Scalar, Output = Self>
    + Mul<Self, Output = Self>
{
    /// The component type.
    type Scalar: Real;

    /// A vector from its components.
    #[must_use]
    fn new(x: Self::Scalar, y: Self::Scalar, z: Self::Scalar) -> Self;
    /// The components `[x, y, z]`.
    #[must_use]
    fn to_array(self) -> [Self::Scalar; 3];
    /// The dot product.
    #[must_use]
    fn dot(self, rhs: Self) -> Self::Scalar;
    /// The cross product.
    #[must_use]
    fn cross(self, rhs: Self) -> Self;
    /// The Euclidean length.
    #[must_use]
    fn length(self) -> Self::Scalar;
    /// `self / |self|`, computed as `self·(1/|self|)` (glam's `normalize`
    /// without its debug assertion): NaN components for a zero or
    /// non-finite vector, and for one so short that `|self|²` underflows
    /// to 0; zeros for one so long that `|self|²` overflows (`|self|`
    /// beyond about `1.8·10¹⁹` in `f32`).
    #[must_use]
    fn normalize_or_nan(self) -> Self;
    /// Two unit vectors that with `self` form a right-handed orthonormal basis
    /// (glam's `any_orthonormal_pair`, Duff et al. 2017). Precondition: `self` is unit
    /// (not checked: otherwise the pair is unspecified); NaN gives NaN.
    #[must_use]
    fn orthonormal_pair(self) -> (Self, Self);
}

macro_rules! impl_vector3 {
    ($v:ty, $s:ty) => {
        impl Vector3 for $v {
            type Scalar = $s;
            #[inline]
            fn new(x: $s, y: $s, z: $s) -> Self {
                <$v>::new(x, y, z)
            }
            #[inline]
            fn to_array(self) -> [$s; 3] {
                <$v>::to_array(&self)
            }
            #[inline]
            fn dot(self, rhs: Self) -> $s {
                <$v>::dot(self, rhs)
            }
            #[inline]
            fn cross(self, rhs: Self) -> Self {
                <$v>::cross(self, rhs)
            }
            #[inline]
            fn length(self) -> $s {
                <$v>::length(self)
            }
            #[inline]
            fn normalize_or_nan(self) -> Self {
                self * (1.0 / <$v>::length(self))
            }
            #[inline]
            fn orthonormal_pair(self) -> (Self, Self) {
                <$v>::any_orthonormal_pair(self)
            }
        }
    };
}

impl_vector3!(Vec3, f32);
impl_vector3!(Vec3A, f32);
impl_vector3!(DVec3, f64);

/// Reflects the light direction about the normal: `R = 2(N·L)N − L`.
///
/// Both arguments point away from the surface (the paper's convention), and
/// so does the result. Equal to glam's `(-l).reflect(n)`.
///
/// Precondition: `n` is unit (checked by `debug_assert!`); `l` need not be,
/// and `|R| = |L|`. Error: each component within 2 ULP of `|L|` plus the
/// rounding of `N·L` (a few ULP of `|L|`).
///
/// # Bad input
/// The formula in IEEE arithmetic, for any `l` and (in release builds)
/// any `n`: NaN components give NaN, infinite ones NaN or `±∞`
/// (`0·∞`, `∞ − ∞`). See the [crate docs](crate#bad-input).
///
/// ```
/// use shading::{reflect, Vec3};
/// let n = Vec3::Z;
/// let l = Vec3::new(1.0, 0.0, 1.0).normalize();
/// let r = reflect(l, n);
/// assert!((r - Vec3::new(-1.0, 0.0, 1.0).normalize()).length() < 1e-6);
/// assert!((r - (-l).reflect(n)).length() < 1e-6);
/// ```
#[inline]
#[must_use]
pub fn reflect<V: Vector3>(l: V, n: V) -> V {
    debug_assert_unit(n, "n");
    let n_dot_l = n.dot(l);
    n * (n_dot_l + n_dot_l) - l
}

/// Reflects an *incident* direction (pointing into the surface) about the
/// normal: `I − 2(N·I)N`, GLSL's `reflect(I, N)` and glam's `I.reflect(N)`.
///
/// `reflect_incident(-l, n) == reflect(l, n)`. Precondition: `n` is unit
/// (checked by `debug_assert!`). Error as [`reflect`]; bad input as
/// [`reflect`] (any `incident`).
///
/// ```
/// use shading::{reflect_incident, Vec3};
/// let i = Vec3::new(1.0, 0.0, -1.0);
/// assert_eq!(reflect_incident(i, Vec3::Z), Vec3::new(1.0, 0.0, 1.0));
/// assert_eq!(reflect_incident(i, Vec3::Z), i.reflect(Vec3::Z));
/// ```
#[inline]
#[must_use]
pub fn reflect_incident<V: Vector3>(incident: V, n: V) -> V {
    debug_assert_unit(n, "n");
    let n_dot_i = n.dot(incident);
    incident - n * (n_dot_i + n_dot_i)
}

/// The half vector `H = normalize(L + V)`, the bisector of `L` and `V`.
///
/// Preconditions: `l` and `v` are unit (checked by `debug_assert!`). For
/// `L = −V` the bisector is undefined and the result is NaN; the Blinn-Phong
/// models handle that case themselves (no highlight). Error: within 3 ULP
/// per component.
///
/// # Bad input
/// NaN components give NaN. Non-unit inputs (in release builds) give
/// [`Vector3::normalize_or_nan`] of `l + v`: NaN for a zero or non-finite
/// sum, zeros where its squared length overflows.
///
/// ```
/// use shading::{half_vector, Vec3};
/// let h = half_vector(Vec3::X, Vec3::Y);
/// assert!((h - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
/// ```
#[inline]
#[must_use]
pub fn half_vector<V: Vector3>(l: V, v: V) -> V {
    debug_assert_unit(l, "l");
    debug_assert_unit(v, "v");
    (l + v).normalize_or_nan()
}

/// `debug_assert!` that `v` is unit to within the tolerance the models assume
/// (`| |v|² − 1 | ≤ 1e-3`). NaN passes: NaN input is documented to give NaN.
#[inline]
#[track_caller]
pub(crate) fn debug_assert_unit<V: Vector3>(v: V, name: &str) {
    if cfg!(debug_assertions) {
        let len2 = v.dot(v).to_f64();
        debug_assert!(
            len2.is_nan() || (len2 - 1.0).abs() <= 1e-3,
            "`{name}` must be a unit vector, got {v:?} (|{name}|² = {len2})"
        );
    }
}
