//! `x^α` for the specular lobe: `x ∈ [0, 1]`, `α ≥ 0`, in two tiers.
//!
//! The lobe needs `max(cos, 0)^α`. Its domain is far smaller than a general
//! `powf`'s, so both tiers compute `x^α = 2^(α·log2 x)` over [`Lane`]
//! operations, with polynomials fitted on reduced ranges
//! (`tools/fit_pow.py` regenerates the coefficients and tables). The
//! polynomial algorithm (the fast tier on `f64` lanes):
//!
//! 1. `x = m·2^e` with `m ∈ [√½, √2)` (subnormal `x` pre-scaled by `2^s`);
//! 2. `log2 x = e + t·P(t)`, `t = m − 1`, `P ≈ log2(1+t)/t`;
//! 3. `y = α·log2 x`, `k = round(y)`, `f = y − k ∈ [−½, ½]` (exact);
//! 4. `2^y = (1 + f·Q(f))·2^k`, `Q ≈ (2^f − 1)/f`, so `2^0 = 1` exactly.
//!
//! The `f32` tiers are table-driven instead (`pow_table` in the source; the
//! accurate tier runs the same steps in `f64`, `pow_table_wide`):
//!
//! 1. `x = m·2^e`, `m ∈ [1, 2)` (`getexp`/`getmant` on AVX-512, exact for
//!    subnormals); the top four bits of `m` pick one of 16 sub-intervals
//!    `j`, whose `T_j ≈ 1/c_j` and `L_j = −log2 T_j` are looked up (one
//!    permute each on AVX-512);
//! 2. `r = m·T_j − 1 ∈ [−1/32, 1/16]` (one fused rounding) and `log2 x =
//!    (e + L_j) + r·P(r)`, `P` of degree 3;
//! 3. `y = α·log2 x` is never rounded (with FMA; once otherwise, a relative
//!    `≈ ln2·|y|·2^-24` of the result): one multiply-add with `1.5·2^19`
//!    gives `n = round(16y)/16`, a second `f = y − n ∈ [−1/32, 1/32]`;
//! 4. `2^y = 2^(n − ⌊n⌋)·(1 + f·Q(f))·2^⌊n⌋`: the sixteenth looked up by the
//!    low bits of the first sum, `Q` of degree 1, `scalef` for the rest.
//!
//! `T_0 = 1` and `T_15 = ½` make `r` exact near `m = 1` and `m = 2`, so `x`
//! just below 1 (`e = −1`, `e + L_15 = 0`) keeps the relative accuracy of
//! `log2 x` that large `α` needs; the other `T_j` are the `f32`s near
//! `1/c_j` whose `−log2 T_j` is nearest an `f32` (Gal's accurate tables:
//! `L_j` within 1.2e-11). Without a fused multiply-add (SSE2, the portable
//! lanes) `m·T_j` would round before the subtraction, so those lanes form
//! `r = (m − c_j)·(1/c_j)` with a second set of tables (`c_j` chosen the
//! same way; the subtraction is exact).
//!
//! | tier | `f32` lanes | `f64` lanes |
//! |---|---|---|
//! | [accurate](PowTier::Accurate) | the tables in `f64` (`P` degree 5, rel. 4.4e-11; `Q` degree 2, rel. 2.3e-9 of `2^f`), one rounding to `f32`: **≤ 1 ULP** | the platform's/`libm`'s `pow` per lane: ≤ 1 ULP |
//! | [fast](PowTier::Fast) | the tables (`P` rel. 1.3e-7, `Q` rel. 3.9e-5 of `(2^f−1)/f`, 8.5e-7 of `2^f`; exhaustive max. rel. 2.4e-6 at α = 37.5, 3.9e-6 at α = 1000): **rel. ≤ 1e-5** where `x^α ≥ 2^−20`, abs. ≤ 1e-11 below; integral `α ≤ 128` by repeated squaring (rel. ≤ `(α−1)·2^−24`) | steps 1–4 in `f64` (`P` degree 12, `Q` degree 6, by Estrin's scheme): rel. ≤ 2e-8 |
//!
//! The fast tier's budget: a relative error `δ` of `log2 x` is an error
//! `δ·|y|` of `y`, and `|y| ≤ 20` where the result is `≥ 2^−20`, so the
//! result is off by `ln2·20·δ` from the logarithm (`δ` ≈ 1.3e-7 of `P` plus
//! a few roundings of `r·P(r)`: ≈ 6e-6 at most) and by 8.5e-7 from `Q`.
//!
//! Why the accurate `f32` tier works in `f64`: an error `δ` in `y` is a
//! relative error `ln2·δ` in `2^y`, and `|y|` reaches 126 before the result
//! leaves the normal range, so `f32` needs `log2 x` to ~3e-10 relative —
//! beyond `f32`'s own precision. In `f64`, with the fast tier's sub-intervals
//! (every `r` exact) and `P` of degree 5, the total error before the final
//! rounding is ≤ 127·ln2·2·4.4e-11 + 2.3e-9 + a few `f64` roundings ≈
//! 1.1e-8 relative (≤ 0.19 of the `2^-24` that any rounding of a value within
//! `2^-24` relative of the exact one stays within), so the result is the
//! correctly rounded one or its neighbour (≤ 1 ULP; the correctly rounded
//! `f32` of an `f64` `powf` is the oracle, and double rounding can only
//! matter within 2^-29 ULP of a midpoint).
//!
//! # What costs the time
//!
//! Counted in the AVX-512 code of a Phong batch (16 `f32` lanes per
//! register), per register of samples:
//!
//! - fast tier: 20 vector instructions: `getexp`, `getmant`, a shift and
//!   two permutes (the logarithm's tables), 5 multiply-adds and an addition
//!   for `log2 x`; 3 for `n` and `f`, a permute, 3 for the sixteenth times
//!   `1 + f·Q(f)`, `scalef` and the flush's compare (masked by the
//!   lobe's gate `N·L > 0`; the select folds into `scalef`'s
//!   zero-masking); against 15 for the rest of Phong (three dot products
//!   9, `R·V` 2, its clamp, the compare `N·L > 0`, the diffuse term as a
//!   merge-masked multiply-add and the sum as another: see
//!   `kernel::glossy_total`), besides 6 loads and a store: 35 in all (the
//!   eighth session's count; 37 before the gate moved into `pow`'s
//!   compare), 34 since one uniform light's `2(N·L)` is `N·(2L)` (ninth
//!   session; `ShadingModel::DOUBLED_N_DOT_L`), 33 since one light's
//!   specular power is multiplied into the sixteenths' table
//!   ([`ScaledTablePow`], thirteenth session: the product of `2^(k/16)`
//!   and `1 + f·Q(f)` merges with the lobe's multiply-add, leaving 2 for
//!   `1 + f·Q(f)` and the permute). The polynomial algorithm took ~39;
//! - repeated squaring (α = 32): the compare against the flush threshold
//!   (masked by the gate) and 5 multiplications, the first of them
//!   zero-masked by that compare on AVX-512 (`Lane::square_where`), the
//!   result starting at the lowest set bit's power rather than at 1; ~19
//!   with the rest of Phong (ninth session; before it the flush's
//!   zero-masked move, a multiply by 1 and `N·L`'s doubling made ~22).
//!   The batch runs it two registers per step (four masks: four registers
//!   had eight masks for LLVM's seven mask registers, spilled and moved
//!   around the exponent's branches), the squarings as straight-line code
//!   (eleventh session: α = 32 0.255 → 0.246 ns/sample at 1 Ki);
//! - accurate tier: per `f64` register (two per register of samples) ~26:
//!   `getexp`, `getmant`, a shift and two two-register permutes (`vpermt2pd`,
//!   each with a copy of the table register it overwrites), 7 multiply-adds
//!   and an addition for `log2 x`, 3 for `n` and `f`, a permute, 4 for the
//!   sixteenth times `1 + f·Q(f)`, `scalef`, two compares (one select folds
//!   into `scalef`, the other is a masked move); plus 4 conversions: ~2.6x
//!   the fast tier's work (the polynomial algorithm it replaced, `P` of
//!   degree 12 and `Q` of degree 6 by Estrin's scheme, ~3.5x).
//!
//! Each register's chain from its loads to its store is long (the dot
//! products ~16 cycles of latency, `pow` several times that), so a single register
//! at a time would leave the two FMA ports mostly idle. With the choices
//! below the kernels run close to the ports' throughput instead: measured
//! (fifth session, 1 Ki samples, minimum of repeated calls) the fast tier
//! at α = 37.5 takes ~20 cycles per register for ~40 vector instructions
//! (the polynomial algorithm: ~31 for ~60), the rest of Phong alone (α = 1)
//! ~13 for ~21, on a CPU that issues two 512-bit FMAs per cycle. What is
//! left to gain is fewer instructions.
//! The three choices:
//!
//! - the batch driver runs the kernels on [`Pair`](crate::Pair) lanes,
//!   several registers of samples per step whose instructions interleave
//!   op by op: four (the accurate `f32` tier widens each to two `f64`
//!   registers inside one `map_wide`, eight in all; the accurate `f64`
//!   tier, a `pow` call per lane, and the fast tier's repeated squaring,
//!   short chains, two): 1.2x–1.3x on the
//!   AVX-512 machine this was tuned on. For the accurate tier (sixth
//!   session, minimum of repeated calls, ns/sample) four registers
//!   0.82–0.90, two 0.96–0.98, one 1.11–1.23;
//! - the fast `f64` tier's long polynomials are evaluated by Estrin's
//!   scheme, not Horner's: `P`'s chain is 4 multiply-adds instead of 8
//!   (`Q`'s 3 instead of 4), for three more multiplications (about 10%
//!   faster when the accurate `f32` tier used them, 1.96 → 1.72 ns per
//!   sample). The tables' short polynomials use Horner's (fewest
//!   instructions);
//! - integral exponents take `⌊log2 α⌋ + popcount(α) − 1` multiplications
//!   instead (α = 32: 5; α = 3: 2): 0.30 against 0.42 ns/sample for α = 37.5 (fifth
//!   session, minimum of repeated calls).
//!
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
//!   2^-12)^n·2^−126 ≤ 1.04·2^−126` (absolute error < 5e-40); the fast
//!   tier's tables flush where `n < −125`, which includes the normal
//!   results below `2^(−125−1/32) ≈ 1.96·2^−126` (absolute error < 2.3e-38:
//!   so that no intermediate is subnormal, see `pow_table`);
//! - NaN gives NaN, a NaN exponent too; `+∞` gives `+∞`;
//! - `α = +∞` is outside the domain: `x^∞ = 0` for `x < 1`; `1^∞` is NaN in
//!   the fast tier's tables (`0·∞`); the models reject an infinite `α`.
//!
//! Outside the domain (`x > 1` from non-unit inputs) the same formula runs,
//! with `y = α·log2 x > 0`: the accurate tier stays within 1 ULP up to the
//! largest finite result and gives `+∞` beyond; the fast tier's error grows
//! with `y` through the relative error of `log2 x` (relative ≤ 2e-5 up to
//! `y = 127`, measured 7.0e-6 at `y ≈ 112`), and it returns `+∞` past the
//! largest finite result (the table path from the overflow of `scalef` or
//! of its last product; the squaring from the product's). In a batch of
//! one light the tables take the lobe's `k_s·i_s` into their last factor
//! ([`ScaledTablePow`]), so there `k_s·i_s·x^α` is finite wherever it fits
//! in `f32`, for `x^α` up to `2^129` (`+∞` beyond), where `x^α` alone
//! would have overflowed from `2^128`. Negative `x` gives 0: the lobe clamps at 0
//! before `pow`, except in the gated form ([`PowFn::pow_gated`]) of the
//! repeated squaring, whose threshold rejects every base below it.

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

    /// `max(x, 0)^exponent` where `gate` is set and `+0` where it is not,
    /// for `exponent > 0` (a NaN `x` gives NaN where `gate` is set). The
    /// default clamps, calls [`pow`](Self::pow) and selects; the fast tier
    /// folds the gate into a compare it makes anyway (one operation fewer
    /// per register on AVX-512, where a compare can be masked by another),
    /// and its repeated squaring needs no clamp (its underflow threshold
    /// rejects every base below it, negative ones too).
    #[inline(always)]
    fn pow_gated<L: Lane<Scalar = T>>(self, x: L, exponent: T, gate: L::Mask) -> L {
        L::select(gate, self.pow(x.max0(), exponent), L::splat(T::ZERO))
    }

    /// [`pow_gated`](Self::pow_gated) for a base that is never below 0
    /// (`≥ 0`, `−0` or NaN: Blinn-Phong's `(N·H)⁺²`), which needs no clamp:
    /// the tables give `+0` for `±0` and NaN for NaN as they are. The
    /// default is `pow_gated`.
    #[inline(always)]
    fn pow_gated_nonnegative<L: Lane<Scalar = T>>(self, x: L, exponent: T, gate: L::Mask) -> L {
        self.pow_gated(x, exponent, gate)
    }

    /// A glossy lobe's term and the sum it goes into, `specular·g +
    /// addend`, for `exponent > 0`: `g` is
    /// [`pow_gated_nonnegative`](Self::pow_gated_nonnegative)'s power where
    /// `nonnegative`, else [`pow_gated`](Self::pow_gated)'s. The default
    /// is that product and sum as one multiply-add; [`ScaledTablePow`]
    /// multiplies `specular` into its table instead.
    #[inline(always)]
    fn gated_lobe_plus<L: Lane<Scalar = T>>(
        self,
        x: L,
        exponent: T,
        gate: L::Mask,
        nonnegative: bool,
        specular: L,
        addend: L,
    ) -> L {
        let power = if nonnegative {
            self.pow_gated_nonnegative(x, exponent, gate)
        } else {
            self.pow_gated(x, exponent, gate)
        };
        L::mul_add(specular, power, addend)
    }

    /// `true` for the fast tier's strategies: the kernels may then take
    /// their fast-tier steps besides `pow` (Blinn-Phong's quotient,
    /// [`Lane::div_fast`]).
    #[inline(always)]
    fn fast_tier(self) -> bool {
        false
    }

    /// `exponent == 0`, known without a compare where the strategy was
    /// chosen for a positive exponent (so that no branch splits the loop
    /// body: LLVM does not unswitch it, and a branch between a compare
    /// and its use costs the masked-compare fold above).
    #[inline(always)]
    fn exponent_is_zero(self, exponent: T) -> bool {
        exponent == T::ZERO
    }
}

/// The platform's (or `libm`'s) `powf`, lane by lane: the scalar API's.
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct LibmPow;

/// The accurate tier.
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct AccuratePow;

/// The repeated-squaring path's underflow thresholds, `f32` of
/// `2^(−126/n)·(1 + 2^−12)` for `n = 1..=128` (index `n − 1`; see
/// [`FastPow::new`]). A table rather than an `exp2` call per batch, which
/// took ~14 ns of every fast `f32` batch with an integral exponent (a
/// 64-sample batch at α = 32: 49.5 → 35.6 ns; about 0.01 ns/sample at
/// 1 Ki samples). The unit test recomputes each entry with std's `exp2`.
#[rustfmt::skip]
const SQUARING_THRESHOLDS: [f32; 128] = [
    1.1757813e-38, 1.0844669e-19, 2.274292e-13, 3.2935266e-10, 2.5950763e-8, 4.769536e-7,
    3.8156286e-6, 1.8150291e-5, 6.105006e-5, 1.6111207e-4, 3.564054e-4, 6.907026e-4,
    1.2090121e-3, 1.9536018e-3, 2.9611066e-3, 4.2608357e-3, 5.874116e-3, 7.814407e-3,
    1.0087925e-2, 1.2694542e-2, 1.5628815e-2, 1.8881006e-2, 2.2438053e-2, 2.6284428e-2,
    3.0402888e-2, 3.4775097e-2, 3.9382145e-2, 4.4204965e-2, 4.9224645e-2, 5.4422695e-2,
    5.9781216e-2, 6.5283045e-2, 7.091184e-2, 7.665214e-2, 8.248938e-2, 8.840993e-2,
    9.4401054e-2, 1.0045092e-1, 1.06548555e-1, 1.1268381e-1, 1.1884733e-1, 1.2503052e-1,
    1.3122547e-1, 1.3742495e-1, 1.4362235e-1, 1.4981166e-1, 1.5598737e-1, 1.6214453e-1,
    1.682786e-1, 1.7438552e-1, 1.8046162e-1, 1.8650359e-1, 1.9250844e-1, 1.9847357e-1,
    2.0439659e-1, 2.1027543e-1, 2.1610822e-1, 2.2189336e-1, 2.2762942e-1, 2.333152e-1,
    2.3894963e-1, 2.4453183e-1, 2.5006104e-1, 2.5553665e-1, 2.609582e-1, 2.6632527e-1,
    2.7163762e-1, 2.7689502e-1, 2.820974e-1, 2.872447e-1, 2.92337e-1, 2.9737437e-1, 3.02357e-1,
    3.0728504e-1, 3.1215882e-1, 3.1697863e-1, 3.2174477e-1, 3.2645762e-1, 3.3111757e-1,
    3.3572507e-1, 3.4028056e-1, 3.447845e-1, 3.4923738e-1, 3.5363972e-1, 3.57992e-1,
    3.6229476e-1, 3.6654857e-1, 3.7075394e-1, 3.7491146e-1, 3.7902164e-1, 3.830851e-1,
    3.8710234e-1, 3.9107397e-1, 3.9500058e-1, 3.988827e-1, 4.0272087e-1, 4.0651575e-1,
    4.1026783e-1, 4.1397768e-1, 4.176459e-1, 4.2127302e-1, 4.2485958e-1, 4.2840618e-1,
    4.3191332e-1, 4.3538156e-1, 4.388114e-1, 4.4220343e-1, 4.455581e-1, 4.48876e-1,
    4.5215762e-1, 4.5540342e-1, 4.5861396e-1, 4.617897e-1, 4.6493116e-1, 4.680388e-1,
    4.711131e-1, 4.741545e-1, 4.771635e-1, 4.8014054e-1, 4.8308608e-1, 4.8600057e-1,
    4.8888442e-1, 4.9173805e-1, 4.9456194e-1, 4.9735647e-1, 5.001221e-1, 5.028591e-1,
    5.05568e-1,
];

/// The fast tier, prepared for one exponent: which path it takes, and the
/// repeated-squaring path's underflow threshold, are decided once per batch
/// rather than per chunk.
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct FastPow<T> {
    path: FastPath<T>,
}

/// The fast tier's path for one exponent.
#[derive(Clone, Copy, Debug)]
enum FastPath<T> {
    /// An integral exponent `n ∈ [1, 128]` in `f32`: repeated squaring.
    /// Bases below `threshold` give 0: every subnormal result, and the
    /// normal ones below `(1 + 2^-12)^n·2^−126` (≤ 1.04·2^−126).
    Squaring { n: u32, threshold: T },
    /// `α > 0` in `f32`: the tables.
    Table,
    /// Any other exponent (`0`, NaN, or `f64` lanes): [`Lane::pow_fast`].
    Lanes,
}

impl<T: Real> FastPow<T> {
    /// The fast tier for `exponent`.
    #[inline]
    #[must_use]
    pub fn new(exponent: T) -> Self {
        let e = exponent.to_f64();
        // Repeated squaring and the tables only in f32: in f64 the squaring's
        // error would exceed the tier's 2e-8 beyond a few squarings, and the
        // f64 polynomial is cheap.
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
            let threshold = T::from_f64(f64::from(SQUARING_THRESHOLDS[n as usize - 1]));
            Self {
                path: FastPath::Squaring { n, threshold },
            }
        } else {
            Self {
                path: if is_f32 && e > 0.0 {
                    FastPath::Table
                } else {
                    FastPath::Lanes
                },
            }
        }
    }
}

impl<T: Real> PowFn<T> for LibmPow {
    #[inline(always)]
    fn pow<L: Lane<Scalar = T>>(self, x: L, exponent: T) -> L {
        // `+ 0` turns a −0 base into +0, so that `(−0)^α = +0` as in the
        // batch tiers (`powf(−0, odd n)` is −0).
        x.map_lanes(|s| Real::powf(s + T::ZERO, exponent))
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
    fn fast_tier(self) -> bool {
        true
    }
    // The per-path strategies are the implementation; this matches on the
    // path in every call (the lanes' own `pow_fast` for the rest).
    #[inline(always)]
    fn pow<L: Lane<Scalar = T>>(self, x: L, exponent: T) -> L {
        match self.split() {
            FastSplit::Squaring(pow) => pow.pow(x, exponent),
            FastSplit::Table(pow) => pow.pow(x, exponent),
            FastSplit::Other(_) => x.pow_fast(exponent),
        }
    }

    #[inline(always)]
    fn pow_gated<L: Lane<Scalar = T>>(self, x: L, exponent: T, gate: L::Mask) -> L {
        match self.split() {
            FastSplit::Squaring(pow) => pow.pow_gated(x, exponent, gate),
            FastSplit::Table(pow) => pow.pow_gated(x, exponent, gate),
            FastSplit::Other(_) => L::select(gate, x.max0().pow_fast(exponent), L::splat(T::ZERO)),
        }
    }

    #[inline(always)]
    fn pow_gated_nonnegative<L: Lane<Scalar = T>>(self, x: L, exponent: T, gate: L::Mask) -> L {
        match self.split() {
            FastSplit::Table(pow) => pow.pow_gated_nonnegative(x, exponent, gate),
            _ => self.pow_gated(x, exponent, gate),
        }
    }
}

/// The fast tier's repeated-squaring path alone ([`FastPow`] for an
/// integral exponent in `[1, 128]`, `f32`).
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct SquaringPow<T> {
    n: u32,
    threshold: T,
}

/// The fast tier's table path alone ([`FastPow`] for any other `α > 0`, `f32`).
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct TablePow;

/// [`FastPow`]'s path as a strategy of its own: a driver that matches once
/// per batch compiles one loop per path, with no branch in the loop (and,
/// since LLVM selects instructions block by block, the lobe's gate then
/// folds into the path's own compare: a masked `vcmpps`, not a `kandw`).
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub enum FastSplit<T> {
    /// Repeated squaring.
    Squaring(SquaringPow<T>),
    /// The tables.
    Table(TablePow),
    /// Any other exponent (`0`, NaN, `f64` lanes): [`FastPow`] itself.
    Other(FastPow<T>),
}

impl<T: Real> FastPow<T> {
    /// The path as a strategy of its own.
    #[inline]
    #[must_use]
    pub fn split(self) -> FastSplit<T> {
        match self.path {
            FastPath::Squaring { n, threshold } => {
                FastSplit::Squaring(SquaringPow { n, threshold })
            }
            FastPath::Table => FastSplit::Table(TablePow),
            FastPath::Lanes => FastSplit::Other(self),
        }
    }
}

impl<T: Real> PowFn<T> for SquaringPow<T> {
    #[inline(always)]
    fn fast_tier(self) -> bool {
        true
    }
    #[inline(always)]
    fn exponent_is_zero(self, _exponent: T) -> bool {
        false
    }
    #[inline(always)]
    fn pow<L: Lane<Scalar = T>>(self, x: L, _exponent: T) -> L {
        pow_integer(x, self.n, self.threshold, all_lanes::<L>())
    }
    #[inline(always)]
    fn pow_gated<L: Lane<Scalar = T>>(self, x: L, _exponent: T, gate: L::Mask) -> L {
        pow_integer(x, self.n, self.threshold, gate)
    }
}

impl<T: Real> PowFn<T> for TablePow {
    #[inline(always)]
    fn fast_tier(self) -> bool {
        true
    }
    #[inline(always)]
    fn exponent_is_zero(self, _exponent: T) -> bool {
        false
    }
    #[inline(always)]
    fn pow<L: Lane<Scalar = T>>(self, x: L, exponent: T) -> L {
        T::pow_table_lanes(x, exponent, all_lanes::<L>())
    }
    #[inline(always)]
    fn pow_gated<L: Lane<Scalar = T>>(self, x: L, exponent: T, gate: L::Mask) -> L {
        T::pow_table_lanes(x.max0(), exponent, gate)
    }
    #[inline(always)]
    fn pow_gated_nonnegative<L: Lane<Scalar = T>>(self, x: L, exponent: T, gate: L::Mask) -> L {
        T::pow_table_lanes(x, exponent, gate)
    }
}

/// A mask with every lane set (a constant after inlining).
#[inline(always)]
fn all_lanes<L: Lane>() -> L::Mask {
    let zero = L::splat(<L::Scalar as Real>::ZERO);
    zero.le(zero)
}

/// The constants of one instance of the algorithm.
struct Poly<S: 'static, const NL: usize, const NE: usize> {
    /// `P(t) ≈ log2(1+t)/t` on `[√½ − 1, √2 − 1]`, lowest degree first.
    log2: [S; NL],
    /// `Q(f) ≈ (2^f − 1)/f` on `[−½, ½]`, lowest degree first.
    exp2: [S; NE],
}

/// The fast `f32` tier's tables and polynomials (`tools/fit_pow.py`), for
/// the mantissa's 16 sub-intervals `[1 + j/16, 1 + (j+1)/16)` and the 16
/// sixteenths of `2^f`.
struct FastTables {
    /// `T_j ≈ 1/c_j`, `c_j` the sub-interval's centre; `T_0 = 1` and
    /// `T_15 = ½` (`c = 1` and `c = 2`: `m·T − 1` is exact there, and for
    /// `x` just below 1, where `e = −1`, `e + L_15 = 0` exactly, so `log2 x`
    /// keeps its relative accuracy). The others are the `f32` near `1/c_j`
    /// whose `−log2 T_j` is nearest an `f32` (Gal's accurate tables).
    recip: [f32; 16],
    /// `L_j = −log2 T_j`, rounded: within 1.2e-11 by the choice of `T_j`.
    log2_recip: [f32; 16],
    /// Without a fused multiply-add, `m·T_j − 1` would round `m·T_j` first
    /// (an absolute error of 2^-24 in `r`, far too much near `r = 0`), so
    /// those lanes take `r = (m − c_j)·(1/c_j)` (the subtraction exact)
    /// with these: `c_j`, the `f32` near the centre whose `log2 c_j` is
    /// nearest an `f32`, `c_0 = 1`, `c_15 = 2` ...
    centre: [f32; 16],
    /// ... `1/c_j` rounded (a relative error of `r`, harmless) ...
    centre_recip: [f32; 16],
    /// ... and `log2 c_j`, rounded: within 1.2e-11.
    log2_centre: [f32; 16],
    /// `P(r) ≈ log2(1+r)/r` on `r ∈ [−1/32, 1/16]`, lowest degree first.
    log2: [f32; 4],
    /// `2^(j/16)`, rounded.
    exp2_sixteenths: [f32; 16],
    /// `Q(f) ≈ (2^f − 1)/f` on `f ∈ [−1/32, 1/32]`, lowest degree first:
    /// `1 + f·Q(f)` is a quadratic with no real root, positive for every `f`.
    exp2: [f32; 2],
}

// Fitted coefficients and tables, kept to the digits the fit printed (each
// is the shortest decimal of an `f32`).
#[allow(clippy::approx_constant, clippy::excessive_precision)]
const FAST_F32: FastTables = FastTables {
    recip: [
        1.0,
        0.914_180_1,
        0.864_696_2,
        0.820_501,
        0.780_451_54,
        0.744_180_26,
        0.711_243_57,
        0.680_757_8,
        0.653_051_6,
        0.627_485_93,
        0.603_949_2,
        0.581_973_8,
        0.561_255_2,
        0.542_510_87,
        0.524_574_7,
        0.5,
    ],
    log2_recip: [
        0.0,
        0.129_449_68,
        0.209_734_74,
        0.285_422_95,
        0.357_619_05,
        0.426_275_97,
        0.491_584_4,
        0.554_786_44,
        0.614_731_1,
        0.672_345,
        0.727_500_9,
        0.780_973_9,
        0.833_271_15,
        0.882_276_06,
        0.930_779_9,
        1.0,
    ],
    centre: [
        1.0,
        1.093_675_5,
        1.156_239_6,
        1.218_392_5,
        1.281_208_5,
        1.343_392_6,
        1.406_165_8,
        1.469_027_3,
        1.531_303_4,
        1.594_042_3,
        1.656_237_8,
        1.718_925,
        1.781_537,
        1.843_627,
        1.906_308_2,
        2.0,
    ],
    centre_recip: [
        1.0,
        0.914_348,
        0.864_872_63,
        0.820_753_6,
        0.780_513_05,
        0.744_384_05,
        0.711_153_7,
        0.680_722_53,
        0.653_038_44,
        0.627_335_9,
        0.603_778,
        0.581_759,
        0.561_313_03,
        0.542_409_06,
        0.524_574_16,
        0.5,
    ],
    log2_centre: [
        0.0,
        0.129_184_74,
        0.209_440_43,
        0.284_978_96,
        0.357_505_3,
        0.425_881,
        0.491_766_75,
        0.554_861_2,
        0.614_760_16,
        0.672_689_9,
        0.727_909_86,
        0.781_506_6,
        0.833_122_5,
        0.882_546_8,
        0.930_781_36,
        1.0,
    ],
    log2: [1.442_695, -0.721_362_2, 0.481_111_5, -0.343_700_26],
    exp2_sixteenths: [
        1.0,
        1.044_273_7,
        1.090_507_7,
        1.138_788_6,
        1.189_207_1,
        1.241_857_8,
        1.296_839_6,
        1.354_255_6,
        1.414_213_5,
        1.476_826_2,
        1.542_210_8,
        1.610_490_3,
        1.681_792_9,
        1.756_252_2,
        1.834_008_1,
        1.915_206_6,
    ],
    exp2: [0.693_174_3, 0.240_231_2],
};

#[allow(clippy::approx_constant, clippy::excessive_precision)]
const POLY_F64: Poly<f64, 13, 7> = Poly {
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

/// The `f32` table widened to `f64` (exact), at compile time.
const fn widen16(table: &[f32; 16]) -> [f64; 16] {
    let mut out = [0.0; 16];
    let mut j = 0;
    while j < 16 {
        out[j] = table[j] as f64;
        j += 1;
    }
    out
}

/// The accurate `f32` tier's tables and polynomials, in `f64`
/// (`tools/fit_pow.py`), on the fast tier's 16 sub-intervals.
struct AccurateTables {
    /// `T_j`: the fast tier's, widened (`f32` values, so `m·T_j` is exact
    /// in `f64`).
    recip: [f64; 16],
    /// `L_j = −log2 T_j`, rounded to `f64`.
    log2_recip: [f64; 16],
    /// `P(r) ≈ log2(1+r)/r` on `r ∈ [−1/32, 1/16]`, lowest degree first.
    log2: [f64; 6],
    /// `2^(j/16)`, rounded to `f64`.
    exp2_sixteenths: [f64; 16],
    /// `Q(f) ≈ (2^f − 1)/f` on `f ∈ [−1/32, 1/32]`, lowest degree first.
    exp2: [f64; 3],
}

#[allow(
    clippy::approx_constant,
    clippy::excessive_precision,
    clippy::unreadable_literal
)]
const ACCURATE_F64: AccurateTables = AccurateTables {
    recip: widen16(&FAST_F32.recip),
    log2_recip: [
        0.0,
        0.12944968044718935,
        0.20973473787172384,
        0.2854229509823279,
        0.35761904716289433,
        0.42627596855196165,
        0.4915843904011784,
        0.5547864437144815,
        0.6147310733798677,
        0.6723449826287345,
        0.7275009155236717,
        0.7809739112883114,
        0.8332711458116151,
        0.8822760581939726,
        0.9307798743365329,
        1.0,
    ],
    log2: [
        1.4426950408604686,
        -0.7213475127701544,
        0.48089857226619787,
        -0.3606986593917939,
        0.2884910231447673,
        -0.2225520957194905,
    ],
    exp2_sixteenths: [
        1.0,
        1.0442737824274138,
        1.0905077326652577,
        1.1387886347566916,
        1.189207115002721,
        1.241857812073484,
        1.2968395546510096,
        1.3542555469368927,
        1.4142135623730951,
        1.4768261459394993,
        1.5422108254079407,
        1.6104903319492543,
        1.681792830507429,
        1.7562521603732995,
        1.8340080864093424,
        1.9152065613971474,
    ],
    exp2: [0.6931471805599453, 0.2402335515698872, 0.05550508525196963],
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

/// `x^n` by repeated squaring where `gate` is set (`+0` elsewhere), bases
/// below `threshold` (whose result would be subnormal or within `2^-12·n`
/// of it) flushed to 0 first, so that no intermediate and no result is
/// subnormal. Negative bases are below the threshold too: `max(x, 0)^n`.
#[inline(always)]
fn pow_integer<L: Lane>(x: L, n: u32, threshold: L::Scalar, gate: L::Mask) -> L {
    debug_assert!(
        (1..=128).contains(&n),
        "the squaring path takes 1 ≤ n ≤ 128"
    );
    let zero = L::splat(<L::Scalar as Real>::ZERO);
    // NaN passes the compare and stays NaN; +∞ stays +∞. One masked
    // compare on AVX-512 with the gate.
    let kept = x.not_lt_where(L::splat(threshold), gate);
    // `n = 2^t·m`, `m` odd: `x^(2^t)` by `t` squarings, then the plain
    // binary method on `m` from that power: the same products in the same
    // order as the binary method on `n`, so the same bits. For even `n` the
    // flush and the first squaring are one zero-masked multiply on AVX-512
    // (`x²` of a flushed lane is never formed).
    //
    // The `t` squarings as straight-line code, one jump per chunk into a
    // run of them (`t ≤ 7`; the bit above 128 keeps `t` defined without a
    // test of `n`: with the bit of 128 instead, α = 128 measured 0.251
    // against 0.244), and `m`'s at most six bits by a loop of constant trip
    // count, which LLVM unrolls into forward branches on the (per-batch)
    // exponent: a `while` over the bits was a loop-carried chain of shifts
    // and tests per squaring (in a hand-written AVX-512 loop it cost 17% at
    // α = 32), and a counted loop over `t` was unrolled by four with a
    // remainder loop. With the two-register step of
    // `batch::shade_fast_split`, 1 Ki, minimum of repeated calls:
    // α = 32 0.255 → 0.246 ns/sample, α = 10 0.256 → 0.236, α = 100
    // 0.298 → 0.278. A test of `n = 0` (which the caller never passes)
    // and of `t = 0` apart from the jump cost two more per chunk.
    let t = (n | 1 << 8).trailing_zeros();
    let mut square = match t {
        0 => L::select(kept, x, zero),
        1 => x.square_where(kept),
        2 => squared_times::<L, 1>(x.square_where(kept)),
        3 => squared_times::<L, 2>(x.square_where(kept)),
        4 => squared_times::<L, 3>(x.square_where(kept)),
        5 => squared_times::<L, 4>(x.square_where(kept)),
        6 => squared_times::<L, 5>(x.square_where(kept)),
        _ => squared_times::<L, 6>(x.square_where(kept)),
    };
    let mut result = square;
    let odd = n >> t;
    for bit in 1..7 {
        if odd >> bit == 0 {
            break;
        }
        square = square * square;
        if (odd >> bit) & 1 == 1 {
            result = result * square;
        }
    }
    result
}

/// `x^(2^K)` by `K` squarings, straight-line code (`K` is a constant).
#[inline(always)]
fn squared_times<L: Lane, const K: u32>(mut x: L) -> L {
    for _ in 0..K {
        x = x * x;
    }
    x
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
    table_f32(x, alpha, all_lanes::<L>())
}

/// The fast `f32` tier's table path for `α > 0` (see [`pow_table`]),
/// `+0` where `gate` is clear.
#[inline(always)]
pub(crate) fn table_f32<L: Lane<Scalar = f32>>(x: L, alpha: f32, gate: L::Mask) -> L {
    pow_table(x, alpha, &FAST_F32, gate)
}

/// `c[0] + c[1]·x + … + c[N−1]·x^(N−1)` by Horner's scheme.
#[inline(always)]
fn horner<L: Lane, const N: usize>(x: L, c: &[L::Scalar; N]) -> L {
    let mut sum = L::splat(c[N - 1]);
    for &coefficient in c[..N - 1].iter().rev() {
        sum = L::mul_add(sum, x, L::splat(coefficient));
    }
    sum
}

/// `1.5·2^19`: adding it rounds to a multiple of 1/16 and leaves that
/// multiple's sixteenths in the sum's low four bits (for sums in
/// `[2^19, 2^20)`).
const SIXTEENTHS_MAGIC: f32 = 786_432.0;

/// The fast `f32` tier's polynomial path for `α > 0`, table-driven:
///
/// - `x = m·2^e`, `m ∈ [1, 2)` in sub-interval `j` (its top four bits);
///   `r = m·T_j − 1` (one rounding), `log2 x = (e + L_j) + r·P(r)`;
/// - `y = α·log2 x` is never rounded (with FMA): `n = round(16y)/16` comes from one
///   multiply-add with [`SIXTEENTHS_MAGIC`], `f = y − n ∈ [−1/32, 1/32]`
///   from another;
/// - `2^y = 2^⌊n⌋·(1 + f·Q(f))·2^(n − ⌊n⌋)`: the first factor by
///   `scale_pow2_floor`, the last looked up with the low bits of the magic
///   sum, multiplied last ([`pow_table_parts`]);
/// - `n < −125` gives `+0`: every result below `2^−126` and the normal
///   ones below `2^(−125 − 1/32) ≈ 1.96·2^−126` (absolute error <
///   2.3e-38), so that the product before the last factor is normal too
///   (no subnormal intermediate, no slow path).
///
/// Special values need no selects of their own: `x = ±0` has `e = −∞`, so
/// `n = −∞` and the flush gives `+0`; NaN propagates; `x = +∞` has `n = +∞`
/// and gives `+∞` (`f` is NaN there, but `scale_pow2_floor` of a NaN by
/// `2^+∞` is `+∞`: AVX-512's `scalef`, which the other backends match);
/// results past the largest `f32` overflow to `+∞` in the scaling or the
/// last product (`1 + f·Q(f) > 0` for any `f`, so never `−∞`).
#[inline(always)]
fn pow_table<L: Lane<Scalar = f32>>(x: L, alpha: f32, tables: &FastTables, gate: L::Mask) -> L {
    let (power, sum) = pow_table_parts(x, alpha, tables, gate);
    power * sum.lookup16::<0>(&tables.exp2_sixteenths)
}

/// [`pow_table`] but for its last factor: `(2^⌊n⌋·(1 + f·Q(f)), sum)`,
/// the first `+0` where flushed or where `gate` is clear; the factor
/// `2^(n − ⌊n⌋)` is looked up by `sum` (its low four bits are `n`'s
/// sixteenths) in `exp2_sixteenths`, or in a copy multiplied by the
/// lobe's coefficient ([`ScaledTablePow`]), which saves the product.
#[inline(always)]
fn pow_table_parts<L: Lane<Scalar = f32>>(
    x: L,
    alpha: f32,
    tables: &FastTables,
    gate: L::Mask,
) -> (L, L) {
    let one = L::splat(1.0);
    let (e, m) = x.frexp();
    let (r, log2_centre) = if L::FUSES_MUL_ADD {
        let recip = m.lookup16::<19>(&tables.recip);
        (
            L::mul_sub(m, recip, one),
            m.lookup16::<19>(&tables.log2_recip),
        )
    } else {
        let centre = m.lookup16::<19>(&tables.centre);
        (
            (m - centre) * m.lookup16::<19>(&tables.centre_recip),
            m.lookup16::<19>(&tables.log2_centre),
        )
    };
    let log2_x = L::mul_add(r, horner(r, &tables.log2), e + log2_centre);

    let alpha = L::splat(alpha);
    let magic = L::splat(SIXTEENTHS_MAGIC);
    let sum = L::mul_add(log2_x, alpha, magic);
    let n = sum - magic;
    let f = L::mul_sub(log2_x, alpha, n);
    let smallest_kept = L::splat(TABLE_SMALLEST_KEPT_N);
    // The lanes below the kept range become 0 below; clamped there, the
    // default scaling's products never make a subnormal or an underflow
    // (a microcode assist each on x86, in every lane whose `x^α` is below
    // 2^-125 but not 0; at `x = 0`, `f` and the power are NaN, which no
    // product underflows). The clamp changes no kept lane (a NaN `n` stays
    // NaN). `scalef` needs none.
    let scale = if L::FAST_SCALE_POW2 {
        n
    } else {
        n.at_least(smallest_kept)
    };
    let power = L::mul_add(f, horner(f, &tables.exp2), one).scale_pow2_floor(scale);
    // Written so that the kept value is the "true" arm (a NaN `n` keeps
    // its NaN result): a compare (masked by `gate`) and `scalef`'s
    // zero-masking on AVX-512.
    let kept = n.not_lt_where(smallest_kept, gate);
    (L::select(kept, power, L::splat(0.0)), sum)
}

/// The smallest `n` the table path keeps: with `⌊n⌋ ≥ −125`, `2^⌊n⌋·(1 +
/// f·Q(f)) ≥ 2^(−125−1/32)` is normal (with `−126`, `f < 0` would make it
/// subnormal before the last factor brings the result back).
const TABLE_SMALLEST_KEPT_N: f32 = -125.0;

/// The fast tier's table path with its sixteenths' factors `2^(k/16)`
/// multiplied by the specular power `k_s·i_s` of a batch's one light (in
/// the inner function, once: the product is hoisted out of the loop):
/// [`gated_lobe_plus`](PowFn::gated_lobe_plus) then
/// ends in one multiply-add, `2^⌊n⌋·(1 + f·Q(f))` times the looked-up
/// `k_s·i_s·2^(k/16)` plus the addend, instead of a product with the
/// looked-up factor and a multiply-add by `k_s·i_s` (one operation fewer
/// per register: Phong α = 37.5, 1 Ki, AVX-512, 0.377 → 0.371 ns/sample,
/// minimum of repeated calls). The other methods are [`TablePow`]'s.
///
/// Precondition of `gated_lobe_plus`: its `specular` is the power this
/// was made for (checked in debug builds), which it ignores. The batch
/// driver makes one per batch for one light; with several lights their
/// terms go through [`pow_gated`](PowFn::pow_gated) and a product per
/// light, not through `gated_lobe_plus`.
///
/// Error: each scaled factor is the exact product within a relative
/// `2^-24` (see [`new`](Self::new)), in place of the rounding of the
/// product it saves.
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct ScaledTablePow {
    /// `k_s·i_s`. The table of `k_s·i_s·2^(k/16)` is made from it where it
    /// is used, in the batch's inner function: one vector multiply there
    /// (hoisted from the loop), where a table made by the caller was
    /// stored into the inner function's arguments piecewise and read back
    /// by one 64-byte load, which cannot be forwarded from such stores
    /// and waited for them to reach the cache.
    specular: f32,
}

impl ScaledTablePow {
    /// The strategy for the specular power `specular`, or `None` where a
    /// scaled factor could be subnormal or overflow (so would not be the
    /// product within `2^-24`): `|specular|` neither 0 nor in `[2^-126,
    /// f32::MAX/2]` (NaN included). The factors are `1` to `2^(15/16) < 2`.
    #[inline]
    #[must_use]
    pub fn new(specular: f32) -> Option<Self> {
        let magnitude = specular.abs();
        let exact = magnitude == 0.0 || (f32::MIN_POSITIVE..=f32::MAX / 2.0).contains(&magnitude);
        exact.then_some(Self { specular })
    }

    /// `k_s·i_s·2^(k/16)` for `k = 0..16`; entry 0 is `k_s·i_s` itself
    /// (`2^0 = 1`).
    #[inline(always)]
    fn sixteenths(self) -> [f32; 16] {
        FAST_F32
            .exp2_sixteenths
            .map(|factor| factor * self.specular)
    }
}

impl PowFn<f32> for ScaledTablePow {
    #[inline(always)]
    fn fast_tier(self) -> bool {
        true
    }
    #[inline(always)]
    fn exponent_is_zero(self, _exponent: f32) -> bool {
        false
    }
    #[inline(always)]
    fn pow<L: Lane<Scalar = f32>>(self, x: L, exponent: f32) -> L {
        TablePow.pow(x, exponent)
    }
    #[inline(always)]
    fn pow_gated<L: Lane<Scalar = f32>>(self, x: L, exponent: f32, gate: L::Mask) -> L {
        TablePow.pow_gated(x, exponent, gate)
    }
    #[inline(always)]
    fn pow_gated_nonnegative<L: Lane<Scalar = f32>>(self, x: L, exponent: f32, gate: L::Mask) -> L {
        TablePow.pow_gated_nonnegative(x, exponent, gate)
    }
    #[inline(always)]
    fn gated_lobe_plus<L: Lane<Scalar = f32>>(
        self,
        x: L,
        exponent: f32,
        gate: L::Mask,
        nonnegative: bool,
        specular: L,
        addend: L,
    ) -> L {
        debug_assert!(
            {
                let mut lanes = [0.0; 256];
                specular.store(&mut lanes[..L::LANES]);
                lanes[..L::LANES]
                    .iter()
                    .all(|s| s.to_bits() == self.specular.to_bits())
            },
            "ScaledTablePow made for {} used with another specular power",
            self.specular
        );
        let x = if nonnegative { x } else { x.max0() };
        let (power, sum) = pow_table_parts(x, exponent, &FAST_F32, gate);
        L::mul_add(power, sum.lookup16::<0>(&self.sixteenths()), addend)
    }
}

/// The fast `f64` tier behind [`Real::pow_table_lanes`] (`f64` has no
/// table path), `+0` where `gate` is clear.
#[inline(always)]
pub(crate) fn table_f64<L: Lane<Scalar = f64>>(x: L, alpha: f64, gate: L::Mask) -> L {
    L::select(gate, fast_f64(x, alpha), L::splat(0.0))
}

/// Accurate tier, `f32` lanes: the table-driven algorithm in `f64`
/// ([`pow_table_wide`]), rounded once.
#[inline(always)]
pub(crate) fn accurate_f32<L: Lane<Scalar = f32>>(x: L, alpha: f32) -> L {
    if alpha.is_nan() {
        return L::splat(alpha);
    }
    if alpha == 0.0 {
        return L::splat(1.0);
    }
    if alpha > ACCURATE_TABLE_MAX_EXPONENT {
        // Past the range where `round(16y)/16` is exact (see the bound's
        // docs); every result there is 0, 1 or +∞ anyway.
        return x.map_wide(&AccurateLaneByLane {
            alpha: f64::from(alpha),
        });
    }
    x.map_wide(&AccurateInF64 {
        alpha: f64::from(alpha),
    })
}

/// The accurate `f32` tier's table path alone ([`AccuratePow`] for
/// `0 < α ≤ 2^32`, the same bits), without its checks of the exponent.
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct AccurateTablePow;

impl AccurateTablePow {
    /// Whether the table path takes `alpha`: `0 < α ≤ 2^32`.
    #[inline]
    #[must_use]
    pub fn takes(alpha: f32) -> bool {
        alpha > 0.0 && alpha <= ACCURATE_TABLE_MAX_EXPONENT
    }
}

impl PowFn<f32> for AccurateTablePow {
    #[inline(always)]
    fn exponent_is_zero(self, _exponent: f32) -> bool {
        false
    }
    #[inline(always)]
    fn pow<L: Lane<Scalar = f32>>(self, x: L, alpha: f32) -> L {
        x.map_wide(&AccurateInF64 {
            alpha: f64::from(alpha),
        })
    }
    /// No clamp: the widened tables give `+0` for `±0` (through the
    /// clamped scaling) and NaN for NaN, as the clamped base would.
    #[inline(always)]
    fn pow_gated_nonnegative<L: Lane<Scalar = f32>>(self, x: L, alpha: f32, gate: L::Mask) -> L {
        L::select(gate, self.pow(x, alpha), L::splat(0.0))
    }
}

/// The largest `α` the accurate `f32` tier's tables take: `|y| ≤ 149·α <
/// 2^40` keeps `y + 1.5·2^48` (the sixteenths' magic sum,
/// [`SIXTEENTHS_MAGIC_F64`]) inside `[2^48, 2^49)`, where its last four bits
/// are `y`'s sixteenths (that holds up to `|y| < 2^47`).
const ACCURATE_TABLE_MAX_EXPONENT: f32 = 4_294_967_296.0;

/// The accurate `f32` tier's work on the widened lanes.
struct AccurateInF64 {
    alpha: f64,
}

impl<W: Lane<Scalar = f64>> WideFn<W> for AccurateInF64 {
    #[inline(always)]
    fn call(&self, wide: W) -> W {
        pow_table_wide(wide, self.alpha, &ACCURATE_F64)
    }
}

/// The accurate `f32` tier for exponents past [`ACCURATE_TABLE_MAX_EXPONENT`]:
/// `f64` `pow` lane by lane, flushed like the tables.
struct AccurateLaneByLane {
    alpha: f64,
}

impl<W: Lane<Scalar = f64>> WideFn<W> for AccurateLaneByLane {
    #[inline(always)]
    fn call(&self, wide: W) -> W {
        let alpha = self.alpha;
        wide.map_lanes(|x| {
            // Not `f64::max`, which would turn a NaN into 0.
            let base = if 0.0 > x { 0.0 } else { x };
            let r = Real::powf(base, alpha);
            if r < f64::from(f32::MIN_POSITIVE) {
                0.0
            } else {
                r
            }
        })
    }
}

/// The accurate `f32` tier's flush threshold on its `f64` result:
/// `2^−126·(1 − 2^−25)`. An exact result at or just above `2^−126` is
/// computed within 1.1e-8 relative, so never below this; the `f64` values
/// in `[threshold, 2^−126)` round to `2^−126` (they are within a quarter of
/// the subnormal spacing of it), so the conversion never makes a subnormal.
const ACCURATE_FLUSH_BELOW: f64 = f32::MIN_POSITIVE as f64 * (1.0 - 1.0 / 33_554_432.0);

/// `1.5·2^48`: adding it rounds an `f64` to a multiple of 1/16 and leaves
/// that multiple's sixteenths in the sum's low four bits (for sums in
/// `[2^48, 2^49)`, i.e. `|y| < 2^47`).
const SIXTEENTHS_MAGIC_F64: f64 = 422_212_465_065_984.0;

/// The accurate `f32` tier, on `f32` values widened to `f64` (so every
/// input is normal or 0): the fast tier's table algorithm ([`pow_table`])
/// with `f64` tables and longer polynomials, for `0 < α ≤ 2^32`.
///
/// - `x = m·2^e`; `r = m·T_j − 1` with the fast tier's `T_j` (`f32`s:
///   `m·T_j` has at most 48 bits, so `r` is exact with or without a fused
///   multiply-add, on every backend); `log2 x = (e + L_j) + r·P(r)`, `P` of
///   degree 5 (relative error 4.4e-11 on `[−1/32, 1/16]`);
/// - `n = round(16y)/16` by the magic sum, `f = y − n ∈ [−1/32, 1/32]`;
/// - `2^y = 2^(n−⌊n⌋)·(1 + f·Q(f))·2^⌊n⌋`, `Q` of degree 2 (relative
///   error 2.3e-9 of `2^f`).
///
/// The error before the final rounding to `f32`, relative: `ln2·|y|·δ` from
/// `log2 x`'s relative error `δ ≤ 2·4.4e-11` (twice `P`'s where `e + L_j`
/// and `r·P(r)` partly cancel) with `|y| ≤ 127` where the result is a
/// normal `f32`, plus `Q`'s 2.3e-9 and a few `f64` roundings: ≤ 1.1e-8,
/// under 0.19 of the `2^-24` that keeps the rounded result within 1 ULP of
/// the correctly rounded one.
///
/// Results below `2^−126` become `+0`, decided on the `f64` result itself
/// against [`ACCURATE_FLUSH_BELOW`] (just below `2^−126`, so that no normal
/// result is lost to the `f64` error; the `f32` conversion never makes a
/// subnormal); the scaling's `n` is clamped at −1000 and the lanes below
/// zeroed, so the `f64` scaling never makes a subnormal either, and `x = 0`
/// (`n = −∞`, `f` NaN) gives `+0`.
/// NaN propagates; `x = +∞` gives `+∞` (as in [`pow_table`]).
#[inline(always)]
fn pow_table_wide<W: Lane<Scalar = f64>>(x: W, alpha: f64, tables: &AccurateTables) -> W {
    let one = W::splat(1.0);
    let zero = W::splat(0.0);
    let (e, m) = x.frexp();
    let r = W::mul_sub(m, m.lookup16::<48>(&tables.recip), one);
    let log2_centre = m.lookup16::<48>(&tables.log2_recip);
    let log2_x = W::mul_add(r, horner(r, &tables.log2), e + log2_centre);

    let alpha = W::splat(alpha);
    let magic = W::splat(SIXTEENTHS_MAGIC_F64);
    let sum = W::mul_add(log2_x, alpha, magic);
    let n = sum - magic;
    let f = W::mul_sub(log2_x, alpha, n);
    let sixteenths = sum.lookup16::<0>(&tables.exp2_sixteenths);
    let q = horner(f, &tables.exp2);
    // `n` clamped, so that the scaling never makes an `f64` subnormal (the
    // default `scale_pow2_floor` multiplies); the lanes below the clamp
    // are zeroed by the first select. True arms kept (a NaN `n` keeps its
    // NaN result): on AVX-512 that select folds into `scalef`'s zero-masking.
    let low = W::splat(-1000.0);
    let result = W::mul_add(sixteenths * f, q, sixteenths).scale_pow2_floor(n.at_least(low));
    let result = W::select(n.not_lt(low), result, zero);
    let kept = result.not_lt(W::splat(ACCURATE_FLUSH_BELOW));
    // LLVM may move this select past the caller's conversion to `f32`
    // (AVX2, opt-level 2: it converted, then selected in `f32`): the
    // flushed values would become subnormal `f32`s first, a microcode
    // assist each (`tests/pow.rs` checks the underflow flag; the release
    // build's time did not change). Raised to `2^-126`, they convert exactly,
    // and the kept values are unchanged (at least `ACCURATE_FLUSH_BELOW`,
    // which rounds to `2^-126` anyway; a NaN stays NaN). AVX-512 needs
    // none: there the select is `scalef`'s zero-masking.
    let result = if W::FAST_SCALE_POW2 {
        result
    } else {
        result.at_least(W::splat(f64::from(f32::MIN_POSITIVE)))
    };
    W::select(kept, result, zero)
}

/// Fast tier, `f64` lanes: the polynomial algorithm of the module docs
/// ([`POLY_F64`]).
#[inline(always)]
pub(crate) fn fast_f64<L: Lane<Scalar = f64>>(x: L, alpha: f64) -> L {
    if alpha.is_nan() {
        return L::splat(alpha);
    }
    if alpha == 0.0 {
        return L::splat(1.0);
    }
    pow_poly(x, alpha, &POLY_F64, -1022.0)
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

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::{pow_integer, ACCURATE_F64, FAST_F32, SQUARING_THRESHOLDS};
    use std::vec;

    /// `pow_integer` gives the bits of the plain binary method (flush,
    /// then the product from 1 over the squares of the set bits, lowest
    /// first), for every exponent it is used with, on edge and spread
    /// bases: the lazy start and the masked first squaring change no
    /// result.
    #[test]
    fn repeated_squaring_matches_the_plain_binary_method_bitwise() {
        fn plain(x: f32, n: u32, threshold: f32, gate: bool) -> f32 {
            // Kept unless below the threshold: NaN is kept.
            let below = x.partial_cmp(&threshold) == Some(core::cmp::Ordering::Less);
            let mut square = if gate && !below { x } else { 0.0 };
            let (mut result, mut bits) = (1.0f32, n);
            loop {
                if bits & 1 == 1 {
                    result *= square;
                }
                bits >>= 1;
                if bits == 0 {
                    return result;
                }
                square *= square;
            }
        }
        for n in 1..=128u32 {
            let threshold = SQUARING_THRESHOLDS[n as usize - 1];
            let mut bases = vec![
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                0.0,
                -0.0,
                -0.5,
                1.0,
                1.5,
                f32::MIN_POSITIVE,
                f32::from_bits(1),
            ];
            for d in 0..4u32 {
                bases.push(f32::from_bits(threshold.to_bits() + d));
                bases.push(f32::from_bits(threshold.to_bits() - d - 1));
            }
            let mut state = 0x9e37_79b9u32 ^ n;
            for _ in 0..200 {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                bases.push(f32::from_bits(0x3f80_0000 - (state >> 9) % 0x3f80_0000));
            }
            for &x in &bases {
                for gate in [true, false] {
                    let got = pow_integer(x, n, threshold, gate);
                    let want = plain(x, n, threshold, gate);
                    assert!(
                        got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                        "{x:e}^{n} (gate {gate}): {got:e} vs {want:e}"
                    );
                }
            }
        }
    }

    /// Each squaring threshold is the `f32` of its definition with `std`'s
    /// `exp2`, and does its job: the threshold to the `n` is normal (no
    /// subnormal result or intermediate above it, in exact arithmetic with
    /// the margin to spare), and the largest `f32` below it gives a result
    /// within `1.04·2^−126` (flushing it loses nothing the tier can see).
    #[test]
    fn squaring_thresholds_match_their_definition() {
        for n in 1..=128u32 {
            let t = SQUARING_THRESHOLDS[n as usize - 1];
            let defined = (-126.0 / f64::from(n)).exp2() * (1.0 + (-12.0f64).exp2());
            assert_eq!(t, defined as f32, "n = {n}");
            let min_normal = f64::from(f32::MIN_POSITIVE);
            assert!(
                f64::from(t).powi(n as i32) >= min_normal * (1.0 + (-13.0f64).exp2()),
                "n = {n}"
            );
            let below = f64::from(f32::from_bits(t.to_bits() - 1));
            assert!(below.powi(n as i32) < 1.04 * min_normal, "n = {n}");
        }
    }

    /// The accurate tier's tables against their definitions: the fast
    /// tier's `T_j` (so `m·T_j` is exact in `f64`: at most 48 bits), `L_j`
    /// and `2^(j/16)` within an `f64` ULP of `std`'s (itself within one of
    /// exact), and `P`, `Q` within their fitted errors of the functions
    /// they approximate, at the ends and the middle of their ranges.
    #[test]
    fn accurate_tables_match_their_definitions() {
        let t = &ACCURATE_F64;
        let ulp = |v: f64| f64::EPSILON * v.abs().max(f64::MIN_POSITIVE);
        for j in 0..16 {
            assert_eq!(t.recip[j], f64::from(FAST_F32.recip[j]), "T_{j}");
            let log = -t.recip[j].log2();
            assert!((t.log2_recip[j] - log).abs() <= ulp(log), "L_{j}");
            let power = (j as f64 / 16.0).exp2();
            assert!(
                (t.exp2_sixteenths[j] - power).abs() <= ulp(power),
                "2^({j}/16)"
            );
        }
        let poly = |c: &[f64], x: f64| c.iter().rev().fold(0.0, |sum, &c| sum * x + c);
        for r in [-1.0 / 32.0, -1e-3, 1e-3, 1.0 / 32.0, 1.0 / 16.0f64] {
            let exact = r.ln_1p() / core::f64::consts::LN_2 / r;
            assert!((poly(&t.log2, r) / exact - 1.0).abs() < 5e-11, "P({r})");
        }
        for f in [-1.0 / 32.0, -1e-3, 1e-3, 1.0 / 32.0f64] {
            let exact = (f * core::f64::consts::LN_2).exp_m1() / f;
            assert!((poly(&t.exp2, f) / exact - 1.0).abs() < 1.08e-7, "Q({f})");
        }
    }

    /// The fast tier's tables against their definitions in `f64`: each
    /// logarithm within 2e-11 of the exact one of its rounded table value
    /// (the point of Gal's choice), every `T_j`/`c_j` in its sub-interval's
    /// neighbourhood with `r` inside `P`'s fitted range, and the reciprocal
    /// and power tables correctly rounded.
    #[test]
    fn fast_tables_match_their_definitions() {
        let t = &FAST_F32;
        for j in 0..16 {
            let (low, high) = (1.0 + j as f64 / 16.0, 1.0 + (j + 1) as f64 / 16.0);
            let recip = f64::from(t.recip[j]);
            assert!(
                (f64::from(t.log2_recip[j]) + recip.log2()).abs() < 2e-11,
                "L_{j}"
            );
            let centre = f64::from(t.centre[j]);
            assert!(
                (f64::from(t.log2_centre[j]) - centre.log2()).abs() < 2e-11,
                "log2 c_{j}"
            );
            assert_eq!(t.centre_recip[j], (1.0 / centre) as f32, "1/c_{j}");
            for m in [low, high] {
                for r in [m * recip - 1.0, (m - centre) * f64::from(t.centre_recip[j])] {
                    assert!(
                        (-1.0 / 32.0 - 1e-12..=1.0 / 16.0 + 1e-12).contains(&r),
                        "r = {r} for j = {j}"
                    );
                }
            }
            assert_eq!(
                t.exp2_sixteenths[j],
                (j as f64 / 16.0).exp2() as f32,
                "2^({j}/16)"
            );
        }
        assert_eq!((t.recip[0], t.recip[15], t.log2_recip[15]), (1.0, 0.5, 1.0));
        assert_eq!(
            (t.centre[0], t.centre[15], t.log2_centre[15]),
            (1.0, 2.0, 1.0)
        );
    }
}
