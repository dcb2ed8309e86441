//! Points off a plane by more than their beam's noise leave it: the edge of a table's
//! board, 3 cm below its top, lies within the inlier distance of the top, but a beam's range
//! noise moves a point of the top only by `sigma * |cos(incidence)|` along the normal. A
//! point farther off the plane than three times that (at least 5 mm) is on something else:
//! the board's edge, the wall behind a sideboard, what stands on a table. Each surface is
//! refitted to the points within that band first.
//!
//! The noise is estimated from the points in front of the large planes, which only noise
//! puts there; where the sensor positions do not explain it (a registered cloud without
//! its viewpoints) a plain distance noise is used instead.

use crate::assign::{distance, moments_of, point};
use crate::input::ScanSet;
use hybridmap_geometry::{Plane, Point3};
use rayon::prelude::*;

/// Points behind a plane by less than this always stay, metres (the plane's own flatness).
const MIN_DEPTH_M: f64 = 0.005;
/// Beams this oblique or more are left out of the noise estimate.
const MIN_COSINE: f64 = 0.3;
/// Planes with at least this many points inform the noise estimate.
const MIN_ESTIMATE_POINTS: usize = 1000;

/// For each point of `members`: its signed distance from `plane` (positive towards its
/// sensor) and the cosine of its beam's incidence.
fn residuals(set: &ScanSet, members: &[u32], plane: &Plane) -> Vec<(f64, f64)> {
    // Members are in point order: the scan (end, sensor, side) changes only forwards.
    let mut current: Option<(usize, Point3, f64)> = None;
    let mut out = Vec::with_capacity(members.len());
    for &i in members {
        let i = i as usize;
        if current.is_none_or(|(end, _, _)| i >= end) {
            let scan = set.scans.partition_point(|s| s.points_end <= i);
            let (end, sensor) = set
                .scans
                .get(scan)
                .map_or((usize::MAX, Point3::origin()), |s| {
                    (s.points_end, s.sensor_m)
                });
            current = Some((end, sensor, distance(plane, &sensor).signum()));
        }
        let (_, sensor, side) = current.unwrap_or((0, Point3::origin(), 1.0));
        let p = point(&set.points[i]);
        let u = p - sensor;
        let len = u.norm();
        let cos = if len > 1e-9 {
            u.dot(&plane.normal).abs() / len
        } else {
            1.0
        };
        out.push((distance(plane, &p) * side, cos));
    }
    out
}

/// The noise of the points about their planes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Noise {
    /// Standard deviation, metres: of the range when `along_beams`, else of the distance.
    sigma: f64,
    /// Whether the noise runs along the beams (the sensor positions explain it).
    along_beams: bool,
}

/// How far a point may lie from the plane given its beam: three times the noise along the
/// normal, at least [`MIN_DEPTH_M`].
fn tolerance(noise: Noise, cos: f64) -> f64 {
    let along_normal = if noise.along_beams {
        noise.sigma * cos
    } else {
        noise.sigma
    };
    (3.0 * along_normal).max(MIN_DEPTH_M)
}

/// Refits each surface to its points within the noise of the plane, then removes the
/// points lying farther off it than their beams' noise.
pub fn refine_surfaces(set: &ScanSet, surfaces: &mut [Vec<u32>]) {
    let fits: Vec<Option<Plane>> = surfaces
        .par_iter()
        .map(|m| moments_of(&set.points, m).fit().map(|f| f.plane))
        .collect();
    let first: Vec<Option<Vec<(f64, f64)>>> = surfaces
        .par_iter()
        .zip(&fits)
        .map(|(m, f)| f.as_ref().map(|f| residuals(set, m, f)))
        .collect();
    let Some(sigma) = noise(&first, surfaces) else {
        return;
    };
    surfaces.par_iter_mut().zip(first).for_each(|(members, r)| {
        let Some(r) = r else { return };
        // Refit to the points within the noise, then keep those within it of the new plane.
        let core: Vec<u32> = members
            .iter()
            .zip(&r)
            .filter(|(_, (d, c))| d.abs() <= tolerance(sigma, *c))
            .map(|(&i, _)| i)
            .collect();
        let Some(fit) = moments_of(&set.points, &core).fit() else {
            return;
        };
        let r = residuals(set, members, &fit.plane);
        *members = members
            .iter()
            .zip(&r)
            .filter(|(_, (d, c))| d.abs() <= tolerance(sigma, *c))
            .map(|(&i, _)| i)
            .collect();
    });
}

/// The noise from the points in front of large planes, which only noise puts there. If
/// glancing beams scatter their points much less about the plane than frontal ones, the
/// noise runs along the beams and `sigma` is the range noise, `median(d / cos)`; otherwise
/// (the sensor positions are not known) it is the plain `median(d)`.
fn noise(all: &[Option<Vec<(f64, f64)>>], members: &[Vec<u32>]) -> Option<Noise> {
    let front: Vec<(f64, f64)> = all
        .iter()
        .zip(members)
        .filter(|(_, m)| m.len() >= MIN_ESTIMATE_POINTS)
        .filter_map(|(r, _)| r.as_ref())
        .flat_map(|r| r.iter().copied().filter(|(d, _)| *d > 0.0))
        .collect();
    let median = |mut v: Vec<f64>| -> Option<f64> {
        if v.len() < 50 {
            return None;
        }
        let mid = v.len() / 2;
        let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
        Some(*m)
    };
    let glancing = median(
        front
            .iter()
            .filter(|(_, c)| *c < 0.4)
            .map(|(d, _)| *d)
            .collect(),
    );
    let frontal = median(
        front
            .iter()
            .filter(|(_, c)| *c > 0.7)
            .map(|(d, _)| *d)
            .collect(),
    );
    let along_beams = matches!((glancing, frontal), (Some(g), Some(f)) if g < 0.8 * f);
    let sigma = if along_beams {
        median(
            front
                .iter()
                .filter(|(_, c)| *c >= MIN_COSINE)
                .map(|(d, c)| d / c)
                .collect(),
        )?
    } else {
        median(front.iter().map(|(d, _)| *d).collect())?
    };
    Some(Noise {
        sigma: 1.4826 * sigma,
        along_beams,
    })
}
