//! Per-sample cost of the batch API beside the loop a user would write with
//! glam, beside a floor kernel that moves the same bytes with trivial
//! arithmetic, and (Phong, α = 32) beside the same arithmetic written by
//! hand in AVX-512 intrinsics. Criterion reports time per call; divide by
//! the size (or read the elements/s throughput) for ns per sample. All
//! groups of one size run in the same process, so their ratios are
//! measured side by side. The structure-of-arrays inputs and the outputs
//! are 64-byte aligned (see `Aligned`), for the glam loop, the floor and
//! the batches alike.
//!
//! `cargo bench --bench shading` (add `-- lambert/1Ki` to filter).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use shading::batch::{BatchLights, BatchOptions, Directions, SoaSlices};
use shading::simd::Backend;
use shading::{BlinnPhong, Lambert, Light, Phong, PowTier, ShadingModel, Vec3};

const SIZES: [(&str, usize); 3] = [("1Ki", 1 << 10), ("64Ki", 1 << 16), ("16Mi", 1 << 24)];
const ALPHA: f32 = 37.5;

/// A named batch call writing into the output slice.
type Case<'a> = (&'a str, &'a dyn Fn(&mut [f32]));

/// Deterministic unit vectors in the upper hemisphere around `+z`.
fn directions(count: usize, seed: u64) -> Vec<Vec3> {
    let mut state = seed;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 40) as f32) / (1u64 << 24) as f32
    };
    (0..count)
        .map(|_| {
            let (u, v) = (next(), next());
            let z = 0.2 + 0.8 * u;
            let r = (1.0 - z * z).sqrt();
            let phi = std::f32::consts::TAU * v;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// `f32`s starting on a 64-byte boundary (a cache line, one AVX-512
/// register), as a renderer's structure-of-arrays buffers usually are.
/// `Vec<f32>` is only 16-byte aligned: then every 512-bit load, of the
/// batch and of the floor alike, may split a cache line, and which arrays
/// do depends on the allocator (`lambert/*/shading_soa_vec` shows it).
struct Aligned {
    storage: Vec<f32>,
    start: usize,
    len: usize,
}

impl Aligned {
    fn new(values: impl ExactSizeIterator<Item = f32>) -> Self {
        let len = values.len();
        let mut storage = vec![0.0f32; len + 16];
        let start = storage.as_ptr().align_offset(64);
        for (slot, value) in storage[start..start + len].iter_mut().zip(values) {
            *slot = value;
        }
        Self {
            storage,
            start,
            len,
        }
    }
    fn zeroed(len: usize) -> Self {
        Self::new(std::iter::repeat_n(0.0, len))
    }
    fn as_slice(&self) -> &[f32] {
        &self.storage[self.start..self.start + self.len]
    }
    fn as_mut_slice(&mut self) -> &mut [f32] {
        &mut self.storage[self.start..self.start + self.len]
    }
}

struct Soa {
    x: Aligned,
    y: Aligned,
    z: Aligned,
}

impl Soa {
    fn new(v: &[Vec3]) -> Self {
        Self {
            x: Aligned::new(v.iter().map(|v| v.x)),
            y: Aligned::new(v.iter().map(|v| v.y)),
            z: Aligned::new(v.iter().map(|v| v.z)),
        }
    }
    fn directions(&self) -> Directions<'_, f32> {
        Directions::Soa(
            SoaSlices::new(self.x.as_slice(), self.y.as_slice(), self.z.as_slice()).unwrap(),
        )
    }
    fn components(&self) -> [&[f32]; 3] {
        [self.x.as_slice(), self.y.as_slice(), self.z.as_slice()]
    }
}

/// The floor: reads `N` input arrays (each `out.len()` long) and writes
/// `out`, one add per input, in 512-bit registers, with non-temporal stores
/// once the bytes moved exceed the caches. The same bytes as the shading
/// call, and as little arithmetic as possible.
mod floor {
    #[cfg(target_arch = "x86_64")]
    use std::arch::x86_64::*;

    pub fn run<const N: usize>(inputs: [&[f32]; N], out: &mut [f32]) {
        assert!(inputs.iter().all(|x| x.len() == out.len()));
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F was just detected; lengths were checked.
            unsafe { run_avx512(inputs, out) };
            return;
        }
        for (i, o) in out.iter_mut().enumerate() {
            *o = inputs.iter().map(|x| x[i]).sum();
        }
    }

    /// # Safety
    /// The CPU must have AVX-512F, and every input as long as `out`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn run_avx512<const N: usize>(inputs: [&[f32]; N], out: &mut [f32]) {
        let len = out.len();
        let stream = len * 4 * (N + 1) > 8 << 20;
        let head = out.as_ptr().align_offset(64).min(len);
        for i in 0..head {
            out[i] = inputs.iter().map(|x| x[i]).sum();
        }
        let ptrs = inputs.map(|x| x.as_ptr());
        let dst = out.as_mut_ptr();
        let mut i = head;
        while i + 16 <= len {
            // SAFETY: i + 16 ≤ len for every input and the output, and the
            // output is 64-byte aligned from `head` on.
            unsafe {
                let mut acc = _mm512_loadu_ps(ptrs[0].add(i));
                for p in &ptrs[1..] {
                    acc = _mm512_add_ps(acc, _mm512_loadu_ps(p.add(i)));
                }
                if stream {
                    _mm512_stream_ps(dst.add(i), acc);
                } else {
                    _mm512_store_ps(dst.add(i), acc);
                }
            }
            i += 16;
        }
        for j in i..len {
            out[j] = inputs.iter().map(|x| x[j]).sum();
        }
        if stream {
            _mm_sfence();
        }
    }
}

/// Phong with α = 32 written directly in AVX-512 intrinsics, the loop the
/// issue's title compares against: per register of 16 samples the three
/// dot products (`N·(2L)` for `2(N·L)`), `R·V = N·(2L)·(N·V) − L·V`, the
/// gate `N·L > 0` and the flush threshold as two compares (the second
/// masked by the first), five squarings (the first zero-masked by the
/// threshold), the diffuse term as a merge-masked multiply-add onto the
/// ambient term, and the sum; non-temporal stores past 8 MiB moved, as the
/// floor. The batch's arithmetic and flush threshold exactly (the bench
/// checks the bits against the AVX-512 batch), with none of its
/// generality: one uniform light, per-sample `N` and `V`, the total only.
mod hand_written {
    #[cfg(target_arch = "x86_64")]
    use std::arch::x86_64::*;

    /// The coefficients: `I_a`, `k_d`, `k_s` (unit light powers).
    #[derive(Clone, Copy)]
    pub struct Coefficients {
        pub ambient: f32,
        pub diffuse: f32,
        pub specular: f32,
    }

    /// Shades `out`; `false` (nothing written) without AVX-512F.
    pub fn phong_alpha32(
        normals: [&[f32]; 3],
        views: [&[f32]; 3],
        light: [f32; 3],
        k: Coefficients,
        out: &mut [f32],
    ) -> bool {
        let len = out.len();
        assert!(len.is_multiple_of(16));
        assert!(normals.iter().chain(&views).all(|x| x.len() == len));
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F was just detected; lengths were checked.
            unsafe { phong_alpha32_avx512(normals, views, light, k, out) };
            return true;
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (light, k);
        false
    }

    /// # Safety
    /// The CPU must have AVX-512F, every input as long as `out`, and the
    /// length a multiple of 16.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn phong_alpha32_avx512(
        [nx, ny, nz]: [&[f32]; 3],
        [vx, vy, vz]: [&[f32]; 3],
        [lx, ly, lz]: [f32; 3],
        k: Coefficients,
        out: &mut [f32],
    ) {
        let len = out.len();
        let stream = len * 4 * 7 > 8 << 20 && out.as_ptr().align_offset(64) == 0;
        let l = [_mm512_set1_ps(lx), _mm512_set1_ps(ly), _mm512_set1_ps(lz)];
        let two_l = [lx, ly, lz].map(|c| _mm512_set1_ps(c + c));
        let ambient = _mm512_set1_ps(k.ambient);
        let half_diffuse = _mm512_set1_ps(0.5 * k.diffuse);
        let specular = _mm512_set1_ps(k.specular);
        // The batch's flush threshold for `x^32`: `2^(-126/32)·(1 + 2^-12)`,
        // just above where repeated squaring could leave the normal range.
        let flush = _mm512_set1_ps(((-126.0f64 / 32.0).exp2() * (1.0 + 1.0 / 4096.0)) as f32);
        let zero = _mm512_setzero_ps();
        let dst = out.as_mut_ptr();
        let mut i = 0;
        while i < len {
            // SAFETY: i + 16 ≤ len for every input and the output; the
            // output is 64-byte aligned where `stream`.
            unsafe {
                let load = |x: &[f32]| _mm512_loadu_ps(x.as_ptr().add(i));
                let (nx, ny, nz) = (load(nx), load(ny), load(nz));
                let (vx, vy, vz) = (load(vx), load(vy), load(vz));
                let dot = |[ax, ay, az]: [__m512; 3], bx, by, bz| {
                    _mm512_fmadd_ps(az, bz, _mm512_fmadd_ps(ay, by, _mm512_mul_ps(ax, bx)))
                };
                let n_dot_two_l = dot(two_l, nx, ny, nz);
                let n_dot_v = dot([nx, ny, nz], vx, vy, vz);
                let l_dot_v = dot(l, vx, vy, vz);
                let r_dot_v = _mm512_fmsub_ps(n_dot_two_l, n_dot_v, l_dot_v);
                let lit = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(n_dot_two_l, zero);
                let kept = _mm512_mask_cmp_ps_mask::<_CMP_GE_OQ>(lit, r_dot_v, flush);
                let mut power = _mm512_maskz_mul_ps(kept, r_dot_v, r_dot_v);
                for _ in 0..4 {
                    power = _mm512_mul_ps(power, power);
                }
                let diffuse = _mm512_mask3_fmadd_ps(half_diffuse, n_dot_two_l, ambient, lit);
                let total = _mm512_fmadd_ps(specular, power, diffuse);
                if stream {
                    _mm512_stream_ps(dst.add(i), total);
                } else {
                    _mm512_storeu_ps(dst.add(i), total);
                }
            }
            i += 16;
        }
        if stream {
            _mm_sfence();
        }
    }
}

fn lambert(c: &mut Criterion) {
    let lambert = Lambert::new(0.8f32).unwrap();
    let light = Light::new(Vec3::new(0.3, 0.2, 0.9).normalize());
    let lights = [light];
    for (name, size) in SIZES {
        let normals = directions(size, 1);
        let soa = Soa::new(&normals);
        let mut out = Aligned::zeroed(size);
        let out = out.as_mut_slice();
        let mut group = c.benchmark_group(format!("lambert/{name}"));
        group.throughput(Throughput::Elements(size as u64));
        if size > 1 << 20 {
            group.sample_size(20);
        }
        group.bench_function("glam_loop", |b| {
            b.iter(|| {
                let l = black_box(light.direction());
                for (o, n) in out.iter_mut().zip(&normals) {
                    *o = 0.1 + 0.8 * n.dot(l).max(0.0);
                }
                black_box(&mut *out);
            })
        });
        group.bench_function("floor", |b| {
            b.iter(|| {
                floor::run(soa.components(), out);
                black_box(&mut *out);
            })
        });
        let n = soa.directions();
        let aos = Directions::Aos(&normals);
        let view = Directions::Uniform(Vec3::Z);
        group.bench_function("shading_soa", |b| {
            b.iter(|| {
                lambert
                    .intensity_batch(
                        0.1,
                        &n,
                        &view,
                        &BatchLights::uniform(&lights),
                        out,
                        BatchOptions::default(),
                    )
                    .unwrap();
                black_box(&mut *out);
            })
        });
        // The same call on plain `Vec`s: alignment as the allocator gives it.
        let (vec_x, vec_y, vec_z): (Vec<f32>, Vec<f32>, Vec<f32>) = (
            normals.iter().map(|v| v.x).collect(),
            normals.iter().map(|v| v.y).collect(),
            normals.iter().map(|v| v.z).collect(),
        );
        let mut vec_out = vec![0.0f32; size];
        let vec_n = Directions::Soa(SoaSlices::new(&vec_x, &vec_y, &vec_z).unwrap());
        group.bench_function("shading_soa_vec", |b| {
            b.iter(|| {
                lambert
                    .intensity_batch(
                        0.1,
                        &vec_n,
                        &view,
                        &BatchLights::uniform(&lights),
                        &mut vec_out,
                        BatchOptions::default(),
                    )
                    .unwrap();
                black_box(&mut vec_out);
            })
        });
        group.bench_function("shading_aos", |b| {
            b.iter(|| {
                lambert
                    .intensity_batch(
                        0.1,
                        &aos,
                        &view,
                        &BatchLights::uniform(&lights),
                        out,
                        BatchOptions::default(),
                    )
                    .unwrap();
                black_box(&mut *out);
            })
        });
        group.finish();
    }
}

fn phong(c: &mut Criterion) {
    let phong = Phong::new(0.6f32, 0.3, ALPHA).unwrap();
    let phong32 = Phong::new(0.6f32, 0.3, 32.0).unwrap();
    let blinn = BlinnPhong::new(0.6f32, 0.3, ALPHA).unwrap();
    let light = Light::new(Vec3::new(0.3, 0.2, 0.9).normalize());
    let lights = [light];
    for (name, size) in SIZES {
        let normals = directions(size, 1);
        let views = directions(size, 2);
        let (soa_n, soa_v) = (Soa::new(&normals), Soa::new(&views));
        let mut out = Aligned::zeroed(size);
        let out = out.as_mut_slice();
        let mut group = c.benchmark_group(format!("phong/{name}"));
        group.throughput(Throughput::Elements(size as u64));
        if size > 1 << 20 {
            group.sample_size(20);
        }
        group.bench_function("glam_loop", |b| {
            b.iter(|| {
                let l = black_box(light.direction());
                for ((o, n), v) in out.iter_mut().zip(&normals).zip(&views) {
                    let n_dot_l = n.dot(l);
                    let r = (-l).reflect(*n);
                    let specular = if n_dot_l > 0.0 {
                        0.3 * r.dot(*v).max(0.0).powf(ALPHA)
                    } else {
                        0.0
                    };
                    *o = 0.1 + 0.6 * n_dot_l.max(0.0) + specular;
                }
                black_box(&mut *out);
            })
        });
        group.bench_function("floor", |b| {
            b.iter(|| {
                let ([nx, ny, nz], [vx, vy, vz]) = (soa_n.components(), soa_v.components());
                floor::run([nx, ny, nz, vx, vy, vz], out);
                black_box(&mut *out);
            })
        });
        let (n, v) = (soa_n.directions(), soa_v.directions());
        let l = BatchLights::uniform(&lights);
        let cases: [Case<'_>; 5] = [
            ("accurate", &|out| {
                phong
                    .intensity_batch(0.1, &n, &v, &l, out, BatchOptions::tier(PowTier::Accurate))
                    .unwrap()
            }),
            ("fast", &|out| {
                phong
                    .intensity_batch(0.1, &n, &v, &l, out, BatchOptions::tier(PowTier::Fast))
                    .unwrap()
            }),
            ("fast_alpha32", &|out| {
                phong32
                    .intensity_batch(0.1, &n, &v, &l, out, BatchOptions::tier(PowTier::Fast))
                    .unwrap()
            }),
            ("blinn_accurate", &|out| {
                blinn
                    .intensity_batch(0.1, &n, &v, &l, out, BatchOptions::tier(PowTier::Accurate))
                    .unwrap()
            }),
            ("blinn_fast", &|out| {
                blinn
                    .intensity_batch(0.1, &n, &v, &l, out, BatchOptions::tier(PowTier::Fast))
                    .unwrap()
            }),
        ];
        for (case, run) in cases {
            group.bench_function(BenchmarkId::new(case, Backend::active()), |b| {
                b.iter(|| {
                    run(out);
                    black_box(&mut *out);
                })
            });
        }
        let coefficients = hand_written::Coefficients {
            ambient: 0.1,
            diffuse: 0.6,
            specular: 0.3,
        };
        let (nc, vc) = (soa_n.components(), soa_v.components());
        let hand = |out: &mut [f32]| {
            hand_written::phong_alpha32(nc, vc, light.direction().to_array(), coefficients, out)
        };
        if Backend::Avx512.is_available() && hand(out) {
            // Against the AVX-512 batch, whatever `SHADING_BACKEND` forces.
            let mut expected = vec![0.0f32; size];
            let options = BatchOptions {
                tier: PowTier::Fast,
                backend: Some(Backend::Avx512),
            };
            phong32
                .intensity_batch(0.1, &n, &v, &l, &mut expected, options)
                .unwrap();
            // The reference is only a reference if it computes the same.
            let same = out
                .iter()
                .zip(&expected)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "the hand-written loop differs from the batch");
            group.bench_function("hand_avx512_alpha32", |b| {
                b.iter(|| {
                    hand(out);
                    black_box(&mut *out);
                })
            });
        } else {
            println!("phong/{name}/hand_avx512_alpha32: no AVX-512 backend here: skipped");
        }
        group.finish();
    }
}

/// Serial against rayon-parallel batches at 16 Mi samples (`--features
/// rayon`), same inputs, same backend: the scaling on this machine's cores.
#[cfg(feature = "rayon")]
fn parallel(c: &mut Criterion) {
    use shading::parallel::ParallelShading;
    let size = 1 << 24;
    let phong = Phong::new(0.6f32, 0.3, ALPHA).unwrap();
    let lambert = Lambert::new(0.8f32).unwrap();
    let lights = [Light::new(Vec3::new(0.3, 0.2, 0.9).normalize())];
    let (soa_n, soa_v) = (
        Soa::new(&directions(size, 1)),
        Soa::new(&directions(size, 2)),
    );
    let (n, v) = (soa_n.directions(), soa_v.directions());
    let l = BatchLights::uniform(&lights);
    let mut out = vec![0.0f32; size];
    let mut group = c.benchmark_group(format!(
        "parallel_16Mi_{}_threads",
        rayon::current_num_threads()
    ));
    group.throughput(Throughput::Elements(size as u64));
    group.sample_size(10);
    let fast = BatchOptions::tier(PowTier::Fast);
    group.bench_function("lambert_serial", |b| {
        b.iter(|| {
            lambert
                .intensity_batch(0.1, &n, &v, &l, &mut out, fast)
                .unwrap()
        })
    });
    group.bench_function("lambert_parallel", |b| {
        b.iter(|| {
            lambert
                .par_intensity_batch(0.1, &n, &v, &l, &mut out, fast)
                .unwrap()
        })
    });
    group.bench_function("phong_fast_serial", |b| {
        b.iter(|| {
            phong
                .intensity_batch(0.1, &n, &v, &l, &mut out, fast)
                .unwrap()
        })
    });
    group.bench_function("phong_fast_parallel", |b| {
        b.iter(|| {
            phong
                .par_intensity_batch(0.1, &n, &v, &l, &mut out, fast)
                .unwrap()
        })
    });
    group.finish();
}

#[cfg(not(feature = "rayon"))]
fn parallel(_c: &mut Criterion) {}

criterion_group!(benches, lambert, phong, parallel);
criterion_main!(benches);
