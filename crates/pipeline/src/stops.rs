//! The scan stops in the map frame: each stop's pose is the SLAM path at its time, and its
//! cloud, taken in the robot frame, is moved by that pose.

use crate::input::StopInput;
use hybridmap_fusion::pose_at;
use hybridmap_geometry::{Isometry3, Point3, Pose2, Vector3};
use hybridmap_planes::{PlaneMap, ScanSet};
use rayon::prelude::*;

/// One scan stop, placed in the map frame.
pub struct PlacedStop {
    /// Its index in the run.
    pub index: usize,
    /// When its first sweep started, seconds.
    pub timestamp_s: f64,
    /// `map_from_robot` from the SLAM trajectory.
    pub pose: Pose2,
    /// Where the rotating scanner was, map frame.
    pub sensor: Point3,
    /// Its points in the map frame.
    pub set: ScanSet,
}

/// One scan stop, placed and with its planes.
pub struct Stop {
    /// Its index in the run.
    pub index: usize,
    /// When its first sweep started, seconds.
    pub timestamp_s: f64,
    /// `map_from_robot` from the SLAM trajectory.
    pub pose: Pose2,
    /// Where the rotating scanner was, map frame.
    pub sensor: Point3,
    /// Its points in the map frame.
    pub set: ScanSet,
    /// Its planes, map frame.
    pub planes: PlaneMap,
}

impl PlacedStop {
    /// The stop with its planes.
    pub fn with_planes(self, planes: PlaneMap) -> Stop {
        Stop {
            index: self.index,
            timestamp_s: self.timestamp_s,
            pose: self.pose,
            sensor: self.sensor,
            set: self.set,
            planes,
        }
    }
}

/// Places every stop on `trajectory` (`(timestamp, map_from_robot)`): its pose at its time,
/// its points moved into the map frame (in place), and the scanner at `scanner_in_robot_m`
/// on the robot. `None` when the trajectory is empty.
pub fn place_stops(
    stops: Vec<StopInput>,
    trajectory: &[(f64, Pose2)],
    scanner_in_robot_m: Point3,
) -> Option<Vec<PlacedStop>> {
    stops
        .into_par_iter()
        .map(|stop| {
            let pose = pose_at(trajectory, stop.timestamp_s)?;
            let map_from_robot = pose.to_isometry3(0.0);
            let sensor = map_from_robot * scanner_in_robot_m;
            let points = transformed(stop.points_in_robot, &map_from_robot);
            Some(PlacedStop {
                index: stop.index,
                timestamp_s: stop.timestamp_s,
                pose,
                sensor,
                set: ScanSet::single(points, sensor, Some(Vector3::z())),
            })
        })
        .collect()
}

/// The points moved by `pose` (`target_from_cloud`), in place and in parallel: a moved copy
/// would be fresh memory as large as the cloud. The identity leaves them as they are.
pub fn transformed(mut points: Vec<[f32; 3]>, pose: &Isometry3) -> Vec<[f32; 3]> {
    if *pose != Isometry3::identity() {
        points.par_iter_mut().for_each(|p| *p = moved(p, pose));
    }
    points
}

/// A point moved by `pose`, through `f64`.
fn moved(p: &[f32; 3], pose: &Isometry3) -> [f32; 3] {
    let q = pose * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
    [q.x as f32, q.y as f32, q.z as f32]
}
