//! The lane abstraction the shading kernels are written over.
//!
//! Every kernel is generic over a [`Lane`]: a scalar (`f32`, `f64`: one
//! lane), a portable array ([`crate::wide`]) or a SIMD register of a
//! backend. Lane types supply only these operations; the shading logic and
//! the `pow` algorithms exist once.

use core::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use crate::real::Real;

pub(crate) mod sealed {
    pub trait Sealed {}
}

/// One or more floating-point lanes the kernels compute on.
///
/// Sealed. The operations are IEEE-754 lane by lane, rounded to nearest,
/// with the exceptions stated on each method. Where a method says
/// "unspecified", the value is some finite or non-finite number, never UB:
/// the kernels select it away.
///
/// No method panics: [`load`](Lane::load) and [`store`](Lane::store) on a
/// slice shorter than the lanes read zeros and write what fits.
pub trait Lane:
    sealed::Sealed
    + Copy
    + core::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// The scalar in each lane.
    type Scalar: Real;
    /// A per-lane boolean.
    type Mask: Copy + BitOr<Output = Self::Mask> + BitAnd<Output = Self::Mask>;
    /// The `f64` lanes that hold this lane type's values widened: `Self` for
    /// `f64` lanes; for `f32` lanes, as many `f64` lanes as fit one register
    /// (the conversion is done in halves where needed).
    type Wide: Lane<Scalar = f64>;
    /// The number of lanes.
    const LANES: usize;
    /// `true` if [`mul_add`](Self::mul_add) fuses (one rounding).
    const FUSES_MUL_ADD: bool;
    /// `true` if a [`select`](Self::select) between a multiply-add and its
    /// addend costs nothing beyond the multiply-add (AVX-512's merge
    /// masking, `vfmadd231ps {k}`): the kernels then prefer a select to a
    /// clamp where both give the same bits.
    const MASKED_MUL_ADD: bool = false;
    /// `true` if [`scale_pow2_floor`](Self::scale_pow2_floor) runs at full
    /// speed whatever the result (AVX-512's `scalef`). The default's
    /// products make a subnormal or an underflow for results below the
    /// normal range, which costs a microcode assist on x86; callers that
    /// discard such results clamp the exponent first where this is `false`
    /// (fast Phong α = 37.5, AVX2, 1 Ki: 3.98 → 2.32 ns/sample). Where it
    /// is `true` a select after the scaling is `scalef`'s zero-masking,
    /// whose masked lanes raise nothing, so the accurate tier's flush
    /// needs no clamp before its conversion to `f32` either.
    const FAST_SCALE_POW2: bool = false;

    /// Every lane set to `value`.
    #[must_use]
    fn splat(value: Self::Scalar) -> Self;

    /// Lanes `0..LANES` of `values`.
    ///
    /// Never panics and never reads past the slice: if `values` is shorter
    /// than `LANES`, the lanes past its end are `0` (as portable-simd's
    /// `load_or_default`); the full-length path has no extra cost.
    #[must_use]
    fn load(values: &[Self::Scalar]) -> Self;

    /// Writes the lanes to `out[0..LANES]`.
    ///
    /// Never panics and never writes past the slice: if `out` is shorter
    /// than `LANES`, only the lanes that fit are written.
    fn store(self, out: &mut [Self::Scalar]);

    /// As [`store`](Self::store), with a non-temporal hint (bypassing the
    /// caches) where `out` is aligned to the register width and the
    /// backend has such stores; a plain store otherwise. Follow a run of
    /// these with [`stream_fence`](Self::stream_fence).
    #[inline(always)]
    fn store_stream(self, out: &mut [Self::Scalar]) {
        self.store(out);
    }

    /// Orders the preceding non-temporal stores before any later store
    /// (`sfence`); a no-op where there are none.
    #[inline(always)]
    fn stream_fence() {}

    /// Hints that `values[offset..]` will be read soon. Never faults and
    /// never reads: `offset` may lie past the end.
    #[inline(always)]
    fn prefetch(values: &[Self::Scalar], offset: usize) {
        let _ = (values, offset);
    }

    /// `a·b + c`. Fused (one rounding) on backends with FMA; a separate
    /// multiply and add (two roundings) on the others, including the scalar
    /// and portable lanes, where a software `fma` would cost ~20x. Rust never
    /// fuses `a * b + c` by itself, so every place where fusing is allowed
    /// says so by calling this.
    #[must_use]
    fn mul_add(a: Self, b: Self, c: Self) -> Self;

    /// `a·b − c`, fused or not exactly as [`mul_add`](Self::mul_add)
    /// (`vfmsub` where it fuses: the negation of `c` costs nothing).
    #[must_use]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self;

    /// Per lane `self ≤ rhs` (false if either is NaN).
    #[must_use]
    fn le(self, rhs: Self) -> Self::Mask;

    /// Per lane `self < rhs` (false if either is NaN).
    #[must_use]
    fn lt(self, rhs: Self) -> Self::Mask;

    /// Per lane `!(self < rhs)`: true where `self ≥ rhs` or either is NaN
    /// (one unordered compare, where `!lt` would cost an inversion of the
    /// mask).
    #[must_use]
    fn not_lt(self, rhs: Self) -> Self::Mask;

    /// Per lane `!(self ≤ rhs)`: true where `self > rhs` or either is NaN
    /// (one unordered compare).
    #[must_use]
    fn not_le(self, rhs: Self) -> Self::Mask;

    /// `gate & self.not_lt(rhs)`: on AVX-512 one compare masked by `gate`
    /// (LLVM emits a compare and a `kandw` for the `&`).
    #[must_use]
    #[inline(always)]
    fn not_lt_where(self, rhs: Self, gate: Self::Mask) -> Self::Mask {
        gate & self.not_lt(rhs)
    }

    /// Per lane `self·self` where `mask` is set, `+0` elsewhere; `self²`
    /// of a cleared lane is never formed (a tiny `self` there would make a
    /// subnormal product, which costs a slow path). On AVX-512 one
    /// zero-masked multiply, elsewhere a select and a multiply.
    #[must_use]
    #[inline(always)]
    fn square_where(self, mask: Self::Mask) -> Self {
        let kept = Self::select(mask, self, Self::splat(<Self::Scalar as Real>::ZERO));
        kept * kept
    }

    /// Per lane `if mask { if_true } else { if_false }`.
    #[must_use]
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;

    /// Per lane `self` if `self > 0`, else `+0`; NaN stays NaN; `-0` stays
    /// `-0` (x86's `maxps(0, x)`: the second operand wins on NaN, so every
    /// backend agrees bit for bit).
    #[must_use]
    fn max0(self) -> Self;

    /// Per lane `self` if `self > floor`, else `floor`; a NaN `self` stays
    /// NaN (x86's `maxps(floor, x)`, as [`max0`](Self::max0) with
    /// `floor = 0`; every backend agrees bit for bit).
    #[must_use]
    fn at_least(self, floor: Self) -> Self;

    /// The square root, correctly rounded.
    #[must_use]
    fn sqrt(self) -> Self;

    /// `self / divisor` for the fast tier: the correctly rounded quotient
    /// by default; AVX-512's `f32` lanes take the reciprocal estimate `y`
    /// of `rcp14` (relative error below `2^-14`, an architectural bound;
    /// the estimate's bits are the vendor's) and one Newton step on the
    /// quotient, `q = self·y`, `q + y·(self − divisor·q)` (both fused),
    /// four operations instead of a division (whose throughput is ~9 of
    /// them there).
    ///
    /// Error: for a normal `divisor` with `|divisor| ≤ 2^126` and a normal
    /// quotient `q` with `|q| ≤ 2^127` (the estimated quotient must not
    /// overflow), within `(u + 2^-28)·|q| + 2^-149/|divisor|` (`u =
    /// 2^-24`; the second term is the subnormal rounding of the remainder
    /// `self − divisor·q`, below `2^-36·|q|` unless `|self| < 2^-113`): the
    /// step leaves `y`'s error squared (`< 2^-28 = u/16`) before the last
    /// rounding, so an exactly representable quotient comes out exact
    /// (where `|self| ≥ 2^-124`). NaN operands give NaN. For other
    /// divisors (`±0`, subnormal, `±∞`, beyond `2^126`) the result is
    /// unspecified (the estimate's `∞ − ∞` or `0·∞` may give NaN where the
    /// division does not): Blinn-Phong's kernel adds `MIN_POSITIVE` to
    /// its divisor (never zero or subnormal then), and its docs give the
    /// infinite ones' outcome.
    #[inline(always)]
    #[must_use]
    fn div_fast(self, divisor: Self) -> Self {
        self / divisor
    }

    /// The nearest integer, ties to even, for `|self| < 2^(p−2)` (`p` the
    /// significand's bits); unspecified beyond.
    #[must_use]
    fn round_int(self) -> Self;

    /// `(e, m)` with `self = m·2^e`, `m ∈ [1, 2)`, `e` integral, for a
    /// positive normal `self`; unspecified otherwise.
    #[must_use]
    fn exponent_mantissa(self) -> (Self, Self);

    /// `(e, m)` with `self = m·2^e` exactly, `e` integral and `m ∈ [√½, √2]`:
    /// `e = floor(log2(x·√2))` with `x·√2` rounded, so `m` may pass either
    /// end by an ULP. For positive finite `self`, subnormals and the top
    /// binade included; unspecified for 0, ∞ and NaN.
    ///
    /// Decided on the mantissa (`m ≥ Real::CENTRED_SPLIT` is halved),
    /// which gives the bits of the rounded product without forming it: no
    /// overflow for `self ≥ MAX/√2`. The default builds it from
    /// [`exponent_mantissa`](Self::exponent_mantissa) (subnormals
    /// pre-scaled); AVX-512 from `getexp`/`getmant`. Both give the same bits.
    #[must_use]
    #[inline(always)]
    fn frexp_centered(self) -> (Self, Self) {
        let one = Self::splat(<Self::Scalar as Real>::ONE);
        let shift = Self::splat(<Self::Scalar as Real>::SUBNORMAL_SCALE_LOG2);
        let tiny = self.lt(Self::splat(<Self::Scalar as Real>::MIN_POSITIVE));
        let x = Self::select(tiny, self * one.scale_pow2(shift), self);
        let (e, m) = x.exponent_mantissa();
        let upper = Self::splat(<Self::Scalar as Real>::CENTRED_SPLIT).le(m);
        let m = Self::select(upper, m * Self::splat(<Self::Scalar as Real>::HALF), m);
        let e = Self::select(upper, e + one, e);
        (Self::select(tiny, e - shift, e), m)
    }

    /// `self·2^k` exactly, for `self ∈ [0.5, 2)` and integral `k` where the
    /// result is normal; unspecified otherwise.
    #[must_use]
    fn scale_pow2(self, k: Self) -> Self;

    /// `(e, m)` with `|self| = m·2^e` exactly, `m ∈ [1, 2)` and `e`
    /// integral, for every finite nonzero `self` (subnormals included, the
    /// sign dropped); `(−∞, 1)` for ±0 and `(+∞, 1)` for ±∞; NaN gives a NaN
    /// `e` (`m` unspecified).
    ///
    /// AVX-512's `getexp` and `getmant`; the default builds the same bits
    /// from [`exponent_mantissa`](Self::exponent_mantissa), subnormals
    /// pre-scaled by `2^(p+1)`.
    #[must_use]
    #[inline(always)]
    fn frexp(self) -> (Self, Self) {
        let zero = Self::splat(<Self::Scalar as Real>::ZERO);
        let one = Self::splat(<Self::Scalar as Real>::ONE);
        let infinity = Self::splat(<Self::Scalar as Real>::INFINITY);
        let shift = Self::splat(<Self::Scalar as Real>::SUBNORMAL_SCALE_LOG2);
        // |self|, a NaN kept (`at_least` returns a NaN `self`); −0 stays −0,
        // which the zero case below covers.
        let magnitude = self.at_least(zero - self);
        let tiny = magnitude.lt(Self::splat(<Self::Scalar as Real>::MIN_POSITIVE));
        let scaled = Self::select(tiny, magnitude * one.scale_pow2(shift), magnitude);
        let (e, m) = scaled.exponent_mantissa();
        let e = Self::select(tiny, e - shift, e);
        let is_zero = magnitude.le(zero);
        let e = Self::select(is_zero, zero - infinity, e);
        let m = Self::select(is_zero, one, m);
        // ±∞ and NaN: `e` is the magnitude itself; the mantissa bits of ∞
        // are 0, so `m` is already 1 there.
        (Self::select(magnitude.not_lt(infinity), magnitude, e), m)
    }

    /// `self·2^⌊n⌋`, rounded once (`±∞` past the largest finite value, a
    /// subnormal or 0 below the smallest normal), for `self ∈ [½, 2)` and
    /// any `n` but NaN; for a NaN `self`, NaN for a finite or NaN `n` and
    /// `+∞` for `n = +∞` (as `scalef`); unspecified otherwise.
    ///
    /// AVX-512's `scalef`; the default clamps `⌊n⌋` to where the result is
    /// 0 or ±∞ anyway and multiplies by two normal powers of two (the first
    /// product exact, the second rounding once), so both agree bit for bit.
    #[must_use]
    #[inline(always)]
    fn scale_pow2_floor(self, n: Self) -> Self {
        let n_in = n;
        let zero = Self::splat(<Self::Scalar as Real>::ZERO);
        let one = Self::splat(<Self::Scalar as Real>::ONE);
        let top = <Self::Scalar as Real>::MAX_EXP_POW2;
        // ⌊n⌋ ∈ [4 − 2·top, 2·top]: each half below is a normal power of two
        // whose product with `self` is normal.
        let n = n.at_least(Self::splat(
            <Self::Scalar as Real>::from_f64(4.0) - top - top,
        ));
        let n = zero - (zero - n).at_least(zero - Self::splat(top + top));
        let rounded = n.round_int();
        let k = Self::select(n.lt(rounded), rounded - one, rounded);
        let half = (k * Self::splat(<Self::Scalar as Real>::HALF)).round_int();
        let result = self * one.scale_pow2(half) * one.scale_pow2(k - half);
        // `scalef` gives +∞ for n = +∞ and a NaN `self` too.
        let infinity = Self::splat(<Self::Scalar as Real>::INFINITY);
        Self::select(infinity.le(n_in), infinity, result)
    }

    /// `table[i]` in each lane, `i` the four bits of the lane's bit pattern
    /// from bit `SHIFT` up (`SHIFT` < the scalar's width − 3); defined for
    /// every value, NaN and ∞ included.
    ///
    /// One permute on AVX-512 (`f64`: a two-register `vpermt2pd`); on AVX2
    /// two permutes and a blend (`f64`: one gather); lane by lane
    /// through [`map_lanes`](Self::map_lanes) elsewhere.
    #[must_use]
    #[inline(always)]
    fn lookup16<const SHIFT: u32>(self, table: &[Self::Scalar; 16]) -> Self {
        const { assert!(SHIFT as usize + 4 <= 8 * core::mem::size_of::<Self::Scalar>()) };
        self.map_lanes(|value| table[value.nibble(SHIFT)])
    }

    /// Applies `f` to the lanes widened to `f64` and rounds the result back
    /// to nearest.
    #[must_use]
    fn map_wide<F: WideFn<Self::Wide>>(self, f: &F) -> Self;

    /// Applies `f` to each lane.
    #[must_use]
    fn map_lanes(self, f: impl Fn(Self::Scalar) -> Self::Scalar) -> Self;

    /// Runs `inner` in a function of its own, compiled for this lane type's
    /// target features: a small function whose registers the hot loop has
    /// to itself (inlined into the whole batch driver, its pointers were
    /// spilled and reloaded every chunk).
    #[doc(hidden)]
    fn run_inner<K: InnerLoop>(inner: K);

    /// `self^exponent` in the accurate tier (see [`crate::pow`]): per lane,
    /// within 1 ULP on the domain `x ∈ [0, 1]`, `α ≥ 0`, with that module's
    /// special cases (a NaN base or exponent gives NaN, except `x^0 = 1`).
    #[must_use]
    fn pow_accurate(self, exponent: Self::Scalar) -> Self;

    /// `self^exponent` in the fast tier without its repeated squaring (see
    /// [`crate::pow`]; that path for integral exponents is chosen per batch):
    /// the tables for `f32`, the polynomials for `f64`;
    /// relative error ≤ 1e-5 where the result is ≥ 2^−20, absolute ≤ 1e-11
    /// below, with the same special cases as
    /// [`pow_accurate`](Self::pow_accurate).
    #[must_use]
    fn pow_fast(self, exponent: Self::Scalar) -> Self;
}

/// A batch's inner loop, for [`Lane::run_inner`].
#[doc(hidden)]
pub trait InnerLoop {
    /// The loop.
    fn run(self);
}

/// A function of `f64` lanes for [`Lane::map_wide`].
///
/// A trait rather than a closure because closures do not inherit a
/// backend's `#[target_feature]`s: a closure body is compiled for the
/// baseline target, and the intrinsics in it would become calls.
#[doc(hidden)]
pub trait WideFn<W: Lane<Scalar = f64>> {
    /// The function.
    fn call(&self, wide: W) -> W;
}

/// [`Lane::run_inner`]'s function for the scalar lanes: out of line as the
/// SIMD backends' are. Inlined, every inner loop of a job landed in one
/// function (two of them 1.5 MB of machine code each): the scalar lanes
/// were 4.3 of the library's 12.7 MB (1.8 of 10.2 out of line), and the
/// library's test-profile build took 394 s instead of 335 on two cores.
#[inline(never)]
fn inner_scalar<K: InnerLoop>(inner: K) {
    inner.run();
}

/// Defines `round_int`, `exponent_mantissa` and `scale_pow2` of a scalar lane
/// type through its bits, as the SSE2 backend does per lane.
macro_rules! impl_scalar_lane {
    ($t:ident, $bits:ident, $mant:expr, $bias:expr, $accurate:path, $fast:path) => {
        impl sealed::Sealed for $t {}

        impl Lane for $t {
            type Scalar = $t;
            type Mask = bool;
            type Wide = f64;
            const LANES: usize = 1;
            const FUSES_MUL_ADD: bool = false;

            #[inline(always)]
            fn splat(value: $t) -> Self {
                value
            }
            #[inline(always)]
            fn load(values: &[$t]) -> Self {
                values.first().copied().unwrap_or(0.0)
            }
            #[inline(always)]
            fn store(self, out: &mut [$t]) {
                if let Some(first) = out.first_mut() {
                    *first = self;
                }
            }
            #[inline(always)]
            fn mul_add(a: Self, b: Self, c: Self) -> Self {
                a * b + c
            }
            #[inline(always)]
            fn mul_sub(a: Self, b: Self, c: Self) -> Self {
                a * b - c
            }
            #[inline(always)]
            fn le(self, rhs: Self) -> bool {
                self <= rhs
            }
            #[inline(always)]
            fn lt(self, rhs: Self) -> bool {
                self < rhs
            }
            #[inline(always)]
            fn not_lt(self, rhs: Self) -> bool {
                self.partial_cmp(&rhs) != Some(core::cmp::Ordering::Less)
            }
            #[inline(always)]
            fn not_le(self, rhs: Self) -> bool {
                matches!(
                    self.partial_cmp(&rhs),
                    Some(core::cmp::Ordering::Greater) | None
                )
            }
            #[inline(always)]
            fn square_where(self, mask: bool) -> Self {
                // LLVM speculates a product past a select of scalars (it
                // assumes no one reads the FP flags), so the default's
                // select-then-square became square-then-select in release
                // builds: a flushed tiny base's square was formed, a
                // subnormal (a microcode assist), and so was every later
                // squaring of it. `black_box` hides that the kept value is
                // `+0` for a cleared lane, so no product of it can move
                // above the select. Same bits; one store and load.
                let kept = core::hint::black_box(if mask { self } else { 0.0 });
                kept * kept
            }
            #[inline(always)]
            fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
                if mask {
                    if_true
                } else {
                    if_false
                }
            }
            #[inline(always)]
            fn max0(self) -> Self {
                if 0.0 > self {
                    0.0
                } else {
                    self
                }
            }
            #[inline(always)]
            fn at_least(self, floor: Self) -> Self {
                if floor > self {
                    floor
                } else {
                    self
                }
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                Real::sqrt_real(self)
            }
            #[inline(always)]
            fn round_int(self) -> Self {
                // The SSE2 backend's trick, so both agree bit for bit: adding
                // 1.5·2^(p−1) pushes the fraction bits out, rounding to even.
                let magic: $t = 1.5 * (1u64 << ($mant)) as $t;
                (self + magic) - magic
            }
            #[inline(always)]
            fn exponent_mantissa(self) -> (Self, Self) {
                let bits = self.to_bits();
                let biased = (bits >> $mant) as i64;
                let mantissa =
                    $t::from_bits((bits & ((1 << $mant) - 1)) | (($bias as $bits) << $mant));
                ((biased - $bias) as $t, mantissa)
            }
            #[inline(always)]
            fn scale_pow2(self, k: Self) -> Self {
                let k = k as i64;
                $t::from_bits(self.to_bits().wrapping_add((k as $bits) << $mant))
            }
            #[inline(always)]
            fn map_wide<F: WideFn<f64>>(self, f: &F) -> Self {
                f.call(self as f64) as $t
            }
            #[inline(always)]
            fn map_lanes(self, f: impl Fn($t) -> $t) -> Self {
                f(self)
            }
            #[inline(always)]
            fn run_inner<K: InnerLoop>(inner: K) {
                inner_scalar(inner);
            }
            #[inline(always)]
            fn pow_accurate(self, exponent: $t) -> Self {
                $accurate(self, exponent)
            }
            #[inline(always)]
            fn pow_fast(self, exponent: $t) -> Self {
                $fast(self, exponent)
            }
        }
    };
}

impl_scalar_lane!(
    f32,
    u32,
    23,
    127,
    crate::pow::accurate_f32,
    crate::pow::fast_f32
);
impl_scalar_lane!(
    f64,
    u64,
    52,
    1023,
    crate::pow::accurate_f64,
    crate::pow::fast_f64
);

/// Two lane values side by side, operated on together: a lane type of
/// `2·L::LANES` lanes whose every operation is two independent ones.
///
/// Why: each chunk's `pow` is one long dependency chain (two polynomials
/// and, in the fast tier, table lookups between them), and the out-of-order
/// window holds too few chunks to hide it; executing two chunks'
/// instructions interleaved, op by op, doubles the work in flight. The
/// results are exactly those of `L` lane by lane.
#[derive(Clone, Copy, Debug)]
pub struct Pair<L>(pub L, pub L);

/// The mask of a [`Pair`].
#[derive(Clone, Copy, Debug)]
pub struct PairMask<M>(pub M, pub M);

impl<M: BitOr<Output = M>> BitOr for PairMask<M> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0, self.1 | rhs.1)
    }
}

impl<M: BitAnd<Output = M>> BitAnd for PairMask<M> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        Self(self.0 & rhs.0, self.1 & rhs.1)
    }
}

macro_rules! pair_binop {
    ($tr:ident, $f:ident) => {
        impl<L: Lane> $tr for Pair<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, rhs: Self) -> Self {
                Self(self.0.$f(rhs.0), self.1.$f(rhs.1))
            }
        }
    };
}
pair_binop!(Add, add);
pair_binop!(Sub, sub);
pair_binop!(Mul, mul);
pair_binop!(Div, div);

impl<L: Lane> sealed::Sealed for Pair<L> {}

impl<L: Lane> Lane for Pair<L> {
    type Scalar = L::Scalar;
    type Mask = PairMask<L::Mask>;
    type Wide = L::Wide;
    const LANES: usize = 2 * L::LANES;
    const FUSES_MUL_ADD: bool = L::FUSES_MUL_ADD;
    const MASKED_MUL_ADD: bool = L::MASKED_MUL_ADD;
    const FAST_SCALE_POW2: bool = L::FAST_SCALE_POW2;

    #[inline(always)]
    fn splat(value: Self::Scalar) -> Self {
        let v = L::splat(value);
        Self(v, v)
    }
    #[inline(always)]
    fn load(values: &[Self::Scalar]) -> Self {
        // A short slice: each half as `L` loads it (zeros past the end).
        let high = values.get(L::LANES..).unwrap_or(&[]);
        Self(L::load(values), L::load(high))
    }
    #[inline(always)]
    fn store(self, out: &mut [Self::Scalar]) {
        self.0.store(out);
        if let Some(high) = out.get_mut(L::LANES..) {
            self.1.store(high);
        }
    }
    #[inline(always)]
    fn store_stream(self, out: &mut [Self::Scalar]) {
        self.0.store_stream(out);
        if let Some(high) = out.get_mut(L::LANES..) {
            self.1.store_stream(high);
        }
    }
    #[inline(always)]
    fn stream_fence() {
        L::stream_fence();
    }
    #[inline(always)]
    fn prefetch(values: &[Self::Scalar], offset: usize) {
        L::prefetch(values, offset);
        L::prefetch(values, offset.wrapping_add(L::LANES));
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        Self(L::mul_add(a.0, b.0, c.0), L::mul_add(a.1, b.1, c.1))
    }
    #[inline(always)]
    fn mul_sub(a: Self, b: Self, c: Self) -> Self {
        Self(L::mul_sub(a.0, b.0, c.0), L::mul_sub(a.1, b.1, c.1))
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> Self::Mask {
        PairMask(self.0.le(rhs.0), self.1.le(rhs.1))
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> Self::Mask {
        PairMask(self.0.lt(rhs.0), self.1.lt(rhs.1))
    }
    #[inline(always)]
    fn not_lt(self, rhs: Self) -> Self::Mask {
        PairMask(self.0.not_lt(rhs.0), self.1.not_lt(rhs.1))
    }
    #[inline(always)]
    fn not_le(self, rhs: Self) -> Self::Mask {
        PairMask(self.0.not_le(rhs.0), self.1.not_le(rhs.1))
    }
    #[inline(always)]
    fn not_lt_where(self, rhs: Self, gate: Self::Mask) -> Self::Mask {
        PairMask(
            self.0.not_lt_where(rhs.0, gate.0),
            self.1.not_lt_where(rhs.1, gate.1),
        )
    }
    #[inline(always)]
    fn square_where(self, mask: Self::Mask) -> Self {
        Self(self.0.square_where(mask.0), self.1.square_where(mask.1))
    }
    #[inline(always)]
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self {
        Self(
            L::select(mask.0, if_true.0, if_false.0),
            L::select(mask.1, if_true.1, if_false.1),
        )
    }
    #[inline(always)]
    fn max0(self) -> Self {
        Self(self.0.max0(), self.1.max0())
    }
    #[inline(always)]
    fn at_least(self, floor: Self) -> Self {
        Self(self.0.at_least(floor.0), self.1.at_least(floor.1))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(self.0.sqrt(), self.1.sqrt())
    }
    #[inline(always)]
    fn div_fast(self, divisor: Self) -> Self {
        Self(self.0.div_fast(divisor.0), self.1.div_fast(divisor.1))
    }
    #[inline(always)]
    fn round_int(self) -> Self {
        Self(self.0.round_int(), self.1.round_int())
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        let ((e0, m0), (e1, m1)) = (self.0.exponent_mantissa(), self.1.exponent_mantissa());
        (Self(e0, e1), Self(m0, m1))
    }
    #[inline(always)]
    fn frexp_centered(self) -> (Self, Self) {
        let ((e0, m0), (e1, m1)) = (self.0.frexp_centered(), self.1.frexp_centered());
        (Self(e0, e1), Self(m0, m1))
    }
    #[inline(always)]
    fn scale_pow2(self, k: Self) -> Self {
        Self(self.0.scale_pow2(k.0), self.1.scale_pow2(k.1))
    }
    #[inline(always)]
    fn frexp(self) -> (Self, Self) {
        let ((e0, m0), (e1, m1)) = (self.0.frexp(), self.1.frexp());
        (Self(e0, e1), Self(m0, m1))
    }
    #[inline(always)]
    fn scale_pow2_floor(self, n: Self) -> Self {
        Self(self.0.scale_pow2_floor(n.0), self.1.scale_pow2_floor(n.1))
    }
    #[inline(always)]
    fn lookup16<const SHIFT: u32>(self, table: &[Self::Scalar; 16]) -> Self {
        Self(
            self.0.lookup16::<SHIFT>(table),
            self.1.lookup16::<SHIFT>(table),
        )
    }
    #[inline(always)]
    fn map_wide<F: WideFn<Self::Wide>>(self, f: &F) -> Self {
        Self(self.0.map_wide(f), self.1.map_wide(f))
    }
    #[inline(always)]
    fn map_lanes(self, f: impl Fn(Self::Scalar) -> Self::Scalar) -> Self {
        Self(self.0.map_lanes(&f), self.1.map_lanes(&f))
    }
    #[inline(always)]
    fn run_inner<K: InnerLoop>(inner: K) {
        L::run_inner(inner);
    }
    #[inline(always)]
    fn pow_accurate(self, exponent: Self::Scalar) -> Self {
        // Per half: the f64 work goes through each half's `map_wide`.
        Self(self.0.pow_accurate(exponent), self.1.pow_accurate(exponent))
    }
    #[inline(always)]
    fn pow_fast(self, exponent: Self::Scalar) -> Self {
        // On the pair itself, so that the two halves' polynomials interleave.
        <Self::Scalar as Real>::pow_fast_lanes(self, exponent)
    }
}

/// `values[..N]` as an array; zeros past the end of a shorter slice.
#[inline(always)]
pub(crate) fn lanes_or_zero<T: Real, const N: usize>(values: &[T]) -> [T; N] {
    let mut lanes = [T::ZERO; N];
    match values.get(..N) {
        Some(full) => lanes.copy_from_slice(full),
        None => lanes[..values.len()].copy_from_slice(values),
    }
    lanes
}

/// Writes `lanes` to `out[..N]`, or as many as fit a shorter `out`.
#[inline(always)]
pub(crate) fn store_lanes<T: Copy, const N: usize>(lanes: &[T; N], out: &mut [T]) {
    match out.get_mut(..N) {
        Some(full) => full.copy_from_slice(lanes),
        None => {
            let fit = out.len();
            out.copy_from_slice(&lanes[..fit]);
        }
    }
}

/// The backends' [`Lane::load`] of a slice shorter than the lanes: through a
/// zero-padded buffer. Out of line: it never runs in the kernels.
#[cold]
#[inline(never)]
pub(crate) fn load_short<L: Lane>(values: &[L::Scalar]) -> L {
    L::load(&lanes_or_zero::<L::Scalar, 64>(values))
}

/// The backends' [`Lane::store`] to a slice shorter than the lanes: through a
/// buffer, of which the lanes that fit are copied.
#[cold]
#[inline(never)]
pub(crate) fn store_short<L: Lane>(lanes: L, out: &mut [L::Scalar]) {
    let mut buffer = [<L::Scalar as Real>::ZERO; 64];
    lanes.store(&mut buffer);
    let fit = out.len().min(L::LANES);
    out[..fit].copy_from_slice(&buffer[..fit]);
}
