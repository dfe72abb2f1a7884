//! `x^α` in both tiers: the documented special cases and error bounds, on
//! the portable lanes (`f32`, `F32x4`, `F32x8`, `F32x16`: the same
//! algorithm as every backend) and through batches on each backend this
//! CPU has.
//!
//! A batch reaches a backend's `pow` through Phong with `k_d = 0`,
//! `k_s = i_s = 1`, `N = L = +z` and `V = (0, 0, x)`: then the `f32`
//! cosines are exact (`N·L = 1`, `N·V = L·V = x`, `R·V = 2x − x = x`, fused
//! or not), so the reference, computed in `f64` from those cosines, is
//! `x^α` of the very `x` the backend raises (see `simd_common::PowProbe`).
//!
//! The oracle is `(x as f64).powf(α as f64)` (glibc's `pow`, < 1 ULP of
//! `f64`); the accurate tier must be within 1 ULP of its `f32` rounding
//! (`0` where the oracle is below `2^-126`), the fast tier within relative
//! `1e-5` where `x^α ≥ 2^-20` and absolute `1e-11` below; the fast tier's
//! repeated squaring (integral `α ≤ 128`) within relative `(α−1)·2^-24`.

mod simd_common;

use proptest::prelude::*;
use shading::pow::{FastPow, PowFn};
use shading::simd::Backend;
use shading::wide::{F32x16, F32x4, F32x8, F64x2, F64x4, F64x8};
use shading::{Lane, PowTier};
use simd_common::{
    available_backends, check_accurate, fast_error, pow_exact, same_bits_f32, PowProbe,
    Rng as TestRng, MIN_NORMAL, SQUARING_FLUSH_EDGE, U, U64,
};

// ===========================================================================
// Evaluation routes
// ===========================================================================

/// How a result is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Route {
    /// `Lane::pow_accurate` on a portable lane type of `width` lanes (1: `f32`).
    Accurate(usize),
    /// `FastPow::new(α).pow` (the fast tier as batches run it: repeated
    /// squaring for integral `α ≤ 128`, else the polynomial).
    Fast(usize),
    /// `Lane::pow_fast`: the fast tier's polynomial path for every `α`.
    FastPoly(usize),
    /// A batch on a backend.
    Batch(Backend, PowTier),
}

impl std::fmt::Display for Route {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lanes = |w: usize| match w {
            1 => "f32".to_string(),
            w => format!("F32x{w}"),
        };
        match *self {
            Route::Accurate(w) => write!(f, "{} accurate", lanes(w)),
            Route::Fast(w) => write!(f, "{} fast (FastPow)", lanes(w)),
            Route::FastPoly(w) => write!(f, "{} fast polynomial", lanes(w)),
            Route::Batch(b, t) => write!(f, "batch on {b}, {t:?}"),
        }
    }
}

impl Route {
    fn tier(self) -> PowTier {
        match self {
            Route::Accurate(_) => PowTier::Accurate,
            Route::Fast(_) | Route::FastPoly(_) => PowTier::Fast,
            Route::Batch(_, t) => t,
        }
    }
}

fn on_lanes<L: Lane<Scalar = f32>>(xs: &[f32], alpha: f32, f: impl Fn(L) -> L) -> Vec<f32> {
    let mut out = Vec::with_capacity(xs.len());
    for chunk in xs.chunks(L::LANES) {
        let mut buf = vec![1.0f32; L::LANES];
        buf[..chunk.len()].copy_from_slice(chunk);
        let mut res = vec![0.0f32; L::LANES];
        f(L::load(&buf)).store(&mut res);
        out.extend_from_slice(&res[..chunk.len()]);
    }
    let _ = alpha;
    out
}

fn portable<L: Lane<Scalar = f32>>(route: Route, xs: &[f32], alpha: f32) -> Vec<f32> {
    match route {
        Route::Accurate(_) => on_lanes::<L>(xs, alpha, |x| x.pow_accurate(alpha)),
        Route::Fast(_) => on_lanes::<L>(xs, alpha, |x| FastPow::new(alpha).pow(x, alpha)),
        Route::FastPoly(_) => on_lanes::<L>(xs, alpha, |x| x.pow_fast(alpha)),
        Route::Batch(..) => unreachable!(),
    }
}

fn eval(route: Route, xs: &[f32], alpha: f32) -> Vec<f32> {
    let width = match route {
        Route::Accurate(w) | Route::Fast(w) | Route::FastPoly(w) => w,
        Route::Batch(backend, tier) => {
            let mut out = vec![0.0; xs.len()];
            PowProbe::new()
                .run(backend, tier, alpha, xs, &mut out)
                .unwrap();
            return out;
        }
    };
    match width {
        1 => portable::<f32>(route, xs, alpha),
        4 => portable::<F32x4>(route, xs, alpha),
        8 => portable::<F32x8>(route, xs, alpha),
        _ => portable::<F32x16>(route, xs, alpha),
    }
}

/// Every route: the portable lanes in both tiers (and the polynomial path),
/// and batches on each available backend in both tiers.
fn routes() -> Vec<Route> {
    let mut r = Vec::new();
    for w in [1, 4, 8, 16] {
        r.extend([Route::Accurate(w), Route::Fast(w), Route::FastPoly(w)]);
    }
    for b in available_backends("pow through batches") {
        r.extend([
            Route::Batch(b, PowTier::Accurate),
            Route::Batch(b, PowTier::Fast),
        ]);
    }
    r
}

// ===========================================================================
// Checks
// ===========================================================================

/// The tier's bound for one result; `Err` describes a violation.
fn check(route: Route, x: f32, alpha: f32, got: f32) -> Result<(), String> {
    let exact = pow_exact(x, alpha);
    let ctx = || format!("{route}: {x:e} ({:#010x})^{alpha}", x.to_bits());
    match route.tier() {
        PowTier::Accurate => check_accurate(x, alpha, exact, got)
            .map(|_| ())
            .map_err(|e| format!("{}: {e}", ctx())),
        PowTier::Fast => {
            if exact.is_nan() {
                return if got.is_nan() {
                    Ok(())
                } else {
                    Err(format!("{}: want NaN, got {got:e}", ctx()))
                };
            }
            let (err, relative, ok) = fast_error(exact, got);
            if ok {
                Ok(())
            } else {
                Err(format!(
                    "{}: exact {exact:e}, got {got:e}: {} error {err:e} beyond {}",
                    ctx(),
                    if relative { "relative" } else { "absolute" },
                    if relative { "1e-5" } else { "1e-11" }
                ))
            }
        }
    }
}

fn check_all(route: Route, xs: &[f32], alpha: f32) -> Vec<String> {
    let got = eval(route, xs, alpha);
    xs.iter()
        .zip(&got)
        .filter_map(|(&x, &g)| check(route, x, alpha, g).err())
        .collect()
}

fn assert_exact(route: Route, xs: &[f32], alpha: f32, want: f32, what: &str) {
    let got = eval(route, xs, alpha);
    for (&x, &g) in xs.iter().zip(&got) {
        assert!(
            same_bits_f32(g, want),
            "{what}: {route}: {x:e} ({:#010x})^{alpha} = {g:e} ({:#010x}), want {want:e} ({:#010x})",
            x.to_bits(),
            g.to_bits(),
            want.to_bits()
        );
    }
}

const EXPONENTS: [f32; 12] = [
    1e-3, 0.1, 0.5, 1.0, 2.0, 7.3, 8.0, 37.5, 128.0, 129.0, 1000.0, 1e4,
];

// ===========================================================================
// Special cases
// ===========================================================================

#[test]
fn x_to_the_zero_is_one() {
    // 0^0 = NaN^0 = 1 as IEEE pow, for pow itself; a batch instead shows a
    // NaN cosine (see `batch_nan_and_infinity`).
    let bases = [0.0, -0.0, 1e-45, 1e-40, 1e-3, 0.5, 1.0, 1.5, 1e30];
    for route in routes() {
        assert_exact(route, &bases, 0.0, 1.0, "x^0 = 1");
    }
    for route in routes()
        .into_iter()
        .filter(|r| !matches!(r, Route::Batch(..)))
    {
        assert_exact(
            route,
            &[f32::NAN, f32::INFINITY],
            0.0,
            1.0,
            "NaN^0 = ∞^0 = 1",
        );
    }
}

#[test]
fn zero_to_the_alpha_is_zero_and_one_to_the_alpha_is_one() {
    for route in routes() {
        for alpha in EXPONENTS {
            assert_exact(route, &[0.0, -0.0], alpha, 0.0, "0^α = +0");
            assert_exact(route, &[1.0], alpha, 1.0, "1^α = 1");
        }
    }
}

#[test]
fn subnormal_results_are_zero() {
    // Exact results below 2^-126 (some subnormal, some below 2^-149).
    let cases: [(f32, f32); 8] = [
        (0.5, 127.0),
        (0.5, 150.0),
        (0.5, 126.5),
        (0.25, 70.0),
        (0.9, 1000.0),
        (0.99, 1e4),
        (1e-20, 7.3),
        (1e-40, 1.5),
    ];
    for route in routes() {
        for (x, alpha) in cases {
            assert!(pow_exact(x, alpha) < MIN_NORMAL);
            assert_exact(route, &[x], alpha, 0.0, "subnormal result → +0");
        }
    }
}

/// The x86 status flags of the calling thread's SSE/AVX arithmetic that
/// `f` raised: underflow (`UE`: a tiny, inexact result, i.e. a subnormal
/// or an underflow to 0) and denormal operand (`DE`). Such results and
/// operands are what costs a microcode assist per instruction on x86.
#[cfg(target_arch = "x86_64")]
#[allow(deprecated)] // `_mm_getcsr`/`_mm_setcsr`: still the way to read MXCSR
fn underflow_flags_raised_by(f: impl FnOnce()) -> (bool, bool) {
    use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
    const UE: u32 = 1 << 4;
    const DE: u32 = 1 << 1;
    // SAFETY: SSE is part of x86-64; clearing the sticky exception flags
    // (masks and rounding mode untouched) changes no result.
    unsafe { _mm_setcsr(_mm_getcsr() & !(UE | DE)) };
    f();
    // SAFETY: as above, a read of the status register.
    let csr = unsafe { _mm_getcsr() };
    (csr & UE != 0, csr & DE != 0)
}

/// Results below the normal range become 0 without a slow path on every
/// backend: no instruction of a batch makes a subnormal or an underflow
/// on the way (each would cost a microcode assist; before the fast tier's
/// tables clamped the scaling's exponent, AVX2 fast Phong at α = 37.5 ran
/// 1.7x slower for them). Bases from 0 to 1, tiny ones and negative
/// cosines included (their results underflow for every α here), normal
/// and not themselves subnormal. Through `PowProbe` (`k_s = i_s = 1`, the
/// terms): a kept result just above `2^-125` times a specular power below
/// 1 can still be a subnormal product where the multiply-add does not
/// fuse (SSE2, scalar lanes), which this does not see. Run it in release
/// builds too: there LLVM once moved the scalar lanes' squaring above the
/// select that flushes a base (fixed with a value barrier in
/// `Lane::square_where` for scalars).
#[cfg(target_arch = "x86_64")]
#[test]
fn underflowing_results_take_no_slow_path() {
    // The detector itself: a product of two tiny normals underflows.
    let tiny = std::hint::black_box(1e-30f32);
    let (ue, _) = underflow_flags_raised_by(|| {
        std::hint::black_box(tiny * tiny);
    });
    assert!(ue, "MXCSR's underflow flag did not record an underflow");

    let mut bases: Vec<f32> = (0..=4096).map(|i| i as f32 / 4096.0).collect();
    bases.extend([
        -1.0, -0.5, -1e-20, 1e-30, 1e-20, 1e-10, 1e-5, 1e-3, 0.0625, 0.0973,
    ]);
    let mut probe = PowProbe::new();
    let mut out = vec![0.0f32; bases.len()];
    let mut failures = Vec::new();
    for backend in available_backends("underflow flags") {
        for tier in [PowTier::Accurate, PowTier::Fast] {
            for alpha in [1.5f32, 8.0, 32.0, 37.5, 128.0, 300.5, 1000.0] {
                let (ue, de) = underflow_flags_raised_by(|| {
                    probe.run(backend, tier, alpha, &bases, &mut out).unwrap();
                });
                let case = format!("{} {tier:?} α = {alpha}", backend.name());
                if ue || de {
                    failures.push(format!("{case}: underflow {ue}, denormal operand {de}"));
                }
                // 1e-30^α underflows for every α here.
                let flushed = bases
                    .iter()
                    .zip(&out)
                    .filter(|&(&x, &y)| x > 0.0 && y == 0.0);
                assert!(
                    flushed.count() > 0,
                    "{case}: no positive base's result was flushed"
                );
            }
        }
    }
    assert!(
        failures.is_empty(),
        "subnormals or underflows on the way (a slow path):\n{}",
        failures.join("\n")
    );
}

#[test]
fn subnormal_bases() {
    let bases = [
        1e-40,
        1e-45,
        f32::from_bits(1),
        f32::from_bits(0x007f_ffff),
        3.3e-39,
    ];
    for route in routes() {
        let mut fails = Vec::new();
        for alpha in [0.1, 0.01, 1e-3, 0.5, 0.9] {
            fails.extend(check_all(route, &bases, alpha));
        }
        assert!(fails.is_empty(), "{}", fails.join("\n"));
    }
    // The example of the brief, exactly: (1e-40)^0.1 ≈ 1e-4.
    for route in routes() {
        let got = eval(route, &[1e-40], 0.1)[0];
        assert!(
            (f64::from(got) / 1e-4 - 1.0).abs() < 1e-5,
            "{route}: {got:e}"
        );
    }
}

#[test]
fn nan_and_infinity_on_the_lanes() {
    for route in routes()
        .into_iter()
        .filter(|r| !matches!(r, Route::Batch(..)))
    {
        for alpha in EXPONENTS {
            let got = eval(route, &[f32::NAN, f32::INFINITY], alpha);
            assert!(got[0].is_nan(), "{route}: NaN^{alpha} = {}", got[0]);
            assert_eq!(got[1], f32::INFINITY, "{route}: ∞^{alpha}");
        }
    }
}

/// Exponents past the accurate tier's tables (`α > 2^32`, lane by lane in
/// `f64`) and near them: the special cases hold there too (a NaN base
/// stays NaN, `1^α = 1`, `0^α = 0`) and every result below 1 is 0 or
/// within the tier's bound.
#[test]
fn huge_exponents() {
    let xs = [f32::NAN, 0.0, 1.0, 0.5, 1.0 - f32::EPSILON / 2.0, 1e-30];
    for route in routes() {
        for alpha in [4.0e9, 4_294_967_296.0, 4.3e9, 1e12, 1e30, f32::MAX] {
            let got = eval(route, &xs, alpha);
            assert!(got[0].is_nan(), "{route}: NaN^{alpha} = {}", got[0]);
            assert_eq!(got[1], 0.0, "{route}: 0^{alpha}");
            assert_eq!(got[2], 1.0, "{route}: 1^{alpha}");
            let errors = check_all(route, &xs[3..], alpha);
            assert!(errors.is_empty(), "{route}, α = {alpha}: {errors:?}");
        }
    }
}

/// Through a batch a NaN base gives NaN for every α, 0 included (a NaN
/// cosine must show: the models' special-value rule). A `+∞` base cannot be
/// reached with the probe (`R·V = 2∞ − ∞`); with `N = (0.6, 0, 0.8)`,
/// `L = (1, 0, −0.1)`, `V = (0, 0, ∞)`, `R·V = +∞`: the specular term is
/// then not finite (`+∞` for `α > 0`; NaN for `α = 0`, where the lobe adds
/// `x − x` so that the infinite cosine shows through `x^0 = 1`).
#[test]
fn batch_nan_and_infinity() {
    use shading::batch::{BatchLights, BatchOptions, Directions};
    use shading::{Phong, ShadingModel, Vec3};
    for b in available_backends("pow special values through batches") {
        for tier in [PowTier::Accurate, PowTier::Fast] {
            for alpha in std::iter::once(0.0).chain(EXPONENTS) {
                let got = eval(Route::Batch(b, tier), &[f32::NAN], alpha)[0];
                assert!(
                    got.is_nan(),
                    "{b} {tier:?}: NaN^{alpha} through a batch = {got}"
                );
                let phong = Phong::new(0.0f32, 1.0, alpha).unwrap();
                let lights = BatchLights::per_sample(
                    Directions::Uniform(Vec3::new(1.0, 0.0, -0.1)),
                    0.0,
                    1.0,
                )
                .unwrap();
                let (mut d, mut s) = ([0.0f32; 3], [0.0f32; 3]);
                phong
                    .terms_batch(
                        &Directions::Uniform(Vec3::new(0.6, 0.0, 0.8)),
                        &Directions::Uniform(Vec3::new(0.0, 0.0, f32::INFINITY)),
                        &lights,
                        &mut d,
                        &mut s,
                        BatchOptions {
                            tier,
                            backend: Some(b),
                        },
                    )
                    .unwrap();
                assert!(
                    !s[0].is_finite(),
                    "{b} {tier:?}: (+∞)^{alpha} through a batch = {}",
                    s[0]
                );
            }
        }
    }
}

#[test]
fn bases_above_one() {
    for route in routes() {
        let got = eval(route, &[1.5], 10.0)[0];
        check(route, 1.5, 10.0, got).unwrap();
        let mut fails = Vec::new();
        for (x, alpha) in [
            (1.5f32, 10.0f32),
            (1.0000001, 1e4),
            (1.2, 37.5),
            (2.0, 100.0),
            (1.01, 1000.0),
            (3.0, 7.3),
        ] {
            fails.extend(check_all(route, &[x], alpha));
        }
        assert!(fails.is_empty(), "{}", fails.join("\n"));
    }
}

/// The fast tier outside the domain `[0, 1]`: the docs give its bound as
/// "rel. ≤ 1e-5 where x^α ≥ 2^−20" and say that outside the domain "the
/// same formula runs: accurate while y < 127". Read literally that is
/// relative `1e-5` up to `y = 127`; the fast path's error grows with `y`
/// (a relative error `δ` of `log2 x` is `ln2·|y|·δ` of the result; without
/// FMA the rounding of `y` adds `≈ ln2·|y|·2^-24`), so large `y` exceed it:
/// the docs give 2e-5 there. A case found by the property test, then a
/// scan over `y`.
#[test]
fn fast_tier_above_one() {
    let mut worst = (0.0f64, 0.0f32, 0.0f32, 0.0f64);
    let mut cases = vec![(f32::from_bits(0x3fba_b982), 226.187_84f32)];
    for x in [1.01f32, 1.1, 1.4587862, 1.9] {
        for k in 0..400 {
            let y = 1.0 + f64::from(k) * 0.3; // up to y ≈ 121
            cases.push((x, (y / f64::from(x).log2()) as f32));
        }
    }
    let mut over = Vec::new();
    for route in routes().into_iter().filter(|r| r.tier() == PowTier::Fast) {
        for &(x, alpha) in &cases {
            let exact = pow_exact(x, alpha);
            let got = eval(route, &[x], alpha)[0];
            let rel = (f64::from(got) - exact).abs() / exact;
            let y = f64::from(alpha) * f64::from(x).log2();
            if rel > worst.0 {
                worst = (rel, x, alpha, y);
            }
            // Outside [0, 1] the documented fast-tier bound is 2e-5 (it
            // grows with y through the f32 rounding of y; `shading::pow`).
            if rel > 2e-5 {
                over.push(format!(
                    "{route}: {x:e} ({:#010x})^{alpha} (y = {y:.2}) = {exact:e}, got {got:e}: relative {rel:.3e}",
                    x.to_bits()
                ));
            }
        }
    }
    println!(
        "fast tier above 1: worst relative error {:.3e} at {}^{} (y = {:.2})",
        worst.0, worst.1, worst.2, worst.3
    );
    assert!(
        over.is_empty(),
        "fast tier beyond relative 2e-5 outside [0, 1] ({} cases):\n{}",
        over.len(),
        over[..over.len().min(12)].join("\n")
    );
}

/// Outside the domain (`x > 1`): finite and within the tier's bound below
/// `f32::MAX`, or `+∞` on the fast polynomial path from `y ≥ 127`; `+∞`
/// past the overflow (`shading::pow`), `y = α·log2 x`.
#[test]
fn overflow_beyond_y_127_is_infinite_as_documented() {
    let mut violations = Vec::new();
    for route in routes() {
        // y = 126.9: finite and accurate.
        let alpha_below = 126.9 / 1.5f64.log2();
        let got = eval(route, &[1.5], alpha_below as f32)[0];
        check(route, 1.5, alpha_below as f32, got).unwrap();
        // y = 127.5 (1.5^α, and x^128 for an integral α): finite, below
        // f32::MAX. Documented: the value within the tier's bound (+∞ only
        // past the largest finite result).
        let alpha = (127.5 / 1.5f64.log2()) as f32;
        let x128 = (2f64.powf(127.5 / 128.0)) as f32;
        for (x, a) in [(1.5f32, alpha), (x128, 128.0)] {
            let got = eval(route, &[x], a)[0];
            if check(route, x, a, got).is_err() {
                violations.push(format!(
                    "{route}: {x}^{a} (y = {:.3}) = {got:e}, documented within the tier's bound",
                    f64::from(a) * f64::from(x).log2()
                ));
            }
        }
        // y ≥ 128: +∞ everywhere.
        assert_eq!(eval(route, &[1.5], 300.0)[0], f32::INFINITY, "{route}");
    }
    assert!(
        violations.is_empty(),
        "documented finite results up to f32::MAX violated:\n{}",
        violations.join("\n")
    );
}

/// Bases in the top binade (`x ≥ MAX/√2`, where `x·√2` overflows) with
/// small exponents, whose results are finite: every portable route within
/// its tier. (The batch probe cannot reach these bases, its `2x`
/// overflows; the AVX-512 lanes, where fuzzing found `+∞` for `x^α ≈ 1`,
/// are compared with the portable ones in `src/simd/avx512.rs`, and the
/// fuzz input is replayed by `tests/fuzz_regressions.rs`.)
#[test]
fn top_binade_bases_with_small_exponents() {
    let bases = [
        f32::MAX,
        f32::from_bits(f32::MAX.to_bits() - 1),
        2f32.powi(127),
        f32::from_bits((f32::MAX / core::f32::consts::SQRT_2).to_bits() + 1),
        1.7e38,
    ];
    let portable = routes()
        .into_iter()
        .filter(|r| !matches!(r, Route::Batch(..)));
    for route in portable {
        let mut fails = Vec::new();
        for alpha in [f32::from_bits(1), 1e-3, 0.1, 0.5] {
            fails.extend(check_all(route, &bases, alpha));
        }
        assert!(fails.is_empty(), "{}", fails.join("\n"));
    }
}

/// `Real::CENTRED_SPLIT` (where `frexp_centered` halves the mantissa) is
/// the least mantissa whose rounded product with `√2` reaches 2.
#[test]
fn centred_split_is_the_rounding_boundary_of_x_sqrt2() {
    use shading::Real;
    let split = <f32 as Real>::CENTRED_SPLIT;
    let below = f32::from_bits(split.to_bits() - 1);
    assert!(split * core::f32::consts::SQRT_2 >= 2.0);
    assert!(below * core::f32::consts::SQRT_2 < 2.0);
    let split = <f64 as Real>::CENTRED_SPLIT;
    let below = f64::from_bits(split.to_bits() - 1);
    assert!(split * core::f64::consts::SQRT_2 >= 2.0);
    assert!(below * core::f64::consts::SQRT_2 < 2.0);
}

/// `frexp_centered` on the portable lanes against its definition, computed
/// apart: `e = floor(log2(x·√2))` of the `f32`-rounded product, formed on
/// `x` scaled by an exact power of two where it would be subnormal or
/// overflow (the same rounding, scaled).
#[test]
fn frexp_centered_matches_its_definition() {
    let mut rng = TestRng::new(7);
    let mut xs: Vec<f32> = (0..20_000)
        .map(|_| f32::from_bits(rng.below(0x7f80_0000) as u32))
        .filter(|x| *x > 0.0)
        .collect();
    xs.extend([f32::MAX, f32::MIN_POSITIVE, f32::from_bits(1), 1.0, 0.5]);
    for &x in &xs {
        let scale: f32 = if x < f32::MIN_POSITIVE {
            2f32.powi(25)
        } else if x >= f32::MAX / 2.0 {
            0.5
        } else {
            1.0
        };
        let product = f64::from((x * scale) * core::f32::consts::SQRT_2) / f64::from(scale);
        let want_e = product.log2().floor();
        let want_m = f64::from(x) / want_e.exp2();
        let (e, m) = <F32x4 as Lane>::splat(x).frexp_centered();
        let (mut es, mut ms) = ([0.0f32; 4], [0.0f32; 4]);
        e.store(&mut es);
        m.store(&mut ms);
        assert_eq!(
            (f64::from(es[0]), f64::from(ms[0])),
            (want_e, want_m),
            "{x:e} ({:#010x})",
            x.to_bits()
        );
    }
}

// ===========================================================================
// Integral exponents: repeated squaring
// ===========================================================================

/// `(α−1)·2^-24`, the documented relative bound of repeated squaring.
fn squaring_bound(alpha: f32) -> f64 {
    (f64::from(alpha) - 1.0) * U
}

fn check_squaring(route: Route, xs: &[f32], alpha: f32) -> Vec<String> {
    let got = eval(route, xs, alpha);
    let mut fails = Vec::new();
    for (&x, &g) in xs.iter().zip(&got) {
        let exact = pow_exact(x, alpha);
        if exact < MIN_NORMAL {
            if g != 0.0 {
                fails.push(format!(
                    "{route}: {x:e}^{alpha} = {exact:e} < 2^-126, got {g:e}"
                ));
            }
            continue;
        }
        if exact < SQUARING_FLUSH_EDGE && g == 0.0 {
            continue;
        }
        let rel = (f64::from(g) - exact).abs() / exact;
        if rel > squaring_bound(alpha) {
            fails.push(format!(
                "{route}: {x:e} ({:#010x})^{alpha} = {exact:e}, got {g:e}: relative error {rel:e} > (α−1)·2^-24 = {:e}",
                x.to_bits(),
                squaring_bound(alpha)
            ));
        }
    }
    fails
}

fn squaring_routes() -> Vec<Route> {
    let mut r: Vec<Route> = [1, 4, 8, 16].map(Route::Fast).to_vec();
    for b in available_backends("repeated squaring through batches") {
        r.push(Route::Batch(b, PowTier::Fast));
    }
    r
}

#[test]
fn integral_exponents_by_repeated_squaring() {
    let mut rng = TestRng::new(8);
    // Powers of two (squarings only) and other integers (squarings and
    // products of them: the binary method's other branch).
    for alpha in [
        8.0f32, 16.0, 32.0, 64.0, 128.0, 3.0, 5.0, 6.0, 7.0, 12.0, 100.0, 127.0,
    ] {
        // Bases whose powers are normal, spread over the whole range.
        let lo = 2f64.powf(-125.0 / f64::from(alpha));
        let xs: Vec<f32> = (0..4096)
            .map(|i| match i % 4 {
                0 => rng.range(lo, 1.0) as f32,
                1 => (1.0 - rng.f64() * 1e-3) as f32,
                2 => (lo * (1.0 + rng.f64() * 0.01)) as f32,
                _ => f32::from_bits(0x3f80_0000 - rng.below(1 << 16) as u32),
            })
            .collect();
        for route in squaring_routes() {
            let fails = check_squaring(route, &xs, alpha);
            assert!(
                fails.is_empty(),
                "{} failures:\n{}",
                fails.len(),
                fails[..fails.len().min(10)].join("\n")
            );
        }
    }
}

/// Bases around the flush edge: `x^n` below `2^-126` is `+0`; from
/// `1.04·2^-126` up (the documented edge of the base's flush) the result is
/// kept and within the squaring bound; in between either (the docs allow
/// the flush there). The bases straddle both edges.
#[test]
fn repeated_squaring_flush_edge() {
    let mut fails = Vec::new();
    for alpha in [2.0f32, 8.0, 16.0, 32.0, 64.0, 128.0, 3.0, 6.0, 100.0, 127.0] {
        let n = f64::from(alpha);
        let mut xs = Vec::new();
        // The bases around 2^(-126/n) and around the kept edge.
        for edge in [2f64.powf(-126.0 / n), (1.04f64 * MIN_NORMAL).powf(1.0 / n)] {
            let mid = (edge as f32).to_bits();
            xs.extend((mid - 40..mid + 40).map(f32::from_bits));
        }
        assert!(xs
            .iter()
            .any(|&x| pow_exact(x, alpha) >= SQUARING_FLUSH_EDGE));
        assert!(xs.iter().any(|&x| pow_exact(x, alpha) < MIN_NORMAL));
        for route in squaring_routes() {
            fails.extend(check_squaring(route, &xs, alpha));
        }
    }
    assert!(
        fails.is_empty(),
        "{} failures:\n{}",
        fails.len(),
        fails[..fails.len().min(12)].join("\n")
    );
}

// ===========================================================================
// f64 lanes
// ===========================================================================

fn f64_lanes<L: Lane<Scalar = f64>>(x: f64, alpha: f64) -> (f64, f64) {
    let mut a = vec![0.0; L::LANES];
    let mut f = vec![0.0; L::LANES];
    L::splat(x).pow_accurate(alpha).store(&mut a);
    FastPow::new(alpha).pow(L::splat(x), alpha).store(&mut f);
    (a[0], f[0])
}

/// The `f64` tiers: accurate is `powf` per lane (≤ 1 ULP), results below
/// `2^-1022` flushed; fast relative `2e-8`.
#[test]
fn f64_lanes_special_cases_and_bounds() {
    let mut rng = TestRng::new(64);
    for _ in 0..2000 {
        let x = rng.f64();
        let alpha = rng.range(0.0, 200.0);
        for (acc, fast) in [
            f64_lanes::<f64>(x, alpha),
            f64_lanes::<F64x2>(x, alpha),
            f64_lanes::<F64x4>(x, alpha),
            f64_lanes::<F64x8>(x, alpha),
        ] {
            let exact = x.powf(alpha);
            if exact < f64::MIN_POSITIVE {
                assert_eq!((acc, fast), (0.0, 0.0), "{x}^{alpha}");
                continue;
            }
            assert!(
                (acc - exact).abs() <= 2.0 * U64 * exact,
                "accurate {x}^{alpha}: {acc} vs {exact}"
            );
            assert!(
                (fast - exact).abs() <= 2e-8 * exact,
                "fast {x}^{alpha}: {fast} vs {exact}"
            );
        }
    }
    for alpha in [0.0, 0.5, 37.5, 1e4] {
        let (a, f) = f64_lanes::<F64x4>(1.0, alpha);
        assert_eq!((a, f), (1.0, 1.0));
        if alpha > 0.0 {
            assert_eq!(f64_lanes::<F64x4>(0.0, alpha), (0.0, 0.0));
            let (a, f) = f64_lanes::<F64x4>(f64::NAN, alpha);
            assert!(a.is_nan() && f.is_nan());
            assert_eq!(
                f64_lanes::<F64x4>(f64::INFINITY, alpha),
                (f64::INFINITY, f64::INFINITY)
            );
        } else {
            assert_eq!(f64_lanes::<F64x8>(0.0, 0.0), (1.0, 1.0));
            assert_eq!(f64_lanes::<F64x8>(f64::NAN, 0.0), (1.0, 1.0));
        }
    }
    let (a, f) = f64_lanes::<F64x2>(1e-310, 0.1);
    let exact = 1e-310f64.powf(0.1);
    assert!((a - exact).abs() <= 2.0 * U64 * exact && (f - exact).abs() <= 2e-8 * exact);
}

// ===========================================================================
// Property tests
// ===========================================================================

/// Bases: uniform in [0, 1], uniform over the bit patterns of [0, 1]
/// (subnormals and tiny values as often as large ones), near 1, and a few
/// above 1.
fn base() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => 0.0f32..=1.0,
        4 => (0u32..=0x3f80_0000).prop_map(f32::from_bits),
        2 => (0u32..1 << 16).prop_map(|k| f32::from_bits(0x3f80_0000 - k)),
        1 => 1.0f32..1.5,
    ]
}

/// Exponents in (0, 10⁴]: log-uniform, integral up to 128 (the squaring
/// path), and small.
fn exponent() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => (-4.0f64..4.0).prop_map(|e| 10f64.powf(e) as f32),
        2 => (1u32..=128).prop_map(|n| n as f32),
        1 => (0.0f32..1.0).prop_filter("α > 0", |a| *a > 0.0),
        1 => Just(1e4f32),
    ]
}

proptest! {
    #[test]
    fn proptest_tiers_on_every_route(
        xs in proptest::collection::vec(base(), 1..40),
        alpha in exponent(),
    ) {
        // Bases above 1 only where the result stays below 2^126, and only
        // for the accurate tier: the fast tier's bound is documented for the
        // domain [0, 1] (outside it see `fast_tier_above_one`).
        let xs: Vec<f32> = xs
            .into_iter()
            .filter(|&x| x <= 1.0 || f64::from(alpha) * f64::from(x).log2() < 126.0)
            .collect();
        let in_domain: Vec<f32> = xs.iter().copied().filter(|&x| x <= 1.0).collect();
        for route in routes() {
            let xs = if route.tier() == PowTier::Fast { &in_domain } else { &xs };
            let fails = check_all(route, xs, alpha);
            prop_assert!(fails.is_empty(), "{}", fails.join("\n"));
        }
    }
}

/// `pow::ScaledTablePow` (the fast tier's tables with the sixteenths'
/// factors multiplied by one light's specular power `s`): its lobe
/// `s·max(x, 0)^α + a` against the `f64` oracle, on scalar and `F32x16`
/// lanes. Bound: the tier's for `x^α` (relative `1e-5` where `x^α ≥
/// 2^-20`, absolute `1e-11` below), times `s`, plus a relative `2^-24` for
/// the scaled factor and half an ULP of the sum. Exactly: `1^α` gives
/// `RN(s + a)`; a gated-off lane, a base `≤ 0` and a result flushed to 0
/// give `a`; NaN gives NaN. `new` refuses the powers it cannot scale
/// within `2^-24` (above `f32::MAX/2`, subnormal, NaN, infinite).
#[test]
fn scaled_table_lobe_against_the_oracle() {
    use shading::pow::ScaledTablePow;
    for refused in [f32::MAX, 0.6 * f32::MAX, 1e-40, f32::NAN, f32::INFINITY] {
        assert!(ScaledTablePow::new(refused).is_none(), "{refused:e}");
    }
    for taken in [0.0, -0.0, f32::MIN_POSITIVE, 0.5 * f32::MAX, 1.0] {
        assert!(ScaledTablePow::new(taken).is_some(), "{taken:e}");
    }
    // In [−0.1, 1]: above 1 the tier's error grows with `y` (`shading::pow`).
    let bases: Vec<f32> = (0..=3300)
        .map(|i| (i as f32 / 3000.0 - 0.1).min(1.0))
        .chain([0.0, -0.0, 1.0, f32::MIN_POSITIVE, 1e-40, 0.999_999_9])
        .collect();
    for alpha in [0.5f32, 1.0, 3.3, 37.5, 1000.0] {
        for s in [0.0f32, 0.7, 1e-30, 3.0e37, 0.5 * f32::MAX] {
            let pow = ScaledTablePow::new(s).unwrap();
            for addend in [0.0f32, 0.25] {
                for &x in &bases {
                    let case = format!("s = {s:e}, α = {alpha}, a = {addend}, x = {x:e}");
                    let got = pow.gated_lobe_plus(x, alpha, true, false, s, addend);
                    let mut lanes = [0.0f32; 16];
                    pow.gated_lobe_plus(
                        F32x16::splat(x),
                        alpha,
                        F32x16::splat(1.0).not_le(F32x16::splat(0.0)),
                        false,
                        F32x16::splat(s),
                        F32x16::splat(addend),
                    )
                    .store(&mut lanes);
                    assert!(
                        lanes.iter().all(|l| l.to_bits() == got.to_bits()),
                        "{case}: F32x16 {lanes:?}, scalar {got:e}"
                    );
                    let off = pow.gated_lobe_plus(x, alpha, false, false, s, addend);
                    assert_eq!(off.to_bits(), addend.to_bits(), "{case}: gated off");
                    if x <= 0.0 {
                        assert_eq!(got.to_bits(), addend.to_bits(), "{case}: base ≤ 0");
                        continue;
                    }
                    if x == 1.0 {
                        assert_eq!(got.to_bits(), (s + addend).to_bits(), "{case}: 1^α");
                    }
                    let power = f64::from(x).powf(f64::from(alpha));
                    let (s64, a64) = (f64::from(s), f64::from(addend));
                    let exact = s64 * power + a64;
                    let allowed = if power >= 2f64.powi(-20) {
                        1e-5 * power
                    } else {
                        1e-11
                    };
                    let bound = s64 * (allowed + 2.0 * U * power) + U * exact.abs() + 1e-45;
                    let error = (f64::from(got) - exact).abs();
                    assert!(error <= bound, "{case}: got {got:e}, exact {exact:e}");
                }
            }
            let nan = pow.gated_lobe_plus(f32::NAN, alpha, true, false, s, 0.25);
            assert!(
                nan.is_nan(),
                "s = {s:e}, α = {alpha}: NaN base gave {nan:e}"
            );
        }
    }
}
