//! Where each scan stop was, in the map frame: the SLAM trajectory at the stop's time.

use hybridmap_geometry::{Pose2, angle_diff};

/// The pose of `trajectory` (`(timestamp, map_from_robot)`, sorted by time) at time `t`,
/// interpolated between the two poses around it; the first or last pose outside its span.
/// `None` for an empty trajectory.
pub fn pose_at(trajectory: &[(f64, Pose2)], t: f64) -> Option<Pose2> {
    let (first, last) = (trajectory.first()?, trajectory.last()?);
    if t <= first.0 {
        return Some(first.1);
    }
    if t >= last.0 {
        return Some(last.1);
    }
    let k = trajectory.partition_point(|(s, _)| *s <= t);
    if k == 0 || k >= trajectory.len() {
        // Not a number, or a trajectory out of order: the nearest end.
        return Some(first.1);
    }
    let ((t0, a), (t1, b)) = (trajectory[k - 1], trajectory[k]);
    let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    Some(Pose2::new(
        a.x + f * (b.x - a.x),
        a.y + f * (b.y - a.y),
        a.theta + f * angle_diff(b.theta, a.theta),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_inside_and_clamps_outside() {
        let path = [
            (1.0, Pose2::new(0.0, 0.0, 3.0)),
            (2.0, Pose2::new(2.0, 4.0, -3.0)),
        ];
        let p = pose_at(&path, 1.5).expect("a pose");
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 2.0).abs() < 1e-12);
        // The short way round through pi.
        assert!(angle_diff(p.theta, std::f64::consts::PI).abs() < 1e-9);
        assert_eq!(pose_at(&path, 0.0), Some(path[0].1));
        assert_eq!(pose_at(&path, 9.0), Some(path[1].1));
        assert_eq!(pose_at(&[], 1.0), None);
        assert_eq!(pose_at(&path, f64::NAN), Some(path[0].1));
    }
}
