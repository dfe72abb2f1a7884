//! The source paper's comparison as a picture: a grid of lit spheres,
//! Lambert's matte model beside Phong's glossy one at several specular
//! coefficients and shininess values, and Blinn-Phong beside Phong at
//! matched highlights, under one directional light.
//!
//! ```text
//! cargo run --release --example lambert_vs_phong
//! cargo run --release --example lambert_vs_phong -- --out spheres.png --size 1200 --light 1,1,1
//! ```
//!
//! | row | column 1 | column 2 | column 3 | column 4 |
//! |---|---|---|---|---|
//! | 1: `k_s` grows | Lambert | Phong `k_s` = 0.15 | Phong `k_s` = 0.3 | Phong `k_s` = 0.5 (all `α` = 20) |
//! | 2: `α` grows | Phong `α` = 3 | `α` = 10 | `α` = 30 | `α` = 100 (all `k_s` = 0.5) |
//! | 3: matched | Blinn-Phong `α` = 12 | `α` = 40 | `α` = 120 | `α` = 400 (4× row 2's) |
//!
//! Every sphere has `k_d` = 0.45 and the scene `I_a` = 0.02, so that
//! `I ≤ 1` everywhere and nothing is clipped. The camera is orthographic,
//! looking down `−z`, so `V = +z` at every pixel; the light direction is
//! `--light x,y,z` (normalized; default `−1,1,1.5`, upper left, in front).
//!
//! Each sphere is shaded in one call of the batch API
//! ([`ShadingModel::intensity_batch`]) over its pixels' normals in
//! structure-of-arrays form, on the best SIMD backend of this CPU (or the
//! one `SHADING_BACKEND` names). The intensities are linear; they are
//! written with the sRGB transfer function (IEC 61966-2-1, not a plain
//! `1/2.2` power), and the PNG is tagged sRGB. Sphere edges are
//! antialiased by blending with the background in linear light by the
//! pixel's coverage; every pixel wholly inside a sphere is exactly the
//! model's intensity, encoded.
//!
//! The example is also a library for `tests/examples.rs`, which checks the
//! picture against the models: hence the `pub` items.

use std::error::Error;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::time::Instant;

use shading::batch::{BatchLights, BatchOptions, Directions, SoaSlices};
use shading::simd::Backend;
use shading::{BlinnPhong, Lambert, Light, Phong, ShadingModel, Vec3};

/// The grid's columns and rows.
pub const COLUMNS: u32 = 4;
/// The grid's rows.
pub const ROWS: u32 = 3;
/// The scene's ambient intensity `I_a`.
pub const AMBIENT: f32 = 0.02;
/// Every sphere's diffuse coefficient `k_d`.
pub const K_D: f32 = 0.45;
/// The background, in sRGB.
pub const BACKGROUND: [u8; 3] = [24, 28, 36];
/// A sphere's radius as a fraction of its cell's smaller side.
pub const RADIUS: f64 = 0.42;
/// The default light direction (normalized when used).
pub const DEFAULT_LIGHT: [f32; 3] = [-1.0, 1.0, 1.5];
/// The default image width (the height is 3/4 of it).
pub const DEFAULT_WIDTH: u32 = 800;
/// How many times the shading pass is timed (the best is reported).
const TIMED_PASSES: usize = 5;

/// A sphere's material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    /// Lambert's matte model.
    Lambert(Lambert),
    /// Phong's glossy model.
    Phong(Phong),
    /// Blinn-Phong.
    BlinnPhong(BlinnPhong),
}

impl Material {
    /// The intensity of one sample through the scalar API (for checks).
    pub fn intensity(&self, n: Vec3, v: Vec3, light: &Light) -> f32 {
        match self {
            Material::Lambert(m) => m.intensity(AMBIENT, n, v, light),
            Material::Phong(m) => m.intensity(AMBIENT, n, v, light),
            Material::BlinnPhong(m) => m.intensity(AMBIENT, n, v, light),
        }
    }

    /// The specular coefficient and shininess (`None` for Lambert).
    pub fn lobe(&self) -> Option<(f32, f32)> {
        match self {
            Material::Lambert(_) => None,
            Material::Phong(m) => Some((m.k_s(), m.shininess())),
            Material::BlinnPhong(m) => Some((m.k_s(), m.shininess())),
        }
    }

    /// A short description.
    pub fn label(&self) -> String {
        match self {
            Material::Lambert(m) => format!("Lambert k_d={}", m.k_d()),
            Material::Phong(m) => format!("Phong k_s={} α={}", m.k_s(), m.shininess()),
            Material::BlinnPhong(m) => format!("Blinn-Phong k_s={} α={}", m.k_s(), m.shininess()),
        }
    }
}

/// The materials of the grid, row by row.
pub fn materials() -> Result<Vec<Material>, shading::Error> {
    let mut grid = vec![Material::Lambert(Lambert::new(K_D)?)];
    for k_s in [0.15, 0.3, 0.5] {
        grid.push(Material::Phong(Phong::new(K_D, k_s, 20.0)?));
    }
    let alphas = [3.0, 10.0, 30.0, 100.0];
    for alpha in alphas {
        grid.push(Material::Phong(Phong::new(K_D, 0.5, alpha)?));
    }
    // Blinn-Phong's N·H is the cosine of half the angle between R and V, so
    // 4 times Phong's exponent gives about the same highlight.
    for alpha in alphas {
        grid.push(Material::BlinnPhong(BlinnPhong::new(
            K_D,
            0.5,
            4.0 * alpha,
        )?));
    }
    Ok(grid)
}

/// The command line.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Where the PNG goes (`--out`, default `lambert_vs_phong.png`).
    pub out: PathBuf,
    /// The image width in pixels (`--size W` or `--size WxH`).
    pub width: u32,
    /// The image height in pixels (`3/4` of the width unless given).
    pub height: u32,
    /// The unit direction to the light (`--light x,y,z`, normalized here).
    pub light: Vec3,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            out: PathBuf::from("lambert_vs_phong.png"),
            width: DEFAULT_WIDTH,
            height: DEFAULT_WIDTH * 3 / 4,
            light: Vec3::from_array(DEFAULT_LIGHT).normalize(),
        }
    }
}

const USAGE: &str = "usage: lambert_vs_phong [--out FILE.png] [--size W|WxH] [--light X,Y,Z]

Renders Lambert, Phong and Blinn-Phong spheres under one directional light
into an sRGB PNG (default: lambert_vs_phong.png, 800x600, light -1,1,1.5).";

impl Options {
    /// Parses the arguments (without the program name); `Ok(None)` for `--help`.
    pub fn parse(args: impl IntoIterator<Item = String>) -> Result<Option<Self>, String> {
        let mut options = Self::default();
        let mut args = args.into_iter();
        let mut height = None;
        while let Some(arg) = args.next() {
            let (flag, inline) = match arg.split_once('=') {
                Some((flag, value)) => (flag.to_string(), Some(value.to_string())),
                None => (arg, None),
            };
            let mut value = || {
                inline
                    .clone()
                    .or_else(|| args.next())
                    .ok_or_else(|| format!("{flag} needs a value\n\n{USAGE}"))
            };
            match flag.as_str() {
                "-h" | "--help" => return Ok(None),
                "--out" | "-o" => options.out = PathBuf::from(value()?),
                "--size" => {
                    let v = value()?;
                    let (w, h) = parse_size(&v)?;
                    options.width = w;
                    height = h;
                }
                "--light" => options.light = parse_direction(&value()?)?,
                other => return Err(format!("unknown argument `{other}`\n\n{USAGE}")),
            }
        }
        options.height = height.unwrap_or((options.width * 3 / 4).max(1));
        Ok(Some(options))
    }
}

/// `W` or `WxH`, each at least 8 pixels and at most 16384.
fn parse_size(text: &str) -> Result<(u32, Option<u32>), String> {
    let number = |s: &str| -> Result<u32, String> {
        match s.trim().parse::<u32>() {
            Ok(n) if (8..=16384).contains(&n) => Ok(n),
            _ => Err(format!(
                "--size: `{s}` is not a number of pixels in 8..=16384"
            )),
        }
    };
    match text.split_once(['x', 'X']) {
        Some((w, h)) => Ok((number(w)?, Some(number(h)?))),
        None => Ok((number(text)?, None)),
    }
}

/// `x,y,z`, normalized; a zero or non-finite vector is an error.
fn parse_direction(text: &str) -> Result<Vec3, String> {
    let parts: Vec<f32> = text
        .split(',')
        .map(|s| s.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("--light `{text}`: {e}"))?;
    let [x, y, z] = parts[..] else {
        return Err(format!("--light `{text}`: expected three numbers x,y,z"));
    };
    let v = Vec3::new(x, y, z);
    let length = v.length();
    if !(length.is_finite() && length > 0.0) {
        return Err(format!("--light `{text}`: not a direction"));
    }
    Ok(v / length)
}

/// The placement of the spheres in an image of `width × height` pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// The image width.
    pub width: u32,
    /// The image height.
    pub height: u32,
}

/// One sphere's disc in the image: centre and radius in pixels (pixel
/// `(px, py)` covers `[px, px+1) × [py, py+1)`; `y` grows downwards).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// The centre's `x`.
    pub cx: f64,
    /// The centre's `y`.
    pub cy: f64,
    /// The radius.
    pub r: f64,
}

impl Layout {
    /// The disc of the sphere in column `col`, row `row`.
    pub fn disc(&self, col: u32, row: u32) -> Disc {
        let x0 = f64::from(col * self.width / COLUMNS);
        let x1 = f64::from((col + 1) * self.width / COLUMNS);
        let y0 = f64::from(row * self.height / ROWS);
        let y1 = f64::from((row + 1) * self.height / ROWS);
        Disc {
            cx: 0.5 * (x0 + x1),
            cy: 0.5 * (y0 + y1),
            r: RADIUS * (x1 - x0).min(y1 - y0),
        }
    }

    /// The disc of the `index`-th sphere, row by row.
    pub fn disc_of(&self, index: usize) -> Disc {
        self.disc(index as u32 % COLUMNS, index as u32 / COLUMNS)
    }
}

impl Disc {
    /// The fraction of pixel `(px, py)` the disc covers (a linear ramp
    /// over one pixel across the rim), and the unit normal to shade it with:
    /// at the pixel's centre, or just inside the rim for an edge pixel.
    pub fn sample(&self, px: u32, py: u32) -> Option<(f32, Vec3)> {
        let dx = (f64::from(px) + 0.5 - self.cx) / self.r;
        let dy = (self.cy - (f64::from(py) + 0.5)) / self.r;
        let d = (dx * dx + dy * dy).sqrt();
        let coverage = (self.r * (1.0 - d) + 0.5).clamp(0.0, 1.0);
        if coverage <= 0.0 {
            return None;
        }
        // Edge pixels take the normal at the rim, slightly inside it.
        let scale = if d > 0.999 { 0.999 / d } else { 1.0 };
        let (x, y) = (dx * scale, dy * scale);
        let z = (1.0 - x * x - y * y).max(0.0).sqrt();
        let n = Vec3::new(x as f32, y as f32, z as f32).normalize();
        Some((coverage as f32, n))
    }

    /// `true` if the pixel lies wholly inside the disc.
    pub fn covers(&self, px: u32, py: u32) -> bool {
        matches!(self.sample(px, py), Some((c, _)) if c >= 1.0)
    }

    /// The pixel (fractional) where the normal is `n`, on the front half.
    pub fn position_of(&self, n: Vec3) -> (f64, f64) {
        (
            self.cx + self.r * f64::from(n.x) - 0.5,
            self.cy - self.r * f64::from(n.y) - 0.5,
        )
    }
}

/// The sRGB encoding of a linear intensity, clamped to `[0, 1]`, to 8 bits
/// (IEC 61966-2-1: linear below 0.0031308, a 2.4 power with an offset above).
pub fn encode_srgb(linear: f32) -> u8 {
    let c = f64::from(linear).clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// The linear value of an 8-bit sRGB code.
pub fn decode_srgb(code: u8) -> f32 {
    let s = f64::from(code) / 255.0;
    let c = if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    };
    c as f32
}

/// What [`render`] produced.
#[derive(Clone, Debug)]
pub struct Picture {
    /// The layout.
    pub layout: Layout,
    /// The materials, row by row.
    pub materials: Vec<Material>,
    /// The light.
    pub light: Light,
    /// RGB, 8 bits per channel, sRGB-encoded, rows top to bottom.
    pub rgb: Vec<u8>,
    /// Samples shaded per pass (every pixel a sphere touches).
    pub samples: usize,
    /// The best pass's time per sample, in nanoseconds.
    pub ns_per_sample: f64,
    /// The backend the batches ran on.
    pub backend: Backend,
}

/// One sphere's pixels: where they go, how much of each the sphere covers,
/// their normals (structure of arrays) and the intensities.
struct SpherePixels {
    index: Vec<usize>,
    coverage: Vec<f32>,
    nx: Vec<f32>,
    ny: Vec<f32>,
    nz: Vec<f32>,
    intensity: Vec<f32>,
}

fn shade(
    material: &Material,
    normals: &Directions<'_, f32>,
    lights: &BatchLights<'_, f32>,
    out: &mut [f32],
) -> Result<(), shading::Error> {
    let view = Directions::Uniform(Vec3::Z);
    let options = BatchOptions::default();
    match material {
        Material::Lambert(m) => m.intensity_batch(AMBIENT, normals, &view, lights, out, options),
        Material::Phong(m) => m.intensity_batch(AMBIENT, normals, &view, lights, out, options),
        Material::BlinnPhong(m) => m.intensity_batch(AMBIENT, normals, &view, lights, out, options),
    }
}

/// Renders the grid for `options` (without writing it).
pub fn render(options: &Options) -> Result<Picture, Box<dyn Error>> {
    let layout = Layout {
        width: options.width,
        height: options.height,
    };
    let materials = materials()?;
    let light = Light::new(options.light);
    let (w, h) = (options.width as usize, options.height as usize);

    // Gather each sphere's pixels.
    let mut spheres = Vec::new();
    for index in 0..materials.len() {
        let disc = layout.disc_of(index);
        let mut s = SpherePixels {
            index: Vec::new(),
            coverage: Vec::new(),
            nx: Vec::new(),
            ny: Vec::new(),
            nz: Vec::new(),
            intensity: Vec::new(),
        };
        let y0 = (disc.cy - disc.r - 1.0).floor().max(0.0) as u32;
        let y1 = ((disc.cy + disc.r + 1.0).ceil() as u32).min(options.height);
        let x0 = (disc.cx - disc.r - 1.0).floor().max(0.0) as u32;
        let x1 = ((disc.cx + disc.r + 1.0).ceil() as u32).min(options.width);
        for py in y0..y1 {
            for px in x0..x1 {
                if let Some((coverage, n)) = disc.sample(px, py) {
                    s.index.push(py as usize * w + px as usize);
                    s.coverage.push(coverage);
                    s.nx.push(n.x);
                    s.ny.push(n.y);
                    s.nz.push(n.z);
                }
            }
        }
        s.intensity = vec![0.0; s.index.len()];
        spheres.push(s);
    }

    // Shade: one batch call per sphere, timed over a few passes.
    let lights = [light];
    let lights = BatchLights::uniform(&lights);
    let samples: usize = spheres.iter().map(|s| s.index.len()).sum();
    let mut best = f64::INFINITY;
    for _ in 0..TIMED_PASSES {
        let start = Instant::now();
        for (material, s) in materials.iter().zip(&mut spheres) {
            let normals = Directions::Soa(SoaSlices::new(&s.nx, &s.ny, &s.nz)?);
            shade(material, &normals, &lights, &mut s.intensity)?;
        }
        best = best.min(start.elapsed().as_secs_f64());
    }

    // Encode: blend edge pixels with the background in linear light.
    let background = BACKGROUND.map(decode_srgb);
    let mut rgb = BACKGROUND.repeat(w * h);
    for s in &spheres {
        for ((&i, &coverage), &intensity) in s.index.iter().zip(&s.coverage).zip(&s.intensity) {
            for (channel, &bg) in rgb[3 * i..3 * i + 3].iter_mut().zip(&background) {
                let linear = intensity.clamp(0.0, 1.0);
                *channel = encode_srgb(coverage * linear + (1.0 - coverage) * bg);
            }
        }
    }

    Ok(Picture {
        layout,
        materials,
        light,
        rgb,
        samples,
        ns_per_sample: best * 1e9 / samples.max(1) as f64,
        backend: Backend::active(),
    })
}

/// Writes `picture` as an 8-bit sRGB PNG to `path` (creating its folder).
pub fn write_png(picture: &Picture, path: &std::path::Path) -> Result<(), Box<dyn Error>> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let file = BufWriter::new(File::create(path)?);
    let mut encoder = png::Encoder::new(file, picture.layout.width, picture.layout.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(&picture.rgb)?;
    writer.finish()?;
    Ok(())
}

/// The whole program: parse, render, write, report. `Ok(None)` for `--help`.
pub fn run(args: impl IntoIterator<Item = String>) -> Result<Option<Picture>, Box<dyn Error>> {
    let Some(options) = Options::parse(args)? else {
        println!("{USAGE}");
        return Ok(None);
    };
    let picture = render(&options)?;
    write_png(&picture, &options.out)?;

    let l = options.light;
    println!(
        "wrote {} ({}×{} pixels, 8-bit sRGB)",
        options.out.display(),
        options.width,
        options.height
    );
    println!(
        "one directional light L = ({:.3}, {:.3}, {:.3}), viewer V = +z (orthographic), I_a = {AMBIENT}, k_d = {K_D}",
        l.x, l.y, l.z
    );
    for row in 0..ROWS as usize {
        let labels: Vec<String> = picture.materials[row * COLUMNS as usize..][..COLUMNS as usize]
            .iter()
            .map(|m| format!("{:<24}", m.label()))
            .collect();
        println!("  row {}: {}", row + 1, labels.join(" ").trim_end());
    }
    println!(
        "shaded {} samples with the batch API on backend {}: {:.2} ns per sample (best of {TIMED_PASSES} passes)",
        picture.samples, picture.backend, picture.ns_per_sample
    );
    println!(
        "gamma: intensities are linear, encoded with the sRGB transfer function \
         (IEC 61966-2-1) and tagged sRGB in the PNG; edges blended in linear light"
    );
    Ok(Some(picture))
}

fn main() {
    if let Err(e) = run(std::env::args().skip(1)) {
        eprintln!("lambert_vs_phong: {e}");
        std::process::exit(2);
    }
}
