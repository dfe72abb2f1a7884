//! Differential tests of every SIMD backend of the batch API.
//!
//! Each backend this CPU has runs every model, called directly
//! (`BatchOptions::backend = Some(b)`) and through dispatch (`None`), on
//! random and edge inputs, and every result is checked against an
//! independent `f64` evaluation of the same `f32` inputs with a per-sample
//! error bound (the derivation is in `simd_common`, "The error model").
//! On top of that, backends that must agree bit for bit are compared bit
//! for bit, lengths and layouts are exercised exhaustively at small sizes,
//! and outputs carry sentinels that must survive.
//!
//! The error tables are printed; see them with `--nocapture`. A backend
//! this CPU lacks is skipped with a message, unless it is named in
//! `SHADING_REQUIRE_BACKEND` (comma-separated [`Backend::name`]s).

mod simd_common;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::RwLock;

use shading::batch::{BatchLights, BatchOptions, CosineFactor, Directions, SoaSlices};
use shading::simd::Backend;
use shading::{
    BlinnPhong, BlinnPhongBrdf, BlinnPhongNormalization, Brdf, EnergyPolicy, Lambert, LambertBrdf,
    Light, ModifiedPhongBrdf, Phong, PowTier, ShadingModel, Vec3, Vec3A,
};
use simd_common::*;

/// Tests that call the batch API with `backend: None` hold this for reading;
/// the test that calls `force` holds it for writing, so that no dispatched
/// call runs while a backend is forced.
static FORCE_LOCK: RwLock<()> = RwLock::new(());

const TIERS: [PowTier; 2] = [PowTier::Accurate, PowTier::Fast];
const OFFSETS: [usize; 5] = [0, 1, 3, 5, 7];
const ALPHAS: [f32; 10] = [0.0, 0.5, 1.0, 2.0, 7.3, 32.0, 100.5, 128.0, 1000.0, 1e4];
/// What every output slot outside the written range holds, and must still
/// hold afterwards: a quiet NaN with a payload no computation produces.
const SENTINEL: u32 = 0x7fc5_a5a5;
/// What the padding around input sub-slices holds.
const GARBAGE: f32 = -7.5e30;

// ===========================================================================
// Inputs
// ===========================================================================

/// A layout of per-sample directions (or one for all).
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

/// Backing storage of one `Directions` argument, with garbage around the
/// sub-slice the batch sees.
struct DirBuf {
    layout: Layout,
    uniform: [f32; 3],
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    aos: Vec<Vec3>,
    aligned: Vec<Vec3A>,
    off: usize,
    len: usize,
}

impl DirBuf {
    fn new(layout: Layout, vectors: &[[f32; 3]], uniform: [f32; 3], off: usize) -> Self {
        let len = vectors.len();
        let total = off + len + 5;
        let mut b = Self {
            layout,
            uniform,
            x: vec![GARBAGE; total],
            y: vec![GARBAGE; total],
            z: vec![GARBAGE; total],
            aos: vec![Vec3::splat(GARBAGE); total],
            aligned: vec![Vec3A::splat(GARBAGE); total],
            off,
            len,
        };
        for (i, v) in vectors.iter().enumerate() {
            match layout {
                Layout::Uniform => {}
                Layout::Soa => {
                    b.x[off + i] = v[0];
                    b.y[off + i] = v[1];
                    b.z[off + i] = v[2];
                }
                Layout::Aos => b.aos[off + i] = Vec3::from_array(*v),
                Layout::AosAligned => b.aligned[off + i] = Vec3A::from_array(*v),
            }
        }
        b
    }

    fn dirs(&self) -> Directions<'_, f32> {
        let r = self.off..self.off + self.len;
        match self.layout {
            Layout::Uniform => Directions::Uniform(Vec3::from_array(self.uniform)),
            Layout::Soa => Directions::Soa(
                SoaSlices::new(&self.x[r.clone()], &self.y[r.clone()], &self.z[r]).unwrap(),
            ),
            Layout::Aos => Directions::Aos(&self.aos[r]),
            Layout::AosAligned => Directions::AosAligned(&self.aligned[r]),
        }
    }
}

fn random_unit(rng: &mut Rng) -> [f32; 3] {
    to_f32(rng.unit())
}

/// A unit vector in the hemisphere around `axis` (if it is finite).
fn hemisphere(rng: &mut Rng, axis: [f32; 3]) -> [f32; 3] {
    let a = widen(axis);
    let v = rng.unit();
    if dot3(a, v) < 0.0 && a.iter().all(|c| c.is_finite()) {
        to_f32(scale3(v, -1.0))
    } else {
        to_f32(v)
    }
}

/// A unit vector at angle `π/2 − delta` from the unit `p`.
fn grazing(rng: &mut Rng, p: [f32; 3], delta: f64) -> [f32; 3] {
    let p = normalize3(widen(p));
    to_f32(perturb(rng, p, core::f64::consts::FRAC_PI_2 - delta))
}

fn finite3(v: [f32; 3]) -> bool {
    v.iter().all(|c| c.is_finite()) && v.iter().any(|&c| c != 0.0)
}

/// Special vectors that are unit (or NaN), as a `Light` accepts.
fn special_unit(rng: &mut Rng) -> [f32; 3] {
    let n = f32::NAN;
    let choices: [[f32; 3]; 12] = [
        [n, 0.0, 1.0],
        [0.0, n, 0.0],
        [n, n, n],
        [-0.0, -0.0, 1.0],
        [0.0, -0.0, -1.0],
        [-0.0, 1.0, -0.0],
        [1e-40, 0.0, 1.0],
        [0.0, -1e-45, 1.0],
        [f32::MIN_POSITIVE, -1e-39, -1.0],
        [1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.6, 0.0, 0.8],
    ];
    choices[rng.below(choices.len() as u64) as usize]
}

/// Any special vector: NaN, ±∞, ±0, subnormal components, non-unit.
fn special_any(rng: &mut Rng) -> [f32; 3] {
    let i = f32::INFINITY;
    match rng.below(16) {
        0..=3 => special_unit(rng),
        4 => [i, 0.0, 0.0],
        5 => [0.0, 0.0, -i],
        6 => [0.3, -i, 0.5],
        7 => [0.0, 0.0, 0.0],
        8 => [-0.0, -0.0, -0.0],
        9 => [1e-39, 1e-39, 0.0],
        10 => [1e-41, -3e-42, 7e-40],
        11 => [3.0, 4.0, 0.0],
        12 => {
            let s = [2.0, 0.5, 1e-20, 1.7, 4.0][rng.below(5) as usize];
            to_f32(scale3(rng.unit(), s))
        }
        13 => to_f32(scale3(rng.unit(), 1.0 + 1e-3)),
        14 => [1e-20, 0.0, 0.0],
        _ => {
            // A unit vector with one component replaced by a subnormal.
            let mut v = random_unit(rng);
            v[rng.below(3) as usize] = 1e-42;
            v
        }
    }
}

/// The roles of a sample's vectors.
const N: usize = 0;
const L: usize = 1;
const V: usize = 2;

/// An edge-case triple `(N, L, V)`; `fixed[k]` are the vectors that are the
/// same for the whole batch (kept as they are; the others are built
/// relative to them). `light_unit`: a free `L` must stay unit (a `Light`);
/// `unit_only`: every vector unit or NaN (for the scalar API, which asserts
/// unit vectors in debug builds).
fn edge_triple(
    rng: &mut Rng,
    fixed: [Option<[f32; 3]>; 3],
    light_unit: bool,
    unit_only: bool,
) -> [[f32; 3]; 3] {
    let mut t = [[0.0f32; 3]; 3];
    for k in 0..3 {
        t[k] = fixed[k].unwrap_or_else(|| random_unit(rng));
    }
    let free = |k: usize| fixed[k].is_none();
    // A relation between two roles, the second one built from the first.
    let pairs = [(N, L), (L, N), (N, V), (V, N), (L, V), (V, L)];
    let (p, q) = pairs[rng.below(pairs.len() as u64) as usize];
    if free(q) && finite3(t[p]) {
        let base = t[p];
        t[q] = match rng.below(9) {
            0 => {
                // Exactly perpendicular with nonzero products: (a, b, 0) ⟂ (b, −a, 0)
                // (the two products round alike and cancel; not unit in general).
                if free(p) {
                    let phi = rng.range(0.0, core::f64::consts::TAU);
                    let (s, c) = phi.sin_cos();
                    t[p] = [c as f32, s as f32, 0.0];
                    [s as f32, -(c as f32), 0.0]
                } else if unit_only {
                    grazing(rng, base, 0.0)
                } else {
                    [base[1], -base[0], 0.0]
                }
            }
            1 => {
                // Exactly perpendicular with zero products.
                if free(p) {
                    t[p] = [0.0, 0.6, 0.8];
                }
                if t[p][0] == 0.0 {
                    [1.0, 0.0, 0.0]
                } else {
                    grazing(rng, t[p], 0.0)
                }
            }
            2 | 3 => {
                let delta = [
                    1e-2, -1e-2, 1e-4, -1e-4, 1e-6, -1e-6, 1e-7, -1e-7, 3e-8, 0.0,
                ][rng.below(10) as usize];
                grazing(rng, base, delta)
            }
            4 => base,
            5 => [-base[0], -base[1], -base[2]],
            _ => {
                // A highlight: V near the mirror direction of L (or N near
                // the bisector).
                let theta = [0.0, 1e-4, 1e-3, 1e-2, 0.1][rng.below(5) as usize];
                let (n, l, v) = (widen(t[N]), widen(t[L]), widen(t[V]));
                let target = match q {
                    V => reflect3(l, normalize3(n)),
                    L => reflect3(v, normalize3(n)),
                    _ => normalize3(add3(normalize3(l), normalize3(v))),
                };
                if target.iter().all(|c| c.is_finite()) && dot3(target, target) > 0.5 {
                    to_f32(perturb(rng, normalize3(target), theta))
                } else {
                    t[q]
                }
            }
        };
    }
    if light_unit && free(L) && (dot3(widen(t[L]), widen(t[L])) - 1.0).abs() > 1e-4 {
        t[L] = random_unit(rng);
    }
    // Sometimes a special vector in a free role.
    if rng.below(3) == 0 {
        let k = rng.below(3) as usize;
        if free(k) {
            t[k] = if (k == L && light_unit) || unit_only {
                special_unit(rng)
            } else {
                special_any(rng)
            };
        }
    }
    t
}

/// A random sample: `L` mostly above the surface, `V` often near the
/// mirror direction, so that highlights are common.
fn random_triple(rng: &mut Rng, fixed: [Option<[f32; 3]>; 3]) -> [[f32; 3]; 3] {
    let n = fixed[N].unwrap_or_else(|| random_unit(rng));
    let l = fixed[L].unwrap_or_else(|| {
        if rng.below(5) == 0 {
            random_unit(rng)
        } else {
            hemisphere(rng, n)
        }
    });
    let v = fixed[V].unwrap_or_else(|| {
        let r = reflect3(widen(l), widen(n));
        if rng.below(2) == 0 && r.iter().all(|c| c.is_finite()) && dot3(r, r) > 0.5 {
            let theta = rng.f64().powi(3) * 0.5;
            to_f32(perturb(rng, normalize3(r), theta))
        } else {
            hemisphere(rng, n)
        }
    });
    [n, l, v]
}

// ===========================================================================
// Configurations
// ===========================================================================

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lights {
    One,
    Several,
    PerSample(Layout),
}

const LIGHT_SETS: [Lights; 6] = [
    Lights::One,
    Lights::Several,
    Lights::PerSample(Layout::Uniform),
    Lights::PerSample(Layout::Soa),
    Lights::PerSample(Layout::Aos),
    Lights::PerSample(Layout::AosAligned),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BrdfKind {
    Lambert,
    ModifiedPhong,
    BlinnExact,
    BlinnPopular,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    /// An intensity model: `intensity_batch`, or `terms_batch` if `terms`.
    Shade {
        lobe: Lobe,
        terms: bool,
        lights: Lights,
    },
    Brdf {
        brdf: BrdfKind,
        cosine: bool,
        lights: Layout,
    },
}

#[derive(Clone, Copy, Debug)]
struct Config {
    kind: Kind,
    normals: Layout,
    view: Layout,
    in_off: usize,
    out_off: usize,
}

impl Config {
    fn model_name(&self) -> String {
        match self.kind {
            Kind::Shade { lobe, terms, .. } => {
                let m = match lobe {
                    Lobe::None => "Lambert",
                    Lobe::Phong => "Phong",
                    Lobe::Blinn => "BlinnPhong",
                };
                format!("{m} {}", if terms { "terms" } else { "intensity" })
            }
            Kind::Brdf { brdf, cosine, .. } => {
                let m = match brdf {
                    BrdfKind::Lambert => "LambertBrdf",
                    BrdfKind::ModifiedPhong => "ModifiedPhongBrdf",
                    BrdfKind::BlinnExact => "BlinnPhongBrdf exact",
                    BrdfKind::BlinnPopular => "BlinnPhongBrdf popular",
                };
                format!("{m} {}", if cosine { "×cos" } else { "" })
            }
        }
    }
}

/// Every configuration of the given model kinds (each layout and light
/// set), offsets chosen by `rng`.
fn configs(rng: &mut Rng, shade: &[Lobe], brdfs: &[BrdfKind]) -> Vec<Config> {
    let mut out = Vec::new();
    let mut off = || OFFSETS[rng.below(OFFSETS.len() as u64) as usize];
    for &normals in &LAYOUTS {
        for &view in &LAYOUTS {
            for &lobe in shade {
                for terms in [false, true] {
                    for &lights in &LIGHT_SETS {
                        out.push(Config {
                            kind: Kind::Shade {
                                lobe,
                                terms,
                                lights,
                            },
                            normals,
                            view,
                            in_off: off(),
                            out_off: off(),
                        });
                    }
                }
            }
            for &brdf in brdfs {
                for cosine in [false, true] {
                    for &lights in &LAYOUTS {
                        out.push(Config {
                            kind: Kind::Brdf {
                                brdf,
                                cosine,
                                lights,
                            },
                            normals,
                            view,
                            in_off: off(),
                            out_off: off(),
                        });
                    }
                }
            }
        }
    }
    out
}

/// The parameters and inputs of one batch.
struct Case {
    cfg: Config,
    len: usize,
    k_a: f32,
    ambient: f32,
    k_d: f32,
    k_s: f32,
    alpha: f32,
    /// The uniform lights (`Lights::One`: 1, `Several`: 3).
    lights: Vec<Light>,
    /// Powers of the per-sample light.
    light_powers: (f32, f32),
    /// Per sample `(N, L, V)` as the batch sees them (uniform ones repeated;
    /// `L` is the per-sample light or the first uniform light).
    samples: Vec<[[f32; 3]; 3]>,
}

fn pick<T: Copy>(rng: &mut Rng, xs: &[T]) -> T {
    xs[rng.below(xs.len() as u64) as usize]
}

fn coefficient(rng: &mut Rng) -> f32 {
    match rng.below(8) {
        0 => 0.0,
        1 => 1.0,
        _ => rng.range(0.0, 1.0) as f32,
    }
}

impl Case {
    fn new(rng: &mut Rng, cfg: Config, len: usize) -> Self {
        let (lobe_lights, brdf) = match cfg.kind {
            Kind::Shade { lights, .. } => (Some(lights), false),
            Kind::Brdf { .. } => (None, true),
        };
        let mut k_d = coefficient(rng);
        let mut k_s = coefficient(rng);
        if brdf && k_d + k_s > 1.0 {
            (k_d, k_s) = (k_d * 0.5, k_s * 0.5);
        }
        let alpha = pick(rng, &ALPHAS);
        let uniform_light_count = match lobe_lights {
            Some(Lights::One) => 1,
            Some(Lights::Several) => 3,
            _ => 0,
        };
        let edge_uniform = |rng: &mut Rng, unit: bool| {
            if rng.below(4) == 0 {
                if unit {
                    special_unit(rng)
                } else {
                    special_any(rng)
                }
            } else {
                random_unit(rng)
            }
        };
        let mut lights = Vec::new();
        for _ in 0..uniform_light_count {
            let dir = edge_uniform(rng, true);
            let (d, s) = if rng.below(3) == 0 {
                (1.0, 1.0)
            } else {
                (rng.range(0.0, 2.0) as f32, rng.range(0.0, 2.0) as f32)
            };
            lights.push(Light::with_powers(Vec3::from_array(dir), d, s).unwrap());
        }
        let light_powers = (rng.range(0.0, 2.0) as f32, rng.range(0.0, 2.0) as f32);
        let light_layout = match cfg.kind {
            Kind::Shade {
                lights: Lights::PerSample(l),
                ..
            } => Some(l),
            Kind::Shade { .. } => None,
            Kind::Brdf { lights, .. } => Some(lights),
        };
        let mut fixed = [None; 3];
        if cfg.normals == Layout::Uniform {
            fixed[N] = Some(edge_uniform(rng, false));
        }
        if cfg.view == Layout::Uniform {
            fixed[V] = Some(edge_uniform(rng, false));
        }
        match light_layout {
            Some(Layout::Uniform) => fixed[L] = Some(edge_uniform(rng, false)),
            Some(_) => {}
            None => fixed[L] = Some(lights[0].direction().to_array()),
        }
        let edge_share = rng.below(4);
        let samples = (0..len)
            .map(|_| {
                if rng.below(4) < edge_share {
                    edge_triple(rng, fixed, false, false)
                } else {
                    random_triple(rng, fixed)
                }
            })
            .collect();
        Self {
            cfg,
            len,
            k_a: [1.0, 0.0, 0.7, 1.25][rng.below(4) as usize],
            ambient: [0.0, 0.1, 0.35][rng.below(3) as usize],
            k_d,
            k_s,
            alpha,
            lights,
            light_powers,
            samples,
        }
    }

    fn role(&self, k: usize) -> Vec<[f32; 3]> {
        self.samples.iter().map(|s| s[k]).collect()
    }

    fn uniform(&self, k: usize) -> [f32; 3] {
        self.samples.first().map_or([0.0, 0.0, 1.0], |s| s[k])
    }

    fn material(&self, lobe: Lobe) -> Material {
        Material {
            lobe,
            k_a: f64::from(self.k_a),
            k_d: f64::from(self.k_d),
            k_s: f64::from(self.k_s),
            alpha: f64::from(self.alpha),
        }
    }

    fn brdf_params(&self, brdf: BrdfKind) -> BrdfParams {
        let (k_d, k_s, n) = (
            f64::from(self.k_d),
            f64::from(self.k_s),
            f64::from(self.alpha),
        );
        match brdf {
            BrdfKind::Lambert => BrdfParams::Lambert { k_d },
            BrdfKind::ModifiedPhong => BrdfParams::ModifiedPhong { k_d, k_s, n },
            BrdfKind::BlinnExact => BrdfParams::BlinnPhong {
                k_d,
                k_s,
                n,
                exact: true,
            },
            BrdfKind::BlinnPopular => BrdfParams::BlinnPhong {
                k_d,
                k_s,
                n,
                exact: false,
            },
        }
    }

    /// The reference outcomes of sample `i` for each output slice.
    fn reference(&self, fmt: &Fmt, pow: PowModel, i: usize) -> (Vec<Outcome>, Vec<Outcome>) {
        let [n, l, v] = self.samples[i].map(widen);
        match self.cfg.kind {
            Kind::Shade {
                lobe,
                terms,
                lights,
            } => {
                let m = self.material(lobe);
                let refs: Vec<RefLight> = match lights {
                    Lights::PerSample(_) => vec![RefLight {
                        dir: l,
                        diffuse: f64::from(self.light_powers.0),
                        specular: f64::from(self.light_powers.1),
                    }],
                    _ => self
                        .lights
                        .iter()
                        .map(|li| RefLight {
                            dir: widen(li.direction().to_array()),
                            diffuse: f64::from(li.diffuse()),
                            specular: f64::from(li.specular()),
                        })
                        .collect(),
                };
                let a = f64::from(self.ambient);
                if terms {
                    (
                        fmt.shade(pow, &m, a, n, v, &refs, Quantity::Diffuse),
                        fmt.shade(pow, &m, a, n, v, &refs, Quantity::Specular),
                    )
                } else {
                    (
                        fmt.shade(pow, &m, a, n, v, &refs, Quantity::Total),
                        Vec::new(),
                    )
                }
            }
            Kind::Brdf { brdf, cosine, .. } => (
                fmt.brdf(pow, &self.brdf_params(brdf), n, l, v, cosine),
                Vec::new(),
            ),
        }
    }

    fn has_second(&self) -> bool {
        matches!(self.cfg.kind, Kind::Shade { terms: true, .. })
    }

    fn describe(&self, i: usize) -> String {
        let s = &self.samples[i];
        let bits = |v: [f32; 3]| format!("{:?} ({:08x?})", v, v.map(f32::to_bits));
        format!(
            "{} (normals {:?}, view {:?}, offsets in {} out {}), len {}, sample {i}: \
             k_a {} I_a {} k_d {} k_s {} α {} lights {:?} per-sample powers {:?}; \
             N {} L {} V {}",
            self.cfg.model_name(),
            self.cfg.normals,
            self.cfg.view,
            self.cfg.in_off,
            self.cfg.out_off,
            self.len,
            self.k_a,
            self.ambient,
            self.k_d,
            self.k_s,
            self.alpha,
            self.lights,
            self.light_powers,
            bits(s[N]),
            bits(s[L]),
            bits(s[V]),
        )
    }
}

/// Output slices with sentinels around the written range.
struct OutBuf {
    first: Vec<f32>,
    second: Vec<f32>,
    off: usize,
    len: usize,
}

impl OutBuf {
    fn new(len: usize, off: usize) -> Self {
        let total = off + len + 9;
        Self {
            first: vec![f32::from_bits(SENTINEL); total],
            second: vec![f32::from_bits(SENTINEL); total],
            off,
            len,
        }
    }
    fn first(&self) -> &[f32] {
        &self.first[self.off..self.off + self.len]
    }
    fn second(&self) -> &[f32] {
        &self.second[self.off..self.off + self.len]
    }
    /// The indices outside the written range whose sentinel changed.
    fn sentinel_damage(&self, has_second: bool) -> Option<String> {
        let r = self.off..self.off + self.len;
        let bufs: &[(&str, &Vec<f32>)] = if has_second {
            &[("first", &self.first), ("second", &self.second)]
        } else {
            &[("first", &self.first), ("second (unused)", &self.second)]
        };
        for (name, buf) in bufs {
            for (i, x) in buf.iter().enumerate() {
                if (!r.contains(&i) || *name == "second (unused)") && x.to_bits() != SENTINEL {
                    return Some(format!(
                        "{name} output slot {i} (written range {r:?}) changed to {x:e}"
                    ));
                }
            }
        }
        None
    }
}

/// Runs the batch of `case` in `tier` on `backend`.
fn run_case(
    case: &Case,
    tier: PowTier,
    backend: Option<Backend>,
) -> Result<OutBuf, shading::Error> {
    let cfg = case.cfg;
    let off = cfg.in_off;
    let normals = DirBuf::new(cfg.normals, &case.role(N), case.uniform(N), off);
    let view = DirBuf::new(cfg.view, &case.role(V), case.uniform(V), off);
    let mut out = OutBuf::new(case.len, cfg.out_off);
    let options = BatchOptions { tier, backend };
    let r = out.off..out.off + out.len;
    match cfg.kind {
        Kind::Shade {
            lobe,
            terms,
            lights,
        } => {
            let per_sample;
            let batch_lights = match lights {
                Lights::PerSample(layout) => {
                    per_sample = DirBuf::new(layout, &case.role(L), case.uniform(L), off);
                    BatchLights::per_sample(
                        per_sample.dirs(),
                        case.light_powers.0,
                        case.light_powers.1,
                    )?
                }
                _ => BatchLights::uniform(&case.lights),
            };
            let (first, second) = (&mut out.first[r.clone()], &mut out.second[r]);
            macro_rules! go {
                ($m:expr) => {{
                    let m = $m;
                    if terms {
                        m.terms_batch(
                            &normals.dirs(),
                            &view.dirs(),
                            &batch_lights,
                            first,
                            second,
                            options,
                        )
                    } else {
                        m.intensity_batch(
                            case.ambient,
                            &normals.dirs(),
                            &view.dirs(),
                            &batch_lights,
                            first,
                            options,
                        )
                    }
                }};
            }
            match lobe {
                Lobe::None => go!(Lambert::new(case.k_d)?.with_ambient(case.k_a)?),
                Lobe::Phong => {
                    go!(Phong::new(case.k_d, case.k_s, case.alpha)?.with_ambient(case.k_a)?)
                }
                Lobe::Blinn => {
                    go!(BlinnPhong::new(case.k_d, case.k_s, case.alpha)?.with_ambient(case.k_a)?)
                }
            }?;
        }
        Kind::Brdf {
            brdf,
            cosine,
            lights,
        } => {
            let l = DirBuf::new(lights, &case.role(L), case.uniform(L), off);
            let cosine = if cosine {
                CosineFactor::Included
            } else {
                CosineFactor::Excluded
            };
            let first = &mut out.first[r];
            let (dn, dl, dv) = (normals.dirs(), l.dirs(), view.dirs());
            let allow = EnergyPolicy::Allow;
            let (k_d, k_s, n) = (case.k_d, case.k_s, case.alpha);
            match brdf {
                BrdfKind::Lambert => LambertBrdf::with_policy(k_d, allow)?
                    .eval_batch(&dn, &dl, &dv, cosine, first, options),
                BrdfKind::ModifiedPhong => ModifiedPhongBrdf::with_policy(k_d, k_s, n, allow)?
                    .eval_batch(&dn, &dl, &dv, cosine, first, options),
                BrdfKind::BlinnExact => {
                    BlinnPhongBrdf::with_policy(k_d, k_s, n, BlinnPhongNormalization::Exact, allow)?
                        .eval_batch(&dn, &dl, &dv, cosine, first, options)
                }
                BrdfKind::BlinnPopular => BlinnPhongBrdf::with_policy(
                    k_d,
                    k_s,
                    n,
                    BlinnPhongNormalization::Popular,
                    allow,
                )?
                .eval_batch(&dn, &dl, &dv, cosine, first, options),
            }?;
        }
    }
    Ok(out)
}

// ===========================================================================
// Statistics
// ===========================================================================

#[derive(Clone, Debug, Default)]
struct Stat {
    samples: u64,
    /// The largest error in ULPs among results in the normal range, and the
    /// bound in ULPs at that sample.
    max_ulp: f64,
    bound_ulp_at_max: f64,
    /// The largest error in ULPs among well-conditioned samples: normal
    /// range and a bound ≤ 16 ULP.
    max_ulp_conditioned: f64,
    /// The largest error/bound among results in the normal range, and overall.
    max_frac_normal: f64,
    max_frac: f64,
    worst: String,
    alternative: u64,
    special: u64,
    unknown: u64,
}

/// Keyed by (model, backend, tier).
type Table = BTreeMap<(String, String, &'static str), Stat>;

fn backend_label(b: Option<Backend>) -> String {
    match b {
        Some(b) => b.name().to_string(),
        None => format!("dispatch({})", dispatch_target().name()),
    }
}

/// What `backend: None` must run on while nothing is forced: the backend
/// `SHADING_BACKEND` names if it is available (CI runs the tests once per
/// backend that way), else [`Backend::best`].
fn dispatch_target() -> Backend {
    std::env::var("SHADING_BACKEND")
        .ok()
        .and_then(|name| Backend::from_name(name.trim()))
        .filter(|b| b.is_available())
        .unwrap_or_else(Backend::best)
}

fn print_table(title: &str, table: &Table) {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n{title}: error vs the f64 reference, per model × backend × tier"
    );
    let _ = writeln!(
        s,
        "columns: ULP(b≤16) = largest |error| in ULPs among normal-range results whose bound is \
         ≤ 16 ULP (well conditioned); max ULP = largest |error| in ULPs among all normal-range \
         results (bound ULP = the bound at that sample: large where the f32 cosines cancel); \
         err/bound over normal-range results and over all \
         (subnormal results included); alt = results on a branch the rounding may take (a gate \
         flipped within the bound); special = exact NaN/±inf matches; unk = unbounded samples"
    );
    let _ = writeln!(
        s,
        "{:<26} {:<17} {:<8} {:>8} {:>9} {:>10} {:>10} {:>9} {:>9} {:>6} {:>6} {:>3}",
        "model",
        "backend",
        "tier",
        "samples",
        "ULP(b≤16)",
        "max ULP",
        "bound ULP",
        "err/bnd",
        "(all)",
        "alt",
        "spec",
        "unk"
    );
    for ((model, backend, tier), st) in table {
        let _ = writeln!(
            s,
            "{:<26} {:<17} {:<8} {:>8} {:>9.2} {:>10.3e} {:>10.3e} {:>9.4} {:>9.4} {:>6} {:>6} {:>3}",
            model,
            backend,
            tier,
            st.samples,
            st.max_ulp_conditioned,
            st.max_ulp,
            st.bound_ulp_at_max,
            st.max_frac_normal,
            st.max_frac,
            st.alternative,
            st.special,
            st.unknown
        );
    }
    let _ = writeln!(s, "worst sample (largest error/bound) per model × tier:");
    let mut worst: BTreeMap<(&str, &str), (&str, &Stat)> = BTreeMap::new();
    for ((model, backend, tier), st) in table {
        let e = worst.entry((model, tier)).or_insert((backend, st));
        if st.max_frac > e.1.max_frac {
            *e = (backend, st);
        }
    }
    for ((model, tier), (backend, st)) in worst {
        if !st.worst.is_empty() {
            let _ = writeln!(s, "  {model} / {tier} ({backend}): {}", st.worst);
        }
    }
    println!("{s}");
}

/// Failures of a test, collected so that one run reports many.
#[derive(Default)]
struct Failures {
    count: usize,
    messages: Vec<String>,
}

impl Failures {
    fn add(&mut self, msg: String) {
        self.count += 1;
        if self.messages.len() < 25 {
            self.messages.push(msg);
        }
    }
    fn assert_none(&self, what: &str) {
        assert!(
            self.count == 0,
            "{what}: {} failures; the first ones:\n{}",
            self.count,
            self.messages.join("\n")
        );
    }
}

// ===========================================================================
// The differential run
// ===========================================================================

/// The backends to run: every available one directly, then dispatch.
fn backend_options() -> Vec<Option<Backend>> {
    let mut v: Vec<Option<Backend>> = available_backends("batch differential tests")
        .into_iter()
        .map(Some)
        .collect();
    v.push(None);
    v
}

/// Runs `case` on every backend in both tiers: reference checks, bitwise
/// groups, sentinels.
fn check_case(case: &Case, backends: &[Option<Backend>], table: &mut Table, fails: &mut Failures) {
    let fmt = Fmt::f32();
    let model = case.cfg.model_name();
    for tier in TIERS {
        let pow = PowModel::for_tier(tier, true);
        let refs: Vec<_> = (0..case.len)
            .map(|i| case.reference(&fmt, pow, i))
            .collect();
        let mut results: Vec<(Option<Backend>, OutBuf)> = Vec::new();
        for &b in backends {
            match run_case(case, tier, b) {
                Ok(out) => results.push((b, out)),
                Err(e) => {
                    fails.add(format!("{model} on {b:?}: unexpected error {e}"));
                    continue;
                }
            }
        }
        for (b, out) in &results {
            let label = backend_label(*b);
            if let Some(msg) = out.sentinel_damage(case.has_second()) {
                fails.add(format!("{label} {tier:?}: {msg}; {}", case.describe(0)));
            }
            let st = table
                .entry((model.clone(), label.clone(), tier_name(tier)))
                .or_default();
            let outputs: &[(&[f32], usize)] = if case.has_second() {
                &[(out.first(), 0), (out.second(), 1)]
            } else {
                &[(out.first(), 0)]
            };
            for &(slice, which) in outputs {
                for (i, &got) in slice.iter().enumerate() {
                    let outcomes = if which == 0 { &refs[i].0 } else { &refs[i].1 };
                    match judge(outcomes, f64::from(got)) {
                        Verdict::Primary { x, err, bound } => {
                            st.samples += 1;
                            let frac = if bound > 0.0 { err / bound } else { 0.0 };
                            if x.abs() >= MIN_NORMAL {
                                let ulp = ulp_f32(x);
                                if err / ulp > st.max_ulp {
                                    st.max_ulp = err / ulp;
                                    st.bound_ulp_at_max = bound / ulp;
                                }
                                if bound <= 16.0 * ulp {
                                    st.max_ulp_conditioned = st.max_ulp_conditioned.max(err / ulp);
                                }
                                st.max_frac_normal = st.max_frac_normal.max(frac);
                            }
                            if frac > st.max_frac {
                                st.max_frac = frac;
                                st.worst = format!(
                                    "got {got:e}, reference {x:e}, bound {bound:e}: {}",
                                    case.describe(i)
                                );
                            }
                        }
                        Verdict::Alternative => {
                            st.samples += 1;
                            st.alternative += 1;
                        }
                        Verdict::Special => {
                            st.samples += 1;
                            st.special += 1;
                        }
                        Verdict::Unknown => {
                            st.samples += 1;
                            st.unknown += 1;
                        }
                        Verdict::Fail(msg) => fails.add(format!(
                            "{label} {tier:?} output {which}: {msg}; {}",
                            case.describe(i)
                        )),
                    }
                }
            }
        }
        // Bitwise groups and dispatch.
        let find = |want: Option<Backend>| results.iter().find(|(b, _)| *b == want).map(|r| &r.1);
        let mut pairs = vec![(Some(Backend::Scalar), Some(Backend::Sse2))];
        // Fast Blinn-Phong's quotient on AVX-512 is a refined reciprocal
        // estimate (`Lane::div_fast`), AVX2's a division: they agree within
        // the bound above, not bit for bit.
        let blinn_fast = tier == PowTier::Fast
            && matches!(
                case.cfg.kind,
                Kind::Shade {
                    lobe: Lobe::Blinn,
                    ..
                }
            );
        if !blinn_fast {
            pairs.push((Some(Backend::Avx2Fma), Some(Backend::Avx512)));
        }
        pairs.push((None, Some(dispatch_target())));
        for (a, b) in pairs {
            let (Some(ra), Some(rb)) = (find(a), find(b)) else {
                continue;
            };
            let slices: &[(&[f32], &[f32])] = if case.has_second() {
                &[(ra.first(), rb.first()), (ra.second(), rb.second())]
            } else {
                &[(ra.first(), rb.first())]
            };
            for (sa, sb) in slices {
                if let Some(i) = (0..case.len).find(|&i| !same_bits_f32(sa[i], sb[i])) {
                    fails.add(format!(
                        "bitwise {} vs {} {tier:?}: {:e} ({:08x}) vs {:e} ({:08x}); {}",
                        backend_label(a),
                        backend_label(b),
                        sa[i],
                        sa[i].to_bits(),
                        sb[i],
                        sb[i].to_bits(),
                        case.describe(i)
                    ));
                }
            }
        }
    }
}

/// Lengths 0..=67 for every configuration of the given models, then every
/// prime up to 10⁴ (`prime_share`: the primes `p_k` with `k % 3` in it) with
/// one configuration each, in turn.
fn differential(title: &str, seed: u64, shade: &[Lobe], brdfs: &[BrdfKind], prime_share: usize) {
    let _guard = FORCE_LOCK.read().unwrap();
    let backends = backend_options();
    let mut rng = Rng::new(seed);
    let cfgs = configs(&mut rng, shade, brdfs);
    let mut table = Table::new();
    let mut fails = Failures::default();
    let start = std::time::Instant::now();
    for len in 0..=67 {
        for &cfg in &cfgs {
            let case = Case::new(&mut rng, cfg, len);
            check_case(&case, &backends, &mut table, &mut fails);
        }
    }
    let small = start.elapsed();
    let mut k = 0;
    for (idx, p) in primes_up_to(10_000).into_iter().enumerate() {
        if idx % 3 != prime_share {
            continue;
        }
        let cfg = cfgs[(k * 7 + idx) % cfgs.len()];
        k += 1;
        let case = Case::new(&mut rng, cfg, p);
        check_case(&case, &backends, &mut table, &mut fails);
    }
    println!(
        "{title}: lengths 0..=67 × {} configs in {:.1?}, primes in {:.1?}",
        cfgs.len(),
        small,
        start.elapsed() - small
    );
    print_table(title, &table);
    fails.assert_none(title);
}

#[test]
fn differential_lambert() {
    differential("Lambert", 1, &[Lobe::None], &[BrdfKind::Lambert], 0);
}

#[test]
fn differential_phong() {
    differential("Phong", 2, &[Lobe::Phong], &[BrdfKind::ModifiedPhong], 1);
}

#[test]
fn differential_blinn_phong() {
    differential(
        "Blinn-Phong",
        3,
        &[Lobe::Blinn],
        &[BrdfKind::BlinnExact, BrdfKind::BlinnPopular],
        2,
    );
}

// ===========================================================================
// The portable wide lanes
// ===========================================================================

/// `terms_wide` on the portable lanes (unfused, the same algorithm) must
/// equal the scalar backend's batch bit for bit.
fn check_wide<W: shading::Lane<Scalar = f32>, const LANES: usize>(
    rng: &mut Rng,
    make: impl Fn([Vec3; LANES]) -> shading::SoaVec3<W>,
    to_array: impl Fn(W) -> [f32; LANES],
    fails: &mut Failures,
) -> usize {
    let mut checked = 0;
    for round in 0..300 {
        let lobe = [Lobe::None, Lobe::Phong, Lobe::Blinn][round % 3];
        let cfg = Config {
            kind: Kind::Shade {
                lobe,
                terms: true,
                lights: Lights::One,
            },
            normals: Layout::Aos,
            view: Layout::Aos,
            in_off: 0,
            out_off: 0,
        };
        let case = Case::new(rng, cfg, LANES);
        let n = make(lanes(case.role(N)));
        let v = make(lanes(case.role(V)));
        let light = case.lights[0];
        for tier in TIERS {
            let batch = run_case(&case, tier, Some(Backend::Scalar)).unwrap();
            let terms = match lobe {
                Lobe::None => Lambert::new(case.k_d)
                    .unwrap()
                    .with_ambient(case.k_a)
                    .unwrap()
                    .terms_wide(case.ambient, n, v, &light, tier),
                Lobe::Phong => Phong::new(case.k_d, case.k_s, case.alpha)
                    .unwrap()
                    .with_ambient(case.k_a)
                    .unwrap()
                    .terms_wide(case.ambient, n, v, &light, tier),
                Lobe::Blinn => BlinnPhong::new(case.k_d, case.k_s, case.alpha)
                    .unwrap()
                    .with_ambient(case.k_a)
                    .unwrap()
                    .terms_wide(case.ambient, n, v, &light, tier),
            };
            let (d, sp, amb) = (
                to_array(terms.diffuse),
                to_array(terms.specular),
                to_array(terms.ambient),
            );
            for i in 0..LANES {
                checked += 1;
                let want_amb = case.k_a * case.ambient;
                for (what, got, want) in [
                    ("diffuse", d[i], batch.first()[i]),
                    ("specular", sp[i], batch.second()[i]),
                    ("ambient", amb[i], want_amb),
                ] {
                    if !same_bits_f32(got, want) {
                        fails.add(format!(
                            "terms_wide ×{LANES} {tier:?} {what}: {got:e} ({:08x}) vs scalar batch \
                             {want:e} ({:08x}); {}",
                            got.to_bits(),
                            want.to_bits(),
                            case.describe(i)
                        ));
                    }
                }
            }
        }
    }
    checked
}

fn lanes<const K: usize>(v: Vec<[f32; 3]>) -> [Vec3; K] {
    <[[f32; 3]; K]>::try_from(v).unwrap().map(Vec3::from_array)
}

#[test]
fn wide_lanes_equal_scalar_backend_bitwise() {
    use shading::wide::{Vec3x16, Vec3x4, Vec3x8};
    let mut rng = Rng::new(11);
    let mut fails = Failures::default();
    let mut n = 0;
    n += check_wide(&mut rng, Vec3x4::from_array, |w| w.to_array(), &mut fails);
    n += check_wide(&mut rng, Vec3x8::from_array, |w| w.to_array(), &mut fails);
    n += check_wide(&mut rng, Vec3x16::from_array, |w| w.to_array(), &mut fails);
    println!("terms_wide on Vec3x4/8/16 vs the scalar backend: {n} lanes × 3 terms compared");
    fails.assert_none("terms_wide vs the scalar backend");
}

// ===========================================================================
// Errors
// ===========================================================================

fn sentinel_vec(len: usize) -> Vec<f32> {
    vec![f32::from_bits(SENTINEL); len]
}

fn untouched(v: &[f32]) -> bool {
    v.iter().all(|x| x.to_bits() == SENTINEL)
}

fn mismatch(name: &'static str, len: usize, expected: usize) -> shading::Error {
    shading::Error::LengthMismatch {
        name,
        len,
        expected,
    }
}

#[test]
fn length_mismatches_name_the_argument_and_write_nothing() {
    let _guard = FORCE_LOCK.read().unwrap();
    let phong = Phong::new(0.5f32, 0.4, 16.0).unwrap();
    let blinn = BlinnPhong::new(0.5f32, 0.4, 16.0).unwrap();
    let lambert = Lambert::new(0.5f32).unwrap();
    let brdf = ModifiedPhongBrdf::new(0.5f32, 0.4, 16.0).unwrap();
    let light = [Light::new(Vec3::Z)];
    let len = 10;
    let mut checked = 0;
    for backend in backend_options() {
        for tier in TIERS {
            let options = BatchOptions { tier, backend };
            for wrong in [0, 1, 9, 11, 33] {
                let xs = vec![0.0f32; wrong];
                let zs = vec![1.0f32; wrong];
                let aos = vec![Vec3::Z; wrong];
                let aligned = vec![Vec3A::Z; wrong];
                let layouts = [
                    Directions::Soa(SoaSlices::new(&xs, &xs, &zs).unwrap()),
                    Directions::Aos(&aos),
                    Directions::AosAligned(&aligned),
                ];
                let good = Directions::Uniform(Vec3::Z);
                for bad in layouts {
                    let lights = BatchLights::uniform(&light);
                    let per_sample = BatchLights::per_sample(bad, 1.0, 1.0).unwrap();
                    // (argument, result) for every model and entry point.
                    let mut out = sentinel_vec(len);
                    let mut spec = sentinel_vec(len);
                    let cases: Vec<(&'static str, Result<(), shading::Error>, bool)> = vec![
                        (
                            "normals",
                            phong.intensity_batch(0.1, &bad, &good, &lights, &mut out, options),
                            untouched(&out),
                        ),
                        (
                            "view",
                            blinn.intensity_batch(0.1, &good, &bad, &lights, &mut out, options),
                            untouched(&out),
                        ),
                        (
                            "lights",
                            lambert.intensity_batch(
                                0.1,
                                &good,
                                &good,
                                &per_sample,
                                &mut out,
                                options,
                            ),
                            untouched(&out),
                        ),
                        (
                            "normals",
                            phong.terms_batch(&bad, &good, &lights, &mut out, &mut spec, options),
                            untouched(&out) && untouched(&spec),
                        ),
                        (
                            "view",
                            lambert.terms_batch(&good, &bad, &lights, &mut out, &mut spec, options),
                            untouched(&out) && untouched(&spec),
                        ),
                        (
                            "lights",
                            blinn.terms_batch(
                                &good,
                                &good,
                                &per_sample,
                                &mut out,
                                &mut spec,
                                options,
                            ),
                            untouched(&out) && untouched(&spec),
                        ),
                        (
                            "normals",
                            brdf.eval_batch(
                                &bad,
                                &good,
                                &good,
                                CosineFactor::Included,
                                &mut out,
                                options,
                            ),
                            untouched(&out),
                        ),
                        (
                            "lights",
                            brdf.eval_batch(
                                &good,
                                &bad,
                                &good,
                                CosineFactor::Excluded,
                                &mut out,
                                options,
                            ),
                            untouched(&out),
                        ),
                        (
                            "view",
                            brdf.eval_batch(
                                &good,
                                &good,
                                &bad,
                                CosineFactor::Included,
                                &mut out,
                                options,
                            ),
                            untouched(&out),
                        ),
                    ];
                    for (name, result, clean) in cases {
                        checked += 1;
                        assert_eq!(
                            result,
                            Err(mismatch(name, wrong, len)),
                            "{name} of length {wrong} for a batch of {len}, {backend:?} {tier:?}"
                        );
                        assert!(clean, "output written on a {name} mismatch ({backend:?})");
                    }
                }
                // The specular slice of terms_batch.
                let mut diffuse = sentinel_vec(len);
                let mut spec = sentinel_vec(wrong);
                let good = Directions::Uniform(Vec3::Z);
                let r = phong.terms_batch(
                    &good,
                    &good,
                    &BatchLights::uniform(&light),
                    &mut diffuse,
                    &mut spec,
                    options,
                );
                assert_eq!(r, Err(mismatch("specular", wrong, len)));
                assert!(untouched(&diffuse) && untouched(&spec));
                checked += 1;
            }
        }
    }
    // SoaSlices::new names y or z, against x's length.
    let (a, b) = (vec![0.0f32; 4], vec![0.0f32; 5]);
    assert_eq!(SoaSlices::new(&a, &b, &a).unwrap_err(), mismatch("y", 5, 4));
    assert_eq!(SoaSlices::new(&a, &a, &b).unwrap_err(), mismatch("z", 5, 4));
    assert_eq!(SoaSlices::new(&b, &a, &a).unwrap_err(), mismatch("y", 4, 5));
    assert_eq!(SoaSlices::new(&b, &b, &a).unwrap_err(), mismatch("z", 4, 5));
    // f64 batches check the same way.
    let phong64 = Phong::new(0.5f64, 0.4, 16.0).unwrap();
    let light64 = [Light::new(shading::DVec3::Z)];
    let aos = vec![shading::DVec3::Z; 3];
    let mut out = vec![f64::from_bits(0x7ff8_dead_beef_0000); 4];
    let r = phong64.intensity_batch(
        0.0,
        &Directions::Aos(&aos),
        &Directions::Uniform(shading::DVec3::Z),
        &BatchLights::uniform(&light64),
        &mut out,
        BatchOptions::default(),
    );
    assert_eq!(r, Err(mismatch("normals", 3, 4)));
    assert!(out.iter().all(|x| x.to_bits() == 0x7ff8_dead_beef_0000));
    println!("length mismatches: {} cases checked", checked + 5);
}

#[test]
fn unavailable_backends_are_rejected() {
    let _guard = FORCE_LOCK.write().unwrap();
    let missing: Vec<Backend> = Backend::ALL
        .into_iter()
        .filter(|b| !b.is_available())
        .collect();
    if missing.is_empty() {
        println!(
            "every backend is available on this CPU: the BackendUnavailable path cannot be \
             reached here: skipped"
        );
    }
    let phong = Phong::new(0.5f32, 0.4, 16.0).unwrap();
    let light = [Light::new(Vec3::Z)];
    for b in missing {
        println!(
            "backend {} not available on this CPU: checking that it is rejected",
            b.name()
        );
        let want = shading::Error::BackendUnavailable { backend: b.name() };
        let mut out = sentinel_vec(7);
        let r = phong.intensity_batch(
            0.1,
            &Directions::Uniform(Vec3::Z),
            &Directions::Uniform(Vec3::Z),
            &BatchLights::uniform(&light),
            &mut out,
            BatchOptions {
                tier: PowTier::Accurate,
                backend: Some(b),
            },
        );
        assert_eq!(r, Err(want));
        assert!(untouched(&out));
        let before = Backend::active();
        assert_eq!(shading::simd::force(Some(b)), Err(want));
        assert_eq!(
            Backend::active(),
            before,
            "a failed force changed the setting"
        );
        assert_eq!(b.check(), Err(want));
    }
    assert!(Backend::best().is_available());
    assert!(Backend::Scalar.is_available());
}

#[test]
fn forcing_a_backend_pins_dispatch() {
    let _guard = FORCE_LOCK.write().unwrap();
    let before = Backend::active();
    let mut rng = Rng::new(21);
    let cfgs = configs(
        &mut rng,
        &[Lobe::Phong, Lobe::Blinn],
        &[BrdfKind::BlinnExact],
    );
    for b in available_backends("forcing") {
        shading::simd::force(Some(b)).unwrap();
        assert_eq!(Backend::active(), b);
        for k in 0..40 {
            let case = Case::new(&mut rng, cfgs[(k * 13) % cfgs.len()], 37 + k);
            for tier in TIERS {
                let forced = run_case(&case, tier, None).unwrap();
                let direct = run_case(&case, tier, Some(b)).unwrap();
                for (x, y) in forced.first.iter().zip(&direct.first) {
                    assert!(same_bits_f32(*x, *y), "forced {b} differs from direct");
                }
                for (x, y) in forced.second.iter().zip(&direct.second) {
                    assert!(same_bits_f32(*x, *y), "forced {b} differs from direct");
                }
            }
        }
    }
    shading::simd::force(None).unwrap();
    assert_eq!(Backend::active(), Backend::best());
    // Leave dispatch as it was (SHADING_BACKEND may have pinned it).
    if before != Backend::best() {
        shading::simd::force(Some(before)).unwrap();
    }
    assert_eq!(Backend::active(), before);
}

/// Dispatch runs on `Backend::best()`, or on the backend `SHADING_BACKEND`
/// names (if available); and `best()` is the fastest available one.
#[test]
fn dispatch_runs_on_best_or_environment_backend() {
    let _guard = FORCE_LOCK.read().unwrap();
    assert_eq!(Backend::active(), dispatch_target());
    let best = Backend::best();
    assert!(best.is_available());
    for b in Backend::ALL {
        if b > best {
            assert!(!b.is_available(), "{b} is available but best() is {best}");
        }
    }
    println!(
        "best backend: {best}; dispatch runs on {} (SHADING_BACKEND = {:?})",
        Backend::active(),
        std::env::var("SHADING_BACKEND").ok()
    );
}

/// `SHADING_REQUIRE_BACKEND=sse2,avx2-fma` makes a missing backend fail
/// (CI sets it); without it a missing backend is only reported.
#[test]
fn required_backends_are_present() {
    let Ok(list) = std::env::var("SHADING_REQUIRE_BACKEND") else {
        for b in Backend::ALL {
            if !b.is_available() {
                println!("backend {} not available on this CPU: skipped", b.name());
            }
        }
        return;
    };
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let b = Backend::from_name(name).unwrap_or_else(|| {
            panic!(
                "SHADING_REQUIRE_BACKEND names `{name}`, which is no backend (known: {:?})",
                Backend::ALL.map(Backend::name)
            )
        });
        assert!(
            b.is_available(),
            "SHADING_REQUIRE_BACKEND requires backend {name}, which this CPU lacks"
        );
        println!("required backend {name}: available");
    }
}

// ===========================================================================
// f64 batches against the scalar f64 API
// ===========================================================================

use shading::DVec3;

fn dvec(v: [f64; 3]) -> DVec3 {
    DVec3::from_array(v)
}

/// An f64 sample `(N, L, V)`: random (often near the mirror direction),
/// grazing at f64 scale, or an f32 edge case (unit or NaN) widened. No ±∞
/// or non-unit vectors: the scalar API asserts unit vectors in debug builds.
fn triple64(rng: &mut Rng, fixed: [Option<[f64; 3]>; 3]) -> [[f64; 3]; 3] {
    match rng.below(6) {
        0 => {
            let t = edge_triple(rng, fixed.map(|o| o.map(to_f32)), true, true).map(widen);
            [0, 1, 2].map(|k| fixed[k].unwrap_or(t[k]))
        }
        1 => {
            let mut t = [0, 1, 2].map(|k| fixed[k].unwrap_or_else(|| rng.unit()));
            let (p, q) = [(N, L), (L, N), (N, V), (V, N)][rng.below(4) as usize];
            if fixed[q].is_none() {
                let delta = [1e-9, -1e-9, 1e-13, -1e-13, 1e-16, 0.0][rng.below(6) as usize];
                t[q] = perturb(rng, t[p], core::f64::consts::FRAC_PI_2 - delta);
            }
            t
        }
        _ => {
            let n = fixed[N].unwrap_or_else(|| rng.unit());
            let l = fixed[L].unwrap_or_else(|| {
                let l = rng.unit();
                if dot3(l, n) < 0.0 {
                    scale3(l, -1.0)
                } else {
                    l
                }
            });
            let v = fixed[V].unwrap_or_else(|| {
                let r = reflect3(l, n);
                if rng.below(2) == 0 && dot3(r, r) > 0.5 {
                    let theta = rng.f64().powi(3) * 0.5;
                    perturb(rng, normalize3(r), theta)
                } else {
                    rng.unit()
                }
            });
            [n, l, v]
        }
    }
}

/// Backing storage of an f64 `Directions`.
struct DirBuf64 {
    layout: Layout,
    uniform: [f64; 3],
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    aos: Vec<DVec3>,
}

impl DirBuf64 {
    fn new(layout: Layout, v: &[[f64; 3]], uniform: [f64; 3]) -> Self {
        Self {
            layout,
            uniform,
            x: v.iter().map(|a| a[0]).collect(),
            y: v.iter().map(|a| a[1]).collect(),
            z: v.iter().map(|a| a[2]).collect(),
            aos: v.iter().map(|a| dvec(*a)).collect(),
        }
    }
    fn dirs(&self) -> Directions<'_, f64> {
        match self.layout {
            Layout::Uniform => Directions::Uniform(dvec(self.uniform)),
            Layout::Soa => Directions::Soa(SoaSlices::new(&self.x, &self.y, &self.z).unwrap()),
            Layout::Aos => Directions::Aos(&self.aos),
            Layout::AosAligned => Directions::AosAligned(&self.aos),
        }
    }
}

fn ulp64(x: f64) -> f64 {
    let a = x.abs();
    if a < f64::MIN_POSITIVE {
        f64::from_bits(1)
    } else {
        f64::from_bits(a.to_bits() + 1) - a
    }
}

#[derive(Default)]
struct Stat64 {
    samples: u64,
    bitwise: u64,
    conditioned: u64,
    max_ulp_diff: f64,
    max_rel_diff: f64,
    max_frac: f64,
}

/// One output slice of an f64 run: batch values, scalar-API values, and
/// each one's reference outcomes (batch with the tier, scalar with libm).
type Output64 = (Vec<f64>, Vec<f64>, Vec<Vec<Outcome>>, Vec<Vec<Outcome>>);

/// One f64 batch run and the scalar API's values for the same samples.
struct Run64 {
    name: String,
    /// Per output slice: batch values, scalar-API values, and each one's
    /// reference outcomes (scalar API with libm `pow`, batch with the tier).
    outputs: Vec<Output64>,
    ks_is: f64,
}

#[allow(clippy::too_many_lines)]
fn run64(rng: &mut Rng, kind: Kind, len: usize, tier: PowTier, backend: Option<Backend>) -> Run64 {
    let fmt = Fmt::f64();
    let (pow_batch, pow_scalar) = (PowModel::for_tier(tier, false), PowModel::Libm64);
    let normals_layout = pick(rng, &LAYOUTS);
    let view_layout = pick(rng, &LAYOUTS);
    let alpha = f64::from(pick(rng, &ALPHAS));
    let (mut k_d, mut k_s) = (f64::from(coefficient(rng)), f64::from(coefficient(rng)));
    if k_d + k_s > 1.0 {
        (k_d, k_s) = (k_d * 0.5, k_s * 0.5);
    }
    let (k_a, ambient) = (1.25, 0.1);
    let mut fixed = [None; 3];
    if normals_layout == Layout::Uniform {
        fixed[N] = Some(rng.unit());
    }
    if view_layout == Layout::Uniform {
        fixed[V] = Some(rng.unit());
    }
    let (light_layout, light_count) = match kind {
        Kind::Shade {
            lights: Lights::PerSample(l),
            ..
        } => (Some(l), 1),
        Kind::Shade {
            lights: Lights::One,
            ..
        } => (None, 1),
        Kind::Shade { .. } => (None, 3),
        Kind::Brdf { lights, .. } => (Some(lights), 1),
    };
    let uniform_lights: Vec<Light<f64>> = (0..light_count)
        .map(|_| {
            Light::with_powers(dvec(rng.unit()), rng.range(0.0, 2.0), rng.range(0.0, 2.0)).unwrap()
        })
        .collect();
    match light_layout {
        None => fixed[L] = Some(uniform_lights[0].direction().to_array()),
        Some(Layout::Uniform) => fixed[L] = Some(rng.unit()),
        Some(_) => {}
    }
    let samples: Vec<[[f64; 3]; 3]> = (0..len).map(|_| triple64(rng, fixed)).collect();
    let role = |k: usize| samples.iter().map(|s| s[k]).collect::<Vec<_>>();
    let uniform = |k: usize| samples.first().map_or([0.0, 0.0, 1.0], |s| s[k]);
    let nb = DirBuf64::new(normals_layout, &role(N), uniform(N));
    let vb = DirBuf64::new(view_layout, &role(V), uniform(V));
    let lb = DirBuf64::new(light_layout.unwrap_or(Layout::Soa), &role(L), uniform(L));
    let options = BatchOptions { tier, backend };
    let (pd, ps) = (1.3, 0.7);
    let mut outputs = Vec::new();
    let name;
    let mut ks_is = k_s
        * uniform_lights
            .iter()
            .map(Light::specular)
            .fold(0.0, f64::max);
    match kind {
        Kind::Shade {
            lobe,
            terms,
            lights,
        } => {
            name = format!(
                "{} {}",
                match lobe {
                    Lobe::None => "Lambert",
                    Lobe::Phong => "Phong",
                    Lobe::Blinn => "BlinnPhong",
                },
                if terms { "terms" } else { "intensity" }
            );
            let m = Material {
                lobe,
                k_a,
                k_d,
                k_s,
                alpha,
            };
            let per_sample = matches!(lights, Lights::PerSample(_));
            if per_sample {
                ks_is = k_s * ps;
            }
            let batch_lights = if per_sample {
                BatchLights::per_sample(lb.dirs(), pd, ps).unwrap()
            } else {
                BatchLights::uniform(&uniform_lights)
            };
            let mut first = vec![0.0; len];
            let mut second = vec![0.0; len];
            // The scalar API, sample by sample.
            let mut s_first = vec![0.0; len];
            let mut s_second = vec![0.0; len];
            macro_rules! go {
                ($m:expr) => {{
                    let model = $m;
                    if terms {
                        model
                            .terms_batch(
                                &nb.dirs(),
                                &vb.dirs(),
                                &batch_lights,
                                &mut first,
                                &mut second,
                                options,
                            )
                            .unwrap();
                    } else {
                        model
                            .intensity_batch(
                                ambient,
                                &nb.dirs(),
                                &vb.dirs(),
                                &batch_lights,
                                &mut first,
                                options,
                            )
                            .unwrap();
                    }
                    for (i, smp) in samples.iter().enumerate() {
                        let (n, v) = (dvec(smp[N]), dvec(smp[V]));
                        let t = if per_sample {
                            let light = Light::with_powers(dvec(smp[L]), pd, ps).unwrap();
                            if terms {
                                model.terms(ambient, n, v, &light)
                            } else {
                                shading::Terms {
                                    ambient: 0.0,
                                    diffuse: model.intensity(ambient, n, v, &light),
                                    specular: 0.0,
                                }
                            }
                        } else if terms {
                            model.terms_lights(ambient, n, v, &uniform_lights)
                        } else {
                            shading::Terms {
                                ambient: 0.0,
                                diffuse: model.intensity_lights(ambient, n, v, &uniform_lights),
                                specular: 0.0,
                            }
                        };
                        s_first[i] = t.diffuse;
                        s_second[i] = t.specular;
                    }
                }};
            }
            match lobe {
                Lobe::None => go!(Lambert::new(k_d).unwrap().with_ambient(k_a).unwrap()),
                Lobe::Phong => go!(Phong::new(k_d, k_s, alpha)
                    .unwrap()
                    .with_ambient(k_a)
                    .unwrap()),
                Lobe::Blinn => go!(BlinnPhong::new(k_d, k_s, alpha)
                    .unwrap()
                    .with_ambient(k_a)
                    .unwrap()),
            }
            let refs_for = |pow: PowModel, q: Quantity| -> Vec<Vec<Outcome>> {
                samples
                    .iter()
                    .map(|smp| {
                        let ls: Vec<RefLight> = if per_sample {
                            vec![RefLight {
                                dir: smp[L],
                                diffuse: pd,
                                specular: ps,
                            }]
                        } else {
                            uniform_lights
                                .iter()
                                .map(|l| RefLight {
                                    dir: l.direction().to_array(),
                                    diffuse: l.diffuse(),
                                    specular: l.specular(),
                                })
                                .collect()
                        };
                        fmt.shade(pow, &m, ambient, smp[N], smp[V], &ls, q)
                    })
                    .collect()
            };
            if terms {
                outputs.push((
                    first,
                    s_first,
                    refs_for(pow_batch, Quantity::Diffuse),
                    refs_for(pow_scalar, Quantity::Diffuse),
                ));
                outputs.push((
                    second,
                    s_second,
                    refs_for(pow_batch, Quantity::Specular),
                    refs_for(pow_scalar, Quantity::Specular),
                ));
            } else {
                outputs.push((
                    first,
                    s_first,
                    refs_for(pow_batch, Quantity::Total),
                    refs_for(pow_scalar, Quantity::Total),
                ));
            }
        }
        Kind::Brdf { brdf, cosine, .. } => {
            let cf = if cosine {
                CosineFactor::Included
            } else {
                CosineFactor::Excluded
            };
            let allow = EnergyPolicy::Allow;
            let params = match brdf {
                BrdfKind::Lambert => BrdfParams::Lambert { k_d },
                BrdfKind::ModifiedPhong => BrdfParams::ModifiedPhong { k_d, k_s, n: alpha },
                BrdfKind::BlinnExact | BrdfKind::BlinnPopular => BrdfParams::BlinnPhong {
                    k_d,
                    k_s,
                    n: alpha,
                    exact: brdf == BrdfKind::BlinnExact,
                },
            };
            ks_is = k_s * params.norm();
            name = format!("{brdf:?}Brdf{}", if cosine { " ×cos" } else { "" });
            let mut out = vec![0.0; len];
            let mut scalar = vec![0.0; len];
            macro_rules! go {
                ($b:expr) => {{
                    let b = $b;
                    b.eval_batch(&nb.dirs(), &lb.dirs(), &vb.dirs(), cf, &mut out, options)
                        .unwrap();
                    for (i, smp) in samples.iter().enumerate() {
                        let (n, l, v) = (dvec(smp[N]), dvec(smp[L]), dvec(smp[V]));
                        scalar[i] = if cosine {
                            b.eval_times_cos(n, l, v)
                        } else {
                            b.eval(n, l, v)
                        };
                    }
                }};
            }
            match brdf {
                BrdfKind::Lambert => go!(LambertBrdf::with_policy(k_d, allow).unwrap()),
                BrdfKind::ModifiedPhong => {
                    go!(ModifiedPhongBrdf::with_policy(k_d, k_s, alpha, allow).unwrap())
                }
                BrdfKind::BlinnExact => go!(BlinnPhongBrdf::with_policy(
                    k_d,
                    k_s,
                    alpha,
                    BlinnPhongNormalization::Exact,
                    allow
                )
                .unwrap()),
                BrdfKind::BlinnPopular => go!(BlinnPhongBrdf::with_policy(
                    k_d,
                    k_s,
                    alpha,
                    BlinnPhongNormalization::Popular,
                    allow
                )
                .unwrap()),
            }
            let refs_for = |pow: PowModel| -> Vec<Vec<Outcome>> {
                samples
                    .iter()
                    .map(|smp| fmt.brdf(pow, &params, smp[N], smp[L], smp[V], cosine))
                    .collect()
            };
            outputs.push((out, scalar, refs_for(pow_batch), refs_for(pow_scalar)));
        }
    }
    Run64 {
        name,
        outputs,
        ks_is,
    }
}

/// f64 batches on every backend against the scalar f64 API: in the
/// accurate tier on the backends without FMA the same algorithm runs
/// (`powf` per lane), so the results must be equal bit for bit (except
/// that the batch flushes `x^α < 2^-1022` to 0, an absolute difference ≤
/// `k_s·i_s·2^-1022`); on every backend and tier, the batch must lie in the
/// f64 error bound around the reference (the fast tier's `pow` relative
/// `2e-8`, documented) and so must the scalar API (libm `pow`, 1 ULP).
#[test]
fn f64_batches_match_the_scalar_api() {
    let _guard = FORCE_LOCK.read().unwrap();
    let backends = backend_options();
    let mut rng = Rng::new(64);
    let mut kinds = Vec::new();
    for lobe in [Lobe::None, Lobe::Phong, Lobe::Blinn] {
        for terms in [false, true] {
            for lights in LIGHT_SETS {
                kinds.push(Kind::Shade {
                    lobe,
                    terms,
                    lights,
                });
            }
        }
    }
    for brdf in [
        BrdfKind::Lambert,
        BrdfKind::ModifiedPhong,
        BrdfKind::BlinnExact,
        BrdfKind::BlinnPopular,
    ] {
        for cosine in [false, true] {
            for lights in LAYOUTS {
                kinds.push(Kind::Brdf {
                    brdf,
                    cosine,
                    lights,
                });
            }
        }
    }
    let mut table: BTreeMap<(String, String, &str), Stat64> = BTreeMap::new();
    let mut fails = Failures::default();
    let lengths = [
        0, 1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 33, 63, 67, 256, 257, 1000,
    ];
    for &len in &lengths {
        for &kind in &kinds {
            for tier in TIERS {
                for &backend in &backends {
                    let seed = rng.next_u64();
                    let run = run64(&mut Rng::new(seed), kind, len, tier, backend);
                    let label = backend_label(backend);
                    let unfused = !backend.unwrap_or_else(dispatch_target).fuses_mul_add();
                    let st = table
                        .entry((run.name.clone(), label.clone(), tier_name(tier)))
                        .or_default();
                    for (which, (batch, scalar, ref_batch, ref_scalar)) in
                        run.outputs.iter().enumerate()
                    {
                        for i in 0..len {
                            let (b, sc) = (batch[i], scalar[i]);
                            st.samples += 1;
                            let ctx = || {
                                format!(
                                    "{} output {which} {label} {tier:?} len {len} seed {seed:#x} sample {i}",
                                    run.name
                                )
                            };
                            if same_bits_f64(b, sc) {
                                st.bitwise += 1;
                            } else if tier == PowTier::Accurate
                                && unfused
                                && (b - sc).abs() > run.ks_is * f64::MIN_POSITIVE * 3.0
                            {
                                fails.add(format!(
                                    "{}: batch {b:e} ({:016x}) != scalar API {sc:e} ({:016x}) \
                                     (same algorithm, no FMA)",
                                    ctx(),
                                    b.to_bits(),
                                    sc.to_bits()
                                ));
                            }
                            // Well conditioned: a single outcome whose bound is
                            // within 4e-8 relative (the cosines do not cancel).
                            let conditioned = ref_batch[i].len() == 1
                                && !ref_batch[i][0].val.unknown
                                && ref_batch[i][0].val.x.is_finite()
                                && ref_batch[i][0].val.x.abs() >= f64::MIN_POSITIVE
                                && ref_batch[i][0].val.bound()
                                    <= 4e-8 * ref_batch[i][0].val.x.abs();
                            if conditioned && b.is_finite() && sc.is_finite() && sc != 0.0 {
                                st.conditioned += 1;
                                st.max_ulp_diff = st.max_ulp_diff.max((b - sc).abs() / ulp64(sc));
                                st.max_rel_diff = st.max_rel_diff.max((b - sc).abs() / sc.abs());
                            }
                            match judge(&ref_batch[i], b) {
                                Verdict::Fail(msg) => fails.add(format!("{}: batch {msg}", ctx())),
                                Verdict::Primary { err, bound, .. } if bound > 0.0 => {
                                    st.max_frac = st.max_frac.max(err / bound);
                                }
                                _ => {}
                            }
                            if let Verdict::Fail(msg) = judge(&ref_scalar[i], sc) {
                                fails.add(format!("{}: scalar API {msg}", ctx()));
                            }
                        }
                    }
                }
            }
        }
    }
    let mut s = String::from(
        "\nf64 batches vs the scalar f64 API: bitwise = equal bit for bit; max ULP/rel = \
         |batch − scalar| in f64 ULPs / relative over the `cond` well-conditioned samples \
         (reference bound ≤ 4e-8 relative); err/bnd = batch error / derived f64 bound (all)\n",
    );
    let _ = writeln!(
        s,
        "{:<26} {:<17} {:<8} {:>8} {:>8} {:>8} {:>10} {:>10} {:>8}",
        "model", "backend", "tier", "samples", "bitwise", "cond", "max ULP", "max rel", "err/bnd"
    );
    for ((model, backend, tier), st) in &table {
        let _ = writeln!(
            s,
            "{:<26} {:<17} {:<8} {:>8} {:>8} {:>8} {:>10.3e} {:>10.3e} {:>8.4}",
            model,
            backend,
            tier,
            st.samples,
            st.bitwise,
            st.conditioned,
            st.max_ulp_diff,
            st.max_rel_diff,
            st.max_frac
        );
    }
    println!("{s}");
    fails.assert_none("f64 batches vs the scalar API");
}

// ===========================================================================
// The reference itself
// ===========================================================================

/// The reference's `R·V` (the linear identity) and `N·H` (from the sum
/// `L + V`) against REFERENCE.md's vectors, `R = 2(N·L)N − L` and
/// `H = normalize(L + V)`, built explicitly in f64; and every interval holds
/// its own reference value.
#[test]
fn reference_formulas_match_the_vector_definitions() {
    let fmt = Fmt::f32();
    let mut rng = Rng::new(5);
    for _ in 0..20_000 {
        let [n, l, v] = random_triple(&mut rng, [None; 3]).map(widen);
        let (a, b, c) = (fmt.dot(n, l), fmt.dot(n, v), fmt.dot(l, v));
        let rv = fmt.r_dot_v(a, b, c);
        let explicit_rv = dot3(reflect3(l, n), v);
        assert!(
            (rv.x - explicit_rv).abs() <= 1e-12,
            "{rv:?} vs {explicit_rv}"
        );
        let sum = add3(l, v);
        if dot3(sum, sum) > 1e-6 {
            let nh = explore(|ch| fmt.n_dot_h(ch, n, l, v));
            let explicit_nh = dot3(n, normalize3(sum));
            assert!(
                (nh[0].val.x - explicit_nh).abs() <= 1e-12,
                "{nh:?} vs {explicit_nh}"
            );
            assert!(nh[0].val.lo <= nh[0].val.x && nh[0].val.x <= nh[0].val.hi);
        }
        for val in [a, b, c, rv] {
            assert!(val.lo <= val.x && val.x <= val.hi, "{val:?}");
        }
    }
    // The BRDF normalizations of REFERENCE.md's table at n = 0 and n = 2.
    let norm = |p: BrdfParams| p.norm();
    let pi = core::f64::consts::PI;
    let phong = |n| BrdfParams::ModifiedPhong {
        k_d: 0.0,
        k_s: 1.0,
        n,
    };
    let blinn = |n, exact| BrdfParams::BlinnPhong {
        k_d: 0.0,
        k_s: 1.0,
        n,
        exact,
    };
    assert!((norm(phong(0.0)) - 1.0 / pi).abs() < 1e-15);
    assert!((norm(blinn(0.0, true)) - 1.0 / pi).abs() < 1e-15);
    assert!((norm(blinn(2.0, true)) - 24.0 / (8.0 * pi * 2.5)).abs() < 1e-15);
    assert!((norm(blinn(8.0, false)) - 2.0 / pi).abs() < 1e-15);
}

/// The components of `d` as three arrays (structure of arrays).
fn soa3(d: &[Vec3]) -> [Vec<f32>; 3] {
    [
        d.iter().map(|d| d.x).collect(),
        d.iter().map(|d| d.y).collect(),
        d.iter().map(|d| d.z).collect(),
    ]
}

/// Powers whose products with the coefficients overflow (`k_s·i_s =
/// 1.2e39`) saturate at `f32::MAX` in the scalar API and in every batch:
/// the glossy batch kernel multiplies `k_s·i_s` by its gated-off lobe, so an
/// infinite product would turn every unlit sample into NaN. Unlit samples
/// give the ambient term exactly, in the batches and the scalar API; no
/// sample gives NaN in either; lit ones are at least `f32::MAX·1e-3`.
#[test]
fn overflowing_scaled_powers_saturate_in_every_batch() {
    let huge = 3.0e38f32;
    let light = Light::with_powers(Vec3::new(0.3, 0.2, 0.9).normalize(), 4.0, 4.0).unwrap();
    let lights = [light];
    let batch_lights = BatchLights::uniform(&lights);
    // Normals over the whole sphere (half of them unlit), views above.
    let count = 200;
    let (mut n, mut v) = (Vec::new(), Vec::new());
    for i in 0..count {
        let t = i as f32 * 0.618_034 + 0.1;
        let z = 2.0 * t.fract() - 1.0;
        let phi = (t * 7.0).fract() * core::f32::consts::TAU;
        let r = (1.0 - z * z).max(0.0).sqrt();
        n.push(Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize());
        v.push(Vec3::new(0.2 * phi.sin(), 0.1, 1.0).normalize());
    }
    let ([nx, ny, nz], [vx, vy, vz]) = (soa3(&n), soa3(&v));
    let normals = Directions::Soa(SoaSlices::new(&nx, &ny, &nz).unwrap());
    let views = Directions::Soa(SoaSlices::new(&vx, &vy, &vz).unwrap());
    let phong = Phong::new(huge, huge, 37.5).unwrap();
    let phong32 = Phong::new(huge, huge, 32.0).unwrap();
    let blinn = BlinnPhong::new(huge, huge, 37.5).unwrap();
    let ambient = 0.1f32;
    let unlit = n
        .iter()
        .filter(|n| n.dot(light.direction()) < -1e-3)
        .count();
    let lit = n.iter().filter(|n| n.dot(light.direction()) > 1e-3).count();
    assert!(unlit >= 50 && lit >= 50, "{unlit} unlit, {lit} lit samples");
    let mut tested = 0;
    for backend in Backend::ALL {
        if !backend.is_available() {
            println!("backend {backend}: not supported by this CPU: skipped");
            continue;
        }
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let options = BatchOptions {
                tier,
                backend: Some(backend),
            };
            let mut out = vec![0.0f32; count];
            let check = |name: &str, scalar: &dyn Fn(Vec3, Vec3) -> f32, out: &[f32]| {
                for i in 0..count {
                    let n_dot_l = f64::from(n[i].dot(light.direction()));
                    let case = format!("{name} {backend} {tier:?} sample {i} (N·L = {n_dot_l})");
                    assert!(!out[i].is_nan(), "{case}: NaN");
                    let expected = scalar(n[i], v[i]);
                    assert!(!expected.is_nan(), "{case}: scalar NaN");
                    if n_dot_l < -1e-3 {
                        assert_eq!(out[i], ambient, "{case}: unlit");
                        assert_eq!(expected, ambient, "{case}: scalar unlit");
                    } else if n_dot_l > 1e-3 {
                        assert!(out[i] > 1e35, "{case}: lit {}", out[i]);
                    }
                }
            };
            phong
                .intensity_batch(ambient, &normals, &views, &batch_lights, &mut out, options)
                .unwrap();
            check(
                "Phong",
                &|n, v| phong.intensity(ambient, n, v, &light),
                &out,
            );
            phong32
                .intensity_batch(ambient, &normals, &views, &batch_lights, &mut out, options)
                .unwrap();
            check(
                "Phong α = 32",
                &|n, v| phong32.intensity(ambient, n, v, &light),
                &out,
            );
            blinn
                .intensity_batch(ambient, &normals, &views, &batch_lights, &mut out, options)
                .unwrap();
            check(
                "Blinn-Phong",
                &|n, v| blinn.intensity(ambient, n, v, &light),
                &out,
            );
            tested += 1;
        }
    }
    assert!(tested >= 2, "the scalar backend is always available");
}

/// A batch call into an output, with the given options.
type ShadeRun<'a> = dyn Fn(&mut [f32], BatchOptions) + 'a;

/// The fast tier's tables take a light's specular power `k_s·i_s` into
/// their sixteenths' factors (`pow::ScaledTablePow`) only where each
/// scaled factor is the product within `2^-24`: a power above
/// `f32::MAX/2` (where a factor up to `2^(15/16)` would overflow and turn
/// finite results into `+∞`) or a subnormal one runs the accurate tier's
/// loop instead, whose bits the fast batch then has, on every backend,
/// for one light given uniform or per sample. Below `f32::MAX/2` the
/// scaled tables run: finite, and within `1e-5` relative of the accurate
/// batch (where the total is large against the ambient term).
#[test]
fn specular_powers_the_tables_cannot_scale_take_the_accurate_loop() {
    let count = 300;
    let (mut n, mut v) = (Vec::new(), Vec::new());
    for i in 0..count {
        let t = i as f32 * 0.618_034 + 0.1;
        let phi = t.fract() * core::f32::consts::TAU;
        n.push(Vec3::new(0.3 * phi.cos(), 0.3 * phi.sin(), 1.0).normalize());
        v.push(Vec3::new(0.2 * phi.sin(), -0.1, 1.0).normalize());
    }
    let direction = Vec3::new(0.1, 0.2, 1.0).normalize();
    let ([nx, ny, nz], [vx, vy, vz]) = (soa3(&n), soa3(&v));
    let normals = Directions::Soa(SoaSlices::new(&nx, &ny, &nz).unwrap());
    let views = Directions::Soa(SoaSlices::new(&vx, &vy, &vz).unwrap());
    let per_sample_l = vec![direction; count];
    let per_sample = Directions::Aos(&per_sample_l);
    let mut tested = 0;
    for backend in Backend::ALL {
        if !backend.is_available() {
            println!("backend {backend}: not supported by this CPU: skipped");
            continue;
        }
        // (k_s, i_s): above f32::MAX/2, subnormal, and one the tables take.
        for (k_s, i_s, scaled) in [
            (1.0, f32::MAX, false),
            (1.0, 0.6 * f32::MAX, false),
            (1e-30, 1e-10, false),
            (1.0, 0.45 * f32::MAX, true),
        ] {
            let light = Light::with_powers(direction, 1.0, i_s).unwrap();
            let lights = [light];
            let uniform = BatchLights::uniform(&lights);
            let varying = BatchLights::per_sample(per_sample, 1.0, i_s).unwrap();
            let phong = Phong::new(0.5, k_s, 37.5).unwrap();
            let blinn = BlinnPhong::new(0.5, k_s, 37.5).unwrap();
            for (name, batch_lights) in [("uniform", &uniform), ("per sample", &varying)] {
                let run = |tier, model: &ShadeRun| {
                    let mut out = vec![0.0f32; count];
                    model(
                        &mut out,
                        BatchOptions {
                            tier,
                            backend: Some(backend),
                        },
                    );
                    out
                };
                let phong_run = |out: &mut [f32], options| {
                    phong
                        .intensity_batch(0.1, &normals, &views, batch_lights, out, options)
                        .unwrap()
                };
                let blinn_run = |out: &mut [f32], options| {
                    blinn
                        .intensity_batch(0.1, &normals, &views, batch_lights, out, options)
                        .unwrap()
                };
                let models: [(&str, &ShadeRun); 2] =
                    [("Phong", &phong_run), ("Blinn-Phong", &blinn_run)];
                for (model, f) in models {
                    let fast = run(PowTier::Fast, f);
                    let accurate = run(PowTier::Accurate, f);
                    for i in 0..count {
                        let case = format!(
                            "{model} {backend} {name}, k_s·i_s = {:e}, sample {i}",
                            k_s * i_s
                        );
                        assert!(accurate[i].is_finite(), "{case}: accurate {}", accurate[i]);
                        if scaled {
                            let (f, a) = (f64::from(fast[i]), f64::from(accurate[i]));
                            assert!(fast[i].is_finite(), "{case}: fast {f:e}");
                            if a > 1e30 {
                                assert!(
                                    (f - a).abs() <= 1e-5 * a,
                                    "{case}: fast {f:e}, accurate {a:e}"
                                );
                            }
                        } else {
                            assert_eq!(
                                fast[i].to_bits(),
                                accurate[i].to_bits(),
                                "{case}: fast {:e}, accurate {:e}",
                                fast[i],
                                accurate[i]
                            );
                        }
                    }
                }
            }
        }
        tested += 1;
    }
    assert!(tested >= 2, "the scalar backend is always available");
}

/// One light for every sample takes `N·(2L)` for Phong on FMA lanes
/// (`ShadingModel::DOUBLED_N_DOT_L`); the same light given per sample
/// takes `N·L` doubled. For unit vectors without subnormal products the
/// two loops must give the same bits, on every backend and tier, also
/// where the driver falls back (a scaled diffuse power that does not
/// halve exactly). A huge normal, where only `N·(2L)` overflows, shows
/// that the doubled loop runs on the FMA backends (and only there).
#[test]
fn uniform_light_gives_the_bits_of_the_same_light_per_sample() {
    let count = 203;
    let mut rng = Rng::new(0x2d0b_1ed1);
    let l = Vec3::from_array(random_unit(&mut rng));
    let mut n = Vec::new();
    let mut v = Vec::new();
    for _ in 0..count {
        n.push(Vec3::from_array(random_unit(&mut rng)));
        // Views near the mirror direction half of the time: highlights.
        let mirror = (2.0 * n.last().unwrap().dot(l) * *n.last().unwrap() - l).normalize();
        let r = Vec3::from_array(random_unit(&mut rng));
        v.push(if rng.below(2) == 0 {
            (mirror + 0.05 * r).normalize()
        } else {
            r
        });
    }
    let ([nx, ny, nz], [vx, vy, vz]) = (soa3(&n), soa3(&v));
    let ls = soa3(&vec![l; count]);
    let normals = Directions::Soa(SoaSlices::new(&nx, &ny, &nz).unwrap());
    let views = Directions::Soa(SoaSlices::new(&vx, &vy, &vz).unwrap());
    let per_sample = Directions::Soa(SoaSlices::new(&ls[0], &ls[1], &ls[2]).unwrap());
    let (i_d, i_s) = (1.0f32, 1.3f32);
    let lights = [Light::with_powers(l, i_d, i_s).unwrap()];
    let uniform = BatchLights::uniform(&lights);
    let varying = BatchLights::per_sample(per_sample, i_d, i_s).unwrap();
    // Three times the smallest subnormal has no exact half: the driver
    // keeps `N·L` (with `I_a = 0`, a wrong choice would show in the
    // diffuse term's last bits where the lobe is 0).
    let diffuse_coefficients = [0.6f32, f32::from_bits(3), 0.0];
    let mut lit = 0;
    let mut tested = 0;
    for backend in Backend::ALL {
        if !backend.is_available() {
            println!("backend {backend}: not supported by this CPU: skipped");
            continue;
        }
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let options = BatchOptions {
                tier,
                backend: Some(backend),
            };
            for (k_d, ambient) in diffuse_coefficients
                .into_iter()
                .flat_map(|k| [(k, 0.1), (k, 0.0)])
            {
                for alpha in [37.5f32, 32.0, 1.0, 0.0, 128.0] {
                    let phong = Phong::new(k_d, 0.4, alpha).unwrap();
                    let (mut a, mut b) = (vec![0.0f32; count], vec![0.0f32; count]);
                    phong
                        .intensity_batch(ambient, &normals, &views, &uniform, &mut a, options)
                        .unwrap();
                    phong
                        .intensity_batch(ambient, &normals, &views, &varying, &mut b, options)
                        .unwrap();
                    for i in 0..count {
                        assert!(
                            same_bits_f32(a[i], b[i]),
                            "{backend} {tier:?} k_d = {k_d:e} I_a = {ambient} α = {alpha} sample {i}: \
                             uniform {:e} ({:08x}) vs per sample {:e} ({:08x})",
                            a[i],
                            a[i].to_bits(),
                            b[i],
                            b[i].to_bits()
                        );
                        if a[i] > ambient + 0.6 + 0.4 * 0.5 {
                            lit += 1;
                        }
                    }
                }
            }
            tested += 1;
        }
    }
    assert!(tested >= 2, "the scalar backend is always available");
    assert!(lit > 0, "no sample with a visible highlight");

    // N·L = 0.75·f32::MAX: finite, but N·(2L) overflows to +∞.
    let lights = [Light::with_powers(Vec3::X, 1.0, 1.0).unwrap()];
    let uniform = BatchLights::uniform(&lights);
    let (big, zero, one, minus_one) = ([0.75 * f32::MAX], [0.0f32], [1.0f32], [-1.0f32]);
    let normals = Directions::Soa(SoaSlices::new(&big, &zero, &zero).unwrap());
    let views = Directions::Soa(SoaSlices::new(&minus_one, &zero, &zero).unwrap());
    let per_sample = Directions::Soa(SoaSlices::new(&one, &zero, &zero).unwrap());
    let varying = BatchLights::per_sample(per_sample, 1.0, 1.0).unwrap();
    let phong = Phong::new(0.6f32, 0.4, 37.5).unwrap();
    for backend in Backend::ALL {
        if !backend.is_available() {
            continue;
        }
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let options = BatchOptions {
                tier,
                backend: Some(backend),
            };
            let (mut a, mut b) = ([0.0f32], [0.0f32]);
            phong
                .intensity_batch(0.1, &normals, &views, &uniform, &mut a, options)
                .unwrap();
            phong
                .intensity_batch(0.1, &normals, &views, &varying, &mut b, options)
                .unwrap();
            assert!(
                b[0].is_finite(),
                "{backend} {tier:?}: per-sample light gave {}",
                b[0]
            );
            let fuses = matches!(backend, Backend::Avx2Fma | Backend::Avx512);
            if fuses {
                assert_eq!(
                    a[0],
                    f32::INFINITY,
                    "{backend} {tier:?}: doubled loop not taken"
                );
            } else {
                assert!(
                    same_bits_f32(a[0], b[0]),
                    "{backend} {tier:?}: {} vs {}",
                    a[0],
                    b[0]
                );
            }
        }
    }
}

/// A batch whose length is not a whole number of steps shades its last
/// step in place over samples it has already shaded (`batch::shade_into`,
/// `eval_brdf`); a batch of one sample goes through the padded buffers.
/// Every sample of a longer batch must get the bits of its own one-sample
/// batch: on every backend and tier, for totals, terms and BRDF values,
/// with the light uniform or per sample.
#[test]
fn every_sample_gets_the_bits_of_its_own_one_sample_batch() {
    let count = 203;
    let mut rng = Rng::new(0x0ae1_a9ed);
    let dirs = |rng: &mut Rng| -> Vec<Vec3> {
        (0..count)
            .map(|_| Vec3::from_array(random_unit(rng)))
            .collect()
    };
    let (n, v, l) = (dirs(&mut rng), dirs(&mut rng), dirs(&mut rng));
    let ([nx, ny, nz], [vx, vy, vz], [lx, ly, lz]) = (soa3(&n), soa3(&v), soa3(&l));
    fn soa<'a>(x: &'a [f32], y: &'a [f32], z: &'a [f32]) -> Directions<'a, f32> {
        Directions::Soa(SoaSlices::new(x, y, z).unwrap())
    }
    let one_light = [Light::with_powers(Vec3::new(0.3, 0.2, 0.9).normalize(), 1.0, 1.3).unwrap()];
    let lambert = Lambert::new(0.7f32).unwrap();
    let phong = Phong::new(0.6f32, 0.4, 37.5).unwrap();
    let phong32 = Phong::new(0.6f32, 0.4, 32.0).unwrap();
    let blinn = BlinnPhong::new(0.6f32, 0.4, 37.5).unwrap();
    let brdf = ModifiedPhongBrdf::new(0.6f32, 0.4, 37.5).unwrap();
    let mut tested = 0;
    for backend in Backend::ALL {
        if !backend.is_available() {
            println!("backend {backend}: not supported by this CPU: skipped");
            continue;
        }
        for tier in TIERS {
            let options = BatchOptions {
                tier,
                backend: Some(backend),
            };
            // Lengths with a partial last step on the SIMD backends (16 to
            // 64 `f32` lanes per shading step; the scalar backend's 4 and
            // the BRDFs' 2 divide some of them), after one and after
            // several.
            for len in [65, 100, 130, 203] {
                let normals = soa(&nx[..len], &ny[..len], &nz[..len]);
                let view = soa(&vx[..len], &vy[..len], &vz[..len]);
                let light_dirs = soa(&lx[..len], &ly[..len], &lz[..len]);
                let one = |i: usize| {
                    (
                        soa(&nx[i..=i], &ny[i..=i], &nz[i..=i]),
                        soa(&vx[i..=i], &vy[i..=i], &vz[i..=i]),
                        soa(&lx[i..=i], &ly[i..=i], &lz[i..=i]),
                    )
                };
                let check = |what: &str, whole: &[f32], single: &dyn Fn(usize) -> f32| {
                    for (i, &w) in whole.iter().enumerate() {
                        let s = single(i);
                        assert!(
                            same_bits_f32(w, s),
                            "{backend} {tier:?} {what} len {len} sample {i}: {w:e} ({:08x}) in the \
                             batch, {s:e} ({:08x}) alone",
                            w.to_bits(),
                            s.to_bits()
                        );
                    }
                };
                let two_lights = [
                    one_light[0],
                    Light::with_powers(Vec3::new(-0.5, 0.1, 0.8).normalize(), 0.7, 0.9).unwrap(),
                ];
                let uniform_view = Directions::Uniform(Vec3::new(0.1, -0.2, 0.97).normalize());
                // The lights: one uniform, one per sample, two uniform.
                fn lights_of<'a>(
                    kind: usize,
                    dirs: Directions<'a, f32>,
                    one: &'a [Light<f32>],
                    two: &'a [Light<f32>],
                ) -> BatchLights<'a, f32> {
                    match kind {
                        0 => BatchLights::uniform(one),
                        1 => BatchLights::per_sample(dirs, 1.0, 1.3).unwrap(),
                        _ => BatchLights::uniform(two),
                    }
                }
                macro_rules! models {
                    ($($name:literal => $model:expr),*) => {$(
                        for (kind, view_uniform) in (0..3).flat_map(|k| [(k, false), (k, true)]) {
                            let what = format!("{} lights {kind} view uniform {view_uniform}", $name);
                            let lights = lights_of(kind, light_dirs, &one_light, &two_lights);
                            let view = if view_uniform { uniform_view } else { view };
                            let one_sample = |i: usize| {
                                let (n1, v1, l1) = one(i);
                                (n1, if view_uniform { uniform_view } else { v1 }, lights_of(kind, l1, &one_light, &two_lights))
                            };
                            let mut whole = vec![0.0f32; len];
                            $model.intensity_batch(0.1, &normals, &view, &lights, &mut whole, options).unwrap();
                            check(&format!("{what}: total"), &whole, &|i| {
                                let (n1, v1, lights1) = one_sample(i);
                                let mut out = [0.0f32];
                                $model.intensity_batch(0.1, &n1, &v1, &lights1, &mut out, options).unwrap();
                                out[0]
                            });
                            let (mut diffuse, mut specular) = (vec![0.0f32; len], vec![0.0f32; len]);
                            $model
                                .terms_batch(&normals, &view, &lights, &mut diffuse, &mut specular, options)
                                .unwrap();
                            let terms: Vec<[f32; 2]> = (0..len)
                                .map(|i| {
                                    let (n1, v1, lights1) = one_sample(i);
                                    let (mut d, mut s) = ([0.0f32], [0.0f32]);
                                    $model.terms_batch(&n1, &v1, &lights1, &mut d, &mut s, options).unwrap();
                                    [d[0], s[0]]
                                })
                                .collect();
                            check(&format!("{what}: diffuse term"), &diffuse, &|i| terms[i][0]);
                            check(&format!("{what}: specular term"), &specular, &|i| terms[i][1]);
                        }
                    )*};
                }
                models!("Lambert" => lambert, "Phong" => phong, "Phong α = 32" => phong32, "Blinn-Phong" => blinn);
                let mut whole = vec![0.0f32; len];
                brdf.eval_batch(
                    &normals,
                    &light_dirs,
                    &view,
                    CosineFactor::Included,
                    &mut whole,
                    options,
                )
                .unwrap();
                check("modified Phong BRDF·cos", &whole, &|i| {
                    let (n1, v1, l1) = one(i);
                    let mut out = [0.0f32];
                    brdf.eval_batch(&n1, &l1, &v1, CosineFactor::Included, &mut out, options)
                        .unwrap();
                    out[0]
                });
            }
            tested += 1;
        }
    }
    assert!(tested >= 2, "the scalar backend is always available");
}
