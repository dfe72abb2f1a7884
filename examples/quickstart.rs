//! Lambert, Phong and Blinn-Phong side by side: the intensity of each as the
//! viewer moves through the plane of the normal and the light, and the
//! directional albedo of a normalized BRDF by numerical integration.
//!
//! Run with `cargo run --release --example quickstart`.

use shading::verify::directional_albedo;
use shading::{BlinnPhong, DVec3, Lambert, Light, ModifiedPhongBrdf, Phong, ShadingModel, Vec3};

/// The unit vector at `degrees` from the normal `+z`, in the x-z plane.
fn in_plane(degrees: f32) -> Vec3 {
    let a = degrees.to_radians();
    Vec3::new(a.sin(), 0.0, a.cos())
}

pub fn main() -> Result<(), shading::Error> {
    let ambient = 0.1; // the scene's ambient intensity I_a
    let lambert = Lambert::new(0.6)?; // k_d
    let phong = Phong::new(0.6, 0.3, 32.0)?; // k_d, k_s, α
                                             // Blinn-Phong needs about 4 times Phong's α for a similar highlight.
    let blinn = BlinnPhong::new(0.6, 0.3, 128.0)?;

    let n = Vec3::Z;
    let light = Light::new(in_plane(30.0)); // unit L, i_d = i_s = 1

    println!("I_a = {ambient}, k_d = 0.6, k_s = 0.3; Phong α = 32, Blinn-Phong α = 128");
    println!("light at +30° from N; its mirror direction is at -30°");
    println!();
    println!(
        "{:>7}  {:>8}  {:>8}  {:>11}",
        "viewer", "Lambert", "Phong", "Blinn-Phong"
    );
    for degrees in (-90..=90).step_by(10) {
        let v = in_plane(degrees as f32);
        println!(
            "{:>6}°  {:>8.4}  {:>8.4}  {:>11.4}",
            degrees,
            lambert.intensity(ambient, n, v, &light),
            phong.intensity(ambient, n, v, &light),
            blinn.intensity(ambient, n, v, &light),
        );
    }

    // The normalized (energy-conserving) modified Phong BRDF reflects exactly
    // k_d + k_s at normal incidence; integrate it over the hemisphere.
    let brdf = ModifiedPhongBrdf::new(0.5f64, 0.4, 50.0)?;
    let albedo = directional_albedo(&brdf, DVec3::Z, DVec3::Z, 1e-8);
    println!();
    println!(
        "modified Phong BRDF (k_d = 0.5, k_s = 0.4, n = 50): directional albedo at normal \
         incidence {:.8} ± {:.1e} (exact: 0.9), {} BRDF evaluations",
        albedo.value, albedo.error, albedo.evaluations
    );
    Ok(())
}
