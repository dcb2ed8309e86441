//! Pose correction by walls (the paper's section 3): the long straight segments of each
//! scan are matched to the walls mapped so far; their distances and orientations correct the
//! filter's pose, fused with it by information weighting, before the scan enters the maps.
//!
//! The walls are lines in the map frame, each the running weighted mean of the scan
//! segments matched to it; a wall corrects poses once it has been seen a few times.

use hybridmap_geometry::{Point2, Pose2, Vector2};
use hybridmap_topology::lines::{FittedSegment, ScanLineConfig, split_and_merge};
use serde::{Deserialize, Serialize};

/// Settings of the wall correction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WallCorrectionConfig {
    /// Correct poses by walls.
    pub enabled: bool,
    /// Scan segments shorter than this are not walls, metres.
    pub min_length_m: f64,
    /// A segment matches a wall within this angle, radians...
    pub max_angle_rad: f64,
    /// ...and with its middle within this of the wall's line, metres.
    pub max_distance_m: f64,
    /// Observations a wall needs before it corrects poses.
    pub min_observations: u32,
    /// Standard deviation of the filter's position, metres: the weight of its estimate.
    pub filter_sigma_m: f64,
    /// Standard deviation of the filter's heading, radians.
    pub filter_sigma_rad: f64,
    /// Floor of a segment's noise across the wall, metres.
    pub min_segment_noise_m: f64,
}

impl Default for WallCorrectionConfig {
    fn default() -> Self {
        WallCorrectionConfig {
            enabled: false,
            min_length_m: 1.0,
            max_angle_rad: 3f64.to_radians(),
            max_distance_m: 0.15,
            min_observations: 3,
            filter_sigma_m: 0.01,
            filter_sigma_rad: 0.25f64.to_radians(),
            min_segment_noise_m: 0.03,
        }
    }
}

/// A mapped wall face: the line `normal . x = offset` over `[lo, hi]` along it, through the
/// weighted centroid of the segments' middles, `normal` towards the side it was seen from.
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    /// Unit normal.
    pub normal: Vector2,
    /// Offset along the normal, metres.
    pub offset: f64,
    /// Weighted centroid of the middles of the segments averaged in.
    pub centroid: Point2,
    /// Extent along the direction `(-normal.y, normal.x)`, metres.
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
    /// Sum of the weights of the segments averaged in.
    pub weight: f64,
    /// Segments matched to it.
    pub observations: u32,
}

impl Wall {
    fn along(&self) -> Vector2 {
        Vector2::new(-self.normal.y, self.normal.x)
    }
}

/// What one correction did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Correction {
    /// Translation applied, map frame, metres.
    pub dx: f64,
    /// See `dx`.
    pub dy: f64,
    /// Rotation applied about the pose's position, radians.
    pub dtheta: f64,
    /// Scan segments matched to walls.
    pub matches: usize,
}

/// The walls mapped so far and the correction they give.
#[derive(Debug, Clone, Default)]
pub struct WallMap {
    /// The walls, map frame.
    pub walls: Vec<Wall>,
}

/// The long straight segments of a scan's beam ends (robot frame, in beam order).
pub fn scan_segments(ends: &[Point2], cfg: &WallCorrectionConfig) -> Vec<FittedSegment> {
    let config = ScanLineConfig {
        min_length_m: cfg.min_length_m,
        ..ScanLineConfig::default()
    };
    split_and_merge(ends, &config)
}

impl WallMap {
    /// The wall `segment` (map frame) lies on, if any: seen from the side `facing` (the
    /// segment's normal towards the sensor), direction within the angle, middle near the
    /// line, overlapping its extent (nearest line first).
    fn matching(
        &self,
        segment: &FittedSegment,
        facing: &Vector2,
        cfg: &WallCorrectionConfig,
    ) -> Option<usize> {
        let (a, b) = (segment.segment.a, segment.segment.b);
        let dir = (b - a) / (b - a).norm().max(1e-12);
        self.walls
            .iter()
            .enumerate()
            .filter_map(|(k, w)| {
                // The same face: seen from the same side.
                if w.normal.dot(facing) <= 0.0 {
                    return None;
                }
                let along = w.along();
                let cross = along.perp(&dir);
                if cross.abs() > cfg.max_angle_rad.sin() {
                    return None;
                }
                let middle = (w.normal.dot(&nalgebra::center(&a, &b).coords) - w.offset).abs();
                if middle > cfg.max_distance_m {
                    return None;
                }
                let (sa, sb) = (along.dot(&a.coords), along.dot(&b.coords));
                let overlap = sa.max(sb).min(w.hi) - sa.min(sb).max(w.lo);
                (overlap > 0.0).then_some((k, middle))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(k, _)| k)
    }

    /// The correction of `pose` (map frame) that the scan's `segments` (robot frame) give
    /// against the mapped walls, fused with the filter's estimate; `None` without a match.
    pub fn correction(
        &self,
        segments: &[FittedSegment],
        pose: &Pose2,
        cfg: &WallCorrectionConfig,
    ) -> Option<Correction> {
        let t = Point2::new(pose.x, pose.y);
        // Normal equations of (dx, dy, dtheta), with the filter's estimate as the prior.
        let mut h = [[0.0f64; 3]; 3];
        let mut g = [0.0f64; 3];
        h[0][0] = 1.0 / cfg.filter_sigma_m.powi(2);
        h[1][1] = h[0][0];
        h[2][2] = 1.0 / cfg.filter_sigma_rad.powi(2);
        let mut matches = 0;
        for s in segments {
            let world = FittedSegment {
                segment: hybridmap_geometry::Segment2::new(
                    pose.transform_point(s.segment.a),
                    pose.transform_point(s.segment.b),
                ),
                ..*s
            };
            let Some(k) = self.matching(&world, &facing_normal(&world, &t), cfg) else {
                continue;
            };
            let wall = &self.walls[k];
            if wall.observations < cfg.min_observations {
                continue;
            }
            matches += 1;
            // A segment's error is mostly systematic (its wall's estimate, where its ends
            // fall), not the points' noise averaged down: one noise per end, whatever the
            // number of points.
            let sigma = s.rms_m.max(cfg.min_segment_noise_m);
            let weight = 1.0 / (sigma * sigma);
            for q in [world.segment.a, world.segment.b] {
                let r = wall.offset - wall.normal.dot(&q.coords);
                let lever = q - t;
                let row = [
                    wall.normal.x,
                    wall.normal.y,
                    wall.normal.dot(&Vector2::new(-lever.y, lever.x)),
                ];
                for i in 0..3 {
                    g[i] += weight * row[i] * r;
                    for j in 0..3 {
                        h[i][j] += weight * row[i] * row[j];
                    }
                }
            }
        }
        if matches == 0 {
            return None;
        }
        let x = solve3(h, g)?;
        Some(Correction {
            dx: x[0],
            dy: x[1],
            dtheta: x[2],
            matches,
        })
    }

    /// Adds the scan's segments (robot frame, seen from `pose`) to the walls: each matched
    /// one refines its wall, the others start new walls.
    pub fn add(&mut self, segments: &[FittedSegment], pose: &Pose2, cfg: &WallCorrectionConfig) {
        for s in segments {
            let (a, b) = (
                pose.transform_point(s.segment.a),
                pose.transform_point(s.segment.b),
            );
            let world = FittedSegment {
                segment: hybridmap_geometry::Segment2::new(a, b),
                ..*s
            };
            let normal = facing_normal(&world, &Point2::new(pose.x, pose.y));
            let weight = s.points as f64 / s.rms_m.max(cfg.min_segment_noise_m).powi(2);
            let middle = nalgebra::center(&a, &b);
            match self.matching(&world, &normal, cfg) {
                Some(k) => {
                    let w = &mut self.walls[k];
                    let total = w.weight + weight;
                    w.normal = (w.normal * w.weight + normal * weight).normalize();
                    w.centroid = Point2::from(
                        (w.centroid.coords * w.weight + middle.coords * weight) / total,
                    );
                    w.offset = w.normal.dot(&w.centroid.coords);
                    w.weight = total;
                    w.observations += 1;
                    let along = w.along();
                    let (sa, sb) = (along.dot(&a.coords), along.dot(&b.coords));
                    // The extent in the refined direction: old ends re-projected, new ones added.
                    let (lo, hi) = (w.lo, w.hi);
                    w.lo = lo.min(sa.min(sb));
                    w.hi = hi.max(sa.max(sb));
                }
                None => {
                    let along = Vector2::new(-normal.y, normal.x);
                    let (sa, sb) = (along.dot(&a.coords), along.dot(&b.coords));
                    self.walls.push(Wall {
                        normal,
                        offset: normal.dot(&middle.coords),
                        centroid: middle,
                        lo: sa.min(sb),
                        hi: sa.max(sb),
                        weight,
                        observations: 1,
                    });
                }
            }
        }
    }
}

/// The unit normal of a segment towards `sensor`: the side it was seen from.
fn facing_normal(segment: &FittedSegment, sensor: &Point2) -> Vector2 {
    let (a, b) = (segment.segment.a, segment.segment.b);
    let dir = (b - a) / (b - a).norm().max(1e-12);
    let normal = Vector2::new(-dir.y, dir.x);
    if normal.dot(&(sensor - nalgebra::center(&a, &b))) < 0.0 {
        -normal
    } else {
        normal
    }
}

/// Applies a correction found at `about` (the pose it was computed for) to `pose`: rotates
/// it by `dtheta` about `about`'s position and shifts it by `(dx, dy)`.
pub fn apply(c: &Correction, about: &Pose2, pose: &Pose2) -> Pose2 {
    let (s, co) = c.dtheta.sin_cos();
    let (rx, ry) = (pose.x - about.x, pose.y - about.y);
    Pose2::new(
        about.x + co * rx - s * ry + c.dx,
        about.y + s * rx + co * ry + c.dy,
        pose.theta + c.dtheta,
    )
}

/// Solves the symmetric 3 x 3 system `h x = g` (Cramer's rule); `None` if singular.
fn solve3(h: [[f64; 3]; 3], g: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(h);
    if !d.is_finite() || d.abs() < 1e-300 {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = h;
        for (row, gi) in m.iter_mut().zip(g) {
            row[k] = gi;
        }
        *xk = det(m) / d;
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::angle_diff;

    /// Beam ends of a robot at `pose` in a corridor between walls at y = 0 and y = 2, from
    /// x = -10 to 10: 361 beams over the front half-plane.
    fn corridor_scan(pose: &Pose2) -> Vec<Point2> {
        let inverse = pose.inverse();
        (0..361)
            .filter_map(|k| {
                let a = pose.theta - std::f64::consts::FRAC_PI_2
                    + k as f64 * std::f64::consts::PI / 360.0;
                let (c, s) = (a.cos(), a.sin());
                let t = if s > 1e-6 {
                    (2.0 - pose.y) / s
                } else if s < -1e-6 {
                    -pose.y / s
                } else {
                    return None;
                };
                let end = Point2::new(pose.x + t * c, pose.y + t * s);
                (end.x.abs() < 10.0 && t < 15.0).then(|| inverse.transform_point(end))
            })
            .collect()
    }

    #[test]
    fn a_pose_off_across_the_corridor_is_pulled_back_and_not_along_it() {
        let cfg = WallCorrectionConfig {
            enabled: true,
            ..WallCorrectionConfig::default()
        };
        let mut walls = WallMap::default();
        let truth = Pose2::new(0.0, 1.0, 0.1);
        for _ in 0..3 {
            let segments = scan_segments(&corridor_scan(&truth), &cfg);
            assert_eq!(segments.len(), 2, "{segments:?}");
            walls.add(&segments, &truth, &cfg);
        }
        assert_eq!(walls.walls.len(), 2);
        assert!(walls.walls.iter().all(|w| w.observations == 3));
        // The filter thinks the robot is 5 cm to the left, 5 cm ahead, turned 1 degree.
        let wrong = Pose2::new(0.05, 1.05, 0.1 + 1f64.to_radians());
        let segments = scan_segments(&corridor_scan(&truth), &cfg);
        let fused = |cfg: &WallCorrectionConfig| {
            let c = walls
                .correction(&segments, &wrong, cfg)
                .expect("a correction");
            assert_eq!(c.matches, 2);
            apply(&c, &wrong, &wrong)
        };
        // Fused with the filter's estimate: the errors across the corridor and in heading
        // shrink, the one along it (which the walls do not see) stays.
        let fixed = fused(&cfg);
        assert!((fixed.y - 1.0).abs() < 0.035, "across: {}", fixed.y);
        assert!(
            angle_diff(fixed.theta, 0.1).abs() < 0.7f64.to_radians(),
            "{}",
            fixed.theta
        );
        assert!((fixed.x - 0.05).abs() < 0.005, "along: {}", fixed.x);
        // With little trust in the filter the walls decide alone.
        let loose = WallCorrectionConfig {
            filter_sigma_m: 1.0,
            filter_sigma_rad: 0.5,
            ..cfg.clone()
        };
        let fixed = fused(&loose);
        assert!((fixed.y - 1.0).abs() < 0.005, "across: {}", fixed.y);
        assert!(
            angle_diff(fixed.theta, 0.1).abs() < 0.1f64.to_radians(),
            "{}",
            fixed.theta
        );
        assert!((fixed.x - 0.05).abs() < 0.005, "along: {}", fixed.x);
    }

    #[test]
    fn young_walls_and_far_segments_do_not_correct() {
        let cfg = WallCorrectionConfig::default();
        let mut walls = WallMap::default();
        let truth = Pose2::new(0.0, 1.0, 0.0);
        let segments = scan_segments(&corridor_scan(&truth), &cfg);
        walls.add(&segments, &truth, &cfg);
        assert!(
            walls.correction(&segments, &truth, &cfg).is_none(),
            "seen once"
        );
        for _ in 0..3 {
            walls.add(&segments, &truth, &cfg);
        }
        let far = Pose2::new(0.0, 1.5, 0.0);
        assert!(
            walls.correction(&segments, &far, &cfg).is_none(),
            "0.5 m off"
        );
    }
}
