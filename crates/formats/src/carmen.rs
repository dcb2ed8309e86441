//! CARMEN robot logs (`.clf`, `.log`, optionally gzip-compressed): one message per line.
//!
//! Supported messages (others are skipped and counted in [`CarmenLog::skipped_unknown`]):
//!
//! * `ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp`
//! * `FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_timestamp`
//!   (and `RLASER` for the rear laser): the old laser format. `x y theta` is the laser's pose,
//!   `odom_*` the robot's. The scan covers 180 degrees from `-pi/2`: the increment is
//!   `pi / (n - 1)` for an odd `n` (181, 361, 721 beams: 1, 0.5, 0.25 degrees, the last beam
//!   at `+pi/2`) and `pi / n` for an even `n` (180 beams as in the Intel lab log: 1 degree,
//!   the last beam one increment short of `+pi/2`).
//! * `ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range accuracy
//!   remission_mode num_readings r.. num_remissions rem.. laser_pose_x laser_pose_y
//!   laser_pose_theta robot_pose_x robot_pose_y robot_pose_theta laser_tv laser_rv
//!   forward_safety_dist side_safety_dist turn_axis ipc_timestamp ipc_hostname logger_timestamp`
//!   (also `ROBOTLASER2`..`4`): kind [`LaserKind::Robot`].
//! * `RAWLASER1`..`4 laser_type start_angle field_of_view angular_resolution maximum_range
//!   accuracy remission_mode num_readings r.. num_remissions rem.. ipc_timestamp ipc_hostname
//!   logger_timestamp`: kind [`LaserKind::Raw`], no poses.
//! * `PARAM name value [ipc_timestamp ipc_hostname logger_timestamp]`.
//!
//! Lines need at least the tokens through `ipc_timestamp`; a missing host reads as `""` and
//! a missing logger timestamp as the IPC timestamp; extra trailing tokens are ignored.
//! Non-numeric counts, poses or stamps, non-finite poses or stamps and too few tokens are
//! errors. Range and remission values only need to be numbers: NaN, infinite and negative
//! ranges are kept (consumers drop them). Blank lines and `#` comments are skipped; bytes
//! that are not UTF-8 are replaced, never a crash.
//!
//! Poses are also screened by physical motion ([`ReadOptions`], `screen.rs`): a message whose
//! laser or odometry pose moves faster than the [`MotionLimits`](crate::motion_limits) from
//! the poses around it (a digit lost to a corrupt byte moves the robot thousands of
//! kilometres) is skipped with a warning naming its line, like a malformed line; a log that
//! loses more than `max_skipped_share` of its lines so is an error.

mod message;
mod parse;
mod screen;
#[cfg(test)]
mod test_support;
mod writer;

pub use message::{
    CarmenLog, LaserKind, LaserScan, Message, Odometry, ParseMode, old_format_increment,
};
pub use parse::{parse_log, parse_message, read_log};
pub use screen::ReadOptions;
pub use writer::{format_message, write_log};
