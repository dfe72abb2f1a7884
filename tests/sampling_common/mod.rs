//! Helpers of `tests/sampling.rs`: a seeded generator, the chi-square
//! distribution, cubature of densities over (θ, φ) cells, and the χ²
//! goodness-of-fit test of pbrt-v4 (`bsdfs_test.cpp`) and Mitsuba 3
//! (`chi2.py`).
//!
//! Nothing here calls the code under test: samples come in as directions,
//! densities as closures.

#![allow(dead_code)]

use std::f64::consts::{PI, TAU};
use std::fmt::Write as _;

use shading::{DVec3, Frame};

// ===========================================================================
// A seeded generator
// ===========================================================================

/// SplitMix64 (Steele, Lea & Flood 2014): fixed seeds, so every failure
/// reproduces.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x243f_6a88_85a3_08d3)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` on the 2⁻⁵³ grid.
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[0, 1)` on the 2⁻²⁴ grid.
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }

    /// A uniformly distributed unit vector.
    pub fn unit(&mut self) -> DVec3 {
        let z = 2.0 * self.f64() - 1.0;
        let phi = TAU * self.f64();
        let r = (1.0 - z * z).max(0.0).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

// ===========================================================================
// The chi-square distribution
// ===========================================================================

/// `ln Γ(x)` for `x > 0`: Lanczos, `g = 7`, 9 terms (relative error ~1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    #[allow(clippy::excessive_precision)]
    const C: [f64; 9] = [
        0.999_999_999_999_809_93,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_13,
        -176.615_029_162_140_59,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_571_6e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1−x) = π/sin(πx).
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * TAU.ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularized upper incomplete gamma function `Q(a, x) = Γ(a, x)/Γ(a)`
/// (Numerical Recipes' `gammq`: the series of `P` below `x = a + 1`, the
/// continued fraction of `Q` (modified Lentz) above).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    assert!(a > 0.0 && x >= 0.0, "gamma_q({a}, {x})");
    if x == 0.0 {
        return 1.0;
    }
    let prefactor = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut ap, mut del, mut sum) = (a, 1.0 / a, 1.0 / a);
        for _ in 0..100_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        1.0 - sum * prefactor
    } else {
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        prefactor * h
    }
}

/// `P(X ≥ statistic)` for `X ~ χ²(dof)`: the p-value.
pub fn chi2_survival(statistic: f64, dof: f64) -> f64 {
    gamma_q(dof / 2.0, statistic / 2.0)
}

/// The per-test significance that keeps the family-wise rate at `alpha`
/// over `tests` independent tests (Šidák).
pub fn sidak(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests as f64)
}

// ===========================================================================
// The (θ, φ) histogram and its expected counts
// ===========================================================================

/// Gauss–Legendre, 4 points on [−1, 1].
#[allow(clippy::excessive_precision)]
const GL_X: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_3,
    0.339_981_043_584_856_3,
    0.861_136_311_594_052_6,
];
#[allow(clippy::excessive_precision)]
const GL_W: [f64; 4] = [
    0.347_854_845_137_453_9,
    0.652_145_154_862_546_1,
    0.652_145_154_862_546_1,
    0.347_854_845_137_453_9,
];

/// A rectangle `[θ0, θ1] × [φ0, φ1]` in the histogram's frame.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    pub theta: [f64; 2],
    pub phi: [f64; 2],
}

/// A (θ, φ) histogram of directions around `axis`: `res_theta × res_phi`
/// equal cells over `θ ∈ [0, θ_max]`, then one cell for `θ ∈ [θ_max, π]`
/// ("beyond"; absent when `θ_max = π`), then one for the samples that were
/// not returned ("no sample"), whose expected count is `N·(1 − ∫p dω)`.
///
/// `θ_max < π` concentrates the cells on a narrow lobe, where a histogram
/// over the whole sphere would put it in one or two cells and test nothing.
pub struct Histogram {
    pub frame: Frame<DVec3>,
    pub theta_max: f64,
    pub res_theta: usize,
    pub res_phi: usize,
}

impl Histogram {
    pub fn new(axis: DVec3, theta_max: f64, res_theta: usize, res_phi: usize) -> Self {
        Self {
            frame: Frame::from_normal(axis.normalize()),
            theta_max: theta_max.min(PI),
            res_theta,
            res_phi,
        }
    }

    fn grid_cells(&self) -> usize {
        self.res_theta * self.res_phi
    }

    fn has_beyond(&self) -> bool {
        self.theta_max < PI
    }

    /// Index of the "beyond" cell.
    fn beyond(&self) -> usize {
        self.grid_cells()
    }

    /// Index of the "no sample" cell.
    fn none(&self) -> usize {
        self.grid_cells() + 1
    }

    pub fn cells(&self) -> usize {
        self.grid_cells() + 2
    }

    /// `(θ, φ)` of `d` in the frame, `φ ∈ [0, 2π)`.
    pub fn angles(&self, d: DVec3) -> (f64, f64) {
        let d = d.normalize();
        let local = self.frame.to_local(d);
        let theta = local.z.clamp(-1.0, 1.0).acos();
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += TAU;
        }
        (theta, phi)
    }

    pub fn bin(&self, sample: Option<DVec3>) -> usize {
        let Some(d) = sample else {
            return self.none();
        };
        let (theta, phi) = self.angles(d);
        if theta >= self.theta_max {
            return self.beyond();
        }
        let i = ((theta / self.theta_max * self.res_theta as f64) as usize).min(self.res_theta - 1);
        let j = ((phi / TAU * self.res_phi as f64) as usize).min(self.res_phi - 1);
        i * self.res_phi + j
    }

    pub fn grid_cell(&self, index: usize) -> Cell {
        let (i, j) = (index / self.res_phi, index % self.res_phi);
        let dt = self.theta_max / self.res_theta as f64;
        let dp = TAU / self.res_phi as f64;
        Cell {
            theta: [i as f64 * dt, (i + 1) as f64 * dt],
            phi: [j as f64 * dp, (j + 1) as f64 * dp],
        }
    }

    /// The direction at `(θ, φ)`.
    pub fn direction(&self, theta: f64, phi: f64) -> DVec3 {
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        self.frame.to_world(DVec3::new(st * cp, st * sp, ct))
    }

    /// `∫∫ p sin θ dθ dφ` over `cell` by a 4×4 Gauss–Legendre rule.
    fn rule(&self, pdf: &dyn Fn(DVec3) -> f64, cell: Cell) -> f64 {
        let (ct, ht) = (
            0.5 * (cell.theta[0] + cell.theta[1]),
            0.5 * (cell.theta[1] - cell.theta[0]),
        );
        let (cp, hp) = (
            0.5 * (cell.phi[0] + cell.phi[1]),
            0.5 * (cell.phi[1] - cell.phi[0]),
        );
        let mut sum = 0.0;
        for (xt, wt) in GL_X.iter().zip(GL_W) {
            let theta = ct + ht * xt;
            let s = theta.sin();
            for (xp, wp) in GL_X.iter().zip(GL_W) {
                sum += wt * wp * s * pdf(self.direction(theta, cp + hp * xp));
            }
        }
        sum * ht * hp
    }

    fn quarters(cell: Cell) -> [Cell; 4] {
        let tm = 0.5 * (cell.theta[0] + cell.theta[1]);
        let pm = 0.5 * (cell.phi[0] + cell.phi[1]);
        [
            Cell {
                theta: [cell.theta[0], tm],
                phi: [cell.phi[0], pm],
            },
            Cell {
                theta: [cell.theta[0], tm],
                phi: [pm, cell.phi[1]],
            },
            Cell {
                theta: [tm, cell.theta[1]],
                phi: [cell.phi[0], pm],
            },
            Cell {
                theta: [tm, cell.theta[1]],
                phi: [pm, cell.phi[1]],
            },
        ]
    }

    /// Adaptive cubature: the 4×4 rule against its four quarters, each
    /// quarter refined with half the tolerance (which converges on the
    /// jumps at the horizon, where the error per level halves).
    fn adaptive(
        &self,
        pdf: &dyn Fn(DVec3) -> f64,
        cell: Cell,
        whole: f64,
        tolerance: f64,
        depth: u32,
    ) -> f64 {
        let quarters = Self::quarters(cell);
        let parts = quarters.map(|q| self.rule(pdf, q));
        let sum: f64 = parts.iter().sum();
        if depth >= 9 || (sum - whole).abs() <= tolerance {
            return sum;
        }
        quarters
            .iter()
            .zip(parts)
            .map(|(&q, p)| self.adaptive(pdf, q, p, tolerance * 0.5, depth + 1))
            .sum()
    }

    /// `∫∫ p sin θ dθ dφ` over `cell` to about `tolerance`.
    pub fn integrate(&self, pdf: &dyn Fn(DVec3) -> f64, cell: Cell, tolerance: f64) -> f64 {
        let whole = self.rule(pdf, cell);
        self.adaptive(pdf, cell, whole, tolerance, 0)
    }

    fn beyond_cells(&self) -> Vec<Cell> {
        if !self.has_beyond() {
            return Vec::new();
        }
        let dp = TAU / self.res_phi as f64;
        (0..self.res_phi)
            .map(|j| Cell {
                theta: [self.theta_max, PI],
                phi: [j as f64 * dp, (j + 1) as f64 * dp],
            })
            .collect()
    }

    /// The probabilities of every cell: the grid's and "beyond"'s by
    /// cubature (absolute tolerance `tolerance` per cell), "no sample"'s as
    /// `1 − Σ` (clamped at 0). Returns them and `Σ`, the density's integral.
    pub fn probabilities(&self, pdf: &dyn Fn(DVec3) -> f64, tolerance: f64) -> (Vec<f64>, f64) {
        let mut p = vec![0.0; self.cells()];
        for (index, slot) in p.iter_mut().enumerate().take(self.grid_cells()) {
            *slot = self.integrate(pdf, self.grid_cell(index), tolerance);
        }
        p[self.beyond()] = self
            .beyond_cells()
            .into_iter()
            .map(|c| self.integrate(pdf, c, tolerance / self.res_phi as f64))
            .sum();
        let total: f64 = p[..=self.beyond()].iter().sum();
        p[self.none()] = (1.0 - total).max(0.0);
        (p, total)
    }

    pub fn label(&self, index: usize) -> String {
        if index == self.none() {
            "no sample".to_string()
        } else if index == self.beyond() {
            format!("θ ∈ [{:.2}°, 180°]", self.theta_max.to_degrees())
        } else {
            let c = self.grid_cell(index);
            format!(
                "θ ∈ [{:6.2}°, {:6.2}°], φ ∈ [{:6.2}°, {:6.2}°]",
                c.theta[0].to_degrees(),
                c.theta[1].to_degrees(),
                c.phi[0].to_degrees(),
                c.phi[1].to_degrees()
            )
        }
    }
}

// ===========================================================================
// The χ² test
// ===========================================================================

/// The outcome of one χ² test.
#[derive(Clone, Debug)]
pub struct Chi2 {
    pub name: String,
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// `∫ p dω` by cubature.
    pub total: f64,
    /// Samples that were not returned.
    pub none: u64,
    /// Cells with samples where the density is zero (each a failure).
    pub zero_cells: Vec<String>,
    /// The cells contributing most to the statistic, for the failure report.
    pub worst: Vec<String>,
}

impl Chi2 {
    pub fn passed(&self, significance: f64) -> bool {
        self.zero_cells.is_empty() && self.p_value >= significance
    }

    pub fn report(&self) -> String {
        let mut s = format!(
            "{}: χ² = {:.1}, dof = {}, p = {:.4}, ∫p = {:.6}, no sample: {}\n",
            self.name, self.statistic, self.dof, self.p_value, self.total, self.none
        );
        for z in self.zero_cells.iter().take(10) {
            let _ = writeln!(s, "  SAMPLES WHERE THE DENSITY IS ZERO: {z}");
        }
        if self.zero_cells.len() > 10 {
            let _ = writeln!(s, "  … and {} more such cells", self.zero_cells.len() - 10);
        }
        let _ = writeln!(s, "  worst cells (observed, expected, (o−e)²/e):");
        for w in &self.worst {
            let _ = writeln!(s, "    {w}");
        }
        s
    }
}

/// Runs the χ² goodness-of-fit test of `samples` (`None` = no sample)
/// against the density `pdf` on `histogram`:
///
/// 1. counts per cell;
/// 2. expected counts `N·∫ p dω` per cell by adaptive cubature (tolerance
///    0.25 counts per cell);
/// 3. a sample at which the density is not `> 0` fails (so does a cell of
///    expected count 0 with samples in it, unless the density is positive
///    at those samples: a sliver at the horizon that the cubature missed);
/// 4. cells with expected count < 5 are pooled, and the pool is merged with
///    the smallest cells until its expected count is ≥ 5 (Mitsuba 3);
/// 5. `χ² = Σ (o − e)²/e`, `dof = cells − 1` (the total `N` is fixed: the
///    "no sample" cell is one of the multinomial's categories), and the
///    p-value from the chi-square distribution.
pub fn chi2_test(
    name: String,
    histogram: &Histogram,
    samples: impl Iterator<Item = Option<DVec3>>,
    pdf: &dyn Fn(DVec3) -> f64,
) -> Chi2 {
    let mut observed = vec![0u64; histogram.cells()];
    // Samples at which the density is not > 0, per cell.
    let mut impossible = vec![0u64; histogram.cells()];
    let mut n = 0u64;
    for s in samples {
        let cell = histogram.bin(s);
        observed[cell] += 1;
        if let Some(d) = s {
            let positive = pdf(d) > 0.0; // false for NaN
            if !positive {
                impossible[cell] += 1;
            }
        }
        n += 1;
    }
    let nf = n as f64;
    let (p, total) = histogram.probabilities(pdf, 0.25 / nf);
    let expected: Vec<f64> = p.iter().map(|p| p * nf).collect();

    // A sample where the density is zero fails: in a cell whose expected
    // count is 0, or anywhere else. (A cell whose cubature missed a sliver
    // of positive density at the horizon has expected count 0 but samples
    // of positive density: it is pooled, not failed.)
    let mut zero_cells = Vec::new();
    for (i, (&e, &o)) in expected.iter().zip(&observed).enumerate() {
        if impossible[i] > 0 {
            zero_cells.push(format!(
                "{}: {} of {o} samples at zero density (expected count {e:.2})",
                histogram.label(i),
                impossible[i]
            ));
        } else if i == histogram.none() && e == 0.0 && o > 0 {
            zero_cells.push(format!("no sample: {o}, but ∫p = {total}"));
        }
    }

    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pooled_e, mut pooled_o, mut pooled_n) = (0.0, 0u64, 0usize);
    let mut k = 0;
    while k < order.len() && expected[order[k]] < 5.0 {
        pooled_e += expected[order[k]];
        pooled_o += observed[order[k]];
        pooled_n += 1;
        k += 1;
    }
    while pooled_n > 0 && pooled_e < 5.0 && k < order.len() {
        pooled_e += expected[order[k]];
        pooled_o += observed[order[k]];
        pooled_n += 1;
        k += 1;
    }
    let mut terms: Vec<(f64, String)> = Vec::new();
    let mut statistic = 0.0;
    let mut cells = 0;
    for &i in &order[k..] {
        let (e, o) = (expected[i], observed[i] as f64);
        let t = (o - e) * (o - e) / e;
        statistic += t;
        cells += 1;
        terms.push((t, format!("{}: {o}, {e:.1}, {t:.1}", histogram.label(i))));
    }
    if pooled_n > 0 && pooled_e > 0.0 {
        let (e, o) = (pooled_e, pooled_o as f64);
        let t = (o - e) * (o - e) / e;
        statistic += t;
        cells += 1;
        terms.push((t, format!("{pooled_n} pooled cells: {o}, {e:.1}, {t:.1}")));
    }
    let dof = cells.max(2) - 1;
    terms.sort_by(|a, b| b.0.total_cmp(&a.0));
    Chi2 {
        name,
        statistic,
        dof,
        p_value: chi2_survival(statistic, dof as f64),
        total,
        none: observed[histogram.none()],
        zero_cells,
        worst: terms.into_iter().take(8).map(|t| t.1).collect(),
    }
}

/// Runs a family of χ² tests, prints the p-value table, and panics with the
/// failing tests' worst cells if any fails at the Šidák-corrected level of
/// `alpha` over the family.
pub fn assert_family(title: &str, results: &[Chi2], alpha: f64) {
    let significance = sidak(alpha, results.len());
    let mut table = format!(
        "{title}: {} χ² tests, Šidák-corrected significance {significance:.3e}\n",
        results.len()
    );
    for r in results {
        let _ = writeln!(
            table,
            "  {:58} χ² = {:9.1}  dof = {:5}  p = {:.4}  ∫p = {:.5}  {}",
            r.name,
            r.statistic,
            r.dof,
            r.p_value,
            r.total,
            if r.passed(significance) { "ok" } else { "FAIL" }
        );
    }
    println!("{table}");
    let failures: Vec<String> = results
        .iter()
        .filter(|r| !r.passed(significance))
        .map(Chi2::report)
        .collect();
    assert!(
        failures.is_empty(),
        "{title}: {} of {} χ² tests failed (significance {significance:.3e}):\n{}",
        failures.len(),
        results.len(),
        failures.join("\n")
    );
}
