//! Independent random streams, one per place a draw is made.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A generator for one stream (`kind`) and one item of it (`index`) of the run `seed`.
pub fn stream(seed: u64, kind: u64, index: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(splitmix64(splitmix64(seed ^ splitmix64(kind)) ^ index))
}

/// Stream kinds.
pub const PLANAR: u64 = 1;
/// Stream kind of rotating-scanner fans.
pub const ROTATING: u64 = 2;
/// Stream kind of odometry.
pub const ODOMETRY: u64 = 3;
