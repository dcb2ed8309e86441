//! The best plane of each cell: RANSAC hypotheses scored on the cell's points, the winner
//! refined by principal component analysis on its inliers (least squares), twice.
//!
//! Each cell draws from its own ChaCha stream seeded by the run's seed, the pass and the
//! cell's key, so the result does not depend on how cells are spread over threads.

use crate::assign::distance;
use crate::cells::CellGrid;
use crate::config::PlanesConfig;
use crate::moments::{Moments, PlaneFit};
use hybridmap_geometry::{Plane, Point3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// The plane found in one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellPlane {
    /// The refined plane and the spread of its inliers.
    pub fit: PlaneFit,
    /// Moments of the inliers.
    pub moments: Moments,
}

/// A well-mixed 64-bit hash (SplitMix64's finalizer).
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn point(p: &[f32; 3]) -> Point3 {
    Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
}

/// Fits every cell of `grid` (in parallel); `None` for cells without a good plane.
/// `pass` distinguishes the random streams of different passes over the same points.
pub fn fit_cells(
    points: &[[f32; 3]],
    grid: &CellGrid,
    cfg: &PlanesConfig,
    pass: u64,
) -> Vec<Option<CellPlane>> {
    (0..grid.cells.len())
        .into_par_iter()
        .map(|c| {
            let seed = mix(mix(cfg.seed ^ mix(pass)) ^ grid.cells[c].packed);
            fit_cell(points, grid.points_of(c), grid.cell_m, cfg, seed)
        })
        .collect()
}

/// RANSAC and PCA on the points `indices`.
pub fn fit_cell(
    points: &[[f32; 3]],
    indices: &[u32],
    cell_m: f64,
    cfg: &PlanesConfig,
    seed: u64,
) -> Option<CellPlane> {
    let n = indices.len();
    if n < cfg.min_cell_points.max(3) {
        return None;
    }
    let stride = n.div_ceil(cfg.ransac_sample_points.max(3));
    let scored: Vec<Point3> = indices
        .iter()
        .step_by(stride)
        .map(|&i| point(&points[i as usize]))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut best: Option<(usize, Plane)> = None;
    let mut needed = cfg.ransac_iterations;
    let mut iteration = 0;
    while iteration < needed.min(cfg.ransac_iterations) {
        iteration += 1;
        let a = rng.random_range(0..n);
        let b = rng.random_range(0..n);
        let c = rng.random_range(0..n);
        if a == b || b == c || a == c {
            continue;
        }
        let [pa, pb, pc] = [a, b, c].map(|k| point(&points[indices[k] as usize]));
        let cross = (pb - pa).cross(&(pc - pa));
        // Nearly collinear samples give an ill-defined normal.
        if cross.norm() < 1e-3 * cell_m * cell_m {
            continue;
        }
        let Some(plane) = Plane::from_points(&pa, &pb, &pc) else {
            continue;
        };
        let count = scored
            .iter()
            .filter(|p| distance(&plane, p).abs() < cfg.inlier_m)
            .count();
        if best.is_none_or(|(best_count, _)| count > best_count) {
            best = Some((count, plane));
            // Hypotheses needed to draw an all-inlier sample with 99% probability.
            let w = (count as f64 / scored.len() as f64).clamp(1e-6, 1.0 - 1e-9);
            let k = (0.01f64.ln() / (1.0 - w * w * w).ln()).ceil();
            needed = (k.max(8.0) as usize).min(cfg.ransac_iterations);
        }
    }
    let (_, mut plane) = best?;
    let mut result = None;
    for _ in 0..2 {
        let mut moments = Moments::new(point(&points[indices[0] as usize]));
        for &i in indices {
            let p = &points[i as usize];
            if distance(&plane, &point(p)).abs() < cfg.inlier_m {
                moments.add(p);
            }
        }
        let fit = moments.fit()?;
        plane = fit.plane;
        result = Some(CellPlane { fit, moments });
    }
    let cell_plane = result?;
    let inliers = cell_plane.moments.count();
    let [thickness, width, _] = cell_plane.fit.spread_m;
    let good = inliers >= cfg.min_cell_points
        && inliers as f64 >= cfg.min_inlier_fraction * n as f64
        // A plane, not a line: its points spread in two directions.
        && width >= (0.06 * cell_m).max(2.0 * thickness);
    good.then_some(cell_plane)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_dominant_plane_of_a_corner_cell() {
        // 300 floor points, 150 wall points, in one 0.5 m cell.
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..15 {
                pts.push([
                    i as f32 * 0.025,
                    j as f32 * 0.033,
                    0.004 * ((i + j) % 3) as f32,
                ]);
            }
        }
        for i in 0..15 {
            for j in 0..10 {
                pts.push([0.49, i as f32 * 0.033, 0.05 + j as f32 * 0.04]);
            }
        }
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let cfg = PlanesConfig::default();
        let a = fit_cell(&pts, &idx, 0.5, &cfg, 7).expect("a plane");
        assert!(a.fit.plane.normal.z.abs() > 0.999);
        assert!(a.moments.count() >= 300 && a.moments.count() < 330);
        // Same seed, same result; the result does not hinge on the seed.
        assert_eq!(fit_cell(&pts, &idx, 0.5, &cfg, 7), Some(a));
        let b = fit_cell(&pts, &idx, 0.5, &cfg, 8).expect("a plane");
        assert!(b.fit.plane.normal.z.abs() > 0.999);
    }

    #[test]
    fn a_line_is_no_plane() {
        let pts: Vec<[f32; 3]> = (0..100).map(|i| [i as f32 * 0.005, 0.0, 0.0]).collect();
        let idx: Vec<u32> = (0..100).collect();
        assert!(fit_cell(&pts, &idx, 0.5, &PlanesConfig::default(), 1).is_none());
    }
}
