//! Writing CARMEN logs: each message formatted as the line that reads back as it.

use super::message::{CarmenLog, LaserKind, Message};
use crate::FormatError;
use crate::atomic::write_atomically;
use flate2::write::GzEncoder;
use hybridmap_geometry::Pose2;
use std::io::{self, Write};
use std::path::Path;

/// A host name as one token: whitespace becomes `_`, empty becomes `nohost`.
fn host_token(host: &str) -> String {
    if host.is_empty() {
        "nohost".to_string()
    } else {
        host.chars()
            .map(|c| if c.is_whitespace() { '_' } else { c })
            .collect()
    }
}

fn push_f32s(out: &mut String, values: &[f32]) {
    use std::fmt::Write as _;
    for v in values {
        // Shortest text that reads back as the same f32 (`NaN`/`inf` for non-finite).
        let _ = write!(out, " {v}");
    }
}

fn push_pose(out: &mut String, p: Option<&Pose2>) {
    use std::fmt::Write as _;
    let p = p.copied().unwrap_or_default();
    let _ = write!(out, " {:.6} {:.6} {:.6}", p.x, p.y, p.theta);
}

fn push_stamps(out: &mut String, stamp: f64, host: &str, logger: f64) {
    use std::fmt::Write as _;
    let _ = write!(out, " {stamp:.6}");
    // Without a host, and with the logger stamp equal to the IPC stamp, both are left out:
    // the reader's defaults reproduce them exactly.
    if !host.is_empty() || format!("{stamp:.6}") != format!("{logger:.6}") {
        let _ = write!(out, " {} {logger:.6}", host_token(host));
    }
}

/// Formats a message as a log line (without the newline) that [`parse_log`] reads back as
/// the same message: poses and stamps with 6 decimals, ranges and remissions in their
/// shortest exact form.
///
/// `FLASER`/`RLASER` scans are written in the old format (which has no start angle,
/// increment or maximum range: those are implied by the beam count, and missing poses are
/// written as zeros). Robot scans are written as `ROBOTLASERn` and raw ones as `RAWLASERn`
/// with `laser_type`, `accuracy`, `remission_mode`, velocities, safety distances and
/// `turn_axis` set to 0, `field_of_view = (n - 1) * increment` and a missing maximum range
/// as 0. An empty host is left out together with the logger stamp when that equals the IPC
/// stamp (else written as `nohost`); whitespace in hosts and parameter values becomes `_`,
/// an empty parameter name or value `-`.
///
/// [`parse_log`]: super::parse_log
pub fn format_message(message: &Message) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    match message {
        Message::Odometry(o) => {
            out.push_str("ODOM");
            push_pose(&mut out, Some(&o.pose));
            let _ = write!(
                out,
                " {:.6} {:.6} {:.6}",
                o.tv_m_s, o.rv_rad_s, o.accel_m_s2
            );
            push_stamps(&mut out, o.timestamp_s, &o.host, o.logger_timestamp_s);
        }
        Message::Laser(l) => {
            let n = l.ranges_m.len();
            match l.kind {
                LaserKind::Front | LaserKind::Rear => {
                    out.push_str(if l.kind == LaserKind::Front {
                        "FLASER"
                    } else {
                        "RLASER"
                    });
                    let _ = write!(out, " {n}");
                    push_f32s(&mut out, &l.ranges_m);
                    push_pose(&mut out, l.laser_pose.as_ref());
                    push_pose(&mut out, l.robot_pose.as_ref());
                }
                LaserKind::Robot { laser_id } | LaserKind::Raw { laser_id } => {
                    let robot = matches!(l.kind, LaserKind::Robot { .. });
                    let fov = if n > 1 {
                        (n - 1) as f64 * l.angle_increment_rad
                    } else {
                        0.0
                    };
                    let _ = write!(
                        out,
                        "{}{laser_id} 0 {} {} {} {} 0 0 {n}",
                        if robot { "ROBOTLASER" } else { "RAWLASER" },
                        l.start_angle_rad,
                        fov,
                        l.angle_increment_rad,
                        l.max_range_m.unwrap_or(0.0),
                    );
                    push_f32s(&mut out, &l.ranges_m);
                    let _ = write!(out, " {}", l.remissions.len());
                    push_f32s(&mut out, &l.remissions);
                    if robot {
                        push_pose(&mut out, l.laser_pose.as_ref());
                        push_pose(&mut out, l.robot_pose.as_ref());
                        out.push_str(" 0 0 0 0 0");
                    }
                }
            }
            push_stamps(&mut out, l.timestamp_s, &l.host, l.logger_timestamp_s);
        }
        Message::Param { name, value } => {
            let clean = |s: &str| -> String {
                if s.is_empty() {
                    "-".to_string()
                } else {
                    s.chars()
                        .map(|c| if c.is_whitespace() { '_' } else { c })
                        .collect()
                }
            };
            let _ = write!(
                out,
                "PARAM {} {} 0.000000 nohost 0.000000",
                clean(name),
                clean(value)
            );
        }
    }
    out
}

/// Writes a log atomically, one [`format_message`] line per message. A path ending in `.gz`
/// is written gzip-compressed.
pub fn write_log(path: &Path, log: &CarmenLog) -> Result<(), FormatError> {
    let gz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    write_atomically(path, |w| {
        if gz {
            let mut enc = GzEncoder::new(w, flate2::Compression::default());
            write_lines(&mut enc, log)?;
            enc.finish()?;
            Ok(())
        } else {
            write_lines(w, log)
        }
    })
}

fn write_lines(w: &mut dyn Write, log: &CarmenLog) -> io::Result<()> {
    writeln!(w, "# CARMEN log written by hybridmap")?;
    for m in &log.messages {
        w.write_all(format_message(m).as_bytes())?;
        w.write_all(b"\n")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{ODOM, flaser, parse};
    use super::{format_message, write_log};
    use crate::FormatError;
    use crate::carmen::{
        CarmenLog, LaserKind, LaserScan, Message, ParseMode, old_format_increment, parse_message,
        read_log,
    };
    use hybridmap_geometry::Pose2;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_2;
    use std::path::Path;

    fn without_lines(log: &CarmenLog) -> Vec<Message> {
        log.messages
            .iter()
            .cloned()
            .map(|mut m| {
                match &mut m {
                    Message::Odometry(o) => o.line = 0,
                    Message::Laser(l) => l.line = 0,
                    Message::Param { .. } => {}
                }
                m
            })
            .collect()
    }

    fn same_messages(a: &[Message], b: &[Message]) -> bool {
        // NaN ranges compare by bits.
        format!("{a:?}") == format!("{b:?}")
    }

    #[test]
    fn write_and_read_back() -> Result<(), FormatError> {
        let text = format!(
            "{ODOM}\n{}\nRLASER 3 1 nan -inf 0 0 0 0 0 0 5.0\n\
             ROBOTLASER2 0 -1.25 3.1416 0.0174533 81.9 0.01 0 3 1 2 -3 2 100 200 0.1 0.2 0.3 1 2 3 0.5 0.1 1 0.5 0.2 7.5 host 7.6\n\
             RAWLASER4 1 -2 4 0.01 30 0.01 1 2 1.5 2.5 0 8.0 h2 8.5\nPARAM a b 0 h 0\nODOM 1 2 3 0 0 0 5.5 nohost 6.5\n",
            flaser(180)
        );
        let log = parse(&text, ParseMode::Strict)?;
        let dir = tempfile::tempdir().map_err(|e| FormatError::io(Path::new("tmp"), e))?;
        for name in ["out.clf", "out.clf.gz"] {
            let path = dir.path().join(name);
            write_log(&path, &log)?;
            let back = read_log(&path, ParseMode::Strict)?;
            assert!(
                same_messages(&without_lines(&log), &without_lines(&back)),
                "{name}"
            );
        }
        for m in &log.messages {
            let line = format_message(m);
            let again = parse_message(&line)
                .ok()
                .flatten()
                .map(|m| format_message(&m));
            assert_eq!(again.as_deref(), Some(line.as_str()));
        }
        Ok(())
    }

    proptest! {
        #[test]
        fn formatted_scans_parse_back(
            ranges in proptest::collection::vec(any::<f32>(), 0..400),
            pose in proptest::array::uniform6(-1000i64..1000),
            stamp in 0u64..10_000_000_000,
            kind in 0u32..4,
            host in "[a-z]{0,6}",
        ) {
            // Values written with 6 decimals read back exactly when they are the nearest doubles
            // to decimals of at most 6 places.
            let p = |a: i64, b: i64, c: i64| Pose2::new(a as f64 / 1e3, b as f64 / 1e3, c as f64 / 1e3);
            // An empty host is only exact with equal stamps (else it is written as `nohost`).
            let logger = if host.is_empty() { stamp } else { stamp + 250_000 } as f64 / 1e6;
            let stamp = stamp as f64 / 1e6;
            let kind = [LaserKind::Front, LaserKind::Rear, LaserKind::Robot { laser_id: 1 }, LaserKind::Raw { laser_id: 3 }][kind as usize];
            let n = ranges.len();
            let old = matches!(kind, LaserKind::Front | LaserKind::Rear);
            let scan = LaserScan {
                kind,
                start_angle_rad: if old { -FRAC_PI_2 } else { -2.0 },
                angle_increment_rad: if old { old_format_increment(n) } else { 0.01 },
                max_range_m: if old { None } else { Some(30.0) },
                remissions: if old { Vec::new() } else { ranges.iter().rev().copied().collect() },
                ranges_m: ranges,
                laser_pose: if matches!(kind, LaserKind::Raw { .. }) { None } else { Some(p(pose[0], pose[1], pose[2])) },
                robot_pose: if matches!(kind, LaserKind::Raw { .. }) { None } else { Some(p(pose[3], pose[4], pose[5])) },
                timestamp_s: stamp,
                host,
                logger_timestamp_s: logger,
                line: 0,
            };
            let m = Message::Laser(scan);
            let back = parse_message(&format_message(&m)).map_err(TestCaseError::fail)?;
            prop_assert!(back.as_ref().is_some_and(|b| same_messages(std::slice::from_ref(&m), std::slice::from_ref(b))));
        }
    }
}
