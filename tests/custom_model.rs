//! A model defined outside the crate runs the generic batch driver (the
//! default of `ShadingModel`'s batch hook), while the built-in models run
//! the drivers compiled in the library (`src/compiled.rs`). Both are the
//! same driver, so a user model that computes exactly what `Phong` does must
//! give `Phong`'s batch results bit for bit, on every backend and tier, and
//! the same errors.

use shading::batch::{BatchLights, BatchOptions, Directions, SoaSlices};
use shading::pow::PowFn;
use shading::simd::Backend;
use shading::{Cosines, Error, Lane, Light, Phong, PowTier, ShadingModel, Vec3};

/// Phong, implemented outside the crate by delegation.
#[derive(Clone, Copy)]
struct UserPhong(Phong);

impl ShadingModel<f32> for UserPhong {
    fn ambient_coefficient(&self) -> f32 {
        self.0.ambient_coefficient()
    }
    fn scaled_powers(&self, light_diffuse: f32, light_specular: f32) -> (f32, f32) {
        self.0.scaled_powers(light_diffuse, light_specular)
    }
    fn light_terms_with<L: Lane<Scalar = f32>>(
        &self,
        c: Cosines<L>,
        scaled_diffuse: L,
        scaled_specular: L,
        pow: impl PowFn<f32>,
    ) -> (L, L) {
        self.0
            .light_terms_with(c, scaled_diffuse, scaled_specular, pow)
    }
    fn light_total_with<L: Lane<Scalar = f32>>(
        &self,
        c: Cosines<L>,
        ambient: L,
        scaled_diffuse: L,
        scaled_specular: L,
        pow: impl PowFn<f32>,
    ) -> L {
        self.0
            .light_total_with(c, ambient, scaled_diffuse, scaled_specular, pow)
    }
    fn lobe_exponent(&self) -> f32 {
        self.0.lobe_exponent()
    }
}

/// `count` unit vectors in the upper hemisphere, as three component arrays
/// (a fixed low-discrepancy pattern: no two alike, grazing ones included).
fn directions(count: usize, seed: f32) -> [Vec<f32>; 3] {
    let mut c: [Vec<f32>; 3] = Default::default();
    for i in 0..count {
        let t = (i as f32 + seed) * 0.618_034;
        let (u, v) = (t.fract(), (t * 7.0 + seed).fract());
        let z = 1.0 - u;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = v * core::f32::consts::TAU;
        let d = Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize();
        c[0].push(d.x);
        c[1].push(d.y);
        c[2].push(d.z);
    }
    c
}

fn bits(values: &[f32]) -> Vec<u32> {
    values.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn a_user_model_runs_the_generic_driver_with_phongs_results() {
    let phong = Phong::new(0.6, 0.3, 37.5).unwrap();
    let user = UserPhong(phong);
    let lights = [Light::new(Vec3::new(0.3, 0.2, 0.9).normalize())];
    let lights = BatchLights::uniform(&lights);
    let mut backends = 0;
    for backend in Backend::ALL {
        if !backend.is_available() {
            println!("backend {backend}: not supported by this CPU: skipped");
            continue;
        }
        backends += 1;
        for tier in [PowTier::Accurate, PowTier::Fast] {
            let options = BatchOptions {
                tier,
                backend: Some(backend),
            };
            for count in [0, 1, 15, 67, 300, 1031] {
                let [nx, ny, nz] = directions(count, 0.25);
                let [vx, vy, vz] = directions(count, 0.75);
                let normals = Directions::Soa(SoaSlices::new(&nx, &ny, &nz).unwrap());
                let per_sample = Directions::Soa(SoaSlices::new(&vx, &vy, &vz).unwrap());
                for view in [per_sample, Directions::Uniform(Vec3::Z)] {
                    let case = format!("{backend} {tier:?} {count} samples");
                    let (mut expected, mut got) = (vec![0.0; count], vec![0.0; count]);
                    phong
                        .intensity_batch(0.1, &normals, &view, &lights, &mut expected, options)
                        .unwrap();
                    user.intensity_batch(0.1, &normals, &view, &lights, &mut got, options)
                        .unwrap();
                    assert_eq!(bits(&got), bits(&expected), "total, {case}");

                    let mut expected = (vec![0.0; count], vec![0.0; count]);
                    let mut got = (vec![0.0; count], vec![0.0; count]);
                    phong
                        .terms_batch(
                            &normals,
                            &view,
                            &lights,
                            &mut expected.0,
                            &mut expected.1,
                            options,
                        )
                        .unwrap();
                    user.terms_batch(&normals, &view, &lights, &mut got.0, &mut got.1, options)
                        .unwrap();
                    assert_eq!(bits(&got.0), bits(&expected.0), "diffuse, {case}");
                    assert_eq!(bits(&got.1), bits(&expected.1), "specular, {case}");
                }
            }
        }
    }
    assert!(backends >= 1, "the scalar backend is always available");
}

#[test]
fn a_user_model_reports_the_same_errors() {
    let phong = Phong::new(0.6, 0.3, 37.5).unwrap();
    let user = UserPhong(phong);
    let lights = [Light::new(Vec3::Z)];
    let lights = BatchLights::uniform(&lights);
    let [x, y, z] = directions(5, 0.5);
    let normals = Directions::Soa(SoaSlices::new(&x, &y, &z).unwrap());
    let view = Directions::Uniform(Vec3::Z);
    let options = BatchOptions::default();
    let (mut expected, mut got) = ([7.0f32; 4], [7.0f32; 4]);
    let want = phong.intensity_batch(0.1, &normals, &view, &lights, &mut expected, options);
    let have = user.intensity_batch(0.1, &normals, &view, &lights, &mut got, options);
    assert!(matches!(
        want,
        Err(Error::LengthMismatch {
            name: "normals",
            len: 5,
            expected: 4
        })
    ));
    assert_eq!(have, want);
    assert_eq!(got, [7.0; 4], "nothing written");
    assert_eq!(expected, [7.0; 4], "nothing written");
}
