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
//! - `N·H = (N·L + N·V) / |L + V|` with `|L + V|² = 2 + 2 L·V`.

use crate::lane::Lane;
use crate::pow::PowFn;

/// The cosines `N·L`, `N·V` and `L·V` of one sample (or one per lane).
///
/// For unit vectors every model in the crate is a function of these three
/// alone; [`SoaVec3::cosines`](crate::SoaVec3::cosines) computes them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cosines<L> {
    /// `N·L`.
    pub n_dot_l: L,
    /// `N·V`.
    pub n_dot_v: L,
    /// `L·V`.
    pub l_dot_v: L,
}

/// `R·V = 2(N·L)(N·V) − L·V` (the `2(N·L)` product and the subtraction may fuse).
#[inline(always)]
pub(crate) fn r_dot_v<L: Lane>(c: Cosines<L>) -> L {
    L::mul_add(
        c.n_dot_l + c.n_dot_l,
        c.n_dot_v,
        L::splat(<L::Scalar as crate::Real>::ZERO) - c.l_dot_v,
    )
}

/// `N·H` with `H = normalize(L + V)`; `0` where `L = −V` (no bisector).
#[inline(always)]
pub(crate) fn n_dot_h<L: Lane>(c: Cosines<L>) -> L {
    let zero = L::splat(<L::Scalar as crate::Real>::ZERO);
    let two = L::splat(<L::Scalar as crate::Real>::TWO);
    let h_len2 = L::mul_add(c.l_dot_v, two, two);
    let n_dot_h = (c.n_dot_l + c.n_dot_v) / h_len2.sqrt();
    L::select(h_len2.le(zero), zero, n_dot_h)
}

/// Lambert's diffuse term `k_d·i_d·max(N·L, 0)`, with `kd_id = k_d·i_d`.
#[inline(always)]
pub(crate) fn diffuse<L: Lane>(n_dot_l: L, kd_id: L) -> L {
    kd_id * n_dot_l.max0()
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
    let specular = ks_is * pow.pow(lobe_cos.max0(), alpha);
    L::select(n_dot_l.le(zero), zero, specular)
}

/// Phong's specular term `k_s·i_s·max(R·V, 0)^α`, zero where `N·L ≤ 0`.
#[inline(always)]
pub(crate) fn phong_specular<L: Lane>(
    c: Cosines<L>,
    ks_is: L,
    alpha: L::Scalar,
    pow: impl PowFn<L::Scalar>,
) -> L {
    lobe(c.n_dot_l, r_dot_v(c), ks_is, alpha, pow)
}

/// Blinn-Phong's specular term `k_s·i_s·max(N·H, 0)^α`, zero where `N·L ≤ 0`.
#[inline(always)]
pub(crate) fn blinn_phong_specular<L: Lane>(
    c: Cosines<L>,
    ks_is: L,
    alpha: L::Scalar,
    pow: impl PowFn<L::Scalar>,
) -> L {
    lobe(c.n_dot_l, n_dot_h(c), ks_is, alpha, pow)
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
    let value = L::mul_add(specular, pow.pow(lobe_cos.max0(), exponent), diffuse);
    L::select(c.n_dot_l.le(zero) | c.n_dot_v.le(zero), zero, value)
}
