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
//! `debug_assert!`, and NaN inputs give NaN.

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
