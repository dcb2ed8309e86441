//! From a CARMEN log to the range scans the SLAM filter consumes.

use hybridmap_formats::carmen::{CarmenLog, LaserKind, LaserScan};
use hybridmap_geometry::Pose2;
use hybridmap_slam::RangeScan;

/// The scans of a log, and what could not be used.
#[derive(Debug, Default)]
pub struct LaserLog {
    /// Usable scans in log order.
    pub scans: Vec<RangeScan>,
    /// The log line of each of `scans`.
    pub lines: Vec<usize>,
    /// Scans skipped, with the reason, by log line.
    pub skipped: Vec<(usize, String)>,
}

/// A laser logged farther than this from the robot's origin is a corrupt pose, metres.
const MAX_LASER_OFFSET_M: f64 = 10.0;

/// The laser that gives the trajectory its poses: the front laser if the log has one, else
/// the first `ROBOTLASER`, else the first laser of any kind.
fn primary_kind(log: &CarmenLog) -> Option<LaserKind> {
    let kinds: Vec<LaserKind> = log.lasers().map(|l| l.kind).collect();
    if kinds.contains(&LaserKind::Front) {
        return Some(LaserKind::Front);
    }
    kinds
        .iter()
        .find(|k| matches!(k, LaserKind::Robot { .. }))
        .or(kinds.first())
        .copied()
}

/// The odometry pose at `t_s`, interpolated between the log's `ODOM` messages.
fn odometry_at(odom: &[(f64, Pose2)], t_s: f64) -> Option<Pose2> {
    let k = odom.partition_point(|(s, _)| *s <= t_s);
    match (k.checked_sub(1).map(|i| odom[i]), odom.get(k).copied()) {
        (Some((t0, p0)), Some((t1, p1))) if t1 > t0 => {
            Some(p0.interpolate(&p1, (t_s - t0) / (t1 - t0)))
        }
        (Some((t0, p0)), _) if (t_s - t0).abs() < 0.5 => Some(p0),
        (None, Some((t1, p1))) if (t1 - t_s).abs() < 0.5 => Some(p1),
        _ => None,
    }
}

/// Where a laser sits on the robot: from its logged poses, else from the log's `PARAM`s.
fn mount(scan: &LaserScan, params: &std::collections::BTreeMap<String, String>) -> Pose2 {
    if let (Some(laser), Some(robot)) = (scan.laser_pose, scan.robot_pose) {
        return robot.delta_to(&laser);
    }
    let prefix = match scan.kind {
        LaserKind::Front => "robot_frontlaser",
        LaserKind::Rear => "robot_rearlaser",
        _ => return Pose2::IDENTITY,
    };
    let get = |suffix: &str| {
        params
            .get(&format!("{prefix}_{suffix}"))
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    let default_theta = if scan.kind == LaserKind::Rear {
        std::f64::consts::PI
    } else {
        0.0
    };
    let theta = params
        .get(&format!("{prefix}_angular_offset"))
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(default_theta);
    Pose2::new(get("offset"), get("side_offset"), theta)
}

/// The range scans of a log: each with its odometry pose (logged with it, else interpolated
/// from `ODOM` messages) and its laser's mount.
pub fn range_scans(log: &CarmenLog) -> LaserLog {
    let mut out = LaserLog::default();
    let Some(primary) = primary_kind(log) else {
        return out;
    };
    let params = log.params();
    let mut odom: Vec<(f64, Pose2)> = log.odometry().map(|o| (o.timestamp_s, o.pose)).collect();
    odom.sort_by(|a, b| a.0.total_cmp(&b.0));
    for scan in log.lasers() {
        let Some(odom_pose) = scan
            .robot_pose
            .or_else(|| odometry_at(&odom, scan.timestamp_s))
        else {
            out.skipped
                .push((scan.line, "no odometry pose for this scan".into()));
            continue;
        };
        let robot_from_laser = mount(scan, &params);
        let offset_m = robot_from_laser.x.hypot(robot_from_laser.y);
        if !(offset_m <= MAX_LASER_OFFSET_M && robot_from_laser.theta.is_finite()) {
            out.skipped.push((
                scan.line,
                format!(
                    "the laser sits {offset_m:.1} m from the robot, more than the \
                     {MAX_LASER_OFFSET_M} m a laser may be mounted off its center"
                ),
            ));
            continue;
        }
        out.lines.push(scan.line);
        out.scans.push(RangeScan {
            timestamp_s: scan.timestamp_s,
            odom_pose,
            robot_from_laser,
            start_angle_rad: scan.start_angle_rad,
            angle_increment_rad: scan.angle_increment_rad,
            max_range_m: scan.max_range_m,
            ranges_m: scan.ranges_m.clone(),
            primary: scan.kind == primary,
        });
    }
    out
}
