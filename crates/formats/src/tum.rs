//! TUM RGB-D trajectories: one pose per line, `timestamp tx ty tz qx qy qz qw`.
//!
//! Blank lines and lines starting with `#` are skipped. Every other line must have exactly
//! eight numbers, all finite, and a non-zero quaternion (which is normalized). A pose no
//! robot within the [`MotionLimits`] could reach from the one before is an error too.

use crate::FormatError;
use crate::atomic::write_atomically;
use crate::motion_limits::{MotionLimits, PoseSample, implausible_samples};
use hybridmap_geometry::nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use hybridmap_geometry::{Isometry3, Pose2};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

/// A timestamped 3D pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedPose {
    /// Timestamp, seconds.
    pub timestamp_s: f64,
    /// The pose (`world_from_body`).
    pub pose: Isometry3,
}

impl StampedPose {
    /// The planar part: x, y and the yaw (rotation about z) of the orientation.
    pub fn planar(&self) -> Pose2 {
        let t = self.pose.translation.vector;
        // Heading of the body's x axis projected onto the ground plane.
        let ax = self.pose.rotation * Vector3::x();
        let yaw = if ax.x.abs() < 1e-12 && ax.y.abs() < 1e-12 {
            self.pose.rotation.euler_angles().2
        } else {
            ax.y.atan2(ax.x)
        };
        Pose2::new(t.x, t.y, yaw)
    }

    /// A stamped pose from a planar pose, at height 0.
    pub fn from_planar(timestamp_s: f64, pose: Pose2) -> StampedPose {
        StampedPose {
            timestamp_s,
            pose: pose.to_isometry3(0.0),
        }
    }
}

/// Reads a TUM trajectory file whose motion stays within `limits`.
pub fn read_tum(path: &Path, limits: &MotionLimits) -> Result<Vec<StampedPose>, FormatError> {
    let file = File::open(path).map_err(|e| FormatError::io(path, e))?;
    parse_tum(BufReader::new(file), path, limits)
}

/// Parses a TUM trajectory from a reader; `name` is used in messages.
pub fn parse_tum(
    reader: impl BufRead,
    name: &Path,
    limits: &MotionLimits,
) -> Result<Vec<StampedPose>, FormatError> {
    limits
        .check()
        .map_err(|m| FormatError::invalid(name, crate::Location::None, m))?;
    let (poses, lines) = parse_lines(reader, name)?;
    let samples: Vec<PoseSample> = poses
        .iter()
        .map(|p| {
            let t = p.pose.translation.vector;
            let q = p.pose.rotation.quaternion();
            PoseSample {
                timestamp_s: p.timestamp_s,
                position_m: [t.x, t.y, t.z],
                orientation: [q.w, q.i, q.j, q.k],
            }
        })
        .collect();
    if let Some(bad) = implausible_samples(&samples, limits).first() {
        return Err(FormatError::at_line(
            name,
            lines[bad.index],
            format!(
                "pose {} (the limits are {} m/s and {:.2} rad/s)",
                bad.describe(|i| lines[i]),
                limits.max_speed_m_s,
                limits.max_turn_rate_rad_s
            ),
        ));
    }
    Ok(poses)
}

/// The poses of a TUM file and the line of each.
fn parse_lines(
    mut reader: impl BufRead,
    name: &Path,
) -> Result<(Vec<StampedPose>, Vec<usize>), FormatError> {
    let mut out = Vec::new();
    let mut lines = Vec::new();
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let n = reader
            .read_until(b'\n', &mut buf)
            .map_err(|e| FormatError::io(name, e))?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let text = String::from_utf8_lossy(&buf);
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let err = |m: String| FormatError::at_line(name, line_no, m);
        let mut v = [0.0f64; 8];
        let mut count = 0usize;
        for token in text.split_ascii_whitespace() {
            if count < 8 {
                let x = token.parse::<f64>().map_err(|_| {
                    err(format!(
                        "column {} `{}` is not a number",
                        count + 1,
                        token.chars().take(24).collect::<String>()
                    ))
                })?;
                if !x.is_finite() {
                    return Err(err(format!("column {} `{token}` is not finite", count + 1)));
                }
                v[count] = x;
            }
            count += 1;
        }
        if count != 8 {
            return Err(err(format!(
                "expected 8 columns (timestamp tx ty tz qx qy qz qw), found {count}"
            )));
        }
        let q = Quaternion::new(v[7], v[4], v[5], v[6]);
        if !(q.norm().is_finite() && q.norm() > 1e-12) {
            return Err(err("the quaternion is zero".into()));
        }
        lines.push(line_no);
        out.push(StampedPose {
            timestamp_s: v[0],
            pose: Isometry3::from_parts(
                Translation3::new(v[1], v[2], v[3]),
                UnitQuaternion::from_quaternion(q),
            ),
        });
    }
    Ok((out, lines))
}

/// Writes a TUM trajectory atomically: stamps with 9 decimals, translations with 6 and
/// quaternion components with 9 (as the TUM benchmark's own files).
pub fn write_tum(path: &Path, poses: &[StampedPose]) -> Result<(), FormatError> {
    write_atomically(path, |w| {
        writeln!(w, "# timestamp tx ty tz qx qy qz qw")?;
        for p in poses {
            let t = p.pose.translation.vector;
            let q = p.pose.rotation.quaternion();
            writeln!(
                w,
                "{:.9} {:.6} {:.6} {:.6} {:.9} {:.9} {:.9} {:.9}",
                p.timestamp_s, t.x, t.y, t.z, q.i, q.j, q.k, q.w
            )?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::angle_diff;
    use proptest::prelude::*;

    fn parse(text: &str) -> Result<Vec<StampedPose>, FormatError> {
        parse_tum(
            text.as_bytes(),
            Path::new("traj.tum"),
            &MotionLimits::default(),
        )
    }

    #[test]
    fn parses_and_skips_comments() -> Result<(), FormatError> {
        let poses = parse(
            "# timestamp tx ty tz qx qy qz qw\n\n1000.000000 0.600266 -0.032033 0 0 0 -0.176404537 0.984317753\n\
             1002 1 2 3 0 0 0 2\r\n",
        )?;
        assert_eq!(poses.len(), 2);
        let p = poses[0].planar();
        assert!((p.x - 0.600266).abs() < 1e-12 && (p.y + 0.032033).abs() < 1e-12);
        assert!((p.theta - 2.0 * (-0.176404537f64).atan2(0.984317753)).abs() < 1e-9);
        assert_eq!(
            poses[1].pose.translation.vector,
            Vector3::new(1.0, 2.0, 3.0)
        );
        assert!((poses[1].pose.rotation.angle()).abs() < 1e-12); // normalized identity
        assert!(parse("")?.is_empty());
        Ok(())
    }

    #[test]
    fn an_impossible_step_is_an_error_naming_both_lines() {
        let text = "0 0 0 0 0 0 0 1\n0.5 0.4 0 0 0 0 0 1\n1.0 23546269 0 0 0 0 0 1\n\
                    1.5 1.2 0 0 0 0 0 1\n2.0 1.6 0 0 0 0 0 1\n";
        let e = parse(text).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(
            e.contains("traj.tum line 3: pose moves 23546 km") && e.contains("from line 2"),
            "{e}"
        );
        let loose = MotionLimits {
            max_speed_m_s: 1e8,
            ..MotionLimits::default()
        };
        let poses = parse_tum(text.as_bytes(), Path::new("traj.tum"), &loose);
        assert_eq!(poses.map(|p| p.len()).unwrap_or(0), 5);
    }

    #[test]
    fn errors_name_the_line() {
        for (text, expected) in [
            (
                "# c\n1 2 3 4 5 6 7\n",
                "traj.tum line 2: expected 8 columns",
            ),
            (
                "1 2 3 4 5 6 7 8 9\n",
                "line 1: expected 8 columns (timestamp tx ty tz qx qy qz qw), found 9",
            ),
            ("1 2 x 4 5 6 7 8\n", "line 1: column 3 `x` is not a number"),
            ("1 2 3 4 0 0 0 0\n", "line 1: the quaternion is zero"),
            ("1 2 3 nan 0 0 0 1\n", "column 4 `nan` is not finite"),
        ] {
            let e = parse(text).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains(expected), "{text:?}: {e}");
        }
        let e = parse_tum(
            &b"1 2 \xff 4 5 6 7 8\n"[..],
            Path::new("t.tum"),
            &MotionLimits::default(),
        )
        .err()
        .map(|e| e.to_string());
        assert!(e.unwrap_or_default().starts_with("t.tum line 1: column 3"));
    }

    #[test]
    fn planar_of_tilted_pose() {
        let rot = UnitQuaternion::from_euler_angles(0.1, -0.2, 1.3);
        let p = StampedPose {
            timestamp_s: 0.0,
            pose: Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), rot),
        };
        assert!(angle_diff(p.planar().theta, 1.3).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn planar_round_trip(x in -100.0..100.0f64, y in -100.0..100.0f64, t in -3.1..3.1f64, s in 0.0..1e9f64) {
            let sp = StampedPose::from_planar(s, Pose2::new(x, y, t));
            let p = sp.planar();
            prop_assert!((p.x - x).abs() < 1e-12 && (p.y - y).abs() < 1e-12);
            prop_assert!(angle_diff(p.theta, t).abs() < 1e-12);
            prop_assert_eq!(sp.pose.translation.vector.z, 0.0);
        }

        #[test]
        fn write_read_round_trip(poses in proptest::collection::vec((0.0..1e6f64, -1e3..1e3f64, -1e3..1e3f64, -3.1..3.1f64), 0..50)) {
            let dir = tempfile::tempdir().map_err(|e| TestCaseError::fail(e.to_string()))?;
            let path = dir.path().join("t.tum");
            let poses: Vec<StampedPose> = poses.iter().map(|&(s, x, y, t)| StampedPose::from_planar(s, Pose2::new(x, y, t))).collect();
            write_tum(&path, &poses).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let loose = MotionLimits { max_speed_m_s: 1e12, max_turn_rate_rad_s: 1e12 };
            let back = read_tum(&path, &loose).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(back.len(), poses.len());
            for (a, b) in poses.iter().zip(&back) {
                prop_assert!((a.timestamp_s - b.timestamp_s).abs() < 1e-9);
                let (pa, pb) = (a.planar(), b.planar());
                prop_assert!((pa.x - pb.x).abs() < 1e-6 && (pa.y - pb.y).abs() < 1e-6);
                prop_assert!(angle_diff(pa.theta, pb.theta).abs() < 1e-8);
            }
        }

        #[test]
        fn garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let _ = parse_tum(&bytes[..], Path::new("g.tum"), &MotionLimits::default());
        }
    }
}
