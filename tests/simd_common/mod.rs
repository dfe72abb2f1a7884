//! Helpers shared by `tests/simd.rs`, `tests/pow.rs` and
//! `tests/pow_exhaustive.rs`: a deterministic PRNG, ULP arithmetic, the
//! `x^α` oracle and tier checks, the batch route to a backend's `pow`
//! ([`PowProbe`]), and an independent `f64` reference of every model that
//! carries, next to each value, an interval proven to hold what a batch
//! computes ([`Fmt`], [`Val`]; the derivation is in "The error model"
//! below).
//!
//! Nothing here calls the crate to compute an expected value: the
//! reference is written from the formulas of REFERENCE.md and the crate's
//! documented conventions (clamps, gates, special values).

#![allow(dead_code)]

use shading::batch::{BatchLights, BatchOptions, Directions, SoaSlices};
use shading::simd::Backend;
use shading::{Light, Phong, PowTier, ShadingModel, Vec3};

// ---------------------------------------------------------------------------
// PRNG
// ---------------------------------------------------------------------------

/// SplitMix64: deterministic, seedable, good enough for test inputs.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9e37_79b9_7f4a_7c15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
    /// A uniformly distributed unit vector (in `f64`).
    pub fn unit(&mut self) -> [f64; 3] {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, 2.0 * core::f64::consts::PI);
        let r = (1.0 - z * z).max(0.0).sqrt();
        [r * phi.cos(), r * phi.sin(), z]
    }
}

// ---------------------------------------------------------------------------
// Vectors in f64
// ---------------------------------------------------------------------------

pub fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn scale3(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn add3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn normalize3(a: [f64; 3]) -> [f64; 3] {
    scale3(a, 1.0 / dot3(a, a).sqrt())
}
/// `R = 2(N·L)N − L`.
pub fn reflect3(l: [f64; 3], n: [f64; 3]) -> [f64; 3] {
    sub3(scale3(n, 2.0 * dot3(n, l)), l)
}
pub fn to_f32(a: [f64; 3]) -> [f32; 3] {
    [a[0] as f32, a[1] as f32, a[2] as f32]
}
pub fn widen(a: [f32; 3]) -> [f64; 3] {
    [f64::from(a[0]), f64::from(a[1]), f64::from(a[2])]
}

/// A unit vector at angle `theta` from the unit `axis` (random azimuth).
pub fn perturb(rng: &mut Rng, axis: [f64; 3], theta: f64) -> [f64; 3] {
    // Any vector orthogonal to `axis`, then rotate.
    let helper = if axis[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = normalize3(sub3(helper, scale3(axis, dot3(helper, axis))));
    let t2 = [
        axis[1] * t1[2] - axis[2] * t1[1],
        axis[2] * t1[0] - axis[0] * t1[2],
        axis[0] * t1[1] - axis[1] * t1[0],
    ];
    let phi = rng.range(0.0, 2.0 * core::f64::consts::PI);
    let (s, c) = theta.sin_cos();
    add3(
        scale3(axis, c),
        add3(scale3(t1, s * phi.cos()), scale3(t2, s * phi.sin())),
    )
}

// ---------------------------------------------------------------------------
// ULPs
// ---------------------------------------------------------------------------

/// The unit roundoff of `f32`, `2^-24`.
pub const U: f64 = 1.0 / 16_777_216.0;
/// `2^-126`, the smallest positive normal `f32`.
pub const MIN_NORMAL: f64 = 1.175_494_350_822_287_5e-38;
/// `1.04·2^-126`: the fast tier's repeated squaring may flush results
/// below this to `+0` (`shading::pow`: it flushes by the base, which also
/// catches the normal results below `(1 + 2^-12)^n·2^-126`).
pub const SQUARING_FLUSH_EDGE: f64 = 1.04 * MIN_NORMAL;
/// An absolute allowance per operation for results in the subnormal range
/// (an operation whose exact result is below `2^-126` can be off by half
/// of `2^-149`; 64 of them is a wide margin for the ~20 operations of a
/// sample).
pub const UNDERFLOW: f64 = 64.0 * 1.401_298_464_324_817e-45;

/// `γ_k = k·u/(1 − k·u)`, the classic bound of `k` roundings.
pub fn gamma(k: f64) -> f64 {
    k * U / (1.0 - k * U)
}

/// The ULP of `f32` at `|x|`: `2^(⌊log2 |x|⌋ − 23)`, `2^-149` below `2^-126`.
pub fn ulp_f32(x: f64) -> f64 {
    let a = x.abs();
    if a.is_nan() || a < MIN_NORMAL {
        return 2f64.powi(-149);
    }
    if a >= f64::from(f32::MAX) {
        return 2f64.powi(104);
    }
    let e = a.log2().floor();
    // log2 may be off by one at binade boundaries: fix it up exactly.
    let mut e = e as i32;
    if 2f64.powi(e) > a {
        e -= 1;
    }
    if 2f64.powi(e + 1) <= a {
        e += 1;
    }
    2f64.powi(e - 23)
}

/// The distance in ULPs between two `f32` of the same sign (bit difference),
/// with `+0` and `-0` equal; `u32::MAX` if either is NaN or the signs differ.
pub fn ulp_distance(a: f32, b: f32) -> u32 {
    if a.is_nan() || b.is_nan() {
        return u32::MAX;
    }
    if a == b {
        return 0;
    }
    if a.is_sign_negative() != b.is_sign_negative() {
        return u32::MAX;
    }
    a.to_bits().abs_diff(b.to_bits())
}

/// Bitwise equality with every NaN equal to every other.
pub fn same_bits_f32(a: f32, b: f32) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}
pub fn same_bits_f64(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}

// ---------------------------------------------------------------------------
// Primes
// ---------------------------------------------------------------------------

/// Every prime `≤ n`.
pub fn primes_up_to(n: usize) -> Vec<usize> {
    let mut sieve = vec![true; n + 1];
    let mut primes = Vec::new();
    for i in 2..=n {
        if sieve[i] {
            primes.push(i);
            let mut j = i * i;
            while j <= n {
                sieve[j] = false;
                j += i;
            }
        }
    }
    primes
}

// ---------------------------------------------------------------------------
// pow oracle and tier bounds
// ---------------------------------------------------------------------------

/// `x^α` in `f64` (glibc's `pow`, < 1 ULP of `f64`), the oracle of both tiers.
pub fn pow_exact(x: f32, alpha: f32) -> f64 {
    f64::from(x).powf(f64::from(alpha))
}

/// The accurate tier's expected value: the `f32` rounding of the `f64`
/// oracle, with results below `2^-126` expected as `0` (the documented
/// flush).
pub fn pow_oracle_f32(exact: f64) -> f32 {
    if exact < MIN_NORMAL {
        0.0
    } else {
        exact as f32
    }
}

/// The accurate-tier check of one result: `Ok(ulps)` with the ULP distance
/// from the correctly rounded oracle (must be ≤ 1), or `Err` with a reason.
///
/// At the flush boundary the implementation decides on its own `f64`
/// result (rel. error ≤ 1.1e-8) against `2^-126·(1 − 2^-25)`, so an exact
/// value within one `f32` ULP below `2^-126` may come out as `2^-126`:
/// that is the neighbour of the correctly rounded value at that scale and
/// counts as 1 ULP.
pub fn check_accurate(x: f32, alpha: f32, exact: f64, got: f32) -> Result<u32, String> {
    let want = pow_oracle_f32(exact);
    if exact.is_nan() {
        return if got.is_nan() {
            Ok(0)
        } else {
            Err(format!("{x:e}^{alpha}: want NaN, got {got:e}"))
        };
    }
    if want == 0.0 {
        if got == 0.0 && got.is_sign_positive() {
            return Ok(0);
        }
        if got == f32::MIN_POSITIVE && exact >= MIN_NORMAL * (1.0 - U) {
            return Ok(1);
        }
        return Err(format!(
            "{x:e}^{alpha} = {exact:e} (below 2^-126): want +0, got {got:e} ({:#010x})",
            got.to_bits()
        ));
    }
    let d = ulp_distance(want, got);
    if d <= 1 {
        Ok(d)
    } else {
        Err(format!(
            "{x:e}^{alpha} = {exact:e}: want {want:e} ({:#010x}), got {got:e} ({:#010x}), {d} ULP",
            want.to_bits(),
            got.to_bits()
        ))
    }
}

/// The fast tier's documented bound on `x ∈ [0, 1]`: relative `1e-5` where
/// `x^α ≥ 2^-20`, absolute `1e-11` below. Returns the error measure (the
/// relative error, or the absolute error below `2^-20`) and whether it is
/// within the bound.
pub fn fast_error(exact: f64, got: f32) -> (f64, bool, bool) {
    let got = f64::from(got);
    if exact >= 2f64.powi(-20) {
        let rel = (got - exact).abs() / exact;
        (rel, true, rel <= 1e-5)
    } else {
        let abs = (got - exact).abs();
        (abs, false, abs <= 1e-11)
    }
}

/// The portable lanes' `pow` tier as a function.
pub fn tier_name(tier: PowTier) -> &'static str {
    match tier {
        PowTier::Accurate => "accurate",
        PowTier::Fast => "fast",
    }
}

// ---------------------------------------------------------------------------
// The batch route to a backend's pow
// ---------------------------------------------------------------------------

/// `pow(max(x, 0), α)` on `backend` in `tier`, through a Phong batch with
/// `k_d = 0`, `k_s = 1`, unit light power, `N = L = +z` and `V = (0, 0, x)`:
/// then in `f32`, on every backend, `N·L = 1`, `N·V = L·V = x` and
/// `R·V = (1+1)·x − x = x` exactly (fused or not: `2x` is exact), the gate
/// `N·L > 0` is open and the specular term is `1·pow(max0(x), α)` — so the
/// specular slice holds the backend's `pow` of `max0(x)` bit for bit
/// (`max0` keeps NaN, `-0` and `+∞`; negative `x` become `+0`).
pub struct PowProbe {
    zeros: Vec<f32>,
    diffuse: Vec<f32>,
}

impl PowProbe {
    pub fn new() -> Self {
        Self {
            zeros: Vec::new(),
            diffuse: Vec::new(),
        }
    }

    pub fn run(
        &mut self,
        backend: Backend,
        tier: PowTier,
        alpha: f32,
        x: &[f32],
        out: &mut [f32],
    ) -> Result<(), shading::Error> {
        assert_eq!(x.len(), out.len());
        if self.zeros.len() < x.len() {
            self.zeros.resize(x.len(), 0.0);
            self.diffuse.resize(x.len(), 0.0);
        }
        let phong = Phong::new(0.0f32, 1.0, alpha)?;
        let zeros = &self.zeros[..x.len()];
        let view = Directions::Soa(SoaSlices::new(zeros, zeros, x)?);
        let normals = Directions::Uniform(Vec3::Z);
        let light = [Light::new(Vec3::Z)];
        phong.terms_batch(
            &normals,
            &view,
            &BatchLights::uniform(&light),
            &mut self.diffuse[..x.len()],
            out,
            BatchOptions {
                tier,
                backend: Some(backend),
            },
        )
    }
}

impl Default for PowProbe {
    fn default() -> Self {
        Self::new()
    }
}

/// The backends this CPU has, printing a line for each one it lacks.
pub fn available_backends(what: &str) -> Vec<Backend> {
    Backend::ALL
        .into_iter()
        .filter(|b| {
            let ok = b.is_available();
            if !ok {
                println!(
                    "backend {} not available on this CPU: skipped ({what})",
                    b.name()
                );
            }
            ok
        })
        .collect()
}

// ---------------------------------------------------------------------------
// The reference: an f64 evaluation of the models with a per-sample error
// bound, as intervals.
// ---------------------------------------------------------------------------
//
// # The error model (the derivation of every batch test's bound)
//
// The batch computes in `f32` (or `f64`) with round-to-nearest. Every
// `+ − × ÷ sqrt` returns `op(x̂, ŷ)(1 + δ) + η` with `|δ| ≤ u` (`u = 2^-24`
// for `f32`, `2^-53` for `f64`) and `|η| ≤ 2^-150` (`2^-1074` is used for
// `f64`, whose `2^-1075` is not representable), the latter only for
// products and quotients (sums and square roots of representable
// numbers never underflow inexactly). A `mul_add` may be fused (one
// rounding) or not (two): both lie in the interval of the unfused form, so
// one bound covers every backend.
//
// The reference value of a sample is the model's formula evaluated in
// `f64` on exact copies of the *same* `f32` inputs (so input rounding is no
// error); next to it we carry an interval `[lo, hi]` that provably holds
// the value the batch computes: each operation maps its operands'
// intervals to the interval of exact results (monotone or corner-wise),
// then widens it by `w = u + 4·2^-53` relative (the batch's rounding plus
// the `f64` rounding of the interval ends) and by `η`. The bound of a
// sample is `max(x − lo, hi − x)`; the test asserts `lo ≤ result ≤ hi` and
// reports `|result − x|` against that bound. To first order:
//
// - a dot product of `f32` vectors is within `γ₃·Σ|aᵢbᵢ|` (Higham §3.1;
//   three roundings on the longest path, fused or not) plus `3η`, so the
//   cosines `N·L`, `N·V`, `L·V` are off by a few `2^-24` absolute for unit
//   vectors (the reference's own `f64` sum of exact products adds
//   `2·2^-53·Σ|aᵢbᵢ|`);
// - `R·V = 2(N·L)(N·V) − L·V` (equal to `(2(N·L)N − L)·V` for any
//   vectors) adds `2(|N·V|e_NL + |N·L|e_NV) + e_LV` plus two roundings;
//   `N·H = N·(L+V)/sqrt(|L+V|²)` from the rounded sum `L + V` (one rounding
//   per component, exact near `L = −V`) adds the errors of two dot
//   products, a square root and a quotient, amplified by `1/|L+V|`;
// - through `c^α` an absolute error `e_c` of the cosine becomes
//   `α·c^(α−1)·e_c`, times `k_s·i_s`: the interval does exactly this by
//   evaluating `lo^α` and `hi^α` (x^α is monotone), which is also right for
//   `α < 1` and where `c` is within `e_c` of 0;
// - `x^α` itself adds the tier's error ([`PowModel`]): accurate `f32` is
//   "correctly rounded or its neighbour", i.e. within `1.5 ULP ≤ 3u` of the
//   exact value, plus `2^-126` where the documented flush of subnormal
//   results applies; fast `f32` is relative `1e-5` where `x^α ≥ 2^-20` and
//   absolute `1e-11` below; `f64`: 1 ULP (libm), relative `2e-8` (fast);
// - the products by `k_d·i_d`, `k_s·i_s` (each rounded once in `f32`), the
//   sum over lights and the final `(k_a·I_a + diffuse) + specular` (the
//   first sum may fuse with the diffuse product) add a few ULP of the
//   result; the BRDFs' constants `k_d/π` (two roundings) and
//   `k_s·norm(n)` (one) likewise.
//
// Zero is exact: a product with an exact 0, or a dot product whose
// products are all 0, is exactly ±0; and a dot product whose products and
// partial sums are all representable is exact (the exact-zero
// `N·L` of perpendicular axes must not open the highlight gate).
//
// Where a comparison the kernel makes (`N·L ≤ 0` for the highlight gate,
// `N·V ≤ 0` for a BRDF, `|L+V|² ≤ 0` for the half vector, `y ≥ 127` for
// overflow to `+∞`) can go either way within the interval, both branches are
// allowed ([`explore`]); the branch the exact values take is the *primary*
// one, and only results on it count in the error statistics.
//
// Non-finite values are carried as points. A NaN that comes from a NaN
// input must stay NaN wherever the formula uses it (documented: "a NaN
// component anywhere the formula uses it gives a NaN total"; also through
// `x^0`), and `+∞` from an overflowing `x^α` of finite inputs must be `+∞`
// (documented); those are *strict*. Values computed from ±∞ inputs are not
// specified beyond IEEE arithmetic of *some* arrangement of the formula
// (`∞ − ∞` may or may not occur; `+∞^α = +∞` for `α > 0`, and at `α = 0`
// the lobe adds `x − x` so that `+∞^0` becomes NaN), so they are *lenient*: the result must be non-finite (every
// later operation keeps a `+∞`/NaN non-finite). Where the sign of an
// infinity is uncertain (`∞` times a value that may be 0 or negative,
// after which `max(−∞, 0) = 0`) the outcome is "unknown": counted, never
// silently passed.

/// The unit roundoff of `f64`, `2^-53`.
pub const U64: f64 = 1.0 / 9_007_199_254_740_992.0;

/// The floating-point format a batch computes in.
#[derive(Clone, Copy, Debug)]
pub struct Fmt {
    /// Unit roundoff.
    pub u: f64,
    /// Relative widening per operation: `u` plus the `f64` rounding of the
    /// interval ends.
    pub w: f64,
    /// Absolute error of an underflowing product or quotient.
    pub eta: f64,
    /// Error factor of a three-term dot product against the reference's.
    pub dot: f64,
    /// The largest finite value.
    pub max: f64,
    /// The smallest positive (subnormal) value.
    pub min_sub: f64,
    /// `true` for `f32`.
    pub single: bool,
}

impl Fmt {
    pub fn f32() -> Self {
        Self {
            u: U,
            w: U + 4.0 * U64,
            eta: 2f64.powi(-150),
            // γ₃(2^-24) for the batch; 2·2^-53 for the reference's f64 sum
            // of the (exact) products.
            dot: gamma(3.0) + 2.0 * U64,
            max: f64::from(f32::MAX),
            min_sub: 2f64.powi(-149),
            single: true,
        }
    }
    pub fn f64() -> Self {
        let g3 = 3.0 * U64 / (1.0 - 3.0 * U64);
        Self {
            u: U64,
            w: 5.0 * U64,
            // Half the smallest subnormal, 2^-1075, is not an f64: use 2^-1074.
            eta: 2f64.powi(-1074),
            // Both the batch's and the reference's f64 dot products are
            // within γ₃(2^-53)·Σ|aᵢbᵢ| of the exact one.
            dot: 2.0 * g3,
            max: f64::MAX,
            min_sub: 2f64.powi(-1074),
            single: false,
        }
    }
    /// `true` if `x` is exactly representable in this format.
    fn representable(&self, x: f64) -> bool {
        if self.single {
            x.is_finite() && f64::from(x as f32) == x
        } else {
            // The batch's f64 result of exact f64 operands need not be the
            // reference's (it may be fused): only 0 is certain.
            x == 0.0
        }
    }
}

/// A reference value `x` and the interval `[lo, hi]` the computed value lies
/// in. Non-finite `x` are points (`lo = hi = x`), `lenient` if any
/// non-finite result is acceptable (see the error model). `unknown` marks
/// a value the model cannot bound.
#[derive(Clone, Copy, Debug)]
pub struct Val {
    pub x: f64,
    pub lo: f64,
    pub hi: f64,
    pub unknown: bool,
    pub lenient: bool,
}

impl Val {
    /// An exactly known value.
    pub fn point(x: f64) -> Self {
        Self {
            x,
            lo: x,
            hi: x,
            unknown: false,
            lenient: false,
        }
    }
    /// A non-finite value computed from infinite inputs.
    pub fn lenient(x: f64) -> Self {
        Self {
            lenient: true,
            ..Self::point(x)
        }
    }
    pub fn unknown() -> Self {
        Self {
            x: f64::NAN,
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
            unknown: true,
            lenient: false,
        }
    }
    fn special(&self) -> bool {
        !self.x.is_finite()
    }
    /// An input component: a point, lenient if infinite.
    pub fn input(x: f64) -> Self {
        if x.is_infinite() {
            Self::lenient(x)
        } else {
            Self::point(x)
        }
    }
    fn strict_nan(&self) -> bool {
        self.x.is_nan() && !self.lenient && !self.unknown
    }
    fn is_point(&self) -> bool {
        self.lo == self.hi
    }
    fn is_zero(&self) -> bool {
        !self.unknown && self.lo == 0.0 && self.hi == 0.0
    }
    /// `max(x − lo, hi − x)`.
    pub fn bound(&self) -> f64 {
        (self.x - self.lo).max(self.hi - self.x)
    }
}

/// A comparison's outcome, forced or free: see [`explore`].
pub struct Chooser {
    prefix: Vec<bool>,
    path: Vec<bool>,
    pending: Vec<Vec<bool>>,
}

impl Chooser {
    /// The decision at the next decision point: `primary` is what the exact
    /// values decide; if `alternative_possible`, the other outcome is
    /// explored too (in another run).
    pub fn decide(&mut self, primary: bool, alternative_possible: bool) -> bool {
        let pos = self.path.len();
        let take_alt = if pos < self.prefix.len() {
            self.prefix[pos]
        } else {
            if alternative_possible {
                let mut alt = self.path.clone();
                alt.push(true);
                self.pending.push(alt);
            }
            false
        };
        self.path.push(take_alt);
        primary != take_alt
    }
}

/// One possible computed value: the interval and whether it is on the
/// branch the exact values take.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    pub val: Val,
    pub primary: bool,
}

/// Runs `f` once per combination of ambiguous decisions (at most 64; beyond
/// that the sample is unknown).
pub fn explore(mut f: impl FnMut(&mut Chooser) -> Val) -> Vec<Outcome> {
    let mut out = Vec::with_capacity(1);
    let mut stack = vec![Vec::new()];
    while let Some(prefix) = stack.pop() {
        let mut ch = Chooser {
            prefix,
            path: Vec::new(),
            pending: Vec::new(),
        };
        let val = f(&mut ch);
        out.push(Outcome {
            val,
            primary: !ch.path.iter().any(|&alt| alt),
        });
        stack.append(&mut ch.pending);
        if out.len() > 64 {
            return vec![Outcome {
                val: Val::unknown(),
                primary: true,
            }];
        }
    }
    out
}

/// How `x^α` errs in one tier: the range of computed values for exact
/// values in `[lo, hi]`, and where it overflows to `+∞`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PowModel {
    /// `f32` accurate: correctly rounded or its neighbour (≤ 3u relative),
    /// results below `2^-126` flushed to `+0`.
    Accurate32,
    /// `f32` fast: relative `1e-5` where `x^α ≥ 2^-20`, absolute `1e-11` below.
    Fast32,
    /// `f64` `powf` of the scalar API: ≤ 1 ULP.
    Libm64,
    /// `f64` accurate: `powf` per lane, ≤ 1 ULP, results below `2^-1022` flushed.
    Accurate64,
    /// `f64` fast: relative `2e-8`, results below `2^-1022` flushed.
    Fast64,
}

impl PowModel {
    /// A fast tier's model (the kernels' other fast-tier steps apply).
    pub fn is_fast(self) -> bool {
        matches!(self, Self::Fast32 | Self::Fast64)
    }
    pub fn for_tier(tier: PowTier, single: bool) -> Self {
        match (tier, single) {
            (PowTier::Accurate, true) => Self::Accurate32,
            (PowTier::Fast, true) => Self::Fast32,
            (PowTier::Accurate, false) => Self::Accurate64,
            (PowTier::Fast, false) => Self::Fast64,
        }
    }

    /// The computed values possible for exact values in `[lo, hi]` (`lo ≥ 0`).
    fn widen(self, lo: f64, hi: f64) -> (f64, f64) {
        let flush32 = f64::from(f32::MIN_POSITIVE);
        let flush64 = f64::MIN_POSITIVE;
        let (lo, hi) = match self {
            Self::Accurate32 => {
                let r = 3.0 * U * (1.0 + 2.0 * U);
                (lo * (1.0 - r) - flush32, hi * (1.0 + r) + flush32)
            }
            Self::Fast32 => {
                let t = 2f64.powi(-20);
                let mut e: f64 = 0.0;
                if hi >= t {
                    e = e.max(1e-5 * hi);
                }
                if lo < t {
                    e = e.max(1e-11);
                }
                (lo - e, hi + e)
            }
            Self::Libm64 => (
                lo * (1.0 - 2.0 * U64) - 2f64.powi(-1074),
                hi * (1.0 + 2.0 * U64) + 2f64.powi(-1074),
            ),
            Self::Accurate64 => (
                lo * (1.0 - 2.0 * U64) - flush64,
                hi * (1.0 + 2.0 * U64) + flush64,
            ),
            Self::Fast64 => (lo * (1.0 - 2e-8) - flush64, hi * (1.0 + 2e-8) + flush64),
        };
        (lo.max(0.0), hi)
    }

    /// Where `x^α` overflows to `+∞`: `(documented, finite_up_to)`. Exact
    /// results at or above `documented` are `+∞` (`y ≥ 1023` for the `f64`
    /// fast tier; `powf` overflows); `finite_up_to` is where a finite result
    /// is still accepted. The `f32` tiers return the finite value up to
    /// `f32::MAX` (the accurate tier works in `f64`, the fast tier's tables
    /// overflow in `scalef`, its repeated squaring in IEEE products), as
    /// `tests/pow.rs` pins; the older documented `+∞` from `y ≥ 127` is
    /// still accepted in `[2^127, 2^128)` as the primary outcome. The fast
    /// tier's tables in a batch of one light scale the lobe by `k_s·i_s`
    /// before their last factor (`pow::ScaledTablePow`): `k_s·i_s·x^α` is
    /// finite there where it fits, for `x^α` up to `2^129`.
    fn overflow(self) -> (f64, f64) {
        match self {
            Self::Accurate32 => (2f64.powi(127), 2f64.powi(128)),
            Self::Fast32 => (2f64.powi(127), 2f64.powi(129)),
            Self::Fast64 => (2f64.powi(1023), 2f64.powi(1023)),
            Self::Libm64 | Self::Accurate64 => (f64::INFINITY, f64::INFINITY),
        }
    }
}

/// The result of an operation with special operands `a` (and `b`): `x` as
/// IEEE gives it, strict only if every special operand is (a strict NaN
/// operand always gives a strict NaN).
fn special_result(x: f64, ops: &[Val]) -> Val {
    if ops.iter().any(Val::strict_nan) {
        return Val::point(f64::NAN);
    }
    if !x.is_finite() && ops.iter().any(|o| o.special() && o.lenient) {
        return Val::lenient(x);
    }
    Val::point(x)
}

impl Fmt {
    /// The result interval `[lo, hi]` of exact results, rounded.
    fn round(&self, x: f64, lo: f64, hi: f64, underflow: bool, points: bool) -> Val {
        if points && lo == hi && self.representable(lo) {
            // Exact operands, exact result: no rounding at all.
            return Val::point(lo);
        }
        if lo == 0.0 && hi == 0.0 {
            // A product with an exact 0 operand (or 0 + 0) is exactly ±0.
            return Val::point(0.0);
        }
        let eta = if underflow { self.eta } else { 0.0 };
        let lo = lo - self.w * lo.abs() - eta;
        let hi = hi + self.w * hi.abs() + eta;
        if lo < -self.max || hi > self.max || lo.is_nan() || hi.is_nan() {
            return Val::unknown();
        }
        Val {
            x,
            lo,
            hi,
            unknown: false,
            lenient: false,
        }
    }

    pub fn mul(&self, a: Val, b: Val) -> Val {
        if a.unknown || b.unknown {
            return Val::unknown();
        }
        let x = a.x * b.x;
        if a.special() || b.special() {
            if a.special() && b.special() {
                return special_result(x, &[a, b]);
            }
            let (s, f) = if a.special() { (a, b) } else { (b, a) };
            let x = if s.x.is_nan() || f.is_zero() {
                f64::NAN
            } else if f.lo > 0.0 {
                s.x
            } else if f.hi < 0.0 {
                -s.x
            } else {
                // ∞ times a value near 0: +∞, −∞ or NaN, and max0(−∞) is 0.
                return Val::unknown();
            };
            return special_result(x, &[s]);
        }
        let c = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi];
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        self.round(x, lo, hi, true, a.is_point() && b.is_point())
    }

    pub fn add(&self, a: Val, b: Val) -> Val {
        if a.unknown || b.unknown {
            return Val::unknown();
        }
        if a.special() || b.special() {
            return special_result(a.x + b.x, &[a, b]);
        }
        if a.is_zero() {
            return b;
        }
        if b.is_zero() {
            return a;
        }
        self.round(
            a.x + b.x,
            a.lo + b.lo,
            a.hi + b.hi,
            false,
            a.is_point() && b.is_point(),
        )
    }

    pub fn neg(&self, a: Val) -> Val {
        Val {
            x: -a.x,
            lo: -a.hi,
            hi: -a.lo,
            ..a
        }
    }

    /// `a + a`: exact.
    pub fn double(&self, a: Val) -> Val {
        if a.special() {
            return Val { x: a.x * 2.0, ..a };
        }
        if a.unknown || a.hi * 2.0 > self.max || a.lo * 2.0 < -self.max {
            return Val::unknown();
        }
        Val {
            x: a.x * 2.0,
            lo: a.lo * 2.0,
            hi: a.hi * 2.0,
            ..a
        }
    }

    /// `a·a`.
    pub fn square(&self, a: Val) -> Val {
        if a.unknown || a.special() {
            return self.mul(a, a);
        }
        let (l, h) = (a.lo.abs(), a.hi.abs());
        let lo = if a.lo <= 0.0 && a.hi >= 0.0 {
            0.0
        } else {
            l.min(h) * l.min(h)
        };
        self.round(a.x * a.x, lo, l.max(h) * l.max(h), true, a.is_point())
    }

    /// `a·b + c`, fused or not.
    pub fn mul_add(&self, a: Val, b: Val, c: Val) -> Val {
        self.add(self.mul(a, b), c)
    }

    pub fn div(&self, a: Val, b: Val) -> Val {
        if a.unknown || b.unknown {
            return Val::unknown();
        }
        let x = a.x / b.x;
        if a.special() || b.special() {
            if a.special() && b.special() {
                return special_result(x, &[a, b]);
            }
            if b.special() {
                // finite / ±∞ = ±0, NaN stays.
                return if b.x.is_nan() { b } else { Val::point(0.0) };
            }
            let x = if a.x.is_nan() {
                f64::NAN
            } else if b.lo > 0.0 {
                a.x
            } else if b.hi < 0.0 {
                -a.x
            } else {
                return Val::unknown();
            };
            return special_result(x, &[a]);
        }
        if b.lo <= 0.0 && b.hi >= 0.0 {
            return Val::unknown();
        }
        let c = [a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi];
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        self.round(x, lo, hi, true, a.is_point() && b.is_point())
    }

    pub fn sqrt(&self, a: Val) -> Val {
        if a.unknown {
            return Val::unknown();
        }
        if a.special() {
            return special_result(a.x.sqrt(), &[a]);
        }
        if a.hi < 0.0 {
            return Val::point(f64::NAN);
        }
        if a.lo < 0.0 {
            return Val::unknown();
        }
        let x = a.x.max(0.0).sqrt();
        let (lo, hi) = (a.lo.sqrt(), a.hi.sqrt());
        // sqrt of an exact square: exact.
        if a.is_point() && self.representable(x) && x * x == a.x {
            return Val::point(x);
        }
        self.round(x, lo, hi, false, false)
    }

    /// `x` if `x > 0`, else `+0`; NaN stays NaN.
    pub fn max0(&self, a: Val) -> Val {
        if a.unknown {
            return a;
        }
        if a.special() {
            return if a.x == f64::NEG_INFINITY {
                Val::point(0.0)
            } else {
                a
            };
        }
        Val {
            x: a.x.max(0.0),
            lo: a.lo.max(0.0),
            hi: a.hi.max(0.0),
            ..a
        }
    }

    /// `a` if `a > floor`, else `floor`; a NaN `a` stays NaN (x86's
    /// `maxps(floor, a)`, `Lane::at_least`).
    pub fn at_least(&self, a: Val, floor: Val) -> Val {
        if a.unknown || floor.unknown {
            return Val::unknown();
        }
        if a.special() || floor.special() {
            // maxps returns its second operand `a` if either is NaN.
            let x = if a.x.is_nan() || floor.x.is_nan() || a.x > floor.x {
                a.x
            } else {
                floor.x
            };
            return special_result(x, &[a, floor]);
        }
        Val {
            x: a.x.max(floor.x),
            lo: a.lo.max(floor.lo),
            hi: a.hi.max(floor.hi),
            unknown: false,
            lenient: a.lenient || floor.lenient,
        }
    }

    /// The computed `a ≤ 0` (false for NaN).
    pub fn le_zero(&self, ch: &mut Chooser, a: Val) -> bool {
        if a.unknown {
            return ch.decide(false, true);
        }
        if a.special() {
            return a.x == f64::NEG_INFINITY;
        }
        let certain_true = a.hi <= 0.0;
        let certain_false = a.lo > 0.0;
        ch.decide(a.x <= 0.0, !certain_true && !certain_false)
    }

    /// The dot product of two vectors of this format (exact `f64` copies).
    pub fn dot(&self, a: [f64; 3], b: [f64; 3]) -> Val {
        let p = [a[0] * b[0], a[1] * b[1], a[2] * b[2]];
        let s01 = p[0] + p[1];
        let x = s01 + p[2];
        if a.iter().chain(&b).any(|c| c.is_nan()) {
            return Val::point(f64::NAN);
        }
        if p.iter().any(|t| !t.is_finite()) || !x.is_finite() {
            return Val::lenient(x);
        }
        let sum_abs = p[0].abs() + p[1].abs() + p[2].abs();
        if sum_abs > self.max / 4.0 {
            return Val::unknown();
        }
        if sum_abs == 0.0 {
            return Val::point(0.0);
        }
        // Every product and partial sum representable: both the fused and
        // the unfused evaluation are exact.
        if self.single
            && p.iter().all(|&t| self.representable(t))
            && self.representable(s01)
            && self.representable(x)
        {
            return Val::point(x);
        }
        let e = self.dot * sum_abs + 3.0 * self.eta;
        Val {
            lo: x - e,
            hi: x + e,
            ..Val::point(x)
        }
    }

    /// The dot product of two vectors of intervals, as the kernel forms it
    /// (`x·x' + y·y' + z·z'`, the steps fused or not).
    pub fn dot_vals(&self, a: [Val; 3], b: [Val; 3]) -> Val {
        self.mul_add(a[2], b[2], self.mul_add(a[1], b[1], self.mul(a[0], b[0])))
    }

    /// `|a|²` of a vector of intervals.
    pub fn len2_vals(&self, a: [Val; 3]) -> Val {
        self.add(
            self.add(self.square(a[0]), self.square(a[1])),
            self.square(a[2]),
        )
    }

    /// A constant of the code rounded once to this format.
    pub fn constant(&self, x: f64) -> Val {
        // A constant in the subnormal range is rounded to its absolute grid
        // (found by fuzzing: `k_s·norm` of a subnormal `k_s`).
        let min_normal = if self.single {
            f64::from(f32::MIN_POSITIVE)
        } else {
            f64::MIN_POSITIVE
        };
        self.round(x, x, x, x.abs() < min_normal, false)
    }

    /// The pow step: `max0(c)^α` in `model`.
    ///
    /// `x^0 = 1` for finite `x`; a NaN base gives NaN also for `α = 0`, as
    /// the models document (a NaN input that the formula uses shows), and
    /// `+∞` gives `+∞` (`∞^0`: lenient, any non-finite value).
    pub fn pow(&self, ch: &mut Chooser, model: PowModel, base: Val, alpha: f64) -> Val {
        if base.unknown {
            return Val::unknown();
        }
        if base.special() {
            // Bases are ≥ 0 after max0: NaN or +∞.
            if alpha == 0.0 && !base.x.is_nan() {
                return Val::lenient(f64::NAN);
            }
            return base;
        }
        if alpha == 0.0 {
            return Val::point(1.0);
        }
        let lo = base.lo.max(0.0);
        let hi = base.hi.max(0.0);
        let px = base.x.max(0.0).powf(alpha);
        let p_lo = lo.powf(alpha) * (1.0 - 4.0 * U64);
        let p_hi = hi.powf(alpha) * (1.0 + 4.0 * U64);
        let (out_lo, out_hi) = model.widen(p_lo, p_hi);
        let (t, finite_to) = model.overflow();
        let margin = 1e-4;
        let can_finite = out_lo < finite_to * (1.0 + margin);
        let can_inf = out_hi >= t * (1.0 - margin);
        let primary_inf = px >= t;
        let inf = if can_finite && can_inf {
            ch.decide(primary_inf, true)
        } else {
            can_inf
        };
        if inf {
            return Val::point(f64::INFINITY);
        }
        let hi = out_hi.min(finite_to);
        Val {
            x: px.clamp(out_lo, hi),
            lo: out_lo,
            hi,
            ..base
        }
    }
}

/// The specular lobe of an intensity model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    None,
    Phong,
    Blinn,
}

/// An intensity model's parameters (exact copies of the batch's).
#[derive(Clone, Copy, Debug)]
pub struct Material {
    pub lobe: Lobe,
    pub k_a: f64,
    pub k_d: f64,
    pub k_s: f64,
    pub alpha: f64,
}

/// One light of a sample.
#[derive(Clone, Copy, Debug)]
pub struct RefLight {
    pub dir: [f64; 3],
    pub diffuse: f64,
    pub specular: f64,
}

/// Which output of an intensity batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    Total,
    Diffuse,
    Specular,
}

impl Fmt {
    /// `R·V` for the reflection `R = 2(N·L)N − L` of REFERENCE.md: by
    /// linearity `R·V = 2(N·L)(N·V) − L·V` for any vectors, which is how the
    /// interval is formed (`2(N·L)` and the negation are exact).
    pub fn r_dot_v(&self, a: Val, b: Val, c: Val) -> Val {
        self.mul_add(self.double(a), b, self.neg(c))
    }

    /// The rounded sum `L + V` and its computed `|L+V|² > 0`; `None` where
    /// the kernels see `|L+V|² ≤ 0` (no bisector: the lobe is 0).
    fn half_sum(&self, ch: &mut Chooser, l: [f64; 3], v: [f64; 3]) -> Option<([Val; 3], Val)> {
        let h = [0, 1, 2].map(|i| self.add(Val::input(l[i]), Val::input(v[i])));
        let mut h2 = self.len2_vals(h);
        if self.le_zero(ch, h2) {
            return None;
        }
        if !h2.unknown && !h2.special() && h2.lo < self.min_sub {
            // A positive computed |h|² is at least the smallest subnormal.
            let min = self.min_sub;
            if h2.hi < min {
                return None;
            }
            h2.lo = min;
            h2.x = h2.x.clamp(h2.lo, h2.hi);
        }
        Some((h, h2))
    }

    /// `N·H` with `H = normalize(L + V)` (REFERENCE.md), as
    /// `N·(L+V) / sqrt(|L+V|²)` from the rounded sum `L + V`; `0` where
    /// `|L+V|² ≤ 0` (no bisector).
    pub fn n_dot_h(&self, ch: &mut Chooser, n: [f64; 3], l: [f64; 3], v: [f64; 3]) -> Val {
        let Some((h, h2)) = self.half_sum(ch, l, v) else {
            return Val::point(0.0);
        };
        let n_dot_sum = self.dot_vals(n.map(Val::input), h);
        self.div(n_dot_sum, self.sqrt(h2))
    }

    /// Blinn-Phong's lobe base `(N·H)⁺² = N·(L+V)·max(N·(L+V), 0)/|L+V|²` (the
    /// intensity model raises it to `α/2`), from the rounded sum `L + V`;
    /// `0` where `|L+V|² ≤ 0`.
    ///
    /// `fast` (the fast tier): `|L+V|²` is `MIN_POSITIVE + |L+V|²` (the
    /// seed of its first multiply-add, `SoaVec3::cosines_in_tier`), never
    /// below the normal range, with no test, and the quotient is
    /// [`div_fast`](Self::div_fast).
    pub fn n_dot_h_squared(
        &self,
        ch: &mut Chooser,
        n: [f64; 3],
        l: [f64; 3],
        v: [f64; 3],
        fast: bool,
    ) -> Val {
        if fast {
            let h = [0, 1, 2].map(|i| self.add(Val::input(l[i]), Val::input(v[i])));
            let seed = self.constant(self.min_normal());
            let h2 = self.add(
                self.add(self.add(seed, self.square(h[0])), self.square(h[1])),
                self.square(h[2]),
            );
            let s = self.dot_vals(n.map(Val::input), h);
            return self.div_fast(self.mul(s, self.max0(s)), h2);
        }
        let Some((h, h2)) = self.half_sum(ch, l, v) else {
            return Val::point(0.0);
        };
        // `s·max(s, 0)`, as the kernel: a sum of `−∞` gives NaN.
        let s = self.dot_vals(n.map(Val::input), h);
        self.div(self.mul(s, self.max0(s)), h2)
    }

    /// The smallest positive normal value.
    fn min_normal(&self) -> f64 {
        if self.single {
            f64::from(f32::MIN_POSITIVE)
        } else {
            f64::MIN_POSITIVE
        }
    }

    /// `Lane::div_fast`: the division on most backends, AVX-512's
    /// reciprocal estimate and Newton step on `f32` (within
    /// `(u + 2^-28)·|q| + 2^-149/|b|` for a normal divisor and quotient,
    /// exact for an exact `f32` quotient where `|a| ≥ 2^-124`). Unspecified (any
    /// value) for a finite numerator over `±∞`, where the step's `0·∞`
    /// gives NaN and the division `0`, and beyond the documented range
    /// (a quotient above `2^127`, a divisor above `2^126`); an infinite
    /// numerator may give NaN for `+∞` (the step's `∞ − ∞`).
    pub fn div_fast(&self, a: Val, b: Val) -> Val {
        if a.unknown || b.unknown {
            return Val::unknown();
        }
        if b.special() && !b.x.is_nan() && !a.special() {
            return Val::unknown();
        }
        let q = self.div(a, b);
        if q.unknown {
            return q;
        }
        // Outside the documented range (a quotient beyond `2^127`, where
        // the estimated one may overflow, or a divisor beyond `2^126`,
        // whose estimate is subnormal): unspecified.
        let beyond = |x: f64, limit: i32| x.abs() > 2f64.powi(limit);
        if !q.special() && (beyond(q.lo, 127) || beyond(q.hi, 127)) {
            return Val::unknown();
        }
        if !b.special() && (beyond(b.lo, 126) || beyond(b.hi, 126)) {
            return Val::unknown();
        }
        if q.special() {
            return if q.x.is_infinite() {
                Val::lenient(q.x)
            } else {
                q
            };
        }
        if q.is_point() && a.x.abs() >= 2f64.powi(-124) {
            // An exactly representable quotient comes out exact: the
            // step's error before the last rounding is below `2^-28`.
            return q;
        }
        // The estimate's error squared, and the remainder's subnormal
        // rounding carried by `1/b`.
        let smallest_divisor = b.lo.abs().min(b.hi.abs());
        if smallest_divisor == 0.0 {
            return Val::unknown();
        }
        let extra = 2f64.powi(-28);
        let remainder = 2f64.powi(-149) / smallest_divisor;
        Val {
            lo: q.lo - extra * q.lo.abs() - remainder,
            hi: q.hi + extra * q.hi.abs() + remainder,
            ..q
        }
    }

    /// `k_s·i_s·max(cos, 0)^α`, 0 where `N·L ≤ 0`.
    fn lobe(
        &self,
        ch: &mut Chooser,
        pow: PowModel,
        a: Val,
        cos: Val,
        ks_is: Val,
        alpha: f64,
    ) -> Val {
        if self.le_zero(ch, a) {
            return Val::point(0.0);
        }
        let p = self.pow(ch, pow, self.max0(cos), alpha);
        self.mul(ks_is, p)
    }

    /// The `(diffuse, specular)` terms of one light.
    #[allow(clippy::too_many_arguments)]
    pub fn light_terms(
        &self,
        ch: &mut Chooser,
        pow: PowModel,
        m: &Material,
        n: [f64; 3],
        v: [f64; 3],
        light: &RefLight,
    ) -> (Val, Val) {
        let l = light.dir;
        let (a, b, c) = (self.dot(n, l), self.dot(n, v), self.dot(l, v));
        let kd_id = self.mul(Val::point(m.k_d), Val::point(light.diffuse));
        let diffuse = self.mul(kd_id, self.max0(a));
        let ks_is = self.mul(Val::point(m.k_s), Val::point(light.specular));
        let specular = match m.lobe {
            Lobe::None => Val::point(0.0),
            Lobe::Phong => {
                let rv = self.r_dot_v(a, b, c);
                self.lobe(ch, pow, a, rv, ks_is, m.alpha)
            }
            Lobe::Blinn => {
                // A fast `f32` batch with `α = 0` runs the accurate loop
                // (`x^0 = 1` in both tiers), with its quotient.
                let fast = pow.is_fast() && !(self.single && m.alpha == 0.0);
                let base = self.n_dot_h_squared(ch, n, l, v, fast);
                self.lobe(ch, pow, a, base, ks_is, m.alpha * 0.5)
            }
        };
        (diffuse, specular)
    }

    /// The possible values of one output of an intensity batch.
    #[allow(clippy::too_many_arguments)]
    pub fn shade(
        &self,
        pow: PowModel,
        m: &Material,
        ambient: f64,
        n: [f64; 3],
        v: [f64; 3],
        lights: &[RefLight],
        q: Quantity,
    ) -> Vec<Outcome> {
        explore(|ch| {
            let (mut d, mut s) = (Val::point(0.0), Val::point(0.0));
            for light in lights {
                let (dl, sl) = self.light_terms(ch, pow, m, n, v, light);
                d = self.add(d, dl);
                s = self.add(s, sl);
            }
            match q {
                Quantity::Diffuse => d,
                Quantity::Specular => s,
                Quantity::Total => {
                    let amb = self.mul(Val::point(m.k_a), Val::point(ambient));
                    let total = self.add(self.add(amb, d), s);
                    match (m.lobe, lights) {
                        // Lambert with one light uniform over the batch takes
                        // the other evaluation order; both are accepted for
                        // any single light.
                        (Lobe::None, [light]) => {
                            either_order(ch, total, self.diffuse_total_prescaled(m, amb, n, light))
                        }
                        _ => total,
                    }
                }
            }
        })
    }
}

impl Fmt {
    /// Lambert's total with the light scaled first, as the batches evaluate
    /// it for a light uniform over the batch (`kernel::diffuse_total_prescaled`):
    /// `max(I_a + N·(k_d·i_d·L), I_a)`, the dot product's chain seeded with
    /// `I_a`. Equal to `I_a + k_d·i_d·max(N·L, 0)` in exact arithmetic;
    /// rounded in its own order.
    fn diffuse_total_prescaled(
        &self,
        m: &Material,
        amb: Val,
        n: [f64; 3],
        light: &RefLight,
    ) -> Val {
        let kd_id = self.mul(Val::point(m.k_d), Val::point(light.diffuse));
        let scaled = light.dir.map(|c| self.mul(kd_id, Val::input(c)));
        let mut sum = amb;
        for i in 0..3 {
            sum = self.mul_add(Val::input(n[i]), scaled[i], sum);
        }
        self.at_least(sum, amb)
    }
}

/// A value either of two evaluation orders of the same formula can give.
/// Both finite: the hull of the two intervals (the exact value is the
/// first's). Otherwise (a special value from NaN or infinite inputs, or an
/// overflow, in either order) both outcomes are allowed, the first as the
/// primary one: e.g. for an infinite normal and `k_d = 0` one order clamps
/// `N·L = −∞` to 0 (`I_a`) where the other forms `−∞·0 = NaN`, and both
/// are IEEE arithmetic of the formula.
fn either_order(ch: &mut Chooser, a: Val, b: Val) -> Val {
    let same_special = a.special() && b.special() && (a.x.is_nan() && b.x.is_nan() || a.x == b.x);
    if same_special && !a.unknown && !b.unknown {
        return Val {
            lenient: a.lenient || b.lenient,
            ..a
        };
    }
    if a.unknown || a.special() || b.unknown || b.special() {
        return if ch.decide(true, true) { a } else { b };
    }
    Val {
        lo: a.lo.min(b.lo),
        hi: a.hi.max(b.hi),
        lenient: a.lenient || b.lenient,
        ..a
    }
}

/// A normalized BRDF's parameters.
#[derive(Clone, Copy, Debug)]
pub enum BrdfParams {
    Lambert {
        k_d: f64,
    },
    ModifiedPhong {
        k_d: f64,
        k_s: f64,
        n: f64,
    },
    BlinnPhong {
        k_d: f64,
        k_s: f64,
        n: f64,
        exact: bool,
    },
}

impl BrdfParams {
    /// The lobe's normalization, from REFERENCE.md's table, in f64.
    pub fn norm(&self) -> f64 {
        use core::f64::consts::PI;
        match *self {
            Self::Lambert { .. } => 0.0,
            Self::ModifiedPhong { n, .. } => (n + 2.0) / (2.0 * PI),
            Self::BlinnPhong { n, exact: true, .. } => {
                (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-n / 2.0).exp2() + n))
            }
            Self::BlinnPhong {
                n, exact: false, ..
            } => (n + 8.0) / (8.0 * PI),
        }
    }
}

impl Fmt {
    /// The possible values of a BRDF batch's sample: `f` (`included`:
    /// `f·max(N·L, 0)`, the product taken in IEEE arithmetic, so a gated
    /// `f = 0` times an infinite `N·L` is NaN), `f = 0` unless `N·L > 0`
    /// and `N·V > 0`.
    pub fn brdf(
        &self,
        pow: PowModel,
        p: &BrdfParams,
        n: [f64; 3],
        l: [f64; 3],
        v: [f64; 3],
        included: bool,
    ) -> Vec<Outcome> {
        explore(|ch| {
            let (a, b, c) = (self.dot(n, l), self.dot(n, v), self.dot(l, v));
            let value = self.brdf_value(ch, pow, p, (n, l, v), (a, b, c));
            if included {
                self.mul(value, self.max0(a))
            } else {
                value
            }
        })
    }

    fn brdf_value(
        &self,
        ch: &mut Chooser,
        pow: PowModel,
        p: &BrdfParams,
        (n, l, v): ([f64; 3], [f64; 3], [f64; 3]),
        (a, b, c): (Val, Val, Val),
    ) -> Val {
        if self.le_zero(ch, a) || self.le_zero(ch, b) {
            return Val::point(0.0);
        }
        let one_over_pi = self.constant(core::f64::consts::FRAC_1_PI);
        match *p {
            BrdfParams::Lambert { k_d } => {
                let kdpi = self.mul(Val::point(k_d), one_over_pi);
                if a.unknown || b.unknown {
                    Val::unknown()
                } else if a.special() || b.special() {
                    // f is a constant, but a NaN (or infinite) cosine shows.
                    special_result(f64::NAN, &[a, b])
                } else {
                    kdpi
                }
            }
            BrdfParams::ModifiedPhong { k_d, k_s, n: e }
            | BrdfParams::BlinnPhong { k_d, k_s, n: e, .. } => {
                let kdpi = self.mul(Val::point(k_d), one_over_pi);
                let sn = self.constant(k_s * p.norm());
                let cos = match p {
                    BrdfParams::ModifiedPhong { .. } => self.r_dot_v(a, b, c),
                    _ => self.n_dot_h(ch, n, l, v),
                };
                let lobe = self.pow(ch, pow, self.max0(cos), e);
                self.mul_add(sn, lobe, kdpi)
            }
        }
    }
}

/// How a computed value relates to its possible outcomes.
#[derive(Clone, Debug)]
pub enum Verdict {
    /// On the exact values' branch, finite: the error and the bound.
    Primary { x: f64, err: f64, bound: f64 },
    /// On a branch the rounding may take instead (a gate flipped).
    Alternative,
    /// The expected special value (NaN, ±∞), exactly.
    Special,
    /// Not bounded by the model (counted).
    Unknown,
    /// Outside every outcome.
    Fail(String),
}

/// Checks `got` against `outcomes`.
pub fn judge(outcomes: &[Outcome], got: f64) -> Verdict {
    let mut alternative = false;
    let mut unknown = false;
    for o in outcomes {
        let v = &o.val;
        if v.unknown {
            unknown = true;
            continue;
        }
        let ok = if v.special() && v.lenient {
            !got.is_finite()
        } else if v.x.is_nan() {
            got.is_nan()
        } else if v.special() {
            got == v.x
        } else {
            got >= v.lo && got <= v.hi
        };
        if ok {
            if !o.primary {
                alternative = true;
                continue;
            }
            return if v.special() {
                Verdict::Special
            } else {
                Verdict::Primary {
                    x: v.x,
                    err: (got - v.x).abs(),
                    bound: v.bound(),
                }
            };
        }
    }
    if alternative {
        Verdict::Alternative
    } else if unknown {
        Verdict::Unknown
    } else {
        let list: Vec<String> = outcomes
            .iter()
            .map(|o| {
                format!(
                    "{}x = {:e} in [{:e}, {:e}]",
                    if o.primary { "" } else { "(alt) " },
                    o.val.x,
                    o.val.lo,
                    o.val.hi
                )
            })
            .collect();
        Verdict::Fail(format!("got {got:e}, expected {}", list.join(" or ")))
    }
}
