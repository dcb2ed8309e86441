//! Scans for plane extraction: point clouds (PCD, PLY, XYZ) or a run directory's
//! `sweeps.json`, brought into one frame and merged into a [`ScanSet`].
//!
//! A cloud's `VIEWPOINT` is `parent_from_cloud`: its points go into the parent frame, and
//! the sensor stood at the viewpoint applied to the sensor offset (the cloud frame's origin
//! unless told otherwise). Up is known (the parent frame's +z) when every cloud came with a
//! pose. A `sweeps.json` gives each stop's pose (`world_from_robot`, the robot frame on the
//! floor, z up) and its file; the scanner's offset comes from the run's `config.json`.

use crate::run_dir::{RunDirError, SweepIndex, read_json};
use hybridmap_formats::{FormatError, PointCloud, read_cloud};
use hybridmap_geometry::{Isometry3, Point3, Vector3};
use hybridmap_planes::ScanSet;
use hybridmap_sim::SimConfig;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Why scans could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScanInputError {
    /// A cloud file could not be read.
    #[error(transparent)]
    Format(#[from] FormatError),
    /// A JSON file could not be read.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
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
}

/// One loaded scan: where it came from and how it was placed.
#[derive(Debug, Clone)]
pub struct LoadedScan {
    /// The cloud file.
    pub file: PathBuf,
    /// The stop of a `sweeps.json`, if it came from one.
    pub stop: Option<usize>,
    /// `common_from_cloud`.
    pub pose: Isometry3,
    /// Points in the file.
    pub points: usize,
}

/// Options of loading.
#[derive(Debug, Clone, Default)]
pub struct InputOptions {
    /// Only these stops of a `sweeps.json` (all when empty).
    pub stops: Vec<usize>,
    /// Where the sensor sits in each cloud's own frame; by default the run's scanner mount
    /// for a `sweeps.json`, the frame's origin for a cloud.
    pub sensor_m: Option<[f64; 3]>,
}

/// Loads every input into one scan set.
pub fn load_scans(
    inputs: &[PathBuf],
    options: &InputOptions,
) -> Result<(ScanSet, Vec<LoadedScan>), ScanInputError> {
    let mut set = ScanSet::default();
    let mut loaded = Vec::new();
    let mut all_posed = true;
    for input in inputs {
        if is_index(input) {
            load_index(input, options, &mut set, &mut loaded)?;
        } else {
            let cloud = read_cloud(input)?;
            let (pose, points) = (cloud.viewpoint, cloud.len());
            all_posed &= pose != Isometry3::identity();
            add_cloud(&mut set, cloud, &pose, options.sensor_m.unwrap_or([0.0; 3]));
            loaded.push(LoadedScan {
                file: input.clone(),
                stop: None,
                pose,
                points,
            });
        }
    }
    set.up = all_posed.then(Vector3::z);
    Ok((set, loaded))
}

/// Whether a path names a sweep index rather than a cloud.
pub fn is_index(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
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
) -> Result<Vec<usize>, ScanInputError> {
    if stops.is_empty() {
        return Ok((0..index.stops.len()).collect());
    }
    for &s in stops {
        if s >= index.stops.len() {
            return Err(ScanInputError::NoStop {
                path: index_path.to_path_buf(),
                stop: s,
                count: index.stops.len(),
            });
        }
    }
    Ok(stops.to_vec())
}

fn load_index(
    path: &Path,
    options: &InputOptions,
    set: &mut ScanSet,
    loaded: &mut Vec<LoadedScan>,
) -> Result<(), ScanInputError> {
    let index: SweepIndex = read_json(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mount = options.sensor_m.unwrap_or_else(|| {
        // The scanner's mount in the robot frame, from the run's settings when present.
        read_json::<SimConfig>(&run_root(path).join("config.json"))
            .map(|c| c.rotating.mount_m)
            .unwrap_or(SimConfig::default().rotating.mount_m)
    });
    for s in selected_stops(path, &index, &options.stops)? {
        let entry = &index.stops[s];
        let file = dir.join(&entry.file);
        let cloud = read_cloud(&file)?;
        let points = cloud.len();
        // The robot frame has its origin on the floor: z up from the floor.
        let pose = entry.pose.to_isometry3(0.0);
        add_cloud(set, cloud, &pose, mount);
        loaded.push(LoadedScan {
            file,
            stop: Some(s),
            pose,
            points,
        });
    }
    Ok(())
}

/// Adds a cloud's points to `set`, moved by `pose`. The cloud is taken: the first scan's
/// points (a single cloud's, often millions) then go in without a copy.
fn add_cloud(set: &mut ScanSet, cloud: PointCloud, pose: &Isometry3, sensor_m: [f64; 3]) {
    let sensor = pose * Point3::new(sensor_m[0], sensor_m[1], sensor_m[2]);
    set.push_owned(transformed(cloud.points, pose), sensor);
}

/// The points moved by `pose` (`target_from_cloud`), in place and in parallel: a moved copy
/// would be fresh memory as large as the cloud. The identity leaves them as they are.
pub fn transformed(mut points: Vec<[f32; 3]>, pose: &Isometry3) -> Vec<[f32; 3]> {
    if *pose != Isometry3::identity() {
        points.par_iter_mut().for_each(|p| *p = moved(p, pose));
    }
    points
}

/// A point moved by `pose`, through `f64`.
fn moved(p: &[f32; 3], pose: &Isometry3) -> [f32; 3] {
    let q = pose * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
    [q.x as f32, q.y as f32, q.z as f32]
}
