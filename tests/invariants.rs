//! Property tests of the crate's invariants, in `f32` and `f64`.
//!
//! Every expected value comes from a closed form or from the independent
//! `f64` reference in `common` (explicit `R = 2(N·L)N − L` and `H =
//! normalize(L + V)`), never from the code under test. Every tolerance is
//! derived from the rounding model stated in `common` (one rounding per
//! operation, `powf` within 1 ULP, `γ₃` per dot product) and the derivation
//! sits next to the assertion. The inputs are `f32`/`f64` vectors normalized
//! by glam, so they are unit only to within a few ULP; where an invariant
//! holds only for exactly unit vectors, the bound includes the inputs'
//! measured deviation from unit length.
//!
//! The runs use proptest's default configuration, so `PROPTEST_CASES`
//! raises the number of cases. The tests that report statistics (maximum
//! errors observed) print them; see them with `--nocapture`.

mod common;

use core::cell::Cell;
use core::f64::consts::{FRAC_1_PI, PI, TAU};

use common::*;
use glam::DVec3;
use proptest::prelude::*;
use shading::{
    half_vector, reflect, reflect_incident, BlinnPhongBrdf, BlinnPhongNormalization, Brdf,
    ColoredLight, EnergyPolicy, Error, Lambert, LambertBrdf, Light, ModifiedPhongBrdf, Phong,
    SurfaceColor, Vector3,
};

/// Instantiates `check::<f32>` and `check::<f64>` as two proptest tests in
/// a module `name`.
macro_rules! in_both {
    ($($(#[$meta:meta])* $name:ident: $strategy:expr => $check:ident;)*) => {$(
        $(#[$meta])*
        mod $name {
            use super::*;
            proptest! {
                #[test]
                fn single(c in $strategy) { $check::<f32>(&c)?; }
                #[test]
                fn double(c in $strategy) { $check::<f64>(&c)?; }
            }
        }
    )*};
}

/// The running maximum of a statistic, for the reports.
struct Max(Cell<f64>);

impl Max {
    fn new() -> Self {
        Max(Cell::new(0.0))
    }
    fn record(&self, x: f64) {
        if x > self.0.get() || x.is_nan() {
            self.0.set(x);
        }
    }
    fn get(&self) -> f64 {
        self.0.get()
    }
}

/// The bits of each component, widened (keeps the sign of zero).
fn bits<T: Scalar>(v: T::Vec3) -> [u64; 3] {
    v.to_array().map(|x| x.to_f64().to_bits())
}

/// `x·y` rounded in `T`, widened: a coefficient product as the code forms it.
fn product<T: Scalar>(x: f64, y: f64) -> f64 {
    (T::from_f64(x) * T::from_f64(y)).to_f64()
}

// ===========================================================================
// Angle invariants
// ===========================================================================

/// A bound on `|R̂ − R|` for `reflect(l, n)` computed with unit roundoff `u`
/// as `R̂ᵢ = fl(fl(nᵢ·2â) − lᵢ)` (the doubling is exact): with `|â − a| ≤
/// e_a = γ₃Σ|nᵢlᵢ|`, `R̂ − R` is `2(â − a)N` plus the product roundings
/// (`≤ 2u|â||N|` as a vector) plus the difference roundings (`≤ u|R̂|`).
fn reflect_error(u: f64, n: DVec3, l: DVec3, r_hat: DVec3) -> f64 {
    let e_a = gamma(3.0, u) * n.abs().dot(l.abs());
    let a = n.dot(l).abs() + e_a;
    (2.0 * e_a * n.length() + 2.0 * u * a * n.length() + u * r_hat.length()) * (1.0 + 8.0 * U64)
}

fn check_reflect<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let (n, l, _) = c.vectors::<T>();
    let r = reflect(l, n);
    let (nd, ld, rd) = (T::exact(n), T::exact(l), T::exact(r));
    let a = nd.dot(ld);
    // The reference is built with the same operations in f64, so it is
    // within `reflect_error(u₆₄)` of the exact R; the code within `e_code`.
    let r_ref = 2.0 * a * nd - ld;
    let e_code = reflect_error(T::U, nd, ld, rd);
    let e = e_code + reflect_error(U64, nd, ld, r_ref);
    let slack = f64_slack(nd.length().max(ld.length()).max(1.0));
    // How far N is from unit length: the identities below hold exactly only
    // for |N| = 1, and each bound adds the exact effect of |N|² − 1.
    let n2m1 = (nd.length_squared() - 1.0).abs();

    prop_assert!((rd - r_ref).length() <= e + slack, "R = {rd} vs {r_ref}");
    // |R| = |L|: |R|² = |L|² + 4a²(|N|² − 1) exactly, so ||R| − |L|| ≤ 4a²·n2m1/|L|.
    let len_dev = 4.0 * a * a * n2m1 / ld.length();
    prop_assert!(
        (rd.length() - ld.length()).abs() <= e_code + len_dev + slack,
        "|R| = {} vs |L| = {}",
        rd.length(),
        ld.length()
    );
    // R·N = L·N: R·N = a(2|N|² − 1) = a + 2a(|N|² − 1).
    prop_assert!(
        (rd.dot(nd) - a).abs() <= e_code * nd.length() + 2.0 * a.abs() * n2m1 + slack,
        "R·N = {} vs L·N = {a}",
        rd.dot(nd)
    );
    // Coplanar: R ∈ span(N, L), so R̂·(L × N) = (R̂ − R)·(L × N).
    let normal_of_plane = ld.cross(nd);
    prop_assert!(
        rd.dot(normal_of_plane).abs() <= e_code * normal_of_plane.length() + slack,
        "triple product {}",
        rd.dot(normal_of_plane)
    );
    // R + L = 2aN, so (R̂ + L) × N = (R̂ − R) × N.
    prop_assert!(
        (rd + ld).cross(nd).length() <= e_code * nd.length() + slack,
        "(R + L) × N = {}",
        (rd + ld).cross(nd)
    );
    // reflect(reflect(L)) = L: the exact reflection x ↦ 2(N·x)N − x has norm
    // ≤ 1 + 2·n2m1 and maps R to L + 4a(|N|² − 1)N; the second reflection
    // rounds as any other.
    let r2 = T::exact(reflect(r, n));
    let e2 = reflect_error(T::U, nd, rd, r2);
    let bound = e2 + (1.0 + 2.0 * n2m1) * e_code + 4.0 * a.abs() * n2m1 * nd.length() + slack;
    prop_assert!(
        (r2 - ld).length() <= bound,
        "reflect(reflect(L)) = {r2} vs L = {ld}"
    );
    Ok(())
}

fn check_reflect_incident<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let (n, l, _) = c.vectors::<T>();
    let r = reflect(l, n);
    // Bit for bit: `reflect_incident(−l, n)` computes `−l − n·(2(n·(−l)))`;
    // negation is exact and every rounding is symmetric, so each component
    // is `fl(−lᵢ + fl(nᵢ·2â))`, the same IEEE sum as `fl(fl(nᵢ·2â) − lᵢ)`.
    prop_assert_eq!(bits::<T>(reflect_incident(-l, n)), bits::<T>(r));
    // glam's `(−l).reflect(n)` is the same formula; whatever its operation
    // order, each result is within `reflect_error` of the exact R.
    let g = T::glam_reflect(-l, n);
    let (nd, ld) = (T::exact(n), T::exact(l));
    let bound = reflect_error(T::U, nd, ld, T::exact(r)) + reflect_error(T::U, nd, ld, T::exact(g));
    prop_assert!(
        (T::exact(g) - T::exact(r)).length() <= bound + f64_slack(1.0),
        "glam {:?} vs {:?}",
        g,
        r
    );
    Ok(())
}

fn check_half_vector<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let (_, l, v) = c.vectors::<T>();
    let h = half_vector(l, v);
    let (ld, vd, hd) = (T::exact(l), T::exact(v), T::exact(h));
    let s = ld + vd;
    let len = s.length();
    if len == 0.0 {
        // L = −V: no bisector; documented NaN.
        prop_assert!(hd.is_nan());
        return Ok(());
    }
    let h_ref = s / len;
    // |Ĥ − H| ≤ 6.5u: the rounded sum Ŝ is within u|S| of S (relative to
    // each component's result), which turns the direction by ≤ 2u; the
    // length (γ₃/2 + u), its reciprocal (u) and the product (u) scale each
    // component by 1 ± 4.5u. The f64 reference rounds the same way (6.5u₆₄).
    let e = 6.5 * (T::U + U64) * (1.0 + 16.0 * T::U);
    let slack = f64_slack(1.0);
    prop_assert!((hd - h_ref).length() <= e + slack, "H = {hd} vs {h_ref}");
    // H bisects L and V: H·L − H·V = H·(L − V) = (|L|² − |V|²)/|L + V| exactly.
    // Plus this reference's own rounding of that term (the two squared
    // lengths, their difference, the quotient), which near L = −V is as
    // large as the term itself.
    let asymmetry = (ld.length_squared() - vd.length_squared()).abs() / len
        + 4.0 * U64 * (ld.length_squared() + vd.length_squared()) / len;
    prop_assert!(
        (hd.dot(ld) - hd.dot(vd)).abs() <= e * (ld - vd).length() + asymmetry + slack,
        "H·L = {} vs H·V = {}",
        hd.dot(ld),
        hd.dot(vd)
    );
    // H lies in the plane of L and V.
    let plane = ld.cross(vd);
    prop_assert!(
        hd.dot(plane).abs() <= e * plane.length() + slack,
        "H·(L × V) = {}",
        hd.dot(plane)
    );
    Ok(())
}

in_both! {
    reflect_is_an_isometric_coplanar_involution: case() => check_reflect;
    reflect_incident_matches_reflect_and_glam: case() => check_reflect_incident;
    half_vector_bisects_l_and_v: case() => check_half_vector;
}

/// The a-priori bound on how much one rotation by glam's quaternion changes
/// a cosine between two of the (rounded) rotated inputs, in units of `u`:
/// `q·v = v(w² − |b|²) + 2(v·b)b + 2w(b × v)` rounds to within about `24u|v|`
/// per vector (three products, a dot, a cross, two sums), the rounded `q`
/// has `||q|² − 1| ≤ 7u` (axis normalization and `sin`/`cos` within 1 ULP),
/// which scales each cosine by `|q|⁴`: `2·24√3 + 4·7 ≈ 111`. The test checks
/// this bound on every case before using it.
const ROTATION_COSINE_ULPS: f64 = 128.0;

#[derive(Clone, Copy, Debug)]
struct RotationCase {
    case: Case,
    axis: DVec3,
    angle: f64,
    brdf: BrdfParams,
}

fn rotation_case() -> impl Strategy<Value = RotationCase> {
    (case(), unit_dvec3(), 0.0..TAU, brdf_params()).prop_map(|(case, axis, angle, brdf)| {
        RotationCase {
            case,
            axis,
            angle,
            brdf,
        }
    })
}

/// Rotating `N`, `L`, `V` by one rotation changes no model's value beyond
/// rounding: both the original and the rotated evaluation must lie in the
/// interval of values a rounded evaluation may return for the original
/// cosines, each perturbed by the rotation's `ROTATION_COSINE_ULPS·u`. The
/// tolerance is that interval's width: `≈ ε·I` plus the lobe's sensitivity
/// `k_s i_s α c^(α−1)·δ`, and both branches where the rounding may flip the
/// sign of `N·L` (or `N·V` for a BRDF), a discontinuity of the models.
fn check_rotation<T: Scalar>(
    c: &RotationCase,
    cos_ulps: &Max,
    change: &Max,
) -> Result<(), TestCaseError> {
    let (n, l, v) = c.case.vectors::<T>();
    let rot = |x: T::Vec3| T::rotate(c.axis, c.angle, x);
    let (n2, l2, v2) = (rot(n), rot(l), rot(v));
    let g = Geometry::of::<T>(n, l, v);
    let g2 = Geometry::of::<T>(n2, l2, v2);
    let d_rot = ROTATION_COSINE_ULPS * T::U;
    for (x, y, x2, y2) in [
        (g.n, g.l, g2.n, g2.l),
        (g.n, g.v, g2.n, g2.v),
        (g.l, g.v, g2.l, g2.v),
    ] {
        let d = (x2.dot(y2) - x.dot(y)).abs();
        cos_ulps.record(d / T::U);
        prop_assert!(d <= d_rot, "a rotation changed a cosine by {} u", d / T::U);
    }
    let p = c.case.p.rounded::<T>();
    // The statistic is kept for the well-conditioned cases only: no sign of
    // N·L or N·V within reach of the perturbation, α = 0 or α ≥ 1, and
    // |L + V|² ≥ 1/4.
    let cos = Cosines::new::<T>(&g, d_rot);
    let sure = |d: Dot| d.surely_positive() || d.surely_non_positive();
    let well = sure(cos.nl)
        && sure(cos.nv)
        && (g.l + g.v).length_squared() >= 0.25
        && (p.shininess == 0.0 || p.shininess >= 1.0)
        && (c.brdf.exponent == 0.0 || c.brdf.exponent >= 1.0);
    for model in MODELS {
        let allowed = allowed_terms::<T>(model, &p, &g, d_rot).total;
        let i1 = eval_terms::<T>(model, &p, n, l, v).total().to_f64();
        let i2 = eval_terms::<T>(model, &p, n2, l2, v2).total().to_f64();
        if well {
            change.record((i2 - i1).abs() / (T::eps() * i1.abs().max(1.0) * (1.0 + p.shininess)));
        }
        prop_assert!(
            allowed.contains(i1) && allowed.contains(i2),
            "{model:?}: I = {i1}, rotated {i2}, allowed {allowed:?}"
        );
    }
    let bp = c.brdf.rounded::<T>();
    let brdf = AnyBrdf::<T>::new(&bp);
    let allowed = allowed_brdf::<T>(&bp, &g, d_rot);
    let f1 = brdf.eval(n, l, v).to_f64();
    let f2 = brdf.eval(n2, l2, v2).to_f64();
    if well {
        change.record((f2 - f1).abs() / (T::eps() * f1.abs().max(1.0) * (1.0 + bp.exponent)));
    }
    prop_assert!(
        allowed.contains(f1) && allowed.contains(f2),
        "{:?}: f = {f1}, rotated {f2}, allowed {allowed:?}",
        bp.form
    );
    Ok(())
}

fn run_rotation<T: Scalar>(name: &str) {
    let (cos_ulps, change) = (Max::new(), Max::new());
    common::runner(file!())
        .run(&rotation_case(), |c| {
            check_rotation::<T>(&c, &cos_ulps, &change)
        })
        .unwrap();
    println!(
        "rotation invariance ({name}): max cosine change {:.1} u (bound {ROTATION_COSINE_ULPS}), \
         max value change (well-conditioned cases) {:.2} ε·max(|value|, 1)·(1 + α)",
        cos_ulps.get(),
        change.get()
    );
}

#[test]
fn rotation_changes_no_model_value_f32() {
    run_rotation::<f32>("f32");
}

#[test]
fn rotation_changes_no_model_value_f64() {
    run_rotation::<f64>("f64");
}

// ===========================================================================
// Energy invariants
// ===========================================================================

/// The BRDF parameters derived from a case's intensity parameters.
fn brdf_of(p: &Params, form: BrdfForm) -> BrdfParams {
    BrdfParams {
        k_d: p.k_d,
        k_s: p.k_s,
        exponent: p.shininess,
        form,
    }
}

fn check_terms_non_negative<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let (n, l, v) = c.vectors::<T>();
    for model in MODELS {
        let t = eval_terms::<T>(model, &c.p, n, l, v);
        for (name, x) in [
            ("ambient", t.ambient),
            ("diffuse", t.diffuse),
            ("specular", t.specular),
        ] {
            prop_assert!(x >= T::ZERO && x.is_finite(), "{model:?} {name} = {x}");
        }
    }
    for form in BRDF_FORMS {
        let f = eval_brdf::<T>(&brdf_of(&c.p, form), n, l, v);
        prop_assert!(f >= T::ZERO && f.is_finite(), "{form:?} f = {f}");
    }
    Ok(())
}

/// Lambert's term is at most `k_d·i_d`, its value at `L = N`: the computed
/// `N·L` is at most `|N||L|(1 + γ₃)` and the product rounds once, while at
/// `L = N` the computed `N·N` is at least `|N|²(1 − γ₃)`.
fn check_lambert_bounded<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let (n, l, v) = c.vectors::<T>();
    let p = c.p.rounded::<T>();
    let kd_id = product::<T>(p.k_d, p.i_d);
    let d = eval_terms::<T>(Model::Lambert, &p, n, l, v)
        .diffuse
        .to_f64();
    let at_normal = eval_terms::<T>(Model::Lambert, &p, n, n, v)
        .diffuse
        .to_f64();
    let (nl, ll) = (T::exact(n).length(), T::exact(l).length());
    let (g3, u) = (gamma(3.0, T::U), T::U);
    prop_assert!(
        d <= kd_id * nl * ll * (1.0 + g3) * (1.0 + u) * (1.0 + 4.0 * U64) + T::TINY,
        "diffuse {d} > k_d·i_d = {kd_id}"
    );
    let ratio = (ll / nl) * (1.0 + g3) / (1.0 - g3) * (1.0 + u) / (1.0 - u) * (1.0 + 8.0 * U64);
    prop_assert!(
        d <= at_normal * ratio + 2.0 * T::TINY,
        "diffuse {d} > its value at L = N, {at_normal}"
    );
    Ok(())
}

/// The lobe is at most `k_s·i_s·(c_max + δ)^α` (1 ULP for `powf`, one
/// rounding each for `k_s·i_s` and the product), where `c_max` bounds the
/// exact lobe cosine and `δ` its rounding: for Phong `c_max = |R||V|` and
/// `δ` = [`phong_lobe_error`] (≈ 10ε); for Blinn-Phong `c_max = |N|` and
/// `δ = 16u·m²`, the rounding of an explicit `N·normalize(L + V)` (6.5u for
/// `H`, `γ₃` for the dot product): a few ULP, as for Phong.
fn specular_bound<T: Scalar>(model: Model, p: &Params, g: &Geometry) -> f64 {
    let m = g.max_norm();
    let (c_max, delta) = match model {
        Model::Phong => (
            g.r().length() * g.v.length(),
            phong_lobe_error(T::U, m) + f64_slack(m),
        ),
        _ => (g.n.length(), 16.0 * T::U * m * m),
    };
    let ks_is = product::<T>(p.k_s, p.i_s);
    ks_is
        * lobe_pow(c_max + delta, p.shininess)
        * (1.0 + T::eps())
        * (1.0 + T::U).powi(2)
        * (1.0 + 8.0 * U64)
        + 2.0 * T::TINY
}

fn check_specular_bounded<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let (n, l, v) = c.vectors::<T>();
    let p = c.p.rounded::<T>();
    let g = Geometry::of::<T>(n, l, v);
    for model in [Model::Phong, Model::BlinnPhong] {
        let s = eval_terms::<T>(model, &p, n, l, v).specular.to_f64();
        let bound = specular_bound::<T>(model, &p, &g);
        prop_assert!(s <= bound, "{model:?} specular {s} > {bound}");
    }
    Ok(())
}

in_both! {
    every_term_is_non_negative_and_finite: case() => check_terms_non_negative;
    lambert_is_at_most_kd_id_and_largest_at_the_normal: case() => check_lambert_bounded;
    specular_is_at_most_ks_is: case() => check_specular_bounded;
}

/// With exactly unit inputs (the axes) the peaks are exact: `N·N = 1`,
/// `R = N`, `R·V = 2·1·1 − 1 = 1`, `N·H = 2/sqrt(4) = 1`, `pow(1, α) = 1`.
#[test]
fn peaks_are_exact_on_the_axes() {
    fn check<T: Scalar>() {
        let p = Params {
            k_a: 0.25,
            k_d: 0.6,
            k_s: 0.7,
            shininess: 37.5,
            ambient: 0.5,
            i_d: 1.5,
            i_s: 3.0,
        };
        let axes = [
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            -DVec3::X,
            -DVec3::Y,
            -DVec3::Z,
        ];
        for axis in axes {
            let a = T::vec(axis);
            let kd_id = T::from_f64(p.k_d) * T::from_f64(p.i_d);
            let ks_is = T::from_f64(p.k_s) * T::from_f64(p.i_s);
            assert_eq!(eval_terms::<T>(Model::Lambert, &p, a, a, a).diffuse, kd_id);
            for model in [Model::Phong, Model::BlinnPhong] {
                let t = eval_terms::<T>(model, &p, a, a, a);
                assert_eq!(t.diffuse, kd_id, "{model:?}");
                assert_eq!(t.specular, ks_is, "{model:?}");
            }
        }
    }
    check::<f32>();
    check::<f64>();
}

/// `V` in the mirror direction of `L` (built in f64 from the rounded
/// inputs, normalized, then rounded): there `R·V ≈ 1` and `H ≈ N`.
fn mirror<T: Scalar>(n: T::Vec3, l: T::Vec3) -> T::Vec3 {
    let (nd, ld) = (T::exact(n), T::exact(l));
    T::unit((2.0 * nd.dot(ld) * nd - ld).normalize())
}

/// At the mirror direction the highlight is `k_s·i_s` to within the
/// interval of [`allowed_terms`] (≈ `(2ε + α·δ)·k_s i_s` with `δ` the
/// lobe cosine's rounding plus the inputs' deviation from unit length).
fn check_mirror_peak<T: Scalar>(
    c: &Case,
    phong_ulps: &Max,
    blinn_ulps: &Max,
) -> Result<(), TestCaseError> {
    let (n, mut l, _) = c.vectors::<T>();
    if T::exact(n).dot(T::exact(l)) < 0.0 {
        l = -l;
    }
    let v = mirror::<T>(n, l);
    let g = Geometry::of::<T>(n, l, v);
    if !Dot::new::<T>(g.n, g.l, 0.0).surely_positive() {
        return Ok(()); // grazing within rounding: no peak defined
    }
    let p = c.p.rounded::<T>();
    let ks_is = product::<T>(p.k_s, p.i_s);
    for (model, ulps) in [(Model::Phong, phong_ulps), (Model::BlinnPhong, blinn_ulps)] {
        let s = eval_terms::<T>(model, &p, n, l, v).specular.to_f64();
        let allowed = allowed_terms::<T>(model, &p, &g, 0.0).specular;
        if ks_is > 0.0 {
            ulps.record((s - ks_is).abs() / (ks_is * T::eps()) / (1.0 + p.shininess));
        }
        prop_assert!(
            allowed.contains(s),
            "{model:?} at the mirror: {s} vs k_s·i_s = {ks_is}, allowed {allowed:?}"
        );
    }
    // Within ULPs for Phong: the computed R·V is within `k = |R·V − 1| +
    // δ` of 1 (`δ` = `phong_lobe_error`, ≈ 10ε; the first term is the
    // rounded V's distance from R, O(u²), and the inputs' deviation from
    // unit length), so `I_s/(k_s i_s) ∈ [(1 − k)^α(1 − ε)(1 − u)², (1 +
    // k)^α(1 + ε)(1 + u)²]`: `(2 + α·δ/ε)` ULP to first order. (Blinn-Phong
    // at `H = N` is checked in the small-sum tests.)
    let s = eval_terms::<T>(Model::Phong, &p, n, l, v).specular.to_f64();
    let k = (g.r_dot_v() - 1.0).abs() + phong_lobe_error(T::U, g.max_norm()) + f64_slack(1.0);
    let (u, e, alpha) = (T::U, T::eps(), p.shininess);
    let hi = ks_is * lobe_pow(1.0 + k, alpha) * (1.0 + e) * (1.0 + u).powi(2) + T::TINY;
    let lo = ks_is * lobe_pow(1.0 - k, alpha) * (1.0 - e) * (1.0 - u).powi(2) - T::TINY;
    prop_assert!(
        lo <= s && s <= hi,
        "Phong at the mirror: {s} not in [{lo}, {hi}]"
    );
    Ok(())
}

fn run_mirror<T: Scalar>(name: &str) {
    let (phong, blinn) = (Max::new(), Max::new());
    common::runner(file!())
        .run(&case(), |c| check_mirror_peak::<T>(&c, &phong, &blinn))
        .unwrap();
    println!(
        "peak at R = V ({name}): max |I_s − k_s i_s| = {:.2}·(1 + α) ULP (Phong), \
         {:.2}·(1 + α) ULP (Blinn-Phong, H = N)",
        phong.get(),
        blinn.get()
    );
}

#[test]
fn specular_peak_is_ks_is_at_the_mirror_direction_f32() {
    run_mirror::<f32>("f32");
}

#[test]
fn specular_peak_is_ks_is_at_the_mirror_direction_f64() {
    run_mirror::<f64>("f64");
}

/// Where `|L + V|` is small, Blinn-Phong's `N·H` must stay within a few ULP
/// of `|N|` like Phong's `R·V`, so that the highlight stays `≤ k_s·i_s`
/// ([`specular_bound`]) and finite: a grazing light seen in the mirror
/// direction (the sunset-on-water highlight, where `N·V = N·L > 0`, so the
/// BRDFs are live too), and `V ≈ −L`.
#[derive(Clone, Copy, Debug)]
struct SmallSumCase {
    n: DVec3,
    azimuth: f64,
    n_dot_l: f64,
    antiparallel: bool,
    offset_axis: DVec3,
    offset: f64,
    p: Params,
}

fn small_sum_case() -> impl Strategy<Value = SmallSumCase> {
    (
        unit_dvec3(),
        0.0..TAU,
        prop_oneof![1e-4..1e-2f64, 1e-2..0.3f64],
        any::<bool>(),
        unit_dvec3(),
        prop_oneof![Just(0.0), 1e-7..1e-2f64],
        params(),
    )
        .prop_map(
            |(n, azimuth, n_dot_l, antiparallel, offset_axis, offset, p)| SmallSumCase {
                n,
                azimuth,
                n_dot_l,
                antiparallel,
                offset_axis,
                offset,
                p,
            },
        )
}

fn check_small_sum<T: Scalar>(c: &SmallSumCase) -> Result<(), TestCaseError> {
    // L at N·L = n_dot_l; V its mirror (or −L), turned by `offset`.
    let t = c.n.any_orthonormal_vector();
    let tangent = rotate_d(c.n, c.azimuth, t);
    let s = (1.0 - c.n_dot_l * c.n_dot_l).sqrt();
    let l64 = c.n * c.n_dot_l + tangent * s;
    let v64 = if c.antiparallel {
        -l64
    } else {
        c.n * c.n_dot_l - tangent * s
    };
    let (n, l, v) = (
        T::unit(c.n),
        T::unit(l64),
        T::unit(rotate_d(c.offset_axis, c.offset, v64)),
    );
    let g = Geometry::of::<T>(n, l, v);
    let p = c.p.rounded::<T>();
    for model in [Model::Phong, Model::BlinnPhong] {
        let s = eval_terms::<T>(model, &p, n, l, v).specular.to_f64();
        let bound = specular_bound::<T>(model, &p, &g);
        prop_assert!(
            s <= bound,
            "{model:?} specular {s} > {bound} (k_s·i_s = {}) at |L + V| = {}, N·L = {}",
            product::<T>(p.k_s, p.i_s),
            (g.l + g.v).length(),
            g.n.dot(g.l)
        );
    }
    if !c.antiparallel && c.offset == 0.0 && Dot::new::<T>(g.n, g.l, 0.0).surely_positive() {
        // The exact mirror: H = N up to the rounding of V, so N·H = 1 within
        // `k = |N·H − 1| + 16u` (the few ULP of an explicit normalize), and
        // the highlight is `k_s·i_s` within `(1 ± k)^α(1 ± ε)(1 ± u)²`.
        let s = eval_terms::<T>(Model::BlinnPhong, &p, n, l, v)
            .specular
            .to_f64();
        let ks_is = product::<T>(p.k_s, p.i_s);
        let k = (g.n_dot_h() - 1.0).abs() + 16.0 * T::U + f64_slack(1.0);
        let (u, e, alpha) = (T::U, T::eps(), p.shininess);
        let hi = ks_is * lobe_pow(1.0 + k, alpha) * (1.0 + e) * (1.0 + u).powi(2) + T::TINY;
        let lo = ks_is * lobe_pow(1.0 - k, alpha) * (1.0 - e) * (1.0 - u).powi(2) - T::TINY;
        prop_assert!(
            lo <= s && s <= hi,
            "Blinn-Phong at H = N: {s} not in [{lo}, {hi}] at N·L = {}",
            g.n.dot(g.l)
        );
    }
    Ok(())
}

/// A deterministic reproduction of the small-sum failure: a light `a` above
/// the horizon (`N·L = a`, from 10⁻⁴ to 0.1) seen in the mirror direction,
/// `α = 512`, `k_s = i_s = 1`; every highlight must be at most `k_s·i_s` up
/// to [`specular_bound`] (and finite). The BRDF form is checked too (there
/// `N·V = N·L > 0`): at most `c(n)·(1 + 16u)^n` times the rounding factors.
#[test]
fn blinn_phong_grazing_mirror_highlight_is_bounded() {
    fn check<T: Scalar>() -> Vec<String> {
        let p = Params {
            k_a: 0.0,
            k_d: 0.0,
            k_s: 1.0,
            shininess: 512.0,
            ambient: 0.0,
            i_d: 0.0,
            i_s: 1.0,
        };
        let bp = BrdfParams {
            k_d: 0.0,
            k_s: 1.0,
            exponent: 512.0,
            form: BrdfForm::BlinnPhongExact,
        };
        let n64 = DVec3::new(0.3, -0.2, 0.9).normalize();
        let (t, b) = n64.any_orthonormal_pair();
        let mut failures = Vec::new();
        for i in 0..=120 {
            let a = 1e-4 * 1e3f64.powf(i as f64 / 120.0);
            for j in 0..16 {
                let phi = TAU * j as f64 / 16.0;
                let tangent = t * phi.cos() + b * phi.sin();
                let s = (1.0 - a * a).sqrt();
                let (n, l, v) = (
                    T::unit(n64),
                    T::unit(n64 * a + tangent * s),
                    T::unit(n64 * a - tangent * s),
                );
                let g = Geometry::of::<T>(n, l, v);
                let spec = eval_terms::<T>(Model::BlinnPhong, &p, n, l, v)
                    .specular
                    .to_f64();
                let bound = specular_bound::<T>(Model::BlinnPhong, &p, &g);
                if spec.is_nan() || spec > bound {
                    failures.push(format!("N·L = {a:.3e}: I_s = {spec:e} > {bound}"));
                }
                let f = eval_brdf::<T>(&bp, n, l, v).to_f64();
                let f_bound = bound * blinn_exact_norm(512.0) * (1.0 + 64.0 * T::U);
                if f.is_nan() || f > f_bound {
                    failures.push(format!("N·L = {a:.3e}: f = {f:e} > {f_bound}"));
                }
            }
        }
        failures
    }
    let (f32_failures, f64_failures) = (check::<f32>(), check::<f64>());
    assert!(
        f32_failures.is_empty() && f64_failures.is_empty(),
        "f32: {} failures, e.g. {:?}; f64: {} failures, e.g. {:?}",
        f32_failures.len(),
        f32_failures.iter().rev().take(3).collect::<Vec<_>>(),
        f64_failures.len(),
        f64_failures.iter().rev().take(3).collect::<Vec<_>>()
    );
}

in_both! {
    /// Expected to fail until `N·H` is computed robustly (or clamped to 1)
    /// in the kernel: see the report that came with this file.
    blinn_phong_specular_is_bounded_where_l_plus_v_is_small: small_sum_case() => check_small_sum;
}

/// A sweep in a random plane through `N`, in `f64` (so that consecutive
/// values differ by far more than the rounding: steps of `π/2048` move a
/// cosine by `≥ 10⁻⁶`, which `α ≥ 10⁻³` turns into relative changes of
/// `≥ 10⁻⁹ ≫ 2⁻⁵²`).
#[derive(Clone, Copy, Debug)]
struct SweepCase {
    axis: DVec3,
    angle: f64,
    theta_l: f64,
    p: Params,
}

fn sweep_case() -> impl Strategy<Value = SweepCase> {
    (
        unit_dvec3(),
        0.0..TAU,
        0.0..1.55f64,
        params(),
        prop_oneof![Just(0.0), 1e-3..1.0f64, 1.0..512.0f64],
    )
        .prop_map(|(axis, angle, theta_l, p, shininess)| SweepCase {
            axis,
            angle,
            theta_l,
            p: Params { shininess, ..p },
        })
}

const SWEEP_STEPS: usize = 2048;

/// The direction at angle `theta` from `N` in the sweep's plane.
fn in_plane(c: &SweepCase, theta: f64) -> DVec3 {
    rotate_d(c.axis, c.angle, DVec3::new(theta.sin(), 0.0, theta.cos()))
}

/// The specular term is non-increasing as `V` turns away from `R` (the
/// angle between `R` and `V` is `ψ`, swept in both directions in the plane
/// of `N` and `L`); for Blinn-Phong the angle between `N` and `H` is then
/// `ψ/2` (and `H` jumps away past `V = −L`: still non-increasing). Points
/// within `10⁻⁴` of `V = −L` are skipped for Blinn-Phong: there `N·H` is
/// ill-conditioned in any precision (the relative error of `|L + V|²` is
/// `~u/|L + V|²`; see the small-sum test). Points where the exact lobe
/// cosine is within `10⁻¹²` of 0 are skipped too: for `α < 1`, `c^α` is not
/// Lipschitz at 0, and a rounding noise of `10⁻¹⁷` in a cosine that is
/// exactly 0 becomes `(10⁻¹⁷)^0.001 ≈ 0.96` (found by this test at `ψ = π`,
/// where `H` is exactly tangent).
#[test]
fn specular_is_monotone_in_the_angle_between_r_and_v() {
    proptest!(|(c in sweep_case())| {
        let n = in_plane(&c, 0.0);
        let l = in_plane(&c, c.theta_l);
        for model in [Model::Phong, Model::BlinnPhong] {
            for sign in [1.0, -1.0] {
                let mut previous = f64::INFINITY;
                for i in 0..=SWEEP_STEPS {
                    let psi = PI * i as f64 / SWEEP_STEPS as f64;
                    let v = in_plane(&c, -c.theta_l + sign * psi);
                    if model == Model::BlinnPhong && (l + v).length() < 1e-4 {
                        continue;
                    }
                    let g = Geometry { n, l, v };
                    let lobe = if model == Model::Phong { g.r_dot_v() } else { g.n_dot_h() };
                    if lobe.abs() <= 1e-12 {
                        continue;
                    }
                    let s = eval_terms::<f64>(model, &c.p, n, l, v).specular;
                    prop_assert!(s <= previous, "{:?}: {} > {} at ψ = {}", model, s, previous, psi);
                    previous = s;
                }
            }
        }
    });
}

/// Lambert's term is non-increasing in the angle between `N` and `L`.
#[test]
fn lambert_is_monotone_in_the_angle_between_n_and_l() {
    proptest!(|(c in sweep_case())| {
        let n = in_plane(&c, 0.0);
        let v = in_plane(&c, c.theta_l);
        let mut previous = f64::INFINITY;
        for i in 0..=SWEEP_STEPS {
            let theta = PI * i as f64 / SWEEP_STEPS as f64;
            let d = eval_terms::<f64>(Model::Lambert, &c.p, n, in_plane(&c, theta), v).diffuse;
            prop_assert!(d <= previous, "{} > {} at θ = {}", d, previous, theta);
            previous = d;
        }
    });
}

/// No highlight where `N·L ≤ 0`: with `L` below the horizon (a random `L`
/// with `N·L > 0` is negated, exactly) the specular term is exactly 0 for any
/// `V`. Where the exact `N·L` is within the rounding of the dot product of
/// 0, the code sees its own rounded `N·L` (glam's `dot`), so the assertion
/// is on that. The BRDFs are 0 there too.
fn check_no_highlight_below_horizon<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let (n, mut l, v) = c.vectors::<T>();
    if T::exact(n).dot(T::exact(l)) > 0.0 {
        l = -l;
    }
    let g = Geometry::of::<T>(n, l, v);
    let nl = Dot::new::<T>(g.n, g.l, 0.0);
    let below = nl.surely_non_positive() || n.dot(l) <= T::ZERO;
    for model in [Model::Phong, Model::BlinnPhong] {
        let s = eval_terms::<T>(model, &c.p, n, l, v).specular;
        if below {
            prop_assert!(
                s.to_f64() == 0.0,
                "{model:?} specular {s} below the horizon"
            );
        }
    }
    for form in BRDF_FORMS {
        let bp = brdf_of(&c.p, form);
        if below {
            let f = eval_brdf::<T>(&bp, n, l, v);
            prop_assert!(
                f.to_f64() == 0.0,
                "{form:?} f = {f} with L below the horizon"
            );
            let f = eval_brdf::<T>(&bp, n, v, l);
            prop_assert!(
                f.to_f64() == 0.0,
                "{form:?} f = {f} with V below the horizon"
            );
        }
    }
    Ok(())
}

/// `α = 0` gives a constant lobe, `k_s·i_s` exactly wherever `N·L > 0`, also
/// where `R·V ≤ 0` or `N·H ≤ 0` (`0⁰ = 1`), and at `V = −L`.
fn check_alpha_zero<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let p = Params {
        shininess: 0.0,
        ..c.p
    }
    .rounded::<T>();
    let (n, mut l, v) = c.vectors::<T>();
    if T::exact(n).dot(T::exact(l)) < 0.0 {
        l = -l;
    }
    let g = Geometry::of::<T>(n, l, v);
    if !Dot::new::<T>(g.n, g.l, 0.0).surely_positive() {
        return Ok(()); // N·L within rounding of 0
    }
    let ks_is = T::from_f64(p.k_s) * T::from_f64(p.i_s);
    let m = mirror::<T>(n, l);
    for v in [v, -v, m, -m, -l] {
        for model in [Model::Phong, Model::BlinnPhong] {
            let s = eval_terms::<T>(model, &p, n, l, v).specular;
            prop_assert_eq!(
                s.to_f64().to_bits(),
                ks_is.to_f64().to_bits(),
                "{:?}",
                model
            );
        }
    }
    Ok(())
}

/// `f(L, V) = f(V, L)` bit for bit: every form is a function of `N·L·N·V`,
/// `N·L + N·V` and `L·V`, and each of those is computed symmetrically.
fn check_reciprocity<T: Scalar>(c: &(Case, BrdfParams)) -> Result<(), TestCaseError> {
    let (n, l, v) = c.0.vectors::<T>();
    let brdf = AnyBrdf::<T>::new(&c.1);
    prop_assert_eq!(
        brdf.eval(n, l, v).to_f64().to_bits(),
        brdf.eval(n, v, l).to_f64().to_bits(),
        "{:?}",
        c.1
    );
    Ok(())
}

in_both! {
    no_highlight_below_the_horizon: case() => check_no_highlight_below_horizon;
    zero_shininess_gives_a_constant_lobe: case() => check_alpha_zero;
    brdfs_are_reciprocal_bit_for_bit: (case(), brdf_params()) => check_reciprocity;
}

/// The exact horizon: `N·L = 0` where `R = −L` and `V = R` (so `R·V = 1`, a
/// full highlight without the `N·L ≤ 0` rule), and `L` below it.
#[test]
fn no_highlight_on_or_below_the_horizon_exact_cases() {
    fn check<T: Scalar>() {
        for shininess in [0.0, 1.0, 10.0] {
            let p = Params {
                k_a: 1.0,
                k_d: 0.5,
                k_s: 0.5,
                shininess,
                ambient: 0.0,
                i_d: 1.0,
                i_s: 1.0,
            };
            let n = T::vec(DVec3::Z);
            let cases = [
                (DVec3::X, -DVec3::X), // on the horizon, V = R
                (DVec3::X, DVec3::Z),  // on the horizon, N·H > 0
                (DVec3::new(0.6, 0.0, -0.8), DVec3::new(-0.6, 0.0, -0.8)), // below, V = R
                (DVec3::new(0.6, 0.0, -0.8), DVec3::Z), // below, N·H > 0
            ];
            for (l, v) in cases {
                let (l, v) = (T::unit(l), T::unit(v));
                for model in [Model::Phong, Model::BlinnPhong] {
                    let t = eval_terms::<T>(model, &p, n, l, v);
                    assert_eq!(t.specular.to_f64(), 0.0, "{model:?} α = {shininess}");
                    assert_eq!(t.diffuse.to_f64(), 0.0, "{model:?} α = {shininess}");
                }
            }
        }
    }
    check::<f32>();
    check::<f64>();
}

/// `α = 0` where the lobe cosine is exactly 0 or negative, and Blinn-Phong
/// at exactly `V = −L` (where the kernel defines `N·H = 0`): `0⁰ = 1` gives
/// `k_s·i_s`; with `α > 0` the same `V = −L` gives no highlight.
#[test]
fn zero_shininess_exact_cases() {
    fn check<T: Scalar>() {
        let p = Params {
            k_a: 1.0,
            k_d: 0.5,
            k_s: 0.75,
            shininess: 0.0,
            ambient: 0.0,
            i_d: 1.0,
            i_s: 2.0,
        };
        let ks_is = T::from_f64(1.5);
        let z = T::vec(DVec3::Z);
        // N = L = Z: R = Z; V = X gives R·V = 0 exactly, V = −Z gives −1.
        for v in [DVec3::X, -DVec3::Z] {
            let t = eval_terms::<T>(Model::Phong, &p, z, z, T::vec(v));
            assert_eq!(t.specular, ks_is);
        }
        // N·L > 0 and L = −V exactly: L·V = −1, so 2 + 2 L·V = 0.
        let n = T::unit(DVec3::new(1.0, 0.0, 1.0));
        let (l, v) = (T::vec(DVec3::X), T::vec(-DVec3::X));
        assert_eq!(
            eval_terms::<T>(Model::BlinnPhong, &p, n, l, v).specular,
            ks_is
        );
        let shiny = Params {
            shininess: 3.0,
            ..p
        };
        assert_eq!(
            eval_terms::<T>(Model::BlinnPhong, &shiny, n, l, v).specular,
            T::ZERO
        );
    }
    check::<f32>();
    check::<f64>();
}

// ===========================================================================
// Several lights
// ===========================================================================

#[derive(Clone, Debug)]
struct LightsCase {
    n: DVec3,
    v: DVec3,
    p: Params,
    lights: Vec<(DVec3, f64, f64)>,
}

fn lights_case() -> impl Strategy<Value = LightsCase> {
    (
        unit_dvec3(),
        unit_dvec3(),
        params(),
        prop::collection::vec((unit_dvec3(), coefficient(), coefficient()), 0..6),
    )
        .prop_map(|(n, v, p, lights)| LightsCase { n, v, p, lights })
}

/// `terms_lights` is the sum of the per-light terms, accumulated from 0 in
/// slice order (as documented), so bit for bit; the ambient term is counted
/// once.
fn check_terms_lights<T: Scalar>(c: &LightsCase) -> Result<(), TestCaseError> {
    let (n, v) = (T::unit(c.n), T::unit(c.v));
    let t = T::from_f64;
    let lights: Vec<Light<T>> = c
        .lights
        .iter()
        .map(|&(l, i_d, i_s)| Light::with_powers(T::unit(l), t(i_d), t(i_s)).unwrap())
        .collect();
    let ambient = t(c.p.ambient);
    for model in MODELS {
        let m = AnyModel::<T>::new(model, &c.p);
        let all = m.terms_lights(ambient, n, v, &lights);
        let (mut diffuse, mut specular) = (T::ZERO, T::ZERO);
        for light in &lights {
            let one = m.terms(ambient, n, v, light);
            diffuse += one.diffuse;
            specular += one.specular;
        }
        let expected_ambient = t(c.p.k_a) * ambient;
        prop_assert_eq!(
            all.ambient.to_f64().to_bits(),
            expected_ambient.to_f64().to_bits()
        );
        prop_assert_eq!(all.diffuse.to_f64().to_bits(), diffuse.to_f64().to_bits());
        prop_assert_eq!(all.specular.to_f64().to_bits(), specular.to_f64().to_bits());
    }
    Ok(())
}

/// With white colours and one white light, each RGB channel is the total
/// intensity: the channel is `a + (d + s)`, the total `(a + d) + s`; both
/// sums of non-negative terms are within `2u(a + d + s)` of the exact sum,
/// so they differ by at most `4u(1 + 3u)·max`.
fn check_rgb_white<T: Scalar>(c: &Case) -> Result<(), TestCaseError> {
    let (n, l, v) = c.vectors::<T>();
    let t = T::from_f64;
    let one = T::Vec3::new(T::ONE, T::ONE, T::ONE);
    let white = SurfaceColor {
        ambient: one,
        diffuse: one,
        specular: one,
    };
    let light = Light::with_powers(l, t(c.p.i_d), t(c.p.i_s)).unwrap();
    let colored = [ColoredLight { light, color: one }];
    let ambient = t(c.p.ambient);
    let ambient_rgb = T::Vec3::new(ambient, ambient, ambient);
    for model in MODELS {
        let m = AnyModel::<T>::new(model, &c.p);
        let total = m.terms(ambient, n, v, &light).total().to_f64();
        let rgb = m.rgb(ambient_rgb, n, v, &colored, &white);
        for channel in rgb.to_array() {
            let x = channel.to_f64();
            let bound = 4.0 * T::U * (1.0 + 3.0 * T::U) * x.max(total) + T::TINY;
            prop_assert!(
                (x - total).abs() <= bound,
                "{model:?}: channel {x} vs total {total}"
            );
        }
    }
    Ok(())
}

in_both! {
    terms_lights_is_the_sum_of_the_per_light_terms: lights_case() => check_terms_lights;
    rgb_of_white_is_the_total_intensity: case() => check_rgb_white;
}

// ===========================================================================
// Against the independent f64 reference
// ===========================================================================

/// The f32 intensity of each model against the f64 reference of the formula
/// (explicit `R` and `H`) on the same f32 inputs.
///
/// Sound bound (every case): the f32 value must lie in the interval of
/// [`allowed_terms`], and the reference in it too (a check that the
/// interval's derivation covers the formula); so `|I − I_ref| ≤ B` with
/// `B` the interval's largest distance from `I_ref`.
///
/// Closed form (the well-conditioned cases: `N·L` not within rounding of 0,
/// `α = 0` or `α ≥ 1`, and for Blinn-Phong `|L + V|²` well above its
/// rounding): with `δ` the lobe cosine's rounding ([`phong_lobe_error`],
/// ≈ 10ε, or [`blinn_lobe_error`]), `m ≥ |N|, |L|, |V|` and
/// `K = max(1, c + δ)^α`:
///
/// - ambient: one rounding, `≤ u·k_a I_a`;
/// - diffuse: `N·L` within `γ₃m²`, two products: `≤ (γ₃m² + 2u)k_d i_d ≈ 2.5ε·m²k_d i_d`;
/// - specular: `powf` (ε) and two products (2u): `≤ 2ε·K k_s i_s`, plus the
///   lobe's sensitivity `|c^α − ĉ^α| ≤ α δ max(c + δ, 0)^(α−1) ≤ αδK`
///   (mean value theorem, `α ≥ 1`);
/// - the two sums: `≤ 2u·I ≤ ε(k_a I_a + m²k_d i_d + K k_s i_s)`.
///
/// In all `|I − I_ref| ≤ ε(1.5 k_a I_a + 3.5 m²k_d i_d + 3K k_s i_s) + αδK k_s i_s
/// ≤ 4ε·(k_a I_a + m² k_d i_d + K k_s i_s (1 + α·δ/ε))`, the margin covering the
/// `O(ε²)` terms. That is the asserted `c = 4`, `δ/ε ≈ 10` for Phong.
#[test]
fn f32_intensity_matches_the_f64_reference() {
    let eps = f32::EPSILON as f64;
    let max_error = [Max::new(), Max::new(), Max::new()];
    let max_c = [Max::new(), Max::new(), Max::new()];
    let max_ratio = [Max::new(), Max::new(), Max::new()];
    common::runner(file!())
        .run(&case(), |c| {
            let (n, l, v) = c.vectors::<f32>();
            let g = Geometry::of::<f32>(n, l, v);
            let p = c.p.rounded::<f32>();
            let m = g.max_norm();
            for (k, model) in MODELS.into_iter().enumerate() {
                let i = eval_terms::<f32>(model, &p, n, l, v).total() as f64;
                let reference: f64 = reference_terms(model, &p, &g).iter().sum();
                let allowed = allowed_terms::<f32>(model, &p, &g, 0.0).total;
                prop_assert!(
                    allowed.contains(i),
                    "{model:?}: I = {i}, reference {reference}, allowed {allowed:?}"
                );
                prop_assert!(
                    allowed.contains(reference),
                    "{model:?}: reference {reference} outside {allowed:?}"
                );
                let error = (i - reference).abs();
                prop_assert!(error <= allowed.distance_bound(reference));
                max_error[k].record(error);
                let scale = p.k_a * p.ambient + p.k_d * p.i_d + p.k_s * p.i_s;
                if scale > 0.0 {
                    max_c[k].record(error / (eps * scale));
                }
                // The closed form, where it applies.
                let nl = Dot::new::<f32>(g.n, g.l, 0.0);
                let branch_sure = nl.surely_positive() || nl.surely_non_positive();
                let alpha = p.shininess;
                let (lobe, delta) = match model {
                    Model::Lambert => (0.0, Some(0.0)),
                    Model::Phong => (g.r_dot_v(), Some(phong_lobe_error(f32::U, m) + 64.0 * U64)),
                    Model::BlinnPhong => (
                        g.n_dot_h(),
                        blinn_lobe_error(f32::U, &g).map(|d| d + 64.0 * U64),
                    ),
                };
                if let (true, true, Some(delta)) =
                    (branch_sure, alpha == 0.0 || alpha >= 1.0, delta)
                {
                    let big_k = (lobe + delta).max(1.0).powf(alpha);
                    let bound = 4.0
                        * eps
                        * (p.k_a * p.ambient
                            + m * m * p.k_d * p.i_d
                            + big_k * p.k_s * p.i_s * (1.0 + alpha * delta / eps));
                    prop_assert!(
                        error <= bound,
                        "{model:?}: |I − I_ref| = {error} > {bound} (δ = {} ε)",
                        delta / eps
                    );
                    if bound > 0.0 {
                        max_ratio[k].record(error / bound);
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    for (k, model) in MODELS.into_iter().enumerate() {
        println!(
            "f32 vs f64 reference, {model:?}: max |I − I_ref| = {:.3e}, \
             max |I − I_ref|/(ε(k_a I_a + k_d i_d + k_s i_s)) = {:.2}, \
             max ratio to the closed-form bound = {:.3}",
            max_error[k].get(),
            max_c[k].get(),
            max_ratio[k].get()
        );
    }
}

// ===========================================================================
// NaN and infinities
// ===========================================================================

/// The three vectors of the NaN tests with one NaN component: in `N`
/// (`which = 0`) or `L` (`which = 1`), component `k`. `V` is above the
/// surface.
fn with_nan<T: Scalar>(which: usize, k: usize) -> [T::Vec3; 3] {
    let mut vectors = [
        T::unit(DVec3::new(0.2, -0.3, 0.9)),
        T::unit(DVec3::new(-0.4, 0.1, 0.8)),
        T::unit(DVec3::new(0.5, 0.2, 0.7)),
    ];
    let mut a = vectors[which].to_array();
    a[k] = T::from_f64(f64::NAN);
    vectors[which] = T::Vec3::new(a[0], a[1], a[2]);
    vectors
}

/// The BRDFs document "NaN inputs give NaN where the formula uses them (or
/// 0 where they put a direction below the surface)": a NaN in `N`, or in `L`
/// with `V` above the surface, must give NaN, for every exponent.
#[test]
fn brdf_nan_in_gives_nan_out() {
    fn check<T: Scalar>() {
        for which in 0..2 {
            for k in 0..3 {
                let [n, l, v] = with_nan::<T>(which, k);
                for exponent in [0.0, 0.5, 8.0] {
                    for form in BRDF_FORMS {
                        let bp = BrdfParams {
                            k_d: 0.5,
                            k_s: 0.5,
                            exponent,
                            form,
                        };
                        let f = eval_brdf::<T>(&bp, n, l, v);
                        assert!(
                            f.is_nan(),
                            "{form:?}, n = {exponent}, NaN in {}[{k}]: f = {f}",
                            ["N", "L"][which]
                        );
                    }
                }
            }
        }
    }
    check::<f32>();
    check::<f64>();
}

/// A NaN component in `N` or `L` gives a NaN total intensity, for every
/// model, shininess and `k_d` (also `k_d = 0`).
#[test]
fn nan_in_gives_nan_out() {
    fn check<T: Scalar>() {
        for which in 0..2 {
            for k in 0..3 {
                let [n, l, v] = with_nan::<T>(which, k);
                for shininess in [0.0, 0.5, 8.0] {
                    for k_d in [0.0, 0.5] {
                        let p = Params {
                            k_a: 1.0,
                            k_d,
                            k_s: 0.5,
                            shininess,
                            ambient: 0.1,
                            i_d: 1.0,
                            i_s: 1.0,
                        };
                        for model in MODELS {
                            let total = eval_terms::<T>(model, &p, n, l, v).total();
                            assert!(
                                total.is_nan(),
                                "{model:?}, NaN in vector {which}[{k}]: {total}"
                            );
                        }
                    }
                }
            }
        }
    }
    check::<f32>();
    check::<f64>();
}

/// Infinite components must not panic in release builds. (In debug builds
/// the unit-vector `debug_assert!` rejects them by design, so this test is
/// compiled only without debug assertions: run it with `cargo test
/// --release`.)
#[cfg(not(debug_assertions))]
#[test]
fn infinities_do_not_panic_in_release() {
    fn check<T: Scalar>() {
        let finite = [DVec3::new(0.2, -0.3, 0.9).normalize(), DVec3::Z, DVec3::X];
        let p = Params {
            k_a: 1.0,
            k_d: 0.5,
            k_s: 0.5,
            shininess: 8.0,
            ambient: 0.1,
            i_d: 1.0,
            i_s: 1.0,
        };
        for inf in [f64::INFINITY, f64::NEG_INFINITY] {
            for which in 0..3 {
                for k in 0..3 {
                    let mut vectors = finite.map(T::unit);
                    let mut a = vectors[which].to_array();
                    a[k] = T::from_f64(inf);
                    vectors[which] = T::Vec3::new(a[0], a[1], a[2]);
                    let [n, l, v] = vectors;
                    for model in MODELS {
                        core::hint::black_box(eval_terms::<T>(model, &p, n, l, v));
                    }
                    for form in BRDF_FORMS {
                        core::hint::black_box(eval_brdf::<T>(&brdf_of(&p, form), n, l, v));
                    }
                    core::hint::black_box((
                        reflect(l, n),
                        reflect_incident(l, n),
                        half_vector(l, v),
                    ));
                }
            }
        }
    }
    check::<f32>();
    check::<f64>();
}

// ===========================================================================
// Rejection paths
// ===========================================================================

/// `result` is `Error::InvalidParameter` naming `name` with `value`, and its
/// `Display` text names both.
fn expect_invalid<T: Scalar, X: core::fmt::Debug>(result: Result<X, Error>, name: &str, value: T) {
    let err = result.expect_err(&format!("`{name}` = {value} was accepted"));
    match err {
        Error::InvalidParameter {
            name: got_name,
            value: got_value,
            requirement,
        } => {
            assert_eq!(got_name, name, "{err}");
            if value.is_nan() {
                assert!(got_value.is_nan(), "{err}");
            } else {
                assert_eq!(got_value, value.to_f64(), "{err}");
            }
            assert!(!requirement.is_empty());
        }
        other => panic!("`{name}` = {value}: expected InvalidParameter, got {other:?}"),
    }
    let text = err.to_string();
    assert!(text.contains(&format!("`{name}`")), "{text}");
    assert!(text.contains(&format!("{}", value.to_f64())), "{text}");
}

#[test]
fn every_constructor_rejects_nan_infinite_and_negative_parameters() {
    fn check<T: Scalar>() {
        let t = T::from_f64;
        let ok = t(0.25);
        let dir = T::vec(DVec3::Z);
        let bad_values = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, -1e-30].map(t);
        let policies = [
            EnergyPolicy::Reject,
            EnergyPolicy::Rescale,
            EnergyPolicy::Allow,
        ];
        let norms = [
            BlinnPhongNormalization::Exact,
            BlinnPhongNormalization::Popular,
        ];
        for bad in bad_values {
            expect_invalid(Lambert::new(bad), "k_d", bad);
            expect_invalid(Lambert::new(ok).unwrap().with_ambient(bad), "k_a", bad);
            expect_invalid(Phong::new(bad, ok, ok), "k_d", bad);
            expect_invalid(Phong::new(ok, bad, ok), "k_s", bad);
            expect_invalid(Phong::new(ok, ok, bad), "shininess", bad);
            expect_invalid(
                Phong::new(ok, ok, ok).unwrap().with_ambient(bad),
                "k_a",
                bad,
            );
            expect_invalid(shading::BlinnPhong::new(bad, ok, ok), "k_d", bad);
            expect_invalid(shading::BlinnPhong::new(ok, bad, ok), "k_s", bad);
            expect_invalid(shading::BlinnPhong::new(ok, ok, bad), "shininess", bad);
            expect_invalid(
                shading::BlinnPhong::new(ok, ok, ok)
                    .unwrap()
                    .with_ambient(bad),
                "k_a",
                bad,
            );
            expect_invalid(Light::with_powers(dir, bad, ok), "diffuse", bad);
            expect_invalid(Light::with_powers(dir, ok, bad), "specular", bad);
            expect_invalid(LambertBrdf::new(bad), "k_d", bad);
            expect_invalid(ModifiedPhongBrdf::new(bad, ok, ok), "k_d", bad);
            expect_invalid(ModifiedPhongBrdf::new(ok, bad, ok), "k_s", bad);
            expect_invalid(ModifiedPhongBrdf::new(ok, ok, bad), "exponent", bad);
            for norm in norms {
                expect_invalid(BlinnPhongBrdf::new(bad, ok, ok, norm), "k_d", bad);
                expect_invalid(BlinnPhongBrdf::new(ok, bad, ok, norm), "k_s", bad);
                expect_invalid(BlinnPhongBrdf::new(ok, ok, bad, norm), "exponent", bad);
            }
            for policy in policies {
                expect_invalid(LambertBrdf::with_policy(bad, policy), "k_d", bad);
                expect_invalid(
                    ModifiedPhongBrdf::with_policy(bad, ok, ok, policy),
                    "k_d",
                    bad,
                );
                expect_invalid(
                    ModifiedPhongBrdf::with_policy(ok, bad, ok, policy),
                    "k_s",
                    bad,
                );
                expect_invalid(
                    ModifiedPhongBrdf::with_policy(ok, ok, bad, policy),
                    "exponent",
                    bad,
                );
                for norm in norms {
                    expect_invalid(
                        BlinnPhongBrdf::with_policy(bad, ok, ok, norm, policy),
                        "k_d",
                        bad,
                    );
                    expect_invalid(
                        BlinnPhongBrdf::with_policy(ok, bad, ok, norm, policy),
                        "k_s",
                        bad,
                    );
                    expect_invalid(
                        BlinnPhongBrdf::with_policy(ok, ok, bad, norm, policy),
                        "exponent",
                        bad,
                    );
                }
            }
        }
    }
    check::<f32>();
    check::<f64>();
}

#[test]
fn error_implements_core_error() {
    fn assert_error<E: core::error::Error + Send + Sync + 'static>() {}
    assert_error::<Error>();
    let err: Box<dyn core::error::Error> = Box::new(Lambert::<f32>::new(-1.0).unwrap_err());
    assert!(err.to_string().contains("`k_d`"));
    assert!(err.source().is_none());
}

#[derive(Clone, Copy, Debug)]
struct PolicyCase {
    k_d: f64,
    k_s: f64,
    exponent: f64,
    form: BrdfForm,
}

fn policy_case() -> impl Strategy<Value = PolicyCase> {
    (
        prop_oneof![Just(0.0), 0.0..3.0f64],
        prop_oneof![Just(0.0), 0.0..3.0f64],
        shininess(),
        prop::sample::select(BRDF_FORMS.to_vec()),
    )
        .prop_map(|(k_d, k_s, exponent, form)| PolicyCase {
            k_d,
            k_s,
            exponent,
            form,
        })
}

/// `(k_d, k_s, albedo bound)` of the BRDF made with `policy`, or its error.
fn make_with_policy<T: Scalar>(c: &PolicyCase, policy: EnergyPolicy) -> Result<(T, T, T), Error> {
    let (k_d, k_s, e) = (
        T::from_f64(c.k_d),
        T::from_f64(c.k_s),
        T::from_f64(c.exponent),
    );
    Ok(match c.form {
        BrdfForm::Lambert => {
            let b = LambertBrdf::with_policy(k_d, policy)?;
            (b.k_d(), T::ZERO, b.albedo_bound())
        }
        BrdfForm::ModifiedPhong => {
            let b = ModifiedPhongBrdf::with_policy(k_d, k_s, e, policy)?;
            (b.k_d(), b.k_s(), b.albedo_bound())
        }
        BrdfForm::BlinnPhongExact | BrdfForm::BlinnPhongPopular => {
            let norm = if c.form == BrdfForm::BlinnPhongExact {
                BlinnPhongNormalization::Exact
            } else {
                BlinnPhongNormalization::Popular
            };
            let b = BlinnPhongBrdf::with_policy(k_d, k_s, e, norm, policy)?;
            (b.k_d(), b.k_s(), b.albedo_bound())
        }
    })
}

/// The energy policies against the independent albedo `k_d + g·k_s`, `g =
/// 1` (Lambert's `k_s` is 0), or `g(n)` for the popular normalization
/// ([`popular_gain`]). The code forms the sum in `T` with its own `g`
/// (within `16u₆₄` of ours, rounded to `T`), so decisions are only checked
/// outside a band of `4ε` around 1.
fn check_policies<T: Scalar>(c: &PolicyCase) -> Result<(), TestCaseError> {
    let eps = T::eps();
    let (k_d, k_s) = (T::round(c.k_d), T::round(c.k_s));
    let k_s = if c.form == BrdfForm::Lambert {
        0.0
    } else {
        k_s
    };
    let gain = if c.form == BrdfForm::BlinnPhongPopular {
        popular_gain(T::round(c.exponent))
    } else {
        1.0
    };
    let albedo = k_d + gain * k_s;
    let over = albedo > 1.0 + 4.0 * eps;
    let under = albedo < 1.0 - 4.0 * eps;

    // Reject.
    match make_with_policy::<T>(c, EnergyPolicy::Reject) {
        Ok((d, s, _)) => {
            prop_assert!(!over, "albedo {albedo} accepted under Reject");
            prop_assert_eq!((d.to_f64(), s.to_f64()), (k_d, k_s));
        }
        Err(err) => {
            prop_assert!(!under, "albedo {albedo} rejected: {err}");
            match err {
                Error::EnergyGain {
                    k_d: got_d,
                    k_s: got_s,
                    albedo: got_albedo,
                } => {
                    prop_assert_eq!((got_d, got_s), (k_d, k_s));
                    prop_assert!(
                        (got_albedo - albedo).abs() <= 4.0 * eps * albedo,
                        "albedo {got_albedo} vs {albedo}"
                    );
                    prop_assert!(got_albedo > 1.0);
                    let text = err.to_string();
                    prop_assert!(text.contains("`k_d`") && text.contains("`k_s`"), "{}", text);
                }
                other => prop_assert!(false, "expected EnergyGain, got {other:?}"),
            }
        }
    }

    // Rescale: the bound is ≤ 1 exactly in T, and the ratio k_d/k_s kept:
    // each coefficient is `from_f64(k·scale)`, one f64 rounding (u₆₄) and
    // one to T, so the ratio moves by ≤ 2(u₆₄ + u_conv) + 2u₆₄ for our two
    // divisions: 1 ULP in f32, 2 ULP in f64.
    let (d, s, bound) = make_with_policy::<T>(c, EnergyPolicy::Rescale).unwrap();
    prop_assert!(bound <= T::ONE, "rescaled albedo bound {bound} > 1");
    if c.form != BrdfForm::BlinnPhongPopular {
        prop_assert!(d + s <= T::ONE, "rescaled k_d + k_s = {} > 1", d + s);
    }
    let (d, s) = (d.to_f64(), s.to_f64());
    if under {
        prop_assert_eq!((d, s), (k_d, k_s));
    }
    if over {
        // Not over-shrunk: the documented loop steps the scale down by 1e-7
        // only until the sum is ≤ 1.
        prop_assert!(
            d + gain * s >= 1.0 - 1e-6,
            "rescaled albedo {}",
            d + gain * s
        );
        prop_assert!(
            d + gain * s <= 1.0 + 4.0 * eps,
            "rescaled albedo {}",
            d + gain * s
        );
        if k_d > 0.0 && k_s > 0.0 {
            let tolerance = 2.0 * (U64 + T::U_FROM_F64) + 2.0 * U64;
            let moved = ((d / s) / (k_d / k_s) - 1.0).abs();
            prop_assert!(moved <= tolerance * (1.0 + 1e-6), "ratio moved by {moved}");
        } else {
            prop_assert!((k_d == 0.0) == (d == 0.0) && (k_s == 0.0) == (s == 0.0));
        }
    }

    // Allow keeps the values.
    let (d, s, _) = make_with_policy::<T>(c, EnergyPolicy::Allow).unwrap();
    prop_assert_eq!((d.to_f64(), s.to_f64()), (k_d, k_s));
    Ok(())
}

in_both! {
    energy_policies_reject_rescale_and_allow: policy_case() => check_policies;
}

/// The popular normalization's gain peaks at about 1.075 near `n ≈ 8.8`
/// (REFERENCE.md), and the code's albedo bound follows it.
#[test]
fn popular_normalization_gain_matches_the_closed_form() {
    let (mut peak, mut at) = (0.0, 0.0);
    for i in 0..=20_000 {
        let n = i as f64 * 1e-3;
        if popular_gain(n) > peak {
            (peak, at) = (popular_gain(n), n);
        }
    }
    assert!(
        (peak - 1.075).abs() < 5e-4 && (at - 8.8).abs() < 0.1,
        "{peak} at {at}"
    );
    for n in [0.0, 1.0, 8.8, 100.0, 1e4] {
        let b = BlinnPhongBrdf::with_policy(
            0.0f64,
            1.0,
            n,
            BlinnPhongNormalization::Popular,
            EnergyPolicy::Allow,
        )
        .unwrap();
        assert!(
            (b.albedo_bound() - popular_gain(n)).abs() <= 64.0 * U64,
            "n = {n}"
        );
        let f32_b = BlinnPhongBrdf::with_policy(
            0.0f32,
            1.0,
            n as f32,
            BlinnPhongNormalization::Popular,
            EnergyPolicy::Allow,
        )
        .unwrap();
        assert!(
            (f32_b.albedo_bound() as f64 - popular_gain(n)).abs() <= f32::EPSILON as f64,
            "n = {n}"
        );
    }
    // The Lambert lobe is 1/π exactly as rounded.
    let b = LambertBrdf::new(1.0f64).unwrap();
    assert_eq!(b.eval(DVec3::Z, DVec3::Z, DVec3::Z), FRAC_1_PI);
}
