//! The exact Euclidean distance transform of a binary grid.

use rayon::prelude::*;

/// Squared Euclidean distance, in cells, from every cell of a `w` x `h` row-major grid to
/// the nearest cell that is not `free`, by Felzenszwalb and Huttenlocher's separable
/// transform (exact, linear time). A grid with no blocked cell gives `1e20` everywhere.
///
/// The first pass, along columns, is on a binary image, so it is two sweeps counting the
/// cells since the last blocked one, in blocks of columns in parallel (each block row by
/// row, cache-friendly); the second, along rows, is the lower envelope of parabolas, rows in
/// parallel.
pub fn squared_distance_transform(free: &[bool], w: usize, h: usize) -> Vec<f64> {
    let mut g = vec![0.0; w * h];
    transform_into(free, w, h, &mut g, |d2| d2);
    g
}

/// [`squared_distance_transform`] as whole numbers of squared cells, each at most `cap`
/// (which a grid with no blocked cell gives everywhere): half the memory of the `f64`
/// values, written straight from the row pass.
pub fn squared_distance_transform_capped(free: &[bool], w: usize, h: usize, cap: u32) -> Vec<u32> {
    let mut g = vec![0; w * h];
    let cap_f = f64::from(cap);
    // The squared distances are whole numbers below 2^53: exact in f64, so exact here.
    transform_into(free, w, h, &mut g, |d2| d2.min(cap_f) as u32);
    g
}

/// The morphological closing of the `set` cells of a `w` x `h` row-major grid by a disc of
/// `radius` cells: the cells within `radius` of `set` (dilation), less those within
/// `radius` of what the dilation left out (erosion). Gaps narrower than twice `radius` are
/// filled, and every cell it adds lies within `radius` of a `set` cell.
pub fn disc_closing(set: &[bool], w: usize, h: usize, radius: f64) -> Vec<bool> {
    let r2 = radius * radius;
    let not_set: Vec<bool> = set.iter().map(|&s| !s).collect();
    let dilated: Vec<bool> = squared_distance_transform(&not_set, w, h)
        .into_iter()
        .map(|d2| d2 <= r2)
        .collect();
    squared_distance_transform(&dilated, w, h)
        .into_iter()
        .map(|d2| d2 > r2)
        .collect()
}

/// The transform of [`squared_distance_transform`] into `out` (`w * h` values), each squared
/// distance passed through `convert`.
fn transform_into<T: Copy + Send>(
    free: &[bool],
    w: usize,
    h: usize,
    out: &mut [T],
    convert: impl Fn(f64) -> T + Sync,
) {
    const FAR: u32 = u32::MAX / 4;
    const BLOCK: usize = 64;
    let inf = 1e20;
    if w == 0 || h == 0 {
        return;
    }
    // Per block of columns from `c0`: the vertical distances, row-major, `bw` per row.
    let blocks: Vec<(usize, Vec<u32>)> = (0..w.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let c0 = b * BLOCK;
            let bw = BLOCK.min(w - c0);
            let mut run = vec![FAR; bw * h];
            for r in 0..h {
                for k in 0..bw {
                    let j = r * bw + k;
                    run[j] = if !free[r * w + c0 + k] {
                        0
                    } else if r > 0 {
                        (run[j - bw] + 1).min(FAR)
                    } else {
                        FAR
                    };
                }
            }
            for r in (0..h - 1).rev() {
                for k in 0..bw {
                    let j = r * bw + k;
                    run[j] = run[j].min(run[j + bw] + 1);
                }
            }
            (c0, run)
        })
        .collect();
    out.par_chunks_mut(w).enumerate().for_each_init(
        || (vec![0.0; w], vec![0usize; w], vec![0.0; w + 1]),
        |(line, v, z), (r, row)| {
            for (c0, run) in &blocks {
                let bw = run.len() / h;
                for (out, &d) in line[*c0..c0 + bw]
                    .iter_mut()
                    .zip(&run[r * bw..(r + 1) * bw])
                {
                    *out = if d >= FAR {
                        inf
                    } else {
                        f64::from(d) * f64::from(d)
                    };
                }
            }
            dt_1d(line, row, &convert, v, z);
        },
    );
}

/// One dimension of the squared distance transform: lower envelope of parabolas. `v` and
/// `z` are scratch buffers of `f.len()` and `f.len() + 1` entries; each squared distance is
/// written through `convert`.
fn dt_1d<T>(f: &[f64], d: &mut [T], convert: &impl Fn(f64) -> T, v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let parabola = |q: usize, p: usize| {
        ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64))
    };
    for q in 1..n {
        let mut s = parabola(q, v[k]);
        // z[0] is minus infinity, so this stops at k = 0 at the latest.
        while s <= z[k] {
            k -= 1;
            s = parabola(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        *dq = convert((q as f64 - p as f64).powi(2) + f[p]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_is_exact_on_a_line() {
        let mut free = vec![true; 7];
        free[0] = false;
        let d = squared_distance_transform(&free, 7, 1);
        assert_eq!(d, vec![0.0, 1.0, 4.0, 9.0, 16.0, 25.0, 36.0]);
        let mut free = vec![true; 25];
        free[12] = false;
        let d = squared_distance_transform(&free, 5, 5);
        assert_eq!(d[0], 8.0);
        assert_eq!(d[13], 1.0);
    }

    #[test]
    fn matches_brute_force_on_random_grids() {
        // A small deterministic generator: no dependency for a test fixture.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        // Dense and sparse blocking: rows and columns without a blocked cell, ties between
        // parabolas, a grid with none at all, grids of several blocks of columns.
        for (w, h, one_in) in [
            (1, 1, 10),
            (7, 3, 10),
            (13, 17, 10),
            (31, 9, 10),
            (40, 30, 300),
            (57, 11, 2),
            (9, 9, u64::MAX),
            // Wider than a block of columns of the first pass.
            (65, 5, 3),
            (150, 12, 7),
        ] {
            let free: Vec<bool> = (0..w * h).map(|_| next() % one_in != 0).collect();
            let d = squared_distance_transform(&free, w, h);
            // The whole-number transform is the same, capped.
            let cap = 50;
            let capped = squared_distance_transform_capped(&free, w, h, cap);
            assert_eq!(capped.len(), d.len());
            for (&c, &di) in capped.iter().zip(&d) {
                assert_eq!(c, di.min(f64::from(cap)) as u32);
            }
            for (i, &di) in d.iter().enumerate() {
                let (c, r) = ((i % w) as f64, (i / w) as f64);
                let brute = (0..w * h)
                    .filter(|&j| !free[j])
                    .map(|j| ((j % w) as f64 - c).powi(2) + ((j / w) as f64 - r).powi(2))
                    .fold(1e20, f64::min);
                assert_eq!(di, brute, "cell {i} of {w} x {h}");
            }
        }
    }
}
