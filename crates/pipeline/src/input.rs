//! What the pipeline takes: a run's values, loaded by the caller.

use hybridmap_geometry::Point3;
use hybridmap_slam::RangeScan;

/// A recorded run, loaded: the planar scans and the scan stops.
#[derive(Debug, Clone)]
pub struct RunInput {
    /// The planar scans (front and rear) in log order, each with its odometry pose.
    pub scans: Vec<RangeScan>,
    /// The scan stops in order.
    pub stops: Vec<StopInput>,
    /// Where the rotating 3D scanner's center sits in the robot frame (origin on the floor
    /// under the robot's center, REP-103), metres: `robot_from_scanner` applied to the
    /// scanner's origin.
    pub scanner_in_robot_m: Point3,
}

/// One scan stop: when it was taken and its 3D points.
#[derive(Debug, Clone)]
pub struct StopInput {
    /// The stop's index in the run.
    pub index: usize,
    /// When its first sweep started, seconds on the log's clock.
    pub timestamp_s: f64,
    /// Its points in the robot frame.
    pub points_in_robot: Vec<[f32; 3]>,
}
