//! Intensity against angle for each model, as an SVG plot: Lambert's
//! cosine, Phong's lobe for several shininess values `α`, and Blinn-Phong's
//! lobe at `4α` beside them (matched highlights).
//!
//! ```text
//! cargo run --release --example intensity_plot
//! cargo run --release --example intensity_plot -- --out lobes.svg --size 1200x800
//! ```
//!
//! Every curve comes from the crate's scalar API with unit coefficients
//! and no ambient term, in the plane of incidence (`N = +z`):
//!
//! - Lambert (`k_d = 1`): the diffuse term with the light at angle `θ`
//!   from `N`: `max(cos θ, 0)`;
//! - Phong (`k_s = 1`): the specular term with the light along `N` (so
//!   `R = N`) and the viewer at `θ` from `R`: `cos^α θ`;
//! - Blinn-Phong (`k_s = 1`): the same setup, where `N·H = cos(θ/2)`:
//!   `cos^α'(θ/2)`, with `α' = 4α` matching Phong's `α` near the peak.
//!
//! The plot is drawn by `plotters` (SVG backend).

use std::error::Error;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use shading::{BlinnPhong, Lambert, Light, Phong, ShadingModel, Vec3};

/// Phong's shininess values (as in the `lambert_vs_phong` picture);
/// Blinn-Phong's are 4 times the middle two.
pub const PHONG_ALPHAS: [f32; 4] = [3.0, 10.0, 30.0, 100.0];
/// The angles plotted, in degrees: `-90..=90` in steps of this.
pub const STEP_DEGREES: f64 = 0.5;

/// The command line.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Where the SVG goes (`--out`, default `intensity_plot.svg`).
    pub out: PathBuf,
    /// The plot's width and height in pixels (`--size WxH`, default 900x600).
    pub size: (u32, u32),
}

const USAGE: &str = "usage: intensity_plot [--out FILE.svg] [--size WxH]

Plots intensity against angle for Lambert, Phong and Blinn-Phong as an SVG
(default: intensity_plot.svg, 900x600).";

impl Options {
    /// Parses the arguments (without the program name); `Ok(None)` for `--help`.
    pub fn parse(args: impl IntoIterator<Item = String>) -> Result<Option<Self>, String> {
        let mut options = Self {
            out: PathBuf::from("intensity_plot.svg"),
            size: (900, 600),
        };
        let mut args = args.into_iter();
        while let Some(arg) = args.next() {
            let mut value = || {
                args.next()
                    .ok_or_else(|| format!("{arg} needs a value\n\n{USAGE}"))
            };
            match arg.as_str() {
                "-h" | "--help" => return Ok(None),
                "--out" | "-o" => options.out = PathBuf::from(value()?),
                "--size" => {
                    let v = value()?;
                    let parse = |s: &str| match s.trim().parse::<u32>() {
                        Ok(n) if (200..=8192).contains(&n) => Ok(n),
                        _ => Err(format!(
                            "--size: `{s}` is not a number of pixels in 200..=8192"
                        )),
                    };
                    let (w, h) = v
                        .split_once(['x', 'X'])
                        .ok_or_else(|| format!("--size `{v}`: expected WxH"))?;
                    options.size = (parse(w)?, parse(h)?);
                }
                other => return Err(format!("unknown argument `{other}`\n\n{USAGE}")),
            }
        }
        Ok(Some(options))
    }
}

/// One plotted curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// The legend's text.
    pub label: String,
    /// `(θ in degrees, intensity)`.
    pub points: Vec<(f64, f64)>,
}

/// The unit vector at `degrees` from `+z` in the x-z plane.
fn in_plane(degrees: f64) -> Vec3 {
    let a = degrees.to_radians();
    Vec3::new(a.sin() as f32, 0.0, a.cos() as f32)
}

fn angles() -> impl Iterator<Item = f64> {
    let steps = (180.0 / STEP_DEGREES).round() as i32;
    (0..=steps).map(|i| -90.0 + f64::from(i) * STEP_DEGREES)
}

/// The curves, from the models.
pub fn curves() -> Result<Vec<Curve>, shading::Error> {
    let n = Vec3::Z;
    let mut curves = Vec::new();

    let lambert: Lambert = Lambert::new(1.0)?;
    curves.push(Curve {
        label: "Lambert: max(cos θ, 0)".into(),
        points: angles()
            .map(|t| {
                let light = Light::new(in_plane(t));
                (t, f64::from(lambert.terms(0.0, n, n, &light).diffuse))
            })
            .collect(),
    });

    // The light along N, so R = N, and the viewer at θ from it.
    let light = Light::new(n);
    for alpha in PHONG_ALPHAS {
        let phong: Phong = Phong::new(0.0, 1.0, alpha)?;
        curves.push(Curve {
            label: format!("Phong α = {alpha}: cos^α θ"),
            points: angles()
                .map(|t| {
                    (
                        t,
                        f64::from(phong.terms(0.0, n, in_plane(t), &light).specular),
                    )
                })
                .collect(),
        });
    }
    for alpha in &PHONG_ALPHAS[1..3] {
        let blinn: BlinnPhong = BlinnPhong::new(0.0, 1.0, 4.0 * alpha)?;
        curves.push(Curve {
            label: format!(
                "Blinn-Phong α = {}: cos^α(θ/2) ≈ Phong α = {alpha}",
                4.0 * alpha
            ),
            points: angles()
                .map(|t| {
                    (
                        t,
                        f64::from(blinn.terms(0.0, n, in_plane(t), &light).specular),
                    )
                })
                .collect(),
        });
    }
    Ok(curves)
}

/// Draws `curves` into an SVG file at `path` of `size` pixels.
pub fn plot(curves: &[Curve], path: &Path, size: (u32, u32)) -> Result<(), Box<dyn Error>> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Intensity against angle (k_d = k_s = 1, i_d = i_s = 1, I_a = 0)",
            ("sans-serif", 22),
        )
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(56)
        .build_cartesian_2d(-90.0f64..90.0, 0.0f64..1.5)?;
    chart
        .configure_mesh()
        .x_desc("θ (degrees): ∠(N, L) for Lambert; ∠(R, V) for the lobes, light along N")
        .y_desc("intensity")
        .x_labels(13)
        .y_labels(16)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;

    // Lambert black, the Phong curves in four colours, and each
    // Blinn-Phong curve dashed in the colour of the Phong curve it matches.
    let palette = [
        RGBColor(0, 0, 0),
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
    ];
    for (i, curve) in curves.iter().enumerate() {
        let color = palette[i % palette.len()];
        let style = color.stroke_width(2);
        let blinn = curve.label.starts_with("Blinn");
        let series = if blinn {
            chart.draw_series(DashedLineSeries::new(
                curve.points.iter().copied(),
                8,
                5,
                style,
            ))?
        } else {
            chart.draw_series(LineSeries::new(curve.points.iter().copied(), style))?
        };
        let legend = move |(x, y): (i32, i32)| {
            let (a, b) = if blinn { (8, 13) } else { (11, 11) };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (a, 0)], color.stroke_width(2))
                + PathElement::new(vec![(b, 0), (21, 0)], color.stroke_width(2))
        };
        series.label(curve.label.clone()).legend(legend);
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
    root.present()?;
    Ok(())
}

/// What [`run`] plotted.
#[derive(Clone, Debug, PartialEq)]
pub struct Plotted {
    /// The command line.
    pub options: Options,
    /// The curves drawn.
    pub curves: Vec<Curve>,
}

/// The whole program: parse, compute, plot. `Ok(None)` for `--help`.
pub fn run(args: impl IntoIterator<Item = String>) -> Result<Option<Plotted>, Box<dyn Error>> {
    let Some(options) = Options::parse(args)? else {
        println!("{USAGE}");
        return Ok(None);
    };
    let curves = curves()?;
    plot(&curves, &options.out, options.size)?;
    println!(
        "wrote {} ({}×{} SVG): {} curves",
        options.out.display(),
        options.size.0,
        options.size.1,
        curves.len()
    );
    for curve in &curves {
        println!("  {}", curve.label);
    }
    Ok(Some(Plotted { options, curves }))
}

fn main() {
    if let Err(e) = run(std::env::args().skip(1)) {
        eprintln!("intensity_plot: {e}");
        std::process::exit(2);
    }
}
