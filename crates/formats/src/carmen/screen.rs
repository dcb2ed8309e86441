//! After parsing: poses no robot could have logged are dropped, and a log that lost too many
//! lines is refused.

use super::message::{CarmenLog, LaserKind, Message, ParseMode};
use crate::FormatError;
use crate::motion_limits::{MotionLimits, PoseSample, implausible_samples};
use hybridmap_geometry::Pose2;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// How a CARMEN log is read: what to do with a bad line, and what counts as one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadOptions {
    /// Whether a bad line is an error or skipped with a warning.
    pub mode: ParseMode,
    /// The fastest motion a pose stream may show; a pose beyond it is a bad line.
    pub motion: MotionLimits,
    /// In [`ParseMode::Lenient`], the largest share of the log's message lines that may be
    /// skipped as malformed or implausible; more is an error.
    pub max_skipped_share: f64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            mode: ParseMode::default(),
            motion: MotionLimits::default(),
            max_skipped_share: 0.1,
        }
    }
}

impl From<ParseMode> for ReadOptions {
    fn from(mode: ParseMode) -> Self {
        ReadOptions {
            mode,
            ..ReadOptions::default()
        }
    }
}

impl ReadOptions {
    /// An error message unless the limits are positive and the share lies in `[0, 1]`.
    pub fn check(&self) -> Result<(), String> {
        self.motion.check()?;
        if !(0.0..=1.0).contains(&self.max_skipped_share) {
            return Err(format!(
                "the largest share of skipped lines must lie in [0, 1], not {}",
                self.max_skipped_share
            ));
        }
        Ok(())
    }
}

/// Which poses of which messages form one stream: each laser's own pose and its robot pose,
/// and the odometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Stream {
    Odometry,
    LaserPose(u8, u32),
    RobotPose(u8, u32),
}

fn laser_key(kind: LaserKind) -> (u8, u32) {
    match kind {
        LaserKind::Front => (0, 0),
        LaserKind::Rear => (1, 0),
        LaserKind::Robot { laser_id } => (2, laser_id),
        LaserKind::Raw { laser_id } => (3, laser_id),
    }
}

fn sample(timestamp_s: f64, p: &Pose2) -> PoseSample {
    PoseSample::planar(timestamp_s, p.x, p.y, p.theta)
}

/// Drops the messages with an implausible pose (each a warning, or in strict mode the first
/// an error), then, in lenient mode, refuses a log whose skipped lines exceed the share.
/// `message_lines` counts the lines that held a message (known or not, well-formed or not).
pub(super) fn screen(
    log: &mut CarmenLog,
    name: &Path,
    options: &ReadOptions,
    message_lines: usize,
) -> Result<(), FormatError> {
    let mut streams: BTreeMap<Stream, Vec<(usize, PoseSample)>> = BTreeMap::new();
    for (k, m) in log.messages.iter().enumerate() {
        match m {
            Message::Odometry(o) => streams
                .entry(Stream::Odometry)
                .or_default()
                .push((k, sample(o.timestamp_s, &o.pose))),
            Message::Laser(l) => {
                let (a, b) = laser_key(l.kind);
                if let Some(p) = &l.laser_pose {
                    streams
                        .entry(Stream::LaserPose(a, b))
                        .or_default()
                        .push((k, sample(l.timestamp_s, p)));
                }
                if let Some(p) = &l.robot_pose {
                    streams
                        .entry(Stream::RobotPose(a, b))
                        .or_default()
                        .push((k, sample(l.timestamp_s, p)));
                }
            }
            Message::Param { .. } => {}
        }
    }
    let line_of = |k: usize| match &log.messages[k] {
        Message::Odometry(o) => o.line,
        Message::Laser(l) => l.line,
        Message::Param { .. } => 0,
    };
    let kind_of = |k: usize| match &log.messages[k] {
        Message::Odometry(_) => "ODOM".to_string(),
        Message::Laser(l) => match l.kind {
            LaserKind::Front => "FLASER".into(),
            LaserKind::Rear => "RLASER".into(),
            LaserKind::Robot { laser_id } => format!("ROBOTLASER{laser_id}"),
            LaserKind::Raw { laser_id } => format!("RAWLASER{laser_id}"),
        },
        Message::Param { .. } => "PARAM".into(),
    };
    // Message index -> the first reason found to drop it.
    let mut dropped: BTreeMap<usize, String> = BTreeMap::new();
    for (stream, entries) in &streams {
        let samples: Vec<PoseSample> = entries.iter().map(|e| e.1).collect();
        let what = match stream {
            Stream::Odometry => "pose",
            Stream::LaserPose(..) => "laser pose",
            Stream::RobotPose(..) => "odometry pose",
        };
        for bad in implausible_samples(&samples, &options.motion) {
            let k = entries[bad.index].0;
            let why = bad.describe(|i| line_of(entries[i].0));
            dropped
                .entry(k)
                .or_insert_with(|| format!("{}: {what} {why}", kind_of(k)));
        }
    }
    if let (ParseMode::Strict, Some((&k, why))) = (options.mode, dropped.iter().next()) {
        return Err(FormatError::at_line(name, line_of(k), why.clone()));
    }
    let mut warnings: Vec<FormatError> = dropped
        .iter()
        .map(|(&k, why)| FormatError::at_line(name, line_of(k), why.clone()))
        .collect();
    if !dropped.is_empty() {
        let gone: BTreeSet<usize> = dropped.keys().copied().collect();
        let mut k = 0usize;
        log.messages.retain(|_| {
            let keep = !gone.contains(&k);
            k += 1;
            keep
        });
        log.warnings.append(&mut warnings);
        log.warnings.sort_by_key(|w| match w.location() {
            crate::Location::Line(n) => n,
            _ => 0,
        });
    }
    let skipped = log.warnings.len();
    let share = skipped as f64 / message_lines.max(1) as f64;
    if options.mode == ParseMode::Lenient && share > options.max_skipped_share {
        return Err(FormatError::invalid(
            name,
            crate::Location::None,
            format!(
                "{skipped} of {message_lines} lines ({:.1} %) are malformed or implausible, more \
                 than the {:.1} % a log may lose (the first: {})",
                100.0 * share,
                100.0 * options.max_skipped_share,
                log.warnings
                    .first()
                    .map_or_else(String::new, |w| w.to_string())
            ),
        ));
    }
    Ok(())
}
