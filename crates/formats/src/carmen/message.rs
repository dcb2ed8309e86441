//! The messages of a CARMEN log and the log they make up.

use crate::FormatError;
use hybridmap_geometry::Pose2;
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// How to treat malformed lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ParseMode {
    /// The first malformed line is an error.
    #[default]
    Strict,
    /// Malformed lines are skipped and recorded in [`CarmenLog::warnings`].
    Lenient,
}

/// A parsed CARMEN log.
#[derive(Debug, Default)]
pub struct CarmenLog {
    /// The supported messages, in file order.
    pub messages: Vec<Message>,
    /// Lines skipped as malformed in [`ParseMode::Lenient`] (empty in strict mode).
    pub warnings: Vec<FormatError>,
    /// Lines of message types this reader does not know, skipped.
    pub skipped_unknown: usize,
}

impl CarmenLog {
    /// The laser scans (every kind), in file order.
    pub fn lasers(&self) -> impl Iterator<Item = &LaserScan> + '_ {
        self.messages.iter().filter_map(|m| match m {
            Message::Laser(l) => Some(l),
            _ => None,
        })
    }

    /// The odometry messages, in file order.
    pub fn odometry(&self) -> impl Iterator<Item = &Odometry> + '_ {
        self.messages.iter().filter_map(|m| match m {
            Message::Odometry(o) => Some(o),
            _ => None,
        })
    }

    /// The `PARAM` lines as a map (a later line overrides an earlier one of the same name).
    pub fn params(&self) -> BTreeMap<String, String> {
        self.messages
            .iter()
            .filter_map(|m| match m {
                Message::Param { name, value } => Some((name.clone(), value.clone())),
                _ => None,
            })
            .collect()
    }
}

/// One supported log message.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    /// An `ODOM` line.
    Odometry(Odometry),
    /// A `FLASER`, `RLASER`, `ROBOTLASERn` or `RAWLASERn` line.
    Laser(LaserScan),
    /// A `PARAM name value` line.
    Param {
        /// Parameter name.
        name: String,
        /// Parameter value (one token).
        value: String,
    },
}

/// An `ODOM` message: the robot's odometry pose and velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    /// Odometry pose of the robot.
    pub pose: Pose2,
    /// Translational velocity, m/s.
    pub tv_m_s: f64,
    /// Rotational velocity, rad/s.
    pub rv_rad_s: f64,
    /// Acceleration, m/s².
    pub accel_m_s2: f64,
    /// IPC timestamp, seconds.
    pub timestamp_s: f64,
    /// IPC host name (`""` if the line has none).
    pub host: String,
    /// Logger timestamp, seconds (the IPC timestamp if the line has none).
    pub logger_timestamp_s: f64,
    /// Line of the log the message was read from (1-based; 0 if not read from a file).
    pub line: usize,
}

/// Which laser message a scan came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LaserKind {
    /// `FLASER`: the front laser, old format.
    Front,
    /// `RLASER`: the rear laser, old format.
    Rear,
    /// `ROBOTLASERn`: a laser with the laser's and robot's poses.
    Robot {
        /// The `n` of `ROBOTLASERn`.
        laser_id: u32,
    },
    /// `RAWLASERn`: a laser without poses.
    Raw {
        /// The `n` of `RAWLASERn`.
        laser_id: u32,
    },
}

/// One laser scan.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserScan {
    /// Message type.
    pub kind: LaserKind,
    /// Angle of the first beam in the laser frame, radians.
    pub start_angle_rad: f64,
    /// Angle between consecutive beams, radians.
    pub angle_increment_rad: f64,
    /// Maximum range of the sensor, metres (`None` for the old format, which has none).
    pub max_range_m: Option<f64>,
    /// Ranges, metres, one per beam; NaN, infinite or negative values are kept as read.
    pub ranges_m: Vec<f32>,
    /// Remission (intensity) values; empty if the message has none.
    pub remissions: Vec<f32>,
    /// Pose of the laser in the odometry frame (`x y theta` of FLASER, `laser_pose_*`).
    pub laser_pose: Option<Pose2>,
    /// Pose of the robot in the odometry frame (`odom_*` of FLASER, `robot_pose_*`).
    pub robot_pose: Option<Pose2>,
    /// IPC timestamp, seconds.
    pub timestamp_s: f64,
    /// IPC host name (`""` if the line has none).
    pub host: String,
    /// Logger timestamp, seconds (the IPC timestamp if the line has none).
    pub logger_timestamp_s: f64,
    /// Line of the log the message was read from (1-based; 0 if not read from a file).
    pub line: usize,
}

impl LaserScan {
    /// Angle of beam `i` in the laser frame: `start_angle_rad + i * angle_increment_rad`.
    pub fn beam_angle_rad(&self, i: usize) -> f64 {
        self.start_angle_rad + i as f64 * self.angle_increment_rad
    }
}

/// The beam increment of an old-format (`FLASER`/`RLASER`) scan of `n` beams over 180 degrees.
pub fn old_format_increment(n: usize) -> f64 {
    if n <= 1 {
        0.0
    } else if n % 2 == 1 {
        PI / (n - 1) as f64
    } else {
        PI / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::old_format_increment;
    use std::f64::consts::PI;

    #[test]
    fn old_format_increments() {
        assert!((old_format_increment(180) - PI / 180.0).abs() < 1e-15);
        assert!((old_format_increment(181) - PI / 180.0).abs() < 1e-15);
        assert!((old_format_increment(360) - PI / 360.0).abs() < 1e-15);
        assert!((old_format_increment(361) - PI / 360.0).abs() < 1e-15);
        assert!((old_format_increment(721) - PI / 720.0).abs() < 1e-15);
        assert_eq!(old_format_increment(1), 0.0);
        assert_eq!(old_format_increment(0), 0.0);
    }
}
