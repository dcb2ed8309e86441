//! Line segments of one planar range scan, by split-and-merge.

use super::{FittedSegment, LineFit, fit_line};
use hybridmap_geometry::{Point2, Segment2};
use serde::{Deserialize, Serialize};

/// Chi-square quantile for 2 degrees of freedom at 99 %: two neighbouring pieces of a scan are
/// one line when fitting one line to both adds less than this many `merge_noise_m²` to the sum
/// of squared residuals of their two lines.
const MERGE_CHI2: f64 = 9.21;

/// Settings of [`split_and_merge`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScanLineConfig {
    /// Neighbouring points farther apart than `max_point_gap_m + max_point_gap_per_range *
    /// range` (the range of the nearer one) start a new run; metres.
    pub max_point_gap_m: f64,
    /// The part of the largest gap between neighbouring points that grows with the range,
    /// metres per metre of range (beams spread apart with the distance).
    pub max_point_gap_per_range: f64,
    /// A piece is split at its point farthest from the chord when that point is farther than
    /// this; metres.
    pub split_distance_m: f64,
    /// Standard deviation of the points' noise across a wall, metres: two neighbouring pieces
    /// are merged when one line fits them both within what this noise explains.
    pub merge_noise_m: f64,
    /// Segments with fewer points are dropped.
    pub min_points: usize,
    /// Segments shorter than this are dropped; metres.
    pub min_length_m: f64,
}

impl Default for ScanLineConfig {
    fn default() -> Self {
        ScanLineConfig {
            max_point_gap_m: 0.2,
            max_point_gap_per_range: 0.03,
            split_distance_m: 0.03,
            merge_noise_m: 0.015,
            min_points: 5,
            min_length_m: 0.2,
        }
    }
}

/// Distance of `p` from the infinite line through `a` and `b` (from `a` when they coincide).
fn distance_to_line(p: &Point2, a: &Point2, b: &Point2) -> f64 {
    let ab = b - a;
    let len = ab.norm();
    if len < 1e-12 {
        (p - a).norm()
    } else {
        ab.perp(&(p - a)).abs() / len
    }
}

/// Line segments of one planar scan by split-and-merge.
///
/// `points` are the scan's points in beam order, in the sensor's frame (the sensor at the
/// origin: the range of a point is its distance from the origin, which widens the gap allowed
/// between neighbours). Non-finite points are skipped; the points around them are neighbours
/// if they are close enough. The sequence is not closed: for a full turn, start it where a
/// wall ends or the first wall comes out in two pieces.
///
/// Returns the segments in scan order.
pub fn split_and_merge(points: &[Point2], config: &ScanLineConfig) -> Vec<FittedSegment> {
    let finite: Vec<Point2> = points
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .copied()
        .collect();
    let jump = |p: &Point2, q: &Point2| {
        let range = p.coords.norm().min(q.coords.norm());
        (p - q).norm() > config.max_point_gap_m + config.max_point_gap_per_range * range
    };
    let mut segments = Vec::new();
    let mut start = 0;
    for i in 1..=finite.len() {
        if i == finite.len() || jump(&finite[i - 1], &finite[i]) {
            run_segments(&finite[start..i], config, &mut segments);
            start = i;
        }
    }
    segments
}

/// Split, merge and fit one run of neighbouring points; appends its segments to `out`.
fn run_segments(run: &[Point2], config: &ScanLineConfig, out: &mut Vec<FittedSegment>) {
    if run.len() < 2 {
        return;
    }
    // Split: pieces as inclusive index ranges, neighbours sharing the point they were split at.
    let mut pieces: Vec<(usize, usize)> = Vec::new();
    let mut stack = vec![(0, run.len() - 1)];
    while let Some((s, e)) = stack.pop() {
        if e >= s + 2 {
            if let Some(k) = split_point(&run[s..=e], config.split_distance_m) {
                stack.push((s + k, e));
                stack.push((s, s + k));
                continue;
            }
        }
        pieces.push((s, e));
    }
    // Merge: neighbouring pieces that one line fits about as well as two, cheapest pair
    // first, so that a burst of noise split into short pieces is absorbed by the long pieces
    // around it rather than left standing in a left-to-right pass.
    let sse = |s: usize, e: usize| fit_line(&run[s..=e]).map_or(0.0, |f| f.sse);
    let allowed = MERGE_CHI2 * config.merge_noise_m * config.merge_noise_m;
    let mut merged = pieces;
    let cost = |merged: &[(usize, usize)], i: usize| {
        let (a, b) = (merged[i], merged[i + 1]);
        sse(a.0, b.1) - sse(a.0, a.1) - sse(b.0, b.1)
    };
    let mut costs: Vec<f64> = (0..merged.len().saturating_sub(1))
        .map(|i| cost(&merged, i))
        .collect();
    while let Some((i, &c)) = costs.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)) {
        if c > allowed {
            break;
        }
        merged[i].1 = merged[i + 1].1;
        merged.remove(i + 1);
        costs.remove(i);
        if i < costs.len() {
            costs[i] = cost(&merged, i);
        }
        if i > 0 {
            costs[i - 1] = cost(&merged, i - 1);
        }
    }
    let merged = absorb_short_pieces(run, merged, config);
    // The point two pieces share belongs to the fit of the one whose line passes nearer
    // (without it); both still end at its projection.
    let off = |s: usize, e: usize, p: &Point2| {
        if e < s + 1 {
            return 0.0;
        }
        fit_line(&run[s..=e]).map_or(0.0, |f| (p - f.centroid).perp(&f.direction).abs())
    };
    let left_owns: Vec<bool> = merged
        .windows(2)
        .map(|w| {
            let k = w[0].1;
            off(w[0].0, k - 1, &run[k]) <= off(k + 1, w[1].1, &run[k])
        })
        .collect();
    for (i, &(s, e)) in merged.iter().enumerate() {
        let fs = if i > 0 && left_owns[i - 1] { s + 1 } else { s };
        let fe = if i + 1 < merged.len() && !left_owns[i] {
            e - 1
        } else {
            e
        };
        if fe < fs {
            continue;
        }
        let count = fe - fs + 1;
        if count < config.min_points.max(2) {
            continue;
        }
        let Some(fit) = fit_line(&run[fs..=fe]) else {
            continue;
        };
        let project =
            |p: &Point2| fit.centroid + fit.direction * (p - fit.centroid).dot(&fit.direction);
        let segment = Segment2::new(project(&run[s]), project(&run[e]));
        if segment.length() < config.min_length_m {
            continue;
        }
        out.push(FittedSegment {
            segment,
            points: count,
            rms_m: (fit.sse / count as f64).sqrt(),
        });
    }
}

/// Gives the points of a piece too short to stand as a segment (such as the few points right
/// at a corner, split off by noise) to its two neighbours, at the break that fits them best,
/// when each neighbour's line passes within `split_distance_m` (RMS) of the points it gets.
/// Pieces that do not fit stay, to be dropped as too short.
fn absorb_short_pieces(
    run: &[Point2],
    mut pieces: Vec<(usize, usize)>,
    config: &ScanLineConfig,
) -> Vec<(usize, usize)> {
    let short = |&(s, e): &(usize, usize)| {
        e - s + 1 < config.min_points.max(2) || (run[e] - run[s]).norm() < config.min_length_m
    };
    let rms_from = |line: &LineFit, points: &[Point2]| {
        let sum: f64 = points
            .iter()
            .map(|p| (p - line.centroid).perp(&line.direction).powi(2))
            .sum();
        (sum / points.len().max(1) as f64).sqrt()
    };
    let mut i = 1;
    while i + 1 < pieces.len() {
        let (left, middle, right) = (pieces[i - 1], pieces[i], pieces[i + 1]);
        if !short(&middle) || short(&left) || short(&right) {
            i += 1;
            continue;
        }
        let (Some(left_line), Some(right_line)) = (
            fit_line(&run[left.0..=left.1]),
            fit_line(&run[right.0..=right.1]),
        ) else {
            i += 1;
            continue;
        };
        let best = (middle.0..=middle.1)
            .map(|k| {
                (
                    k,
                    rms_from(&left_line, &run[middle.0..=k]),
                    rms_from(&right_line, &run[k..=middle.1]),
                )
            })
            .min_by(|a, b| (a.1 * a.1 + a.2 * a.2).total_cmp(&(b.1 * b.1 + b.2 * b.2)));
        match best {
            Some((k, l, r)) if l <= config.split_distance_m && r <= config.split_distance_m => {
                pieces[i - 1].1 = k;
                pieces[i + 1].0 = k;
                pieces.remove(i);
            }
            _ => i += 1,
        }
    }
    pieces
}

/// Where to split a piece (at least three points), as an index into it: the point farthest
/// from the chord, when farther than `split_distance_m`. A point's distance is taken as the
/// median of its own and its two neighbours' here, so that one stray point does not split a
/// wall; the piece is then split at the farthest of the chosen point and its neighbours.
fn split_point(piece: &[Point2], split_distance_m: f64) -> Option<usize> {
    let (first, last) = (piece.first()?, piece.last()?);
    let e = piece.len() - 1;
    let distance = |k: usize| {
        if k == 0 || k == e {
            0.0
        } else {
            distance_to_line(&piece[k], first, last)
        }
    };
    let median3 = |a: f64, b: f64, c: f64| a.min(b).max(a.max(b).min(c));
    let (mut best, mut best_distance) = (0, f64::NEG_INFINITY);
    let (mut previous, mut current) = (0.0, distance(1));
    for k in 1..e {
        let next = distance(k + 1);
        let robust = median3(previous, current, next);
        if robust > best_distance {
            best = k;
            best_distance = robust;
        }
        previous = current;
        current = next;
    }
    if best_distance <= split_distance_m {
        return None;
    }
    (best - 1..=best + 1)
        .filter(|&k| k > 0 && k < e)
        .max_by(|&a, &b| distance(a).total_cmp(&distance(b)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lines::test_support::*;
    use crate::lines::{SplitMix64, walls};
    use hybridmap_geometry::Vector2;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    #[test]
    fn rectangular_room_gives_four_walls() {
        let room = rectangle(-2.0, -1.5, 4.0, 2.5);
        // Start just past the lower left corner, so that no wall is cut at the seam.
        let start = (-1.5f64).atan2(-2.0) + 1e-4;
        for seed in 0..100 {
            let points = scan(&room, 1440, start, 0.01, seed);
            let lines = split_and_merge(&points, &ScanLineConfig::default());
            assert_eq!(lines.len(), 4, "seed {seed}: {lines:#?}");
            for truth in &room {
                let error = endpoint_error(&lines, truth);
                assert!(error < 0.06, "seed {seed}: wall {truth:?} off by {error} m");
            }
            for line in &lines {
                assert!(
                    line.rms_m > 0.003 && line.rms_m < 0.015,
                    "rms {}",
                    line.rms_m
                );
                assert!(line.points > 100);
            }
            assert_eq!(walls(&lines, 1.0).len(), 4);
        }
    }

    #[test]
    fn noise_free_scan_is_exact() {
        let room = rectangle(-2.0, -1.5, 4.0, 2.5);
        let start = (-1.5f64).atan2(-2.0) + 1e-4;
        let lines = split_and_merge(
            &scan(&room, 1440, start, 0.0, 0),
            &ScanLineConfig::default(),
        );
        assert_eq!(lines.len(), 4);
        for line in &lines {
            assert!(line.rms_m < 1e-9);
            let on_a_wall = room.iter().any(|w| {
                w.distance_to_point(&line.segment.a) < 1e-6
                    && w.distance_to_point(&line.segment.b) < 1e-6
            });
            assert!(on_a_wall, "{line:?}");
        }
    }

    #[test]
    fn non_finite_points_are_skipped() {
        let mut points: Vec<Point2> = (0..=100).map(|i| p(-1.0 + 0.02 * i as f64, 2.0)).collect();
        points.insert(0, p(f64::NAN, 1.0));
        points.insert(30, p(f64::INFINITY, 2.0));
        points.insert(60, p(0.5, f64::NEG_INFINITY));
        points.push(p(f64::NAN, f64::NAN));
        let lines = split_and_merge(&points, &ScanLineConfig::default());
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert_eq!(lines[0].points, 101);
        assert!(matches(&lines[0].segment, &seg(-1.0, 2.0, 1.0, 2.0), 1e-9));
        assert!(split_and_merge(&[p(f64::NAN, 0.0); 10], &ScanLineConfig::default()).is_empty());
        assert!(split_and_merge(&[], &ScanLineConfig::default()).is_empty());
    }

    #[test]
    fn range_jumps_cut_runs_and_short_pieces_are_dropped() {
        // Two collinear pieces with a 0.5 m gap in the points, then three stray points.
        let mut points: Vec<Point2> = (0..50).map(|i| p(-1.5 + 0.02 * i as f64, 1.0)).collect();
        points.extend((0..50).map(|i| p(0.5 + 0.02 * i as f64, 1.0)));
        points.extend([p(3.0, 3.0), p(3.01, 3.02), p(3.02, 3.01)]);
        let lines = split_and_merge(&points, &ScanLineConfig::default());
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!((lines[0].segment.b.x - (-0.52)).abs() < 1e-9);
        assert!((lines[1].segment.a.x - 0.5).abs() < 1e-9);
        let strict = ScanLineConfig {
            min_points: 60,
            ..ScanLineConfig::default()
        };
        assert!(split_and_merge(&points, &strict).is_empty());
    }
    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn a_noisy_straight_wall_is_one_segment(
            angle in -PI..PI,
            offset in 1.0..4.0f64,
            half in 0.5..2.5f64,
            seed in 0u64..1000,
        ) {
            let n = Vector2::new(angle.cos(), angle.sin());
            let d = Vector2::new(-n.y, n.x);
            let wall = Segment2::new(Point2::origin() + n * offset - d * half, Point2::origin() + n * offset + d * half);
            let start = (wall.a.y).atan2(wall.a.x);
            let sweep = (wall.b.y).atan2(wall.b.x) - start;
            let sweep = hybridmap_geometry::normalize_angle(sweep);
            let mut rng = SplitMix64(seed);
            let points: Vec<Point2> = (0..401)
                .filter_map(|i| {
                    let a = start + sweep * (i as f64 + 0.5) / 401.0;
                    let dir = Vector2::new(a.cos(), a.sin());
                    let r = wall.ray_intersection(&Point2::origin(), &dir)?;
                    Some(Point2::origin() + dir * (r + 0.005 * gauss(&mut rng)))
                })
                .collect();
            let lines = split_and_merge(&points, &ScanLineConfig::default());
            prop_assert_eq!(lines.len(), 1);
            prop_assert!(lines[0].segment.direction().dot(&d).abs() > 1f64.to_radians().cos());
            prop_assert!(matches(&lines[0].segment, &wall, 0.05));
        }
    }
}
