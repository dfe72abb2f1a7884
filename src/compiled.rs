//! The built-in models' batch drivers, compiled once, with this crate.
//!
//! A generic function is compiled in the crate that instantiates it. The
//! batch driver is generic over the model, so every crate that called
//! `intensity_batch` — each dependent renderer, and each test binary,
//! bench and example of this crate — compiled all of it again: every
//! backend, both tiers and every loop shape, most of the build time of a
//! test binary. The built-in models and BRDFs instead hand their batches
//! to the functions below, one per model and scalar type, which are not
//! generic (only over lifetimes) and not inlined: they are compiled here,
//! once, and callers only call them. Models defined outside the crate keep
//! the generic path (the default of the hidden hooks
//! `ShadingModel::run_shade_job`, `Brdf::run_brdf_job`).
//!
//! The cost is one call per batch that is not inlined (a few nanoseconds:
//! against ~75 ns for a 1 Ki Lambert batch, ~400 ns for fast Phong; a
//! shading job goes by reference, as it does to the backends, see
//! `run_shade`); the driver itself is the same code.

use crate::batch::{
    run_brdf, run_shade, shade_accurate_split, shade_accurate_whole, shade_fast_split,
    shade_fast_whole, BatchOptions, BrdfJob, ShadeJob,
};
use crate::brdf::{BlinnPhongBrdf, LambertBrdf, ModifiedPhongBrdf};
use crate::error::Error;
use crate::lane::Lane;
use crate::model::ShadingModel;
use crate::real::Real;
use crate::sampling::{run_sample, SampleJob};
use crate::simd::Backend;
use crate::{BlinnPhong, Lambert, Phong};

mod sealed {
    use super::{
        Backend, BatchOptions, BlinnPhong, BlinnPhongBrdf, BrdfJob, Error, Lambert, LambertBrdf,
        Lane, ModifiedPhongBrdf, Phong, Real, SampleJob, ShadeJob, ShadingModel,
    };

    /// The drivers of the built-in models for one scalar type (a supertrait
    /// of [`Real`], unnameable outside the crate). Each runs its job as the
    /// generic `run_shade`, `run_brdf` or `run_sample` would.
    pub trait Compiled: Sized {
        /// Runs an accurate-tier shading job on lanes `L`: `f32` in four
        /// registers per step (its table `pow` in `f64` interleaves:
        /// 0.82–0.90 against 0.96–0.98 ns/sample with two), the tables'
        /// exponents in a loop of their own (`batch::shade_accurate_split`);
        /// `f64` in two, whose accurate `pow` is a call per lane
        /// (`batch::shade_accurate_whole`; four not measured there: they
        /// would only lengthen the unrolled step).
        fn shade_accurate<L: Lane<Scalar = Self>, M: ShadingModel<Self>>(
            job: &mut ShadeJob<'_, M, Self>,
        ) where
            Self: Real;

        /// Runs a fast-tier shading job on lanes `L`: `f32` matches its
        /// `pow` path once per batch (a loop per path,
        /// `batch::shade_fast_split`), `f64` has one path
        /// (`batch::shade_fast_whole`).
        fn shade_fast<L: Lane<Scalar = Self>, M: ShadingModel<Self>>(
            job: &mut ShadeJob<'_, M, Self>,
        ) where
            Self: Real;

        fn shade_lambert(
            job: &mut ShadeJob<'_, Lambert<Self>, Self>,
            options: BatchOptions,
        ) -> Result<(), Error>
        where
            Self: Real;
        fn shade_phong(
            job: &mut ShadeJob<'_, Phong<Self>, Self>,
            options: BatchOptions,
        ) -> Result<(), Error>
        where
            Self: Real;
        fn shade_blinn_phong(
            job: &mut ShadeJob<'_, BlinnPhong<Self>, Self>,
            options: BatchOptions,
        ) -> Result<(), Error>
        where
            Self: Real;
        fn brdf_lambert(
            job: BrdfJob<'_, LambertBrdf<Self>, Self>,
            options: BatchOptions,
        ) -> Result<(), Error>
        where
            Self: Real;
        fn brdf_modified_phong(
            job: BrdfJob<'_, ModifiedPhongBrdf<Self>, Self>,
            options: BatchOptions,
        ) -> Result<(), Error>
        where
            Self: Real;
        fn brdf_blinn_phong(
            job: BrdfJob<'_, BlinnPhongBrdf<Self>, Self>,
            options: BatchOptions,
        ) -> Result<(), Error>
        where
            Self: Real;
        fn sample_lambert(job: SampleJob<'_, LambertBrdf<Self>, Self>, backend: Backend)
        where
            Self: Real;
        fn sample_modified_phong(
            job: SampleJob<'_, ModifiedPhongBrdf<Self>, Self>,
            backend: Backend,
        ) where
            Self: Real;
        fn sample_blinn_phong(job: SampleJob<'_, BlinnPhongBrdf<Self>, Self>, backend: Backend)
        where
            Self: Real;
    }
}

pub(crate) use sealed::Compiled;

/// `impl Compiled for $t`: every method forwards to the generic driver,
/// which is instantiated right here.
macro_rules! compiled_drivers {
    ($($t:ty: $shade_accurate:ident, $shade_fast:ident),*) => {$(
        impl Compiled for $t {
            #[inline(always)]
            fn shade_accurate<L: Lane<Scalar = $t>, M: ShadingModel<$t>>(job: &mut ShadeJob<'_, M, $t>) {
                $shade_accurate::<L, M>(job)
            }

            #[inline(always)]
            fn shade_fast<L: Lane<Scalar = $t>, M: ShadingModel<$t>>(job: &mut ShadeJob<'_, M, $t>) {
                $shade_fast::<L, M>(job)
            }

            #[inline(never)]
            fn shade_lambert(job: &mut ShadeJob<'_, Lambert<$t>, $t>, options: BatchOptions) -> Result<(), Error> {
                run_shade(job, options)
            }
            #[inline(never)]
            fn shade_phong(job: &mut ShadeJob<'_, Phong<$t>, $t>, options: BatchOptions) -> Result<(), Error> {
                run_shade(job, options)
            }
            #[inline(never)]
            fn shade_blinn_phong(job: &mut ShadeJob<'_, BlinnPhong<$t>, $t>, options: BatchOptions) -> Result<(), Error> {
                run_shade(job, options)
            }
            #[inline(never)]
            fn brdf_lambert(job: BrdfJob<'_, LambertBrdf<$t>, $t>, options: BatchOptions) -> Result<(), Error> {
                run_brdf(job, options)
            }
            #[inline(never)]
            fn brdf_modified_phong(job: BrdfJob<'_, ModifiedPhongBrdf<$t>, $t>, options: BatchOptions) -> Result<(), Error> {
                run_brdf(job, options)
            }
            #[inline(never)]
            fn brdf_blinn_phong(job: BrdfJob<'_, BlinnPhongBrdf<$t>, $t>, options: BatchOptions) -> Result<(), Error> {
                run_brdf(job, options)
            }
            #[inline(never)]
            fn sample_lambert(job: SampleJob<'_, LambertBrdf<$t>, $t>, backend: Backend) {
                run_sample(job, backend)
            }
            #[inline(never)]
            fn sample_modified_phong(job: SampleJob<'_, ModifiedPhongBrdf<$t>, $t>, backend: Backend) {
                run_sample(job, backend)
            }
            #[inline(never)]
            fn sample_blinn_phong(job: SampleJob<'_, BlinnPhongBrdf<$t>, $t>, backend: Backend) {
                run_sample(job, backend)
            }
        }
    )*};
}

compiled_drivers!(
    f32: shade_accurate_split, shade_fast_split,
    f64: shade_accurate_whole, shade_fast_whole
);
