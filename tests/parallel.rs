//! The parallel batches (`rayon` feature) give the serial batches' results
//! bit for bit, on every available backend, for every input layout, light
//! kind, output kind and tier; they check lengths for the whole batch and
//! write nothing on an error; and they really split a large batch across
//! threads.

#![cfg(feature = "rayon")]

use std::sync::atomic::{AtomicU64, Ordering};

use shading::batch::{BatchLights, BatchOptions, CosineFactor, Directions, SoaSlices};
use shading::parallel::{ParallelBrdf, ParallelShading, CHUNK};
use shading::simd::Backend;
use shading::{
    BlinnPhong, BlinnPhongBrdf, BlinnPhongNormalization, Brdf, DVec3, Error, Lambert, LambertBrdf,
    Light, ModifiedPhongBrdf, Phong, PowTier, Real, ShadingModel, Vec3, Vec3A, Vector3,
};

/// A pool of 4 threads, so that batches are split the same way on any
/// machine (the global pool has one thread per core).
fn pool() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .expect("a thread pool")
}

/// Deterministic unit vectors, mostly in the upper hemisphere around `+z`
/// (some below it, for the clamped cases).
fn directions<V: Vector3>(count: usize, seed: u64) -> Vec<V> {
    let mut state = seed;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64) / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            let (u, v) = (next(), next());
            let z = -0.2 + 1.2 * u;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = std::f64::consts::TAU * v;
            let d = DVec3::new(r * phi.cos(), r * phi.sin(), z).normalize();
            let s = |x: f64| <V::Scalar as Real>::from_f64(x);
            V::new(s(d.x), s(d.y), s(d.z)).normalize_or_nan()
        })
        .collect()
}

/// The components of `vectors`.
fn soa<V: Vector3>(vectors: &[V]) -> [Vec<V::Scalar>; 3] {
    let mut c = [Vec::new(), Vec::new(), Vec::new()];
    for v in vectors {
        for (c, x) in c.iter_mut().zip(v.to_array()) {
            c.push(x);
        }
    }
    c
}

fn same_bits<T: Real>(a: &[T], b: &[T]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_f64().to_bits() == y.to_f64().to_bits())
}

fn backends() -> impl Iterator<Item = Backend> {
    Backend::ALL.into_iter().filter(|b| b.is_available())
}

/// Every layout of the same per-sample directions.
struct Inputs<T: Real> {
    aos: Vec<T::Vec3>,
    aligned: Vec<T::Vec3A>,
    soa: [Vec<T>; 3],
}

impl<T: Real> Inputs<T> {
    fn new(count: usize, seed: u64) -> Self {
        let aos: Vec<T::Vec3> = directions(count, seed);
        let aligned = aos
            .iter()
            .map(|v| {
                let [x, y, z] = v.to_array();
                <T::Vec3A as Vector3>::new(x, y, z)
            })
            .collect();
        let soa = soa(&aos);
        Self { aos, aligned, soa }
    }

    fn layouts(&self) -> [Directions<'_, T>; 3] {
        [
            Directions::Soa(SoaSlices::new(&self.soa[0], &self.soa[1], &self.soa[2]).unwrap()),
            Directions::Aos(&self.aos),
            Directions::AosAligned(&self.aligned),
        ]
    }
}

/// Parallel against serial for one model over every combination.
fn check_model<T: Real, M: ShadingModel<T> + Sync>(model: M, count: usize) {
    let normals = Inputs::<T>::new(count, 1);
    let views = Inputs::<T>::new(count, 2);
    let light_dirs = Inputs::<T>::new(count, 3);
    let lights: Vec<Light<T>> = directions::<T::Vec3>(3, 4)
        .into_iter()
        .map(Light::new)
        .collect();
    let uniform_view = Directions::Uniform(directions::<T::Vec3>(1, 5)[0]);
    let ambient = T::from_f64(0.1);
    let half = T::from_f64(0.5);
    let mut light_kinds: Vec<BatchLights<'_, T>> = vec![
        BatchLights::uniform(&lights[..1]),
        BatchLights::uniform(&lights),
    ];
    for layout in light_dirs.layouts() {
        light_kinds.push(BatchLights::per_sample(layout, half, T::ONE).unwrap());
    }
    let pool = pool();
    for backend in backends() {
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let options = BatchOptions {
                tier,
                backend: Some(backend),
            };
            for n in normals.layouts() {
                for (v_index, v) in [uniform_view]
                    .into_iter()
                    .chain(views.layouts())
                    .enumerate()
                {
                    for (l_index, l) in light_kinds.iter().enumerate() {
                        let what = format!(
                            "{backend} {tier:?} normals {:?} view #{v_index} lights #{l_index}",
                            core::mem::discriminant(&n)
                        );
                        let mut serial = vec![T::ZERO; count];
                        let mut parallel = vec![T::ZERO; count];
                        model
                            .intensity_batch(ambient, &n, &v, l, &mut serial, options)
                            .unwrap();
                        pool.install(|| {
                            model.par_intensity_batch(ambient, &n, &v, l, &mut parallel, options)
                        })
                        .unwrap();
                        assert!(same_bits(&serial, &parallel), "intensity, {what}");

                        let (mut sd, mut ss) = (vec![T::ZERO; count], vec![T::ZERO; count]);
                        let (mut pd, mut ps) = (vec![T::ZERO; count], vec![T::ZERO; count]);
                        model
                            .terms_batch(&n, &v, l, &mut sd, &mut ss, options)
                            .unwrap();
                        pool.install(|| {
                            model.par_terms_batch(&n, &v, l, &mut pd, &mut ps, options)
                        })
                        .unwrap();
                        assert!(same_bits(&sd, &pd), "diffuse, {what}");
                        assert!(same_bits(&ss, &ps), "specular, {what}");
                    }
                }
            }
        }
    }
}

/// A batch split into several chunks with a ragged tail.
const COUNT: usize = 5 * CHUNK + 13;

#[test]
fn intensity_models_match_the_serial_batch_f32() {
    check_model::<f32, _>(Lambert::new(0.7).unwrap(), COUNT);
    check_model::<f32, _>(Phong::new(0.6, 0.3, 37.5).unwrap(), COUNT);
    check_model::<f32, _>(BlinnPhong::new(0.6, 0.3, 16.0).unwrap(), COUNT);
}

#[test]
fn intensity_models_match_the_serial_batch_f64() {
    check_model::<f64, _>(Lambert::new(0.7).unwrap(), COUNT);
    check_model::<f64, _>(Phong::new(0.6, 0.3, 37.5).unwrap(), COUNT);
    check_model::<f64, _>(BlinnPhong::new(0.6, 0.3, 16.0).unwrap(), COUNT);
}

#[test]
fn small_batches_run_serially_with_the_same_results() {
    for count in [0, 1, 17, CHUNK, 2 * CHUNK] {
        check_model::<f32, _>(Phong::new(0.6, 0.3, 8.0).unwrap(), count);
    }
}

/// Past the serial driver's streaming threshold (4 MiB of output), from a
/// misaligned output: the serial call streams, the chunks may not.
#[test]
fn a_large_batch_in_the_global_pool_matches() {
    let count = (1 << 21) + 7;
    let phong: Phong = Phong::new(0.6, 0.3, 37.5).unwrap();
    let normals = Inputs::<f32>::new(count, 7);
    let [n, ..] = normals.layouts();
    let view = Directions::Uniform(Vec3::Z);
    let light = [Light::new(Vec3::new(0.0, 0.6, 0.8))];
    let lights = BatchLights::uniform(&light);
    let (mut serial, mut parallel) = (vec![0.0f32; count + 1], vec![0.0f32; count + 1]);
    let options = BatchOptions::default();
    phong
        .intensity_batch(0.1, &n, &view, &lights, &mut serial[1..], options)
        .unwrap();
    phong
        .par_intensity_batch(0.1, &n, &view, &lights, &mut parallel[1..], options)
        .unwrap();
    assert!(same_bits(&serial, &parallel));
}

fn check_brdf<B: Brdf<f64> + Sync>(brdf: B) {
    let normals = Inputs::<f64>::new(COUNT, 11);
    let lights = Inputs::<f64>::new(COUNT, 12);
    let views = Inputs::<f64>::new(COUNT, 13);
    let pool = pool();
    for backend in backends() {
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let options = BatchOptions {
                tier,
                backend: Some(backend),
            };
            for ((n, l), v) in normals
                .layouts()
                .into_iter()
                .zip(lights.layouts())
                .zip(views.layouts().into_iter().rev())
            {
                for cosine in [CosineFactor::Excluded, CosineFactor::Included] {
                    let (mut serial, mut parallel) = (vec![0.0; COUNT], vec![0.0; COUNT]);
                    brdf.eval_batch(&n, &l, &v, cosine, &mut serial, options)
                        .unwrap();
                    pool.install(|| {
                        brdf.par_eval_batch(&n, &l, &v, cosine, &mut parallel, options)
                    })
                    .unwrap();
                    assert!(
                        same_bits(&serial, &parallel),
                        "{backend} {tier:?} {cosine:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn brdfs_match_the_serial_batch() {
    check_brdf(LambertBrdf::new(0.8).unwrap());
    check_brdf(ModifiedPhongBrdf::new(0.3, 0.6, 50.0).unwrap());
    check_brdf(BlinnPhongBrdf::new(0.2, 0.7, 20.0, BlinnPhongNormalization::Popular).unwrap());
}

#[test]
fn length_errors_are_the_serial_ones_and_write_nothing() {
    let count = 4 * CHUNK;
    let phong: Phong = Phong::new(0.6, 0.3, 8.0).unwrap();
    let good: Vec<Vec3> = directions(count, 1);
    let short: Vec<Vec3> = directions(count - 1, 2);
    let light = [Light::new(Vec3::Z)];
    let uniform = BatchLights::uniform(&light);
    let options = BatchOptions::default();
    let z = Directions::Uniform(Vec3::Z);
    let cases: [(
        Directions<'_, f32>,
        Directions<'_, f32>,
        BatchLights<'_, f32>,
    ); 3] = [
        (Directions::Aos(&short), z, uniform),
        (Directions::Aos(&good), Directions::Aos(&short), uniform),
        (
            Directions::Aos(&good),
            z,
            BatchLights::per_sample(Directions::Aos(&short), 1.0, 1.0).unwrap(),
        ),
    ];
    let pool = pool();
    for (n, v, l) in cases {
        let mut out = vec![-1.0f32; count];
        let mut expected = vec![-1.0f32; count];
        let serial = phong.intensity_batch(0.0, &n, &v, &l, &mut expected, options);
        let parallel =
            pool.install(|| phong.par_intensity_batch(0.0, &n, &v, &l, &mut out, options));
        assert!(matches!(parallel, Err(Error::LengthMismatch { .. })));
        assert_eq!(parallel, serial);
        assert!(out.iter().all(|&x| x == -1.0), "nothing written");

        let (mut d, mut s) = (vec![-1.0f32; count], vec![-1.0f32; count]);
        let parallel = pool.install(|| phong.par_terms_batch(&n, &v, &l, &mut d, &mut s, options));
        assert_eq!(parallel, serial);
        assert!(d.iter().chain(&s).all(|&x| x == -1.0), "nothing written");
    }
    // The specular slice of the terms.
    let n = Directions::Aos(&good);
    let (mut d, mut s) = (vec![-1.0f32; count], vec![-1.0f32; count - 1]);
    let err = pool
        .install(|| phong.par_terms_batch(&n, &z, &uniform, &mut d, &mut s, options))
        .unwrap_err();
    assert_eq!(
        err,
        Error::LengthMismatch {
            name: "specular",
            len: count - 1,
            expected: count
        }
    );
    // BRDFs.
    let brdf = LambertBrdf::new(0.5f32).unwrap();
    for (name, (n, l, v)) in [
        ("normals", (Directions::Aos(&short), z, z)),
        ("lights", (z, Directions::Aos(&short), z)),
        ("view", (z, z, Directions::Aos(&short))),
    ] {
        let mut out = vec![-1.0f32; count];
        let err = pool
            .install(|| brdf.par_eval_batch(&n, &l, &v, CosineFactor::Included, &mut out, options))
            .unwrap_err();
        assert_eq!(
            err,
            Error::LengthMismatch {
                name,
                len: count - 1,
                expected: count
            }
        );
        assert!(out.iter().all(|&x| x == -1.0));
    }
}

#[test]
fn an_unavailable_backend_is_an_error() {
    let Some(missing) = Backend::ALL.into_iter().find(|b| !b.is_available()) else {
        println!("every backend is available here: nothing to check");
        return;
    };
    let phong: Phong = Phong::new(0.6, 0.3, 8.0).unwrap();
    let light = [Light::new(Vec3::Z)];
    let mut out = vec![-1.0f32; 3 * CHUNK];
    let options = BatchOptions {
        tier: PowTier::Accurate,
        backend: Some(missing),
    };
    let z = Directions::Uniform(Vec3::Z);
    let err = phong
        .par_intensity_batch(
            0.0,
            &z,
            &z,
            &BatchLights::uniform(&light),
            &mut out,
            options,
        )
        .unwrap_err();
    assert!(matches!(err, Error::BackendUnavailable { .. }));
    assert!(out.iter().all(|&x| x == -1.0));
}

#[test]
fn per_sample_light_powers_are_validated() {
    let d = [Vec3A::Z];
    let err = BatchLights::<f32>::per_sample(Directions::AosAligned(&d), -1.0, 1.0).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid parameter `diffuse` = -1: must be finite and ≥ 0"
    );
    assert!(BatchLights::<f32>::per_sample(Directions::AosAligned(&d), 1.0, f32::NAN).is_err());
}

/// The threads a [`Spy`] BRDF was evaluated on, one bit per rayon thread index.
static THREADS: AtomicU64 = AtomicU64::new(0);

/// A user BRDF that records which thread evaluates it.
#[derive(Clone, Copy)]
struct Spy;

impl Brdf<f32> for Spy {
    fn eval_cosines(&self, n_dot_l: f32, _n_dot_v: f32, _l_dot_v: f32) -> f32 {
        let index = rayon::current_thread_index().map_or(63, |i| i.min(62));
        THREADS.fetch_or(1 << index, Ordering::Relaxed);
        // Some work, so that the other threads have time to steal chunks.
        let mut x = n_dot_l;
        for _ in 0..64 {
            x = std::hint::black_box(x * 1.000_001) / 1.000_001;
        }
        x.round()
    }
    fn albedo_bound(&self) -> f32 {
        1.0
    }
}

#[test]
fn a_large_batch_runs_on_several_threads() {
    let count = 64 * CHUNK;
    let z = Directions::Uniform(Vec3::Z);
    let mut out = vec![0.0f32; count];
    pool()
        .install(|| {
            Spy.par_eval_batch(
                &z,
                &z,
                &z,
                CosineFactor::Excluded,
                &mut out,
                BatchOptions::default(),
            )
        })
        .unwrap();
    assert!(out.iter().all(|&x| x == 1.0));
    let threads = THREADS.load(Ordering::Relaxed);
    assert_eq!(threads >> 63, 0, "every chunk ran on a pool thread");
    assert!(
        threads.count_ones() > 1,
        "the batch ran on {} thread(s)",
        threads.count_ones()
    );
}
