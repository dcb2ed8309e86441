//! The options that bound what a log may hold, shared by the commands that read logs.

use hybridmap_formats::carmen::{ParseMode, ReadOptions};
use hybridmap_formats::motion_limits::MotionLimits;

/// How fast a logged pose may move between two messages.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct MotionArgs {
    /// The fastest a logged pose may move, m/s: a pose farther from the previous one is a
    /// corrupt line [default: 5].
    #[arg(long, value_name = "M/S")]
    pub max_speed: Option<f64>,
    /// The fastest a logged pose may turn, rad/s [default: 6.283].
    #[arg(long, value_name = "RAD/S")]
    pub max_turn_rate: Option<f64>,
}

impl MotionArgs {
    /// The limits given, defaults for the rest.
    pub fn limits(&self) -> MotionLimits {
        let base = MotionLimits::default();
        MotionLimits {
            max_speed_m_s: self.max_speed.unwrap_or(base.max_speed_m_s),
            max_turn_rate_rad_s: self.max_turn_rate.unwrap_or(base.max_turn_rate_rad_s),
        }
    }
}

/// How fast a logged pose may move, and how much of a log may be lost to bad lines.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct InputArgs {
    /// Motion limits; a line beyond them is skipped with a warning.
    #[command(flatten)]
    pub motion: MotionArgs,
    /// The largest share of a log's lines that may be skipped as malformed or implausible;
    /// more is an error [default: 0.1].
    #[arg(long, value_name = "SHARE")]
    pub max_skipped_share: Option<f64>,
}

impl InputArgs {
    /// How to read a CARMEN log: bad lines skipped with a warning, within these bounds.
    pub fn read_options(&self) -> ReadOptions {
        let base = ReadOptions::from(ParseMode::Lenient);
        ReadOptions {
            motion: self.motion.limits(),
            max_skipped_share: self.max_skipped_share.unwrap_or(base.max_skipped_share),
            ..base
        }
    }
}
