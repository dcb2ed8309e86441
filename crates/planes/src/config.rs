//! The settings of plane extraction: one flat struct whose defaults run well on rotating
//! laser scans of rooms without tuning. Distances in metres, angles in degrees.

use serde::{Deserialize, Serialize};

/// Every setting of [`crate::pipeline`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanesConfig {
    /// Seed of the RANSAC draws; each cell's stream is derived from it and the cell's key.
    pub seed: u64,
    /// Edge of the cubic cells of the first (coarse) pass.
    pub cell_m: f64,
    /// Edge of the cells of the second pass over the points the first left unassigned
    /// (small planes: chair backs, screens, door reveals); 0 turns the pass off.
    pub fine_cell_m: f64,
    /// Fewest points a cell needs for a plane to be fitted in it.
    pub min_cell_points: usize,
    /// Most RANSAC hypotheses per cell (fewer when the consensus is clear early).
    pub ransac_iterations: usize,
    /// Most points of a cell that RANSAC scores a hypothesis on (a fixed stride through them).
    pub ransac_sample_points: usize,
    /// Distance from a plane within which a point is an inlier and gets assigned to it.
    pub inlier_m: f64,
    /// Fewest inliers of a cell's best plane, as a fraction of the cell's points.
    pub min_inlier_fraction: f64,
    /// Region growing: most angle between a region's plane and a neighbouring cell's plane.
    pub grow_angle_deg: f64,
    /// Region growing: most distance of a neighbouring cell's centroid from the region's plane.
    pub grow_offset_m: f64,
    /// Regions supported by fewer cells are dropped.
    pub min_region_cells: usize,
    /// Planes with fewer points are dropped.
    pub min_plane_points: usize,
    /// Coplanar merge: most angle between two regions' planes.
    pub merge_angle_deg: f64,
    /// Coplanar merge: most distance of each region's centroid from the other's plane.
    pub merge_offset_m: f64,
    /// Coplanar merge: points of no region within `inlier_m` of a surface's plane join the
    /// surface when the raster connects them to it (the sparse far parts of a floor).
    pub adopt_loose_points: bool,
    /// ... when they lie at most this far beyond the box of the group's regions in its
    /// plane: the sparse parts of a surface adjoin its region, and strays farther out only
    /// grow the raster, whose every cell costs time.
    pub loose_reach_m: f64,
    /// Raster on a plane that decides what is one surface: cell edge.
    pub surface_grid_m: f64,
    /// A crossing plane separates surfaces of a plane when it extends at least this far
    /// from it (a wall does; a cabinet side does not).
    pub barrier_depth_m: f64,
    /// ... and comes at least this close to it.
    pub barrier_reach_m: f64,
    /// A barrier goes on this far beyond the crossing surface's seen extent through anything
    /// not seen through (a wall seen in part goes on a little), then further only through
    /// what was not observed; 0 keeps it to the second.
    pub barrier_extension_m: f64,
    /// Barriers of collinear pieces (a wall on both sides of a door or an opening) are
    /// joined across gaps up to this long.
    pub opening_bridge_m: f64,
    /// Gaps in what was seen of a plane up to this wide are bridged (a floor under a table);
    /// surfaces farther apart are one only where the plane was seen around the gap.
    pub bridge_m: f64,
    /// A beam passes through a plane where its point lies at least this far beyond it.
    pub see_through_margin_m: f64,
    /// Beams through one raster cell that prove a plane absent there.
    pub see_through_beams: u32,
    /// Most tilt of a horizontal plane's normal from the up direction.
    pub horizontal_tolerance_deg: f64,
    /// Most tilt of a vertical plane's normal from the horizontal.
    pub vertical_tolerance_deg: f64,
    /// Fewest square metres of a horizontal plane that may be the floor or the ceiling.
    pub large_plane_m2: f64,
    /// Horizontal planes within this height of each other lie at a similar height.
    pub same_height_m: f64,
    /// A vertical plane touches the floor (ceiling) when it reaches this close to it.
    pub touch_m: f64,
    /// Lowest table top above the floor.
    pub table_min_height_m: f64,
    /// Highest table top above the floor.
    pub table_max_height_m: f64,
    /// Rays cast from the scan position to trace the room outline.
    pub outline_rays: usize,
    /// Gaps between wall segments shorter than this are closed without a virtual segment.
    pub outline_gap_m: f64,
}

impl Default for PlanesConfig {
    fn default() -> Self {
        PlanesConfig {
            seed: 1,
            cell_m: 0.5,
            fine_cell_m: 0.2,
            min_cell_points: 12,
            ransac_iterations: 64,
            ransac_sample_points: 192,
            inlier_m: 0.03,
            min_inlier_fraction: 0.4,
            grow_angle_deg: 10.0,
            grow_offset_m: 0.05,
            min_region_cells: 2,
            min_plane_points: 60,
            merge_angle_deg: 4.0,
            merge_offset_m: 0.04,
            adopt_loose_points: true,
            loose_reach_m: 1.5,
            surface_grid_m: 0.05,
            barrier_depth_m: 1.0,
            barrier_reach_m: 0.3,
            barrier_extension_m: 0.0,
            opening_bridge_m: 2.5,
            bridge_m: 1.0,
            see_through_margin_m: 0.08,
            see_through_beams: 1,
            horizontal_tolerance_deg: 10.0,
            vertical_tolerance_deg: 10.0,
            large_plane_m2: 1.0,
            same_height_m: 0.15,
            touch_m: 0.25,
            table_min_height_m: 0.6,
            table_max_height_m: 1.1,
            outline_rays: 1440,
            outline_gap_m: 0.15,
        }
    }
}

impl PlanesConfig {
    /// What is wrong with the settings, if anything.
    pub fn problem(&self) -> Option<String> {
        let positive = [
            ("cell_m", self.cell_m),
            ("inlier_m", self.inlier_m),
            ("surface_grid_m", self.surface_grid_m),
            ("grow_offset_m", self.grow_offset_m),
            ("merge_offset_m", self.merge_offset_m),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Some(format!("{name} must be positive, not {v}"));
            }
        }
        if !(self.fine_cell_m.is_finite() && self.fine_cell_m >= 0.0) {
            return Some(format!(
                "fine_cell_m must be 0 or positive, not {}",
                self.fine_cell_m
            ));
        }
        if self.loose_reach_m.is_nan() || self.loose_reach_m < 0.0 {
            return Some(format!(
                "loose_reach_m must be 0 or more, not {}",
                self.loose_reach_m
            ));
        }
        if self.min_cell_points < 3 {
            return Some("min_cell_points must be at least 3".into());
        }
        if self.ransac_iterations == 0 || self.ransac_sample_points < 3 {
            return Some("ransac_iterations and ransac_sample_points must be positive".into());
        }
        None
    }
}
