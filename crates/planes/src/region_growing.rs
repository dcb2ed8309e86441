//! Region growing: the planes of neighbouring cells are fused into regions while they agree
//! with the region's plane in angle and offset; regions supported by few cells are dropped.

use crate::assign::distance;
use crate::cell_fit::CellPlane;
use crate::cells::CellGrid;
use crate::config::PlanesConfig;
use crate::moments::{Moments, PlaneFit};
use std::collections::VecDeque;

/// Cells whose planes were fused into one.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The cells, in the order they joined.
    pub cells: Vec<usize>,
    /// Moments of the cells' inliers.
    pub moments: Moments,
    /// The least-squares plane of those inliers.
    pub fit: PlaneFit,
}

/// Grows regions over the cells with a plane; returns the kept regions and, for each cell,
/// the index of its region.
pub fn grow_regions(
    grid: &CellGrid,
    cell_planes: &[Option<CellPlane>],
    cfg: &PlanesConfig,
) -> (Vec<Region>, Vec<Option<u32>>) {
    let cos_angle = cfg.grow_angle_deg.to_radians().cos();
    // Seeds: the best supported cells first; ties by cell order.
    let mut seeds: Vec<usize> = (0..cell_planes.len())
        .filter(|&c| cell_planes[c].is_some())
        .collect();
    seeds.sort_by(|&a, &b| {
        let (pa, pb) = (cell_planes[a].as_ref(), cell_planes[b].as_ref());
        let count = |p: Option<&CellPlane>| p.map_or(0, |p| p.moments.count());
        let thick = |p: Option<&CellPlane>| p.map_or(f64::INFINITY, |p| p.fit.spread_m[0]);
        count(pb)
            .cmp(&count(pa))
            .then(thick(pa).total_cmp(&thick(pb)))
            .then(a.cmp(&b))
    });

    let mut taken = vec![false; cell_planes.len()];
    let mut regions = Vec::new();
    let mut queue = VecDeque::new();
    for seed in seeds {
        if taken[seed] {
            continue;
        }
        let Some(first) = cell_planes[seed].as_ref() else {
            continue;
        };
        taken[seed] = true;
        let mut region = Region {
            cells: vec![seed],
            moments: first.moments,
            fit: first.fit,
        };
        queue.clear();
        queue.push_back(seed);
        while let Some(c) = queue.pop_front() {
            for nb in grid.neighbours(c) {
                if taken[nb] {
                    continue;
                }
                let Some(cand) = cell_planes[nb].as_ref() else {
                    continue;
                };
                let plane = &region.fit.plane;
                let parallel = plane.normal.dot(&cand.fit.plane.normal).abs() >= cos_angle;
                let near = distance(plane, &cand.fit.centroid).abs() <= cfg.grow_offset_m;
                if !(parallel && near) {
                    continue;
                }
                taken[nb] = true;
                region.cells.push(nb);
                region.moments.merge(&cand.moments);
                if let Some(fit) = region.moments.fit() {
                    region.fit = fit;
                }
                queue.push_back(nb);
            }
        }
        if region.cells.len() >= cfg.min_region_cells
            && region.moments.count() >= cfg.min_plane_points
        {
            regions.push(region);
        }
    }
    let mut cell_region = vec![None; cell_planes.len()];
    for (r, region) in regions.iter().enumerate() {
        for &c in &region.cells {
            cell_region[c] = Some(r as u32);
        }
    }
    (regions, cell_region)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell_fit::fit_cells;

    #[test]
    fn a_floor_and_a_wall_become_two_regions() {
        let mut pts = Vec::new();
        for i in 0..80 {
            for j in 0..80 {
                pts.push([i as f32 * 0.05, j as f32 * 0.05, 0.0]);
                pts.push([4.1, i as f32 * 0.05, 0.02 + j as f32 * 0.03]);
            }
        }
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let cfg = PlanesConfig::default();
        let grid = CellGrid::build(&pts, &idx, cfg.cell_m);
        let planes = fit_cells(&pts, &grid, &cfg, 0);
        let (regions, cell_region) = grow_regions(&grid, &planes, &cfg);
        assert_eq!(regions.len(), 2, "{regions:?}");
        let normals: Vec<f64> = regions.iter().map(|r| r.fit.plane.normal.z.abs()).collect();
        assert!(normals.iter().any(|&z| z > 0.999) && normals.iter().any(|&z| z < 0.001));
        assert!(cell_region.iter().filter(|r| r.is_some()).count() > 100);
    }
}
