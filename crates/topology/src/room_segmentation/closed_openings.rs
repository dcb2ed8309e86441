//! Closed openings (before the watershed, step 3 of the room segmentation): the door-wide
//! gaps between the grid's walls, and cubicle fronts, as barriers of free cells to block, one
//! per doorway; after the segmentation their cells join a neighbouring room.

use crate::free_space::{FreeSpace, for_each_neighbour4};
use crate::lines::{
    LineConfig, Opening, OpeningConfig, corner_openings, grid_segments, openings, walls,
};
use hybridmap_geometry::{Point2, Pose2, Segment2, Vector2};

/// A closed opening: the free cells across a door-wide gap between two collinear walls.
pub(super) struct Barrier {
    pub(super) cells: Vec<usize>,
    /// Across the gap, world coordinates.
    pub(super) segment: Segment2,
    pub(super) width_m: f64,
}

/// The openings of the grid's walls, as cells to close: each gap between two collinear
/// walls that is door-wide and lies across free space.
pub(super) fn opening_barriers(space: &FreeSpace, config: &LineConfig) -> Vec<Barrier> {
    let (w, h) = (space.width, space.height);
    let res = space.resolution_m;
    let occupied: Vec<bool> = space.free.iter().map(|&f| !f).collect();
    // Lines in the block's own metric frame (cell (0, 0) at the origin).
    let Ok(lines) = grid_segments(&occupied, w, h, res, Pose2::IDENTITY, &config.grid) else {
        return Vec::new();
    };
    let wall_segments: Vec<Segment2> = walls(&lines, config.min_wall_length_m)
        .iter()
        .map(|l| l.segment)
        .collect();
    let widths = OpeningConfig {
        max_width_m: config.openings.max_width_m + WIDTH_SLACK_CELLS * res,
        ..config.openings.clone()
    };
    let mut barriers = Vec::new();
    let mut found = openings(&wall_segments, &widths);
    found.extend(corner_openings(&wall_segments, MAX_STUB_M, &widths));
    for opening in one_per_doorway(found) {
        let (a, b) = (opening.segment.a, opening.segment.b);
        let length = (b - a).norm();
        if length <= 0.0 {
            continue;
        }
        // Sample every half cell, one cell past each end, so the line meets the walls.
        let dir = (b - a) / length;
        let (start, end) = (a - dir * res, b + dir * res);
        let steps = ((end - start).norm() / (0.5 * res)).ceil() as usize;
        let mut cells: Vec<usize> = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let p = start + (end - start) * (k as f64 / steps as f64);
            let (c, r) = ((p.x / res).floor(), (p.y / res).floor());
            if c >= 0.0 && r >= 0.0 && (c as usize) < w && (r as usize) < h {
                let i = r as usize * w + c as usize;
                if cells.last() != Some(&i) && !cells.contains(&i) {
                    cells.push(i);
                }
            }
        }
        let free_cells: Vec<usize> = cells.into_iter().filter(|&i| space.free[i]).collect();
        // Across free space: at least the gap's length in free cells.
        if (free_cells.len() as f64) < 0.8 * length / res {
            continue;
        }
        let to_world = |p: Point2| space.grid_point_to_world(p.x / res, p.y / res);
        barriers.push(Barrier {
            cells: free_cells,
            segment: Segment2::new(to_world(a), to_world(b)),
            width_m: opening.width_m,
        });
    }
    barriers
}

/// How much wider than the widest door a measured gap may be, cells: a passage's width, and
/// the gap between two fitted wall ends, are read to within a cell at each end (a wall's
/// last cell may go to the line across its end).
pub(super) const WIDTH_SLACK_CELLS: f64 = 2.0;

/// Longest wall beside an entrance that a wall running across may close (the stub at a
/// cubicle's front), metres.
const MAX_STUB_M: f64 = 1.2;

/// Most distance between the two faces of a wall whose openings are one doorway, metres.
const MAX_WALL_THICKNESS_M: f64 = 0.6;

/// One opening per doorway: a thick wall has a line on each face, and so an opening on each
/// side of its doorway; closing both would leave the doorway's recess a room of its own.
/// Two parallel openings that overlap along most of their width and lie a wall's thickness
/// apart are replaced by one across the middle of the recess.
fn one_per_doorway(mut found: Vec<Opening>) -> Vec<Opening> {
    let mut out: Vec<Opening> = Vec::with_capacity(found.len());
    // Widest first, so that a doorway keeps its full width.
    found.sort_by(|a, b| b.width_m.total_cmp(&a.width_m));
    'next: for o in found {
        for kept in &mut out {
            if let Some(middle) = middle_of(&kept.segment, &o.segment) {
                kept.segment = middle;
                kept.width_m = middle.length();
                continue 'next;
            }
        }
        out.push(o);
    }
    out
}

/// The segment midway between two openings of one doorway, if they are.
fn middle_of(a: &Segment2, b: &Segment2) -> Option<Segment2> {
    let (la, lb) = (a.length(), b.length());
    if la < 1e-9 || lb < 1e-9 {
        return None;
    }
    let u = (a.b - a.a) / la;
    let v = (b.b - b.a) / lb;
    if u.dot(&v).abs() < 10f64.to_radians().cos() {
        return None;
    }
    // b in a's frame: along u from a.a, and across.
    let normal = Vector2::new(-u.y, u.x);
    let across = |p: &Point2| (p - a.a).dot(&normal);
    let (d0, d1) = (across(&b.a), across(&b.b));
    if d0.abs() > MAX_WALL_THICKNESS_M || d1.abs() > MAX_WALL_THICKNESS_M || d0 * d1 < 0.0 {
        return None;
    }
    let along = |p: &Point2| (p - a.a).dot(&u);
    let (t0, t1) = (along(&b.a).min(along(&b.b)), along(&b.a).max(along(&b.b)));
    let overlap = t1.min(la) - t0.max(0.0);
    if overlap < 0.5 * la.min(lb) {
        return None;
    }
    // Both over a's span, moved halfway across.
    let shift = normal * ((d0 + d1) / 4.0);
    Some(Segment2::new(a.a + shift, a.b + shift))
}

/// Barrier cells free in `free` (a grid `w` cells wide, `h` high) join a neighbouring room
/// of `labels`, so that rooms meet at their doors.
pub(super) fn label_barrier_cells(
    free: &[bool],
    w: usize,
    h: usize,
    barriers: &[Barrier],
    labels: &mut [u32],
) {
    for _ in 0..2 {
        for b in barriers {
            for &i in &b.cells {
                if labels[i] != 0 || !free[i] {
                    continue;
                }
                let mut found = 0;
                for_each_neighbour4(i % w, i / w, w, h, |j| {
                    if found == 0 && labels[j] != 0 {
                        found = labels[j];
                    }
                });
                labels[i] = found;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opening(a: (f64, f64), b: (f64, f64)) -> Opening {
        let segment = Segment2::new(Point2::new(a.0, a.1), Point2::new(b.0, b.1));
        Opening {
            segment,
            width_m: segment.length(),
            walls: [0, 1],
        }
    }

    #[test]
    fn the_two_faces_of_a_doorway_give_one_barrier_across_its_middle() {
        // A door 1 m wide in a wall 0.3 m thick (faces at y = 0 and y = 0.3), and another
        // door 3 m along.
        let found = vec![
            opening((1.0, 0.0), (2.0, 0.0)),
            opening((2.0, 0.3), (1.0, 0.3)),
            opening((5.0, 0.0), (6.0, 0.0)),
        ];
        let kept = one_per_doorway(found);
        assert_eq!(kept.len(), 2);
        let first = kept
            .iter()
            .find(|o| o.segment.a.x < 3.0)
            .expect("the first door");
        assert!((first.segment.a.y - 0.15).abs() < 1e-9 && (first.segment.b.y - 0.15).abs() < 1e-9);
        assert!((first.width_m - 1.0).abs() < 1e-9);
        // Openings a room apart stay two.
        let far = vec![
            opening((1.0, 0.0), (2.0, 0.0)),
            opening((1.0, 2.0), (2.0, 2.0)),
        ];
        assert_eq!(one_per_doorway(far).len(), 2);
    }
}
