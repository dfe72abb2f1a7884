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
//! itself cannot fail and never panics.
//!
//! ```
//! use shading::batch::{BatchLights, BatchOptions, Directions, SoaSlices};
//! use shading::{Light, Phong, ShadingModel, Vec3};
//!
//! let phong = Phong::new(0.6, 0.3, 32.0)?;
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
use crate::kernel::Cosines;
use crate::lane::Lane;
use crate::light::Light;
use crate::model::ShadingModel;
use crate::pow::PowTier;
use crate::real::Real;
use crate::simd::{Backend, Job};
use crate::soa::SoaVec3;
use crate::vector::Vector3;

/// The widest lane count of any backend (AVX-512's 16 `f32`).
const MAX_LANES: usize = 16;

/// A borrowed structure-of-arrays view of 3-vectors: vector `i` is
/// `(x[i], y[i], z[i])`. The three slices have one length, checked when
/// the view is made.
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
    pub fn len(&self) -> Option<usize> {
        match self {
            Directions::Uniform(_) => None,
            Directions::Soa(s) => Some(s.len()),
            Directions::Aos(a) => Some(a.len()),
            Directions::AosAligned(a) => Some(a.len()),
        }
    }

    fn check(&self, name: &'static str, expected: usize) -> Result<(), Error> {
        match self.len() {
            Some(len) => check_len(name, len, expected),
            None => Ok(()),
        }
    }

    /// The directions of samples `start..start + count` (`count ≤ LANES`),
    /// lanes past `count` set to `+z`.
    #[inline(always)]
    fn load<L: Lane<Scalar = T>>(&self, start: usize, count: usize) -> SoaVec3<L> {
        match *self {
            Directions::Uniform(v) => SoaVec3::splat(v),
            Directions::Soa(s) if count == L::LANES => SoaVec3::new(
                L::load(&s.x[start..]),
                L::load(&s.y[start..]),
                L::load(&s.z[start..]),
            ),
            Directions::Soa(s) => {
                let (x, y, z) = (
                    &s.x[start..start + count],
                    &s.y[start..start + count],
                    &s.z[start..start + count],
                );
                gather::<L>(count, |i| [x[i], y[i], z[i]])
            }
            Directions::Aos(a) => {
                let a = &a[start..start + count];
                gather::<L>(count, |i| a[i].to_array())
            }
            Directions::AosAligned(a) => {
                let a = &a[start..start + count];
                gather::<L>(count, |i| a[i].to_array())
            }
        }
    }
}

/// Lanes `0..count` from `get(i)`, the rest `+z` (a unit vector, so padding
/// lanes take the ordinary fast path).
#[inline(always)]
fn gather<L: Lane>(count: usize, get: impl Fn(usize) -> [L::Scalar; 3]) -> SoaVec3<L> {
    let zero = <L::Scalar as Real>::ZERO;
    let one = <L::Scalar as Real>::ONE;
    let (mut x, mut y, mut z) = ([zero; MAX_LANES], [zero; MAX_LANES], [one; MAX_LANES]);
    for i in 0..count.min(MAX_LANES) {
        [x[i], y[i], z[i]] = get(i);
    }
    SoaVec3::new(L::load(&x), L::load(&y), L::load(&z))
}

/// Writes lanes `0..count` of `value` to `out[start..]`.
#[inline(always)]
fn store<L: Lane>(value: L, out: &mut [L::Scalar], start: usize, count: usize) {
    if count == L::LANES {
        value.store(&mut out[start..]);
    } else {
        let mut lanes = [<L::Scalar as Real>::ZERO; MAX_LANES];
        value.store(&mut lanes);
        out[start..start + count].copy_from_slice(&lanes[..count]);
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

pub(crate) enum ShadeOutput<'a, T> {
    Total(&'a mut [T]),
    Terms {
        diffuse: &'a mut [T],
        specular: &'a mut [T],
    },
}

impl<T> ShadeOutput<'_, T> {
    fn len(&self) -> usize {
        match self {
            ShadeOutput::Total(out) => out.len(),
            ShadeOutput::Terms { diffuse, .. } => diffuse.len(),
        }
    }
}

pub(crate) struct ShadeJob<'a, M, T: Real> {
    pub model: &'a M,
    pub ambient: T,
    pub normals: &'a Directions<'a, T>,
    pub view: &'a Directions<'a, T>,
    pub lights: &'a BatchLights<'a, T>,
    pub out: ShadeOutput<'a, T>,
    pub tier: PowTier,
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

    #[inline(always)]
    fn shade<L: Lane<Scalar = T>>(self, pow: impl Fn(L, T) -> L + Copy) {
        let Self {
            model,
            ambient,
            normals,
            view,
            lights,
            mut out,
            ..
        } = self;
        let len = out.len();
        let ambient = L::splat(model.ambient_coefficient() * ambient);
        let zero = L::splat(T::ZERO);
        let mut start = 0;
        while start < len {
            let count = L::LANES.min(len - start);
            let n = normals.load::<L>(start, count);
            let v = view.load::<L>(start, count);
            let (mut diffuse, mut specular) = (zero, zero);
            match lights.0 {
                LightsRepr::Uniform(lights) => {
                    for light in lights {
                        let c = n.cosines(SoaVec3::splat(light.direction()), v);
                        let (d, s) =
                            model.light_terms_with(c, light.diffuse(), light.specular(), pow);
                        diffuse = diffuse + d;
                        specular = specular + s;
                    }
                }
                LightsRepr::PerSample {
                    directions,
                    diffuse: light_diffuse,
                    specular: light_specular,
                } => {
                    let c = n.cosines(directions.load::<L>(start, count), v);
                    (diffuse, specular) =
                        model.light_terms_with(c, light_diffuse, light_specular, pow);
                }
            }
            match &mut out {
                ShadeOutput::Total(out) => store(ambient + diffuse + specular, out, start, count),
                ShadeOutput::Terms {
                    diffuse: out_d,
                    specular: out_s,
                } => {
                    store(diffuse, out_d, start, count);
                    store(specular, out_s, start, count);
                }
            }
            start += L::LANES;
        }
    }
}

impl<M: ShadingModel<T>, T: Real> Job<T> for ShadeJob<'_, M, T> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lane<Scalar = T>>(self) {
        match self.tier {
            PowTier::Accurate => self.shade::<L>(L::pow_accurate),
            PowTier::Fast => self.shade::<L>(L::pow_fast),
        }
    }
}

/// Validates and runs a shading job on the chosen backend.
pub(crate) fn run_shade<M: ShadingModel<T>, T: Real>(
    job: ShadeJob<'_, M, T>,
    options: BatchOptions,
) -> Result<(), Error> {
    let backend = options.resolve_backend()?;
    job.validate()?;
    T::run_on(backend, job);
    Ok(())
}

pub(crate) struct BrdfJob<'a, B, T: Real> {
    pub brdf: &'a B,
    pub normals: &'a Directions<'a, T>,
    pub lights: &'a Directions<'a, T>,
    pub view: &'a Directions<'a, T>,
    pub cosine: CosineFactor,
    pub out: &'a mut [T],
    pub tier: PowTier,
}

impl<B: Brdf<T>, T: Real> BrdfJob<'_, B, T> {
    #[inline(always)]
    fn eval<L: Lane<Scalar = T>>(self, pow: impl Fn(L, T) -> L + Copy) {
        let len = self.out.len();
        let mut start = 0;
        while start < len {
            let count = L::LANES.min(len - start);
            let n = self.normals.load::<L>(start, count);
            let c: Cosines<L> = n.cosines(
                self.lights.load::<L>(start, count),
                self.view.load::<L>(start, count),
            );
            let f = self.brdf.eval_lanes(c, pow);
            let value = match self.cosine {
                CosineFactor::Excluded => f,
                CosineFactor::Included => f * c.n_dot_l.max0(),
            };
            store(value, self.out, start, count);
            start += L::LANES;
        }
    }
}

impl<B: Brdf<T>, T: Real> Job<T> for BrdfJob<'_, B, T> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lane<Scalar = T>>(self) {
        match self.tier {
            PowTier::Accurate => self.eval::<L>(L::pow_accurate),
            PowTier::Fast => self.eval::<L>(L::pow_fast),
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
