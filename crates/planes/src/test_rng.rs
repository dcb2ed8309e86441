//! Seeded random numbers for the tests' inputs: a 64-bit linear congruential generator, so
//! that every test draws the same numbers on every machine without a dependency.

/// Numbers uniform in `[0, 1)`, the stream of `seed`.
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
