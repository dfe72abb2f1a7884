//! Tests of `shading::sampling`.
//!
//! - **χ² goodness of fit** of every sampler against its density, as
//!   pbrt-v4 (`bsdfs_test.cpp`) and Mitsuba 3 (`chi2.py`) do: 10⁶ samples
//!   per test, a (θ, φ) histogram, expected counts from the density
//!   integrated per cell, cells with expected count < 5 pooled, significance
//!   0.01 with Šidák correction over each family; 5 incident directions per
//!   configuration and exponents 0, 1, 10, 100, 1000; a sample in a cell of
//!   zero density fails. A failure prints the worst cells.
//! - **Energy**: the Monte Carlo albedo (mean weight) is `< 1.01` for
//!   energy-conserving parameters (pbrt's 16 384 samples × 10 views) and
//!   agrees with `verify::directional_albedo` within its standard error.
//! - **Consistency**: weight = `f·cos/pdf` (1e-5 relative in `f64`, 1e-2 in
//!   `f32`), value and density bit for bit with `Brdf::eval` and `pdf`,
//!   densities integrate to their documented totals, inverse maps round-trip,
//!   no NaN anywhere.
//! - **Batches** on every backend against the scalar path, lane by lane.
//! - **sin/cos** polynomial error bounds.
//!
//! Everything uses fixed seeds. The p-value tables are printed; see them with
//! `cargo test --release --test sampling -- --nocapture`.

mod sampling_common;

use std::f64::consts::{PI, TAU};
use std::fmt::Write as _;

use sampling_common::*;
use shading::batch::{BatchOptions, Directions, SoaSlices};
use shading::sampling::{
    exponent_to_roughness, roughness_to_exponent, sin_cos_turns, BlinnPhongLobe, CosineLobe, Lobe,
    LobeSampler, PhongLobe, SampleBrdf, SampleOutput,
};
use shading::simd::Backend;
use shading::verify::directional_albedo;
use shading::wide::{F32x16, F32x4, F32x8, F64x2, F64x4, F64x8};
use shading::{
    reflect, BlinnPhongBrdf, BlinnPhongNormalization, Brdf, DVec3, EnergyPolicy, Error, Frame,
    LambertBrdf, ModifiedPhongBrdf, PowTier, Real, Vec3, Vec3A, Vector3,
};

const SAMPLES: usize = 1_000_000;
const RES_THETA: usize = 48;
const RES_PHI: usize = 96;
const ALPHA: f64 = 0.01;
const EXPONENTS: [f64; 5] = [0.0, 1.0, 10.0, 100.0, 1000.0];

// ===========================================================================
// Shared set-up
// ===========================================================================

/// The 5 incident geometries `(N, V)`: normals in every octant (and on the
/// `z = 0` seam of the frame construction), `θ_V` = 0°, 30°, 60°, 80°, 88°.
fn geometries() -> Vec<(String, DVec3, DVec3)> {
    let normals = [
        DVec3::Z,
        DVec3::new(1.0, 2.0, 2.0) / 3.0,
        -DVec3::Z,
        DVec3::new(-0.3, 0.1, -0.9).normalize(),
        DVec3::new(0.8, -0.6, 0.0),
    ];
    let thetas = [0.0f64, 30.0, 60.0, 80.0, 88.0];
    let phis = [0.3, 1.7, 2.9, 4.4, 5.8];
    normals
        .iter()
        .zip(thetas.iter().zip(phis))
        .map(|(&n, (&t, p))| {
            let v = Frame::from_normal(n).direction(t.to_radians(), p);
            (format!("θ_V = {t:2}°"), n, v)
        })
        .collect()
}

/// `θ_max` of a lobe's histogram: where the lobe has lost all but ~e⁻¹⁸ of
/// its mass (Phong: `P(α > t) ≈ exp(−(n+1)t²/2)`; Blinn-Phong's `L` strays
/// at most twice as far from `R` as `H` from `N`).
fn theta_max_phong(n: f64) -> f64 {
    (6.0 / (n + 1.0).sqrt()).min(PI)
}

fn theta_max_blinn(n: f64) -> f64 {
    (12.0 / (n + 2.0).sqrt()).min(PI)
}

/// The `[u₁, u₂]` stream of a test.
fn uniforms(seed: u64) -> impl Iterator<Item = [f64; 2]> {
    let mut rng = Rng::new(seed);
    (0..SAMPLES).map(move |_| [rng.f64(), rng.f64()])
}

fn seed(parts: &[u64]) -> u64 {
    parts
        .iter()
        .fold(0x5eed_u64, |h, &p| h.wrapping_mul(0x100_0000_01b3) ^ p)
}

fn to_f32(v: DVec3) -> Vec3 {
    v.as_vec3()
}

fn to_f64(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

fn angle(a: DVec3, b: DVec3) -> f64 {
    // atan2 form: accurate for tiny angles.
    a.cross(b).length().atan2(a.dot(b))
}

/// Runs `configurations` on two threads (the test machine's cores).
fn par_map<C: Sync, R: Send>(configurations: &[C], f: impl Fn(&C) -> R + Sync) -> Vec<R> {
    let mut out: Vec<Option<R>> = Vec::new();
    out.resize_with(configurations.len(), || None);
    let chunks: Vec<(usize, &C)> = configurations.iter().enumerate().collect();
    std::thread::scope(|scope| {
        let (even, odd): (Vec<_>, Vec<_>) = chunks.iter().partition(|(i, _)| i % 2 == 0);
        let f = &f;
        let a = scope.spawn(move || even.iter().map(|(i, c)| (*i, f(c))).collect::<Vec<_>>());
        let b = scope.spawn(move || odd.iter().map(|(i, c)| (*i, f(c))).collect::<Vec<_>>());
        for (i, r) in a.join().unwrap().into_iter().chain(b.join().unwrap()) {
            out[i] = Some(r);
        }
    });
    out.into_iter().map(Option::unwrap).collect()
}

// ===========================================================================
// The chi-square distribution itself
// ===========================================================================

#[test]
#[allow(clippy::excessive_precision)]
fn chi_square_distribution_matches_known_values() {
    // Reference values: mpmath `gammainc(k/2, x/2, inf, regularized=True)`, 30 digits.
    let cases = [
        (6.634896601021214, 1.0, 0.010000000000000009),
        (23.209251158954356, 10.0, 0.010000000000000014),
        (135.80672317102676, 100.0, 0.010000000000000031),
        (2.0, 2.0, 0.36787944117144232),
        (1000.0, 1000.0, 0.49405285382923964),
        (5100.0, 5000.0, 0.15863934861940395),
        (4700.0, 5000.0, 0.99887653861620062),
        (0.5, 3.0, 0.91889141165467586),
        (40.0, 3.0, 1.0655090334255861e-8),
        (300.0, 200.0, 5.9245403354839158e-6),
    ];
    for (x, k, expected) in cases {
        let got = chi2_survival(x, k);
        assert!(
            (got - expected).abs() <= 1e-9 * expected,
            "P(χ²_{k} ≥ {x}) = {got}, expected {expected}"
        );
    }
    for x in [0.1, 1.0, 7.5, 30.0] {
        assert!((gamma_q(1.0, x) - (-x).exp()).abs() < 1e-14);
    }
    assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
    assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-13);
    assert!((sidak(0.01, 1) - 0.01).abs() < 1e-15);
    assert!((sidak(0.01, 25) - 4.0194e-4).abs() < 1e-7);
}

// ===========================================================================
// χ² goodness of fit
// ===========================================================================

#[test]
fn chi2_cosine_lobe() {
    let geometries = geometries();
    let results = par_map(&geometries, |(name, n, v)| {
        let (n, v) = (*n, *v);
        let h = Histogram::new(n, PI, RES_THETA, RES_PHI);
        let samples =
            uniforms(seed(&[1, n.x.to_bits()])).map(|u| CosineLobe.sample(n, v, u).map(|s| s.l));
        chi2_test(
            format!("cosine lobe, N = {n:.2}, {name}"),
            &h,
            samples,
            &|l| CosineLobe.pdf(n, v, l),
        )
    });
    assert_family("cosine lobe", &results, ALPHA);
}

#[test]
fn chi2_phong_lobe() {
    let configurations: Vec<_> = EXPONENTS
        .iter()
        .flat_map(|&e| geometries().into_iter().map(move |g| (e, g)))
        .collect();
    let results = par_map(&configurations, |(e, (name, n, v))| {
        let (e, n, v) = (*e, *n, *v);
        let lobe = PhongLobe::new(e).unwrap();
        let h = Histogram::new(reflect(v, n), theta_max_phong(e), RES_THETA, RES_PHI);
        let samples = uniforms(seed(&[2, e.to_bits(), v.x.to_bits()]))
            .map(|u| lobe.sample(n, v, u).map(|s| s.l));
        chi2_test(format!("Phong lobe n = {e}, {name}"), &h, samples, &|l| {
            lobe.pdf(n, v, l)
        })
    });
    assert_family("Phong lobe", &results, ALPHA);
}

#[test]
fn chi2_blinn_phong_lobe() {
    let configurations: Vec<_> = EXPONENTS
        .iter()
        .flat_map(|&e| geometries().into_iter().map(move |g| (e, g)))
        .collect();
    let results = par_map(&configurations, |(e, (name, n, v))| {
        let (e, n, v) = (*e, *n, *v);
        let lobe = BlinnPhongLobe::new(e).unwrap();
        let h = Histogram::new(reflect(v, n), theta_max_blinn(e), RES_THETA, RES_PHI);
        let samples = uniforms(seed(&[3, e.to_bits(), v.x.to_bits()]))
            .map(|u| lobe.sample(n, v, u).map(|s| s.l));
        chi2_test(
            format!("Blinn-Phong lobe n = {e}, {name}"),
            &h,
            samples,
            &|l| lobe.pdf(n, v, l),
        )
    });
    assert_family("Blinn-Phong lobe", &results, ALPHA);
}

#[derive(Clone, Copy, Debug)]
enum Material {
    Phong(f64, f64, f64),
    Blinn(f64, f64, f64, BlinnPhongNormalization),
}

impl Material {
    fn name(&self) -> String {
        match *self {
            Material::Phong(d, s, n) => format!("Phong k_d = {d}, k_s = {s}, n = {n}"),
            Material::Blinn(d, s, n, norm) => format!("Blinn-Phong {norm:?} {d}/{s}, n = {n}"),
        }
    }
}

/// Calls `f` with the material as a concrete `SampleBrdf<f64>`.
macro_rules! with_material {
    ($m:expr, |$b:ident| $body:expr) => {
        match $m {
            Material::Phong(d, s, n) => {
                let $b = ModifiedPhongBrdf::new(d, s, n).unwrap();
                $body
            }
            Material::Blinn(d, s, n, norm) => {
                let $b = BlinnPhongBrdf::new(d, s, n, norm).unwrap();
                $body
            }
        }
    };
}

#[test]
fn chi2_materials() {
    let mut materials = Vec::new();
    for n in [1.0, 10.0, 100.0] {
        materials.push(Material::Phong(0.3, 0.6, n));
        materials.push(Material::Blinn(0.3, 0.6, n, BlinnPhongNormalization::Exact));
    }
    materials.push(Material::Blinn(
        0.3,
        0.6,
        20.0,
        BlinnPhongNormalization::Popular,
    ));
    materials.push(Material::Phong(0.0, 0.0, 10.0)); // all weights 0, cosine lobe
    let configurations: Vec<_> = materials
        .iter()
        .flat_map(|&m| geometries().into_iter().map(move |g| (m, g)))
        .collect();
    let results = par_map(&configurations, |(m, (name, n, v))| {
        let (n, v) = (*n, *v);
        with_material!(*m, |brdf| {
            let h = Histogram::new(n, PI, RES_THETA, RES_PHI);
            let samples = uniforms(seed(&[4, v.x.to_bits(), brdf.exponent().to_bits()]))
                .map(|u| brdf.sample(n, v, u).map(|s| s.l));
            chi2_test(format!("{}, {name}", m.name()), &h, samples, &|l| {
                brdf.pdf(n, v, l)
            })
        })
    });
    assert_family("materials (mixtures)", &results, ALPHA);
}

/// The `f32` batch path on the best backend: its directions against the
/// `f64` density of the same parameters.
#[test]
fn chi2_batch_f32() {
    let configurations: Vec<_> = [
        Material::Phong(0.25, 0.5, 100.0),
        Material::Blinn(0.0, 1.0, 1000.0, BlinnPhongNormalization::Exact),
    ]
    .iter()
    .flat_map(|&m| geometries().into_iter().map(move |g| (m, g)))
    .collect();
    let results = par_map(&configurations, |(m, (name, n, v))| {
        let (n32, v32) = (to_f32(*n), to_f32(*v));
        // The f64 density at the f32 inputs, exactly widened.
        let (n, v) = (to_f64(n32), to_f64(v32));
        let mut rng = Rng::new(seed(&[5, v.x.to_bits()]));
        let u1: Vec<f32> = (0..SAMPLES).map(|_| rng.f32()).collect();
        let u2: Vec<f32> = (0..SAMPLES).map(|_| rng.f32()).collect();
        let mut out = vec![vec![0.0f32; SAMPLES]; 5];
        let [x, y, z, pdf, weight] = &mut out[..] else {
            unreachable!()
        };
        let output = SampleOutput {
            x,
            y,
            z,
            pdf,
            weight,
        };
        let (normals, view) = (Directions::Uniform(n32), Directions::Uniform(v32));
        let options = BatchOptions::default();
        let axis = match *m {
            Material::Phong(d, s, e) => {
                let b = ModifiedPhongBrdf::new(d as f32, s as f32, e as f32).unwrap();
                b.sample_batch(&normals, &view, &u1, &u2, output, options)
                    .unwrap();
                n
            }
            Material::Blinn(d, s, e, norm) => {
                let b = BlinnPhongBrdf::new(d as f32, s as f32, e as f32, norm).unwrap();
                b.sample_batch(&normals, &view, &u1, &u2, output, options)
                    .unwrap();
                reflect(v, n)
            }
        };
        let samples = (0..SAMPLES).map(|i| {
            (out[3][i] > 0.0).then(|| {
                DVec3::new(out[0][i] as f64, out[1][i] as f64, out[2][i] as f64).normalize()
            })
        });
        let theta_max = match *m {
            Material::Phong(..) => PI,
            Material::Blinn(_, _, e, _) => theta_max_blinn(e),
        };
        let h = Histogram::new(axis, theta_max, RES_THETA, RES_PHI);
        // The f64 density; at the horizon, where the f32 direction may be
        // above and its widened copy on or below, a token positive value.
        let (n, v) = (n.normalize(), v.normalize());
        with_material!(*m, |brdf| chi2_test(
            format!("f32 batch on {}: {}, {name}", Backend::best(), m.name()),
            &h,
            samples,
            &|l| {
                let p = brdf.pdf(n, v, l);
                if p == 0.0 && n.dot(l) > -1e-6 && n.dot(l) <= 0.0 {
                    1e-300
                } else {
                    p
                }
            }
        ))
    });
    assert_family("f32 batches", &results, ALPHA);
}

// ===========================================================================
// Densities integrate to their documented totals
// ===========================================================================

#[test]
fn densities_integrate_to_their_totals() {
    let tolerance = 1e-10;
    let n = DVec3::new(0.0, 0.6, 0.8);
    // Cosine lobe: 1, for any V (ignored).
    let h = Histogram::new(n, PI, 24, 48);
    let (_, total) = h.probabilities(&|l| CosineLobe.pdf(n, -n, l), tolerance);
    assert!((total - 1.0).abs() < 1e-7, "cosine lobe: ∫p = {total}");
    for e in EXPONENTS.into_iter().chain([3.5, 1e4]) {
        // At normal incidence: Phong 1, Blinn-Phong 1 − 2^(−(n+2)/2).
        let phong = PhongLobe::new(e).unwrap();
        let h = Histogram::new(n, theta_max_phong(e), 24, 48);
        let (_, total) = h.probabilities(&|l| phong.pdf(n, n, l), tolerance);
        assert!((total - 1.0).abs() < 1e-7, "Phong n = {e}: ∫p = {total}");
        let blinn = BlinnPhongLobe::new(e).unwrap();
        let h = Histogram::new(n, theta_max_blinn(e), 24, 48);
        let (_, total) = h.probabilities(&|l| blinn.pdf(n, n, l), tolerance);
        let expected = 1.0 - (-(e + 2.0) / 2.0).exp2();
        assert!(
            (total - expected).abs() < 1e-7,
            "Blinn-Phong n = {e}: ∫p = {total}, expected {expected}"
        );
        // A mixture: (1 − p_s)·1 + p_s·(the lobe's total).
        let brdf = ModifiedPhongBrdf::new(0.2, 0.6, e).unwrap();
        let h = Histogram::new(n, PI, 24, 48);
        let (_, total) = h.probabilities(&|l| brdf.pdf(n, n, l), tolerance);
        assert!(
            (total - 1.0).abs() < 1e-6,
            "Phong mixture n = {e}: ∫p = {total}"
        );
    }
    // Elsewhere the total is the probability of a sample, checked against
    // the sampler itself (4 binomial standard errors).
    for (name, n, v) in geometries() {
        for e in [1.0, 100.0] {
            let lobe = BlinnPhongLobe::new(e).unwrap();
            let h = Histogram::new(reflect(v, n), theta_max_blinn(e), 24, 48);
            let (_, total) = h.probabilities(&|l| lobe.pdf(n, v, l), tolerance);
            let k = 200_000;
            let mut rng = Rng::new(7);
            let hits = (0..k)
                .filter(|_| lobe.sample(n, v, [rng.f64(), rng.f64()]).is_some())
                .count() as f64;
            let p = hits / k as f64;
            let se = (total * (1.0 - total) / k as f64).sqrt();
            assert!(
                (p - total).abs() <= 4.0 * se + 1e-6,
                "Blinn-Phong n = {e}, {name}: ∫p = {total}, sampled fraction {p}"
            );
        }
    }
}

// ===========================================================================
// Energy
// ===========================================================================

/// A material's weight for `(N, V, u)`.
type WeightFn = Box<dyn Fn(DVec3, DVec3, [f64; 2]) -> f64 + Sync>;
/// A material's quadrature albedo and its error estimate for `(N, V)`.
type AlbedoFn = Box<dyn Fn(DVec3, DVec3) -> (f64, f64) + Sync>;

fn energy_materials() -> Vec<(String, WeightFn, AlbedoFn)> {
    type Sampler = WeightFn;
    type Quad = AlbedoFn;
    fn entry<B: SampleBrdf<f64> + Sync + 'static>(name: String, b: B) -> (String, Sampler, Quad) {
        (
            name,
            Box::new(move |n, v, u| b.sample(n, v, u).map_or(0.0, |s| s.weight)),
            Box::new(move |n, v| {
                let a = directional_albedo(&b, n, v, 1e-7);
                (a.value, a.error)
            }),
        )
    }
    let mut out = vec![entry(
        "Lambert k_d = 1".into(),
        LambertBrdf::new(1.0).unwrap(),
    )];
    for e in EXPONENTS {
        out.push(entry(
            format!("Phong 0.5/0.5 n = {e}"),
            ModifiedPhongBrdf::new(0.5, 0.5, e).unwrap(),
        ));
    }
    for e in [1.0, 100.0] {
        out.push(entry(
            format!("Phong 0/1 n = {e}"),
            ModifiedPhongBrdf::new(0.0, 1.0, e).unwrap(),
        ));
    }
    for e in [1.0, 10.0, 100.0, 1000.0] {
        out.push(entry(
            format!("Blinn-Phong exact 0.5/0.5 n = {e}"),
            BlinnPhongBrdf::new(0.5, 0.5, e, BlinnPhongNormalization::Exact).unwrap(),
        ));
    }
    out.push(entry(
        "Blinn-Phong exact 0/1 n = 30".into(),
        BlinnPhongBrdf::new(0.0, 1.0, 30.0, BlinnPhongNormalization::Exact).unwrap(),
    ));
    out.push(entry(
        "Blinn-Phong popular rescaled n = 8.8".into(),
        BlinnPhongBrdf::with_policy(
            0.5,
            0.5,
            8.8,
            BlinnPhongNormalization::Popular,
            EnergyPolicy::Rescale,
        )
        .unwrap(),
    ));
    out
}

/// pbrt-v4's energy test: 16 384 samples for each of 10 random views, the
/// estimate must stay below 1.01 for energy-conserving parameters.
#[test]
fn energy_monte_carlo_below_1_01() {
    let materials = energy_materials();
    let mut table = String::new();
    for (name, sample, _) in &materials {
        let mut rng = Rng::new(11);
        let mut worst: f64 = 0.0;
        for _ in 0..10 {
            let n = rng.unit();
            let mut v = rng.unit();
            if v.dot(n) < 0.0 {
                v = -v;
            }
            let k = 16_384;
            let sum: f64 = (0..k).map(|_| sample(n, v, [rng.f64(), rng.f64()])).sum();
            let albedo = sum / k as f64;
            worst = worst.max(albedo);
            assert!(
                albedo < 1.01,
                "{name}: Monte Carlo albedo {albedo} ≥ 1.01 at V = {v}, N = {n}"
            );
        }
        let _ = writeln!(table, "  {name:40} largest estimate {worst:.4}");
    }
    println!("energy (pbrt-v4 test, 16 384 samples × 10 views):\n{table}");
}

/// The Monte Carlo albedo equals the quadrature albedo within 4 standard
/// errors (plus the quadrature's own error estimate).
#[test]
fn energy_monte_carlo_matches_quadrature() {
    let materials = energy_materials();
    let geometries = geometries();
    let configurations: Vec<(usize, usize)> = (0..materials.len())
        .flat_map(|m| (0..geometries.len()).map(move |g| (m, g)))
        .collect();
    let rows = par_map(&configurations, |&(m, g)| {
        let (name, sample, quadrature) = &materials[m];
        let (gname, n, v) = &geometries[g];
        let mut rng = Rng::new(seed(&[13, m as u64, g as u64]));
        let k = 1 << 17;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..k {
            let w = sample(*n, *v, [rng.f64(), rng.f64()]);
            sum += w;
            sum2 += w * w;
        }
        let mean = sum / k as f64;
        let se = ((sum2 / k as f64 - mean * mean).max(0.0) / (k - 1) as f64).sqrt();
        let (rho, error) = quadrature(*n, *v);
        let ok = (mean - rho).abs() <= 4.0 * se + error + 1e-9;
        (
            ok,
            format!(
                "  {name:40} {gname}: MC {mean:.5} ± {se:.5}, quadrature {rho:.5} ± {error:.1e}, z = {:+.2} {}",
                (mean - rho) / se.max(1e-300),
                if ok { "" } else { "FAIL" }
            ),
        )
    });
    let report: String = rows.iter().map(|r| r.1.clone() + "\n").collect();
    println!("albedo, Monte Carlo (2^17 samples) vs verify::directional_albedo:\n{report}");
    assert!(
        rows.iter().all(|r| r.0),
        "Monte Carlo albedo disagrees:\n{report}"
    );
}

// ===========================================================================
// Consistency of sample, value, density and weight
// ===========================================================================

/// A sample `(l, value, pdf, weight)`, and at its `l` `f·cos`, `pdf` and `f`.
type Checked = (Option<(DVec3, f64, f64, f64)>, f64, f64, f64);
type CheckFn = Box<dyn Fn(DVec3, DVec3, [f64; 2]) -> Checked>;

fn test_brdfs_f64() -> Vec<CheckFn> {
    fn boxed<B: SampleBrdf<f64> + 'static>(b: B) -> CheckFn {
        Box::new(move |n, v, u| match b.sample(n, v, u) {
            Some(s) => (
                Some((s.l, s.value, s.pdf, s.weight)),
                b.eval_times_cos(n, s.l, v),
                b.pdf(n, v, s.l),
                b.eval(n, s.l, v),
            ),
            None => (None, 0.0, 0.0, 0.0),
        })
    }
    vec![
        boxed(LambertBrdf::new(0.8).unwrap()),
        boxed(ModifiedPhongBrdf::new(0.3, 0.6, 0.0).unwrap()),
        boxed(ModifiedPhongBrdf::new(0.3, 0.6, 7.5).unwrap()),
        boxed(ModifiedPhongBrdf::new(0.0, 1.0, 1000.0).unwrap()),
        boxed(BlinnPhongBrdf::new(0.3, 0.6, 50.0, BlinnPhongNormalization::Exact).unwrap()),
        boxed(BlinnPhongBrdf::new(0.0, 0.9, 1e4, BlinnPhongNormalization::Popular).unwrap()),
    ]
}

#[test]
fn weight_is_f_cos_over_pdf_f64() {
    let mut rng = Rng::new(17);
    let mut worst: f64 = 0.0;
    for brdf in test_brdfs_f64() {
        for _ in 0..20_000 {
            let n = rng.unit();
            let v = rng.unit();
            let (s, f_cos, pdf, value) = brdf(n, v, [rng.f64(), rng.f64()]);
            let Some((l, s_value, s_pdf, weight)) = s else {
                continue;
            };
            assert!(n.dot(v) > 0.0 && n.dot(l) > 0.0);
            assert_eq!(s_pdf, pdf, "the returned density is pdf(l)");
            assert_eq!(s_value, value, "the returned value is eval(l)");
            let expected = f_cos / pdf;
            let rel = (weight - expected).abs() / expected.max(1e-300);
            worst = worst.max(rel);
            assert!(rel <= 1e-5, "weight {weight}, f·cos/pdf = {expected}");
        }
    }
    println!("f64: largest relative |weight − f·cos/pdf| = {worst:.2e}");
}

/// `f32` samples, scalar and batch, against `f64` `f·cos/pdf` at the
/// (widened) `f32` direction.
#[test]
fn weight_is_f_cos_over_pdf_f32() {
    let mut rng = Rng::new(19);
    let mut worst_scalar: f64 = 0.0;
    let mut worst_batch: f64 = 0.0;
    let cases: Vec<(Material, f64)> = vec![
        (Material::Phong(0.3, 0.6, 7.5), 0.0),
        (Material::Phong(0.0, 1.0, 1000.0), 0.0),
        (
            Material::Blinn(0.3, 0.6, 50.0, BlinnPhongNormalization::Exact),
            0.0,
        ),
        (
            Material::Blinn(0.0, 0.9, 1e4, BlinnPhongNormalization::Popular),
            0.0,
        ),
    ];
    for (m, _) in cases {
        let k = 20_000;
        let ns: Vec<Vec3> = (0..k).map(|_| to_f32(rng.unit())).collect();
        let vs: Vec<Vec3> = (0..k).map(|_| to_f32(rng.unit())).collect();
        let u1: Vec<f32> = (0..k).map(|_| rng.f32()).collect();
        let u2: Vec<f32> = (0..k).map(|_| rng.f32()).collect();
        let mut out = vec![vec![0.0f32; k]; 5];
        let check = |n: Vec3, v: Vec3, l: Vec3, pdf: f32, weight: f32| -> f64 {
            let (n, v, l) = (
                to_f64(n).normalize(),
                to_f64(v).normalize(),
                to_f64(l).normalize(),
            );
            with_material!(m, |b| {
                let expected = b.eval_times_cos(n, l, v) / b.pdf(n, v, l);
                assert!(pdf > 0.0 && weight.is_finite());
                (weight as f64 - expected).abs() / expected.max(1e-30)
            })
        };
        macro_rules! run {
            ($b:expr) => {{
                let b = $b;
                for i in 0..k {
                    if let Some(s) = b.sample(ns[i], vs[i], [u1[i], u2[i]]) {
                        worst_scalar = worst_scalar.max(check(ns[i], vs[i], s.l, s.pdf, s.weight));
                    }
                }
                let [x, y, z, pdf, weight] = &mut out[..] else {
                    unreachable!()
                };
                b.sample_batch(
                    &Directions::Aos(&ns),
                    &Directions::Aos(&vs),
                    &u1,
                    &u2,
                    SampleOutput {
                        x,
                        y,
                        z,
                        pdf,
                        weight,
                    },
                    BatchOptions::default(),
                )
                .unwrap();
                for i in 0..k {
                    if out[3][i] > 0.0 {
                        let l = Vec3::new(out[0][i], out[1][i], out[2][i]);
                        worst_batch = worst_batch.max(check(ns[i], vs[i], l, out[3][i], out[4][i]));
                    }
                }
            }};
        }
        match m {
            Material::Phong(d, s, e) => {
                run!(ModifiedPhongBrdf::new(d as f32, s as f32, e as f32).unwrap())
            }
            Material::Blinn(d, s, e, norm) => {
                run!(BlinnPhongBrdf::new(d as f32, s as f32, e as f32, norm).unwrap())
            }
        }
    }
    println!(
        "f32: largest relative |weight − f·cos/pdf (f64)|: scalar {worst_scalar:.2e}, batch {worst_batch:.2e}"
    );
    assert!(worst_scalar <= 1e-2 && worst_batch <= 1e-2);
}

/// Edge inputs: every returned sample has a positive finite density, a
/// finite non-negative weight and a unit direction above the surface.
#[test]
fn no_nan_at_the_edges() {
    let top64 = 1.0 - f64::EPSILON / 2.0;
    let u1s = [
        0.0,
        1e-300,
        1e-17,
        0.2,
        0.5,
        0.6,
        0.6 - 1e-16,
        0.6 + 1e-16,
        0.999,
        top64,
    ];
    let u2s = [0.0, 0.125, 0.25, 0.5, 0.75, top64];
    let n = DVec3::new(0.0, 0.6, 0.8);
    let frame = Frame::from_normal(n);
    let mut views: Vec<DVec3> = [
        0.0,
        0.3,
        1.2,
        PI / 2.0 - 1e-4,
        PI / 2.0 - 3e-8,
        PI / 2.0,
        2.0,
        PI,
    ]
    .iter()
    .flat_map(|&t| [0.0, 2.0].map(|p| frame.direction(t, p)))
    .collect();
    views.push(n);
    views.push(-n);
    let check = |what: &str, pdf: f64, weight: f64, l: DVec3, v: DVec3| {
        assert!(
            pdf > 0.0 && pdf.is_finite() && weight >= 0.0 && weight.is_finite(),
            "{what}: pdf {pdf}, weight {weight}, V = {v}"
        );
        assert!(
            l.dot(n) > 0.0 && (l.length() - 1.0).abs() < 1e-14,
            "{what}: L = {l}"
        );
    };
    for e in [0.0, 1e-6, 0.5, 1.0, 1e4, 1e6] {
        type SampleFn = Box<dyn Fn(DVec3, [f64; 2]) -> Option<(DVec3, f64, f64)>>;
        let brdfs: Vec<SampleFn> = vec![
            Box::new(move |v, u| {
                ModifiedPhongBrdf::new(0.4, 0.6, e)
                    .unwrap()
                    .sample(n, v, u)
                    .map(|s| (s.l, s.pdf, s.weight))
            }),
            Box::new(move |v, u| {
                ModifiedPhongBrdf::new(0.0, 1.0, e)
                    .unwrap()
                    .sample(n, v, u)
                    .map(|s| (s.l, s.pdf, s.weight))
            }),
            Box::new(move |v, u| {
                BlinnPhongBrdf::new(0.0, 1.0, e, BlinnPhongNormalization::Exact)
                    .unwrap()
                    .sample(n, v, u)
                    .map(|s| (s.l, s.pdf, s.weight))
            }),
            Box::new(move |v, u| {
                PhongLobe::new(e)
                    .unwrap()
                    .sample(n, v, u)
                    .map(|s| (s.l, s.pdf, 0.0))
            }),
            Box::new(move |v, u| {
                BlinnPhongLobe::new(e)
                    .unwrap()
                    .sample(n, v, u)
                    .map(|s| (s.l, s.pdf, 0.0))
            }),
        ];
        for (k, sample) in brdfs.iter().enumerate() {
            for &v in &views {
                for &u1 in &u1s {
                    for &u2 in &u2s {
                        if let Some((l, pdf, weight)) = sample(v, [u1, u2]) {
                            assert!(v.dot(n) > 0.0, "a sample for V below the surface");
                            check(
                                &format!("sampler {k}, n = {e}, u = [{u1}, {u2}]"),
                                pdf,
                                weight,
                                l,
                                v,
                            );
                        }
                    }
                }
            }
        }
    }
    // f32, including the largest u below 1.
    let top32 = 1.0 - f32::EPSILON / 2.0;
    let brdf = ModifiedPhongBrdf::new(0.0f32, 1.0, 1e6).unwrap();
    let blinn = BlinnPhongBrdf::new(0.0f32, 1.0, 1e6, BlinnPhongNormalization::Exact).unwrap();
    for u1 in [0.0f32, 1e-30, 0.5, top32] {
        for u2 in [0.0f32, 0.5, top32] {
            for v in [
                Vec3::Z,
                Vec3::new(0.0, 0.99999, 0.0044721),
                Vec3::new(1.0, 0.0, 1e-7),
            ] {
                let v = v.normalize();
                for s in [
                    brdf.sample(Vec3::Z, v, [u1, u2]),
                    blinn.sample(Vec3::Z, v, [u1, u2]),
                ]
                .into_iter()
                .flatten()
                {
                    assert!(
                        s.pdf > 0.0 && s.pdf.is_finite() && s.weight.is_finite() && s.weight >= 0.0
                    );
                    assert!(s.l.z > 0.0);
                }
            }
        }
    }
    // The batch writes zeros for no sample.
    let (mut x, mut y, mut z, mut pdf, mut weight) =
        ([9.0f32; 3], [9.0; 3], [9.0; 3], [9.0; 3], [9.0; 3]);
    ModifiedPhongBrdf::new(0.5f32, 0.5, 10.0)
        .unwrap()
        .sample_batch(
            &Directions::Uniform(Vec3::Z),
            &Directions::Uniform(-Vec3::Z),
            &[0.1, 0.5, 0.9],
            &[0.1, 0.5, 0.9],
            SampleOutput {
                x: &mut x,
                y: &mut y,
                z: &mut z,
                pdf: &mut pdf,
                weight: &mut weight,
            },
            BatchOptions::default(),
        )
        .unwrap();
    assert_eq!([x, y, z, pdf, weight], [[0.0; 3]; 5]);
}

#[test]
fn lobe_choice_follows_the_albedos() {
    let brdf = ModifiedPhongBrdf::new(0.2f64, 0.6, 10.0).unwrap();
    let p = brdf.specular_probability();
    assert!((p - 0.75).abs() < 1e-15);
    let (n, v) = (DVec3::Z, DVec3::Z);
    assert_eq!(
        brdf.sample(n, v, [0.7499, 0.3]).unwrap().lobe,
        Lobe::Specular
    );
    assert_eq!(
        brdf.sample(n, v, [p - 1e-16, 0.3]).unwrap().lobe,
        Lobe::Specular
    );
    assert_eq!(brdf.sample(n, v, [p, 0.3]).unwrap().lobe, Lobe::Diffuse);
    assert_eq!(brdf.sample(n, v, [0.75, 0.3]).unwrap().lobe, Lobe::Diffuse);
    // Phong n = 0 is Lambertian: all from the cosine lobe.
    let flat = ModifiedPhongBrdf::new(0.2f64, 0.6, 0.0).unwrap();
    assert_eq!(flat.specular_probability(), 0.0);
    let s = flat
        .sample(n, DVec3::new(0.6, 0.0, 0.8), [0.1, 0.2])
        .unwrap();
    assert_eq!(s.lobe, Lobe::Diffuse);
    assert!((s.weight - 0.8).abs() < 1e-15);
    assert!(flat.invert(n, v, s.l, Lobe::Specular).is_none());
    // The popular Blinn-Phong normalization weighs the specular lobe by g(n).
    let popular = BlinnPhongBrdf::new(0.3f64, 0.6, 8.8, BlinnPhongNormalization::Popular).unwrap();
    let g = (popular.albedo_bound() - 0.3) / 0.6;
    assert!(g > 1.07);
    assert!((popular.specular_probability() - 0.6 * g / (0.3 + 0.6 * g)).abs() < 1e-15);
    assert_eq!(
        LambertBrdf::new(0.5f32).unwrap().specular_probability(),
        0.0
    );
    // Pure specular.
    assert_eq!(
        ModifiedPhongBrdf::new(0.0f32, 0.5, 3.0)
            .unwrap()
            .specular_probability(),
        1.0
    );
}

// ===========================================================================
// Inverse maps
// ===========================================================================

fn circular(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// Round trips `u → L → u` and `L → u → L` for every lobe and material,
/// with tolerances from the maps' conditioning: `u₁` moves by `(m+1)·δc`,
/// `u₂` by `δ/(2π sin α)`.
fn round_trips<T: Real>(eps: f64) -> (f64, f64, f64) {
    let mut rng = Rng::new(23);
    let (mut worst_u1, mut worst_u2, mut worst_l): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let vec =
        |d: DVec3| <T::Vec3 as Vector3>::new(T::from_f64(d.x), T::from_f64(d.y), T::from_f64(d.z));
    let wide = |d: T::Vec3| {
        let [x, y, z] = d.to_array();
        DVec3::new(x.to_f64(), y.to_f64(), z.to_f64())
    };
    for e in [0.0, 1.0, 10.0, 100.0, 1000.0] {
        let t = |x: f64| T::from_f64(x);
        let phong = PhongLobe::new(t(e)).unwrap();
        let blinn = BlinnPhongLobe::new(t(e)).unwrap();
        let lobes: [(&dyn LobeSampler<T::Vec3>, f64, bool); 3] = [
            (&CosineLobe, 1.0, false),
            (&phong, e, false),
            (&blinn, e + 1.0, true),
        ];
        for (k, &(lobe, m, half)) in lobes.iter().enumerate() {
            for _ in 0..5000 {
                let n = rng.unit();
                let mut v = rng.unit();
                if v.dot(n) < 0.0 {
                    v = -v;
                }
                let (n_t, v_t) = (vec(n), vec(v));
                let (n, v) = (wide(n_t), wide(v_t));
                let u = [t(rng.f64()), t(rng.f64())];
                let Some(s) = lobe.sample(n_t, v_t, u) else {
                    continue;
                };
                let back = lobe
                    .invert(n_t, v_t, s.l)
                    .expect("a sampled direction inverts");
                let l = wide(s.l);
                // The polar angle's sine and the lobe's cosine at the sample.
                let (axis, d) = match (k, half) {
                    (0, _) => (n, l),
                    (_, false) => (reflect(v, n), l),
                    (_, true) => (n, (l + v).normalize()),
                };
                let c = d.dot(axis).min(1.0);
                let sin = (1.0 - c * c).max(0.0).sqrt();
                let amplify = if half {
                    1.0 / v.dot((l + v).normalize())
                } else {
                    1.0
                };
                let tol_u1 = 16.0 * eps * (m + 1.0) * amplify + 4.0 * eps;
                let du1 = (back[0].to_f64() - u[0].to_f64()).abs();
                worst_u1 = worst_u1.max(du1 / tol_u1 * 16.0);
                assert!(du1 <= tol_u1, "lobe {k}, n = {e}: u₁ {:?} → {:?}", u, back);
                let du2 = circular(back[1].to_f64(), u[1].to_f64()) * sin;
                worst_u2 = worst_u2.max(du2 / (eps * amplify));
                assert!(
                    du2 <= 16.0 * eps * amplify,
                    "lobe {k}, n = {e}: u₂ {:?} → {:?}",
                    u,
                    back
                );
                // L → u → L.
                // Near the pole the forward map resolves α only to
                // δc/sin α with δc ≈ ε/(m+1) (from w = 1 − u₁).
                let again = lobe.sample(n_t, v_t, back).map(|s| wide(s.l));
                if let Some(again) = again {
                    let a = angle(again, l);
                    let scale = eps * amplify * (1.0 + 1.0 / ((m + 1.0) * sin.max(1e-300)));
                    worst_l = worst_l.max(a / scale);
                    assert!(a <= 64.0 * scale, "lobe {k}, n = {e}: L moved by {a}");
                }
            }
        }
    }
    (worst_u1, worst_u2, worst_l)
}

#[test]
fn inverse_maps_round_trip() {
    let (a, b, c) = round_trips::<f64>(f64::EPSILON);
    println!("f64 round trips (units of ε·conditioning): u₁ {a:.2}, u₂·sin α {b:.2}, L {c:.2}");
    let (a, b, c) = round_trips::<f32>(f32::EPSILON as f64);
    println!("f32 round trips (units of ε·conditioning): u₁ {a:.2}, u₂·sin α {b:.2}, L {c:.2}");
}

#[test]
fn material_inverse_maps_round_trip() {
    let mut rng = Rng::new(29);
    for m in [
        Material::Phong(0.3, 0.6, 20.0),
        Material::Blinn(0.3, 0.6, 20.0, BlinnPhongNormalization::Exact),
    ] {
        with_material!(m, |brdf| {
            let p = brdf.specular_probability();
            for _ in 0..20_000 {
                let n = rng.unit();
                let mut v = rng.unit();
                if v.dot(n) < 0.0 {
                    v = -v;
                }
                let u = [rng.f64(), rng.f64()];
                let Some(s) = brdf.sample(n, v, u) else {
                    continue;
                };
                let back = brdf.invert(n, v, s.l, s.lobe).expect("inverts");
                assert!(
                    (back[0] - u[0]).abs() <= 1e-9,
                    "{}: u₁ {u:?} → {back:?}",
                    m.name()
                );
                assert_eq!(back[0] < p, s.lobe == Lobe::Specular);
                // Every direction inverts through every lobe with positive
                // density. Tolerance: the specular lobe's tail lies at
                // w = 1 − u' = c^(m+1) → 0, where u' ∈ [0, 1) resolves w to
                // ε absolutely: δα ≈ c·δw/((m+1)·w·sin α).
                for lobe in [Lobe::Diffuse, Lobe::Specular] {
                    if let Some(w) = brdf.invert(n, v, s.l, lobe) {
                        let again = brdf.sample(n, v, w).expect("re-samples");
                        assert_eq!(again.lobe, lobe);
                        let tolerance = match lobe {
                            Lobe::Diffuse => 1e-12,
                            Lobe::Specular => {
                                let (axis, d) = match m {
                                    Material::Phong(..) => (reflect(v, n), s.l),
                                    Material::Blinn(..) => (n, (s.l + v).normalize()),
                                };
                                let c = axis.dot(d).min(1.0);
                                let sin = (1.0 - c * c).sqrt();
                                let m1 = brdf.exponent()
                                    + if let Material::Blinn(..) = m {
                                        2.0
                                    } else {
                                        1.0
                                    };
                                let tail = c / (m1 * c.powf(m1).max(1e-300) * sin.max(1e-300));
                                let grazing = if let Material::Blinn(..) = m {
                                    1.0 / v.dot(d)
                                } else {
                                    1.0
                                };
                                16.0 * f64::EPSILON * (tail + 1.0) * grazing + 1e-13
                            }
                        };
                        let a = angle(again.l, s.l);
                        assert!(
                            a <= tolerance,
                            "{}: {lobe:?}: moved by {a}, tolerance {tolerance}",
                            m.name()
                        );
                    }
                }
            }
            assert!(brdf
                .invert(n_below(), DVec3::Z, DVec3::Z, Lobe::Diffuse)
                .is_none());
        });
    }
}

fn n_below() -> DVec3 {
    -DVec3::Z
}

// ===========================================================================
// Accuracy of f32 directions, frames, conversions
// ===========================================================================

/// `f32` directions against `f64` ones for the same `u`: the claim of the
/// module docs (≤ 10⁻⁶ rad, Blinn-Phong 3·10⁻⁶, for n ≤ 10⁴, not growing
/// with `n`), and `f64` directions unit.
#[test]
fn f32_directions_match_f64() {
    let mut rng = Rng::new(31);
    let n32 = Vec3::Z;
    let v32 = Vec3::new(0.0, 0.6, 0.8);
    // The f64 view is the f32 one made unit (≈ 3·10⁻⁸ rad away).
    let (n64, v64) = (to_f64(n32), to_f64(v32).normalize());
    let mut table = String::new();
    let mut failures = Vec::new();
    let mut worst_unit: f64 = 0.0;
    for e in [0.0, 1.0, 10.0, 100.0, 1000.0, 1e4] {
        let lobes32: [Box<dyn LobeSampler<Vec3>>; 3] = [
            Box::new(CosineLobe),
            Box::new(PhongLobe::new(e as f32).unwrap()),
            Box::new(BlinnPhongLobe::new(e as f32).unwrap()),
        ];
        let lobes64: [Box<dyn LobeSampler<DVec3>>; 3] = [
            Box::new(CosineLobe),
            Box::new(PhongLobe::new(e).unwrap()),
            Box::new(BlinnPhongLobe::new(e).unwrap()),
        ];
        for (k, (a, b)) in lobes32.iter().zip(&lobes64).enumerate() {
            let mut worst: f64 = 0.0;
            for _ in 0..100_000 {
                let u = [rng.f32(), rng.f32()];
                let s64 = b.sample(n64, v64, [u[0] as f64, u[1] as f64]);
                let s32 = a.sample(n32, v32, u);
                if let (Some(s32), Some(s64)) = (s32, s64) {
                    worst = worst.max(angle(to_f64(s32.l), s64.l));
                    worst_unit = worst_unit.max((s64.l.length() - 1.0).abs());
                }
            }
            let _ = writeln!(
                table,
                "  {} n = {e:6}: {worst:.2e} rad",
                ["cosine", "Phong", "Blinn-Phong"][k]
            );
            // Blinn-Phong's reflection about H doubles H's error (and more).
            let bound = if k == 2 { 3e-6 } else { 1e-6 };
            if worst > bound {
                failures.push(format!(
                    "lobe {k}, n = {e}: f32 direction {worst} rad from f64"
                ));
            }
        }
    }
    println!("f32 vs f64 directions, largest angle:\n{table}  f64 | |L| − 1 | ≤ {worst_unit:.1e}");
    assert!(failures.is_empty(), "{failures:?}");
    assert!(worst_unit <= 1e-15);
}

/// The scalar path's frame is `Frame::from_normal`'s, bit for bit.
#[test]
fn the_cosine_lobe_uses_frame_from_normal() {
    fn check<T: Real>(n: T::Vec3, u: [T; 2]) {
        let s = CosineLobe.sample(n, n, u).unwrap();
        let (sin, cos) = sin_cos_turns(u[1]);
        let r = u[0].sqrt_lane();
        let local = <T::Vec3 as Vector3>::new(r * cos, r * sin, (T::ONE - u[0]).sqrt_lane());
        assert_eq!(
            s.l,
            Frame::from_normal(n).to_world(local),
            "n = {n:?}, u = {u:?}"
        );
    }
    trait SqrtLane {
        fn sqrt_lane(self) -> Self;
    }
    impl<T: Real> SqrtLane for T {
        fn sqrt_lane(self) -> Self {
            shading::Lane::sqrt(self)
        }
    }
    let mut rng = Rng::new(37);
    let mut normals: Vec<DVec3> = (0..2000).map(|_| rng.unit()).collect();
    normals.extend([
        DVec3::Z,
        -DVec3::Z,
        DVec3::X,
        DVec3::new(0.6, 0.8, 0.0),
        DVec3::new(0.6, 0.8, -0.0),
        DVec3::new(0.0, -0.0, -1.0),
    ]);
    for n in normals {
        let u = [rng.f64(), rng.f64()];
        check::<f64>(n, u);
        check::<f32>(to_f32(n), [u[0] as f32, u[1] as f32]);
    }
}

#[test]
fn roughness_conversions() {
    assert_eq!(roughness_to_exponent(1.0f64).unwrap(), 0.0);
    assert_eq!(exponent_to_roughness(0.0f64).unwrap(), 1.0);
    assert!((roughness_to_exponent(0.5f64).unwrap() - 6.0).abs() < 1e-15);
    assert!((exponent_to_roughness(6.0f64).unwrap() - 0.5).abs() < 1e-16);
    let mut worst: f64 = 0.0;
    for i in 0..=1000 {
        let n = (i as f64 * 0.02).exp2() - 1.0; // 0 … 2^20
        let a = exponent_to_roughness(n).unwrap();
        assert!(a > 0.0 && a <= 1.0);
        let back = roughness_to_exponent(a).unwrap();
        // Conditioning: δn ≈ 2(n+2)·δa/a.
        let err = (back - n).abs() / (2.0 * (n + 2.0) * f64::EPSILON);
        worst = worst.max(err);
        assert!(err <= 4.0, "n = {n}: round trip {back}");
        let n32 = n as f32;
        let back32 = roughness_to_exponent(exponent_to_roughness(n32).unwrap()).unwrap();
        assert!(((back32 - n32).abs() as f64) <= 8.0 * (n32 as f64 + 2.0) * f32::EPSILON as f64);
    }
    println!("roughness round trip: ≤ {worst:.2}·2(n+2)ε");
    for bad in [0.0, -0.1, 1.0 + 1e-12, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                roughness_to_exponent(bad),
                Err(Error::InvalidParameter {
                    name: "roughness",
                    ..
                })
            ),
            "{bad}"
        );
    }
    assert!(
        roughness_to_exponent(1e-20f32).is_err(),
        "exponent overflows f32"
    );
    assert!(roughness_to_exponent(1e-20f64).is_ok());
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            exponent_to_roughness(bad),
            Err(Error::InvalidParameter {
                name: "exponent",
                ..
            })
        ));
    }
    assert!(PhongLobe::new(-1.0f32).is_err() && BlinnPhongLobe::new(f64::NAN).is_err());
}

// ===========================================================================
// sin and cos of 2πu
// ===========================================================================

/// Double-double arithmetic (`hi + lo`, |lo| ≤ ulp(hi)/2): enough for a
/// reference ~2⁻¹⁰⁰ accurate.
#[derive(Clone, Copy, Debug)]
struct Dd(f64, f64);

impl Dd {
    fn add(self, o: Dd) -> Dd {
        let s = self.0 + o.0;
        let bb = s - self.0;
        let err = (self.0 - (s - bb)) + (o.0 - bb);
        Dd::norm(s, err + self.1 + o.1)
    }
    fn mul(self, o: Dd) -> Dd {
        let p = self.0 * o.0;
        let err = self.0.mul_add(o.0, -p);
        Dd::norm(p, err + self.0 * o.1 + self.1 * o.0)
    }
    fn div_f64(self, d: f64) -> Dd {
        let q1 = self.0 / d;
        let r = Dd(self.0, self.1).add(Dd(-q1 * d, -q1.mul_add(d, -(q1 * d))));
        Dd::norm(q1, r.0 / d)
    }
    fn neg(self) -> Dd {
        Dd(-self.0, -self.1)
    }
    fn norm(hi: f64, lo: f64) -> Dd {
        let s = hi + lo;
        Dd(s, lo - (s - hi))
    }
}

/// `(sin x, cos x)` for `|x| ≤ π/4` in double-double, by their Taylor series.
fn dd_sin_cos(x: Dd) -> (Dd, Dd) {
    let x2 = x.mul(x);
    let (mut sin, mut term) = (x, x);
    for k in 1..30 {
        term = term.mul(x2).div_f64(((2 * k) * (2 * k + 1)) as f64).neg();
        sin = sin.add(term);
    }
    let (mut cos, mut term) = (Dd(1.0, 0.0), Dd(1.0, 0.0));
    for k in 1..30 {
        term = term.mul(x2).div_f64(((2 * k - 1) * (2 * k)) as f64).neg();
        cos = cos.add(term);
    }
    (sin, cos)
}

/// `(sin 2πu, cos 2πu)` to ~2⁻¹⁰⁰: `u` reduced exactly to `f = u − q/4`,
/// `2πf` and the series in double-double.
fn reference_sin_cos(u: f64) -> (Dd, Dd) {
    const TAU_LO: f64 = 2.449_293_598_294_706_4e-16;
    let q = (4.0 * u).round();
    let f = u - q / 4.0;
    let (s, c) = dd_sin_cos(Dd(TAU, TAU_LO).mul(Dd(f, 0.0)));
    match (q as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, s.neg()),
        2 => (s.neg(), c.neg()),
        _ => (c.neg(), s),
    }
}

/// `|got − exact|` in ULPs of the exact value, `ulp` the unit at a magnitude.
fn ulp_error(got: f64, exact: Dd, ulp: fn(f64) -> f64) -> f64 {
    ((got - exact.0) - exact.1).abs() / ulp(exact.0)
}

fn ulp64(x: f64) -> f64 {
    let x = x.abs().max(f64::MIN_POSITIVE);
    f64::from_bits(x.to_bits() + 1) - x
}

fn ulp32(x: f64) -> f64 {
    let x = (x.abs() as f32).max(f32::MIN_POSITIVE);
    (f32::from_bits(x.to_bits() + 1) - x) as f64
}

#[test]
fn the_double_double_reference_is_accurate() {
    for x in [1e-10, 0.1, 0.5, 0.785] {
        let (s, c) = dd_sin_cos(Dd(x, 0.0));
        assert!((s.0 - x.sin()).abs() <= ulp64(s.0) && (c.0 - x.cos()).abs() <= ulp64(c.0));
        // sin² + cos² = 1 to double-double precision.
        let one = s.mul(s).add(c.mul(c));
        assert!((one.0 - 1.0).abs() + one.1.abs() < 1e-30, "{one:?}");
    }
    let (s, c) = reference_sin_cos(0.375); // 3π/4
    assert!((s.0 - 0.5f64.sqrt()).abs() < 1e-16 && (c.0 + 0.5f64.sqrt()).abs() < 1e-16);
}

#[test]
fn sin_cos_turns_error_bound_f32() {
    // Every f32 in [0, 1) on the 2^-24 grid and a sweep of smaller ones.
    let mut worst: f64 = 0.0;
    let mut worst_norm: f64 = 0.0;
    let mut check = |u: f32| {
        let (s, c) = sin_cos_turns(u);
        let (rs, rc) = reference_sin_cos(u as f64);
        let e = ulp_error(s as f64, rs, ulp32).max(ulp_error(c as f64, rc, ulp32));
        worst = worst.max(e);
        let norm = ((s as f64).powi(2) + (c as f64).powi(2) - 1.0).abs();
        worst_norm = worst_norm.max(norm / f32::EPSILON as f64);
    };
    for i in (0..(1u32 << 24)).step_by(7) {
        check(i as f32 / (1u32 << 24) as f32);
    }
    for i in 0..200_000u32 {
        check(f32::from_bits(0x3000_0000 + i * 0x800)); // 4.7e-10 … 0.03
    }
    for u in [-0.125f32, -0.3, 1.0, 1.125, 7.8, -123.4567, 1000.1, 1e5] {
        check(u);
    }
    println!("sin_cos_turns f32: ≤ {worst:.3} ULP, |sin² + cos² − 1| ≤ {worst_norm:.2} ε");
    assert!(worst <= 2.0 && worst_norm <= 2.0);
}

#[test]
fn sin_cos_turns_error_bound_f64() {
    let mut rng = Rng::new(41);
    let mut worst: f64 = 0.0;
    let mut worst_norm: f64 = 0.0;
    let mut check = |u: f64| {
        let (s, c) = sin_cos_turns(u);
        let (rs, rc) = reference_sin_cos(u);
        let e = ulp_error(s, rs, ulp64).max(ulp_error(c, rc, ulp64));
        worst = worst.max(e);
        worst_norm = worst_norm.max((s * s + c * c - 1.0).abs() / f64::EPSILON);
    };
    for i in 0..1_000_000u64 {
        check(i as f64 / 1e6);
        check(rng.f64());
    }
    for k in 0..=64 {
        for d in [-2e-16, 0.0, 2e-16] {
            check(k as f64 / 64.0 + d);
        }
    }
    for u in [-0.125, 1e-300, 1e-20, 1.0, 9.0 / 8.0, 12345.678, -1e10] {
        check(u);
    }
    println!("sin_cos_turns f64: ≤ {worst:.3} ULP, |sin² + cos² − 1| ≤ {worst_norm:.2} ε");
    assert!(worst <= 2.0 && worst_norm <= 2.0);
}

#[test]
fn sin_cos_turns_lanes_match_scalar() {
    let mut rng = Rng::new(43);
    for _ in 0..10_000 {
        let u32s: [f32; 16] = core::array::from_fn(|_| rng.f32());
        let u64s: [f64; 8] = core::array::from_fn(|_| rng.f64());
        let (s, c) = sin_cos_turns(F32x16::from(u32s));
        let (s4, c4) = sin_cos_turns(F32x4::from([u32s[0], u32s[1], u32s[2], u32s[3]]));
        let (s8, c8) = sin_cos_turns(F32x8::from(core::array::from_fn::<f32, 8, _>(|i| u32s[i])));
        for (i, &u) in u32s.iter().enumerate() {
            let (es, ec) = sin_cos_turns(u);
            assert_eq!(
                (s.to_array()[i].to_bits(), c.to_array()[i].to_bits()),
                (es.to_bits(), ec.to_bits())
            );
            if i < 4 {
                assert_eq!((s4.to_array()[i], c4.to_array()[i]), (es, ec));
            }
            if i < 8 {
                assert_eq!((s8.to_array()[i], c8.to_array()[i]), (es, ec));
            }
        }
        let (s, c) = sin_cos_turns(F64x8::from(u64s));
        let (s2, c2) = sin_cos_turns(F64x2::from([u64s[0], u64s[1]]));
        let (s4, c4) = sin_cos_turns(F64x4::from([u64s[0], u64s[1], u64s[2], u64s[3]]));
        for (i, &u) in u64s.iter().enumerate() {
            let (es, ec) = sin_cos_turns(u);
            assert_eq!((s.to_array()[i], c.to_array()[i]), (es, ec));
            if i < 2 {
                assert_eq!((s2.to_array()[i], c2.to_array()[i]), (es, ec));
            }
            if i < 4 {
                assert_eq!((s4.to_array()[i], c4.to_array()[i]), (es, ec));
            }
        }
    }
    let (s, _) = sin_cos_turns(f32::NAN);
    assert!(s.is_nan());
}

// ===========================================================================
// Batches on every backend
// ===========================================================================

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Layout {
    Uniform,
    Soa,
    Aos,
    AosAligned,
}

/// Owned directions in every layout.
struct Dirs<T: Real> {
    uniform: T::Vec3,
    x: Vec<T>,
    y: Vec<T>,
    z: Vec<T>,
    aos: Vec<T::Vec3>,
    aligned: Vec<T::Vec3A>,
}

impl<T: Real> Dirs<T> {
    fn new(vectors: &[DVec3], uniform: DVec3) -> Self {
        let t = |d: DVec3| [T::from_f64(d.x), T::from_f64(d.y), T::from_f64(d.z)];
        let [ux, uy, uz] = t(uniform);
        Self {
            uniform: <T::Vec3 as Vector3>::new(ux, uy, uz),
            x: vectors.iter().map(|&d| t(d)[0]).collect(),
            y: vectors.iter().map(|&d| t(d)[1]).collect(),
            z: vectors.iter().map(|&d| t(d)[2]).collect(),
            aos: vectors
                .iter()
                .map(|&d| {
                    let [x, y, z] = t(d);
                    <T::Vec3 as Vector3>::new(x, y, z)
                })
                .collect(),
            aligned: vectors
                .iter()
                .map(|&d| {
                    let [x, y, z] = t(d);
                    <T::Vec3A as Vector3>::new(x, y, z)
                })
                .collect(),
        }
    }

    fn get(&self, layout: Layout, i: usize) -> T::Vec3 {
        match layout {
            Layout::Uniform => self.uniform,
            _ => self.aos[i],
        }
    }

    fn directions(&self, layout: Layout) -> Directions<'_, T> {
        match layout {
            Layout::Uniform => Directions::Uniform(self.uniform),
            Layout::Soa => Directions::Soa(SoaSlices::new(&self.x, &self.y, &self.z).unwrap()),
            Layout::Aos => Directions::Aos(&self.aos),
            Layout::AosAligned => Directions::AosAligned(&self.aligned),
        }
    }
}

/// One batch's outputs: `[x, y, z, pdf, weight]`.
type Outputs<T> = [Vec<T>; 5];

fn run_batch<T: Real, B: SampleBrdf<T>>(
    brdf: &B,
    normals: &Directions<'_, T>,
    view: &Directions<'_, T>,
    u1: &[T],
    u2: &[T],
    options: BatchOptions,
) -> Outputs<T> {
    let len = u1.len();
    let mut out: Outputs<T> = core::array::from_fn(|_| vec![T::from_f64(f64::NAN); len]);
    let [x, y, z, pdf, weight] = &mut out;
    brdf.sample_batch(
        normals,
        view,
        u1,
        u2,
        SampleOutput {
            x,
            y,
            z,
            pdf,
            weight,
        },
        options,
    )
    .unwrap();
    out
}

/// Lane by lane against the scalar path; returns the largest direction
/// angle and relative density/weight differences.
fn compare_with_scalar<T: Real, B: SampleBrdf<T>>(
    brdf: &B,
    exponent: f64,
    backend: Backend,
    tier: PowTier,
    rng: &mut Rng,
    eps: f64,
    mismatches: &mut usize,
) -> (f64, f64) {
    let (mut worst_l, mut worst_w): (f64, f64) = (0.0, 0.0);
    for len in [0usize, 1, 3, 7, 8, 15, 16, 17, 31, 33, 64, 100] {
        let ns: Vec<DVec3> = (0..len).map(|_| rng.unit()).collect();
        let vs: Vec<DVec3> = (0..len).map(|_| rng.unit()).collect();
        let normals = Dirs::<T>::new(&ns, DVec3::new(0.0, 0.6, 0.8));
        let views = Dirs::<T>::new(&vs, DVec3::new(0.48, 0.0, 0.8).normalize());
        let u1: Vec<T> = (0..len).map(|_| T::from_f64(rng.f64())).collect();
        let u2: Vec<T> = (0..len).map(|_| T::from_f64(rng.f64())).collect();
        for nl in [
            Layout::Uniform,
            Layout::Soa,
            Layout::Aos,
            Layout::AosAligned,
        ] {
            for vl in [
                Layout::Uniform,
                Layout::Soa,
                Layout::Aos,
                Layout::AosAligned,
            ] {
                let options = BatchOptions {
                    tier,
                    backend: Some(backend),
                };
                let out = run_batch(
                    brdf,
                    &normals.directions(nl),
                    &views.directions(vl),
                    &u1,
                    &u2,
                    options,
                );
                for i in 0..len {
                    let (n, v) = (normals.get(nl, i), views.get(vl, i));
                    let scalar = brdf.sample(n, v, [u1[i], u2[i]]);
                    let batch = (out[3][i] > T::ZERO).then(|| {
                        (
                            DVec3::new(out[0][i].to_f64(), out[1][i].to_f64(), out[2][i].to_f64()),
                            out[3][i].to_f64(),
                            out[4][i].to_f64(),
                        )
                    });
                    match (scalar, batch) {
                        (Some(s), Some((l, pdf, weight))) => {
                            let [x, y, z] = s.l.to_array();
                            let sl = DVec3::new(x.to_f64(), y.to_f64(), z.to_f64());
                            worst_l = worst_l.max(angle(sl, l) / eps);
                            let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
                            // A difference δ in a cosine is (n+1)·δ in cos^n.
                            let scale = eps * (exponent + 2.0);
                            worst_w = worst_w
                                .max(rel(pdf, s.pdf.to_f64()) / scale)
                                .max(rel(weight, s.weight.to_f64()) / scale);
                        }
                        (None, None) => {
                            assert!(
                                out.iter().all(|o| o[i] == T::ZERO),
                                "no sample is all zeros"
                            );
                        }
                        (s, b) => {
                            // Only at the horizon, where roundings decide.
                            let [nx, ny, nz] = n.to_array();
                            let [vx, vy, vz] = v.to_array();
                            let n_dot_v = nx.to_f64() * vx.to_f64()
                                + ny.to_f64() * vy.to_f64()
                                + nz.to_f64() * vz.to_f64();
                            let n_dot_l = match (s, b) {
                                (Some(s), _) => {
                                    let [x, y, z] = s.l.to_array();
                                    nx.to_f64() * x.to_f64()
                                        + ny.to_f64() * y.to_f64()
                                        + nz.to_f64() * z.to_f64()
                                }
                                (_, Some((l, _, _))) => {
                                    DVec3::new(nx.to_f64(), ny.to_f64(), nz.to_f64()).dot(l)
                                }
                                _ => unreachable!(),
                            };
                            assert!(
                                n_dot_v.abs() < 1e3 * eps || n_dot_l.abs() < 1e3 * eps,
                                "{backend}: scalar {:?} vs batch {b:?} (N·V = {n_dot_v}, N·L = {n_dot_l})",
                                s.map(|s| s.pdf)
                            );
                            *mismatches += 1;
                        }
                    }
                }
            }
        }
    }
    (worst_l, worst_w)
}

fn backends() -> Vec<Backend> {
    let available: Vec<Backend> = Backend::ALL
        .into_iter()
        .filter(|b| b.is_available())
        .collect();
    for b in Backend::ALL {
        if !b.is_available() {
            println!("backend {b} not available here: skipped");
        }
    }
    available
}

#[test]
fn batch_matches_scalar_on_every_backend() {
    let mut table = String::new();
    let mut mismatches = 0;
    for backend in backends() {
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let mut rng = Rng::new(47);
            let e32 = f32::EPSILON as f64;
            let (mut l32, mut w32): (f64, f64) = (0.0, 0.0);
            let (mut l64, mut w64): (f64, f64) = (0.0, 0.0);
            macro_rules! both {
                ($b32:expr, $b64:expr) => {{
                    let e = $b64.exponent();
                    let (a, b) = compare_with_scalar::<f32, _>(
                        &$b32,
                        e,
                        backend,
                        tier,
                        &mut rng,
                        e32,
                        &mut mismatches,
                    );
                    l32 = l32.max(a);
                    w32 = w32.max(b);
                    let (a, b) = compare_with_scalar::<f64, _>(
                        &$b64,
                        e,
                        backend,
                        tier,
                        &mut rng,
                        f64::EPSILON,
                        &mut mismatches,
                    );
                    l64 = l64.max(a);
                    w64 = w64.max(b);
                }};
            }
            both!(
                ModifiedPhongBrdf::new(0.7f32, 0.0, 0.0).unwrap(),
                ModifiedPhongBrdf::new(0.7f64, 0.0, 0.0).unwrap()
            );
            both!(
                ModifiedPhongBrdf::new(0.3f32, 0.6, 50.0).unwrap(),
                ModifiedPhongBrdf::new(0.3f64, 0.6, 50.0).unwrap()
            );
            both!(
                ModifiedPhongBrdf::new(0.0f32, 1.0, 1000.0).unwrap(),
                ModifiedPhongBrdf::new(0.0f64, 1.0, 1000.0).unwrap()
            );
            both!(
                BlinnPhongBrdf::new(0.3f32, 0.6, 200.0, BlinnPhongNormalization::Exact).unwrap(),
                BlinnPhongBrdf::new(0.3f64, 0.6, 200.0, BlinnPhongNormalization::Exact).unwrap()
            );
            let _ = writeln!(
                table,
                "  {backend:8} {tier:?}: f32 L {l32:7.1} ε, pdf/weight {w32:9.1} ε; f64 L {l64:7.1} ε, pdf/weight {w64:9.1} ε"
            );
            let fast = tier == PowTier::Fast;
            assert!(
                l32 <= 64.0 && l64 <= 64.0,
                "{backend} {tier:?}: directions {l32} / {l64} ε"
            );
            // Fast tier: f32 pow rel. 1e-5 (≈ 84 ε), f64 2e-8 (≈ 9e7 ε).
            assert!(
                w32 <= if fast { 200.0 } else { 64.0 },
                "{backend} {tier:?}: {w32} ε"
            );
            assert!(
                w64 <= if fast { 1e8 } else { 64.0 },
                "{backend} {tier:?}: {w64} ε"
            );
        }
    }
    println!("batch vs scalar, largest differences (angle and relative, in ε):\n{table}  horizon mismatches: {mismatches}");
}

/// Backends without FMA agree bit for bit, and so do those with FMA.
#[test]
fn batch_backends_agree_bit_for_bit_within_groups() {
    let groups = [
        [Backend::Scalar, Backend::Sse2],
        [Backend::Avx2Fma, Backend::Avx512],
    ];
    let mut rng = Rng::new(53);
    let len = 1000;
    let ns: Vec<DVec3> = (0..len).map(|_| rng.unit()).collect();
    let vs: Vec<DVec3> = (0..len).map(|_| rng.unit()).collect();
    let u1: Vec<f64> = (0..len).map(|_| rng.f64()).collect();
    let u2: Vec<f64> = (0..len).map(|_| rng.f64()).collect();
    let (n32, v32) = (
        Dirs::<f32>::new(&ns, DVec3::Z),
        Dirs::<f32>::new(&vs, DVec3::Z),
    );
    let (n64, v64) = (
        Dirs::<f64>::new(&ns, DVec3::Z),
        Dirs::<f64>::new(&vs, DVec3::Z),
    );
    let u1_32: Vec<f32> = u1.iter().map(|&u| u as f32).collect();
    let u2_32: Vec<f32> = u2.iter().map(|&u| u as f32).collect();
    for group in groups {
        if !group.iter().all(|b| b.is_available()) {
            println!("group {group:?} not available: skipped");
            continue;
        }
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let run32 = |b: Backend| {
                let brdf =
                    BlinnPhongBrdf::new(0.3f32, 0.6, 77.0, BlinnPhongNormalization::Exact).unwrap();
                let phong = ModifiedPhongBrdf::new(0.2f32, 0.7, 13.0).unwrap();
                let o = BatchOptions {
                    tier,
                    backend: Some(b),
                };
                (
                    run_batch(
                        &brdf,
                        &n32.directions(Layout::Soa),
                        &v32.directions(Layout::Aos),
                        &u1_32,
                        &u2_32,
                        o,
                    ),
                    run_batch(
                        &phong,
                        &n32.directions(Layout::Soa),
                        &v32.directions(Layout::Aos),
                        &u1_32,
                        &u2_32,
                        o,
                    ),
                )
            };
            let run64 = |b: Backend| {
                let brdf =
                    BlinnPhongBrdf::new(0.3f64, 0.6, 77.0, BlinnPhongNormalization::Exact).unwrap();
                let phong = ModifiedPhongBrdf::new(0.2f64, 0.7, 13.0).unwrap();
                let o = BatchOptions {
                    tier,
                    backend: Some(b),
                };
                (
                    run_batch(
                        &brdf,
                        &n64.directions(Layout::AosAligned),
                        &v64.directions(Layout::Soa),
                        &u1,
                        &u2,
                        o,
                    ),
                    run_batch(
                        &phong,
                        &n64.directions(Layout::AosAligned),
                        &v64.directions(Layout::Soa),
                        &u1,
                        &u2,
                        o,
                    ),
                )
            };
            let bits32 = |o: &(Outputs<f32>, Outputs<f32>)| -> Vec<u32> {
                o.0.iter()
                    .chain(o.1.iter())
                    .flatten()
                    .map(|x| x.to_bits())
                    .collect()
            };
            let bits64 = |o: &(Outputs<f64>, Outputs<f64>)| -> Vec<u64> {
                o.0.iter()
                    .chain(o.1.iter())
                    .flatten()
                    .map(|x| x.to_bits())
                    .collect()
            };
            assert!(
                bits32(&run32(group[0])) == bits32(&run32(group[1])),
                "{group:?} {tier:?} f32"
            );
            assert!(
                bits64(&run64(group[0])) == bits64(&run64(group[1])),
                "{group:?} {tier:?} f64"
            );
        }
    }
}

#[test]
fn batch_length_mismatch_writes_nothing() {
    let brdf = ModifiedPhongBrdf::new(0.3f32, 0.6, 10.0).unwrap();
    let dirs = [Vec3::Z; 4];
    let dirs3 = [Vec3::Z; 3];
    let aligned3 = [Vec3A::Z; 3];
    let u = [0.5f32; 4];
    let u3 = [0.5f32; 3];
    let sentinel = 123.0f32;
    let cases: Vec<(&str, usize)> = vec![
        ("y", 3),
        ("z", 3),
        ("pdf", 3),
        ("weight", 3),
        ("u1", 3),
        ("u2", 3),
        ("normals", 3),
        ("view", 3),
    ];
    for (name, len) in cases {
        let mut bufs: Vec<Vec<f32>> = (0..5).map(|_| vec![sentinel; 4]).collect();
        let short = |b: &mut Vec<f32>, which: &str| {
            if which == name {
                b.truncate(len);
            }
        };
        for (b, which) in bufs.iter_mut().zip(["x", "y", "z", "pdf", "weight"]) {
            short(b, which);
        }
        let [x, y, z, pdf, weight] = &mut bufs[..] else {
            unreachable!()
        };
        let normals = if name == "normals" {
            Directions::AosAligned(&aligned3)
        } else {
            Directions::Aos(&dirs)
        };
        let view = if name == "view" {
            Directions::Aos(&dirs3)
        } else {
            Directions::Uniform(Vec3::Z)
        };
        let (u1, u2): (&[f32], &[f32]) = match name {
            "u1" => (&u3, &u),
            "u2" => (&u, &u3),
            _ => (&u, &u),
        };
        let err = brdf
            .sample_batch(
                &normals,
                &view,
                u1,
                u2,
                SampleOutput {
                    x,
                    y,
                    z,
                    pdf,
                    weight,
                },
                BatchOptions::default(),
            )
            .unwrap_err();
        assert_eq!(
            err,
            Error::LengthMismatch {
                name,
                len,
                expected: 4
            }
        );
        assert!(
            bufs.iter().flatten().all(|&v| v == sentinel),
            "{name}: written"
        );
    }
}

// ===========================================================================
// The harness itself, and the vector types
// ===========================================================================

/// The χ² test has power: a 5% error in the exponent, a density missing
/// 1% of the mass, and samples where the density is zero all fail.
#[test]
fn chi2_harness_detects_wrong_densities() {
    let (_, n, v) = geometries()[1].clone();
    let lobe = PhongLobe::new(100.0).unwrap();
    let wrong = PhongLobe::new(105.0).unwrap();
    let h = Histogram::new(reflect(v, n), theta_max_phong(100.0), RES_THETA, RES_PHI);
    let samples = || uniforms(61).map(|u| lobe.sample(n, v, u).map(|s| s.l));
    let right = chi2_test("right".into(), &h, samples(), &|l| lobe.pdf(n, v, l));
    assert!(right.passed(1e-3), "{}", right.report());
    let off = chi2_test("n off by 5%".into(), &h, samples(), &|l| wrong.pdf(n, v, l));
    assert!(off.p_value < 1e-12, "{}", off.report());
    let short = chi2_test("1% short".into(), &h, samples(), &|l| {
        0.99 * lobe.pdf(n, v, l)
    });
    assert!(short.p_value < 1e-12, "{}", short.report());
    // A sampler that also returns the directions below the surface.
    let grazing = geometries()[4].clone();
    let (_, gn, gv) = grazing;
    let h = Histogram::new(reflect(gv, gn), theta_max_phong(100.0), RES_THETA, RES_PHI);
    let leak = chi2_test(
        "leaky".into(),
        &h,
        uniforms(67).take(100_000).map(|u| {
            let axis = reflect(gv, gn);
            let f = Frame::from_normal(axis);
            let c = (1.0 - u[0]).powf(1.0 / 101.0);
            let s = (1.0 - c * c).sqrt();
            let (sp, cp) = (TAU * u[1]).sin_cos();
            Some(f.to_world(DVec3::new(s * cp, s * sp, c)))
        }),
        &|l| lobe.pdf(gn, gv, l),
    );
    assert!(!leak.zero_cells.is_empty(), "{}", leak.report());
    println!("{}", leak.report());
}

/// The lobes take any glam vector type, with the same results.
#[test]
fn lobes_take_every_vector_type() {
    let mut rng = Rng::new(71);
    let phong = PhongLobe::new(20.0f32).unwrap();
    let blinn = BlinnPhongLobe::new(20.0f32).unwrap();
    for _ in 0..1000 {
        let (n, v) = (to_f32(rng.unit()), to_f32(rng.unit()));
        let u = [rng.f32(), rng.f32()];
        let (na, va) = (Vec3A::from(n), Vec3A::from(v));
        let a = phong.sample(n, v, u).map(|s| (s.l, s.pdf));
        let b = phong.sample(na, va, u).map(|s| (Vec3::from(s.l), s.pdf));
        assert_eq!(a, b);
        let a = blinn.sample(n, v, u).map(|s| (s.l, s.pdf));
        let b = blinn.sample(na, va, u).map(|s| (Vec3::from(s.l), s.pdf));
        assert_eq!(a, b);
        let a = CosineLobe.sample(n, v, u).map(|s| (s.l, s.pdf));
        let b = CosineLobe
            .sample(na, va, u)
            .map(|s| (Vec3::from(s.l), s.pdf));
        assert_eq!(a, b);
        if let Some(s) = phong.sample(na, va, u) {
            assert_eq!(phong.pdf(na, va, s.l), s.pdf);
            assert_eq!(
                phong.invert(na, va, s.l),
                phong.invert(n, v, Vec3::from(s.l))
            );
        }
    }
    // The cosine lobe ignores V, even V below the surface.
    let s = CosineLobe.sample(Vec3::Z, -Vec3::Z, [0.5, 0.5]).unwrap();
    assert_eq!(s.pdf, CosineLobe.pdf(Vec3::Z, Vec3::X, s.l));
    assert!(PhongLobe::new(5.0f32)
        .unwrap()
        .sample(Vec3::Z, -Vec3::Z, [0.5, 0.5])
        .is_none());
}
