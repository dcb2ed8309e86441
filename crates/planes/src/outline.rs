//! The room outline (the paper's fig. 5, left): walls and wall candidates projected into 2D
//! as line segments, the gaps between them closed by virtual segments into one closed
//! outline around the scan position, and the room rectangle fitted to it.
//!
//! The outline is traced by rays from the scan position: each ray ends on the nearest wall
//! (or wall candidate reaching the ceiling; candidates standing on the floor only, such as
//! furniture fronts, where no wall is seen), and the runs of rays on one segment, in angular
//! order, are the outline's visible parts. The rectangle's orientation is the dominant
//! direction of those parts (modulo 90 degrees); each of its sides lies on the line with the
//! most visible wall length on that side, leaving out lines seen only through a gap of a
//! nearer one (a wall beyond an opening).

use crate::config::PlanesConfig;
use hybridmap_geometry::{Point2, Segment2, Vector2, normalize_angle};
use serde::{Deserialize, Serialize};

/// A wall or wall candidate in 2D.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallLine {
    /// The plane's extent projected into 2D.
    pub segment: Segment2,
    /// Index of the plane it comes from.
    pub plane: usize,
    /// Whether it reaches the ceiling (a wall, or a wall candidate hidden at the bottom).
    pub reaches_ceiling: bool,
    /// Whether it reaches the floor.
    pub reaches_floor: bool,
}

/// One segment of `walls_2d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlineSegment {
    /// Where it runs, 2D metres.
    pub segment: Segment2,
    /// The plane it comes from; `None` for a virtual segment closing a gap.
    pub plane: Option<usize>,
}

/// A rectangle in the plane: the room.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoomRectangle {
    /// Center `[x, y]`, metres.
    pub center: [f64; 2],
    /// Direction of the `width` side, radians in `(-pi/4, pi/4]`.
    pub yaw: f64,
    /// Extent along `yaw`, metres.
    pub width: f64,
    /// Extent across `yaw`, metres.
    pub depth: f64,
}

/// The outline of the room around a scan position.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Outline {
    /// Every wall and wall candidate as a segment, then the virtual segments of the gaps.
    pub segments: Vec<OutlineSegment>,
    /// The closed outline: its vertices in angular order around the scan position.
    pub polygon: Vec<Point2>,
    /// The fitted room rectangle, when the outline has walls on all sides.
    pub room: Option<RoomRectangle>,
}

/// Collinear lines on one side of the room, as the rectangle fit weighs them.
struct Cluster {
    /// Visible length, metres.
    length: f64,
    /// Mean offset from the center along the side's normal.
    offset: f64,
    /// Angular span of the lines' segments from the center.
    span: [f64; 2],
    /// The runs of rays ending on them.
    runs: Vec<(Point2, Point2)>,
    /// Whether any of them reaches the ceiling.
    tall: bool,
}

/// A run of rays ending on one segment.
#[derive(Debug, Clone, Copy)]
struct Run {
    line: usize,
    first: Point2,
    last: Point2,
    rays: usize,
}

/// Traces the outline around `center` and fits the room rectangle.
pub fn outline(lines: &[WallLine], center: &Point2, cfg: &PlanesConfig) -> Outline {
    let mut segments: Vec<OutlineSegment> = lines
        .iter()
        .map(|l| OutlineSegment {
            segment: l.segment,
            plane: Some(l.plane),
        })
        .collect();
    let runs = trace(lines, center, cfg.outline_rays.max(8));
    if runs.is_empty() {
        return Outline {
            segments,
            ..Outline::default()
        };
    }
    let mut polygon = Vec::new();
    for (k, run) in runs.iter().enumerate() {
        polygon.push(run.first);
        if (run.last - run.first).norm() > 1e-9 {
            polygon.push(run.last);
        }
        let next = &runs[(k + 1) % runs.len()];
        if runs.len() > 1 && (next.first - run.last).norm() > cfg.outline_gap_m {
            segments.push(OutlineSegment {
                segment: Segment2::new(run.last, next.first),
                plane: None,
            });
        }
    }
    let room = fit_rectangle(lines, &runs, center);
    Outline {
        segments,
        polygon,
        room,
    }
}

/// The runs of rays from `center` over the nearest lines, in angular order.
fn trace(lines: &[WallLine], center: &Point2, rays: usize) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for k in 0..rays {
        let angle = std::f64::consts::TAU * k as f64 / rays as f64;
        let dir = Vector2::new(angle.cos(), angle.sin());
        let nearest = |wanted: &dyn Fn(&WallLine) -> bool| {
            lines
                .iter()
                .enumerate()
                .filter(|(_, l)| wanted(l))
                .filter_map(|(i, l)| l.segment.ray_intersection(center, &dir).map(|s| (s, i)))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        };
        let hit = nearest(&|l| l.reaches_ceiling).or_else(|| nearest(&|l| !l.reaches_ceiling));
        let Some((s, line)) = hit else { continue };
        let p = center + dir * s;
        match runs.last_mut() {
            Some(run) if run.line == line => {
                run.last = p;
                run.rays += 1;
            }
            _ => runs.push(Run {
                line,
                first: p,
                last: p,
                rays: 1,
            }),
        }
    }
    // The first and the last run may be one run cut at angle zero.
    if runs.len() > 1 && runs[0].line == runs[runs.len() - 1].line {
        if let Some(last) = runs.pop() {
            runs[0].first = last.first;
            runs[0].rays += last.rays;
        }
    }
    runs
}

/// Fits the rectangle to the runs: orientation from their directions, sides on the
/// best-supported lines.
fn fit_rectangle(lines: &[WallLine], runs: &[Run], center: &Point2) -> Option<RoomRectangle> {
    // Visible length per line, and its runs.
    let mut seen = vec![0.0f64; lines.len()];
    let mut runs_of: Vec<Vec<(Point2, Point2)>> = vec![Vec::new(); lines.len()];
    for run in runs {
        seen[run.line] += (run.last - run.first).norm();
        runs_of[run.line].push((run.first, run.last));
    }
    let (mut s, mut c) = (0.0, 0.0);
    for (l, &w) in lines.iter().zip(&seen) {
        let d = l.segment.direction();
        let a = 4.0 * d.y.atan2(d.x);
        s += w * a.sin();
        c += w * a.cos();
    }
    if s == 0.0 && c == 0.0 {
        return None;
    }
    let yaw = normalize_yaw(s.atan2(c) / 4.0);
    let axis = [
        Vector2::new(yaw.cos(), yaw.sin()),
        Vector2::new(-yaw.sin(), yaw.cos()),
    ];
    let parallel_cos = 10f64.to_radians().cos();
    // For each axis and side: candidate offsets (along the axis normal) with their weights.
    let mut sides = [[0.0f64; 2]; 2];
    for (k, normal) in [axis[1], axis[0]].iter().enumerate() {
        for (side, sign) in [(0, -1.0), (1, 1.0)] {
            let mut candidates: Vec<(usize, f64, f64)> = Vec::new();
            for (i, (l, &w)) in lines.iter().zip(&seen).enumerate() {
                let d = l.segment.direction();
                if w <= 0.0 || d.dot(normal).abs() > (1.0 - parallel_cos * parallel_cos).sqrt() {
                    continue;
                }
                let offset = (l.segment.midpoint() - center).dot(normal);
                if offset * sign > 0.0 {
                    candidates.push((i, offset, w));
                }
            }
            // Angles as seen from the center, zero straight towards this side.
            let forward = *normal * sign;
            let left = Vector2::new(-forward.y, forward.x);
            let angle = |p: &Point2| {
                let v = p - center;
                left.dot(&v).atan2(forward.dot(&v))
            };
            // Clusters of lines within 0.1 m: (visible length, mean offset, angular span of
            // their segments, their runs).
            let clusters: Vec<Cluster> = candidates
                .iter()
                .map(|&(_, o, _)| {
                    let near: Vec<&(usize, f64, f64)> = candidates
                        .iter()
                        .filter(|(_, p, _)| (p - o).abs() <= 0.1)
                        .collect();
                    let sw: f64 = near.iter().map(|c| c.2).sum();
                    let offset = near.iter().map(|c| c.2 * c.1).sum::<f64>() / sw;
                    let mut span = [f64::INFINITY, f64::NEG_INFINITY];
                    let mut seen_runs = Vec::new();
                    let tall = near.iter().any(|c| lines[c.0].reaches_ceiling);
                    for c in &near {
                        for p in [lines[c.0].segment.a, lines[c.0].segment.b] {
                            let a = angle(&p);
                            span = [span[0].min(a), span[1].max(a)];
                        }
                        seen_runs.extend(runs_of[c.0].iter().copied());
                    }
                    Cluster {
                        length: sw,
                        offset,
                        span,
                        runs: seen_runs,
                        tall,
                    }
                })
                .collect();
            // A cluster seen only within the span of a nearer wall lies beyond it (a wall
            // seen through an opening of the room's own); the rest compete on length, the
            // outer winning ties.
            let behind = |c: &Cluster| {
                clusters.iter().any(|n| {
                    n.tall
                        && n.offset.abs() < c.offset.abs() - 0.2
                        && c.runs.iter().all(|(a, b)| {
                            let (a, b) = (angle(a), angle(b));
                            a.min(b) >= n.span[0] && a.max(b) <= n.span[1]
                        })
                })
            };
            // Without any line on a side (a hallway's far end out of range), the outline's
            // farthest extent that way closes the rectangle, as a virtual side.
            let farthest = runs
                .iter()
                .flat_map(|r| [r.first, r.last])
                .map(|p| (p - center).dot(normal))
                .fold(0.0f64, |a, o| if o * sign > a * sign { o } else { a });
            let best = clusters
                .iter()
                .filter(|c| !behind(c))
                .map(|c| (c.length, c.offset))
                .max_by(|a, b| a.0.total_cmp(&b.0).then(a.1.abs().total_cmp(&b.1.abs())))
                .unwrap_or((0.0, farthest));
            sides[k][side] = best.1;
        }
    }
    // sides[0] are offsets along axis[1] (the depth), sides[1] along axis[0] (the width).
    let (w0, w1) = (sides[1][0], sides[1][1]);
    let (d0, d1) = (sides[0][0], sides[0][1]);
    let mid = center + axis[0] * ((w0 + w1) / 2.0) + axis[1] * ((d0 + d1) / 2.0);
    Some(RoomRectangle {
        center: [mid.x, mid.y],
        yaw,
        width: w1 - w0,
        depth: d1 - d0,
    })
}

/// An angle modulo 90 degrees, into `(-pi/4, pi/4]`.
pub fn normalize_yaw(yaw: f64) -> f64 {
    let q = std::f64::consts::FRAC_PI_2;
    let mut a = normalize_angle(yaw) % q;
    if a <= -q / 2.0 {
        a += q;
    } else if a > q / 2.0 {
        a -= q;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(a: [f64; 2], b: [f64; 2], plane: usize) -> WallLine {
        WallLine {
            segment: Segment2::new(Point2::new(a[0], a[1]), Point2::new(b[0], b[1])),
            plane,
            reaches_ceiling: true,
            reaches_floor: true,
        }
    }

    #[test]
    fn a_rotated_room_with_a_missing_corner_and_a_cabinet() {
        let yaw = 0.3f64;
        let rot = |p: [f64; 2]| {
            let (s, c) = yaw.sin_cos();
            [1.0 + c * p[0] - s * p[1], 2.0 + s * p[0] + c * p[1]]
        };
        // A 5 x 4 room centered at (1, 2); the walls stop short of two corners.
        let walls = [
            line(rot([-2.5, -2.0]), rot([1.5, -2.0]), 0),
            line(rot([2.5, -1.0]), rot([2.5, 2.0]), 1),
            line(rot([2.5, 2.0]), rot([-2.5, 2.0]), 2),
            line(rot([-2.5, 2.0]), rot([-2.5, -2.0]), 3),
            // A cabinet front 0.5 m inside the left wall.
            line(rot([-2.0, 0.0]), rot([-2.0, 0.8]), 4),
        ];
        let o = outline(&walls, &Point2::new(1.0, 2.0), &PlanesConfig::default());
        let room = o.room.expect("a rectangle");
        assert!((room.yaw - yaw).abs() < 1e-3, "{room:?}");
        assert!((room.width - 5.0).abs() < 1e-6 && (room.depth - 4.0).abs() < 1e-6);
        assert!((room.center[0] - 1.0).abs() < 1e-6 && (room.center[1] - 2.0).abs() < 1e-6);
        // The gap at the corner is closed by a virtual segment.
        let virtuals: Vec<_> = o.segments.iter().filter(|s| s.plane.is_none()).collect();
        assert!(!virtuals.is_empty());
        assert!(o.polygon.len() >= 8);
    }

    #[test]
    fn yaw_is_taken_modulo_a_right_angle() {
        assert!((normalize_yaw(std::f64::consts::FRAC_PI_2 + 0.1) - 0.1).abs() < 1e-12);
        assert!((normalize_yaw(-0.9) - (-0.9 + std::f64::consts::FRAC_PI_2)).abs() < 1e-12);
    }
}
