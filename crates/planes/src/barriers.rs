//! Barriers on a plane's raster: where another large surface crosses the plane (a wall
//! standing on a floor, a partition meeting a wall), surfaces of the plane on either side are
//! apart. Judged robustly from a sample of the crossing region's points, so that a few stray
//! points neither make a region reach the plane nor make it large.

use crate::assign::{distance, point};
use crate::config::PlanesConfig;
use crate::plane_grid::{BarrierEnds, PlaneGrid};
use crate::region::RegionInfo;
use hybridmap_geometry::Plane;

/// Most points of a region looked at to judge how it lies to another plane.
const SAMPLE_POINTS: usize = 1000;

/// Footprint cells of a region within reach of a plane that make it reach the plane,
/// whatever its size (fewer may be strays).
const MIN_REACHING_CELLS: usize = 5;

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
    let deep = quantile(&mut s, 0.98) - quantile(&mut s, 0.02) >= cfg.barrier_depth_m;
    if !deep {
        return false;
    }
    if near >= 3 && near as f64 >= 0.005 * s.len() as f64 {
        return true;
    }
    // A long wall seen at a grazing angle towards its end has few points there, too few
    // for the sample: count the cells of its footprint instead.
    region
        .footprint
        .iter()
        .filter(|p| distance(plane, p).abs() <= cfg.barrier_reach_m)
        .take(MIN_REACHING_CELLS)
        .count()
        >= MIN_REACHING_CELLS
}

/// Draws the barriers of the coplanar crossing regions `large` on the raster, along the
/// line where they meet the plane; collinear pieces are joined across gaps up to
/// `opening_bridge_m` (doors, openings).
pub fn mark_barriers(
    plane: &Plane,
    regions: &[RegionInfo],
    large: &[usize],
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
    // Each region's extent along the line, without stray points beyond a gap.
    let mut spans: Vec<(f64, f64)> = large
        .iter()
        .filter_map(|&r| span_along(&regions[r].footprint, &x0, &dir))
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
        // Three cells wide: the foot of a wall, within the plane's band, must not make a
        // path of occupied cells along its side of the line.
        let Some(across) = (qb - qa).try_normalize(1e-12) else {
            continue;
        };
        let across = nalgebra::Vector2::new(-across.y, across.x) * grid.cell_m;
        for k in [-1.0, 0.0, 1.0] {
            let shift = across * k;
            grid.mark_barrier(
                &(qa + shift),
                &(qb + shift),
                BarrierEnds::Extended,
                cfg.barrier_extension_m,
            );
        }
    }
}

/// Bins of the histogram that finds a region's extent along a line, metres.
const SPAN_BIN_M: f64 = 0.1;
/// Empty stretch along the line beyond which points are strays, metres.
const SPAN_GAP_M: f64 = 1.0;
/// Most bins of that histogram.
const MAX_SPAN_BINS: usize = 4096;

/// The extent of a region's footprint along the line `x0 + t dir`: from its fullest stretch
/// outwards, up to the first empty stretch longer than [`SPAN_GAP_M`]. All of the footprint
/// counts, as a long wall seen at a grazing angle has only few points towards its far end;
/// `None` for an empty footprint.
fn span_along(
    footprint: &[nalgebra::Point3<f64>],
    x0: &nalgebra::Vector3<f64>,
    dir: &nalgebra::Vector3<f64>,
) -> Option<(f64, f64)> {
    let t = |p: &nalgebra::Point3<f64>| dir.dot(&(p.coords - x0));
    let (lo, hi) = footprint
        .iter()
        .map(t)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let bin_m = SPAN_BIN_M.max((hi - lo) / MAX_SPAN_BINS as f64);
    let bins = ((hi - lo) / bin_m) as usize + 1;
    let mut counts = vec![0u32; bins];
    for v in footprint.iter().map(t) {
        counts[(((v - lo) / bin_m) as usize).min(bins - 1)] += 1;
    }
    let fullest = (0..bins).max_by_key(|&b| (counts[b], std::cmp::Reverse(b)))?;
    let gap = (SPAN_GAP_M / bin_m).ceil() as usize;
    let reach = |step: isize| {
        let (mut last, mut empty, mut b) = (fullest, 0usize, fullest as isize);
        loop {
            b += step;
            if b < 0 || b as usize >= bins || empty > gap {
                return last;
            }
            if counts[b as usize] > 0 {
                last = b as usize;
                empty = 0;
            } else {
                empty += 1;
            }
        }
    };
    let (first, last) = (reach(-1), reach(1));
    Some((lo + first as f64 * bin_m, lo + (last + 1) as f64 * bin_m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_follows_sparse_ends_but_not_strays() {
        // A wall along x: dense from 0 to 4 m, sparse (every 0.3 m) on to 9 m, and one stray
        // point at 12 m.
        let mut points: Vec<[f32; 3]> = (0..4000).map(|i| [i as f32 * 0.001, 0.0, 1.0]).collect();
        points.extend((0..17).map(|i| [4.0 + i as f32 * 0.3, 0.0, 1.0]));
        points.push([12.0, 0.0, 1.0]);
        points.push([0.0, 0.0, 2.0]);
        let members = (0..points.len() as u32).collect();
        let region = RegionInfo::new(&points, members).expect("a plane");
        let x0 = nalgebra::Vector3::zeros();
        let dir = nalgebra::Vector3::x();
        let (t0, t1) = span_along(&region.footprint, &x0, &dir).expect("a span");
        assert!(t0.abs() < 0.11, "{t0}");
        assert!((t1 - 8.9).abs() < 0.15, "{t1}");
    }
}
