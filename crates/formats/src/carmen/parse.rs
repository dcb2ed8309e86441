//! Reading CARMEN logs: lines split into tokens and parsed into messages.

use super::message::{
    CarmenLog, LaserKind, LaserScan, Message, Odometry, ParseMode, old_format_increment,
};
use super::screen::{ReadOptions, screen};
use crate::FormatError;
use flate2::read::MultiGzDecoder;
use hybridmap_geometry::Pose2;
use std::f64::consts::FRAC_PI_2;
use std::fs::File;
use std::io::{self, BufRead, BufReader};
use std::path::Path;

/// Reads a CARMEN log, plain or gzip-compressed (recognized by its magic bytes `1f 8b`,
/// whatever the extension). A corrupt gzip stream is an error in both modes. `options` is a
/// [`ParseMode`] or the whole [`ReadOptions`]: poses no robot could have logged are bad
/// lines like malformed ones.
pub fn read_log(path: &Path, options: impl Into<ReadOptions>) -> Result<CarmenLog, FormatError> {
    let options = options.into();
    let file = File::open(path).map_err(|e| FormatError::io(path, e))?;
    let mut reader = BufReader::with_capacity(1 << 16, file);
    let head = reader.fill_buf().map_err(|e| FormatError::io(path, e))?;
    if head.len() >= 2 && head[0] == 0x1f && head[1] == 0x8b {
        parse_log(
            BufReader::with_capacity(1 << 16, MultiGzDecoder::new(reader)),
            path,
            options,
        )
    } else {
        parse_log(reader, path, options)
    }
}

/// Parses a CARMEN log from a reader; `name` is used in messages.
pub fn parse_log(
    mut reader: impl BufRead,
    name: &Path,
    options: impl Into<ReadOptions>,
) -> Result<CarmenLog, FormatError> {
    let options = options.into();
    options
        .check()
        .map_err(|m| FormatError::invalid(name, crate::Location::None, m))?;
    let mode = options.mode;
    let mut log = CarmenLog::default();
    let mut message_lines = 0usize;
    let mut buf = Vec::with_capacity(4096);
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let n = reader.read_until(b'\n', &mut buf).map_err(|e| {
            FormatError::io(
                name,
                io::Error::new(e.kind(), format!("after line {line_no}: {e}")),
            )
        })?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let text = String::from_utf8_lossy(&buf);
        let parsed = parse_line(&text, line_no);
        if !matches!(parsed, Ok(Parsed::Skip)) {
            message_lines += 1;
        }
        match parsed {
            Ok(Parsed::Message(m)) => log.messages.push(m),
            Ok(Parsed::Skip) => {}
            Ok(Parsed::Unknown) => log.skipped_unknown += 1,
            Err(message) => {
                let err = FormatError::at_line(name, line_no, message);
                match mode {
                    ParseMode::Strict => return Err(err),
                    ParseMode::Lenient => log.warnings.push(err),
                }
            }
        }
    }
    screen(&mut log, name, &options, message_lines)?;
    Ok(log)
}

enum Parsed {
    Message(Message),
    Skip,
    Unknown,
}

/// Parses one line (without location); errors are messages like `FLASER: ...`.
pub fn parse_message(line: &str) -> Result<Option<Message>, String> {
    match parse_line(line, 0)? {
        Parsed::Message(m) => Ok(Some(m)),
        Parsed::Skip | Parsed::Unknown => Ok(None),
    }
}

struct Tokens<'a> {
    kind: &'a str,
    tokens: Vec<&'a str>,
    pos: usize,
}

impl<'a> Tokens<'a> {
    fn need(&self, more: usize, what: &str) -> Result<(), String> {
        let left = self.tokens.len() - self.pos;
        if left < more {
            Err(format!(
                "{}: expected {what}, found only {left} more tokens",
                self.kind
            ))
        } else {
            Ok(())
        }
    }

    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        let t = self
            .tokens
            .get(self.pos)
            .copied()
            .ok_or_else(|| format!("{}: line ends before {what}", self.kind))?;
        self.pos += 1;
        Ok(t)
    }

    fn finite(&mut self, what: &str) -> Result<f64, String> {
        let t = self.next(what)?;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(format!("{}: {what} `{t}` is not finite", self.kind)),
            Err(_) => Err(format!(
                "{}: {what} `{}` is not a number",
                self.kind,
                shorten(t)
            )),
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, String> {
        let t = self.next(what)?;
        t.parse::<f64>()
            .map_err(|_| format!("{}: {what} `{}` is not a number", self.kind, shorten(t)))
    }

    fn count(&mut self, what: &str) -> Result<usize, String> {
        let t = self.next(what)?;
        t.parse::<usize>().map_err(|_| {
            format!(
                "{}: {what} `{}` is not a non-negative integer",
                self.kind,
                shorten(t)
            )
        })
    }

    fn pose(&mut self, what: &str) -> Result<Pose2, String> {
        let x = self.finite(&format!("{what} x"))?;
        let y = self.finite(&format!("{what} y"))?;
        let theta = self.finite(&format!("{what} theta"))?;
        Ok(Pose2::new(x, y, theta))
    }

    fn values(&mut self, n: usize, what: &str) -> Result<Vec<f32>, String> {
        let left = self.tokens.len() - self.pos;
        if left < n {
            return Err(format!("{}: expected {n} {what}, found {left}", self.kind));
        }
        let mut out = Vec::with_capacity(n);
        for (i, t) in self.tokens[self.pos..self.pos + n].iter().enumerate() {
            let v = t.parse::<f32>().map_err(|_| {
                format!(
                    "{}: {what} value {} `{}` is not a number",
                    self.kind,
                    i + 1,
                    shorten(t)
                )
            })?;
            out.push(v);
        }
        self.pos += n;
        Ok(out)
    }

    /// `ipc_timestamp [host [logger_timestamp]]`.
    fn stamps(&mut self) -> Result<(f64, String, f64), String> {
        let ipc = self.finite("ipc_timestamp")?;
        let host = match self.tokens.get(self.pos) {
            Some(h) => {
                self.pos += 1;
                h.to_string()
            }
            None => String::new(),
        };
        let logger = if self.pos < self.tokens.len() {
            self.finite("logger_timestamp")?
        } else {
            ipc
        };
        Ok((ipc, host, logger))
    }
}

fn shorten(t: &str) -> String {
    if t.chars().count() > 24 {
        format!("{}...", t.chars().take(24).collect::<String>())
    } else {
        t.to_string()
    }
}

fn parse_line(line: &str, line_no: usize) -> Result<Parsed, String> {
    let trimmed = line.trim_start();
    if trimmed.is_empty() || trimmed.starts_with('#') {
        return Ok(Parsed::Skip);
    }
    let tokens: Vec<&str> = trimmed.split_ascii_whitespace().collect();
    let Some(&kind) = tokens.first() else {
        return Ok(Parsed::Skip);
    };
    let mut t = Tokens {
        kind,
        tokens,
        pos: 1,
    };
    let message = match kind {
        "ODOM" => parse_odometry(&mut t, line_no)?,
        "FLASER" | "RLASER" => parse_old_laser(&mut t, line_no)?,
        "PARAM" => {
            let name = t.next("the parameter name")?.to_string();
            let value = t.next("the parameter value")?.to_string();
            Message::Param { name, value }
        }
        _ => match parse_new_laser(&mut t, line_no)? {
            Some(message) => message,
            None => return Ok(Parsed::Unknown),
        },
    };
    Ok(Parsed::Message(message))
}

/// The rest of an `ODOM` line.
fn parse_odometry(t: &mut Tokens<'_>, line_no: usize) -> Result<Message, String> {
    t.need(7, "x y theta tv rv accel ipc_timestamp")?;
    let pose = t.pose("pose")?;
    let tv = t.finite("tv")?;
    let rv = t.finite("rv")?;
    let accel = t.finite("accel")?;
    let (timestamp_s, host, logger_timestamp_s) = t.stamps()?;
    Ok(Message::Odometry(Odometry {
        pose,
        tv_m_s: tv,
        rv_rad_s: rv,
        accel_m_s2: accel,
        timestamp_s,
        host,
        logger_timestamp_s,
        line: line_no,
    }))
}

/// The rest of a `FLASER` or `RLASER` line (the old laser format).
fn parse_old_laser(t: &mut Tokens<'_>, line_no: usize) -> Result<Message, String> {
    let kind = t.kind;
    let n = t.count("the number of ranges")?;
    let ranges_m = t.values(n, "ranges")?;
    t.need(
        7,
        "laser pose, odometry pose and ipc_timestamp after the ranges",
    )?;
    let laser_pose = t.pose("laser pose")?;
    let robot_pose = t.pose("odometry pose")?;
    let (timestamp_s, host, logger_timestamp_s) = t.stamps()?;
    Ok(Message::Laser(LaserScan {
        kind: if kind == "FLASER" {
            LaserKind::Front
        } else {
            LaserKind::Rear
        },
        start_angle_rad: -FRAC_PI_2,
        angle_increment_rad: old_format_increment(n),
        max_range_m: None,
        ranges_m,
        remissions: Vec::new(),
        laser_pose: Some(laser_pose),
        robot_pose: Some(robot_pose),
        timestamp_s,
        host,
        logger_timestamp_s,
        line: line_no,
    }))
}

/// The rest of a `ROBOTLASERn` or `RAWLASERn` line; `None` for any other message type.
fn parse_new_laser(t: &mut Tokens<'_>, line_no: usize) -> Result<Option<Message>, String> {
    let kind = t.kind;
    let robot = kind.strip_prefix("ROBOTLASER").and_then(laser_id);
    let raw = kind.strip_prefix("RAWLASER").and_then(laser_id);
    let (laser_kind, with_poses) = match (robot, raw) {
        (Some(id), _) => (LaserKind::Robot { laser_id: id }, true),
        (_, Some(id)) => (LaserKind::Raw { laser_id: id }, false),
        _ => return Ok(None),
    };
    t.need(7, "laser_type start_angle field_of_view angular_resolution maximum_range accuracy remission_mode")?;
    let _laser_type = t.number("laser_type")?;
    let start = t.finite("start_angle")?;
    let _fov = t.number("field_of_view")?;
    let increment = t.finite("angular_resolution")?;
    let max_range = t.number("maximum_range")?;
    let _accuracy = t.number("accuracy")?;
    let _remission_mode = t.number("remission_mode")?;
    let n = t.count("num_readings")?;
    let ranges_m = t.values(n, "ranges")?;
    let k = t.count("num_remissions")?;
    let remissions = t.values(k, "remissions")?;
    let (laser_pose, robot_pose) = if with_poses {
        t.need(12, "laser pose, robot pose, tv rv forward_safety_dist side_safety_dist turn_axis and ipc_timestamp")?;
        let lp = t.pose("laser pose")?;
        let rp = t.pose("robot pose")?;
        for what in [
            "laser_tv",
            "laser_rv",
            "forward_safety_dist",
            "side_safety_dist",
            "turn_axis",
        ] {
            t.number(what)?;
        }
        (Some(lp), Some(rp))
    } else {
        (None, None)
    };
    let (timestamp_s, host, logger_timestamp_s) = t.stamps()?;
    Ok(Some(Message::Laser(LaserScan {
        kind: laser_kind,
        start_angle_rad: start,
        angle_increment_rad: increment,
        max_range_m: Some(max_range),
        ranges_m,
        remissions,
        laser_pose,
        robot_pose,
        timestamp_s,
        host,
        logger_timestamp_s,
        line: line_no,
    })))
}

fn laser_id(digits: &str) -> Option<u32> {
    match digits.parse::<u32>() {
        Ok(id @ 1..=4) if digits.len() == 1 => Some(id),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{ODOM, flaser, parse};
    use super::ReadOptions;
    use super::{parse_log, read_log};
    use crate::carmen::{LaserKind, LaserScan, Odometry, ParseMode};
    use crate::{FormatError, Location};
    use flate2::write::GzEncoder;
    use hybridmap_geometry::Pose2;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, PI};
    use std::io::Write;
    use std::path::Path;

    #[test]
    fn parses_every_message_type() -> Result<(), FormatError> {
        let text = format!(
            "# comment\n\n{ODOM}\n{}\n\
             RLASER 3 1 nan inf 0 0 0 0 0 0 5.0\n\
             ROBOTLASER1 0 -1.25 3.1416 0.0174533 81.9 0.01 0 3 1 2 -3 2 100 200 0.1 0.2 0.3 1 2 3 0.5 0.1 1 0.5 0.2 7.5 host 7.6\n\
             RAWLASER2 1 -2 4 0.01 30 0.01 1 2 1.5 2.5 0 8.0 h2 8.5\n\
             PARAM robot_front_laser_max 50.0 0 nohost 0\n\
             PARAM short 1\n\
             NEWLASER whatever\nTRUEPOS 1 2 3\n",
            flaser(181)
        );
        let log = parse(&text, ParseMode::Strict)?;
        assert_eq!(log.messages.len(), 6 + 1);
        assert_eq!(log.skipped_unknown, 2);
        assert!(log.warnings.is_empty());
        let odom: Vec<&Odometry> = log.odometry().collect();
        assert_eq!(odom.len(), 1);
        let o = odom[0];
        assert_eq!(o.pose, Pose2::new(0.097185, -0.033908, -0.572863));
        assert_eq!((o.tv_m_s, o.rv_rad_s, o.accel_m_s2), (0.1, 0.2, 0.3));
        assert_eq!(
            (o.timestamp_s, o.host.as_str(), o.logger_timestamp_s),
            (1000.5, "radish", 1000.6)
        );
        assert_eq!(o.line, 3);
        let lasers: Vec<&LaserScan> = log.lasers().collect();
        assert_eq!(lasers.len(), 4);
        let f = lasers[0];
        assert_eq!(f.kind, LaserKind::Front);
        assert_eq!(f.ranges_m.len(), 181);
        assert!((f.angle_increment_rad - PI / 180.0).abs() < 1e-15);
        assert!((f.beam_angle_rad(180) - FRAC_PI_2).abs() < 1e-12);
        assert_eq!(f.laser_pose, Some(Pose2::new(1.5, 2.5, 0.1)));
        assert_eq!(f.robot_pose, Some(Pose2::new(1.0, 2.0, 0.2)));
        assert_eq!(
            (f.timestamp_s, f.logger_timestamp_s, f.line),
            (12.345678, 12.4, 4)
        );
        let r = lasers[1];
        assert_eq!(r.kind, LaserKind::Rear);
        assert_eq!(r.ranges_m[0], 1.0);
        assert!(r.ranges_m[1].is_nan() && r.ranges_m[2].is_infinite());
        assert_eq!((r.host.as_str(), r.logger_timestamp_s), ("", 5.0));
        let robot = lasers[2];
        assert_eq!(robot.kind, LaserKind::Robot { laser_id: 1 });
        assert_eq!(robot.ranges_m, vec![1.0, 2.0, -3.0]);
        assert_eq!(robot.remissions, vec![100.0, 200.0]);
        assert_eq!(robot.max_range_m, Some(81.9));
        assert_eq!(robot.start_angle_rad, -1.25);
        assert_eq!(robot.angle_increment_rad, 0.0174533);
        assert_eq!(robot.laser_pose, Some(Pose2::new(0.1, 0.2, 0.3)));
        assert_eq!(robot.robot_pose, Some(Pose2::new(1.0, 2.0, 3.0)));
        assert_eq!(
            (
                robot.timestamp_s,
                robot.host.as_str(),
                robot.logger_timestamp_s
            ),
            (7.5, "host", 7.6)
        );
        let raw = lasers[3];
        assert_eq!(raw.kind, LaserKind::Raw { laser_id: 2 });
        assert_eq!(raw.ranges_m, vec![1.5, 2.5]);
        assert!(raw.remissions.is_empty() && raw.laser_pose.is_none() && raw.robot_pose.is_none());
        assert_eq!(raw.timestamp_s, 8.0);
        let params = log.params();
        assert_eq!(
            params.get("robot_front_laser_max").map(String::as_str),
            Some("50.0")
        );
        assert_eq!(params.get("short").map(String::as_str), Some("1"));
        Ok(())
    }

    #[test]
    fn missing_trailing_fields_and_extra_tokens() -> Result<(), FormatError> {
        let log = parse(
            "ODOM 1 2 3 0 0 0 5.5\nODOM 1 2 3 0 0 0 5.5 host\nODOM 1 2 3 0 0 0 5.5 h 6 extra tokens\n",
            ParseMode::Strict,
        )?;
        let o: Vec<&Odometry> = log.odometry().collect();
        assert_eq!((o[0].host.as_str(), o[0].logger_timestamp_s), ("", 5.5));
        assert_eq!((o[1].host.as_str(), o[1].logger_timestamp_s), ("host", 5.5));
        assert_eq!((o[2].host.as_str(), o[2].logger_timestamp_s), ("h", 6.0));
        Ok(())
    }

    #[test]
    fn errors_name_file_and_line() {
        let cases: Vec<(String, &str)> = vec![
            (
                format!("{ODOM}\nFLASER 361 1 2 3 4 5 6 7 8 9 10 11 12\n"),
                "log.clf line 2: FLASER: expected 361 ranges, found 12",
            ),
            (
                "FLASER abc 1 2\n".into(),
                "line 1: FLASER: the number of ranges `abc` is not a non-negative integer",
            ),
            ("FLASER -3 1 2\n".into(), "is not a non-negative integer"),
            (
                "FLASER 3 1 x 3 0 0 0 0 0 0 1\n".into(),
                "FLASER: ranges value 2 `x` is not a number",
            ),
            (
                "FLASER 3 1 2 3 0 0 0 0 0\n".into(),
                "FLASER: expected laser pose, odometry pose and ipc_timestamp",
            ),
            (
                "FLASER 3 1 2 3 0 nan 0 0 0 0 1\n".into(),
                "FLASER: laser pose y `nan` is not finite",
            ),
            (
                "FLASER 3 1 2 3 0 0 0 0 0 0 inf\n".into(),
                "ipc_timestamp `inf` is not finite",
            ),
            ("ODOM 1 2\n".into(), "line 1: ODOM: expected x y theta"),
            (
                "ODOM 1 2 three 0 0 0 1\n".into(),
                "ODOM: pose theta `three` is not a number",
            ),
            (
                "ODOM 1 2 3 0 0 0 1 host notanumber\n".into(),
                "logger_timestamp `notanumber`",
            ),
            (
                "ROBOTLASER1 0 0 3 0.1 80 0 0 2 1 2 0 1 2 3 4 5 6 0 0 0 0 0\n".into(),
                "ROBOTLASER1: expected laser pose, robot pose",
            ),
            (
                "ROBOTLASER1 0 0 3 0.1 80 0 0 2 1 2\n".into(),
                "line ends before num_remissions",
            ),
            (
                "ROBOTLASER1 0 0 3 0.1 80 0 0 2 1 2 5 1\n".into(),
                "expected 5 remissions, found 1",
            ),
            ("RAWLASER1 0 0 3\n".into(), "RAWLASER1: expected laser_type"),
            (
                "PARAM onlyname\n".into(),
                "PARAM: line ends before the parameter value",
            ),
        ];
        for (text, expected) in cases {
            match parse(&text, ParseMode::Strict) {
                Ok(_) => panic!("{text:?} parsed"),
                Err(e) => {
                    let e = e.to_string();
                    assert!(
                        e.starts_with("log.clf line ") && e.contains(expected),
                        "{text:?}: {e}"
                    );
                }
            }
        }
    }

    #[test]
    fn lenient_mode_skips_and_records() -> Result<(), FormatError> {
        let text = format!("{ODOM}\nFLASER 3 1 2\n{}\nODOM x\n{ODOM}\n", flaser(180));
        let any_share = ReadOptions {
            max_skipped_share: 1.0,
            ..ReadOptions::from(ParseMode::Lenient)
        };
        let log = parse(&text, any_share)?;
        assert_eq!(log.messages.len(), 3);
        assert_eq!(log.warnings.len(), 2);
        assert_eq!(log.warnings[0].location(), Location::Line(2));
        assert_eq!(log.warnings[1].location(), Location::Line(4));
        assert!(
            log.warnings[1]
                .to_string()
                .starts_with("log.clf line 4: ODOM")
        );
        assert_eq!(log.lasers().count(), 1);
        assert!(parse(&text, ParseMode::Strict).is_err());
        Ok(())
    }

    #[test]
    fn a_log_that_loses_more_than_its_share_is_an_error() -> Result<(), FormatError> {
        // 2 bad lines of 20: 10 % may go, 10 % is allowed.
        let good: String = (0..18).map(|_| format!("{ODOM}\n")).collect();
        let text = format!("{good}ODOM x\nODOM y\n");
        assert_eq!(parse(&text, ParseMode::Lenient)?.warnings.len(), 2);
        // 3 of 21 is too many, and the error says how many and names the first.
        let e = parse(&format!("{text}ODOM z\n"), ParseMode::Lenient)
            .expect_err("too many skipped lines")
            .to_string();
        assert!(
            e.contains("3 of 21 lines (14.3 %)") && e.contains("line 19"),
            "{e}"
        );
        Ok(())
    }

    #[test]
    fn non_utf8_and_empty_input() -> Result<(), FormatError> {
        let mut bytes = b"# caf\xe9 \xff\xfe\n".to_vec();
        bytes.extend_from_slice(ODOM.as_bytes());
        bytes.extend_from_slice(b"\nODOM 1 2 3 0 0 0 5 h\xffst 6\n\xff\xfe garbage\n");
        let log = parse_log(&bytes[..], Path::new("x.clf"), ParseMode::Strict)?;
        assert_eq!(log.odometry().count(), 2);
        assert_eq!(log.skipped_unknown, 1);
        let bad = b"ODOM 1 2 \xff 0 0 0 5\n";
        let e = parse_log(&bad[..], Path::new("x.clf"), ParseMode::Strict)
            .err()
            .map(|e| e.to_string());
        assert!(
            e.unwrap_or_default()
                .starts_with("x.clf line 1: ODOM: pose theta")
        );
        let empty = parse("", ParseMode::Strict)?;
        assert!(empty.messages.is_empty() && empty.skipped_unknown == 0);
        Ok(())
    }

    #[test]
    fn gzip_detected_by_magic_and_corrupt_gzip_is_an_error() -> Result<(), FormatError> {
        let dir = tempfile::tempdir().map_err(|e| FormatError::io(Path::new("tmp"), e))?;
        let text = format!("{ODOM}\n{}\n", flaser(361));
        let mut gz = GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(text.as_bytes())
            .map_err(|e| FormatError::io(Path::new("gz"), e))?;
        let gz = gz
            .finish()
            .map_err(|e| FormatError::io(Path::new("gz"), e))?;
        // gzip content under a plain name, and two concatenated members
        let path = dir.path().join("log.clf");
        let mut two = gz.clone();
        two.extend_from_slice(&gz);
        std::fs::write(&path, &two).map_err(|e| FormatError::io(&path, e))?;
        let log = read_log(&path, ParseMode::Strict)?;
        assert_eq!(log.lasers().count(), 2);
        assert_eq!(log.lasers().next().map(|l| l.ranges_m.len()), Some(361));
        // plain text under a .gz name
        let plain = dir.path().join("plain.clf.gz");
        std::fs::write(&plain, &text).map_err(|e| FormatError::io(&plain, e))?;
        assert_eq!(read_log(&plain, ParseMode::Strict)?.messages.len(), 2);
        // truncated gzip
        let cut = dir.path().join("cut.clf.gz");
        std::fs::write(&cut, &gz[..gz.len() / 2]).map_err(|e| FormatError::io(&cut, e))?;
        for mode in [ParseMode::Strict, ParseMode::Lenient] {
            let e = read_log(&cut, mode)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains("cut.clf.gz"), "{e}");
        }
        let missing = read_log(&dir.path().join("none.clf"), ParseMode::Strict);
        assert!(matches!(missing, Err(FormatError::Io { .. })));
        Ok(())
    }

    proptest! {
        #[test]
        fn garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
            let _ = parse_log(&bytes[..], Path::new("g.clf"), ParseMode::Strict);
            let mut text = format!("{}\n", flaser(5)).into_bytes();
            for (i, b) in bytes.iter().enumerate().take(6) {
                let at = (*b as usize + i * 13) % text.len();
                text[at] = bytes[(i + 7) % bytes.len()];
            }
            let _ = parse_log(&text[..], Path::new("g.clf"), ParseMode::Lenient);
        }
    }
}
