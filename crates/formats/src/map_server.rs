//! ROS `map_server` occupancy maps: a YAML file naming a PGM or PNG image.
//!
//! Cells follow ROS `nav_msgs/OccupancyGrid`: row-major, `index = row * width + col`, row 0
//! is the *bottom* row of the image (the pixel at `origin` is the image's lower-left pixel);
//! `-1` is unknown, `0..=100` the occupancy probability in percent.
//!
//! Reading follows `map_server`: a pixel's value `v` (the average of its colour channels;
//! alpha is ignored) is first negated if `negate` is set (`v = 255 - v`); then
//! `p = (255 - v) / 255` and
//!
//! * `trinary` (default): `p > occupied_thresh` → 100, `p < free_thresh` → 0, else -1;
//! * `scale`: the same, but between the thresholds `99 * (p - free) / (occ - free)`, rounded;
//! * `raw`: the value `v` itself (values above 100 become -1: they are not occupancies).
//!
//! Writing follows `map_saver`: occupied (`>= 65`) → 0, free (`0..=19`) → 254, anything else
//! (unknown or in between) → 205, with `occupied_thresh: 0.65` and `free_thresh: 0.196`, so
//! that a trinary map reads back exactly (205 gives `p = 0.19608`, just above 0.196).

mod images;
mod reader;
#[cfg(test)]
mod test_support;
mod writer;

use hybridmap_geometry::{Point2, Pose2};

pub use images::read_grayscale;
pub use reader::{MAX_RESOLUTION_M, MIN_RESOLUTION_M, read_map};
pub use writer::{png_bytes, write_map, write_png};

/// An occupied cell of an [`OccupancyMap`] (`nav_msgs/OccupancyGrid`'s certain obstacle).
pub const OCCUPIED: i8 = 100;
/// A free cell of an [`OccupancyMap`].
pub const FREE: i8 = 0;
/// A cell of an [`OccupancyMap`] never observed.
pub const UNKNOWN: i8 = -1;

/// An occupancy grid map in ROS `OccupancyGrid` convention (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyMap {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Edge length of a cell, metres.
    pub resolution_m: f64,
    /// Pose of the lower-left corner of cell (0, 0) in the world (`world_from_map`).
    pub origin: Pose2,
    /// `width * height` cells, row 0 at the bottom: -1 unknown, 0..=100 occupancy percent.
    pub cells: Vec<i8>,
}

/// Cells in ROS order (row 0 at the bottom) from an image's pixels (top row first), each
/// the occupancy `cell_of` gives its grey value; missing pixels are unknown (-1).
fn rows_flipped(width: usize, height: usize, pixels: &[u8], cell_of: impl Fn(u8) -> i8) -> Vec<i8> {
    let mut cells = vec![-1i8; width * height];
    if width == 0 {
        return cells;
    }
    for (image_row, row_pixels) in pixels.chunks(width).take(height).enumerate() {
        let row = height - 1 - image_row;
        for (cell, &v) in cells[row * width..].iter_mut().zip(row_pixels) {
            *cell = cell_of(v);
        }
    }
    cells
}

impl OccupancyMap {
    /// The cell at column `col`, row `row` (row 0 at the bottom), if inside the map.
    pub fn get(&self, col: usize, row: usize) -> Option<i8> {
        if col >= self.width || row >= self.height {
            return None;
        }
        self.cells.get(row * self.width + col).copied()
    }

    /// The cell `(col, row)` containing the world point `(x, y)`, if inside the map. The
    /// origin's yaw is applied.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let local = self.origin.inverse().transform_point(Point2::new(x, y));
        let col = (local.x / self.resolution_m).floor();
        let row = (local.y / self.resolution_m).floor();
        if !(col >= 0.0 && row >= 0.0 && col.is_finite() && row.is_finite()) {
            return None;
        }
        let (col, row) = (col as usize, row as usize);
        (col < self.width && row < self.height).then_some((col, row))
    }

    /// The world coordinates of the center of cell `(col, row)`; the origin's yaw is applied.
    pub fn cell_center(&self, col: usize, row: usize) -> (f64, f64) {
        let local = Point2::new(
            (col as f64 + 0.5) * self.resolution_m,
            (row as f64 + 0.5) * self.resolution_m,
        );
        let p = self.origin.transform_point(local);
        (p.x, p.y)
    }

    /// A map from a floor-plan image given top row first (as [`read_grayscale`] returns it):
    /// 0 → occupied (100), `>= 250` → free (0), anything else unknown (-1). Rows are flipped
    /// into ROS order; the origin is `(0, 0, 0)`. Missing pixels (if `pixels` is shorter
    /// than `width * height`) are unknown; extra ones are ignored.
    pub fn from_floor_plan(
        width: usize,
        height: usize,
        pixels: &[u8],
        resolution_m: f64,
    ) -> OccupancyMap {
        let cells = rows_flipped(width, height, pixels, |v| match v {
            0 => 100,
            250..=255 => 0,
            _ => -1,
        });
        OccupancyMap {
            width,
            height,
            resolution_m,
            origin: Pose2::IDENTITY,
            cells,
        }
    }

    /// A map from a floor-plan image (top row first) with the IPA room-segmentation
    /// benchmark's convention: pixels `>= 250` are free (0), all others occupied (100). Many
    /// benchmark maps draw walls in dark greys and the outside in light grey (178, 180),
    /// which [`OccupancyMap::from_floor_plan`] would take as unknown. Rows are flipped into
    /// ROS order; the origin is `(0, 0, 0)`; missing pixels are unknown.
    pub fn from_floor_plan_binarized(
        width: usize,
        height: usize,
        pixels: &[u8],
        resolution_m: f64,
    ) -> OccupancyMap {
        let cells = rows_flipped(width, height, pixels, |v| if v >= 250 { 0 } else { 100 });
        OccupancyMap {
            width,
            height,
            resolution_m,
            origin: Pose2::IDENTITY,
            cells,
        }
    }

    fn check(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "map is empty ({} x {} cells)",
                self.width, self.height
            ));
        }
        if self.width.checked_mul(self.height) != Some(self.cells.len()) {
            return Err(format!(
                "map has {} cells for {} x {}",
                self.cells.len(),
                self.width,
                self.height
            ));
        }
        if u32::try_from(self.width).is_err() || u32::try_from(self.height).is_err() {
            return Err("map too large for an image".into());
        }
        if !(self.resolution_m > 0.0 && self.resolution_m.is_finite()) {
            return Err(format!(
                "resolution {} is not a positive number",
                self.resolution_m
            ));
        }
        if ![self.origin.x, self.origin.y, self.origin.theta]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err("origin is not finite".into());
        }
        Ok(())
    }

    /// The image as `map_saver` writes it: top row first, 0 occupied, 254 free, 205 other.
    fn saver_pixels(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.cells.len());
        for row in (0..self.height).rev() {
            let start = row * self.width;
            for &c in self.cells.get(start..start + self.width).unwrap_or(&[]) {
                out.push(match c {
                    65..=100 => 0,
                    0..=19 => 254,
                    _ => 205,
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::OccupancyMap;
    use hybridmap_geometry::Pose2;

    #[test]
    fn coordinates_apply_the_origin_yaw() {
        let m = OccupancyMap {
            width: 4,
            height: 2,
            resolution_m: 0.5,
            origin: Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_2),
            cells: vec![0; 8],
        };
        // column axis points along world +y, row axis along world -x
        let (x, y) = m.cell_center(0, 0);
        assert!(
            (x - 0.75).abs() < 1e-12 && (y - 1.25).abs() < 1e-12,
            "{x} {y}"
        );
        assert_eq!(m.world_to_cell(0.75, 1.25), Some((0, 0)));
        let (x, y) = m.cell_center(3, 1);
        assert_eq!(m.world_to_cell(x, y), Some((3, 1)));
        assert_eq!(m.world_to_cell(1.5, 1.25), None);
        assert_eq!(m.world_to_cell(f64::NAN, 0.0), None);
        let plain = OccupancyMap {
            origin: Pose2::new(-1.0, -1.0, 0.0),
            ..m
        };
        assert_eq!(plain.world_to_cell(-0.9, -0.1), Some((0, 1)));
        assert_eq!(plain.cell_center(1, 0), (-0.25, -0.75));
    }

    #[test]
    fn floor_plan_conversion() {
        // 2 x 2, top row first: [0, 255] / [205, 250]
        let m = OccupancyMap::from_floor_plan(2, 2, &[0, 255, 205, 250], 0.05);
        assert_eq!(m.cells, vec![-1, 0, 100, 0]);
        assert_eq!(m.origin, Pose2::IDENTITY);
        let short = OccupancyMap::from_floor_plan(2, 2, &[0], 0.05);
        assert_eq!(short.cells, vec![-1, -1, 100, -1]);
        let bin = OccupancyMap::from_floor_plan_binarized(2, 2, &[0, 255, 205, 250], 0.05);
        assert_eq!(bin.cells, vec![100, 0, 100, 0]);
        let short = OccupancyMap::from_floor_plan_binarized(2, 2, &[180], 0.05);
        assert_eq!(short.cells, vec![-1, -1, 100, -1]);
    }
}
