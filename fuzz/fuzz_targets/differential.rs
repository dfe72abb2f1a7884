//! Differential fuzzing of the batch backends; the decoder and the checks
//! are in `harness/differential.rs` (see there and `fuzz/README.md`).

#![no_main]

#[path = "../harness/bytes.rs"]
#[allow(dead_code)]
mod bytes;
#[path = "../harness/differential.rs"]
#[allow(dead_code)]
mod differential;
#[path = "../../tests/simd_common/mod.rs"]
mod simd_common;
#[path = "../harness/values.rs"]
#[allow(dead_code)]
mod values;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(msg) = differential::check(data) {
        panic!("{msg}");
    }
});
