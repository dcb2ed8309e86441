use crate::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// An oriented plane `{p : normal . p = d}` with a unit normal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3,
    /// Signed offset along the normal from the origin, metres.
    pub d: f64,
}

impl Plane {
    /// The plane through `point` with normal `normal` (normalized here).
    /// Returns `None` for a zero normal.
    pub fn from_point_normal(point: &Point3, normal: &Vector3) -> Option<Plane> {
        let n = normal.try_normalize(1e-12)?;
        Some(Plane {
            normal: n,
            d: n.dot(&point.coords),
        })
    }

    /// The plane through three points, oriented by the right-hand rule `(b - a) x (c - a)`;
    /// `None` where they are collinear.
    pub fn from_points(a: &Point3, b: &Point3, c: &Point3) -> Option<Plane> {
        Plane::from_point_normal(a, &(b - a).cross(&(c - a)))
    }

    /// Signed distance of a point from the plane, positive on the normal's side.
    pub fn signed_distance(&self, p: &Point3) -> f64 {
        self.normal.dot(&p.coords) - self.d
    }

    /// The orthogonal projection of a point onto the plane.
    pub fn project(&self, p: &Point3) -> Point3 {
        p - self.normal * self.signed_distance(p)
    }

    /// The angle between the two planes' normals, ignoring orientation, in `[0, pi/2]`.
    pub fn angle_to(&self, other: &Plane) -> f64 {
        self.normal.dot(&other.normal).abs().min(1.0).acos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_points_give_their_plane() {
        let p = Plane::from_points(
            &Point3::new(0.0, 0.0, 1.0),
            &Point3::new(1.0, 0.0, 1.0),
            &Point3::new(0.0, 1.0, 1.0),
        )
        .expect("not collinear");
        assert!((p.normal - Vector3::z()).norm() < 1e-12);
        assert!((p.d - 1.0).abs() < 1e-12);
        assert!((p.signed_distance(&Point3::new(3.0, 4.0, 3.0)) - 2.0).abs() < 1e-12);
        assert!(
            Plane::from_points(
                &Point3::origin(),
                &Point3::new(1.0, 0.0, 0.0),
                &Point3::new(2.0, 0.0, 0.0)
            )
            .is_none()
        );
    }
}
