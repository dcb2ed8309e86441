//! Reading a run directory, once, into the values the pipeline and the evaluation take.

use super::{RunDirError, SweepEntry, SweepIndex, read_json};
use hybridmap_eval::RunTruth;
use hybridmap_eval::WorldTruth;
use hybridmap_eval::plane_map::{StopTruth, room_rectangle};
use hybridmap_formats::carmen::{ReadOptions, read_log};
use hybridmap_formats::motion_limits::{MotionLimits, PoseSample};
use hybridmap_formats::read_cloud;
use hybridmap_formats::tum::read_tum;
use hybridmap_geometry::{Point3, Pose2};
use hybridmap_pipeline::laser_log::range_scans;
use hybridmap_pipeline::{RunInput, StopInput};
use rayon::prelude::*;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A scanner mount farther than this from the robot's origin is a wrong file, metres.
const MAX_MOUNT_M: f64 = 10.0;

/// A run directory, loaded.
#[derive(Debug)]
pub struct LoadedRun {
    /// The directory.
    pub dir: PathBuf,
    /// What the pipeline takes.
    pub input: RunInput,
    /// The truth, when the run has one (`truth/world.json`).
    pub truth: Option<RunTruth>,
    /// Lines of the log that were skipped, each naming its file and line.
    pub warnings: Vec<String>,
}

/// The part of a run's `config.json` that every run needs, simulated or recorded.
#[derive(Deserialize)]
struct RunSettings {
    /// The rotating 3D scanner.
    rotating: ScannerSettings,
}

/// The rotating 3D scanner of [`RunSettings`].
#[derive(Deserialize)]
struct ScannerSettings {
    /// Its position in the robot frame, metres.
    mount_m: [f64; 3],
}

/// Loads the run directory `dir`: the planar scans of `log.clf` (read by `read`: malformed
/// or implausible lines skipped, each a warning, in lenient mode), every stop's cloud of
/// `sweeps.json`, the scanner's mount from `config.json`, and the truth when there is a
/// `truth/` folder.
pub fn load(dir: &Path, read: &ReadOptions) -> Result<LoadedRun, RunDirError> {
    let log_path = dir.join("log.clf");
    if !log_path.exists() {
        return Err(RunDirError::NotARun(dir.to_path_buf()));
    }
    let index_path = dir.join("sweeps.json");
    let index: SweepIndex = read_json(&index_path)?;
    check_index(&index_path, &index, &read.motion)?;
    let scanner_in_robot_m = scanner_mount(dir)?;

    let log = read_log(&log_path, *read)?;
    let mut warnings: Vec<String> = log
        .warnings
        .iter()
        .map(|w| format!("skipped {w}"))
        .collect();
    let laser = range_scans(&log);
    warnings.extend(
        laser
            .skipped
            .iter()
            .map(|(line, why)| format!("{} line {line}: {why}", log_path.display())),
    );

    let stops = index
        .stops
        .par_iter()
        .map(|entry| -> Result<StopInput, RunDirError> {
            let cloud = read_cloud(&dir.join(&entry.file))?;
            Ok(StopInput {
                index: entry.index,
                timestamp_s: entry.timestamp_s,
                points_in_robot: cloud.points,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;

    let truth = if dir.join("truth/world.json").exists() {
        let all: Vec<usize> = (0..index.stops.len()).collect();
        let trajectory: Vec<(f64, Pose2)> =
            read_tum(&dir.join("truth/trajectory.tum"), &read.motion)?
                .iter()
                .map(|p| (p.timestamp_s, p.planar()))
                .collect();
        Some(RunTruth {
            trajectory,
            stops: stop_truth(dir, &index, &all)?,
        })
    } else {
        None
    };
    Ok(LoadedRun {
        dir: dir.to_path_buf(),
        input: RunInput {
            scans: laser.scans,
            stops,
            scanner_in_robot_m,
        },
        truth,
        warnings,
    })
}

/// An error unless every stop of `index` has a finite time and pose, the stops follow each
/// other in time, and the robot's poses between them are possible motions.
fn check_index(path: &Path, index: &SweepIndex, motion: &MotionLimits) -> Result<(), RunDirError> {
    let bad = |k: usize, why: String| RunDirError::BadStop {
        path: path.to_path_buf(),
        entry: k,
        why,
    };
    let mut previous: Option<&SweepEntry> = None;
    for (k, entry) in index.stops.iter().enumerate() {
        let p = entry.pose;
        if ![entry.timestamp_s, p.x, p.y, p.theta]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(bad(
                k,
                "its time stamp or pose is not a finite number".into(),
            ));
        }
        if let Some(before) = previous {
            if entry.timestamp_s < before.timestamp_s {
                return Err(bad(
                    k,
                    format!(
                        "it starts at {} s, before the stop ahead of it ({} s)",
                        entry.timestamp_s, before.timestamp_s
                    ),
                ));
            }
            let sample = |e: &SweepEntry| {
                PoseSample::planar(e.timestamp_s, e.pose.x, e.pose.y, e.pose.theta)
            };
            if let Some(excess) = motion.excess(&sample(before), &sample(entry)) {
                return Err(bad(
                    k,
                    format!(
                        "the robot would have moved {:.1} m and turned {:.2} rad in {:.1} s since \
                         the stop ahead of it: not a possible motion",
                        excess.distance_m, excess.turn_rad, excess.interval_s
                    ),
                ));
            }
        }
        previous = Some(entry);
    }
    Ok(())
}

/// Where the run `dir`'s 3D scanner sits in the robot frame, from its `config.json`
/// (`rotating.mount_m`); a missing, unreadable or implausible mount is an error.
pub fn scanner_mount(dir: &Path) -> Result<Point3, RunDirError> {
    let path = dir.join("config.json");
    let no_mount = |why: String| RunDirError::NoMount {
        path: path.clone(),
        why,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| no_mount(e.to_string()))?;
    let settings: RunSettings = serde_json::from_str(&text).map_err(|e| no_mount(e.to_string()))?;
    let [x, y, z] = settings.rotating.mount_m;
    if ![x, y, z]
        .iter()
        .all(|v| v.is_finite() && v.abs() <= MAX_MOUNT_M)
    {
        return Err(no_mount(format!(
            "rotating.mount_m = [{x}, {y}, {z}] is not within {MAX_MOUNT_M} m of the robot"
        )));
    }
    Ok(Point3::new(x, y, z))
}

/// The truth of the stops `stops` (all when empty) of the sweep index `index_path`, from the
/// run it belongs to (`RUN/sweeps.json` or `RUN/truth/sweeps.json`).
pub fn load_stop_truth(index_path: &Path, stops: &[usize]) -> Result<StopTruth, RunDirError> {
    let index: SweepIndex = read_json(index_path)?;
    let selected = selected_stops(index_path, &index, stops)?;
    stop_truth(&run_root(index_path), &index, &selected)
}

/// The run directory a sweep index belongs to (`RUN/sweeps.json` or `RUN/truth/sweeps.json`).
pub fn run_root(index: &Path) -> PathBuf {
    let dir = index
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if dir.file_name().is_some_and(|n| n == "truth") {
        dir.parent().unwrap_or(Path::new(".")).to_path_buf()
    } else {
        dir.to_path_buf()
    }
}

/// The stops of `index` selected by `stops` (all when empty), in index order.
pub fn selected_stops(
    index_path: &Path,
    index: &SweepIndex,
    stops: &[usize],
) -> Result<Vec<usize>, RunDirError> {
    if stops.is_empty() {
        return Ok((0..index.stops.len()).collect());
    }
    for &s in stops {
        if s >= index.stops.len() {
            return Err(RunDirError::NoStop {
                path: index_path.to_path_buf(),
                stop: s,
                count: index.stops.len(),
            });
        }
    }
    Ok(stops.to_vec())
}

/// The truth of the `selected` stops of `index` (whose poses the plane map's frame follows)
/// in the run `root`: the world, each point's surface, the first stop's room.
fn stop_truth(
    root: &Path,
    index: &SweepIndex,
    selected: &[usize],
) -> Result<StopTruth, RunDirError> {
    let truth_path = root.join("truth/sweeps.json");
    let truth: SweepIndex = read_json(&truth_path)?;
    let world: WorldTruth = read_json(&root.join("truth/world.json"))?;
    let mut surfaces = Vec::new();
    for &s in selected {
        let entry = truth.stops.get(s).ok_or_else(|| RunDirError::NoStop {
            path: truth_path.clone(),
            stop: s,
            count: truth.stops.len(),
        })?;
        let file = root.join("truth").join(&entry.file);
        let cloud = read_cloud(&file)?;
        let label = cloud
            .channel("label")
            .ok_or_else(|| RunDirError::NoLabels(file.clone()))?;
        surfaces.extend(label.values.iter().map(|&v| v as i32));
    }
    let first = selected.first().copied().unwrap_or(0);
    let (found_pose, true_pose) = match (index.stops.get(first), truth.stops.get(first)) {
        (Some(a), Some(b)) => (a.pose, b.pose),
        _ => (Pose2::IDENTITY, Pose2::IDENTITY),
    };
    let room = truth
        .stops
        .get(first)
        .and_then(|e| e.room)
        .and_then(|id| room_rectangle(&world, id).map(|r| (id, r)));
    Ok(StopTruth {
        world,
        surfaces,
        room,
        world_from_input: true_pose * found_pose.inverse(),
    })
}
