//! Global consistency after the filter: a pose graph over the best particle's updates.
//!
//! A particle filter closes a loop by keeping the particles whose pose fits the old map
//! when the robot comes back; the drift gathered around the loop stays in the path, as a
//! jump where the loop closed and as bent corridors before it. Here the path is rebuilt from
//! relative measurements that do not carry those jumps, and then optimized as a whole:
//!
//! - odometry between consecutive updates, with the motion model's uncertainty;
//! - scan matching of each update against the one before it, started from the odometry;
//! - loop closures: each update matched against a submap of the updates around an earlier
//!   visit of the same place (found near it on the filter's path, after enough travel),
//!   started from the filter's relative pose, kept when most beams fit; weighted robustly.
//!
//! A match's information comes from the scan's geometry (point-to-line, from the normals
//! of neighbouring beam ends), so a corridor constrains the pose across it and its heading,
//! and leaves the distance along it to the odometry.

use crate::config::{GraphConfig, SlamConfig};
use crate::grid::Grid;
use crate::observation::{Observation, ScanPoints};
use crate::pose_graph::{Constraint, PoseGraph};
use crate::scan_matcher;
use hybridmap_geometry::{Pose2, angle_diff};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Figures of the refinement.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GraphStats {
    /// Loop closure candidates tried.
    pub loop_candidates: usize,
    /// Loop closures kept.
    pub loop_closures: usize,
    /// Gauss-Newton iterations.
    pub iterations: usize,
    /// Whether the loop closures agreed with the filter's path, which was kept.
    pub kept_filter_path: bool,
}

/// Information of a scan match: the sum over beam ends with a well-defined surface normal
/// of the point-to-line terms, divided by the dependency. It is expressed in the robot
/// frame of the scan, as the pose graph's errors are: a small motion `(dx, dy, dtheta)` of the
/// scan moves an end `p` with normal `n` by `n.(dx, dy) + dtheta (p x n)` off its surface.
fn match_information(points: &ScanPoints, gcfg: &GraphConfig) -> Matrix3<f64> {
    let ends = &points.ends;
    let mut info = Matrix3::zeros();
    for k in 1..ends.len().saturating_sub(1) {
        let (a, p, b) = (ends[k - 1], ends[k], ends[k + 1]);
        if (a - p).norm() > 0.3 || (b - p).norm() > 0.3 {
            continue;
        }
        let d = b - a;
        let len = d.norm();
        if len < 1e-6 {
            continue;
        }
        let (nx, ny) = (-d.y / len, d.x / len);
        let row = Vector3::new(nx, ny, p.x * ny - p.y * nx);
        info += row * row.transpose();
    }
    info / (gcfg.beam_sigma_m * gcfg.beam_sigma_m * gcfg.beam_dependency)
}

/// Information of the odometry between two updates: the motion model's noise, plus a floor.
fn odometry_information(delta: &Pose2, cfg: &SlamConfig) -> Matrix3<f64> {
    let dist = delta.x.hypot(delta.y);
    let turn = delta.theta.abs();
    let sigma_t = cfg.alpha_trans_trans * dist + cfg.alpha_trans_rot * turn + 0.01;
    let sigma_r = cfg.alpha_rot_rot * turn + cfg.alpha_rot_trans * dist + 0.005;
    Matrix3::from_diagonal(&Vector3::new(
        1.0 / (sigma_t * sigma_t),
        1.0 / (sigma_t * sigma_t),
        1.0 / (sigma_r * sigma_r),
    ))
}

/// A grid of the given updates' beam ends, in the frame of `center`. Only the ends are
/// recorded: the matcher looks at occupied cells alone, and tracing the free space of every
/// beam would cost most of the refinement's time.
fn submap(
    members: &[usize],
    center: &Pose2,
    path: &[Pose2],
    obs: &[Observation],
    cfg: &SlamConfig,
) -> Grid {
    let mut grid = Grid::new(cfg.resolution_m, cfg.max_extent_m);
    let inverse = center.inverse();
    let ends: Vec<(f64, f64)> = members
        .iter()
        .flat_map(|&m| {
            let pose = inverse * path[m];
            obs[m].beams.ends.iter().map(move |e| {
                let p = pose.transform_point(*e);
                (p.x, p.y)
            })
        })
        .collect();
    grid.reserve_covering(ends.iter().copied());
    for e in ends {
        grid.integrate_beam(e, e, true);
    }
    grid
}

/// Matches `obs` against `map` from `guess`; the pose found and the match's information,
/// or None when too few beams fit or the match is ambiguous.
///
/// With `search` (metres, radians), a second match starts from the best of a coarse grid of
/// offsets around the guess (scored on a quarter of the beams). Where both end at one pose,
/// or the guess's match scores at least as well, the guess's match stands; a match away
/// from the guess replaces it only when it scores clearly better, since repeated structure
/// (doors along a corridor, a row of desks) fits almost as well one period away.
fn matched(
    map: &Grid,
    guess: &Pose2,
    obs: &Observation,
    search: Option<(f64, f64)>,
    cfg: &SlamConfig,
) -> Option<(Pose2, Matrix3<f64>)> {
    let gcfg = &cfg.graph;
    if obs.matched.len() < 20 {
        return None;
    }
    let enough = |fit: &scan_matcher::Fit| {
        fit.matched as f64 >= gcfg.min_matched_fraction * obs.matched.len() as f64
    };
    let (mut pose, near) = scan_matcher::optimize(map, guess, &obs.matched, cfg);
    let clear = near.matched as f64 >= gcfg.clear_matched_fraction * obs.matched.len() as f64;
    let search = search.filter(|_| !clear);
    if let Some(start) = search.map(|reach| coarse_start(map, guess, obs, reach, cfg)) {
        let (far_pose, far) = scan_matcher::optimize(map, &start, &obs.matched, cfg);
        let same = (far_pose.translation() - pose.translation()).norm() < 0.1
            && angle_diff(far_pose.theta, pose.theta).abs() < 0.02;
        if !same && far.score > near.score {
            if far.score < gcfg.ambiguity_ratio * near.score || !enough(&far) {
                return None;
            }
            pose = far_pose;
        } else if !enough(&near) {
            return None;
        }
    } else if !enough(&near) {
        return None;
    }
    Some((pose, match_information(&obs.matched, gcfg)))
}

/// The best start on a grid of offsets within `reach` (metres, radians) of `guess`.
fn coarse_start(
    map: &Grid,
    guess: &Pose2,
    obs: &Observation,
    (reach_m, reach_rad): (f64, f64),
    cfg: &SlamConfig,
) -> Pose2 {
    let sparse = obs.matched.every(4);
    const STEPS: i32 = 4;
    let mut start = *guess;
    let mut best = f64::NEG_INFINITY;
    for it in -STEPS..=STEPS {
        let theta = guess.theta + reach_rad * it as f64 / STEPS as f64;
        for iy in -STEPS..=STEPS {
            for ix in -STEPS..=STEPS {
                let candidate = Pose2::new(
                    guess.x + reach_m * ix as f64 / STEPS as f64,
                    guess.y + reach_m * iy as f64 / STEPS as f64,
                    theta,
                );
                let score = scan_matcher::fit(map, &candidate, &sparse, cfg).score;
                if score > best {
                    best = score;
                    start = candidate;
                }
            }
        }
    }
    start
}

/// The refined poses of the updates: `path` is the filter's, `odometry` the odometry pose at
/// each update, `obs` what each update saw.
pub(crate) fn refine(
    path: &[Pose2],
    odometry: &[Pose2],
    obs: &[Observation],
    cfg: &SlamConfig,
) -> (Vec<Pose2>, GraphStats) {
    let gcfg = &cfg.graph;
    let n = path.len().min(odometry.len()).min(obs.len());
    let mut stats = GraphStats::default();
    if n < 2 {
        return (path.to_vec(), stats);
    }
    let mut constraints = Vec::new();

    // Odometry, and the filter's own step (matched against its map) between consecutive
    // updates, the latter as firm as the scan's geometry makes it.
    for k in 1..n {
        let delta = odometry[k - 1].delta_to(&odometry[k]);
        constraints.push(Constraint {
            from: k - 1,
            to: k,
            relative: delta,
            information: odometry_information(&delta, cfg),
            robust: false,
        });
        let step = path[k - 1].delta_to(&path[k]);
        constraints.push(Constraint {
            from: k - 1,
            to: k,
            relative: step,
            information: match_information(&obs[k].matched, gcfg),
            robust: true,
        });
    }

    // Loop closures found on the filter's path, the graph optimized, and the loop closures
    // searched again from the better poses.
    let sequential = constraints.len();
    let mut graph = PoseGraph {
        poses: path[..n].to_vec(),
        constraints,
    };
    let raw: Vec<Constraint> = graph.constraints.clone();
    for round in 0..gcfg.rounds.max(1) {
        // Each round calibrates from the raw information, so that scales do not compound.
        graph.constraints = raw.clone();
        let (loops, candidates) = loop_closures(&graph.poses, obs, cfg);
        stats.loop_candidates = candidates;
        // A path the loop closures agree with is kept: the filter anchored it to its own
        // map, and the graph could only add the noise of its constraints.
        if round == 0 && !inconsistent(&graph.poses, &loops, gcfg) {
            stats.loop_closures = loops.len();
            stats.kept_filter_path = true;
            return (path.to_vec(), stats);
        }
        graph.constraints.extend(loops);
        // The noise of each kind of constraint is estimated from its residuals: after each
        // optimization, a kind's information is scaled so that its median squared error is
        // the median of a chi-square with 3 degrees of freedom.
        stats.iterations += graph.optimize(gcfg.iterations).iterations;
        calibrate(&mut graph, sequential);
        stats.iterations += graph.optimize(gcfg.iterations).iterations;
        // Loop closures the optimized graph cannot agree with were wrong matches: drop them
        // and optimize again without them.
        let chi2: Vec<f64> = graph.constraints.iter().map(|c| graph.chi2(c)).collect();
        let before = graph.constraints.len();
        let mut k = 0;
        graph.constraints.retain(|_| {
            k += 1;
            k <= sequential || chi2[k - 1] <= gcfg.max_loop_chi2
        });
        stats.loop_closures = graph.constraints.len() - sequential;
        if graph.constraints.len() < before {
            stats.iterations += graph.optimize(gcfg.iterations).iterations;
        }
    }
    let mut poses = graph.poses;
    poses.extend_from_slice(&path[n..]);
    (poses, stats)
}

/// Whether the loop closures show the path inconsistent: enough of them, and the 90th
/// percentile of their disagreement with the path's relative poses above the limit.
fn inconsistent(poses: &[Pose2], loops: &[Constraint], gcfg: &GraphConfig) -> bool {
    if loops.len() < 10 {
        return false;
    }
    let mut gaps: Vec<f64> = loops
        .iter()
        .map(|c| {
            let on_path = poses[c.from].delta_to(&poses[c.to]);
            (on_path.translation() - c.relative.translation()).norm()
        })
        .collect();
    gaps.sort_by(f64::total_cmp);
    gaps[gaps.len() * 9 / 10] > gcfg.consistent_gap_m
}

/// Scales the information of each kind of constraint (odometry at even and the filter's
/// steps at odd indices below `sequential`, loop closures above) so that its median squared
/// Mahalanobis error becomes that of a chi-square with 3 degrees of freedom.
fn calibrate(graph: &mut PoseGraph, sequential: usize) {
    const CHI2_3_MEDIAN: f64 = 2.366;
    let kind = |k: usize| if k >= sequential { 2 } else { k % 2 };
    for which in 0..3 {
        let mut chi2: Vec<f64> = (0..graph.constraints.len())
            .filter(|&k| kind(k) == which)
            .map(|k| graph.chi2(&graph.constraints[k]))
            .collect();
        if chi2.len() < 10 {
            continue;
        }
        chi2.sort_by(f64::total_cmp);
        let median = chi2[chi2.len() / 2];
        if median <= 0.0 {
            continue;
        }
        let scale = (CHI2_3_MEDIAN / median).clamp(1e-3, 1e3);
        for (k, c) in graph.constraints.iter_mut().enumerate() {
            if kind(k) == which {
                c.information *= scale;
            }
        }
    }
}

/// Loop closures at the given poses, and the number of candidates tried: for each update,
/// the nearest earlier update of each earlier visit of its surroundings.
fn loop_closures(
    poses: &[Pose2],
    obs: &[Observation],
    cfg: &SlamConfig,
) -> (Vec<Constraint>, usize) {
    let gcfg = &cfg.graph;
    let n = poses.len();
    let distance = |a: usize, b: usize| (poses[a].x - poses[b].x).hypot(poses[a].y - poses[b].y);
    let mut travel = vec![0.0; n];
    for k in 1..n {
        travel[k] = travel[k - 1] + distance(k - 1, k);
    }
    let mut by_center: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for j in 0..n {
        let mut run_best: Option<(usize, f64)> = None;
        for i in 0..j {
            let d = distance(i, j);
            if travel[j] - travel[i] >= gcfg.loop_min_travel_m && d <= gcfg.loop_search_radius_m {
                if run_best.is_none_or(|(_, bd)| d < bd) {
                    run_best = Some((i, d));
                }
            } else if let Some((bi, _)) = run_best.take() {
                by_center.entry(bi).or_default().push(j);
            }
        }
        if let Some((bi, _)) = run_best {
            by_center.entry(bi).or_default().push(j);
        }
    }
    let candidates = by_center.values().map(Vec::len).sum();
    let centers: Vec<(usize, Vec<usize>)> = by_center.into_iter().collect();
    let loops: Vec<Vec<Constraint>> = centers
        .par_iter()
        .map(|(i, js)| {
            let members: Vec<usize> = (0..n)
                .filter(|&m| (travel[m] - travel[*i]).abs() <= gcfg.submap_travel_m)
                .collect();
            let map = submap(&members, &poses[*i], poses, obs, cfg);
            js.iter()
                .filter_map(|&j| {
                    let guess = poses[*i].delta_to(&poses[j]);
                    let reach = (gcfg.max_loop_correction_m, gcfg.max_loop_turn_rad);
                    let (relative, information) = matched(&map, &guess, &obs[j], Some(reach), cfg)?;
                    let moved = (relative.translation() - guess.translation()).norm();
                    let turned = angle_diff(relative.theta, guess.theta).abs();
                    (moved <= gcfg.max_loop_correction_m && turned <= gcfg.max_loop_turn_rad)
                        .then_some(Constraint {
                            from: *i,
                            to: j,
                            relative,
                            information,
                            robust: true,
                        })
                })
                .collect()
        })
        .collect();
    (loops.into_iter().flatten().collect(), candidates)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::Point2;

    /// A ring corridor around a central block, with door recesses along its outer walls.
    fn walls() -> Vec<(Point2, Point2)> {
        let p = Point2::new;
        let mut w = vec![
            (p(-7.0, -5.0), p(7.0, -5.0)),
            (p(7.0, -5.0), p(7.0, 5.0)),
            (p(7.0, 5.0), p(-7.0, 5.0)),
            (p(-7.0, 5.0), p(-7.0, -5.0)),
            (p(-4.0, -2.0), p(4.0, -2.0)),
            (p(4.0, -2.0), p(4.0, 2.0)),
            (p(4.0, 2.0), p(-4.0, 2.0)),
            (p(-4.0, 2.0), p(-4.0, -2.0)),
        ];
        for x in [-5.0, -1.5, 2.5, 5.5] {
            w.push((p(x, 5.0), p(x, 4.7)));
            w.push((p(x + 0.4, -5.0), p(x + 0.4, -4.7)));
        }
        for y in [-3.5, 0.5, 3.0] {
            w.push((p(7.0, y), p(6.7, y)));
            w.push((p(-7.0, y + 0.3), p(-6.7, y + 0.3)));
        }
        w
    }

    /// What a 360 degree scanner sees from `pose`: 360 beams cast against the walls.
    fn observe(pose: &Pose2) -> Observation {
        let walls = walls();
        let mut beams = ScanPoints::default();
        for k in 0..360 {
            let a = (k as f64).to_radians();
            let (s, c) = (pose.theta + a).sin_cos();
            let mut range = f64::INFINITY;
            for (u, v) in &walls {
                let (ex, ey) = (v.x - u.x, v.y - u.y);
                let den = c * ey - s * ex;
                if den.abs() < 1e-12 {
                    continue;
                }
                let (wx, wy) = (u.x - pose.x, u.y - pose.y);
                let t = (wx * ey - wy * ex) / den;
                let along = (wx * s - wy * c) / den;
                if t > 0.05 && (0.0..=1.0).contains(&along) {
                    range = range.min(t);
                }
            }
            if range < 20.0 {
                beams.origins.push(Point2::origin());
                beams
                    .ends
                    .push(Point2::new(range * a.cos(), range * a.sin()));
            }
        }
        Observation {
            matched: beams.clone(),
            beams,
        }
    }

    /// Two laps of the ring, every 0.3 m, counter-clockwise.
    fn tour() -> Vec<Pose2> {
        let corners = [(-5.5, -3.5), (5.5, -3.5), (5.5, 3.5), (-5.5, 3.5)];
        let mut poses = Vec::new();
        for _ in 0..2 {
            for k in 0..4 {
                let (a, b) = (corners[k], corners[(k + 1) % 4]);
                let (dx, dy): (f64, f64) = (b.0 - a.0, b.1 - a.1);
                let steps = (dx.hypot(dy) / 0.3).round() as usize;
                for s in 0..steps {
                    let t = s as f64 / steps as f64;
                    poses.push(Pose2::new(a.0 + t * dx, a.1 + t * dy, dy.atan2(dx)));
                }
            }
        }
        poses
    }

    /// The path driven with a heading bias on every step.
    fn drifted(truth: &[Pose2], bias_rad: f64) -> Vec<Pose2> {
        let mut out = vec![truth[0]];
        for k in 1..truth.len() {
            let step = truth[k - 1].delta_to(&truth[k]);
            let last = out[k - 1];
            out.push(last * Pose2::new(step.x, step.y, step.theta + bias_rad));
        }
        out
    }

    fn worst_error(a: &[Pose2], b: &[Pose2]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p.translation() - q.translation()).norm())
            .fold(0.0, f64::max)
    }

    /// The tour, what it saw, and the default settings.
    fn scene() -> (Vec<Pose2>, Vec<Observation>, SlamConfig) {
        let truth = tour();
        let obs = truth.iter().map(observe).collect();
        (truth, obs, SlamConfig::default())
    }

    #[test]
    fn a_drifted_path_is_pulled_back_by_its_loop_closures() {
        let (truth, obs, cfg) = scene();
        let path = drifted(&truth, 0.0006);
        let odometry = drifted(&truth, 0.0012);
        let before = worst_error(&path, &truth);
        let (refined, stats) = refine(&path, &odometry, &obs, &cfg);
        let after = worst_error(&refined, &truth);
        assert!(!stats.kept_filter_path, "{stats:?}");
        assert!(stats.loop_closures > 50, "{stats:?}");
        assert!(before > 0.4, "the test needs drift: {before}");
        assert!(
            after < 0.1,
            "worst error {before:.3} -> {after:.3} m, {stats:?}"
        );
    }

    #[test]
    fn a_consistent_path_is_kept() {
        let (truth, obs, cfg) = scene();
        let odometry = drifted(&truth, 0.002);
        let (refined, stats) = refine(&truth, &odometry, &obs, &cfg);
        assert!(stats.kept_filter_path, "{stats:?}");
        assert_eq!(refined, truth);
    }
}
