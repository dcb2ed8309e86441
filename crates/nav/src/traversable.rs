//! Where a robot of a given radius may stand on an occupancy grid.

use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_geometry::{Point2, Pose2, squared_distance_transform};

/// A grid's free cells with their clearance, for a robot of one radius.
#[derive(Debug, Clone)]
pub struct Traversable {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Edge of a cell, metres.
    pub resolution_m: f64,
    /// `world_from_grid`: the pose of the lower-left corner of cell (0, 0).
    pub origin: Pose2,
    /// The robot's radius, metres.
    pub radius_m: f64,
    /// The clearance kept beyond the radius, metres.
    pub margin_m: f64,
    /// Per cell (row 0 at the bottom): the distance from its center to the nearest center
    /// of a cell that is not free (occupied or unknown), metres; 0 on such cells.
    pub clearance_m: Vec<f32>,
    /// Per cell: whether the robot may stand there: free, and at least the radius, the
    /// margin and half a cell's diagonal (for where in its cell an obstacle lies) from every
    /// blocked cell's center.
    pub ok: Vec<bool>,
    /// Per cell: free (occupancy below 20 %, as map_saver writes free cells).
    pub free: Vec<bool>,
    /// Per cell: unknown (not free, not an obstacle).
    pub unknown: Vec<bool>,
}

impl Traversable {
    /// The cells of `map` a robot of `radius_m` may stand on, keeping `margin_m` more: an
    /// inflation by a distance transform.
    pub fn of(map: &OccupancyMap, radius_m: f64, margin_m: f64) -> Traversable {
        let (w, h) = (map.width, map.height);
        let free: Vec<bool> = (0..w * h)
            .map(|i| map.cells.get(i).is_some_and(|&v| (0..20).contains(&v)))
            .collect();
        let unknown = (0..w * h)
            .map(|i| map.cells.get(i).is_none_or(|&v| v < 0))
            .collect();
        let res = map.resolution_m;
        let clearance_m: Vec<f32> = squared_distance_transform(&free, w, h)
            .into_iter()
            .map(|d2| (d2.sqrt() * res) as f32)
            .collect();
        // An obstacle may lie anywhere in its cell: up to half a diagonal nearer than the
        // cell's center.
        let need = radius_m + margin_m + res * std::f64::consts::FRAC_1_SQRT_2;
        let ok = clearance_m.iter().map(|&c| f64::from(c) >= need).collect();
        Traversable {
            width: w,
            height: h,
            resolution_m: res,
            origin: map.origin,
            radius_m,
            margin_m,
            clearance_m,
            ok,
            free,
            unknown,
        }
    }

    /// The cell holding a map-frame point, if it is on the grid.
    pub fn cell_of(&self, p: Point2) -> Option<usize> {
        let local = self.origin.inverse().transform_point(p);
        let (c, r) = (
            (local.x / self.resolution_m).floor(),
            (local.y / self.resolution_m).floor(),
        );
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.width && (r as usize) < self.height)
            .then(|| r as usize * self.width + c as usize)
    }

    /// The map-frame center of a cell.
    pub fn center(&self, i: usize) -> Point2 {
        let (c, r) = ((i % self.width) as f64, (i / self.width) as f64);
        self.origin.transform_point(Point2::new(
            (c + 0.5) * self.resolution_m,
            (r + 0.5) * self.resolution_m,
        ))
    }

    /// Whether the robot may stand at a map-frame point (the cell holding it).
    pub fn ok_at(&self, p: Point2) -> bool {
        self.cell_of(p).is_some_and(|i| self.ok[i])
    }

    /// The traversable cell nearest to `p` within `search_m`, if any.
    pub fn nearest_ok(&self, p: Point2, search_m: f64) -> Option<usize> {
        let here = self.cell_of(p)?;
        let k = (search_m / self.resolution_m).ceil() as i64;
        let (hc, hr) = ((here % self.width) as i64, (here / self.width) as i64);
        let mut best: Option<(i64, usize)> = None;
        for dr in -k..=k {
            for dc in -k..=k {
                let (c, r) = (hc + dc, hr + dr);
                let d2 = dr * dr + dc * dc;
                if c < 0 || r < 0 || c >= self.width as i64 || r >= self.height as i64 || d2 > k * k
                {
                    continue;
                }
                let i = r as usize * self.width + c as usize;
                if self.ok[i] && best.is_none_or(|(b, _)| d2 < b) {
                    best = Some((d2, i));
                }
            }
        }
        best.map(|(_, i)| i)
    }

    /// Whether the straight segment between two map-frame points keeps the robot on
    /// traversable cells (sampled at a quarter of a cell).
    pub fn line_ok(&self, a: Point2, b: Point2) -> bool {
        let steps = ((b - a).norm() / (self.resolution_m / 4.0)).ceil().max(1.0) as usize;
        (0..=steps).all(|k| self.ok_at(a + (b - a) * (k as f64 / steps as f64)))
    }
}

/// A map of `width x height` cells of 5 cm with its lower-left corner at the origin, for
/// tests.
#[cfg(test)]
pub(crate) fn test_map(width: usize, height: usize, cells: Vec<i8>) -> OccupancyMap {
    OccupancyMap {
        width,
        height,
        resolution_m: 0.05,
        origin: Pose2::IDENTITY,
        cells,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_is_traversable_where_the_robot_clears_every_blocked_cell() {
        // 40 x 20 cells of 0.05 m, a wall along column 20, unknown in the top row.
        let (w, h) = (40, 20);
        let mut cells = vec![0i8; w * h];
        for r in 0..h {
            cells[r * w + 20] = 100;
        }
        for c in 0..w {
            cells[(h - 1) * w + c] = -1;
        }
        let map = test_map(w, h, cells);
        let t = Traversable::of(&map, 0.15, 0.05);
        // Column 15 is 5 cells (0.25 m) from the wall: 0.25 >= 0.15 + 0.05 + 0.035.
        assert!(t.ok[5 * w + 15]);
        // Column 16 is 0.2 m from it: too close.
        assert!(!t.ok[5 * w + 16]);
        // Row 14 is 5 cells under the unknown row, row 15 four.
        assert!(t.ok[14 * w + 5] && !t.ok[15 * w + 5]);
        assert!(!t.line_ok(t.center(5 * w + 10), t.center(5 * w + 30)));
        assert!(t.line_ok(t.center(5 * w + 5), t.center(10 * w + 12)));
    }
}
