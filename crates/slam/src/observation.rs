//! What the filter consumes: range scans with their odometry, turned into beams in the robot frame.

use hybridmap_geometry::{Point2, Pose2};

/// One planar laser scan as logged, independent of the log format.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeScan {
    /// Time of the scan, seconds.
    pub timestamp_s: f64,
    /// The odometry pose of the robot at the scan, `odom_from_robot`.
    pub odom_pose: Pose2,
    /// Where the laser sits on the robot.
    pub robot_from_laser: Pose2,
    /// Angle of the first beam in the laser frame, radians.
    pub start_angle_rad: f64,
    /// Angle between beams, radians.
    pub angle_increment_rad: f64,
    /// The sensor's maximum range; readings at or beyond it carry no hit.
    pub max_range_m: Option<f64>,
    /// Ranges, metres; NaN, infinite, negative and max-range readings are ignored.
    pub ranges_m: Vec<f32>,
    /// Whether this is a scan of the main (front) laser: the output trajectory has one pose
    /// for each of them.
    pub primary: bool,
}

/// Beams of one or more scans in one robot frame: laser origin and end point, metres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScanPoints {
    /// Laser origins, one per beam.
    pub origins: Vec<Point2>,
    /// Beam end points.
    pub ends: Vec<Point2>,
}

impl ScanPoints {
    /// Number of beams.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// Whether there are no beams.
    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// Every `step`-th beam, from the first.
    pub fn every(&self, step: usize) -> ScanPoints {
        let step = step.max(1);
        ScanPoints {
            origins: self.origins.iter().step_by(step).copied().collect(),
            ends: self.ends.iter().step_by(step).copied().collect(),
        }
    }
}

/// What one filter update sees: all beams for the map, and a subset for matching.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observation {
    /// Every valid beam, in the robot frame of the update.
    pub beams: ScanPoints,
    /// Every n-th valid beam, about `match_beams` of them, for matching and weighting.
    pub matched: ScanPoints,
}

/// The usable beams of a scan, in the frame `frame_from_robot * robot`.
pub fn beams_of(scan: &RangeScan, frame_from_robot: &Pose2, max_range_m: f64) -> ScanPoints {
    let frame_from_laser = *frame_from_robot * scan.robot_from_laser;
    let origin = frame_from_laser.translation();
    let sensor_max = scan.max_range_m.unwrap_or(f64::INFINITY);
    let limit = max_range_m.min(sensor_max - 1e-3);
    let mut out = ScanPoints::default();
    for (i, &r) in scan.ranges_m.iter().enumerate() {
        let r = r as f64;
        if !r.is_finite() || r < 0.05 || r >= limit {
            continue;
        }
        let a = scan.start_angle_rad + i as f64 * scan.angle_increment_rad;
        let end = frame_from_laser.transform_point(Point2::new(r * a.cos(), r * a.sin()));
        // A non-finite beam angle or laser pose draws nowhere.
        if !(end.x.is_finite() && end.y.is_finite() && origin.x.is_finite() && origin.y.is_finite())
        {
            continue;
        }
        out.origins.push(origin);
        out.ends.push(end);
    }
    out
}

impl Observation {
    /// Combines scans into the robot frame of `reference`: each scan's beams are moved by the
    /// odometry between its time and the reference's.
    pub fn combine(
        reference: &RangeScan,
        others: &[&RangeScan],
        max_range_m: f64,
        match_beams: usize,
    ) -> Observation {
        let mut beams = beams_of(reference, &Pose2::IDENTITY, max_range_m);
        for s in others {
            let reference_from_robot = reference.odom_pose.delta_to(&s.odom_pose);
            let more = beams_of(s, &reference_from_robot, max_range_m);
            beams.origins.extend(more.origins);
            beams.ends.extend(more.ends);
        }
        let step = (beams.len() as f64 / match_beams.max(1) as f64)
            .round()
            .max(1.0) as usize;
        let matched = beams.every(step);
        Observation { beams, matched }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(ranges: Vec<f32>) -> RangeScan {
        RangeScan {
            timestamp_s: 0.0,
            odom_pose: Pose2::IDENTITY,
            robot_from_laser: Pose2::new(0.2, 0.0, 0.0),
            start_angle_rad: -std::f64::consts::FRAC_PI_2,
            angle_increment_rad: std::f64::consts::FRAC_PI_2,
            max_range_m: Some(30.0),
            ranges_m: ranges,
            primary: true,
        }
    }

    #[test]
    fn invalid_and_max_range_readings_are_dropped() {
        let s = scan(vec![f32::NAN, 2.0, -1.0, 30.0, f32::INFINITY]);
        let b = beams_of(&s, &Pose2::IDENTITY, 20.0);
        assert_eq!(b.len(), 1);
        assert!((b.ends[0] - Point2::new(2.2, 0.0)).norm() < 1e-9);
        assert!((b.origins[0] - Point2::new(0.2, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn a_later_scan_is_moved_into_the_reference_frame() {
        let a = scan(vec![1.0, 1.0, 1.0]);
        let mut b = scan(vec![1.0, 1.0, 1.0]);
        b.odom_pose = Pose2::new(0.5, 0.0, 0.0);
        let o = Observation::combine(&a, &[&b], 20.0, 3);
        assert_eq!(o.beams.len(), 6);
        assert_eq!(o.matched.len(), 3);
        assert!((o.beams.ends[4] - Point2::new(1.7, 0.0)).norm() < 1e-9);
    }
}
