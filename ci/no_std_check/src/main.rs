//! The no_std proof: a freestanding x86-64 Linux binary that links no std,
//! no libc and no start files, calls every scalar model of `shading` (built
//! with `default-features = false`) and exits with status 0 through a raw
//! `exit` system call, or with status 1 if a result is not what the
//! formulas say. If anything pulled std in, the link would fail on a
//! duplicate `panic_impl` lang item (our `#[panic_handler]` and std's).
//!
//! Build and run (see `.ci/run`):
//!
//! ```text
//! RUSTFLAGS="-C panic=abort -C link-arg=-nostartfiles -C link-arg=-nostdlib -C link-arg=-static" \
//!   cargo build --target x86_64-unknown-linux-gnu
//! ./target/x86_64-unknown-linux-gnu/debug/no_std_check; echo $?
//! ```

#![no_std]
#![no_main]

use core::hint::black_box;
use core::panic::PanicInfo;

use shading::verify::directional_albedo;
use shading::{
    half_vector, reflect, BlinnPhong, BlinnPhongBrdf, BlinnPhongNormalization, Brdf, DVec3, Frame,
    Lambert, LambertBrdf, Light, ModifiedPhongBrdf, Phong, ShadingModel, Vec3,
};

/// Ends the process with `code` through the `exit_group` system call.
fn exit(code: i32) -> ! {
    // SAFETY: `exit_group` (231) takes one integer argument, never returns,
    // and touches no memory of this process.
    unsafe {
        core::arch::asm!("syscall", in("rax") 231, in("rdi") code, options(noreturn, nostack));
    }
}

/// The value of `result`, or exit with status 2. (Not `unwrap`: its panic
/// message would format the error and pull in core's float formatting,
/// which needs `memcpy` from a libc we do not link.)
fn valid<T, E>(result: Result<T, E>) -> T {
    match result {
        Ok(value) => value,
        Err(_) => exit(2),
    }
}

/// `sqrt(3/4) = cos 30°` (no `f64::sqrt` without std).
const SQRT_3_4: f64 = 0.866_025_403_784_438_6;

/// Every model once, in f32 and f64; `true` if every value is as expected.
fn run() -> bool {
    let mut ok = true;
    let mut check = |value: f64, expected: f64, tolerance: f64| {
        ok &= (black_box(value) - expected).abs() <= tolerance;
    };

    // f32: L at 30° from N, V at the mirror direction (R = V, H = N).
    let n = black_box(Vec3::Z);
    let l = black_box(Vec3::new(0.5, 0.0, 0.866_025_4));
    let v = black_box(Vec3::new(-0.5, 0.0, 0.866_025_4));
    let light = Light::new(l);
    let (n_dot_l, ambient) = (0.866_025_4f64, 0.1f32);
    let lambert = valid(Lambert::new(black_box(0.8f32)));
    let phong = valid(Phong::new(black_box(0.6f32), 0.3, 32.0));
    let blinn = valid(BlinnPhong::new(black_box(0.6f32), 0.3, 128.0));
    let t = lambert.terms(ambient, n, v, &light);
    check(f64::from(t.diffuse), 0.8 * n_dot_l, 1e-6);
    check(
        f64::from(lambert.intensity(ambient, n, v, &light)),
        0.1 + 0.8 * n_dot_l,
        1e-6,
    );
    let t = phong.terms(ambient, n, v, &light);
    check(f64::from(t.specular), 0.3, 1e-4);
    check(
        f64::from(phong.intensity(ambient, n, v, &light)),
        0.1 + 0.6 * n_dot_l + 0.3,
        1e-4,
    );
    let t = blinn.terms(ambient, n, v, &light);
    check(f64::from(t.specular), 0.3, 1e-4);
    check(
        f64::from(blinn.intensity(ambient, n, v, &light)),
        0.1 + 0.6 * n_dot_l + 0.3,
        1e-4,
    );

    // f64, same geometry.
    let (nd, ld, vd) = (
        black_box(DVec3::Z),
        black_box(DVec3::new(0.5, 0.0, SQRT_3_4)),
        black_box(DVec3::new(-0.5, 0.0, SQRT_3_4)),
    );
    let light = Light::new(ld);
    let n_dot_l = SQRT_3_4;
    let lambert = valid(Lambert::new(black_box(0.8f64)));
    let phong = valid(Phong::new(black_box(0.6f64), 0.3, 32.0));
    let blinn = valid(BlinnPhong::new(black_box(0.6f64), 0.3, 128.0));
    check(
        lambert.terms(0.1, nd, vd, &light).diffuse,
        0.8 * n_dot_l,
        1e-12,
    );
    check(
        lambert.intensity(0.1, nd, vd, &light),
        0.1 + 0.8 * n_dot_l,
        1e-12,
    );
    check(phong.terms(0.1, nd, vd, &light).specular, 0.3, 1e-12);
    check(
        phong.intensity(0.1, nd, vd, &light),
        0.1 + 0.6 * n_dot_l + 0.3,
        1e-12,
    );
    check(blinn.terms(0.1, nd, vd, &light).specular, 0.3, 1e-12);
    check(
        blinn.intensity(0.1, nd, vd, &light),
        0.1 + 0.6 * n_dot_l + 0.3,
        1e-12,
    );

    // The three BRDFs, f32 and f64.
    let pi = core::f64::consts::PI;
    let lambert_brdf = valid(LambertBrdf::new(black_box(0.5f32)));
    check(f64::from(lambert_brdf.eval(n, l, v)), 0.5 / pi, 1e-6);
    let phong_brdf = valid(ModifiedPhongBrdf::new(black_box(0.2f32), 0.7, 20.0));
    check(
        f64::from(phong_brdf.eval(n, l, v)),
        0.2 / pi + 0.7 * 22.0 / (2.0 * pi),
        1e-4,
    );
    let norm = BlinnPhongNormalization::Exact;
    let blinn_brdf = valid(BlinnPhongBrdf::new(black_box(0.2f32), 0.7, 20.0, norm));
    let exact = 22.0 * 24.0 / (8.0 * pi * (1.0 / 1024.0 + 20.0));
    check(
        f64::from(blinn_brdf.eval(n, l, v)),
        0.2 / pi + 0.7 * exact,
        1e-4,
    );
    let lambert_brdf = valid(LambertBrdf::new(black_box(0.5f64)));
    check(
        lambert_brdf.eval_times_cos(nd, ld, vd),
        0.5 / pi * n_dot_l,
        1e-12,
    );
    let phong_brdf = valid(ModifiedPhongBrdf::new(black_box(0.2f64), 0.7, 20.0));
    check(
        phong_brdf.eval(nd, ld, vd),
        0.2 / pi + 0.7 * 22.0 / (2.0 * pi),
        1e-12,
    );
    let norm = BlinnPhongNormalization::Popular;
    let blinn_brdf = valid(BlinnPhongBrdf::new(black_box(0.2f64), 0.7, 20.0, norm));
    check(
        blinn_brdf.eval(nd, ld, vd),
        0.2 / pi + 0.7 * 28.0 / (8.0 * pi),
        1e-12,
    );

    // Vector helpers and the frame.
    let r = reflect(l, n);
    check(f64::from((r - v).length()), 0.0, 1e-6);
    let h = half_vector(ld, vd);
    check((h - nd).length(), 0.0, 1e-12);
    let frame = Frame::from_normal(black_box(DVec3::new(1.0, 2.0, 2.0) / 3.0));
    check((frame.to_world(DVec3::Z) - frame.n).length(), 0.0, 1e-12);
    check(
        (frame.to_world(frame.to_local(DVec3::X)) - DVec3::X).length(),
        0.0,
        1e-12,
    );

    // One directional albedo by cubature: Lambert's is k_d at every angle.
    let albedo = directional_albedo(&valid(LambertBrdf::new(0.8f64)), nd, vd, 1e-9);
    check(albedo.value, 0.8, albedo.error + 1e-9);
    ok & albedo.converged
}

/// The process entry point. At entry `rsp` is 16-byte aligned (it points
/// at `argc`), not 8 mod 16 as after a `call`, so this naked function
/// aligns the stack and calls [`start`], which never returns.
#[unsafe(naked)]
#[no_mangle]
pub extern "C" fn _start() -> ! {
    core::arch::naked_asm!(
        "xor ebp, ebp",
        "and rsp, -16",
        "call {start}",
        "ud2",
        start = sym start,
    )
}

/// Runs the checks and exits: 0 if every value is right, 1 otherwise.
extern "C" fn start() -> ! {
    exit(if run() { 0 } else { 1 })
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    exit(101)
}

// `core` requires the platform to provide `memcpy`, `memmove`, `memset`
// and `memcmp`/`bcmp` (libc does, and we link none); the compiler emits calls
// to them, e.g. `directional_albedo` zeroes its stack buffer with `memset`.
// Byte loops suffice here. The volatile accesses keep LLVM from recognizing
// the loops as the very functions they define (which would recurse).

/// # Safety
/// `dest` and `src` valid for `n` bytes and not overlapping.
#[no_mangle]
pub unsafe extern "C" fn memcpy(dest: *mut u8, src: *const u8, n: usize) -> *mut u8 {
    for i in 0..n {
        // SAFETY: `i < n`, in bounds of both buffers by the caller's contract.
        unsafe { dest.add(i).write_volatile(src.add(i).read_volatile()) };
    }
    dest
}

/// # Safety
/// `dest` and `src` valid for `n` bytes; they may overlap.
#[no_mangle]
pub unsafe extern "C" fn memmove(dest: *mut u8, src: *const u8, n: usize) -> *mut u8 {
    if (dest as usize) <= (src as usize) {
        // SAFETY: as `memcpy`; copying forwards never overwrites a byte not yet read.
        unsafe { memcpy(dest, src, n) }
    } else {
        for i in (0..n).rev() {
            // SAFETY: `i < n`; copying backwards never overwrites a byte not yet read.
            unsafe { dest.add(i).write_volatile(src.add(i).read_volatile()) };
        }
        dest
    }
}

/// # Safety
/// `dest` valid for `n` bytes.
#[no_mangle]
pub unsafe extern "C" fn memset(dest: *mut u8, byte: i32, n: usize) -> *mut u8 {
    for i in 0..n {
        // SAFETY: `i < n`, in bounds by the caller's contract.
        unsafe { dest.add(i).write_volatile(byte as u8) };
    }
    dest
}

/// # Safety
/// `a` and `b` valid for `n` bytes.
#[no_mangle]
pub unsafe extern "C" fn memcmp(a: *const u8, b: *const u8, n: usize) -> i32 {
    for i in 0..n {
        // SAFETY: `i < n`, in bounds by the caller's contract.
        let (x, y) = unsafe { (a.add(i).read_volatile(), b.add(i).read_volatile()) };
        if x != y {
            return i32::from(x) - i32::from(y);
        }
    }
    0
}

/// # Safety
/// As [`memcmp`].
#[no_mangle]
pub unsafe extern "C" fn bcmp(a: *const u8, b: *const u8, n: usize) -> i32 {
    // SAFETY: the same contract.
    unsafe { memcmp(a, b, n) }
}

/// With `-C panic=abort` nothing unwinds, but the precompiled `core` still
/// refers to the personality routine; this empty one satisfies the linker.
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}
