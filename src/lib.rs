//! Classic shading models — Lambert, Phong, Blinn-Phong — as intensity
//! models and as physically normalized BRDFs, with numerical verification.
//!
//! # Conventions
//!
//! `N` (normal), `L` (to the light) and `V` (to the viewer) are unit vectors
//! pointing **away** from the surface point; `R = 2(N·L)N − L` is the
//! reflected light direction ([`reflect`]) and `H = normalize(L + V)` the
//! half vector ([`half_vector`]).
//!
//! # Models
//!
//! | model | intensity `I` (one light) |
//! |---|---|
//! | [`Lambert`] | `k_a·I_a + k_d·i_d·max(N·L, 0)` |
//! | [`Phong`] | `k_a·I_a + k_d·i_d·max(N·L, 0) + k_s·i_s·max(R·V, 0)^α` |
//! | [`BlinnPhong`] | `k_a·I_a + k_d·i_d·max(N·L, 0) + k_s·i_s·max(N·H, 0)^α` |
//!
//! The specular term is 0 where `N·L ≤ 0` (no highlight on the dark side),
//! and `x^0 = 1` for every `x ≥ 0`. With the defaults `k_a = 1`, `i_d = i_s
//! = 1` these are exactly the source paper's `I = I_a + k_d(N·L)` and
//! `I = I_a + k_d(N·L) + k_s(R·V)^α i_s`. The [`brdf`] module has the
//! normalized forms a path tracer needs, and [`verify`] the quadrature that
//! checks them.
//!
//! ```
//! use shading::{Light, Phong, ShadingModel, Vec3};
//!
//! let phong: Phong = Phong::new(0.6, 0.3, 32.0)?;         // k_d, k_s, α
//! let n = Vec3::Z;
//! let light = Light::new(Vec3::new(0.0, 0.6, 0.8)); // unit L, i_d = i_s = 1
//! let v = Vec3::new(0.0, -0.6, 0.8);                // the mirror direction
//! let i = phong.intensity(0.1, n, v, &light);       // I_a = 0.1
//! assert!((i - (0.1 + 0.6 * 0.8 + 0.3)).abs() < 1e-5);
//! # Ok::<(), shading::Error>(())
//! ```
//!
//! # Scalars and features
//!
//! Every type is generic over [`Real`] (`f32` by default, or `f64`).
//! As with any default type parameter, float literals alone do not pick
//! `f32`: write `let phong: Phong = Phong::new(0.6, 0.3, 32.0)?` (or
//! `Phong::<f64>::new(...)`, or suffixed literals). The
//! crate is `#![no_std]`; with the `std` feature (default) `powf` and
//! friends come from the platform, otherwise from the `libm` crate (the
//! `libm` feature forces that even with `std`, for bit-identical results
//! across platforms).
//!
//! # Errors
//!
//! Parameters are validated where they are made and rejected with an
//! [`Error`] naming the parameter and its value. Evaluation never panics
//! in release builds; unit input vectors are a precondition checked by
//! `debug_assert!`, and NaN inputs give NaN. The next section has the
//! whole policy.
//!
//! # Bad input
//!
//! What the public functions do with input outside their domain. Each
//! function's docs name its case (in a "Bad input" or "Errors" section, or
//! on its trait or type); `tests/bad_input.rs` sends every public function
//! every kind of input below and asserts the outcome (`cargo test --test
//! bad_input -- --nocapture` prints the matrix).
//!
//! | input | outcome |
//! |---|---|
//! | a **parameter** (a model's `k_d`, `k_s`, `α`, `k_a`; a light's powers; a BRDF's coefficients and exponent; a lobe's exponent; a roughness) that is NaN, `±∞` or negative | [`Error::InvalidParameter`] naming the parameter, with its value; nothing is made. `−0` is `≥ 0` and accepted (kept as given), and so are subnormal and huge finite values, whose results may then overflow to `+∞` |
//! | BRDF coefficients past the energy limit (`k_d + g·k_s > 1`) | [`Error::EnergyGain`] under [`EnergyPolicy::Reject`]; under `Rescale` both scaled so that the albedo bound is at most 1; under `Allow` kept |
//! | a **NaN** component of an input the formula uses (`N`, `L`, `V`, `I_a`, a cosine, a colour) | NaN out, also through `x⁰ = 1`; 0 only where a clamp decides without it (a BRDF whose *other* direction is below the surface). A sampler gives **no sample** (`None`; zeros in a batch), a density NaN, an inverse map `None` |
//! | a **non-unit** direction: `±∞` or huge components, the zero vector, too long or too short | a precondition, checked by `debug_assert!` in the one-sample API (a panic in debug builds, "… must be a unit vector"), never in batches and wide types. Otherwise the formula runs on the cosines as they come, in IEEE arithmetic, without normalizing: the clamps still apply (a zero vector's cosines are 0: no diffuse term, no highlight; a cosine of `−∞` clamps to 0), and a cosine that is `+∞` or overflows makes the result non-finite (`+∞`, or NaN where `∞ − ∞` or `0·∞` occurs, or where the lobe's `x^α` meets `∞`; in Blinn-Phong's fast tier on AVX-512, whose quotient `N·(L+V)⁺²/|L+V|²` is a refined reciprocal estimate, also NaN where `|L+V|²` is `+∞` or the quotient is not finite) |
//! | Blinn-Phong with `L` and `V` opposite to within `2^-63` (`|L+V|²` below the normal range: no representable half vector) | in the fast tier the lobe's base is `N·(L+V)⁺²/(|L+V|² + 2^-126)` (the constant keeps the estimate of the divisor's reciprocal finite at no cost): between 0 and the base, 0 at `L = −V`; the accurate tier (and a fast batch that falls back to its loop, for a light's specular power beyond `f32::MAX/2` or subnormal) divides as IEEE arithmetic does, at the precision of subnormal numbers |
//! | a direction on or below the horizon (`N·L ≤ 0`, `N·V ≤ 0`) | the models' clamps: no diffuse term and no highlight where `N·L ≤ 0`; a BRDF is 0 unless both `N·L > 0` and `N·V > 0`; no sample, density 0 |
//! | batch slices of **unequal lengths** | [`Error::LengthMismatch`] naming the argument, with both lengths; **nothing is written** |
//! | empty batch slices | `Ok(())` |
//! | sub-slices at any offset (any alignment) | the same results, bit for bit |
//! | a forced backend the CPU lacks | [`Error::BackendUnavailable`]; nothing is written |
//!
//! A batch evaluates each sample on its own: a bad sample changes only its
//! own outputs. Nothing panics in release builds; [`Lane::load`] and
//! [`Lane::store`] on a slice shorter than the lanes load zeros past its end
//! and store the lanes that fit (as portable-simd's `load_or_default`),
//! never reading or writing out of bounds. Where the docs say **unspecified**
//! (the lane operations outside their domains, [`sampling::sin_cos_turns`]
//! beyond its range, random numbers outside `[0, 1)`, non-unit directions
//! in sampling and verification), the result is some value, never a panic
//! or undefined behaviour.

#![no_std]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(clippy::undocumented_unsafe_blocks)]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod batch;
mod blinn_phong;
pub mod brdf;
#[cfg(feature = "bytemuck")]
mod bytemuck_impls;
mod compiled;
mod error;
mod frame;
mod glossy;
mod kernel;
mod lambert;
mod lane;
mod light;
mod model;
#[cfg(feature = "rayon")]
#[cfg_attr(docsrs, doc(cfg(feature = "rayon")))]
pub mod parallel;
mod phong;
pub mod pow;
mod real;
pub mod sampling;
#[cfg(feature = "serde")]
mod serde_impls;
pub mod simd;
mod soa;
mod vector;
pub mod verify;
pub mod wide;

pub use crate::blinn_phong::BlinnPhong;
pub use crate::brdf::{
    BlinnPhongBrdf, BlinnPhongNormalization, Brdf, EnergyPolicy, LambertBrdf, ModifiedPhongBrdf,
};
pub use crate::error::Error;
pub use crate::frame::{angle_between, spherical_direction, Frame};
pub use crate::kernel::Cosines;
pub use crate::lambert::Lambert;
pub use crate::lane::{Lane, Pair, PairMask};
pub use crate::light::{ColoredLight, Light, SurfaceColor, Terms};
pub use crate::model::ShadingModel;
pub use crate::phong::Phong;
pub use crate::pow::PowTier;
pub use crate::real::Real;
pub use crate::soa::SoaVec3;
pub use crate::vector::{half_vector, reflect, reflect_incident, DVec3, Vec3, Vec3A, Vector3};

/// The README's examples, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
