//! The run directory: what a simulated (or converted real) run records, in standard formats.
//!
//! ```text
//! RUN_DIR/
//!   log.clf                 CARMEN log: PARAM, ODOM, FLASER (front), RLASER (rear); poses are odometry
//!   sweeps.json             one entry per scan stop: timestamp, odometry pose, file
//!   sweeps/NNNN.pcd         the stop's 3D points in the robot frame (binary PCD, VIEWPOINT = odometry pose)
//!   config.json             the simulation settings, seed included
//!   truth/trajectory.tum    the true robot pose at every laser scan's timestamp
//!   truth/world.json        rooms, doors, planar surfaces (id, plane, polygon, label), furniture
//!   truth/sweeps.json       one entry per stop: timestamp, true pose, room, file
//!   truth/sweeps/NNNN.pcd   the same points with `label` = surface id (-1 = person), VIEWPOINT = true pose
//! ```
//!
//! The directory is written under a temporary name beside its target and renamed into place
//! when complete, so a failed run leaves nothing that looks like a run ([`write_run`]). It is
//! read once, by [`load`], into the values the pipeline and the evaluation take.
//!
//! A recorded run needs `log.clf`, `sweeps.json`, `sweeps/` and a `config.json` that gives
//! the 3D scanner's mount: `{"rotating": {"mount_m": [x, y, z]}}`, metres in the robot frame
//! (other fields are ignored).

pub mod load;
mod write;

pub use load::{LoadedRun, load, load_stop_truth, scanner_mount};
pub use write::{RunSummary, carmen_log, write_run};

use hybridmap_formats::{FormatError, write_atomically};
use hybridmap_geometry::Pose2;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Why a run directory could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// The output folder exists and replacing it was not asked for, or could not be placed.
    #[error(transparent)]
    OutDir(#[from] hybridmap_formats::out_dir::OutDirError),
    /// A file could not be written or read in its format.
    #[error(transparent)]
    Format(#[from] FormatError),
    /// A file system operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A JSON file does not match its schema.
    #[error("{path}: {source}")]
    Json {
        /// The path.
        path: PathBuf,
        /// The cause, with line and column.
        source: serde_json::Error,
    },
    /// The directory is not a run.
    #[error("{0}: not a run directory (no log.clf; `hybridmap simulate --out DIR` writes one)")]
    NotARun(PathBuf),
    /// The run does not say where its 3D scanner sits on the robot.
    #[error(
        "{path}: {why}; a run's config.json gives the 3D scanner's mount as \
         {{\"rotating\": {{\"mount_m\": [x, y, z]}}}}, metres in the robot frame"
    )]
    NoMount {
        /// The settings file.
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
    /// A stop asked for is not in the index.
    #[error("{path}: no stop {stop} (the index has {count})")]
    NoStop {
        /// The index.
        path: PathBuf,
        /// The stop asked for.
        stop: usize,
        /// Stops in the index.
        count: usize,
    },
    /// A stop of the index cannot be right.
    #[error("{path}: stop entry {entry}: {why}")]
    BadStop {
        /// The index.
        path: PathBuf,
        /// Position of the entry in `stops`, from 0.
        entry: usize,
        /// What is wrong with it.
        why: String,
    },
    /// A truth cloud has no per-point labels.
    #[error("{0}: no `label` channel of surface ids")]
    NoLabels(PathBuf),
}

/// `sweeps.json` (and `truth/sweeps.json`): the scan stops of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepIndex {
    /// What the poses are: `odometry` or `truth`.
    pub poses: String,
    /// The frame of the points in the files.
    pub frame: String,
    /// The stops in order.
    pub stops: Vec<SweepEntry>,
}

/// One scan stop in a [`SweepIndex`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepEntry {
    /// Index of the stop.
    pub index: usize,
    /// Time the first sweep starts, seconds (the log's clock).
    pub timestamp_s: f64,
    /// The robot's pose (`odom_from_robot` or `world_from_robot`).
    pub pose: Pose2,
    /// The PCD file, relative to the index's folder.
    pub file: String,
    /// Number of points in the file.
    pub points: usize,
    /// The room the robot stood in (truth only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub room: Option<u32>,
}

/// Names `path` in an I/O error.
fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunDirError + '_ {
    move |source| RunDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `value` as pretty JSON, atomically.
fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), RunDirError> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)
    })?;
    Ok(())
}

/// Reads a JSON file into `T`, with the path, line and column in errors.
pub fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, RunDirError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    serde_json::from_str(&text).map_err(|source| RunDirError::Json {
        path: path.to_path_buf(),
        source,
    })
}
