//! The closed-form error bound of Phong and Blinn-Phong batches, as
//! documented in `shading::batch` ("Accuracy"), checked on every backend
//! this CPU has (directly and through dispatch), both tiers, and exponents
//! from 0.5 to 1000.
//!
//! The expected values are the models evaluated in `f64` on exact copies of
//! the same `f32` inputs: the error measured is the batch's alone. Half of
//! the samples have `V` near the mirror direction (or `H` near `N`), where
//! the highlight is large and the cosine's rounding, amplified by `α`,
//! dominates the bound.

mod simd_common;

use shading::batch::{BatchLights, BatchOptions, Directions, SoaSlices};
use shading::simd::Backend;
use shading::{BlinnPhong, Phong, PowTier, ShadingModel};
use simd_common::{add3, available_backends, dot3, perturb, reflect3, to_f32, widen, Rng, U};

const K_D: f32 = 0.375;
const K_S: f32 = 0.625;

#[derive(Clone, Copy, Debug)]
enum Lobe {
    Phong,
    BlinnPhong,
}

impl Lobe {
    /// The documented bound of the computed cosine's error: `21u` for
    /// Phong's `R·V`; `4u` for Blinn-Phong's `N·(L+V)/|L+V|`, which enters
    /// through the squared base (`specular_bound_blinn`).
    fn cosine_error(self) -> f64 {
        match self {
            Lobe::Phong => 21.0 * U,
            Lobe::BlinnPhong => 4.0 * U,
        }
    }

    /// The exact lobe cosine of the (widened) inputs.
    fn cosine(self, n: [f64; 3], l: [f64; 3], v: [f64; 3]) -> f64 {
        match self {
            Lobe::Phong => 2.0 * dot3(n, l) * dot3(n, v) - dot3(l, v),
            Lobe::BlinnPhong => {
                let h = add3(l, v);
                dot3(n, h) / dot3(h, h).sqrt()
            }
        }
    }
}

/// The tier's relative and absolute error (`shading::pow`).
fn tier_error(tier: PowTier) -> (f64, f64) {
    match tier {
        PowTier::Accurate => (3.0 * U, 2f64.powi(-126)),
        PowTier::Fast => (1e-5, 1e-11),
    }
}

/// The documented bound of the specular term's error.
fn specular_bound(c: f64, alpha: f64, e: f64, tier: PowTier) -> f64 {
    let (eps, tau) = tier_error(tier);
    let c_plus = c.max(0.0);
    let carried = if alpha >= 1.0 {
        alpha * (c_plus + e).powf(alpha - 1.0) * e
    } else {
        // x^α is concave: at most e^α anywhere, and the slope at c⁺ − e
        // away from 0 (0^(α−1) = ∞ leaves the first).
        (alpha * (c_plus - e).max(0.0).powf(alpha - 1.0) * e).min(e.powf(alpha))
    };
    f64::from(K_S) * (carried + (c_plus + e).powf(alpha) * (eps + 3.0 * U) + tau)
}

/// Blinn-Phong's documented bound: its base `b = (c⁺)²` is within
/// `e_b = 2·c⁺·e + e² + 7u·(c⁺ + e)²` (`7.07u` in the fast tier, whose
/// quotient is within `1.07u` on AVX-512) and raised to `α/2`, so the
/// specular bound with `(b, α/2, e_b)` in place of `(c, α, e)`.
fn specular_bound_blinn(c: f64, alpha: f64, e: f64, tier: PowTier) -> f64 {
    let c_plus = c.max(0.0);
    let roundings = match tier {
        PowTier::Fast => 7.07,
        _ => 7.0,
    };
    let e_b = 2.0 * c_plus * e + e * e + roundings * U * (c_plus + e).powi(2);
    specular_bound(c_plus * c_plus, alpha / 2.0, e_b, tier)
}

struct Inputs {
    n: [Vec<f32>; 3],
    l: [Vec<f32>; 3],
    v: [Vec<f32>; 3],
}

impl Inputs {
    fn sample(&self, i: usize) -> [[f64; 3]; 3] {
        let get = |c: &[Vec<f32>; 3]| widen([c[0][i], c[1][i], c[2][i]]);
        [get(&self.n), get(&self.l), get(&self.v)]
    }
}

/// Random unit `N` and `L` above each other, `V` random in `N`'s hemisphere
/// for even samples and within ~`2/√α` of the lobe's axis for odd ones.
fn inputs(rng: &mut Rng, len: usize, alpha: f64) -> Inputs {
    let mut out = Inputs {
        n: Default::default(),
        l: Default::default(),
        v: Default::default(),
    };
    let spread = (2.0 / alpha.max(1.0).sqrt()).min(1.0);
    for i in 0..len {
        let n = rng.unit();
        let theta = rng.range(0.0, 1.5);
        let l = perturb(rng, n, theta);
        let v = if i % 2 == 0 {
            let theta = rng.range(0.0, 1.5);
            perturb(rng, n, theta)
        } else {
            // Around the mirror direction R = 2(N·L)N − L: there R·V and
            // (for Blinn-Phong, whose H is then near N) N·H are near 1.
            let theta = rng.range(0.0, spread);
            perturb(rng, reflect3(l, n), theta)
        };
        for (dst, src) in [(&mut out.n, n), (&mut out.l, l), (&mut out.v, v)] {
            let s = to_f32(src);
            for k in 0..3 {
                dst[k].push(s[k]);
            }
        }
    }
    out
}

fn soa(c: &[Vec<f32>; 3]) -> Directions<'_, f32> {
    Directions::Soa(SoaSlices::new(&c[0], &c[1], &c[2]).unwrap())
}

/// Runs one configuration, asserting the bound on every sample; returns the
/// largest error ÷ bound among results above 1e-30.
fn check(lobe: Lobe, alpha: f32, tier: PowTier, backend: Option<Backend>, inputs: &Inputs) -> f64 {
    let len = inputs.n[0].len();
    let (mut diffuse, mut specular) = (vec![f32::NAN; len], vec![f32::NAN; len]);
    let lights = BatchLights::per_sample(soa(&inputs.l), 1.0, 1.0).unwrap();
    let options = BatchOptions { tier, backend };
    let (n, v) = (soa(&inputs.n), soa(&inputs.v));
    match lobe {
        Lobe::Phong => {
            let model: Phong = Phong::new(K_D, K_S, alpha).unwrap();
            model.terms_batch(&n, &v, &lights, &mut diffuse, &mut specular, options)
        }
        Lobe::BlinnPhong => {
            let model: BlinnPhong = BlinnPhong::new(K_D, K_S, alpha).unwrap();
            model.terms_batch(&n, &v, &lights, &mut diffuse, &mut specular, options)
        }
    }
    .unwrap();
    let e = lobe.cosine_error();
    let alpha64 = f64::from(alpha);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for i in 0..len {
        let [n, l, v] = inputs.sample(i);
        let n_dot_l = dot3(n, l);
        // Within 4u of the terminator the gate may go either way.
        if n_dot_l.abs() <= 4.0 * U {
            continue;
        }
        checked += 1;
        let label = || {
            format!("{lobe:?} α={alpha} {tier:?} {backend:?} sample {i}: N={n:?} L={l:?} V={v:?}")
        };
        let exact_diffuse = f64::from(K_D) * n_dot_l.max(0.0);
        let diffuse_error = (f64::from(diffuse[i]) - exact_diffuse).abs();
        assert!(
            diffuse_error <= f64::from(K_D) * 5.0 * U,
            "diffuse {} vs {exact_diffuse}: {}",
            diffuse[i],
            label()
        );
        let c = lobe.cosine(n, l, v);
        let exact = if n_dot_l > 0.0 {
            f64::from(K_S) * c.max(0.0).powf(alpha64)
        } else {
            0.0
        };
        let bound = if n_dot_l <= 0.0 {
            0.0
        } else if matches!(lobe, Lobe::BlinnPhong) {
            specular_bound_blinn(c, alpha64, e, tier)
        } else {
            specular_bound(c, alpha64, e, tier)
        };
        let error = (f64::from(specular[i]) - exact).abs();
        assert!(
            error <= bound,
            "specular {} vs {exact} (error {error:e} > bound {bound:e}): {}",
            specular[i],
            label()
        );
        // The statistic leaves out results near the flush to 0 below
        // 2^-126, where the absolute allowance τ is all of the bound.
        if exact > 1e-30 {
            worst = worst.max(error / bound);
        }
    }
    assert!(
        checked > len / 2,
        "too few samples away from the terminator"
    );
    worst
}

#[test]
fn batches_stay_within_the_documented_closed_form_bound() {
    let mut backends: Vec<Option<Backend>> = available_backends("closed-form bound")
        .into_iter()
        .map(Some)
        .collect();
    backends.push(None);
    let mut rng = Rng::new(0x5eed_b0d0);
    let mut report = String::new();
    for lobe in [Lobe::Phong, Lobe::BlinnPhong] {
        for alpha in [0.5f32, 1.0, 2.0, 8.0, 32.0, 37.5, 128.0, 1000.0] {
            let inputs = inputs(&mut rng, 4099, f64::from(alpha));
            for tier in [PowTier::Accurate, PowTier::Fast] {
                let mut worst: f64 = 0.0;
                for &backend in &backends {
                    worst = worst.max(check(lobe, alpha, tier, backend, &inputs));
                }
                report.push_str(&format!(
                    "{lobe:?} α={alpha:<6} {tier:?}: max error / bound = {worst:.3}\n"
                ));
            }
        }
    }
    println!("{report}");
}

/// The bound is not vacuous: near the highlight at large α the measured
/// error reaches a visible share of it, so a much less accurate kernel (or
/// a broken reference) would be noticed here before it crossed the bound.
#[test]
fn the_bound_is_reached_in_part_near_the_highlight() {
    for lobe in [Lobe::Phong, Lobe::BlinnPhong] {
        let mut rng = Rng::new(7);
        let inputs = inputs(&mut rng, 4099, 128.0);
        let worst = check(lobe, 128.0, PowTier::Accurate, None, &inputs);
        println!("{lobe:?} α=128: max error / bound = {worst:.3}");
        assert!(worst > 0.02, "{lobe:?}: max error / bound only {worst}");
    }
}
