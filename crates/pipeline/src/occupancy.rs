//! Conversions between the stages' grids and ROS map_server maps.

use hybridmap_formats::map_server::{FREE, OCCUPIED, OccupancyMap, UNKNOWN};
use hybridmap_geometry::Pose2;
use hybridmap_slam::Grid;
use hybridmap_topology::free_space::FreeSpace;

/// The observed part of a SLAM grid as a trinary map: a cell whose hit ratio exceeds
/// `occupied_ratio` is occupied ([`OCCUPIED`]), any other observed cell free ([`FREE`]), the
/// rest unknown ([`UNKNOWN`]).
pub fn occupancy_map(grid: &Grid, occupied_ratio: f64) -> OccupancyMap {
    let res = grid.resolution_m();
    let Some((lo, hi)) = grid.observed_bounds() else {
        return OccupancyMap {
            width: 0,
            height: 0,
            resolution_m: res,
            origin: Pose2::IDENTITY,
            cells: Vec::new(),
        };
    };
    let (width, height) = ((hi.0 - lo.0 + 1) as usize, (hi.1 - lo.1 + 1) as usize);
    let mut cells = vec![UNKNOWN; width * height];
    for row in 0..height {
        for col in 0..width {
            let cell = grid.get((lo.0 + col as i32, lo.1 + row as i32));
            if let Some(p) = cell.occupancy() {
                cells[row * width + col] = if p > occupied_ratio { OCCUPIED } else { FREE };
            }
        }
    }
    OccupancyMap {
        width,
        height,
        resolution_m: res,
        origin: Pose2::new(lo.0 as f64 * res, lo.1 as f64 * res, 0.0),
        cells,
    }
}

/// The free space of a map_server map, for room segmentation.
pub fn free_space_of(map: &OccupancyMap) -> FreeSpace {
    FreeSpace::from_occupancy(
        map.width,
        map.height,
        map.resolution_m,
        map.origin,
        &map.cells,
    )
}
