//! One plane's points gone through in parallel. The pipeline works on its planes side by
//! side, but the floor alone holds about 40 % of a stop's points: gone through on one
//! thread, it keeps that thread busy while the others wait. Its points are therefore split
//! into chunks of a fixed size. Fixed, so that what is summed over the chunks comes out
//! the same on any number of threads.

use rayon::prelude::*;
use std::ops::Range;

/// Points per chunk.
pub const CHUNK: usize = 1 << 14;

/// Whether a set of `n` is split: two chunks' worth or more (a small set is not worth a
/// task of its own).
pub fn is_large(n: usize) -> bool {
    n >= 2 * CHUNK
}

/// The chunks of `0..n`, in order: one for a set not [`is_large`], else `CHUNK` each but
/// the last.
pub fn ranges(n: usize) -> Vec<Range<usize>> {
    if !is_large(n) {
        return std::iter::once(0..n).collect();
    }
    (0..n)
        .step_by(CHUNK)
        .map(|s| s..(s + CHUNK).min(n))
        .collect()
}

/// `f` of every item, in order; in parallel for a large set.
pub fn map<T: Sync, U: Send>(items: &[T], f: impl Fn(&T) -> U + Sync + Send) -> Vec<U> {
    if !is_large(items.len()) {
        items.iter().map(f).collect()
    } else {
        items.par_iter().with_min_len(CHUNK).map(f).collect()
    }
}

/// `f` of each chunk of `0..n` (see [`ranges`]), in order; in parallel when there are
/// several.
pub fn per_chunk<U: Send>(n: usize, f: impl Fn(Range<usize>) -> U + Sync + Send) -> Vec<U> {
    let chunks = ranges(n);
    if chunks.len() == 1 {
        chunks.into_iter().map(f).collect()
    } else {
        chunks.into_par_iter().with_max_len(1).map(f).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_the_range_in_order() {
        for n in [0, 1, CHUNK, 2 * CHUNK - 1, 2 * CHUNK, 5 * CHUNK + 17] {
            let r = ranges(n);
            assert_eq!(r.first().map(|r| r.start), Some(0));
            assert_eq!(r.last().map(|r| r.end), Some(n));
            assert!(r.windows(2).all(|w| w[0].end == w[1].start));
            assert_eq!(r.len() == 1, !is_large(n), "{n}");
        }
    }

    #[test]
    fn large_sets_map_and_sum_as_small_ones_do() {
        let items: Vec<u32> = (0..5 * CHUNK as u32 + 3).collect();
        let doubled = map(&items, |&i| 2 * i);
        assert!(doubled.iter().zip(&items).all(|(d, i)| *d == 2 * i));
        let sums = per_chunk(items.len(), |r| r.len());
        assert_eq!(sums.iter().sum::<usize>(), items.len());
        assert_eq!(sums.len(), 6);
    }
}
