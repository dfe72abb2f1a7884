//! Every public constructor, scalar function and `Deserialize` impl on
//! arbitrary values; must never panic. The decoder is in
//! `harness/params.rs` (see there and `fuzz/README.md`).

#![no_main]

#[path = "../harness/bytes.rs"]
#[allow(dead_code)]
mod bytes;
#[path = "../harness/params.rs"]
mod params;
#[path = "../../tests/simd_common/mod.rs"]
mod simd_common;
#[path = "../harness/values.rs"]
#[allow(dead_code)]
mod values;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(msg) = params::check(data) {
        panic!("{msg}");
    }
});
