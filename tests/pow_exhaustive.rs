//! Every `f32` in `[0, 1]` (bit patterns `0..=0x3f80_0000`) raised to
//! α ∈ {0.5, 1, 2, 8, 32, 37.5, 128, 1000} in both tiers, on the portable
//! `F32x16` lanes (the same algorithm as every backend) and through the
//! best backend in chunked batches, against the `f64` oracle
//! `(x as f64).powf(α as f64)` (computed once per input and shared by all
//! routes and tiers).
//!
//! Bounds (`shading::pow`): accurate ≤ 1 ULP of the correctly rounded
//! oracle (`+0` where it is below `2^-126`); fast relative `1e-5` where
//! `x^α ≥ 2^-20`, absolute `1e-11` below, and for integral α (repeated
//! squaring, as `FastPow` chooses) relative `(α−1)·2^-24` where the result
//! is normal and not flushed (`+0` allowed below `1.04·2^-126`).
//!
//! Slow (about 10⁹ inputs × 8 exponents), so gated: it runs only with
//! `SHADING_EXHAUSTIVE=1`, e.g.
//! `SHADING_EXHAUSTIVE=1 cargo test --release --test pow_exhaustive -- --nocapture`.
//! `SHADING_EXHAUSTIVE_STRIDE=k` tests every k-th bit pattern (a quick
//! smoke run); the default 1 is every one. `.ci/run` runs the whole sweep
//! on its release build with `-C target-cpu=native` (about 6 minutes of
//! `f64` `powf` on two cores).

mod simd_common;

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use shading::pow::{FastPow, PowFn};
use shading::simd::Backend;
use shading::wide::F32x16;
use shading::{Lane, PowTier};
use simd_common::{PowProbe, MIN_NORMAL, SQUARING_FLUSH_EDGE, U};

const ALPHAS: [f32; 8] = [0.5, 1.0, 2.0, 8.0, 32.0, 37.5, 128.0, 1000.0];
const LAST: u32 = 0x3f80_0000;
const CHUNK: u32 = 1 << 16;

/// The four ways a result is computed.
const ROUTES: [&str; 4] = [
    "F32x16 accurate",
    "F32x16 fast",
    "best backend accurate",
    "best backend fast",
];

fn is_accurate(route: usize) -> bool {
    route.is_multiple_of(2)
}

/// The running worst cases of one (α, route).
#[derive(Clone, Debug, Default)]
struct Worst {
    checked: u64,
    /// Accurate: the largest distance in ULPs from the oracle's `f32`.
    max_ulp: u64,
    max_ulp_x: f32,
    /// Fast: the largest relative error where `x^α ≥ 2^-20` ...
    max_rel: f64,
    max_rel_x: f32,
    /// ... and the largest absolute error below.
    max_abs: f64,
    max_abs_x: f32,
    /// Fast, integral α: the largest relative error where `x^α ≥ 2^-126`
    /// and the result is not flushed to 0 (the repeated squaring's bound is
    /// `(α−1)·2^-24`) ...
    max_sq_rel: f64,
    max_sq_x: f32,
    /// ... and how many normal results (`x^α ≥ 2^-126`) were flushed to 0.
    flushed: u64,
    violations: u64,
    examples: Vec<String>,
}

impl Worst {
    fn merge(&mut self, o: &Worst) {
        self.checked += o.checked;
        if o.max_ulp > self.max_ulp {
            (self.max_ulp, self.max_ulp_x) = (o.max_ulp, o.max_ulp_x);
        }
        if o.max_rel > self.max_rel {
            (self.max_rel, self.max_rel_x) = (o.max_rel, o.max_rel_x);
        }
        if o.max_abs > self.max_abs {
            (self.max_abs, self.max_abs_x) = (o.max_abs, o.max_abs_x);
        }
        if o.max_sq_rel > self.max_sq_rel {
            (self.max_sq_rel, self.max_sq_x) = (o.max_sq_rel, o.max_sq_x);
        }
        self.flushed += o.flushed;
        self.violations += o.violations;
        for e in &o.examples {
            if self.examples.len() < 8 {
                self.examples.push(e.clone());
            }
        }
    }

    fn violation(&mut self, msg: impl FnOnce() -> String) {
        self.violations += 1;
        if self.examples.len() < 8 {
            self.examples.push(msg());
        }
    }
}

/// The accurate-tier distance of `got` from the oracle in ULPs: from the
/// correctly rounded `f32` of `exact`, or from `+0` where `exact < 2^-126`
/// (a result of exactly `2^-126` there is the neighbour at that scale when
/// `exact` is within one ULP below it, and counts as 1).
fn accurate_ulps(exact: f64, got: f32) -> u64 {
    if got.is_nan() || got.is_sign_negative() && got != 0.0 {
        return u64::MAX;
    }
    let want = if exact < MIN_NORMAL {
        0.0
    } else {
        exact as f32
    };
    if want == 0.0 && got == f32::MIN_POSITIVE && exact >= MIN_NORMAL * (1.0 - U) {
        return 1;
    }
    u64::from(want.to_bits().abs_diff(got.to_bits()))
}

#[allow(clippy::too_many_arguments)]
fn judge(
    w: &mut Worst,
    route: usize,
    alpha: f32,
    squaring: bool,
    xs: &[f32],
    exact: &[f64],
    got: &[f32],
) {
    for ((&x, &e), &g) in xs.iter().zip(exact).zip(got) {
        w.checked += 1;
        if is_accurate(route) {
            let d = accurate_ulps(e, g);
            if d > w.max_ulp {
                (w.max_ulp, w.max_ulp_x) = (d, x);
            }
            if d > 1 {
                w.violation(|| {
                    format!(
                        "{x:e} ({:#010x})^{alpha}: exact {e:e}, got {g:e} ({:#010x}): {d} ULP",
                        x.to_bits(),
                        g.to_bits()
                    )
                });
            }
            continue;
        }
        let gd = f64::from(g);
        let mut bad = !gd.is_finite();
        if e >= 2f64.powi(-20) {
            let rel = (gd - e).abs() / e;
            if rel > w.max_rel {
                (w.max_rel, w.max_rel_x) = (rel, x);
            }
            bad |= rel > 1e-5;
        } else {
            let abs = (gd - e).abs();
            if abs > w.max_abs {
                (w.max_abs, w.max_abs_x) = (abs, x);
            }
            bad |= abs > 1e-11;
        }
        if squaring && e >= MIN_NORMAL {
            if g == 0.0 {
                w.flushed += 1;
                bad |= e >= SQUARING_FLUSH_EDGE;
            } else {
                let rel = (gd - e).abs() / e;
                if rel > w.max_sq_rel {
                    (w.max_sq_rel, w.max_sq_x) = (rel, x);
                }
                bad |= rel > (f64::from(alpha) - 1.0) * U;
            }
        }
        if bad {
            w.violation(|| {
                format!(
                    "{x:e} ({:#010x})^{alpha}: exact {e:e}, got {g:e} (rel {:e})",
                    x.to_bits(),
                    (gd - e).abs() / e
                )
            });
        }
    }
}

fn portable(xs: &[f32], out: &mut [f32], f: impl Fn(F32x16) -> F32x16) {
    for (x, o) in xs.chunks(16).zip(out.chunks_mut(16)) {
        if x.len() == 16 {
            f(F32x16::load(x)).store(o);
        } else {
            let mut buf = [1.0f32; 16];
            buf[..x.len()].copy_from_slice(x);
            let mut res = [0.0f32; 16];
            f(F32x16::load(&buf)).store(&mut res);
            o.copy_from_slice(&res[..x.len()]);
        }
    }
}

#[test]
fn every_f32_in_the_unit_interval() {
    if std::env::var("SHADING_EXHAUSTIVE").as_deref() != Ok("1") {
        println!("skipped: set SHADING_EXHAUSTIVE=1");
        return;
    }
    let stride: u32 = std::env::var("SHADING_EXHAUSTIVE_STRIDE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
        .max(1);
    let best = Backend::best();
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get().min(2));
    let start = Instant::now();
    let next = AtomicU32::new(0);
    let results: Mutex<Vec<Vec<Worst>>> =
        Mutex::new(vec![vec![Worst::default(); ROUTES.len()]; ALPHAS.len()]);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                let mut local = vec![vec![Worst::default(); ROUTES.len()]; ALPHAS.len()];
                let mut probe = PowProbe::new();
                let mut xs = Vec::with_capacity(CHUNK as usize);
                let mut exact = vec![0.0f64; CHUNK as usize];
                let mut got = vec![0.0f32; CHUNK as usize];
                loop {
                    let first = next.fetch_add(CHUNK, Ordering::Relaxed);
                    if first > LAST {
                        break;
                    }
                    let last = (first + CHUNK - 1).min(LAST);
                    xs.clear();
                    xs.extend(
                        (first..=last)
                            .filter(|b| b % stride == 0)
                            .map(f32::from_bits),
                    );
                    let n = xs.len();
                    for (ai, &alpha) in ALPHAS.iter().enumerate() {
                        let a64 = f64::from(alpha);
                        for (e, &x) in exact.iter_mut().zip(&xs) {
                            *e = f64::from(x).powf(a64);
                        }
                        let fast = FastPow::new(alpha);
                        let squaring = alpha.fract() == 0.0 && alpha <= 128.0;
                        for (route, worst) in local[ai].iter_mut().enumerate() {
                            let out = &mut got[..n];
                            match route {
                                0 => portable(&xs, out, |x| x.pow_accurate(alpha)),
                                1 => portable(&xs, out, |x| fast.pow(x, alpha)),
                                _ => {
                                    let tier = if route == 2 {
                                        PowTier::Accurate
                                    } else {
                                        PowTier::Fast
                                    };
                                    probe.run(best, tier, alpha, &xs, out).unwrap();
                                }
                            }
                            judge(worst, route, alpha, squaring, &xs, &exact[..n], out);
                        }
                    }
                }
                let mut r = results.lock().unwrap();
                for (ai, row) in local.iter().enumerate() {
                    for (route, w) in row.iter().enumerate() {
                        r[ai][route].merge(w);
                    }
                }
            });
        }
    });
    let elapsed = start.elapsed();
    let results = results.into_inner().unwrap();
    let mut report = format!(
        "\nexhaustive x^α over every {}f32 in [0, 1] ({} inputs per α), {threads} threads, \
         best backend {best}: {:.1?}\n",
        if stride == 1 {
            String::new()
        } else {
            format!("{stride}-th ")
        },
        results[0][0].checked,
        elapsed
    );
    report.push_str(&format!(
        "{:<7} {:<22} {:>8} {:>28} {:>10} {:>28} {:>10} {:>28} {:>10} {:>28} {:>7} {:>6}\n",
        "α",
        "route",
        "max ULP",
        "at x",
        "max rel",
        "at x",
        "max abs",
        "at x",
        "squar.rel",
        "at x",
        "flushed",
        "viol."
    ));
    let at = |x: f32| format!("{x:e} ({:#010x})", x.to_bits());
    let mut violations = Vec::new();
    for (ai, &alpha) in ALPHAS.iter().enumerate() {
        for (route, name) in ROUTES.iter().enumerate() {
            let w = &results[ai][route];
            let sq = alpha.fract() == 0.0 && alpha <= 128.0 && !is_accurate(route);
            let dash = || "-".to_string();
            let (ulp, ulp_x, rel, rel_x, abs, abs_x) = if is_accurate(route) {
                (
                    w.max_ulp.to_string(),
                    at(w.max_ulp_x),
                    dash(),
                    dash(),
                    dash(),
                    dash(),
                )
            } else {
                (
                    dash(),
                    dash(),
                    format!("{:.3e}", w.max_rel),
                    at(w.max_rel_x),
                    format!("{:.3e}", w.max_abs),
                    at(w.max_abs_x),
                )
            };
            let (sq_rel, sq_x, flushed) = if sq {
                (
                    format!("{:.3e}", w.max_sq_rel),
                    at(w.max_sq_x),
                    w.flushed.to_string(),
                )
            } else {
                (dash(), dash(), dash())
            };
            report.push_str(&format!(
                "{alpha:<7} {name:<22} {ulp:>8} {ulp_x:>28} {rel:>10} {rel_x:>28} {abs:>10} {abs_x:>28} {sq_rel:>10} {sq_x:>28} {flushed:>7} {:>6}\n",
                w.violations
            ));
            if w.violations > 0 {
                violations.push(format!(
                    "α = {alpha}, {name}: {} violations, e.g.\n  {}",
                    w.violations,
                    w.examples.join("\n  ")
                ));
            }
        }
    }
    report.push_str(
        "(max rel: fast tier where x^α ≥ 2^-20, bound 1e-5; max abs: below 2^-20, bound 1e-11; \
         squar. rel: fast tier, integral α, where x^α ≥ 2^-126 and the result is not flushed, \
         bound (α−1)·2^-24; flushed: normal results x^α ≥ 2^-126 returned as 0, which the docs \
         allow only below 1.04·2^-126)\n",
    );
    println!("{report}");
    assert!(
        violations.is_empty(),
        "documented bounds violated:\n{}",
        violations.join("\n")
    );
}
