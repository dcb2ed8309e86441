use crate::{Isometry3, Point2, normalize_angle};
use serde::{Deserialize, Serialize};
use std::ops::Mul;

/// A rigid motion of the plane, SE(2): a rotation by `theta` followed by a translation `(x, y)`.
///
/// As a transform `a_from_b` it maps a point given in frame `b` to frame `a`:
/// `p_a = R(theta) p_b + t`. Composition is `*`: `(a_from_b * b_from_c)` is `a_from_c`.
/// The heading is kept normalized to `(-pi, pi]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// Translation along x, metres.
    pub x: f64,
    /// Translation along y, metres.
    pub y: f64,
    /// Rotation about z, radians, in `(-pi, pi]`.
    pub theta: f64,
}

impl Pose2 {
    /// The identity transform.
    pub const IDENTITY: Pose2 = Pose2 {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };

    /// A pose from its translation and heading (normalized).
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose2 {
            x,
            y,
            theta: normalize_angle(theta),
        }
    }

    /// The inverse transform: `b_from_a` for `a_from_b`.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            -c * self.x - s * self.y,
            s * self.x - c * self.y,
            -self.theta,
        )
    }

    /// Maps a point of the child frame into the parent frame.
    pub fn transform_point(&self, p: Point2) -> Point2 {
        self.point_transform()(p)
    }

    /// [`Pose2::transform_point`] as a function, with the rotation's sine and cosine taken
    /// once: for mapping many points (each mapped exactly as `transform_point` maps it).
    pub fn point_transform(&self) -> impl Fn(Point2) -> Point2 + use<> {
        let (s, c) = self.theta.sin_cos();
        let (x, y) = (self.x, self.y);
        move |p| Point2::new(c * p.x - s * p.y + x, s * p.x + c * p.y + y)
    }

    /// The translation as a point.
    pub fn translation(&self) -> Point2 {
        Point2::new(self.x, self.y)
    }

    /// The motion that leads from `self` to `other`, expressed in `self`'s frame:
    /// `self.inverse() * other`. This is the odometry increment between two poses.
    pub fn delta_to(&self, other: &Pose2) -> Pose2 {
        self.inverse() * *other
    }

    /// The planar pose as a 3D isometry (rotation about z), at height `z`.
    pub fn to_isometry3(&self, z: f64) -> Isometry3 {
        Isometry3::new(
            nalgebra::Vector3::new(self.x, self.y, z),
            nalgebra::Vector3::new(0.0, 0.0, self.theta),
        )
    }

    /// Linear interpolation of translation and shortest-arc interpolation of heading;
    /// `t = 0` gives `self`, `t = 1` gives `other`.
    pub fn interpolate(&self, other: &Pose2, t: f64) -> Pose2 {
        let dtheta = normalize_angle(other.theta - self.theta);
        Pose2::new(
            self.x + t * (other.x - self.x),
            self.y + t * (other.y - self.y),
            self.theta + t * dtheta,
        )
    }
}

impl Mul for Pose2 {
    type Output = Pose2;

    fn mul(self, rhs: Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            self.x + c * rhs.x - s * rhs.y,
            self.y + s * rhs.x + c * rhs.y,
            self.theta + rhs.theta,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angle_diff;
    use proptest::prelude::*;

    fn pose() -> impl Strategy<Value = Pose2> {
        (-50.0..50.0f64, -50.0..50.0f64, -10.0..10.0f64).prop_map(|(x, y, t)| Pose2::new(x, y, t))
    }

    fn close(a: &Pose2, b: &Pose2) -> bool {
        (a.x - b.x).abs() < 1e-9
            && (a.y - b.y).abs() < 1e-9
            && angle_diff(a.theta, b.theta).abs() < 1e-9
    }

    proptest! {
        #[test]
        fn compose_with_inverse_is_identity(p in pose()) {
            prop_assert!(close(&(p * p.inverse()), &Pose2::IDENTITY));
            prop_assert!(close(&(p.inverse() * p), &Pose2::IDENTITY));
        }

        #[test]
        fn composition_is_associative(a in pose(), b in pose(), c in pose()) {
            prop_assert!(close(&((a * b) * c), &(a * (b * c))));
        }

        #[test]
        fn composition_matches_point_transform(a in pose(), b in pose(), x in -5.0..5.0f64, y in -5.0..5.0f64) {
            let p = Point2::new(x, y);
            let via_chain = a.transform_point(b.transform_point(p));
            let via_product = (a * b).transform_point(p);
            prop_assert!((via_chain - via_product).norm() < 1e-9);
        }

        #[test]
        fn delta_recovers_target(a in pose(), b in pose()) {
            prop_assert!(close(&(a * a.delta_to(&b)), &b));
        }

        #[test]
        fn isometry3_agrees_with_pose2(a in pose(), x in -5.0..5.0f64, y in -5.0..5.0f64) {
            let p2 = a.transform_point(Point2::new(x, y));
            let p3 = a.to_isometry3(0.0) * nalgebra::Point3::new(x, y, 0.0);
            prop_assert!((p2.x - p3.x).abs() < 1e-9 && (p2.y - p3.y).abs() < 1e-9);
        }
    }

    #[test]
    fn interpolation_takes_the_short_arc() {
        let a = Pose2::new(0.0, 0.0, 3.0);
        let b = Pose2::new(2.0, 0.0, -3.0);
        let mid = a.interpolate(&b, 0.5);
        assert!((mid.x - 1.0).abs() < 1e-12);
        assert!(angle_diff(mid.theta, std::f64::consts::PI).abs() < 1e-9);
    }
}
