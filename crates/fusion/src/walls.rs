//! The walls of the 3D scans as 2D segments, and one wall from the views of several stops.
//!
//! A wall (floor to ceiling) or wall candidate (touching one of them) is a vertical plane;
//! seen from above it is a segment: the plane's trace on the floor, spanning its hull.

use hybridmap_geometry::{Point2, Segment2, Vector2};
use hybridmap_planes::{PlaneLabel, PlaneMap};
use serde::{Deserialize, Serialize};

/// Settings of [`wall_segments`] and [`fuse_walls`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WallConfig {
    /// Wall planes whose normal is farther than this from horizontal are not walls, radians.
    pub max_tilt_rad: f64,
    /// Shorter traces are dropped, metres.
    pub min_length_m: f64,
    /// Two traces are one wall when their directions differ by at most this, radians...
    pub max_angle_rad: f64,
    /// ...the ends of one lie within this of the other's line, metres...
    pub max_offset_m: f64,
    /// ...and they overlap or leave a gap of at most this along it, metres.
    pub max_gap_m: f64,
    /// Wall candidates this long or longer mark wall cells in the hybrid grid (shorter ones
    /// are the faces of furniture); walls always do, metres.
    pub mark_min_length_m: f64,
}

impl Default for WallConfig {
    fn default() -> Self {
        WallConfig {
            max_tilt_rad: 10f64.to_radians(),
            min_length_m: 0.3,
            max_angle_rad: 5f64.to_radians(),
            max_offset_m: 0.08,
            max_gap_m: 0.3,
            mark_min_length_m: 1.0,
        }
    }
}

/// A wall as one stop saw it.
#[derive(Debug, Clone, PartialEq)]
pub struct WallSegment {
    /// Its trace on the floor, map frame.
    pub segment: Segment2,
    /// Horizontal unit normal, towards the side the sensor saw it from.
    pub normal: Vector2,
    /// Whether the plane was only a wall candidate (touching floor or ceiling, not both).
    pub candidate: bool,
    /// The stop that saw it.
    pub stop: usize,
    /// The plane's id in that stop's planes.
    pub plane: usize,
}

/// One wall, from every stop that saw it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FusedWall {
    /// Its trace on the floor, map frame: the length-weighted line of its views, spanning
    /// them all.
    pub segment: Segment2,
    /// Horizontal unit normal, towards the free side.
    pub normal: Vector2,
    /// Whether every view was only a wall candidate.
    pub candidate: bool,
    /// The stops that saw it, ascending.
    pub stops: Vec<usize>,
}

/// The walls and wall candidates of one stop's planes (map frame, z up) as 2D segments.
pub fn wall_segments(planes: &PlaneMap, stop: usize, config: &WallConfig) -> Vec<WallSegment> {
    let up = planes.up;
    let mut out = Vec::new();
    for (id, plane) in planes.planes.iter().enumerate() {
        let candidate = match plane.label {
            PlaneLabel::Wall => false,
            PlaneLabel::WallCandidate => true,
            _ => continue,
        };
        let n = plane.plane.normal;
        let horizontal = n - up * n.dot(&up);
        if horizontal.norm() < config.max_tilt_rad.cos() {
            continue;
        }
        let normal = Vector2::new(horizontal.x, horizontal.y).normalize();
        let along = Vector2::new(-normal.y, normal.x);
        let offset = Vector2::new(plane.centroid.x, plane.centroid.y).dot(&normal);
        let (lo, hi) = plane
            .hull
            .iter()
            .map(|v| Vector2::new(v.x, v.y).dot(&along))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s), b.max(s))
            });
        if hi - lo < config.min_length_m || hi.is_nan() || lo.is_nan() {
            continue;
        }
        let base = normal * offset;
        out.push(WallSegment {
            segment: Segment2::new(
                Point2::from(base + along * lo),
                Point2::from(base + along * hi),
            ),
            normal,
            candidate,
            stop,
            plane: id,
        });
    }
    out
}

/// For every point of a stop, whether it lies on a wall, or on a wall candidate at least
/// [`WallConfig::mark_min_length_m`] long: the points that mark wall cells. `views` are the
/// stop's wall traces (from [`wall_segments`] on `planes`).
pub fn wall_points(planes: &PlaneMap, views: &[WallSegment], config: &WallConfig) -> Vec<bool> {
    let mut marks = vec![false; planes.planes.len()];
    for v in views {
        if !v.candidate || v.segment.length() >= config.mark_min_length_m {
            if let Some(m) = marks.get_mut(v.plane) {
                *m = true;
            }
        }
    }
    planes
        .point_planes
        .iter()
        .map(|&p| usize::try_from(p).is_ok_and(|p| marks.get(p).copied().unwrap_or(false)))
        .collect()
}

/// A wall being fused: its line as a length-weighted sum, its span along the line.
struct Cluster {
    /// Length-weighted sum of the unit normals.
    normal_sum: Vector2,
    /// Length-weighted sum of the offsets along the normal.
    offset_sum: f64,
    weight: f64,
    /// Points spanned (the views' ends).
    ends: Vec<Point2>,
    candidate: bool,
    stops: Vec<usize>,
}

impl Cluster {
    fn normal(&self) -> Vector2 {
        self.normal_sum.normalize()
    }

    fn offset(&self) -> f64 {
        self.offset_sum / self.weight
    }

    /// The direction of the line.
    fn along(&self) -> Vector2 {
        let n = self.normal();
        Vector2::new(-n.y, n.x)
    }

    /// Span of the ends along `along`.
    fn span_along(&self, along: &Vector2) -> (f64, f64) {
        self.ends
            .iter()
            .map(|p| p.coords.dot(along))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s), b.max(s))
            })
    }

    fn absorb(&mut self, other: Cluster) {
        self.normal_sum += other.normal_sum;
        self.offset_sum += other.offset_sum;
        self.weight += other.weight;
        self.ends.extend(other.ends);
        self.candidate &= other.candidate;
        self.stops.extend(other.stops);
        self.stops.sort_unstable();
        self.stops.dedup();
    }

    /// Whether `other` lies on this wall: same facing, near the line, overlapping or close.
    fn accepts(&self, other: &Cluster, config: &WallConfig) -> bool {
        let (n, m) = (self.normal(), other.normal());
        if n.dot(&m) < config.max_angle_rad.cos() {
            return false;
        }
        let offset = self.offset();
        if other
            .ends
            .iter()
            .any(|p| (p.coords.dot(&n) - offset).abs() > config.max_offset_m)
        {
            return false;
        }
        let along = self.along();
        let (a0, a1) = self.span_along(&along);
        let (b0, b1) = other.span_along(&along);
        b0 <= a1 + config.max_gap_m && a0 <= b1 + config.max_gap_m
    }

    fn into_wall(self) -> FusedWall {
        let along = self.along();
        let (lo, hi) = self.span_along(&along);
        let base = self.normal() * self.offset();
        FusedWall {
            segment: Segment2::new(
                Point2::from(base + along * lo),
                Point2::from(base + along * hi),
            ),
            normal: self.normal(),
            candidate: self.candidate,
            stops: self.stops,
        }
    }
}

/// Fuses the views of all stops into walls: views facing the same way on one line that
/// overlap or nearly touch are one wall, longest views first, until no two walls join.
pub fn fuse_walls(views: &[WallSegment], config: &WallConfig) -> Vec<FusedWall> {
    let mut order: Vec<&WallSegment> = views.iter().collect();
    order.sort_by(|a, b| {
        b.segment
            .length()
            .total_cmp(&a.segment.length())
            .then(a.stop.cmp(&b.stop))
            .then(a.plane.cmp(&b.plane))
    });
    let mut clusters: Vec<Cluster> = order
        .into_iter()
        .map(|v| {
            let w = v.segment.length();
            Cluster {
                normal_sum: v.normal * w,
                offset_sum: v.segment.a.coords.dot(&v.normal) * w,
                weight: w,
                ends: vec![v.segment.a, v.segment.b],
                candidate: v.candidate,
                stops: vec![v.stop],
            }
        })
        .collect();
    loop {
        let mut joined = false;
        let mut i = 0;
        while i < clusters.len() {
            let mut j = i + 1;
            while j < clusters.len() {
                if clusters[i].accepts(&clusters[j], config) {
                    let other = clusters.remove(j);
                    clusters[i].absorb(other);
                    joined = true;
                } else {
                    j += 1;
                }
            }
            i += 1;
        }
        if !joined {
            break;
        }
    }
    clusters.into_iter().map(Cluster::into_wall).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(ax: f64, ay: f64, bx: f64, by: f64, normal: Vector2, stop: usize) -> WallSegment {
        WallSegment {
            segment: Segment2::new(Point2::new(ax, ay), Point2::new(bx, by)),
            normal,
            candidate: stop % 2 == 1,
            stop,
            plane: 0,
        }
    }

    #[test]
    fn overlapping_views_of_one_wall_fuse_and_the_other_face_stays() {
        let north = Vector2::new(0.0, 1.0);
        let views = [
            view(0.0, 0.0, 3.0, 0.01, north, 0),
            view(2.5, 0.02, 6.0, 0.0, north, 1),
            // The same wall's other face, 12 cm away, facing south: another wall.
            view(0.0, -0.12, 6.0, -0.12, -north, 2),
            // Collinear but 2 m beyond: a different wall.
            view(8.0, 0.0, 9.0, 0.0, north, 3),
        ];
        let walls = fuse_walls(&views, &WallConfig::default());
        assert_eq!(walls.len(), 3, "{walls:#?}");
        let long = walls
            .iter()
            .find(|w| w.stops == vec![0, 1])
            .expect("the fused wall");
        assert!((long.segment.length() - 6.0).abs() < 0.01);
        assert!(long.segment.a.y.abs() < 0.02 && long.segment.b.y.abs() < 0.02);
        assert!(!long.candidate, "one view was a full wall");
        assert!(
            walls
                .iter()
                .any(|w| w.stops == vec![2] && w.normal.y < -0.99)
        );
    }

    #[test]
    fn views_fuse_whatever_their_order() {
        let east = Vector2::new(1.0, 0.0);
        let views = [
            view(1.0, 0.0, 1.0, 1.0, east, 0),
            view(1.0, 3.0, 1.0, 4.0, east, 1),
            // Bridges the two: only after it joins can they join.
            view(1.0, 0.9, 1.0, 3.1, east, 2),
        ];
        for rotation in 0..3 {
            let mut v = views.to_vec();
            v.rotate_left(rotation);
            let walls = fuse_walls(&v, &WallConfig::default());
            assert_eq!(walls.len(), 1);
            assert_eq!(walls[0].stops, vec![0, 1, 2]);
            assert!((walls[0].segment.length() - 4.0).abs() < 1e-9);
        }
    }
}
