//! `SHADING_BACKEND` selects the backend batches run on: CI runs the suite
//! once per backend this CPU has, and this test fails if the variable names a
//! backend that is not the one running (unavailable, or misspelled).

use shading::simd::Backend;

#[test]
fn the_backend_named_by_the_environment_runs() {
    match std::env::var("SHADING_BACKEND") {
        Ok(name) => {
            let wanted = Backend::from_name(name.trim())
                .unwrap_or_else(|| panic!("SHADING_BACKEND={name:?} names no backend"));
            assert!(
                wanted.is_available(),
                "SHADING_BACKEND={name}: this CPU lacks {wanted}"
            );
            assert_eq!(Backend::active(), wanted);
            println!("batches run on {wanted} (from SHADING_BACKEND)");
        }
        Err(_) => {
            assert_eq!(Backend::active(), Backend::best());
            println!("SHADING_BACKEND unset: batches run on {}", Backend::best());
        }
    }
}
