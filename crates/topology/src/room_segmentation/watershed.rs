//! The watershed of the clearance (step 3 of the room segmentation): each free cell's basin,
//! each basin's peak and the saddles where two basins meet, found in parallel as the
//! sequential flood from the highest level down would find them.

use super::row_bands;
use crate::free_space::for_each_neighbour4;
use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// No cell, or no basin (a blocked cell's).
pub(super) const NONE: u32 = u32::MAX;

/// A watershed basin meeting another one.
#[derive(Debug, Clone, Copy)]
pub(super) struct Saddle {
    pub(super) a: u32,
    pub(super) b: u32,
    /// Squared clearance at the saddle, cells².
    pub(super) level: u32,
    pub(super) cell: usize,
}

/// The watershed of the squared clearance `level` over 4-connected free cells, from the
/// maxima down: the basin of every free cell, each basin's peak level, and the saddles
/// between basins, highest first.
///
/// It is the flood that visits the free cells from the highest level down (ties in scan
/// order), each cell joining the basin of its highest neighbour already visited (the first
/// of them in the order of [`for_each_neighbour4`]), or starting a basin where it has none;
/// two basins' saddle is the first cell visited that joins one of them beside the other.
/// Which neighbours a cell's visit sees depends on the levels alone, so the flood runs in
/// parallel: each cell's steepest ascent is found on its own, the ascents are followed up
/// to their peaks, and the basins are numbered in the flood's order of their peaks.
///
/// Cells are numbered in 32 bits: the grid has fewer than `u32::MAX` cells.
pub(super) fn watershed(
    free: &[bool],
    level: &[u32],
    w: usize,
    h: usize,
) -> (Vec<u32>, Vec<u32>, Vec<Saddle>) {
    let ascent = steepest_ascents(free, level, w, h);
    let peak_cells = follow_to_peaks(&ascent, w, h);
    let (basin_of, peaks) = number_basins(&ascent, level, peak_cells, w, h);
    drop(ascent);
    let saddles = saddles_between(free, level, &basin_of, w, h);
    (basin_of, peaks, saddles)
}

/// Whether the flood visits free cell `q` before cell `p`.
fn visited_before(free: &[bool], level: &[u32], q: usize, p: usize) -> bool {
    free[q] && (level[q] > level[p] || (level[q] == level[p] && q < p))
}

/// Each free cell's steepest ascent: its first highest neighbour visited before it, or the
/// cell itself at a peak; blocked cells `NONE`. Rows in parallel.
fn steepest_ascents(free: &[bool], level: &[u32], w: usize, h: usize) -> Vec<AtomicU32> {
    let before = |q: usize, p: usize| visited_before(free, level, q, p);
    // The neighbours visited before free cell `p`, in the order of `for_each_neighbour4`.
    let visited_neighbours = |p: usize| {
        let (c, r) = (p % w, p / w);
        let mut found = [NONE; 4];
        let mut count = 0;
        for_each_neighbour4(c, r, w, h, |q| {
            if before(q, p) {
                found[count] = q as u32;
                count += 1;
            }
        });
        (found, count)
    };
    // Each free cell's steepest ascent: its first highest neighbour visited before it, or
    // the cell itself at a peak; blocked cells `NONE`.
    let ascent_at_edge = |p: usize| -> u32 {
        let (found, count) = visited_neighbours(p);
        let mut up = p as u32;
        for &q in &found[..count] {
            if up == p as u32 || level[q as usize] > level[up as usize] {
                up = q;
            }
        }
        up
    };
    let ascent: Vec<AtomicU32> = (0..w * h)
        .into_par_iter()
        .map(|_| AtomicU32::new(NONE))
        .collect();
    ascent.par_chunks(w).enumerate().for_each(|(r, out)| {
        let row = r * w;
        let edge = |c: usize| {
            if free[row + c] {
                out[c].store(ascent_at_edge(row + c), Relaxed);
            }
        };
        if r == 0 || r + 1 == h || w < 3 {
            (0..w).for_each(edge);
            return;
        }
        edge(0);
        edge(w - 1);
        // Inside the grid, without branches on the levels: the left and lower neighbours
        // come first in scan order, so they are visited before the cell from its level on,
        // the others from above it. Free cells have a level of at least 1.
        let (below, here, above) = (
            &level[row - w..row],
            &level[row..row + w],
            &level[row + w..row + 2 * w],
        );
        let (free_below, free_here, free_above) = (
            &free[row - w..row],
            &free[row..row + w],
            &free[row + w..row + 2 * w],
        );
        for c in 1..w - 1 {
            if !free_here[c] {
                continue;
            }
            let lp = here[c];
            let (mut up, mut best) = (row + c, 0);
            for (l, f, ties_before, q) in [
                (here[c - 1], free_here[c - 1], true, row + c - 1),
                (here[c + 1], free_here[c + 1], false, row + c + 1),
                (below[c], free_below[c], true, row - w + c),
                (above[c], free_above[c], false, row + w + c),
            ] {
                let visited = f & ((l > lp) | (ties_before & (l == lp)));
                let take = visited & (l > best);
                up = if take { q } else { up };
                best = if take { l } else { best };
            }
            out[c].store(up as u32, Relaxed);
        }
    });
    ascent
}

/// The ascents followed up to their peaks, every cell on the way set to its peak (writers
/// race only to write the same peak); returns the peaks found on the way, in no order.
fn follow_to_peaks(ascent: &[AtomicU32], w: usize, h: usize) -> Vec<u32> {
    row_bands(h)
        .into_par_iter()
        .fold(
            || (Vec::new(), Vec::new()),
            |(mut path, mut peaks): (Vec<u32>, Vec<u32>), rows| {
                for p in rows.start * w..rows.end * w {
                    let up = ascent[p].load(Relaxed);
                    if up == NONE {
                        continue;
                    }
                    if up == p as u32 {
                        peaks.push(up);
                        continue;
                    }
                    path.clear();
                    let mut q = p as u32;
                    let peak = loop {
                        let up = ascent[q as usize].load(Relaxed);
                        if up == q {
                            break q;
                        }
                        path.push(q);
                        q = up;
                    };
                    // The last cell on the way already ascends to the peak.
                    for &x in &path[..path.len() - 1] {
                        ascent[x as usize].store(peak, Relaxed);
                    }
                }
                (path, peaks)
            },
        )
        .map(|(_, peaks)| peaks)
        .flatten_iter()
        .collect()
}

/// The basins numbered in the flood's order of their peaks (`peak_cells`): the basin of
/// every cell, and each basin's peak level.
fn number_basins(
    ascent: &[AtomicU32],
    level: &[u32],
    mut peak_cells: Vec<u32>,
    w: usize,
    h: usize,
) -> (Vec<u32>, Vec<u32>) {
    // The peaks in the flood's order; a basin's number is its peak's place in it.
    peak_cells.sort_unstable_by(|&a, &b| level[b as usize].cmp(&level[a as usize]).then(a.cmp(&b)));
    let peaks: Vec<u32> = peak_cells.iter().map(|&p| level[p as usize]).collect();
    // Peak cells in scan order with their basins, looked up by cells whose peak changed
    // from the cell before (most cells share their row neighbour's).
    let mut basin_at: Vec<(u32, u32)> = peak_cells
        .iter()
        .enumerate()
        .map(|(b, &p)| (p, b as u32))
        .collect();
    basin_at.sort_unstable();
    let mut basin_of = vec![NONE; w * h];
    basin_of.par_chunks_mut(w).enumerate().for_each(|(r, row)| {
        let (mut last_peak, mut last_basin) = (NONE, NONE);
        for (c, b) in row.iter_mut().enumerate() {
            let peak = ascent[r * w + c].load(Relaxed);
            if peak == NONE {
                continue;
            }
            if peak != last_peak {
                let k = basin_at.partition_point(|&(p, _)| p < peak);
                (last_peak, last_basin) = (peak, basin_at[k].1);
            }
            *b = last_basin;
        }
    });
    (basin_of, peaks)
}

/// The saddles between the basins of `basin_of`, highest first (then in scan order).
fn saddles_between(
    free: &[bool],
    level: &[u32],
    basin_of: &[u32],
    w: usize,
    h: usize,
) -> Vec<Saddle> {
    let before = |q: usize, p: usize| visited_before(free, level, q, p);
    // Each pair of basins' first meeting: a cell of one beside a cell of the other visited
    // before it; the first in the flood's order is the highest, then the first in scan order.
    type Meetings = HashMap<u64, (u32, usize), BuildHasherDefault<PairHasher>>;
    let earlier = |(level_a, cell_a): (u32, usize), (level_b, cell_b): (u32, usize)| {
        level_a > level_b || (level_a == level_b && cell_a < cell_b)
    };
    let meet = |meetings: &mut Meetings, key: u64, at: (u32, usize)| {
        meetings
            .entry(key)
            .and_modify(|m| {
                if earlier(at, *m) {
                    *m = at;
                }
            })
            .or_insert(at);
    };
    // Two neighbours of different basins meet at the one visited later.
    let meeting = |meetings: &mut Meetings, p: usize, q: usize| {
        let (bp, bq) = (basin_of[p], basin_of[q]);
        if bp == NONE || bq == NONE {
            return;
        }
        let at = if before(q, p) { p } else { q };
        meet(
            meetings,
            u64::from(bp.min(bq)) << 32 | u64::from(bp.max(bq)),
            (level[at], at),
        );
    };
    let meetings: Meetings = row_bands(h)
        .into_par_iter()
        .fold(Meetings::default, |mut meetings, rows| {
            for r in rows {
                let row = r * w;
                let here = &basin_of[row..row + w];
                for (c, pair) in here.windows(2).enumerate() {
                    if pair[0] != pair[1] {
                        meeting(&mut meetings, row + c, row + c + 1);
                    }
                }
                if r + 1 < h {
                    let above = &basin_of[row + w..row + 2 * w];
                    for (c, (a, b)) in here.iter().zip(above).enumerate() {
                        if a != b {
                            meeting(&mut meetings, row + c, row + w + c);
                        }
                    }
                }
            }
            meetings
        })
        .reduce(Meetings::default, |mut a, b| {
            for (key, at) in b {
                meet(&mut a, key, at);
            }
            a
        });
    let mut saddles: Vec<Saddle> = meetings
        .into_iter()
        .map(|(key, (level, cell))| Saddle {
            a: (key >> 32) as u32,
            b: key as u32,
            level,
            cell,
        })
        .collect();
    saddles.sort_unstable_by(|x, y| {
        y.level
            .cmp(&x.level)
            .then(x.cell.cmp(&y.cell))
            .then(x.a.cmp(&y.a))
            .then(x.b.cmp(&y.b))
    });
    saddles
}

/// A multiplicative hash of the `u64` key of a basin pair: the watershed looks pairs up
/// once per boundary cell, where SipHash costs more than the rest of the flood.
#[derive(Default)]
struct PairHasher(u64);

impl Hasher for PairHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0 ^ v)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .rotate_left(29);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::squared_distance_transform_capped;

    /// A saddle as (level, cell, basin, basin).
    type SaddleTuple = (u32, usize, u32, u32);

    /// The watershed as the flood it is defined by: the free cells visited one by one from
    /// the highest level down, ties in scan order.
    fn sequential_flood(
        free: &[bool],
        level: &[u32],
        w: usize,
        h: usize,
    ) -> (Vec<u32>, Vec<u32>, Vec<SaddleTuple>) {
        let mut order: Vec<usize> = (0..w * h).filter(|&i| free[i]).collect();
        order.sort_by(|&a, &b| level[b].cmp(&level[a]).then(a.cmp(&b)));
        let mut basin = vec![NONE; w * h];
        let mut peaks = Vec::new();
        let mut first: HashMap<(u32, u32), (u32, usize)> = HashMap::new();
        for p in order {
            let mut best: Option<(u32, u32)> = None;
            let mut touched = Vec::new();
            for_each_neighbour4(p % w, p / w, w, h, |q| {
                let b = basin[q];
                if b == NONE {
                    return;
                }
                if best.is_none_or(|(l, _)| level[q] > l) {
                    best = Some((level[q], b));
                }
                if !touched.contains(&b) {
                    touched.push(b);
                }
            });
            match best {
                None => {
                    basin[p] = peaks.len() as u32;
                    peaks.push(level[p]);
                }
                Some((_, b)) => {
                    basin[p] = b;
                    for o in touched.into_iter().filter(|&o| o != b) {
                        first.entry((b.min(o), b.max(o))).or_insert((level[p], p));
                    }
                }
            }
        }
        let mut saddles: Vec<SaddleTuple> = first
            .into_iter()
            .map(|((a, b), (l, cell))| (l, cell, a, b))
            .collect();
        saddles.sort_by(|x, y| y.0.cmp(&x.0).then((x.1, x.2, x.3).cmp(&(y.1, y.2, y.3))));
        (basin, peaks, saddles)
    }

    #[test]
    fn the_parallel_watershed_is_the_sequential_flood() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut below = |n: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % n as u64) as usize
        };
        for case in 0..60 {
            let (w, h) = (1 + below(90), 1 + below(70));
            let mut free = vec![true; w * h];
            for _ in 0..below(12) {
                let (c0, r0) = (below(w), below(h));
                let (c1, r1) = (
                    (c0 + 1 + below(w / 3 + 1)).min(w),
                    (r0 + 1 + below(h / 3 + 1)).min(h),
                );
                for r in r0..r1 {
                    free[r * w + c0..r * w + c1].fill(false);
                }
            }
            for _ in 0..below(w * h / 20 + 1) {
                free[below(w * h)] = false;
            }
            // Small caps give wide plateaus of equal levels, where ties decide.
            let cap = if case % 3 == 0 {
                2 + below(6) as u32
            } else {
                (w * w + h * h) as u32
            };
            let level = squared_distance_transform_capped(&free, w, h, cap);
            let (basin_of, peaks, saddles) = watershed(&free, &level, w, h);
            let (want_basins, want_peaks, want_saddles) = sequential_flood(&free, &level, w, h);
            assert_eq!(basin_of, want_basins, "case {case}: {w} x {h}");
            assert_eq!(peaks, want_peaks, "case {case}");
            let saddles: Vec<SaddleTuple> = saddles
                .iter()
                .map(|s| (s.level, s.cell, s.a, s.b))
                .collect();
            assert_eq!(saddles, want_saddles, "case {case}");
        }
    }
}
