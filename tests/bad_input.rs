//! The bad-input matrix: every public function of the crate (scalar
//! models, BRDFs, vector helpers, frames, wide types and lanes, batches,
//! sampling, verification; the parallel calls and deserialization with
//! their features) sent every kind of bad input, each cell asserting its
//! documented outcome. See `tests/bad_input_common` for the machinery and
//! where the expected outcomes come from, and the crate docs' "Bad input"
//! section for the policy the cells encode.
//!
//! - Every call runs under `catch_unwind`: a panic fails its cell (with its
//!   row and column) instead of the whole table. In release builds nothing
//!   may panic; in debug builds exactly the cells whose
//!   documented outcome is a debug assertion must panic, with the crate's
//!   unit-vector message.
//! - On an error, outputs must keep the sentinel they were filled with.
//! - Batch cells run on the dispatched backend (`SHADING_BACKEND` picks it,
//!   as for the other batch suites).
//!
//! `cargo test --test bad_input -- --nocapture` prints the matrix.

mod bad_input_common;

use bad_input_common::*;
use shading::batch::{BatchLights, BatchOptions, CosineFactor, Directions, SoaSlices};
use shading::sampling::{
    exponent_to_roughness, roughness_to_exponent, sin_cos_turns, BlinnPhongLobe, CosineLobe, Lobe,
    LobeSampler, PhongLobe, SampleBrdf, SampleOutput,
};
use shading::simd::Backend;
use shading::verify::{directional_albedo, energy, reciprocity};
use shading::wide::{F32x16, F32x4, F32x8, F64x4};
use shading::{
    angle_between, half_vector, reflect, reflect_incident, spherical_direction, BlinnPhong,
    BlinnPhongBrdf, BlinnPhongNormalization, Brdf, ColoredLight, DVec3, EnergyPolicy, Frame,
    Lambert, LambertBrdf, Lane, Light, ModifiedPhongBrdf, Pair, Phong, PowTier, Real, ShadingModel,
    SoaVec3, SurfaceColor, Terms, Vec3, Vector3,
};

// ---------------------------------------------------------------------------
// The usual inputs
// ---------------------------------------------------------------------------

/// The normal, the light and the viewer of the intensity models: `V` is
/// `L`'s mirror direction, so Phong's `R·V` and Blinn-Phong's `N·H` are 1.
const N: V3 = [0.0, 0.0, 1.0];
const L: V3 = [0.0, 0.6, 0.8];
const V: V3 = [0.0, -0.6, 0.8];
/// A second light, for the calls that sum over several.
const L2: V3 = [0.6, 0.0, 0.8];
/// The scene's ambient intensity `I_a`.
const AMBIENT: f64 = 0.1;

/// The normal: on the limit, perpendicular to `L` (`N·L = 0`); past it,
/// facing away (`N·L < 0`).
const N_ARG: VecArg = VecArg {
    base: N,
    at: [0.0, 0.8, -0.6],
    past: [0.0, 0.0, -1.0],
};
/// The light direction: on the horizon, and below it.
const L_ARG: VecArg = VecArg {
    base: L,
    at: [0.0, 1.0, 0.0],
    past: [0.0, 0.6, -0.8],
};
/// The view direction: on the horizon, and below it (`−L` there: no half vector).
const V_ARG: VecArg = VecArg {
    base: V,
    at: [0.0, -1.0, 0.0],
    past: [0.0, -0.6, -0.8],
};

/// The view direction of the samplers (the BRDFs' `V` is in the same place).
const SV: V3 = [0.0, 0.6, 0.8];
/// Its mirror direction `R` about `N`, where the samplers' densities are taken.
const SR: V3 = [0.0, -0.6, 0.8];
const SV_ARG: VecArg = VecArg {
    base: SV,
    at: [0.0, 1.0, 0.0],
    past: [0.0, 0.6, -0.8],
};
const SR_ARG: VecArg = VecArg {
    base: SR,
    at: [0.0, -1.0, 0.0],
    past: [0.0, -0.6, -0.8],
};
/// The samplers' random numbers.
const U: [f64; 2] = [0.3, 0.7];

/// A batch's length: a full AVX-512 pair of chunks (32) and a padded tail.
const LEN: usize = 37;
/// The samples that get the bad input in a per-sample argument.
const BAD: [usize; 3] = [0, 17, 36];

fn is_bad(i: usize) -> bool {
    BAD.contains(&i)
}

/// The per-sample values: `bad` at [`BAD`], `base` elsewhere.
fn per_sample(base: V3, bad: V3) -> Vec<V3> {
    (0..LEN)
        .map(|i| if is_bad(i) { bad } else { base })
        .collect()
}

/// A scalar argument's special rows and its two limits.
fn scalar_rows<T: TestReal>(at: f64, past: f64) -> Vec<(Row, f64)> {
    let mut rows: Vec<(Row, f64)> = Row::SPECIAL
        .iter()
        .map(|&row| (row, row.special::<T>().unwrap()))
        .collect();
    rows.push((Row::AtLimit, at));
    rows.push((Row::PastLimit, past));
    rows
}

/// A vector argument's rows with their values.
fn vector_rows<T: TestReal>(arg: &VecArg) -> Vec<(Row, V3)> {
    Row::VECTOR
        .iter()
        .map(|&row| (row, arg.value::<T>(row).unwrap()))
        .collect()
}

/// `"Type::f(x)"` for `f32`, `"Type<f64>::f(x)"` for `f64`.
fn typed<T: TestReal>(name: &str) -> String {
    if T::NAME == "f32" {
        return name.to_string();
    }
    let at = [name.find("::"), name.find('(')]
        .into_iter()
        .flatten()
        .min()
        .unwrap_or(name.len());
    format!("{}<{}>{}", &name[..at], T::NAME, &name[at..])
}

fn light<T: TestReal>(l: V3) -> Light<T> {
    Light::new(vec::<T>(l))
}

// ---------------------------------------------------------------------------
// The test
// ---------------------------------------------------------------------------

fn build() -> Table {
    let mut t = Table::default();
    vector_helpers::<f32>(&mut t);
    vector_helpers::<f64>(&mut t);
    frames::<f32>(&mut t);
    lights_and_terms::<f32>(&mut t);
    constructors::<f32>(&mut t);
    constructors::<f64>(&mut t);
    models_scalar::<f32>(&mut t);
    models_scalar::<f64>(&mut t);
    models_wide(&mut t);
    lanes(&mut t);
    // The batches in f32 only: each (model, scalar) instantiates the whole
    // batch driver for every backend, which is most of this file's build
    // time; the f64 batches share the driver's code with f32.
    models_batch::<f32>(&mut t);
    brdfs_scalar::<f32>(&mut t);
    brdfs_scalar::<f64>(&mut t);
    brdfs_batch::<f32>(&mut t);
    sampling::<f32>(&mut t);
    sampling::<f64>(&mut t);
    sampling_batch::<f32>(&mut t);
    verification(&mut t);
    soa_inputs::<f32>(&mut t);
    #[cfg(feature = "rayon")]
    parallel(&mut t);
    #[cfg(feature = "serde")]
    deserialization(&mut t);
    t
}

/// Every public function, every kind of bad input: the documented outcome
/// of each cell, asserted; the matrix printed.
#[test]
fn every_public_function_meets_its_documented_outcome_for_every_bad_input() {
    let debug = cfg!(debug_assertions);
    let table = build();
    let outcomes = run_table(&table, debug);
    let failures: Vec<&Outcome> = outcomes.iter().filter(|o| o.failure.is_some()).collect();
    println!(
        "bad-input matrix: {} rows × {} columns, {} cells, {} build, batches on {}",
        Row::ALL.len(),
        table.columns.len(),
        table.cells.len(),
        if debug { "debug" } else { "release" },
        Backend::active(),
    );
    println!("{}", summary(&table, &outcomes));
    println!("{LEGEND}");
    println!("rows:");
    for row in Row::ALL {
        println!("  {:>6}  {}", row.label(), row.describe());
    }
    for f in &failures {
        println!(
            "FAILED [{} × {}]: {}",
            f.column,
            f.row.label(),
            f.failure.as_deref().unwrap_or_default()
        );
    }
    assert!(
        failures.is_empty(),
        "{} of {} cells failed (listed above, with --nocapture)",
        failures.len(),
        outcomes.len()
    );
}

// ---------------------------------------------------------------------------
// The checker itself: it must be able to fail
// ---------------------------------------------------------------------------

#[test]
fn the_checker_rejects_wrong_results() {
    // A NaN expected, a number given.
    assert!(judge(&Expect::one(Check::Nan), &scalars([1.0]), false).is_err());
    // A value expected, another given; the right one passes.
    assert!(judge(&Expect::one(Check::Approx(0.5)), &scalars([0.6]), false).is_err());
    assert!(judge(&Expect::one(Check::Approx(0.5)), &scalars([0.5]), false).is_ok());
    // −0 where +0 is documented.
    assert!(judge(&Expect::one(Check::Bits(0.0)), &scalars([-0.0]), false).is_err());
    // The wrong number of outputs.
    assert!(judge(&Expect::one(Check::Any), &scalars([1.0, 2.0]), false).is_err());
    // An error that wrote its outputs.
    let mismatch = shading::Error::LengthMismatch {
        name: "normals",
        len: 3,
        expected: 4,
    };
    let wrote = Observed::Failed {
        error: mismatch,
        untouched: false,
    };
    assert!(judge(&Expect::mismatch("normals", 3, 4), &wrote, false).is_err());
    // An error naming another argument, or with other lengths.
    let clean = Observed::Failed {
        error: mismatch,
        untouched: true,
    };
    assert!(judge(&Expect::mismatch("normals", 3, 4), &clean, false).is_ok());
    assert!(judge(&Expect::mismatch("view", 3, 4), &clean, false).is_err());
    assert!(judge(&Expect::mismatch("normals", 2, 4), &clean, false).is_err());
    // Ok where an error is documented, and the reverse.
    assert!(judge(&Expect::invalid("k_s", -1.0), &scalars([1.0]), false).is_err());
    assert!(judge(&Expect::one(Check::Any), &clean, false).is_err());
}

#[test]
fn the_checker_rejects_panics_except_documented_ones() {
    let panicked = observe(&|| panic!("boom"));
    assert_eq!(panicked, Observed::Panicked("boom".to_string()));
    for debug in [false, true] {
        // A panic where a value is documented fails in every build ...
        assert!(judge(&Expect::one(Check::Any), &panicked, debug).is_err());
        // ... even where the outcome is "unspecified".
        assert!(judge(&Expect::Unspecified, &panicked, debug).is_err());
        // A documented panic passes, and not panicking then fails.
        assert!(judge(&Expect::Panics, &panicked, debug).is_ok());
        assert!(judge(&Expect::Panics, &scalars([1.0]), debug).is_err());
    }
    // A debug assertion: in debug builds only the unit-vector message
    // passes, and returning fails; in release builds the release outcome.
    let assertion = Observed::Panicked(format!("`n` {UNIT_ASSERTION}, got ..."));
    let expect = Expect::debug_assert(Expect::one(Check::Approx(1.0)));
    assert!(judge(&expect, &assertion, true).is_ok());
    assert!(judge(&expect, &panicked, true).is_err());
    assert!(judge(&expect, &scalars([1.0]), true).is_err());
    assert!(judge(&expect, &assertion, false).is_err());
    assert!(judge(&expect, &scalars([1.0]), false).is_ok());
    assert!(judge(&expect, &scalars([2.0]), false).is_err());
}

#[test]
fn a_failing_cell_is_reported_with_its_row_and_column() {
    let mut t = Table::default();
    t.add("wrong(x)", Row::Nan, Expect::one(Check::Nan), || {
        scalars([0.0])
    });
    t.add("panics(x)", Row::Max, Expect::one(Check::Any), || {
        panic!("no")
    });
    t.add("right(x)", Row::Nan, Expect::one(Check::Nan), || {
        scalars([f64::NAN])
    });
    let outcomes = run_table(&t, cfg!(debug_assertions));
    let failed: Vec<(&str, Row)> = outcomes
        .iter()
        .filter(|o| o.failure.is_some())
        .map(|o| (o.column.as_str(), o.row))
        .collect();
    assert_eq!(failed, [("wrong(x)", Row::Nan), ("panics(x)", Row::Max)]);
    let printed = summary(&t, &outcomes);
    assert!(
        printed.contains("NaN✗") && printed.contains("?✗"),
        "{printed}"
    );
}

#[test]
fn a_call_that_never_returns_fails_its_cell() {
    let mut t = Table::default();
    t.add_guarded_within(
        "hangs(x)",
        Row::Max,
        Expect::Unspecified,
        std::time::Duration::from_millis(200),
        || loop {
            std::thread::park();
        },
    );
    let outcomes = run_table(&t, cfg!(debug_assertions));
    assert!(outcomes[0]
        .failure
        .as_deref()
        .unwrap()
        .contains("did not return"));
}

// ---------------------------------------------------------------------------
// Vector helpers
// ---------------------------------------------------------------------------

fn vector_helpers<T: TestReal>(t: &mut Table) {
    let flat = |v: V3| Expect::gives(v.map(classify));
    // reflect(l, n): `l` need not be unit (not checked); `n` must be.
    for (row, l) in vector_rows::<T>(&L_ARG) {
        let expect = flat(reflect_ref::<T>(round3::<T>(l), N));
        t.add(&typed::<T>("reflect(l)"), row, expect, move || {
            scalars(unvec(reflect(vec::<T>(l), vec::<T>(N))))
        });
    }
    for (row, n) in vector_rows::<T>(&N_ARG) {
        let expect =
            flat(reflect_ref::<T>(round3::<T>(L), round3::<T>(n))).asserted_if(row.breaks_unit());
        t.add(&typed::<T>("reflect(n)"), row, expect, move || {
            scalars(unvec(reflect(vec::<T>(L), vec::<T>(n))))
        });
    }
    // reflect_incident(i, n) = i − 2(N·i)N.
    for (row, i) in vector_rows::<T>(&L_ARG) {
        let i = i.map(|x| -x);
        let ir = round3::<T>(i);
        let d = dot::<T>(N, ir);
        let expect = flat(sub::<T>(ir, mul::<T>(N, r::<T>(d + d))));
        t.add(
            &typed::<T>("reflect_incident(incident)"),
            row,
            expect,
            move || scalars(unvec(reflect_incident(vec::<T>(i), vec::<T>(N)))),
        );
    }
    for (row, n) in vector_rows::<T>(&N_ARG) {
        let i = L.map(|x| -x);
        let (ir, nr) = (round3::<T>(i), round3::<T>(n));
        let d = dot::<T>(nr, ir);
        let expect = flat(sub::<T>(ir, mul::<T>(nr, r::<T>(d + d)))).asserted_if(row.breaks_unit());
        t.add(&typed::<T>("reflect_incident(n)"), row, expect, move || {
            scalars(unvec(reflect_incident(vec::<T>(i), vec::<T>(n))))
        });
    }
    // half_vector(l, v) = normalize(l + v): both checked; NaN where L = −V.
    for (row, l) in vector_rows::<T>(&L_ARG) {
        let expect = flat(normalize::<T>(add::<T>(round3::<T>(l), round3::<T>(V))))
            .asserted_if(row.breaks_unit());
        t.add(&typed::<T>("half_vector(l)"), row, expect, move || {
            scalars(unvec(half_vector(vec::<T>(l), vec::<T>(V))))
        });
    }
    for (row, v) in vector_rows::<T>(&V_ARG) {
        let expect = flat(normalize::<T>(add::<T>(round3::<T>(L), round3::<T>(v))))
            .asserted_if(row.breaks_unit());
        t.add(&typed::<T>("half_vector(v)"), row, expect, move || {
            scalars(unvec(half_vector(vec::<T>(L), vec::<T>(v))))
        });
    }
    // Vector3: the glam forwards, and normalize_or_nan (NaN for zero and
    // non-finite vectors, zeros where |v|² overflows).
    for (row, a) in vector_rows::<T>(&L_ARG) {
        let ar = round3::<T>(a);
        t.add(
            &typed::<T>("Vector3::normalize_or_nan"),
            row,
            flat(normalize::<T>(ar)),
            move || scalars(unvec(vec::<T>(a).normalize_or_nan())),
        );
        t.add(
            &typed::<T>("Vector3::dot"),
            row,
            Expect::one(classify(dot::<T>(ar, L))),
            move || scalars([vec::<T>(a).dot(vec::<T>(L)).to_f64()]),
        );
        t.add(
            &typed::<T>("Vector3::length"),
            row,
            Expect::one(classify(r::<T>(dot::<T>(ar, ar).sqrt()))),
            move || scalars([vec::<T>(a).length().to_f64()]),
        );
    }
    // Cosines: the dot products as given, unchecked; from_dots uses the
    // identities N·L + N·V and 2 + 2 L·V.
    for (row, n) in vector_rows::<T>(&N_ARG) {
        let c = cos_vectors::<T>(round3::<T>(n), round3::<T>(L), round3::<T>(V));
        let expect = classify_all([c.nl, c.nv, c.lv, c.nh_sum, c.h2]);
        t.add(
            &typed::<T>("Cosines::from_vectors(n)"),
            row,
            expect,
            move || {
                let c = shading::Cosines::from_vectors(vec::<T>(n), vec::<T>(L), vec::<T>(V));
                scalars(cosine_fields(c).map(|x| x.to_f64()))
            },
        );
    }
    for (row, x) in scalar_rows::<T>(-1.0, -1.0 - T::EPSILON.to_f64()) {
        let c = cos_dots::<T>(r::<T>(0.8), r::<T>(0.8), r::<T>(x));
        let expect = classify_all([c.nl, c.nv, c.lv, c.nh_sum, c.h2]);
        t.add(
            &typed::<T>("Cosines::from_dots(l_dot_v)"),
            row,
            expect,
            move || {
                let c =
                    shading::Cosines::from_dots(T::from_f64(0.8), T::from_f64(0.8), T::from_f64(x));
                scalars(cosine_fields(c).map(|x| x.to_f64()))
            },
        );
    }
    // orthonormal_pair: precondition unit (not checked); NaN gives NaN.
    for (row, n) in vector_rows::<T>(&N_ARG) {
        let expect = match row {
            Row::Nan => Expect::gives([Check::Nan, Check::Nan]),
            Row::AtLimit | Row::PastLimit => {
                Expect::gives([Check::Length(1.0), Check::Length(1.0)])
            }
            _ => Expect::Unspecified,
        };
        t.add(
            &typed::<T>("Vector3::orthonormal_pair"),
            row,
            expect,
            move || {
                let (a, b) = vec::<T>(n).orthonormal_pair();
                Observed::Gave(vec![Item::V(unvec(a)), Item::V(unvec(b))])
            },
        );
    }
}

// ---------------------------------------------------------------------------
// Frames and angles
// ---------------------------------------------------------------------------

/// A known right-handed orthonormal frame (not built by the crate).
const FT: V3 = [0.8, 0.0, -0.6];
const FB: V3 = [0.0, 1.0, 0.0];
const FN: V3 = [0.6, 0.0, 0.8];

fn frames<T: TestReal>(t: &mut Table) {
    let flat = |v: V3| Expect::gives(v.map(classify));
    let frame = move || Frame {
        t: vec::<T>(FT),
        b: vec::<T>(FB),
        n: vec::<T>(FN),
    };
    let (ft, fb, fnn) = (round3::<T>(FT), round3::<T>(FB), round3::<T>(FN));
    let to_world = move |x: f64, y: f64, z: f64| {
        add::<T>(add::<T>(mul::<T>(ft, x), mul::<T>(fb, y)), mul::<T>(fnn, z))
    };
    // from_normal: checked unit; NaN gives NaN; the limits are unit normals.
    for (row, n) in vector_rows::<T>(&N_ARG) {
        let expect = match row {
            Row::Nan => Expect::gives([Check::Nan, Check::Nan]),
            Row::AtLimit | Row::PastLimit => {
                Expect::gives([Check::Length(1.0), Check::Length(1.0)])
            }
            _ => Expect::debug_assert(Expect::Unspecified),
        };
        t.add(
            &typed::<T>("Frame::from_normal(n)"),
            row,
            expect,
            move || {
                let f = Frame::from_normal(vec::<T>(n));
                Observed::Gave(vec![Item::V(unvec(f.t)), Item::V(unvec(f.b))])
            },
        );
    }
    // to_world and to_local are linear maps of any vector: IEEE arithmetic.
    let local = VecArg {
        base: [0.36, 0.48, 0.8],
        at: [1.0, 0.0, 0.0],
        past: [0.0, 0.0, -1.0],
    };
    for (row, a) in vector_rows::<T>(&local) {
        let ar = round3::<T>(a);
        t.add(
            &typed::<T>("Frame::to_world(local)"),
            row,
            flat(to_world(ar[0], ar[1], ar[2])),
            move || scalars(unvec(frame().to_world(vec::<T>(a)))),
        );
        t.add(
            &typed::<T>("Frame::to_local(v)"),
            row,
            flat([dot::<T>(ar, ft), dot::<T>(ar, fb), dot::<T>(ar, fnn)]),
            move || scalars(unvec(frame().to_local(vec::<T>(a)))),
        );
    }
    // spherical_direction and Frame::direction: any finite angle gives a
    // unit vector; a non-finite one NaN (sin and cos of ±∞).
    let spherical = |theta: f64, phi: f64| {
        let (st, ct) = (r::<T>(theta).sin(), r::<T>(theta).cos());
        let (sp, cp) = (r::<T>(phi).sin(), r::<T>(phi).cos());
        [r::<T>(st * cp), r::<T>(st * sp), r::<T>(ct)]
    };
    let (theta0, phi0) = (0.5, 1.0);
    for (row, x) in scalar_rows::<T>(0.0, -1.0) {
        for (arg, theta, phi) in [("theta", x, phi0), ("phi", theta0, x)] {
            let d = spherical(theta, phi);
            let expect = if d.iter().all(|c| c.is_finite()) {
                Expect::gives([Check::Length(1.0)])
            } else {
                Expect::one(Check::Nan)
            };
            t.add(
                &typed::<T>(&format!("spherical_direction({arg})")),
                row,
                expect.clone(),
                move || {
                    let d: T::Vec3 = spherical_direction(T::from_f64(theta), T::from_f64(phi));
                    Observed::Gave(vec![Item::V(unvec(d))])
                },
            );
            t.add(
                &typed::<T>(&format!("Frame::direction({arg})")),
                row,
                expect,
                move || {
                    let d = frame().direction(T::from_f64(theta), T::from_f64(phi));
                    Observed::Gave(vec![Item::V(unvec(d))])
                },
            );
        }
    }
    // angle_between: acos of the clamped cosine; NaN in gives NaN, anything
    // else a defined angle in [0, π] (the preconditions are not checked).
    for (arg, vector) in [("d", &L_ARG), ("n", &N_ARG)] {
        for (row, a) in vector_rows::<T>(vector) {
            let (d, n) = if arg == "d" { (a, N) } else { (L, a) };
            let c = dot::<T>(round3::<T>(d), round3::<T>(n));
            let expect = Expect::one(classify(r::<T>(c.clamp(-1.0, 1.0).acos())));
            t.add(
                &typed::<T>(&format!("angle_between({arg})")),
                row,
                expect,
                move || scalars([angle_between(vec::<T>(d), vec::<T>(n)).to_f64()]),
            );
        }
    }
}

// ---------------------------------------------------------------------------
// Lights, terms, colours
// ---------------------------------------------------------------------------

fn lights_and_terms<T: TestReal>(t: &mut Table) {
    // Light::new and with_powers store the direction as given; its unit
    // length is checked by debug_assert! only (NaN passes the check).
    for (row, l) in vector_rows::<T>(&L_ARG) {
        let stored = Expect::one(Check::VecApprox(round3::<T>(l))).asserted_if(row.breaks_unit());
        t.add(
            &typed::<T>("Light::new(direction)"),
            row,
            stored.clone(),
            move || Observed::Gave(vec![Item::V(unvec(light::<T>(l).direction()))]),
        );
        t.add(
            &typed::<T>("Light::with_powers(direction)"),
            row,
            stored,
            move || {
                result(
                    Light::<T>::with_powers(vec::<T>(l), T::from_f64(0.8), T::from_f64(1.5)),
                    |light| vec![Item::V(unvec(light.direction()))],
                )
            },
        );
    }
    // Terms::total: the sum, IEEE.
    for (row, x) in scalar_rows::<T>(0.0, -0.1) {
        let expect = Expect::one(classify(r::<T>(r::<T>(r::<T>(x) + 0.5) + 0.25)));
        t.add(
            &typed::<T>("Terms::total(ambient)"),
            row,
            expect,
            move || {
                let terms = Terms {
                    ambient: T::from_f64(x),
                    diffuse: T::from_f64(0.5),
                    specular: T::from_f64(0.25),
                };
                scalars([terms.total().to_f64()])
            },
        );
    }
    // Terms::rgb and SurfaceColor::plastic: colours are used as given.
    let color = VecArg {
        base: [1.0, 0.5, 0.25],
        at: [0.0, 0.0, 0.0],
        past: [-1.0, 0.5, 0.25],
    };
    for (row, c) in vector_rows::<T>(&color) {
        let cr = round3::<T>(c);
        let (a, d, s) = (0.1, 0.5, 0.25);
        let expect =
            Expect::gives((0..3).map(|i| classify(r::<T>(r::<T>(cr[i] * a + cr[i] * d) + s))));
        t.add(
            &typed::<T>("Terms::rgb(SurfaceColor::plastic(color))"),
            row,
            expect,
            move || {
                let terms = Terms {
                    ambient: T::from_f64(a),
                    diffuse: T::from_f64(d),
                    specular: T::from_f64(s),
                };
                scalars(unvec(terms.rgb(&SurfaceColor::plastic(vec::<T>(c)))))
            },
        );
    }
}

// ---------------------------------------------------------------------------
// Constructors: parameters at and past their limits
// ---------------------------------------------------------------------------

/// The documented outcome of a parameter that must be finite and `≥ 0`
/// (`at` 0, `past` the smallest negative value), accepted as given (`−0`
/// included, as `≥ 0`); `extra` checks of the made value follow the stored
/// parameter.
fn non_negative(name: &'static str, x: f64, extra: &[Check]) -> Expect {
    if x.is_finite() && x >= 0.0 {
        let mut checks = vec![Check::Bits(x)];
        checks.extend_from_slice(extra);
        Expect::Gives(checks)
    } else {
        Expect::invalid(name, x)
    }
}

/// The rows of a `≥ 0` parameter: the specials, 0, and just below 0.
fn non_negative_rows<T: TestReal>() -> Vec<(Row, f64)> {
    scalar_rows::<T>(0.0, -T::TINY)
}

/// The rows of a coefficient bounded by an energy limit of 1: the
/// specials, 1, and the next value above 1.
fn unit_bounded_rows<T: TestReal>() -> Vec<(Row, f64)> {
    scalar_rows::<T>(1.0, 1.0 + T::EPSILON.to_f64())
}

fn constructors<T: TestReal>(t: &mut Table) {
    let f = |x: f64| T::from_f64(x);
    // The intensity models, lights and lobes: finite and ≥ 0.
    type Make<T> = fn(T) -> Result<f64, shading::Error>;
    let simple: [(&str, &'static str, Make<T>); 14] = [
        ("Lambert::new(k_d)", "k_d", |x| {
            Lambert::new(x).map(|m| m.k_d().to_f64())
        }),
        ("Lambert::with_ambient(k_a)", "k_a", |x| {
            Lambert::new(T::HALF)?
                .with_ambient(x)
                .map(|m| m.ambient_coefficient().to_f64())
        }),
        ("Phong::new(k_d)", "k_d", |x| {
            Phong::new(x, T::HALF, T::TWO).map(|m| m.k_d().to_f64())
        }),
        ("Phong::new(k_s)", "k_s", |x| {
            Phong::new(T::HALF, x, T::TWO).map(|m| m.k_s().to_f64())
        }),
        ("Phong::new(shininess)", "shininess", |x| {
            Phong::new(T::HALF, T::HALF, x).map(|m| m.shininess().to_f64())
        }),
        ("Phong::with_ambient(k_a)", "k_a", |x| {
            Phong::new(T::HALF, T::HALF, T::TWO)?
                .with_ambient(x)
                .map(|m| m.ambient_coefficient().to_f64())
        }),
        ("BlinnPhong::new(k_s)", "k_s", |x| {
            BlinnPhong::new(T::HALF, x, T::TWO).map(|m| m.k_s().to_f64())
        }),
        ("BlinnPhong::new(shininess)", "shininess", |x| {
            BlinnPhong::new(T::HALF, T::HALF, x).map(|m| m.shininess().to_f64())
        }),
        ("Light::with_powers(diffuse)", "diffuse", |x| {
            Light::with_powers(vec::<T>(L), x, T::ONE).map(|l| l.diffuse().to_f64())
        }),
        ("Light::with_powers(specular)", "specular", |x| {
            Light::with_powers(vec::<T>(L), T::ONE, x).map(|l| l.specular().to_f64())
        }),
        ("PhongLobe::new(exponent)", "exponent", |x| {
            PhongLobe::new(x).map(|l| l.exponent().to_f64())
        }),
        ("BlinnPhongLobe::new(exponent)", "exponent", |x| {
            BlinnPhongLobe::new(x).map(|l| l.exponent().to_f64())
        }),
        ("BatchLights::per_sample(diffuse)", "diffuse", |x| {
            BatchLights::per_sample(Directions::Uniform(vec::<T>(L)), x, T::ONE).map(|_| x.to_f64())
        }),
        ("BatchLights::per_sample(specular)", "specular", |x| {
            BatchLights::per_sample(Directions::Uniform(vec::<T>(L)), T::ONE, x).map(|_| x.to_f64())
        }),
    ];
    for (column, name, make) in simple {
        for (row, x) in non_negative_rows::<T>() {
            t.add(
                &typed::<T>(column),
                row,
                non_negative(name, x, &[]),
                move || result(make(f(x)), |v| vec![Item::S(v)]),
            );
        }
    }
    // exponent_to_roughness: √(2/(n + 2)) of a finite n ≥ 0.
    for (row, x) in non_negative_rows::<T>() {
        let expect = if x.is_finite() && x >= 0.0 {
            Expect::one(Check::Approx(r::<T>((2.0 / (x + 2.0)).sqrt())))
        } else {
            Expect::invalid("exponent", x)
        };
        t.add(
            &typed::<T>("exponent_to_roughness(exponent)"),
            row,
            expect,
            move || result(exponent_to_roughness(f(x)), |a| vec![Item::S(a.to_f64())]),
        );
    }
    // roughness_to_exponent: a ∈ (0, 1] with a finite 2/a² − 2.
    for (row, x) in scalar_rows::<T>(1.0, 1.0 + T::EPSILON.to_f64()) {
        let n = r::<T>(2.0 * (1.0 - x) * (1.0 + x) / (x * x));
        let expect = if x > 0.0 && x <= 1.0 && n.is_finite() {
            Expect::one(Check::Approx(n))
        } else {
            Expect::invalid("roughness", x)
        };
        t.add(
            &typed::<T>("roughness_to_exponent(roughness)"),
            row,
            expect,
            move || result(roughness_to_exponent(f(x)), |n| vec![Item::S(n.to_f64())]),
        );
    }

    // The BRDFs' exponents: finite and ≥ 0, and the BRDF they make finite
    // (at normal incidence and view, where every lobe is at its peak).
    type MakeBrdf<T> = fn(T) -> Result<[f64; 3], shading::Error>;
    fn made<T: TestReal>(b: impl Brdf<T>, param: T) -> [f64; 3] {
        let z = vec::<T>(N);
        [
            param.to_f64(),
            b.albedo_bound().to_f64(),
            b.eval(z, z, z).to_f64(),
        ]
    }
    let exponents: [(&str, MakeBrdf<T>); 3] = [
        ("ModifiedPhongBrdf::new(exponent)", |x| {
            ModifiedPhongBrdf::new(f_(0.3), f_(0.6), x).map(|b| made(b, b.exponent()))
        }),
        ("BlinnPhongBrdf::new(exponent, Exact)", |x| {
            BlinnPhongBrdf::new(f_(0.3), f_(0.6), x, BlinnPhongNormalization::Exact)
                .map(|b| made(b, b.exponent()))
        }),
        ("BlinnPhongBrdf::new(exponent, Popular)", |x| {
            BlinnPhongBrdf::new(f_(0.3), f_(0.6), x, BlinnPhongNormalization::Popular)
                .map(|b| made(b, b.exponent()))
        }),
    ];
    for (column, make) in exponents {
        for (row, x) in non_negative_rows::<T>() {
            // k_d + g(n)·k_s ≤ 0.3 + 1.075·0.6 < 1 at every exponent.
            let expect = non_negative("exponent", x, &[Check::InRange(0.0, 1.0), Check::Finite]);
            t.add(&typed::<T>(column), row, expect, move || {
                result(make(f(x)), |v| v.map(Item::S).to_vec())
            });
        }
    }
    // The popular normalization rescaled at every exponent: must return.
    for (row, x) in non_negative_rows::<T>() {
        let expect = if x.is_finite() && x >= 0.0 {
            Expect::gives([Check::Bits(x), Check::InRange(0.0, 1.0), Check::Finite])
        } else {
            Expect::invalid("exponent", x)
        };
        t.add_guarded(
            &typed::<T>("BlinnPhongBrdf::with_policy(exponent, Popular, Rescale)"),
            row,
            expect,
            move || {
                result(
                    BlinnPhongBrdf::with_policy(
                        f(0.5),
                        f(0.6),
                        f(x),
                        BlinnPhongNormalization::Popular,
                        EnergyPolicy::Rescale,
                    ),
                    |b| made(b, b.exponent()).map(Item::S).to_vec(),
                )
            },
        );
    }

    // The energy-limited coefficients: k_d with k_s = 0, k_s with k_d = 0
    // (the popular normalization at n = 0, where its gain g(0) is 1), so
    // that the limit is exactly 1.
    type MakeK<T> = fn(T, EnergyPolicy) -> Result<[f64; 3], shading::Error>;
    // (BRDF, coefficient, constructor, the reference BRDF of the coefficient)
    type Coefficient<T> = (&'static str, &'static str, MakeK<T>, fn(f64) -> BrdfSpec);
    let coefficients: [Coefficient<T>; 5] = [
        (
            "LambertBrdf",
            "k_d",
            |x, p| LambertBrdf::with_policy(x, p).map(|b| made(b, b.k_d())),
            |x| BrdfSpec {
                kind: BrdfKind::Lambert,
                k_d: x,
                k_s: 0.0,
                n: 0.0,
            },
        ),
        (
            "ModifiedPhongBrdf",
            "k_d",
            |x, p| {
                ModifiedPhongBrdf::with_policy(x, T::ZERO, f_(50.0), p).map(|b| made(b, b.k_d()))
            },
            |x| BrdfSpec {
                kind: BrdfKind::Phong,
                k_d: x,
                k_s: 0.0,
                n: 50.0,
            },
        ),
        (
            "ModifiedPhongBrdf",
            "k_s",
            |x, p| {
                ModifiedPhongBrdf::with_policy(T::ZERO, x, f_(50.0), p).map(|b| made(b, b.k_s()))
            },
            |x| BrdfSpec {
                kind: BrdfKind::Phong,
                k_d: 0.0,
                k_s: x,
                n: 50.0,
            },
        ),
        (
            "BlinnPhongBrdf(Exact)",
            "k_s",
            |x, p| {
                BlinnPhongBrdf::with_policy(T::ZERO, x, f_(50.0), BlinnPhongNormalization::Exact, p)
                    .map(|b| made(b, b.k_s()))
            },
            |x| BrdfSpec {
                kind: BrdfKind::BlinnExact,
                k_d: 0.0,
                k_s: x,
                n: 50.0,
            },
        ),
        (
            "BlinnPhongBrdf(Popular, n = 0)",
            "k_s",
            |x, p| {
                BlinnPhongBrdf::with_policy(
                    T::ZERO,
                    x,
                    T::ZERO,
                    BlinnPhongNormalization::Popular,
                    p,
                )
                .map(|b| made(b, b.k_s()))
            },
            |x| BrdfSpec {
                kind: BrdfKind::BlinnPopular,
                k_d: 0.0,
                k_s: x,
                n: 0.0,
            },
        ),
    ];
    for (brdf, name, make, spec) in coefficients {
        for policy in [
            EnergyPolicy::Reject,
            EnergyPolicy::Rescale,
            EnergyPolicy::Allow,
        ] {
            let column = format!("{brdf}::with_policy({name}, {policy:?})");
            for (row, x) in unit_bounded_rows::<T>() {
                let xt = r::<T>(x);
                // f at normal incidence and view, by the documented formula.
                let z = cos_vectors::<T>(N, N, N);
                let f_at_normal = classify(brdf_ref::<T>(&spec(xt), &z));
                let expect = if !(x.is_finite() && x >= 0.0) {
                    Expect::invalid(name, x)
                } else if xt <= 1.0 {
                    Expect::gives([Check::Bits(x), Check::Exact(xt), f_at_normal])
                } else {
                    match policy {
                        EnergyPolicy::Reject => Expect::Fails(ErrKind::EnergyGain),
                        // One factor so that the bound is exactly at most 1.
                        EnergyPolicy::Rescale => Expect::gives([
                            Check::InRange(0.0, 1.0),
                            Check::InRange(1.0 - 1e-6, 1.0),
                            Check::Finite,
                        ]),
                        _ => Expect::gives([Check::Bits(x), Check::Exact(xt), f_at_normal]),
                    }
                };
                let run = move || result(make(f(x), policy), |v| v.map(Item::S).to_vec());
                if policy == EnergyPolicy::Rescale {
                    // Rescaling loops until the bound is ≤ 1: it must end.
                    t.add_guarded(&typed::<T>(&column), row, expect, run);
                } else {
                    t.add(&typed::<T>(&column), row, expect, run);
                }
            }
        }
    }
}

/// `T::from_f64`, for the function pointers above.
fn f_<T: Real>(x: f64) -> T {
    T::from_f64(x)
}

// ---------------------------------------------------------------------------
// The intensity models, one sample at a time
// ---------------------------------------------------------------------------

/// The models of the matrix, with their reference parameters.
fn specs<T: TestReal>() -> [ModelSpec; 3] {
    let k = |x: f64| r::<T>(x);
    [
        ModelSpec {
            kind: Kind::Lambert,
            k_a: 1.0,
            k_d: k(0.6),
            k_s: 0.0,
            alpha: 0.0,
        },
        ModelSpec {
            kind: Kind::Phong,
            k_a: 1.0,
            k_d: k(0.6),
            k_s: k(0.3),
            alpha: 32.0,
        },
        // α = 100 keeps 2^α (a cosine of 2 from a long vector) finite in f32.
        ModelSpec {
            kind: Kind::BlinnPhong,
            k_a: 1.0,
            k_d: k(0.6),
            k_s: k(0.3),
            alpha: 100.0,
        },
    ]
}

fn lambert<T: TestReal>() -> Lambert<T> {
    Lambert::new(T::from_f64(0.6)).unwrap()
}
fn phong<T: TestReal>() -> Phong<T> {
    Phong::new(T::from_f64(0.6), T::from_f64(0.3), T::from_f64(32.0)).unwrap()
}
fn blinn<T: TestReal>() -> BlinnPhong<T> {
    BlinnPhong::new(T::from_f64(0.6), T::from_f64(0.3), T::from_f64(100.0)).unwrap()
}

fn models_scalar<T: TestReal>(t: &mut Table) {
    let [ls, ps, bs] = specs::<T>();
    let full = T::NAME == "f32";
    model_scalar_family::<T, _>(t, "Lambert", lambert::<T>(), ls, full);
    model_scalar_family::<T, _>(t, "Phong", phong::<T>(), ps, true);
    model_scalar_family::<T, _>(t, "BlinnPhong", blinn::<T>(), bs, full);
}

/// The surface and light colours of `ShadingModel::rgb`.
const C_SURFACE: V3 = [1.0, 0.5, 0.25];
const C_LIGHT: V3 = [1.0, 0.8, 0.6];
const C_LIGHT2: V3 = [0.5, 0.5, 0.5];

/// The reference of `rgb`: `k_a·ambient ⊙ C_a + Σ color ⊙ (C_d·d + C_s·s)`.
fn rgb_reference<T: TestReal>(m: &ModelSpec, ambient: V3, n: V3, v: V3, lights: &[(V3, V3)]) -> V3 {
    let (ca, cd) = (round3::<T>(C_SURFACE), round3::<T>(C_SURFACE));
    let mut rgb = [0.0; 3];
    for i in 0..3 {
        rgb[i] = r::<T>(r::<T>(ambient[i] * ca[i]) * m.k_a);
    }
    for &(l, color) in lights {
        let (d, s) = light_terms::<T>(m, &cos_vectors::<T>(n, l, v), 1.0, 1.0);
        for i in 0..3 {
            let lit = r::<T>(r::<T>(cd[i] * d) + s);
            rgb[i] = r::<T>(rgb[i] + r::<T>(color[i] * lit));
        }
    }
    rgb
}

fn model_scalar_family<T: TestReal, M: ShadingModel<T> + Send + Sync + 'static>(
    t: &mut Table,
    name: &str,
    model: M,
    spec: ModelSpec,
    full: bool,
) {
    let name = typed::<T>(name);
    let (n0, v0, l0, l2) = (
        round3::<T>(N),
        round3::<T>(V),
        round3::<T>(L),
        round3::<T>(L2),
    );
    let a0 = r::<T>(AMBIENT);
    // (ambient, n, v, l) of one cell, and which argument is bad.
    let inputs = |arg: &str| -> Vec<(Row, f64, V3, V3, V3, bool)> {
        match arg {
            "ambient" => scalar_rows::<T>(0.0, -0.1)
                .into_iter()
                .map(|(row, a)| (row, a, N, V, L, false))
                .collect(),
            "n" => vector_rows::<T>(&N_ARG)
                .into_iter()
                .map(|(row, n)| (row, AMBIENT, n, V, L, row.breaks_unit()))
                .collect(),
            "v" => vector_rows::<T>(&V_ARG)
                .into_iter()
                .map(|(row, v)| (row, AMBIENT, N, v, L, row.breaks_unit()))
                .collect(),
            _ => vector_rows::<T>(&L_ARG)
                .into_iter()
                .map(|(row, l)| (row, AMBIENT, N, V, l, row.breaks_unit()))
                .collect(),
        }
    };
    let methods: &[&str] = if full {
        &[
            "terms",
            "intensity",
            "terms_lights",
            "intensity_lights",
            "rgb",
        ]
    } else {
        &["intensity"]
    };
    for &method in methods {
        for arg in ["ambient", "n", "v", "l"] {
            if !full && arg == "ambient" {
                continue;
            }
            let column = format!("{name}::{method}({arg})");
            for (row, a, n, v, l, asserted) in inputs(arg) {
                let (ar, nr, vr, lr) = (r::<T>(a), round3::<T>(n), round3::<T>(v), round3::<T>(l));
                let one = [RefLight::unit(lr)];
                let two = [RefLight::unit(lr), RefLight::unit(l2)];
                let expect = match method {
                    "terms" => allowed_all(|| terms::<T>(&spec, ar, nr, vr, &one).to_vec()),
                    "intensity" => {
                        allowed_all(|| vec![total::<T>(terms::<T>(&spec, ar, nr, vr, &one))])
                    }
                    "terms_lights" => allowed_all(|| terms::<T>(&spec, ar, nr, vr, &two).to_vec()),
                    "intensity_lights" => {
                        allowed_all(|| vec![total::<T>(terms::<T>(&spec, ar, nr, vr, &two))])
                    }
                    _ => {
                        let ambient = [a0, a0, ar];
                        let (c1, c2) = (round3::<T>(C_LIGHT), round3::<T>(C_LIGHT2));
                        allowed_all(|| {
                            rgb_reference::<T>(&spec, ambient, nr, vr, &[(lr, c1), (l2, c2)])
                                .to_vec()
                        })
                    }
                }
                .asserted_if(asserted);
                t.add(&column, row, expect, move || {
                    let (n, v) = (vec::<T>(n), vec::<T>(v));
                    let a = T::from_f64(a);
                    let terms3 = |t: Terms<T>| {
                        scalars([t.ambient, t.diffuse, t.specular].map(|x| x.to_f64()))
                    };
                    match method {
                        "terms" => terms3(model.terms(a, n, v, &light::<T>(l))),
                        "intensity" => scalars([model.intensity(a, n, v, &light::<T>(l)).to_f64()]),
                        "terms_lights" => {
                            terms3(model.terms_lights(a, n, v, &[light::<T>(l), light::<T>(L2)]))
                        }
                        "intensity_lights" => scalars([model
                            .intensity_lights(a, n, v, &[light::<T>(l), light::<T>(L2)])
                            .to_f64()]),
                        _ => {
                            let lights = [
                                ColoredLight {
                                    light: light::<T>(l),
                                    color: vec::<T>(C_LIGHT),
                                },
                                ColoredLight {
                                    light: light::<T>(L2),
                                    color: vec::<T>(C_LIGHT2),
                                },
                            ];
                            let ambient = vec::<T>([AMBIENT, AMBIENT, a.to_f64()]);
                            let colors = SurfaceColor::plastic(vec::<T>(C_SURFACE));
                            scalars(unvec(model.rgb(ambient, n, v, &lights, &colors)))
                        }
                    }
                });
            }
        }
        // No lights at all: the ambient term alone.
        if matches!(method, "terms_lights" | "intensity_lights" | "rgb") {
            let amb = terms::<T>(&spec, a0, n0, v0, &[]);
            let expect = match method {
                "terms_lights" => classify_all(amb),
                "intensity_lights" => Expect::one(classify(total::<T>(amb))),
                _ => classify_all(rgb_reference::<T>(&spec, [a0; 3], n0, v0, &[])),
            };
            t.add(
                &format!("{name}::{method}(lights)"),
                Row::Empty,
                expect,
                move || {
                    let (a, n, v) = (T::from_f64(AMBIENT), vec::<T>(N), vec::<T>(V));
                    match method {
                        "terms_lights" => {
                            let t = model.terms_lights(a, n, v, &[]);
                            scalars([t.ambient, t.diffuse, t.specular].map(|x| x.to_f64()))
                        }
                        "intensity_lights" => {
                            scalars([model.intensity_lights(a, n, v, &[]).to_f64()])
                        }
                        _ => {
                            let colors = SurfaceColor::plastic(vec::<T>(C_SURFACE));
                            scalars(unvec(model.rgb(vec::<T>([AMBIENT; 3]), n, v, &[], &colors)))
                        }
                    }
                },
            );
        }
    }
    let _ = l0;
}

// ---------------------------------------------------------------------------
// The wide types: every model on Vec3x4/8/16 (terms_wide)
// ---------------------------------------------------------------------------

/// The lane index that gets the bad input (the others keep the usual one).
const BAD_LANE: usize = 1;

/// Lanes of `L` from per-lane values.
fn lanes_from<L: Lane>(values: &[f64]) -> L {
    let mut buf = [<L::Scalar as Real>::ZERO; 64];
    for (b, v) in buf.iter_mut().zip(values) {
        *b = <L::Scalar as Real>::from_f64(*v);
    }
    L::load(&buf)
}

/// The lanes of `x`, widened.
/// The five dot products of a `Cosines`, in field order.
fn cosine_fields<T>(c: shading::Cosines<T>) -> [T; 5] {
    [
        c.n_dot_l,
        c.n_dot_v,
        c.l_dot_v,
        c.n_dot_half_sum,
        c.half_sum_len2,
    ]
}

fn lanes_of<L: Lane>(x: L) -> Vec<f64> {
    let mut buf = [<L::Scalar as Real>::ZERO; 64];
    x.store(&mut buf);
    buf[..L::LANES].iter().map(|v| v.to_f64()).collect()
}

/// A wide vector whose lane [`BAD_LANE`] (lane 0 of one lane) is `bad`, the
/// others `base`.
fn wide_vec<L: Lane>(base: V3, bad: V3) -> SoaVec3<L> {
    let k = BAD_LANE.min(L::LANES - 1);
    let comp = |c: usize| -> Vec<f64> {
        (0..L::LANES)
            .map(|i| if i == k { bad[c] } else { base[c] })
            .collect()
    };
    SoaVec3::new(
        lanes_from(&comp(0)),
        lanes_from(&comp(1)),
        lanes_from(&comp(2)),
    )
}

/// Per lane: `bad` at [`BAD_LANE`], `base` elsewhere.
fn per_lane<X: Copy>(lanes: usize, base: X, bad: X) -> Vec<X> {
    let k = BAD_LANE.min(lanes - 1);
    (0..lanes)
        .map(|i| if i == k { bad } else { base })
        .collect()
}

fn models_wide(t: &mut Table) {
    let [ls, ps, bs] = specs::<f32>();
    wide_family::<F32x8, _>(
        t,
        "Lambert::terms_wide",
        "Vec3x8",
        lambert::<f32>(),
        ls,
        PowTier::Accurate,
    );
    wide_family::<F32x8, _>(
        t,
        "Phong::terms_wide",
        "Vec3x8",
        phong::<f32>(),
        ps,
        PowTier::Accurate,
    );
    wide_family::<F32x8, _>(
        t,
        "BlinnPhong::terms_wide",
        "Vec3x8",
        blinn::<f32>(),
        bs,
        PowTier::Accurate,
    );
    wide_family::<F32x8, _>(
        t,
        "Phong::terms_wide[fast]",
        "Vec3x8",
        phong::<f32>(),
        ps,
        PowTier::Fast,
    );
    wide_family::<F32x4, _>(
        t,
        "Phong::terms_wide",
        "Vec3x4",
        phong::<f32>(),
        ps,
        PowTier::Accurate,
    );
    wide_family::<F32x16, _>(
        t,
        "BlinnPhong::terms_wide[fast]",
        "Vec3x16",
        blinn::<f32>(),
        bs,
        PowTier::Fast,
    );
    let [_, ps64, _] = specs::<f64>();
    wide_family::<F64x4, _>(
        t,
        "Phong<f64>::terms_wide",
        "DVec3x4",
        phong::<f64>(),
        ps64,
        PowTier::Accurate,
    );
}

/// `terms_wide` with one bad lane of `n` or `v`, or a bad light or ambient
/// for every lane. No unit check on lanes; the light's is `Light::new`'s.
fn wide_family<L, M>(
    t: &mut Table,
    name: &str,
    wide: &str,
    model: M,
    spec: ModelSpec,
    tier: PowTier,
) where
    L: Lane + 'static,
    L::Scalar: TestReal,
    M: ShadingModel<L::Scalar> + Send + Sync + 'static,
{
    type T<L> = <L as Lane>::Scalar;
    let reference = |a: f64, n: V3, v: V3, l: V3| {
        terms::<T<L>>(
            &spec,
            r::<T<L>>(a),
            round3::<T<L>>(n),
            round3::<T<L>>(v),
            &[RefLight::unit(round3::<T<L>>(l))],
        )
    };
    // Every lane's terms, as [ambient lanes, diffuse lanes, specular lanes].
    let expect_lanes = |per_lane_terms: &dyn Fn() -> Vec<[f64; 3]>| {
        allowed_all(|| {
            let t = per_lane_terms();
            (0..3).flat_map(|k| t.iter().map(move |t| t[k])).collect()
        })
    };
    let run = move |a: f64, n: SoaVec3<L>, v: SoaVec3<L>, l: V3| {
        let terms = model.terms_wide(T::<L>::from_f64(a), n, v, &light::<T<L>>(l), tier);
        scalars(
            [terms.ambient, terms.diffuse, terms.specular]
                .into_iter()
                .flat_map(lanes_of),
        )
    };
    let lanes = L::LANES;
    for (row, n) in vector_rows::<T<L>>(&N_ARG) {
        let expect = expect_lanes(&|| {
            per_lane(
                lanes,
                reference(AMBIENT, N, V, L),
                reference(AMBIENT, n, V, L),
            )
        });
        t.add(&format!("{name}(n: {wide})"), row, expect, move || {
            run(AMBIENT, wide_vec(N, n), SoaVec3::splat(vec::<T<L>>(V)), L)
        });
    }
    for (row, v) in vector_rows::<T<L>>(&V_ARG) {
        let expect = expect_lanes(&|| {
            per_lane(
                lanes,
                reference(AMBIENT, N, V, L),
                reference(AMBIENT, N, v, L),
            )
        });
        t.add(&format!("{name}(v: {wide})"), row, expect, move || {
            run(AMBIENT, SoaVec3::splat(vec::<T<L>>(N)), wide_vec(V, v), L)
        });
    }
    for (row, l) in vector_rows::<T<L>>(&L_ARG) {
        let expect = expect_lanes(&|| vec![reference(AMBIENT, N, V, l); lanes])
            .asserted_if(row.breaks_unit());
        t.add(&format!("{name}(light, {wide})"), row, expect, move || {
            run(
                AMBIENT,
                SoaVec3::splat(vec::<T<L>>(N)),
                SoaVec3::splat(vec::<T<L>>(V)),
                l,
            )
        });
    }
    for (row, a) in scalar_rows::<T<L>>(0.0, -0.1) {
        let expect = expect_lanes(&|| vec![reference(a, N, V, L); lanes]);
        t.add(
            &format!("{name}(ambient, {wide})"),
            row,
            expect,
            move || {
                run(
                    a,
                    SoaVec3::splat(vec::<T<L>>(N)),
                    SoaVec3::splat(vec::<T<L>>(V)),
                    L,
                )
            },
        );
    }
}

// ---------------------------------------------------------------------------
// Lanes: the scalar, portable and paired lane types, and the wide vectors
// ---------------------------------------------------------------------------

fn lanes(t: &mut Table) {
    lane_family::<f32>(t, "f32");
    lane_family::<F32x4>(t, "F32x4");
    lane_family::<F32x8>(t, "F32x8");
    lane_family::<F32x16>(t, "F32x16");
    lane_family::<Pair<F32x4>>(t, "Pair<F32x4>");
    lane_family::<f64>(t, "f64");
    lane_family::<F64x4>(t, "F64x4");
    soa_family::<F32x4>(t, "Vec3x4");
    soa_family::<F32x8>(t, "Vec3x8");
    soa_family::<F32x16>(t, "Vec3x16");
    soa_family::<F64x4>(t, "DVec3x4");
    // from_array / to_array keep every bit, NaN payloads and signed zeros too.
    macro_rules! round_trip {
        ($ty:ident, $name:literal) => {
            for (row, a) in vector_rows::<f32>(&L_ARG) {
                let expect = Expect::one(Check::Flag(true));
                t.add(
                    concat!($name, "::from_array/to_array"),
                    row,
                    expect,
                    move || {
                        let mut vectors = [Vec3::from_array([0.0, 0.6, 0.8]); 16];
                        vectors[BAD_LANE] = vec::<f32>(a);
                        let mut input = [Vec3::ZERO; { <$ty as Lane>::LANES }];
                        input.copy_from_slice(&vectors[..<$ty as Lane>::LANES]);
                        let back = SoaVec3::<$ty>::from_array(input).to_array();
                        let same = back.iter().zip(&input).all(|(b, i)| {
                            b.to_array().map(f32::to_bits) == i.to_array().map(f32::to_bits)
                        });
                        Observed::Gave(vec![Item::B(same)])
                    },
                );
            }
        };
    }
    round_trip!(F32x4, "Vec3x4");
    round_trip!(F32x8, "Vec3x8");
    round_trip!(F32x16, "Vec3x16");
    sin_cos_family::<f32>(t, "sin_cos_turns(u: f32)");
    sin_cos_family::<F32x8>(t, "sin_cos_turns(u: F32x8)");
    sin_cos_family::<f64>(t, "sin_cos_turns(u: f64)");
}

/// One lane method: lane [`BAD_LANE`] gets the row's value, the others
/// `base`; `bad` is the documented outcome of each output at the bad lane,
/// `good` at the others.
fn lane_cells<L: Lane + 'static>(
    t: &mut Table,
    column: &str,
    base: f64,
    rows: Vec<(Row, f64)>,
    good: Vec<Check>,
    bad: impl Fn(Row, f64) -> Vec<Check>,
    call: fn(L) -> Vec<L>,
) where
    L::Scalar: TestReal,
{
    for (row, x) in rows {
        let bad_checks = bad(row, x);
        let checks: Vec<Check> = (0..good.len())
            .flat_map(|j| per_lane(L::LANES, good[j], bad_checks[j]))
            .collect();
        t.add(column, row, Expect::Gives(checks), move || {
            let lanes: L = lanes_from(&per_lane(L::LANES, base, x));
            scalars(call(lanes).into_iter().flat_map(lanes_of))
        });
    }
}

fn lane_family<L: Lane + 'static>(t: &mut Table, name: &str)
where
    L::Scalar: TestReal,
{
    type S<L> = <L as Lane>::Scalar;
    let (max, min_pos) = (S::<L>::MAX, S::<L>::MIN_NORMAL);
    let eps = S::<L>::EPSILON.to_f64();
    let max_exp = f64::from(S::<L>::MAX_EXP);
    let specials = || scalar_rows::<S<L>>(0.0, 0.0)[..7].to_vec();
    let with = |mut rows: Vec<(Row, f64)>, extra: &[(Row, f64)]| {
        rows.extend_from_slice(extra);
        rows
    };
    let col = |m: &str| format!("{name}::{m}");
    let splat = |x: f64| L::splat(S::<L>::from_f64(x));

    // max0: x if x > 0, else +0; NaN stays NaN; −0 stays −0.
    lane_cells::<L>(
        t,
        &col("max0"),
        0.5,
        with(specials(), &[(Row::PastLimit, -1.0)]),
        vec![Check::Exact(0.5)],
        |row, x| {
            vec![match row {
                Row::Nan => Check::Nan,
                Row::PosInf => Check::PosInf,
                Row::NegZero => Check::Bits(-0.0),
                Row::NegInf | Row::PastLimit | Row::PosZero => Check::Bits(0.0),
                _ => Check::Exact(x),
            }]
        },
        |x| vec![x.max0()],
    );
    // at_least(¼): the larger of the two; a NaN self stays NaN.
    lane_cells::<L>(
        t,
        &col("at_least(self)"),
        0.5,
        with(specials(), &[(Row::AtLimit, 0.25), (Row::PastLimit, -1.0)]),
        vec![Check::Exact(0.5)],
        |row, x| {
            vec![match row {
                Row::Nan => Check::Nan,
                Row::PosInf => Check::PosInf,
                Row::Max => Check::Exact(x),
                _ if x > 0.25 => Check::Exact(x),
                _ => Check::Exact(0.25),
            }]
        },
        |x| vec![x.at_least(L::splat(<S<L> as Real>::from_f64(0.25)))],
    );
    // sqrt: IEEE, correctly rounded.
    lane_cells::<L>(
        t,
        &col("sqrt"),
        0.25,
        with(specials(), &[(Row::PastLimit, -1.0)]),
        vec![Check::Exact(0.5)],
        |row, x| {
            vec![match row {
                Row::Nan | Row::NegInf | Row::PastLimit => Check::Nan,
                Row::PosInf => Check::PosInf,
                Row::PosZero | Row::NegZero => Check::Bits(x),
                _ => Check::Approx(x.sqrt()),
            }]
        },
        |x| vec![x.sqrt()],
    );
    // round_int: ties to even for |x| < 2^(p−2); unspecified beyond.
    let edge = 2f64.powi(S::<L>::DIGITS - 2);
    lane_cells::<L>(
        t,
        &col("round_int"),
        2.5,
        with(
            specials(),
            &[(Row::AtLimit, edge - 0.5), (Row::PastLimit, edge + 1.0)],
        ),
        vec![Check::Exact(2.0)],
        move |row, _| {
            vec![match row {
                Row::PosZero | Row::NegZero | Row::Subnormal => Check::Exact(0.0),
                Row::AtLimit => Check::Exact(edge),
                _ => Check::Any,
            }]
        },
        |x| vec![x.round_int()],
    );
    // exponent_mantissa: (e, m), m ∈ [1, 2), for positive normal values only.
    lane_cells::<L>(
        t,
        &col("exponent_mantissa"),
        3.0,
        with(
            specials(),
            &[(Row::AtLimit, min_pos), (Row::PastLimit, min_pos / 2.0)],
        ),
        vec![Check::Exact(1.0), Check::Exact(1.5)],
        move |row, _| match row {
            Row::Max => vec![
                Check::Exact(max_exp - 1.0),
                Check::Exact(max / 2f64.powf(max_exp - 1.0)),
            ],
            Row::AtLimit => vec![Check::Exact(2.0 - max_exp), Check::Exact(1.0)],
            _ => vec![Check::Any, Check::Any],
        },
        |x| {
            let (e, m) = x.exponent_mantissa();
            vec![e, m]
        },
    );
    // frexp_centered: (e, m), m ∈ [√½, √2], for positive finite values,
    // subnormals included.
    lane_cells::<L>(
        t,
        &col("frexp_centered"),
        3.0,
        with(
            specials(),
            &[(Row::AtLimit, min_pos), (Row::PastLimit, -min_pos)],
        ),
        vec![Check::Exact(2.0), Check::Exact(0.75)],
        move |row, _| match row {
            Row::Subnormal => vec![Check::Exact(f64::from(S::<L>::TINY_EXP)), Check::Exact(1.0)],
            Row::Max => vec![
                Check::Exact(max_exp),
                Check::Exact(max / 2f64.powf(max_exp - 1.0) / 2.0),
            ],
            Row::AtLimit => vec![Check::Exact(2.0 - max_exp), Check::Exact(1.0)],
            _ => vec![Check::Any, Check::Any],
        },
        |x| {
            let (e, m) = x.frexp_centered();
            vec![e, m]
        },
    );
    // scale_pow2(1.5, k): exact for integral k with a normal result.
    lane_cells::<L>(
        t,
        &col("scale_pow2(k)"),
        2.0,
        with(
            specials(),
            &[
                (Row::AtLimit, 2.0 - max_exp),
                (Row::PastLimit, 1.0 - max_exp),
            ],
        ),
        vec![Check::Exact(6.0)],
        move |row, x| {
            vec![match row {
                Row::PosZero | Row::NegZero => Check::Exact(1.5),
                Row::AtLimit => Check::Exact(1.5 * 2f64.powf(x)),
                _ => Check::Any,
            }]
        },
        |k| vec![L::splat(S::<L>::from_f64(1.5)).scale_pow2(k)],
    );
    // frexp: (e, m), m ∈ [1, 2), of |x| for every finite nonzero x,
    // subnormals included; (−∞, 1) for ±0, (+∞, 1) for ±∞, NaN e for NaN.
    lane_cells::<L>(
        t,
        &col("frexp"),
        3.0,
        with(
            specials(),
            &[(Row::AtLimit, min_pos), (Row::PastLimit, -min_pos)],
        ),
        vec![Check::Exact(1.0), Check::Exact(1.5)],
        move |row, _| match row {
            Row::Nan => vec![Check::Nan, Check::Any],
            Row::PosInf | Row::NegInf => vec![Check::PosInf, Check::Exact(1.0)],
            Row::PosZero | Row::NegZero => vec![Check::NegInf, Check::Exact(1.0)],
            Row::Subnormal => vec![Check::Exact(f64::from(S::<L>::TINY_EXP)), Check::Exact(1.0)],
            Row::Max => vec![
                Check::Exact(max_exp - 1.0),
                Check::Exact(max / 2f64.powf(max_exp - 1.0)),
            ],
            Row::AtLimit | Row::PastLimit => {
                vec![Check::Exact(2.0 - max_exp), Check::Exact(1.0)]
            }
            _ => vec![Check::Any, Check::Any],
        },
        |x| {
            let (e, m) = x.frexp();
            vec![e, m]
        },
    );
    // scale_pow2_floor(1.5, n) = 1.5·2^⌊n⌋ rounded once: +∞ past the
    // largest value, 0 far below; unspecified for a NaN n.
    lane_cells::<L>(
        t,
        &col("scale_pow2_floor(n)"),
        2.5,
        with(
            specials(),
            &[
                (Row::AtLimit, 2.5 - max_exp),
                (Row::PastLimit, 0.5 - max_exp),
            ],
        ),
        vec![Check::Exact(6.0)],
        move |row, x| {
            vec![match row {
                Row::Nan => Check::Any,
                Row::PosInf | Row::Max => Check::PosInf,
                Row::NegInf => Check::Bits(0.0),
                Row::PosZero | Row::NegZero | Row::Subnormal => Check::Exact(1.5),
                // 1.5·2^(2 − max_exp) is normal, 1.5·2^(−max_exp) subnormal
                // (and exact).
                Row::AtLimit | Row::PastLimit => Check::Exact(1.5 * 2f64.powf(x.floor())),
                _ => Check::Any,
            }]
        },
        |n| vec![L::splat(S::<L>::from_f64(1.5)).scale_pow2_floor(n)],
    );
    // lookup16 of the table 0, 1, …, 15 by the low four bits: every value
    // has bits (NaN 0x…c00…0, ±∞ and ±0 end in 0, the smallest subnormal in
    // 1, MAX in 0xf).
    lane_cells::<L>(
        t,
        &col("lookup16"),
        1.0 + 3.0 * eps,
        specials(),
        vec![Check::Exact(3.0)],
        |row, _| {
            vec![match row {
                Row::Subnormal => Check::Exact(1.0),
                Row::Max => Check::Exact(15.0),
                _ => Check::Exact(0.0),
            }]
        },
        |x| {
            let table: [S<L>; 16] = core::array::from_fn(|i| S::<L>::from_f64(i as f64));
            vec![x.lookup16::<0>(&table)]
        },
    );
    // x^32 in both tiers: the documented special cases; outside [0, 1]
    // the same formula (1 + ε), +∞ beyond the largest finite result;
    // negative x unspecified.
    let pow_x = |row: Row, x: f64| {
        vec![match row {
            Row::Nan => Check::Nan,
            Row::PosInf | Row::Max => Check::PosInf,
            Row::NegInf => Check::Any,
            Row::PosZero | Row::NegZero | Row::Subnormal => Check::Bits(0.0),
            _ => Check::Approx(x.powi(32)),
        }]
    };
    let x_rows = with(
        specials(),
        &[(Row::AtLimit, 1.0), (Row::PastLimit, 1.0 + eps)],
    );
    let half32 = vec![Check::Approx(0.5f64.powi(32))];
    lane_cells::<L>(
        t,
        &col("pow_accurate(x)"),
        0.5,
        x_rows.clone(),
        half32.clone(),
        pow_x,
        |x| vec![x.pow_accurate(<S<L> as Real>::from_f64(32.0))],
    );
    lane_cells::<L>(t, &col("pow_fast(x)"), 0.5, x_rows, half32, pow_x, |x| {
        vec![x.pow_fast(<S<L> as Real>::from_f64(32.0))]
    });
    // 0.5^α for a bad α (every lane): NaN in, NaN out; α = 0 gives 1;
    // α < 0 is outside the domain.
    for tier in ["pow_accurate(alpha)", "pow_fast(alpha)"] {
        let accurate = tier.starts_with("pow_accurate");
        for (row, alpha) in with(specials(), &[(Row::AtLimit, 0.0), (Row::PastLimit, -1.0)]) {
            let check = match row {
                Row::Nan => Check::Nan,
                Row::PosInf | Row::Max => Check::Exact(0.0),
                Row::NegInf | Row::PastLimit => Check::Any,
                Row::Subnormal => Check::Approx(1.0),
                _ => Check::Exact(1.0),
            };
            t.add(
                &col(tier),
                row,
                Expect::gives(vec![check; L::LANES]),
                move || {
                    let x = splat(0.5);
                    let a = S::<L>::from_f64(alpha);
                    scalars(lanes_of(if accurate {
                        x.pow_accurate(a)
                    } else {
                        x.pow_fast(a)
                    }))
                },
            );
        }
    }
    // mul_add(a, 2, ½): IEEE (fused or not, the same here).
    lane_cells::<L>(
        t,
        &col("mul_add(a)"),
        0.25,
        specials(),
        vec![Check::Exact(1.0)],
        |row, _| {
            vec![match row {
                Row::Nan => Check::Nan,
                Row::PosInf | Row::Max => Check::PosInf,
                Row::NegInf => Check::NegInf,
                _ => Check::Approx(0.5),
            }]
        },
        |a| {
            vec![L::mul_add(
                a,
                L::splat(<S<L> as Real>::TWO),
                L::splat(<S<L> as Real>::HALF),
            )]
        },
    );
    // mul_sub(a, 2, −½): IEEE, as mul_add.
    lane_cells::<L>(
        t,
        &col("mul_sub(a)"),
        0.25,
        specials(),
        vec![Check::Exact(1.0)],
        |row, _| {
            vec![match row {
                Row::Nan => Check::Nan,
                Row::PosInf | Row::Max => Check::PosInf,
                Row::NegInf => Check::NegInf,
                _ => Check::Approx(0.5),
            }]
        },
        |a| {
            vec![L::mul_sub(
                a,
                L::splat(<S<L> as Real>::TWO),
                L::splat(-<S<L> as Real>::HALF),
            )]
        },
    );
    // not_lt against ½: true where `self ≥ ½` and where either side is NaN.
    lane_cells::<L>(
        t,
        &col("not_lt(self)"),
        0.75,
        with(specials(), &[(Row::AtLimit, 0.5)]),
        vec![Check::Exact(1.0)],
        |_, x| vec![Check::Exact(if x < 0.5 { 0.0 } else { 1.0 })],
        |x: L| {
            vec![L::select(
                x.not_lt(L::splat(<S<L> as Real>::HALF)),
                L::splat(<S<L> as Real>::ONE),
                L::splat(<S<L> as Real>::ZERO),
            )]
        },
    );
    // le / lt against ½: false if either side is NaN.
    for (m, strict) in [("le", false), ("lt", true)] {
        lane_cells::<L>(
            t,
            &col(&format!("{m}(self)")),
            0.25,
            with(specials(), &[(Row::AtLimit, 0.5)]),
            vec![Check::Exact(1.0)],
            move |row, x| {
                let holds = if strict { x < 0.5 } else { x <= 0.5 };
                let _ = row;
                vec![Check::Exact(if holds { 1.0 } else { 0.0 })]
            },
            if strict {
                |x: L| {
                    let half = L::splat(<S<L> as Real>::HALF);
                    vec![L::select(
                        x.lt(half),
                        L::splat(<S<L> as Real>::ONE),
                        L::splat(<S<L> as Real>::ZERO),
                    )]
                }
            } else {
                |x: L| {
                    let half = L::splat(<S<L> as Real>::HALF);
                    vec![L::select(
                        x.le(half),
                        L::splat(<S<L> as Real>::ONE),
                        L::splat(<S<L> as Real>::ZERO),
                    )]
                }
            },
        );
    }
    // load / store: a slice shorter than LANES loads zeros for the lanes past
    // its end and stores the lanes that fit (documented); any offset works.
    let lanes = L::LANES;
    let count = 64 / std::mem::size_of::<S<L>>();
    t.add(
        &col("load"),
        Row::Empty,
        Expect::one(Check::Flag(true)),
        || {
            Observed::Gave(vec![Item::B(
                lanes_of(L::load(&[])).iter().all(|x| *x == 0.0),
            )])
        },
    );
    t.add(
        &col("load"),
        Row::Unequal,
        Expect::one(Check::Flag(true)),
        move || {
            let short = vec![<S<L> as Real>::ONE; lanes - 1];
            let got = lanes_of(L::load(&short));
            let ok = got.len() == lanes
                && got
                    .iter()
                    .enumerate()
                    .all(|(i, x)| *x == if i + 1 < lanes { 1.0 } else { 0.0 });
            Observed::Gave(vec![Item::B(ok)])
        },
    );
    t.add(
        &col("load"),
        Row::Offsets,
        Expect::one(Check::Flag(true)),
        move || {
            let buf: Vec<S<L>> = (0..count + lanes)
                .map(|i| S::<L>::from_f64(i as f64))
                .collect();
            let ok = (0..count).all(|k| {
                let got = lanes_of(L::load(&buf[k..k + lanes]));
                got.iter().enumerate().all(|(i, g)| *g == (k + i) as f64)
            });
            Observed::Gave(vec![Item::B(ok)])
        },
    );
    // store_stream is store with a hint: the same outcomes.
    for (method, streaming) in [("store", false), ("store_stream", true)] {
        let store = move |x: L, out: &mut [S<L>]| {
            if streaming {
                x.store_stream(out);
                L::stream_fence();
            } else {
                x.store(out);
            }
        };
        t.add(
            &col(method),
            Row::Empty,
            Expect::one(Check::Flag(true)),
            move || {
                store(splat(1.0), &mut []);
                Observed::Gave(vec![Item::B(true)])
            },
        );
        t.add(
            &col(method),
            Row::Unequal,
            Expect::one(Check::Flag(true)),
            move || {
                let mut buf = sentinels::<S<L>>(lanes + 3);
                let values: L = lanes_from(&(0..lanes).map(|i| i as f64).collect::<Vec<_>>());
                store(values, &mut buf[..lanes - 1]);
                let (stored, after) = buf.split_at(lanes - 1);
                let ok = untouched(after)
                    && stored
                        .iter()
                        .enumerate()
                        .all(|(i, s)| s.to_f64() == i as f64);
                Observed::Gave(vec![Item::B(ok)])
            },
        );
        t.add(
            &col(method),
            Row::Offsets,
            Expect::one(Check::Flag(true)),
            move || {
                let ok = (0..count).all(|k| {
                    let mut buf = sentinels::<S<L>>(count + lanes + 1);
                    let values: L = lanes_from(&(0..lanes).map(|i| i as f64).collect::<Vec<_>>());
                    store(values, &mut buf[k..k + lanes]);
                    let (before, rest) = buf.split_at(k);
                    let (stored, after) = rest.split_at(lanes);
                    untouched(before)
                        && untouched(after)
                        && stored
                            .iter()
                            .enumerate()
                            .all(|(i, s)| s.to_f64() == i as f64)
                });
                Observed::Gave(vec![Item::B(ok)])
            },
        );
    }
    // prefetch: never faults, never reads; any offset, also past the end.
    for (row, offset, len) in [
        (Row::Empty, 0, 0),
        (Row::PastLimit, usize::MAX, 4),
        (Row::Offsets, 64, 4),
    ] {
        t.add(&col("prefetch(offset)"), row, Expect::ok(), move || {
            let buf = vec![<S<L> as Real>::ONE; len];
            L::prefetch(&buf, offset);
            L::prefetch(&buf, offset / 2);
            Observed::Gave(vec![])
        });
    }
}

/// The wide vectors' methods, one bad lane: IEEE lane by lane, with the
/// documented formulas (no unit checks on lanes).
fn soa_family<L: Lane + 'static>(t: &mut Table, name: &str)
where
    L::Scalar: TestReal,
{
    type S<L> = <L as Lane>::Scalar;
    let lanes = L::LANES;
    let col = |m: &str| format!("{name}::{m}");
    let per_lane_checks = |base: Vec<f64>, bad: Vec<f64>| -> Expect {
        // Outputs are component-major: all lanes of the first, then the next.
        Expect::gives(
            (0..base.len())
                .flat_map(|j| per_lane(lanes, classify(base[j]), classify(bad[j])))
                .collect::<Vec<_>>(),
        )
    };
    let comps =
        |v: SoaVec3<L>| -> Vec<f64> { [v.x, v.y, v.z].into_iter().flat_map(lanes_of).collect() };
    for (row, n) in vector_rows::<S<L>>(&N_ARG) {
        let nr = round3::<S<L>>(n);
        let l0 = round3::<S<L>>(L);
        t.add(
            &col("dot(self)"),
            row,
            per_lane_checks(vec![dot::<S<L>>(N, l0)], vec![dot::<S<L>>(nr, l0)]),
            move || {
                scalars(lanes_of(
                    wide_vec::<L>(N, n).dot(SoaVec3::splat(vec::<S<L>>(L))),
                ))
            },
        );
        let c = |n: V3| {
            let c = cos_vectors::<S<L>>(n, l0, round3::<S<L>>(V));
            vec![c.nl, c.nv, c.lv, c.nh_sum, c.h2]
        };
        t.add(
            &col("cosines(self = n)"),
            row,
            per_lane_checks(c(N), c(nr)),
            move || {
                let c = wide_vec::<L>(N, n).cosines(
                    SoaVec3::splat(vec::<S<L>>(L)),
                    SoaVec3::splat(vec::<S<L>>(V)),
                );
                scalars(cosine_fields(c).into_iter().flat_map(lanes_of))
            },
        );
        t.add(
            &col("reflect(n)"),
            row,
            per_lane_checks(
                reflect_ref::<S<L>>(l0, N).to_vec(),
                reflect_ref::<S<L>>(l0, nr).to_vec(),
            ),
            move || {
                scalars(comps(
                    SoaVec3::<L>::splat(vec::<S<L>>(L)).reflect(wide_vec::<L>(N, n)),
                ))
            },
        );
    }
    for (row, l) in vector_rows::<S<L>>(&L_ARG) {
        let (lr, l0) = (round3::<S<L>>(l), round3::<S<L>>(L));
        t.add(
            &col("length_squared"),
            row,
            per_lane_checks(vec![dot::<S<L>>(l0, l0)], vec![dot::<S<L>>(lr, lr)]),
            move || scalars(lanes_of(wide_vec::<L>(L, l).length_squared())),
        );
        t.add(
            &col("normalize"),
            row,
            per_lane_checks(
                normalize::<S<L>>(l0).to_vec(),
                normalize::<S<L>>(lr).to_vec(),
            ),
            move || scalars(comps(wide_vec::<L>(L, l).normalize())),
        );
    }
    for (row, v) in vector_rows::<S<L>>(&V_ARG) {
        let (vr, l0, v0) = (round3::<S<L>>(v), round3::<S<L>>(L), round3::<S<L>>(V));
        t.add(
            &col("half_vector(v)"),
            row,
            per_lane_checks(
                normalize::<S<L>>(add::<S<L>>(l0, v0)).to_vec(),
                normalize::<S<L>>(add::<S<L>>(l0, vr)).to_vec(),
            ),
            move || {
                scalars(comps(
                    SoaVec3::<L>::splat(vec::<S<L>>(L)).half_vector(wide_vec::<L>(V, v)),
                ))
            },
        );
    }
    for (row, s) in scalar_rows::<S<L>>(0.0, -1.0) {
        let l0 = round3::<S<L>>(L);
        t.add(
            &col("scale(s)"),
            row,
            per_lane_checks(mul::<S<L>>(l0, 2.0).to_vec(), mul::<S<L>>(l0, s).to_vec()),
            move || {
                let s: L = lanes_from(&per_lane(lanes, 2.0, s));
                scalars(comps(SoaVec3::<L>::splat(vec::<S<L>>(L)).scale(s)))
            },
        );
    }
}

/// `sin_cos_turns`: within 2 ULP for finite |u| < 2^20 (`f32`) / 2^49
/// (`f64`), unspecified beyond, NaN for NaN.
fn sin_cos_family<L: Lane + 'static>(t: &mut Table, column: &str)
where
    L::Scalar: TestReal,
{
    type S<L> = <L as Lane>::Scalar;
    let limit = if S::<L>::NAME == "f32" {
        2f64.powi(20)
    } else {
        2f64.powi(49)
    };
    let below_one = 1.0 - S::<L>::EPSILON.to_f64() / 2.0;
    let turn = |u: f64| {
        let a = std::f64::consts::TAU * u;
        (a.sin(), a.cos())
    };
    let (s0, c0) = turn(0.125);
    let rows = scalar_rows::<S<L>>(below_one, limit);
    lane_cells::<L>(
        t,
        column,
        0.125,
        rows,
        vec![Check::Approx(s0), Check::Approx(c0)],
        move |row, u| match row {
            Row::Nan => vec![Check::Nan, Check::Nan],
            // Beyond the domain (2^20 is its edge): unspecified, ±∞ and NaN
            // included, never a panic.
            Row::PosInf | Row::NegInf | Row::Max | Row::PastLimit => vec![Check::Any, Check::Any],
            _ => {
                let (s, c) = turn(u);
                vec![Check::Approx(s), Check::Approx(c)]
            }
        },
        |u| {
            let (s, c) = sin_cos_turns(u);
            vec![s, c]
        },
    );
}

// ---------------------------------------------------------------------------
// Batches: the intensity models
// ---------------------------------------------------------------------------

/// A batch's directions, owned, in one of the layouts.
#[derive(Clone, Debug)]
enum Dirs {
    Uniform(V3),
    Soa(Vec<V3>),
    Aos(Vec<V3>),
    AosAligned(Vec<V3>),
}

impl Dirs {
    /// Direction `i` (the uniform one for every `i`).
    fn at(&self, i: usize) -> V3 {
        match self {
            Dirs::Uniform(v) => *v,
            Dirs::Soa(v) | Dirs::Aos(v) | Dirs::AosAligned(v) => v[i],
        }
    }
    fn with_layout(layout: &str, base: V3, bad: V3) -> Dirs {
        match layout {
            "Uniform" => Dirs::Uniform(bad),
            "Soa" => Dirs::Soa(per_sample(base, bad)),
            "Aos" => Dirs::Aos(per_sample(base, bad)),
            _ => Dirs::AosAligned(per_sample(base, bad)),
        }
    }
    /// The same directions, `len` of them (the first `len`; or repeated).
    fn resized(&self, len: usize) -> Dirs {
        let resize = |v: &Vec<V3>| (0..len).map(|i| v[i % v.len().max(1)]).collect::<Vec<_>>();
        match self {
            Dirs::Uniform(v) => Dirs::Uniform(*v),
            Dirs::Soa(v) => Dirs::Soa(resize(v)),
            Dirs::Aos(v) => Dirs::Aos(resize(v)),
            Dirs::AosAligned(v) => Dirs::AosAligned(resize(v)),
        }
    }
}

/// The storage behind a [`Directions`]: built in the cell, borrowed by the call.
struct DirStore<T: Real> {
    dirs: Dirs,
    x: Vec<T>,
    y: Vec<T>,
    z: Vec<T>,
    aos: Vec<T::Vec3>,
    aligned: Vec<T::Vec3A>,
}

impl<T: TestReal> DirStore<T> {
    fn new(dirs: &Dirs) -> Self {
        let mut s = DirStore {
            dirs: dirs.clone(),
            x: vec![],
            y: vec![],
            z: vec![],
            aos: vec![],
            aligned: vec![],
        };
        match dirs {
            Dirs::Uniform(_) => {}
            Dirs::Soa(v) => {
                s.x = v.iter().map(|d| T::from_f64(d[0])).collect();
                s.y = v.iter().map(|d| T::from_f64(d[1])).collect();
                s.z = v.iter().map(|d| T::from_f64(d[2])).collect();
            }
            Dirs::Aos(v) => s.aos = v.iter().map(|d| vec::<T>(*d)).collect(),
            Dirs::AosAligned(v) => s.aligned = v.iter().map(|d| veca::<T>(*d)).collect(),
        }
        s
    }
    fn get(&self) -> Directions<'_, T> {
        match &self.dirs {
            Dirs::Uniform(v) => Directions::Uniform(vec::<T>(*v)),
            Dirs::Soa(_) => Directions::Soa(SoaSlices::new(&self.x, &self.y, &self.z).unwrap()),
            Dirs::Aos(_) => Directions::Aos(&self.aos),
            Dirs::AosAligned(_) => Directions::AosAligned(&self.aligned),
        }
    }
}

/// The lights of a batch.
#[derive(Clone, Debug)]
enum LightsIn {
    /// Directional lights (made with `Light::new`, so checked in debug builds).
    Uniform(Vec<V3>),
    /// One light with per-sample directions, powers 1.
    PerSample(Dirs),
}

/// The inputs of one shading batch.
#[derive(Clone, Debug)]
struct Shade {
    ambient: f64,
    normals: Dirs,
    view: Dirs,
    lights: LightsIn,
    /// `out.len()` (`diffuse.len()` for terms).
    len: usize,
    /// `specular.len()` for terms.
    spec_len: usize,
}

impl Shade {
    fn usual() -> Self {
        Shade {
            ambient: AMBIENT,
            normals: Dirs::Soa(vec![N; LEN]),
            view: Dirs::Uniform(V),
            lights: LightsIn::Uniform(vec![L]),
            len: LEN,
            spec_len: LEN,
        }
    }
    /// The per-sample reference `[ambient, diffuse, specular]`.
    fn reference<T: TestReal>(&self, spec: &ModelSpec, i: usize) -> [f64; 3] {
        let lights: Vec<RefLight> = match &self.lights {
            LightsIn::Uniform(ls) => ls.iter().map(|l| RefLight::unit(round3::<T>(*l))).collect(),
            LightsIn::PerSample(d) => vec![RefLight::unit(round3::<T>(d.at(i)))],
        };
        terms::<T>(
            spec,
            r::<T>(self.ambient),
            round3::<T>(self.normals.at(i)),
            round3::<T>(self.view.at(i)),
            &lights,
        )
    }
    /// The documented outcome: per sample the scalar formula (totals, or
    /// the diffuse terms then the specular ones); no unit checks in
    /// batches, but `Light::new`'s for uniform lights.
    fn expect<T: TestReal>(
        &self,
        spec: &ModelSpec,
        terms_out: bool,
        checked_light: bool,
    ) -> Expect {
        allowed_all(|| {
            let per: Vec<[f64; 3]> = (0..self.len)
                .map(|i| self.reference::<T>(spec, i))
                .collect();
            if terms_out {
                (1..3).flat_map(|k| per.iter().map(move |t| t[k])).collect()
            } else {
                per.iter().map(|t| total::<T>(*t)).collect()
            }
        })
        .asserted_if(checked_light)
    }
    /// Runs the batch on the dispatched backend, outputs filled with
    /// sentinels first.
    fn run<T: TestReal, M: ShadingModel<T>>(
        &self,
        model: &M,
        terms_out: bool,
        tier: PowTier,
    ) -> Observed {
        let (normals, view) = (
            DirStore::<T>::new(&self.normals),
            DirStore::<T>::new(&self.view),
        );
        let uniform: Vec<Light<T>>;
        let per: DirStore<T>;
        let lights = match &self.lights {
            LightsIn::Uniform(ls) => {
                uniform = ls.iter().map(|l| light::<T>(*l)).collect();
                BatchLights::uniform(&uniform)
            }
            LightsIn::PerSample(d) => {
                per = DirStore::new(d);
                BatchLights::per_sample(per.get(), T::ONE, T::ONE).unwrap()
            }
        };
        let options = BatchOptions::tier(tier);
        let mut first = sentinels::<T>(self.len);
        if terms_out {
            let mut second = sentinels::<T>(self.spec_len);
            let r = model.terms_batch(
                &normals.get(),
                &view.get(),
                &lights,
                &mut first,
                &mut second,
                options,
            );
            batch_result(r, &[&first, &second])
        } else {
            let a = T::from_f64(self.ambient);
            let r =
                model.intensity_batch(a, &normals.get(), &view.get(), &lights, &mut first, options);
            batch_result(r, &[&first])
        }
    }
}

fn models_batch<T: TestReal>(t: &mut Table) {
    let [ls, ps, bs] = specs::<T>();
    let full = T::NAME == "f32";
    if full {
        shade_family::<T, _>(t, "Lambert", lambert::<T>(), ls, true);
        shade_family::<T, _>(t, "BlinnPhong", blinn::<T>(), bs, true);
    }
    shade_family::<T, _>(t, "Phong", phong::<T>(), ps, full);
}

/// `intensity_batch` and `terms_batch` of one model, every argument.
fn shade_family<T: TestReal, M: ShadingModel<T> + Send + Sync + 'static>(
    t: &mut Table,
    name: &str,
    model: M,
    spec: ModelSpec,
    full: bool,
) {
    let name = typed::<T>(name);
    let cell = |t: &mut Table, column: &str, row: Row, s: Shade, terms_out: bool, tier: PowTier| {
        let checked_light = matches!(&s.lights, LightsIn::Uniform(ls) if ls.iter().any(|l| {
            let lr = round3::<T>(*l);
            let len2 = dot::<T>(lr, lr);
            !len2.is_nan() && (len2 - 1.0).abs() > 1e-3
        }));
        // Blinn-Phong's fast tier has its own quotient (`Lane::div_fast`):
        // AVX-512's `f32` lanes refine a reciprocal estimate.
        let fast = tier == PowTier::Fast;
        let estimate = fast && T::NAME == "f32" && Backend::active() == Backend::Avx512;
        let expect = with_fast_quotient(fast, estimate, || {
            s.expect::<T>(&spec, terms_out, checked_light)
        });
        t.add(column, row, expect, move || {
            s.run::<T, M>(&model, terms_out, tier)
        });
    };
    for (method, terms_out) in [("intensity_batch", false), ("terms_batch", true)] {
        if terms_out && !full {
            continue;
        }
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let fast = tier == PowTier::Fast;
            let suffix = if fast { "[fast]" } else { "" };
            let column = |arg: &str| format!("{name}::{method}{suffix}({arg})");
            // Per-sample normals in each layout; uniform normals.
            let layouts: &[&str] = match (full && !fast && !terms_out, full) {
                (true, _) => &["Soa", "Aos", "AosAligned", "Uniform"],
                (false, true) => &["Soa"],
                _ => &["Soa"],
            };
            for &layout in layouts {
                for (row, n) in vector_rows::<T>(&N_ARG) {
                    let s = Shade {
                        normals: Dirs::with_layout(layout, N, n),
                        ..Shade::usual()
                    };
                    cell(
                        t,
                        &column(&format!("normals: {layout}")),
                        row,
                        s,
                        terms_out,
                        tier,
                    );
                }
            }
            // View directions per sample and uniform.
            for layout in ["Soa", "Uniform"] {
                if (fast || terms_out) && layout == "Uniform" {
                    continue;
                }
                for (row, v) in vector_rows::<T>(&V_ARG) {
                    let s = Shade {
                        view: Dirs::with_layout(layout, V, v),
                        ..Shade::usual()
                    };
                    cell(
                        t,
                        &column(&format!("view: {layout}")),
                        row,
                        s,
                        terms_out,
                        tier,
                    );
                }
            }
            // A per-sample light; one and two directional lights.
            for (row, l) in vector_rows::<T>(&L_ARG) {
                let s = Shade {
                    lights: LightsIn::PerSample(Dirs::Soa(per_sample(L, l))),
                    ..Shade::usual()
                };
                cell(
                    t,
                    &column("lights: per_sample Soa"),
                    row,
                    s,
                    terms_out,
                    tier,
                );
                if !fast && !terms_out {
                    let s = Shade {
                        lights: LightsIn::Uniform(vec![l]),
                        ..Shade::usual()
                    };
                    cell(t, &column("lights: uniform [l]"), row, s, terms_out, tier);
                    let s = Shade {
                        lights: LightsIn::Uniform(vec![l, L2]),
                        ..Shade::usual()
                    };
                    cell(
                        t,
                        &column("lights: uniform [l, L2]"),
                        row,
                        s,
                        terms_out,
                        tier,
                    );
                }
            }
            if fast {
                continue;
            }
            // No lights: the ambient term alone.
            let s = Shade {
                lights: LightsIn::Uniform(vec![]),
                ..Shade::usual()
            };
            cell(
                t,
                &column("lights: uniform []"),
                Row::Empty,
                s,
                terms_out,
                tier,
            );
            if !terms_out {
                for (row, a) in scalar_rows::<T>(0.0, -0.1) {
                    let s = Shade {
                        ambient: a,
                        ..Shade::usual()
                    };
                    cell(t, &column("ambient"), row, s, terms_out, tier);
                }
            }
            // Empty batches; unequal lengths (nothing written); offsets.
            let soa = column("normals: Soa");
            let empty = Shade {
                normals: Dirs::Soa(vec![]),
                view: Dirs::Soa(vec![]),
                lights: LightsIn::PerSample(Dirs::Soa(vec![])),
                len: 0,
                spec_len: 0,
                ..Shade::usual()
            };
            t.add(&soa, Row::Empty, Expect::ok(), move || {
                empty.run::<T, M>(&model, terms_out, tier)
            });
            let short = Shade {
                normals: Dirs::Soa(vec![N; LEN - 1]),
                ..Shade::usual()
            };
            t.add(
                &soa,
                Row::Unequal,
                Expect::mismatch("normals", LEN - 1, LEN),
                move || short.run::<T, M>(&model, terms_out, tier),
            );
            for layout in ["Aos", "AosAligned"] {
                if !full || terms_out {
                    continue;
                }
                let mut s = Shade::usual();
                s.normals = Dirs::with_layout(layout, N, N).resized(LEN + 1);
                t.add(
                    &column(&format!("normals: {layout}")),
                    Row::Unequal,
                    Expect::mismatch("normals", LEN + 1, LEN),
                    move || s.run::<T, M>(&model, terms_out, tier),
                );
            }
            let long_view = Shade {
                view: Dirs::Soa(vec![V; LEN + 3]),
                ..Shade::usual()
            };
            t.add(
                &column("view: Soa"),
                Row::Unequal,
                Expect::mismatch("view", LEN + 3, LEN),
                move || long_view.run::<T, M>(&model, terms_out, tier),
            );
            let short_lights = Shade {
                lights: LightsIn::PerSample(Dirs::Soa(vec![L; 1])),
                ..Shade::usual()
            };
            t.add(
                &column("lights: per_sample Soa"),
                Row::Unequal,
                Expect::mismatch("lights", 1, LEN),
                move || short_lights.run::<T, M>(&model, terms_out, tier),
            );
            if terms_out {
                let s = Shade {
                    spec_len: LEN - 2,
                    ..Shade::usual()
                };
                t.add(
                    &column("specular"),
                    Row::Unequal,
                    Expect::mismatch("specular", LEN - 2, LEN),
                    move || s.run::<T, M>(&model, terms_out, tier),
                );
            }
            // Sub-slices at every offset: the same values as the formula,
            // the same bits at every offset, nothing written around them.
            let usual = Shade::usual();
            let mut checks = vec![Check::Flag(true), Check::Flag(true)];
            checks.extend(allowed(|| {
                let per: Vec<[f64; 3]> = (0..LEN).map(|i| usual.reference::<T>(&spec, i)).collect();
                if terms_out {
                    (1..3).flat_map(|k| per.iter().map(move |t| t[k])).collect()
                } else {
                    per.iter().map(|t| total::<T>(*t)).collect()
                }
            }));
            t.add(&soa, Row::Offsets, Expect::Gives(checks), move || {
                shade_offsets::<T, M>(&model, terms_out)
            });
        }
    }
}

/// The sub-slices `k..k + LEN` of three component buffers, as directions.
fn soa_at<T: Real>(c: &[Vec<T>; 3], k: usize) -> Directions<'_, T> {
    Directions::Soa(
        SoaSlices::new(&c[0][k..k + LEN], &c[1][k..k + LEN], &c[2][k..k + LEN]).unwrap(),
    )
}

/// The usual batch with every slice (normals, view, per-sample light, the
/// outputs) a sub-slice at offsets covering 0..64 bytes: the inputs at
/// offset `k`, the outputs at `(k + 5) mod count`.
fn shade_offsets<T: TestReal, M: ShadingModel<T>>(model: &M, terms_out: bool) -> Observed {
    let count = 64 / std::mem::size_of::<T>();
    let padded = |v: V3| -> [Vec<T>; 3] {
        [0, 1, 2].map(|c| (0..LEN + count).map(|_| T::from_f64(v[c])).collect())
    };
    let (n, v, l) = (padded(N), padded(V), padded(L));
    let mut first_bits: Option<Vec<u64>> = None;
    let (mut same, mut clean) = (true, true);
    let mut values = vec![];
    for k in 0..count {
        let o = (k + 5) % count;
        let sub = |c| soa_at::<T>(c, k);
        let lights = BatchLights::per_sample(sub(&l), T::ONE, T::ONE).unwrap();
        let mut a = sentinels::<T>(LEN + count);
        let mut b = sentinels::<T>(LEN + count);
        let options = BatchOptions::default();
        let r = if terms_out {
            model.terms_batch(
                &sub(&n),
                &sub(&v),
                &lights,
                &mut a[o..o + LEN],
                &mut b[o..o + LEN],
                options,
            )
        } else {
            model.intensity_batch(
                T::from_f64(AMBIENT),
                &sub(&n),
                &sub(&v),
                &lights,
                &mut a[o..o + LEN],
                options,
            )
        };
        if let Err(error) = r {
            return Observed::Failed {
                error,
                untouched: false,
            };
        }
        clean &= untouched(&a[..o]) && untouched(&a[o + LEN..]);
        clean &= untouched(&b[..o]) && untouched(&b[o + LEN..]);
        let mut out: Vec<T> = a[o..o + LEN].to_vec();
        if terms_out {
            out.extend_from_slice(&b[o..o + LEN]);
        } else {
            clean &= untouched(&b);
        }
        let bits: Vec<u64> = out.iter().map(|x| x.bits()).collect();
        match &first_bits {
            None => {
                values = out.iter().map(|x| x.to_f64()).collect();
                first_bits = Some(bits);
            }
            Some(f) => same &= *f == bits,
        }
    }
    let mut items = vec![Item::B(same), Item::B(clean)];
    items.extend(values.into_iter().map(Item::S));
    Observed::Gave(items)
}

// ---------------------------------------------------------------------------
// The BRDFs: one sample, and batches
// ---------------------------------------------------------------------------

/// The BRDFs of the matrix and their reference parameters.
#[derive(Clone, Copy, Debug)]
enum AnyBrdf<T: Real> {
    Lambert(LambertBrdf<T>),
    Phong(ModifiedPhongBrdf<T>),
    Blinn(BlinnPhongBrdf<T>),
}

/// Runs `$body` with `$b` bound to the concrete BRDF.
macro_rules! with_brdf {
    ($any:expr, |$b:ident| $body:expr) => {
        match $any {
            AnyBrdf::Lambert($b) => $body,
            AnyBrdf::Phong($b) => $body,
            AnyBrdf::Blinn($b) => $body,
        }
    };
}

fn brdfs<T: TestReal>() -> [(&'static str, AnyBrdf<T>, BrdfSpec); 4] {
    let k = |x: f64| T::from_f64(x);
    let spec = |kind, k_d: f64, k_s: f64, n| BrdfSpec {
        kind,
        k_d: r::<T>(k_d),
        k_s: r::<T>(k_s),
        n,
    };
    [
        (
            "LambertBrdf",
            AnyBrdf::Lambert(LambertBrdf::new(k(0.8)).unwrap()),
            spec(BrdfKind::Lambert, 0.8, 0.0, 0.0),
        ),
        (
            "ModifiedPhongBrdf",
            AnyBrdf::Phong(ModifiedPhongBrdf::new(k(0.3), k(0.6), k(50.0)).unwrap()),
            spec(BrdfKind::Phong, 0.3, 0.6, 50.0),
        ),
        (
            "BlinnPhongBrdf(Exact)",
            AnyBrdf::Blinn(
                BlinnPhongBrdf::new(k(0.3), k(0.6), k(50.0), BlinnPhongNormalization::Exact)
                    .unwrap(),
            ),
            spec(BrdfKind::BlinnExact, 0.3, 0.6, 50.0),
        ),
        (
            "BlinnPhongBrdf(Popular)",
            AnyBrdf::Blinn(
                BlinnPhongBrdf::new(k(0.3), k(0.6), k(50.0), BlinnPhongNormalization::Popular)
                    .unwrap(),
            ),
            spec(BrdfKind::BlinnPopular, 0.3, 0.6, 50.0),
        ),
    ]
}

fn brdfs_scalar<T: TestReal>(t: &mut Table) {
    let all = brdfs::<T>();
    let chosen: &[_] = if T::NAME == "f32" { &all } else { &all[1..2] };
    for &(name, any, spec) in chosen {
        let name = typed::<T>(name);
        // eval and eval_times_cos: n, l, v checked unit.
        for (arg, vector) in [("n", &N_ARG), ("l", &L_ARG), ("v", &V_ARG)] {
            for (row, x) in vector_rows::<T>(vector) {
                let (n, l, v) = match arg {
                    "n" => (x, L, V),
                    "l" => (N, x, V),
                    _ => (N, L, x),
                };
                let c = cos_vectors::<T>(round3::<T>(n), round3::<T>(l), round3::<T>(v));
                let asserted = row.breaks_unit();
                t.add(
                    &format!("{name}::eval({arg})"),
                    row,
                    allowed_all(|| vec![brdf_ref::<T>(&spec, &c)]).asserted_if(asserted),
                    move || {
                        let (n, l, v) = (vec::<T>(n), vec::<T>(l), vec::<T>(v));
                        scalars([with_brdf!(any, |b| b.eval(n, l, v)).to_f64()])
                    },
                );
                t.add(
                    &format!("{name}::eval_times_cos({arg})"),
                    row,
                    allowed_all(|| vec![brdf_times_cos_ref::<T>(&spec, &c)]).asserted_if(asserted),
                    move || {
                        let (n, l, v) = (vec::<T>(n), vec::<T>(l), vec::<T>(v));
                        scalars([with_brdf!(any, |b| b.eval_times_cos(n, l, v)).to_f64()])
                    },
                );
            }
        }
        // eval_cosines: the cosines as given (no check), identities for N·H.
        let base = [0.8, 0.8, 0.28];
        for (k, arg) in ["n_dot_l", "n_dot_v", "l_dot_v"].into_iter().enumerate() {
            let (at, past) = if k == 2 {
                (-1.0, -1.0 - T::EPSILON.to_f64())
            } else {
                (0.0, -0.5)
            };
            for (row, x) in scalar_rows::<T>(at, past) {
                let mut c = base.map(r::<T>);
                c[k] = r::<T>(x);
                let expect =
                    allowed_all(|| vec![brdf_ref::<T>(&spec, &cos_dots::<T>(c[0], c[1], c[2]))]);
                t.add(
                    &format!("{name}::eval_cosines({arg})"),
                    row,
                    expect,
                    move || {
                        let [a, b, d] = c.map(T::from_f64);
                        scalars([with_brdf!(any, |brdf| brdf.eval_cosines(a, b, d)).to_f64()])
                    },
                );
            }
        }
    }
}

/// The inputs of one BRDF batch.
#[derive(Clone, Debug)]
struct Eval {
    normals: Dirs,
    lights: Dirs,
    view: Dirs,
    cosine: CosineFactor,
    len: usize,
}

impl Eval {
    fn usual() -> Self {
        Eval {
            normals: Dirs::Soa(vec![N; LEN]),
            lights: Dirs::Uniform(L),
            view: Dirs::Uniform(V),
            cosine: CosineFactor::Excluded,
            len: LEN,
        }
    }
    fn reference<T: TestReal>(&self, spec: &BrdfSpec, i: usize) -> f64 {
        let c = cos_vectors::<T>(
            round3::<T>(self.normals.at(i)),
            round3::<T>(self.lights.at(i)),
            round3::<T>(self.view.at(i)),
        );
        match self.cosine {
            CosineFactor::Excluded => brdf_ref::<T>(spec, &c),
            CosineFactor::Included => brdf_times_cos_ref::<T>(spec, &c),
        }
    }
    fn expect<T: TestReal>(&self, spec: &BrdfSpec) -> Expect {
        allowed_all(|| {
            (0..self.len)
                .map(|i| self.reference::<T>(spec, i))
                .collect()
        })
    }
    fn run<T: TestReal>(&self, any: AnyBrdf<T>, tier: PowTier) -> Observed {
        let (n, l, v) = (
            DirStore::<T>::new(&self.normals),
            DirStore::<T>::new(&self.lights),
            DirStore::<T>::new(&self.view),
        );
        let mut out = sentinels::<T>(self.len);
        let options = BatchOptions::tier(tier);
        let r = with_brdf!(any, |b| b.eval_batch(
            &n.get(),
            &l.get(),
            &v.get(),
            self.cosine,
            &mut out,
            options
        ));
        batch_result(r, &[&out])
    }
}

fn brdfs_batch<T: TestReal>(t: &mut Table) {
    let all = brdfs::<T>();
    let full = T::NAME == "f32";
    let chosen: &[_] = if full { &all } else { &all[1..2] };
    for &(name, any, spec) in chosen {
        let name = typed::<T>(name);
        let mut cell = |column: String, row: Row, e: Eval, tier: PowTier| {
            t.add(&column, row, e.expect::<T>(&spec), move || {
                e.run::<T>(any, tier)
            });
        };
        let layouts: &[&str] = if full {
            &["Soa", "Uniform", "Aos"]
        } else {
            &["Soa"]
        };
        for &layout in layouts {
            for (row, n) in vector_rows::<T>(&N_ARG) {
                let e = Eval {
                    normals: Dirs::with_layout(layout, N, n),
                    ..Eval::usual()
                };
                cell(
                    format!("{name}::eval_batch(normals: {layout})"),
                    row,
                    e,
                    PowTier::Accurate,
                );
            }
        }
        for (row, n) in vector_rows::<T>(&N_ARG) {
            let e = Eval {
                normals: Dirs::Soa(per_sample(N, n)),
                ..Eval::usual()
            };
            cell(
                format!("{name}::eval_batch[fast](normals: Soa)"),
                row,
                e,
                PowTier::Fast,
            );
        }
        let layouts: &[&str] = if full { &["Soa", "Uniform"] } else { &["Soa"] };
        for &layout in layouts {
            for (row, l) in vector_rows::<T>(&L_ARG) {
                let e = Eval {
                    lights: Dirs::with_layout(layout, L, l),
                    ..Eval::usual()
                };
                cell(
                    format!("{name}::eval_batch(lights: {layout})"),
                    row,
                    e,
                    PowTier::Accurate,
                );
            }
            for (row, v) in vector_rows::<T>(&V_ARG) {
                let e = Eval {
                    view: Dirs::with_layout(layout, V, v),
                    ..Eval::usual()
                };
                cell(
                    format!("{name}::eval_batch(view: {layout})"),
                    row,
                    e,
                    PowTier::Accurate,
                );
            }
        }
        for (row, l) in vector_rows::<T>(&L_ARG) {
            let e = Eval {
                lights: Dirs::Soa(per_sample(L, l)),
                cosine: CosineFactor::Included,
                ..Eval::usual()
            };
            cell(
                format!("{name}::eval_batch(lights: Soa, Included)"),
                row,
                e,
                PowTier::Accurate,
            );
        }
        // Empty; unequal (nothing written); every offset.
        let soa = format!("{name}::eval_batch(normals: Soa)");
        let empty = Eval {
            normals: Dirs::Soa(vec![]),
            lights: Dirs::Soa(vec![]),
            view: Dirs::Soa(vec![]),
            len: 0,
            ..Eval::usual()
        };
        t.add(&soa, Row::Empty, Expect::ok(), move || {
            empty.run::<T>(any, PowTier::Accurate)
        });
        for (column, arg, e) in [
            (
                soa.clone(),
                "normals",
                Eval {
                    normals: Dirs::Soa(vec![N; LEN - 1]),
                    ..Eval::usual()
                },
            ),
            (
                format!("{name}::eval_batch(lights: Soa)"),
                "lights",
                Eval {
                    lights: Dirs::Soa(vec![L; LEN + 1]),
                    ..Eval::usual()
                },
            ),
            (
                format!("{name}::eval_batch(view: Soa)"),
                "view",
                Eval {
                    view: Dirs::Soa(vec![V; 2]),
                    ..Eval::usual()
                },
            ),
        ] {
            let len = match arg {
                "normals" => LEN - 1,
                "lights" => LEN + 1,
                _ => 2,
            };
            t.add(
                &column,
                Row::Unequal,
                Expect::mismatch(arg, len, LEN),
                move || e.run::<T>(any, PowTier::Accurate),
            );
        }
        let usual = Eval::usual();
        let mut checks = vec![Check::Flag(true), Check::Flag(true)];
        checks.extend(allowed(|| {
            (0..LEN).map(|i| usual.reference::<T>(&spec, i)).collect()
        }));
        t.add(&soa, Row::Offsets, Expect::Gives(checks), move || {
            eval_offsets::<T>(any)
        });
    }
}

/// The usual BRDF batch with sub-slices at offsets covering 0..64 bytes
/// (see [`shade_offsets`]).
fn eval_offsets<T: TestReal>(any: AnyBrdf<T>) -> Observed {
    let count = 64 / std::mem::size_of::<T>();
    let padded = |v: V3| -> [Vec<T>; 3] { [0, 1, 2].map(|c| vec![T::from_f64(v[c]); LEN + count]) };
    let (n, l, v) = (padded(N), padded(L), padded(V));
    let (mut same, mut clean) = (true, true);
    let mut first: Option<Vec<T>> = None;
    for k in 0..count {
        let o = (k + 5) % count;
        let sub = |c| soa_at::<T>(c, k);
        let mut out = sentinels::<T>(LEN + count);
        let r = with_brdf!(any, |b| b.eval_batch(
            &sub(&n),
            &sub(&l),
            &sub(&v),
            CosineFactor::Excluded,
            &mut out[o..o + LEN],
            BatchOptions::default()
        ));
        if let Err(error) = r {
            return Observed::Failed {
                error,
                untouched: false,
            };
        }
        clean &= untouched(&out[..o]) && untouched(&out[o + LEN..]);
        let got = out[o..o + LEN].to_vec();
        match &first {
            None => first = Some(got),
            Some(f) => same &= f.iter().zip(&got).all(|(a, b)| a.bits() == b.bits()),
        }
    }
    let mut items = vec![Item::B(same), Item::B(clean)];
    items.extend(
        first
            .unwrap_or_default()
            .iter()
            .map(|x| Item::S(x.to_f64())),
    );
    Observed::Gave(items)
}

// ---------------------------------------------------------------------------
// Sampling
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
enum AnyLobe<T: Real> {
    Cosine,
    Phong(PhongLobe<T>),
    Blinn(BlinnPhongLobe<T>),
}

macro_rules! with_lobe {
    ($any:expr, |$b:ident| $body:expr) => {
        match $any {
            AnyLobe::Cosine => {
                let $b = CosineLobe;
                $body
            }
            AnyLobe::Phong($b) => $body,
            AnyLobe::Blinn($b) => $body,
        }
    };
}

/// A lobe sample as an item (no weight), with `N·L` for the given `n`.
fn lobe_item<T: TestReal>(s: Option<shading::sampling::LobeSample<T::Vec3>>, n: V3) -> Item {
    match s {
        None => Item::Nothing,
        Some(s) => {
            let l = unvec(s.l);
            Item::Sample {
                l,
                pdf: s.pdf.to_f64(),
                weight: None,
                n_dot_l: l[0] * n[0] + l[1] * n[1] + l[2] * n[2],
            }
        }
    }
}

fn brdf_item<T: TestReal>(s: Option<shading::sampling::BrdfSample<T>>, n: V3) -> Item {
    match s {
        None => Item::Nothing,
        Some(s) => {
            let l = unvec(s.l);
            Item::Sample {
                l,
                pdf: s.pdf.to_f64(),
                weight: Some(s.weight.to_f64()),
                n_dot_l: l[0] * n[0] + l[1] * n[1] + l[2] * n[2],
            }
        }
    }
}

fn u_item<T: Real>(u: Option<[T; 2]>) -> Item {
    u.map_or(Item::Nothing, |u| Item::U(u.map(|x| x.to_f64())))
}

/// The outcome of a sampler for a bad `u₁` or `u₂` (the other usual):
/// NaN gives no sample; `[0, 1)` a sample (for `u₁` near 1 only the
/// cosine lobe is sure to stay above the surface); outside, unspecified
/// beyond the structural guarantee.
fn u_outcome(row: Row, first: bool, always_above: bool) -> Check {
    match row {
        Row::Nan => Check::NoSample,
        Row::PosZero | Row::NegZero | Row::Subnormal => Check::Sample,
        Row::AtLimit if !first || always_above => Check::Sample,
        _ => Check::SampleOrNone,
    }
}

fn sampling<T: TestReal>(t: &mut Table) {
    use std::f64::consts::PI;
    let k = |x: f64| T::from_f64(x);
    let full = T::NAME == "f32";
    let u = [k(U[0]), k(U[1])];
    // The lobes' densities at the mirror direction SR of SV about N.
    let lobes = [
        ("CosineLobe", AnyLobe::<T>::Cosine, 0.8 / PI),
        (
            "PhongLobe",
            AnyLobe::Phong(PhongLobe::new(k(50.0)).unwrap()),
            51.0 / (2.0 * PI),
        ),
        (
            "BlinnPhongLobe",
            AnyLobe::Blinn(BlinnPhongLobe::new(k(50.0)).unwrap()),
            52.0 / (2.0 * PI) / 3.2,
        ),
    ];
    let chosen: &[_] = if full { &lobes } else { &lobes[1..2] };
    for &(name, lobe, density) in chosen {
        let name = typed::<T>(name);
        let cosine = matches!(lobe, AnyLobe::Cosine);
        // sample(n, v, u)
        for (row, n) in vector_rows::<T>(&N_ARG) {
            let expect = match row {
                Row::Nan => Expect::one(Check::NoSample),
                _ if row.breaks_unit() => Expect::debug_assert(Expect::one(Check::SampleOrNone)),
                // On or below the horizon of V: no sample, but for the cosine lobe.
                _ if cosine => Expect::one(Check::Sample),
                _ => Expect::one(Check::NoSample),
            };
            t.add(&format!("{name}::sample(n)"), row, expect, move || {
                let s = with_lobe!(lobe, |l| l.sample(vec::<T>(n), vec::<T>(SV), u));
                Observed::Gave(vec![lobe_item::<T>(s, n)])
            });
        }
        for (row, v) in vector_rows::<T>(&SV_ARG) {
            // The cosine lobe ignores V (and does not check it).
            let expect = if cosine {
                Expect::one(Check::Sample)
            } else {
                match row {
                    Row::Nan => Expect::one(Check::NoSample),
                    _ if row.breaks_unit() => {
                        Expect::debug_assert(Expect::one(Check::SampleOrNone))
                    }
                    _ => Expect::one(Check::NoSample),
                }
            };
            t.add(&format!("{name}::sample(v)"), row, expect, move || {
                let s = with_lobe!(lobe, |l| l.sample(vec::<T>(N), vec::<T>(v), u));
                Observed::Gave(vec![lobe_item::<T>(s, N)])
            });
        }
        for (j, arg) in ["u1", "u2"].into_iter().enumerate() {
            for (row, x) in scalar_rows::<T>(1.0 - T::EPSILON.to_f64() / 2.0, 1.0) {
                let expect = Expect::one(u_outcome(row, j == 0, cosine));
                t.add(&format!("{name}::sample({arg})"), row, expect, move || {
                    let mut uu = u;
                    uu[j] = k(x);
                    let s = with_lobe!(lobe, |l| l.sample(vec::<T>(N), vec::<T>(SV), uu));
                    Observed::Gave(vec![lobe_item::<T>(s, N)])
                });
            }
        }
        // pdf(n, v, l) at l = R: NaN gives NaN; 0 where the sampler never
        // returns l; n and l checked unit, and v where the density uses it.
        for (arg, vector) in [("n", &N_ARG), ("v", &SV_ARG), ("l", &SR_ARG)] {
            for (row, x) in vector_rows::<T>(vector) {
                let (n, v, l) = match arg {
                    "n" => (x, SV, SR),
                    "v" => (N, x, SR),
                    _ => (N, SV, x),
                };
                let expect = if arg == "v" && cosine {
                    Expect::one(Check::Approx(density))
                } else {
                    match row {
                        Row::Nan => Expect::one(Check::Nan),
                        _ if row.breaks_unit() => Expect::debug_assert(Expect::Unspecified),
                        _ => Expect::one(Check::Exact(0.0)),
                    }
                };
                t.add(&format!("{name}::pdf({arg})"), row, expect, move || {
                    let p = with_lobe!(lobe, |b| b.pdf(vec::<T>(n), vec::<T>(v), vec::<T>(l)));
                    scalars([p.to_f64()])
                });
            }
        }
        // invert(n, v, l) of the usual sample: None where no u maps to l,
        // else a point of [0, 1)² (no unit checks).
        let usual_l =
            move || with_lobe!(lobe, |b| b.sample(vec::<T>(N), vec::<T>(SV), u)).map(|s| s.l);
        for (arg, vector) in [("n", &N_ARG), ("v", &SV_ARG), ("l", &SR_ARG)] {
            for (row, x) in vector_rows::<T>(vector) {
                let check = match (arg, row) {
                    ("v", _) if cosine => Check::U(U),
                    (_, Row::Nan | Row::AtLimit | Row::PastLimit) => Check::NoSample,
                    _ => Check::UOrNone,
                };
                t.add(
                    &format!("{name}::invert({arg})"),
                    row,
                    Expect::one(check),
                    move || {
                        let Some(sampled) = usual_l() else {
                            return Observed::Gave(vec![]);
                        };
                        let (n, v, l) = match arg {
                            "n" => (vec::<T>(x), vec::<T>(SV), sampled),
                            "v" => (vec::<T>(N), vec::<T>(x), sampled),
                            _ => (vec::<T>(N), vec::<T>(SV), vec::<T>(x)),
                        };
                        Observed::Gave(vec![u_item(with_lobe!(lobe, |b| b.invert(n, v, l)))])
                    },
                );
            }
        }
    }

    // Whole BRDFs.
    let all = brdfs::<T>();
    let chosen: &[_] = if full { &all[..3] } else { &all[1..2] };
    for &(name, any, spec) in chosen {
        let name = typed::<T>(name);
        let lambert = spec.kind == BrdfKind::Lambert;
        // p_s = ρ_s/(ρ_d + ρ_s) at normal incidence.
        let p = if lambert {
            0.0
        } else {
            spec.k_s / (spec.k_d + spec.k_s)
        };
        let lobe_density = match spec.kind {
            BrdfKind::Phong => 51.0 / (2.0 * PI),
            _ => 52.0 / (2.0 * PI) / 3.2,
        };
        let density = (1.0 - p) * 0.8 / PI + p * lobe_density;
        for (arg, vector) in [("n", &N_ARG), ("v", &SV_ARG)] {
            for (row, x) in vector_rows::<T>(vector) {
                let (n, v) = if arg == "n" { (x, SV) } else { (N, x) };
                let expect = match row {
                    Row::Nan => Expect::one(Check::NoSample),
                    _ if row.breaks_unit() => {
                        Expect::debug_assert(Expect::one(Check::SampleOrNone))
                    }
                    _ => Expect::one(Check::NoSample),
                };
                t.add(&format!("{name}::sample({arg})"), row, expect, move || {
                    let s =
                        with_brdf!(any, |b| SampleBrdf::sample(&b, vec::<T>(n), vec::<T>(v), u));
                    Observed::Gave(vec![brdf_item::<T>(s, n)])
                });
            }
        }
        for (j, arg) in ["u1", "u2"].into_iter().enumerate() {
            for (row, x) in scalar_rows::<T>(1.0 - T::EPSILON.to_f64() / 2.0, 1.0) {
                // u₁ near 1 draws from the diffuse lobe: always above.
                let expect = Expect::one(u_outcome(row, j == 0, true));
                t.add(&format!("{name}::sample({arg})"), row, expect, move || {
                    let mut uu = u;
                    uu[j] = k(x);
                    let s = with_brdf!(any, |b| SampleBrdf::sample(
                        &b,
                        vec::<T>(N),
                        vec::<T>(SV),
                        uu
                    ));
                    Observed::Gave(vec![brdf_item::<T>(s, N)])
                });
            }
        }
        for (arg, vector) in [("n", &N_ARG), ("v", &SV_ARG), ("l", &SR_ARG)] {
            for (row, x) in vector_rows::<T>(vector) {
                let (n, v, l) = match arg {
                    "n" => (x, SV, SR),
                    "v" => (N, x, SR),
                    _ => (N, SV, x),
                };
                let expect = match row {
                    // Lambert's density does not depend on V but for its support.
                    Row::Nan if arg == "v" && lambert => Expect::one(Check::Approx(density)),
                    Row::Nan => Expect::one(Check::Nan),
                    _ if row.breaks_unit() => Expect::debug_assert(Expect::Unspecified),
                    _ => Expect::one(Check::Exact(0.0)),
                };
                t.add(&format!("{name}::pdf({arg})"), row, expect, move || {
                    let p = with_brdf!(any, |b| SampleBrdf::pdf(
                        &b,
                        vec::<T>(n),
                        vec::<T>(v),
                        vec::<T>(l)
                    ));
                    scalars([p.to_f64()])
                });
            }
        }
        for lobe in [Lobe::Diffuse, Lobe::Specular] {
            for (row, l) in vector_rows::<T>(&SR_ARG) {
                let check = match row {
                    _ if lambert && lobe == Lobe::Specular => Check::NoSample,
                    Row::Nan | Row::AtLimit | Row::PastLimit => Check::NoSample,
                    _ => Check::UOrNone,
                };
                t.add(
                    &format!("{name}::invert(l, {lobe:?})"),
                    row,
                    Expect::one(check),
                    move || {
                        let u = with_brdf!(any, |b| SampleBrdf::invert(
                            &b,
                            vec::<T>(N),
                            vec::<T>(SV),
                            vec::<T>(l),
                            lobe
                        ));
                        Observed::Gave(vec![u_item(u)])
                    },
                );
            }
        }
    }
}

/// The inputs of one sampling batch.
#[derive(Clone, Debug)]
struct SampleIn {
    normals: Dirs,
    view: Dirs,
    u1: Vec<f64>,
    u2: Vec<f64>,
    /// Lengths of x, y, z, pdf, weight.
    out: [usize; 5],
}

impl SampleIn {
    fn usual() -> Self {
        SampleIn {
            normals: Dirs::Soa(vec![N; LEN]),
            view: Dirs::Uniform(SV),
            u1: (0..LEN).map(|i| (i as f64 + 0.5) / LEN as f64).collect(),
            u2: vec![U[1]; LEN],
            out: [LEN; 5],
        }
    }
    fn run<T: TestReal>(&self, any: AnyBrdf<T>) -> Observed {
        let (n, v) = (
            DirStore::<T>::new(&self.normals),
            DirStore::<T>::new(&self.view),
        );
        let u1: Vec<T> = self.u1.iter().map(|&x| T::from_f64(x)).collect();
        let u2: Vec<T> = self.u2.iter().map(|&x| T::from_f64(x)).collect();
        let mut o: [Vec<T>; 5] = self.out.map(sentinels::<T>);
        let [x, y, z, pdf, weight] = &mut o;
        let out = SampleOutput {
            x,
            y,
            z,
            pdf,
            weight,
        };
        let r = with_brdf!(any, |b| b.sample_batch(
            &n.get(),
            &v.get(),
            &u1,
            &u2,
            out,
            BatchOptions::default()
        ));
        match r {
            Err(error) => Observed::Failed {
                error,
                untouched: o.iter().all(|b| untouched(b)),
            },
            Ok(()) => Observed::Gave(
                (0..self.out[0])
                    .map(|i| {
                        let s = [0, 1, 2, 3, 4].map(|k| o[k][i].to_f64());
                        if s.iter().all(|&c| c == 0.0) {
                            Item::Nothing
                        } else {
                            let nn = self.normals.at(i);
                            Item::Sample {
                                l: [s[0], s[1], s[2]],
                                pdf: s[3],
                                weight: Some(s[4]),
                                n_dot_l: s[0] * nn[0] + s[1] * nn[1] + s[2] * nn[2],
                            }
                        }
                    })
                    .collect(),
            ),
        }
    }
}

/// `sample_batch`: each sample as the scalar `sample` (no unit checks in
/// batches): no sample is all zeros.
fn sampling_batch<T: TestReal>(t: &mut Table) {
    let all = brdfs::<T>();
    for &(name, any, _) in &all[..3] {
        let name = typed::<T>(name);
        // The usual u₁ spread over [0, 1): every one a sample (the lobes
        // are narrow enough around R, 37° from N).
        let usual_check = Check::Sample;
        let expect =
            |bad: Check| Expect::gives((0..LEN).map(|i| if is_bad(i) { bad } else { usual_check }));
        for (arg, vector) in [("normals", &N_ARG), ("view", &SV_ARG)] {
            for layout in ["Soa", "Uniform"] {
                for (row, x) in vector_rows::<T>(vector) {
                    let dirs = Dirs::with_layout(layout, if arg == "normals" { N } else { SV }, x);
                    let s = if arg == "normals" {
                        SampleIn {
                            normals: dirs,
                            ..SampleIn::usual()
                        }
                    } else {
                        SampleIn {
                            view: dirs,
                            ..SampleIn::usual()
                        }
                    };
                    let bad = match row {
                        Row::AtLimit | Row::PastLimit | Row::Nan => Check::NoSample,
                        _ => Check::SampleOrNone,
                    };
                    let checks: Vec<Check> = (0..LEN)
                        .map(|i| {
                            if layout == "Uniform" || is_bad(i) {
                                bad
                            } else {
                                usual_check
                            }
                        })
                        .collect();
                    t.add(
                        &format!("{name}::sample_batch({arg}: {layout})"),
                        row,
                        Expect::Gives(checks),
                        move || s.run::<T>(any),
                    );
                }
            }
        }
        for (j, arg) in ["u1", "u2"].into_iter().enumerate() {
            for (row, x) in scalar_rows::<T>(1.0 - T::EPSILON.to_f64() / 2.0, 1.0) {
                let mut s = SampleIn::usual();
                for i in BAD {
                    if j == 0 {
                        s.u1[i] = x;
                    } else {
                        s.u2[i] = x;
                    }
                }
                let bad = u_outcome(row, j == 0, true);
                t.add(
                    &format!("{name}::sample_batch({arg})"),
                    row,
                    expect(bad),
                    move || s.run::<T>(any),
                );
            }
        }
        // Empty; every length checked (nothing written); every offset.
        let soa = format!("{name}::sample_batch(normals: Soa)");
        let empty = SampleIn {
            normals: Dirs::Soa(vec![]),
            u1: vec![],
            u2: vec![],
            out: [0; 5],
            ..SampleIn::usual()
        };
        t.add(&soa, Row::Empty, Expect::ok(), move || empty.run::<T>(any));
        let mut unequal = |column: String, arg: &'static str, len: usize, s: SampleIn| {
            t.add(
                &column,
                Row::Unequal,
                Expect::mismatch(arg, len, LEN),
                move || s.run::<T>(any),
            );
        };
        unequal(
            soa.clone(),
            "normals",
            LEN - 1,
            SampleIn {
                normals: Dirs::Soa(vec![N; LEN - 1]),
                ..SampleIn::usual()
            },
        );
        unequal(
            format!("{name}::sample_batch(view: Soa)"),
            "view",
            LEN + 1,
            SampleIn {
                view: Dirs::Soa(vec![SV; LEN + 1]),
                ..SampleIn::usual()
            },
        );
        let mut short_u1 = SampleIn::usual();
        short_u1.u1.pop();
        unequal(format!("{name}::sample_batch(u1)"), "u1", LEN - 1, short_u1);
        let mut long_u2 = SampleIn::usual();
        long_u2.u2.push(0.5);
        unequal(format!("{name}::sample_batch(u2)"), "u2", LEN + 1, long_u2);
        for (k, out) in ["y", "z", "pdf", "weight"].into_iter().enumerate() {
            let mut s = SampleIn::usual();
            s.out[k + 1] = LEN - 3;
            unequal(format!("{name}::sample_batch(out.{out})"), out, LEN - 3, s);
        }
        let mut checks = vec![Check::Flag(true), Check::Flag(true)];
        checks.extend(std::iter::repeat_n(usual_check, LEN));
        t.add(&soa, Row::Offsets, Expect::Gives(checks), move || {
            sample_offsets::<T>(any)
        });
    }
}

/// The usual sampling batch with sub-slices at offsets covering 0..64 bytes.
fn sample_offsets<T: TestReal>(any: AnyBrdf<T>) -> Observed {
    let count = 64 / std::mem::size_of::<T>();
    let usual = SampleIn::usual();
    // The usual values starting at offset k, padding around them.
    let at = |v: &[f64], k: usize| -> Vec<T> {
        let mut b = vec![T::HALF; k];
        b.extend(v.iter().map(|&x| T::from_f64(x)));
        b.extend(vec![T::HALF; count - k]);
        b
    };
    let comp = |c: usize| vec![T::from_f64(N[c]); LEN + count];
    let (nx, ny, nz) = (comp(0), comp(1), comp(2));
    let (mut same, mut clean) = (true, true);
    let mut first: Option<Vec<Vec<T>>> = None;
    for k in 0..count {
        let o = (k + 5) % count;
        let normals = Directions::Soa(
            SoaSlices::new(&nx[k..k + LEN], &ny[k..k + LEN], &nz[k..k + LEN]).unwrap(),
        );
        let mut bufs: [Vec<T>; 5] = std::array::from_fn(|_| sentinels::<T>(LEN + count));
        let [x, y, z, pdf, weight] = &mut bufs;
        let out = SampleOutput {
            x: &mut x[o..o + LEN],
            y: &mut y[o..o + LEN],
            z: &mut z[o..o + LEN],
            pdf: &mut pdf[o..o + LEN],
            weight: &mut weight[o..o + LEN],
        };
        let view = Directions::Uniform(vec::<T>(SV));
        let (u1, u2) = (at(&usual.u1, k), at(&usual.u2, k));
        let r = with_brdf!(any, |b| b.sample_batch(
            &normals,
            &view,
            &u1[k..k + LEN],
            &u2[k..k + LEN],
            out,
            BatchOptions::default()
        ));
        if let Err(error) = r {
            return Observed::Failed {
                error,
                untouched: false,
            };
        }
        clean &= bufs
            .iter()
            .all(|b| untouched(&b[..o]) && untouched(&b[o + LEN..]));
        let got: Vec<Vec<T>> = bufs.iter().map(|b| b[o..o + LEN].to_vec()).collect();
        match &first {
            None => first = Some(got),
            Some(f) => {
                same &= f
                    .iter()
                    .zip(&got)
                    .all(|(a, b)| a.iter().zip(b).all(|(p, q)| p.bits() == q.bits()))
            }
        }
    }
    let first = first.unwrap_or_default();
    let mut items = vec![Item::B(same), Item::B(clean)];
    items.extend((0..LEN).map(|i| {
        let s: Vec<f64> = first.iter().map(|b| b[i].to_f64()).collect();
        if s.iter().all(|&c| c == 0.0) {
            Item::Nothing
        } else {
            Item::Sample {
                l: [s[0], s[1], s[2]],
                pdf: s[3],
                weight: Some(s[4]),
                n_dot_l: s[2],
            }
        }
    }));
    Observed::Gave(items)
}

// ---------------------------------------------------------------------------
// Verification (f64)
// ---------------------------------------------------------------------------

fn verification(t: &mut Table) {
    let brdf = LambertBrdf::new(0.8f64).unwrap();
    let albedo_items = |a: shading::verify::Albedo| {
        Observed::Gave(vec![
            Item::S(a.value),
            Item::S(a.error),
            Item::B(a.converged),
        ])
    };
    for (arg, vector) in [("n", &N_ARG), ("v", &SV_ARG)] {
        for (row, x) in vector_rows::<f64>(vector) {
            let (n, v) = if arg == "n" { (x, SV) } else { (N, x) };
            let expect = match row {
                // A NaN integrand: NaN value and error, not converged.
                Row::Nan => Expect::gives([Check::Nan, Check::Nan, Check::Flag(false)]),
                _ if row.breaks_unit() => Expect::debug_assert(Expect::Unspecified),
                // V on or below the horizon: the BRDF is 0 there.
                _ => Expect::gives([Check::Exact(0.0), Check::Exact(0.0), Check::Flag(true)]),
            };
            t.add(
                &format!("verify::directional_albedo({arg})"),
                row,
                expect,
                move || {
                    albedo_items(directional_albedo(
                        &brdf,
                        DVec3::from_array(n),
                        DVec3::from_array(v),
                        1e-6,
                    ))
                },
            );
        }
    }
    // The tolerance: NaN stops the refinement (not converged); +∞ or MAX
    // accepts the starting grid; 0 and below can never be met, so the
    // budget runs out (not converged). The value is right in every case.
    for (row, tol) in scalar_rows::<f64>(0.0, -1.0) {
        let met = matches!(row, Row::PosInf | Row::Max);
        let expect = Expect::gives([Check::Approx(0.8), Check::Finite, Check::Flag(met)]);
        t.add(
            "verify::directional_albedo(tolerance)",
            row,
            expect,
            move || {
                albedo_items(directional_albedo(
                    &brdf,
                    DVec3::Z,
                    DVec3::from_array(SV),
                    tol,
                ))
            },
        );
    }
    for (row, n) in vector_rows::<f64>(&N_ARG) {
        let expect = match row {
            Row::Nan => Expect::one(Check::Nan),
            _ if row.breaks_unit() => Expect::debug_assert(Expect::Unspecified),
            // Lambert is exactly reciprocal.
            _ => Expect::one(Check::Exact(0.0)),
        };
        t.add("verify::reciprocity(n)", row, expect, move || {
            scalars([reciprocity(&brdf, DVec3::from_array(n), 64).max_relative_difference])
        });
        let expect = match row {
            Row::Nan => Expect::gives([Check::Nan, Check::Flag(false)]),
            _ if row.breaks_unit() => Expect::debug_assert(Expect::Unspecified),
            _ => Expect::gives([Check::Approx(0.8), Check::Flag(true)]),
        };
        t.add("verify::energy(n)", row, expect, move || {
            let e = energy(&brdf, DVec3::from_array(n), 3, 1e-6);
            Observed::Gave(vec![Item::S(e.max_albedo.value), Item::B(e.conserves)])
        });
    }
    t.add(
        "verify::reciprocity(samples)",
        Row::PosZero,
        Expect::one(Check::Exact(0.0)),
        move || scalars([reciprocity(&brdf, DVec3::Z, 0).max_relative_difference]),
    );
    // No angles, or one: normal incidence only.
    for (row, angles) in [(Row::PosZero, 0), (Row::AtLimit, 1)] {
        t.add(
            "verify::energy(angles)",
            row,
            Expect::gives([Check::Approx(0.8), Check::Exact(0.0), Check::Flag(true)]),
            move || {
                let e = energy(&brdf, DVec3::Z, angles, 1e-6);
                Observed::Gave(vec![
                    Item::S(e.max_albedo.value),
                    Item::S(e.at_theta),
                    Item::B(e.conserves),
                ])
            },
        );
    }
    for (row, tol) in [
        (Row::Nan, f64::NAN),
        (Row::PosInf, f64::INFINITY),
        (Row::PosZero, 0.0),
    ] {
        // Lambert's albedo 0.8 ≤ 1 at every angle, whatever the tolerance.
        t.add(
            "verify::energy(tolerance)",
            row,
            Expect::gives([Check::Approx(0.8), Check::Flag(true)]),
            move || {
                let e = energy(&brdf, DVec3::Z, 3, tol);
                Observed::Gave(vec![Item::S(e.max_albedo.value), Item::B(e.conserves)])
            },
        );
    }
}

// ---------------------------------------------------------------------------
// Batch inputs: SoaSlices, SoaVecs, Directions, backends
// ---------------------------------------------------------------------------

fn soa_inputs<T: TestReal>(t: &mut Table) {
    let one = T::ONE;
    t.add(
        "SoaSlices::new",
        Row::Empty,
        Expect::one(Check::Exact(0.0)),
        move || {
            result(SoaSlices::<T>::new(&[], &[], &[]), |s| {
                vec![Item::S(s.len() as f64)]
            })
        },
    );
    t.add(
        "SoaSlices::new(y)",
        Row::Unequal,
        Expect::mismatch("y", 2, 3),
        move || result(SoaSlices::new(&[one; 3], &[one; 2], &[one; 3]), |_| vec![]),
    );
    t.add(
        "SoaSlices::new(z)",
        Row::Unequal,
        Expect::mismatch("z", 4, 3),
        move || result(SoaSlices::new(&[one; 3], &[one; 3], &[one; 4]), |_| vec![]),
    );
    // Contents are not validated: a NaN component is kept as given.
    t.add(
        "SoaSlices::new",
        Row::Nan,
        Expect::one(Check::Nan),
        move || {
            let x = [T::from_f64(f64::NAN)];
            result(SoaSlices::new(&x, &[one], &[one]), |s| {
                vec![Item::S(s.components().0[0].to_f64())]
            })
        },
    );
    // Any offset: the view borrows exactly the given sub-slices.
    t.add(
        "SoaSlices::new",
        Row::Offsets,
        Expect::one(Check::Flag(true)),
        move || {
            let buf = [one; 64];
            let count = 64 / std::mem::size_of::<T>();
            let ok = (0..count).all(|k| {
                let s = SoaSlices::new(&buf[k..k + 5], &buf[k + 1..k + 6], &buf[k..k + 5]).unwrap();
                let (x, y, _) = s.components();
                std::ptr::eq(x, &buf[k..k + 5]) && std::ptr::eq(y, &buf[k + 1..k + 6])
            });
            Observed::Gave(vec![Item::B(ok)])
        },
    );
    t.add(
        "SoaVecs::from_vectors",
        Row::Empty,
        Expect::one(Check::Exact(0.0)),
        move || {
            let s = shading::batch::SoaVecs::<T>::from_vectors::<T::Vec3>(&[]);
            result(s.as_slices(), |s| vec![Item::S(s.len() as f64)])
        },
    );
    t.add(
        "SoaVecs::as_slices",
        Row::Unequal,
        Expect::mismatch("z", 1, 2),
        move || {
            let mut s = shading::batch::SoaVecs::<T>::from_vectors(&[vec::<T>(N), vec::<T>(L)]);
            s.z.pop();
            result(s.as_slices(), |_| vec![])
        },
    );
    t.add(
        "SoaVecs::push",
        Row::Nan,
        Expect::one(Check::Nan),
        move || {
            let mut s = shading::batch::SoaVecs::<T>::default();
            s.push(vec::<T>([0.0, 0.0, f64::NAN]));
            result(s.as_slices(), |s| {
                vec![Item::S(s.components().2[0].to_f64())]
            })
        },
    );
    t.add(
        "Directions::per_sample_len",
        Row::Empty,
        Expect::one(Check::Exact(0.0)),
        move || {
            let d = Directions::<T>::Aos(&[]);
            scalars([d.per_sample_len().map_or(-1.0, |n| n as f64)])
        },
    );
    // Names are exact: anything else is None, never a panic.
    for (row, name) in [
        (Row::Empty, ""),
        (Row::AtLimit, " avx512"),
        (Row::PastLimit, "avx1024"),
    ] {
        t.add(
            "simd::Backend::from_name(name)",
            row,
            Expect::one(Check::Flag(true)),
            move || Observed::Gave(vec![Item::B(Backend::from_name(name).is_none())]),
        );
    }
}

// ---------------------------------------------------------------------------
// Parallel batches (feature `rayon`)
// ---------------------------------------------------------------------------

#[cfg(feature = "rayon")]
fn parallel(t: &mut Table) {
    use shading::parallel::{ParallelBrdf, ParallelShading};
    // Long enough to be split across threads (more than 2·CHUNK samples).
    const BIG: usize = 3 * shading::parallel::CHUNK + 37;
    let bad_at = |i: usize| i == 0 || i == BIG / 2 || i == BIG - 1;
    let spec = specs::<f32>()[1];
    let model = phong::<f32>();
    let brdf_spec = brdfs::<f32>()[1].2;
    let brdf = ModifiedPhongBrdf::new(0.3f32, 0.6, 50.0).unwrap();
    let reference = move |n: V3| {
        total::<f32>(terms::<f32>(
            &spec,
            r::<f32>(AMBIENT),
            round3::<f32>(n),
            round3::<f32>(V),
            &[RefLight::unit(round3::<f32>(L))],
        ))
    };
    for (row, n) in vector_rows::<f32>(&N_ARG) {
        let normals: Vec<V3> = (0..BIG).map(|i| if bad_at(i) { n } else { N }).collect();
        let expect = allowed_all(|| normals.iter().map(|&x| reference(x)).collect());
        let soa = Dirs::Soa(normals.clone());
        t.add(
            "Phong::par_intensity_batch(normals: Soa)",
            row,
            expect,
            move || {
                let n = DirStore::<f32>::new(&soa);
                let lights = [light::<f32>(L)];
                let mut out = sentinels::<f32>(BIG);
                let r = model.par_intensity_batch(
                    0.1,
                    &n.get(),
                    &Directions::Uniform(vec::<f32>(V)),
                    &BatchLights::uniform(&lights),
                    &mut out,
                    BatchOptions::default(),
                );
                batch_result(r, &[&out])
            },
        );
        let c = |x: V3| {
            brdf_ref::<f32>(
                &brdf_spec,
                &cos_vectors::<f32>(round3::<f32>(x), round3::<f32>(L), round3::<f32>(V)),
            )
        };
        let expect = allowed_all(|| normals.iter().map(|&x| c(x)).collect());
        let soa = Dirs::Soa(normals);
        t.add(
            "ModifiedPhongBrdf::par_eval_batch(normals: Soa)",
            row,
            expect,
            move || {
                let n = DirStore::<f32>::new(&soa);
                let mut out = sentinels::<f32>(BIG);
                let (l, v) = (
                    Directions::Uniform(vec::<f32>(L)),
                    Directions::Uniform(vec::<f32>(V)),
                );
                let r = brdf.par_eval_batch(
                    &n.get(),
                    &l,
                    &v,
                    CosineFactor::Excluded,
                    &mut out,
                    BatchOptions::default(),
                );
                batch_result(r, &[&out])
            },
        );
    }
    // Lengths are checked for the whole batch before any chunk runs.
    for (column, len) in [
        ("Phong::par_intensity_batch(normals: Soa)", BIG - 1),
        ("Phong::par_terms_batch(normals: Soa)", BIG + 1),
    ] {
        t.add(
            column,
            Row::Unequal,
            Expect::mismatch("normals", len, BIG),
            move || {
                let n = DirStore::<f32>::new(&Dirs::Soa(vec![N; len]));
                let lights = [light::<f32>(L)];
                let (v, l) = (
                    Directions::Uniform(vec::<f32>(V)),
                    BatchLights::uniform(&lights),
                );
                let mut a = sentinels::<f32>(BIG);
                let mut b = sentinels::<f32>(BIG);
                let r = if column.contains("terms") {
                    model.par_terms_batch(&n.get(), &v, &l, &mut a, &mut b, BatchOptions::default())
                } else {
                    model.par_intensity_batch(
                        0.1,
                        &n.get(),
                        &v,
                        &l,
                        &mut a,
                        BatchOptions::default(),
                    )
                };
                batch_result(r, &[&a, &b])
            },
        );
    }
    t.add(
        "Phong::par_terms_batch(specular)",
        Row::Unequal,
        Expect::mismatch("specular", BIG - 5, BIG),
        move || {
            let lights = [light::<f32>(L)];
            let mut a = sentinels::<f32>(BIG);
            let mut b = sentinels::<f32>(BIG - 5);
            let (n, v) = (
                Directions::Uniform(vec::<f32>(N)),
                Directions::Uniform(vec::<f32>(V)),
            );
            let r = model.par_terms_batch(
                &n,
                &v,
                &BatchLights::uniform(&lights),
                &mut a,
                &mut b,
                BatchOptions::default(),
            );
            batch_result(r, &[&a, &b])
        },
    );
    t.add(
        "ModifiedPhongBrdf::par_eval_batch(normals: Soa)",
        Row::Unequal,
        Expect::mismatch("view", 3, BIG),
        move || {
            let v = DirStore::<f32>::new(&Dirs::Soa(vec![V; 3]));
            let mut out = sentinels::<f32>(BIG);
            let n = Directions::Uniform(vec::<f32>(N));
            let r = brdf.par_eval_batch(
                &n,
                &Directions::Uniform(vec::<f32>(L)),
                &v.get(),
                CosineFactor::Excluded,
                &mut out,
                BatchOptions::default(),
            );
            batch_result(r, &[&out])
        },
    );
    t.add(
        "Phong::par_intensity_batch(normals: Soa)",
        Row::Empty,
        Expect::ok(),
        move || {
            let lights = [light::<f32>(L)];
            let mut out: Vec<f32> = vec![];
            let n = Directions::<f32>::Aos(&[]);
            let r = model.par_intensity_batch(
                0.1,
                &n,
                &Directions::Uniform(vec::<f32>(V)),
                &BatchLights::uniform(&lights),
                &mut out,
                BatchOptions::default(),
            );
            batch_result(r, &[&out])
        },
    );
}

// ---------------------------------------------------------------------------
// Deserialization (feature `serde`): read back through the constructors
// ---------------------------------------------------------------------------

#[cfg(feature = "serde")]
fn deserialization(t: &mut Table) {
    // JSON has no NaN; 1e39 is +∞ and -1e39 is −∞ in f32.
    let numbers = [
        (Row::PosInf, "1e39", f64::INFINITY),
        (Row::NegInf, "-1e39", f64::NEG_INFINITY),
        (Row::PosZero, "0", 0.0),
        (Row::NegZero, "-0.0", -0.0),
        (Row::Subnormal, "1e-45", <f32 as TestReal>::TINY),
        (Row::Max, "3.4028235e38", <f32 as TestReal>::MAX),
        (Row::PastLimit, "-0.5", -0.5),
    ];
    for (row, text, x) in numbers {
        let expect = if x.is_finite() && x >= 0.0 {
            Expect::one(Check::Bits(x))
        } else {
            Expect::Fails(ErrKind::Names("k_s"))
        };
        let json = format!(r#"{{"k_d": 0.5, "k_s": {text}, "shininess": 8}}"#);
        t.add(
            "serde: Phong { k_s }",
            row,
            expect,
            move || match serde_json::from_str::<Phong>(&json) {
                Ok(m) => scalars([m.k_s().to_f64()]),
                Err(e) => Observed::FailedWith(e.to_string()),
            },
        );
        // Beyond the energy limit (and negative): the constructor's errors.
        let expect = if x.is_finite() && (0.0..=1.0).contains(&x) {
            Expect::one(Check::Bits(x))
        } else {
            Expect::Fails(ErrKind::Names("k_d"))
        };
        let json = format!(r#"{{"k_d": {text}}}"#);
        t.add(
            "serde: LambertBrdf { k_d }",
            row,
            expect,
            move || match serde_json::from_str::<LambertBrdf>(&json) {
                Ok(b) => scalars([b.k_d().to_f64()]),
                Err(e) => Observed::FailedWith(e.to_string()),
            },
        );
    }
    // A light's direction must be unit, in every build.
    let directions = [
        (Row::PosInf, "[0, 0.6, 1e39]", false),
        (Row::ZeroVec, "[0, 0, 0]", false),
        (Row::Long, "[0, 1.2, 1.6]", false),
        (Row::Short, "[0, 0.3, 0.4]", false),
        (Row::AtLimit, "[0, 1, 0]", true),
        (Row::PastLimit, "[0, 0.6, -0.8]", true),
    ];
    for (row, text, unit) in directions {
        let expect = if unit {
            Expect::one(Check::Length(1.0))
        } else {
            Expect::Fails(ErrKind::Names("direction"))
        };
        let json = format!(r#"{{"direction": {text}}}"#);
        t.add(
            "serde: Light { direction }",
            row,
            expect,
            move || match serde_json::from_str::<Light>(&json) {
                Ok(l) => Observed::Gave(vec![Item::V(unvec(l.direction()))]),
                Err(e) => Observed::FailedWith(e.to_string()),
            },
        );
    }
}
