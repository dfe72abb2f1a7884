//! The seed corpus of both fuzz targets, generated: `fuzz/corpus/<target>/`
//! holds exactly what [`seeds`] returns, which `tests/fuzz_regressions.rs`
//! checks (and rewrites with `SHADING_FUZZ_WRITE_CORPUS=1`).
//!
//! The seeds spell out the decoders' formats (see `differential.rs`,
//! `params.rs`, `values.rs`) so that libFuzzer starts from every model,
//! layout, light kind, tier, precision and error path, and from the edge
//! values: NaN, ±∞, ±0, subnormals, the largest finite values, zero and
//! non-unit vectors, grazing and mirror geometry, lengths 0 to 67 and past
//! the driver's block of 256. Whatever a seed leaves unsaid, the decoders
//! fill from a generator seeded by the seed's bytes.

/// An input under construction, in the decoders' vocabulary.
struct Enc(Vec<u8>);

/// Indices into `values::EDGES`.
mod edge {
    pub const ZERO: u8 = 0;
    pub const NEG_ZERO: u8 = 1;
    pub const ONE: u8 = 2;
    pub const MIN_POSITIVE_F32: u8 = 5;
    pub const MIN_SUBNORMAL_F32: u8 = 6;
    pub const MAX_F32: u8 = 7;
    pub const MIN_SUBNORMAL_F64: u8 = 9;
    pub const MAX_F64: u8 = 10;
    pub const ONE_MINUS: u8 = 13;
    pub const ONE_PLUS: u8 = 14;
    pub const E4: u8 = 19;
    pub const INF: u8 = 24;
    pub const NEG_INF: u8 = 25;
    pub const NAN: u8 = 26;
    pub const MINUS_ONE: u8 = 27;
}

/// The special vectors of `values::special`, by selector.
mod special {
    pub const NAN_COMPONENT: u8 = 0;
    pub const INF_COMPONENT: u8 = 1;
    pub const ZERO: u8 = 3;
    pub const NEG_ZERO: u8 = 4;
    pub const SUBNORMAL: u8 = 5;
    pub const MAX: u8 = 6;
    pub const SCALED: u8 = 7;
    pub const ALL_NAN: u8 = 8;
    pub const INF_NEG_INF: u8 = 9;
}

impl Enc {
    fn new() -> Self {
        Self(Vec::new())
    }
    fn byte(&mut self, b: u8) -> &mut Self {
        self.0.push(b);
        self
    }
    fn bytes(&mut self, b: &[u8]) -> &mut Self {
        self.0.extend_from_slice(b);
        self
    }
    /// A parameter from its usual range (`nice(x)`).
    fn nice(&mut self, x: u8) -> &mut Self {
        self.byte(0).byte(x)
    }
    fn edge(&mut self, index: u8) -> &mut Self {
        self.byte(200).byte(index)
    }
    fn raw(&mut self, bits: u64) -> &mut Self {
        self.byte(240).bytes(&bits.to_le_bytes())
    }
    /// A unit vector from `z ∈ [−1, 1]` and the azimuth, on the 2^16 grid.
    fn spherical(&mut self, z: u16, phi: u16) -> &mut Self {
        self.byte(0)
            .bytes(&z.to_le_bytes())
            .bytes(&phi.to_le_bytes())
    }
    fn unit_edge(&mut self, index: u8) -> &mut Self {
        self.byte(120).byte(index)
    }
    /// A direction related to the sample's normal (and light), with the
    /// relation's own bytes.
    fn related(&mut self, selector: u8, extra: &[u8]) -> &mut Self {
        self.byte(150).byte(selector).bytes(extra)
    }
    fn special(&mut self, component: u8, which: u8) -> &mut Self {
        self.byte(200)
            .byte(component)
            .bytes(&[0x00, 0x80, 0x00, 0x40])
            .byte(which);
        if which == special::SCALED {
            self.byte(0); // the factor: 2
        }
        self
    }
}

/// The differential target's header.
#[derive(Clone, Copy)]
struct Header {
    /// 0–2: Lambert, Phong, Blinn-Phong; 3–6: the BRDF forms.
    kind: u8,
    normals: u8,
    view: u8,
    /// Intensity models: 0 one light, 1 three, 2 per sample; BRDFs: the
    /// light directions' layout.
    lights: u8,
    light_layout: u8,
    /// Terms (intensity models) or the cosine factor (BRDFs).
    flag: bool,
    fast: bool,
    in_off: u8,
    out_off: u8,
    /// A length `< 68`, or `204 + i` for the `i`-th long length.
    len: u8,
    /// `232 + argument` for a wrong length, then the delta's index.
    wrong: Option<(u8, u8)>,
}

const BASE: Header = Header {
    kind: 1,
    normals: 1,
    view: 1,
    lights: 0,
    light_layout: 1,
    flag: false,
    fast: false,
    in_off: 0,
    out_off: 0,
    len: 17,
    wrong: None,
};

impl Header {
    fn encode(self, e: &mut Enc) {
        e.byte(self.kind << 2);
        e.byte(self.normals | (self.view << 2) | (self.lights << 4) | (self.light_layout << 6));
        e.byte(
            u8::from(self.flag)
                | (u8::from(self.fast) << 1)
                | (self.in_off << 2)
                | (self.out_off << 5),
        );
        e.byte(self.len);
        e.byte(self.wrong.map_or(0, |(arg, _)| 232 + arg));
    }
}

/// Material parameters `k_a, I_a, k_d, k_s, α` and the energy policy
/// (`Allow`), as nice bytes.
fn material(e: &mut Enc, h: Header, k_a: u8, ambient: u8, k_d: u8, k_s: u8, alpha: u8) {
    e.nice(k_a)
        .nice(ambient)
        .nice(k_d)
        .nice(k_s)
        .nice(alpha)
        .byte(0);
    if let Some((_, delta)) = h.wrong {
        e.byte(delta);
    }
}

/// A differential seed: the header, the material, unit lights of power 1,
/// and then `vectors` repeated for every sample vector.
fn differential_seed(h: Header, params: [u8; 5], vectors: &dyn Fn(&mut Enc, usize)) -> Vec<u8> {
    let mut e = Enc::new();
    h.encode(&mut e);
    material(
        &mut e, h, params[0], params[1], params[2], params[3], params[4],
    );
    let uniform_lights = match (h.kind, h.lights) {
        (0..=2, 0) => 1,
        (0..=2, 1) => 3,
        _ => 0,
    };
    for i in 0..uniform_lights {
        e.spherical(50_000 - 9_000 * i as u16, 7_000 * i as u16);
        e.nice(0).nice(0);
    }
    e.nice(0).nice(0);
    let len = if h.len < 68 { usize::from(h.len) } else { 40 };
    for k in 0..3 * len + 3 {
        vectors(&mut e, k);
    }
    e.0
}

/// Every seed: `(target, name, bytes)`.
pub fn seeds() -> Vec<(&'static str, String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut push = |target: &'static str, name: String, bytes: Vec<u8>| {
        out.push((target, name, bytes));
    };

    // --- differential -----------------------------------------------------
    let random: &dyn Fn(&mut Enc, usize) = &|e, k| {
        e.spherical(
            (k as u16).wrapping_mul(40_503),
            (k as u16).wrapping_mul(2_654),
        );
    };
    let kinds = [
        "lambert",
        "phong",
        "blinn_phong",
        "lambert_brdf",
        "modified_phong_brdf",
        "blinn_exact_brdf",
        "blinn_popular_brdf",
    ];
    // Every model, in each layout, terms / cosine on and off, both tiers.
    for (kind, name) in kinds.iter().enumerate() {
        for flag in [false, true] {
            let h = Header {
                kind: kind as u8,
                normals: (kind % 4) as u8,
                view: ((kind + 1) % 4) as u8,
                lights: (kind % 3) as u8,
                light_layout: ((kind + 2) % 4) as u8,
                flag,
                fast: kind % 2 == 1,
                in_off: (kind % 8) as u8,
                out_off: ((kind * 3) % 8) as u8,
                len: [1, 5, 16, 17, 31, 33, 67][kind],
                wrong: None,
            };
            let p = if flag { "flag" } else { "plain" };
            push(
                "differential",
                format!("{name}_{p}"),
                differential_seed(h, [128, 26, 153, 77, 40], random),
            );
        }
    }
    // Lengths 0..=67 at a few points, and past the block of 256.
    for len in [0u8, 2, 3, 4, 7, 8, 9, 15, 32, 63, 64] {
        let h = Header {
            len,
            normals: 2,
            view: 3,
            ..BASE
        };
        push(
            "differential",
            format!("len_{len}"),
            differential_seed(h, [128, 26, 153, 77, 40], random),
        );
    }
    for (i, long) in [(5u8, 256), (6, 257), (9, 1031)] {
        let h = Header {
            len: 204 + i,
            kind: 2,
            lights: 2,
            light_layout: 1,
            ..BASE
        };
        push(
            "differential",
            format!("len_{long}"),
            differential_seed(h, [128, 26, 153, 77, 40], random),
        );
    }
    // Edge parameters: each valid extreme, and each rejected value.
    let edge_params: [(&str, u8); 9] = [
        ("zero", edge::ZERO),
        ("neg_zero", edge::NEG_ZERO),
        ("subnormal", edge::MIN_SUBNORMAL_F32),
        ("min_positive", edge::MIN_POSITIVE_F32),
        ("max_f32", edge::MAX_F32),
        ("max_f64", edge::MAX_F64),
        ("nan", edge::NAN),
        ("inf", edge::INF),
        ("minus_one", edge::MINUS_ONE),
    ];
    for (name, idx) in edge_params {
        for kind in [1u8, 5] {
            let h = Header { kind, ..BASE };
            let mut e = Enc::new();
            h.encode(&mut e);
            e.nice(128).nice(26).nice(153).edge(idx).edge(idx).byte(0);
            e.spherical(60_000, 1_000).nice(0).nice(0);
            e.nice(0).nice(0);
            let which = if kind == 1 { "phong" } else { "blinn_brdf" };
            push("differential", format!("{which}_param_{name}"), e.0);
        }
    }
    // Shininess at the fast tier's special exponents.
    for (name, alpha) in [("alpha_0", 0u8), ("alpha_1e4", 11), ("alpha_128", 9)] {
        let h = Header { fast: true, ..BASE };
        push(
            "differential",
            format!("phong_fast_{name}"),
            differential_seed(h, [128, 26, 153, 255, alpha], random),
        );
    }
    // Special vectors: every sample's normal, light and view.
    let specials: [(&str, u8, u8); 9] = [
        ("nan_component", 0, special::NAN_COMPONENT),
        ("inf_component", 2, special::INF_COMPONENT),
        ("zero", 0, special::ZERO),
        ("neg_zero", 0, special::NEG_ZERO),
        ("subnormal", 1, special::SUBNORMAL),
        ("max", 0, special::MAX),
        ("scaled", 0, special::SCALED),
        ("all_nan", 0, special::ALL_NAN),
        ("inf_neg_inf", 0, special::INF_NEG_INF),
    ];
    for (name, component, which) in specials {
        for kind in [2u8, 4] {
            let h = Header {
                kind,
                lights: 2,
                light_layout: 1,
                ..BASE
            };
            let vectors = move |e: &mut Enc, k: usize| {
                if k % 3 == 1 {
                    e.spherical(50_000, 3_000);
                } else {
                    e.special(component, which);
                }
            };
            push(
                "differential",
                format!("kind{kind}_vectors_{name}"),
                differential_seed(h, [128, 26, 153, 77, 40], &vectors),
            );
        }
    }
    // Geometry: the light on the terminator, the view in the mirror
    // direction and at −L, edge unit vectors.
    let geometry: [(&str, &dyn Fn(&mut Enc, usize)); 4] = [
        ("terminator", &|e, k| match k % 3 {
            0 => {
                e.spherical(40_000 + k as u16, 9_000);
            }
            1 => {
                e.related(2, &[(k % 8) as u8, k as u8]);
            }
            _ => {
                e.spherical(50_000, 1_000);
            }
        }),
        ("mirror", &|e, k| match k % 3 {
            0 | 1 => {
                e.spherical(45_000 + 97 * k as u16, 13 * k as u16);
            }
            _ => {
                e.related(0, &[]);
            }
        }),
        ("minus_l", &|e, k| match k % 3 {
            0 | 1 => {
                e.spherical(30_000 + 97 * k as u16, 13 * k as u16);
            }
            _ => {
                e.related(2, &[]);
            }
        }),
        ("unit_edges", &|e, k| {
            e.unit_edge((k % 12) as u8);
        }),
    ];
    for (name, vectors) in geometry {
        for kind in [1u8, 2, 5] {
            let h = Header {
                kind,
                lights: 2,
                light_layout: 3,
                ..BASE
            };
            push(
                "differential",
                format!("kind{kind}_{name}"),
                differential_seed(h, [128, 26, 153, 200, 70], vectors),
            );
        }
    }
    // Every wrong-length argument, on both kinds of call.
    for arg in 0..4u8 {
        for kind in [1u8, 4] {
            let h = Header {
                kind,
                flag: true,
                lights: 2,
                light_layout: 1,
                wrong: Some((arg, (arg + kind) % 5)),
                ..BASE
            };
            push(
                "differential",
                format!("kind{kind}_wrong_length_{arg}"),
                differential_seed(h, [128, 26, 153, 77, 40], random),
            );
        }
    }

    // --- params -----------------------------------------------------------
    // Each operation in each precision, from its usual values.
    for op in 0..17u8 {
        for double in [false, true] {
            let p = if double { "f64" } else { "f32" };
            let op_byte = op | if double { 0x80 } else { 0 };
            let mut e = Enc::new();
            e.byte(op_byte).nice(100).nice(50).nice(40).nice(128);
            e.spherical(60_000, 100).spherical(52_000, 30_000);
            push("params", format!("op{op:02}_{p}"), e.0);
        }
    }
    // Edge values into the constructors.
    for (name, idx) in [
        ("nan", edge::NAN),
        ("inf", edge::INF),
        ("neg_inf", edge::NEG_INF),
        ("neg_zero", edge::NEG_ZERO),
        ("subnormal", edge::MIN_SUBNORMAL_F64),
        ("max", edge::MAX_F64),
        ("one_plus", edge::ONE_PLUS),
        ("one_minus", edge::ONE_MINUS),
        ("one", edge::ONE),
        ("e4", edge::E4),
    ] {
        let mut e = Enc::new();
        for op in [1u8, 6, 7, 8, 9] {
            e.byte(op).edge(idx).edge(idx).edge(idx).edge(idx);
            e.byte(op | 0x80).edge(idx).edge(idx).edge(idx).edge(idx);
        }
        push("params", format!("edges_{name}"), e.0);
    }
    // Raw bits: a negative NaN and the largest f32 below 1 as f64 bits.
    let mut e = Enc::new();
    e.byte(6)
        .raw(0xffc0_0001)
        .raw(0x3f7f_ffff)
        .raw(0x7f7f_ffff)
        .byte(1);
    push("params", "raw_bits".to_string(), e.0);
    // JSON documents into every type (operation 14 reads them raw).
    for (name, doc) in [
        (
            "phong",
            r#"{"k_d":0.6,"k_s":0.3,"shininess":32.0,"k_a":1.0}"#,
        ),
        ("phong_negative", r#"{"k_d":0.6,"k_s":-1,"shininess":8}"#),
        ("phong_huge", r#"{"k_d":1e309,"k_s":0.3,"shininess":8}"#),
        ("light", r#"{"direction":[0,0.6,0.8],"diffuse":0.5}"#),
        ("light_not_unit", r#"{"direction":[0,0,2]}"#),
        (
            "colored",
            r#"{"light":{"direction":[0,0,1]},"color":[1,0.5,0]}"#,
        ),
        (
            "surface",
            r#"{"ambient":[1,0,0],"diffuse":[0,1,0],"specular":[0,0,1]}"#,
        ),
        ("brdf_gain", r#"{"k_d":0.6,"k_s":0.6,"exponent":10}"#),
        (
            "brdf_rescale",
            r#"{"k_d":0.6,"k_s":0.6,"exponent":10,"energy_policy":"rescale"}"#,
        ),
        (
            "blinn_popular",
            r#"{"k_d":0.2,"k_s":0.8,"exponent":8.8,"normalization":"popular","energy_policy":"allow"}"#,
        ),
        ("unknown_field", r#"{"k_d":0.5,"k_a":1,"extra":true}"#),
        ("policy", r#""rescale""#),
        ("terms", r#"{"ambient":0.1,"diffuse":0.5,"specular":0.25}"#),
        ("truncated", r#"{"k_d":0.5,"k_s""#),
    ] {
        let mut e = Enc::new();
        e.byte(14).byte(doc.len() as u8).bytes(doc.as_bytes());
        e.byte(14 | 0x80)
            .byte(doc.len() as u8)
            .bytes(doc.as_bytes());
        push("params", format!("json_{name}"), e.0);
    }
    // Generated documents for each type (operation 15), both precisions.
    for k in 0..14u8 {
        let mut e = Enc::new();
        e.byte(15).byte(k).byte(15 | 0x80).byte(k);
        push("params", format!("document_type{k:02}"), e.0);
    }
    // Sampling batches of mismatched lengths.
    for len in [0u8, 1, 17, 39] {
        let mut e = Enc::new();
        e.byte(12).byte(len).nice(100).nice(100).nice(40);
        e.bytes(&[0, 0, 0, 0, 230, 0, 0, 0]);
        push("params", format!("sample_batch_{len}"), e.0);
    }
    out
}
