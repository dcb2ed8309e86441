//! Regions as the coplanar merge and its barriers see them: points, plane, hull and
//! footprint.

use crate::assign::{moments_of, point};
use crate::chunked;
use crate::hull::{HULL_ROW_M, Hull, PlaneBasis, convex_hull_of_rows, hull_of};
use crate::moments::{Moments, PlaneFit};
use hybridmap_geometry::Point2;

/// A region as the merge sees it: its points, plane and hull.
#[derive(Debug, Clone)]
pub struct RegionInfo {
    /// Indices of its points, in point order.
    pub members: Vec<u32>,
    /// The moments of its points.
    pub moments: Moments,
    /// Its least-squares plane.
    pub fit: PlaneFit,
    /// The hull of its points in its own plane.
    pub hull: Hull,
    /// Its footprint: the centers of the cells of [`FOOTPRINT_CELL_M`] in its plane that
    /// hold its points, sorted. Where it reaches and how far it extends, at a fraction of
    /// the cost of its points.
    pub footprint: Vec<hybridmap_geometry::Point3>,
}

/// Cell edge of a region's footprint, metres.
pub const FOOTPRINT_CELL_M: f64 = 0.1;

impl RegionInfo {
    /// The region of the points `members`; `None` for fewer than three points.
    pub fn new(points: &[[f32; 3]], members: Vec<u32>) -> Option<RegionInfo> {
        let moments = moments_of(points, &members);
        let fit = moments.fit()?;
        let basis = PlaneBasis::new(fit.plane);
        // Projected once, for the hull and the footprint.
        let projected: Vec<Point2> =
            chunked::map(&members, |&i| basis.coords_of(&point(&points[i as usize])));
        let hull = hull_of(&basis, convex_hull_of_rows(&projected, HULL_ROW_M));
        let footprint = footprint_cells(&projected)
            .into_iter()
            .map(|(x, y)| {
                let q = Point2::new(x as f64 + 0.5, y as f64 + 0.5) * FOOTPRINT_CELL_M;
                basis.point_at(&q)
            })
            .collect();
        Some(RegionInfo {
            members,
            moments,
            fit,
            hull,
            footprint,
        })
    }
}

/// Largest box of footprint cells marked densely; a larger one is sorted.
const FOOTPRINT_BOX_MAX: i64 = 1 << 22;

/// The distinct cells of [`FOOTPRINT_CELL_M`] holding the in-plane points `projected`
/// (finite ones), in raster order of their box.
fn footprint_cells(projected: &[Point2]) -> Vec<(i64, i64)> {
    // Neighbouring points of a scan line mostly share a cell: those runs are dropped first
    // (per chunk, then where chunks meet).
    let mut cells: Vec<(i64, i64)> = chunked::per_chunk(projected.len(), |r| {
        let mut cells: Vec<(i64, i64)> = projected[r]
            .iter()
            .filter(|q| q.x.is_finite() && q.y.is_finite())
            .map(|q| {
                let c = q / FOOTPRINT_CELL_M;
                (c.x.floor() as i64, c.y.floor() as i64)
            })
            .collect();
        cells.dedup();
        cells
    })
    .concat();
    cells.dedup();
    let Some(&first) = cells.first() else {
        return cells;
    };
    let (lo, hi) = cells.iter().fold((first, first), |(lo, hi), &(x, y)| {
        ((lo.0.min(x), lo.1.min(y)), (hi.0.max(x), hi.1.max(y)))
    });
    let (w, h) = (
        hi.0.saturating_sub(lo.0).saturating_add(1),
        hi.1.saturating_sub(lo.1).saturating_add(1),
    );
    if w.saturating_mul(h) > FOOTPRINT_BOX_MAX {
        cells.sort_unstable();
        cells.dedup();
        return cells;
    }
    let mut marked = vec![false; (w * h) as usize];
    for &(x, y) in &cells {
        marked[((y - lo.1) * w + (x - lo.0)) as usize] = true;
    }
    marked
        .iter()
        .enumerate()
        .filter(|(_, m)| **m)
        .map(|(c, _)| (lo.0 + c as i64 % w, lo.1 + c as i64 / w))
        .collect()
}
