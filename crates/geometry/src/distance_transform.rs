//! The exact Euclidean distance transform of a binary grid.

use rayon::prelude::*;

/// Squared Euclidean distance, in cells, from every cell of a `w` x `h` row-major grid to
/// the nearest cell that is not `free`, by Felzenszwalb and Huttenlocher's separable
/// transform (exact, linear time, in integers). A grid with no blocked cell gives `1e20`
/// everywhere.
///
/// The first pass, along columns, is on a binary image, so it is two sweeps counting the
/// cells since the last blocked one (row by row, cache-friendly); the second, along rows,
/// is the lower envelope of parabolas, rows in parallel, with the intersections compared
/// as exact fractions instead of divided out.
pub fn squared_distance_transform(free: &[bool], w: usize, h: usize) -> Vec<f64> {
    const FAR: u32 = u32::MAX / 4;
    let mut run = vec![FAR; w * h];
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            run[i] = if !free[i] {
                0
            } else if r > 0 {
                (run[i - w] + 1).min(FAR)
            } else {
                FAR
            };
        }
    }
    for r in (0..h.saturating_sub(1)).rev() {
        for c in 0..w {
            let i = r * w + c;
            run[i] = run[i].min(run[i + w] + 1);
        }
    }
    let mut out = vec![0.0; w * h];
    if w > 0 {
        out.par_chunks_mut(w).zip(run.par_chunks(w)).for_each_init(
            || {
                (
                    vec![0i64; w],
                    vec![0i64; w],
                    vec![0usize; w],
                    vec![Bound::Below; w + 1],
                )
            },
            |(line, d, v, z), (out, run)| {
                for (f, &r) in line.iter_mut().zip(run) {
                    *f = if r >= FAR {
                        NONE
                    } else {
                        i64::from(r) * i64::from(r)
                    };
                }
                dt_1d(line, d, v, z);
                for (o, &dq) in out.iter_mut().zip(d.iter()) {
                    *o = if dq >= NONE { 1e20 } else { dq as f64 };
                }
            },
        );
    }
    out
}

/// The value of a column with no blocked cell: above any squared distance of a grid up to
/// 2^19 cells wide plus its own parabola, and small enough that the products of
/// [`Bound::le`] stay within 128 bits with ease.
const NONE: i64 = 1 << 42;

/// Where one parabola of the lower envelope gives way to the next: a rational
/// `numerator / denominator` (denominator positive), or an end of the line. Exact, so the
/// transform is exact on any grid.
#[derive(Debug, Clone, Copy)]
enum Bound {
    Below,
    At(i64, i64),
    Above,
}

impl Bound {
    /// Whether `n / d` (d > 0) is at most this bound.
    fn at_least(self, n: i64, d: i64) -> bool {
        match self {
            Bound::Below => false,
            Bound::At(bn, bd) => i128::from(n) * i128::from(bd) <= i128::from(bn) * i128::from(d),
            Bound::Above => true,
        }
    }

    /// Whether this bound lies below the integer `q`.
    fn below(self, q: i64) -> bool {
        match self {
            Bound::Below => true,
            Bound::At(n, d) => i128::from(n) < i128::from(q) * i128::from(d),
            Bound::Above => false,
        }
    }
}

/// One dimension of the squared distance transform: lower envelope of parabolas, in
/// integers. `d` receives the result; `v` and `z` are scratch buffers of `f.len()` and
/// `f.len() + 1` entries.
fn dt_1d(f: &[i64], d: &mut [i64], v: &mut [usize], z: &mut [Bound]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = Bound::Below;
    z[1] = Bound::Above;
    // The intersection of the parabolas from q and p (q > p): numerator and denominator.
    let parabola = |q: usize, p: usize| {
        let (qi, pi) = (q as i64, p as i64);
        ((f[q] + qi * qi) - (f[p] + pi * pi), 2 * (qi - pi))
    };
    for q in 1..n {
        let (mut sn, mut sd) = parabola(q, v[k]);
        // z[0] is below everything, so this stops at k = 0 at the latest.
        while z[k].at_least(sn, sd) {
            k -= 1;
            (sn, sd) = parabola(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = Bound::At(sn, sd);
        z[k + 1] = Bound::Above;
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate() {
        while z[k + 1].below(q as i64) {
            k += 1;
        }
        let p = v[k];
        let gap = q as i64 - p as i64;
        *dq = gap * gap + f[p];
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
        // parabolas, and a grid with none at all.
        for (w, h, one_in) in [
            (1, 1, 10),
            (7, 3, 10),
            (13, 17, 10),
            (31, 9, 10),
            (40, 30, 300),
            (57, 11, 2),
            (9, 9, u64::MAX),
        ] {
            let free: Vec<bool> = (0..w * h).map(|_| next() % one_in != 0).collect();
            let d = squared_distance_transform(&free, w, h);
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
