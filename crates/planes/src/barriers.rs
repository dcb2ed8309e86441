//! Barriers on a plane's raster: where another large surface crosses the plane (a wall
//! standing on a floor, a partition meeting a wall), surfaces of the plane on either side are
//! apart. Judged robustly from a sample of the crossing region's points, so that a few stray
//! points neither make a region reach the plane nor make it large.

use crate::assign::{distance, point};
use crate::config::PlanesConfig;
use crate::merge::RegionInfo;
use crate::plane_grid::PlaneGrid;
use hybridmap_geometry::Plane;

/// Most points of a region looked at to judge how it lies to another plane.
const SAMPLE_POINTS: usize = 1000;

/// A stride through `region`'s points that visits at most [`SAMPLE_POINTS`] of them.
fn sample<'a>(
    points: &'a [[f32; 3]],
    region: &'a RegionInfo,
) -> impl Iterator<Item = nalgebra::Point3<f64>> + 'a {
    let stride = region.members.len().div_ceil(SAMPLE_POINTS).max(1);
    region
        .members
        .iter()
        .step_by(stride)
        .map(|&i| point(&points[i as usize]))
}

/// The value below which a fraction `q` of `values` lie (reorders them).
fn quantile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let k = ((values.len() as f64 - 1.0) * q).round() as usize;
    let (_, v, _) = values.select_nth_unstable_by(k, f64::total_cmp);
    *v
}

/// Whether `region` is a large surface crossing the plane: steep to it, with a fair share of
/// its points reaching it, and extending far from it (robustly: a few stray points neither
/// make it reach nor make it large).
pub fn crosses(
    plane: &Plane,
    region: &RegionInfo,
    points: &[[f32; 3]],
    cfg: &PlanesConfig,
) -> bool {
    if plane.normal.dot(&region.fit.plane.normal).abs() > 0.5 {
        return false;
    }
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in &region.hull.vertices {
        let s = distance(plane, v);
        a = a.min(s);
        b = b.max(s);
    }
    if !(a <= cfg.barrier_reach_m && b >= -cfg.barrier_reach_m && b - a >= cfg.barrier_depth_m) {
        return false;
    }
    let mut s: Vec<f64> = sample(points, region)
        .map(|p| distance(plane, &p))
        .collect();
    let near = s.iter().filter(|d| d.abs() <= cfg.barrier_reach_m).count();
    near >= 3
        && near as f64 >= 0.005 * s.len() as f64
        && quantile(&mut s, 0.98) - quantile(&mut s, 0.02) >= cfg.barrier_depth_m
}

/// Draws the barriers of the coplanar crossing regions `large` on the raster, along the
/// line where they meet the plane; collinear pieces are joined across gaps up to
/// `opening_bridge_m` (doors, openings).
pub fn mark_barriers(
    plane: &Plane,
    regions: &[RegionInfo],
    large: &[usize],
    points: &[[f32; 3]],
    grid: &mut PlaneGrid,
    cfg: &PlanesConfig,
) {
    let Some(&first) = large.first() else {
        return;
    };
    let other_plane = regions[first].fit.plane;
    let l = plane.normal.cross(&other_plane.normal);
    let l2 = l.norm_squared();
    if l2 < 1e-12 {
        return;
    }
    let x0 = (other_plane.normal.cross(&l) * plane.d + l.cross(&plane.normal) * other_plane.d) / l2;
    let dir = l / l2.sqrt();
    // Each region's extent along the line, leaving out the extreme 0.5% at either end.
    let mut spans: Vec<(f64, f64)> = large
        .iter()
        .map(|&r| {
            let mut t: Vec<f64> = sample(points, &regions[r])
                .map(|p| dir.dot(&(p.coords - x0)))
                .collect();
            (quantile(&mut t, 0.005), quantile(&mut t, 0.995))
        })
        .filter(|(t0, t1)| t0.is_finite() && t1.is_finite())
        .collect();
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut joined: Vec<(f64, f64)> = Vec::new();
    for (t0, t1) in spans {
        match joined.last_mut() {
            Some(last) if t0 <= last.1 + cfg.opening_bridge_m => last.1 = last.1.max(t1),
            _ => joined.push((t0, t1)),
        }
    }
    let pad = 3.0 * grid.cell_m;
    for (t0, t1) in joined {
        let pa = nalgebra::Point3::from(x0 + dir * (t0 - pad));
        let pb = nalgebra::Point3::from(x0 + dir * (t1 + pad));
        let (qa, qb) = (grid.basis.coords_of(&pa), grid.basis.coords_of(&pb));
        grid.mark_barrier(&qa, &qb, true, cfg.barrier_extension_m);
    }
}
