//! The SLAM pipeline over a whole log.

use crate::config::SlamConfig;
use crate::graph_refinement::{self, GraphStats};
use crate::grid::Grid;
use crate::observation::{Observation, RangeScan};
use crate::particle_filter::ParticleFilter;
use crate::particle_filter::integrate;
use crate::{path, scan_matcher};
use hybridmap_geometry::{Pose2, Progress, angle_diff};
use rayon::prelude::*;

/// Why SLAM could not run.
#[derive(Debug, thiserror::Error)]
pub enum SlamError {
    /// The input holds no scan of the main laser.
    #[error("the log holds no laser scans to map with")]
    NoScans,
    /// A setting is out of range.
    #[error("invalid setting: {0}")]
    Config(String),
    /// A scan's odometry pose is not a number.
    #[error("scan {scan} (t = {timestamp_s} s) has a non-finite odometry pose")]
    NonFinitePose {
        /// Index of the scan in the input.
        scan: usize,
        /// Its time stamp, seconds.
        timestamp_s: f64,
    },
    /// The odometry and the beams around it span more than the largest map: a pose far off,
    /// or a building too large for the cell size.
    #[error(
        "from scan {scan} (t = {timestamp_s} s) on, the log spans {width_m:.1} x {height_m:.1} m, \
         more than the largest map: {limit}"
    )]
    MapTooLarge {
        /// Index of the first scan that makes the span too large.
        scan: usize,
        /// Its time stamp, seconds.
        timestamp_s: f64,
        /// Span along x of the odometry poses widened by the range, metres.
        width_m: f64,
        /// Span along y, metres.
        height_m: f64,
        /// Which limit it exceeds.
        limit: String,
    },
}

/// Figures of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlamStats {
    /// Scans consumed (every laser).
    pub scans: usize,
    /// Filter updates.
    pub updates: usize,
    /// Resamplings.
    pub resamples: usize,
    /// Bytes of all particles' map tiles at the end, shared tiles counted once.
    pub map_bytes: usize,
    /// Updates whose pose the walls corrected.
    pub wall_corrections: usize,
    /// Walls mapped by the wall correction.
    pub walls: usize,
    /// The pose graph's figures (zero when it is off).
    pub graph: GraphStats,
}

/// The result: the best particle's map and path.
pub struct SlamResult {
    /// The best particle's map.
    pub map: Grid,
    /// One pose per primary scan, `(timestamp, map_from_robot)`, in log order.
    pub trajectory: Vec<(f64, Pose2)>,
    /// Figures.
    pub stats: SlamStats,
}

/// Maps and localizes over `scans` (in log order). The map frame is the odometry frame at
/// the first scan.
pub fn run_slam(
    scans: &[RangeScan],
    cfg: &SlamConfig,
    progress: &dyn Progress,
) -> Result<SlamResult, SlamError> {
    check_config(cfg)?;
    check_reach(scans, cfg)?;
    let primary: Vec<usize> = (0..scans.len()).filter(|&i| scans[i].primary).collect();
    let Some(&first) = primary.first() else {
        return Err(SlamError::NoScans);
    };
    let mut filter = ParticleFilter::new(cfg, scans[first].odom_pose);
    progress.stage("grid SLAM", scans.len() as u64);
    let (updates, observations) = filter_log(&mut filter, scans, cfg, progress);

    let best = filter.best();
    let mut best_path = path::collect(&best.path);
    let mut map = best.map.clone();
    let mut graph_stats = GraphStats::default();
    if cfg.graph.enabled && best_path.len() == updates.len() {
        progress.stage("pose graph", 1);
        graph_stats = refine_by_graph(&mut map, &mut best_path, &updates, &observations, cfg);
        progress.advance(1);
    }
    let stats = SlamStats {
        scans: scans.len(),
        updates: filter.updates,
        resamples: filter.resamples,
        map_bytes: filter.map_memory_bytes(),
        wall_corrections: filter.wall_corrections,
        walls: filter.walls.walls.len(),
        graph: graph_stats,
    };
    let guesses = pose_guesses(scans, &primary, &updates, &best_path);
    let trajectory = if cfg.refine_trajectory {
        progress.stage("refine path", guesses.len() as u64);
        refined_trajectory(&map, scans, &guesses, cfg)
    } else {
        guesses
            .iter()
            .map(|&(k, p)| (scans[k].timestamp_s, p))
            .collect()
    };
    Ok(SlamResult {
        map,
        trajectory,
        stats,
    })
}

/// An error unless there are particles, the cell size lies in `(0, 1]` metres and the
/// range is positive and smaller than the largest map.
fn check_config(cfg: &SlamConfig) -> Result<(), SlamError> {
    if cfg.particles == 0
        || !(cfg.resolution_m.is_finite() && cfg.resolution_m > 0.0 && cfg.resolution_m <= 1.0)
    {
        return Err(SlamError::Config(format!(
            "{} particles at {} m cells",
            cfg.particles, cfg.resolution_m
        )));
    }
    if !(cfg.max_range_m > 0.0 && cfg.max_range_m < cfg.max_extent_m && cfg.max_extent_m <= 1e7) {
        return Err(SlamError::Config(format!(
            "max_range_m = {} and max_extent_m = {}: the range must be positive and below the \
             extent, the extent at most 10,000 km",
            cfg.max_range_m, cfg.max_extent_m
        )));
    }
    Ok(())
}

/// An error at the first scan whose odometry pose is not finite, or from which the poses,
/// widened by the range and the lasers' offsets, span more than `cfg.max_extent_m` or more
/// than `cfg.max_map_cells` cells: the map
/// could not hold what the log would draw (a corrupt pose, or a building far larger than
/// any). Checked before the filter runs, so that such a log fails at once.
fn check_reach(scans: &[RangeScan], cfg: &SlamConfig) -> Result<(), SlamError> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut reach = cfg.max_range_m;
    for (i, scan) in scans.iter().enumerate() {
        let p = scan.odom_pose;
        let offset = scan.robot_from_laser.x.hypot(scan.robot_from_laser.y);
        if !(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite() && offset.is_finite()) {
            return Err(SlamError::NonFinitePose {
                scan: i,
                timestamp_s: scan.timestamp_s,
            });
        }
        reach = reach.max(cfg.max_range_m + offset);
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
        let (width_m, height_m) = (hi[0] - lo[0] + 2.0 * reach, hi[1] - lo[1] + 2.0 * reach);
        let cells = (width_m / cfg.resolution_m).ceil() * (height_m / cfg.resolution_m).ceil();
        let limit = if width_m > cfg.max_extent_m || height_m > cfg.max_extent_m {
            format!("{} m on a side (a corrupt pose?)", cfg.max_extent_m)
        } else if cells > cfg.max_map_cells as f64 {
            format!(
                "{:.0} cells of {} m, more than max_map_cells = {} (coarser cells cover more)",
                cells, cfg.resolution_m, cfg.max_map_cells
            )
        } else {
            continue;
        };
        return Err(SlamError::MapTooLarge {
            scan: i,
            timestamp_s: scan.timestamp_s,
            width_m,
            height_m,
            limit,
        });
    }
    Ok(())
}

/// Runs the filter over the log: an update at every primary scan after the robot moved or
/// turned far enough. Returns `(scan index, odometry pose)` of every update and, when the
/// pose graph is on, what each update saw.
fn filter_log(
    filter: &mut ParticleFilter,
    scans: &[RangeScan],
    cfg: &SlamConfig,
    progress: &dyn Progress,
) -> (Vec<(usize, Pose2)>, Vec<Observation>) {
    let mut updates: Vec<(usize, Pose2)> = Vec::new();
    let mut observations: Vec<Observation> = Vec::new();
    let mut last_secondary: Option<usize> = None;
    for (i, scan) in scans.iter().enumerate() {
        if i % 256 == 0 {
            progress.advance(256.min(scans.len() - i) as u64);
        }
        if !scan.primary {
            last_secondary = Some(i);
            continue;
        }
        let due = match updates.last() {
            None => true,
            Some((_, o)) => {
                let d = o.delta_to(&scan.odom_pose);
                d.x.hypot(d.y) >= cfg.update_distance_m
                    || angle_diff(scan.odom_pose.theta, o.theta).abs() >= cfg.update_angle_rad
            }
        };
        if !due {
            continue;
        }
        let others: Vec<&RangeScan> = rear_scan(scans, i, last_secondary).into_iter().collect();
        let obs = Observation::combine(scan, &others, cfg.max_range_m, cfg.match_beams);
        let from = updates.last().map_or(scan.odom_pose, |(_, o)| *o);
        filter.update(&from, &scan.odom_pose, &obs);
        updates.push((i, scan.odom_pose));
        if cfg.graph.enabled {
            observations.push(obs);
        }
    }
    (updates, observations)
}

/// The rear scan to join the front scan `i`: of the last one before it and the first of the
/// next four scans, the nearest in time, if within 0.2 s.
fn rear_scan(scans: &[RangeScan], i: usize, last_secondary: Option<usize>) -> Option<&RangeScan> {
    let scan = &scans[i];
    let next_secondary = scans[i + 1..]
        .iter()
        .take(4)
        .position(|s| !s.primary)
        .map(|k| i + 1 + k);
    let candidates = [last_secondary, next_secondary];
    let j = candidates.iter().flatten().min_by(|a, b| {
        (scans[**a].timestamp_s - scan.timestamp_s)
            .abs()
            .total_cmp(&(scans[**b].timestamp_s - scan.timestamp_s).abs())
    })?;
    ((scans[*j].timestamp_s - scan.timestamp_s).abs() <= 0.2).then(|| &scans[*j])
}

/// Refines the best path by the pose graph; unless the graph kept the filter's path,
/// replaces the path's poses by the refined ones and rebuilds the map from them.
fn refine_by_graph(
    map: &mut Grid,
    best_path: &mut [(usize, Pose2)],
    updates: &[(usize, Pose2)],
    observations: &[Observation],
    cfg: &SlamConfig,
) -> GraphStats {
    let poses: Vec<Pose2> = best_path.iter().map(|p| p.1).collect();
    let odometry: Vec<Pose2> = updates.iter().map(|u| u.1).collect();
    let (refined, s) = graph_refinement::refine(&poses, &odometry, observations, cfg);
    if !s.kept_filter_path {
        *map = Grid::new(cfg.resolution_m, cfg.max_extent_m);
        for (pose, obs) in refined.iter().zip(observations) {
            integrate(map, pose, &obs.beams);
        }
        for (p, r) in best_path.iter_mut().zip(refined) {
            p.1 = r;
        }
    }
    s
}

/// Every primary scan `(index, pose)`: the pose of the last update before it, moved on by
/// odometry.
fn pose_guesses(
    scans: &[RangeScan],
    primary: &[usize],
    updates: &[(usize, Pose2)],
    best_path: &[(usize, Pose2)],
) -> Vec<(usize, Pose2)> {
    let mut guesses = Vec::with_capacity(primary.len());
    let mut u = 0;
    for &k in primary {
        while u + 1 < updates.len() && updates[u + 1].0 <= k {
            u += 1;
        }
        let (_, odom_at_update) = updates[u];
        let pose_at_update = best_path.get(u).map_or(odom_at_update, |p| p.1);
        guesses.push((
            k,
            pose_at_update * odom_at_update.delta_to(&scans[k].odom_pose),
        ));
    }
    guesses
}

/// Each guessed pose re-matched against the final map, kept where the match fits at least
/// half of 20 or more beams, as `(timestamp, pose)`.
fn refined_trajectory(
    map: &Grid,
    scans: &[RangeScan],
    guesses: &[(usize, Pose2)],
    cfg: &SlamConfig,
) -> Vec<(f64, Pose2)> {
    guesses
        .par_iter()
        .map(|&(k, guess)| {
            let obs = Observation::combine(&scans[k], &[], cfg.max_range_m, cfg.match_beams);
            let (pose, fit) = scan_matcher::optimize(map, &guess, &obs.matched, cfg);
            let pose = if fit.matched * 2 >= obs.matched.len() && obs.matched.len() >= 20 {
                pose
            } else {
                guess
            };
            (scans[k].timestamp_s, pose)
        })
        .collect()
}
