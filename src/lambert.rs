//! Lambert's matte model: `I = k_a·I_a + k_d·i_d·max(N·L, 0)`.

use crate::error::{non_negative, Error};
use crate::kernel::{self, Cosines};
use crate::lane::Lane;
use crate::model::ShadingModel;
use crate::real::Real;

/// Lambert's model for matte surfaces (paper, wood):
///
/// `I = k_a·I_a + k_d·i_d·max(N·L, 0)`
///
/// which with the defaults `k_a = 1`, `i_d = 1` is the paper's
/// `I = I_a + k_d(N·L)`. The specular term is always 0 and `V` is unused
/// (a bad `V` changes nothing, though the one-sample methods still check
/// it is unit in debug builds). Evaluate it through [`ShadingModel`], whose
/// docs give the outcome of bad inputs.
///
/// Error: the diffuse term is within 2 ULP of `k_d·i_d·max(N·L, 0)` for the
/// computed `N·L` (3 more for `N·L` itself).
///
/// ```
/// use shading::{Lambert, Light, ShadingModel, Vec3};
/// let lambert: Lambert = Lambert::new(0.8)?;
/// let l = Vec3::new(0.0, 0.6, 0.8);
/// let i = lambert.intensity(0.1, Vec3::Z, Vec3::Z, &Light::new(l));
/// assert!((i - (0.1 + 0.8 * 0.8)).abs() < 1e-6);
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambert<T: Real = f32> {
    k_a: T,
    k_d: T,
}

impl<T: Real> Lambert<T> {
    /// Lambert with diffuse coefficient `k_d` and `k_a = 1`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `k_d` if it is NaN, infinite or
    /// negative. `−0`, subnormal and huge finite values are accepted as
    /// given (results may then overflow to `+∞`).
    #[inline]
    pub fn new(k_d: T) -> Result<Self, Error> {
        Ok(Self {
            k_a: T::ONE,
            k_d: non_negative("k_d", k_d)?,
        })
    }

    /// The same model with ambient coefficient `k_a`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `k_a` if it is NaN, infinite or
    /// negative; other values as in [`new`](Self::new).
    #[inline]
    pub fn with_ambient(self, k_a: T) -> Result<Self, Error> {
        Ok(Self {
            k_a: non_negative("k_a", k_a)?,
            ..self
        })
    }

    /// The diffuse coefficient `k_d`.
    #[inline]
    #[must_use]
    pub fn k_d(&self) -> T {
        self.k_d
    }
}

impl<T: Real> ShadingModel<T> for Lambert<T> {
    const DIFFUSE_ONLY: bool = true;

    #[inline]
    fn run_shade_job(
        job: &mut crate::batch::ShadeJob<'_, Self, T>,
        options: crate::batch::BatchOptions,
    ) -> Result<(), Error> {
        T::shade_lambert(job, options)
    }

    #[inline]
    fn ambient_coefficient(&self) -> T {
        self.k_a
    }

    #[inline]
    fn scaled_powers(&self, light_diffuse: T, _light_specular: T) -> (T, T) {
        (self.k_d * light_diffuse, T::ZERO)
    }

    #[inline]
    fn lobe_exponent(&self) -> T {
        T::ZERO
    }

    #[inline(always)]
    fn light_total_with<L: Lane<Scalar = T>>(
        &self,
        c: Cosines<L>,
        ambient: L,
        scaled_diffuse: L,
        _scaled_specular: L,
        _pow: impl crate::pow::PowFn<T>,
    ) -> L {
        kernel::diffuse_plus(c.n_dot_l, scaled_diffuse, ambient)
    }

    #[inline(always)]
    fn light_terms_with<L: Lane<Scalar = T>>(
        &self,
        c: Cosines<L>,
        scaled_diffuse: L,
        _scaled_specular: L,
        _pow: impl crate::pow::PowFn<T>,
    ) -> (L, L) {
        (
            kernel::diffuse(c.n_dot_l, scaled_diffuse),
            L::splat(T::ZERO),
        )
    }
}
