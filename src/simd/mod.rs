//! Run-time backend selection for the batch API.
//!
//! Batches run on the best [`Backend`] that both the CPU and the OS support,
//! detected once (CPUID and XGETBV through the `cpufeatures` crate, which
//! needs no `std`) and cached in an atomic; when the build already enables
//! a backend's features (`-C target-cpu=native`, `-C target-feature=...`)
//! the detection is skipped. [`force`] (or, with `std`, the environment
//! variable `SHADING_BACKEND=scalar|sse2|avx2-fma|avx512`) pins one backend
//! for the whole program (benchmarks, reproducible output); a batch's
//! [`BatchOptions::backend`](crate::batch::BatchOptions::backend) pins one
//! for a single call.
//!
//! Results are identical across [`Backend::Scalar`] and [`Backend::Sse2`]
//! (no FMA), and across [`Backend::Avx2Fma`] and [`Backend::Avx512`] (FMA);
//! between the two groups they differ by the rounding of fused
//! multiply-adds, within the documented error bounds. One consequence at
//! the terminator: where `N·L` is 0 up to rounding, a fused dot product
//! may give a tiny positive value where an unfused one gives 0 (or the
//! reverse), which opens (or closes) the `N·L > 0` highlight gate; the
//! highlight there is then whatever `(R·V)^α` is, as for any input a few
//! ULP above the terminator.
//!
//! ```
//! use shading::simd::Backend;
//! let best = Backend::best();
//! assert!(best.is_available());
//! assert!(Backend::Scalar.is_available());
//! println!("batches run on {}", Backend::active());
//! ```

use core::fmt;
use core::sync::atomic::{AtomicU8, Ordering};

use crate::error::Error;
use crate::real::Real;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
#[cfg(target_arch = "x86_64")]
mod sse2;

/// A set of lane operations the batch API can run on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Backend {
    /// One lane at a time, portable Rust: every target. The reference.
    Scalar,
    /// SSE2, 4 `f32` / 2 `f64` lanes: every x86-64 CPU.
    Sse2,
    /// AVX2 with FMA, 8 `f32` / 4 `f64` lanes.
    Avx2Fma,
    /// AVX-512F, 16 `f32` / 8 `f64` lanes.
    Avx512,
}

impl Backend {
    /// Every backend, slowest first.
    pub const ALL: [Backend; 4] = [
        Backend::Scalar,
        Backend::Sse2,
        Backend::Avx2Fma,
        Backend::Avx512,
    ];

    /// A short lowercase name: `scalar`, `sse2`, `avx2-fma`, `avx512`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Backend::Scalar => "scalar",
            Backend::Sse2 => "sse2",
            Backend::Avx2Fma => "avx2-fma",
            Backend::Avx512 => "avx512",
        }
    }

    /// The number of `f32` lanes per operation.
    #[must_use]
    pub const fn f32_lanes(self) -> usize {
        match self {
            Backend::Scalar => 1,
            Backend::Sse2 => 4,
            Backend::Avx2Fma => 8,
            Backend::Avx512 => 16,
        }
    }

    /// `true` if this backend uses fused multiply-adds.
    #[must_use]
    pub const fn fuses_mul_add(self) -> bool {
        matches!(self, Backend::Avx2Fma | Backend::Avx512)
    }

    /// The backend named `name` (as [`name`](Self::name) spells it: exact
    /// and case-sensitive, so `"AVX512"` or `" avx512"` give `None`).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }

    /// `true` if this CPU, OS and target can run the backend.
    #[must_use]
    pub fn is_available(self) -> bool {
        match self {
            Backend::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Backend::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2Fma => avx2::available(),
            #[cfg(target_arch = "x86_64")]
            Backend::Avx512 => avx512::available(),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The fastest available backend.
    #[must_use]
    pub fn best() -> Self {
        Self::ALL
            .into_iter()
            .rev()
            .find(|b| b.is_available())
            .unwrap_or(Backend::Scalar)
    }

    /// The backend batches run on now: the [forced](force) one, else (with
    /// the `std` feature) the one named by the environment variable
    /// `SHADING_BACKEND` if it is available, else [`best`](Self::best).
    ///
    /// The environment is read once, at the first call; [`force`] overrides it.
    #[inline]
    #[must_use]
    pub fn active() -> Self {
        // The resolved choice is cached, so that this is one load per batch
        // call: small batches pay for every instruction around them.
        let mut state = ACTIVE.load(Ordering::Relaxed);
        if state == UNSET {
            state = init_active();
        }
        Self::ALL[usize::from(state).min(Self::ALL.len() - 1)]
    }

    /// `Ok(self)` if available, else [`Error::BackendUnavailable`].
    ///
    /// # Errors
    /// [`Error::BackendUnavailable`] naming the backend.
    pub fn check(self) -> Result<Self, Error> {
        if self.is_available() {
            Ok(self)
        } else {
            Err(Error::BackendUnavailable {
                backend: self.name(),
            })
        }
    }

    fn index(self) -> u8 {
        match self {
            Backend::Scalar => 0,
            Backend::Sse2 => 1,
            Backend::Avx2Fma => 2,
            Backend::Avx512 => 3,
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The index in [`Backend::ALL`] of the backend batches run on, or `UNSET`
/// before the first call of [`Backend::active`] or [`force`].
static ACTIVE: AtomicU8 = AtomicU8::new(UNSET);
const UNSET: u8 = u8::MAX;

/// The first call of [`Backend::active`]: reads the environment, then
/// detects.
#[cold]
#[inline(never)]
fn init_active() -> u8 {
    let state = from_environment().unwrap_or_else(Backend::best).index();
    // A concurrent `force` wins over the environment.
    let _ = ACTIVE.compare_exchange(UNSET, state, Ordering::Relaxed, Ordering::Relaxed);
    ACTIVE.load(Ordering::Relaxed)
}

/// The available backend named by `SHADING_BACKEND`, if any.
fn from_environment() -> Option<Backend> {
    #[cfg(feature = "std")]
    {
        let name = std::env::var("SHADING_BACKEND").ok()?;
        Backend::from_name(name.trim()).filter(|b| b.is_available())
    }
    #[cfg(not(feature = "std"))]
    {
        None
    }
}

/// Pins every later batch call (without its own backend) to `backend`, or
/// back to automatic selection with `None`.
///
/// # Errors
/// [`Error::BackendUnavailable`] if the CPU lacks `backend`; the setting is
/// then unchanged.
///
/// ```
/// use shading::simd::{force, Backend};
/// force(Some(Backend::Scalar))?;
/// assert_eq!(Backend::active(), Backend::Scalar);
/// force(None)?;
/// assert_eq!(Backend::active(), Backend::best());
/// # Ok::<(), shading::Error>(())
/// ```
pub fn force(backend: Option<Backend>) -> Result<(), Error> {
    let value = match backend {
        Some(b) => b.check()?.index(),
        None => Backend::best().index(),
    };
    ACTIVE.store(value, Ordering::Relaxed);
    Ok(())
}

mod dispatch {
    use super::Backend;
    use crate::lane::Lane;
    use crate::real::Real;

    /// A batch computation generic over the lane type: what a backend runs.
    pub trait Job<T: Real> {
        type Output;
        fn run<L: Lane<Scalar = T>>(self) -> Self::Output;
    }

    /// Runs a job on a backend's lanes for this scalar type (a supertrait of
    /// `Real`, unnameable outside the crate).
    pub trait Dispatch: Sized {
        fn run_on<J: Job<Self>>(backend: Backend, job: J) -> J::Output
        where
            Self: Real;
    }
}

pub(crate) use dispatch::{Dispatch, Job};

/// Runs `job` on one lane. Out of line (as the SSE2 path), so that the
/// dispatch stays small for the backends with their own functions.
#[inline(never)]
fn run_scalar<T: Real, J: Job<T>>(job: J) -> J::Output {
    job.run::<T>()
}

impl Dispatch for f32 {
    #[inline]
    fn run_on<J: Job<f32>>(backend: Backend, job: J) -> J::Output {
        #[cfg(target_arch = "x86_64")]
        let job = match backend {
            Backend::Avx512 => avx512::run_f32(job),
            Backend::Avx2Fma => avx2::run_f32(job),
            Backend::Sse2 => return sse2::run_f32(job),
            Backend::Scalar => Err(job),
        };
        // The scalar backend, and the fallback should a checked backend
        // ever be missing: never a panic on the batch path.
        match job {
            Ok(output) => output,
            Err(job) => run_scalar(job),
        }
    }
}

impl Dispatch for f64 {
    #[inline]
    fn run_on<J: Job<f64>>(backend: Backend, job: J) -> J::Output {
        #[cfg(target_arch = "x86_64")]
        let job = match backend {
            Backend::Avx512 => avx512::run_f64(job),
            Backend::Avx2Fma => avx2::run_f64(job),
            Backend::Sse2 => return sse2::run_f64(job),
            Backend::Scalar => Err(job),
        };
        match job {
            Ok(output) => output,
            Err(job) => run_scalar(job),
        }
    }
}
