//! `x^α` for the specular lobe: `x ∈ [0, 1]`, `α ≥ 0`, in two tiers.
//!
//! The lobe needs `max(cos, 0)^α`. Its domain is far smaller than a general
//! `powf`'s, so both tiers are one algorithm over [`Lane`] operations,
//! `x^α = 2^(α·log2 x)`, with polynomials fitted on the reduced ranges
//! (`tools/fit_pow.py` regenerates the coefficients):
//!
//! 1. `x = m·2^e` with `m ∈ [√½, √2)` (subnormal `x` pre-scaled by `2^s`);
//! 2. `log2 x = e + t·P(t)`, `t = m − 1`, `P ≈ log2(1+t)/t`;
//! 3. `y = α·log2 x`, `k = round(y)`, `f = y − k ∈ [−½, ½]` (exact);
//! 4. `2^y = (1 + f·Q(f))·2^k`, `Q ≈ (2^f − 1)/f`, so `2^0 = 1` exactly.
//!
//! | tier | `f32` lanes | `f64` lanes |
//! |---|---|---|
//! | [accurate](PowTier::Accurate) | steps 1–4 in `f64` (`P` degree 12, rel. 1.9e-11; `Q` degree 6, rel. 2.7e-10), one rounding to `f32`: **≤ 1 ULP** | the platform's/`libm`'s `pow` per lane: ≤ 1 ULP |
//! | [fast](PowTier::Fast) | steps 1–4 in `f32` (`P` degree 8, rel. 3.0e-8; `Q` degree 4, rel. 4.9e-7): **rel. ≤ 1e-5** where `x^α ≥ 2^−20`, abs. ≤ 1e-11 below; integral `α ≤ 128` by repeated squaring (rel. ≤ `(α−1)·2^−24`) | steps 1–4 in `f64` with the accurate polynomials: rel. ≤ 2e-8 |
//!
//! Why the accurate `f32` tier works in `f64`: an error `δ` in `y` is a
//! relative error `ln2·δ` in `2^y`, and `|y|` reaches 126 before the result
//! leaves the normal range, so `f32` needs `log2 x` to ~3e-10 relative —
//! beyond `f32`'s own precision. In `f64` the total error before the final
//! rounding is ≤ 126·1.9e-11·ln2 + 3e-10·½ ≈ 1.8e-9 relative (≤ 0.03 ULP of
//! `f32`), so the result is the correctly rounded one or its neighbour
//! (≤ 1 ULP; the correctly rounded `f32` of an `f64` `powf` is the oracle,
//! and double rounding can only matter within 2^-29 ULP of a midpoint).
//!
//! # What costs the time
//!
//! Counted in the AVX-512 code of a Phong batch (16 `f32` lanes per
//! register), per register of samples:
//!
//! - fast tier: ~39 vector instructions: 3 for the centred `frexp`, 8 FMAs
//!   and 3 multiplications for `P`, 4 + 1 for `Q`, `round`, `scalef`, 4
//!   compare-and-selects; against ~20 for the rest of Phong (three dot
//!   products, `R·V`, clamps, the no-highlight select) and 6 loads;
//! - accurate tier: the same steps on two `f64` registers (13 + 7
//!   polynomial terms each) plus 4 conversions: ~2.5x the fast tier's work.
//!
//! Each register's chain from its loads to its store is long (~100 cycles
//! of latency: the dot products ~16, `pow` the rest), so a single register
//! at a time would leave the two FMA ports mostly idle. With the choices
//! below the kernels run close to the ports' throughput instead: measured
//! (fourth session, 1 Ki samples, minimum of repeated calls) the fast tier
//! at α = 37.5 takes ~31 cycles per register for ~60 vector instructions,
//! the rest of Phong alone (α = 1) ~14 cycles for ~24, on a CPU that issues
//! two 512-bit FMAs per cycle. What is left to gain is fewer instructions.
//! The three choices:
//!
//! - the batch driver runs the kernels on [`Pair`](crate::Pair) lanes, two
//!   registers (four in the fast tier) whose instructions interleave op by
//!   op: 1.2x–1.3x on the AVX-512 machine this was tuned on;
//! - the polynomials are evaluated by Estrin's scheme, not Horner's: `P`'s
//!   chain is 4 multiply-adds instead of 8 (`Q`'s 3 instead of 4), for three
//!   more multiplications: about 10% faster in both tiers (min-of-200 timings,
//!   1 Ki samples: fast 0.90 → 0.83, accurate 1.96 → 1.72 ns per sample);
//! - integral exponents take `⌈log2 α⌉ + popcount(α) − 1` multiplications
//!   instead (α = 32: 5), about half the fast tier's time.
//!
//! What would go further: a table-driven `log2` (16 sub-intervals of the
//! mantissa looked up with one permute, then a degree-3 polynomial; the
//! table's `log2` values exact to ~2^-37 by Gal's method, so that `x` just
//! below 1 keeps its relative accuracy) would cut step 2 from ~17
//! instructions to ~11.
//! `BENCHMARKS.md` has the measured table.
//!
//! # Special cases (both tiers, every backend)
//!
//! - `x^0 = 1` for every `x` (also `0^0` and NaN⁰, as IEEE `pow`);
//! - `0^α = 0` and `(−0)^α = +0` for `α > 0`; `1^α = 1`;
//! - results below `2^−126` (`f32`) / `2^−1022` (`f64`), which would be
//!   subnormal, are `+0`, computed without a slow path; subnormal `x` is
//!   handled exactly (pre-scaled); the fast tier's repeated squaring
//!   flushes by the base (`x < (1 + 2^-12)·2^(−126/n)` gives `+0`), so it
//!   also returns `+0` for the few normal results below `(1 +
//!   2^-12)^n·2^−126 ≤ 1.04·2^−126` (absolute error < 5e-40);
//! - NaN gives NaN, a NaN exponent too; `+∞` gives `+∞`.
//!
//! Outside the domain (`x > 1` from non-unit inputs) the same formula runs,
//! with `y = α·log2 x > 0`: the accurate tier stays within 1 ULP up to the
//! largest finite result and gives `+∞` beyond; the fast tier's error grows
//! with `y` through the `f32` rounding of `y` (relative ≤ 2e-5 up to
//! `y = 127`, measured 1.1e-5 at `y ≈ 123`), and its polynomial path
//! returns `+∞` from `y ≥ 127` (repeated squaring: from the overflow of
//! the product). Negative `x` never reaches `pow` (the lobe clamps at 0).

use crate::lane::{Lane, WideFn};
use crate::real::Real;

/// The accuracy tier of `x^α` in batch evaluation. See the [module docs](self).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PowTier {
    /// ≤ 1 ULP for `f32` (correctly rounded or its neighbour); ≤ 1 ULP for `f64`.
    #[default]
    Accurate,
    /// Relative error ≤ 1e-5 where the result is ≥ 2^−20, absolute error
    /// ≤ 1e-11 below that (`f32`); relative ≤ 2e-8 (`f64`).
    Fast,
}

/// How a kernel computes `x^α`: a zero-sized strategy, statically
/// dispatched (closures would not inherit the backends' target features).
#[doc(hidden)]
pub trait PowFn<T: Real>: Copy {
    /// `x^exponent` lane by lane.
    fn pow<L: Lane<Scalar = T>>(self, x: L, exponent: T) -> L;
}

/// The platform's (or `libm`'s) `powf`, lane by lane: the scalar API's.
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct LibmPow;

/// The accurate tier.
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct AccuratePow;

/// The fast tier, prepared for one exponent: whether it takes the
/// repeated-squaring path, and that path's underflow threshold, are decided
/// once per batch rather than per chunk.
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct FastPow<T> {
    /// `n` for an integral exponent `n ∈ [1, 128]` in `f32`; 0 otherwise.
    integer: u32,
    /// Bases below this give 0: every subnormal result, and the normal
    /// ones below `(1 + 2^-12)^n·2^−126` (≤ 1.04·2^−126).
    threshold: T,
}

impl<T: Real> FastPow<T> {
    /// The fast tier for `exponent`.
    #[inline]
    #[must_use]
    pub fn new(exponent: T) -> Self {
        let e = exponent.to_f64();
        // Repeated squaring only in f32: in f64 its error would exceed the
        // tier's 2e-8 beyond a few squarings, and the polynomial is cheap.
        let is_f32 = T::EPSILON.to_f64() > 1e-10;
        if is_f32 && (1.0..=128.0).contains(&e) && e == <f64 as Lane>::round_int(e) {
            let n = e as u32;
            // Bases below the threshold give 0; above it, x^n computed is
            // normal, with no subnormal intermediate (for x ≤ 1 every square
            // and partial product is at least the result), so nothing needs
            // flushing after the product, and NaN and +∞ pass through the
            // products unchanged: two compare-and-selects fewer than a flush
            // of the result. The margin `2^-12` covers the product's rounding
            // (relative ≤ 127·2^-24) and the threshold's own rounding to
            // `T`; it flushes the normal results in `[2^-126, (1 +
            // 2^-12)^n·2^-126)` (≤ 1.04·2^-126, absolute error < 5e-40, far
            // inside the tier's 1e-11) besides every subnormal one.
            let threshold = T::from_f64(
                <f64 as Real>::exp2(-126.0 / f64::from(n)) * (1.0 + <f64 as Real>::exp2(-12.0)),
            );
            Self {
                integer: n,
                threshold,
            }
        } else {
            Self {
                integer: 0,
                threshold: T::ZERO,
            }
        }
    }
}

impl<T: Real> PowFn<T> for LibmPow {
    #[inline(always)]
    fn pow<L: Lane<Scalar = T>>(self, x: L, exponent: T) -> L {
        x.map_lanes(|s| Real::powf(s, exponent))
    }
}

impl<T: Real> PowFn<T> for AccuratePow {
    #[inline(always)]
    fn pow<L: Lane<Scalar = T>>(self, x: L, exponent: T) -> L {
        x.pow_accurate(exponent)
    }
}

impl<T: Real> PowFn<T> for FastPow<T> {
    #[inline(always)]
    fn pow<L: Lane<Scalar = T>>(self, x: L, exponent: T) -> L {
        if self.integer != 0 {
            pow_integer(x, self.integer, self.threshold)
        } else {
            x.pow_fast(exponent)
        }
    }
}

/// The constants of one instance of the algorithm.
struct Poly<S: 'static, const NL: usize, const NE: usize> {
    /// `P(t) ≈ log2(1+t)/t` on `[√½ − 1, √2 − 1]`, lowest degree first.
    log2: [S; NL],
    /// `Q(f) ≈ (2^f − 1)/f` on `[−½, ½]`, lowest degree first.
    exp2: [S; NE],
}

// Fitted coefficients: the leading ones approximate log2(e) and ln 2 by
// construction, and are kept to the digits the fit printed.
#[allow(clippy::approx_constant, clippy::excessive_precision)]
const FAST_F32: Poly<f32, 9, 5> = Poly {
    log2: [
        1.442_695,
        -0.721_347_5,
        0.480_910_75,
        -0.360_693_27,
        0.287_903_26,
        -0.239_169_88,
        0.216_078_23,
        -0.205_861_88,
        0.123_109_68,
    ],
    exp2: [
        0.693_147_2,
        0.240_223_49,
        0.055_503_81,
        0.009_666_369,
        0.001_338_130_3,
    ],
};

#[allow(clippy::approx_constant, clippy::excessive_precision)]
const ACCURATE_F64: Poly<f64, 13, 7> = Poly {
    log2: [
        1.442_695_040_870_879_4,
        -0.721_347_520_963_155_2,
        0.480_898_360_176_245_9,
        -0.360_673_655_315_939_6,
        0.288_537_394_378_739_5,
        -0.240_454_336_964_119_98,
        0.206_172_832_267_519_85,
        -0.180_271_025_771_149_4,
        0.158_783_568_325_107_18,
        -0.143_490_393_752_809_96,
        0.144_950_529_998_158_44,
        -0.141_447_882_105_873_9,
        0.075_537_903_980_134_11,
    ],
    exp2: [
        0.693_147_180_559_945_3,
        0.240_226_509_222_887_58,
        0.055_504_108_839_096_18,
        0.009_618_056_678_524_638,
        0.001_333_350_238_616_277,
        0.000_154_614_446_985_691_3,
        0.000_015_297_323_760_701_074,
    ],
};

/// `c[0] + c[1]·x + … + c[N−1]·x^(N−1)` by Estrin's scheme, with fusable
/// steps: neighbouring coefficients pair up as `c[i] + c[i+1]·x`, the pairs
/// combine with `x²`, those with `x⁴`, and so on. Its dependency chain is
/// `⌈log2 N⌉` multiply-adds (4 for `N = 9`) where Horner's is `N − 1` (8),
/// for one or two more multiplications: the kernels are bound by their
/// chains' latency (see "What costs the time" above). `N ≤ 16`.
#[inline(always)]
fn estrin<L: Lane, const N: usize>(x: L, c: &[L::Scalar; N]) -> L {
    const { assert!(N >= 2 && N <= 16) };
    // Every level as `Option`s indexed by constants, so that after inlining
    // the missing terms vanish at compile time and the values stay in
    // registers (an array of lanes would live on the stack). Macros, not
    // closures: closures would not inherit the backends' target features.
    macro_rules! pair {
        ($i:expr) => {
            if $i + 1 < N {
                Some(L::mul_add(L::splat(c[$i + 1]), x, L::splat(c[$i])))
            } else if $i < N {
                Some(L::splat(c[$i]))
            } else {
                None
            }
        };
    }
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let quads = [
        join(pair!(0), pair!(2), x2),
        join(pair!(4), pair!(6), x2),
        join(pair!(8), pair!(10), x2),
        join(pair!(12), pair!(14), x2),
    ];
    let octs = [join(quads[0], quads[1], x4), join(quads[2], quads[3], x4)];
    join(octs[0], octs[1], x8).unwrap_or(x)
}

/// `low + high·power`, or whichever of the two is present.
#[inline(always)]
fn join<L: Lane>(low: Option<L>, high: Option<L>, power: L) -> Option<L> {
    match (low, high) {
        (Some(low), Some(high)) => Some(L::mul_add(high, power, low)),
        (low, None) => low,
        (None, high) => high,
    }
}

/// Steps 1–4 of the module docs for `α > 0`; results below `2^y_min` are 0.
#[inline(always)]
fn pow_poly<L: Lane, const NL: usize, const NE: usize>(
    x: L,
    alpha: L::Scalar,
    poly: &Poly<L::Scalar, NL, NE>,
    y_min: L::Scalar,
) -> L {
    let zero = L::splat(<L::Scalar as Real>::ZERO);
    let one = L::splat(<L::Scalar as Real>::ONE);
    let infinity = L::splat(<L::Scalar as Real>::INFINITY);

    let (e, m) = x.frexp_centered();
    let t = m - one;
    let log2_x = L::mul_add(t, estrin(t, &poly.log2), e);

    let y = log2_x * L::splat(alpha);
    let k = y.round_int();
    let f = y - k;
    let p = L::mul_add(f, estrin(f, &poly.exp2), one);
    let result = p.scale_pow2(k);

    let max_y = L::splat(<L::Scalar as Real>::MAX_EXP_POW2);
    // Each mask is written so that the kept value is the "true" arm: a
    // compare plus a zero-masked move on AVX-512, no mask inversion. A NaN
    // `x` fails them all and is restored by the last select.
    let result = L::select(L::splat(y_min).le(y), result, zero);
    let result = L::select(y.lt(max_y), result, infinity);
    let result = L::select(zero.lt(x), result, zero);
    // NaN and +∞ pass through unchanged.
    L::select(x.lt(infinity), result, x)
}

/// `x^n` by repeated squaring, bases below `threshold` (whose result
/// would be subnormal or within `2^-12·n` of it) flushed to 0 first, so
/// that no intermediate and no result is subnormal.
#[inline(always)]
fn pow_integer<L: Lane>(x: L, n: u32, threshold: L::Scalar) -> L {
    let zero = L::splat(<L::Scalar as Real>::ZERO);
    // NaN fails the compare and stays NaN; +∞ stays +∞; other
    // out-of-domain values follow IEEE multiplication (negative → 0).
    let base = L::select(x.not_lt(L::splat(threshold)), x, zero);
    let mut result = L::splat(<L::Scalar as Real>::ONE);
    let mut square = base;
    let mut bits = n;
    loop {
        if bits & 1 == 1 {
            result = result * square;
        }
        bits >>= 1;
        if bits == 0 {
            break;
        }
        square = square * square;
    }
    result
}

/// Fast tier, `f32` lanes. See the [module docs](self).
#[inline(always)]
pub(crate) fn fast_f32<L: Lane<Scalar = f32>>(x: L, alpha: f32) -> L {
    if alpha.is_nan() {
        return L::splat(alpha);
    }
    if alpha == 0.0 {
        return L::splat(1.0);
    }
    pow_poly(x, alpha, &FAST_F32, -126.0)
}

/// Accurate tier, `f32` lanes: the algorithm in `f64`, rounded once.
#[inline(always)]
pub(crate) fn accurate_f32<L: Lane<Scalar = f32>>(x: L, alpha: f32) -> L {
    if alpha.is_nan() {
        return L::splat(alpha);
    }
    if alpha == 0.0 {
        return L::splat(1.0);
    }
    x.map_wide(&AccurateInF64 {
        alpha: f64::from(alpha),
    })
}

/// The accurate `f32` tier's work on the widened lanes.
struct AccurateInF64 {
    alpha: f64,
}

impl<W: Lane<Scalar = f64>> WideFn<W> for AccurateInF64 {
    #[inline(always)]
    fn call(&self, wide: W) -> W {
        let r = pow_poly(wide, self.alpha, &ACCURATE_F64, -127.0);
        // Flush in f64 on the result itself, so that the f32 conversion never
        // produces a subnormal (a slow path on x86) and the boundary is exact.
        W::select(
            r.lt(W::splat(f64::from(f32::MIN_POSITIVE))),
            W::splat(0.0),
            r,
        )
    }
}

/// Fast tier, `f64` lanes: the accurate polynomials in `f64`.
#[inline(always)]
pub(crate) fn fast_f64<L: Lane<Scalar = f64>>(x: L, alpha: f64) -> L {
    if alpha.is_nan() {
        return L::splat(alpha);
    }
    if alpha == 0.0 {
        return L::splat(1.0);
    }
    pow_poly(x, alpha, &ACCURATE_F64, -1022.0)
}

/// Accurate tier, `f64` lanes: `pow` lane by lane, results below
/// `2^−1022` flushed to 0 like every other path.
#[inline(always)]
pub(crate) fn accurate_f64<L: Lane<Scalar = f64>>(x: L, alpha: f64) -> L {
    if alpha == 0.0 {
        return L::splat(1.0);
    }
    x.map_lanes(|s| {
        let r = Real::powf(s, alpha);
        if r < f64::MIN_POSITIVE {
            0.0
        } else {
            r
        }
    })
}
