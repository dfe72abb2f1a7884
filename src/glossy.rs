//! Phong and Blinn-Phong, the glossy intensity models.
//!
//! Both are `I = k_a·I_a + Σ_lights [k_d·i_d·max(N·L, 0) + k_s·i_s·max(c, 0)^α]`
//! with `c = R·V` (Phong) or `c = N·H` (Blinn-Phong), and the specular term
//! `0` where `N·L ≤ 0`. They differ only in the lobe's cosine, so they share
//! their parameters and validation here.

/// Defines a glossy model type: its parameters, validation, getters and
/// its [`ShadingModel`] implementation with the given lobe base (a
/// function of the [`Cosines`](crate::Cosines)), the exponent it is
/// raised to (a function of the shininess `α`), its batch driver (a
/// method of `crate::compiled::Compiled`), and whether the lobe base is
/// cheaper from `2(N·L)` (`ShadingModel::DOUBLED_N_DOT_L`) with the
/// function that computes it from cosines holding `2(N·L)`, and whether
/// the lobe base is never below 0 (no clamp before `pow`).
macro_rules! glossy_model {
    (
        $(#[$doc:meta])* $name:ident,
        $lobe_cos:path,
        $lobe_exponent:path,
        $compiled:ident,
        doubled: $doubled:expr, $lobe_cos_doubled:path,
        lobe_nonnegative: $lobe_nonnegative:expr
    ) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name<T: $crate::Real = f32> {
            k_a: T,
            k_d: T,
            k_s: T,
            shininess: T,
        }

        impl<T: $crate::Real> $name<T> {
            /// The model with diffuse coefficient `k_d`, specular coefficient
            /// `k_s`, shininess `α = shininess` and `k_a = 1`.
            ///
            /// `α = 0` is allowed and gives a constant lobe (`x^0 = 1`, also at `x = 0`).
            ///
            /// # Errors
            /// [`Error::InvalidParameter`]($crate::Error::InvalidParameter) naming `k_d`, `k_s` or `shininess`
            /// if it is NaN, infinite or negative. `−0` (as 0), subnormal and
            /// huge finite values are accepted as given (results may then
            /// overflow to `+∞`); the products `k_d·i_d` and `k_s·i_s` with a
            /// light's powers saturate at the largest finite value.
            #[inline]
            pub fn new(k_d: T, k_s: T, shininess: T) -> Result<Self, $crate::Error> {
                Ok(Self {
                    k_a: T::ONE,
                    k_d: $crate::error::non_negative("k_d", k_d)?,
                    k_s: $crate::error::non_negative("k_s", k_s)?,
                    shininess: $crate::error::non_negative("shininess", shininess)?,
                })
            }

            /// The same model with ambient coefficient `k_a`.
            ///
            /// # Errors
            /// [`Error::InvalidParameter`]($crate::Error::InvalidParameter) naming `k_a` if it is NaN, infinite or negative;
            /// other values as in [`new`](Self::new).
            #[inline]
            pub fn with_ambient(self, k_a: T) -> Result<Self, $crate::Error> {
                Ok(Self {
                    k_a: $crate::error::non_negative("k_a", k_a)?,
                    ..self
                })
            }

            /// The diffuse coefficient `k_d`.
            #[inline]
            #[must_use]
            pub fn k_d(&self) -> T {
                self.k_d
            }

            /// The specular coefficient `k_s`.
            #[inline]
            #[must_use]
            pub fn k_s(&self) -> T {
                self.k_s
            }

            /// The shininess exponent `α`.
            #[inline]
            #[must_use]
            pub fn shininess(&self) -> T {
                self.shininess
            }
        }

        impl<T: $crate::Real> $crate::ShadingModel<T> for $name<T> {
            #[inline]
            fn run_shade_job(
                job: &mut $crate::batch::ShadeJob<'_, Self, T>,
                options: $crate::batch::BatchOptions,
            ) -> Result<(), $crate::Error> {
                T::$compiled(job, options)
            }

            #[inline]
            fn ambient_coefficient(&self) -> T {
                self.k_a
            }

            #[inline]
            fn scaled_powers(&self, light_diffuse: T, light_specular: T) -> (T, T) {
                // Saturated: the batch kernel multiplies `k_s·i_s` by a
                // gated 0 (`kernel::glossy_total`), which must stay 0.
                let saturate = |p: T| if p.is_finite() { p } else { $crate::real::largest_finite() };
                (
                    saturate(self.k_d * light_diffuse),
                    saturate(self.k_s * light_specular),
                )
            }

            #[inline]
            fn lobe_exponent(&self) -> T {
                $lobe_exponent(self.shininess)
            }

            #[inline(always)]
            fn light_total_with<L: $crate::Lane<Scalar = T>>(
                &self,
                c: $crate::Cosines<L>,
                ambient: L,
                scaled_diffuse: L,
                scaled_specular: L,
                pow: impl $crate::pow::PowFn<T>,
            ) -> L {
                $crate::kernel::glossy_total(
                    c.n_dot_l,
                    $lobe_cos(c, pow.fast_tier()),
                    scaled_diffuse,
                    scaled_specular,
                    self.lobe_exponent(),
                    pow,
                    ambient,
                    $lobe_nonnegative,
                )
            }

            const DOUBLED_N_DOT_L: bool = $doubled;

            #[inline(always)]
            fn light_total_doubled_with<L: $crate::Lane<Scalar = T>>(
                &self,
                doubled: $crate::Cosines<L>,
                ambient: L,
                half_scaled_diffuse: L,
                scaled_specular: L,
                pow: impl $crate::pow::PowFn<T>,
            ) -> L {
                // `glossy_total` reads `N·L` only through its sign and the
                // product `k_d·i_d·N·L`, which the halved power keeps.
                $crate::kernel::glossy_total(
                    doubled.n_dot_l,
                    $lobe_cos_doubled(doubled, pow.fast_tier()),
                    half_scaled_diffuse,
                    scaled_specular,
                    self.lobe_exponent(),
                    pow,
                    ambient,
                    $lobe_nonnegative,
                )
            }

            #[inline(always)]
            fn light_terms_with<L: $crate::Lane<Scalar = T>>(
                &self,
                c: $crate::Cosines<L>,
                scaled_diffuse: L,
                scaled_specular: L,
                pow: impl $crate::pow::PowFn<T>,
            ) -> (L, L) {
                (
                    $crate::kernel::diffuse(c.n_dot_l, scaled_diffuse),
                    $crate::kernel::lobe(
                        c.n_dot_l,
                        $lobe_cos(c, pow.fast_tier()),
                        scaled_specular,
                        self.lobe_exponent(),
                        pow,
                    ),
                )
            }
        }
    };
}

pub(crate) use glossy_model;
