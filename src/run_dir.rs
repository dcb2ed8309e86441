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
//! when complete, so a failed run leaves nothing that looks like a run.

use crate::world_json::WorldTruth;
use hybridmap_formats::carmen::{self, CarmenLog, LaserKind, LaserScan, Message, Odometry};
use hybridmap_formats::pcd::{PcdEncoding, write_pcd};
use hybridmap_formats::tum::{StampedPose, write_tum};
use hybridmap_formats::{FormatError, PointCloud, ScalarKind, write_atomically};
use hybridmap_geometry::Pose2;
use hybridmap_sim::{LaserSide, SimulatedRun};
use hybridmap_world::World;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Why a run directory could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// The target exists and replacing it was not asked for.
    #[error("{0} already exists (pass --force to replace it)")]
    Exists(PathBuf),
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

/// What [`write_run`] wrote.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// The run directory.
    pub dir: PathBuf,
    /// Planar scans (front and rear).
    pub scans: usize,
    /// Points per stop.
    pub points_per_stop: Vec<usize>,
}

/// Host name written into the CARMEN log.
const HOST: &str = "hybridmap-sim";

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunDirError + '_ {
    move |source| RunDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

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

/// The CARMEN log of a run: laser offsets as `PARAM`s, then an `ODOM` and a laser message
/// for every scan, poses from odometry as a real robot logs them.
pub fn carmen_log(run: &SimulatedRun) -> CarmenLog {
    let cfg = &run.config.planar;
    let mut messages = Vec::with_capacity(2 * run.scans.len() + 8);
    let params = [
        ("robot_frontlaser_offset", cfg.front_mount.x),
        ("robot_frontlaser_side_offset", cfg.front_mount.y),
        ("robot_frontlaser_angular_offset", cfg.front_mount.theta),
        ("robot_rearlaser_offset", cfg.rear_mount.x),
        ("robot_rearlaser_side_offset", cfg.rear_mount.y),
        ("robot_rearlaser_angular_offset", cfg.rear_mount.theta),
        ("laser_front_laser_max_range", cfg.max_range_m),
        ("laser_rear_laser_max_range", cfg.max_range_m),
    ];
    for (name, value) in params {
        messages.push(Message::Param {
            name: name.to_string(),
            value: format!("{value:.6}"),
        });
    }
    let fov = cfg.fov_deg.to_radians();
    for scan in &run.scans {
        let t = scan.timestamp_s;
        messages.push(Message::Odometry(Odometry {
            pose: scan.odom_pose,
            tv_m_s: scan.tv_m_s,
            rv_rad_s: scan.rv_rad_s,
            accel_m_s2: 0.0,
            timestamp_s: t,
            host: HOST.into(),
            logger_timestamp_s: t,
            line: 0,
        }));
        let (kind, mount) = match scan.side {
            LaserSide::Front => (LaserKind::Front, cfg.front_mount),
            LaserSide::Rear => (LaserKind::Rear, cfg.rear_mount),
        };
        let n = scan.ranges_m.len();
        messages.push(Message::Laser(LaserScan {
            kind,
            start_angle_rad: -fov / 2.0,
            angle_increment_rad: if n > 1 { fov / (n - 1) as f64 } else { 0.0 },
            max_range_m: Some(cfg.max_range_m),
            ranges_m: scan.ranges_m.clone(),
            remissions: Vec::new(),
            laser_pose: Some(scan.odom_pose * mount),
            robot_pose: Some(scan.odom_pose),
            timestamp_s: t,
            host: HOST.into(),
            logger_timestamp_s: t,
            line: 0,
        }));
    }
    CarmenLog {
        messages,
        warnings: Vec::new(),
        skipped_unknown: 0,
    }
}

fn stop_cloud(points: &[[f32; 3]], sweeps: &[u8], pose: &Pose2) -> PointCloud {
    let mut cloud = PointCloud::from_points(points.to_vec());
    cloud.viewpoint = pose.to_isometry3(0.0);
    cloud.set_channel(
        "sweep",
        ScalarKind::U8,
        sweeps.iter().map(|&s| s as f64).collect(),
    );
    cloud
}

/// Writes the run directory `out` for a simulated run of `world`.
pub fn write_run(
    run: &SimulatedRun,
    world: &World,
    out: &Path,
    force: bool,
) -> Result<RunSummary, RunDirError> {
    if out.exists() && !force {
        return Err(RunDirError::Exists(out.to_path_buf()));
    }
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(io_err(&staging))?;
    }
    if let Err(e) = write_contents(run, world, &staging) {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    if out.exists() {
        let remove = if out.is_dir() {
            std::fs::remove_dir_all(out)
        } else {
            std::fs::remove_file(out)
        };
        remove.map_err(io_err(out))?;
    }
    std::fs::rename(&staging, out).map_err(io_err(out))?;
    let points_per_stop = run.stops.iter().map(|s| s.points.len()).collect();
    Ok(RunSummary {
        dir: out.to_path_buf(),
        scans: run.scans.len(),
        points_per_stop,
    })
}

fn write_contents(run: &SimulatedRun, world: &World, dir: &Path) -> Result<(), RunDirError> {
    for sub in ["sweeps", "truth/sweeps"] {
        let p = dir.join(sub);
        std::fs::create_dir_all(&p).map_err(io_err(&p))?;
    }
    carmen::write_log(&dir.join("log.clf"), &carmen_log(run))?;
    write_json(&dir.join("config.json"), &run.config)?;

    let truth: Vec<StampedPose> = run
        .scans
        .iter()
        .map(|s| StampedPose::from_planar(s.timestamp_s, s.true_pose))
        .collect();
    write_tum(&dir.join("truth/trajectory.tum"), &truth)?;
    write_json(&dir.join("truth/world.json"), &WorldTruth::of(world))?;

    let mut index = SweepIndex {
        poses: "odometry".into(),
        frame: "robot (base on the floor; x forward, y left, z up)".into(),
        stops: Vec::new(),
    };
    let mut truth_index = SweepIndex {
        poses: "truth".into(),
        frame: index.frame.clone(),
        stops: Vec::new(),
    };
    for stop in &run.stops {
        let file = format!("sweeps/{:04}.pcd", stop.index);
        write_pcd(
            &dir.join(&file),
            &stop_cloud(&stop.points, &stop.sweeps, &stop.odom_pose),
            PcdEncoding::Binary,
        )?;
        let mut labelled = stop_cloud(&stop.points, &stop.sweeps, &stop.true_pose);
        labelled.set_channel(
            "label",
            ScalarKind::I32,
            stop.surfaces.iter().map(|&s| s as f64).collect(),
        );
        write_pcd(
            &dir.join("truth").join(&file),
            &labelled,
            PcdEncoding::Binary,
        )?;
        let entry = SweepEntry {
            index: stop.index,
            timestamp_s: stop.timestamp_s,
            pose: stop.odom_pose,
            file: file.clone(),
            points: stop.points.len(),
            room: None,
        };
        truth_index.stops.push(SweepEntry {
            pose: stop.true_pose,
            room: stop.room,
            ..entry.clone()
        });
        index.stops.push(entry);
    }
    write_json(&dir.join("sweeps.json"), &index)?;
    write_json(&dir.join("truth/sweeps.json"), &truth_index)?;
    Ok(())
}
