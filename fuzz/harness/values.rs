//! Floats and vectors decoded from fuzzer bytes, biased towards the inputs
//! that break numerical code: exact zeros of both signs, subnormals, the
//! largest finite values, ±∞, NaN, and (for vectors) the geometric edges of
//! the models: grazing light, the mirror direction, `L = −V`.
//!
//! Every value is produced in `f64` as the exact copy of a value of the
//! scalar type under test (`f32` or `f64`), so that the `f64` reference of
//! `tests/simd_common` sees exactly what the crate sees.

use shading::{Error, Real};

use crate::bytes::Bytes;
use crate::simd_common::{dot3, normalize3, perturb, reflect3, scale3, Rng};

/// What the harnesses need of `f32` and `f64` beyond [`Real`].
pub trait Float: Real {
    /// `true` for `f32`.
    const SINGLE: bool;
    /// The smallest positive subnormal, widened.
    const MIN_SUB: f64;
    /// The largest finite value, widened.
    const MAX_FINITE: f64;
    /// A quiet NaN with a payload no computation produces: what every
    /// output slot the batch must not write holds before and after.
    fn sentinel() -> Self;
    /// The bits (zero-extended for `f32`).
    fn bits(self) -> u64;
    /// The value with these bits (the low 32 for `f32`).
    fn from_raw(bits: u64) -> Self;
}

impl Float for f32 {
    const SINGLE: bool = true;
    const MIN_SUB: f64 = 1.401_298_464_324_817e-45;
    const MAX_FINITE: f64 = f32::MAX as f64;
    fn sentinel() -> Self {
        f32::from_bits(0x7fc5_a5a5)
    }
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
    fn from_raw(bits: u64) -> Self {
        f32::from_bits(bits as u32)
    }
}

impl Float for f64 {
    const SINGLE: bool = false;
    const MIN_SUB: f64 = 5e-324;
    const MAX_FINITE: f64 = f64::MAX;
    fn sentinel() -> Self {
        f64::from_bits(0x7ff8_a5a5_a5a5_a5a5)
    }
    fn bits(self) -> u64 {
        self.to_bits()
    }
    fn from_raw(bits: u64) -> Self {
        f64::from_bits(bits)
    }
}

/// `x` rounded to `T` and widened back (exact); NaN stays NaN.
pub fn round<T: Float>(x: f64) -> f64 {
    T::from_f64(x).to_f64()
}

pub fn round3<T: Float>(a: [f64; 3]) -> [f64; 3] {
    a.map(round::<T>)
}

/// The edge values every parameter is drawn from now and then (rounded
/// to `T` by the caller: `f64`-only values become 0 or ±∞ in `f32`).
pub const EDGES: [f64; 30] = [
    0.0,
    -0.0,
    1.0,
    0.5,
    2.0,
    1.175_494_350_822_287_5e-38, // f32::MIN_POSITIVE
    1.401_298_464_324_817e-45,   // the smallest f32 subnormal
    3.402_823_466_385_288_6e38,  // f32::MAX
    f64::MIN_POSITIVE,
    5e-324,
    f64::MAX,
    1e-30,
    1e30,
    0.999_999_940_395_355_2, // 1 − 2^-24
    1.000_000_119_209_289_6, // 1 + 2^-23
    127.0,
    128.0,
    128.5,
    129.0,
    1e4,
    1e5,
    1e-7,
    3e38,
    1e300,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    -1.0,
    -1.401_298_464_324_817e-45,
    -f64::MIN_POSITIVE,
];

/// A parameter: mostly `nice(byte)` (a value in the parameter's usual
/// range), sometimes an edge value, sometimes raw bits of `T`.
pub fn param<T: Float>(b: &mut Bytes, nice: fn(u8) -> f64) -> f64 {
    match b.u8() {
        0..=199 => round::<T>(nice(b.u8())),
        200..=239 => round::<T>(b.pick(&EDGES)),
        _ => T::from_raw(b.u64()).to_f64(),
    }
}

/// A coefficient or power in `[0, 1]`, 0 and 1 exactly included.
pub fn unit_interval(x: u8) -> f64 {
    f64::from(x) / 255.0
}

/// A coefficient or power in `[0, 2)`, mostly 1.
pub fn around_one(x: u8) -> f64 {
    if x < 96 {
        1.0
    } else {
        f64::from(x - 96) / 80.0
    }
}

/// A shininess or exponent: the exponents the tests single out (integral
/// ones take the fast tier's squaring path), small integers, or spread
/// over `[0, 10⁴]`.
pub fn shininess(x: u8) -> f64 {
    const ALPHAS: [f64; 12] = [
        0.0, 0.5, 1.0, 2.0, 7.3, 8.8, 32.0, 37.5, 100.5, 128.0, 1000.0, 1e4,
    ];
    match x {
        0..=95 => ALPHAS[usize::from(x) % ALPHAS.len()],
        96..=191 => f64::from(x - 96),
        _ => (f64::from(x - 192) / 63.0).powi(4) * 1e4,
    }
}

/// Unit vectors the models treat specially: axes, signed zeros, a
/// Pythagorean triple (exact in binary), the diagonal.
const UNIT_EDGES: [[f64; 3]; 12] = [
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.6, 0.8],
    [0.6, 0.0, -0.8],
    [-0.0, -0.0, 1.0],
    [0.0, -0.0, -1.0],
    [
        0.577_350_269_189_625_8,
        0.577_350_269_189_625_8,
        0.577_350_269_189_625_8,
    ],
    [1e-20, 0.0, 1.0],
];

/// The angles off a plane (radians) that grazing directions are tilted by.
const TILTS: [f64; 8] = [0.0, 1e-7, -1e-7, 1e-4, -1e-4, 1e-30, -1e-30, 0.01];

/// A unit vector orthogonal to `a` (non-zero, finite), tilted by `delta`
/// towards `a`.
fn grazing(a: [f64; 3], delta: f64, twist: u8) -> [f64; 3] {
    let helper = match twist % 3 {
        0 => [1.0, 0.0, 0.0],
        1 => [0.0, 1.0, 0.0],
        _ => [0.3, -0.5, 0.8],
    };
    let mut t = cross3(a, helper);
    if dot3(t, t) < 1e-12 {
        t = cross3(a, [0.0, 0.0, 1.0]);
    }
    let t = normalize3(t);
    let a = normalize3(a);
    let (s, c) = delta.sin_cos();
    normalize3([
        t[0] * c + a[0] * s,
        t[1] * c + a[1] * s,
        t[2] * c + a[2] * s,
    ])
}

fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Finite and not too short to normalize.
pub fn usable(a: [f64; 3]) -> bool {
    a.iter().all(|c| c.is_finite()) && dot3(a, a) > 1e-20
}

/// A unit vector from 4 bytes: `z` and the azimuth on a 2^16 grid.
fn spherical(b: &mut Bytes) -> [f64; 3] {
    let z = f64::from(b.u16()) / 65535.0 * 2.0 - 1.0;
    let phi = f64::from(b.u16()) / 65536.0 * core::f64::consts::TAU;
    let r = (1.0 - z * z).max(0.0).sqrt();
    [r * phi.cos(), r * phi.sin(), z]
}

/// The vectors no unit-vector precondition allows: NaN and infinite
/// components, zero and subnormal vectors, huge and scaled ones.
fn special<T: Float>(b: &mut Bytes) -> [f64; 3] {
    let k = usize::from(b.u8()) % 3;
    let mut u = spherical(b);
    match b.u8() % 12 {
        0 => u[k] = f64::NAN,
        1 => u[k] = f64::INFINITY,
        2 => u[k] = f64::NEG_INFINITY,
        3 => u = [0.0; 3],
        4 => u = [-0.0; 3],
        5 => u = scale3(u, T::MIN_SUB * 4.0),
        6 => u = [T::MAX_FINITE; 3],
        7 => {
            u = scale3(
                u,
                b.pick(&[2.0, 0.5, 1e-20, 1e20, -1.0, 1e-40, 3e38, 1.001]),
            )
        }
        8 => u = [f64::NAN; 3],
        9 => u = [f64::INFINITY, f64::NEG_INFINITY, 0.0],
        10 => u = [T::MIN_SUB, -T::MIN_SUB, 1.0],
        _ => u[k] = -0.0,
    }
    u
}

/// The role of a direction in a sample, for the relations between them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Normal,
    Light,
    View,
}

/// A direction of `role` rounded to `T`: unit (random or an edge), one of
/// the geometric edges relative to the sample's normal `n` and light `l`
/// where given, a special (non-unit) vector, or raw bits.
pub fn direction<T: Float>(
    b: &mut Bytes,
    role: Role,
    n: Option<[f64; 3]>,
    l: Option<[f64; 3]>,
) -> [f64; 3] {
    let v = match b.u8() {
        0..=119 => spherical(b),
        120..=149 => b.pick(&UNIT_EDGES),
        150..=199 => related(b, role, n, l).unwrap_or_else(|| spherical(b)),
        200..=235 => special::<T>(b),
        _ => [0; 3].map(|_| T::from_raw(b.u64()).to_f64()),
    };
    round3::<T>(v)
}

/// The light on the terminator (`N·L ≈ 0`), at or opposite `N`; the view in
/// the mirror direction (the highlight's peak), near it, at `−L` (no half
/// vector), at `L`, at `N`, or grazing.
fn related(
    b: &mut Bytes,
    role: Role,
    n: Option<[f64; 3]>,
    l: Option<[f64; 3]>,
) -> Option<[f64; 3]> {
    let n = n.filter(|&n| usable(n))?;
    let sel = b.u8();
    match role {
        Role::Normal => None,
        Role::Light => Some(match sel % 4 {
            0 => n,
            1 => scale3(n, -1.0),
            _ => grazing(n, b.pick(&TILTS), b.u8()),
        }),
        Role::View => {
            let l = l.filter(|&l| usable(l))?;
            Some(match sel % 7 {
                0 => reflect3(l, n),
                1 => {
                    let r = reflect3(l, n);
                    if !usable(r) {
                        return None;
                    }
                    let theta = b.pick(&[1e-6, 1e-3, 0.05, 0.3]);
                    perturb(&mut Rng::new(b.u64()), normalize3(r), theta)
                }
                2 => scale3(l, -1.0),
                3 => l,
                4 => n,
                _ => grazing(n, b.pick(&TILTS), b.u8()),
            })
        }
    }
}

/// `|v|² − 1` within the crate's debug-assertion tolerance (1e-3) with a
/// margin for how `T` rounds `|v|²`, or a NaN component (which passes the
/// assertion: NaN input is documented to give NaN).
pub fn unit_enough(v: [f64; 3]) -> bool {
    v.iter().any(|c| c.is_nan()) || (dot3(v, v) - 1.0).abs() <= 0.9e-3
}

/// Whether a scalar function with a unit-vector precondition may be called
/// on these vectors: always without debug assertions (the fuzz builds,
/// `cargo fuzz run -O`), else only where the `debug_assert!` holds (the
/// replay under `cargo test`), so that a replay never stops at an
/// assertion the documentation announces.
pub fn precondition_ok(vs: &[[f64; 3]]) -> bool {
    !cfg!(debug_assertions) || vs.iter().all(|&v| unit_enough(v))
}

/// `v` if it passes the unit check, else `v` normalized (in `f64`, then
/// rounded), else a NaN vector: for `Light::new`, whose direction the
/// crate checks with `debug_assert!`, so that a case decodes the same with
/// and without debug assertions.
pub fn unit_or_nan<T: Float>(v: [f64; 3]) -> [f64; 3] {
    if unit_enough(v) {
        return v;
    }
    if usable(v) {
        let u = round3::<T>(normalize3(v));
        if unit_enough(u) {
            return u;
        }
    }
    [f64::NAN, 0.0, 1.0]
}

/// A `T` vector of the glam type `V` from exact components.
pub fn vector<V: shading::Vector3>(a: [f64; 3]) -> V {
    let c = a.map(<V::Scalar as Real>::from_f64);
    V::new(c[0], c[1], c[2])
}

/// The exact components of a vector.
pub fn exact<V: shading::Vector3>(v: V) -> [f64; 3] {
    v.to_array().map(Real::to_f64)
}

/// The error a constructor must return for parameters given in signature
/// order: the first that is NaN, infinite or negative, with its value.
pub fn first_invalid(params: &[(&'static str, f64)]) -> Option<(&'static str, f64)> {
    params
        .iter()
        .copied()
        .find(|&(_, x)| !(x.is_finite() && x >= 0.0))
}

/// Checks a constructor's result against [`first_invalid`]; an energy
/// gain is allowed only where `energy_gain_allowed` (the `Reject` policy).
pub fn check_validation<M>(
    what: &str,
    result: &Result<M, Error>,
    params: &[(&'static str, f64)],
    energy_gain_allowed: bool,
) -> Result<(), String> {
    let want = first_invalid(params);
    match (result, want) {
        (Ok(_), None) => Ok(()),
        (Err(Error::EnergyGain { .. }), None) if energy_gain_allowed => Ok(()),
        (Err(Error::InvalidParameter { name, value, .. }), Some((want_name, want_value)))
            if *name == want_name && value.to_bits() == want_value.to_bits()
                || (*name == want_name && value.is_nan() && want_value.is_nan()) =>
        {
            Ok(())
        }
        (Ok(_), Some((name, value))) => Err(format!(
            "[validation] {what} accepted {name} = {value:e} (parameters {params:?})"
        )),
        (Err(e), want) => Err(format!(
            "[validation] {what}: got {e:?}, want the error for {want:?} (parameters {params:?})"
        )),
    }
}
