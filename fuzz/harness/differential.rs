//! The `differential` fuzz target's decoder and checks, shared with
//! `tests/fuzz_regressions.rs` (which replays saved inputs under plain
//! `cargo test`, without libFuzzer).
//!
//! An input decodes to one batch call: a model (Lambert, Phong,
//! Blinn-Phong, or one of the four BRDF forms), its parameters (in `f32`:
//! see [`check_with`]), the `x^α` tier, the length, the layouts of the normals, view and
//! light directions (uniform, structure of arrays, `&[Vec3]`, `&[Vec3A]`),
//! uniform or per-sample lights, input and output offsets, and possibly one
//! argument of the wrong length. The call runs on every backend this CPU
//! has (`BatchOptions::backend`), on dispatch, and on the backends it
//! lacks, and must satisfy what the crate documents:
//!
//! - every result lies in the interval that `tests/simd_common`'s error
//!   model proves for the computed value around an independent `f64`
//!   reference (the documented bounds, the same as `tests/simd.rs` uses);
//!   so each backend is within those bounds of the scalar one;
//! - backends that run the same arithmetic agree bit for bit (`Scalar` and
//!   `Sse2`; `Avx2Fma` and `Avx512`; dispatch and `Backend::active()`),
//!   and the portable wide types equal the scalar backend;
//! - the scalar API (`terms_lights`, `intensity_lights`, `Brdf::eval`,
//!   `eval_times_cos`) lies in the same reference's interval with its
//!   `powf` (1 ULP);
//! - constructors reject exactly the invalid parameters, naming the first;
//! - a length mismatch or a missing backend is the documented error, the
//!   same on every backend, and nothing is written; a successful call
//!   writes only its own samples.

use std::fmt::Write as _;

use shading::batch::{BatchLights, BatchOptions, CosineFactor, Directions, SoaSlices};
use shading::simd::Backend;
use shading::wide::{Vec3x16, Vec3x4, Vec3x8};
use shading::{
    BlinnPhong, BlinnPhongBrdf, BlinnPhongNormalization, Brdf, EnergyPolicy, Error, Lambert,
    LambertBrdf, Lane, Light, ModifiedPhongBrdf, Phong, PowTier, ShadingModel, SoaVec3, Vec3,
};

use crate::bytes::Bytes;
use crate::simd_common::{
    judge, BrdfParams, Fmt, Lobe, Material, Outcome, PowModel, Quantity, RefLight, Verdict,
};
use crate::values::{
    around_one, check_validation, direction, param, precondition_ok, shininess, unit_interval,
    unit_or_nan, vector, Float, Role,
};

// ===========================================================================
// The decoded case
// ===========================================================================

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Layout {
    Uniform,
    Soa,
    Aos,
    AosAligned,
}

const LAYOUTS: [Layout; 4] = [
    Layout::Uniform,
    Layout::Soa,
    Layout::Aos,
    Layout::AosAligned,
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lights {
    One,
    Several,
    PerSample(Layout),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Form {
    Lambert,
    ModifiedPhong,
    BlinnExact,
    BlinnPopular,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Shade {
        lobe: Lobe,
        terms: bool,
        lights: Lights,
    },
    Brdf {
        form: Form,
        cosine: bool,
        lights: Layout,
    },
}

/// The argument a case gives the wrong length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Arg {
    Normals,
    View,
    Lights,
    Specular,
}

/// Lengths past 67: around the driver's block of 256 and its lane counts.
const LONG: [usize; 10] = [68, 100, 127, 128, 255, 256, 257, 300, 513, 1031];

/// One decoded batch call. Every float is the exact `f64` copy of the
/// value of the scalar type under test.
#[derive(Debug)]
struct Case {
    single: bool,
    kind: Kind,
    normals: Layout,
    view: Layout,
    tier: PowTier,
    len: usize,
    in_off: usize,
    out_off: usize,
    wrong: Option<(Arg, usize)>,
    k_a: f64,
    ambient: f64,
    k_d: f64,
    k_s: f64,
    alpha: f64,
    policy: EnergyPolicy,
    /// The uniform lights: direction, diffuse and specular power.
    lights: Vec<([f64; 3], f64, f64)>,
    /// The powers of the per-sample light.
    powers: (f64, f64),
    /// Per sample `[N, L, V]` as the batch sees them (uniform ones
    /// repeated; `L` is the first uniform light for uniform lights).
    samples: Vec<[[f64; 3]; 3]>,
}

const N: usize = 0;
const L: usize = 1;
const V: usize = 2;

impl Case {
    fn decode<T: Float>(b: &mut Bytes) -> Self {
        let h0 = b.u8();
        let h1 = b.u8();
        let h2 = b.u8();
        let h3 = b.u8();
        let h4 = b.u8();
        let flag = h2 & 1 == 1;
        let kind = match (h0 >> 2) % 7 {
            k @ 0..=2 => Kind::Shade {
                lobe: [Lobe::None, Lobe::Phong, Lobe::Blinn][usize::from(k)],
                terms: flag,
                lights: match (h1 >> 4) & 3 {
                    0 => Lights::One,
                    1 => Lights::Several,
                    _ => Lights::PerSample(LAYOUTS[usize::from(h1 >> 6)]),
                },
            },
            k => Kind::Brdf {
                form: [
                    Form::Lambert,
                    Form::ModifiedPhong,
                    Form::BlinnExact,
                    Form::BlinnPopular,
                ][usize::from(k - 3)],
                cosine: flag,
                lights: LAYOUTS[usize::from((h1 >> 4) & 3)],
            },
        };
        let normals = LAYOUTS[usize::from(h1 & 3)];
        let view = LAYOUTS[usize::from((h1 >> 2) & 3)];
        let len = if h3 < 204 {
            usize::from(h3 % 68)
        } else {
            LONG[usize::from(h3 - 204) % LONG.len()]
        };
        let mut case = Self {
            single: T::SINGLE,
            kind,
            normals,
            view,
            tier: if h2 & 2 == 0 {
                PowTier::Accurate
            } else {
                PowTier::Fast
            },
            len,
            in_off: usize::from((h2 >> 2) & 7),
            out_off: usize::from((h2 >> 5) & 7),
            wrong: None,
            k_a: param::<T>(b, around_one),
            ambient: param::<T>(b, unit_interval),
            k_d: param::<T>(b, unit_interval),
            k_s: param::<T>(b, unit_interval),
            alpha: param::<T>(b, shininess),
            policy: match b.u8() {
                0..=199 => EnergyPolicy::Allow,
                200..=227 => EnergyPolicy::Rescale,
                _ => EnergyPolicy::Reject,
            },
            lights: Vec::new(),
            powers: (0.0, 0.0),
            samples: Vec::new(),
        };
        if h4 >= 232 {
            let arg = [Arg::Normals, Arg::View, Arg::Lights, Arg::Specular][usize::from(h4 % 4)];
            let delta = b.pick(&[1i64, -1, 4, 17, -1000]);
            let wrong_len = (len as i64 + delta).max(0) as usize;
            if wrong_len != len && case.per_sample(arg) {
                case.wrong = Some((arg, wrong_len));
            }
        }
        let uniform_lights = match kind {
            Kind::Shade {
                lights: Lights::One,
                ..
            } => 1,
            Kind::Shade {
                lights: Lights::Several,
                ..
            } => 3,
            _ => 0,
        };
        for _ in 0..uniform_lights {
            let dir = unit_or_nan::<T>(direction::<T>(b, Role::Light, None, None));
            let d = param::<T>(b, around_one);
            let s = param::<T>(b, around_one);
            case.lights.push((dir, d, s));
        }
        case.powers = (param::<T>(b, around_one), param::<T>(b, around_one));
        let fixed_n =
            (normals == Layout::Uniform).then(|| direction::<T>(b, Role::Normal, None, None));
        let fixed_l = match case.light_layout() {
            None => Some(case.lights[0].0),
            Some(Layout::Uniform) => Some(direction::<T>(b, Role::Light, fixed_n, None)),
            Some(_) => None,
        };
        let fixed_v =
            (view == Layout::Uniform).then(|| direction::<T>(b, Role::View, fixed_n, fixed_l));
        for _ in 0..len {
            let n = fixed_n.unwrap_or_else(|| direction::<T>(b, Role::Normal, None, None));
            let l = fixed_l.unwrap_or_else(|| direction::<T>(b, Role::Light, Some(n), None));
            let v = fixed_v.unwrap_or_else(|| direction::<T>(b, Role::View, Some(n), Some(l)));
            case.samples.push([n, l, v]);
        }
        case
    }

    /// The layout of the per-sample light directions (`None`: uniform lights).
    fn light_layout(&self) -> Option<Layout> {
        match self.kind {
            Kind::Shade {
                lights: Lights::PerSample(layout),
                ..
            } => Some(layout),
            Kind::Shade { .. } => None,
            Kind::Brdf { lights, .. } => Some(lights),
        }
    }

    fn terms(&self) -> bool {
        matches!(self.kind, Kind::Shade { terms: true, .. })
    }

    /// Whether `arg` has a length of its own in this case.
    fn per_sample(&self, arg: Arg) -> bool {
        let is = |l: Layout| l != Layout::Uniform;
        match arg {
            Arg::Normals => is(self.normals),
            Arg::View => is(self.view),
            Arg::Lights => self.light_layout().is_some_and(is),
            Arg::Specular => self.terms(),
        }
    }

    fn len_of(&self, arg: Arg) -> usize {
        match self.wrong {
            Some((a, len)) if a == arg => len,
            _ => self.len,
        }
    }

    /// The vectors of role `k` for an argument of length `len` (padded
    /// with `+z` past the samples).
    fn role(&self, k: usize, len: usize) -> Vec<[f64; 3]> {
        (0..len)
            .map(|i| self.samples.get(i).map_or([0.0, 0.0, 1.0], |s| s[k]))
            .collect()
    }

    fn uniform(&self, k: usize, fallback: [f64; 3]) -> [f64; 3] {
        self.samples.first().map_or(fallback, |s| s[k])
    }

    fn model_name(&self) -> String {
        let p = if self.single { "f32" } else { "f64" };
        match self.kind {
            Kind::Shade {
                lobe,
                terms,
                lights,
            } => format!(
                "{p} {lobe:?} {} lights {lights:?}",
                if terms { "terms" } else { "intensity" }
            ),
            Kind::Brdf {
                form,
                cosine,
                lights,
            } => format!(
                "{p} {form:?} BRDF{} lights {lights:?}",
                if cosine { " ×cos" } else { "" }
            ),
        }
    }

    fn describe(&self, i: usize) -> String {
        let mut s = format!(
            "{} (normals {:?}, view {:?}, tier {:?}, offsets in {} out {}, wrong length {:?}), \
             len {}: k_a {:e} I_a {:e} k_d {:e} k_s {:e} α {:e} policy {:?} lights {:?} \
             per-sample powers {:?}",
            self.model_name(),
            self.normals,
            self.view,
            self.tier,
            self.in_off,
            self.out_off,
            self.wrong,
            self.len,
            self.k_a,
            self.ambient,
            self.k_d,
            self.k_s,
            self.alpha,
            self.policy,
            self.lights,
            self.powers
        );
        if let Some(smp) = self.samples.get(i) {
            let _ = write!(
                s,
                "; sample {i}: N {:?} L {:?} V {:?}",
                smp[N], smp[L], smp[V]
            );
        }
        s
    }
}

// ===========================================================================
// Running a batch
// ===========================================================================

/// What the padding around input sub-slices holds: never read.
const GARBAGE: f64 = -7.5e30;

/// Backing storage of one `Directions` argument, with garbage around the
/// sub-slice the batch sees.
struct DirBuf<T: Float> {
    layout: Layout,
    uniform: T::Vec3,
    x: Vec<T>,
    y: Vec<T>,
    z: Vec<T>,
    aos: Vec<T::Vec3>,
    aligned: Vec<T::Vec3A>,
    off: usize,
    len: usize,
}

impl<T: Float> DirBuf<T> {
    fn new(layout: Layout, vectors: &[[f64; 3]], uniform: [f64; 3], off: usize) -> Self {
        let len = vectors.len();
        let total = off + len + 5;
        let g = T::from_f64(GARBAGE);
        let mut b = Self {
            layout,
            uniform: vector(uniform),
            x: vec![g; total],
            y: vec![g; total],
            z: vec![g; total],
            aos: vec![vector([GARBAGE; 3]); total],
            aligned: vec![vector([GARBAGE; 3]); total],
            off,
            len,
        };
        for (i, v) in vectors.iter().enumerate() {
            match layout {
                Layout::Uniform => {}
                Layout::Soa => {
                    b.x[off + i] = T::from_f64(v[0]);
                    b.y[off + i] = T::from_f64(v[1]);
                    b.z[off + i] = T::from_f64(v[2]);
                }
                Layout::Aos => b.aos[off + i] = vector(*v),
                Layout::AosAligned => b.aligned[off + i] = vector(*v),
            }
        }
        b
    }

    fn dirs(&self) -> Directions<'_, T> {
        let r = self.off..self.off + self.len;
        match self.layout {
            Layout::Uniform => Directions::Uniform(self.uniform),
            Layout::Soa => Directions::Soa(
                SoaSlices::new(&self.x[r.clone()], &self.y[r.clone()], &self.z[r])
                    .expect("three slices of one length"),
            ),
            Layout::Aos => Directions::Aos(&self.aos[r]),
            Layout::AosAligned => Directions::AosAligned(&self.aligned[r]),
        }
    }
}

/// The inputs of a case, built once and shared by every backend's run.
struct Inputs<T: Float> {
    normals: DirBuf<T>,
    view: DirBuf<T>,
    lights: Option<DirBuf<T>>,
    uniform_lights: Vec<Light<T>>,
}

/// The output slices with sentinels around the range the batch may write.
struct Outputs<T: Float> {
    first: Vec<T>,
    second: Vec<T>,
}

impl<T: Float> Outputs<T> {
    fn new(case: &Case) -> Self {
        let make = |len: usize| vec![T::sentinel(); case.out_off + len + 5];
        Self {
            first: make(case.len),
            second: if case.terms() {
                make(case.len_of(Arg::Specular))
            } else {
                Vec::new()
            },
        }
    }
}

/// A model or BRDF of the case, validated.
enum Model<T: Float> {
    Lambert(Lambert<T>),
    Phong(Phong<T>),
    Blinn(BlinnPhong<T>),
    LambertBrdf(LambertBrdf<T>),
    ModifiedPhong(ModifiedPhongBrdf<T>),
    BlinnBrdf(BlinnPhongBrdf<T>),
}

impl<T: Float> Model<T> {
    /// The model, or the failure of its constructor's check (`Ok(None)`:
    /// rejected as documented).
    fn build(case: &Case) -> Result<Option<Self>, String> {
        let t = T::from_f64;
        let (k_a, k_d, k_s, a) = (case.k_a, case.k_d, case.k_s, case.alpha);
        macro_rules! check {
            ($what:expr, $result:expr, $params:expr, $gain:expr, $wrap:expr) => {{
                let r = $result;
                check_validation($what, &r, $params, $gain)?;
                Ok(r.ok().map($wrap))
            }};
        }
        let reject = case.policy == EnergyPolicy::Reject;
        match case.kind {
            Kind::Shade { lobe, .. } => match lobe {
                Lobe::None => check!(
                    "Lambert",
                    Lambert::new(t(k_d)).and_then(|m| m.with_ambient(t(k_a))),
                    &[("k_d", k_d), ("k_a", k_a)],
                    false,
                    Model::Lambert
                ),
                Lobe::Phong => check!(
                    "Phong",
                    Phong::new(t(k_d), t(k_s), t(a)).and_then(|m| m.with_ambient(t(k_a))),
                    &[("k_d", k_d), ("k_s", k_s), ("shininess", a), ("k_a", k_a)],
                    false,
                    Model::Phong
                ),
                Lobe::Blinn => check!(
                    "BlinnPhong",
                    BlinnPhong::new(t(k_d), t(k_s), t(a)).and_then(|m| m.with_ambient(t(k_a))),
                    &[("k_d", k_d), ("k_s", k_s), ("shininess", a), ("k_a", k_a)],
                    false,
                    Model::Blinn
                ),
            },
            Kind::Brdf { form, .. } => {
                let params = [("k_d", k_d), ("k_s", k_s), ("exponent", a)];
                match form {
                    Form::Lambert => check!(
                        "LambertBrdf",
                        LambertBrdf::with_policy(t(k_d), case.policy),
                        &params[..1],
                        reject,
                        Model::LambertBrdf
                    ),
                    Form::ModifiedPhong => check!(
                        "ModifiedPhongBrdf",
                        ModifiedPhongBrdf::with_policy(t(k_d), t(k_s), t(a), case.policy),
                        &params,
                        reject,
                        Model::ModifiedPhong
                    ),
                    Form::BlinnExact | Form::BlinnPopular => check!(
                        "BlinnPhongBrdf",
                        BlinnPhongBrdf::with_policy(
                            t(k_d),
                            t(k_s),
                            t(a),
                            if form == Form::BlinnExact {
                                BlinnPhongNormalization::Exact
                            } else {
                                BlinnPhongNormalization::Popular
                            },
                            case.policy
                        ),
                        &params,
                        reject,
                        Model::BlinnBrdf
                    ),
                }
            }
        }
    }

    /// The reference's parameters: the intensity model's as decoded, a
    /// BRDF's as it holds them (a rescaled BRDF has other coefficients).
    fn reference_params(&self, case: &Case) -> Reference {
        let material = |lobe| Material {
            lobe,
            k_a: case.k_a,
            k_d: case.k_d,
            k_s: if lobe == Lobe::None { 0.0 } else { case.k_s },
            alpha: if lobe == Lobe::None { 0.0 } else { case.alpha },
        };
        match self {
            Model::Lambert(_) => Reference::Shade(material(Lobe::None)),
            Model::Phong(_) => Reference::Shade(material(Lobe::Phong)),
            Model::Blinn(_) => Reference::Shade(material(Lobe::Blinn)),
            Model::LambertBrdf(b) => Reference::Brdf(BrdfParams::Lambert {
                k_d: b.k_d().to_f64(),
            }),
            Model::ModifiedPhong(b) => Reference::Brdf(BrdfParams::ModifiedPhong {
                k_d: b.k_d().to_f64(),
                k_s: b.k_s().to_f64(),
                n: b.exponent().to_f64(),
            }),
            Model::BlinnBrdf(b) => Reference::Brdf(BrdfParams::BlinnPhong {
                k_d: b.k_d().to_f64(),
                k_s: b.k_s().to_f64(),
                n: b.exponent().to_f64(),
                exact: b.normalization() == BlinnPhongNormalization::Exact,
            }),
        }
    }
}

enum Reference {
    Shade(Material),
    Brdf(BrdfParams),
}

/// Runs the case's batch on `backend` (`None`: dispatch).
fn run<T: Float>(
    case: &Case,
    model: &Model<T>,
    inputs: &Inputs<T>,
    backend: Option<Backend>,
) -> (Result<(), Error>, Outputs<T>) {
    let mut out = Outputs::new(case);
    let options = BatchOptions {
        tier: case.tier,
        backend,
    };
    let r1 = case.out_off..case.out_off + case.len;
    let r2 = case.out_off..case.out_off + case.len_of(Arg::Specular);
    let (n, v) = (inputs.normals.dirs(), inputs.view.dirs());
    let result = match model {
        Model::Lambert(m) => shade(m, case, inputs, &mut out, r1, r2, options),
        Model::Phong(m) => shade(m, case, inputs, &mut out, r1, r2, options),
        Model::Blinn(m) => shade(m, case, inputs, &mut out, r1, r2, options),
        Model::LambertBrdf(b) => brdf(b, case, inputs, &n, &v, &mut out.first[r1], options),
        Model::ModifiedPhong(b) => brdf(b, case, inputs, &n, &v, &mut out.first[r1], options),
        Model::BlinnBrdf(b) => brdf(b, case, inputs, &n, &v, &mut out.first[r1], options),
    };
    (result, out)
}

fn shade<T: Float, M: ShadingModel<T>>(
    m: &M,
    case: &Case,
    inputs: &Inputs<T>,
    out: &mut Outputs<T>,
    r1: core::ops::Range<usize>,
    r2: core::ops::Range<usize>,
    options: BatchOptions,
) -> Result<(), Error> {
    let lights = match &inputs.lights {
        Some(l) => BatchLights::per_sample(
            l.dirs(),
            T::from_f64(case.powers.0),
            T::from_f64(case.powers.1),
        )?,
        None => BatchLights::uniform(&inputs.uniform_lights),
    };
    let (n, v) = (inputs.normals.dirs(), inputs.view.dirs());
    if case.terms() {
        m.terms_batch(
            &n,
            &v,
            &lights,
            &mut out.first[r1],
            &mut out.second[r2],
            options,
        )
    } else {
        m.intensity_batch(
            T::from_f64(case.ambient),
            &n,
            &v,
            &lights,
            &mut out.first[r1],
            options,
        )
    }
}

fn brdf<T: Float, B: Brdf<T>>(
    b: &B,
    case: &Case,
    inputs: &Inputs<T>,
    n: &Directions<'_, T>,
    v: &Directions<'_, T>,
    out: &mut [T],
    options: BatchOptions,
) -> Result<(), Error> {
    let cosine = match case.kind {
        Kind::Brdf { cosine: true, .. } => CosineFactor::Included,
        _ => CosineFactor::Excluded,
    };
    let l = inputs
        .lights
        .as_ref()
        .expect("BRDF batches have light directions");
    b.eval_batch(n, &l.dirs(), v, cosine, out, options)
}

/// The error the batch must return on `backend`, in the order the batch
/// docs give: the backend first, then the lengths.
fn expected_error(case: &Case, backend: Option<Backend>) -> Option<Error> {
    if let Some(b) = backend.filter(|b| !b.is_available()) {
        return Some(Error::BackendUnavailable { backend: b.name() });
    }
    let (arg, len) = case.wrong?;
    let name = match arg {
        Arg::Normals => "normals",
        Arg::View => "view",
        Arg::Lights => "lights",
        Arg::Specular => "specular",
    };
    Some(Error::LengthMismatch {
        name,
        len,
        expected: case.len,
    })
}

// ===========================================================================
// The reference
// ===========================================================================

/// Per sample, the possible values of each output.
type Refs = Vec<[Vec<Outcome>; 2]>;

fn reference(case: &Case, r: &Reference, pow: PowModel, samples: &[usize]) -> Refs {
    let fmt = if case.single { Fmt::f32() } else { Fmt::f64() };
    let mut refs = vec![[Vec::new(), Vec::new()]; case.len];
    for &i in samples {
        let [n, l, v] = case.samples[i];
        refs[i] = match r {
            Reference::Shade(m) => {
                let lights: Vec<RefLight> = if case.light_layout().is_some() {
                    vec![RefLight {
                        dir: l,
                        diffuse: case.powers.0,
                        specular: case.powers.1,
                    }]
                } else {
                    case.lights
                        .iter()
                        .map(|&(dir, diffuse, specular)| RefLight {
                            dir,
                            diffuse,
                            specular,
                        })
                        .collect()
                };
                let a = case.ambient;
                if case.terms() {
                    [
                        fmt.shade(pow, m, a, n, v, &lights, Quantity::Diffuse),
                        fmt.shade(pow, m, a, n, v, &lights, Quantity::Specular),
                    ]
                } else {
                    [
                        fmt.shade(pow, m, a, n, v, &lights, Quantity::Total),
                        Vec::new(),
                    ]
                }
            }
            Reference::Brdf(p) => {
                let cosine = matches!(case.kind, Kind::Brdf { cosine: true, .. });
                [fmt.brdf(pow, p, n, l, v, cosine), Vec::new()]
            }
        };
    }
    refs
}

// ===========================================================================
// Checks
// ===========================================================================

/// A deliberate fault, for the test that shows the checks can fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// No fault: the real check.
    None,
    /// The scalar backend's first checkable result replaced by a value
    /// outside its reference interval.
    Value,
    /// A slot of the scalar backend's output padding overwritten.
    Padding,
    /// The SSE2 backend's first finite non-zero result moved by one ULP.
    Ulp,
}

/// What a check looked at.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// Results inside their proven interval (or the expected special value).
    pub judged: usize,
    /// Results the error model cannot bound (not checked against it).
    pub unbounded: usize,
    /// The constructor rejected the parameters (as documented).
    pub rejected: bool,
    /// The call was expected to fail (a length or backend error).
    pub error_case: bool,
    /// The fault asked for could be applied.
    pub fault_applied: bool,
}

struct Failures(Vec<String>, usize);

impl Failures {
    fn add(&mut self, msg: String) {
        self.1 += 1;
        if self.0.len() < 8 {
            self.0.push(msg);
        }
    }
}

fn same_bits<T: Float>(a: T, b: T) -> bool {
    (a.is_nan() && b.is_nan()) || a.bits() == b.bits()
}

/// Decodes `data` and checks the batch on every backend; `Err` lists the
/// failures.
pub fn check(data: &[u8]) -> Result<Summary, String> {
    check_with(data, Fault::None)
}

/// [`check`] with a deliberate fault injected into one backend's results.
///
/// Batches run in `f32` only. The `f64` ones run the same lane code and
/// are checked against the same reference in `tests/simd.rs`; here they
/// would double the instantiated batch drivers, and with them the target's
/// build time (CI builds it from scratch on every run).
pub fn check_with(data: &[u8], fault: Fault) -> Result<Summary, String> {
    let mut b = Bytes::new(data);
    let case = Case::decode::<f32>(&mut b);
    let summary = check_case::<f32>(&case, fault)?;
    if fault == Fault::None && !summary.rejected {
        check_wide(&case).map_err(|e| format!("{e}; {}", case.describe(0)))?;
    }
    Ok(summary)
}

fn check_case<T: Float>(case: &Case, fault: Fault) -> Result<Summary, String> {
    let mut summary = Summary::default();
    let Some(model) = Model::<T>::build(case).map_err(|e| format!("{e}; {}", case.describe(0)))?
    else {
        summary.rejected = true;
        return Ok(summary);
    };
    // The uniform lights and the per-sample light's powers are validated
    // by their constructors, before any batch.
    let mut uniform_lights = Vec::new();
    for &(dir, d, s) in &case.lights {
        let r = Light::with_powers(vector::<T::Vec3>(dir), T::from_f64(d), T::from_f64(s));
        check_validation(
            "Light::with_powers",
            &r,
            &[("diffuse", d), ("specular", s)],
            false,
        )
        .map_err(|e| format!("{e}; {}", case.describe(0)))?;
        match r {
            Ok(light) => uniform_lights.push(light),
            Err(_) => {
                summary.rejected = true;
                return Ok(summary);
            }
        }
    }
    if case.light_layout().is_some() && matches!(case.kind, Kind::Shade { .. }) {
        let r = BatchLights::<T>::per_sample(
            Directions::Uniform(vector([0.0, 0.0, 1.0])),
            T::from_f64(case.powers.0),
            T::from_f64(case.powers.1),
        );
        let params = [("diffuse", case.powers.0), ("specular", case.powers.1)];
        check_validation("BatchLights::per_sample", &r, &params, false)
            .map_err(|e| format!("{e}; {}", case.describe(0)))?;
        if r.is_err() {
            summary.rejected = true;
            return Ok(summary);
        }
    }

    let off = case.in_off;
    let inputs = Inputs {
        normals: DirBuf::new(
            case.normals,
            &case.role(N, case.len_of(Arg::Normals)),
            case.uniform(N, [0.0, 0.0, 1.0]),
            off,
        ),
        view: DirBuf::new(
            case.view,
            &case.role(V, case.len_of(Arg::View)),
            case.uniform(V, [0.0, 0.0, 1.0]),
            off,
        ),
        lights: case.light_layout().map(|layout| {
            DirBuf::new(
                layout,
                &case.role(L, case.len_of(Arg::Lights)),
                case.uniform(L, [0.0, 0.0, 1.0]),
                off,
            )
        }),
        uniform_lights,
    };

    let mut fails = Failures(Vec::new(), 0);
    let available: Vec<Backend> = Backend::ALL
        .into_iter()
        .filter(|b| b.is_available())
        .collect();
    let mut runs: Vec<(Option<Backend>, Result<(), Error>, Outputs<T>)> = Vec::new();
    for backend in Backend::ALL.into_iter().map(Some).chain([None]) {
        let (result, out) = run(case, &model, &inputs, backend);
        runs.push((backend, result, out));
    }

    let reference_params = model.reference_params(case);
    let all: Vec<usize> = (0..case.len).collect();
    let refs = if case.wrong.is_none() {
        reference(
            case,
            &reference_params,
            PowModel::for_tier(case.tier, T::SINGLE),
            &all,
        )
    } else {
        Vec::new()
    };

    // Faults, applied to the results before the checks.
    for (backend, result, out) in &mut runs {
        let target = match fault {
            Fault::None => None,
            Fault::Value | Fault::Padding => Some(Backend::Scalar),
            Fault::Ulp => Some(Backend::Sse2),
        };
        if *backend != target || target.is_none() {
            continue;
        }
        match fault {
            Fault::Padding => {
                if let Some(last) = out.first.last_mut() {
                    *last = T::ZERO;
                    summary.fault_applied = true;
                }
            }
            Fault::Value if result.is_ok() => {
                'samples: for i in (0..case.len).filter(|&i| !infinite_input(case, i)) {
                    for c in [f64::NAN, 0.5, -1.0, 1e30, f64::INFINITY] {
                        let c = T::from_f64(c);
                        if let Verdict::Fail(_) = judge(&refs[i][0], c.to_f64()) {
                            out.first[case.out_off + i] = c;
                            summary.fault_applied = true;
                            break 'samples;
                        }
                    }
                }
            }
            Fault::Ulp if result.is_ok() => {
                for i in 0..case.len {
                    let x = &mut out.first[case.out_off + i];
                    if x.is_finite() && *x != T::ZERO {
                        *x = T::from_raw(x.bits() + 1);
                        summary.fault_applied = true;
                        break;
                    }
                }
            }
            _ => {}
        }
    }

    // Errors: the documented one, on every backend; nothing written.
    for (backend, result, out) in &runs {
        let label = backend.map_or("dispatch", Backend::name);
        let want = expected_error(case, *backend);
        if want.is_some() {
            summary.error_case = true;
        }
        match (result, want) {
            (Ok(()), None) => {}
            (Err(e), Some(w)) if *e == w => {}
            (r, w) => fails.add(format!(
                "[error] {label}: got {r:?}, want {:?}; {}",
                w.map_or(Ok(()), Err),
                case.describe(0)
            )),
        }
        let written = |len: usize| match result {
            Ok(()) => case.out_off..case.out_off + len,
            Err(_) => 0..0,
        };
        for (which, slice, len) in [
            (0, &out.first, case.len),
            (1, &out.second, case.len_of(Arg::Specular)),
        ] {
            let range = written(len);
            if let Some(i) = (0..slice.len())
                .find(|&i| !range.contains(&i) && slice[i].bits() != T::sentinel().bits())
            {
                fails.add(format!(
                    "[untouched] {label}: output {which} slot {i} (batch range {range:?}, \
                     result {result:?}) was written: {:e}; {}",
                    slice[i].to_f64(),
                    case.describe(0)
                ));
            }
        }
    }

    if case.wrong.is_none() {
        // Every result against the reference.
        for (backend, result, out) in &runs {
            if result.is_err() {
                continue;
            }
            let label = backend.map_or("dispatch", Backend::name);
            let outputs: &[(usize, &Vec<T>)] = if case.terms() {
                &[(0, &out.first), (1, &out.second)]
            } else {
                &[(0, &out.first)]
            };
            for &(which, slice) in outputs {
                for i in 0..case.len {
                    let got = slice[case.out_off + i].to_f64();
                    match judge(&refs[i][which], got) {
                        Verdict::Fail(_) if infinite_input(case, i) && !got.is_finite() => {
                            summary.unbounded += 1;
                        }
                        Verdict::Fail(msg) => fails.add(format!(
                            "[reference] {label} output {which}: {msg}; {}",
                            case.describe(i)
                        )),
                        Verdict::Unknown => summary.unbounded += 1,
                        _ => summary.judged += 1,
                    }
                }
            }
        }
        // The scalar API, where its debug-asserted preconditions allow.
        check_scalar_api(case, &model, &inputs, &reference_params, &mut fails);
    }

    // Bit for bit: the groups with the same arithmetic, and dispatch. Fast
    // Blinn-Phong's quotient (`Lane::div_fast`) is AVX-512's refined
    // reciprocal estimate and AVX2's division: within the bound, not the
    // same bits.
    let find = |want: Option<Backend>| runs.iter().find(|r| r.0 == want);
    let blinn_fast = case.tier == PowTier::Fast
        && matches!(
            case.kind,
            Kind::Shade {
                lobe: Lobe::Blinn,
                ..
            }
        );
    let fused_pair = (Some(Backend::Avx2Fma), Some(Backend::Avx512));
    let pairs = [
        (Some(Backend::Scalar), Some(Backend::Sse2)),
        fused_pair,
        (None, Some(Backend::active())),
    ];
    for (a, b) in pairs {
        if blinn_fast && (a, b) == fused_pair {
            continue;
        }
        let (Some(ra), Some(rb)) = (find(a), find(b)) else {
            continue;
        };
        if !(available.iter().any(|x| Some(*x) == a) || a.is_none())
            || !available.iter().any(|x| Some(*x) == b)
        {
            continue;
        }
        for (which, sa, sb) in [
            (0, &ra.2.first, &rb.2.first),
            (1, &ra.2.second, &rb.2.second),
        ] {
            if let Some(i) = (0..sa.len()).find(|&i| !same_bits(sa[i], sb[i])) {
                fails.add(format!(
                    "[bitwise] {} vs {} output {which} slot {i}: {:e} ({:#x}) vs {:e} ({:#x}); {}",
                    a.map_or("dispatch", Backend::name),
                    b.map_or("dispatch", Backend::name),
                    sa[i].to_f64(),
                    sa[i].bits(),
                    sb[i].to_f64(),
                    sb[i].bits(),
                    case.describe(i.saturating_sub(case.out_off))
                ));
            }
        }
    }

    if fails.1 == 0 {
        Ok(summary)
    } else {
        Err(format!(
            "{} failure(s); the first ones:\n{}",
            fails.1,
            fails.0.join("\n")
        ))
    }
}

/// Whether sample `i` has an infinite input component. Then any
/// non-finite result is accepted, as the error model intends for infinite
/// inputs (its "lenient" values), which its gates do not yet carry out:
/// `Fmt::le_zero` decides on the `f64` value of a cosine, but the `f32`
/// dot product may overflow a partial sum first and give NaN instead of
/// `−∞` (`N = (MAX, MAX, MAX)`, `V` with a `−∞` component), which opens
/// the gate the reference closes.
fn infinite_input(case: &Case, i: usize) -> bool {
    case.samples[i].iter().flatten().any(|c| c.is_infinite())
}

/// The scalar API on each sample whose vectors meet its preconditions,
/// against the reference with the scalar `powf` (≤ 1 ULP).
fn check_scalar_api<T: Float>(
    case: &Case,
    model: &Model<T>,
    inputs: &Inputs<T>,
    reference_params: &Reference,
    fails: &mut Failures,
) {
    let callable: Vec<usize> = (0..case.len)
        .filter(|&i| {
            let [n, l, v] = case.samples[i];
            precondition_ok(&[n, l, v])
        })
        .collect();
    if callable.is_empty() {
        return;
    }
    let pow = if T::SINGLE {
        PowModel::Accurate32
    } else {
        PowModel::Libm64
    };
    let refs = reference(case, reference_params, pow, &callable);
    // Only the intensity models take a per-sample light (with powers);
    // a BRDF's light directions are bare.
    let per_sample_light = case.light_layout().is_some() && matches!(case.kind, Kind::Shade { .. });
    for &i in &callable {
        let [n, l, v] = case.samples[i];
        let (n, l, v): (T::Vec3, T::Vec3, T::Vec3) = (vector(n), vector(l), vector(v));
        let lights: Vec<Light<T>> = if per_sample_light {
            match Light::with_powers(l, T::from_f64(case.powers.0), T::from_f64(case.powers.1)) {
                Ok(light) => vec![light],
                Err(e) => {
                    fails.add(format!("[scalar api] Light::with_powers: {e}"));
                    continue;
                }
            }
        } else {
            inputs.uniform_lights.clone()
        };
        let ambient = T::from_f64(case.ambient);
        let got: [Option<T>; 2] = match model {
            Model::Lambert(m) => scalar_shade(m, case, ambient, n, v, &lights),
            Model::Phong(m) => scalar_shade(m, case, ambient, n, v, &lights),
            Model::Blinn(m) => scalar_shade(m, case, ambient, n, v, &lights),
            Model::LambertBrdf(b) => [Some(scalar_brdf(b, case, n, l, v)), None],
            Model::ModifiedPhong(b) => [Some(scalar_brdf(b, case, n, l, v)), None],
            Model::BlinnBrdf(b) => [Some(scalar_brdf(b, case, n, l, v)), None],
        };
        for (which, g) in got.iter().enumerate() {
            let Some(g) = g else { continue };
            let got = g.to_f64();
            if infinite_input(case, i) && !got.is_finite() {
                continue;
            }
            if let Verdict::Fail(msg) = judge(&refs[i][which], got) {
                fails.add(format!(
                    "[scalar api] output {which}: {msg}; {}",
                    case.describe(i)
                ));
            }
        }
    }
}

fn scalar_shade<T: Float, M: ShadingModel<T>>(
    m: &M,
    case: &Case,
    ambient: T,
    n: T::Vec3,
    v: T::Vec3,
    lights: &[Light<T>],
) -> [Option<T>; 2] {
    if case.terms() {
        let t = m.terms_lights(ambient, n, v, lights);
        [Some(t.diffuse), Some(t.specular)]
    } else {
        [Some(m.intensity_lights(ambient, n, v, lights)), None]
    }
}

fn scalar_brdf<T: Float, B: Brdf<T>>(b: &B, case: &Case, n: T::Vec3, l: T::Vec3, v: T::Vec3) -> T {
    if matches!(case.kind, Kind::Brdf { cosine: true, .. }) {
        b.eval_times_cos(n, l, v)
    } else {
        b.eval(n, l, v)
    }
}

// ===========================================================================
// The portable wide types
// ===========================================================================

/// `terms_wide` on `Vec3x4`, `Vec3x8` and `Vec3x16` (the portable lanes:
/// the same algorithm, unfused) equals the scalar backend's `terms_batch`
/// bit for bit, for one uniform light; checked on the first two chunks.
fn check_wide(case: &Case) -> Result<(), String> {
    let Kind::Shade {
        lobe,
        lights: Lights::One,
        ..
    } = case.kind
    else {
        return Ok(());
    };
    if case.wrong.is_some() || case.len < 4 {
        return Ok(());
    }
    let t = |x: f64| x as f32;
    let (dir, d, s) = case.lights[0];
    let light = Light::with_powers(vector::<Vec3>(dir), t(d), t(s)).map_err(|e| e.to_string())?;
    let n: Vec<Vec3> = case.role(N, case.len).into_iter().map(vector).collect();
    let v: Vec<Vec3> = case.role(V, case.len).into_iter().map(vector).collect();
    let (mut diffuse, mut specular) = (vec![0.0f32; case.len], vec![0.0f32; case.len]);
    let options = BatchOptions {
        tier: case.tier,
        backend: Some(Backend::Scalar),
    };
    let lights = [light];
    let ambient = t(case.ambient);
    macro_rules! with_model {
        ($m:ident => $body:expr) => {
            match lobe {
                Lobe::None => {
                    let $m = Lambert::new(t(case.k_d))
                        .and_then(|m| m.with_ambient(t(case.k_a)))
                        .map_err(|e| e.to_string())?;
                    $body
                }
                Lobe::Phong => {
                    let $m = Phong::new(t(case.k_d), t(case.k_s), t(case.alpha))
                        .and_then(|m| m.with_ambient(t(case.k_a)))
                        .map_err(|e| e.to_string())?;
                    $body
                }
                Lobe::Blinn => {
                    let $m = BlinnPhong::new(t(case.k_d), t(case.k_s), t(case.alpha))
                        .and_then(|m| m.with_ambient(t(case.k_a)))
                        .map_err(|e| e.to_string())?;
                    $body
                }
            }
        };
    }
    with_model!(m => m
        .terms_batch(
            &Directions::Aos(&n),
            &Directions::Aos(&v),
            &BatchLights::uniform(&lights),
            &mut diffuse,
            &mut specular,
            options,
        )
        .map_err(|e| e.to_string())?);
    let mut fails = Vec::new();
    let mut compare = |lanes: usize, start: usize, d: &[f32], s: &[f32], a: &[f32]| {
        for k in 0..lanes {
            let i = start + k;
            let want_ambient = t(case.k_a) * ambient;
            for (what, got, want) in [
                ("diffuse", d[k], diffuse[i]),
                ("specular", s[k], specular[i]),
                ("ambient", a[k], want_ambient),
            ] {
                if !same_bits(got, want) {
                    fails.push(format!(
                        "[wide] terms_wide ×{lanes} {what} of sample {i}: {got:e} ({:#x}) vs the \
                         scalar backend's {want:e} ({:#x})",
                        got.to_bits(),
                        want.to_bits()
                    ));
                }
            }
        }
    };
    macro_rules! wide {
        ($ty:ty, $lanes:literal) => {
            for start in (0..case.len.saturating_sub($lanes - 1)).step_by($lanes).take(2) {
                let nn: $ty = SoaVec3::from(<[Vec3; $lanes]>::try_from(&n[start..start + $lanes]).unwrap());
                let vv: $ty = SoaVec3::from(<[Vec3; $lanes]>::try_from(&v[start..start + $lanes]).unwrap());
                let terms = with_model!(m => m.terms_wide(ambient, nn, vv, &light, case.tier));
                compare(
                    $lanes,
                    start,
                    &lane_array(terms.diffuse),
                    &lane_array(terms.specular),
                    &lane_array(terms.ambient),
                );
            }
        };
    }
    wide!(Vec3x4, 4);
    wide!(Vec3x8, 8);
    wide!(Vec3x16, 16);
    if fails.is_empty() {
        Ok(())
    } else {
        Err(fails.join("\n"))
    }
}

/// The lanes of a portable wide value.
fn lane_array<W: Lane<Scalar = f32>>(w: W) -> Vec<f32> {
    let mut out = vec![0.0f32; W::LANES];
    w.store(&mut out);
    out
}
