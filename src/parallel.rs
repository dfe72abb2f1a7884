//! Parallel batches on rayon's thread pool (the `rayon` feature, which
//! needs `std`).
//!
//! [`ParallelShading`] and [`ParallelBrdf`] add `par_` versions of the
//! batch calls of [`ShadingModel`] and [`Brdf`] to every model and BRDF
//! that is `Sync` (all of the crate's are). A large batch is cut into
//! chunks of a multiple of [`CHUNK`] samples, and each chunk runs through
//! the serial batch call on a thread of the current rayon pool (the global
//! one, or the one [`ThreadPool::install`](rayon::ThreadPool::install)
//! entered); a batch of at most `2·CHUNK` samples runs serially on the
//! calling thread.
//!
//! **The results are bit-identical to the serial call's** on the same
//! backend: a sample's result depends only on its own inputs, the model,
//! the [`PowTier`](crate::PowTier) and the backend, never on where the batch
//! was cut. The backend is resolved once per call (the forced one, else the
//! best, as for the serial call) and every chunk runs on it.
//!
//! Errors are the serial call's, checked for the whole batch before any
//! chunk runs: on an error nothing is written. Bad samples give the serial
//! call's outcomes (see the [crate docs](crate#bad-input)), since every
//! sample is the serial call's, bit for bit.
//!
//! ```
//! use shading::batch::{BatchOptions, Directions, SoaSlices};
//! use shading::batch::BatchLights;
//! use shading::parallel::ParallelShading;
//! use shading::{Light, Phong, ShadingModel, Vec3};
//!
//! let phong: Phong = Phong::new(0.6, 0.3, 32.0)?;
//! let count = 100_000;
//! let (x, y) = (vec![0.0f32; count], vec![0.6f32; count]);
//! let z = vec![0.8f32; count];
//! let normals = Directions::Soa(SoaSlices::new(&x, &y, &z)?);
//! let view = Directions::Uniform(Vec3::Z);
//! let light = [Light::new(Vec3::Z)];
//! let mut out = vec![0.0f32; count];
//! phong.par_intensity_batch(0.1, &normals, &view, &BatchLights::uniform(&light), &mut out, BatchOptions::default())?;
//!
//! // The same bits as the serial call.
//! let mut serial = vec![0.0f32; count];
//! phong.intensity_batch(0.1, &normals, &view, &BatchLights::uniform(&light), &mut serial, BatchOptions::default())?;
//! assert!(out.iter().zip(&serial).all(|(a, b)| a.to_bits() == b.to_bits()));
//! # Ok::<(), shading::Error>(())
//! ```

use rayon::prelude::*;

use crate::batch::{BatchLights, BatchOptions, CosineFactor, Directions, ShadeJob, ShadeOutput};
use crate::brdf::Brdf;
use crate::error::Error;
use crate::model::ShadingModel;
use crate::real::Real;

/// The granularity of the split: every chunk but the last has a multiple
/// of this many samples (a multiple of every backend's lane count).
pub const CHUNK: usize = 4096;

/// How many chunks per thread a batch is cut into, for load balancing.
const CHUNKS_PER_THREAD: usize = 4;

/// The chunk length for a batch of `len` samples: a multiple of [`CHUNK`],
/// about `len / (threads · CHUNKS_PER_THREAD)`.
fn chunk_len(len: usize) -> usize {
    let pieces = rayon::current_num_threads().max(1) * CHUNKS_PER_THREAD;
    len.div_ceil(pieces).div_ceil(CHUNK).max(1) * CHUNK
}

/// `true` if a batch of `len` samples is worth splitting.
fn worth_splitting(len: usize) -> bool {
    len > 2 * CHUNK && rayon::current_num_threads() > 1
}

/// `Error::LengthMismatch` unless `directions` is uniform or has `expected` samples.
fn check(
    name: &'static str,
    directions: &Directions<'_, impl Real>,
    expected: usize,
) -> Result<(), Error> {
    match directions.per_sample_len() {
        Some(len) if len != expected => Err(Error::LengthMismatch {
            name,
            len,
            expected,
        }),
        _ => Ok(()),
    }
}

/// The options with the backend resolved, so that every chunk runs on the
/// same one.
fn pinned(options: BatchOptions) -> Result<BatchOptions, Error> {
    Ok(BatchOptions {
        backend: Some(options.resolve_backend()?),
        ..options
    })
}

/// Parallel versions of the [`ShadingModel`] batch calls; implemented for
/// every `Sync` model. See the [module docs](self).
pub trait ParallelShading<T: Real>: ShadingModel<T> + Sync {
    /// [`ShadingModel::intensity_batch`] split across rayon's threads:
    /// the same results, bit for bit.
    ///
    /// # Errors
    /// As [`ShadingModel::intensity_batch`]; `out` is then untouched.
    fn par_intensity_batch(
        &self,
        ambient: T,
        normals: &Directions<'_, T>,
        view: &Directions<'_, T>,
        lights: &BatchLights<'_, T>,
        out: &mut [T],
        options: BatchOptions,
    ) -> Result<(), Error> {
        let options = pinned(options)?;
        let len = out.len();
        if !worth_splitting(len) {
            return self.intensity_batch(ambient, normals, view, lights, out, options);
        }
        validate(self, normals, view, lights, ShadeOutput::Total(&mut *out))?;
        let chunk = chunk_len(len);
        out.par_chunks_mut(chunk)
            .enumerate()
            .try_for_each(|(i, out)| {
                let range = i * chunk..i * chunk + out.len();
                self.intensity_batch(
                    ambient,
                    &normals.sub_range(range.clone()),
                    &view.sub_range(range.clone()),
                    &lights.sub_range(range),
                    out,
                    options,
                )
            })
    }

    /// [`ShadingModel::terms_batch`] split across rayon's threads: the
    /// same results, bit for bit.
    ///
    /// # Errors
    /// As [`ShadingModel::terms_batch`]; `diffuse` and `specular` are then
    /// untouched.
    fn par_terms_batch(
        &self,
        normals: &Directions<'_, T>,
        view: &Directions<'_, T>,
        lights: &BatchLights<'_, T>,
        diffuse: &mut [T],
        specular: &mut [T],
        options: BatchOptions,
    ) -> Result<(), Error> {
        let options = pinned(options)?;
        let len = diffuse.len();
        if !worth_splitting(len) {
            return self.terms_batch(normals, view, lights, diffuse, specular, options);
        }
        validate(
            self,
            normals,
            view,
            lights,
            ShadeOutput::Terms {
                diffuse: &mut *diffuse,
                specular: &mut *specular,
            },
        )?;
        let chunk = chunk_len(len);
        diffuse
            .par_chunks_mut(chunk)
            .zip(specular.par_chunks_mut(chunk))
            .enumerate()
            .try_for_each(|(i, (diffuse, specular))| {
                let range = i * chunk..i * chunk + diffuse.len();
                self.terms_batch(
                    &normals.sub_range(range.clone()),
                    &view.sub_range(range.clone()),
                    &lights.sub_range(range),
                    diffuse,
                    specular,
                    options,
                )
            })
    }
}

impl<T: Real, M: ShadingModel<T> + Sync> ParallelShading<T> for M {}

/// The serial call's length checks for the whole batch.
fn validate<M: ShadingModel<T>, T: Real>(
    model: &M,
    normals: &Directions<'_, T>,
    view: &Directions<'_, T>,
    lights: &BatchLights<'_, T>,
    out: ShadeOutput<'_, T>,
) -> Result<(), Error> {
    ShadeJob {
        model,
        ambient: T::ZERO,
        normals,
        view,
        lights,
        out,
        tier: crate::PowTier::Accurate,
    }
    .validate()
}

/// The parallel version of [`Brdf::eval_batch`]; implemented for every
/// `Sync` BRDF. See the [module docs](self).
pub trait ParallelBrdf<T: Real>: Brdf<T> + Sync {
    /// [`Brdf::eval_batch`] split across rayon's threads: the same
    /// results, bit for bit.
    ///
    /// # Errors
    /// As [`Brdf::eval_batch`]; `out` is then untouched.
    fn par_eval_batch(
        &self,
        normals: &Directions<'_, T>,
        lights: &Directions<'_, T>,
        view: &Directions<'_, T>,
        cosine: CosineFactor,
        out: &mut [T],
        options: BatchOptions,
    ) -> Result<(), Error> {
        let options = pinned(options)?;
        let len = out.len();
        if !worth_splitting(len) {
            return self.eval_batch(normals, lights, view, cosine, out, options);
        }
        check("normals", normals, len)?;
        check("lights", lights, len)?;
        check("view", view, len)?;
        let chunk = chunk_len(len);
        out.par_chunks_mut(chunk)
            .enumerate()
            .try_for_each(|(i, out)| {
                let range = i * chunk..i * chunk + out.len();
                self.eval_batch(
                    &normals.sub_range(range.clone()),
                    &lights.sub_range(range.clone()),
                    &view.sub_range(range),
                    cosine,
                    out,
                    options,
                )
            })
    }
}

impl<T: Real, B: Brdf<T> + Sync> ParallelBrdf<T> for B {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_are_multiples_of_chunk() {
        for len in [1, CHUNK, 2 * CHUNK + 1, 1 << 20, (1 << 24) + 3] {
            let c = chunk_len(len);
            assert_eq!(c % CHUNK, 0);
            assert!(c >= CHUNK);
        }
    }
}
