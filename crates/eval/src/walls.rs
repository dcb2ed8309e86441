//! Wall recall by length: how much of the true walls' faces a grid map has occupied.

use hybridmap_geometry::{Point2, Segment2};
use serde::Serialize;

/// The pieces of a vertical face at height `z_m`: the polygon (3D vertices, in order) cut
/// by the horizontal plane `z = z_m`, as 2D segments. Doorways cut out of the face leave
/// gaps between the pieces.
pub fn face_at_height(polygon: &[[f64; 3]], z_m: f64) -> Vec<Segment2> {
    let n = polygon.len();
    let mut crossings: Vec<Point2> = Vec::new();
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + 1) % n]);
        // Half-open on z so that a vertex on the plane counts once.
        if (a[2] <= z_m) != (b[2] <= z_m) {
            let t = (z_m - a[2]) / (b[2] - a[2]);
            crossings.push(Point2::new(
                a[0] + t * (b[0] - a[0]),
                a[1] + t * (b[1] - a[1]),
            ));
        }
    }
    let Some(&first) = crossings.first() else {
        return Vec::new();
    };
    // Order along the face's horizontal direction.
    let far = crossings
        .iter()
        .copied()
        .max_by(|p, q| (p - first).norm().total_cmp(&(q - first).norm()))
        .unwrap_or(first);
    let dir = far - first;
    crossings.sort_by(|p, q| (p - first).dot(&dir).total_cmp(&(q - first).dot(&dir)));
    crossings
        .chunks_exact(2)
        .map(|c| Segment2::new(c[0], c[1]))
        .filter(|s| s.length() > 0.0)
        .collect()
}

/// Length of wall found against length of wall true.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WallRecall {
    /// Metres of true wall face with an occupied cell near.
    pub found_m: f64,
    /// Metres of true wall face.
    pub true_m: f64,
    /// `found_m / true_m` (1 when there is no wall).
    pub recall: f64,
}

/// Samples the faces every `step_m` and counts the length where `occupied_near` holds;
/// faces of non-finite length are left out.
pub fn wall_recall(
    faces: &[Segment2],
    step_m: f64,
    occupied_near: impl Fn(Point2) -> bool,
) -> WallRecall {
    recall_where(faces, step_m, |_, _| true, occupied_near)
}

/// A wall is hidden where a piece of furniture stands in front of it: a `blocker` face
/// (furniture cut at the planar scanners' height) roughly parallel to the wall (within 30
/// degrees), at most this far from it, with the wall sample's foot on it, metres.
pub const HIDDEN_REACH_M: f64 = 0.5;

/// [`wall_recall`] of the parts of `faces` hidden behind `blockers` (see [`HIDDEN_REACH_M`]).
pub fn hidden_wall_recall(
    faces: &[Segment2],
    blockers: &[Segment2],
    step_m: f64,
    occupied_near: impl Fn(Point2) -> bool,
) -> WallRecall {
    let behind = |face: &Segment2, p: Point2| {
        let along = face.direction();
        blockers.iter().any(|b| {
            // The foot of p on the blocker's line, 0 to 1 along it (unclamped).
            let t = (p - b.a).dot(&(b.b - b.a)) / (b.b - b.a).norm_squared();
            (0.0..=1.0).contains(&t)
                && b.direction().dot(&along).abs() >= 30f64.to_radians().cos()
                && b.distance_to_point(&p) <= HIDDEN_REACH_M
        })
    };
    recall_where(faces, step_m, behind, occupied_near)
}

/// The recall over the samples of `faces` where `counts` holds.
fn recall_where(
    faces: &[Segment2],
    step_m: f64,
    counts: impl Fn(&Segment2, Point2) -> bool,
    occupied_near: impl Fn(Point2) -> bool,
) -> WallRecall {
    let (mut found, mut total) = (0.0, 0.0);
    for f in faces {
        let length = f.length();
        // A face with a non-finite end (a broken truth file) has no length to sample.
        if !length.is_finite() {
            continue;
        }
        let samples = (length / step_m).ceil().max(1.0) as usize;
        let piece = length / samples as f64;
        for k in 0..samples {
            let p = f.a + (f.b - f.a) * ((k as f64 + 0.5) / samples as f64);
            if !counts(f, p) {
                continue;
            }
            total += piece;
            if occupied_near(p) {
                found += piece;
            }
        }
    }
    WallRecall {
        found_m: found,
        true_m: total,
        recall: if total > 0.0 { found / total } else { 1.0 },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_face_with_a_doorway_is_two_pieces_below_the_lintel() {
        // A 6 m face at y = 1 with a door from x = 2 to 3, 2 m high, ceiling 2.8 m.
        let face = [
            [0.0, 1.0, 0.0],
            [2.0, 1.0, 0.0],
            [2.0, 1.0, 2.0],
            [3.0, 1.0, 2.0],
            [3.0, 1.0, 0.0],
            [6.0, 1.0, 0.0],
            [6.0, 1.0, 2.8],
            [0.0, 1.0, 2.8],
        ];
        let low = face_at_height(&face, 0.5);
        assert_eq!(low.len(), 2);
        let total: f64 = low.iter().map(Segment2::length).sum();
        assert!((total - 5.0).abs() < 1e-9);
        assert_eq!(face_at_height(&face, 2.5).len(), 1);
        assert!(face_at_height(&face, 3.0).is_empty());
    }

    #[test]
    fn recall_counts_the_covered_length() {
        let faces = [Segment2::new(Point2::new(0.0, 0.0), Point2::new(4.0, 0.0))];
        let r = wall_recall(&faces, 0.01, |p| p.x < 3.0);
        assert!((r.recall - 0.75).abs() < 1e-9 && (r.true_m - 4.0).abs() < 1e-9);
        assert_eq!(wall_recall(&[], 0.01, |_| false).recall, 1.0);
    }

    #[test]
    fn hidden_walls_are_those_behind_a_parallel_blocker() {
        let faces = [Segment2::new(Point2::new(0.0, 0.0), Point2::new(4.0, 0.0))];
        // A sideboard's front 0.4 m in front of x in [1, 2.5], and its side, perpendicular.
        let blockers = [
            Segment2::new(Point2::new(1.0, 0.4), Point2::new(2.5, 0.4)),
            Segment2::new(Point2::new(2.5, 0.4), Point2::new(2.5, 0.0)),
            // Too far to hide the wall.
            Segment2::new(Point2::new(3.0, 0.8), Point2::new(4.0, 0.8)),
        ];
        let r = hidden_wall_recall(&faces, &blockers, 0.01, |p| p.x < 2.0);
        assert!((r.true_m - 1.5).abs() < 0.011, "{r:?}");
        assert!((r.recall - 1.0 / 1.5).abs() < 0.01, "{r:?}");
    }
}
