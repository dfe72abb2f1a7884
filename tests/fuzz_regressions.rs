//! The fuzz targets' inputs replayed under plain `cargo test`, without
//! libFuzzer or nightly: every file in `fuzz/regressions/<target>/` (inputs
//! that once failed, kept so they cannot fail again) and in
//! `fuzz/corpus/<target>/` (the generated seeds) goes through the same
//! decoder and checks as the fuzz target (`fuzz/harness/*.rs`, included
//! here by path). See `fuzz/README.md`.
//!
//! With debug assertions on (as here), calls whose unit-vector
//! preconditions the crate checks with `debug_assert!` are skipped for
//! inputs that violate them; the fuzz builds (`cargo fuzz run -O`) make
//! them. The `params` target's deserialization part needs the `serde`
//! feature (`cargo test --all-features --test fuzz_regressions`).

// The harness compares with negated partial orders on purpose (a NaN must
// fail the check), and indexes parallel buffers by sample; the other two
// are style lints on test-only code.
#![allow(
    clippy::neg_cmp_op_on_partial_ord,
    clippy::nonminimal_bool,
    clippy::needless_range_loop,
    clippy::type_complexity
)]

mod simd_common;

#[path = "../fuzz/harness/bytes.rs"]
#[allow(dead_code)]
mod bytes;
#[path = "../fuzz/harness/corpus.rs"]
mod corpus;
#[path = "../fuzz/harness/differential.rs"]
mod differential;
#[path = "../fuzz/harness/params.rs"]
mod params;
#[path = "../fuzz/harness/values.rs"]
#[allow(dead_code)]
mod values;

use std::fs;
use std::path::{Path, PathBuf};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

/// The files of `fuzz/<kind>/<target>/`, sorted (none if it is missing).
fn files(kind: &str, target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = fuzz_dir().join(kind).join(target);
    let mut out: Vec<(PathBuf, Vec<u8>)> = match fs::read_dir(&dir) {
        Ok(entries) => entries
            .map(|e| e.expect("a readable directory entry").path())
            .filter(|p| p.is_file() && p.extension().is_none_or(|x| x != "md"))
            .map(|p| {
                let data = fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                (p, data)
            })
            .collect(),
        Err(_) => Vec::new(),
    };
    out.sort();
    out
}

/// Every saved input of `target`: the regressions, then the corpus.
fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let mut all = files("regressions", target);
    all.extend(files("corpus", target));
    assert!(
        !all.is_empty(),
        "no inputs for {target} under {}",
        fuzz_dir().display()
    );
    all
}

fn replay<T>(target: &str, check: impl Fn(&[u8]) -> Result<T, String>) -> Vec<T> {
    let mut failures = Vec::new();
    let mut results = Vec::new();
    for (path, data) in inputs(target) {
        match check(&data) {
            Ok(r) => results.push(r),
            Err(msg) => failures.push(format!("{}:\n{msg}", path.display())),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of the {target} inputs fail:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
    results
}

#[test]
fn differential_inputs_pass() {
    let summaries = replay("differential", differential::check);
    let judged: usize = summaries.iter().map(|s| s.judged).sum();
    let unbounded: usize = summaries.iter().map(|s| s.unbounded).sum();
    let rejected = summaries.iter().filter(|s| s.rejected).count();
    let errors = summaries.iter().filter(|s| s.error_case).count();
    println!(
        "differential: {} inputs, {judged} results in their bounds, {unbounded} unbounded, \
         {rejected} rejected by a constructor, {errors} expected errors",
        summaries.len()
    );
    // The corpus exercises every path: a replay that checks nothing is a
    // broken replay.
    assert!(judged > 1000 && rejected > 0 && errors > 0);
}

#[test]
fn params_inputs_pass() {
    let ops: usize = replay("params", params::check).iter().sum();
    println!("params: {ops} operations");
    assert!(ops > 100);
}

/// The differential checks can fail: each kind of fault, injected into one
/// backend's results, is reported with its tag, on every input where it
/// applies.
#[test]
fn differential_checks_catch_injected_faults() {
    use differential::Fault;
    for (fault, tag) in [
        (Fault::Value, "[reference]"),
        (Fault::Padding, "[untouched]"),
        (Fault::Ulp, "[bitwise]"),
    ] {
        let (mut applied, mut caught) = (0, 0);
        for (path, data) in inputs("differential") {
            match differential::check_with(&data, fault) {
                Ok(s) => assert!(
                    !s.fault_applied,
                    "{fault:?} applied to {} but not caught",
                    path.display()
                ),
                Err(msg) => {
                    applied += 1;
                    assert!(msg.contains(tag), "{fault:?} on {}: {msg}", path.display());
                    caught += 1;
                }
            }
        }
        println!("{fault:?}: caught on {caught} of {applied} inputs it applied to");
        assert!(caught >= 10, "{fault:?} applied to only {applied} inputs");
    }
}

/// `fuzz/corpus/` is exactly what `fuzz/harness/corpus.rs` generates; with
/// `SHADING_FUZZ_WRITE_CORPUS=1` this test writes it instead.
#[test]
fn corpus_matches_its_generator() {
    let seeds = corpus::seeds();
    let write = std::env::var_os("SHADING_FUZZ_WRITE_CORPUS").is_some_and(|v| v == "1");
    for target in ["differential", "params"] {
        let dir = fuzz_dir().join("corpus").join(target);
        let want: Vec<(PathBuf, &[u8])> = seeds
            .iter()
            .filter(|s| s.0 == target)
            .map(|s| (dir.join(&s.1), s.2.as_slice()))
            .collect();
        if write {
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).expect("create the corpus directory");
            for (path, data) in &want {
                fs::write(path, data).expect("write a seed");
            }
        }
        let have = files("corpus", target);
        let mut want_sorted: Vec<(PathBuf, Vec<u8>)> =
            want.iter().map(|(p, d)| (p.clone(), d.to_vec())).collect();
        want_sorted.sort();
        assert!(
            have == want_sorted,
            "fuzz/corpus/{target} differs from fuzz/harness/corpus.rs's seeds \
             ({} files there, {} generated): regenerate it with \
             SHADING_FUZZ_WRITE_CORPUS=1 cargo test --test fuzz_regressions corpus",
            have.len(),
            want_sorted.len()
        );
    }
}
