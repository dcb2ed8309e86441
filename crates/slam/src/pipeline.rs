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

/// An error unless there are particles and the cell size lies in `(0, 1]` metres.
fn check_config(cfg: &SlamConfig) -> Result<(), SlamError> {
    if cfg.particles == 0
        || !(cfg.resolution_m.is_finite() && cfg.resolution_m > 0.0 && cfg.resolution_m <= 1.0)
    {
        return Err(SlamError::Config(format!(
            "{} particles at {} m cells",
            cfg.particles, cfg.resolution_m
        )));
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
        *map = Grid::new(cfg.resolution_m);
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
