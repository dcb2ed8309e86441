//! Persistence merging and passages (steps 4 and 5 of the segmentation): basins join across
//! saddles that are no doors, passages join the room they lead to, and regions too small for
//! a room join a neighbour.

use super::SegmentationConfig;
use super::closed_openings::Barrier;
use super::row_bands;
use super::watershed::{NONE, Saddle};
use crate::free_space::{FreeSpace, for_each_neighbour4};
use rayon::prelude::*;
use std::collections::HashMap;

/// The persistence merge of the basins (peak levels `peaks`, cells `res` metres wide), widest
/// saddle first: two basins join unless their saddle is a door, no wider than
/// `door_max_width_m` and at most `constriction_ratio` of the smaller peak clearance.
pub(super) fn merge_at_saddles(
    peaks: &[u32],
    saddles: &[Saddle],
    res: f64,
    config: &SegmentationConfig,
) -> DisjointSets {
    let clearance_m = |lvl: u32| f64::from(lvl).sqrt() * res;
    // The free width of a passage whose center has clearance `c` cells: 2c - 1 cells.
    let passage_width_m = |lvl: u32| (2.0 * f64::from(lvl).sqrt() - 1.0).max(0.0) * res;
    let mut sets = DisjointSets::new(peaks.iter().map(|&p| clearance_m(p)).collect());
    for s in saddles {
        let (ra, rb) = (sets.find(s.a), sets.find(s.b));
        if ra == rb {
            continue;
        }
        let width = passage_width_m(s.level);
        let smaller_peak = sets.peak_m[ra as usize].min(sets.peak_m[rb as usize]);
        let constriction = clearance_m(s.level) <= config.constriction_ratio * smaller_peak;
        if !(width <= config.door_max_width_m && constriction) {
            sets.union(ra, rb);
        }
    }
    sets
}

/// Regions bounded more by closed openings than by walls are passages, not rooms: the aisle
/// between two rows of cubicles whose fronts were closed (closed at its ends too, where the
/// rows' outer walls leave a door-wide gap), or what is left of a doorway's recess; so are
/// pieces smaller than a room that a closed opening cut off (a pocket between furniture and
/// a wall). Touching passages join up, and each passage then joins the largest region it
/// meets, through the free space or across a closed opening.
pub(super) fn join_passages(
    space: &FreeSpace,
    barriers: &[Barrier],
    basin_of: &[u32],
    min_room_cells: f64,
    sets: &mut DisjointSets,
) {
    if barriers.is_empty() {
        return;
    }
    let (w, h) = (space.width, space.height);
    let mut is_barrier = vec![false; w * h];
    for b in barriers {
        for &i in &b.cells {
            is_barrier[i] = true;
        }
    }
    let regions = sets.parent.len();
    // The region of each basin, looked up once.
    let root: Vec<u32> = (0..regions as u32).map(|b| sets.find(b)).collect();
    let grid = RegionGrid {
        w,
        h,
        free: &space.free,
        basin_of,
        is_barrier: &is_barrier,
        root: &root,
    };
    let RegionCounts {
        area,
        on_barrier,
        on_wall,
    } = grid.counts(regions);
    let passage = |r: u32| {
        on_barrier[r as usize] > on_wall[r as usize]
            || (on_barrier[r as usize] > 0 && (area[r as usize] as f64) < min_room_cells)
    };
    if !(0..regions as u32).any(|r| root[r as usize] == r && passage(r)) {
        return;
    }
    // Where the regions next to a passage meet it: across a closed opening (the regions
    // within two cells of its cells), or through the free space (side by side cells of two
    // regions; each pair of cells once, from its left or lower cell).
    let mut touching = grid.across_barriers(barriers, &passage);
    let through_free: Vec<Vec<(u32, u32)>> = row_bands(h)
        .into_par_iter()
        .map(|rows| grid.meetings(rows, &passage))
        .collect();
    touching.extend(through_free.into_iter().flatten());
    touching.sort_unstable();
    touching.dedup();
    join_touching(&touching, &area, &passage, sets);
}

/// The regions of the basins beside closed openings, as [`join_passages`] reads them.
struct RegionGrid<'a> {
    w: usize,
    h: usize,
    free: &'a [bool],
    basin_of: &'a [u32],
    is_barrier: &'a [bool],
    /// The region of each basin.
    root: &'a [u32],
}

impl RegionGrid<'_> {
    /// Each region's area and how many of its cells' sides face a closed opening or a wall;
    /// bands of rows in parallel.
    fn counts(&self, regions: usize) -> RegionCounts {
        let (w, h, free, basin_of, is_barrier, root) = (
            self.w,
            self.h,
            self.free,
            self.basin_of,
            self.is_barrier,
            self.root,
        );
        // Folded into one set of counts per parallel split, not per band: their size is the
        // number of regions.
        let counts = |mut c: RegionCounts, rows: std::ops::Range<usize>| {
            for row in rows {
                for col in 0..w {
                    let i = row * w + col;
                    if basin_of[i] == NONE || is_barrier[i] {
                        continue;
                    }
                    let r = root[basin_of[i] as usize] as usize;
                    c.area[r] += 1;
                    for_each_neighbour4(col, row, w, h, |j| {
                        if is_barrier[j] {
                            c.on_barrier[r] += 1;
                        } else if !free[j] {
                            c.on_wall[r] += 1;
                        }
                    });
                }
            }
            c
        };
        row_bands(h)
            .into_par_iter()
            .fold(|| RegionCounts::new(regions), counts)
            .reduce(|| RegionCounts::new(regions), RegionCounts::add)
    }

    /// The pairs of regions, one of them a `passage`, within two cells of a cell of the same
    /// closed opening.
    fn across_barriers(
        &self,
        barriers: &[Barrier],
        passage: &impl Fn(u32) -> bool,
    ) -> Vec<(u32, u32)> {
        let (w, h, basin_of, root) = (self.w, self.h, self.basin_of, self.root);
        let mut touching: Vec<(u32, u32)> = Vec::new();
        for &i in barriers.iter().flat_map(|b| &b.cells) {
            let (c, r) = ((i % w) as i64, (i / w) as i64);
            let mut near: Vec<u32> = Vec::new();
            for dy in -2..=2i64 {
                for dx in -2..=2i64 {
                    let (x, y) = (c + dx, r + dy);
                    if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                        continue;
                    }
                    let b = basin_of[y as usize * w + x as usize];
                    if b != NONE && !near.contains(&root[b as usize]) {
                        near.push(root[b as usize]);
                    }
                }
            }
            for (k, &a) in near.iter().enumerate() {
                for &b in &near[k + 1..] {
                    if passage(a) || passage(b) {
                        touching.push((a.min(b), a.max(b)));
                    }
                }
            }
        }
        touching
    }

    /// The pairs of regions, one of them a `passage`, with side by side cells in `rows`;
    /// each pair of cells once, from its left or lower cell.
    fn meetings(
        &self,
        rows: std::ops::Range<usize>,
        passage: &impl Fn(u32) -> bool,
    ) -> Vec<(u32, u32)> {
        let (w, h, basin_of, is_barrier, root) =
            (self.w, self.h, self.basin_of, self.is_barrier, self.root);
        let mut pairs = Vec::new();
        for row in rows {
            for col in 0..w {
                let i = row * w + col;
                let bi = basin_of[i];
                if bi == NONE || is_barrier[i] {
                    continue;
                }
                let right = (col + 1 < w).then_some(i + 1);
                let up = (row + 1 < h).then_some(i + w);
                for j in right.into_iter().chain(up) {
                    let bj = basin_of[j];
                    // One basin is one region: only a change of basin can meet another.
                    if bj == bi || bj == NONE || is_barrier[j] {
                        continue;
                    }
                    let (ri, rj) = (root[bi as usize], root[bj as usize]);
                    if ri != rj && (passage(ri) || passage(rj)) {
                        pairs.push((ri.min(rj), ri.max(rj)));
                    }
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        pairs
    }
}

/// Joins the `touching` pairs of regions: touching passages are one passage, and each
/// passage joins the largest room (by `area`) it meets.
fn join_touching(
    touching: &[(u32, u32)],
    area: &[usize],
    passage: &impl Fn(u32) -> bool,
    sets: &mut DisjointSets,
) {
    // Touching passages are one passage.
    for &(a, b) in touching {
        if passage(a) && passage(b) {
            let (ra, rb) = (sets.find(a), sets.find(b));
            if ra != rb {
                sets.union(ra, rb);
            }
        }
    }
    // Each passage joins the largest room it meets (ties to the lower id).
    let mut best: HashMap<u32, (usize, u32)> = HashMap::new();
    for &(a, b) in touching {
        for (p, o) in [(a, b), (b, a)] {
            if !passage(p) || passage(o) {
                continue;
            }
            let group = sets.find(p);
            let e = best.entry(group).or_insert((0, u32::MAX));
            let size = area[o as usize];
            if size > e.0 || (size == e.0 && o < e.1) {
                *e = (size, o);
            }
        }
    }
    let mut joins: Vec<(u32, u32)> = best.into_iter().map(|(g, (_, o))| (g, o)).collect();
    joins.sort_unstable();
    for (g, o) in joins {
        let (a, b) = (sets.find(g), sets.find(o));
        if a != b {
            sets.union(a, b);
        }
    }
}

/// Per region: its free cells (closed openings aside) and the sides of them that face a
/// closed opening or a wall.
struct RegionCounts {
    area: Vec<usize>,
    on_barrier: Vec<usize>,
    on_wall: Vec<usize>,
}

impl RegionCounts {
    fn new(regions: usize) -> Self {
        RegionCounts {
            area: vec![0; regions],
            on_barrier: vec![0; regions],
            on_wall: vec![0; regions],
        }
    }

    fn add(mut self, other: Self) -> Self {
        for (a, b) in [
            (&mut self.area, &other.area),
            (&mut self.on_barrier, &other.on_barrier),
            (&mut self.on_wall, &other.on_wall),
        ] {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
        self
    }
}

/// Each basin's cells and its first cell in scan order, of the `basins` basins of
/// `basin_of` (a grid `w` cells wide, `h` high), by bands of rows in parallel (one pair of
/// lists per parallel split, not per band: their size is the number of basins).
pub(super) fn basin_areas(
    basin_of: &[u32],
    basins: usize,
    w: usize,
    h: usize,
) -> (Vec<usize>, Vec<usize>) {
    let per_basin = || (vec![0usize; basins], vec![usize::MAX; basins]);
    row_bands(h)
        .into_par_iter()
        .fold(per_basin, |(mut area, mut first), rows| {
            let cells = rows.start * w..rows.end * w;
            for (i, &b) in cells.clone().zip(&basin_of[cells]) {
                if b != NONE {
                    area[b as usize] += 1;
                    first[b as usize] = first[b as usize].min(i);
                }
            }
            (area, first)
        })
        .reduce(per_basin, |(mut area, mut first), (a, f)| {
            area.iter_mut().zip(&a).for_each(|(x, y)| *x += y);
            first
                .iter_mut()
                .zip(&f)
                .for_each(|(x, y)| *x = (*x).min(*y));
            (area, first)
        })
}

/// Regions too small for a room (`min_room_cells`) join the neighbour with the widest
/// saddle; returns each region's cells (at its root), from the cells of each basin.
pub(super) fn merge_small_regions(
    saddles: &[Saddle],
    basin_area: &[usize],
    min_room_cells: f64,
    sets: &mut DisjointSets,
) -> Vec<usize> {
    let mut area = vec![0usize; basin_area.len()];
    for (b, &cells) in basin_area.iter().enumerate() {
        area[sets.find(b as u32) as usize] += cells;
    }
    for s in saddles {
        let (ra, rb) = (sets.find(s.a), sets.find(s.b));
        if ra == rb {
            continue;
        }
        if (area[ra as usize] as f64) < min_room_cells
            || (area[rb as usize] as f64) < min_room_cells
        {
            let total = area[ra as usize] + area[rb as usize];
            let root = sets.union(ra, rb);
            area[root as usize] = total;
        }
    }
    area
}

/// Union-find over basins, keeping each set's peak clearance.
pub(super) struct DisjointSets {
    pub(super) parent: Vec<u32>,
    pub(super) peak_m: Vec<f64>,
}

impl DisjointSets {
    pub(super) fn new(peak_m: Vec<f64>) -> Self {
        DisjointSets {
            parent: (0..peak_m.len() as u32).collect(),
            peak_m,
        }
    }

    pub(super) fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grand = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grand;
            x = grand;
        }
        x
    }

    /// Joins the sets of roots `a` and `b`; the lower index becomes the root (so the result
    /// does not depend on the order of the arguments). Returns the root.
    pub(super) fn union(&mut self, a: u32, b: u32) -> u32 {
        let (root, child) = (a.min(b), a.max(b));
        self.parent[child as usize] = root;
        self.peak_m[root as usize] = self.peak_m[root as usize].max(self.peak_m[child as usize]);
        root
    }
}
