//! An orthonormal frame around a normal, and directions from spherical angles.

use crate::real::Real;
use crate::vector::{debug_assert_unit, Vector3};

/// A right-handed orthonormal basis `(t, b, n)` around a unit normal `n`.
///
/// Local coordinates `(x, y, z)` map to `x·t + y·b + z·n`, so the local `z`
/// axis is the normal and `θ` in [`Frame::direction`] is measured from it.
/// Built with glam's `any_orthonormal_pair` (Duff et al. 2017, branch-free,
/// continuous except across `n.z = 0`'s sign change).
///
/// # Bad input
/// [`to_world`](Self::to_world) and [`to_local`](Self::to_local) are
/// linear maps of any vector, in IEEE arithmetic (NaN propagates, `0·∞` is
/// NaN); they check nothing, and for an orthonormal frame keep lengths.
///
/// ```
/// use shading::{Frame, Vec3};
/// let n = Vec3::new(1.0, 2.0, 2.0) / 3.0;
/// let frame = Frame::from_normal(n);
/// let w = frame.to_world(Vec3::Z);
/// assert!((w - n).length() < 1e-6);
/// let local = frame.to_local(Vec3::X);
/// assert!((frame.to_world(local) - Vec3::X).length() < 1e-6);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame<V: Vector3> {
    /// The tangent, local `x`.
    pub t: V,
    /// The bitangent, local `y`.
    pub b: V,
    /// The normal, local `z`.
    pub n: V,
}

impl<V: Vector3> Frame<V> {
    /// The frame around the unit normal `n`.
    ///
    /// Precondition: `n` is unit (checked by `debug_assert!`). The basis is
    /// orthonormal to within a few ULP. A NaN normal gives NaN in `t` and
    /// `b`; another non-unit one (in release builds) an unspecified basis.
    #[inline]
    #[must_use]
    pub fn from_normal(n: V) -> Self {
        debug_assert_unit(n, "n");
        let (t, b) = n.orthonormal_pair();
        Self { t, b, n }
    }

    /// World coordinates of the local vector `local = (x, y, z)`: `x·t + y·b + z·n`.
    #[inline]
    #[must_use]
    pub fn to_world(&self, local: V) -> V {
        let [x, y, z] = local.to_array();
        self.t * x + self.b * y + self.n * z
    }

    /// Local coordinates `(v·t, v·b, v·n)` of the world vector `v`.
    #[inline]
    #[must_use]
    pub fn to_local(&self, v: V) -> V {
        V::new(v.dot(self.t), v.dot(self.b), v.dot(self.n))
    }

    /// The world direction at polar angle `theta` from `n` and azimuth `phi`
    /// from `t` towards `b`: `to_world(spherical_direction(theta, phi))`.
    ///
    /// Bad input as [`spherical_direction`]: unit for any finite angles,
    /// NaN for a NaN or infinite one.
    #[inline]
    #[must_use]
    pub fn direction(&self, theta: V::Scalar, phi: V::Scalar) -> V {
        self.to_world(spherical_direction(theta, phi))
    }
}

/// The unit vector at polar angle `theta` (from `+z`) and azimuth `phi`
/// (from `+x` towards `+y`): `(sin θ cos φ, sin θ sin φ, cos θ)`.
///
/// Angles in radians; any finite values are accepted. Error: each component
/// within 2 ULP (one `sin`/`cos` each plus one product).
///
/// # Bad input
/// Any finite angles, huge ones included, give a unit vector; a NaN or
/// infinite angle gives NaN components (`sin` and `cos` of `±∞`).
///
/// ```
/// use shading::{spherical_direction, Vec3};
/// use core::f32::consts::FRAC_PI_2;
/// let d: Vec3 = spherical_direction(FRAC_PI_2, 0.0);
/// assert!((d - Vec3::X).length() < 1e-6);
/// ```
#[inline]
#[must_use]
pub fn spherical_direction<V: Vector3>(theta: V::Scalar, phi: V::Scalar) -> V {
    let sin_theta = theta.sin();
    V::new(sin_theta * phi.cos(), sin_theta * phi.sin(), theta.cos())
}

/// The polar angle `θ = acos(clamp(d·n, −1, 1))` between `d` and `n`, in `[0, π]`.
///
/// Precondition: both unit (not checked). A NaN cosine (from a NaN
/// component, or `0·∞`) gives NaN; any other an angle in `[0, π]`, since
/// the cosine is clamped (a zero vector gives `π/2`, a cosine of `±∞` 0 or
/// `π`).
#[inline]
#[must_use]
pub fn angle_between<V: Vector3>(d: V, n: V) -> V::Scalar {
    let c = d.dot(n);
    let one = <V::Scalar as Real>::ONE;
    let clamped = if c > one {
        one
    } else if c < -one {
        -one
    } else {
        c
    };
    clamped.acos()
}
