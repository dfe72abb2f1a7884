//! The shading kernels, written once over a [`Lane`].
//!
//! Every model, scalar or batch, single light or many, goes through these
//! functions. They take the three cosines `N·L`, `N·V`, `L·V` rather than
//! vectors: every model is a function of them alone (for unit vectors), the
//! dot products are shared between terms, and `R·V` and `N·H` come from
//! exact identities instead of building `R` and `H`:
//!
//! - `R·V = (2(N·L)N − L)·V = 2(N·L)(N·V) − L·V`, symmetric in `L` and `V`
//!   bit for bit (so the BRDFs are reciprocal in floating point too);
//! - `N·H = N·(L+V) / |L + V|`, both from the vector `L + V` (see [`Cosines`]).

use crate::lane::Lane;
use crate::pow::PowFn;

/// The dot products every model is a function of, for one sample (or one
/// per lane): `N·L`, `N·V`, `L·V`, and for the half vector `N·(L+V)` and
/// `|L+V|²`.
///
/// For unit vectors the last two equal `N·L + N·V` and `2 + 2 L·V`, but near
/// `L = −V` those forms cancel catastrophically (`N·H` off by `ε/|L+V|²`),
/// so [`from_vectors`](Self::from_vectors) and
/// [`SoaVec3::cosines`](crate::SoaVec3::cosines) compute them from `L + V`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cosines<L> {
    /// `N·L`.
    pub n_dot_l: L,
    /// `N·V`.
    pub n_dot_v: L,
    /// `L·V`.
    pub l_dot_v: L,
    /// `N·(L+V)`.
    pub n_dot_half_sum: L,
    /// `|L+V|²`.
    pub half_sum_len2: L,
}

impl<T: crate::Real> Cosines<T> {
    /// The dot products of one sample's unit vectors.
    ///
    /// Checks nothing: the vectors are taken as they are (NaN propagates
    /// into the dot products it touches, a non-unit vector gives the dot
    /// products of that vector, in IEEE arithmetic).
    #[inline]
    #[must_use]
    pub fn from_vectors<V: crate::Vector3<Scalar = T>>(n: V, l: V, v: V) -> Self {
        let h = l + v;
        Self {
            n_dot_l: n.dot(l),
            n_dot_v: n.dot(v),
            l_dot_v: l.dot(v),
            n_dot_half_sum: n.dot(h),
            half_sum_len2: h.dot(h),
        }
    }

    /// From the three cosines of unit vectors alone, with the identities
    /// `N·(L+V) = N·L + N·V` and `|L+V|² = 2 + 2 L·V` (less accurate near
    /// `L = −V`; see the type's docs). Checks nothing: NaN and out-of-range
    /// cosines are stored as they come.
    #[inline]
    #[must_use]
    pub fn from_dots(n_dot_l: T, n_dot_v: T, l_dot_v: T) -> Self {
        Self {
            n_dot_l,
            n_dot_v,
            l_dot_v,
            n_dot_half_sum: n_dot_l + n_dot_v,
            half_sum_len2: T::TWO + (l_dot_v + l_dot_v),
        }
    }
}

/// `x − x`: `0` for finite `x`, NaN for NaN (or ±∞). Added where a NaN
/// input must show although the formula would hide it (`NaN^0 = 1`, a
/// constant BRDF).
#[inline(always)]
#[allow(clippy::eq_op)]
pub(crate) fn nan_or_zero<L: Lane>(x: L) -> L {
    x - x
}

/// `R·V = 2(N·L)(N·V) − L·V` (the product and the subtraction may fuse;
/// `2(N·L)` is exact).
#[inline(always)]
pub(crate) fn r_dot_v<L: Lane>(c: Cosines<L>) -> L {
    L::mul_sub(c.n_dot_l + c.n_dot_l, c.n_dot_v, c.l_dot_v)
}

/// [`r_dot_v`] from cosines whose `n_dot_l` holds `2(N·L)` (computed as
/// `N·(2L)`: the same bits unless a product or partial sum of `N·L` is
/// subnormal or beyond half the largest finite value): the doubling's
/// addition is gone.
#[inline(always)]
pub(crate) fn r_dot_v_doubled<L: Lane>(doubled: Cosines<L>) -> L {
    L::mul_sub(doubled.n_dot_l, doubled.n_dot_v, doubled.l_dot_v)
}

/// `N·H = N·(L+V) / |L+V|`; `0` where `L = −V` (no bisector).
#[inline(always)]
pub(crate) fn n_dot_h<L: Lane>(c: Cosines<L>) -> L {
    let zero = L::splat(<L::Scalar as crate::Real>::ZERO);
    let n_dot_h = c.n_dot_half_sum / c.half_sum_len2.sqrt();
    L::select(c.half_sum_len2.not_le(zero), n_dot_h, zero)
}

/// Blinn-Phong's lobe base `(N·H)⁺² = N·(L+V)·max(N·(L+V), 0) / |L+V|²`
/// (`−0` where `N·(L+V) < 0`), which the
/// model raises to `α/2` ([`blinn_phong_exponent`]); `0` where `L = −V`.
///
/// One correctly rounded division instead of a square root and a division:
/// the divider's throughput (a `sqrt` and a `div` per register, ~20 cycles
/// on the AVX-512 machine of `BENCHMARKS.md`) was most of what Blinn-Phong
/// cost over Phong. Rounding: `b` is within `2·c⁺·e_s + e_s² + 7u·c⁺²` of
/// `c⁺²` for the error `e_s ≤ 4u` of `N·(L+V)/|L+V|` (the rounded sum and
/// a dot product), `5u` of `|L+V|²` and one rounding each for the square
/// and the quotient. Through `b^(α/2)` that is a relative error of about
/// `α·(4u/c⁺ + 3.5u)`, against `α·9u/c⁺` for `N·H` rounded through the
/// square root (see [`crate::batch`]'s accuracy section).
///
/// `fast` (the fast tier, [`PowFn::fast_tier`]): the quotient is
/// [`Lane::div_fast`] (AVX-512: a reciprocal estimate and one Newton step,
/// within `1.07u` instead of `0.5u`; four operations for the divider's
/// ~9: fast Blinn-Phong, 1 Ki, minimum of repeated calls, 1.27x → 1.16x
/// fast Phong's time), with no test of the divisor. Precondition: the
/// cosines come from [`SoaVec3::cosines_in_tier`](crate::SoaVec3) in the
/// fast tier, whose `|L+V|²` has `MIN_POSITIVE` added (free in its first
/// multiply-add): never below the normal range, so the estimate of its
/// reciprocal never overflows, and `L = −V` gives `0/MIN_POSITIVE = 0`
/// with no select (the compare against the normal range this replaces:
/// 41 → 40 vector operations per register on AVX-512, with no change in
/// time measured, `BENCHMARKS.md`). Where
/// `L` and `V` are opposite to within `2^-63` the quotient is then
/// `(N·(L+V))⁺²/(|L+V|² + 2^-126)`, between 0 and the lobe's base (no
/// representable half vector there; the previous form gave 0). (A fast
/// batch that runs the accurate loop, for a specular power the tables
/// cannot scale, divides as that loop does.)
#[inline(always)]
pub(crate) fn n_dot_h_squared<L: Lane>(c: Cosines<L>, fast: bool) -> L {
    // `s·max(s, 0)`, not `max(s, 0)²`: a sum of `−∞` stays visible (NaN),
    // as the documented outcome of an infinite direction requires.
    let s = c.n_dot_half_sum;
    let square = s * s.max0();
    let len2 = c.half_sum_len2;
    if fast {
        square.div_fast(len2)
    } else {
        let zero = L::splat(<L::Scalar as crate::Real>::ZERO);
        // Kept where `!(|L+V|² ≤ 0)` (NaN too).
        L::select(len2.not_le(zero), square / len2, zero)
    }
}

/// Phong's lobe base for the glossy models' table: [`r_dot_v`] (no
/// tier-dependent step).
#[inline(always)]
pub(crate) fn r_dot_v_lobe<L: Lane>(c: Cosines<L>, _fast: bool) -> L {
    r_dot_v(c)
}

/// [`r_dot_v_doubled`] for the glossy models' table.
#[inline(always)]
pub(crate) fn r_dot_v_doubled_lobe<L: Lane>(doubled: Cosines<L>, _fast: bool) -> L {
    r_dot_v_doubled(doubled)
}

/// The exponent of Phong's lobe base `R·V`: `α` itself.
#[inline(always)]
pub(crate) fn phong_exponent<T: crate::Real>(alpha: T) -> T {
    alpha
}

/// The exponent of Blinn-Phong's lobe base `(N·H)²`: `α/2` (exact for
/// normal `α`). The smallest subnormal `α` keeps itself rather than
/// halving to 0: `0^0 = 1` where `0^α = 0` (any `x > 0` gives 1 with either
/// exponent that small).
#[inline(always)]
pub(crate) fn blinn_phong_exponent<T: crate::Real>(alpha: T) -> T {
    let half = alpha * T::HALF;
    if half == T::ZERO && alpha > T::ZERO {
        alpha
    } else {
        half
    }
}

/// Lambert's diffuse term `k_d·i_d·max(N·L, 0)`, with `kd_id = k_d·i_d`.
#[inline(always)]
pub(crate) fn diffuse<L: Lane>(n_dot_l: L, kd_id: L) -> L {
    kd_id * n_dot_l.max0()
}

/// Lambert's total for a light that is the same for every sample:
/// `max(I_a + N·(k_d·i_d·L), I_a)`, with `scaled_light = k_d·i_d·L`
/// multiplied out once per batch.
///
/// Equal to `I_a + k_d·i_d·max(N·L, 0)` for `k_d·i_d ≥ 0` in exact
/// arithmetic, in four operations instead of five: the ambient term seeds
/// the dot product's chain of multiply-adds, and the clamp of `N·L` at 0
/// becomes one max against `I_a` (the sum in the operand whose NaN
/// propagates). The rounding differs: the partial sums include `I_a`, so
/// the error is within `γ₃·(I_a + k_d·i_d·Σ|Nᵢ·Lᵢ|)` plus `u·k_d·i_d·Σ|Nᵢ·Lᵢ|`
/// for the scaled light (a few ULP of the result), where the other form's
/// is about `u·I_a` plus `γ₃` of the diffuse term.
#[inline(always)]
pub(crate) fn diffuse_total_prescaled<L: Lane>(
    n: crate::SoaVec3<L>,
    scaled_light: crate::SoaVec3<L>,
    ambient: L,
) -> L {
    let sum = L::mul_add(n.x, scaled_light.x, ambient);
    let sum = L::mul_add(n.y, scaled_light.y, sum);
    L::mul_add(n.z, scaled_light.z, sum).at_least(ambient)
}

/// `k_d·i_d·max(N·L, 0) + addend`, the product and sum fusable.
#[inline(always)]
pub(crate) fn diffuse_plus<L: Lane>(n_dot_l: L, kd_id: L, addend: L) -> L {
    L::mul_add(kd_id, n_dot_l.max0(), addend)
}

/// `max(cos, 0)^α`, NaN for a NaN cosine: `pow` gives NaN itself for
/// `α > 0` (and `(+∞)^α = +∞`); for `α = 0`, where `pow` gives 1, `x − x` is
/// added, so a NaN or infinite cosine gives NaN. A branch on the batch's
/// `α`, not two operations per register.
#[inline(always)]
fn lobe_power<L: Lane>(x: L, alpha: L::Scalar, pow: impl PowFn<L::Scalar>) -> L {
    if pow.exponent_is_zero(alpha) {
        // `x^0 = 1` would hide a NaN or infinite cosine.
        pow.pow(x, alpha) + nan_or_zero(x)
    } else {
        pow.pow(x, alpha)
    }
}

/// A specular lobe `ks_is·max(cos, 0)^α`, zero where `N·L ≤ 0` (no highlight
/// on the side facing away from the light). NaN cosines give NaN.
#[inline(always)]
pub(crate) fn lobe<L: Lane>(
    n_dot_l: L,
    lobe_cos: L,
    ks_is: L,
    alpha: L::Scalar,
    pow: impl PowFn<L::Scalar>,
) -> L {
    let zero = L::splat(<L::Scalar as crate::Real>::ZERO);
    let specular = ks_is * lobe_power(lobe_cos.max0(), alpha, pow);
    L::select(n_dot_l.le(zero), zero, specular)
}

/// One light's total for a glossy model, `I_a + k_d·i_d·max(N·L, 0) +
/// k_s·i_s·max(cos, 0)^α`, the lobe `0` where `N·L ≤ 0`. NaN cosines give
/// NaN.
///
/// Preconditions: `kd_id` and `ks_is` are finite (the models' scaled
/// powers saturate), and `ambient` is not `−0` (the driver adds `+0`).
/// Then the two forms below give the same bits, on every backend.
///
/// Both terms are gated by one mask, `lit = !(N·L ≤ 0)` (true for a NaN
/// `N·L`, so that it reaches the sum and shows), and the lobe's gate is
/// folded into the compare `pow` makes anyway ([`PowFn::pow_gated`]): the
/// sum is one multiply-add with no select after it, which a finite
/// `ks_is` allows (`ks_is·0 = 0` where the lobe is gated off). Where a
/// select after a multiply-add is free (AVX-512's merge masking), the
/// diffuse term is `select(lit, k_d·i_d·N·L + I_a, I_a)` instead of a
/// clamp and a multiply-add: equal, since `k_d·i_d·(±0) + I_a = I_a` for a
/// finite `k_d·i_d` and `I_a ≠ −0`. Counted on AVX-512, besides `pow`
/// and the lobe cosine's clamp (which the tables keep unless
/// `lobe_cos_nonnegative`, and the repeated squaring does not need): 3 operations (a compare and two multiply-adds)
/// against 4 before (the clamp of `N·L`, a compare, two multiply-adds, one
/// of them merge-masked), and `pow`'s own select is gone into its compare.
///
/// `lobe_cos_nonnegative`: the lobe's base is never below 0 (`≥ 0`, `−0`
/// or NaN), so `pow` may skip its clamp ([`PowFn::pow_gated_nonnegative`]).
///
/// `n_dot_l` may hold `2(N·L)` with `kd_id` halved (the doubled loop of
/// one uniform light, `ShadingModel::light_total_doubled_with`): the
/// kernel reads `N·L` only through its sign and that product.
///
/// Zeros: with `I_a = −0` and `k_d·i_d = k_s·i_s = −0` (coefficients of
/// `−0`, which the constructors accept) a lit sample gives `+0` here where
/// the scalar API's sum gives `−0`; every other result is the scalar
/// formula's, bit for bit where the lanes do not fuse.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn glossy_total<L: Lane>(
    n_dot_l: L,
    lobe_cos: L,
    kd_id: L,
    ks_is: L,
    alpha: L::Scalar,
    pow: impl PowFn<L::Scalar>,
    ambient: L,
    lobe_cos_nonnegative: bool,
) -> L {
    let zero = L::splat(<L::Scalar as crate::Real>::ZERO);
    let lit = n_dot_l.not_le(zero);
    let diffuse = if L::MASKED_MUL_ADD {
        L::select(lit, L::mul_add(kd_id, n_dot_l, ambient), ambient)
    } else {
        diffuse_plus(n_dot_l, kd_id, ambient)
    };
    if pow.exponent_is_zero(alpha) {
        // `x^0 = 1` would hide a NaN or infinite cosine.
        let lobe = L::select(lit, lobe_power(lobe_cos.max0(), alpha, pow), zero);
        L::mul_add(ks_is, lobe, diffuse)
    } else {
        pow.gated_lobe_plus(lobe_cos, alpha, lit, lobe_cos_nonnegative, ks_is, diffuse)
    }
}

/// A BRDF `diffuse + specular·max(cos, 0)^n` (no cosine factor), zero unless
/// both `L` and `V` are above the surface. NaN cosines give NaN.
#[inline(always)]
pub(crate) fn brdf<L: Lane>(
    c: Cosines<L>,
    lobe_cos: L,
    diffuse: L,
    specular: L,
    exponent: L::Scalar,
    pow: impl PowFn<L::Scalar>,
) -> L {
    let zero = L::splat(<L::Scalar as crate::Real>::ZERO);
    let value = L::mul_add(
        specular,
        lobe_power(lobe_cos.max0(), exponent, pow),
        diffuse,
    );
    L::select(c.n_dot_l.le(zero) | c.n_dot_v.le(zero), zero, value)
}
