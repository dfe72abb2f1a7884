//! Numerical verification of BRDFs, in `f64`: directional albedo by adaptive
//! cubature, reciprocity, and energy conservation over incidence angles.
//!
//! These functions take any [`Brdf<f64>`], so they check your own BRDFs as
//! well as the crate's. They need neither `alloc` nor `std`: all working
//! storage is a fixed-size array on the stack (about 64 KiB for
//! [`directional_albedo`]).
//!
//! Conventions as everywhere in the crate: `N`, `L`, `V` are unit vectors
//! pointing away from the surface, and the directional albedo is
//!
//! `ρ(V) = ∫_H f(L, V)·(N·L) dω_L`
//!
//! over the hemisphere `H` around `N`. A BRDF conserves energy when
//! `ρ(V) ≤ 1` for every `V`.
//!
//! ```
//! use shading::verify::{directional_albedo, energy, reciprocity};
//! use shading::{DVec3, ModifiedPhongBrdf};
//!
//! let brdf = ModifiedPhongBrdf::new(0.0f64, 0.7, 100.0)?;
//! // At normal incidence the modified Phong lobe reflects exactly k_s.
//! let a = directional_albedo(&brdf, DVec3::Z, DVec3::Z, 1e-8);
//! assert!(a.converged && (a.value - 0.7).abs() <= a.error + 1e-12);
//! // It is reciprocal, and conserves energy at every angle.
//! assert_eq!(reciprocity(&brdf, DVec3::Z, 256).max_relative_difference, 0.0);
//! assert!(energy(&brdf, DVec3::Z, 10, 1e-6).conserves);
//! # Ok::<(), shading::Error>(())
//! ```

use core::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::brdf::Brdf;
use crate::frame::Frame;
use crate::real::Real;
use crate::vector::DVec3;

// ---------------------------------------------------------------------------
// The Gauss–Kronrod G7/K15 pair
// ---------------------------------------------------------------------------

// The nodes and weights of the 7-point Gauss rule and its 15-point Kronrod
// extension on [-1, 1], copied digit for digit from QUADPACK's `qk15.f`
// (Piessens, de Doncker-Kapenga, Überhuber, Kahaner, 1983; netlib
// quadpack/qk15.f; GSL's `qk15.c` has the same digits). The compiler rounds
// each to the nearest f64. The Kronrod-only nodes were re-derived as the
// zeros of the Stieltjes polynomial E₈ at 50 digits (mpmath), matching all
// 33 digits given; a few copies in circulation misprint the fifth node as
// `…144845693013`, which rounds to the same f64 anyway. The unit tests below
// check that the rules integrate monomials exactly to their degree (K15:
// 22, G7: 13) and no further.

/// The Kronrod nodes `x_k ∈ [0, 1)`, largest first; the Gauss nodes are
/// `XGK[1]`, `XGK[3]`, `XGK[5]` and `XGK[7] = 0`.
#[allow(clippy::excessive_precision)]
const XGK: [f64; 8] = [
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144838258730,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.000000000000000000000000000000000,
];

/// The K15 weights of the nodes `±XGK[k]`.
#[allow(clippy::excessive_precision)]
const WGK: [f64; 8] = [
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
];

/// The G7 weights of the nodes `±XGK[1]`, `±XGK[3]`, `±XGK[5]`, `0`.
#[allow(clippy::excessive_precision)]
const WG: [f64; 4] = [
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
];

/// The 15 nodes on `[-1, 1]` in increasing order, with their K15 weights and
/// G7 weights (0 at the nodes that are not Gauss nodes).
const RULE: ([f64; 15], [f64; 15], [f64; 15]) = expand_rule();

const fn expand_rule() -> ([f64; 15], [f64; 15], [f64; 15]) {
    let mut x = [0.0; 15];
    let mut wk = [0.0; 15];
    let mut wg = [0.0; 15];
    let mut k = 0;
    while k < 8 {
        // Node -XGK[k] at index k, +XGK[k] at index 14 - k (both 7 for
        // the center, XGK[7] = 0).
        x[k] = -XGK[k];
        x[14 - k] = XGK[k];
        wk[k] = WGK[k];
        wk[14 - k] = WGK[k];
        if k % 2 == 1 {
            wg[k] = WG[k / 2];
            wg[14 - k] = WG[k / 2];
        }
        k += 1;
    }
    (x, wk, wg)
}

const NODES: [f64; 15] = RULE.0;
const W_KRONROD: [f64; 15] = RULE.1;
const W_GAUSS: [f64; 15] = RULE.2;

// ---------------------------------------------------------------------------
// Directional albedo
// ---------------------------------------------------------------------------

/// The most rectangles [`directional_albedo`] keeps (its stack budget).
///
/// The starting grid uses at most 9 × 16 = 144 of them, so at least 856
/// bisections remain for adaptive refinement.
pub const MAX_REGIONS: usize = 1000;

/// Number of azimuth pieces of the starting grid; even, so that `φ = π` (the
/// plane of incidence, where the mirror direction lies) is a grid line.
const START_PHI: usize = 16;
/// The largest polar extent of a starting rectangle.
const START_THETA_WIDTH: f64 = PI / 16.0;

/// A directional albedo computed by [`directional_albedo`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Albedo {
    /// The estimate of `ρ(V) = ∫_H f(L, V)(N·L) dω_L`: the sum of the
    /// 15 × 15-point Kronrod cubatures over all rectangles.
    pub value: f64,
    /// The estimated absolute error of [`value`](Self::value): the sum over
    /// the rectangles of `|K⊗K − G⊗G|`, the difference between the Kronrod
    /// and the embedded Gauss cubature, each at least an allowance for f64
    /// rounding. An estimate, not a guaranteed bound; see
    /// [`directional_albedo`] for when it can be optimistic. NaN if the BRDF
    /// returned NaN.
    pub error: f64,
    /// How many times `Brdf::eval` was called (225 per rectangle evaluated).
    pub evaluations: u64,
    /// `true` if `error ≤ tolerance` was reached within [`MAX_REGIONS`]
    /// rectangles; `false` if the budget ran out (the `value` and `error`
    /// are then still the best available), the integrand was NaN, or the
    /// sum overflowed to `+∞`.
    pub converged: bool,
}

/// One rectangle `[θ0, θ1] × [φ0, φ1]` of the parameter domain and its
/// cubature results.
#[derive(Clone, Copy, Debug)]
struct Region {
    theta: [f64; 2],
    phi: [f64; 2],
    /// K15 ⊗ K15.
    value: f64,
    /// The error estimate of `value`, `|K⊗K − G⊗G|` (at least the rounding).
    error: f64,
    /// `|K⊗K − G⊗K|`: how much of the raw error comes from the θ direction.
    error_theta: f64,
    /// `|K⊗K − K⊗G|`: the same for φ.
    error_phi: f64,
}

impl Region {
    const EMPTY: Self = Self {
        theta: [0.0; 2],
        phi: [0.0; 2],
        value: 0.0,
        error: 0.0,
        error_theta: 0.0,
        error_phi: 0.0,
    };
}

/// The integrand `f(L, V)·cos θ·sin θ` in the frame `(t, b, n)`.
struct Integrand<'a, B> {
    brdf: &'a B,
    frame: Frame<DVec3>,
    v: DVec3,
}

impl<B: Brdf<f64>> Integrand<'_, B> {
    /// The tensor-product G7/K15 cubature over one rectangle.
    fn cubature(&self, theta: [f64; 2], phi: [f64; 2]) -> Region {
        let (c_theta, h_theta) = ((theta[0] + theta[1]) * 0.5, (theta[1] - theta[0]) * 0.5);
        let (c_phi, h_phi) = ((phi[0] + phi[1]) * 0.5, (phi[1] - phi[0]) * 0.5);

        let mut sin_phi = [0.0; 15];
        let mut cos_phi = [0.0; 15];
        for j in 0..15 {
            let p = c_phi + h_phi * NODES[j];
            sin_phi[j] = Real::sin(p);
            cos_phi[j] = Real::cos(p);
        }

        let Frame { t, b, n } = self.frame;
        // Row sums (over φ) with the Kronrod and the Gauss weights, and of |g|.
        let mut row_k = [0.0; 15];
        let mut row_g = [0.0; 15];
        let mut row_abs = [0.0; 15];
        for i in 0..15 {
            let th = c_theta + h_theta * NODES[i];
            let (s, c) = (Real::sin(th), Real::cos(th));
            let jacobian = s * c; // cos θ from N·L, sin θ from dω = sin θ dθ dφ
            let (mut rk, mut rg, mut ra) = (0.0, 0.0, 0.0);
            for j in 0..15 {
                let l = t * (s * cos_phi[j]) + b * (s * sin_phi[j]) + n * c;
                let g = self.brdf.eval(n, l, self.v) * jacobian;
                rk += W_KRONROD[j] * g;
                rg += W_GAUSS[j] * g;
                ra += W_KRONROD[j] * Real::abs(g);
            }
            row_k[i] = rk;
            row_g[i] = rg;
            row_abs[i] = ra;
        }

        let (mut kk, mut gk, mut kg, mut gg, mut abs) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..15 {
            kk += W_KRONROD[i] * row_k[i];
            gk += W_GAUSS[i] * row_k[i];
            kg += W_KRONROD[i] * row_g[i];
            gg += W_GAUSS[i] * row_g[i];
            abs += W_KRONROD[i] * row_abs[i];
        }

        let area = h_theta * h_phi;
        Region {
            theta,
            phi,
            value: kk * area,
            // The Gauss–Kronrod difference, but at least the rounding of
            // the 225-term sums (QUADPACK's `50·ε·resabs`).
            error: (Real::abs(kk - gg) * area).max(ROUNDING * abs * area),
            error_theta: Real::abs(kk - gk) * area,
            error_phi: Real::abs(kk - kg) * area,
        }
    }
}

/// The relative rounding allowance per rectangle, QUADPACK's `50·ε`.
const ROUNDING: f64 = 50.0 * f64::EPSILON;

/// Appends the pieces `[a, b]` split into `ceil((b − a)/width)` equal parts
/// (none if `b ≤ a`) to `breaks`, which holds `count` values ending in `a`.
fn push_pieces(breaks: &mut [f64; 12], count: &mut usize, a: f64, b: f64) {
    if b <= a {
        return;
    }
    let mut pieces = 1;
    while (pieces as f64) * START_THETA_WIDTH < b - a {
        pieces += 1;
    }
    for k in 1..=pieces {
        breaks[*count] = if k == pieces {
            b
        } else {
            a + (b - a) * (k as f64) / (pieces as f64)
        };
        *count += 1;
    }
}

/// The directional albedo `ρ(V) = ∫_H f(L, V)(N·L) dω_L` of `brdf`, by
/// globally adaptive cubature, to an absolute `tolerance`.
///
/// # Method
///
/// The hemisphere is parametrized by the polar angle `θ ∈ [0, π/2]` from `N`
/// and the azimuth `φ ∈ [0, 2π]`, measured in a [`Frame`] around `N` whose
/// `φ = 0` is the projection of `V` onto the tangent plane (any
/// [`Frame::from_normal`] if `V ∥ N`), so that
///
/// `ρ(V) = ∫₀^{2π} ∫₀^{π/2} f(L(θ, φ), V)·cos θ·sin θ dθ dφ`.
///
/// Each rectangle `[θ0, θ1] × [φ0, φ1]` gets the tensor-product 15-point
/// Gauss–Kronrod rule (K15 ⊗ K15, 225 evaluations of [`Brdf::eval`]; exact
/// for polynomials of degree 22 in each variable) and, from the same points,
/// the embedded 7-point Gauss rule G7 ⊗ G7 (degree 13). The starting grid
/// has 16 azimuth pieces (so the plane of incidence `φ ∈ {0, π}`, where the
/// retro-reflection and mirror directions lie, are grid lines) and polar
/// pieces of at most `π/16` with a grid line at `θ = θ_V`, the polar angle of
/// the mirror direction: a narrow lobe there lies on a corner of the grid,
/// where the Gauss–Kronrod nodes cluster (the outermost node is `0.0043·h`
/// from the edge of a piece of width `h`). This resolves the lobe of
/// `(R·V)^n` or `(N·H)^n`, of angular width about `1/√n`, up to `n = 10⁴`
/// and beyond. Then, until the total error estimate is `≤ tolerance`, the
/// rectangle with the largest error is bisected, along the direction (θ or
/// φ) whose one-dimensional Gauss–Kronrod difference (`|K⊗K − G⊗K|` against
/// `|K⊗K − K⊗G|`) is larger — ties, e.g. both zero, go to the longer side in
/// radians; if [`MAX_REGIONS`] rectangles are in use first, the result is
/// returned with `converged = false`.
///
/// # Error estimate
///
/// [`Albedo::error`] is the sum over the rectangles of `|K⊗K − G⊗G|`, each
/// at least QUADPACK's rounding allowance `50·ε·resabs` (`resabs` the
/// K15 ⊗ K15 integral of `|g|` over the rectangle, `ε = 2⁻⁵²`). It estimates
/// `|value − ρ(V)|`; it is **not** a rigorous bound. (QUADPACK's further
/// transformation `resasc·min(1, (200·|K − G|/resasc)^1.5)` is not applied:
/// it inflates the estimate ~10× on the kink at the edge of a Phong lobe,
/// `R·V = 0`, so that `n ≤ 1` lobes could not reach `10⁻⁸` within the
/// budget, while the plain difference was still conservative there.)
///
/// The difference measures the error of the Gauss rule, which is far less
/// accurate than the Kronrod value returned, so for smooth integrands the
/// estimate is very conservative: against closed forms and against
/// references computed with a 20× larger budget, the true error for smooth
/// lobes (Phong `n ≥ 3`, Blinn-Phong at normal incidence, up to `n = 10⁴`)
/// was `10⁻²` to `10⁻⁸` of the estimate. It is tighter, and can be
/// optimistic, when:
///
/// - the integrand is not smooth: where a Phong lobe is cut off (`R·V = 0`)
///   `max(R·V, 0)^n` has a kink for `n = 1`, an infinite slope for
///   `0 < n < 1` and is nearly a step for `n → 0⁺`; the true error was up
///   to 0.45 of the estimate for `n ∈ [1, 2]`, up to 0.9 for `n = 0.5` and
///   up to 0.55 for the step (`n = 10⁻¹²`, against its closed form), and
///   such lobes converge slowly: for `n ≤ 0.1` the budget can run out at
///   errors up to `4·10⁻⁵`;
/// - a feature narrower than the node spacing lies inside a rectangle away
///   from its edges, so that both rules miss it alike (e.g. a narrow lobe
///   that is not in the plane of incidence, or much narrower than
///   `1/√(10⁴)` rad): then both the value and the estimate are wrong;
/// - `K` and `G` agree by coincidence on some rectangle (rare, and only
///   for integrands the rules do not resolve).
///
/// The rounding allowances add up to `50·ε·∫|g| ≈ 1.1·10⁻¹⁴·ρ` for a
/// non-negative BRDF, so smaller tolerances are unreachable (they exhaust
/// the budget and report `converged = false`).
///
/// # Preconditions and cost
///
/// Preconditions: `n` and `v` unit (checked in `Brdf::eval` by
/// `debug_assert!`), `tolerance > 0` (absolute, in units of albedo). `V`
/// below the horizon is allowed (the crate's BRDFs are then 0). A NaN from
/// the BRDF, or a NaN tolerance, stops the refinement; a NaN integrand gives
/// NaN `value` and `error` with `converged = false`. Never panics in
/// release builds.
///
/// Bad input: NaN in `n` or `v` gives that NaN integrand. A non-unit `n`
/// or `v` fails the BRDF's debug assertion; in release builds the result
/// is unspecified. A NaN tolerance stops at the starting grid with
/// `converged = false`; a tolerance `≤ 0` (or `−∞`, or below the rounding
/// allowance) can never be met: the budget runs out and `converged` is
/// `false`; `+∞` accepts the starting grid. The value is the best estimate
/// in each case. A BRDF so large that the sum overflows (`k_d` near
/// `f64::MAX`) gives `value = +∞` with `converged = false`.
///
/// Cost: `225·(#start + 2·#bisections)` BRDF evaluations, at most
/// `450·MAX_REGIONS − 225·128 = 421 200`. For smooth lobes at `tolerance =
/// 10⁻⁶` to `10⁻⁸`, 30 000 to 55 000 (about 1–2 ms) from `n = 0` to `10⁴`;
/// kinked ones (`n ≤ 1` Phong) need up to the whole budget. Uses about
/// 64 KiB of stack and no heap.
///
/// ```
/// use shading::verify::directional_albedo;
/// use shading::{DVec3, LambertBrdf};
///
/// // Lambert's albedo is k_d at every angle.
/// let brdf = LambertBrdf::new(0.8f64)?;
/// let v = DVec3::new(0.5, 0.0, 0.75f64.sqrt()); // θ_V = 30°
/// let a = directional_albedo(&brdf, DVec3::Z, v, 1e-9);
/// assert!(a.converged);
/// assert!(a.error <= 1e-9);
/// assert!((a.value - 0.8).abs() <= a.error + 1e-12);
/// # Ok::<(), shading::Error>(())
/// ```
#[must_use]
pub fn directional_albedo(brdf: &impl Brdf<f64>, n: DVec3, v: DVec3, tolerance: f64) -> Albedo {
    // The frame: φ = 0 towards the projection of V onto the tangent plane.
    let n_dot_v = n.dot(v);
    let tangent = v - n * n_dot_v;
    let tangent_len2 = tangent.dot(tangent);
    let frame = if tangent_len2 > 1e-24 {
        let t = tangent * (1.0 / <f64 as Real>::sqrt_real(tangent_len2));
        Frame {
            t,
            b: n.cross(t),
            n,
        }
    } else {
        Frame::from_normal(n)
    };
    let integrand = Integrand { brdf, frame, v };

    // The starting grid: θ lines at the mirror direction's θ_V, pieces ≤ π/16.
    // NaN stays NaN and fails the tests below: no θ_V line then.
    let theta_v = Real::acos(n_dot_v.clamp(-1.0, 1.0));
    let mut breaks = [0.0; 12];
    let mut count = 1; // breaks[0] = 0
    if theta_v > 0.0 && theta_v < FRAC_PI_2 {
        push_pieces(&mut breaks, &mut count, 0.0, theta_v);
        push_pieces(&mut breaks, &mut count, theta_v, FRAC_PI_2);
    } else {
        push_pieces(&mut breaks, &mut count, 0.0, FRAC_PI_2);
    }

    let mut regions = [Region::EMPTY; MAX_REGIONS];
    let mut used = 0;
    for i in 1..count {
        for j in 0..START_PHI {
            let phi = [
                TAU * (j as f64) / (START_PHI as f64),
                if j + 1 == START_PHI {
                    TAU
                } else {
                    TAU * ((j + 1) as f64) / (START_PHI as f64)
                },
            ];
            regions[used] = integrand.cubature([breaks[i - 1], breaks[i]], phi);
            used += 1;
        }
    }
    let mut evaluations = 225 * used as u64;

    loop {
        let mut total_error = 0.0;
        let mut worst = 0;
        let mut worst_error = f64::NEG_INFINITY;
        for (k, region) in regions[..used].iter().enumerate() {
            total_error += region.error;
            if region.error > worst_error {
                worst_error = region.error;
                worst = k;
            }
        }
        // A NaN integrand (or tolerance) stops here.
        if total_error <= tolerance
            || total_error.is_nan()
            || tolerance.is_nan()
            || used == MAX_REGIONS
        {
            break;
        }
        let Region {
            theta,
            phi,
            error_theta,
            error_phi,
            ..
        } = regions[worst];
        let split_theta = if error_theta == error_phi {
            theta[1] - theta[0] >= phi[1] - phi[0]
        } else {
            error_theta > error_phi
        };
        let (first, second) = if split_theta {
            let mid = (theta[0] + theta[1]) * 0.5;
            (
                integrand.cubature([theta[0], mid], phi),
                integrand.cubature([mid, theta[1]], phi),
            )
        } else {
            let mid = (phi[0] + phi[1]) * 0.5;
            (
                integrand.cubature(theta, [phi[0], mid]),
                integrand.cubature(theta, [mid, phi[1]]),
            )
        };
        regions[worst] = first;
        regions[used] = second;
        used += 1;
        evaluations += 450;
    }

    // Neumaier's compensated sums, so that summing ≤ 1000 terms adds no
    // rounding beyond one ULP of the result.
    let (value, error) = {
        let (mut sum, mut comp, mut err) = (0.0, 0.0, 0.0);
        for region in &regions[..used] {
            let x = region.value;
            let s = sum + x;
            comp += if Real::abs(sum) >= Real::abs(x) {
                (sum - s) + x
            } else {
                (x - s) + sum
            };
            sum = s;
            err += region.error;
        }
        // Past an overflow the compensation is ∞ − ∞: the sum alone is
        // the answer (+∞).
        (if sum.is_finite() { sum + comp } else { sum }, err)
    };
    Albedo {
        value,
        error,
        evaluations,
        converged: error <= tolerance && value.is_finite(),
    }
}

// ---------------------------------------------------------------------------
// Reciprocity
// ---------------------------------------------------------------------------

/// The result of [`reciprocity`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reciprocity {
    /// The largest `|f(L, V) − f(V, L)| / max(|f(L, V)|, |f(V, L)|)` over the
    /// pairs (0 for a pair where both values are equal, including both 0);
    /// NaN if some pair gave NaN.
    pub max_relative_difference: f64,
    /// The `L` of the worst pair (`N` if every pair was exactly reciprocal).
    pub worst_l: DVec3,
    /// The `V` of the worst pair (`N` if every pair was exactly reciprocal).
    pub worst_v: DVec3,
}

/// `1/g^k`, `k = 1..4`, with `g ≈ 1.2207440846` the real root of
/// `x⁵ = x + 1`: the steps of Roberts' R₄ low-discrepancy sequence.
const R4_STEPS: [f64; 4] = {
    let g = 1.220_744_084_605_759_5_f64;
    [
        1.0 / g,
        1.0 / (g * g),
        1.0 / (g * g * g),
        1.0 / (g * g * g * g),
    ]
};

/// The unit direction at `cos θ = z` and azimuth `φ = 2π·u` in `frame`.
fn direction_at(frame: &Frame<DVec3>, z: f64, u: f64) -> DVec3 {
    let s = <f64 as Real>::sqrt_real((1.0 - z * z).max(0.0));
    let phi = TAU * u;
    frame.to_world(DVec3::new(s * Real::cos(phi), s * Real::sin(phi), z))
}

/// Checks reciprocity `f(L, V) = f(V, L)` (Helmholtz) over `samples`
/// deterministic direction pairs, and reports the worst relative difference
/// `|f(L, V) − f(V, L)| / max(|f(L, V)|, |f(V, L)|)` (0 where both are equal).
///
/// The pairs come from Roberts' R₄ low-discrepancy sequence: pair `i = 0, 1,
/// …` uses `u = frac(1/2 + (i+1)·(g⁻¹, g⁻², g⁻³, g⁻⁴))` (accumulated step by
/// step; no random numbers, the same pairs on every platform). `L` has
/// `cos θ_L = 1 − u₁` (uniform in solid angle over the upper hemisphere,
/// grazing directions included) and azimuth `2πu₂` in
/// [`Frame::from_normal`]`(n)`. For even `i`, `V` is drawn the same way from
/// `(u₃, u₄)`, independently of `L`; for odd `i`, `V` is the mirror
/// direction `R = 2(N·L)N − L` tilted by `δ = 0.5·u₃³` rad towards azimuth
/// `2πu₄` (27 % of them within 0.01 rad of `R`), so that narrow specular
/// lobes, where a BRDF is large, are exercised too. Such a `V` may fall
/// below the horizon, where a BRDF is usually 0 both ways.
///
/// For a BRDF written as a symmetric function of `N·L`, `N·V`, `L·V`, as the
/// crate's are, expect exactly 0; `max_relative_difference` measures
/// anything else in units of relative error (`f64::EPSILON = 2.2·10⁻¹⁶` per
/// rounding). Precondition: `n` unit (checked by `debug_assert!` in
/// [`Frame::from_normal`]; otherwise, in release builds, unspecified). A
/// NaN `n` gives a NaN `max_relative_difference`; `samples = 0` gives 0.
///
/// ```
/// use shading::verify::reciprocity;
/// use shading::{BlinnPhongBrdf, BlinnPhongNormalization, DVec3};
///
/// let brdf = BlinnPhongBrdf::new(0.2f64, 0.8, 50.0, BlinnPhongNormalization::Exact)?;
/// let r = reciprocity(&brdf, DVec3::Z, 1000);
/// assert_eq!(r.max_relative_difference, 0.0);
/// # Ok::<(), shading::Error>(())
/// ```
#[must_use]
pub fn reciprocity(brdf: &impl Brdf<f64>, n: DVec3, samples: usize) -> Reciprocity {
    let frame = Frame::from_normal(n);
    let mut u = [0.5; 4];
    let mut worst = Reciprocity {
        max_relative_difference: 0.0,
        worst_l: n,
        worst_v: n,
    };
    for i in 0..samples {
        for (u, step) in u.iter_mut().zip(R4_STEPS) {
            *u += step;
            if *u >= 1.0 {
                *u -= 1.0;
            }
        }
        let l = direction_at(&frame, 1.0 - u[0], u[1]);
        let v = if i % 2 == 0 {
            direction_at(&frame, 1.0 - u[2], u[3])
        } else {
            let n_dot_l = n.dot(l);
            let r = n * (n_dot_l + n_dot_l) - l;
            let delta = 0.5 * u[2] * u[2] * u[2];
            direction_at(&Frame::from_normal(r), Real::cos(delta), u[3])
        };
        let (a, b) = (brdf.eval(n, l, v), brdf.eval(n, v, l));
        let d = if a == b {
            0.0
        } else {
            Real::abs(a - b) / Real::abs(a).max(Real::abs(b))
        };
        if !worst.max_relative_difference.is_nan()
            && (d.is_nan() || d > worst.max_relative_difference)
        {
            worst = Reciprocity {
                max_relative_difference: d,
                worst_l: l,
                worst_v: v,
            };
        }
    }
    worst
}

// ---------------------------------------------------------------------------
// Energy conservation
// ---------------------------------------------------------------------------

/// The result of [`energy`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyReport {
    /// The largest directional albedo found (by `value`), with its error
    /// estimate and convergence flag.
    pub max_albedo: Albedo,
    /// The incidence angle `θ_V` (radians, from `N`) where it was found.
    pub at_theta: f64,
    /// `true` if `value ≤ 1 + error` at **every** angle checked (not only at
    /// the maximum): no albedo exceeds 1 by more than its error estimate, so
    /// the BRDF is consistent with energy conservation at the quadrature's
    /// resolution. A BRDF exactly at the limit (`k_d + k_s = 1` for modified
    /// Phong, where `ρ(0°) = 1`) passes; a gain smaller than the error goes
    /// unnoticed, so choose `tolerance` below the gain you care about. For a
    /// strict margin check `max_albedo.value + max_albedo.error ≤ 1`
    /// yourself. `false` if some albedo was NaN. Relies on the error
    /// estimates, see [`directional_albedo`]; check `max_albedo.converged`.
    pub conserves: bool,
}

/// Checks energy conservation: the directional albedo `ρ(θ_V)` at `angles`
/// incidence angles `θ_V = k/(angles − 1)·89°`, `k = 0 … angles − 1`
/// (normal incidence to 1° from grazing; only `0` if `angles ≤ 1`), each to
/// the absolute `tolerance` by [`directional_albedo`], and their maximum;
/// [`EnergyReport::conserves`] says whether every one is `≤ 1` within its
/// error estimate (so a BRDF exactly at the limit passes).
///
/// `V` is tilted from `N` towards the tangent of [`Frame::from_normal`]; for
/// an isotropic BRDF the azimuth does not matter. Preconditions: `n` unit,
/// `tolerance > 0`. Cost: `max(angles, 1)` albedo computations.
///
/// Bad input: a NaN `n` gives a NaN `max_albedo` and `conserves = false`;
/// a non-unit one fails the debug assertion of [`Frame::from_normal`]
/// (otherwise unspecified); `tolerance` as in [`directional_albedo`].
///
/// ```
/// use shading::verify::energy;
/// use shading::{DVec3, ModifiedPhongBrdf};
///
/// let brdf = ModifiedPhongBrdf::new(0.4f64, 0.6, 20.0)?; // k_d + k_s = 1
/// let report = energy(&brdf, DVec3::Z, 12, 1e-7);
/// assert!(report.conserves);
/// // The modified Phong albedo is largest, k_d + k_s, at normal incidence.
/// assert_eq!(report.at_theta, 0.0);
/// assert!((report.max_albedo.value - 1.0).abs() <= report.max_albedo.error + 1e-12);
/// # Ok::<(), shading::Error>(())
/// ```
#[must_use]
pub fn energy(brdf: &impl Brdf<f64>, n: DVec3, angles: usize, tolerance: f64) -> EnergyReport {
    let frame = Frame::from_normal(n);
    let last = 89.0_f64.to_radians();
    let first = directional_albedo(brdf, n, n, tolerance);
    let mut report = EnergyReport {
        max_albedo: first,
        at_theta: 0.0,
        conserves: first.value <= 1.0 + first.error,
    };
    for k in 1..angles {
        let theta = last * (k as f64) / ((angles - 1) as f64);
        let albedo = directional_albedo(brdf, n, frame.direction(theta, 0.0), tolerance);
        // NaN compares false, so a NaN albedo makes `conserves` false.
        report.conserves &= albedo.value <= 1.0 + albedo.error;
        // Keep the first NaN, else the largest value.
        if !report.max_albedo.value.is_nan()
            && (albedo.value.is_nan() || albedo.value > report.max_albedo.value)
        {
            report.max_albedo = albedo;
            report.at_theta = theta;
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `∫_{-1}^{1} x^k dx`.
    fn monomial_integral(k: i32) -> f64 {
        if k % 2 == 1 {
            0.0
        } else {
            2.0 / f64::from(k + 1)
        }
    }

    fn rule_sum(weights: &[f64; 15], k: i32) -> f64 {
        let mut s = 0.0;
        for (x, w) in NODES.iter().zip(weights) {
            s += w
                * <f64 as Real>::powf(Real::abs(*x), f64::from(k))
                * if *x < 0.0 && k % 2 == 1 { -1.0 } else { 1.0 };
        }
        s
    }

    #[test]
    fn kronrod_is_exact_to_degree_22_and_gauss_to_13() {
        // 15 terms of size ≤ 0.21 each: a few ULP of rounding.
        for k in 0..=22 {
            let err = (rule_sum(&W_KRONROD, k) - monomial_integral(k)).abs();
            assert!(err <= 4e-16, "K15, x^{k}: error {err}");
        }
        for k in 0..=13 {
            let err = (rule_sum(&W_GAUSS, k) - monomial_integral(k)).abs();
            assert!(err <= 4e-16, "G7, x^{k}: error {err}");
        }
        // And not beyond: the degree is what the error estimate relies on.
        assert!((rule_sum(&W_GAUSS, 14) - monomial_integral(14)).abs() > 1e-6);
        assert!((rule_sum(&W_KRONROD, 24) - monomial_integral(24)).abs() > 1e-9);
    }

    #[test]
    fn nodes_are_sorted_and_gauss_nodes_are_embedded() {
        for k in 1..15 {
            assert!(NODES[k] > NODES[k - 1]);
        }
        let gauss: usize = W_GAUSS.iter().filter(|w| **w != 0.0).count();
        assert_eq!(gauss, 7);
        assert_eq!(NODES[7], 0.0);
    }

    #[test]
    fn grid_has_a_line_at_theta_v() {
        let mut breaks = [0.0; 12];
        let mut count = 1;
        push_pieces(&mut breaks, &mut count, 0.0, 1.0);
        push_pieces(&mut breaks, &mut count, 1.0, FRAC_PI_2);
        assert!(count <= 12);
        assert!(breaks[..count].contains(&1.0));
        assert_eq!(breaks[count - 1], FRAC_PI_2);
        for k in 1..count {
            let w = breaks[k] - breaks[k - 1];
            assert!(w > 0.0 && w <= START_THETA_WIDTH * (1.0 + 1e-12));
        }
    }
}
