//! Shared helpers for the integration tests: random unit vectors and model
//! parameters, `f32`/`f64` glam plumbing, an independent `f64` reference of
//! every formula, and sound intervals for what a rounded evaluation may return.
//!
//! # The rounding model behind every tolerance
//!
//! IEEE-754 round-to-nearest in the scalar type `T` with unit roundoff
//! `u = ε/2` (`2⁻²⁴` for `f32`, `2⁻⁵³` for `f64`): each `+ − × ÷ sqrt`
//! returns `x(1 + θ) + η` with `|θ| ≤ u` and `|η| ≤` the smallest subnormal
//! (underflow). `powf` is within 1 ULP, i.e. `ε·|x|` plus the smallest
//! subnormal, the bound the crate documents for its math back ends (glibc,
//! `libm`). A three-term dot product is within `γ₃·Σ|xᵢyᵢ|` of the exact
//! value, `γₙ = nu/(1 − nu)` (Higham, *Accuracy and Stability of Numerical
//! Algorithms*, 2nd ed., §3.1). Multiplying by 2 and negating are exact.
//!
//! The "exact" values are computed in `f64` from exact `f64` copies of the
//! `T` inputs. For `f32` inputs their own error is ~`2⁻²⁹` of `f32`'s; for
//! `f64` inputs it is as large as the code's and is counted explicitly (the
//! `γ₃(u₆₄)` terms); every [`Iv`] operation also rounds its ends outward by
//! one `f64` rounding, so the intervals are sound in both cases.
//!
//! Nothing here calls the code under test except [`eval_terms`] and
//! [`eval_brdf`], which only construct the public types and evaluate them.

#![allow(dead_code)]

use core::f64::consts::{FRAC_1_PI, PI, TAU};

use glam::{DQuat, DVec3, Quat, Vec3};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, TestRunner};
use shading::{
    BlinnPhong, BlinnPhongBrdf, BlinnPhongNormalization, Brdf, ColoredLight, EnergyPolicy, Lambert,
    LambertBrdf, Light, ModifiedPhongBrdf, Phong, Real, ShadingModel, SurfaceColor, Terms, Vector3,
};

/// The unit roundoff of `f64`, `2⁻⁵³`.
pub const U64: f64 = f64::EPSILON / 2.0;

/// `γₙ(u) = nu/(1 − nu)`, the bound of `n` successive roundings.
pub fn gamma(n: f64, u: f64) -> f64 {
    n * u / (1.0 - n * u)
}

/// A proptest runner with the default configuration (so `PROPTEST_CASES`
/// applies), for tests that report statistics after all cases have run.
pub fn runner(source_file: &'static str) -> TestRunner {
    TestRunner::new(ProptestConfig {
        source_file: Some(source_file),
        ..ProptestConfig::default()
    })
}

// ---------------------------------------------------------------------------
// The two scalar types
// ---------------------------------------------------------------------------

/// What the tests need to know about `f32` and `f64` beyond [`Real`].
pub trait Scalar: Real {
    /// The unit roundoff `u = ε/2`.
    const U: f64;
    /// The smallest positive subnormal: the absolute error of one rounding
    /// that underflows.
    const TINY: f64;
    /// The unit roundoff of converting an `f64` to `Self` (`0` for `f64`).
    const U_FROM_F64: f64;

    /// `ε = 2u`.
    fn eps() -> f64 {
        2.0 * Self::U
    }
    /// Each component rounded to `Self`.
    fn vec(d: DVec3) -> Self::Vec3;
    /// `d` rounded to `Self` and then normalized there by glam (what a user
    /// of the crate would pass).
    fn unit(d: DVec3) -> Self::Vec3;
    /// `v` rotated by glam's `Quat`/`DQuat::from_axis_angle(axis, angle)`.
    fn rotate(axis: DVec3, angle: f64, v: Self::Vec3) -> Self::Vec3;
    /// glam's own `incident.reflect(n)`.
    fn glam_reflect(incident: Self::Vec3, n: Self::Vec3) -> Self::Vec3;
    /// The exact `f64` copy of `v`.
    fn exact(v: Self::Vec3) -> DVec3 {
        let [x, y, z] = v.to_array();
        DVec3::new(x.to_f64(), y.to_f64(), z.to_f64())
    }
    /// `x` rounded to `Self` and widened back, exactly.
    fn round(x: f64) -> f64 {
        Self::from_f64(x).to_f64()
    }
}

impl Scalar for f32 {
    const U: f64 = f32::EPSILON as f64 / 2.0;
    const TINY: f64 = f32::from_bits(1) as f64;
    const U_FROM_F64: f64 = Self::U;

    fn vec(d: DVec3) -> Vec3 {
        d.as_vec3()
    }
    fn unit(d: DVec3) -> Vec3 {
        d.as_vec3().normalize()
    }
    fn rotate(axis: DVec3, angle: f64, v: Vec3) -> Vec3 {
        Quat::from_axis_angle(axis.as_vec3().normalize(), angle as f32) * v
    }
    fn glam_reflect(incident: Vec3, n: Vec3) -> Vec3 {
        incident.reflect(n)
    }
}

impl Scalar for f64 {
    const U: f64 = U64;
    const TINY: f64 = f64::from_bits(1);
    const U_FROM_F64: f64 = 0.0;

    fn vec(d: DVec3) -> DVec3 {
        d
    }
    fn unit(d: DVec3) -> DVec3 {
        d.normalize()
    }
    fn rotate(axis: DVec3, angle: f64, v: DVec3) -> DVec3 {
        DQuat::from_axis_angle(axis.normalize(), angle) * v
    }
    fn glam_reflect(incident: DVec3, n: DVec3) -> DVec3 {
        incident.reflect(n)
    }
}

// ---------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------

/// A unit `f64` vector: uniform on the sphere (from `z = cos θ` uniform in
/// `[−1, 1]` and a uniform azimuth), a normalized random triple (rejecting
/// the short ones, whose direction is ill-defined), or a signed axis.
pub fn unit_dvec3() -> impl Strategy<Value = DVec3> {
    prop_oneof![
        6 => (-1.0f64..=1.0, 0.0..TAU).prop_map(|(z, phi)| {
            let s = (1.0 - z * z).max(0.0).sqrt();
            DVec3::new(s * phi.cos(), s * phi.sin(), z)
        }),
        3 => proptest::array::uniform3(-1.0f64..=1.0).prop_filter_map(
            "too short to normalize",
            |[x, y, z]| {
                let d = DVec3::new(x, y, z);
                (d.length_squared() >= 1e-4).then(|| d.normalize())
            }
        ),
        1 => prop::sample::select(vec![
            DVec3::X, DVec3::Y, DVec3::Z, -DVec3::X, -DVec3::Y, -DVec3::Z,
        ]),
    ]
}

/// A coefficient or a light power: `0`, `1`, or uniform in `[0, 2)`.
pub fn coefficient() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 1 => Just(1.0), 8 => 0.0..2.0f64]
}

/// A shininess / exponent: `0`, in `[0, 1)` (non-Lipschitz lobes), in
/// `[1, 512)`, or a small integer.
pub fn shininess() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        2 => 0.0..1.0f64,
        6 => 1.0..512.0f64,
        1 => (0u32..=64).prop_map(f64::from),
    ]
}

/// The parameters of one intensity-model evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// `k_a`.
    pub k_a: f64,
    /// `k_d`.
    pub k_d: f64,
    /// `k_s`.
    pub k_s: f64,
    /// `α`.
    pub shininess: f64,
    /// The scene's ambient intensity `I_a`.
    pub ambient: f64,
    /// The light's diffuse power `i_d`.
    pub i_d: f64,
    /// The light's specular power `i_s`.
    pub i_s: f64,
}

impl Params {
    /// Every field rounded to `T` (so that the `f64` reference sees exactly
    /// the values the code sees).
    pub fn rounded<T: Scalar>(&self) -> Self {
        Self {
            k_a: T::round(self.k_a),
            k_d: T::round(self.k_d),
            k_s: T::round(self.k_s),
            shininess: T::round(self.shininess),
            ambient: T::round(self.ambient),
            i_d: T::round(self.i_d),
            i_s: T::round(self.i_s),
        }
    }
}

/// Random valid parameters.
pub fn params() -> impl Strategy<Value = Params> {
    (
        coefficient(),
        coefficient(),
        coefficient(),
        shininess(),
        coefficient(),
        coefficient(),
        coefficient(),
    )
        .prop_map(|(k_a, k_d, k_s, shininess, ambient, i_d, i_s)| Params {
            k_a,
            k_d,
            k_s,
            shininess,
            ambient,
            i_d,
            i_s,
        })
}

/// One random sample: `N`, `L`, `V` (unit in `f64`) and parameters.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    /// The normal.
    pub n: DVec3,
    /// The direction to the light.
    pub l: DVec3,
    /// The direction to the viewer.
    pub v: DVec3,
    /// The parameters.
    pub p: Params,
}

impl Case {
    /// `N`, `L`, `V` as unit `T` vectors ([`Scalar::unit`]).
    pub fn vectors<T: Scalar>(&self) -> (T::Vec3, T::Vec3, T::Vec3) {
        (T::unit(self.n), T::unit(self.l), T::unit(self.v))
    }
}

/// A random [`Case`].
pub fn case() -> impl Strategy<Value = Case> {
    (unit_dvec3(), unit_dvec3(), unit_dvec3(), params()).prop_map(|(n, l, v, p)| Case {
        n,
        l,
        v,
        p,
    })
}

// ---------------------------------------------------------------------------
// Evaluating the public API
// ---------------------------------------------------------------------------

/// The three intensity models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// `Lambert`.
    Lambert,
    /// `Phong`.
    Phong,
    /// `BlinnPhong`.
    BlinnPhong,
}

/// All three intensity models.
pub const MODELS: [Model; 3] = [Model::Lambert, Model::Phong, Model::BlinnPhong];

/// One of the three intensity models, made from [`Params`].
#[derive(Clone, Copy, Debug)]
pub enum AnyModel<T: Scalar> {
    /// Lambert.
    Lambert(Lambert<T>),
    /// Phong.
    Phong(Phong<T>),
    /// Blinn-Phong.
    BlinnPhong(BlinnPhong<T>),
}

impl<T: Scalar> AnyModel<T> {
    /// The model with `p`'s `k_a`, `k_d`, `k_s`, `α`.
    pub fn new(model: Model, p: &Params) -> Self {
        let t = T::from_f64;
        match model {
            Model::Lambert => Self::Lambert(
                Lambert::new(t(p.k_d))
                    .and_then(|m| m.with_ambient(t(p.k_a)))
                    .expect("valid Lambert"),
            ),
            Model::Phong => Self::Phong(
                Phong::new(t(p.k_d), t(p.k_s), t(p.shininess))
                    .and_then(|m| m.with_ambient(t(p.k_a)))
                    .expect("valid Phong"),
            ),
            Model::BlinnPhong => Self::BlinnPhong(
                BlinnPhong::new(t(p.k_d), t(p.k_s), t(p.shininess))
                    .and_then(|m| m.with_ambient(t(p.k_a)))
                    .expect("valid Blinn-Phong"),
            ),
        }
    }

    /// [`ShadingModel::terms`].
    pub fn terms(&self, ambient: T, n: T::Vec3, v: T::Vec3, light: &Light<T>) -> Terms<T> {
        match self {
            Self::Lambert(m) => m.terms(ambient, n, v, light),
            Self::Phong(m) => m.terms(ambient, n, v, light),
            Self::BlinnPhong(m) => m.terms(ambient, n, v, light),
        }
    }

    /// [`ShadingModel::terms_lights`].
    pub fn terms_lights(
        &self,
        ambient: T,
        n: T::Vec3,
        v: T::Vec3,
        lights: &[Light<T>],
    ) -> Terms<T> {
        match self {
            Self::Lambert(m) => m.terms_lights(ambient, n, v, lights),
            Self::Phong(m) => m.terms_lights(ambient, n, v, lights),
            Self::BlinnPhong(m) => m.terms_lights(ambient, n, v, lights),
        }
    }

    /// [`ShadingModel::rgb`].
    pub fn rgb(
        &self,
        ambient: T::Vec3,
        n: T::Vec3,
        v: T::Vec3,
        lights: &[ColoredLight<T>],
        colors: &SurfaceColor<T::Vec3>,
    ) -> T::Vec3 {
        match self {
            Self::Lambert(m) => m.rgb(ambient, n, v, lights, colors),
            Self::Phong(m) => m.rgb(ambient, n, v, lights, colors),
            Self::BlinnPhong(m) => m.rgb(ambient, n, v, lights, colors),
        }
    }
}

/// `model.terms(I_a, n, v, light)` for the model and light made from `p`.
pub fn eval_terms<T: Scalar>(
    model: Model,
    p: &Params,
    n: T::Vec3,
    l: T::Vec3,
    v: T::Vec3,
) -> Terms<T> {
    let light =
        Light::with_powers(l, T::from_f64(p.i_d), T::from_f64(p.i_s)).expect("valid powers");
    AnyModel::<T>::new(model, p).terms(T::from_f64(p.ambient), n, v, &light)
}

/// The normalized BRDF forms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BrdfForm {
    /// `LambertBrdf`.
    Lambert,
    /// `ModifiedPhongBrdf`.
    ModifiedPhong,
    /// `BlinnPhongBrdf` with the exact normalization.
    BlinnPhongExact,
    /// `BlinnPhongBrdf` with the popular `(n+8)/(8π)` normalization.
    BlinnPhongPopular,
}

/// Every BRDF form.
pub const BRDF_FORMS: [BrdfForm; 4] = [
    BrdfForm::Lambert,
    BrdfForm::ModifiedPhong,
    BrdfForm::BlinnPhongExact,
    BrdfForm::BlinnPhongPopular,
];

/// The parameters of a BRDF (any non-negative values: the BRDFs are made
/// with [`EnergyPolicy::Allow`], so the coefficients are kept as given).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrdfParams {
    /// `k_d`.
    pub k_d: f64,
    /// `k_s`.
    pub k_s: f64,
    /// The exponent `n`.
    pub exponent: f64,
    /// Which form.
    pub form: BrdfForm,
}

impl BrdfParams {
    /// Every number rounded to `T`.
    pub fn rounded<T: Scalar>(&self) -> Self {
        Self {
            k_d: T::round(self.k_d),
            k_s: T::round(self.k_s),
            exponent: T::round(self.exponent),
            form: self.form,
        }
    }
}

/// Random BRDF parameters.
pub fn brdf_params() -> impl Strategy<Value = BrdfParams> {
    (
        coefficient(),
        coefficient(),
        shininess(),
        prop::sample::select(BRDF_FORMS.to_vec()),
    )
        .prop_map(|(k_d, k_s, exponent, form)| BrdfParams {
            k_d,
            k_s,
            exponent,
            form,
        })
}

/// A type-erased BRDF of one of the forms (made with `EnergyPolicy::Allow`).
#[derive(Clone, Copy, Debug)]
pub enum AnyBrdf<T: Scalar> {
    /// Lambert.
    Lambert(LambertBrdf<T>),
    /// Modified Phong.
    ModifiedPhong(ModifiedPhongBrdf<T>),
    /// Blinn-Phong.
    BlinnPhong(BlinnPhongBrdf<T>),
}

impl<T: Scalar> AnyBrdf<T> {
    /// The BRDF made from `bp`.
    pub fn new(bp: &BrdfParams) -> Self {
        let (k_d, k_s, e) = (
            T::from_f64(bp.k_d),
            T::from_f64(bp.k_s),
            T::from_f64(bp.exponent),
        );
        let allow = EnergyPolicy::Allow;
        match bp.form {
            BrdfForm::Lambert => Self::Lambert(LambertBrdf::with_policy(k_d, allow).unwrap()),
            BrdfForm::ModifiedPhong => {
                Self::ModifiedPhong(ModifiedPhongBrdf::with_policy(k_d, k_s, e, allow).unwrap())
            }
            BrdfForm::BlinnPhongExact => Self::BlinnPhong(
                BlinnPhongBrdf::with_policy(k_d, k_s, e, BlinnPhongNormalization::Exact, allow)
                    .unwrap(),
            ),
            BrdfForm::BlinnPhongPopular => Self::BlinnPhong(
                BlinnPhongBrdf::with_policy(k_d, k_s, e, BlinnPhongNormalization::Popular, allow)
                    .unwrap(),
            ),
        }
    }

    /// `f(L, V)` (no cosine).
    pub fn eval(&self, n: T::Vec3, l: T::Vec3, v: T::Vec3) -> T {
        match self {
            Self::Lambert(b) => b.eval(n, l, v),
            Self::ModifiedPhong(b) => b.eval(n, l, v),
            Self::BlinnPhong(b) => b.eval(n, l, v),
        }
    }
}

/// `f(L, V)` of the BRDF made from `bp`.
pub fn eval_brdf<T: Scalar>(bp: &BrdfParams, n: T::Vec3, l: T::Vec3, v: T::Vec3) -> T {
    AnyBrdf::<T>::new(bp).eval(n, l, v)
}

// ---------------------------------------------------------------------------
// The independent f64 reference (explicit R and H, formulas from the paper
// and REFERENCE.md)
// ---------------------------------------------------------------------------

/// Exact `f64` copies of the `T` inputs `N`, `L`, `V`.
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    /// `N`.
    pub n: DVec3,
    /// `L`.
    pub l: DVec3,
    /// `V`.
    pub v: DVec3,
}

impl Geometry {
    /// The exact copies of `n`, `l`, `v`.
    pub fn of<T: Scalar>(n: T::Vec3, l: T::Vec3, v: T::Vec3) -> Self {
        Self {
            n: T::exact(n),
            l: T::exact(l),
            v: T::exact(v),
        }
    }

    /// `R = 2(N·L)N − L`, built explicitly.
    pub fn r(&self) -> DVec3 {
        2.0 * self.n.dot(self.l) * self.n - self.l
    }

    /// `R·V` with `R` built explicitly.
    pub fn r_dot_v(&self) -> f64 {
        self.r().dot(self.v)
    }

    /// `N·H` with `H = normalize(L + V)` built explicitly; `0` where `L = −V`.
    pub fn n_dot_h(&self) -> f64 {
        let s = self.l + self.v;
        let len = s.length();
        if len > 0.0 {
            self.n.dot(s / len)
        } else {
            0.0
        }
    }

    /// `max(|N|, |L|, |V|, 1)`.
    pub fn max_norm(&self) -> f64 {
        self.n
            .length()
            .max(self.l.length())
            .max(self.v.length())
            .max(1.0)
    }
}

/// `max(x, 0)^α` with `0⁰ = 1`.
pub fn lobe_pow(x: f64, alpha: f64) -> f64 {
    if alpha == 0.0 {
        1.0
    } else {
        x.max(0.0).powf(alpha)
    }
}

/// The reference `(ambient, diffuse, specular)` of an intensity model:
/// `k_a·I_a`, `k_d·i_d·max(N·L, 0)`, `k_s·i_s·max(cos, 0)^α` with `cos = R·V`
/// (Phong) or `N·H` (Blinn-Phong), and no highlight where `N·L ≤ 0`.
pub fn reference_terms(model: Model, p: &Params, g: &Geometry) -> [f64; 3] {
    let n_dot_l = g.n.dot(g.l);
    let ambient = p.k_a * p.ambient;
    let diffuse = p.k_d * p.i_d * n_dot_l.max(0.0);
    let lobe = match model {
        Model::Lambert => return [ambient, diffuse, 0.0],
        Model::Phong => g.r_dot_v(),
        Model::BlinnPhong => g.n_dot_h(),
    };
    let specular = if n_dot_l > 0.0 {
        p.k_s * p.i_s * lobe_pow(lobe, p.shininess)
    } else {
        0.0
    };
    [ambient, diffuse, specular]
}

/// The modified Phong lobe's normalization `(n+2)/(2π)`.
pub fn phong_norm(n: f64) -> f64 {
    (n + 2.0) / (2.0 * PI)
}

/// The exact Blinn-Phong normalization `(n+2)(n+4)/(8π(2^(−n/2) + n))`.
pub fn blinn_exact_norm(n: f64) -> f64 {
    (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-n / 2.0).exp2() + n))
}

/// The popular Blinn-Phong normalization `(n+8)/(8π)`.
pub fn blinn_popular_norm(n: f64) -> f64 {
    (n + 8.0) / (8.0 * PI)
}

/// The normal-incidence albedo per unit `k_s` of the popular normalization,
/// `g(n) = (n+8)(2^(−n/2)+n)/((n+2)(n+4))`.
pub fn popular_gain(n: f64) -> f64 {
    (n + 8.0) * ((-n / 2.0).exp2() + n) / ((n + 2.0) * (n + 4.0))
}

/// The specular lobe's normalization constant of a form (0 for Lambert).
pub fn brdf_norm(form: BrdfForm, n: f64) -> f64 {
    match form {
        BrdfForm::Lambert => 0.0,
        BrdfForm::ModifiedPhong => phong_norm(n),
        BrdfForm::BlinnPhongExact => blinn_exact_norm(n),
        BrdfForm::BlinnPhongPopular => blinn_popular_norm(n),
    }
}

/// The reference BRDF value `k_d/π + k_s·c(n)·max(cos, 0)^n`, zero unless
/// `N·L > 0` and `N·V > 0`.
pub fn reference_brdf(bp: &BrdfParams, g: &Geometry) -> f64 {
    if g.n.dot(g.l) <= 0.0 || g.n.dot(g.v) <= 0.0 {
        return 0.0;
    }
    let lobe = match bp.form {
        BrdfForm::Lambert => return bp.k_d / PI,
        BrdfForm::ModifiedPhong => g.r_dot_v(),
        _ => g.n_dot_h(),
    };
    bp.k_d / PI + bp.k_s * brdf_norm(bp.form, bp.exponent) * lobe_pow(lobe, bp.exponent)
}

// ---------------------------------------------------------------------------
// Sound intervals
// ---------------------------------------------------------------------------

/// A closed interval `[lo, hi]` of reals, with `f64` ends rounded outward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iv {
    /// The lower end.
    pub lo: f64,
    /// The upper end.
    pub hi: f64,
}

/// One `f64` rounding downwards: `x − 2u₆₄|x| − 2⁻¹⁰⁷⁴` is below every real
/// whose nearest `f64` is `x` (directed rounding is not on stable Rust).
fn down(x: f64) -> f64 {
    if x.is_infinite() {
        x
    } else {
        x - x.abs() * f64::EPSILON - f64::from_bits(1)
    }
}

/// One `f64` rounding upwards.
fn up(x: f64) -> f64 {
    -down(-x)
}

impl Iv {
    /// Every real.
    pub const ENTIRE: Iv = Iv {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// The exact value `x`.
    pub const fn point(x: f64) -> Iv {
        Iv { lo: x, hi: x }
    }

    /// `[lo, hi]` computed in `f64`: widened by one rounding.
    pub fn new(lo: f64, hi: f64) -> Iv {
        Iv {
            lo: down(lo),
            hi: up(hi),
        }
    }

    /// `x ± r`.
    pub fn around(x: f64, r: f64) -> Iv {
        Iv::new(down(x - r), up(x + r))
    }

    /// `self + o`.
    pub fn add(self, o: Iv) -> Iv {
        Iv::new(self.lo + o.lo, self.hi + o.hi)
    }

    /// `−self` (exact).
    pub fn neg(self) -> Iv {
        Iv {
            lo: -self.hi,
            hi: -self.lo,
        }
    }

    /// `self − o`.
    pub fn sub(self, o: Iv) -> Iv {
        self.add(o.neg())
    }

    /// `self · o`. A `0·∞` (an unbounded factor times a possibly zero one)
    /// gives [`Iv::ENTIRE`]: the code may then return anything, even NaN,
    /// which no interval contains, so such a NaN still fails the test.
    pub fn mul(self, o: Iv) -> Iv {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        if p.iter().any(|x| x.is_nan()) {
            return Iv::ENTIRE;
        }
        let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Iv::new(lo, hi)
    }

    /// `self / o`; [`Iv::ENTIRE`] if `o` contains 0.
    pub fn div(self, o: Iv) -> Iv {
        if o.lo <= 0.0 && o.hi >= 0.0 {
            return Iv::ENTIRE;
        }
        let q = [
            self.lo / o.lo,
            self.lo / o.hi,
            self.hi / o.lo,
            self.hi / o.hi,
        ];
        if q.iter().any(|x| x.is_nan()) {
            return Iv::ENTIRE;
        }
        let lo = q.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Iv::new(lo, hi)
    }

    /// `sqrt` of the non-negative part.
    pub fn sqrt(self) -> Iv {
        Iv::new(self.lo.max(0.0).sqrt(), self.hi.max(0.0).sqrt())
    }

    /// `max(self, 0)`.
    pub fn max0(self) -> Iv {
        Iv {
            lo: self.lo.max(0.0),
            hi: self.hi.max(0.0),
        }
    }

    /// `max(self, 0)^α` with `x⁰ = 1` (monotone non-decreasing in `x`).
    /// `f64::powf` is within 1 ULP, covered by [`Iv::new`]'s widening.
    pub fn pow(self, alpha: f64) -> Iv {
        if alpha == 0.0 {
            return Iv::point(1.0);
        }
        let s = self.max0();
        Iv::new(s.lo.powf(alpha), s.hi.powf(alpha))
    }

    /// The smallest interval containing both.
    pub fn hull(self, o: Iv) -> Iv {
        Iv {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    /// Every value within relative `e` and absolute `tiny` of the interval.
    pub fn widen(self, e: f64, tiny: f64) -> Iv {
        Iv::new(
            down(self.lo - self.lo.abs() * e - tiny),
            up(self.hi + self.hi.abs() * e + tiny),
        )
    }

    /// One rounding to `T`: `x(1 ± u) ± tiny`.
    pub fn round<T: Scalar>(self) -> Iv {
        self.widen(T::U, T::TINY)
    }

    /// One `powf` in `T`: within 1 ULP, `x(1 ± ε) ± tiny`.
    pub fn round_pow<T: Scalar>(self) -> Iv {
        self.widen(T::eps(), T::TINY)
    }

    /// `lo ≤ x ≤ hi` (false for NaN).
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// The largest distance from `x` to a point of the interval: a bound on
    /// `|y − x|` for every `y` in it.
    pub fn distance_bound(self, x: f64) -> f64 {
        (self.hi - x).max(x - self.lo)
    }

    /// `hi − lo`.
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }
}

/// A dot product as the code computes it: the rounded result lies within
/// `err` of `value`.
#[derive(Clone, Copy, Debug)]
pub struct Dot {
    /// The `f64` dot product of the exact inputs.
    pub value: f64,
    /// `γ₃(u_T)·Σ|xᵢyᵢ|` (the code's rounding) + `γ₃(u₆₄)·Σ|xᵢyᵢ|` (that
    /// of `value`) + underflow + any extra perturbation of the inputs.
    pub err: f64,
}

impl Dot {
    /// The dot product `x·y` computed in `T`, perturbed by at most `extra`.
    ///
    /// Where `extra > 0` the inputs are perturbed (rotated), so the
    /// rotation-invariant `|x||y| ≥ Σ|xᵢyᵢ|` is used for the magnitude, with
    /// a `10⁻³` margin for the change of the norms.
    pub fn new<T: Scalar>(x: DVec3, y: DVec3, extra: f64) -> Dot {
        let abs = if extra > 0.0 {
            x.length() * y.length() * (1.0 + 1e-3)
        } else {
            x.abs().dot(y.abs()) * (1.0 + 4.0 * U64)
        };
        Dot {
            value: x.dot(y),
            err: (gamma(3.0, T::U) + gamma(3.0, U64)) * abs + 5.0 * T::TINY + extra,
        }
    }

    /// `value ± err`.
    pub fn iv(self) -> Iv {
        Iv::around(self.value, self.err)
    }

    /// The computed value is surely `> 0`.
    pub fn surely_positive(self) -> bool {
        self.value - self.err > 0.0
    }

    /// The computed value is surely `≤ 0`.
    pub fn surely_non_positive(self) -> bool {
        self.value + self.err <= 0.0
    }
}

/// The three cosines `N·L`, `N·V`, `L·V` as the code computes them.
#[derive(Clone, Copy, Debug)]
pub struct Cosines {
    /// `N·L`.
    pub nl: Dot,
    /// `N·V`.
    pub nv: Dot,
    /// `L·V`.
    pub lv: Dot,
}

impl Cosines {
    /// The cosines of `g`, each perturbed by at most `extra` (used for the
    /// rotation test, where the rotated inputs differ from `g`).
    pub fn new<T: Scalar>(g: &Geometry, extra: f64) -> Self {
        Self {
            nl: Dot::new::<T>(g.n, g.l, extra),
            nv: Dot::new::<T>(g.n, g.v, extra),
            lv: Dot::new::<T>(g.l, g.v, extra),
        }
    }
}

/// What the kernel's `R·V = 2(N·L)(N·V) − L·V` may compute in `T`: the
/// product `(2â)·b̂` and the difference are each rounded once. It contains
/// the exact `R·V`, since `(2(N·L)N − L)·V = 2(N·L)(N·V) − L·V` for any
/// vectors.
pub fn phong_lobe<T: Scalar>(c: &Cosines) -> Iv {
    let two_a = c.nl.iv().mul(Iv::point(2.0));
    two_a
        .mul(c.nv.iv())
        .round::<T>()
        .sub(c.lv.iv())
        .round::<T>()
}

/// What the kernel's `N·H = (N·L + N·V)/sqrt(2 + 2 L·V)` may compute in
/// `T`, hulled with the explicit `N·normalize(L + V)` (which uses `|L + V|²
/// = |L|² + |V|² + 2 L·V` rather than `2 + 2 L·V`), so that the result
/// contains both. The kernel selects 0 where its `2 + 2 L·V ≤ 0`.
pub fn blinn_lobe<T: Scalar>(c: &Cosines, g: &Geometry) -> Iv {
    let two = Iv::point(2.0);
    let s2_exact = (g.l + g.v).length_squared();
    let h_len2 =
        c.lv.iv()
            .mul(two)
            .add(two)
            .round::<T>()
            .hull(Iv::around(s2_exact, 8.0 * U64 * s2_exact));
    if h_len2.hi <= 0.0 {
        return Iv::point(0.0);
    }
    let num = c.nl.iv().add(c.nv.iv()).round::<T>();
    let n_dot_h = num.div(h_len2.sqrt().round::<T>()).round::<T>();
    if h_len2.lo <= 0.0 {
        n_dot_h.hull(Iv::point(0.0))
    } else {
        n_dot_h
    }
}

/// What the code may return for each term and the total.
#[derive(Clone, Copy, Debug)]
pub struct AllowedTerms {
    /// `k_a·I_a`.
    pub ambient: Iv,
    /// The diffuse term.
    pub diffuse: Iv,
    /// The specular term.
    pub specular: Iv,
    /// `(ambient + diffuse) + specular`.
    pub total: Iv,
}

/// The interval of every value the code's rounded evaluation of `model` may
/// return for the inputs `g` (exact copies of `T` vectors) and the
/// parameters `p` (already rounded to `T`), when each cosine may further
/// be off by `extra`.
///
/// It follows the code's operations: `k_a·I_a`; `(k_d·i_d)·max(N·L, 0)`;
/// `(k_s·i_s)·pow(max(cos, 0), α)`, selected to 0 where the computed
/// `N·L ≤ 0` (both branches where the sign of `N·L` is within rounding);
/// total `(ambient + diffuse) + specular`. Every product, sum and root is
/// one rounding in `T`, `powf` 1 ULP.
pub fn allowed_terms<T: Scalar>(
    model: Model,
    p: &Params,
    g: &Geometry,
    extra: f64,
) -> AllowedTerms {
    let c = Cosines::new::<T>(g, extra);
    let product = |x: f64, y: f64| Iv::point(x).mul(Iv::point(y)).round::<T>();
    let ambient = product(p.k_a, p.ambient);
    let diffuse = product(p.k_d, p.i_d).mul(c.nl.iv().max0()).round::<T>();
    let specular = if model == Model::Lambert {
        Iv::point(0.0)
    } else {
        let lobe = if model == Model::Phong {
            phong_lobe::<T>(&c)
        } else {
            blinn_lobe::<T>(&c, g)
        };
        let pow = if p.shininess == 0.0 {
            Iv::point(1.0)
        } else {
            lobe.pow(p.shininess).round_pow::<T>()
        };
        let lit = product(p.k_s, p.i_s).mul(pow).round::<T>();
        if c.nl.surely_positive() {
            lit
        } else if c.nl.surely_non_positive() {
            Iv::point(0.0)
        } else {
            lit.hull(Iv::point(0.0))
        }
    };
    let total = ambient.add(diffuse).round::<T>().add(specular).round::<T>();
    AllowedTerms {
        ambient,
        diffuse,
        specular,
        total,
    }
}

/// The interval of every value the code's `f(L, V)` may return, as
/// [`allowed_terms`]: `k_d·(1/π)_T`; the lobe constant `k_s·c(n)` computed
/// in `f64` (≤ 13 roundings of `u₆₄` in the code and as many in
/// [`brdf_norm`], so within `32u₆₄`) and rounded to `T`; then
/// `fl(fl(c·pow) + k_d/π)`, selected to 0 where the computed `N·L ≤ 0` or
/// `N·V ≤ 0`. `bp` holds the coefficients the BRDF actually has.
pub fn allowed_brdf<T: Scalar>(bp: &BrdfParams, g: &Geometry, extra: f64) -> Iv {
    let c = Cosines::new::<T>(g, extra);
    // `T::FRAC_1_PI` is 1/π rounded to T; `FRAC_1_PI` is within u₆₄ of 1/π.
    let one_over_pi = Iv::point(FRAC_1_PI).widen(U64, 0.0).round::<T>();
    let k_d_over_pi = Iv::point(bp.k_d).mul(one_over_pi).round::<T>();
    let lit = if bp.form == BrdfForm::Lambert {
        k_d_over_pi
    } else {
        let norm = Iv::point(bp.k_s * brdf_norm(bp.form, bp.exponent))
            .widen(32.0 * U64, 0.0)
            .round::<T>();
        let lobe = if bp.form == BrdfForm::ModifiedPhong {
            phong_lobe::<T>(&c)
        } else {
            blinn_lobe::<T>(&c, g)
        };
        let pow = if bp.exponent == 0.0 {
            Iv::point(1.0)
        } else {
            lobe.pow(bp.exponent).round_pow::<T>()
        };
        norm.mul(pow).round::<T>().add(k_d_over_pi).round::<T>()
    };
    if c.nl.surely_positive() && c.nv.surely_positive() {
        lit
    } else if c.nl.surely_non_positive() || c.nv.surely_non_positive() {
        Iv::point(0.0)
    } else {
        lit.hull(Iv::point(0.0))
    }
}

// ---------------------------------------------------------------------------
// Closed-form bounds on the lobe cosines
// ---------------------------------------------------------------------------

/// A closed-form bound on `|R·V computed − R·V exact|` for inputs of norm
/// at most `m`: with `g = γ₃m²` the error of one dot product,
/// `|2âb̂ − 2ab| ≤ 4m²g + 2g²`, the product rounds by `≤ 2u(m² + g)²`,
/// `|ĉ − c| ≤ g`, and the difference rounds by `≤ u(2(m² + g)² + m² + g)`:
/// about `(5γ₃ + 5u)m⁴ ≈ 20u = 10ε`.
pub fn phong_lobe_error(u: f64, m: f64) -> f64 {
    let m2 = m * m;
    let g = gamma(3.0, u) * m2;
    let big = (m2 + g) * (m2 + g);
    4.0 * m2 * g + 2.0 * g * g + 2.0 * u * big + g + u * (2.0 * big + m2 + g)
}

/// A closed-form bound on `|N·H computed − N·normalize(L+V)|`, or `None`
/// where it is unbounded (`|L + V|` within rounding of 0).
///
/// With `a = N·L`, `b = N·V`, `c = L·V`, `S = |L + V|`, `d = |L|² + |V|² − 2`
/// and `g = γ₃m²`: the numerator `fl(â + b̂)` is within
/// `e = 2g + u(|a + b| + 2g)` of `a + b`; `fl(2ĉ + 2)` within
/// `Δ = |d| + 2g + u(|2 + 2c| + 2g)` of `S²`, so the computed root is `S·k` with `k ∈ [sqrt(1 − Δ/S²)(1 − u),
/// sqrt(1 + Δ/S²)(1 + u)]`; the quotient rounds once more. Hence
/// `|N·Ĥ − N·H| ≤ e/S·(1 + r)(1 + u) + |N·H|((1 + r)(1 + u) − 1)`, `r =
/// 1/(sqrt(1 − Δ/S²)(1 − u)) − 1`, which grows like `g/S²` as `L → −V`.
pub fn blinn_lobe_error(u: f64, g: &Geometry) -> Option<f64> {
    let m = g.max_norm();
    let gg = gamma(3.0, u) * m * m;
    let (a, b, c) = (g.n.dot(g.l), g.n.dot(g.v), g.l.dot(g.v));
    let s2 = (g.l + g.v).length_squared();
    let d = g.l.length_squared() + g.v.length_squared() - 2.0;
    let e = 2.0 * gg + u * ((a + b).abs() + 2.0 * gg);
    let delta = d.abs() + 2.0 * gg + u * ((2.0 + 2.0 * c).abs() + 2.0 * gg);
    if delta >= s2 / 2.0 {
        return None;
    }
    let s = s2.sqrt();
    let r = 1.0 / ((1.0 - delta / s2).sqrt() * (1.0 - u)) - 1.0;
    let n_dot_h = g.n_dot_h().abs();
    Some(e / s * (1.0 + r) * (1.0 + u) + n_dot_h * ((1.0 + r) * (1.0 + u) - 1.0))
}

/// A small absolute slack for comparisons computed in `f64` from values of
/// magnitude up to `m⁴` (≤ 16 roundings of `u₆₄` each).
pub fn f64_slack(m: f64) -> f64 {
    32.0 * U64 * m.powi(4) + 1e-300
}

/// `R` rotated about `axis` by `angle` in `f64` (for building inputs).
pub fn rotate_d(axis: DVec3, angle: f64, v: DVec3) -> DVec3 {
    DQuat::from_axis_angle(axis.normalize(), angle) * v
}
