//! Trajectory errors: the absolute trajectory error after the best rigid alignment in the
//! plane, and the relative errors per metre travelled.

use hybridmap_geometry::{Point2, Pose2, angle_diff};
use serde::Serialize;

/// Why two trajectories cannot be compared.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// Too few poses share a timestamp.
    #[error("only {0} poses of the estimate have a truth pose within {1} s; at least 2 are needed")]
    TooFewMatches(usize, f64),
}

/// The errors of an estimated trajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrajectoryErrors {
    /// Estimated poses matched to a truth pose.
    pub matched: usize,
    /// Root mean square of the position errors after alignment, metres.
    pub ate_rmse_m: f64,
    /// Largest position error after alignment, metres.
    pub ate_max_m: f64,
    /// Root mean square of the heading errors after alignment, degrees.
    pub rotation_rmse_deg: f64,
    /// Mean translation error of relative motions, per metre travelled (m/m).
    pub relative_translation_per_m: f64,
    /// Mean rotation error of relative motions, degrees per metre travelled.
    pub relative_rotation_deg_per_m: f64,
    /// Length of the truth path over the matched poses, metres.
    pub path_length_m: f64,
    /// The alignment applied to the estimate: `truth_from_estimate`.
    pub alignment: Pose2,
}

/// The rigid motion of the plane that best maps the points `a` onto `b` (least squares).
pub fn align(a: &[Point2], b: &[Point2]) -> Pose2 {
    let n = a.len().max(1) as f64;
    let ca = a.iter().fold(Point2::origin(), |s, p| s + p.coords / n);
    let cb = b.iter().fold(Point2::origin(), |s, p| s + p.coords / n);
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (p, q) in a.iter().zip(b) {
        let (u, v) = (p - ca, q - cb);
        sxx += u.x * v.x + u.y * v.y;
        sxy += u.x * v.y - u.y * v.x;
    }
    let theta = sxy.atan2(sxx);
    let rotated = Pose2::new(0.0, 0.0, theta).transform_point(ca);
    Pose2::new(cb.x - rotated.x, cb.y - rotated.y, theta)
}

/// Compares `estimate` with `truth` (both `(timestamp, pose)`, sorted by time): each estimated
/// pose is matched to the truth pose nearest in time within `max_dt_s`; relative errors are
/// taken over stretches of `segment_m` metres of the truth path.
pub fn evaluate_trajectory(
    estimate: &[(f64, Pose2)],
    truth: &[(f64, Pose2)],
    max_dt_s: f64,
    segment_m: f64,
) -> Result<TrajectoryErrors, EvalError> {
    let mut pairs: Vec<(Pose2, Pose2)> = Vec::new();
    for (t, e) in estimate {
        let k = truth.partition_point(|(s, _)| s < t);
        let best = [k.checked_sub(1), Some(k)]
            .into_iter()
            .flatten()
            .filter(|&i| i < truth.len())
            .min_by(|&i, &j| (truth[i].0 - t).abs().total_cmp(&(truth[j].0 - t).abs()));
        if let Some(i) = best.filter(|&i| (truth[i].0 - t).abs() <= max_dt_s) {
            pairs.push((*e, truth[i].1));
        }
    }
    if pairs.len() < 2 {
        return Err(EvalError::TooFewMatches(pairs.len(), max_dt_s));
    }
    let est_pts: Vec<Point2> = pairs.iter().map(|(e, _)| e.translation()).collect();
    let true_pts: Vec<Point2> = pairs.iter().map(|(_, g)| g.translation()).collect();
    let alignment = align(&est_pts, &true_pts);
    let aligned: Vec<Pose2> = pairs.iter().map(|(e, _)| alignment * *e).collect();
    let n = pairs.len() as f64;
    let (mut sq, mut max, mut rot_sq) = (0.0, 0.0f64, 0.0);
    for (a, (_, g)) in aligned.iter().zip(&pairs) {
        let d = (a.translation() - g.translation()).norm();
        sq += d * d;
        max = max.max(d);
        rot_sq += angle_diff(a.theta, g.theta).powi(2);
    }
    // Relative errors over stretches of the truth path.
    let mut along = vec![0.0; pairs.len()];
    for i in 1..pairs.len() {
        along[i] = along[i - 1] + (pairs[i].1.translation() - pairs[i - 1].1.translation()).norm();
    }
    let (mut rel_t, mut rel_r, mut count) = (0.0, 0.0, 0usize);
    let mut j = 0;
    for i in 0..pairs.len() {
        j = j.max(i);
        while j < pairs.len() && along[j] - along[i] < segment_m {
            j += 1;
        }
        if j >= pairs.len() {
            break;
        }
        let length = along[j] - along[i];
        let de = pairs[i].0.delta_to(&pairs[j].0);
        let dg = pairs[i].1.delta_to(&pairs[j].1);
        let err = dg.delta_to(&de);
        rel_t += err.translation().coords.norm() / length;
        rel_r += err.theta.abs().to_degrees() / length;
        count += 1;
    }
    let c = count.max(1) as f64;
    Ok(TrajectoryErrors {
        matched: pairs.len(),
        ate_rmse_m: (sq / n).sqrt(),
        ate_max_m: max,
        rotation_rmse_deg: (rot_sq / n).sqrt().to_degrees(),
        relative_translation_per_m: rel_t / c,
        relative_rotation_deg_per_m: rel_r / c,
        path_length_m: *along.last().unwrap_or(&0.0),
        alignment,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn circle(n: usize) -> Vec<(f64, Pose2)> {
        (0..n)
            .map(|i| {
                let a = i as f64 * 0.05;
                (
                    i as f64 * 0.1,
                    Pose2::new(
                        3.0 * a.cos(),
                        3.0 * a.sin(),
                        a + std::f64::consts::FRAC_PI_2,
                    ),
                )
            })
            .collect()
    }

    proptest! {
        #[test]
        fn a_rigidly_moved_copy_has_no_error(x in -10.0..10.0f64, y in -10.0..10.0f64, t in -3.0..3.0f64) {
            let truth = circle(200);
            let moved = Pose2::new(x, y, t);
            let est: Vec<(f64, Pose2)> = truth.iter().map(|(s, p)| (*s, moved * *p)).collect();
            let e = evaluate_trajectory(&est, &truth, 1e-6, 1.0).expect("matches");
            prop_assert!(e.ate_rmse_m < 1e-9 && e.rotation_rmse_deg < 1e-6 && e.relative_translation_per_m < 1e-9);
            prop_assert!(angle_diff(e.alignment.theta, -t).abs() < 1e-9);
        }
    }

    #[test]
    fn a_constant_offset_across_the_path_is_measured() {
        let truth: Vec<(f64, Pose2)> = (0..100)
            .map(|i| (i as f64, Pose2::new(i as f64 * 0.1, 0.0, 0.0)))
            .collect();
        let est: Vec<(f64, Pose2)> = truth
            .iter()
            .enumerate()
            .map(|(i, (s, p))| {
                (
                    *s,
                    Pose2::new(p.x, if i % 2 == 0 { 0.05 } else { -0.05 }, 0.0),
                )
            })
            .collect();
        let e = evaluate_trajectory(&est, &truth, 0.01, 1.0).expect("matches");
        assert!((e.ate_rmse_m - 0.05).abs() < 1e-3, "{e:?}");
        assert_eq!(e.matched, 100);
        assert!(evaluate_trajectory(&est[..1], &truth, 0.01, 1.0).is_err());
    }
}
