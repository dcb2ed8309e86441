//! A raster laid on a plane that tells which parts of it are one surface.
//!
//! Each cell records whether points of the plane lie in it (occupied), whether beams of the
//! scanner passed through the plane there to something beyond (seen through: the plane is
//! proven absent), whether beams towards it ended on something in front of it (in shadow:
//! hidden, such as the floor under a table), and whether another large surface crosses the
//! plane there (a barrier, such as a wall standing on the floor). Occupied cells are one
//! surface when a path of cells that are neither seen through nor barriers joins them, and
//! crosses no more than a short stretch of cells where nothing at all was observed: a
//! floor hidden under a table stays one floor, two tables at the same height do not.

use crate::hull::PlaneBasis;
use hybridmap_geometry::Point2;
use std::collections::VecDeque;

/// Which cells a barrier may go on through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Extension {
    /// Any: the barrier's own extent.
    Always,
    /// Any the plane was not seen through.
    NotSeenThrough,
    /// Only where nothing was observed.
    Unobserved,
}

/// Whether a barrier goes on beyond the ends of its segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BarrierEnds {
    /// It ends where its segment ends.
    Exact,
    /// It goes on beyond both ends (see [`PlaneGrid::mark_barrier`]).
    Extended,
}

/// How the searches of [`PlaneGrid::components`] count cells in shadow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shadow {
    /// As unobserved: crossing them costs.
    Unobserved,
    /// As observed: paths cross them free of cost.
    Free,
}

/// Largest raster, in cells; beyond it the cells grow.
const MAX_CELLS: usize = 8_000_000;

/// A raster on a plane.
#[derive(Debug, Clone)]
pub struct PlaneGrid {
    /// The plane and its in-plane axes.
    pub basis: PlaneBasis,
    /// In-plane coordinates of the raster's lower corner.
    pub min: Point2,
    /// Cell edge, metres.
    pub cell_m: f64,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Points of the surface per cell.
    pub occupied: Vec<u32>,
    /// Beams through the plane per cell.
    pub through: Vec<u32>,
    /// Beams that ended in front of the plane and would have met it in the cell.
    pub shadow: Vec<u32>,
    /// Whether a crossing surface blocks the cell.
    pub barrier: Vec<bool>,
}

impl PlaneGrid {
    /// A raster covering the in-plane box `[min, max]` with a closed margin of one cell.
    pub fn new(basis: PlaneBasis, min: Point2, max: Point2, cell_m: f64) -> PlaneGrid {
        let mut cell_m = cell_m;
        let (w, h) = loop {
            // Saturating: a point far off (a stray point on the plane) grows the cells.
            let w = (((max.x - min.x) / cell_m).ceil().max(0.0) as usize).saturating_add(3);
            let h = (((max.y - min.y) / cell_m).ceil().max(0.0) as usize).saturating_add(3);
            if w.saturating_mul(h) <= MAX_CELLS {
                break (w, h);
            }
            cell_m *= 1.5;
        };
        let origin = Point2::new(min.x - cell_m, min.y - cell_m);
        // The margin is closed: surfaces connect only within the extent of their points.
        let mut barrier = vec![false; w * h];
        for row in [0, h - 1] {
            barrier[row * w..(row + 1) * w].fill(true);
        }
        for y in 0..h {
            barrier[y * w] = true;
            barrier[y * w + w - 1] = true;
        }
        PlaneGrid {
            basis,
            min: origin,
            cell_m,
            width: w,
            height: h,
            occupied: vec![0; w * h],
            through: vec![0; w * h],
            shadow: vec![0; w * h],
            barrier,
        }
    }

    /// Column and row of in-plane coordinates, if inside.
    pub fn cell_xy(&self, q: &Point2) -> Option<(usize, usize)> {
        let x = (q.x - self.min.x) / self.cell_m;
        let y = (q.y - self.min.y) / self.cell_m;
        // False for NaN; truncation is the floor of the non-negative.
        let inside = x >= 0.0 && y >= 0.0 && x < self.width as f64 && y < self.height as f64;
        inside.then_some((x as usize, y as usize))
    }

    /// Index of the cell holding in-plane coordinates `q`, if inside.
    pub fn cell(&self, q: &Point2) -> Option<usize> {
        self.cell_xy(q).map(|(x, y)| y * self.width + x)
    }

    /// Marks the cells a segment passes through as barrier, 4-connected so that no path
    /// slips through it diagonally. With [`BarrierEnds::Extended`], the barrier goes on
    /// beyond both ends:
    /// for `forced_m` through any cell the plane was not seen through (a wall seen only in
    /// part likely goes on a little), then through cells where nothing was observed, up to
    /// the first observed cell.
    pub fn mark_barrier(&mut self, a: &Point2, b: &Point2, ends: BarrierEnds, forced_m: f64) {
        let length = (b - a).norm();
        let step = 0.25 * self.cell_m;
        let steps = ((length / step).ceil() as usize).max(1);
        // Only the samples near the raster can mark it: those farther than two cells
        // outside mark nothing, nor a corner cell with their neighbours.
        let (first, last) = match self.clip(a, b, 2.0) {
            Some((t0, t1)) => (
                ((t0 * steps as f64).floor() as usize).saturating_sub(1),
                (((t1 * steps as f64).ceil() as usize) + 1).min(steps),
            ),
            None => (1, 0),
        };
        let mut previous = None;
        for s in first..=last {
            let q = a + (b - a) * (s as f64 / steps as f64);
            previous = self.mark_step(&q, previous, Extension::Always);
        }
        if ends == BarrierEnds::Exact || length < 1e-9 {
            return;
        }
        let dir = (b - a) / length;
        let forced = (forced_m / step).ceil() as usize;
        for (start, d) in [(*b, dir), (*a, -dir)] {
            let mut previous = None;
            for s in 1.. {
                let q = start + d * (s as f64 * step);
                let mode = if s <= forced {
                    Extension::NotSeenThrough
                } else {
                    Extension::Unobserved
                };
                match self.mark_step(&q, previous, mode) {
                    Some(cell) => previous = Some(cell),
                    None => break,
                }
            }
        }
    }

    /// The part `[t0, t1]` of the segment `a + t (b - a)`, `t` in `[0, 1]`, that lies within
    /// the raster grown by `margin_cells` on every side; `None` if none does.
    fn clip(&self, a: &Point2, b: &Point2, margin_cells: f64) -> Option<(f64, f64)> {
        let m = margin_cells * self.cell_m;
        let lo = [self.min.x - m, self.min.y - m];
        let hi = [
            self.min.x + self.width as f64 * self.cell_m + m,
            self.min.y + self.height as f64 * self.cell_m + m,
        ];
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..2 {
            let (p, d) = (a[k], b[k] - a[k]);
            if d.abs() < 1e-12 {
                if p < lo[k] || p > hi[k] {
                    return None;
                }
                continue;
            }
            let (u, v) = ((lo[k] - p) / d, (hi[k] - p) / d);
            t0 = t0.max(u.min(v));
            t1 = t1.min(u.max(v));
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// Marks the cell at `q` (and the corner cell joining it to `previous`); `None` when
    /// `q` is outside, or when `mode` forbids the cell.
    fn mark_step(
        &mut self,
        q: &Point2,
        previous: Option<(i64, i64)>,
        mode: Extension,
    ) -> Option<(i64, i64)> {
        let x = ((q.x - self.min.x) / self.cell_m).floor() as i64;
        let y = ((q.y - self.min.y) / self.cell_m).floor() as i64;
        let inside = |x: i64, y: i64| {
            x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height
        };
        if mode != Extension::Always {
            if !inside(x, y) {
                return None;
            }
            let c = y as usize * self.width + x as usize;
            let seen_through = self.occupied[c] == 0 && self.through[c] > 0;
            let observed = self.occupied[c] > 0 || self.through[c] > 0 || self.shadow[c] > 0;
            let stop = match mode {
                Extension::NotSeenThrough => seen_through,
                _ => observed,
            };
            if stop {
                return None;
            }
        }
        if let Some((px, py)) = previous {
            if px != x && py != y {
                self.set_barrier(x, py);
            }
        }
        self.set_barrier(x, y);
        Some((x, y))
    }

    fn set_barrier(&mut self, x: i64, y: i64) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.barrier[y as usize * self.width + x as usize] = true;
        }
    }

    /// Whether a path may pass a cell.
    fn passable(&self, c: usize, min_beams: u32) -> bool {
        !self.barrier[c] && (self.occupied[c] > 0 || self.through[c] < min_beams.max(1))
    }

    /// The 4-neighbours of cell `c`, which is not on the raster's edge: the searches expand
    /// only from passable cells, and the edge is all barrier. Without a division per call,
    /// this is what the searches spend most on; an edge cell would only be joined across
    /// the row's end, never indexed outside the raster.
    fn neighbours(&self, c: usize) -> [Option<usize>; 4] {
        debug_assert!(!self.barrier[c], "expanding from a barrier cell");
        let (w, n) = (self.width, self.barrier.len());
        [
            c.checked_sub(1),
            Some(c + 1).filter(|&k| k < n),
            c.checked_sub(w),
            Some(c + w).filter(|&k| k < n),
        ]
    }

    /// For each cell, the fewest unobserved cells a path from a seed crosses to reach it
    /// (`u32::MAX`: none within `bridge_cells`), by a 0-1 breadth-first search. Occupied
    /// cells cost nothing; cells in shadow cost nothing with [`Shadow::Free`], else count as
    /// unobserved.
    fn reach_from(
        &self,
        seeds: impl Iterator<Item = usize>,
        shadow: Shadow,
        min_beams: u32,
        bridge_cells: usize,
    ) -> Vec<u32> {
        let shadow_free = shadow == Shadow::Free;
        let mut reach = vec![u32::MAX; self.width * self.height];
        if !shadow_free {
            // Every cell a path may enter free of cost is occupied, so a seed already: the
            // costs are the breadth-first layers, grown one at a time.
            let mut frontier: Vec<usize> = seeds.collect();
            for &c in &frontier {
                reach[c] = 0;
            }
            let mut next = Vec::new();
            for cost in 1..=bridge_cells.min(u32::MAX as usize - 1) as u32 {
                for &c in &frontier {
                    for n in self.neighbours(c).into_iter().flatten() {
                        if reach[n] == u32::MAX && self.passable(n, min_beams) {
                            reach[n] = cost;
                            next.push(n);
                        }
                    }
                }
                if next.is_empty() {
                    break;
                }
                std::mem::swap(&mut frontier, &mut next);
                next.clear();
            }
            return reach;
        }
        let mut queue = VecDeque::new();
        for c in seeds {
            reach[c] = 0;
            queue.push_back(c);
        }
        while let Some(c) = queue.pop_front() {
            for n in self.neighbours(c).into_iter().flatten() {
                if !self.passable(n, min_beams) {
                    continue;
                }
                let free = self.occupied[n] > 0 || (shadow_free && self.shadow[n] > 0);
                let cost = reach[c] + u32::from(!free);
                if cost as usize > bridge_cells || cost >= reach[n] {
                    continue;
                }
                reach[n] = cost;
                if free {
                    queue.push_front(n);
                } else {
                    queue.push_back(n);
                }
            }
        }
        reach
    }

    /// The surfaces: for each cell, the index of the connected set it belongs to, else -1.
    /// Occupied cells are connected through passable cells (neither barrier nor seen
    /// through) where a path crosses at most `bridge_cells` cells where nothing was observed
    /// or which lie in shadow. From a surface of at least `large_cells` occupied cells,
    /// paths pass cells in shadow freely: the floor under a table stays one floor with the
    /// rest, but two chair backs behind one table, seen only above it, stay two. Occupied
    /// barrier cells join a neighbouring surface. Surfaces are numbered in raster order.
    pub fn components(&self, min_beams: u32, bridge_cells: usize, large_cells: usize) -> Vec<i32> {
        let n_cells = self.width * self.height;
        let seeds =
            || (0..n_cells).filter(|&c| self.occupied[c] > 0 && self.passable(c, min_beams));
        // Strict sets: shadow counts as unobserved.
        let reach = self.reach_from(seeds(), Shadow::Unobserved, min_beams, bridge_cells);
        let (strict, sizes) = self.strict_sets(&reach);
        // Large sets reach on through shadow, taking in the sets they meet.
        let mut parent: Vec<usize> = (0..sizes.len()).collect();
        let large = |c: usize| strict[c] >= 0 && sizes[strict[c] as usize] >= large_cells;
        // Most small planes have no large set, and nothing to reach on from.
        if sizes.iter().any(|&s| s >= large_cells) {
            let large_seeds = seeds().filter(|&c| large(c));
            let reach_large = self.reach_from(large_seeds, Shadow::Free, min_beams, bridge_cells);
            self.join_through_shadow(&reach_large, &strict, large, &mut parent);
        }
        let mut label = number_sets(&strict, &mut parent);
        self.join_barrier_cells(&mut label);
        label
    }

    /// The connected sets of the cells that `reach` (from [`PlaneGrid::reach_from`]) gets
    /// to: for each cell, its set, else -1; and the occupied cells of each set.
    fn strict_sets(&self, reach: &[u32]) -> (Vec<i32>, Vec<usize>) {
        let n_cells = self.width * self.height;
        let mut strict = vec![-1i32; n_cells];
        let mut sizes: Vec<usize> = Vec::new();
        // The sets do not depend on the order cells are visited in: a stack will do.
        let mut stack = Vec::new();
        for start in 0..n_cells {
            if strict[start] >= 0 || reach[start] != 0 || self.occupied[start] == 0 {
                continue;
            }
            let id = sizes.len() as i32;
            sizes.push(0);
            strict[start] = id;
            stack.push(start);
            while let Some(c) = stack.pop() {
                if self.occupied[c] > 0 {
                    sizes[id as usize] += 1;
                }
                for n in self.neighbours(c).into_iter().flatten() {
                    if strict[n] < 0 && reach[n] != u32::MAX {
                        strict[n] = id;
                        stack.push(n);
                    }
                }
            }
        }
        (strict, sizes)
    }

    /// Joins (in the union-find `parent` over the strict sets) each set that a large set's
    /// cells reach through shadow (`reach_large`) to that large set.
    fn join_through_shadow(
        &self,
        reach_large: &[u32],
        strict: &[i32],
        large: impl Fn(usize) -> bool,
        parent: &mut [usize],
    ) {
        let n_cells = self.width * self.height;
        let mut stack = Vec::new();
        let mut seen = vec![false; n_cells];
        for start in 0..n_cells {
            if seen[start] || reach_large[start] != 0 || !large(start) {
                continue;
            }
            let mine = strict[start] as usize;
            seen[start] = true;
            stack.push(start);
            while let Some(c) = stack.pop() {
                if strict[c] >= 0 && self.occupied[c] > 0 {
                    let (a, b) = (root(parent, mine), root(parent, strict[c] as usize));
                    parent[a.max(b)] = a.min(b);
                }
                for n in self.neighbours(c).into_iter().flatten() {
                    if !seen[n] && reach_large[n] != u32::MAX {
                        seen[n] = true;
                        stack.push(n);
                    }
                }
            }
        }
    }

    /// Gives each occupied cell without a surface (a barrier cell) the surface that holds
    /// the most points in the cells around it (a wall's foot goes to the floor in front of
    /// it, not to what was seen through a door beyond). Decided on the labels before any of
    /// them, then applied.
    fn join_barrier_cells(&self, label: &mut [i32]) {
        let (w, h) = (self.width, self.height);
        let mut joined: Vec<(usize, i32)> = Vec::new();
        for c in 0..w * h {
            if label[c] >= 0 || self.occupied[c] == 0 {
                continue;
            }
            let (x, y) = ((c % w) as i64, (c / w) as i64);
            let mut votes: Vec<(i32, u64)> = Vec::new();
            for dy in -2..=2i64 {
                for dx in -2..=2i64 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let n = ny as usize * w + nx as usize;
                    let l = label[n];
                    if l < 0 || self.occupied[n] == 0 {
                        continue;
                    }
                    match votes.iter_mut().find(|(k, _)| *k == l) {
                        Some((_, v)) => *v += u64::from(self.occupied[n]),
                        None => votes.push((l, u64::from(self.occupied[n]))),
                    }
                }
            }
            if let Some(&(l, _)) = votes
                .iter()
                .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
            {
                joined.push((c, l));
            }
        }
        for (c, l) in joined {
            label[c] = l;
        }
    }
}

/// The root of set `i` in the union-find `parent`, halving the path on the way.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// For each cell, the number of the joined set (roots of `parent`) its strict set belongs
/// to, else -1: numbered in raster order of their first cell.
fn number_sets(strict: &[i32], parent: &mut [usize]) -> Vec<i32> {
    let mut number = vec![-1i32; parent.len()];
    let mut next = 0i32;
    let mut label = vec![-1i32; strict.len()];
    for c in 0..strict.len() {
        if strict[c] < 0 {
            continue;
        }
        let r = root(parent, strict[c] as usize);
        if number[r] < 0 {
            number[r] = next;
            next += 1;
        }
        label[c] = number[r];
    }
    label
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::{Plane, Vector3};

    fn grid() -> PlaneGrid {
        let plane = Plane {
            normal: Vector3::z(),
            d: 0.0,
        };
        PlaneGrid::new(
            PlaneBasis::new(plane),
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 1.0),
            0.1,
        )
    }

    fn occupy(g: &mut PlaneGrid, x0: f64, x1: f64) {
        let mut x = x0;
        while x < x1 {
            for y in [0.05, 0.25, 0.45, 0.65, 0.85] {
                if let Some(c) = g.cell(&Point2::new(x, y)) {
                    g.occupied[c] += 1;
                }
            }
            x += 0.1;
        }
    }

    #[test]
    fn barriers_clipped_to_the_raster_mark_what_the_whole_segment_does() {
        let mut uniform = crate::test_rng::uniform(12345);
        let mut next = || uniform() * 6.0 - 2.5;
        for _ in 0..300 {
            let (a, b) = (Point2::new(next(), next()), Point2::new(next(), next()));
            let mut clipped = grid();
            clipped.mark_barrier(&a, &b, BarrierEnds::Exact, 0.0);
            // Every sample of the segment, as before the clipping.
            let mut whole = grid();
            let steps = (((b - a).norm() / (0.25 * whole.cell_m)).ceil() as usize).max(1);
            let mut previous = None;
            for s in 0..=steps {
                let q = a + (b - a) * (s as f64 / steps as f64);
                previous = whole.mark_step(&q, previous, Extension::Always);
            }
            assert_eq!(clipped.barrier, whole.barrier, "segment {a:?} {b:?}");
        }
    }

    #[test]
    fn unseen_gaps_join_seen_through_gaps_and_barriers_split() {
        let mut g = grid();
        occupy(&mut g, 0.05, 0.35);
        occupy(&mut g, 0.65, 0.95);
        // The gap between is unknown: one surface.
        let l = g.components(1, 100, 0);
        let (a, b) = (
            g.cell(&Point2::new(0.1, 0.5)),
            g.cell(&Point2::new(0.9, 0.5)),
        );
        let (a, b) = (a.expect("inside"), b.expect("inside"));
        assert_eq!(l[a], l[b]);
        // A barrier across the gap (and the margin): two.
        let mut split = g.clone();
        split.mark_barrier(
            &Point2::new(0.5, 0.3),
            &Point2::new(0.51, 0.6),
            BarrierEnds::Extended,
            0.0,
        );
        let l = split.components(1, 100, 0);
        assert!(l[a] >= 0 && l[b] >= 0 && l[a] != l[b]);
        // Seen through across the whole raster between them: two.
        let mut seen = g.clone();
        for c in 0..seen.through.len() {
            let x = (c % seen.width) as f64 * 0.1 + seen.min.x;
            if (0.4..0.6).contains(&(x + 0.05)) {
                seen.through[c] = 3;
            }
        }
        let l = seen.components(1, 100, 0);
        assert!(l[a] != l[b]);
        // A gap wider than twice the bridge: two.
        let l = g.components(1, 1, 0);
        assert!(l[a] != l[b]);
    }

    #[test]
    fn only_large_surfaces_pass_through_shadow() {
        // Two patches 0.3 m x 0.5 m with 0.3 m of shadow between them (a table in front).
        let mut g = grid();
        occupy(&mut g, 0.05, 0.35);
        occupy(&mut g, 0.65, 0.95);
        for c in 0..g.shadow.len() {
            let x = (c % g.width) as f64 * 0.1 + g.min.x + 0.05;
            if (0.35..0.65).contains(&x) {
                g.shadow[c] = 2;
            }
        }
        let (a, b) = (
            g.cell(&Point2::new(0.1, 0.5)).expect("inside"),
            g.cell(&Point2::new(0.9, 0.5)).expect("inside"),
        );
        // Bridging one cell at most: only a large surface crosses the shadow.
        let small = g.components(1, 1, 100);
        assert!(small[a] >= 0 && small[b] >= 0 && small[a] != small[b]);
        let large = g.components(1, 1, 10);
        assert_eq!(large[a], large[b]);
    }

    #[test]
    fn a_point_far_off_grows_the_cells_instead_of_overflowing() {
        let plane = Plane {
            normal: Vector3::z(),
            d: 0.0,
        };
        let g = PlaneGrid::new(
            PlaneBasis::new(plane),
            Point2::new(0.0, 0.0),
            Point2::new(3.0e38, 1.0),
            0.05,
        );
        assert!(g.width * g.height <= MAX_CELLS && g.cell_m > 0.05);
        assert!(g.cell(&Point2::new(1.0e38, 0.5)).is_some());
    }
}
