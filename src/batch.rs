//! Batch evaluation: many samples per call, on the best SIMD backend.
//!
//! Inputs are directions, one for the whole batch ([`Directions::Uniform`])
//! or one per sample: a structure-of-arrays view ([`SoaSlices`], the fast
//! layout), or arrays of glam vectors (`&[Vec3]`, `&[Vec3A]`). Results go
//! into caller-provided slices; nothing allocates, and everything works in
//! `no_std`. The batch length is the length of the (first) output slice.
//!
//! Every call first checks that each per-sample input and output has the
//! batch's length; on a mismatch it returns [`Error::LengthMismatch`]
//! naming the argument and both lengths, and writes nothing. Evaluation
//! itself cannot fail and never panics. An empty batch (every slice empty)
//! is `Ok(())` and writes nothing. The values are not checked: NaN, ±∞ and
//! non-unit vectors in the slices give each sample the outcome of the
//! [crate docs' bad-input table](crate#bad-input).
//!
//! # Accuracy
//!
//! The error of a batch, relative to the model evaluated exactly on the
//! *same* `f32` inputs, is bounded as follows (`u = 2^−24`; every backend,
//! fused or not; inputs of unit length to within `f32` rounding;
//! `tests/simd.rs` checks it on random inputs for both tiers and α from 1
//! to 1000). Let `c` be the exact lobe cosine and `c⁺ = max(c, 0)`:
//!
//! - the computed cosine is within `e` of `c`: `e = 21u` for Phong's
//!   `R·V = 2(N·L)(N·V) − L·V` (three dot products of `γ₃ ≤ 3u` each, the
//!   product and the difference);
//! - Blinn-Phong raises `b = (c⁺)²`, computed as
//!   `max(N·(L+V), 0)²/|L+V|²`, to `α/2` (one division, no square root):
//!   the computed `b` is within `e_b = 2·c⁺·e + e² + 7u·(c⁺ + e)²` of
//!   `(c⁺)²` with `e = 4u` (the rounded sum `L + V` and the dot product
//!   `N·(L+V)`, relative to `|L+V|`; `7u`: `|L+V|²`, the square and the
//!   quotient; `7.07u` in the fast tier, whose quotient on AVX-512 is a
//!   refined reciprocal estimate within `1.07u`, [`Lane::div_fast`], and
//!   whose `|L+V|²` has `2^-126` added to keep that divisor normal: a
//!   change below `u/4` of it where `|L+V|² ≥ 2^-100`, so the bound holds
//!   unless `L` and `V` are opposite to within about `2^-50`); below, read
//!   `(b, e_b, α/2)` for `(c⁺, e, α)`;
//! - so the specular term `k_s·i_s·(c⁺)^α` is within
//!   `k_s·i_s·(D + (c⁺ + e)^α·(ε + 3u) + τ)`, where `D` is the cosine's
//!   error carried through `x^α`: `α·(c⁺ + e)^(α−1)·e` for `α ≥ 1`, and
//!   `min(e^α, α·(c⁺ − e)^(α−1)·e)` for `α < 1` (the second where
//!   `c⁺ > e`); `ε`, `τ` are the tier's relative and absolute
//!   errors ([`crate::pow`]: accurate `ε = 3u` (1.5 ULP), `τ = 2^−126`;
//!   fast `ε = 1e-5`, `τ = 1e-11`);
//! - the diffuse term `k_d·i_d·max(N·L, 0)` is within `k_d·i_d·5u`, and the
//!   total adds `2u` of itself for its two sums;
//! - all of this while `k_d·i_d` and `k_s·i_s` are finite: the glossy
//!   models saturate them at the largest finite value (scalar API and
//!   batches alike), so past it a term is that value times its cosine
//!   factor, not the product's.
//! - Lambert's total with one light for the whole batch, on the backends
//!   that fuse (`avx2-fma`, `avx512`), is evaluated as
//!   `max(I_a + N·(k_d·i_d·L), I_a)`: the light scaled once, the ambient
//!   term seeding the dot product's three multiply-adds, one max (four
//!   operations per register instead of five). It is within
//!   `4u·(I_a + k_d·i_d·Σ|Nᵢ·Lᵢ|)` (the scaled light's rounding plus three
//!   roundings of partial sums that include `I_a`); the other backends
//!   keep the scalar API's order, bit for bit.
//!
//! `D` dominates for large α: at `α = 32` and `c⁺ = 1`, the rounding of the
//! cosine alone allows `32·21u ≈ 4e-5` relative (typical errors are a tenth
//! of that); an exactly rounded `R·V` would still leave `α·u/2 ≈ 1e-6`.
//! Within `4u` of the terminator (`|N·L| ≤ 4u`) the highlight gate
//! `N·L > 0` may go either way (see [`crate::simd`]).
//!
//! ```
//! use shading::batch::{BatchLights, BatchOptions, Directions, SoaSlices};
//! use shading::{Light, Phong, ShadingModel, Vec3};
//!
//! let phong: Phong = Phong::new(0.6, 0.3, 32.0)?;
//! let (x, y, z) = ([0.0, 0.6, 0.0], [0.0, 0.0, 0.6], [1.0, 0.8, 0.8]);
//! let normals = Directions::Soa(SoaSlices::new(&x, &y, &z)?);
//! let view = Directions::Uniform(Vec3::Z);
//! let light = [Light::new(Vec3::Z)];
//! let mut out = [0.0f32; 3];
//! phong.intensity_batch(0.1, &normals, &view, &BatchLights::uniform(&light), &mut out, BatchOptions::default())?;
//! assert_eq!(out[0], 0.1 + 0.6 + 0.3);
//! # Ok::<(), shading::Error>(())
//! ```

use crate::brdf::Brdf;
use crate::error::Error;
use crate::kernel::{self, Cosines};
use crate::lane::{InnerLoop, Lane, Pair};
use crate::light::Light;
use crate::model::ShadingModel;
use crate::pow::{
    AccuratePow, AccurateTablePow, FastPow, FastSplit, PowFn, PowTier, ScaledTablePow,
};
use crate::real::Real;
use crate::simd::{Backend, Job};
use crate::soa::SoaVec3;
use crate::vector::Vector3;

/// A borrowed structure-of-arrays view of 3-vectors: vector `i` is
/// `(x[i], y[i], z[i])`. The three slices have one length, checked when
/// the view is made; the components are not checked (NaN, ±∞ and non-unit
/// vectors reach the kernels as they are).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoaSlices<'a, T> {
    x: &'a [T],
    y: &'a [T],
    z: &'a [T],
}

impl<'a, T> SoaSlices<'a, T> {
    /// A view of the component slices.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] naming `y` or `z` if its length differs from `x`'s.
    #[inline]
    pub fn new(x: &'a [T], y: &'a [T], z: &'a [T]) -> Result<Self, Error> {
        check_len("y", y.len(), x.len())?;
        check_len("z", z.len(), x.len())?;
        Ok(Self { x, y, z })
    }

    /// The number of vectors.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// `true` if there are no vectors.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The component slices `(x, y, z)`.
    #[inline]
    #[must_use]
    pub fn components(&self) -> (&'a [T], &'a [T], &'a [T]) {
        (self.x, self.y, self.z)
    }
}

/// Owned structure-of-arrays 3-vectors (with the `alloc` feature).
#[cfg(feature = "alloc")]
#[cfg_attr(docsrs, doc(cfg(feature = "alloc")))]
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SoaVecs<T> {
    /// The `x` components.
    pub x: alloc::vec::Vec<T>,
    /// The `y` components.
    pub y: alloc::vec::Vec<T>,
    /// The `z` components.
    pub z: alloc::vec::Vec<T>,
}

#[cfg(feature = "alloc")]
impl<T: Real> SoaVecs<T> {
    /// From glam vectors.
    #[must_use]
    pub fn from_vectors<V: Vector3<Scalar = T>>(vectors: &[V]) -> Self {
        let mut soa = Self {
            x: alloc::vec::Vec::with_capacity(vectors.len()),
            y: alloc::vec::Vec::with_capacity(vectors.len()),
            z: alloc::vec::Vec::with_capacity(vectors.len()),
        };
        for v in vectors {
            soa.push(*v);
        }
        soa
    }

    /// Appends a vector.
    pub fn push<V: Vector3<Scalar = T>>(&mut self, v: V) {
        let [x, y, z] = v.to_array();
        self.x.push(x);
        self.y.push(y);
        self.z.push(z);
    }

    /// A borrowed view.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if the public fields were given different lengths.
    pub fn as_slices(&self) -> Result<SoaSlices<'_, T>, Error> {
        SoaSlices::new(&self.x, &self.y, &self.z)
    }
}

/// Directions of a batch (normals, light or view directions): one for all
/// samples, or one per sample in one of three layouts.
///
/// Per-sample directions are unit vectors (a precondition, as for the
/// scalar API; not checked in batches).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Directions<'a, T: Real> {
    /// The same direction for every sample.
    Uniform(T::Vec3),
    /// Structure of arrays: the fastest layout.
    Soa(SoaSlices<'a, T>),
    /// An array of glam vectors (`&[Vec3]` / `&[DVec3]`).
    Aos(&'a [T::Vec3]),
    /// An array of 16-byte aligned glam vectors (`&[Vec3A]`; `&[DVec3]` for `f64`).
    AosAligned(&'a [T::Vec3A]),
}

impl<T: Real> Directions<'_, T> {
    /// The number of per-sample directions, `None` for [`Directions::Uniform`].
    #[inline]
    #[must_use]
    pub fn per_sample_len(&self) -> Option<usize> {
        match self {
            Directions::Uniform(_) => None,
            Directions::Soa(s) => Some(s.len()),
            Directions::Aos(a) => Some(a.len()),
            Directions::AosAligned(a) => Some(a.len()),
        }
    }

    /// `true` if the inner loop can read these directions in place, at any
    /// block length: structure of arrays, or (where `uniform_ok`, the view
    /// and light directions, which it broadcasts) uniform.
    fn borrowable(&self, uniform_ok: bool) -> bool {
        match self {
            Directions::Soa(_) => true,
            Directions::Uniform(_) => uniform_ok,
            _ => false,
        }
    }

    fn check(&self, name: &'static str, expected: usize) -> Result<(), Error> {
        match self.per_sample_len() {
            Some(len) => check_len(name, len, expected),
            None => Ok(()),
        }
    }
}

impl<'a, T: Real> Directions<'a, T> {
    /// Samples `range` (the same direction if uniform), for splitting a
    /// batch. Precondition: `range` lies within a per-sample input's length.
    #[cfg_attr(not(feature = "rayon"), allow(dead_code))]
    pub(crate) fn sub_range(&self, range: core::ops::Range<usize>) -> Self {
        match *self {
            Directions::Uniform(v) => Directions::Uniform(v),
            Directions::Soa(s) => Directions::Soa(SoaSlices {
                x: &s.x[range.clone()],
                y: &s.y[range.clone()],
                z: &s.z[range],
            }),
            Directions::Aos(a) => Directions::Aos(&a[range]),
            Directions::AosAligned(a) => Directions::AosAligned(&a[range]),
        }
    }
}

fn check_len(name: &'static str, len: usize, expected: usize) -> Result<(), Error> {
    if len == expected {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            name,
            len,
            expected,
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum LightsRepr<'a, T: Real> {
    Uniform(&'a [Light<T>]),
    PerSample {
        directions: Directions<'a, T>,
        diffuse: T,
        specular: T,
    },
}

/// The lights of a batch: directional lights (one direction each for the
/// whole batch), or one light whose direction varies per sample (a point
/// or area light seen from each sample).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchLights<'a, T: Real = f32>(LightsRepr<'a, T>);

impl<'a, T: Real> BatchLights<'a, T> {
    /// Every light in `lights`, summed in slice order (as
    /// [`ShadingModel::terms_lights`]).
    #[inline]
    #[must_use]
    pub fn uniform(lights: &'a [Light<T>]) -> Self {
        Self(LightsRepr::Uniform(lights))
    }

    /// One light with per-sample `directions` and powers `diffuse` (`i_d`)
    /// and `specular` (`i_s`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `diffuse` or `specular` if it is
    /// NaN, infinite or negative.
    #[inline]
    pub fn per_sample(
        directions: Directions<'a, T>,
        diffuse: T,
        specular: T,
    ) -> Result<Self, Error> {
        Ok(Self(LightsRepr::PerSample {
            directions,
            diffuse: crate::error::non_negative("diffuse", diffuse)?,
            specular: crate::error::non_negative("specular", specular)?,
        }))
    }
}

impl<'a, T: Real> BatchLights<'a, T> {
    /// `k_s·i_s` of the batch's light if it has one (as the one-light
    /// loop computes it, [`ShadingModel::scaled_powers`]); `None` for no
    /// light or several.
    fn one_specular_power<M: ShadingModel<T>>(&self, model: &M) -> Option<T> {
        let (diffuse, specular) = match self.0 {
            LightsRepr::Uniform([light]) => (light.diffuse(), light.specular()),
            LightsRepr::Uniform(_) => return None,
            LightsRepr::PerSample {
                diffuse, specular, ..
            } => (diffuse, specular),
        };
        Some(model.scaled_powers(diffuse, specular).1)
    }

    /// The lights of samples `range`, for splitting a batch. Precondition:
    /// `range` lies within the per-sample directions' length, if any.
    #[cfg_attr(not(feature = "rayon"), allow(dead_code))]
    pub(crate) fn sub_range(&self, range: core::ops::Range<usize>) -> Self {
        match self.0 {
            LightsRepr::Uniform(lights) => Self(LightsRepr::Uniform(lights)),
            LightsRepr::PerSample {
                directions,
                diffuse,
                specular,
            } => Self(LightsRepr::PerSample {
                directions: directions.sub_range(range),
                diffuse,
                specular,
            }),
        }
    }
}

/// How a batch call runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct BatchOptions {
    /// The accuracy tier of `x^α` ([`PowTier::Accurate`] by default).
    pub tier: PowTier,
    /// The backend, or `None` for [`Backend::active`] (the forced one, else the best).
    pub backend: Option<Backend>,
}

impl BatchOptions {
    /// The default options with `tier`.
    #[inline]
    #[must_use]
    pub fn tier(tier: PowTier) -> Self {
        Self {
            tier,
            backend: None,
        }
    }

    /// The backend to run on.
    ///
    /// # Errors
    /// [`Error::BackendUnavailable`] if `backend` is set but not supported here.
    #[inline]
    pub fn resolve_backend(&self) -> Result<Backend, Error> {
        match self.backend {
            Some(b) => b.check(),
            None => Ok(Backend::active()),
        }
    }
}

/// Whether a BRDF batch multiplies by the cosine `max(N·L, 0)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CosineFactor {
    /// `f(L, V)` alone ([`Brdf::eval`]).
    Excluded,
    /// `f(L, V)·max(N·L, 0)` ([`Brdf::eval_times_cos`]).
    Included,
}

// The jobs are public types of a private module: unnameable outside the
// crate, yet allowed in the signatures of the public traits' hidden hooks
// (`ShadingModel::run_shade_job`, `Brdf::run_brdf_job`) and of
// `crate::compiled::Compiled`.
mod jobs {
    use super::{BatchLights, CosineFactor, Directions};
    use crate::pow::PowTier;
    use crate::real::Real;

    /// An output of a shading batch: the total, or the two terms.
    pub enum ShadeOutput<'a, T> {
        Total(&'a mut [T]),
        Terms {
            diffuse: &'a mut [T],
            specular: &'a mut [T],
        },
    }

    /// A shading batch: what `intensity_batch`/`terms_batch` run.
    pub struct ShadeJob<'a, M, T: Real> {
        pub model: &'a M,
        pub ambient: T,
        pub normals: &'a Directions<'a, T>,
        pub view: &'a Directions<'a, T>,
        pub lights: &'a BatchLights<'a, T>,
        pub out: ShadeOutput<'a, T>,
        pub tier: PowTier,
    }

    /// A BRDF batch: what `eval_batch` runs.
    pub struct BrdfJob<'a, B, T: Real> {
        pub brdf: &'a B,
        pub normals: &'a Directions<'a, T>,
        pub lights: &'a Directions<'a, T>,
        pub view: &'a Directions<'a, T>,
        pub cosine: CosineFactor,
        pub out: &'a mut [T],
        pub tier: PowTier,
    }
}

pub(crate) use jobs::{BrdfJob, ShadeJob, ShadeOutput};

impl<T> ShadeOutput<'_, T> {
    fn len(&self) -> usize {
        match self {
            ShadeOutput::Total(out) => out.len(),
            ShadeOutput::Terms { diffuse, .. } => diffuse.len(),
        }
    }
}

impl<M: ShadingModel<T>, T: Real> ShadeJob<'_, M, T> {
    /// Checks every length against the batch's; nothing is written on error.
    pub(crate) fn validate(&self) -> Result<(), Error> {
        let len = self.out.len();
        if let ShadeOutput::Terms { specular, .. } = &self.out {
            check_len("specular", specular.len(), len)?;
        }
        self.normals.check("normals", len)?;
        self.view.check("view", len)?;
        if let LightsRepr::PerSample { directions, .. } = &self.lights.0 {
            directions.check("lights", len)?;
        }
        Ok(())
    }
}

// By reference: the caller has just written the job field by field, and a
// copy reads it back in wider words, which stalls store forwarding (~5 ns
// per call, measured in `run_shade`).
impl<M: ShadingModel<T>, T: Real> Job<T> for &mut ShadeJob<'_, M, T> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lane<Scalar = T>>(self) {
        // No lobe, no `pow`: one loop for both tiers (they give the same
        // bits), not one per tier and `pow` path.
        if M::DIFFUSE_ONLY {
            return shade::<Pair<Pair<L>>, M, _>(self, AccuratePow);
        }
        // Several registers per step, so that their `pow` chains interleave
        // (see "What costs the time" in the `pow` module): four, except in
        // the accurate `f64` tier and the fast tier's repeated squaring
        // (two: `shade_accurate_whole`, `shade_fast_split`).
        match self.tier {
            PowTier::Accurate => T::shade_accurate::<L, M>(self),
            PowTier::Fast => T::shade_fast::<L, M>(self),
        }
    }
}

/// An accurate-tier `f32` shading job, the `pow` path chosen once per
/// batch: the tables' exponents (`0 < α ≤ 2^32`, [`AccurateTablePow`]) in a
/// loop with no checks of the exponent, the others (`0`, a custom model's
/// NaN, beyond `2^32`) in [`AccuratePow`]'s, which checks it per call
/// (three branches in the loop, which LLVM does not unswitch). Measured
/// with only this changed (1 Ki, AVX-512, minimum of repeated calls):
/// Phong α = 37.5 0.92 → 0.86 ns/sample, Blinn-Phong 1.00 → 0.99 (with
/// [`AccurateTablePow`]'s unclamped `pow_gated_nonnegative`; 1.03 without).
#[inline(always)]
pub(crate) fn shade_accurate_split<L: Lane<Scalar = f32>, M: ShadingModel<f32>>(
    job: &mut ShadeJob<'_, M, f32>,
) {
    if AccurateTablePow::takes(job.model.lobe_exponent()) {
        shade::<Pair<Pair<L>>, M, _>(job, AccurateTablePow)
    } else {
        shade::<Pair<Pair<L>>, M, _>(job, AccuratePow)
    }
}

/// An accurate-tier `f64` shading job: one path (`pow` lane by lane).
#[inline(always)]
pub(crate) fn shade_accurate_whole<L: Lane<Scalar = f64>, M: ShadingModel<f64>>(
    job: &mut ShadeJob<'_, M, f64>,
) {
    shade::<Pair<L>, M, _>(job, AccuratePow)
}

/// A fast-tier shading job, the `pow` path chosen once per batch: one loop
/// each for repeated squaring and the tables (`f32`; see [`FastSplit`]).
#[inline(always)]
pub(crate) fn shade_fast_split<L: Lane<Scalar = f32>, M: ShadingModel<f32>>(
    job: &mut ShadeJob<'_, M, f32>,
) {
    match FastPow::new(job.model.lobe_exponent()).split() {
        // Two registers per step, not four: the squarings are short chains
        // of one multiply each, and with four LLVM spilled the masks (gate
        // and flush per register, eight for seven mask registers) and
        // shuffled them around the exponent's branches. Measured (1 Ki,
        // AVX-512, minimum of repeated calls, with `pow_integer`'s
        // straight-line squarings): α = 32 0.255 → 0.246 ns/sample,
        // α = 37 0.300 → 0.286, α = 128 0.288 → 0.256; the tables keep
        // four (two: 0.371 → 0.388 at α = 37.5).
        FastSplit::Squaring(pow) => shade::<Pair<L>, M, _>(job, pow),
        // The tables with the factors scaled by the one light's specular
        // power (several lights take the products in `pow_gated`'s terms,
        // whatever the table's scale: 1 here). A power too large or too
        // small to scale them exactly (beyond `f32::MAX/2`, or subnormal)
        // takes the accurate tier's loop, which meets the fast tier's
        // bound: not a loop of its own for such powers.
        FastSplit::Table(_) => {
            let specular = job.lights.one_specular_power(job.model).unwrap_or(1.0);
            match ScaledTablePow::new(specular) {
                Some(pow) => shade::<Pair<Pair<L>>, M, _>(job, pow),
                None => shade_accurate_split::<L, M>(job),
            }
        }
        // `α = 0` (or a custom model's NaN): `x^0 = 1` exactly in both
        // tiers, so the accurate tier's loop (the same lanes for `f32`),
        // not a loop of its own.
        FastSplit::Other(_) => shade::<Pair<Pair<L>>, M, _>(job, AccuratePow),
    }
}

/// A fast-tier shading job with [`FastPow`] as it is (`f64`, whose fast
/// tier has one path).
#[inline(always)]
pub(crate) fn shade_fast_whole<L: Lane, M: ShadingModel<L::Scalar>>(
    job: &mut ShadeJob<'_, M, L::Scalar>,
) {
    shade::<Pair<Pair<L>>, M, _>(job, FastPow::new(job.model.lobe_exponent()))
}

/// Validates and runs a shading job on the chosen backend.
pub(crate) fn run_shade<M: ShadingModel<T>, T: Real>(
    job: &mut ShadeJob<'_, M, T>,
    options: BatchOptions,
) -> Result<(), Error> {
    let backend = options.resolve_backend()?;
    job.validate()?;
    T::run_on(backend, job);
    Ok(())
}

impl<B: Brdf<T>, T: Real> Job<T> for BrdfJob<'_, B, T> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lane<Scalar = T>>(self) {
        match self.tier {
            PowTier::Accurate => eval_brdf::<Pair<L>, B, _>(self, AccuratePow),
            PowTier::Fast => {
                let pow = FastPow::new(self.brdf.lobe_exponent());
                eval_brdf::<Pair<L>, B, _>(self, pow)
            }
        }
    }
}

/// Validates and runs a BRDF job on the chosen backend.
pub(crate) fn run_brdf<B: Brdf<T>, T: Real>(
    job: BrdfJob<'_, B, T>,
    options: BatchOptions,
) -> Result<(), Error> {
    let backend = options.resolve_backend()?;
    let len = job.out.len();
    job.normals.check("normals", len)?;
    job.lights.check("lights", len)?;
    job.view.check("view", len)?;
    T::run_on(backend, job);
    Ok(())
}

// ---------------------------------------------------------------------------
// The driver.
//
// When every per-sample input is in structure-of-arrays layout (and the
// batch is not streamed), all whole chunks run in one call of the inner
// loop, straight on the caller's slices. Otherwise the batch is cut into
// blocks of at most `BLOCK` samples, whose inputs are transposed from the
// array layouts into stack buffers. After whole chunks in place, a partial
// last chunk is the batch's last `LANES` samples, shaded in place once
// more over samples already done (the same bits again). Otherwise the
// last samples (fewer than a chunk) are padded with `+z` (a unit vector,
// so padding never takes a slow path) and their results go through a
// stack buffer, so that only the batch's own samples are ever written.
// The inner loop is monomorphized on whether the view and light
// directions are uniform or per sample and on the output kind, so it has
// no per-chunk branches.

/// Output bytes beyond which a batch streams (non-temporal stores and
/// prefetching): past the L2 caches of the machines this was tuned on.
const STREAM_BYTES: usize = 4 << 20;

/// Samples per block: the transposition buffers (3 inputs × 3 components,
/// × 256 × 8 bytes for `f64`) stay inside L1. A multiple of every lane
/// type's width.
const BLOCK: usize = 256;

/// The most lanes of any lane type the driver runs (`Pair<Pair<_>>` of 16
/// `f32`): the size of the buffers of a partial chunk.
const TAIL: usize = 64;

/// The length of the next block when `remaining` samples are left: whole
/// chunks (all of them where every input is borrowable, else at most
/// `BLOCK`, the transposition buffers' size), then the partial rest.
#[inline(always)]
fn block_len<L: Lane>(borrowable: bool, remaining: usize) -> usize {
    const { assert!(L::LANES <= TAIL && BLOCK.is_multiple_of(L::LANES)) };
    let limit = if borrowable {
        remaining
    } else {
        BLOCK.min(remaining)
    };
    if limit >= L::LANES {
        limit - limit % L::LANES
    } else {
        limit
    }
}

/// Where one input's directions come from within a block.
trait ChunkSource<L: Lane>: Copy {
    /// The directions of the block's chunk `k` (samples `k·LANES..(k+1)·LANES`).
    fn chunk(&self, k: usize) -> SoaVec3<L>;
    /// What [`cut`](Self::cut) gives: the source itself, or, for a
    /// direction held by reference ([`BroadcastRef`]), its components.
    type Cut: ChunkSource<L>;
    /// The source cut to its first `len` samples: with the length known to
    /// be `chunks·LANES`, the compiler drops the per-chunk bounds checks.
    /// Called once per block, inside the inner loop's function.
    fn cut(self, len: usize) -> Self::Cut;
    /// Prefetches chunk `k` (which may lie past the end).
    fn prefetch(&self, k: usize);
    /// Whether the direction is the same for every sample: a constant, so
    /// that loops only a uniform direction takes are not compiled for the
    /// others.
    const UNIFORM: bool = false;
    /// The direction, if it is the same for every sample.
    #[inline(always)]
    fn uniform(&self) -> Option<[L::Scalar; 3]> {
        None
    }
}

/// The same direction for every sample. It holds the scalar components and
/// splats them per chunk (a loop invariant the compiler hoists): holding
/// splatted lanes would make the inner loop's argument struct a few KiB of
/// vector stores and reloads per call.
#[derive(Clone, Copy)]
struct Broadcast<T>([T; 3]);

impl<L: Lane> ChunkSource<L> for Broadcast<L::Scalar> {
    const UNIFORM: bool = true;
    #[inline(always)]
    fn chunk(&self, _k: usize) -> SoaVec3<L> {
        let [x, y, z] = self.0;
        SoaVec3::new(L::splat(x), L::splat(y), L::splat(z))
    }
    type Cut = Self;
    #[inline(always)]
    fn cut(self, _len: usize) -> Self {
        self
    }
    #[inline(always)]
    fn prefetch(&self, _k: usize) {}
    #[inline(always)]
    fn uniform(&self) -> Option<[L::Scalar; 3]> {
        Some(self.0)
    }
}

/// The same direction for every sample, by reference into the caller's
/// [`Directions::Uniform`]: the inner loop's function reads it (in
/// [`cut`](ChunkSource::cut), once per block) instead of the caller
/// copying its components into the loop's arguments, which the loop read
/// back in a wider load than the copy's stores, a store-forwarding stall
/// per call (as for one uniform light: `BlockLights for &Light`).
struct BroadcastRef<'a, V>(&'a V);

impl<V> Clone for BroadcastRef<'_, V> {
    #[inline(always)]
    fn clone(&self) -> Self {
        *self
    }
}

impl<V> Copy for BroadcastRef<'_, V> {}

impl<L: Lane, V: Vector3<Scalar = L::Scalar>> ChunkSource<L> for BroadcastRef<'_, V> {
    const UNIFORM: bool = true;
    #[inline(always)]
    fn chunk(&self, k: usize) -> SoaVec3<L> {
        ChunkSource::<L>::cut(*self, 0).chunk(k)
    }
    type Cut = Broadcast<L::Scalar>;
    #[inline(always)]
    fn cut(self, _len: usize) -> Broadcast<L::Scalar> {
        Broadcast(self.0.to_array())
    }
    #[inline(always)]
    fn prefetch(&self, _k: usize) {}
    #[inline(always)]
    fn uniform(&self) -> Option<[L::Scalar; 3]> {
        Some(self.0.to_array())
    }
}

/// Component slices covering the block's chunks (length ≥ chunks·LANES).
#[derive(Clone, Copy)]
struct Components<'b, T> {
    x: &'b [T],
    y: &'b [T],
    z: &'b [T],
}

impl<L: Lane> ChunkSource<L> for Components<'_, L::Scalar> {
    #[inline(always)]
    fn chunk(&self, k: usize) -> SoaVec3<L> {
        let o = k * L::LANES;
        SoaVec3::new(
            L::load(&self.x[o..o + L::LANES]),
            L::load(&self.y[o..o + L::LANES]),
            L::load(&self.z[o..o + L::LANES]),
        )
    }
    type Cut = Self;
    #[inline(always)]
    fn cut(self, len: usize) -> Self {
        Self {
            x: &self.x[..len],
            y: &self.y[..len],
            z: &self.z[..len],
        }
    }
    #[inline(always)]
    fn prefetch(&self, k: usize) {
        let o = k * L::LANES;
        L::prefetch(self.x, o);
        L::prefetch(self.y, o);
        L::prefetch(self.z, o);
    }
}

/// A stack buffer of `N` samples of one input in structure-of-arrays form.
struct BlockBuffer<T, const N: usize> {
    x: [T; N],
    y: [T; N],
    z: [T; N],
}

/// One input's stack buffers, each created (and initialized) only when a
/// block needs it: one of `BLOCK` samples for transposed blocks, one of
/// `TAIL` for a partial chunk (so that a short tail does not pay for
/// initializing 3 KiB–6 KiB).
struct Buffers<T> {
    block: Option<BlockBuffer<T, BLOCK>>,
    tail: Option<BlockBuffer<T, TAIL>>,
}

impl<T: Real> Buffers<T> {
    #[inline(always)]
    fn new() -> Self {
        Self {
            block: None,
            tail: None,
        }
    }

    /// The components of samples `start..start + len` of `directions`,
    /// padded with `+z` up to `padded` (`len ≤ padded ≤ BLOCK`, and
    /// `padded ≤ TAIL` where `padded > len`): borrowed where the layout
    /// allows, else copied or transposed into a buffer.
    #[inline(always)]
    fn components<'b>(
        &'b mut self,
        directions: &Directions<'b, T>,
        start: usize,
        len: usize,
        padded: usize,
    ) -> Components<'b, T> {
        if let Directions::Soa(s) = directions {
            if padded == len {
                let end = start + len;
                return Components {
                    x: &s.x[start..end],
                    y: &s.y[start..end],
                    z: &s.z[start..end],
                };
            }
        }
        if padded <= TAIL {
            self.tail
                .get_or_insert_with(BlockBuffer::new)
                .fill(directions, start, len, padded)
        } else {
            self.block
                .get_or_insert_with(BlockBuffer::new)
                .fill(directions, start, len, padded)
        }
    }
}

impl<T: Real, const N: usize> BlockBuffer<T, N> {
    #[inline(always)]
    fn new() -> Self {
        Self {
            x: [T::ZERO; N],
            y: [T::ZERO; N],
            z: [T::ONE; N],
        }
    }

    /// Copies or transposes samples `start..start + len` of `directions`
    /// into `self`, padded with `+z` up to `padded`.
    #[inline(always)]
    fn fill(
        &mut self,
        directions: &Directions<'_, T>,
        start: usize,
        len: usize,
        padded: usize,
    ) -> Components<'_, T> {
        let end = start + len;
        match *directions {
            Directions::Soa(s) => {
                self.x[..len].copy_from_slice(&s.x[start..end]);
                self.y[..len].copy_from_slice(&s.y[start..end]);
                self.z[..len].copy_from_slice(&s.z[start..end]);
            }
            Directions::Aos(a) => self.transpose(&a[start..end]),
            Directions::AosAligned(a) => self.transpose(&a[start..end]),
            Directions::Uniform(v) => {
                let [x, y, z] = v.to_array();
                self.x[..len].fill(x);
                self.y[..len].fill(y);
                self.z[..len].fill(z);
            }
        }
        self.x[len..padded].fill(T::ZERO);
        self.y[len..padded].fill(T::ZERO);
        self.z[len..padded].fill(T::ONE);
        Components {
            x: &self.x[..padded],
            y: &self.y[..padded],
            z: &self.z[..padded],
        }
    }

    #[inline(always)]
    fn transpose<V: Vector3<Scalar = T>>(&mut self, vectors: &[V]) {
        for ((v, x), (y, z)) in vectors
            .iter()
            .zip(&mut self.x)
            .zip(self.y.iter_mut().zip(&mut self.z))
        {
            [*x, *y, *z] = v.to_array();
        }
    }
}

/// Stores chunk `k`'s results: with `TERMS` diffuse and specular into
/// `first` and `second`, otherwise the total into `first`; non-temporal
/// stores only where `stream` (the driver fences them at the end).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn put<L: Lane, const TERMS: bool>(
    first: &mut [L::Scalar],
    second: &mut [L::Scalar],
    k: usize,
    ambient: L,
    diffuse: L,
    specular: L,
    stream: bool,
) {
    let o = k * L::LANES;
    if TERMS {
        store_chunk(diffuse, &mut first[o..o + L::LANES], stream);
        store_chunk(specular, &mut second[o..o + L::LANES], stream);
    } else {
        store_chunk(
            ambient + diffuse + specular,
            &mut first[o..o + L::LANES],
            stream,
        );
    }
}

/// Stores one chunk, non-temporally where `stream`.
#[inline(always)]
fn store_chunk<L: Lane>(value: L, out: &mut [L::Scalar], stream: bool) {
    if stream {
        value.store_stream(out);
    } else {
        value.store(out);
    }
}

/// One light for every sample of a block: its directions (the same for
/// every sample, [`Broadcast`], or per sample, [`Components`]) and its
/// powers. The inner loop's other kind of lights is several uniform ones,
/// a `&[Light<T>]`: two types, not an enum, so that each loop is compiled
/// only where it runs (the several-lights loop once per view kind, not
/// again for per-sample light directions, which never come several).
#[derive(Clone, Copy)]
struct OneLight<T, S> {
    directions: S,
    diffuse: T,
    specular: T,
}

/// Whether a block's stores are non-temporal: known at compile time where
/// the batch is shaded in place (never: [`InCache`]), a runtime flag in the
/// block driver ([`MaybeStream`]).
trait StreamFlag: Copy {
    /// `true` to store non-temporally and prefetch ahead.
    fn streams(self) -> bool;
}

/// Stores that stay in the caches: the in-place path's loops then carry no
/// test of the flag per chunk (LLVM does not unswitch them; on AVX-512
/// each test is a branch uop beside the 512-bit operations).
#[derive(Clone, Copy)]
struct InCache;

impl StreamFlag for InCache {
    #[inline(always)]
    fn streams(self) -> bool {
        false
    }
}

/// A block driver's flag, decided per batch at run time.
#[derive(Clone, Copy)]
struct MaybeStream(bool);

impl StreamFlag for MaybeStream {
    #[inline(always)]
    fn streams(self) -> bool {
        self.0
    }
}

/// The inner loop's arguments, run through [`Lane::run_inner`]; `G` is the
/// lights ([`OneLight`] or several, `&[Light<T>]`), `S` whether to stream.
struct ShadeChunks<'a, 'o, L: Lane, M, P, V, G, S, const TERMS: bool> {
    model: &'a M,
    pow: P,
    ambient: L::Scalar,
    chunks: usize,
    normals: Components<'a, L::Scalar>,
    view: V,
    lights: G,
    first: &'o mut [L::Scalar],
    second: &'o mut [L::Scalar],
    stream: S,
}

impl<L, M, P, V, G, S, const TERMS: bool> InnerLoop for ShadeChunks<'_, '_, L, M, P, V, G, S, TERMS>
where
    L: Lane,
    M: ShadingModel<L::Scalar>,
    P: PowFn<L::Scalar>,
    V: ChunkSource<L>,
    G: BlockLights<L>,
    S: StreamFlag,
{
    #[inline(always)]
    fn run(self) {
        shade_chunks(self);
    }
}

/// One block's inputs and outputs as the loops use them: every slice cut
/// to `chunks·LANES` (with the length known, the compiler drops the
/// inputs' per-chunk bounds checks; the one-light loops walk `first` by
/// `chunks_exact_mut`, whose checks it did not drop) and the ambient term
/// splat.
struct Block<'a, 'o, L: Lane, V> {
    chunks: usize,
    ambient: L,
    normals: Components<'a, L::Scalar>,
    view: V,
    first: &'o mut [L::Scalar],
    second: &'o mut [L::Scalar],
    stream: bool,
}

/// The lights of a block, each kind with its own loop over the chunks.
trait BlockLights<L: Lane>: Sized {
    /// Shades every chunk of `block` (`second` is written only with `TERMS`).
    fn shade<M, P, V, const TERMS: bool>(self, model: M, pow: P, block: Block<'_, '_, L, V>)
    where
        M: ShadingModel<L::Scalar>,
        P: PowFn<L::Scalar>,
        V: ChunkSource<L>;
}

// Past the caches, the loops prefetch this many chunks ahead (1 KiB per
// input stream with 16 `f32` lanes) and store non-temporally. In the
// block driver that is a runtime flag, tested in every chunk (LLVM does
// not unswitch a loop this large: two well-predicted branches per chunk);
// the in-place path, which never streams, knows it at compile time
// (`InCache`): fast Phong, AVX-512, 1 Ki, α = 32, median of 15
// interleaved runs 0.334 → 0.319 ns/sample (busy 2.8 GHz host; α = 37.5
// 0.538 → 0.522), ten fewer instructions per two-register step (the two
// tests, and two input pointers no longer spilled).
const AHEAD: usize = 16;

/// The inner loop over chunks `0..chunks` of one block.
#[inline(always)]
fn shade_chunks<L, M, P, V, G, S, const TERMS: bool>(
    job: ShadeChunks<'_, '_, L, M, P, V, G, S, TERMS>,
) where
    L: Lane,
    M: ShadingModel<L::Scalar>,
    P: PowFn<L::Scalar>,
    V: ChunkSource<L>,
    G: BlockLights<L>,
    S: StreamFlag,
{
    let len = job.chunks * L::LANES;
    let stream = job.stream.streams();
    let block = Block {
        chunks: job.chunks,
        ambient: L::splat(job.ambient),
        normals: ChunkSource::<L>::cut(job.normals, len),
        view: job.view.cut(len),
        first: &mut job.first[..len],
        second: if TERMS {
            &mut job.second[..len]
        } else {
            &mut []
        },
        stream,
    };
    // A copy in registers: through the reference, the model's fields were
    // reloaded (and Blinn-Phong's `α/2` recomputed) in every chunk, LLVM
    // not proving that the output stores leave them alone.
    job.lights
        .shade::<M, P, V::Cut, TERMS>(*job.model, job.pow, block);
    if stream {
        L::stream_fence();
    }
}

impl<L: Lane, S: ChunkSource<L>> BlockLights<L> for OneLight<L::Scalar, S> {
    #[inline(always)]
    fn shade<M, P, V, const TERMS: bool>(self, model: M, pow: P, block: Block<'_, '_, L, V>)
    where
        M: ShadingModel<L::Scalar>,
        P: PowFn<L::Scalar>,
        V: ChunkSource<L>,
    {
        let Block {
            chunks,
            ambient,
            normals,
            view,
            first,
            second,
            stream,
        } = block;
        let directions = self.directions.cut(chunks * L::LANES);
        let (d, s) = model.scaled_powers(self.diffuse, self.specular);
        // The two special loops below exist only where constants say they
        // can run (the cut source's `UNIFORM` among them: the type whose
        // `uniform` they call): rustc emits no code for them
        // in the other instances. They need fused multiply-adds: without
        // FMA the batches keep the scalar API's evaluation order, bit for
        // bit.
        let one_direction = <S::Cut as ChunkSource<L>>::UNIFORM;
        let uniform = if M::DIFFUSE_ONLY && !TERMS && L::FUSES_MUL_ADD && one_direction {
            directions.uniform()
        } else {
            None
        };
        // One light for every sample and a model that wants `2(N·L)`
        // (Phong's `R·V`): `N·(2L)` saves the doubling's addition, where
        // both scalings are exact (then the bits are those of the other
        // loop, unless a product or partial sum of `N·L` is subnormal or
        // beyond half the largest finite value).
        let doubled = if M::DOUBLED_N_DOT_L && !TERMS && L::FUSES_MUL_ADD && one_direction {
            directions.uniform().and_then(|l| {
                let two_l = l.map(|c| c + c);
                let half_d = d * <L::Scalar as Real>::HALF;
                (two_l.iter().all(|c| c.is_finite()) && half_d + half_d == d)
                    .then_some((l, two_l, half_d))
            })
        } else {
            None
        };
        if let Some([x, y, z]) = uniform {
            // One light for every sample, no lobe: the light scaled once,
            // four operations per chunk (`kernel::diffuse_total_prescaled`).
            let scaled = SoaVec3::new(L::splat(d * x), L::splat(d * y), L::splat(d * z));
            for (k, out) in first.chunks_exact_mut(L::LANES).enumerate() {
                if stream {
                    ChunkSource::<L>::prefetch(&normals, k + AHEAD);
                }
                let total = kernel::diffuse_total_prescaled(normals.chunk(k), scaled, ambient);
                store_chunk(total, out, stream);
            }
        } else if let Some((l, two_l, half_d)) = doubled {
            let l = SoaVec3::new(L::splat(l[0]), L::splat(l[1]), L::splat(l[2]));
            let two_l = SoaVec3::new(L::splat(two_l[0]), L::splat(two_l[1]), L::splat(two_l[2]));
            let (half_diffuse, specular) = (L::splat(half_d), L::splat(s));
            // The output by `chunks_exact_mut`: indexed by `k`, its bounds
            // were checked in every chunk (`chunks·LANES` might wrap, as
            // far as LLVM knows).
            for (k, out) in first.chunks_exact_mut(L::LANES).enumerate() {
                if stream {
                    ChunkSource::<L>::prefetch(&normals, k + AHEAD);
                    view.prefetch(k + AHEAD);
                }
                let n = normals.chunk(k);
                let c = Cosines {
                    n_dot_l: n.dot(two_l),
                    ..n.cosines_in_tier(l, view.chunk(k), pow.fast_tier())
                };
                let total = model.light_total_doubled_with(c, ambient, half_diffuse, specular, pow);
                store_chunk(total, out, stream);
            }
        } else {
            let (diffuse, specular) = (L::splat(d), L::splat(s));
            for (k, out) in first.chunks_exact_mut(L::LANES).enumerate() {
                if stream {
                    ChunkSource::<L>::prefetch(&normals, k + AHEAD);
                    view.prefetch(k + AHEAD);
                    directions.prefetch(k + AHEAD);
                }
                let c = normals.chunk(k).cosines_in_tier(
                    directions.chunk(k),
                    view.chunk(k),
                    pow.fast_tier(),
                );
                if TERMS {
                    let (d, s) = model.light_terms_with(c, diffuse, specular, pow);
                    store_chunk(d, out, stream);
                    store_chunk(s, &mut second[k * L::LANES..(k + 1) * L::LANES], stream);
                } else {
                    let total = model.light_total_with(c, ambient, diffuse, specular, pow);
                    store_chunk(total, out, stream);
                }
            }
        }
    }
}

/// One light for every sample, read from the caller's slice inside the
/// inner loop's function rather than copied into its arguments: the copy
/// was stored field by field (two 8-byte stores for the direction and the
/// diffuse power) and read back by one 16-byte load, which cannot be
/// forwarded from them and waited for the stores to reach the cache (~13%
/// of a 64-sample call's profile, AVX-512).
impl<L: Lane> BlockLights<L> for &Light<L::Scalar> {
    #[inline(always)]
    fn shade<M, P, V, const TERMS: bool>(self, model: M, pow: P, block: Block<'_, '_, L, V>)
    where
        M: ShadingModel<L::Scalar>,
        P: PowFn<L::Scalar>,
        V: ChunkSource<L>,
    {
        let single = OneLight {
            directions: Broadcast(self.direction().to_array()),
            diffuse: self.diffuse(),
            specular: self.specular(),
        };
        single.shade::<M, P, V, TERMS>(model, pow, block);
    }
}

/// Several uniform lights, their terms summed per chunk.
impl<L: Lane> BlockLights<L> for &[Light<L::Scalar>] {
    #[inline(always)]
    fn shade<M, P, V, const TERMS: bool>(self, model: M, pow: P, block: Block<'_, '_, L, V>)
    where
        M: ShadingModel<L::Scalar>,
        P: PowFn<L::Scalar>,
        V: ChunkSource<L>,
    {
        let zero = L::splat(<L::Scalar as Real>::ZERO);
        for k in 0..block.chunks {
            let (n, v) = (block.normals.chunk(k), block.view.chunk(k));
            let (mut diffuse, mut specular) = (zero, zero);
            for light in self {
                let c = n.cosines_in_tier(SoaVec3::splat(light.direction()), v, pow.fast_tier());
                let (d, s) = model.scaled_powers(light.diffuse(), light.specular());
                let (d, s) = model.light_terms_with(c, L::splat(d), L::splat(s), pow);
                diffuse = diffuse + d;
                specular = specular + s;
            }
            put::<L, TERMS>(
                block.first,
                block.second,
                k,
                block.ambient,
                diffuse,
                specular,
                block.stream,
            );
        }
    }
}

/// The whole shading job: blocks, buffers, and the monomorphized inner loop.
#[inline(always)]
fn shade<L, M, P>(job: &mut ShadeJob<'_, M, L::Scalar>, pow: P)
where
    L: Lane,
    M: ShadingModel<L::Scalar>,
    P: PowFn<L::Scalar>,
{
    match &mut job.out {
        ShadeOutput::Total(out) => shade_into::<L, M, P, false>(
            job.model,
            job.ambient,
            job.normals,
            job.view,
            job.lights,
            pow,
            out,
            &mut [],
        ),
        ShadeOutput::Terms { diffuse, specular } => shade_into::<L, M, P, true>(
            job.model,
            job.ambient,
            job.normals,
            job.view,
            job.lights,
            pow,
            diffuse,
            specular,
        ),
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn shade_into<L, M, P, const TERMS: bool>(
    model: &M,
    ambient: L::Scalar,
    normals: &Directions<'_, L::Scalar>,
    view: &Directions<'_, L::Scalar>,
    lights: &BatchLights<'_, L::Scalar>,
    pow: P,
    first: &mut [L::Scalar],
    second: &mut [L::Scalar],
) where
    L: Lane,
    M: ShadingModel<L::Scalar>,
    P: PowFn<L::Scalar>,
{
    // `+ 0` turns a −0 into +0, which the glossy kernel's two forms of the
    // diffuse term need to agree bit for bit (`kernel::glossy_total`).
    let ambient = model.ambient_coefficient() * ambient + <L::Scalar as Real>::ZERO;
    let len = first.len();
    let outputs = if TERMS { 2 } else { 1 };
    let stream = core::mem::size_of_val(first) * outputs > STREAM_BYTES;
    let body = len - len % L::LANES;
    macro_rules! shade_range {
        ($samples:expr) => {
            shade_in_place::<L, M, P, TERMS>(
                model, ambient, pow, normals, view, lights, first, second, $samples,
            )
        };
    }
    let done = !stream && body > 0 && shade_range!(0..body);
    // A partial last chunk after whole ones: the last `LANES` samples in
    // place, overlapping some already shaded (which get the same bits
    // again: every lane is computed from its own sample alone), instead
    // of the block driver's padded copies (fast Phong, AVX-512: 1000
    // samples 454 → 397 ns per call, 100 samples 142 → 78 ns).
    let done_all = done && (body == len || shade_range!(len - L::LANES..len));
    let start = if done_all {
        len
    } else if done {
        body
    } else {
        0
    };
    if start < len {
        L::run_inner(ShadeBlocks::<L, M, P, TERMS> {
            model,
            ambient,
            pow,
            normals,
            view,
            lights,
            first,
            second,
            start,
            stream,
        });
    }
}

/// [`shade_blocks`]' arguments, so that it runs in a function of its own
/// compiled for the backend (as the inner loop): its block buffers, about
/// 14 KiB of stack with a probe per page, then stay off the in-place path,
/// which had paid for them on every call.
struct ShadeBlocks<'a, 'o, L: Lane, M, P, const TERMS: bool> {
    model: &'a M,
    ambient: L::Scalar,
    pow: P,
    normals: &'a Directions<'a, L::Scalar>,
    view: &'a Directions<'a, L::Scalar>,
    lights: &'a BatchLights<'a, L::Scalar>,
    first: &'o mut [L::Scalar],
    second: &'o mut [L::Scalar],
    start: usize,
    stream: bool,
}

impl<L, M, P, const TERMS: bool> InnerLoop for ShadeBlocks<'_, '_, L, M, P, TERMS>
where
    L: Lane,
    M: ShadingModel<L::Scalar>,
    P: PowFn<L::Scalar>,
{
    #[inline(always)]
    fn run(self) {
        shade_blocks(self);
    }
}

/// Samples `samples` (whole chunks) read and written in place, with no
/// blocks or buffers: the common case, every per-sample input in
/// structure-of-arrays layout. Returns `false`, having done nothing, for
/// other layouts. Per call this is a few dozen instructions around the
/// inner loop, which is what small batches (1 Ki samples) pay.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn shade_in_place<L, M, P, const TERMS: bool>(
    model: &M,
    ambient: L::Scalar,
    pow: P,
    normals: &Directions<'_, L::Scalar>,
    view: &Directions<'_, L::Scalar>,
    lights: &BatchLights<'_, L::Scalar>,
    first: &mut [L::Scalar],
    second: &mut [L::Scalar],
    samples: core::ops::Range<usize>,
) -> bool
where
    L: Lane,
    M: ShadingModel<L::Scalar>,
    P: PowFn<L::Scalar>,
{
    let Some(normals) = in_place(normals, samples.clone()) else {
        return false;
    };
    let chunks = samples.len() / L::LANES;
    macro_rules! inner {
        ($view:expr, $lights:expr) => {
            L::run_inner(ShadeChunks::<L, M, P, _, _, _, TERMS> {
                model,
                pow,
                ambient,
                chunks,
                normals,
                view: $view,
                lights: $lights,
                first: &mut first[samples.clone()],
                second: if TERMS {
                    &mut second[samples.clone()]
                } else {
                    &mut []
                },
                stream: InCache,
            })
        };
    }
    macro_rules! with_lights {
        ($view:expr) => {
            match lights.0 {
                LightsRepr::Uniform([light]) => inner!($view, light),
                LightsRepr::Uniform(many) => inner!($view, many),
                LightsRepr::PerSample {
                    directions,
                    diffuse,
                    specular,
                } => {
                    let Some(directions) = in_place(&directions, samples.clone()) else {
                        return false;
                    };
                    let single = OneLight {
                        directions,
                        diffuse,
                        specular,
                    };
                    inner!($view, single)
                }
            }
        };
    }
    match view {
        Directions::Uniform(v) => with_lights!(BroadcastRef(v)),
        per_sample => {
            let Some(view) = in_place(per_sample, samples.clone()) else {
                return false;
            };
            with_lights!(view)
        }
    }
    true
}

/// Samples `samples` of `directions` as component slices, if its layout
/// is structure of arrays.
#[inline(always)]
fn in_place<'b, T: Real>(
    directions: &Directions<'b, T>,
    samples: core::ops::Range<usize>,
) -> Option<Components<'b, T>> {
    match directions {
        Directions::Soa(s) => Some(Components {
            x: &s.x[samples.clone()],
            y: &s.y[samples.clone()],
            z: &s.z[samples],
        }),
        _ => None,
    }
}

/// Samples `start..` in blocks: the layouts that need transposing and
/// streaming batches (with their aligned head), each with a padded last
/// chunk, and in-place batches shorter than one chunk (longer ones
/// overlap their last chunk instead: [`shade_into`]).
/// Run through [`Lane::run_inner`] ([`ShadeBlocks`]), so compiled for the
/// backend's target features: a plain out-of-line function would lose
/// them, and the transposes of the array layouts ran half as fast.
#[inline(always)]
fn shade_blocks<L, M, P, const TERMS: bool>(blocks: ShadeBlocks<'_, '_, L, M, P, TERMS>)
where
    L: Lane,
    M: ShadingModel<L::Scalar>,
    P: PowFn<L::Scalar>,
{
    let ShadeBlocks {
        model,
        ambient,
        pow,
        normals,
        view,
        lights,
        first,
        second,
        mut start,
        stream,
    } = blocks;
    let len = first.len();
    let borrowable = normals.borrowable(false)
        && view.borrowable(true)
        && match &lights.0 {
            LightsRepr::Uniform(_) => true,
            LightsRepr::PerSample { directions, .. } => directions.borrowable(false),
        };
    let mut tail = None;
    let (mut n_buf, mut v_buf, mut l_buf) = (Buffers::new(), Buffers::new(), Buffers::new());
    // Streaming stores need aligned outputs: a first block up to alignment.
    let head = if stream {
        first
            .as_ptr()
            .align_offset(L::LANES * core::mem::size_of::<L::Scalar>())
    } else {
        0
    };
    while start < len {
        let block = if start == 0 && head > 0 && head < len {
            head
        } else {
            block_len::<L>(borrowable, len - start)
        };
        let chunks = block.div_ceil(L::LANES);
        let padded = chunks * L::LANES;
        let n = n_buf.components(normals, start, block, padded);
        // A partial block (fewer samples than a chunk) writes through stack
        // buffers.
        let partial = padded != block;
        let sink = if partial {
            let (tail_first, tail_second) = tail.get_or_insert((
                [<L::Scalar as Real>::ZERO; TAIL],
                [<L::Scalar as Real>::ZERO; TAIL],
            ));
            let second: &mut [L::Scalar] = if TERMS {
                &mut tail_second[..padded]
            } else {
                &mut []
            };
            (&mut tail_first[..padded], second)
        } else {
            let second: &mut [L::Scalar] = if TERMS {
                &mut second[start..start + block]
            } else {
                &mut []
            };
            (&mut first[start..start + block], second)
        };
        // Six inner loops: view uniform or per sample, times one uniform
        // light, one per-sample light, or several.
        macro_rules! inner {
            ($view:expr, $lights:expr) => {
                L::run_inner(ShadeChunks::<L, M, P, _, _, _, TERMS> {
                    model,
                    pow,
                    ambient,
                    chunks,
                    normals: n,
                    view: $view,
                    lights: $lights,
                    first: &mut *sink.0,
                    second: &mut *sink.1,
                    stream: MaybeStream(stream && !partial),
                })
            };
        }
        macro_rules! run {
            ($view:expr) => {{
                let view = $view;
                match lights.0 {
                    LightsRepr::Uniform([light]) => inner!(view, light),
                    LightsRepr::Uniform(many) => inner!(view, many),
                    LightsRepr::PerSample {
                        directions,
                        diffuse,
                        specular,
                    } => {
                        let directions = l_buf.components(&directions, start, block, padded);
                        let single = OneLight {
                            directions,
                            diffuse,
                            specular,
                        };
                        inner!(view, single)
                    }
                }
            }};
        }
        match view {
            Directions::Uniform(v) => run!(BroadcastRef(v)),
            per_sample => run!(v_buf.components(per_sample, start, block, padded)),
        }
        if let (true, Some((tail_first, tail_second))) = (partial, &tail) {
            first[start..start + block].copy_from_slice(&tail_first[..block]);
            if TERMS {
                second[start..start + block].copy_from_slice(&tail_second[..block]);
            }
        }
        start += block;
    }
}

/// The BRDF job: the same blocks with the BRDF kernel in the inner loop.
#[inline(always)]
fn eval_brdf<L, B, P>(job: BrdfJob<'_, B, L::Scalar>, pow: P)
where
    L: Lane,
    B: Brdf<L::Scalar>,
    P: PowFn<L::Scalar>,
{
    let BrdfJob {
        brdf,
        normals,
        lights,
        view,
        cosine,
        out,
        ..
    } = job;
    let len = out.len();
    let borrowable =
        normals.borrowable(false) && lights.borrowable(false) && view.borrowable(false);
    let mut tail = None;
    let (mut n_buf, mut v_buf, mut l_buf) = (Buffers::new(), Buffers::new(), Buffers::new());
    let mut start = 0;
    while start < len {
        let mut block = block_len::<L>(borrowable, len - start);
        if borrowable && block < L::LANES && len >= L::LANES {
            // A partial last chunk after whole ones: the last `LANES`
            // samples in place, overlapping some already evaluated (the
            // same bits again), not through the padded buffers.
            start = len - L::LANES;
            block = L::LANES;
        }
        let chunks = block.div_ceil(L::LANES);
        let padded = chunks * L::LANES;
        let n = n_buf.components(normals, start, block, padded);
        let l = l_buf.components(lights, start, block, padded);
        let v = v_buf.components(view, start, block, padded);
        let partial = padded != block;
        let sink: &mut [L::Scalar] = if partial {
            &mut tail.get_or_insert([<L::Scalar as Real>::ZERO; TAIL])[..padded]
        } else {
            &mut out[start..start + block]
        };
        for k in 0..chunks {
            let c: Cosines<L> = ChunkSource::<L>::chunk(&n, k).cosines(l.chunk(k), v.chunk(k));
            let f = brdf.eval_lanes(c, pow);
            let value = match cosine {
                CosineFactor::Excluded => f,
                CosineFactor::Included => f * c.n_dot_l.max0(),
            };
            let o = k * L::LANES;
            value.store(&mut sink[o..o + L::LANES]);
        }
        if let (true, Some(tail)) = (partial, &tail) {
            out[start..start + block].copy_from_slice(&tail[..block]);
        }
        start += block;
    }
}
