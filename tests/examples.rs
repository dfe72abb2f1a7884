//! Runs every example (at a small size, into a temporary folder) and checks
//! what it wrote against the models: the picture is a decodable sRGB PNG of
//! the asked size whose every pixel is the model's intensity, encoded; the
//! plot is an SVG with a curve and a legend entry per model; the albedo
//! table agrees with the closed forms and bounds.
//!
//! The examples are compiled into this test as modules (`#[path]`), so
//! the test calls the very code `cargo run --example` runs, through each
//! example's `run(args)`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use shading::{half_vector, Light, Vec3};

#[allow(dead_code)]
#[path = "../examples/albedo_table.rs"]
mod albedo_table;
#[allow(dead_code)]
#[path = "../examples/intensity_plot.rs"]
mod intensity_plot;
#[allow(dead_code)]
#[path = "../examples/lambert_vs_phong.rs"]
mod lambert_vs_phong;
#[allow(dead_code)]
#[path = "../examples/quickstart.rs"]
mod quickstart;

use lambert_vs_phong::{
    decode_srgb, encode_srgb, Disc, Material, Picture, AMBIENT, BACKGROUND, COLUMNS, K_D,
};

/// A fresh folder under the system's temporary one, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("shading-{name}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    fn path(&self, file: &str) -> String {
        self.0.join(file).to_string_lossy().into_owned()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

// ---------------------------------------------------------------------------
// lambert_vs_phong
// ---------------------------------------------------------------------------

/// The decoded PNG: width, height, RGB bytes; checks the format on the way.
fn decode_png(path: &str) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    assert!(info.srgb.is_some(), "the PNG is tagged sRGB");
    let (w, h) = (info.width, info.height);
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut buf).unwrap();
    buf.truncate(frame.buffer_size());
    (w, h, buf)
}

/// Renders through `run` into a temporary file and decodes it.
fn render(extra: &[&str]) -> (Picture, u32, u32, Vec<u8>) {
    let dir = TempDir::new("lambert_vs_phong");
    let out = dir.path("nested/spheres.png");
    let mut a = args(&["--out", &out]);
    a.extend(args(extra));
    let picture = lambert_vs_phong::run(a).unwrap().expect("a picture");
    let (w, h, rgb) = decode_png(&out);
    assert!(rgb == picture.rgb, "the file holds the rendered pixels");
    (picture, w, h, rgb)
}

fn pixel(rgb: &[u8], width: u32, px: u32, py: u32) -> [u8; 3] {
    let i = 3 * (py as usize * width as usize + px as usize);
    [rgb[i], rgb[i + 1], rgb[i + 2]]
}

/// The pixels wholly inside `disc`, with their normals.
fn inside(disc: &Disc, width: u32, height: u32) -> Vec<(u32, u32, Vec3)> {
    let mut pixels = Vec::new();
    for py in 0..height {
        for px in 0..width {
            if let Some((1.0, n)) = disc.sample(px, py) {
                pixels.push((px, py, n));
            }
        }
    }
    pixels
}

/// The 8-bit codes a linear intensity `i` may encode to, allowing for the
/// batch path's rounding (FMA backends differ from the scalar API by a few
/// ULP): the codes of `i ± 1e-5`.
fn codes(i: f32) -> std::ops::RangeInclusive<u8> {
    encode_srgb(i - 1e-5)..=encode_srgb(i + 1e-5)
}

#[test]
fn the_picture_is_a_png_of_the_asked_size() {
    for (size, w, h) in [("256x192", 256, 192), ("100", 100, 75), ("64x96", 64, 96)] {
        let (picture, width, height, rgb) = render(&["--size", size]);
        assert_eq!((width, height), (w, h), "--size {size}");
        assert_eq!(rgb.len(), (w * h * 3) as usize);
        assert!(picture.samples > 0 && picture.ns_per_sample > 0.0);
        assert!(picture.backend.is_available());
    }
}

#[test]
fn every_pixel_is_the_models_intensity_encoded() {
    let (picture, w, h, rgb) = render(&["--size", "400x300"]);
    let v = Vec3::Z;
    let light = picture.light;
    let mut checked = 0;
    for (index, material) in picture.materials.iter().enumerate() {
        let disc = picture.layout.disc_of(index);
        for (px, py, n) in inside(&disc, w, h) {
            let i = material.intensity(n, v, &light);
            assert!(i <= 1.0, "nothing is clipped");
            let [r, g, b] = pixel(&rgb, w, px, py);
            assert!(r == g && g == b, "grey spheres");
            assert!(
                codes(i).contains(&r),
                "{} at ({px}, {py}): {r}, the model's I = {i} encodes to {}",
                material.label(),
                encode_srgb(i)
            );
            checked += 1;
        }
    }
    assert!(checked > 12 * 1000, "{checked} pixels checked");
    // The corners are background.
    for (px, py) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)] {
        assert_eq!(pixel(&rgb, w, px, py), BACKGROUND);
    }
    // The sRGB encoding is the standard's (spot values), and decodes back.
    assert_eq!(encode_srgb(0.0), 0);
    assert_eq!(encode_srgb(1.0), 255);
    assert_eq!(encode_srgb(0.5), 188);
    assert_eq!(encode_srgb(0.002), 7); // the linear segment: 12.92·0.002·255
    assert_eq!(encode_srgb(0.2159), 128); // decode(128) = 0.21586
    for code in 0..=255u8 {
        assert_eq!(encode_srgb(decode_srgb(code)), code);
    }
}

#[test]
fn the_lambert_sphere_is_brightest_where_n_is_l_and_dark_behind() {
    let (picture, w, h, rgb) = render(&["--size", "400x300"]);
    let l = picture.light.direction();
    assert!(matches!(picture.materials[0], Material::Lambert(_)));
    let disc = picture.layout.disc(0, 0);
    let pixels = inside(&disc, w, h);
    // The pixel whose normal is closest to L.
    let &(px, py, n) = pixels
        .iter()
        .max_by(|a, b| a.2.dot(l).total_cmp(&b.2.dot(l)))
        .unwrap();
    let value = pixel(&rgb, w, px, py)[0];
    assert!(n.dot(l) > 0.9995, "a pixel where N ≈ L: N·L = {}", n.dot(l));
    assert!(codes(AMBIENT + K_D * n.dot(l)).contains(&value));
    assert!(codes(AMBIENT + K_D).contains(&value), "I_a + k_d at N = L");
    // It is where the geometry says, and nothing on the sphere is brighter.
    let (ex, ey) = disc.position_of(l);
    assert!((f64::from(px) - ex).abs() <= 1.0 && (f64::from(py) - ey).abs() <= 1.0);
    assert!(pixels
        .iter()
        .all(|&(x, y, _)| pixel(&rgb, w, x, y)[0] <= value));
    // Facing away from the light: the ambient term alone.
    let dark: Vec<_> = pixels.iter().filter(|p| p.2.dot(l) <= 0.0).collect();
    assert!(!dark.is_empty());
    for &&(x, y, _) in &dark {
        assert_eq!(pixel(&rgb, w, x, y)[0], encode_srgb(AMBIENT));
    }
}

/// The centroid of the brightest pixels of sphere `index`, their value,
/// and how many pixels are brighter than the Lambert sphere's maximum.
fn highlight(picture: &Picture, rgb: &[u8], index: usize) -> ((f64, f64), u8, usize) {
    let (w, h) = (picture.layout.width, picture.layout.height);
    let disc = picture.layout.disc_of(index);
    let pixels = inside(&disc, w, h);
    let value = |&(x, y, _): &(u32, u32, Vec3)| pixel(rgb, w, x, y)[0];
    let max = pixels.iter().map(value).max().unwrap();
    let brightest: Vec<_> = pixels.iter().filter(|p| value(p) == max).collect();
    let k = brightest.len() as f64;
    let cx = brightest.iter().map(|p| f64::from(p.0)).sum::<f64>() / k;
    let cy = brightest.iter().map(|p| f64::from(p.1)).sum::<f64>() / k;
    let lambert_max = encode_srgb(AMBIENT + K_D);
    let area = pixels.iter().filter(|p| value(p) > lambert_max).count();
    ((cx, cy), max, area)
}

#[test]
fn the_glossy_spheres_are_brightest_where_r_is_v() {
    let (picture, _, _, rgb) = render(&["--size", "400x300"]);
    let l = picture.light.direction();
    // R = V (= +z) where N is the half vector of L and V.
    let h = half_vector(l, Vec3::Z);
    let mut areas = Vec::new();
    for (index, material) in picture.materials.iter().enumerate() {
        let Some((k_s, alpha)) = material.lobe() else {
            areas.push(0);
            continue;
        };
        let disc = picture.layout.disc_of(index);
        let ((x, y), max, area) = highlight(&picture, &rgb, index);
        let (ex, ey) = disc.position_of(h);
        // The diffuse term's slope pulls the peak of the total towards L by
        // about k_d·sin∠(H, L) / (4α·k_s) rad (Phong; the same for
        // Blinn-Phong at 4α), besides the 8-bit plateau around the peak.
        let phong_alpha = match material {
            Material::BlinnPhong(_) => alpha / 4.0,
            _ => alpha,
        };
        let shift = K_D * h.cross(l).length() / (4.0 * phong_alpha * k_s);
        let tolerance = 2.0 + disc.r * f64::from(shift);
        let distance = ((x - ex).powi(2) + (y - ey).powi(2)).sqrt();
        assert!(
            distance <= tolerance,
            "{}: brightest at ({x:.1}, {y:.1}), R = V at ({ex:.1}, {ey:.1}): {distance:.2} px > {tolerance:.2}",
            material.label()
        );
        // A highlight: brighter than any pixel of the Lambert sphere.
        assert!(max > encode_srgb(AMBIENT + K_D), "{}", material.label());
        areas.push(area);
    }
    let c = COLUMNS as usize;
    // Row 1: the highlight grows with k_s; rows 2 and 3 shrink with α.
    assert!(areas[1] < areas[2] && areas[2] < areas[3], "{areas:?}");
    for row in [1, 2] {
        let a = &areas[row * c..row * c + c];
        assert!(a.windows(2).all(|p| p[0] > p[1]), "row {}: {a:?}", row + 1);
    }
    // Blinn-Phong at 4α matches Phong at α: highlights of similar size.
    for col in 0..c {
        let (phong, blinn) = (areas[c + col] as f64, areas[2 * c + col] as f64);
        assert!(
            (0.5..=2.0).contains(&(blinn / phong)),
            "column {}: Phong {phong} px, Blinn-Phong {blinn} px",
            col + 1
        );
    }
}

#[test]
fn the_light_direction_can_be_changed() {
    let (picture, w, h, rgb) = render(&["--size", "320x240", "--light", "1,0,1"]);
    let l = Vec3::new(1.0, 0.0, 1.0).normalize();
    assert!((picture.light.direction() - l).length() < 1e-6);
    let disc = picture.layout.disc(0, 0);
    let ((x, y), _, _) = highlight(&picture, &rgb, 0);
    let (ex, ey) = disc.position_of(l);
    assert!(x > disc.cx + 0.5 * disc.r, "lit from the right");
    assert!(
        (x - ex).abs() <= 2.0 && (y - ey).abs() <= 2.0,
        "brightest at ({x:.1}, {y:.1}), N = L at ({ex:.1}, {ey:.1})"
    );
    assert_eq!((w, h), (320, 240));
    // The scalar model agrees at the light's own direction.
    let i = picture.materials[0].intensity(l, Vec3::Z, &Light::new(l));
    assert!((i - (AMBIENT + K_D)).abs() < 1e-6);
}

#[test]
fn the_command_line_is_checked() {
    use lambert_vs_phong::Options;
    let defaults = Options::parse(Vec::new()).unwrap().unwrap();
    assert_eq!((defaults.width, defaults.height), (800, 600));
    assert_eq!(defaults.out, PathBuf::from("lambert_vs_phong.png"));
    let o = Options::parse(args(&["--size=1000", "--light", "0,0,2", "-o", "x.png"]))
        .unwrap()
        .unwrap();
    assert_eq!((o.width, o.height, o.light), (1000, 750, Vec3::Z));
    assert_eq!(o.out, PathBuf::from("x.png"));
    assert!(Options::parse(args(&["--help"])).unwrap().is_none());
    assert!(lambert_vs_phong::run(args(&["--help"])).unwrap().is_none());
    for bad in [
        &["--size", "0"][..],
        &["--size", "abc"],
        &["--light", "0,0,0"],
        &["--light", "1,2"],
        &["--out"],
        &["--frobnicate"],
    ] {
        assert!(Options::parse(args(bad)).is_err(), "{bad:?}");
    }
}

// ---------------------------------------------------------------------------
// intensity_plot
// ---------------------------------------------------------------------------

#[test]
fn the_plot_is_an_svg_with_a_curve_and_a_legend_entry_per_model() {
    let dir = TempDir::new("intensity_plot");
    let out = dir.path("lobes.svg");
    let intensity_plot::Plotted { options, curves } =
        intensity_plot::run(args(&["--out", &out, "--size", "640x480"]))
            .unwrap()
            .expect("a plot");
    assert_eq!(options.size, (640, 480));
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.trim_start().starts_with("<svg"), "an SVG document");
    assert!(svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains(r#"width="640""#) && svg.contains(r#"height="480""#));
    // Lambert, 4 Phong lobes, 2 Blinn-Phong lobes.
    assert_eq!(curves.len(), 7);
    for curve in &curves {
        assert!(svg.contains(&curve.label), "legend entry {:?}", curve.label);
    }
    assert!(svg.matches("<polyline").count() >= 5, "the solid curves");
    assert!(
        svg.contains("intensity") && svg.contains("θ (degrees)"),
        "axis labels"
    );
    // The curves are the models' closed forms.
    let cos = |deg: f64| deg.to_radians().cos().max(0.0);
    for (i, curve) in curves.iter().enumerate() {
        let exact = |t: f64| match i {
            0 => cos(t),
            1..=4 => cos(t).powf(f64::from(intensity_plot::PHONG_ALPHAS[i - 1])),
            _ => {
                let alpha = 4.0 * f64::from(intensity_plot::PHONG_ALPHAS[i - 4]);
                cos(t / 2.0).powf(alpha)
            }
        };
        assert_eq!(curve.points.len(), 361);
        for &(t, y) in &curve.points {
            assert!((y - exact(t)).abs() < 2e-5, "{} at {t}°: {y}", curve.label);
        }
    }
    assert!(intensity_plot::Options::parse(args(&["--size", "10x10"])).is_err());
}

// ---------------------------------------------------------------------------
// albedo_table, quickstart
// ---------------------------------------------------------------------------

#[test]
fn the_albedo_table_agrees_with_the_closed_forms() {
    let rows = albedo_table::run(Vec::new()).unwrap().expect("a table");
    assert_eq!(rows.len(), 4 * albedo_table::ANGLES.len());
    for row in &rows {
        assert!(row.passes(), "{row:?}");
        assert!(row.albedo.converged && row.albedo.error <= 1e-8);
    }
    // At normal incidence each form has a closed form it meets to ~1e-12.
    for row in rows.iter().filter(|r| r.theta_degrees == 0.0) {
        assert!(row.deviation().unwrap() < 1e-12, "{row:?}");
    }
    // The popular normalization's gain at n = 8.8 is REFERENCE.md's 1.075.
    assert!((albedo_table::popular_gain(8.8) - 1.075).abs() < 5e-4);
    let text = albedo_table::format_table(&rows, 1e-8);
    assert!(text.contains("28 rows, 0 failed"), "{text}");
    assert!(albedo_table::run(args(&["--tolerance", "-1"])).is_err());
}

#[test]
fn the_quickstart_runs() {
    quickstart::main().unwrap();
}
