//! Lights, the separate terms of a shaded sample, and their RGB combination.

use core::ops::Add;

use crate::error::{non_negative, Error};
use crate::lane::Lane;
use crate::real::Real;
use crate::vector::{debug_assert_unit, Vector3};

/// A light seen from the shaded point: its direction `L` and its diffuse and
/// specular powers `i_d`, `i_s` (the paper's `i_s` is the specular one).
///
/// [`Light::new`] sets both powers to 1, which reproduces the paper's
/// formulas exactly. Powers are validated when the light is made.
///
/// ```
/// use shading::{Light, Vec3};
/// let sun: Light = Light::with_powers(Vec3::Z, 0.8, 1.5)?;
/// assert_eq!(sun.specular(), 1.5);
/// assert!(Light::with_powers(Vec3::Z, -1.0, 1.0).is_err());
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light<T: Real = f32> {
    direction: T::Vec3,
    diffuse: T,
    specular: T,
}

impl<T: Real> Light<T> {
    /// A light in direction `direction` (unit, pointing from the surface to
    /// the light) with unit diffuse and specular power.
    ///
    /// Precondition: `direction` is unit (checked by `debug_assert!`; a NaN
    /// direction passes the check). The direction is stored as given: NaN
    /// then gives NaN where it is shaded, and in release builds a non-unit
    /// one is used as it is (see [`ShadingModel`](crate::ShadingModel)'s
    /// bad input). Deserializing (the `serde` feature) checks it always.
    #[inline]
    #[must_use]
    pub fn new(direction: impl Into<T::Vec3>) -> Self {
        let direction = direction.into();
        debug_assert_unit(direction, "direction");
        Self {
            direction,
            diffuse: T::ONE,
            specular: T::ONE,
        }
    }

    /// A light with diffuse power `diffuse` (`i_d`) and specular power
    /// `specular` (`i_s`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `diffuse` or `specular` if it is
    /// NaN, infinite or negative (`−0` is accepted). The direction is not
    /// validated beyond [`new`](Self::new)'s debug assertion.
    #[inline]
    pub fn with_powers(
        direction: impl Into<T::Vec3>,
        diffuse: T,
        specular: T,
    ) -> Result<Self, Error> {
        let light = Self::new(direction);
        Ok(Self {
            diffuse: non_negative("diffuse", diffuse)?,
            specular: non_negative("specular", specular)?,
            ..light
        })
    }

    /// The unit direction `L` to the light.
    #[inline]
    #[must_use]
    pub fn direction(&self) -> T::Vec3 {
        self.direction
    }

    /// The diffuse power `i_d`.
    #[inline]
    #[must_use]
    pub fn diffuse(&self) -> T {
        self.diffuse
    }

    /// The specular power `i_s`.
    #[inline]
    #[must_use]
    pub fn specular(&self) -> T {
        self.specular
    }
}

/// The separate terms of a shaded sample; [`Terms::total`] is the paper's `I`.
///
/// Keeping them apart lets a renderer colour each one itself
/// ([`Terms::rgb`]). Every term is `≥ 0` for valid parameters and finite
/// unit inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Terms<T> {
    /// `k_a·I_a`.
    pub ambient: T,
    /// `Σ k_d·i_d·max(N·L, 0)` over the lights.
    pub diffuse: T,
    /// `Σ k_s·i_s·max(cos, 0)^α` over the lights facing the surface.
    pub specular: T,
}

impl<T: Lane> Terms<T> {
    /// `ambient + diffuse + specular`, summed in that order (error ≤ 1 ULP
    /// of the total on top of the terms' own). IEEE: a NaN term gives NaN.
    #[inline]
    #[must_use]
    pub fn total(&self) -> T {
        self.ambient + self.diffuse + self.specular
    }
}

impl<T: Real> Terms<T> {
    /// The RGB colour `ambient·colors.ambient + diffuse·colors.diffuse +
    /// specular·colors.specular` (component-wise; colours are linear RGB).
    /// Colours are used as given (not validated): IEEE arithmetic, NaN
    /// propagates.
    ///
    /// ```
    /// use shading::{SurfaceColor, Terms, Vec3};
    /// let terms = Terms { ambient: 0.1f32, diffuse: 0.5, specular: 0.25 };
    /// let red_plastic = SurfaceColor::plastic(Vec3::new(1.0, 0.0, 0.0));
    /// assert_eq!(terms.rgb(&red_plastic), Vec3::new(0.85, 0.25, 0.25));
    /// ```
    #[inline]
    #[must_use]
    pub fn rgb(&self, colors: &SurfaceColor<T::Vec3>) -> T::Vec3 {
        colors.ambient * self.ambient
            + colors.diffuse * self.diffuse
            + colors.specular * self.specular
    }
}

impl<T: Lane> Add for Terms<T> {
    type Output = Self;
    #[inline]
    fn add(self, rhs: Self) -> Self {
        Self {
            ambient: self.ambient + rhs.ambient,
            diffuse: self.diffuse + rhs.diffuse,
            specular: self.specular + rhs.specular,
        }
    }
}

/// The linear-RGB colours that tint each term of [`Terms`]; any values,
/// used as given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceColor<V> {
    /// Multiplies the ambient term.
    pub ambient: V,
    /// Multiplies the diffuse term.
    pub diffuse: V,
    /// Multiplies the specular term.
    pub specular: V,
}

impl<V: Vector3> SurfaceColor<V> {
    /// A plastic-like surface: ambient and diffuse in `color`, white highlights.
    #[inline]
    #[must_use]
    pub fn plastic(color: V) -> Self {
        let one = <V::Scalar as Real>::ONE;
        Self {
            ambient: color,
            diffuse: color,
            specular: V::new(one, one, one),
        }
    }

    /// A metal-like surface: every term in `color`.
    #[inline]
    #[must_use]
    pub fn metal(color: V) -> Self {
        Self {
            ambient: color,
            diffuse: color,
            specular: color,
        }
    }
}

/// A [`Light`] with a linear-RGB colour, for [`ShadingModel::rgb`](crate::ShadingModel::rgb).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColoredLight<T: Real = f32> {
    /// Direction and powers.
    pub light: Light<T>,
    /// The light's colour; multiplies its diffuse and specular terms.
    pub color: T::Vec3,
}
