//! Helpers shared by the integration tests of this crate.

#![allow(dead_code)]

pub mod mutate;

use proptest::test_runner::{Config as ProptestConfig, RngSeed, contextualize_config};
use std::path::Path;

/// A proptest configuration of `default_cases` cases, unless the `PROPTEST_CASES`
/// environment variable says otherwise.
///
/// proptest reads its environment variables into `ProptestConfig::default()`, but a
/// struct literal `ProptestConfig { cases: 256, ..ProptestConfig::default() }` (or
/// `ProptestConfig::with_cases`) overrides the variable with the literal; applying the
/// environment again afterwards, as here, gives the variable the last word. No failure
/// persistence: the failing cases found are kept as named regression tests instead (and
/// proptest cannot find a `lib.rs` beside an integration test to put its file by).
pub fn config(default_cases: u32) -> ProptestConfig {
    contextualize_config(ProptestConfig {
        cases: default_cases,
        failure_persistence: None,
        // Same cases on every run; `PROPTEST_RNG_SEED=<n>` draws others.
        rng_seed: RngSeed::Fixed(1),
        ..ProptestConfig::default()
    })
}

/// With `HYBRIDMAP_FUZZ_TRACE=<dir>` set, writes `bytes` to `<dir>/<test>.last` before the
/// reader runs: when a case aborts the process (an allocation failure, a stack overflow)
/// instead of panicking, proptest reports nothing, and this file holds the input.
pub fn trace(test: &str, bytes: &[u8]) {
    if let Some(dir) = std::env::var_os("HYBRIDMAP_FUZZ_TRACE") {
        let _ = std::fs::write(Path::new(&dir).join(format!("{test}.last")), bytes);
    }
}
