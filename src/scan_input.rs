//! Scans for plane extraction: point clouds (PCD, PLY, XYZ) or a run directory's
//! `sweeps.json`, brought into one frame and merged into a [`ScanSet`].
//!
//! A cloud's `VIEWPOINT` is `parent_from_cloud`: its points go into the parent frame, and
//! the sensor stood at the viewpoint applied to the sensor offset (the cloud frame's origin
//! unless told otherwise). Up is known (the parent frame's +z) when every cloud came with a
//! pose. A `sweeps.json` gives each stop's pose (`world_from_robot`, the robot frame on the
//! floor, z up) and its file; the scanner's offset comes from the run's `config.json`.

use crate::run_dir::load::{run_root, selected_stops};
use crate::run_dir::{RunDirError, SweepIndex, read_json, scanner_mount};
use hybridmap_formats::{Channel, FormatError, PointCloud, read_cloud};
use hybridmap_geometry::{Isometry3, Point3, Vector3};
use hybridmap_pipeline::transformed;
use hybridmap_planes::ScanSet;
use std::path::{Path, PathBuf};

/// Why scans could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScanInputError {
    /// A cloud file could not be read.
    #[error(transparent)]
    Format(#[from] FormatError),
    /// A sweep index, its run's settings or its truth could not be read.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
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

/// Every input loaded: the scan set, where each scan came from, and the per-point fields
/// of the inputs besides x, y and z.
#[derive(Debug, Default)]
pub struct LoadedScans {
    /// The points of every scan in one frame.
    pub set: ScanSet,
    /// Each scan's file and placement, in order.
    pub scans: Vec<LoadedScan>,
    /// The fields every input has (by name, the first input's type), one value per point
    /// of `set`: they go into `segmented.pcd` beside the planes.
    pub channels: Vec<Channel>,
    /// What was assumed, for the command to print (a sensor position estimated).
    pub warnings: Vec<String>,
}

/// Loads every input into one scan set.
pub fn load_scans(
    inputs: &[PathBuf],
    options: &InputOptions,
) -> Result<LoadedScans, ScanInputError> {
    let mut loaded = LoadedScans::default();
    let mut all_posed = true;
    for input in inputs {
        if is_index(input) {
            load_index(input, options, &mut loaded)?;
        } else {
            let cloud = read_cloud(input)?;
            let (pose, points) = (cloud.viewpoint, cloud.len());
            let posed = pose != Isometry3::identity();
            all_posed &= posed;
            let sensor_m = match options.sensor_m {
                Some(given) => given,
                None if !posed => match sensor_outside(&cloud.points, cloud.height > 1) {
                    Some(middle) => {
                        loaded.warnings.push(format!(
                            "{}: the cloud frame's origin lies outside the cloud (a cloud in \
                             world coordinates?); the sensor is taken at the middle of its \
                             bounds ({:.2}, {:.2}, {:.2}): give --sensor X,Y,Z to set it",
                            input.display(),
                            middle[0],
                            middle[1],
                            middle[2]
                        ));
                        middle
                    }
                    None => [0.0; 3],
                },
                None => [0.0; 3],
            };
            add_cloud(&mut loaded, cloud, &pose, sensor_m);
            loaded.scans.push(LoadedScan {
                file: input.clone(),
                stop: None,
                pose,
                points,
            });
        }
    }
    loaded.set.up = all_posed.then(Vector3::z);
    Ok(loaded)
}

/// For an unorganized cloud whose frame's origin lies outside the cloud — beyond the 1st
/// to 99th percentile of its points along an axis — the middle of those percentiles: a
/// point inside the room a scan of a room surrounds, where the outline's rays and the
/// coplanar merge's beams can start. `None` when the origin is inside, as a scanner's own
/// frame puts it, for an organized cloud (a camera's, whose origin is its apex, outside
/// the points), or for a cloud of no finite point.
fn sensor_outside(points: &[[f32; 3]], organized: bool) -> Option<[f64; 3]> {
    if organized {
        return None;
    }
    let mut middle = [0.0; 3];
    let mut outside = false;
    for (axis, m) in middle.iter_mut().enumerate() {
        let mut v: Vec<f32> = points
            .iter()
            .map(|p| p[axis])
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            return None;
        }
        let n = v.len();
        let mut at = |q: usize| {
            f64::from(
                *v.select_nth_unstable_by(q * (n - 1) / 100, f32::total_cmp)
                    .1,
            )
        };
        let (lo, hi) = (at(1), at(99));
        outside |= !(lo..=hi).contains(&0.0);
        *m = (lo + hi) / 2.0;
    }
    outside.then_some(middle)
}

/// Whether a path names a sweep index rather than a cloud.
pub fn is_index(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

fn load_index(
    path: &Path,
    options: &InputOptions,
    loaded: &mut LoadedScans,
) -> Result<(), ScanInputError> {
    let index: SweepIndex = read_json(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    // The scanner's mount in the robot frame: given, or from the run's settings.
    let mount = match options.sensor_m {
        Some(m) => m,
        None => {
            let m = scanner_mount(&run_root(path))?;
            [m.x, m.y, m.z]
        }
    };
    for s in selected_stops(path, &index, &options.stops)? {
        let entry = &index.stops[s];
        let file = dir.join(&entry.file);
        let cloud = read_cloud(&file)?;
        let points = cloud.len();
        // The robot frame has its origin on the floor: z up from the floor.
        let pose = entry.pose.to_isometry3(0.0);
        add_cloud(loaded, cloud, &pose, mount);
        loaded.scans.push(LoadedScan {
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
fn add_cloud(loaded: &mut LoadedScans, cloud: PointCloud, pose: &Isometry3, sensor_m: [f64; 3]) {
    let sensor = pose * Point3::new(sensor_m[0], sensor_m[1], sensor_m[2]);
    let first = loaded.scans.is_empty();
    let channels = cloud.channels;
    loaded
        .set
        .push_owned(transformed(cloud.points, pose), sensor);
    keep_shared_channels(&mut loaded.channels, channels, first);
}

/// Adds a cloud's fields to those kept: the first cloud's are taken as they are; after it,
/// a field kept stays only if the cloud has one of its name, whose values are appended.
fn keep_shared_channels(kept: &mut Vec<Channel>, mut channels: Vec<Channel>, first: bool) {
    if first {
        *kept = channels;
        return;
    }
    kept.retain_mut(|k| {
        let Some(i) = channels.iter().position(|c| c.name == k.name) else {
            return false;
        };
        k.values.append(&mut channels[i].values);
        true
    });
}
