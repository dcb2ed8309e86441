//! Geometry shared by every hybridmap stage: SE(2) poses, planes, 2D segments and polygons,
//! and the progress-reporting trait the long-running stages take.
//!
//! Frames follow REP-103: x forward, y left, z up; metres and radians. A transform that maps
//! coordinates of frame `b` into frame `a` is named `a_from_b`, so chains read right to left:
//! `world_from_sensor = world_from_robot * robot_from_sensor`.

mod angle;
mod distance_transform;
mod plane;
mod polygon;
mod pose2;
mod progress;
mod segment;

pub use angle::{angle_diff, normalize_angle};
pub use distance_transform::{
    disc_closing, squared_distance_transform, squared_distance_transform_capped,
};
pub use nalgebra;
pub use plane::Plane;
pub use polygon::{Polygon2, convex_hull};
pub use pose2::Pose2;
pub use progress::{NoProgress, Progress};
pub use segment::Segment2;

/// A 2D point in metres.
pub type Point2 = nalgebra::Point2<f64>;
/// A 3D point in metres.
pub type Point3 = nalgebra::Point3<f64>;
/// A 2D vector.
pub type Vector2 = nalgebra::Vector2<f64>;
/// A 3D vector.
pub type Vector3 = nalgebra::Vector3<f64>;
/// A rigid 3D transform (rotation and translation).
pub type Isometry3 = nalgebra::Isometry3<f64>;
