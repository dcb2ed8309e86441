//! The free space of an occupancy grid as a binary mask, and its clutter.
//!
//! Cells are row-major with row 0 at the bottom, as in ROS `nav_msgs/OccupancyGrid`; the
//! grid's `origin` is the world pose of the lower-left corner of cell (0, 0).

use hybridmap_geometry::{Point2, Pose2};

/// The free cells of a grid, with the grid's placement in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeSpace {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Edge length of a cell, metres.
    pub resolution_m: f64,
    /// World pose of the lower-left corner of cell (0, 0) (`world_from_grid`).
    pub origin: Pose2,
    /// `width * height` flags, `true` where the cell is free.
    pub free: Vec<bool>,
}

impl FreeSpace {
    /// The free space of ROS occupancy cells (-1 unknown, 0..=100 percent): a cell is free
    /// when its occupancy is below 20 %, as `map_saver` writes free cells. Cells missing
    /// from a short `cells` slice are not free.
    pub fn from_occupancy(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: Pose2,
        cells: &[i8],
    ) -> FreeSpace {
        let free = (0..width * height)
            .map(|i| cells.get(i).is_some_and(|&v| (0..20).contains(&v)))
            .collect();
        FreeSpace {
            width,
            height,
            resolution_m,
            origin,
            free,
        }
    }

    /// Number of free cells.
    pub fn free_count(&self) -> usize {
        self.free.iter().filter(|&&f| f).count()
    }

    /// The world coordinates of the center of cell `index`.
    pub fn cell_center(&self, index: usize) -> Point2 {
        let (col, row) = (index % self.width, index / self.width);
        self.grid_point_to_world(col as f64 + 0.5, row as f64 + 0.5)
    }

    /// The world coordinates of a point given in cell units (`col`, `row` as floats, the
    /// lower-left corner of the grid at `(0, 0)`).
    pub fn grid_point_to_world(&self, col: f64, row: f64) -> Point2 {
        self.grid_to_world()(col, row)
    }

    /// [`FreeSpace::grid_point_to_world`] as a function, for mapping many points.
    pub fn grid_to_world(&self) -> impl Fn(f64, f64) -> Point2 + use<> {
        let world_from_grid = self.origin.point_transform();
        let res = self.resolution_m;
        move |col, row| world_from_grid(Point2::new(col * res, row * res))
    }

    /// The cell containing a world point, if inside the grid.
    pub fn world_to_cell(&self, p: Point2) -> Option<usize> {
        let local = self.origin.inverse().transform_point(p);
        let col = (local.x / self.resolution_m).floor();
        let row = (local.y / self.resolution_m).floor();
        if !(col >= 0.0 && row >= 0.0 && col < self.width as f64 && row < self.height as f64) {
            return None;
        }
        Some(row as usize * self.width + col as usize)
    }

    /// The smallest block of cells `(col0, row0, width, height)` holding every free cell,
    /// grown by `margin` cells on each side within the grid; `None` without free cells.
    pub fn free_bounds(&self, margin: usize) -> Option<(usize, usize, usize, usize)> {
        let (mut c0, mut r0, mut c1, mut r1) = (usize::MAX, usize::MAX, 0, 0);
        for (r, row) in self.free.chunks_exact(self.width.max(1)).enumerate() {
            let (Some(first), Some(last)) =
                (row.iter().position(|&f| f), row.iter().rposition(|&f| f))
            else {
                continue;
            };
            c0 = c0.min(first);
            c1 = c1.max(last);
            r0 = r0.min(r);
            r1 = r1.max(r);
        }
        if c0 == usize::MAX {
            return None;
        }
        let (c0, r0) = (c0.saturating_sub(margin), r0.saturating_sub(margin));
        let c1 = (c1 + margin).min(self.width - 1);
        let r1 = (r1 + margin).min(self.height - 1);
        Some((c0, r0, c1 - c0 + 1, r1 - r0 + 1))
    }

    /// The block of cells `width` x `height` from `(col0, row0)`, placed where it lies in
    /// the world. The block must lie inside the grid.
    pub fn crop(&self, col0: usize, row0: usize, width: usize, height: usize) -> FreeSpace {
        let mut free = Vec::with_capacity(width * height);
        for r in row0..row0 + height {
            free.extend_from_slice(
                &self.free[r * self.width + col0..r * self.width + col0 + width],
            );
        }
        FreeSpace {
            width,
            height,
            resolution_m: self.resolution_m,
            origin: self.origin
                * Pose2::new(
                    col0 as f64 * self.resolution_m,
                    row0 as f64 * self.resolution_m,
                    0.0,
                ),
            free,
        }
    }

    /// A copy in which every blocked island smaller than `max_area_m2` is free.
    ///
    /// An island is an 8-connected group of blocked cells that does not touch the grid's
    /// border. Chair legs, bins and free-standing small furniture are such islands: they
    /// never divide a room, but they disturb the clearance that room segmentation reads.
    /// Walls and furniture standing against walls are connected to the building's outline
    /// and are kept. Returns the copy and the number of cells freed.
    pub fn without_clutter(&self, max_area_m2: f64) -> (FreeSpace, usize) {
        let max_cells = (max_area_m2 / (self.resolution_m * self.resolution_m)).floor() as usize;
        let mut out = self.clone();
        if max_cells == 0 {
            return (out, 0);
        }
        let (w, h) = (self.width, self.height);
        // The blocked cells as runs along rows, `(row, first column, last column)`, row by row;
        // the groups are unions of runs that touch, in this row or the one before (diagonals
        // count). A run is much cheaper to visit than its cells.
        let mut runs: Vec<(usize, usize, usize)> = Vec::new();
        let mut row_start = Vec::with_capacity(h + 1);
        for r in 0..h {
            row_start.push(runs.len());
            let row = &self.free[r * w..(r + 1) * w];
            let mut c = 0;
            while c < w {
                if row[c] {
                    c += 1;
                    continue;
                }
                let c0 = c;
                while c < w && !row[c] {
                    c += 1;
                }
                runs.push((r, c0, c - 1));
            }
        }
        row_start.push(runs.len());
        let mut parent: Vec<u32> = (0..runs.len() as u32).collect();
        fn root(parent: &mut [u32], mut i: u32) -> u32 {
            while parent[i as usize] != i {
                let up = parent[parent[i as usize] as usize];
                parent[i as usize] = up;
                i = up;
            }
            i
        }
        for r in 1..h {
            // Both rows' runs in column order: a run can touch only the runs it overlaps.
            let (mut i, mut j) = (row_start[r], row_start[r - 1]);
            while i < row_start[r + 1] && j < row_start[r] {
                let ((_, a0, a1), (_, b0, b1)) = (runs[i], runs[j]);
                if a0 <= b1 + 1 && b0 <= a1 + 1 {
                    let (ra, rb) = (root(&mut parent, i as u32), root(&mut parent, j as u32));
                    if ra != rb {
                        parent[ra.max(rb) as usize] = ra.min(rb);
                    }
                }
                if a1 < b1 {
                    i += 1;
                } else {
                    j += 1;
                }
            }
        }
        // Each group's cells and whether it touches the border, at its root.
        let mut size = vec![0usize; runs.len()];
        let mut at_border = vec![false; runs.len()];
        for (k, &(r, c0, c1)) in runs.iter().enumerate() {
            let g = root(&mut parent, k as u32) as usize;
            size[g] += c1 - c0 + 1;
            at_border[g] |= r == 0 || r + 1 == h || c0 == 0 || c1 + 1 == w;
        }
        let mut freed = 0;
        for (k, &(r, c0, c1)) in runs.iter().enumerate() {
            let g = root(&mut parent, k as u32) as usize;
            if !at_border[g] && size[g] <= max_cells {
                out.free[r * w + c0..=r * w + c1].fill(true);
                freed += c1 - c0 + 1;
            }
        }
        (out, freed)
    }
}

/// Calls `f` with the index of each of the up to 8 neighbours of cell `(c, r)`.
#[inline]
pub fn for_each_neighbour8(c: usize, r: usize, w: usize, h: usize, mut f: impl FnMut(usize)) {
    let c0 = c.saturating_sub(1);
    let c1 = (c + 1).min(w - 1);
    let r0 = r.saturating_sub(1);
    let r1 = (r + 1).min(h - 1);
    for rr in r0..=r1 {
        for cc in c0..=c1 {
            if rr != r || cc != c {
                f(rr * w + cc);
            }
        }
    }
}

/// Calls `f` with the index of each of the up to 4 edge neighbours of cell `(c, r)`.
#[inline]
pub fn for_each_neighbour4(c: usize, r: usize, w: usize, h: usize, mut f: impl FnMut(usize)) {
    if c > 0 {
        f(r * w + c - 1);
    }
    if c + 1 < w {
        f(r * w + c + 1);
    }
    if r > 0 {
        f((r - 1) * w + c);
    }
    if r + 1 < h {
        f((r + 1) * w + c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn space(w: usize, h: usize, blocked: &[(usize, usize)]) -> FreeSpace {
        let mut free = vec![true; w * h];
        for &(c, r) in blocked {
            free[r * w + c] = false;
        }
        FreeSpace {
            width: w,
            height: h,
            resolution_m: 0.1,
            origin: Pose2::IDENTITY,
            free,
        }
    }

    #[test]
    fn occupancy_below_twenty_percent_is_free() {
        let s = FreeSpace::from_occupancy(4, 1, 0.05, Pose2::IDENTITY, &[0, 19, 20, -1]);
        assert_eq!(s.free, vec![true, true, false, false]);
        let short = FreeSpace::from_occupancy(3, 1, 0.05, Pose2::IDENTITY, &[0]);
        assert_eq!(short.free, vec![true, false, false]);
    }

    #[test]
    fn small_islands_are_freed_but_border_walls_stay() {
        // A wall along the left border, a 2-cell island and a 6-cell island.
        let mut blocked: Vec<(usize, usize)> = (0..10).map(|r| (0, r)).collect();
        blocked.extend([(4, 4), (5, 5)]);
        blocked.extend((2..8).map(|c| (c, 8)));
        let s = space(10, 10, &blocked);
        // 0.04 m2 = 4 cells of 0.1 m.
        let (clean, freed) = s.without_clutter(0.04);
        assert_eq!(freed, 2);
        assert!(clean.free[4 * 10 + 4] && clean.free[5 * 10 + 5]);
        assert!(!clean.free[8 * 10 + 3]);
        assert!((0..10).all(|r| !clean.free[r * 10]));
    }

    #[test]
    fn islands_are_the_eight_connected_groups_of_a_flood_fill() {
        // Random grids against a plain flood fill over the 8 neighbours: U shapes whose arms
        // join further down, diagonal contacts, groups touching the border.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut freed_in_all = 0;
        for (w, h, one_in, max_cells) in
            [(23, 17, 3, 5), (40, 9, 2, 30), (12, 31, 4, 2), (1, 7, 2, 9)]
        {
            let free: Vec<bool> = (0..w * h).map(|_| next() % one_in != 0).collect();
            let s = FreeSpace {
                width: w,
                height: h,
                resolution_m: 1.0,
                origin: Pose2::IDENTITY,
                free: free.clone(),
            };
            let (clean, freed) = s.without_clutter(max_cells as f64);
            let mut expected = free.clone();
            let mut seen = vec![false; w * h];
            for start in 0..w * h {
                if free[start] || seen[start] {
                    continue;
                }
                seen[start] = true;
                let (mut group, mut stack, mut border) = (Vec::new(), vec![start], false);
                while let Some(i) = stack.pop() {
                    group.push(i);
                    let (c, r) = (i % w, i / w);
                    border |= c == 0 || r == 0 || c + 1 == w || r + 1 == h;
                    for_each_neighbour8(c, r, w, h, |j| {
                        if !free[j] && !seen[j] {
                            seen[j] = true;
                            stack.push(j);
                        }
                    });
                }
                if !border && group.len() <= max_cells {
                    group.iter().for_each(|&i| expected[i] = true);
                }
            }
            assert_eq!(clean.free, expected, "{w} x {h}");
            let became = expected
                .iter()
                .zip(&free)
                .filter(|(e, f)| **e && !**f)
                .count();
            assert_eq!(freed, became, "{w} x {h}");
            freed_in_all += freed;
        }
        assert!(freed_in_all > 0);
    }

    #[test]
    fn cell_centers_follow_the_origin() {
        let mut s = space(4, 4, &[]);
        s.origin = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let p = s.cell_center(1); // col 1, row 0: local (0.15, 0.05)
        assert!((p.x - (1.0 - 0.05)).abs() < 1e-12 && (p.y - (2.0 + 0.15)).abs() < 1e-12);
        assert_eq!(s.world_to_cell(p), Some(1));
        assert_eq!(s.world_to_cell(Point2::new(-5.0, 0.0)), None);
    }
}
