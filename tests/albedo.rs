//! Directional albedo, energy conservation and reciprocity of the BRDFs,
//! checked with `shading::verify` against closed forms (REFERENCE.md and
//! the derivations in the comments). No expected value here comes from
//! running the code.
//!
//! Tolerances. Every quadrature comparison is `|value − exact| ≤ error +
//! SLACK`, where `error` is the cubature's own error estimate (which already
//! includes QUADPACK's `50·ε·∫|g|` allowance for f64 rounding) and `SLACK`
//! covers what the estimate does not: the rounding of the closed form itself
//! and of the compensated sum over ≤ 1000 rectangles (each ≤ 1 ULP of an
//! albedo ≤ 1.1, so ≤ 1e-13 in all), with a large margin. The requested
//! tolerances are chosen so that every case converges well within the
//! region budget; `converged` and the size of `error` are asserted too, so
//! a test cannot pass by reporting a huge error.

use core::f64::consts::PI;

use proptest::prelude::*;
use shading::verify::{directional_albedo, energy, reciprocity, Albedo};
use shading::{
    BlinnPhongBrdf, BlinnPhongNormalization, Brdf, DVec3, EnergyPolicy, Frame, LambertBrdf,
    ModifiedPhongBrdf,
};

/// Allowance beyond the reported error, for the rounding of the closed
/// forms and of the final sums (≤ 1e-13, see the module docs): 1e-9 has a
/// wide margin and is still far below any effect a wrong normalization
/// would have (1e-4 relative for an off-by-one in `n + 2` at `n = 10⁴`).
const SLACK: f64 = 1e-9;

/// The tolerance asked of the cubature in the closed-form checks.
const TOLERANCE: f64 = 1e-8;

/// The largest error estimate accepted in any closed-form check (every
/// check asks for ≤ 1e-7, and `converged` implies that; this states the
/// bar explicitly).
const MAX_ERROR: f64 = 1e-6;

/// `V` at polar angle `deg` from `N = Z`, in the x–z plane.
fn view(deg: f64) -> DVec3 {
    let t = deg.to_radians();
    DVec3::new(t.sin(), 0.0, t.cos())
}

/// A tilted normal and `V` at `deg` from it, to exercise the frame.
fn tilted(deg: f64) -> (DVec3, DVec3) {
    let n = DVec3::new(1.0, 2.0, 2.0) / 3.0;
    let frame = Frame::from_normal(n);
    (n, frame.direction(deg.to_radians(), 0.7))
}

/// The albedo at `V` to `TOLERANCE`, asserting convergence.
fn albedo(brdf: &impl Brdf<f64>, n: DVec3, v: DVec3, what: &str) -> Albedo {
    albedo_to(brdf, n, v, TOLERANCE, what)
}

/// The albedo at `V` to `tolerance`, asserting convergence and a small
/// error estimate.
fn albedo_to(brdf: &impl Brdf<f64>, n: DVec3, v: DVec3, tolerance: f64, what: &str) -> Albedo {
    let a = directional_albedo(brdf, n, v, tolerance);
    assert!(a.converged, "{what}: not converged: {a:?}");
    assert!(
        a.error <= MAX_ERROR,
        "{what}: error estimate too large: {a:?}"
    );
    assert!(a.evaluations.is_multiple_of(225), "{what}: {a:?}");
    a
}

/// `|a.value − exact| ≤ a.error + SLACK`.
#[track_caller]
fn assert_close(a: Albedo, exact: f64, what: &str) {
    let diff = (a.value - exact).abs();
    assert!(
        diff <= a.error + SLACK,
        "{what}: albedo {} vs exact {exact}: |diff| = {diff:e} > error {:e} + {SLACK:e}",
        a.value,
        a.error
    );
}

/// The popular Blinn-Phong normalization's normal-incidence albedo per
/// unit `k_s`, `g(n) = (n+8)(2^(−n/2)+n)/((n+2)(n+4))`: the ratio of
/// `(n+8)/(8π)` to the exact `(n+2)(n+4)/(8π(2^(−n/2)+n))`. Computed here
/// from the closed form, independently of the crate.
fn g(n: f64) -> f64 {
    (n + 8.0) * (2f64.powf(-n / 2.0) + n) / ((n + 2.0) * (n + 4.0))
}

// ---------------------------------------------------------------------------
// Lambert
// ---------------------------------------------------------------------------

#[test]
fn lambert_albedo_is_k_d_at_every_angle() {
    for k_d in [0.0, 0.18, 0.5, 0.8, 1.0] {
        let brdf = LambertBrdf::new(k_d).unwrap();
        for deg in [0.0, 30.0, 60.0, 85.0] {
            let what = format!("Lambert k_d = {k_d}, θ = {deg}°");
            let a = albedo(&brdf, DVec3::Z, view(deg), &what);
            assert_close(a, k_d, &what);
            let (n, v) = tilted(deg);
            assert_close(
                albedo(&brdf, n, v, &what),
                k_d,
                &format!("{what}, tilted N"),
            );
        }
    }
}

// ---------------------------------------------------------------------------
// Modified Phong
// ---------------------------------------------------------------------------

const PHONG_EXPONENTS: [f64; 6] = [0.0, 1.0, 10.0, 100.0, 1000.0, 10000.0];

/// Specular `ρ(0°) = k_s`: at `V = N`, `R·V = N·L = cos θ`, so
/// `ρ = k_s (n+2)/(2π) ∫ cos^(n+1) θ dω = k_s (n+2)/(2π) · 2π/(n+2) = k_s`.
#[test]
fn modified_phong_normal_incidence_albedo_is_k_s() {
    for k_s in [0.7, 1.0] {
        for n in PHONG_EXPONENTS {
            let brdf = ModifiedPhongBrdf::new(0.0, k_s, n).unwrap();
            let what = format!("modified Phong k_s = {k_s}, n = {n}, θ = 0°");
            assert_close(albedo(&brdf, DVec3::Z, DVec3::Z, &what), k_s, &what);
            let (tn, tv) = tilted(0.0);
            let what = format!("{what}, tilted N");
            assert_close(albedo(&brdf, tn, tv, &what), k_s, &what);
        }
    }
}

/// `k_s cos θ ≤ ρ_s(θ) ≤ k_s` (REFERENCE.md), and more precisely: with
/// `R_V` the mirror direction of `V` (`N·R_V = cos θ`), `R·V = L·R_V`, and
/// the whole lobe `∫_{L·R_V > 0} (L·R_V)^n (N·L) dω = cos θ · 2π/(n+2)`
/// (its tangential part cancels by symmetry), so
///
/// `ρ_s(θ) − k_s cos θ = k_s (n+2)/(2π) ∫_{L·R_V > 0, N·L < 0} (L·R_V)^n |N·L| dω`,
///
/// the part of the lobe below the horizon, where `L·R_V ≤ sin θ`. Hence
/// `0 ≤ ρ_s − k_s cos θ ≤ k_s (n+2)/(2π) · sin^n θ · π = k_s (n+2)/2 · sin^n θ`.
#[test]
fn modified_phong_albedo_between_k_s_cos_theta_and_k_s() {
    let k_s = 0.9;
    for n in PHONG_EXPONENTS {
        let brdf = ModifiedPhongBrdf::new(0.0, k_s, n).unwrap();
        for deg in [15.0, 30.0, 45.0, 60.0, 75.0, 85.0, 89.0] {
            let what = format!("modified Phong n = {n}, θ = {deg}°");
            // For n = 1 the lobe's cut-off R·V = 0 is a kink in the
            // integrand, which converges slowly: 1e-7 stays well within the
            // region budget (1e-8 needs up to ~80 % of it).
            let tolerance = if n == 1.0 { 1e-7 } else { TOLERANCE };
            let a = albedo_to(&brdf, DVec3::Z, view(deg), tolerance, &what);
            let (s, c) = deg.to_radians().sin_cos();
            let lower = k_s * c;
            let upper = k_s * c + k_s * (1.0 - c).min((n + 2.0) / 2.0 * s.powf(n));
            assert!(upper <= k_s + 1e-15);
            assert!(
                a.value >= lower - a.error - SLACK && a.value <= upper + a.error + SLACK,
                "{what}: albedo {} (error {:e}) outside [{lower}, {upper}]",
                a.value,
                a.error
            );
        }
    }
}

/// As `n → ∞`, `ρ_s(θ) → k_s cos θ`; by the bound above the excess at
/// `n = 10⁴` is below `k_s · 5001 · sin^10000 θ`, which is 0 in f64 at 30°
/// and 60° (`0.866^10000 ≈ 1e-625`). The brief's 1e-3 relative is asserted,
/// and the much tighter closed-form bound is in the test above.
#[test]
fn modified_phong_albedo_tends_to_k_s_cos_theta() {
    let k_s = 0.8;
    let brdf = ModifiedPhongBrdf::new(0.0, k_s, 10000.0).unwrap();
    for deg in [30.0, 60.0] {
        let what = format!("modified Phong n = 10000, θ = {deg}°");
        let a = albedo(&brdf, DVec3::Z, view(deg), &what);
        let limit = k_s * deg.to_radians().cos();
        assert!(
            (a.value - limit).abs() <= 1e-3 * limit,
            "{what}: {} vs k_s cos θ = {limit}",
            a.value
        );
    }
}

// ---------------------------------------------------------------------------
// Blinn-Phong
// ---------------------------------------------------------------------------

#[test]
fn blinn_phong_exact_normal_incidence_albedo_is_k_s() {
    let k_s = 0.75;
    for n in [0.0, 1.0, 8.8, 100.0, 1000.0, 10000.0] {
        let brdf = BlinnPhongBrdf::new(0.0, k_s, n, BlinnPhongNormalization::Exact).unwrap();
        let what = format!("Blinn-Phong exact n = {n}, θ = 0°");
        assert_close(albedo(&brdf, DVec3::Z, DVec3::Z, &what), k_s, &what);
    }
}

/// As `n → ∞` the Blinn-Phong lobe concentrates at `H = N`, i.e. at the
/// mirror direction `L = R_V`. With `dω_L = 4(V·H) dω_H`,
/// `ρ = c(n) ∫ (N·H)^n (N·L) 4(V·H) dω_H`, and at `H = N` both `N·L` and
/// `V·H` equal `cos θ`; at normal incidence the same integral is exactly
/// `k_s`. So `ρ(θ) → k_s cos² θ` (faster than modified Phong's `cos θ`).
/// The first correction of this Laplace-type limit is `O(1/n)`; the
/// tolerance `10·k_s/n` gives its constant a generous margin.
#[test]
fn blinn_phong_exact_albedo_tends_to_k_s_cos_squared_theta() {
    let (k_s, n) = (0.8, 10000.0);
    let brdf = BlinnPhongBrdf::new(0.0, k_s, n, BlinnPhongNormalization::Exact).unwrap();
    for deg in [30.0, 60.0] {
        let what = format!("Blinn-Phong exact n = {n}, θ = {deg}°");
        let a = albedo(&brdf, DVec3::Z, view(deg), &what);
        let limit = k_s * deg.to_radians().cos().powi(2);
        assert!(
            (a.value - limit).abs() <= 10.0 * k_s / n + a.error,
            "{what}: {} vs k_s cos² θ = {limit}",
            a.value
        );
    }
}

#[test]
fn popular_normalization_gain_closed_form() {
    // g(0) = 8·1/(2·4) = 1, and g → 1 as n → ∞.
    assert_eq!(g(0.0), 1.0);
    assert!((g(1e6) - 1.0).abs() < 1e-5);
    let g88 = g(8.8);
    assert!((1.07..=1.08).contains(&g88), "g(8.8) = {g88}");
    // The maximum over n (scanned in steps of 0.01) is ≈ 1.075, near 8.8.
    let (mut best_n, mut best) = (0.0, 0.0);
    for k in 0..=5000 {
        let n = f64::from(k) * 0.01;
        if g(n) > best {
            (best_n, best) = (n, g(n));
        }
    }
    assert!((1.07..=1.08).contains(&best), "max g = {best} at {best_n}");
    assert!((8.0..=9.6).contains(&best_n), "max g = {best} at {best_n}");
}

#[test]
fn blinn_phong_popular_normal_incidence_albedo_is_g_k_s() {
    let k_s = 0.5;
    for n in [0.0, 1.0, 2.0, 8.8, 100.0, 1000.0] {
        let brdf = BlinnPhongBrdf::new(0.0, k_s, n, BlinnPhongNormalization::Popular).unwrap();
        let exact = g(n) * k_s;
        // The constructor's bound uses the same g (computed differently):
        // agreement to a few ULP.
        assert!(
            (brdf.albedo_bound() - exact).abs() <= 1e-14,
            "n = {n}: albedo_bound {} vs g·k_s {exact}",
            brdf.albedo_bound()
        );
        let what = format!("Blinn-Phong popular n = {n}, θ = 0°");
        assert_close(albedo(&brdf, DVec3::Z, DVec3::Z, &what), exact, &what);
    }
    // At n = 8.8 the quadrature sees the ≈ 7.5 % gain itself.
    let brdf = BlinnPhongBrdf::new(0.0, 0.9, 8.8, BlinnPhongNormalization::Popular).unwrap();
    let a = albedo(&brdf, DVec3::Z, DVec3::Z, "popular n = 8.8");
    assert!(a.value / 0.9 >= 1.07 && a.value / 0.9 <= 1.08, "{a:?}");
}

// ---------------------------------------------------------------------------
// Energy conservation
// ---------------------------------------------------------------------------

/// Angles for `energy`: 0° to 89° in steps of 1°.
const ANGLES: usize = 90;
/// Tolerance per albedo in the energy sweeps (90 quadratures each).
const ENERGY_TOLERANCE: f64 = 1e-7;

/// Runs `energy` and checks: `ρ ≤ 1` (within error) at every angle, the
/// maximum is `≤ albedo_bound()` (within error) and is at normal incidence,
/// where it equals `expected_at_0`.
fn check_energy(brdf: &impl Brdf<f64>, expected_at_0: f64, what: &str) {
    let report = energy(brdf, DVec3::Z, ANGLES, ENERGY_TOLERANCE);
    let max = report.max_albedo;
    assert!(report.conserves, "{what}: {report:?}");
    assert!(max.converged, "{what}: {report:?}");
    // `albedo_bound()` is what the constructors check against 1: an albedo
    // above it at any angle would be a bug in the bound (see the report).
    assert!(
        max.value <= brdf.albedo_bound() + max.error + SLACK,
        "{what}: albedo {} at θ = {}° exceeds albedo_bound {} (error {:e})",
        max.value,
        report.at_theta.to_degrees(),
        brdf.albedo_bound(),
        max.error
    );
    // The maximum is at θ = 0 (to within error: for n = 0 every angle ties).
    let at_0 = directional_albedo(brdf, DVec3::Z, DVec3::Z, ENERGY_TOLERANCE);
    assert!(
        max.value <= at_0.value + at_0.error + max.error + SLACK,
        "{what}: {report:?}"
    );
    assert_close(at_0, expected_at_0, what);
}

#[test]
fn modified_phong_conserves_energy_at_k_d_plus_k_s_one() {
    for n in PHONG_EXPONENTS {
        for k_s in [1.0, 0.6, 0.1] {
            let k_d = 1.0 - k_s;
            let brdf = ModifiedPhongBrdf::new(k_d, k_s, n).unwrap();
            check_energy(
                &brdf,
                1.0,
                &format!("modified Phong k_d = {k_d}, k_s = {k_s}, n = {n}"),
            );
        }
    }
}

#[test]
fn blinn_phong_exact_conserves_energy_at_k_d_plus_k_s_one() {
    for n in [0.0, 0.5, 1.0, 8.8, 100.0, 1000.0] {
        for k_s in [1.0, 0.6] {
            let k_d = 1.0 - k_s;
            let brdf = BlinnPhongBrdf::new(k_d, k_s, n, BlinnPhongNormalization::Exact).unwrap();
            check_energy(
                &brdf,
                1.0,
                &format!("Blinn-Phong exact k_d = {k_d}, k_s = {k_s}, n = {n}"),
            );
        }
    }
}

#[test]
fn blinn_phong_popular_conserves_energy_at_its_boundary() {
    for n in [0.5, 1.0, 8.8, 100.0, 1000.0] {
        for k_s in [0.9, 0.5] {
            // k_d + g(n)·k_s = 1, nudged down by 1e-12 because this g and
            // the constructor's may differ in the last bits.
            let k_d = (1.0 - g(n) * k_s) - 1e-12;
            let brdf = BlinnPhongBrdf::new(k_d, k_s, n, BlinnPhongNormalization::Popular)
                .unwrap_or_else(|e| panic!("n = {n}, k_s = {k_s}: {e}"));
            let bound = brdf.albedo_bound();
            assert!((1.0 - 1e-11..=1.0).contains(&bound), "bound {bound}");
            check_energy(
                &brdf,
                k_d + g(n) * k_s,
                &format!("Blinn-Phong popular k_s = {k_s}, n = {n}"),
            );
        }
    }
}

/// The check has teeth: the popular normalization with `k_d + k_s = 1`
/// (allowed explicitly) gains energy, `ρ(0°) = k_d + g(n)·k_s > 1`.
#[test]
fn energy_detects_the_popular_normalizations_gain() {
    let brdf = BlinnPhongBrdf::with_policy(
        0.0,
        1.0,
        8.8,
        BlinnPhongNormalization::Popular,
        EnergyPolicy::Allow,
    )
    .unwrap();
    let report = energy(&brdf, DVec3::Z, 10, ENERGY_TOLERANCE);
    assert!(!report.conserves, "{report:?}");
    assert_eq!(report.at_theta, 0.0);
    assert_close(report.max_albedo, g(8.8), "popular n = 8.8, k_s = 1");
}

// ---------------------------------------------------------------------------
// Reciprocity
// ---------------------------------------------------------------------------

/// The kernels compute every form from `N·L·N·V`-symmetric expressions
/// (`2(N·L)(N·V) − L·V`, `(N·L + N·V)/|L+V|`), so swapping `L` and `V`
/// should give the same bits. Asserted: ≤ 1e-15 relative (≈ 4.5 ULP, room
/// for a kernel that rounds a non-symmetric intermediate); observed: 0.
#[test]
fn every_form_is_reciprocal() {
    fn check(brdf: &impl Brdf<f64>, what: &str) {
        for n in [DVec3::Z, DVec3::new(1.0, 2.0, 2.0) / 3.0] {
            let r = reciprocity(brdf, n, 20_000);
            println!(
                "{what}, N = {n}: max relative difference {:e}",
                r.max_relative_difference
            );
            assert!(r.max_relative_difference <= 1e-15, "{what}, N = {n}: {r:?}");
        }
    }
    check(&LambertBrdf::new(0.8).unwrap(), "Lambert");
    for n in [0.0, 1.0, 10.0, 1000.0, 10000.0] {
        check(
            &ModifiedPhongBrdf::new(0.3, 0.7, n).unwrap(),
            &format!("modified Phong n = {n}"),
        );
        for norm in [
            BlinnPhongNormalization::Exact,
            BlinnPhongNormalization::Popular,
        ] {
            let brdf =
                BlinnPhongBrdf::with_policy(0.3, 0.7, n, norm, EnergyPolicy::Rescale).unwrap();
            check(&brdf, &format!("Blinn-Phong {norm:?} n = {n}"));
        }
    }
}

/// The check above is not vacuous: the same Phong lobe built from vectors,
/// `max(reflect(L, N)·V, 0)^n`, is reciprocal in exact arithmetic but not in
/// floating point (`R` is rounded before the dot product, differently for
/// the swapped pair), and `reciprocity` sees that rounding-level asymmetry
/// around a tilted normal (observed: 6e-13 at n = 1 to 4e-10 at n = 10⁴,
/// the exponent amplifying the relative error of the base n-fold). The
/// bounds are loose on purpose: > 0 (some pair is asymmetric) and < 1e-6
/// (rounding, not a formula error).
#[test]
fn reciprocity_sees_rounding_asymmetry_of_a_vector_built_lobe() {
    #[derive(Clone, Copy)]
    struct VectorPhong(f64);
    impl Brdf<f64> for VectorPhong {
        /// `R` built from vectors: what `reciprocity` (which calls `eval`) sees.
        fn eval(&self, n: DVec3, l: DVec3, v: DVec3) -> f64 {
            if n.dot(l) <= 0.0 || n.dot(v) <= 0.0 {
                0.0
            } else {
                let r_dot_v = shading::reflect(l, n).dot(v);
                (self.0 + 2.0) / (2.0 * PI) * r_dot_v.max(0.0).powf(self.0)
            }
        }
        /// The cosine path (unused here) with the symmetric identity
        /// `R·V = 2(N·L)(N·V) − L·V`.
        fn eval_cosines(&self, n_dot_l: f64, n_dot_v: f64, l_dot_v: f64) -> f64 {
            if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
                return 0.0;
            }
            let r_dot_v = 2.0 * n_dot_l * n_dot_v - l_dot_v;
            (self.0 + 2.0) / (2.0 * PI) * r_dot_v.max(0.0).powf(self.0)
        }
        fn albedo_bound(&self) -> f64 {
            1.0
        }
    }
    let n = DVec3::new(1.0, 2.0, 2.0) / 3.0;
    for exponent in [1.0, 100.0, 10000.0] {
        let r = reciprocity(&VectorPhong(exponent), n, 20_000);
        println!("vector-built Phong n = {exponent}: {r:?}");
        assert!(
            r.max_relative_difference > 0.0 && r.max_relative_difference < 1e-6,
            "n = {exponent}: {r:?}"
        );
    }
}

// ---------------------------------------------------------------------------
// The verification API on a user's BRDF
// ---------------------------------------------------------------------------

/// A deliberately non-reciprocal BRDF that gains energy: `f = (1 + N·L)/π`
/// for both directions above the surface.
#[derive(Clone, Copy)]
struct Lopsided;

impl Brdf<f64> for Lopsided {
    fn eval_cosines(&self, n_dot_l: f64, n_dot_v: f64, _l_dot_v: f64) -> f64 {
        if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
            0.0
        } else {
            (1.0 + n_dot_l) / PI
        }
    }
    fn albedo_bound(&self) -> f64 {
        // ∫ (1 + cos θ)/π · cos θ dω = (π + 2π/3)/π = 5/3 (at every V).
        5.0 / 3.0
    }
}

#[test]
fn verification_of_a_user_brdf() {
    // Albedo: ∫ (1 + cos θ) cos θ dω / π = (π + 2π/3)/π = 5/3 at every V
    // (∫ cos θ dω = π, ∫ cos² θ dω = 2π/3).
    let a = albedo(&Lopsided, DVec3::Z, view(40.0), "lopsided");
    assert_close(a, 5.0 / 3.0, "lopsided");
    assert!(!energy(&Lopsided, DVec3::Z, 3, 1e-6).conserves);
    // Reciprocity: f(L, V) / f(V, L) = (1 + N·L)/(1 + N·V), which reaches
    // 2 as N·V → 0 with N·L = 1: the relative difference approaches 1/2.
    let r = reciprocity(&Lopsided, DVec3::Z, 1000);
    assert!(
        r.max_relative_difference > 0.4 && r.max_relative_difference < 0.5,
        "{r:?}"
    );
    let (fl, fv) = (
        Lopsided.eval(DVec3::Z, r.worst_l, r.worst_v),
        Lopsided.eval(DVec3::Z, r.worst_v, r.worst_l),
    );
    assert!(((fl - fv).abs() / fl.max(fv) - r.max_relative_difference).abs() < 1e-15);
}

/// A BRDF that returns NaN: no convergence, NaN out, no endless loop.
#[derive(Clone, Copy)]
struct Broken;

impl Brdf<f64> for Broken {
    fn eval_cosines(&self, _: f64, _: f64, _: f64) -> f64 {
        f64::NAN
    }
    fn albedo_bound(&self) -> f64 {
        1.0
    }
}

#[test]
fn nan_and_exhausted_budget_are_reported() {
    let a = directional_albedo(&Broken, DVec3::Z, DVec3::Z, 1e-6);
    assert!(!a.converged && a.value.is_nan(), "{a:?}");
    assert!(!energy(&Broken, DVec3::Z, 3, 1e-6).conserves);
    assert!(reciprocity(&Broken, DVec3::Z, 10)
        .max_relative_difference
        .is_nan());

    // A tolerance below f64 rounding cannot be met: the region budget runs
    // out (450 evaluations per bisection, at most 421 200 in all).
    let brdf = ModifiedPhongBrdf::new(0.0, 1.0, 100.0).unwrap();
    let a = directional_albedo(&brdf, DVec3::Z, view(30.0), 1e-300);
    assert!(!a.converged, "{a:?}");
    assert!(a.evaluations <= 421_200, "{a:?}");
    // The result is still the best estimate: ρ(30°) = cos 30° to far below
    // 1e-12 (the excess is ≤ 51 · 0.5^100, see above).
    assert_close(a, 30f64.to_radians().cos(), "exhausted budget");
}

// ---------------------------------------------------------------------------
// Random parameters
// ---------------------------------------------------------------------------

proptest! {
    /// Any energy-conserving parameters (`k_d + k_s ≤ 1`) give `ρ ≤ 1 +
    /// error` at any angle, for modified Phong and exact Blinn-Phong. Two
    /// quadratures per case at tolerance 1e-6; SLACK covers rounding as above.
    /// Convergence is not required: for exponents `n < 1` the Phong lobe's
    /// edge has an infinite slope and may exhaust the budget (the reported
    /// error, ≤ 1e-4 even then, is still what the bound is checked with).
    #[test]
    fn albedo_never_exceeds_one(
        a in 0.0f64..=1.0,
        b in 0.0f64..=1.0,
        exponent in 0.0f64..=2000.0,
        deg in 0.0f64..=89.0,
    ) {
        let (k_s, k_d) = (a, b * (1.0 - a));
        prop_assume!(k_d + k_s <= 1.0);
        let v = view(deg);
        let phong = ModifiedPhongBrdf::new(k_d, k_s, exponent).unwrap();
        let blinn = BlinnPhongBrdf::new(k_d, k_s, exponent, BlinnPhongNormalization::Exact).unwrap();
        for (what, albedo) in [
            ("modified Phong", directional_albedo(&phong, DVec3::Z, v, 1e-6)),
            ("Blinn-Phong exact", directional_albedo(&blinn, DVec3::Z, v, 1e-6)),
        ] {
            prop_assert!(albedo.converged || (exponent < 1.0 && albedo.error <= 1e-4), "{}: {:?}", what, albedo);
            prop_assert!(albedo.value <= 1.0 + albedo.error + SLACK, "{}: {:?}", what, albedo);
            prop_assert!(albedo.value <= k_d + k_s + albedo.error + SLACK, "{}: {:?}", what, albedo);
        }
    }
}
