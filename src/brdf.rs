//! Physically normalized BRDF forms, for path tracers and verification.
//!
//! A BRDF `f(L, V)` is reflected radiance per unit irradiance (units 1/sr).
//! Its directional albedo is `ρ(V) = ∫_H f(L, V)·(N·L) dω_L`; a BRDF
//! conserves energy when `ρ(V) ≤ 1` for every `V`.
//!
//! **Whether a value includes the cosine is explicit in the method name**:
//! [`Brdf::eval`] is `f(L, V)` alone (pbrt's `f()`); [`Brdf::eval_times_cos`]
//! is `f(L, V)·max(N·L, 0)` (what Mitsuba 3's `eval()` returns).
//!
//! Every form is `0` unless both `L` and `V` are strictly above the surface
//! (`N·L > 0` and `N·V > 0`), and reciprocal: `f(L, V) = f(V, L)`, bit for
//! bit, since each is a function of `N·L·N·V`, `N·L + N·V` and `L·V` only.
//!
//! | form | `f(L, V)` | largest albedo |
//! |---|---|---|
//! | [`LambertBrdf`] | `k_d/π` | `k_d` (every angle) |
//! | [`ModifiedPhongBrdf`] | `k_d/π + k_s·(n+2)/(2π)·max(R·V, 0)^n` | `k_d + k_s` (at normal incidence) |
//! | [`BlinnPhongBrdf`], [`Exact`](BlinnPhongNormalization::Exact) | `k_d/π + k_s·(n+2)(n+4)/(8π(2^(−n/2)+n))·(N·H)^n` | `k_d + k_s` |
//! | [`BlinnPhongBrdf`], [`Popular`](BlinnPhongNormalization::Popular) | `k_d/π + k_s·(n+8)/(8π)·(N·H)^n` | `k_d + g(n)·k_s`, `g ≤ 1.075` |

use crate::batch::{run_brdf, BatchOptions, BrdfJob, CosineFactor, Directions};
use crate::error::{non_negative, Error};
use crate::kernel::{self, Cosines};
use crate::lane::Lane;
use crate::pow::{LibmPow, PowFn};
use crate::real::Real;
use crate::vector::{debug_assert_unit, Vector3};

/// What a constructor does with coefficients whose albedo would exceed 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum EnergyPolicy {
    /// Return [`Error::EnergyGain`] (TF Graphics asserts likewise).
    #[default]
    Reject,
    /// Scale `k_d` and `k_s` by one factor so that the largest albedo is
    /// exactly at most 1 (Mitsuba 0.6 rescales too, and warns); any finite
    /// coefficients, `f32::MAX` included.
    Rescale,
    /// Keep the coefficients: the BRDF may gain energy. For art-directed
    /// shading only; [`Brdf::albedo_bound`] says by how much. Huge
    /// coefficients may make the BRDF's values overflow to `+∞`.
    Allow,
}

/// A physically normalized BRDF. See the [module docs](self) for conventions.
///
/// Preconditions for every method: `n`, `l`, `v` unit (checked by
/// `debug_assert!`). Never panics in release builds; NaN inputs give NaN
/// where the formula uses them (or 0 where they put a direction below the
/// surface).
///
/// # Bad input
/// The crate's BRDFs, every method (the policy of the
/// [crate docs](crate#bad-input)):
///
/// - `f` is 0 unless `N·L > 0` and `N·V > 0` (on the horizon too); a NaN
///   cosine is not `≤ 0`, so NaN reaches the result unless the other
///   direction is below the surface. A NaN or infinite `N·L` or `N·V`
///   makes even the constant Lambert BRDF NaN.
/// - A non-unit `n`, `l` or `v` fails the debug assertion of
///   [`eval`](Self::eval) and [`eval_times_cos`](Self::eval_times_cos); in
///   release builds, and always in [`eval_cosines`](Self::eval_cosines)
///   and [`eval_batch`](Self::eval_batch), which check nothing, the
///   formula runs on the cosines as they come: `+∞` or an overflowing
///   `x^n` gives `+∞` or NaN, `−∞` clamps to 0.
pub trait Brdf<T: Real>: Copy {
    /// `f(L, V)` in 1/sr, **without** the cosine `N·L`.
    #[must_use]
    fn eval(&self, n: T::Vec3, l: T::Vec3, v: T::Vec3) -> T {
        debug_assert_unit(n, "n");
        debug_assert_unit(l, "l");
        debug_assert_unit(v, "v");
        self.eval_lanes(Cosines::from_vectors(n, l, v), LibmPow)
    }

    /// `f(L, V)·max(N·L, 0)`, **with** the cosine: the integrand of the albedo.
    #[must_use]
    fn eval_times_cos(&self, n: T::Vec3, l: T::Vec3, v: T::Vec3) -> T {
        debug_assert_unit(n, "n");
        debug_assert_unit(l, "l");
        debug_assert_unit(v, "v");
        let n_dot_l = n.dot(l);
        self.eval_lanes(Cosines::from_vectors(n, l, v), LibmPow) * n_dot_l.max0()
    }

    /// `f` from the cosines `N·L`, `N·V`, `L·V` (no cosine factor): the one
    /// method a user's own BRDF must implement (with
    /// [`albedo_bound`](Self::albedo_bound)) to get every other method,
    /// batches and [`crate::verify`] included.
    ///
    /// For unit vectors every isotropic BRDF is a function of these three.
    /// The crate's BRDFs take the cosines as given, unchecked (see the
    /// [trait docs](Self#bad-input)), with `N·H` from the identities
    /// `N·L + N·V` and `2 + 2 L·V`: `L·V ≤ −1` means no half vector, so no
    /// highlight.
    #[must_use]
    fn eval_cosines(&self, n_dot_l: T, n_dot_v: T, l_dot_v: T) -> T;

    /// The exponent of the specular lobe (0 for Lambert); the batch path
    /// prepares its `pow` from it.
    #[doc(hidden)]
    #[inline]
    #[must_use]
    fn lobe_exponent(&self) -> T {
        T::ZERO
    }

    /// `f` on any lanes with `pow(x, n)` supplied. The crate's BRDFs run
    /// their kernel here; the default evaluates
    /// [`eval_cosines`](Self::eval_cosines) lane by lane.
    #[doc(hidden)]
    #[inline]
    #[must_use]
    fn eval_lanes<L: Lane<Scalar = T>>(&self, c: Cosines<L>, _pow: impl PowFn<T>) -> L {
        const MAX_LANES: usize = 64;
        let mut n_dot_l = [T::ZERO; MAX_LANES];
        let mut n_dot_v = [T::ZERO; MAX_LANES];
        let mut l_dot_v = [T::ZERO; MAX_LANES];
        c.n_dot_l.store(&mut n_dot_l);
        c.n_dot_v.store(&mut n_dot_v);
        c.l_dot_v.store(&mut l_dot_v);
        for i in 0..L::LANES.min(MAX_LANES) {
            n_dot_l[i] = self.eval_cosines(n_dot_l[i], n_dot_v[i], l_dot_v[i]);
        }
        L::load(&n_dot_l)
    }

    /// `f` (or `f·max(N·L, 0)`, as `cosine` says) for every sample of a
    /// batch into `out`, on the best SIMD backend (see [`crate::batch`]).
    ///
    /// Error: the scalar bound plus the tier's (see [`crate::pow`]).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] naming `normals`, `lights` or `view` if a
    /// per-sample input's length differs from `out.len()`,
    /// [`Error::BackendUnavailable`] for a forced backend the CPU lacks;
    /// `out` is then untouched.
    ///
    /// # Bad input
    /// Per sample as [`eval`](Self::eval) in release builds (the
    /// [trait docs](Self#bad-input)): no unit checks, and a bad sample
    /// changes only its own output. An empty batch is `Ok`; the slices may
    /// start at any offset, with the same results bit for bit.
    #[inline]
    fn eval_batch(
        &self,
        normals: &Directions<'_, T>,
        lights: &Directions<'_, T>,
        view: &Directions<'_, T>,
        cosine: CosineFactor,
        out: &mut [T],
        options: BatchOptions,
    ) -> Result<(), Error> {
        Self::run_brdf_job(
            BrdfJob {
                brdf: self,
                normals,
                lights,
                view,
                cosine,
                out,
                tier: options.tier,
            },
            options,
        )
    }

    /// Validates and runs a BRDF batch: the hook through which the
    /// built-in BRDFs reach their drivers compiled in this crate (see
    /// `src/compiled.rs`); other BRDFs run the generic driver.
    #[doc(hidden)]
    #[inline]
    fn run_brdf_job(job: BrdfJob<'_, Self, T>, options: BatchOptions) -> Result<(), Error> {
        run_brdf(job, options)
    }

    /// An upper bound on the directional albedo over all `V`: what the
    /// [`EnergyPolicy`] checks against 1.
    #[must_use]
    fn albedo_bound(&self) -> T;
}

/// Applies `policy` to `(k_d, k_s)` whose largest albedo is `k_d + gain·k_s`.
fn apply_energy_policy<T: Real>(
    k_d: T,
    k_s: T,
    gain: T,
    policy: EnergyPolicy,
) -> Result<(T, T), Error> {
    let albedo = k_d + gain * k_s;
    if albedo <= T::ONE || policy == EnergyPolicy::Allow {
        return Ok((k_d, k_s));
    }
    match policy {
        EnergyPolicy::Reject => Err(Error::EnergyGain {
            k_d: k_d.to_f64(),
            k_s: k_s.to_f64(),
            albedo: albedo.to_f64(),
        }),
        _ => {
            // Compute the factor in f64 and round it down until the f32/f64
            // sum is ≤ 1: scaling must never leave a BRDF that gains energy.
            // A finite gain converges in a few steps; the bound on the steps
            // is a safety net (a non-finite gain is rejected by the callers).
            let mut scale = 1.0 / (k_d.to_f64() + gain.to_f64() * k_s.to_f64());
            for _ in 0..64 {
                let (d, s) = (
                    T::from_f64(k_d.to_f64() * scale),
                    T::from_f64(k_s.to_f64() * scale),
                );
                if d + gain * s <= T::ONE {
                    return Ok((d, s));
                }
                scale *= 1.0 - 1e-7;
            }
            Err(Error::EnergyGain {
                k_d: k_d.to_f64(),
                k_s: k_s.to_f64(),
                albedo: albedo.to_f64(),
            })
        }
    }
}

/// Lambert's BRDF `f = k_d/π`: albedo `k_d` at every angle.
///
/// ```
/// use shading::{Brdf, LambertBrdf, Vec3};
/// let brdf: LambertBrdf = LambertBrdf::new(0.5)?;
/// let f = brdf.eval(Vec3::Z, Vec3::Z, Vec3::Z);
/// assert!((f - 0.5 / core::f32::consts::PI).abs() < 1e-7);
/// assert!(LambertBrdf::new(1.5f32).is_err());
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LambertBrdf<T: Real = f32> {
    k_d: T,
    k_d_over_pi: T,
}

impl<T: Real> LambertBrdf<T> {
    /// Lambert's BRDF with albedo `k_d ∈ [0, 1]`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `k_d` if NaN, infinite or
    /// negative; [`Error::EnergyGain`] if `k_d > 1`. `−0` and subnormal
    /// values are accepted as given.
    #[inline]
    pub fn new(k_d: T) -> Result<Self, Error> {
        Self::with_policy(k_d, EnergyPolicy::Reject)
    }

    /// Lambert's BRDF with an explicit [`EnergyPolicy`] for `k_d > 1`.
    ///
    /// # Errors
    /// As [`new`](Self::new), [`Error::EnergyGain`] only under [`EnergyPolicy::Reject`].
    #[inline]
    pub fn with_policy(k_d: T, policy: EnergyPolicy) -> Result<Self, Error> {
        let (k_d, _) = apply_energy_policy(non_negative("k_d", k_d)?, T::ZERO, T::ZERO, policy)?;
        Ok(Self {
            k_d,
            k_d_over_pi: k_d * T::FRAC_1_PI,
        })
    }

    /// The albedo `k_d`.
    #[inline]
    #[must_use]
    pub fn k_d(&self) -> T {
        self.k_d
    }
}

impl<T: Real> Brdf<T> for LambertBrdf<T> {
    #[inline]
    fn run_brdf_job(job: BrdfJob<'_, Self, T>, options: BatchOptions) -> Result<(), Error> {
        T::brdf_lambert(job, options)
    }

    #[inline]
    fn eval_cosines(&self, n_dot_l: T, n_dot_v: T, l_dot_v: T) -> T {
        self.eval_lanes(Cosines::from_dots(n_dot_l, n_dot_v, l_dot_v), LibmPow)
    }

    #[inline]
    fn lobe_exponent(&self) -> T {
        T::ZERO
    }

    #[inline(always)]
    fn eval_lanes<L: Lane<Scalar = T>>(&self, c: Cosines<L>, _pow: impl PowFn<T>) -> L {
        let zero = L::splat(T::ZERO);
        let value = L::splat(self.k_d_over_pi)
            + kernel::nan_or_zero(c.n_dot_l)
            + kernel::nan_or_zero(c.n_dot_v);
        L::select(c.n_dot_l.le(zero) | c.n_dot_v.le(zero), zero, value)
    }

    #[inline]
    fn albedo_bound(&self) -> T {
        self.k_d
    }
}

/// The modified Phong BRDF of Lafortune & Willems (1994), Mitsuba 0.6's `phong`:
///
/// `f = k_d/π + k_s·(n+2)/(2π)·max(R·V, 0)^n`, `R = 2(N·L)N − L`.
///
/// The specular albedo is exactly `k_s` at normal incidence and
/// `k_s cos θ ≤ ρ_s(θ) ≤ k_s` elsewhere, so the BRDF conserves energy at
/// every angle iff `k_d + k_s ≤ 1`.
///
/// Error (f32): within `4 + 1` ULP of the formula for the computed `R·V`.
///
/// ```
/// use shading::{Brdf, EnergyPolicy, ModifiedPhongBrdf, Vec3};
/// let brdf: ModifiedPhongBrdf = ModifiedPhongBrdf::new(0.3, 0.6, 50.0)?;
/// assert!(ModifiedPhongBrdf::new(0.5f32, 0.6, 50.0).is_err());
/// let rescaled = ModifiedPhongBrdf::with_policy(0.5f32, 1.5, 50.0, EnergyPolicy::Rescale)?;
/// assert!(rescaled.k_d() + rescaled.k_s() <= 1.0);
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModifiedPhongBrdf<T: Real = f32> {
    k_d: T,
    k_s: T,
    exponent: T,
    k_d_over_pi: T,
    specular_norm: T,
}

impl<T: Real> ModifiedPhongBrdf<T> {
    /// The BRDF with diffuse albedo `k_d`, specular albedo `k_s` and
    /// exponent `n = exponent`, rejecting `k_d + k_s > 1`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `k_d`, `k_s` or `exponent` if NaN,
    /// infinite or negative; [`Error::EnergyGain`] if `k_d + k_s > 1`. `−0`,
    /// subnormal values and any finite exponent are accepted.
    #[inline]
    pub fn new(k_d: T, k_s: T, exponent: T) -> Result<Self, Error> {
        Self::with_policy(k_d, k_s, exponent, EnergyPolicy::Reject)
    }

    /// The BRDF with an explicit [`EnergyPolicy`] for `k_d + k_s > 1`.
    ///
    /// # Errors
    /// As [`new`](Self::new), [`Error::EnergyGain`] only under [`EnergyPolicy::Reject`].
    #[inline]
    pub fn with_policy(k_d: T, k_s: T, exponent: T, policy: EnergyPolicy) -> Result<Self, Error> {
        let k_d = non_negative("k_d", k_d)?;
        let k_s = non_negative("k_s", k_s)?;
        let exponent = non_negative("exponent", exponent)?;
        let (k_d, k_s) = apply_energy_policy(k_d, k_s, T::ONE, policy)?;
        let norm = (exponent.to_f64() + 2.0) / (2.0 * core::f64::consts::PI);
        Ok(Self {
            k_d,
            k_s,
            exponent,
            k_d_over_pi: k_d * T::FRAC_1_PI,
            specular_norm: T::from_f64(k_s.to_f64() * norm),
        })
    }

    /// The diffuse albedo `k_d`.
    #[inline]
    #[must_use]
    pub fn k_d(&self) -> T {
        self.k_d
    }

    /// The specular albedo at normal incidence, `k_s`.
    #[inline]
    #[must_use]
    pub fn k_s(&self) -> T {
        self.k_s
    }

    /// The Phong exponent `n`.
    #[inline]
    #[must_use]
    pub fn exponent(&self) -> T {
        self.exponent
    }
}

impl<T: Real> Brdf<T> for ModifiedPhongBrdf<T> {
    #[inline]
    fn run_brdf_job(job: BrdfJob<'_, Self, T>, options: BatchOptions) -> Result<(), Error> {
        T::brdf_modified_phong(job, options)
    }

    #[inline]
    fn eval_cosines(&self, n_dot_l: T, n_dot_v: T, l_dot_v: T) -> T {
        self.eval_lanes(Cosines::from_dots(n_dot_l, n_dot_v, l_dot_v), LibmPow)
    }

    #[inline]
    fn lobe_exponent(&self) -> T {
        self.exponent
    }

    #[inline(always)]
    fn eval_lanes<L: Lane<Scalar = T>>(&self, c: Cosines<L>, pow: impl PowFn<T>) -> L {
        kernel::brdf(
            c,
            kernel::r_dot_v(c),
            L::splat(self.k_d_over_pi),
            L::splat(self.specular_norm),
            self.exponent,
            pow,
        )
    }

    #[inline]
    fn albedo_bound(&self) -> T {
        self.k_d + self.k_s
    }
}

/// The normalization of a [`BlinnPhongBrdf`]'s lobe `(N·H)^n`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum BlinnPhongNormalization {
    /// `(n+2)(n+4)/(8π(2^(−n/2)+n))` (F. Giesen's exact result): the
    /// specular albedo at normal incidence is exactly `k_s`.
    #[default]
    Exact,
    /// The popular approximation `(n+8)/(8π)`. It **gains energy**: the
    /// normal-incidence albedo is `g(n)·k_s` with
    /// `g(n) = (n+8)(2^(−n/2)+n)/((n+2)(n+4))`, peaking at about 1.075
    /// near `n ≈ 8.8`. The energy check accounts for `g`.
    Popular,
}

/// The Blinn-Phong BRDF `f = k_d/π + k_s·c(n)·(N·H)^n`, `H = normalize(L + V)`,
/// with `c(n)` chosen by [`BlinnPhongNormalization`].
///
/// Error (f32): within `5 + 1` ULP of the formula for the computed `N·H`.
///
/// ```
/// use shading::{BlinnPhongBrdf, BlinnPhongNormalization, Brdf, EnergyPolicy};
/// let exact = BlinnPhongBrdf::new(0.2f32, 0.8, 20.0, BlinnPhongNormalization::Exact)?;
/// assert_eq!(exact.albedo_bound(), 1.0);
/// // The popular normalization gains energy, so k_d + k_s = 1 is rejected:
/// let popular = BlinnPhongBrdf::new(0.2f32, 0.8, 20.0, BlinnPhongNormalization::Popular);
/// assert!(popular.is_err());
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlinnPhongBrdf<T: Real = f32> {
    k_d: T,
    k_s: T,
    exponent: T,
    normalization: BlinnPhongNormalization,
    gain: T,
    k_d_over_pi: T,
    specular_norm: T,
}

/// `(c(n), g(n))` in f64: the lobe's normalization and its normal-incidence
/// albedo per unit `k_s`.
fn blinn_phong_constants(exponent: f64, normalization: BlinnPhongNormalization) -> (f64, f64) {
    use core::f64::consts::PI;
    let n = exponent;
    // 2^(-n/2) underflows harmlessly to 0 for large n. Two quotients, not
    // (n+2)(n+4)/(…): the product overflowed for n above ~1.3e154 (found by
    // fuzzing), and each quotient stays finite up to f64::MAX.
    let exact = (n + 2.0) / (8.0 * PI) * ((n + 4.0) / (<f64 as Real>::exp2(-n / 2.0) + n));
    match normalization {
        BlinnPhongNormalization::Exact => (exact, 1.0),
        BlinnPhongNormalization::Popular => {
            let popular = (n + 8.0) / (8.0 * PI);
            (popular, popular / exact)
        }
    }
}

impl<T: Real> BlinnPhongBrdf<T> {
    /// The BRDF with diffuse albedo `k_d`, specular coefficient `k_s`,
    /// exponent `n = exponent` and the given normalization, rejecting
    /// parameters whose albedo bound `k_d + g(n)·k_s` exceeds 1.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `k_d`, `k_s` or `exponent` if NaN,
    /// infinite or negative; [`Error::EnergyGain`] if the bound exceeds 1.
    /// `−0`, subnormal values and any finite exponent are accepted.
    #[inline]
    pub fn new(
        k_d: T,
        k_s: T,
        exponent: T,
        normalization: BlinnPhongNormalization,
    ) -> Result<Self, Error> {
        Self::with_policy(k_d, k_s, exponent, normalization, EnergyPolicy::Reject)
    }

    /// The BRDF with an explicit [`EnergyPolicy`].
    ///
    /// # Errors
    /// As [`new`](Self::new), [`Error::EnergyGain`] only under [`EnergyPolicy::Reject`].
    #[inline]
    pub fn with_policy(
        k_d: T,
        k_s: T,
        exponent: T,
        normalization: BlinnPhongNormalization,
        policy: EnergyPolicy,
    ) -> Result<Self, Error> {
        let k_d = non_negative("k_d", k_d)?;
        let k_s = non_negative("k_s", k_s)?;
        let exponent = non_negative("exponent", exponent)?;
        let (norm, gain) = blinn_phong_constants(exponent.to_f64(), normalization);
        let gain = T::from_f64(gain);
        if !gain.is_finite() {
            // Not reached for finite exponents (the constants are arranged
            // not to overflow); kept so that no gain can ever make Rescale
            // loop on a NaN sum, as an overflowing one once did.
            return Err(Error::InvalidParameter {
                name: "exponent",
                value: exponent.to_f64(),
                requirement: "small enough that the normalization stays finite",
            });
        }
        let (k_d, k_s) = apply_energy_policy(k_d, k_s, gain, policy)?;
        Ok(Self {
            k_d,
            k_s,
            exponent,
            normalization,
            gain,
            k_d_over_pi: k_d * T::FRAC_1_PI,
            specular_norm: T::from_f64(k_s.to_f64() * norm),
        })
    }

    /// The diffuse albedo `k_d`.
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

    /// The exponent `n`.
    #[inline]
    #[must_use]
    pub fn exponent(&self) -> T {
        self.exponent
    }

    /// The normalization.
    #[inline]
    #[must_use]
    pub fn normalization(&self) -> BlinnPhongNormalization {
        self.normalization
    }
}

impl<T: Real> Brdf<T> for BlinnPhongBrdf<T> {
    #[inline]
    fn run_brdf_job(job: BrdfJob<'_, Self, T>, options: BatchOptions) -> Result<(), Error> {
        T::brdf_blinn_phong(job, options)
    }

    #[inline]
    fn eval_cosines(&self, n_dot_l: T, n_dot_v: T, l_dot_v: T) -> T {
        self.eval_lanes(Cosines::from_dots(n_dot_l, n_dot_v, l_dot_v), LibmPow)
    }

    #[inline]
    fn lobe_exponent(&self) -> T {
        self.exponent
    }

    #[inline(always)]
    fn eval_lanes<L: Lane<Scalar = T>>(&self, c: Cosines<L>, pow: impl PowFn<T>) -> L {
        kernel::brdf(
            c,
            kernel::n_dot_h(c),
            L::splat(self.k_d_over_pi),
            L::splat(self.specular_norm),
            self.exponent,
            pow,
        )
    }

    #[inline]
    fn albedo_bound(&self) -> T {
        self.k_d + self.gain * self.k_s
    }
}
