//! The interface every intensity model shares.

use crate::batch::{run_shade, BatchLights, BatchOptions, Directions, ShadeJob, ShadeOutput};
use crate::kernel::Cosines;
use crate::lane::Lane;
use crate::light::{ColoredLight, Light, SurfaceColor, Terms};
use crate::pow::{AccuratePow, FastPow, LibmPow, PowFn, PowTier};
use crate::real::Real;
use crate::soa::SoaVec3;
use crate::vector::debug_assert_unit;

/// An intensity (paper-form) shading model: [`Lambert`](crate::Lambert),
/// [`Phong`](crate::Phong) or [`BlinnPhong`](crate::BlinnPhong).
///
/// A model is a validated set of material coefficients: `k_a` (ambient),
/// `k_d` (diffuse), and for the glossy models `k_s` (specular) and `α`
/// (shininess). Evaluation takes the scene's ambient intensity `I_a`, the
/// unit normal `N`, the unit direction to the viewer `V` and one or more
/// [`Light`]s, all pointing away from the surface:
///
/// `I = k_a·I_a + Σ_lights (diffuse + specular)`.
///
/// With `k_a = 1` and unit light powers (the defaults) this is exactly the
/// source paper's `I = I_a + k_d(N·L) + k_s(R·V)^α i_s`, with the cosines
/// clamped at 0 and no highlight where `N·L ≤ 0`.
///
/// # Preconditions and special values
/// `N`, `V` and each `L` are unit (checked by `debug_assert!`); the result
/// is then finite and every term `≥ 0`. Evaluation never panics in release
/// builds. A NaN component anywhere the formula uses it gives a NaN total.
/// Non-unit vectors are not normalized: the cosines are used as they come.
///
/// # Bad input
/// For every method (the policy of the [crate docs](crate#bad-input)):
///
/// - NaN in `N`, `V`, an `L` or `I_a` gives NaN in each term that uses it
///   (Lambert does not use `V`), even through `x⁰ = 1` at `α = 0`.
/// - A non-unit `N`, `V` or `L` (`±∞` or huge components, zero, long,
///   short) fails the debug assertion of the one-sample methods (the
///   light's at [`Light::new`]); in release builds, and always in
///   [`terms_wide`](Self::terms_wide) and the batches, which check
///   nothing, the formula runs on the cosines as they come: a zero vector
///   gives no diffuse term and no highlight, a cosine of `−∞` clamps to
///   0, one of `+∞` gives `+∞` (diffuse) or NaN (the lobe), and an
///   overflowing `x^α` gives `+∞` or NaN (where `2(N·L)(N·V)` overflows
///   unfused; the fast tier's one-light batches give the finite
///   `k_s·i_s·x^α` where it fits, for `x^α < 2^129`: see
///   [`pow`](crate::pow)'s domain notes). Phong's batches with one light for every sample compute
///   `2(N·L)` as `N·(2L)` on FMA lanes, which overflows to `+∞` already
///   where `N·L` exceeds half the largest finite value (with `k_d = 0`
///   the diffuse term is then NaN).
/// - `N·L ≤ 0` (also exactly 0, and `L = −V` for Blinn-Phong): no
///   diffuse term and no highlight; `N·V` is not clamped.
/// - `I_a` is not validated: a negative or infinite ambient intensity is
///   used as given.
pub trait ShadingModel<T: Real>: Copy {
    /// The ambient coefficient `k_a`.
    #[must_use]
    fn ambient_coefficient(&self) -> T;

    /// `(k_d·i_d, k_s·i_s)`: a light's powers scaled by the material's
    /// coefficients, computed once per light and batch.
    #[doc(hidden)]
    #[must_use]
    fn scaled_powers(&self, light_diffuse: T, light_specular: T) -> (T, T);

    /// The `(diffuse, specular)` terms of one light from the dot products,
    /// on any lanes, with the light's [scaled powers](Self::scaled_powers)
    /// and `pow(x, α)` supplied: the kernel every evaluation path calls.
    #[doc(hidden)]
    #[must_use]
    fn light_terms_with<L: Lane<Scalar = T>>(
        &self,
        c: Cosines<L>,
        scaled_diffuse: L,
        scaled_specular: L,
        pow: impl PowFn<T>,
    ) -> (L, L);

    /// `ambient + diffuse + specular` of one light, as
    /// [`light_terms_with`](Self::light_terms_with); the models fuse the
    /// diffuse product with the ambient addition where the lanes have FMA.
    #[doc(hidden)]
    #[inline(always)]
    #[must_use]
    fn light_total_with<L: Lane<Scalar = T>>(
        &self,
        c: Cosines<L>,
        ambient: L,
        scaled_diffuse: L,
        scaled_specular: L,
        pow: impl PowFn<T>,
    ) -> L {
        let (d, s) = self.light_terms_with(c, scaled_diffuse, scaled_specular, pow);
        ambient + d + s
    }

    /// `true` if [`light_total_doubled_with`](Self::light_total_doubled_with)
    /// is cheaper than [`light_total_with`](Self::light_total_with): Phong,
    /// whose `R·V` needs `2(N·L)`. Batches with one light for every sample
    /// then compute `N·(2L)` (one operation fewer per register than `N·L`
    /// and its doubling) on lanes whose `mul_add` fuses.
    #[doc(hidden)]
    const DOUBLED_N_DOT_L: bool = false;

    /// [`light_total_with`](Self::light_total_with) from `2(N·L)` in
    /// `doubled.n_dot_l` and `k_d·i_d/2` in `half_scaled_diffuse`, the
    /// other cosines as usual. Precondition: both are exact (the driver
    /// checks that `2L` is finite and that `k_d·i_d` halves exactly), so
    /// that the result has the bits of `light_total_with` unless a product
    /// or partial sum of `N·L` is subnormal or beyond half the largest
    /// finite value (then `N·(2L)` may round differently, or overflow
    /// where `N·L` did not). This default undoes the scaling; models that set
    /// [`DOUBLED_N_DOT_L`](Self::DOUBLED_N_DOT_L) use the doubled cosine
    /// directly.
    #[doc(hidden)]
    #[inline(always)]
    #[must_use]
    fn light_total_doubled_with<L: Lane<Scalar = T>>(
        &self,
        doubled: Cosines<L>,
        ambient: L,
        half_scaled_diffuse: L,
        scaled_specular: L,
        pow: impl PowFn<T>,
    ) -> L {
        let c = Cosines {
            n_dot_l: doubled.n_dot_l * L::splat(T::HALF),
            ..doubled
        };
        let scaled_diffuse = half_scaled_diffuse + half_scaled_diffuse;
        self.light_total_with(c, ambient, scaled_diffuse, scaled_specular, pow)
    }

    /// `true` if the model's total is `I_a + k_d·i_d·max(N·L, 0)` alone (no
    /// specular term): batches with one light for every sample then take
    /// the four-operation form `max(I_a + N·(k_d·i_d·L), I_a)` on lanes
    /// whose `mul_add` fuses.
    #[doc(hidden)]
    const DIFFUSE_ONLY: bool = false;

    /// The exponent `α` of the specular lobe (0 for Lambert).
    #[doc(hidden)]
    #[must_use]
    fn lobe_exponent(&self) -> T;

    /// The `(diffuse, specular)` terms of one scalar sample, `pow` from libm.
    #[doc(hidden)]
    #[inline]
    #[must_use]
    fn light_terms(&self, c: Cosines<T>, light_diffuse: T, light_specular: T) -> (T, T) {
        let (d, s) = self.scaled_powers(light_diffuse, light_specular);
        self.light_terms_with(c, d, s, LibmPow)
    }

    /// The separate terms of one light for `L::LANES` samples at once (the
    /// wide types of [`crate::wide`]), `pow` in the given [`PowTier`].
    ///
    /// Same formula and special values as [`terms`](Self::terms); the error
    /// bound is the tier's (see [`crate::pow`]) on top of the scalar one.
    /// Bad input: lane by lane as in the [trait docs](Self#bad-input), with
    /// no unit check of the lanes (the light's direction is checked by
    /// [`Light::new`]); a bad lane changes only its own terms.
    #[inline]
    #[must_use]
    fn terms_wide<L: Lane<Scalar = T>>(
        &self,
        ambient: T,
        n: SoaVec3<L>,
        v: SoaVec3<L>,
        light: &Light<T>,
        tier: PowTier,
    ) -> Terms<L> {
        let l = SoaVec3::splat(light.direction());
        let (d, s) = self.scaled_powers(light.diffuse(), light.specular());
        let (d, s) = (L::splat(d), L::splat(s));
        let (diffuse, specular) = match tier {
            PowTier::Accurate => self.light_terms_with(n.cosines(l, v), d, s, AccuratePow),
            PowTier::Fast => {
                let pow = FastPow::new(self.lobe_exponent());
                self.light_terms_with(n.cosines_in_tier(l, v, pow.fast_tier()), d, s, pow)
            }
        };
        Terms {
            ambient: L::splat(self.ambient_coefficient() * ambient),
            diffuse,
            specular,
        }
    }

    /// The separate terms for one light. Bad input: see the
    /// [trait docs](Self#bad-input).
    ///
    /// ```
    /// use shading::{Light, Phong, ShadingModel, Vec3};
    /// let phong: Phong = Phong::new(0.6, 0.3, 8.0)?;
    /// let t = phong.terms(0.1, Vec3::Z, Vec3::Z, &Light::new(Vec3::Z));
    /// assert_eq!((t.ambient, t.diffuse, t.specular), (0.1, 0.6, 0.3));
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[inline]
    #[must_use]
    fn terms(
        &self,
        ambient: T,
        n: impl Into<T::Vec3>,
        v: impl Into<T::Vec3>,
        light: &Light<T>,
    ) -> Terms<T> {
        let (n, v) = (n.into(), v.into());
        debug_assert_unit(n, "n");
        debug_assert_unit(v, "v");
        let l = light.direction();
        let (diffuse, specular) = self.light_terms(
            Cosines::from_vectors(n, l, v),
            light.diffuse(),
            light.specular(),
        );
        Terms {
            ambient: self.ambient_coefficient() * ambient,
            diffuse,
            specular,
        }
    }

    /// The total intensity `I` for one light: [`terms`](Self::terms)`.total()`.
    /// Bad input: see the [trait docs](Self#bad-input).
    ///
    /// Error: within `4 + e_pow` ULP of the exact value for the given f32/f64
    /// inputs where no cancellation occurs in `R·V` or `N·H` (`e_pow ≤ 1` is
    /// the `powf` error, amplified by `α·|ln(cos)|` through the rounding of the cosine).
    #[inline]
    #[must_use]
    fn intensity(
        &self,
        ambient: T,
        n: impl Into<T::Vec3>,
        v: impl Into<T::Vec3>,
        light: &Light<T>,
    ) -> T {
        self.terms(ambient, n, v, light).total()
    }

    /// The separate terms summed over several lights (in slice order); no
    /// lights give the ambient term alone. Bad input: see the
    /// [trait docs](Self#bad-input).
    ///
    /// ```
    /// use shading::{Lambert, Light, ShadingModel, Vec3};
    /// let lambert: Lambert = Lambert::new(0.5)?;
    /// let lights = [Light::new(Vec3::Z), Light::new(Vec3::X)];
    /// let t = lambert.terms_lights(0.0, Vec3::Z, Vec3::Z, &lights);
    /// assert_eq!(t.diffuse, 0.5); // the second light is at grazing incidence
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[inline]
    #[must_use]
    fn terms_lights(
        &self,
        ambient: T,
        n: impl Into<T::Vec3>,
        v: impl Into<T::Vec3>,
        lights: &[Light<T>],
    ) -> Terms<T> {
        let (n, v) = (n.into(), v.into());
        debug_assert_unit(n, "n");
        debug_assert_unit(v, "v");
        let mut terms = Terms {
            ambient: self.ambient_coefficient() * ambient,
            diffuse: T::ZERO,
            specular: T::ZERO,
        };
        for light in lights {
            let l = light.direction();
            let (d, s) = self.light_terms(
                Cosines::from_vectors(n, l, v),
                light.diffuse(),
                light.specular(),
            );
            terms.diffuse += d;
            terms.specular += s;
        }
        terms
    }

    /// The total intensity over several lights (the ambient term alone for
    /// none). Bad input: see the [trait docs](Self#bad-input).
    #[inline]
    #[must_use]
    fn intensity_lights(
        &self,
        ambient: T,
        n: impl Into<T::Vec3>,
        v: impl Into<T::Vec3>,
        lights: &[Light<T>],
    ) -> T {
        self.terms_lights(ambient, n, v, lights).total()
    }

    /// Linear RGB: `k_a·ambient ⊙ C_a + Σ color_i ⊙ (diffuse_i·C_d + specular_i·C_s)`,
    /// where `ambient` is the scene's RGB ambient intensity and `C_*` the
    /// surface's colours. Colours and `ambient` are used as given (NaN
    /// propagates per component); no lights give the ambient term alone.
    /// Bad input: see the [trait docs](Self#bad-input).
    ///
    /// ```
    /// use shading::{ColoredLight, Light, Phong, ShadingModel, SurfaceColor, Vec3};
    /// let phong: Phong = Phong::new(0.5, 0.5, 16.0)?;
    /// let white = ColoredLight { light: Light::new(Vec3::Z), color: Vec3::ONE };
    /// let rgb = phong.rgb(Vec3::ZERO, Vec3::Z, Vec3::Z, &[white], &SurfaceColor::plastic(Vec3::X));
    /// assert_eq!(rgb, Vec3::new(1.0, 0.5, 0.5));
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[inline]
    #[must_use]
    fn rgb(
        &self,
        ambient: T::Vec3,
        n: impl Into<T::Vec3>,
        v: impl Into<T::Vec3>,
        lights: &[ColoredLight<T>],
        colors: &SurfaceColor<T::Vec3>,
    ) -> T::Vec3 {
        let (n, v) = (n.into(), v.into());
        debug_assert_unit(n, "n");
        debug_assert_unit(v, "v");
        let mut rgb = ambient * colors.ambient * self.ambient_coefficient();
        for ColoredLight { light, color } in lights {
            let l = light.direction();
            let (d, s) = self.light_terms(
                Cosines::from_vectors(n, l, v),
                light.diffuse(),
                light.specular(),
            );
            rgb = rgb + *color * (colors.diffuse * d + colors.specular * s);
        }
        rgb
    }

    /// Validates and runs a shading batch: the hook through which the
    /// built-in models reach their drivers compiled in this crate (see
    /// `src/compiled.rs`); other models run the generic driver.
    #[doc(hidden)]
    #[inline]
    fn run_shade_job(
        job: &mut ShadeJob<'_, Self, T>,
        options: BatchOptions,
    ) -> Result<(), crate::Error> {
        run_shade(job, options)
    }

    /// The total intensity of every sample of a batch into `out`, on the
    /// best SIMD backend (see [`crate::batch`]).
    ///
    /// Sample `i` gets exactly the formula of [`intensity`](Self::intensity)
    /// (summed over the lights as [`terms_lights`](Self::terms_lights)), with
    /// `x^α` in `options.tier`. Error: the scalar bound plus the tier's (see
    /// [`crate::pow`]); backends with FMA differ from those without by the
    /// rounding of the fused steps (≤ 2 ULP of each cosine).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`](crate::Error::LengthMismatch) naming
    /// `normals`, `view` or `lights` if a per-sample input's length differs
    /// from `out.len()`, [`Error::BackendUnavailable`](crate::Error::BackendUnavailable)
    /// for a forced backend the CPU lacks; `out` is then untouched.
    ///
    /// # Bad input
    /// Per sample as [`intensity`](Self::intensity) in release builds (the
    /// [trait docs](Self#bad-input)): directions are not checked, and a bad
    /// sample changes only its own output. Uniform lights are checked by
    /// [`Light::new`] where they are made. An empty batch is `Ok`; the
    /// slices may start at any offset, with the same results bit for bit.
    #[inline]
    fn intensity_batch(
        &self,
        ambient: T,
        normals: &Directions<'_, T>,
        view: &Directions<'_, T>,
        lights: &BatchLights<'_, T>,
        out: &mut [T],
        options: BatchOptions,
    ) -> Result<(), crate::Error> {
        Self::run_shade_job(
            &mut ShadeJob {
                model: self,
                ambient,
                normals,
                view,
                lights,
                out: ShadeOutput::Total(out),
                tier: options.tier,
            },
            options,
        )
    }

    /// The diffuse and specular terms of every sample into separate slices
    /// (the ambient term is the constant `k_a·I_a`), as
    /// [`intensity_batch`](Self::intensity_batch).
    ///
    /// # Errors
    /// As [`intensity_batch`](Self::intensity_batch), and
    /// [`Error::LengthMismatch`](crate::Error::LengthMismatch) naming
    /// `specular` if its length differs from `diffuse.len()`; nothing is
    /// written then. Bad input as [`intensity_batch`](Self::intensity_batch).
    #[inline]
    fn terms_batch(
        &self,
        normals: &Directions<'_, T>,
        view: &Directions<'_, T>,
        lights: &BatchLights<'_, T>,
        diffuse: &mut [T],
        specular: &mut [T],
        options: BatchOptions,
    ) -> Result<(), crate::Error> {
        Self::run_shade_job(
            &mut ShadeJob {
                model: self,
                ambient: T::ZERO,
                normals,
                view,
                lights,
                out: ShadeOutput::Terms { diffuse, specular },
                tier: options.tier,
            },
            options,
        )
    }
}
