//! Importance sampling for path tracers: the Lambert, Phong and Blinn-Phong
//! lobes with their densities, and whole materials (diffuse + specular).
//!
//! # Conventions
//!
//! As everywhere in the crate, `N`, `V` and `L` are unit vectors pointing
//! **away** from the surface. For a given outgoing (view) direction `V` the
//! samplers choose an incident direction `L` (towards the light).
//! `R = 2(N·V)N − V` ([`crate::reflect`]`(v, n)`) is `V`'s mirror direction.
//!
//! - The random numbers `u = [u₁, u₂] ∈ [0, 1)²` are the caller's: there is
//!   no generator in the crate (it is `no_std`), so any sequence works,
//!   pseudo-random or low-discrepancy.
//! - Densities are per unit **solid angle** (1/sr) of `L`.
//! - Each lobe samples a polar angle around an axis from `u₁` and the
//!   azimuth `φ = 2π·u₂` in [`Frame::from_normal`](crate::Frame::from_normal)`(axis)`
//!   (`φ` from its `t` towards its `b`).
//! - A sampler returns **no sample** (`None`, or zeros in a batch) exactly
//!   where the density at the direction it built is not `> 0`: `L` on or
//!   below the surface (`N·L ≤ 0`), `V` on or below it (`N·V ≤ 0`, for
//!   everything that depends on `V`), or a density that underflowed. So a
//!   returned density is always `> 0` and a returned weight always finite;
//!   never NaN for valid inputs.
//!
//! # Bad input
//!
//! (The crate's policy is in the [crate docs](crate#bad-input).)
//!
//! - NaN in `n`, in `v` where the sampler uses it, or in `u`: **no
//!   sample** (`None`; zeros in a batch). A density of a NaN input is
//!   NaN; an inverse map of one is `None`.
//! - `u` outside `[0, 1)²` (`±∞`, huge, `1`): the direction is
//!   unspecified, but the guarantee above holds whatever the input: a
//!   returned density is `> 0` and a returned weight finite and `≥ 0`.
//!   `−0` counts as 0.
//! - A non-unit `n` or `v`: a precondition, checked by `debug_assert!` in
//!   the one-sample methods (`sample`, `pdf`), never in
//!   [`SampleBrdf::sample_batch`]; otherwise unspecified directions and
//!   densities, with the same guarantee. The inverse maps check nothing
//!   and return `None` or a point of `[0, 1)²` for any input.
//!
//! | sampler | axis | polar cosine from `u₁` | density `p(L)` where `N·L > 0` | `∫ p dω` |
//! |---|---|---|---|---|
//! | [`CosineLobe`] (Lambert) | `N` | `cos θ = √(1 − u₁)` | `(N·L)/π` | 1 |
//! | [`PhongLobe`] (Lafortune's modified Phong) | `R` | `cos α = (1 − u₁)^(1/(n+1))` | `(n+1)/(2π)·(R·L)^n`, 0 where `R·L ≤ 0` | `P(N·L > 0) ≤ 1`; 1 at normal incidence |
//! | [`BlinnPhongLobe`] | `N`, for `H` | `cos θ_H = (1 − u₁)^(1/(n+2))`, `L = 2(V·H)H − V` | `(n+2)/(2π)·(N·H)^(n+1) / (4 V·H)` | `P(N·L > 0) < 1`; `1 − 2^(−(n+2)/2)` at normal incidence |
//! | [`SampleBrdf`] (a whole BRDF) | lobe chosen by albedo | as its lobes | `(1 − p_s)·p_diffuse + p_s·p_specular` | as its lobes |
//!
//! `(1 − u₁)` instead of the textbook `u₁` gives the same distribution, but
//! maps `[0, 1)` to polar cosines in `(0, 1]`, so the lobe's own density
//! never vanishes at a sample.
//!
//! The Blinn-Phong half vector is sampled with `p_H(H) = D(H)·(N·H)`, `D`
//! the normalized NDF `(n+2)/(2π)·(N·H)^n` (as pbrt), so `∫ p_H dω_H = 1`,
//! and `p(L) = p_H/(4 V·H)` is the change of variables `H → L`. `H` on the
//! far side of `V` (`V·H ≤ 0`) reflects `V` below the surface: no sample.
//!
//! Every map is invertible where the math allows ([`LobeSampler::invert`],
//! [`SampleBrdf::invert`]): direction back to the unit square, for tests
//! and for multiple importance sampling.
//!
//! # Accuracy
//!
//! The polar cosine `c` of a lobe is computed with a correction step
//! (`c₀ = w^(1/(m+1))`, then `c = c₀·(1 + (w − c₀^(m+1))/((m+1)·c₀^(m+1)))`,
//! `w = 1 − u₁`), so that `1 − c`, which sets the angle from the axis, is
//! accurate to a few ULP **relative** even for narrow lobes (the plain
//! `sin α = √(1 − c²)` would lose about `log2(n)/2` bits: `6·10⁻⁶` rad in
//! `f32` at `n = 10⁴`). Measured in the tests (`tests/sampling.rs`), for the
//! same `u` and `n ≤ 10⁴`: `f32` directions are within `10⁻⁶` rad of the
//! `f64` ones (`3·10⁻⁶` for Blinn-Phong, whose reflection about `H` doubles
//! `H`'s error), and the error does not grow with `n`; `f64` directions are
//! unit to `10⁻¹⁵` (4ε). For `u₁` on the `2⁻⁵³` (`2⁻²⁴`) grid of the usual
//! generators `1 − u₁` is exact; other inputs are rounded there first.
//!
//! ```
//! use shading::sampling::{LobeSampler, PhongLobe};
//! use shading::{reflect, Vec3};
//!
//! let lobe = PhongLobe::new(50.0f32)?;
//! let (n, v) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
//! let s = lobe.sample(n, v, [0.3, 0.7]).expect("above the surface");
//! assert!(s.l.dot(n) > 0.0);
//! assert_eq!(s.pdf, lobe.pdf(n, v, s.l));   // the density agrees with the sampler
//! assert!(s.l.dot(reflect(v, n)) > 0.9);    // near the mirror direction
//! let u = lobe.invert(n, v, s.l).unwrap();  // and the map inverts
//! assert!((u[0] - 0.3).abs() < 1e-4 && (u[1] - 0.7).abs() < 1e-4);
//! # Ok::<(), shading::Error>(())
//! ```

use core::f64::consts::TAU;

use crate::batch::{BatchOptions, Directions};
use crate::brdf::{BlinnPhongBrdf, Brdf, LambertBrdf, ModifiedPhongBrdf};
use crate::error::{non_negative, Error};
use crate::kernel::{r_dot_v, Cosines};
use crate::lane::Lane;
use crate::pow::{AccuratePow, FastPow, LibmPow, PowFn, PowTier};
use crate::real::Real;
use crate::simd::{Backend, Job};
use crate::soa::SoaVec3;
use crate::vector::{debug_assert_unit, Vector3};

pub(crate) use self::detail::SampleJob;
use self::detail::{Mixture, Sealed, Shape};

// ===========================================================================
// sin and cos of 2πu, over lanes
// ===========================================================================

/// Taylor coefficients of `sin(2πf)/f` in powers of `f²`, `f64` set:
/// `(−1)^k (2π)^(2k+1)/(2k+1)!`, `k = 0..8` (40-digit values rounded).
#[allow(clippy::excessive_precision, clippy::approx_constant)]
const SIN_F64: [f64; 9] = [
    6.283_185_307_179_586_476_925_287,
    -41.341_702_240_399_760_233_968_42,
    81.605_249_276_075_054_203_397_68,
    -76.705_859_753_061_385_841_630_64,
    42.058_693_944_897_653_144_986_81,
    -15.094_642_576_822_990_391_826_62,
    3.819_952_584_848_282_127_733_792,
    -0.718_122_301_778_500_512_231_740_3,
    0.104_229_162_208_139_841_172_710_4,
];

/// Taylor coefficients of `cos(2πf)` in powers of `f²`, `f64` set:
/// `(−1)^k (2π)^(2k)/(2k)!`, `k = 0..8`.
#[allow(clippy::excessive_precision)]
const COS_F64: [f64; 9] = [
    1.0,
    -19.739_208_802_178_717_237_668_98,
    64.939_394_022_668_291_490_960_22,
    -85.456_817_206_693_727_736_019_51,
    60.244_641_371_876_660_362_721_11,
    -26.426_256_783_374_397_452_900_65,
    7.903_536_371_318_468_804_212_103,
    -1.714_390_711_088_672_065_421_586,
    0.282_005_968_455_791_215_070_270_2,
];

/// The `f32` sets: the same series, truncated where the remainder is below
/// `2⁻²⁸` on `|f| ≤ 1/8`.
const SIN_F32: [f64; 5] = [SIN_F64[0], SIN_F64[1], SIN_F64[2], SIN_F64[3], SIN_F64[4]];
const COS_F32: [f64; 6] = [
    COS_F64[0], COS_F64[1], COS_F64[2], COS_F64[3], COS_F64[4], COS_F64[5],
];

/// Every lane set to the `f64` constant `x`, rounded (folded at compile
/// time). A function, not a closure: closures do not inherit a backend's
/// target features.
#[inline(always)]
fn splat<L: Lane>(x: f64) -> L {
    L::splat(<L::Scalar as Real>::from_f64(x))
}

/// `c[0] + x·(c[1] + x·(…))` with fusable steps.
#[inline(always)]
fn horner<L: Lane, const N: usize>(x: L, c: &[f64; N]) -> L {
    let mut acc = splat::<L>(c[N - 1]);
    let mut i = N - 1;
    while i > 0 {
        i -= 1;
        acc = L::mul_add(acc, x, splat(c[i]));
    }
    acc
}

/// `true` for `f32` lanes (decided at compile time).
#[inline(always)]
fn is_f32<T: Real>() -> bool {
    T::EPSILON.to_f64() > 1e-10
}

/// `(sin 2πu, cos 2πu)` lane by lane: the sine and cosine of an angle given
/// in **turns** (`u = φ/2π`), as vectorizable polynomials written once over
/// any [`Lane`] (`f32`, `f64`, [`crate::wide`] types, SIMD registers).
///
/// Reduction: `q = round(4u)`, `f = u − q/4 ∈ [−1/8, 1/8]` (exact in
/// floating point), `sin(2πf) = f·P(f²)` and `cos(2πf) = Q(f²)` with the
/// Taylor polynomials of degree 9/10 (`f32`) or 17/16 (`f64`) (remainders
/// below `2⁻²⁸` and `2⁻⁵⁸` relative), then the quadrant `q mod 4` swaps and
/// negates. Working in turns keeps `f` exact, so there is no `2π` rounding
/// to carry, and values near the zeros of `sin` and `cos` keep their
/// **relative** accuracy.
///
/// Domain: finite `u` with `|u| < 2^20` (`f32`) or `2^49` (`f64`); beyond,
/// the result is unspecified (any value, `±∞` and NaN included for huge
/// `u`, where `4u` has no fraction left to round or overflows), never a
/// panic. NaN gives NaN.
///
/// Error: ≤ 2 ULP of the exact value (measured in `tests/sampling.rs`
/// against a double-double reference, over `u ∈ [0, 1)` and beyond: at most
/// 1.72 ULP for `f32`, 1.57 ULP for `f64`), and `|sin² + cos² − 1| ≤ 2ε`.
/// (The FMA backends fuse the Horner steps; their results are not
/// measured separately.)
///
/// ```
/// use shading::sampling::sin_cos_turns;
/// use shading::wide::F32x4;
///
/// let (s, c) = sin_cos_turns(0.125f32); // φ = π/4
/// assert!((s - core::f32::consts::FRAC_1_SQRT_2).abs() < 1e-7);
/// assert!((c - core::f32::consts::FRAC_1_SQRT_2).abs() < 1e-7);
/// let (s, c) = sin_cos_turns(F32x4::from([0.0, 0.25, 0.5, 0.75]));
/// assert_eq!(s.to_array(), [0.0, 1.0, 0.0, -1.0]);
/// assert_eq!(c.to_array(), [1.0, 0.0, -1.0, 0.0]);
/// ```
#[inline(always)]
#[must_use]
pub fn sin_cos_turns<L: Lane>(u: L) -> (L, L) {
    let s = splat::<L>;
    let q = (u * s(4.0)).round_int();
    // u − q/4 and q − 4·round(q/4): both products are exact and the
    // differences representable (Sterbenz), so fused or not they are exact.
    let f = L::mul_add(q, s(-0.25), u);
    let r = L::mul_add((q * s(0.25)).round_int(), s(-4.0), q);
    let f2 = f * f;
    let (sin_f, cos_f) = if is_f32::<L::Scalar>() {
        (f * horner(f2, &SIN_F32), horner(f2, &COS_F32))
    } else {
        (f * horner(f2, &SIN_F64), horner(f2, &COS_F64))
    };
    let (neg_sin, neg_cos) = (s(-1.0) * sin_f, s(-1.0) * cos_f);
    // r = q mod 4 ∈ {−2, …, 2}: 0 → (S, C), 1 → (C, −S), ±2 → (−S, −C), −1 → (−C, S).
    let sin = L::select(r.lt(s(1.5)), cos_f, neg_sin);
    let sin = L::select(r.lt(s(0.5)), sin_f, sin);
    let sin = L::select(r.lt(s(-0.5)), neg_cos, sin);
    let sin = L::select(r.lt(s(-1.5)), neg_sin, sin);
    let cos = L::select(r.lt(s(1.5)), neg_sin, neg_cos);
    let cos = L::select(r.lt(s(0.5)), cos_f, cos);
    let cos = L::select(r.lt(s(-0.5)), sin_f, cos);
    let cos = L::select(r.lt(s(-1.5)), neg_cos, cos);
    (sin, cos)
}

// ===========================================================================
// Exponent ↔ roughness
// ===========================================================================

/// The Phong / Blinn-Phong exponent of a roughness: `n = 2/a² − 2`
/// (Walter et al. 2007; Mitsuba, Unreal), the inverse of
/// [`exponent_to_roughness`].
///
/// Computed in `f64` as `2(1 − a)(1 + a)/a²` (no cancellation near `a = 1`)
/// and rounded once: within 1 ULP plus the rounding of the `f64` steps.
/// The conversion itself is ill-conditioned near `a = 1` (`n → 0`): a
/// relative change `δ` of `a` changes `n` by about `2(n+2)·δ` absolutely.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `roughness` if `a` is NaN or outside
/// `(0, 1]`, or so small that `n` is not finite in `T`.
///
/// ```
/// use shading::sampling::{exponent_to_roughness, roughness_to_exponent};
/// assert_eq!(roughness_to_exponent(1.0f32)?, 0.0);
/// assert!((roughness_to_exponent(0.1f64)? - 198.0).abs() < 1e-12);
/// let a = exponent_to_roughness(1000.0f64)?;
/// assert!((roughness_to_exponent(a)? - 1000.0).abs() < 1e-9);
/// assert!(roughness_to_exponent(1.5f32).is_err());
/// # Ok::<(), shading::Error>(())
/// ```
pub fn roughness_to_exponent<T: Real>(roughness: T) -> Result<T, Error> {
    let a = roughness.to_f64();
    let invalid = Error::InvalidParameter {
        name: "roughness",
        value: a,
        requirement: "must be in (0, 1] with a finite exponent 2/a² − 2",
    };
    if !(a > 0.0 && a <= 1.0) {
        return Err(invalid);
    }
    let n = T::from_f64(2.0 * (1.0 - a) * (1.0 + a) / (a * a));
    if n.is_finite() {
        Ok(n)
    } else {
        Err(invalid)
    }
}

/// The roughness of a Phong / Blinn-Phong exponent: `a = √(2/(n + 2))`, in
/// `(0, 1]`, the inverse of [`roughness_to_exponent`].
///
/// Computed in `f64` and rounded once: within 1 ULP.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `exponent` if `n` is NaN, infinite
/// or negative.
///
/// ```
/// use shading::sampling::exponent_to_roughness;
/// assert_eq!(exponent_to_roughness(0.0f32)?, 1.0);
/// assert!((exponent_to_roughness(198.0f64)? - 0.1).abs() < 1e-15);
/// assert!(exponent_to_roughness(-1.0f32).is_err());
/// # Ok::<(), shading::Error>(())
/// ```
pub fn exponent_to_roughness<T: Real>(exponent: T) -> Result<T, Error> {
    let n = non_negative("exponent", exponent)?.to_f64();
    Ok(T::from_f64(<f64 as Real>::sqrt_real(2.0 / (n + 2.0))))
}

// ===========================================================================
// The lobe mixture: the parameters every kernel below runs on
// ===========================================================================

mod detail {
    use super::SampleOutput;
    use crate::batch::Directions;
    use crate::brdf::Brdf;
    use crate::pow::PowTier;
    use crate::real::Real;
    use crate::simd::Backend;

    /// The specular lobe's shape.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Shape {
        /// No specular lobe (or one of probability 0).
        Diffuse,
        /// `cos^n` around `R`.
        Phong,
        /// `H` from `cos^(n+1)` around `N`, `L` its reflection of `V`.
        BlinnPhong,
    }

    /// A diffuse lobe and a specular one chosen with probability `p_spec`,
    /// with every constant the kernels need.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Mixture<T> {
        pub shape: Shape,
        /// `p_s ∈ [0, 1]`; 0 for [`Shape::Diffuse`] and only then.
        pub p_spec: T,
        /// `1 − p_s`.
        pub p_diffuse: T,
        /// `1/p_s` (0 if `p_s = 0`).
        pub scale_spec: T,
        /// `1/(1 − p_s)` (0 if `p_s = 1`).
        pub scale_diffuse: T,
        /// `m` of the sampled `cos^m`: `n` (Phong) or `n + 1` (Blinn-Phong's `H`).
        pub m: T,
        /// `1/(m + 1)`.
        pub sample_exponent: T,
        /// `m + 1`.
        pub m_plus_1: T,
        /// `(m+1)/(2π)` (Phong) or `(m+1)/(4π)` (Blinn-Phong, with the
        /// Jacobian's `1/(4 V·H) = 1/(2|L+V|)` folded in).
        pub pdf_norm: T,
    }

    /// The BRDFs [`super::SampleBrdf`] is implemented for.
    pub trait Sealed<T: Real>: Brdf<T> {
        /// The BRDF's sampling mixture.
        fn mixture(&self) -> Mixture<T>;

        /// Runs a sampling batch on the BRDF's driver compiled in this
        /// crate (see `src/compiled.rs`).
        fn run_sample_job(job: SampleJob<'_, Self, T>, backend: Backend);
    }

    /// A sampling batch: what `sample_batch` runs (a public type of this
    /// private module, so that `crate::compiled::Compiled` may name it).
    pub struct SampleJob<'a, B, T: Real> {
        pub brdf: &'a B,
        pub mixture: Mixture<T>,
        pub normals: Directions<'a, T>,
        pub view: Directions<'a, T>,
        pub u1: &'a [T],
        pub u2: &'a [T],
        pub out: SampleOutput<'a, T>,
        pub tier: PowTier,
    }
}

impl<T: Real> Mixture<T> {
    /// The mixture with specular probability `p_spec` and exponent `n`.
    fn new(shape: Shape, p_spec: f64, exponent: f64) -> Self {
        let positive = p_spec > 0.0; // false for NaN
        let p = if shape == Shape::Diffuse || !positive {
            0.0
        } else {
            p_spec.min(1.0)
        };
        let p_t = T::from_f64(p);
        let p = p_t.to_f64();
        let shape = if p > 0.0 { shape } else { Shape::Diffuse };
        let m = match shape {
            Shape::BlinnPhong => exponent + 1.0,
            _ => exponent,
        };
        let pdf_norm = match shape {
            Shape::BlinnPhong => (m + 1.0) / (2.0 * TAU),
            _ => (m + 1.0) / TAU,
        };
        Self {
            shape,
            p_spec: p_t,
            p_diffuse: T::from_f64(1.0 - p),
            scale_spec: T::from_f64(if p > 0.0 { 1.0 / p } else { 0.0 }),
            scale_diffuse: T::from_f64(if p < 1.0 { 1.0 / (1.0 - p) } else { 0.0 }),
            m: T::from_f64(m),
            sample_exponent: T::from_f64(1.0 / (m + 1.0)),
            m_plus_1: T::from_f64(m + 1.0),
            pdf_norm: T::from_f64(pdf_norm),
        }
    }

    fn diffuse() -> Self {
        Self::new(Shape::Diffuse, 0.0, 0.0)
    }
}

/// The largest value below 1: `1 − ε/2`.
#[inline(always)]
fn below_one<T: Real>() -> T {
    T::ONE - T::EPSILON * T::HALF
}

// ===========================================================================
// The kernels, written once over lanes
// ===========================================================================

/// Glam's `any_orthonormal_pair` (Duff et al. 2017) per lane, operation for
/// operation, so that the scalar lanes give [`crate::Frame::from_normal`]'s
/// basis bit for bit (`sign` is `−1` for `z = −0` too, as `signum`).
#[inline(always)]
fn basis<L: Lane>(n: SoaVec3<L>) -> (SoaVec3<L>, SoaVec3<L>) {
    let zero = L::splat(<L::Scalar as Real>::ZERO);
    let one = L::splat(<L::Scalar as Real>::ONE);
    let minus_one = zero - one;
    let negative = n.z.lt(zero) | (one / n.z).lt(zero);
    let sign = L::select(negative, minus_one, one);
    let a = minus_one / (sign + n.z);
    let b = n.x * n.y * a;
    (
        SoaVec3::new(one + sign * n.x * n.x * a, sign * b, minus_one * sign * n.x),
        SoaVec3::new(b, sign + n.y * n.y * a, minus_one * n.y),
    )
}

/// `x·t + y·b + z·axis` in [`basis`]`(axis)`, as `Frame::to_world`.
#[inline(always)]
fn to_world<L: Lane>(axis: SoaVec3<L>, x: L, y: L, z: L) -> SoaVec3<L> {
    let (t, b) = basis(axis);
    t.scale(x) + b.scale(y) + axis.scale(z)
}

/// `(c, √(1 − c²))` for `c = w^(1/(m+1))`, `w ∈ (0, 1]`, with `1 − c`
/// accurate to a few ULP relative (see the module docs): one correction
/// step from `c₀^(m+1)` against `w`, whose difference is exact.
#[inline(always)]
fn lobe_cos_sin<L: Lane, P: PowFn<L::Scalar>>(
    w: L,
    sample_exponent: L::Scalar,
    m_plus_1: L::Scalar,
    pow: P,
) -> (L, L) {
    let one = L::splat(<L::Scalar as Real>::ONE);
    let two = L::splat(<L::Scalar as Real>::TWO);
    let c0 = pow.pow(w, sample_exponent);
    let p = pow.pow(c0, m_plus_1);
    // (1 + ε)^(m+1) = w/p to first order: c = c₀(1 + ε).
    let eps = (w - p) / p * L::splat(sample_exponent);
    let c0_eps = c0 * eps;
    let one_minus_c = (one - c0) - c0_eps;
    let sin2 = one_minus_c * (two - one_minus_c);
    (c0 + c0_eps, sin2.max0().sqrt())
}

/// The sampled direction `L` of every lane, and which lanes chose the
/// specular lobe. Validity is decided by the density at `L` ([`pdf_lanes`]).
#[inline(always)]
fn sample_lanes<L: Lane, P: PowFn<L::Scalar>>(
    mx: &Mixture<L::Scalar>,
    n: SoaVec3<L>,
    v: SoaVec3<L>,
    u1: L,
    u2: L,
    pow: P,
) -> (SoaVec3<L>, L::Mask) {
    let zero = L::splat(<L::Scalar as Real>::ZERO);
    let one = L::splat(<L::Scalar as Real>::ONE);
    let (sin_phi, cos_phi) = sin_cos_turns(u2);
    if mx.shape == Shape::Diffuse {
        let (c, s) = ((one - u1).sqrt(), u1.sqrt());
        return (to_world(n, s * cos_phi, s * sin_phi, c), zero.lt(zero));
    }
    let (specular, u) = if mx.p_spec == <L::Scalar as Real>::ONE {
        (zero.le(zero), u1)
    } else {
        let p = L::splat(mx.p_spec);
        let specular = u1.lt(p);
        let u = L::select(
            specular,
            u1 * L::splat(mx.scale_spec),
            (u1 - p) * L::splat(mx.scale_diffuse),
        );
        let top = L::splat(below_one());
        (specular, L::select(top.lt(u), top, u))
    };
    let w = one - u;
    let (c, s) = lobe_cos_sin(w, mx.sample_exponent, mx.m_plus_1, pow);
    let (c, s) = if mx.p_spec == <L::Scalar as Real>::ONE {
        (c, s)
    } else {
        (
            L::select(specular, c, w.sqrt()),
            L::select(specular, s, u.sqrt()),
        )
    };
    let (x, y) = (s * cos_phi, s * sin_phi);
    let l = match mx.shape {
        Shape::Phong => to_world(SoaVec3::select(specular, v.reflect(n), n), x, y, c),
        _ => {
            let d = to_world(n, x, y, c);
            SoaVec3::select(specular, v.reflect(d), d)
        }
    };
    (l, specular)
}

/// The mixture density at the directions of `c` (1/sr): 0 where
/// `N·L ≤ 0`, and where `N·V ≤ 0` if `view_check`.
#[inline(always)]
fn pdf_lanes<L: Lane, P: PowFn<L::Scalar>>(
    mx: &Mixture<L::Scalar>,
    c: Cosines<L>,
    pow: P,
    view_check: bool,
) -> L {
    let zero = L::splat(<L::Scalar as Real>::ZERO);
    let diffuse = c.n_dot_l * L::splat(<L::Scalar as Real>::FRAC_1_PI);
    let lobe = match mx.shape {
        Shape::Diffuse => zero,
        Shape::Phong => {
            let x = r_dot_v(c);
            let p = L::splat(mx.pdf_norm) * pow.pow(x.max0(), mx.m);
            L::select(x.le(zero), zero, p)
        }
        Shape::BlinnPhong => {
            let len = c.half_sum_len2.sqrt();
            let n_dot_h = c.n_dot_half_sum / len;
            let p = L::splat(mx.pdf_norm) * pow.pow(n_dot_h.max0(), mx.m) / len;
            L::select(n_dot_h.le(zero), zero, p)
        }
    };
    let pdf = if mx.shape == Shape::Diffuse {
        diffuse
    } else if mx.p_spec == <L::Scalar as Real>::ONE {
        lobe
    } else {
        L::mul_add(L::splat(mx.p_diffuse), diffuse, L::splat(mx.p_spec) * lobe)
    };
    let below = if view_check {
        c.n_dot_l.le(zero) | c.n_dot_v.le(zero)
    } else {
        c.n_dot_l.le(zero)
    };
    L::select(below, zero, pdf)
}

/// A material sample per lane; lanes without a sample hold zeros and are
/// set in `invalid`.
struct MaterialLanes<L: Lane> {
    l: SoaVec3<L>,
    value: L,
    pdf: L,
    weight: L,
    specular: L::Mask,
    invalid: L::Mask,
}

/// Samples the BRDF: direction, value, mixture density and `f·cos/pdf`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn material_lanes<L, B, PS, PV, PP>(
    brdf: &B,
    mx: &Mixture<L::Scalar>,
    n: SoaVec3<L>,
    v: SoaVec3<L>,
    u1: L,
    u2: L,
    (sample_pow, value_pow, pdf_pow): (PS, PV, PP),
) -> MaterialLanes<L>
where
    L: Lane,
    B: Brdf<L::Scalar>,
    PS: PowFn<L::Scalar>,
    PV: PowFn<L::Scalar>,
    PP: PowFn<L::Scalar>,
{
    let zero = L::splat(<L::Scalar as Real>::ZERO);
    let (l, specular) = sample_lanes(mx, n, v, u1, u2, sample_pow);
    let c = n.cosines(l, v);
    let pdf = pdf_lanes(mx, c, pdf_pow, true);
    let value = brdf.eval_lanes(c, value_pow);
    let weight = value * c.n_dot_l / pdf;
    // NaN and ±∞ weights fail `< ∞`; they become −1, caught below.
    let checked = L::select(
        weight.lt(L::splat(<L::Scalar as Real>::INFINITY)),
        weight,
        zero - L::splat(<L::Scalar as Real>::ONE),
    );
    let invalid = pdf.le(zero) | checked.lt(zero);
    MaterialLanes {
        l: SoaVec3::select(invalid, SoaVec3::new(zero, zero, zero), l),
        value: L::select(invalid, zero, value),
        pdf: L::select(invalid, zero, pdf),
        weight: L::select(invalid, zero, weight),
        specular,
        invalid,
    }
}

// ===========================================================================
// Scalar helpers: the kernels on one lane, and the inverse maps
// ===========================================================================

#[inline(always)]
fn soa<V: Vector3>(v: V) -> SoaVec3<V::Scalar> {
    SoaVec3::splat(v)
}

#[inline(always)]
fn vec3<V: Vector3>(v: SoaVec3<V::Scalar>) -> V {
    V::new(v.x, v.y, v.z)
}

/// `atan2(y, x)/2π` in `[0, 1)` (computed in `f64`, rounded once; `1`
/// after rounding wraps to `0`).
fn turns<T: Real>(y: T, x: T) -> T {
    let mut t = libm::atan2(y.to_f64(), x.to_f64()) / TAU;
    if t < 0.0 {
        t += 1.0;
    }
    let t = T::from_f64(t) + T::ZERO;
    if t < T::ONE {
        t
    } else {
        T::ZERO
    }
}

/// `t` clamped to `[lo, hi]` (NaN gives `lo`).
fn clamp<T: Real>(t: T, lo: T, hi: T) -> T {
    if t > hi {
        hi
    } else if t >= lo {
        t
    } else {
        lo
    }
}

/// The cosine lobe's `u` for `l` (`None` unless `N·L > 0`).
fn invert_cosine<T: Real>(n: SoaVec3<T>, l: SoaVec3<T>) -> Option<[T; 2]> {
    let (t, b) = basis(n);
    let (x, y, z) = (l.dot(t), l.dot(b), l.dot(n));
    let above = z > T::ZERO;
    if !above {
        return None;
    }
    let r2 = x * x + y * y;
    let u1 = clamp(r2 / (r2 + z * z), T::ZERO, below_one());
    Some([u1, turns(y, x)])
}

/// The specular lobe's `u` for `l` (`None` outside the lobe's hemisphere).
///
/// `u₁ = 1 − c^(m+1)` is computed in `f64` as `−expm1((m+1)·log1p(−(1 − c)))`
/// with `1 − c = sin²α/(1 + c)` from the local coordinates, so it keeps its
/// relative accuracy near the pole (`u₁ → 0`).
fn invert_specular<T: Real>(
    mx: &Mixture<T>,
    n: SoaVec3<T>,
    v: SoaVec3<T>,
    l: SoaVec3<T>,
) -> Option<[T; 2]> {
    let (axis, d) = match mx.shape {
        Shape::Diffuse => return None,
        Shape::Phong => (v.reflect(n), l),
        Shape::BlinnPhong => (n, l + v),
    };
    let (t, b) = basis(axis);
    let (x, y, z) = (d.dot(t), d.dot(b), d.dot(axis));
    let above = z > T::ZERO;
    if !above {
        return None;
    }
    let (xf, yf, zf) = (x.to_f64(), y.to_f64(), z.to_f64());
    let r2 = xf * xf + yf * yf;
    let len2 = r2 + zf * zf;
    let c = zf / len2.sqrt();
    let one_minus_c = r2 / len2 / (1.0 + c);
    let u1 = -libm::expm1(mx.m_plus_1.to_f64() * libm::log1p(-one_minus_c));
    Some([clamp(T::from_f64(u1), T::ZERO, below_one()), turns(y, x)])
}

/// A lobe's scalar sample: the kernel on one lane.
fn lobe_sample<V: Vector3>(
    mx: &Mixture<V::Scalar>,
    n: V,
    v: V,
    u: [V::Scalar; 2],
    view_check: bool,
) -> Option<LobeSample<V>> {
    debug_assert_unit(n, "n");
    if view_check {
        debug_assert_unit(v, "v");
    }
    let (n, v) = (soa(n), soa(v));
    let (l, _) = sample_lanes(mx, n, v, u[0], u[1], LibmPow);
    let pdf = pdf_lanes(mx, n.cosines(l, v), LibmPow, view_check);
    if pdf > <V::Scalar as Real>::ZERO {
        Some(LobeSample { l: vec3(l), pdf })
    } else {
        None
    }
}

/// A lobe's scalar density.
fn lobe_pdf<V: Vector3>(mx: &Mixture<V::Scalar>, n: V, v: V, l: V, view_check: bool) -> V::Scalar {
    debug_assert_unit(n, "n");
    debug_assert_unit(l, "l");
    if view_check {
        debug_assert_unit(v, "v");
    }
    pdf_lanes(mx, soa(n).cosines(soa(l), soa(v)), LibmPow, view_check)
}

// ===========================================================================
// The lobes
// ===========================================================================

/// A sampled direction and its density.
///
/// ```
/// use shading::sampling::{CosineLobe, LobeSampler};
/// use shading::Vec3;
/// let s = CosineLobe.sample(Vec3::Z, Vec3::Z, [0.36f32, 0.0]).unwrap();
/// assert!((s.l - Vec3::new(0.6, 0.0, 0.8)).length() < 1e-6);
/// assert!((s.pdf - 0.8 / core::f32::consts::PI).abs() < 1e-7);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LobeSample<V: Vector3 = crate::Vec3> {
    /// The direction `L` (unit, `N·L > 0`).
    pub l: V,
    /// Its density in 1/sr, `> 0`: the lobe's `pdf(n, v, l)` bit for bit.
    pub pdf: V::Scalar,
}

/// A lobe that samples directions `L` from `u ∈ [0, 1)²`, with the density
/// of what it samples and the inverse map. See the [module docs](self).
///
/// Generic over the glam vector type `V` ([`Vec3`](crate::Vec3),
/// [`Vec3A`](crate::Vec3A), [`DVec3`](crate::DVec3)), inferred from the
/// arguments; the lobes are computed in `V::Scalar`.
///
/// The contract, for unit `n`, `v` and `u ∈ [0, 1)²`:
///
/// - `sample(n, v, u)` is `Some(s)` iff `pdf(n, v, s.l) > 0`, and then
///   `s.pdf == pdf(n, v, s.l)` bit for bit;
/// - the distribution of the `Some` directions has density `pdf` (the
///   `None` ones are the missing mass `1 − ∫ pdf dω`);
/// - `invert(n, v, sample(n, v, u)?.l) ≈ u` to within the map's
///   conditioning, and `sample(n, v, invert(n, v, l)?) ≈ l`.
///
/// ```
/// use shading::sampling::{BlinnPhongLobe, CosineLobe, LobeSampler, PhongLobe};
/// use shading::Vec3;
/// fn mean_cos(lobe: &impl LobeSampler<Vec3>) -> f32 {
///     let (n, v) = (Vec3::Z, Vec3::Z);
///     let k = 64;
///     let mut sum = 0.0;
///     for i in 0..k {
///         let u = [(i as f32 + 0.5) / k as f32, 0.25];
///         sum += lobe.sample(n, v, u).map_or(0.0, |s| s.l.z);
///     }
///     sum / k as f32
/// }
/// assert!((mean_cos(&CosineLobe) - 2.0 / 3.0).abs() < 1e-3);
/// assert!(mean_cos(&PhongLobe::new(100.0)?) > 0.98);      // 101/102
/// assert!(mean_cos(&BlinnPhongLobe::new(100.0)?) > 0.95); // 2·102/104 − 1
/// # Ok::<(), shading::Error>(())
/// ```
pub trait LobeSampler<V: Vector3> {
    /// A direction `L` from `u = [u₁, u₂] ∈ [0, 1)²` for the view `v`, with
    /// its density, or `None` (no sample: `L` or `V` not above the surface).
    ///
    /// Preconditions: `n`, `v` unit (checked by `debug_assert!`; `v` only
    /// by the lobes that use it), `u` in `[0, 1)²` (outside, the direction
    /// is unspecified; never a panic). NaN in any of them: `None`. See the
    /// [module docs](self#bad-input). Error: see the
    /// [module docs](self#accuracy).
    ///
    /// ```
    /// use shading::sampling::{LobeSampler, PhongLobe};
    /// use shading::Vec3;
    /// let lobe = PhongLobe::new(1.0f32)?;
    /// let v = Vec3::new(0.6, 0.0, 0.8);
    /// assert!(lobe.sample(Vec3::Z, v, [0.0, 0.0]).is_some()); // L = R
    /// assert!(lobe.sample(Vec3::Z, -v, [0.0, 0.0]).is_none()); // V below
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[must_use]
    fn sample(&self, n: V, v: V, u: [V::Scalar; 2]) -> Option<LobeSample<V>>;

    /// The density (1/sr) with which [`sample`](Self::sample) returns `l`:
    /// 0 where it never does for unit inputs, NaN for a NaN input it uses.
    /// Preconditions: `n`, `l`, `v` unit (checked by `debug_assert!`; `v`
    /// only by the lobes whose density depends on it); otherwise the value
    /// is unspecified. Error: a few ULP plus `pow`'s (1 ULP), relative.
    ///
    /// ```
    /// use shading::sampling::{LobeSampler, PhongLobe};
    /// use shading::DVec3;
    /// let lobe = PhongLobe::new(3.0f64)?;
    /// let (n, l) = (DVec3::Z, DVec3::new(0.6, 0.0, 0.8));
    /// let expected = 4.0 / (2.0 * core::f64::consts::PI) * 0.8f64.powi(3); // R = N
    /// assert!((lobe.pdf(n, n, l) - expected).abs() < 1e-15);
    /// assert_eq!(lobe.pdf(n, n, -l), 0.0);
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[must_use]
    fn pdf(&self, n: V, v: V, l: V) -> V::Scalar;

    /// The `u ∈ [0, 1)²` that [`sample`](Self::sample) maps to `l`, or
    /// `None` where no `u` does (`l` outside the lobe's support). At the
    /// lobe's pole every `u₂` maps to the same `l`; `0` is returned.
    ///
    /// Checks nothing and never panics: for any input (NaN: `None`) the
    /// result is `None` or a point of `[0, 1)²`.
    ///
    /// Conditioning: `u₁ = 1 − c^(m+1)` moves by `(m+1)(1 − u₁)/c·δ` for a
    /// change `δ` of the polar cosine `c` (`m = 1`, `n`, `n + 1` for the
    /// three lobes), so narrow lobes round-trip `u₁` to about `(m+1)·ε`
    /// rather than `ε`; `u₂` to `ε/sin α`. Computed in `f64` (`atan2`,
    /// `expm1`, `log1p` of the `libm` crate).
    ///
    /// ```
    /// use shading::sampling::{BlinnPhongLobe, LobeSampler};
    /// use shading::DVec3;
    /// let lobe = BlinnPhongLobe::new(40.0f64)?;
    /// let (n, v) = (DVec3::Z, DVec3::new(0.0, 0.6, 0.8));
    /// let s = lobe.sample(n, v, [0.25, 0.125]).unwrap();
    /// let u = lobe.invert(n, v, s.l).unwrap();
    /// assert!((u[0] - 0.25).abs() < 1e-12 && (u[1] - 0.125).abs() < 1e-12);
    /// assert!(lobe.invert(n, v, -v).is_none());
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[must_use]
    fn invert(&self, n: V, v: V, l: V) -> Option<[V::Scalar; 2]>;
}

/// Cosine-weighted hemisphere sampling around `N`, the importance sampler
/// of Lambert's BRDF: `cos θ = √(1 − u₁)`, `sin θ = √u₁`, `φ = 2πu₂`,
/// density `p(L) = (N·L)/π`, `∫ p dω = 1`.
///
/// `V` is ignored (and not checked: a bad `V` changes nothing).
/// `u₁ ∈ [0, 1)` gives `cos θ ≥ 2^−12` (`f32`) or `2^−26.5` (`f64`), so a
/// sample is always returned for a unit `n`. The inverse is
/// `u₁ = sin²θ`, `u₂ = φ/2π`.
///
/// ```
/// use shading::sampling::{CosineLobe, LobeSampler};
/// use shading::DVec3;
/// let n = DVec3::new(0.0, 0.6, 0.8);
/// let s = CosineLobe.sample(n, n, [0.5, 0.1]).unwrap();
/// assert!((s.l.dot(n) - 0.5f64.sqrt()).abs() < 1e-15);
/// let u = CosineLobe.invert(n, n, s.l).unwrap();
/// assert!((u[0] - 0.5).abs() < 1e-15 && (u[1] - 0.1).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct CosineLobe;

impl<V: Vector3> LobeSampler<V> for CosineLobe {
    #[inline]
    fn sample(&self, n: V, v: V, u: [V::Scalar; 2]) -> Option<LobeSample<V>> {
        lobe_sample(&Mixture::diffuse(), n, v, u, false)
    }

    #[inline]
    fn pdf(&self, n: V, v: V, l: V) -> V::Scalar {
        lobe_pdf(&Mixture::diffuse(), n, v, l, false)
    }

    #[inline]
    fn invert(&self, n: V, _v: V, l: V) -> Option<[V::Scalar; 2]> {
        invert_cosine(soa(n), soa(l))
    }
}

/// Lafortune's sampling of the modified Phong lobe around the mirror
/// direction `R = 2(N·V)N − V`: `cos α = (1 − u₁)^(1/(n+1))`, `φ = 2πu₂`
/// around `R`, density `p(L) = (n+1)/(2π)·(R·L)^n` for `R·L > 0`.
///
/// The lobe integrates to 1 over the hemisphere around `R`; the part below
/// the surface is **no sample**, so `p` is 0 where `N·L ≤ 0` and
/// `∫ p dω = P(N·L > 0)`, 1 at normal incidence and less elsewhere. Also
/// no sample where `N·V ≤ 0`. `n = 0` is the uniform hemisphere around `R`.
/// Error: see the [module docs](self#accuracy).
///
/// ```
/// use shading::sampling::{LobeSampler, PhongLobe};
/// use shading::{reflect, DVec3};
/// let lobe = PhongLobe::new(10.0f64)?;
/// let (n, v) = (DVec3::Z, DVec3::new(0.0, 0.6, 0.8));
/// let r = reflect(v, n);
/// // u₁ = 1 − 0.5^11 gives cos α = 0.5.
/// let s = lobe.sample(n, v, [1.0 - 0.5f64.powi(11), 0.0]).unwrap();
/// assert!((s.l.dot(r) - 0.5).abs() < 1e-12);
/// assert!((s.pdf - 11.0 / (2.0 * core::f64::consts::PI) * 0.5f64.powi(10)).abs() < 1e-15);
/// // A grazing view loses the part of the lobe below the surface: of four
/// // directions 49° from R (cos α = 0.01^(1/11)), at least one is below.
/// let grazing = DVec3::new(0.0, 80f64.to_radians().sin(), 80f64.to_radians().cos());
/// assert!([0.0, 0.25, 0.5, 0.75].iter().any(|&u2| lobe.sample(n, grazing, [0.99, u2]).is_none()));
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhongLobe<T: Real = f32> {
    exponent: T,
}

impl<T: Real> PhongLobe<T> {
    /// The lobe `cos^n α` with `n = exponent`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `exponent` if NaN, infinite or negative.
    ///
    /// ```
    /// use shading::sampling::PhongLobe;
    /// assert_eq!(PhongLobe::new(32.0f32)?.exponent(), 32.0);
    /// assert!(PhongLobe::new(-1.0f32).is_err());
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[inline]
    pub fn new(exponent: T) -> Result<Self, Error> {
        Ok(Self {
            exponent: non_negative("exponent", exponent)?,
        })
    }

    /// The exponent `n`.
    ///
    /// ```
    /// # use shading::sampling::PhongLobe;
    /// assert_eq!(PhongLobe::new(5.0f64)?.exponent(), 5.0);
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[inline]
    #[must_use]
    pub fn exponent(&self) -> T {
        self.exponent
    }

    fn mixture(&self) -> Mixture<T> {
        Mixture::new(Shape::Phong, 1.0, self.exponent.to_f64())
    }
}

impl<T: Real, V: Vector3<Scalar = T>> LobeSampler<V> for PhongLobe<T> {
    #[inline]
    fn sample(&self, n: V, v: V, u: [T; 2]) -> Option<LobeSample<V>> {
        lobe_sample(&self.mixture(), n, v, u, true)
    }

    #[inline]
    fn pdf(&self, n: V, v: V, l: V) -> T {
        lobe_pdf(&self.mixture(), n, v, l, true)
    }

    #[inline]
    fn invert(&self, n: V, v: V, l: V) -> Option<[T; 2]> {
        invert_lobe(&self.mixture(), n, v, l)
    }
}

/// Blinn-Phong half-vector sampling: `H` around `N` with
/// `cos θ_H = (1 − u₁)^(1/(n+2))`, `φ_H = 2πu₂`, i.e. density
/// `p_H(H) = D(H)·(N·H) = (n+2)/(2π)·(N·H)^(n+1)` (`D` the normalized NDF);
/// `L = 2(V·H)H − V`, density `p(L) = p_H(H)/(4 V·H)`,
/// `H = normalize(L + V)`.
///
/// `∫ p_H dω_H = 1`; directions reflected below the surface (among them all
/// `V·H ≤ 0`) are **no sample**, so `∫ p dω = P(N·L > 0) < 1`; at normal
/// incidence exactly `1 − 2^(−(n+2)/2)` (`N·L > 0` iff `θ_H < 45°`). Also no
/// sample where `N·V ≤ 0`. Error: see the [module docs](self#accuracy);
/// the reflection about `H` at most doubles `H`'s angular error.
///
/// ```
/// use shading::sampling::{BlinnPhongLobe, LobeSampler};
/// use shading::{half_vector, DVec3};
/// let lobe = BlinnPhongLobe::new(20.0f64)?;
/// let (n, v) = (DVec3::Z, DVec3::new(0.6, 0.0, 0.8));
/// let s = lobe.sample(n, v, [0.4, 0.9]).unwrap();
/// let h = half_vector(s.l, v);
/// let p_h = 22.0 / (2.0 * core::f64::consts::PI) * h.dot(n).powi(21);
/// assert!((s.pdf - p_h / (4.0 * v.dot(h))).abs() < 1e-12 * s.pdf);
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlinnPhongLobe<T: Real = f32> {
    exponent: T,
}

impl<T: Real> BlinnPhongLobe<T> {
    /// The lobe of the NDF `(N·H)^n` with `n = exponent`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `exponent` if NaN, infinite or negative.
    ///
    /// ```
    /// use shading::sampling::BlinnPhongLobe;
    /// assert_eq!(BlinnPhongLobe::new(32.0f32)?.exponent(), 32.0);
    /// assert!(BlinnPhongLobe::new(f32::NAN).is_err());
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[inline]
    pub fn new(exponent: T) -> Result<Self, Error> {
        Ok(Self {
            exponent: non_negative("exponent", exponent)?,
        })
    }

    /// The exponent `n`.
    ///
    /// ```
    /// # use shading::sampling::BlinnPhongLobe;
    /// assert_eq!(BlinnPhongLobe::new(5.0f64)?.exponent(), 5.0);
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[inline]
    #[must_use]
    pub fn exponent(&self) -> T {
        self.exponent
    }

    fn mixture(&self) -> Mixture<T> {
        Mixture::new(Shape::BlinnPhong, 1.0, self.exponent.to_f64())
    }
}

impl<T: Real, V: Vector3<Scalar = T>> LobeSampler<V> for BlinnPhongLobe<T> {
    #[inline]
    fn sample(&self, n: V, v: V, u: [T; 2]) -> Option<LobeSample<V>> {
        lobe_sample(&self.mixture(), n, v, u, true)
    }

    #[inline]
    fn pdf(&self, n: V, v: V, l: V) -> T {
        lobe_pdf(&self.mixture(), n, v, l, true)
    }

    #[inline]
    fn invert(&self, n: V, v: V, l: V) -> Option<[T; 2]> {
        invert_lobe(&self.mixture(), n, v, l)
    }
}

/// The specular lobe's inverse, `None` unless `N·L > 0` and `N·V > 0`.
fn invert_lobe<V: Vector3>(mx: &Mixture<V::Scalar>, n: V, v: V, l: V) -> Option<[V::Scalar; 2]> {
    let zero = <V::Scalar as Real>::ZERO;
    let (n, v, l) = (soa(n), soa(v), soa(l));
    if !(n.dot(l) > zero && n.dot(v) > zero) {
        return None;
    }
    invert_specular(mx, n, v, l)
}

// ===========================================================================
// Whole BRDFs
// ===========================================================================

/// Which lobe of a BRDF a sample was drawn from.
///
/// ```
/// use shading::sampling::{Lobe, SampleBrdf};
/// use shading::{ModifiedPhongBrdf, Vec3};
/// let brdf: ModifiedPhongBrdf = ModifiedPhongBrdf::new(0.5, 0.5, 20.0)?;
/// let s = brdf.sample(Vec3::Z, Vec3::Z, [0.25, 0.5]).unwrap();
/// assert_eq!(s.lobe, Lobe::Specular); // u₁ < p_s = 0.5
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Lobe {
    /// The cosine-weighted diffuse lobe.
    Diffuse,
    /// The specular lobe (Phong or Blinn-Phong).
    Specular,
}

/// A BRDF sample: the direction, the BRDF's value, the mixture density and
/// the Monte Carlo weight `f·cos/pdf`.
///
/// ```
/// use shading::sampling::SampleBrdf;
/// use shading::{Brdf, LambertBrdf, Vec3};
/// let brdf: LambertBrdf = LambertBrdf::new(0.7)?;
/// let s = brdf.sample(Vec3::Z, Vec3::Z, [0.3, 0.6]).unwrap();
/// assert_eq!(s.value, brdf.eval(Vec3::Z, s.l, Vec3::Z));
/// assert!((s.weight - 0.7).abs() < 1e-6); // f·cos/pdf = k_d for Lambert
/// # Ok::<(), shading::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrdfSample<T: Real = f32> {
    /// The direction `L` (unit, `N·L > 0`).
    pub l: T::Vec3,
    /// `f(L, V)` in 1/sr, without the cosine; as [`Brdf::eval`] (bit for
    /// bit on the scalar path).
    pub value: T,
    /// The mixture density of `L` (1/sr, `> 0`): [`SampleBrdf::pdf`] bit
    /// for bit.
    pub pdf: T,
    /// `value·(N·L)/pdf`: finite and `≥ 0`.
    pub weight: T,
    /// The lobe `L` was drawn from.
    pub lobe: Lobe,
}

/// The output slices of [`SampleBrdf::sample_batch`], structure of arrays:
/// sample `i` is `L = (x[i], y[i], z[i])`, its mixture density `pdf[i]`
/// and weight `weight[i] = f·cos/pdf`. A sample without a direction ("no
/// sample") is all zeros. The batch's length is `x.len()`.
///
/// ```
/// use shading::sampling::SampleOutput;
/// let (mut x, mut y, mut z, mut pdf, mut weight) = ([0.0f32; 4], [0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
/// let out = SampleOutput { x: &mut x, y: &mut y, z: &mut z, pdf: &mut pdf, weight: &mut weight };
/// assert_eq!(out.x.len(), 4);
/// ```
#[derive(Debug)]
pub struct SampleOutput<'a, T> {
    /// The directions' `x` components.
    pub x: &'a mut [T],
    /// The directions' `y` components.
    pub y: &'a mut [T],
    /// The directions' `z` components.
    pub z: &'a mut [T],
    /// The mixture densities (1/sr).
    pub pdf: &'a mut [T],
    /// The weights `f·cos/pdf`.
    pub weight: &'a mut [T],
}

/// Importance sampling of a whole BRDF (diffuse + specular), implemented
/// for [`LambertBrdf`], [`ModifiedPhongBrdf`] and [`BlinnPhongBrdf`].
///
/// The specular lobe is chosen with probability `p_s = ρ_s/(ρ_d + ρ_s)`,
/// the albedos at normal incidence (`ρ_d = k_d`, `ρ_s = k_s`, or `g(n)·k_s`
/// for the popular Blinn-Phong normalization), by `u₁ < p_s`; `u₁` is then
/// rescaled to `[0, 1)` for the chosen lobe ([`CosineLobe`], [`PhongLobe`]
/// or [`BlinnPhongLobe`] with the BRDF's exponent). The density is the
/// mixture `p = (1 − p_s)·p_diffuse + p_s·p_specular` (one-sample MIS of
/// the two lobes), and the weight `f·(N·L)/p`.
///
/// Special cases: `p_s = 0` for Lambert, for `k_s = 0`, and for a Phong
/// exponent `n = 0` (its specular lobe `k_s/π` is then Lambertian, and the
/// cosine lobe covers it; the Phong lobe would miss the part of the
/// hemisphere outside the cone around `R`). `k_d = k_s = 0` samples the
/// cosine lobe with weight 0.
///
/// No sample (`None`, zeros in a batch) exactly where the density at the
/// sampled `L` is not `> 0` or the weight would not be finite: `L` or `V`
/// not above the surface, or an underflowed density. A weight is never
/// NaN. For energy-conserving parameters the weight's mean is the
/// directional albedo `ρ(V) ≤ 1` (tested against
/// [`crate::verify::directional_albedo`]).
///
/// Accuracy (scalar path): `value` is [`Brdf::eval`]; `pdf` is this
/// trait's [`pdf`](Self::pdf); `weight` is `value·(N·L)/pdf` with two
/// roundings. The batch uses the accurate-tier `pow` for sampling and the
/// requested tier for the value and density.
///
/// ```
/// use shading::sampling::SampleBrdf;
/// use shading::verify::directional_albedo;
/// use shading::{Brdf, DVec3, ModifiedPhongBrdf};
///
/// let brdf = ModifiedPhongBrdf::new(0.4f64, 0.5, 40.0)?;
/// let (n, v) = (DVec3::Z, DVec3::new(0.0, 0.6, 0.8));
/// // The weights' mean over a stratified grid estimates the albedo.
/// let (k, mut albedo) = (128, 0.0);
/// for i in 0..k {
///     for j in 0..k {
///         let u = [(i as f64 + 0.5) / k as f64, (j as f64 + 0.5) / k as f64];
///         if let Some(s) = brdf.sample(n, v, u) {
///             let f_cos = brdf.eval_times_cos(n, s.l, v);
///             assert!((s.weight - f_cos / s.pdf).abs() <= 1e-12 * s.weight);
///             albedo += s.weight;
///         }
///     }
/// }
/// albedo /= (k * k) as f64;
/// let quadrature = directional_albedo(&brdf, n, v, 1e-8).value;
/// assert!((albedo - quadrature).abs() < 2e-3);
/// # Ok::<(), shading::Error>(())
/// ```
pub trait SampleBrdf<T: Real>: Sealed<T> {
    /// The probability `p_s` of choosing the specular lobe.
    ///
    /// ```
    /// use shading::sampling::SampleBrdf;
    /// use shading::{LambertBrdf, ModifiedPhongBrdf};
    /// assert_eq!(ModifiedPhongBrdf::new(0.2f32, 0.6, 10.0)?.specular_probability(), 0.75);
    /// assert_eq!(ModifiedPhongBrdf::new(0.2f32, 0.6, 0.0)?.specular_probability(), 0.0);
    /// assert_eq!(LambertBrdf::new(0.5f32)?.specular_probability(), 0.0);
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[inline]
    #[must_use]
    fn specular_probability(&self) -> T {
        self.mixture().p_spec
    }

    /// A direction `L` for the view `v` from `u = [u₁, u₂] ∈ [0, 1)²`,
    /// with `f(L, V)`, the mixture density and `f·cos/pdf`; `None` for no
    /// sample (see the [trait docs](SampleBrdf)).
    ///
    /// Preconditions: `n`, `v` unit (checked by `debug_assert!`), `u` in
    /// `[0, 1)²` (outside, unspecified; never a panic). NaN in any of them:
    /// `None`; see the [module docs](self#bad-input). Error: see the
    /// [module docs](self#accuracy).
    ///
    /// ```
    /// use shading::sampling::SampleBrdf;
    /// use shading::{BlinnPhongBrdf, BlinnPhongNormalization, Vec3};
    /// let brdf = BlinnPhongBrdf::new(0.3f32, 0.7, 50.0, BlinnPhongNormalization::Exact)?;
    /// let s = brdf.sample(Vec3::Z, Vec3::new(0.6, 0.0, 0.8), [0.5, 0.5]).unwrap();
    /// assert!(s.pdf > 0.0 && s.weight.is_finite() && s.l.z > 0.0);
    /// assert!(brdf.sample(Vec3::Z, -Vec3::Z, [0.5, 0.5]).is_none()); // V below
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[must_use]
    fn sample(&self, n: T::Vec3, v: T::Vec3, u: [T; 2]) -> Option<BrdfSample<T>> {
        debug_assert_unit(n, "n");
        debug_assert_unit(v, "v");
        let mx = self.mixture();
        let r = material_lanes::<T, _, _, _, _>(
            self,
            &mx,
            soa(n),
            soa(v),
            u[0],
            u[1],
            (LibmPow, LibmPow, LibmPow),
        );
        if r.invalid {
            return None;
        }
        Some(BrdfSample {
            l: vec3::<T::Vec3>(r.l),
            value: r.value,
            pdf: r.pdf,
            weight: r.weight,
            lobe: if r.specular {
                Lobe::Specular
            } else {
                Lobe::Diffuse
            },
        })
    }

    /// The mixture density (1/sr) with which [`sample`](Self::sample)
    /// returns `l`: `(1 − p_s)·(N·L)/π + p_s·p_specular(L)`, 0 unless
    /// `N·L > 0` and `N·V > 0`. Preconditions: `n`, `v`, `l` unit (checked
    /// by `debug_assert!`; otherwise unspecified). NaN in `n` or `l` gives
    /// NaN, and in `v` wherever the density depends on `V` (Lambert's
    /// `(N·L)/π` does not, but for its support). Error: a few ULP plus
    /// `pow`'s (1 ULP), relative.
    ///
    /// ```
    /// use shading::sampling::SampleBrdf;
    /// use shading::{LambertBrdf, Vec3};
    /// let brdf: LambertBrdf = LambertBrdf::new(0.5)?;
    /// let l = Vec3::new(0.6, 0.0, 0.8);
    /// assert!((brdf.pdf(Vec3::Z, Vec3::Z, l) - 0.8 / core::f32::consts::PI).abs() < 1e-7);
    /// assert_eq!(brdf.pdf(Vec3::Z, Vec3::Z, -l), 0.0);
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[must_use]
    fn pdf(&self, n: T::Vec3, v: T::Vec3, l: T::Vec3) -> T {
        debug_assert_unit(n, "n");
        debug_assert_unit(v, "v");
        debug_assert_unit(l, "l");
        let c = soa(n).cosines(soa(l), soa(v));
        pdf_lanes(&self.mixture(), c, LibmPow, true)
    }

    /// The `u` with which [`sample`](Self::sample) draws `l` from `lobe`,
    /// or `None` if it cannot (the lobe has probability 0, or `l` is outside
    /// its support, or `N·L ≤ 0`, or `N·V ≤ 0`).
    ///
    /// `u₁` is the lobe's inverse mapped into the lobe's part of `[0, 1)`
    /// (`[0, p_s)` specular, `[p_s, 1)` diffuse); conditioning as
    /// [`LobeSampler::invert`], with the rescaling's few ULP on top. Bad
    /// input as [`LobeSampler::invert`]: nothing checked, `None` or a point
    /// of `[0, 1)²`.
    ///
    /// ```
    /// use shading::sampling::{Lobe, SampleBrdf};
    /// use shading::{DVec3, ModifiedPhongBrdf};
    /// let brdf = ModifiedPhongBrdf::new(0.5f64, 0.5, 8.0)?;
    /// let (n, v) = (DVec3::Z, DVec3::new(0.0, 0.6, 0.8));
    /// let s = brdf.sample(n, v, [0.7, 0.2]).unwrap();
    /// assert_eq!(s.lobe, Lobe::Diffuse);
    /// let u = brdf.invert(n, v, s.l, Lobe::Diffuse).unwrap();
    /// assert!((u[0] - 0.7).abs() < 1e-12 && (u[1] - 0.2).abs() < 1e-12);
    /// // The same direction can also be drawn from the specular lobe:
    /// let u = brdf.invert(n, v, s.l, Lobe::Specular).unwrap();
    /// assert!(u[0] < 0.5);
    /// assert!((brdf.sample(n, v, u).unwrap().l - s.l).length() < 1e-9);
    /// # Ok::<(), shading::Error>(())
    /// ```
    #[must_use]
    fn invert(&self, n: T::Vec3, v: T::Vec3, l: T::Vec3, lobe: Lobe) -> Option<[T; 2]> {
        let mx = self.mixture();
        let (n, v, l) = (soa(n), soa(v), soa(l));
        if !(n.dot(l) > T::ZERO && n.dot(v) > T::ZERO) {
            return None;
        }
        match lobe {
            Lobe::Diffuse => {
                if mx.p_spec >= T::ONE {
                    return None;
                }
                let [u, u2] = invert_cosine(n, l)?;
                let u1 = T::mul_add(u, mx.p_diffuse, mx.p_spec);
                Some([clamp(u1, mx.p_spec, below_one()), u2])
            }
            Lobe::Specular => {
                let [u, u2] = invert_specular(&mx, n, v, l)?;
                let top = mx.p_spec - mx.p_spec * T::EPSILON;
                Some([clamp(u * mx.p_spec, T::ZERO, top), u2])
            }
        }
    }

    /// [`sample`](Self::sample) for every `(u1[i], u2[i])`, with per-sample
    /// or uniform normals and view directions, into `out` (see
    /// [`SampleOutput`]), on the best SIMD backend (see [`crate::batch`]).
    ///
    /// The kernel is the scalar path's, written once over lanes: on
    /// [`Backend::Scalar`] and SSE2 the
    /// directions equal [`sample`](Self::sample)'s up to the `pow`
    /// implementation (the batch's accurate tier, ≤ 1 ULP, against the
    /// platform's `powf`); the FMA backends differ by fused roundings. The
    /// value and density use `options.tier` (the fast tier's `pow` error is
    /// then in the density and weight, not in the direction). Measured in
    /// the tests: Scalar and SSE2 agree with the scalar path exactly for
    /// `f32`, the FMA backends to 2 ε in direction and `3(n+2)·ε` relative
    /// in density and weight.
    ///
    /// Preconditions as [`sample`](Self::sample): per-sample normals and
    /// view directions unit (not checked in batches), `u` in `[0, 1)`. Each
    /// sample's outcome is the scalar one (see the
    /// [module docs](self#bad-input)), a bad sample changing only its own
    /// outputs; no sample is all zeros. An empty batch is `Ok`; the slices
    /// may start at any offset, with the same results bit for bit.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] naming `y`, `z`, `pdf`, `weight`, `u1`,
    /// `u2`, `normals` or `view` if its length differs from `out.x.len()`;
    /// [`Error::BackendUnavailable`] for a forced backend the CPU lacks.
    /// Nothing is written then.
    ///
    /// ```
    /// use shading::batch::{BatchOptions, Directions};
    /// use shading::sampling::{SampleBrdf, SampleOutput};
    /// use shading::{ModifiedPhongBrdf, Vec3};
    ///
    /// let brdf: ModifiedPhongBrdf = ModifiedPhongBrdf::new(0.3, 0.6, 30.0)?;
    /// let (n, v) = (Vec3::Z, Vec3::new(0.0, 0.6, 0.8));
    /// let u1 = [0.1, 0.5, 0.9, 0.3, 0.7];
    /// let u2 = [0.2, 0.4, 0.6, 0.8, 0.0];
    /// let (mut x, mut y, mut z, mut pdf, mut weight) = ([0.0; 5], [0.0; 5], [0.0; 5], [0.0; 5], [0.0; 5]);
    /// brdf.sample_batch(
    ///     &Directions::Uniform(n),
    ///     &Directions::Uniform(v),
    ///     &u1,
    ///     &u2,
    ///     SampleOutput { x: &mut x, y: &mut y, z: &mut z, pdf: &mut pdf, weight: &mut weight },
    ///     BatchOptions::default(),
    /// )?;
    /// for i in 0..5 {
    ///     let s = brdf.sample(n, v, [u1[i], u2[i]]).unwrap();
    ///     assert!((Vec3::new(x[i], y[i], z[i]) - s.l).length() < 1e-5);
    ///     assert!((weight[i] - s.weight).abs() < 1e-4 * s.weight);
    /// }
    /// # Ok::<(), shading::Error>(())
    /// ```
    fn sample_batch(
        &self,
        normals: &Directions<'_, T>,
        view: &Directions<'_, T>,
        u1: &[T],
        u2: &[T],
        out: SampleOutput<'_, T>,
        options: BatchOptions,
    ) -> Result<(), Error> {
        let backend = options.resolve_backend()?;
        let len = out.x.len();
        check_len("y", out.y.len(), len)?;
        check_len("z", out.z.len(), len)?;
        check_len("pdf", out.pdf.len(), len)?;
        check_len("weight", out.weight.len(), len)?;
        check_len("u1", u1.len(), len)?;
        check_len("u2", u2.len(), len)?;
        if let Some(n) = normals.per_sample_len() {
            check_len("normals", n, len)?;
        }
        if let Some(n) = view.per_sample_len() {
            check_len("view", n, len)?;
        }
        Self::run_sample_job(
            SampleJob {
                brdf: self,
                mixture: self.mixture(),
                normals: *normals,
                view: *view,
                u1,
                u2,
                out,
                tier: options.tier,
            },
            backend,
        );
        Ok(())
    }
}

impl<T: Real, B: Sealed<T>> SampleBrdf<T> for B {}

impl<T: Real> Sealed<T> for LambertBrdf<T> {
    #[inline]
    fn run_sample_job(job: SampleJob<'_, Self, T>, backend: Backend) {
        T::sample_lambert(job, backend);
    }

    #[inline]
    fn mixture(&self) -> Mixture<T> {
        Mixture::diffuse()
    }
}

impl<T: Real> Sealed<T> for ModifiedPhongBrdf<T> {
    #[inline]
    fn run_sample_job(job: SampleJob<'_, Self, T>, backend: Backend) {
        T::sample_modified_phong(job, backend);
    }

    #[inline]
    fn mixture(&self) -> Mixture<T> {
        let (k_d, k_s, n) = (
            self.k_d().to_f64(),
            self.k_s().to_f64(),
            self.exponent().to_f64(),
        );
        let p = if n > 0.0 && k_s > 0.0 {
            k_s / (k_d + k_s)
        } else {
            0.0
        };
        Mixture::new(Shape::Phong, p, n)
    }
}

impl<T: Real> Sealed<T> for BlinnPhongBrdf<T> {
    #[inline]
    fn run_sample_job(job: SampleJob<'_, Self, T>, backend: Backend) {
        T::sample_blinn_phong(job, backend);
    }

    #[inline]
    fn mixture(&self) -> Mixture<T> {
        let k_d = self.k_d().to_f64();
        let specular = (self.albedo_bound().to_f64() - k_d).max(0.0);
        let p = if specular > 0.0 {
            specular / (k_d + specular)
        } else {
            0.0
        };
        Mixture::new(Shape::BlinnPhong, p, self.exponent().to_f64())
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

// ===========================================================================
// The batch driver
// ===========================================================================

/// The most lanes the stack buffers hold (AVX-512 `f32` is 16; room for
/// paired lane types).
const MAX_LANES: usize = 64;

/// Runs a sampling job on `backend` (lengths already checked).
#[inline]
pub(crate) fn run_sample<B: Brdf<T>, T: Real>(job: SampleJob<'_, B, T>, backend: Backend) {
    T::run_on(backend, job);
}

impl<B: Brdf<T>, T: Real> Job<T> for SampleJob<'_, B, T> {
    type Output = ();

    #[inline(always)]
    fn run<L: Lane<Scalar = T>>(self) {
        match self.tier {
            PowTier::Accurate => sample_loop::<L, B, _, _>(self, AccuratePow, AccuratePow),
            PowTier::Fast => {
                let value_pow = FastPow::new(self.brdf.lobe_exponent());
                let pdf_pow = FastPow::new(self.mixture.m);
                sample_loop::<L, B, _, _>(self, value_pow, pdf_pow);
            }
        }
    }
}

/// The loop over chunks of `L::LANES` samples (the last one padded).
#[inline(always)]
fn sample_loop<L, B, PV, PP>(job: SampleJob<'_, B, L::Scalar>, value_pow: PV, pdf_pow: PP)
where
    L: Lane,
    B: Brdf<L::Scalar>,
    PV: PowFn<L::Scalar>,
    PP: PowFn<L::Scalar>,
{
    const { assert!(L::LANES <= MAX_LANES) };
    let SampleJob {
        brdf,
        mixture,
        normals,
        view,
        u1,
        u2,
        out,
        ..
    } = job;
    let SampleOutput {
        x,
        y,
        z,
        pdf,
        weight,
    } = out;
    let zero = <L::Scalar as Real>::ZERO;
    let len = x.len();
    let mut start = 0;
    while start < len {
        let count = (len - start).min(L::LANES);
        let n = load_directions::<L>(&normals, start, count);
        let v = load_directions::<L>(&view, start, count);
        let s1 = load_lanes::<L>(u1, start, count, zero);
        let s2 = load_lanes::<L>(u2, start, count, zero);
        let r = material_lanes(
            brdf,
            &mixture,
            n,
            v,
            s1,
            s2,
            (AccuratePow, value_pow, pdf_pow),
        );
        store_lanes(r.l.x, x, start, count);
        store_lanes(r.l.y, y, start, count);
        store_lanes(r.l.z, z, start, count);
        store_lanes(r.pdf, pdf, start, count);
        store_lanes(r.weight, weight, start, count);
        start += count;
    }
}

/// Lanes `start..start + count` of `s`, padded with `pad`.
#[inline(always)]
fn load_lanes<L: Lane>(s: &[L::Scalar], start: usize, count: usize, pad: L::Scalar) -> L {
    if count == L::LANES {
        L::load(&s[start..start + count])
    } else {
        let mut buf = [pad; MAX_LANES];
        buf[..count].copy_from_slice(&s[start..start + count]);
        L::load(&buf)
    }
}

/// Writes lanes `0..count` of `value` to `out[start..start + count]`.
#[inline(always)]
fn store_lanes<L: Lane>(value: L, out: &mut [L::Scalar], start: usize, count: usize) {
    if count == L::LANES {
        value.store(&mut out[start..start + count]);
    } else {
        let mut buf = [<L::Scalar as Real>::ZERO; MAX_LANES];
        value.store(&mut buf);
        out[start..start + count].copy_from_slice(&buf[..count]);
    }
}

/// Directions `start..start + count` as lanes, padded with `+z`.
#[inline(always)]
fn load_directions<L: Lane>(
    d: &Directions<'_, L::Scalar>,
    start: usize,
    count: usize,
) -> SoaVec3<L> {
    let zero = <L::Scalar as Real>::ZERO;
    let one = <L::Scalar as Real>::ONE;
    match *d {
        Directions::Uniform(v) => SoaVec3::splat(v),
        Directions::Soa(s) => {
            let (x, y, z) = s.components();
            SoaVec3::new(
                load_lanes(x, start, count, zero),
                load_lanes(y, start, count, zero),
                load_lanes(z, start, count, one),
            )
        }
        Directions::Aos(a) => gather(&a[start..start + count]),
        Directions::AosAligned(a) => gather(&a[start..start + count]),
    }
}

/// Transposes up to [`MAX_LANES`] glam vectors into lanes, padded with `+z`.
#[inline(always)]
fn gather<L: Lane, V: Vector3<Scalar = L::Scalar>>(vectors: &[V]) -> SoaVec3<L> {
    let zero = <L::Scalar as Real>::ZERO;
    let mut x = [zero; MAX_LANES];
    let mut y = [zero; MAX_LANES];
    let mut z = [<L::Scalar as Real>::ONE; MAX_LANES];
    for (i, v) in vectors.iter().enumerate() {
        [x[i], y[i], z[i]] = v.to_array();
    }
    SoaVec3::new(L::load(&x), L::load(&y), L::load(&z))
}
