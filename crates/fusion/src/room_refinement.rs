//! Room rectangles refined by the 3D walls: a side that stops at furniture standing in
//! front of a wall is pushed out to the wall the rotating scanner saw above it.

use crate::walls::FusedWall;
use hybridmap_geometry::{Point2, Vector2};
use hybridmap_topology::free_space::FreeSpace;
use hybridmap_topology::room_shape::RoomRectangle;
use serde::{Deserialize, Serialize};

/// Settings of [`refine_rectangles`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RefineConfig {
    /// A side moves to a wall at most this far behind it, metres.
    pub max_push_m: f64,
    /// Smaller moves are left out, metres.
    pub min_push_m: f64,
    /// The wall and the side may differ in direction by at most this, radians.
    pub max_angle_rad: f64,
    /// The wall must run along at least this part of the side.
    pub min_overlap: f64,
    /// At most this part of the strip between the side and the wall may be free space (it
    /// is furniture, not another room).
    pub max_free_fraction: f64,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            max_push_m: 1.2,
            min_push_m: 0.05,
            max_angle_rad: 5f64.to_radians(),
            min_overlap: 0.5,
            max_free_fraction: 0.2,
        }
    }
}

/// How one side of a rectangle moved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SidePush {
    /// Index of the rectangle.
    pub room: usize,
    /// Outward normal of the side.
    pub outward: Vector2,
    /// How far it moved, metres.
    pub distance_m: f64,
}

/// Pushes the sides of each rectangle out to the nearest 3D wall behind them that faces
/// the room, runs along the side and has no free space in between (`space`: the grid the
/// rooms were found on). Returns the moves made.
pub fn refine_rectangles(
    rectangles: &mut [RoomRectangle],
    walls: &[FusedWall],
    space: &FreeSpace,
    config: &RefineConfig,
) -> Vec<SidePush> {
    let mut pushes = Vec::new();
    for (index, r) in rectangles.iter_mut().enumerate() {
        let u = Vector2::new(r.yaw.cos(), r.yaw.sin());
        let v = Vector2::new(-u.y, u.x);
        // (outward normal, along the side, half extent out, half extent along)
        let sides = [
            (u, v, 0.5 * r.width, 0.5 * r.depth),
            (-u, v, 0.5 * r.width, 0.5 * r.depth),
            (v, u, 0.5 * r.depth, 0.5 * r.width),
            (-v, u, 0.5 * r.depth, 0.5 * r.width),
        ];
        let mut moves = [0.0f64; 4];
        for (k, &(out, along, half_out, half_along)) in sides.iter().enumerate() {
            let center = r.center;
            let side_offset = center.coords.dot(&out) + half_out;
            let side_mid = center.coords.dot(&along);
            let best = walls
                .iter()
                .filter_map(|w| {
                    if w.normal.dot(&-out) < config.max_angle_rad.cos() {
                        return None;
                    }
                    let d = w.segment.midpoint().coords.dot(&out) - side_offset;
                    if !(d >= config.min_push_m && d <= config.max_push_m) {
                        return None;
                    }
                    let (a, b) = (
                        w.segment.a.coords.dot(&along) - side_mid,
                        w.segment.b.coords.dot(&along) - side_mid,
                    );
                    let overlap = (a.max(b).min(half_along) - a.min(b).max(-half_along)).max(0.0);
                    (overlap >= config.min_overlap * 2.0 * half_along).then_some(d)
                })
                .filter(|&d| {
                    free_fraction(space, center, out, along, side_offset, half_along, d)
                        <= config.max_free_fraction
                })
                .min_by(f64::total_cmp);
            if let Some(d) = best {
                moves[k] = d;
                pushes.push(SidePush {
                    room: index,
                    outward: out,
                    distance_m: d,
                });
            }
        }
        // Apply: each side moves out on its own, the center follows by half.
        r.width += moves[0] + moves[1];
        r.depth += moves[2] + moves[3];
        r.center += u * (0.5 * (moves[0] - moves[1])) + v * (0.5 * (moves[2] - moves[3]));
    }
    pushes
}

/// The part of the strip between a side (at `side_offset` along `out`) and `depth` beyond
/// it, over the side's middle 80 %, that is free space; 1 when none of it is in the grid.
fn free_fraction(
    space: &FreeSpace,
    center: Point2,
    out: Vector2,
    along: Vector2,
    side_offset: f64,
    half_along: f64,
    depth: f64,
) -> f64 {
    let step = space.resolution_m;
    let base = center + out * (side_offset - center.coords.dot(&out));
    let (mut free, mut total) = (0usize, 0usize);
    let (na, nd) = (
        ((1.6 * half_along) / step).ceil() as usize,
        (depth / step).ceil() as usize,
    );
    for i in 0..=na {
        let s = -0.8 * half_along + 1.6 * half_along * (i as f64 / na.max(1) as f64);
        // Skip the first and last cell across: the side's own edge and the wall's face.
        for j in 1..nd.saturating_sub(1) {
            let p = base + along * s + out * (j as f64 * step);
            if let Some(c) = space.world_to_cell(p) {
                total += 1;
                free += usize::from(space.free[c]);
            }
        }
    }
    if total == 0 {
        0.0
    } else {
        free as f64 / total as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::{Pose2, Segment2};

    /// A 6 x 5 m room of 5 cm cells whose south 0.6 m is a sideboard (not free).
    fn room_with_sideboard() -> FreeSpace {
        let (w, h) = (120, 100);
        let cells: Vec<i8> = (0..w * h)
            .map(|i| if i / w < 12 { 100 } else { 0 })
            .collect();
        FreeSpace::from_occupancy(w, h, 0.05, Pose2::IDENTITY, &cells)
    }

    fn wall(ax: f64, ay: f64, bx: f64, by: f64, nx: f64, ny: f64) -> FusedWall {
        FusedWall {
            segment: Segment2::new(Point2::new(ax, ay), Point2::new(bx, by)),
            normal: Vector2::new(nx, ny),
            candidate: false,
            stops: vec![0],
        }
    }

    #[test]
    fn a_side_at_furniture_moves_to_the_wall_behind_it() {
        let space = room_with_sideboard();
        let mut rects = [RoomRectangle {
            center: Point2::new(3.0, 2.8),
            yaw: 0.0,
            width: 6.0,
            depth: 4.4,
        }];
        let walls = [
            wall(0.0, 0.0, 6.0, 0.0, 0.0, 1.0), // behind the sideboard, facing the room
            wall(0.0, 5.0, 6.0, 5.0, 0.0, -1.0), // the north side is at its wall already
            wall(0.0, -0.5, 6.0, -0.5, 0.0, -1.0), // facing away: another room's
        ];
        let pushes = refine_rectangles(&mut rects, &walls, &space, &RefineConfig::default());
        assert_eq!(pushes.len(), 1, "{pushes:?}");
        assert!((pushes[0].distance_m - 0.6).abs() < 1e-9);
        let r = rects[0];
        assert!((r.depth - 5.0).abs() < 1e-9 && (r.center.y - 2.5).abs() < 1e-9);
        assert!((r.width - 6.0).abs() < 1e-9 && (r.center.x - 3.0).abs() < 1e-9);
    }

    #[test]
    fn no_push_across_free_space_or_to_a_short_wall() {
        // All free: a wall 0.6 m beyond the side has free space before it.
        let (w, h) = (120, 100);
        let space = FreeSpace::from_occupancy(w, h, 0.05, Pose2::IDENTITY, &vec![0; w * h]);
        let original = RoomRectangle {
            center: Point2::new(3.0, 2.8),
            yaw: 0.0,
            width: 6.0,
            depth: 4.4,
        };
        let mut rects = [original];
        let walls = [wall(0.0, 0.0, 6.0, 0.0, 0.0, 1.0)];
        assert!(refine_rectangles(&mut rects, &walls, &space, &RefineConfig::default()).is_empty());
        assert_eq!(rects[0], original);
        // Behind furniture, but the wall covers a fifth of the side.
        let space = room_with_sideboard();
        let walls = [wall(0.0, 0.0, 1.2, 0.0, 0.0, 1.0)];
        assert!(refine_rectangles(&mut rects, &walls, &space, &RefineConfig::default()).is_empty());
    }
}
