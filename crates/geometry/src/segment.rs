use crate::{Point2, Vector2};
use serde::{Deserialize, Serialize};

/// A straight line segment of the plane from `a` to `b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment2 {
    /// Start point.
    pub a: Point2,
    /// End point.
    pub b: Point2,
}

impl Segment2 {
    /// A segment between two points.
    pub fn new(a: Point2, b: Point2) -> Self {
        Segment2 { a, b }
    }

    /// Length in metres.
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }

    /// Unit direction from `a` to `b` (zero for a degenerate segment).
    pub fn direction(&self) -> Vector2 {
        (self.b - self.a)
            .try_normalize(1e-12)
            .unwrap_or_else(Vector2::zeros)
    }

    /// The midpoint.
    pub fn midpoint(&self) -> Point2 {
        nalgebra::center(&self.a, &self.b)
    }

    /// Parameter `t` in `[0, 1]` of the point of the segment closest to `p`.
    pub fn closest_parameter(&self, p: &Point2) -> f64 {
        let ab = self.b - self.a;
        let len2 = ab.norm_squared();
        if len2 < 1e-24 {
            return 0.0;
        }
        ((p - self.a).dot(&ab) / len2).clamp(0.0, 1.0)
    }

    /// Euclidean distance from a point to the segment.
    pub fn distance_to_point(&self, p: &Point2) -> f64 {
        let t = self.closest_parameter(p);
        (p - (self.a + (self.b - self.a) * t)).norm()
    }

    /// Where the ray `origin + s * dir` (s >= 0) first crosses the segment: returns `s`.
    pub fn ray_intersection(&self, origin: &Point2, dir: &Vector2) -> Option<f64> {
        let e = self.b - self.a;
        let denom = dir.x * e.y - dir.y * e.x;
        if denom.abs() < 1e-15 {
            return None;
        }
        let w = self.a - origin;
        let s = (w.x * e.y - w.y * e.x) / denom;
        let u = (w.x * dir.y - w.y * dir.x) / denom;
        (s >= 0.0 && (0.0..=1.0).contains(&u)).then_some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_and_ray_hits() {
        let s = Segment2::new(Point2::new(0.0, 0.0), Point2::new(2.0, 0.0));
        assert!((s.distance_to_point(&Point2::new(1.0, 1.0)) - 1.0).abs() < 1e-12);
        assert!((s.distance_to_point(&Point2::new(3.0, 0.0)) - 1.0).abs() < 1e-12);
        let hit = s.ray_intersection(&Point2::new(1.0, 2.0), &Vector2::new(0.0, -1.0));
        assert!((hit.expect("hits") - 2.0).abs() < 1e-12);
        assert!(
            s.ray_intersection(&Point2::new(1.0, 2.0), &Vector2::new(0.0, 1.0))
                .is_none()
        );
    }
}
