//! Scan matching against a particle's own map: the score of a pose, its likelihood, and the
//! hill climbing that finds the best pose near a guess (after GMapping's matcher).
//!
//! For each beam end, the nearest hit mean among the occupied cells around it counts, but only
//! where the cell one step back along the beam is not occupied: a beam cannot end inside a
//! wall it would have had to pass. Beams matching nothing add a bounded penalty, which keeps
//! clutter and people from dominating.

use crate::config::SlamConfig;
use crate::grid::{Cell, Grid};
use crate::observation::ScanPoints;
use hybridmap_geometry::Pose2;

/// Match quality of a pose: the score the matcher climbs, and the log-likelihood for weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// Sum over beams of `exp(-d^2 / sigma^2)`.
    pub score: f64,
    /// Sum over beams of the clutter-robust log-likelihood.
    pub log_likelihood: f64,
    /// Beams that matched an occupied cell.
    pub matched: usize,
}

#[inline]
fn occupied(cell: &Cell, ratio: f64) -> bool {
    cell.visits > 0 && cell.hits as f64 > ratio * cell.visits as f64
}

/// How well the beams fit the map from `pose`.
pub fn fit(grid: &Grid, pose: &Pose2, points: &ScanPoints, cfg: &SlamConfig) -> Fit {
    let (s, c) = pose.theta.sin_cos();
    let res = grid.resolution_m();
    let inv_match = 1.0 / (cfg.match_sigma_m * cfg.match_sigma_m);
    let inv_like = 1.0 / (2.0 * cfg.likelihood_sigma_m * cfg.likelihood_sigma_m);
    let mut out = Fit {
        score: 0.0,
        log_likelihood: 0.0,
        matched: 0,
    };
    for (o, e) in points.origins.iter().zip(&points.ends) {
        let (px, py) = (pose.x + c * e.x - s * e.y, pose.y + s * e.x + c * e.y);
        let (ox, oy) = (pose.x + c * o.x - s * o.y, pose.y + s * o.x + c * o.y);
        let (dx, dy) = (px - ox, py - oy);
        let len = (dx * dx + dy * dy).sqrt().max(1e-9);
        let cp = grid.cell_of(px, py);
        let cf = grid.cell_of(px - dx / len * res, py - dy / len * res);
        let back = (cf.0 - cp.0, cf.1 - cp.1);
        let mut best = f64::INFINITY;
        let mut consider = |cc: (i32, i32), cell: Cell, behind: Cell| {
            if occupied(&cell, cfg.occupied_ratio) && !occupied(&behind, cfg.occupied_ratio) {
                let (mx, my) = grid.mean_hit(cc, &cell);
                best = best.min((px - mx).powi(2) + (py - my).powi(2));
            }
        };
        let edge = Grid::TILE_SIZE - 3;
        match grid.tile_of(cp) {
            // The kernel and the cells behind it lie inside one tile: index it directly.
            Some((tile, lx, ly)) if (2..=edge).contains(&lx) && (2..=edge).contains(&ly) => {
                let at = |x: i32, y: i32| tile[(y * Grid::TILE_SIZE + x) as usize];
                for ky in -1..=1 {
                    for kx in -1..=1 {
                        let cell = at(lx + kx, ly + ky);
                        if cell.visits > 0 {
                            consider(
                                (cp.0 + kx, cp.1 + ky),
                                cell,
                                at(lx + kx + back.0, ly + ky + back.1),
                            );
                        }
                    }
                }
            }
            _ => {
                for ky in -1..=1 {
                    for kx in -1..=1 {
                        let cc = (cp.0 + kx, cp.1 + ky);
                        consider(cc, grid.get(cc), grid.get((cc.0 + back.0, cc.1 + back.1)));
                    }
                }
            }
        }
        if best.is_finite() {
            out.score += (-best * inv_match).exp();
            out.log_likelihood += (-best * inv_like).max(cfg.no_hit_log_likelihood);
            out.matched += 1;
        } else {
            out.log_likelihood += cfg.no_hit_log_likelihood;
        }
    }
    out
}

/// Climbs the score from `guess`: tries a step each way in x, y and heading, takes the best
/// improvement, and halves the steps when none improves, `match_refinements` times. The
/// large steps use every other beam; the last two refinements use them all.
pub fn optimize(grid: &Grid, guess: &Pose2, points: &ScanPoints, cfg: &SlamConfig) -> (Pose2, Fit) {
    let coarse = points.every(2);
    let fine_from = cfg.match_refinements.saturating_sub(2);
    let mut pose = *guess;
    let mut beams = if fine_from > 0 { &coarse } else { points };
    let mut current = fit(grid, &pose, beams, cfg);
    let (mut lin, mut ang) = (cfg.match_linear_step_m, cfg.match_angular_step_rad);
    let mut refinements = 0;
    let mut iterations = 0;
    while refinements < cfg.match_refinements && iterations < 200 {
        iterations += 1;
        let moves = [
            (lin, 0.0, 0.0),
            (-lin, 0.0, 0.0),
            (0.0, lin, 0.0),
            (0.0, -lin, 0.0),
            (0.0, 0.0, ang),
            (0.0, 0.0, -ang),
        ];
        let mut best: Option<(Pose2, Fit)> = None;
        for (dx, dy, dt) in moves {
            let candidate = Pose2::new(pose.x + dx, pose.y + dy, pose.theta + dt);
            let f = fit(grid, &candidate, beams, cfg);
            if f.score > best.map_or(current.score, |b| b.1.score) {
                best = Some((candidate, f));
            }
        }
        match best {
            Some((p, f)) => {
                pose = p;
                current = f;
            }
            None => {
                lin /= 2.0;
                ang /= 2.0;
                refinements += 1;
                if refinements == fine_from {
                    beams = points;
                    current = fit(grid, &pose, beams, cfg);
                }
            }
        }
    }
    if !std::ptr::eq(beams, points) {
        current = fit(grid, &pose, points, cfg);
    }
    (pose, current)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::Point2;

    /// A room 4 m x 3 m seen from its middle, beams every degree.
    fn room_scan(from: &Pose2) -> ScanPoints {
        let walls = hybridmap_geometry::Polygon2::rectangle(-2.0, -1.5, 2.0, 1.5);
        let mut pts = ScanPoints::default();
        for i in 0..360 {
            let a = (i as f64).to_radians();
            let dir =
                hybridmap_geometry::Vector2::new((a + from.theta).cos(), (a + from.theta).sin());
            let o = from.translation();
            let r = walls
                .edges()
                .filter_map(|e| e.ray_intersection(&o, &dir))
                .fold(f64::INFINITY, f64::min);
            pts.origins.push(Point2::origin());
            pts.ends.push(Point2::new(r * a.cos(), r * a.sin()));
        }
        pts
    }

    #[test]
    fn hill_climbing_recovers_a_displaced_pose() {
        let cfg = SlamConfig::default();
        let mut grid = Grid::new(cfg.resolution_m, cfg.max_extent_m);
        grid.reserve(grid.cell_of(-3.0, -3.0), grid.cell_of(3.0, 3.0));
        let truth = Pose2::new(0.1, -0.2, 0.3);
        let scan = room_scan(&truth);
        for _ in 0..3 {
            for (o, e) in scan.origins.iter().zip(&scan.ends) {
                let (a, b) = (truth.transform_point(*o), truth.transform_point(*e));
                grid.integrate_beam((a.x, a.y), (b.x, b.y), true);
            }
        }
        let guess = Pose2::new(0.16, -0.24, 0.34);
        let (found, f) = optimize(&grid, &guess, &scan, &cfg);
        assert!(f.matched > 300, "{f:?}");
        assert!(
            (found.x - truth.x).abs() < 0.01 && (found.y - truth.y).abs() < 0.01,
            "{found:?}"
        );
        assert!((found.theta - truth.theta).abs() < 0.005, "{found:?}");
        assert!(fit(&grid, &found, &scan, &cfg).score > fit(&grid, &guess, &scan, &cfg).score);
    }
}
