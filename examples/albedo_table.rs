//! The directional albedo of each normalized BRDF at several incidence
//! angles, computed by the crate's quadrature (`shading::verify`), beside
//! its closed form or its bound, with the quadrature's error.
//!
//! ```text
//! cargo run --release --example albedo_table
//! cargo run --release --example albedo_table -- --tolerance 1e-10
//! ```
//!
//! The facts checked (see `REFERENCE.md` and the `brdf` module):
//!
//! - Lambert `k_d/π`: `ρ = k_d` at every angle;
//! - modified Phong: `ρ(0°) = k_d + k_s` exactly, and
//!   `k_d + k_s cos θ ≤ ρ(θ) ≤ k_d + k_s` elsewhere;
//! - Blinn-Phong, exact normalization: `ρ(0°) = k_d + k_s` exactly, and at
//!   most the crate's bound `k_d + k_s` elsewhere;
//! - Blinn-Phong, the popular `(n+8)/(8π)`: `ρ(0°) = k_d + g(n)·k_s` with
//!   `g(n) = (n+8)(2^(−n/2)+n)/((n+2)(n+4))`, which peaks at about 1.075
//!   near `n ≈ 8.8` (it gains energy), and at most `k_d + g(n)·k_s`
//!   elsewhere.
//!
//! A row passes when the quadrature's value is within its error estimate
//! (plus 10⁻¹² for rounding) of the closed form, or inside the bounds by
//! that margin. The program exits with status 1 if a row fails.

use std::error::Error;

use shading::verify::{directional_albedo, Albedo};
use shading::{
    BlinnPhongBrdf, BlinnPhongNormalization, Brdf, DVec3, LambertBrdf, ModifiedPhongBrdf,
};

/// The incidence angles, in degrees from the normal.
pub const ANGLES: [f64; 7] = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0];
/// The quadrature's default absolute tolerance.
pub const DEFAULT_TOLERANCE: f64 = 1e-8;
/// Slack for rounding on top of the error estimate.
const ROUNDING: f64 = 1e-12;

/// What a row is compared with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference {
    /// A closed form.
    Exact(f64),
    /// Lower and upper bounds.
    Bounds(f64, f64),
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The BRDF.
    pub brdf: String,
    /// The incidence angle in degrees.
    pub theta_degrees: f64,
    /// The quadrature's result.
    pub albedo: Albedo,
    /// The closed form or bounds.
    pub reference: Reference,
    /// What the reference is, in words.
    pub reference_text: String,
}

impl Row {
    /// `|ρ − exact|` for a closed form, else `None`.
    pub fn deviation(&self) -> Option<f64> {
        match self.reference {
            Reference::Exact(x) => Some((self.albedo.value - x).abs()),
            Reference::Bounds(..) => None,
        }
    }

    /// `true` if the quadrature agrees with the reference within its error.
    pub fn passes(&self) -> bool {
        let a = &self.albedo;
        let margin = a.error + ROUNDING;
        a.converged
            && match self.reference {
                Reference::Exact(x) => (a.value - x).abs() <= margin,
                Reference::Bounds(lo, hi) => a.value >= lo - margin && a.value <= hi + margin,
            }
    }
}

/// The unit viewer direction at `degrees` from `N = +z`.
fn viewer(degrees: f64) -> DVec3 {
    let t = degrees.to_radians();
    DVec3::new(t.sin(), 0.0, t.cos())
}

/// `g(n)`, the popular Blinn-Phong normalization's albedo at normal incidence per unit `k_s`.
pub fn popular_gain(n: f64) -> f64 {
    (n + 8.0) * ((-n / 2.0).exp2() + n) / ((n + 2.0) * (n + 4.0))
}

/// Computes the table at `tolerance`.
pub fn table(tolerance: f64) -> Result<Vec<Row>, shading::Error> {
    let mut rows = Vec::new();
    let mut add = |name: &str,
                   brdf: &dyn Fn(DVec3) -> Albedo,
                   reference: &dyn Fn(f64) -> (Reference, String)| {
        for theta in ANGLES {
            let (reference, reference_text) = reference(theta);
            rows.push(Row {
                brdf: name.to_string(),
                theta_degrees: theta,
                albedo: brdf(viewer(theta)),
                reference,
                reference_text,
            });
        }
    };
    let n = DVec3::Z;

    let (k_d, k_s) = (0.2, 0.7);
    let lambert = LambertBrdf::new(0.8f64)?;
    add(
        "Lambert k_d=0.8",
        &|v| directional_albedo(&lambert, n, v, tolerance),
        &|_| (Reference::Exact(0.8), "= k_d".into()),
    );

    let exponent = 20.0;
    let phong = ModifiedPhongBrdf::new(k_d, k_s, exponent)?;
    add(
        "modified Phong k_d=0.2 k_s=0.7 n=20",
        &|v| directional_albedo(&phong, n, v, tolerance),
        &|theta| {
            if theta == 0.0 {
                (Reference::Exact(k_d + k_s), "= k_d + k_s".into())
            } else {
                let lo = k_d + k_s * theta.to_radians().cos();
                (
                    Reference::Bounds(lo, k_d + k_s),
                    "k_d + k_s cos θ, k_d + k_s".into(),
                )
            }
        },
    );

    let exponent = 80.0;
    let exact = BlinnPhongBrdf::new(k_d, k_s, exponent, BlinnPhongNormalization::Exact)?;
    add(
        "Blinn-Phong exact k_d=0.2 k_s=0.7 n=80",
        &|v| directional_albedo(&exact, n, v, tolerance),
        &|theta| {
            if theta == 0.0 {
                (Reference::Exact(k_d + k_s), "= k_d + k_s".into())
            } else {
                (
                    Reference::Bounds(0.0, exact.albedo_bound()),
                    "= k_d + k_s (albedo_bound)".into(),
                )
            }
        },
    );

    let exponent = 8.8;
    let popular = BlinnPhongBrdf::new(k_d, k_s, exponent, BlinnPhongNormalization::Popular)?;
    let g = popular_gain(exponent);
    add(
        "Blinn-Phong popular k_d=0.2 k_s=0.7 n=8.8",
        &|v| directional_albedo(&popular, n, v, tolerance),
        &|theta| {
            if theta == 0.0 {
                (
                    Reference::Exact(k_d + g * k_s),
                    format!("= k_d + g(n)·k_s, g = {g:.5}"),
                )
            } else {
                (
                    Reference::Bounds(0.0, k_d + g * k_s),
                    "= k_d + g(n)·k_s (albedo_bound)".into(),
                )
            }
        },
    );
    Ok(rows)
}

/// The table as text.
pub fn format_table(rows: &[Row], tolerance: f64) -> String {
    let mut s = format!(
        "Directional albedo ρ(θ_V) = ∫ f(L, V)·(N·L) dω_L by adaptive Gauss–Kronrod cubature \
         (shading::verify::directional_albedo), tolerance {tolerance:e}\n\n"
    );
    s += &format!(
        "{:<42} {:>4}  {:>14}  {:>9}  {:<48} {:>10}  {}\n",
        "BRDF", "θ_V", "ρ (quadrature)", "est. err", "reference", "|ρ − ref|", "check"
    );
    for row in rows {
        let reference = match row.reference {
            Reference::Exact(x) => format!("{x:.10} {}", row.reference_text),
            Reference::Bounds(0.0, hi) => format!("≤ {hi:.10} {}", row.reference_text),
            Reference::Bounds(lo, hi) => format!("[{lo:.4}, {hi:.4}] {}", row.reference_text),
        };
        let deviation = row
            .deviation()
            .map_or_else(|| "-".to_string(), |d| format!("{d:.1e}"));
        s += &format!(
            "{:<42} {:>3}°  {:>14.10}  {:>9.1e}  {:<48} {:>10}  {}\n",
            row.brdf,
            row.theta_degrees,
            row.albedo.value,
            row.albedo.error,
            reference,
            deviation,
            if row.passes() { "ok" } else { "FAILED" }
        );
    }
    let failed = rows.iter().filter(|r| !r.passes()).count();
    let evaluations: u64 = rows.iter().map(|r| r.albedo.evaluations).sum();
    s += &format!(
        "\n{} rows, {} failed; {} BRDF evaluations in all\n",
        rows.len(),
        failed,
        evaluations
    );
    s
}

/// The whole program: parse, compute, print. `Ok(None)` for `--help`.
pub fn run(args: impl IntoIterator<Item = String>) -> Result<Option<Vec<Row>>, Box<dyn Error>> {
    let mut tolerance = DEFAULT_TOLERANCE;
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "-h" | "--help" => {
                println!("usage: albedo_table [--tolerance T]   (default {DEFAULT_TOLERANCE:e})");
                return Ok(None);
            }
            "--tolerance" => {
                let v = args.next().ok_or("--tolerance needs a value")?;
                tolerance = match v.parse::<f64>() {
                    Ok(t) if t > 0.0 && t.is_finite() => t,
                    _ => return Err(format!("--tolerance `{v}`: not a positive number").into()),
                };
            }
            other => return Err(format!("unknown argument `{other}`").into()),
        }
    }
    let rows = table(tolerance)?;
    print!("{}", format_table(&rows, tolerance));
    Ok(Some(rows))
}

fn main() {
    match run(std::env::args().skip(1)) {
        Ok(Some(rows)) if rows.iter().any(|r| !r.passes()) => std::process::exit(1),
        Ok(_) => {}
        Err(e) => {
            eprintln!("albedo_table: {e}");
            std::process::exit(2);
        }
    }
}
