//! The `params` fuzz target's decoder and checks, shared with
//! `tests/fuzz_regressions.rs`.
//!
//! An input is a sequence of operations (up to 32), each one byte (the
//! high bit picks `f64` over `f32`) followed by its arguments: every public
//! constructor (models, lights, colours, BRDFs under each energy policy,
//! sampling lobes, the roughness conversions), then the scalar functions
//! on what it built (evaluation, RGB, sampling, densities, inverses, the
//! vector and frame helpers, `verify`), the batch entry points' argument
//! checks, and with `serde` deserialization of raw bytes and of generated
//! JSON-ish documents into every `Deserialize` type.
//!
//! The requirement is that nothing panics. On top of that, only outcomes
//! the documentation states are asserted: constructors reject exactly the
//! invalid parameters, naming the first; energy policies do what they say;
//! samplers never return a sample with a density that is not `> 0` or a
//! weight that is not finite, and batches write nothing on error;
//! deserializing never yields an invalid value (it equals what its
//! constructor makes of its own fields) and a valid `f32` value
//! round-trips through JSON.
//!
//! Calls whose unit-vector preconditions the crate checks with
//! `debug_assert!` get arbitrary vectors in the fuzz builds (`cargo fuzz
//! run -O`, no debug assertions); where debug assertions are on (the replay
//! under `cargo test`) they are skipped for vectors that violate them
//! ([`precondition_ok`]).

use shading::batch::{BatchOptions, Directions, SoaSlices, SoaVecs};
use shading::sampling::{
    exponent_to_roughness, roughness_to_exponent, sin_cos_turns, BlinnPhongLobe, CosineLobe,
    Lobe as SampleLobe, LobeSampler, PhongLobe, SampleBrdf, SampleOutput,
};
use shading::simd::Backend;
use shading::{
    angle_between, half_vector, reflect, reflect_incident, spherical_direction, BlinnPhong,
    BlinnPhongBrdf, BlinnPhongNormalization, Brdf, ColoredLight, Cosines, EnergyPolicy, Error,
    Frame, Lambert, LambertBrdf, Light, ModifiedPhongBrdf, Phong, PowTier, ShadingModel, SoaVec3,
    SurfaceColor, Terms, Vector3,
};

use crate::bytes::Bytes;
use crate::values::{
    around_one, check_validation, direction, param, precondition_ok, shininess, unit_interval,
    vector, Float, Role, EDGES,
};

/// Operations per input at most (so one input stays fast).
const MAX_OPS: usize = 32;

/// Runs the operations `data` decodes to; `Err` names a violated
/// documented outcome. Returns the number of operations run.
pub fn check(data: &[u8]) -> Result<usize, String> {
    let mut b = Bytes::new(data);
    let mut ops = 0;
    loop {
        let op = b.u8();
        let r = if op & 0x80 == 0 {
            operation::<f32>(op & 0x7f, &mut b)
        } else {
            operation::<f64>(op & 0x7f, &mut b)
        };
        r.map_err(|e| format!("operation {ops} (byte {op:#04x}): {e}"))?;
        ops += 1;
        if !b.has_input() || ops >= MAX_OPS {
            return Ok(ops);
        }
    }
}

/// The number of distinct operations (the op byte is taken modulo this).
pub const OPERATIONS: u8 = 17;

fn operation<T: Float + Deser>(op: u8, b: &mut Bytes) -> Result<(), String> {
    match op % OPERATIONS {
        0 => lambert::<T>(b),
        1 => glossy::<T>(b, false),
        2 => glossy::<T>(b, true),
        3 => light::<T>(b),
        4 => terms::<T>(b),
        5 => lambert_brdf::<T>(b),
        6 => modified_phong_brdf::<T>(b),
        7 => blinn_phong_brdf::<T>(b),
        8 => lobes::<T>(b),
        9 => roughness::<T>(b),
        10 => geometry::<T>(b),
        11 => verify(b),
        12 => sample_batch::<T>(b),
        13 => batch_arguments::<T>(b),
        14 => T::raw_bytes(b),
        15 => T::documents(b),
        _ => T::round_trips(b),
    }
}

// ===========================================================================
// Inputs
// ===========================================================================

fn t<T: Float>(x: f64) -> T {
    T::from_f64(x)
}

/// Any vector (unit, edge, special or raw), as `V`.
fn dir<T: Float, V: Vector3<Scalar = T>>(b: &mut Bytes, role: Role) -> (V, [f64; 3]) {
    let a = direction::<T>(b, role, None, None);
    (vector(a), a)
}

/// A sample point `[u₁, u₂]`, mostly in `[0, 1)`, sometimes anything.
fn unit_square<T: Float>(b: &mut Bytes) -> [T; 2] {
    let mut one = || -> T {
        if b.u8() < 224 {
            t(f64::from(b.u32()) / 4_294_967_296.0)
        } else {
            t(param::<T>(b, unit_interval))
        }
    };
    [one(), one()]
}

fn policy(b: &mut Bytes) -> EnergyPolicy {
    b.pick(&[
        EnergyPolicy::Reject,
        EnergyPolicy::Rescale,
        EnergyPolicy::Allow,
    ])
}

fn normalization(b: &mut Bytes) -> BlinnPhongNormalization {
    if b.u8() & 1 == 0 {
        BlinnPhongNormalization::Exact
    } else {
        BlinnPhongNormalization::Popular
    }
}

/// Up to three lights; a direction that would fail `Light::new`'s debug
/// assertion is replaced by `+z` where debug assertions are on.
fn lights<T: Float>(b: &mut Bytes) -> Vec<Light<T>> {
    let count = usize::from(b.u8() % 4);
    (0..count)
        .filter_map(|_| {
            let (d, a) = dir::<T, T::Vec3>(b, Role::Light);
            let d = if precondition_ok(&[a]) {
                d
            } else {
                vector([0.0, 0.0, 1.0])
            };
            Light::with_powers(
                d,
                t(param::<T>(b, around_one)),
                t(param::<T>(b, around_one)),
            )
            .ok()
        })
        .collect()
}

fn color<T: Float>(b: &mut Bytes) -> T::Vec3 {
    vector([0; 3].map(|_| param::<T>(b, unit_interval)))
}

fn surface<T: Float>(b: &mut Bytes) -> SurfaceColor<T::Vec3> {
    match b.u8() % 3 {
        0 => SurfaceColor::plastic(color::<T>(b)),
        1 => SurfaceColor::metal(color::<T>(b)),
        _ => SurfaceColor {
            ambient: color::<T>(b),
            diffuse: color::<T>(b),
            specular: color::<T>(b),
        },
    }
}

// ===========================================================================
// Intensity models
// ===========================================================================

fn lambert<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let (k_d, k_a) = (param::<T>(b, unit_interval), param::<T>(b, around_one));
    let r = Lambert::new(t::<T>(k_d)).and_then(|m| m.with_ambient(t(k_a)));
    check_validation("Lambert", &r, &[("k_d", k_d), ("k_a", k_a)], false)?;
    if let Ok(m) = r {
        if m.k_d().to_f64() != k_d || m.ambient_coefficient().to_f64() != k_a {
            return Err(format!("Lambert changed its parameters: {m:?}"));
        }
        evaluate(&m, b);
    }
    Ok(())
}

fn glossy<T: Float>(b: &mut Bytes, blinn: bool) -> Result<(), String> {
    let (k_d, k_s) = (param::<T>(b, unit_interval), param::<T>(b, unit_interval));
    let (a, k_a) = (param::<T>(b, shininess), param::<T>(b, around_one));
    let params = [("k_d", k_d), ("k_s", k_s), ("shininess", a), ("k_a", k_a)];
    if blinn {
        let r = BlinnPhong::new(t::<T>(k_d), t(k_s), t(a)).and_then(|m| m.with_ambient(t(k_a)));
        check_validation("BlinnPhong", &r, &params, false)?;
        if let Ok(m) = r {
            evaluate(&m, b);
        }
    } else {
        let r = Phong::new(t::<T>(k_d), t(k_s), t(a)).and_then(|m| m.with_ambient(t(k_a)));
        check_validation("Phong", &r, &params, false)?;
        if let Ok(m) = r {
            evaluate(&m, b);
        }
    }
    Ok(())
}

/// Every scalar evaluation of an intensity model, on arbitrary inputs.
fn evaluate<T: Float, M: ShadingModel<T>>(m: &M, b: &mut Bytes) {
    let ambient = t::<T>(param::<T>(b, unit_interval));
    let (n, na) = dir::<T, T::Vec3>(b, Role::Normal);
    let (v, va) = dir::<T, T::Vec3>(b, Role::View);
    let lights = lights::<T>(b);
    if precondition_ok(&[na, va]) {
        for light in &lights {
            let _ = m.terms(ambient, n, v, light);
            let _ = m.intensity(ambient, n, v, light);
        }
        let _ = m.terms_lights(ambient, n, v, &lights);
        let _ = m.intensity_lights(ambient, n, v, &lights);
        let colored: Vec<ColoredLight<T>> = lights
            .iter()
            .map(|&light| ColoredLight {
                light,
                color: color::<T>(b),
            })
            .collect();
        let _ = m.rgb(color::<T>(b), n, v, &colored, &surface::<T>(b));
    }
    // The wide form on one-lane lanes (no precondition is asserted there).
    let tier = if b.u8() & 1 == 0 {
        PowTier::Accurate
    } else {
        PowTier::Fast
    };
    let nn = SoaVec3::<T>::splat(n);
    let vv = SoaVec3::<T>::splat(v);
    if let Some(light) = lights.first() {
        let _ = m.terms_wide(ambient, nn, vv, light, tier);
    }
}

fn light<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let (d, a) = dir::<T, T::Vec3>(b, Role::Light);
    if !precondition_ok(&[a]) {
        return Ok(());
    }
    let light = Light::<T>::new(d);
    if light.diffuse() != T::ONE || light.specular() != T::ONE {
        return Err(format!("Light::new powers are not 1: {light:?}"));
    }
    let (i_d, i_s) = (param::<T>(b, around_one), param::<T>(b, around_one));
    let r = Light::with_powers(d, t::<T>(i_d), t(i_s));
    check_validation(
        "Light::with_powers",
        &r,
        &[("diffuse", i_d), ("specular", i_s)],
        false,
    )?;
    if let Ok(l) = r {
        let _ = ColoredLight {
            light: l,
            color: color::<T>(b),
        };
    }
    Ok(())
}

fn terms<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let mut p = || t::<T>(param::<T>(b, unit_interval));
    let x = Terms {
        ambient: p(),
        diffuse: p(),
        specular: p(),
    };
    let y = Terms {
        ambient: p(),
        diffuse: p(),
        specular: p(),
    };
    let _ = (x + y).total();
    let _ = x.rgb(&surface::<T>(b));
    Ok(())
}

// ===========================================================================
// BRDFs and sampling
// ===========================================================================

/// The energy policies' documented effects, from the same parameters
/// under `Allow` (kept as given) and the policy asked for.
fn check_policy<B: Brdf<T> + core::fmt::Debug, T: Float>(
    what: &str,
    policy: EnergyPolicy,
    allowed: &Result<B, Error>,
    got: &Result<B, Error>,
    coefficients: impl Fn(&B) -> (T, T),
) -> Result<(), String> {
    let Ok(allowed) = allowed else {
        return Ok(());
    };
    let gains = allowed.albedo_bound() > T::ONE;
    match (policy, got) {
        (EnergyPolicy::Allow, Ok(_)) => Ok(()),
        (EnergyPolicy::Reject, Ok(_)) if !gains => Ok(()),
        (EnergyPolicy::Reject, Err(Error::EnergyGain { .. })) if gains => Ok(()),
        (EnergyPolicy::Rescale, Ok(r)) => {
            let (k_d, k_s) = coefficients(r);
            let (k_d0, k_s0) = coefficients(allowed);
            if r.albedo_bound() > T::ONE {
                return Err(format!(
                    "{what} rescaled to an albedo bound {:e} > 1: {r:?} (from {allowed:?})",
                    r.albedo_bound().to_f64()
                ));
            }
            if !gains && (k_d != k_d0 || k_s != k_s0) {
                return Err(format!(
                    "{what}: Rescale changed coefficients that conserve energy: {r:?} (from {allowed:?})"
                ));
            }
            Ok(())
        }
        (p, r) => Err(format!(
            "{what} under {p:?}: got {r:?}; under Allow {allowed:?} (bound {:e})",
            allowed.albedo_bound().to_f64()
        )),
    }
}

fn lambert_brdf<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let k_d = param::<T>(b, unit_interval);
    let p = policy(b);
    let r = LambertBrdf::with_policy(t::<T>(k_d), p);
    check_validation(
        "LambertBrdf",
        &r,
        &[("k_d", k_d)],
        p == EnergyPolicy::Reject,
    )?;
    let allowed = LambertBrdf::with_policy(t::<T>(k_d), EnergyPolicy::Allow);
    check_policy("LambertBrdf", p, &allowed, &r, |x| (x.k_d(), T::ZERO))?;
    if p == EnergyPolicy::Reject {
        let _ = LambertBrdf::new(t::<T>(k_d));
    }
    if let Ok(brdf) = r {
        use_brdf(&brdf, b)?;
    }
    Ok(())
}

fn modified_phong_brdf<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let (k_d, k_s) = (param::<T>(b, unit_interval), param::<T>(b, unit_interval));
    let e = param::<T>(b, shininess);
    let p = policy(b);
    let make = |p| ModifiedPhongBrdf::with_policy(t::<T>(k_d), t(k_s), t(e), p);
    let r = make(p);
    let params = [("k_d", k_d), ("k_s", k_s), ("exponent", e)];
    check_validation("ModifiedPhongBrdf", &r, &params, p == EnergyPolicy::Reject)?;
    let coefficients = |x: &ModifiedPhongBrdf<T>| (x.k_d(), x.k_s());
    check_policy(
        "ModifiedPhongBrdf",
        p,
        &make(EnergyPolicy::Allow),
        &r,
        coefficients,
    )?;
    if let Ok(brdf) = r {
        use_brdf(&brdf, b)?;
    }
    Ok(())
}

/// Formerly a known crate bug: for `f64` exponents above about 1.3e154,
/// `(n+2)(n+4)` in the Blinn-Phong normalization overflowed. Fixed in
/// src/brdf.rs (two quotients instead of the product); the regression
/// inputs stay in fuzz/regressions/params, and no exemption remains.
pub fn huge_exponent_known_issue<T: Float>(_b: &BlinnPhongBrdf<T>) -> Result<bool, String> {
    Ok(false)
}

/// Formerly a known crate bug: a NaN gain made `EnergyPolicy::Rescale`
/// loop forever. Fixed in src/brdf.rs (finite gains for every finite
/// exponent, a bounded loop, and an error for a non-finite gain).
pub fn rescale_hangs<T: Float>(_norm: BlinnPhongNormalization, _p: EnergyPolicy, _e: f64) -> bool {
    false
}

fn blinn_phong_brdf<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let (k_d, k_s) = (param::<T>(b, unit_interval), param::<T>(b, unit_interval));
    let e = param::<T>(b, shininess);
    let (norm, p) = (normalization(b), policy(b));
    if rescale_hangs::<T>(norm, p, e) {
        return Ok(());
    }
    let make = |p| BlinnPhongBrdf::with_policy(t::<T>(k_d), t(k_s), t(e), norm, p);
    let r = make(p);
    let params = [("k_d", k_d), ("k_s", k_s), ("exponent", e)];
    check_validation("BlinnPhongBrdf", &r, &params, p == EnergyPolicy::Reject)?;
    let coefficients = |x: &BlinnPhongBrdf<T>| (x.k_d(), x.k_s());
    let known_issue = match make(EnergyPolicy::Allow) {
        Ok(allowed) => huge_exponent_known_issue(&allowed)?,
        Err(_) => false,
    };
    if !known_issue {
        check_policy(
            "BlinnPhongBrdf",
            p,
            &make(EnergyPolicy::Allow),
            &r,
            coefficients,
        )?;
    }
    if let Ok(brdf) = r {
        use_brdf(&brdf, b)?;
    }
    Ok(())
}

/// Every scalar method of a BRDF, with the sampling contract: a sample
/// has a density `> 0` and a finite weight.
fn use_brdf<T: Float, B: SampleBrdf<T> + core::fmt::Debug>(
    brdf: &B,
    b: &mut Bytes,
) -> Result<(), String> {
    let (n, na) = dir::<T, T::Vec3>(b, Role::Normal);
    let (l, la) = dir::<T, T::Vec3>(b, Role::Light);
    let (v, va) = dir::<T, T::Vec3>(b, Role::View);
    let mut p = || t::<T>(param::<T>(b, unit_interval));
    let _ = brdf.eval_cosines(p(), p(), p());
    let _ = brdf.albedo_bound();
    let p_s = brdf.specular_probability();
    if !(p_s >= T::ZERO && p_s <= T::ONE) {
        return Err(format!(
            "specular probability {p_s:?} outside [0, 1]: {brdf:?}"
        ));
    }
    if precondition_ok(&[na, la, va]) {
        let _ = brdf.eval(n, l, v);
        let _ = brdf.eval_times_cos(n, l, v);
        let _ = brdf.pdf(n, v, l);
    }
    if precondition_ok(&[na, va]) {
        let u = unit_square::<T>(b);
        if let Some(s) = brdf.sample(n, v, u) {
            if !(s.pdf > T::ZERO && s.weight.is_finite()) {
                return Err(format!(
                    "sample at N {na:?} V {va:?} u {u:?}: {s:?} has pdf ≤ 0 or a non-finite \
                     weight: {brdf:?}"
                ));
            }
        }
    }
    for lobe in [SampleLobe::Diffuse, SampleLobe::Specular] {
        let _ = brdf.invert(n, v, l, lobe);
    }
    Ok(())
}

fn lobes<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let e = param::<T>(b, shininess);
    let phong = PhongLobe::new(t::<T>(e));
    check_validation("PhongLobe", &phong, &[("exponent", e)], false)?;
    let blinn = BlinnPhongLobe::new(t::<T>(e));
    check_validation("BlinnPhongLobe", &blinn, &[("exponent", e)], false)?;
    lobe_calls::<T, T::Vec3>(b, phong.ok(), blinn.ok())?;
    lobe_calls::<T, T::Vec3A>(b, phong.ok(), blinn.ok())
}

fn lobe_calls<T: Float, V: Vector3<Scalar = T>>(
    b: &mut Bytes,
    phong: Option<PhongLobe<T>>,
    blinn: Option<BlinnPhongLobe<T>>,
) -> Result<(), String> {
    let (n, na) = dir::<T, V>(b, Role::Normal);
    let (v, va) = dir::<T, V>(b, Role::View);
    let (l, la) = dir::<T, V>(b, Role::Light);
    let u = unit_square::<T>(b);
    let samplers: [Option<&dyn LobeSampler<V>>; 3] = [
        Some(&CosineLobe),
        phong.as_ref().map(|x| x as &dyn LobeSampler<V>),
        blinn.as_ref().map(|x| x as &dyn LobeSampler<V>),
    ];
    for s in samplers.into_iter().flatten() {
        if precondition_ok(&[na, va]) {
            if let Some(sample) = s.sample(n, v, u) {
                if !(sample.pdf > T::ZERO) {
                    return Err(format!(
                        "lobe sample at N {na:?} V {va:?} u {u:?} has pdf {:?}",
                        sample.pdf
                    ));
                }
            }
        }
        if precondition_ok(&[na, la, va]) {
            let _ = s.pdf(n, v, l);
        }
        let _ = s.invert(n, v, l);
    }
    Ok(())
}

fn roughness<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let a = param::<T>(b, unit_interval);
    let r = roughness_to_exponent(t::<T>(a));
    let in_domain = a > 0.0 && a <= 1.0;
    match &r {
        Ok(n) if !(in_domain && n.is_finite() && *n >= T::ZERO) => {
            return Err(format!("roughness_to_exponent({a:e}) = {n:?}"));
        }
        Err(Error::InvalidParameter {
            name: "roughness", ..
        }) => {}
        Err(e) => return Err(format!("roughness_to_exponent({a:e}): {e:?}")),
        Ok(_) => {}
    }
    if r.is_err() && in_domain {
        // Documented only where 2/a² − 2 overflows T.
        let n = 2.0 * (1.0 - a) * (1.0 + a) / (a * a);
        if T::from_f64(n).is_finite() {
            return Err(format!(
                "roughness_to_exponent({a:e}) rejected a finite exponent {n:e}"
            ));
        }
    }
    let e = param::<T>(b, shininess);
    let r = exponent_to_roughness(t::<T>(e));
    check_validation("exponent_to_roughness", &r, &[("exponent", e)], false)?;
    if let Ok(a) = r {
        if !(a > T::ZERO && a <= T::ONE) {
            return Err(format!(
                "exponent_to_roughness({e:e}) = {a:?} outside (0, 1]"
            ));
        }
    }
    Ok(())
}

// ===========================================================================
// Vectors, frames, lanes, verification
// ===========================================================================

fn geometry<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let (n, na) = dir::<T, T::Vec3>(b, Role::Normal);
    let (l, la) = dir::<T, T::Vec3>(b, Role::Light);
    let (v, va) = dir::<T, T::Vec3>(b, Role::View);
    if precondition_ok(&[na]) {
        let _ = reflect(l, n);
        let _ = reflect_incident(l, n);
        let f = Frame::from_normal(n);
        let _ = f.to_world(l);
        let _ = f.to_local(v);
        let (theta, phi) = (param::<T>(b, unit_interval), param::<T>(b, unit_interval));
        let _ = f.direction(t(theta), t(phi));
    }
    if precondition_ok(&[la, va]) {
        let _ = half_vector(l, v);
    }
    let _ = angle_between(l, n);
    let (theta, phi) = (param::<T>(b, unit_interval), param::<T>(b, unit_interval));
    let _: T::Vec3 = spherical_direction(t(theta), t(phi));
    let _ = Cosines::from_vectors(n, l, v);
    let mut p = || t::<T>(param::<T>(b, unit_interval));
    let _ = Cosines::from_dots(p(), p(), p());
    let _ = sin_cos_turns(p());
    let s = SoaVec3::<T>::splat(n);
    let _ = (
        s.normalize(),
        s.length_squared(),
        s.half_vector(SoaVec3::splat(v)),
    );
    let _ = s.reflect(SoaVec3::splat(l));
    let _ = s.cosines(SoaVec3::splat(l), SoaVec3::splat(v));
    Ok(())
}

/// `shading::verify` on a BRDF from arbitrary (valid) parameters, with
/// small sample and angle counts (its own budget bounds the quadrature).
fn verify(b: &mut Bytes) -> Result<(), String> {
    use shading::verify::{directional_albedo, energy, reciprocity};
    let (k_d, k_s) = (
        param::<f64>(b, unit_interval),
        param::<f64>(b, unit_interval),
    );
    let e = param::<f64>(b, shininess);
    let (n, na) = dir::<f64, shading::DVec3>(b, Role::Normal);
    let (v, va) = dir::<f64, shading::DVec3>(b, Role::View);
    let tolerance = match b.u8() {
        0..=191 => 10f64.powi(-i32::from(b.u8() % 9)),
        _ => b.pick(&EDGES),
    };
    let samples = usize::from(b.u8() % 32);
    let angles = usize::from(b.u8() % 4);
    let which = b.u8() % 3;
    if !precondition_ok(&[na, va]) {
        return Ok(());
    }
    macro_rules! run {
        ($brdf:expr) => {{
            if let Ok(brdf) = $brdf {
                let a = directional_albedo(&brdf, n, v, tolerance);
                if a.converged && !(a.value.is_finite() && a.error.is_finite()) {
                    return Err(format!(
                        "albedo {a:?} converged to a non-finite value: {brdf:?}"
                    ));
                }
                let _ = reciprocity(&brdf, n, samples);
                if angles > 0 && tolerance >= 1e-6 {
                    let _ = energy(&brdf, n, angles, tolerance);
                }
            }
        }};
    }
    let allow = EnergyPolicy::Allow;
    match which {
        0 => run!(LambertBrdf::with_policy(k_d, allow)),
        1 => run!(ModifiedPhongBrdf::with_policy(k_d, k_s, e, allow)),
        _ => run!(BlinnPhongBrdf::with_policy(
            k_d,
            k_s,
            e,
            BlinnPhongNormalization::Exact,
            allow
        )),
    }
    Ok(())
}

// ===========================================================================
// Batch argument checks
// ===========================================================================

/// A length near `len`: equal most of the time, else off by a little.
fn near(b: &mut Bytes, len: usize) -> usize {
    match b.u8() {
        0..=223 => len,
        x => (len + usize::from(x % 3)).saturating_sub(1 + usize::from(x % 2)),
    }
}

/// `SampleBrdf::sample_batch` on every backend with lengths that may not
/// match: the documented error and nothing written, or, on success,
/// every sample either all zeros or with a density `> 0` and a finite
/// weight.
fn sample_batch<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let len = usize::from(b.u8() % 40);
    let brdf = match ModifiedPhongBrdf::with_policy(
        t::<T>(param::<T>(b, unit_interval)),
        t(param::<T>(b, unit_interval)),
        t(param::<T>(b, shininess)),
        EnergyPolicy::Allow,
    ) {
        Ok(x) => x,
        Err(_) => return Ok(()),
    };
    let lens: [usize; 8] = core::array::from_fn(|_| near(b, len));
    let dirs = |b: &mut Bytes, k: usize| -> Vec<T::Vec3> {
        (0..k)
            .map(|_| dir::<T, T::Vec3>(b, Role::Normal).0)
            .collect()
    };
    let normals = dirs(b, lens[6]);
    let view = dirs(b, lens[7]);
    let u1: Vec<T> = (0..lens[4]).map(|_| unit_square::<T>(b)[0]).collect();
    let u2: Vec<T> = (0..lens[5]).map(|_| unit_square::<T>(b)[1]).collect();
    let uniform = b.u8();
    let n = if uniform & 1 == 0 {
        Directions::Aos(&normals)
    } else {
        Directions::Uniform(normals.first().copied().unwrap_or(vector([0.0, 0.0, 1.0])))
    };
    let v = if uniform & 2 == 0 {
        Directions::Aos(&view)
    } else {
        Directions::Uniform(view.first().copied().unwrap_or(vector([0.0, 0.0, 1.0])))
    };
    let names = ["y", "z", "pdf", "weight", "u1", "u2", "normals", "view"];
    let per_sample = [
        true,
        true,
        true,
        true,
        true,
        true,
        uniform & 1 == 0,
        uniform & 2 == 0,
    ];
    let want = (0..8)
        .find(|&k| per_sample[k] && lens[k] != len)
        .map(|k| Error::LengthMismatch {
            name: names[k],
            len: lens[k],
            expected: len,
        });
    let tier = b.pick(&[PowTier::Accurate, PowTier::Fast]);
    for backend in Backend::ALL.into_iter().map(Some).chain([None]) {
        let mut bufs: Vec<Vec<T>> = core::iter::once(len)
            .chain(lens[..4].iter().copied())
            .map(|k| vec![T::sentinel(); k])
            .collect();
        let [x, y, z, pdf, weight] = &mut bufs[..] else {
            unreachable!()
        };
        let r = brdf.sample_batch(
            &n,
            &v,
            &u1,
            &u2,
            SampleOutput {
                x,
                y,
                z,
                pdf,
                weight,
            },
            BatchOptions { tier, backend },
        );
        let want = match backend {
            Some(b) if !b.is_available() => Some(Error::BackendUnavailable { backend: b.name() }),
            _ => want,
        };
        let label = backend.map_or("dispatch", Backend::name);
        match (&r, want) {
            (Ok(()), None) => {
                for i in 0..len {
                    let s = [0, 1, 2, 3, 4].map(|k| bufs[k][i]);
                    let none = s.iter().all(|&c| c == T::ZERO);
                    if !none && !(s[3] > T::ZERO && s[4].is_finite()) {
                        return Err(format!(
                            "sample_batch on {label}: sample {i} = {s:?} (L, pdf, weight) is \
                             neither all zeros nor a density > 0 with a finite weight"
                        ));
                    }
                }
            }
            (Err(e), Some(w)) if *e == w => {
                if bufs
                    .iter()
                    .flatten()
                    .any(|c| c.bits() != T::sentinel().bits())
                {
                    return Err(format!("sample_batch on {label} wrote output before {e}"));
                }
            }
            (r, w) => {
                return Err(format!("sample_batch on {label}: got {r:?}, want {w:?}"));
            }
        }
    }
    Ok(())
}

/// The structure-of-arrays views' and the backend choice's argument
/// checks.
fn batch_arguments<T: Float>(b: &mut Bytes) -> Result<(), String> {
    let len = usize::from(b.u8() % 8);
    let (ly, lz) = (near(b, len), near(b, len));
    let (x, y, z) = (vec![T::ZERO; len], vec![T::ZERO; ly], vec![T::ZERO; lz]);
    let want = if ly != len {
        Some(("y", ly))
    } else if lz != len {
        Some(("z", lz))
    } else {
        None
    };
    let got = SoaSlices::new(&x, &y, &z);
    let ok = match (&got, want) {
        (Ok(_), None) => true,
        (
            Err(Error::LengthMismatch {
                name,
                len: l,
                expected,
            }),
            Some((n, k)),
        ) => *name == n && *l == k && *expected == len,
        _ => false,
    };
    if !ok {
        return Err(format!("SoaSlices::new({len}, {ly}, {lz}): {got:?}"));
    }
    let owned = SoaVecs { x, y, z };
    if owned.as_slices().is_ok() != want.is_none() {
        return Err(format!("SoaVecs::as_slices ({len}, {ly}, {lz})"));
    }
    let vs: Vec<T::Vec3> = (0..len)
        .map(|_| dir::<T, T::Vec3>(b, Role::View).0)
        .collect();
    let soa = SoaVecs::from_vectors(&vs);
    if soa.as_slices().map(|s| s.len()) != Ok(len) {
        return Err("SoaVecs::from_vectors lost vectors".into());
    }
    let name: String = (0..b.u8() % 12)
        .map(|_| char::from(b.pick(b"scalarsse2avx512-fma2 ")))
        .collect();
    if let Some(backend) = Backend::from_name(&name) {
        if backend.name() != name {
            return Err(format!("Backend::from_name({name:?}) = {backend:?}"));
        }
        let r = BatchOptions {
            tier: PowTier::Fast,
            backend: Some(backend),
        }
        .resolve_backend();
        if r.is_ok() != backend.is_available() || backend.check().is_ok() != backend.is_available()
        {
            return Err(format!(
                "{backend:?}: resolve/check disagree with is_available"
            ));
        }
    }
    Ok(())
}

// ===========================================================================
// serde
// ===========================================================================

/// The serde operations, per precision (a no-op without the feature).
pub trait Deser {
    fn raw_bytes(b: &mut Bytes) -> Result<(), String>;
    fn documents(b: &mut Bytes) -> Result<(), String>;
    fn round_trips(b: &mut Bytes) -> Result<(), String>;
}

#[cfg(not(feature = "serde"))]
impl<T: Float> Deser for T {
    fn raw_bytes(_: &mut Bytes) -> Result<(), String> {
        Ok(())
    }
    fn documents(_: &mut Bytes) -> Result<(), String> {
        Ok(())
    }
    fn round_trips(_: &mut Bytes) -> Result<(), String> {
        Ok(())
    }
}

#[cfg(feature = "serde")]
mod json {
    use super::*;
    use crate::values::exact;
    use serde::de::DeserializeOwned;
    use serde::Serialize;
    use shading::{DVec3, Vec3, Vec3A};

    /// A `Deserialize` type of the crate: what deserializing it must never
    /// produce, and whether a value can be written as JSON at all.
    pub trait Checked: DeserializeOwned + Serialize + PartialEq + core::fmt::Debug {
        /// `Err` if the value is one its constructor would not make.
        fn revalidate(&self) -> Result<(), String> {
            Ok(())
        }
        /// JSON has no NaN or ±∞ (serde_json writes `null`).
        fn finite(&self) -> bool {
            true
        }
        /// The fields of its JSON object and what each holds.
        const FIELDS: &'static [(&'static str, Field)];
        /// Whether reading it may run into [`rescale_hangs`]
        /// (`BlinnPhongBrdf<f64>`): such documents are not read.
        const MAY_HANG: bool = false;
        /// Whether its numbers survive serde_json exactly: `f32` ones do;
        /// `f64` ones may come back one ULP off (see [`round_trip`]).
        const EXACT_JSON: bool = true;
    }

    /// What a field of a JSON document holds.
    #[derive(Clone, Copy, Debug)]
    pub enum Field {
        Number,
        Triple,
        Policy,
        Normalization,
        Light,
        /// The whole document is a string (the enums).
        Unit(&'static [&'static str]),
    }

    fn same<M: PartialEq + core::fmt::Debug>(
        what: &str,
        got: &M,
        remade: Result<M, Error>,
    ) -> Result<(), String> {
        match remade {
            Ok(m) if &m == got => Ok(()),
            r => Err(format!(
                "deserialized {what} {got:?} is not what its constructor makes of its fields: {r:?}"
            )),
        }
    }

    fn finite3<V: Vector3>(v: V) -> bool {
        exact(v).iter().all(|c| c.is_finite())
    }

    const MODEL: &[(&str, Field)] = &[
        ("k_d", Field::Number),
        ("k_s", Field::Number),
        ("shininess", Field::Number),
        ("k_a", Field::Number),
    ];

    impl<T: Float + DeserializeOwned + Serialize> Checked for Lambert<T> {
        const EXACT_JSON: bool = T::SINGLE;
        fn revalidate(&self) -> Result<(), String> {
            same(
                "Lambert",
                self,
                Lambert::new(self.k_d()).and_then(|m| m.with_ambient(self.ambient_coefficient())),
            )
        }
        const FIELDS: &'static [(&'static str, Field)] =
            &[("k_d", Field::Number), ("k_a", Field::Number)];
    }

    impl<T: Float + DeserializeOwned + Serialize> Checked for Phong<T> {
        const EXACT_JSON: bool = T::SINGLE;
        fn revalidate(&self) -> Result<(), String> {
            let m = Phong::new(self.k_d(), self.k_s(), self.shininess());
            same(
                "Phong",
                self,
                m.and_then(|m| m.with_ambient(self.ambient_coefficient())),
            )
        }
        const FIELDS: &'static [(&'static str, Field)] = MODEL;
    }

    impl<T: Float + DeserializeOwned + Serialize> Checked for BlinnPhong<T> {
        const EXACT_JSON: bool = T::SINGLE;
        fn revalidate(&self) -> Result<(), String> {
            let m = BlinnPhong::new(self.k_d(), self.k_s(), self.shininess());
            same(
                "BlinnPhong",
                self,
                m.and_then(|m| m.with_ambient(self.ambient_coefficient())),
            )
        }
        const FIELDS: &'static [(&'static str, Field)] = MODEL;
    }

    impl<T: Float + DeserializeOwned + Serialize> Checked for Light<T> {
        const EXACT_JSON: bool = T::SINGLE;
        fn revalidate(&self) -> Result<(), String> {
            let d = exact(self.direction());
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            // The documented check, `| |L|² − 1 | ≤ 10⁻³`, with room for
            // `T`'s rounding of `|L|²`.
            if !((len2 - 1.0).abs() <= 1e-3 * (1.0 + 1e-6)) {
                return Err(format!(
                    "deserialized a light with |L|² = {len2:e}: {self:?}"
                ));
            }
            same(
                "Light",
                self,
                Light::with_powers(self.direction(), self.diffuse(), self.specular()),
            )
        }
        const FIELDS: &'static [(&'static str, Field)] = &[
            ("direction", Field::Triple),
            ("diffuse", Field::Number),
            ("specular", Field::Number),
        ];
    }

    impl<T: Float + DeserializeOwned + Serialize> Checked for ColoredLight<T> {
        const EXACT_JSON: bool = T::SINGLE;
        fn revalidate(&self) -> Result<(), String> {
            self.light.revalidate()
        }
        fn finite(&self) -> bool {
            finite3(self.color)
        }
        const FIELDS: &'static [(&'static str, Field)] =
            &[("light", Field::Light), ("color", Field::Triple)];
    }

    macro_rules! surface_color {
        ($v:ty, $exact:expr) => {
            impl Checked for SurfaceColor<$v> {
                const EXACT_JSON: bool = $exact;
                fn finite(&self) -> bool {
                    finite3(self.ambient) && finite3(self.diffuse) && finite3(self.specular)
                }
                const FIELDS: &'static [(&'static str, Field)] = &[
                    ("ambient", Field::Triple),
                    ("diffuse", Field::Triple),
                    ("specular", Field::Triple),
                ];
            }
        };
    }
    surface_color!(Vec3, true);
    surface_color!(Vec3A, true);
    surface_color!(DVec3, false);

    impl<T: Float + DeserializeOwned + Serialize> Checked for Terms<T> {
        const EXACT_JSON: bool = T::SINGLE;
        fn finite(&self) -> bool {
            [self.ambient, self.diffuse, self.specular]
                .iter()
                .all(|c| c.is_finite())
        }
        const FIELDS: &'static [(&'static str, Field)] = &[
            ("ambient", Field::Number),
            ("diffuse", Field::Number),
            ("specular", Field::Number),
        ];
    }

    impl<T: Float + DeserializeOwned + Serialize> Checked for LambertBrdf<T> {
        const EXACT_JSON: bool = T::SINGLE;
        fn revalidate(&self) -> Result<(), String> {
            same(
                "LambertBrdf",
                self,
                LambertBrdf::with_policy(self.k_d(), EnergyPolicy::Allow),
            )
        }
        const FIELDS: &'static [(&'static str, Field)] =
            &[("k_d", Field::Number), ("energy_policy", Field::Policy)];
    }

    impl<T: Float + DeserializeOwned + Serialize> Checked for ModifiedPhongBrdf<T> {
        const EXACT_JSON: bool = T::SINGLE;
        fn revalidate(&self) -> Result<(), String> {
            let r = ModifiedPhongBrdf::with_policy(
                self.k_d(),
                self.k_s(),
                self.exponent(),
                EnergyPolicy::Allow,
            );
            same("ModifiedPhongBrdf", self, r)
        }
        const FIELDS: &'static [(&'static str, Field)] = &[
            ("k_d", Field::Number),
            ("k_s", Field::Number),
            ("exponent", Field::Number),
            ("energy_policy", Field::Policy),
        ];
    }

    impl<T: Float + DeserializeOwned + Serialize> Checked for BlinnPhongBrdf<T> {
        const EXACT_JSON: bool = T::SINGLE;
        const MAY_HANG: bool = !T::SINGLE;
        fn revalidate(&self) -> Result<(), String> {
            if super::huge_exponent_known_issue(self)? {
                return Ok(());
            }
            let r = BlinnPhongBrdf::with_policy(
                self.k_d(),
                self.k_s(),
                self.exponent(),
                self.normalization(),
                EnergyPolicy::Allow,
            );
            same("BlinnPhongBrdf", self, r)
        }
        const FIELDS: &'static [(&'static str, Field)] = &[
            ("k_d", Field::Number),
            ("k_s", Field::Number),
            ("exponent", Field::Number),
            ("normalization", Field::Normalization),
            ("energy_policy", Field::Policy),
        ];
    }

    impl Checked for EnergyPolicy {
        const FIELDS: &'static [(&'static str, Field)] =
            &[("", Field::Unit(&["reject", "rescale", "allow"]))];
    }

    impl Checked for BlinnPhongNormalization {
        const FIELDS: &'static [(&'static str, Field)] =
            &[("", Field::Unit(&["exact", "popular"]))];
    }

    /// Every `Deserialize` type of this precision, handed to `f`.
    macro_rules! each_type {
        ($t:ty, $f:ident, $($arg:expr),*) => {{
            $f::<Lambert<$t>>($($arg),*)?;
            $f::<Phong<$t>>($($arg),*)?;
            $f::<BlinnPhong<$t>>($($arg),*)?;
            $f::<Light<$t>>($($arg),*)?;
            $f::<ColoredLight<$t>>($($arg),*)?;
            $f::<Terms<$t>>($($arg),*)?;
            $f::<LambertBrdf<$t>>($($arg),*)?;
            $f::<ModifiedPhongBrdf<$t>>($($arg),*)?;
            $f::<BlinnPhongBrdf<$t>>($($arg),*)?;
            $f::<SurfaceColor<Vec3>>($($arg),*)?;
            $f::<SurfaceColor<Vec3A>>($($arg),*)?;
            $f::<SurfaceColor<DVec3>>($($arg),*)?;
            $f::<EnergyPolicy>($($arg),*)?;
            $f::<BlinnPhongNormalization>($($arg),*)
        }};
    }

    /// One of the types, picked by a byte.
    macro_rules! one_type {
        ($t:ty, $k:expr, $f:ident, $($arg:expr),*) => {
            match $k % 14 {
                0 => $f::<Lambert<$t>>($($arg),*),
                1 => $f::<Phong<$t>>($($arg),*),
                2 => $f::<BlinnPhong<$t>>($($arg),*),
                3 => $f::<Light<$t>>($($arg),*),
                4 => $f::<ColoredLight<$t>>($($arg),*),
                5 => $f::<Terms<$t>>($($arg),*),
                6 => $f::<LambertBrdf<$t>>($($arg),*),
                7 => $f::<ModifiedPhongBrdf<$t>>($($arg),*),
                8 => $f::<BlinnPhongBrdf<$t>>($($arg),*),
                9 => $f::<SurfaceColor<Vec3>>($($arg),*),
                10 => $f::<SurfaceColor<Vec3A>>($($arg),*),
                11 => $f::<SurfaceColor<DVec3>>($($arg),*),
                12 => $f::<EnergyPolicy>($($arg),*),
                _ => $f::<BlinnPhongNormalization>($($arg),*),
            }
        };
    }

    /// `text` as a `C`: through serde_json's reader and through its
    /// `Value`; whatever comes out must be valid and (when finite and
    /// single precision) round-trip.
    fn read<C: Checked>(text: &[u8], single: bool) -> Result<(), String> {
        if C::MAY_HANG && contains(text, b"rescale") && contains(text, b"popular") {
            return Ok(());
        }
        let direct = serde_json::from_slice::<C>(text);
        if let Ok(x) = &direct {
            x.revalidate()
                .map_err(|e| format!("{e} (from {:?})", String::from_utf8_lossy(text)))?;
            round_trip(x, single)?;
        }
        if let Ok(value) = serde_json::from_slice::<serde_json::Value>(text) {
            if let Ok(x) = serde_json::from_value::<C>(value) {
                x.revalidate()
                    .map_err(|e| format!("{e} (from {:?})", String::from_utf8_lossy(text)))?;
            }
        }
        Ok(())
    }

    fn contains(text: &[u8], word: &[u8]) -> bool {
        text.windows(word.len()).any(|w| w == word)
    }

    /// A valid value is written as JSON and read back equal. `f64` values
    /// are only required to read back (valid): serde_json's default number
    /// parser may be one ULP off in `f64` (its `float_roundtrip` feature
    /// is not on), which `f32` values do not see.
    fn round_trip<C: Checked>(x: &C, _single: bool) -> Result<(), String> {
        if !x.finite() {
            return Ok(());
        }
        let json = serde_json::to_string(x).map_err(|e| format!("writing {x:?}: {e}"))?;
        match serde_json::from_str::<C>(&json) {
            Ok(back) if !C::EXACT_JSON || &back == x => back.revalidate(),
            Ok(back) => Err(format!("{x:?} written as {json} reads back as {back:?}")),
            // An f64 one ULP off may cross a constructor's limit (an
            // energy bound of exactly 1): only the f32 values must read back.
            Err(_) if !C::EXACT_JSON => Ok(()),
            Err(e) => Err(format!("{x:?} written as {json} does not read back: {e}")),
        }
    }

    fn raw<C: Checked>(text: &[u8], single: bool) -> Result<(), String> {
        read::<C>(text, single)
    }

    /// Up to 255 of the input's bytes as they are.
    fn raw_text<'a>(b: &mut Bytes<'a>) -> &'a [u8] {
        let take = usize::from(b.u8());
        let rest = b.rest();
        let text = &rest[..take.min(rest.len())];
        for _ in 0..text.len() {
            b.u8();
        }
        text
    }

    impl Deser for f32 {
        fn raw_bytes(b: &mut Bytes) -> Result<(), String> {
            let text = raw_text(b);
            each_type!(f32, raw, text, true)
        }
        fn documents(b: &mut Bytes) -> Result<(), String> {
            let k = b.u8();
            one_type!(f32, k, document, b, true)
        }
        fn round_trips(b: &mut Bytes) -> Result<(), String> {
            round_trips_of::<f32>(b)?;
            round_trip(&surface::<f32>(b), true)
        }
    }

    impl Deser for f64 {
        fn raw_bytes(b: &mut Bytes) -> Result<(), String> {
            let text = raw_text(b);
            each_type!(f64, raw, text, false)
        }
        fn documents(b: &mut Bytes) -> Result<(), String> {
            let k = b.u8();
            one_type!(f64, k, document, b, false)
        }
        fn round_trips(b: &mut Bytes) -> Result<(), String> {
            round_trips_of::<f64>(b)?;
            round_trip(&surface::<f64>(b), false)
        }
    }

    /// Valid values made by the constructors, written and read back.
    fn round_trips_of<T: Float + DeserializeOwned + Serialize>(
        b: &mut Bytes,
    ) -> Result<(), String> {
        {
            let single = T::SINGLE;
            let p = |b: &mut Bytes, nice| t::<T>(param::<T>(b, nice));
            let (k_d, k_s, e, k_a) = (
                p(b, unit_interval),
                p(b, unit_interval),
                p(b, shininess),
                p(b, around_one),
            );
            if let Ok(m) = Lambert::new(k_d).and_then(|m| m.with_ambient(k_a)) {
                round_trip(&m, single)?;
            }
            if let Ok(m) = Phong::new(k_d, k_s, e).and_then(|m| m.with_ambient(k_a)) {
                round_trip(&m, single)?;
            }
            if let Ok(m) = BlinnPhong::new(k_d, k_s, e).and_then(|m| m.with_ambient(k_a)) {
                round_trip(&m, single)?;
            }
            let pol = policy(b);
            if let Ok(x) = LambertBrdf::with_policy(k_d, pol) {
                round_trip(&x, single)?;
            }
            if let Ok(x) = ModifiedPhongBrdf::with_policy(k_d, k_s, e, pol) {
                round_trip(&x, single)?;
            }
            let norm = normalization(b);
            if !rescale_hangs::<T>(norm, pol, e.to_f64()) {
                if let Ok(x) = BlinnPhongBrdf::with_policy(k_d, k_s, e, norm, pol) {
                    round_trip(&x, single)?;
                }
            }
            let (d, a) = dir::<T, T::Vec3>(b, Role::Light);
            if precondition_ok(&[a]) {
                if let Ok(l) = Light::with_powers(d, k_a, k_s) {
                    // A light is written as made; it reads back only if its
                    // direction passes the unit check.
                    if l.revalidate().is_ok() {
                        round_trip(&l, single)?;
                        round_trip(
                            &ColoredLight {
                                light: l,
                                color: color::<T>(b),
                            },
                            single,
                        )?;
                    }
                }
            }
            round_trip(
                &Terms {
                    ambient: k_a,
                    diffuse: k_d,
                    specular: k_s,
                },
                single,
            )
        }
    }

    /// Numbers as JSON text: decimal forms of edge values, forms serde_json
    /// reads but writes differently, and forms it must reject.
    const NUMBERS: [&str; 18] = [
        "0",
        "-0",
        "1",
        "1.0",
        "1e0",
        "0.5",
        "-1",
        "1e309",
        "-1e309",
        "1e-400",
        "3.4028235e38",
        "3.4028236e38",
        "1.4e-45",
        "4.9e-324",
        "123456789012345678901234567890",
        "0.30000000000000004",
        "1e",
        ".5",
    ];

    fn number<T: Float>(b: &mut Bytes, out: &mut String) {
        match b.u8() {
            0..=159 => {
                let x = t::<T>(param::<T>(b, unit_interval));
                if x.is_finite() {
                    out.push_str(&format!("{x:?}"));
                } else {
                    out.push_str("null");
                }
            }
            160..=223 => out.push_str(b.pick(&NUMBERS)),
            _ => out.push_str(b.pick(&["\"1\"", "null", "true", "[]", "{}", "NaN", "Infinity"])),
        }
    }

    fn triple<T: Float>(b: &mut Bytes, out: &mut String) {
        let count = match b.u8() {
            0..=223 => 3,
            x => usize::from(x % 5),
        };
        let unit = b.u8() < 160;
        let d = direction::<T>(b, Role::Light, None, None);
        out.push('[');
        for i in 0..count {
            if i > 0 {
                out.push(',');
            }
            if unit && i < 3 && d[i].is_finite() {
                out.push_str(&format!("{:?}", t::<T>(d[i])));
            } else {
                number::<T>(b, out);
            }
        }
        out.push(']');
    }

    fn field<T: Float>(b: &mut Bytes, kind: Field, out: &mut String, depth: u8) {
        match kind {
            Field::Number => number::<T>(b, out),
            Field::Triple => triple::<T>(b, out),
            Field::Policy | Field::Normalization | Field::Unit(_) => {
                let names: &[&str] = match kind {
                    Field::Policy => &["reject", "rescale", "allow"],
                    Field::Normalization => &["exact", "popular"],
                    Field::Unit(names) => names,
                    _ => &[],
                };
                match b.u8() {
                    0..=199 => out.push_str(&format!("\"{}\"", b.pick(names))),
                    _ => out.push_str(b.pick(&["\"Allow\"", "\"\"", "7", "null", "\"reject \""])),
                }
            }
            Field::Light => {
                if depth > 2 {
                    out.push_str("{}");
                } else {
                    object::<T>(b, <Light<f32> as Checked>::FIELDS, out, depth + 1);
                }
            }
        }
    }

    fn object<T: Float>(b: &mut Bytes, fields: &[(&str, Field)], out: &mut String, depth: u8) {
        if let [("", kind)] = fields {
            field::<T>(b, *kind, out, depth);
            return;
        }
        out.push('{');
        let mut first = true;
        let mut sep = |out: &mut String| {
            if !first {
                out.push(',');
            }
            first = false;
        };
        for &(name, kind) in fields {
            let sel = b.u8();
            if sel >= 240 {
                continue; // a missing field
            }
            sep(out);
            out.push_str(&format!("\"{name}\":"));
            field::<T>(b, kind, out, depth);
            if sel >= 232 {
                // A duplicate.
                out.push_str(&format!(",\"{name}\":"));
                field::<T>(b, kind, out, depth);
            }
        }
        if b.u8() >= 240 {
            sep(out);
            out.push_str("\"unknown\":1");
        }
        out.push('}');
    }

    fn document<C: Checked>(b: &mut Bytes, single: bool) -> Result<(), String> {
        let mut text = String::new();
        if single {
            object::<f32>(b, C::FIELDS, &mut text, 0);
        } else {
            object::<f64>(b, C::FIELDS, &mut text, 0);
        }
        read::<C>(text.as_bytes(), single)
    }
}
