//! Wall segments of an occupancy grid: the Hough-seeded line search over its border cells.

mod hough;

use super::{FittedSegment, SplitMix64};
use hough::{AVAILABLE, CellSegment, Hough, INTERIOR, NOT_BORDER};
use hybridmap_geometry::{Point2, Pose2, Segment2, Vector2};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Settings of [`grid_segments`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridLineConfig {
    /// Gaps along a line up to this long (free length between occupied cells) are bridged;
    /// longer ones, such as doorways, end the segment; metres.
    pub max_gap_m: f64,
    /// Half-width of the corridor around a line whose cells belong to it, metres (at least
    /// three quarters of a cell is used, so that any rasterized line fits).
    pub line_tolerance_m: f64,
    /// Segments shorter than this are dropped; metres.
    pub min_segment_length_m: f64,
    /// Votes a line needs in the Hough accumulator before it is followed, and the fewest cells
    /// of a segment: lines of fewer border cells are never found.
    pub min_votes: usize,
    /// Number of line directions of the Hough accumulator over half a turn.
    pub angle_bins: usize,
    /// Most angle between two segments joined as one when they are also within
    /// `line_tolerance_m` of each other's line and at most `max_gap_m` apart; radians.
    pub merge_angle_rad: f64,
    /// Seed of the order in which the cells are visited.
    pub seed: u64,
}

impl Default for GridLineConfig {
    fn default() -> Self {
        GridLineConfig {
            max_gap_m: 0.1,
            line_tolerance_m: 0.08,
            min_segment_length_m: 0.3,
            min_votes: 10,
            angle_bins: 180,
            merge_angle_rad: 2f64.to_radians(),
            seed: 0,
        }
    }
}

/// What [`grid_segments`] rejects.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinesError {
    /// The mask does not have `width * height` cells.
    #[error("the mask has {actual} cells, {width} x {height} needs {expected}")]
    MaskSize {
        /// Cells per row.
        width: usize,
        /// Rows.
        height: usize,
        /// `width * height` (saturated).
        expected: usize,
        /// Cells given.
        actual: usize,
    },
    /// The resolution is not a positive finite number.
    #[error("the grid resolution must be positive and finite, got {0} m")]
    Resolution(f64),
}

/// Straight wall segments of an occupancy grid, in world coordinates.
///
/// `occupied` is the grid's occupied mask, `width` cells per row, rows from the bottom (row 0
/// at the lowest y, as in a ROS `OccupancyGrid`); `resolution_m` is the cells' edge and
/// `world_from_map` the world pose of the lower-left corner of cell `(0, 0)`.
///
/// Lines are found on the occupied cells with an unoccupied (or outside) 4-neighbour, so a
/// wall up to about `2 * line_tolerance_m` thick gives one segment along its middle and a
/// thicker one a segment along each face. Segments do not bridge gaps longer than
/// `max_gap_m`. Returned longest first.
pub fn grid_segments(
    occupied: &[bool],
    width: usize,
    height: usize,
    resolution_m: f64,
    world_from_map: Pose2,
    config: &GridLineConfig,
) -> Result<Vec<FittedSegment>, LinesError> {
    let expected = width.saturating_mul(height);
    if occupied.len() != expected || width.checked_mul(height).is_none() {
        return Err(LinesError::MaskSize {
            width,
            height,
            expected,
            actual: occupied.len(),
        });
    }
    if !(resolution_m.is_finite() && resolution_m > 0.0) {
        return Err(LinesError::Resolution(resolution_m));
    }
    if expected == 0 {
        return Ok(Vec::new());
    }
    // Border cells.
    let mut state = vec![NOT_BORDER; expected];
    let mut border: Vec<usize> = Vec::new();
    for y in 0..height {
        let row = y * width;
        for x in 0..width {
            let i = row + x;
            if !occupied[i] {
                continue;
            }
            let inner = x > 0
                && x + 1 < width
                && y > 0
                && y + 1 < height
                && occupied[i - 1]
                && occupied[i + 1]
                && occupied[i - width]
                && occupied[i + width];
            if inner {
                state[i] = INTERIOR;
            } else {
                state[i] = AVAILABLE;
                border.push(i);
            }
        }
    }
    // Visiting order: a seeded shuffle.
    let mut rng = SplitMix64(config.seed);
    for i in (1..border.len()).rev() {
        border.swap(i, rng.below(i + 1));
    }
    let mut hough = Hough::new(width, height, state, resolution_m, config);
    let min_votes = u32::try_from(config.min_votes.max(2)).unwrap_or(u32::MAX);
    let min_length_cells = config.min_segment_length_m / resolution_m;
    let mut found: Vec<CellSegment> = Vec::new();
    for &cell in &border {
        if hough.state[cell] != AVAILABLE {
            continue;
        }
        let (votes, k) = hough.vote(cell);
        if votes < min_votes {
            continue;
        }
        if let Some(segment) = hough.extract(cell, k, min_length_cells, config.min_votes.max(2)) {
            found.push(segment);
        }
    }
    let to_world = |p: Point2| {
        world_from_map.transform_point(Point2::new(
            (p.x + 0.5) * resolution_m,
            (p.y + 0.5) * resolution_m,
        ))
    };
    let segments = found
        .into_iter()
        .map(|s| FittedSegment {
            segment: Segment2::new(to_world(s.a), to_world(s.b)),
            points: s.points,
            rms_m: s.rms_cells * resolution_m,
        })
        .collect();
    let mut segments = merge_collinear(
        segments,
        config.merge_angle_rad,
        hough.half_width * resolution_m,
        config.max_gap_m,
    );
    segments.retain(|s| s.segment.length() >= config.min_segment_length_m);
    segments.sort_by(|a, b| b.segment.length().total_cmp(&a.segment.length()));
    Ok(segments)
}

/// Joins segments within `max_angle_rad` of each other, the shorter's ends within
/// `max_lateral_m` of the longer's line, overlapping or at most `max_gap_m` apart.
fn merge_collinear(
    segments: Vec<FittedSegment>,
    max_angle_rad: f64,
    max_lateral_m: f64,
    max_gap_m: f64,
) -> Vec<FittedSegment> {
    let cos_max = max_angle_rad.cos();
    // Each segment with its length and direction, taken once: the pairs are tried many times.
    let measured = |s: FittedSegment| (s, s.segment.length(), s.segment.direction());
    let join = |a: &(FittedSegment, f64, Vector2),
                b: &(FittedSegment, f64, Vector2)|
     -> Option<FittedSegment> {
        let ((long, length, d), (short, _, short_d)) = if a.1 >= b.1 { (a, b) } else { (b, a) };
        if *length < 1e-12 || d.dot(short_d).abs() < cos_max {
            return None;
        }
        let normal = Vector2::new(-d.y, d.x);
        let ra = short.segment.a - long.segment.a;
        let rb = short.segment.b - long.segment.a;
        if ra.dot(&normal).abs() > max_lateral_m || rb.dot(&normal).abs() > max_lateral_m {
            return None;
        }
        let (s0, s1) = {
            let (u, v) = (ra.dot(d), rb.dot(d));
            (u.min(v), u.max(v))
        };
        if (s0 - length).max(-s1) > max_gap_m {
            return None;
        }
        let points = long.points + short.points;
        let sum_sq = long.points as f64 * long.rms_m * long.rms_m
            + short.points as f64 * short.rms_m * short.rms_m;
        Some(FittedSegment {
            segment: Segment2::new(
                long.segment.a + d * s0.min(0.0),
                long.segment.a + d * s1.max(*length),
            ),
            points,
            rms_m: if points > 0 {
                (sum_sq / points as f64).sqrt()
            } else {
                0.0
            },
        })
    };
    let mut segments: Vec<(FittedSegment, f64, Vector2)> =
        segments.into_iter().map(measured).collect();
    loop {
        let mut changed = false;
        let mut i = 0;
        while i < segments.len() {
            let mut j = i + 1;
            while j < segments.len() {
                if let Some(joined) = join(&segments[i], &segments[j]) {
                    segments[i] = measured(joined);
                    segments.remove(j);
                    changed = true;
                    j = i + 1;
                } else {
                    j += 1;
                }
            }
            i += 1;
        }
        if !changed {
            return segments.into_iter().map(|(s, _, _)| s).collect();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lines::test_support::*;
    use crate::lines::{OpeningConfig, ScanLineConfig, openings, split_and_merge, walls};
    use std::f64::consts::PI;

    /// A row-major occupied mask with row 0 at the bottom.
    struct Mask {
        width: usize,
        height: usize,
        cells: Vec<bool>,
    }

    impl Mask {
        fn new(width: usize, height: usize) -> Self {
            Mask {
                width,
                height,
                cells: vec![false; width * height],
            }
        }

        /// Sets the cells of columns `x0..x1` and rows `y0..y1` to `value`.
        fn fill(&mut self, x0: usize, x1: usize, y0: usize, y1: usize, value: bool) {
            for y in y0..y1 {
                for x in x0..x1 {
                    self.cells[y * self.width + x] = value;
                }
            }
        }

        /// The walls of a room: outer corner `(x0, y0)`, inner `(x1, y1)`, `t` cells thick.
        fn room(&mut self, x0: usize, y0: usize, x1: usize, y1: usize, t: usize) {
            self.fill(x0, x1 + 1, y0, y0 + t, true);
            self.fill(x0, x1 + 1, y1 + 1 - t, y1 + 1, true);
            self.fill(x0, x0 + t, y0, y1 + 1, true);
            self.fill(x1 + 1 - t, x1 + 1, y0, y1 + 1, true);
        }

        fn segments(&self, origin: Pose2, config: &GridLineConfig) -> Vec<FittedSegment> {
            grid_segments(&self.cells, self.width, self.height, 0.05, origin, config)
                .expect("valid mask")
        }
    }

    #[test]
    fn grid_room_with_a_door_gives_its_walls_and_the_opening() {
        // Cells 10..=150 by 10..=121, walls two cells thick; a door of 18 cells (0.9 m) in the
        // top wall from x = 3.0 to 3.9 m.
        let mut mask = Mask::new(200, 160);
        mask.room(10, 10, 150, 121, 2);
        mask.fill(60, 78, 120, 122, false);
        let origin = Pose2::new(1.0, -2.0, 0.3);
        let segments = mask.segments(origin, &GridLineConfig::default());
        let w = |x0: f64, y0: f64, x1: f64, y1: f64| {
            Segment2::new(
                origin.transform_point(p(x0, y0)),
                origin.transform_point(p(x1, y1)),
            )
        };
        let truth = [
            w(0.5, 0.55, 7.55, 0.55),
            w(0.55, 0.5, 0.55, 6.1),
            w(7.5, 0.5, 7.5, 6.1),
            w(0.5, 6.05, 3.0, 6.05),
            w(3.9, 6.05, 7.55, 6.05),
        ];
        assert_eq!(segments.len(), truth.len(), "{segments:#?}");
        for t in &truth {
            let error = endpoint_error(&segments, t);
            assert!(error < 0.03, "{t:?} off by {error} m in {segments:#?}");
        }
        let long = walls(&segments, 1.0);
        assert_eq!(long.len(), 5);
        let found = openings(
            &long.iter().map(|l| l.segment).collect::<Vec<_>>(),
            &OpeningConfig::default(),
        );
        assert_eq!(found.len(), 1, "{found:#?}");
        assert!((found[0].width_m - 0.9).abs() < 0.01, "{:?}", found[0]);
        let center = origin.transform_point(p(3.45, 6.05));
        assert!((found[0].segment.midpoint() - center).norm() < 0.02);
    }

    #[test]
    fn thick_walls_give_both_faces_and_one_opening() {
        let mut mask = Mask::new(200, 160);
        mask.room(10, 10, 150, 121, 4);
        mask.fill(60, 78, 118, 122, false);
        let segments = mask.segments(Pose2::IDENTITY, &GridLineConfig::default());
        // Inner and outer face of each wall; the top wall's faces each in two pieces.
        assert_eq!(segments.len(), 10, "{segments:#?}");
        let outer_top_left = seg(0.5, 6.075, 3.0, 6.075);
        assert!(endpoint_error(&segments, &outer_top_left) < 0.03);
        // An inner face ends at the inner corners (within the cell of the other face there).
        let inner_bottom = seg(0.7, 0.675, 7.4, 0.675);
        assert!(
            endpoint_error(&segments, &inner_bottom) < 0.06,
            "{segments:#?}"
        );
        let inner_left = seg(0.675, 0.7, 0.675, 5.9);
        assert!(
            endpoint_error(&segments, &inner_left) < 0.06,
            "{segments:#?}"
        );
        let found = openings(
            &walls(&segments, 1.0)
                .iter()
                .map(|l| l.segment)
                .collect::<Vec<_>>(),
            &OpeningConfig::default(),
        );
        assert_eq!(found.len(), 1, "{found:#?}");
        assert!((found[0].width_m - 0.9).abs() < 0.01);
    }

    #[test]
    fn small_gaps_are_bridged_and_diagonal_walls_found() {
        let mut mask = Mask::new(200, 200);
        // A horizontal wall with a 2-cell (0.1 m) hole and a 3-cell (0.15 m) one.
        mask.fill(10, 190, 20, 22, true);
        mask.fill(60, 62, 20, 22, false);
        mask.fill(120, 123, 20, 22, false);
        // A diagonal wall at about 30 degrees from (20, 50) to (180, 142).
        for i in 0..=1600 {
            let t = i as f64 / 1600.0;
            let (x, y) = (20.0 + 160.0 * t, 50.0 + 92.0 * t);
            mask.cells[y.round() as usize * 200 + x.round() as usize] = true;
        }
        let segments = mask.segments(Pose2::IDENTITY, &GridLineConfig::default());
        assert_eq!(segments.len(), 3, "{segments:#?}");
        // The 0.1 m hole is bridged, the 0.15 m one is not.
        assert!(endpoint_error(&segments, &seg(0.5, 1.05, 6.0, 1.05)) < 0.01);
        assert!(endpoint_error(&segments, &seg(6.15, 1.05, 9.5, 1.05)) < 0.01);
        // Cell centers (20, 50) to (180, 142), extended by about half a cell.
        let diagonal = seg(1.025, 2.525, 9.025, 7.125);
        assert!(endpoint_error(&segments, &diagonal) < 0.05, "{segments:#?}");
        let d = segments
            .iter()
            .find(|s| s.segment.direction().y.abs() > 0.3)
            .expect("the diagonal");
        let angle = d
            .segment
            .direction()
            .y
            .atan2(d.segment.direction().x)
            .rem_euclid(PI);
        assert!((angle - 92f64.atan2(160.0)).abs() < 0.01, "angle {angle}");
    }

    fn noisy_map(seed: u64) -> Mask {
        let mut mask = Mask::new(300, 240);
        mask.room(5, 5, 290, 230, 2);
        mask.fill(140, 142, 5, 230, true);
        mask.fill(140, 142, 100, 120, false);
        let mut rng = SplitMix64(seed);
        for _ in 0..600 {
            let cell = rng.below(mask.cells.len());
            mask.cells[cell] = true;
        }
        mask
    }

    #[test]
    fn grid_extraction_is_deterministic() {
        let mask = noisy_map(7);
        let origin = Pose2::new(-3.0, 4.0, -1.0);
        let config = GridLineConfig::default();
        let a = mask.segments(origin, &config);
        let b = mask.segments(origin, &config);
        assert_eq!(a, b);
        // The room's walls come out whatever the speckles and the visiting order.
        for seed in [0, 1, 99] {
            let config = GridLineConfig {
                seed,
                ..GridLineConfig::default()
            };
            let found = mask.segments(Pose2::IDENTITY, &config);
            let long = walls(&found, 2.0);
            assert_eq!(long.len(), 6, "seed {seed}: {long:#?}");
            let truth = [
                seg(0.25, 0.3, 14.55, 0.3),
                seg(0.25, 11.5, 14.55, 11.5),
                seg(0.3, 0.25, 0.3, 11.55),
                seg(14.5, 0.25, 14.5, 11.55),
                seg(7.05, 0.25, 7.05, 5.0),
                seg(7.05, 6.0, 7.05, 11.55),
            ];
            for t in &truth {
                // Speckles next to a wall's end may lengthen it by a few cells.
                let error = endpoint_error(&long, t);
                assert!(error < 0.3, "seed {seed}: {t:?} off by {error}");
            }
            // No line made of speckles alone.
            assert!(found.iter().all(|s| s.points >= 10), "{found:#?}");
        }
        let room = rectangle(-2.0, -1.5, 4.0, 2.5);
        let points = scan(&room, 1440, 0.3, 0.01, 3);
        let config = ScanLineConfig::default();
        assert_eq!(
            split_and_merge(&points, &config),
            split_and_merge(&points, &config)
        );
    }

    #[test]
    fn bad_grids_are_rejected() {
        let cells = vec![false; 10];
        let config = GridLineConfig::default();
        assert!(matches!(
            grid_segments(&cells, 3, 4, 0.05, Pose2::IDENTITY, &config),
            Err(LinesError::MaskSize {
                expected: 12,
                actual: 10,
                ..
            })
        ));
        assert!(matches!(
            grid_segments(&cells, 2, 5, 0.0, Pose2::IDENTITY, &config),
            Err(LinesError::Resolution(_))
        ));
        assert_eq!(
            grid_segments(&[], 0, 7, 0.05, Pose2::IDENTITY, &config),
            Ok(vec![])
        );
        assert_eq!(
            grid_segments(&cells, 2, 5, 0.05, Pose2::IDENTITY, &config),
            Ok(vec![])
        );
    }
    #[test]
    #[ignore = "timing; run with --release -- --ignored --nocapture"]
    fn grid_extraction_timing_on_a_1000_by_1000_map() {
        // 10 x 10 rooms of 5 m, walls 0.1 m thick with a 0.9 m door in every inner wall,
        // diagonal walls and 2000 speckles.
        let mut mask = Mask::new(1000, 1000);
        for k in 0..=10 {
            let at = (k * 100).min(998);
            mask.fill(0, 1000, at, at + 2, true);
            mask.fill(at, at + 2, 0, 1000, true);
        }
        for k in 0..10 {
            for m in 1..10 {
                let mid = k * 100 + 40;
                mask.fill(mid, mid + 18, m * 100, m * 100 + 2, false);
                mask.fill(m * 100, m * 100 + 2, mid, mid + 18, false);
            }
        }
        for k in 0..10 {
            let (x0, y0) = (k * 100 + 10, 505.0);
            for i in 0..=400 {
                let t = i as f64 / 400.0;
                let x = x0 + (60.0 * t).round() as usize;
                let y = (y0 + 40.0 * t).round() as usize;
                mask.cells[y * 1000 + x] = true;
            }
        }
        let mut rng = SplitMix64(5);
        for _ in 0..2000 {
            let cell = rng.below(mask.cells.len());
            mask.cells[cell] = true;
        }
        let config = GridLineConfig::default();
        let mut best = f64::INFINITY;
        let mut segments = Vec::new();
        for _ in 0..10 {
            let started = std::time::Instant::now();
            segments = mask.segments(Pose2::IDENTITY, &config);
            best = best.min(started.elapsed().as_secs_f64());
        }
        let long = walls(&segments, 1.0);
        let found = openings(
            &long.iter().map(|l| l.segment).collect::<Vec<_>>(),
            &OpeningConfig::default(),
        );
        println!(
            "1000x1000: {:.2} ms (best of 10), {} segments, {} walls, {} openings",
            best * 1e3,
            segments.len(),
            long.len(),
            found.len()
        );
        // Each way, the 2 outer lines are whole and the 9 inner ones are cut into 11 pieces by
        // their 10 doors: 101 walls each way, with the 10 diagonals 212; 180 door openings.
        assert_eq!(long.len(), 212);
        assert_eq!(found.len(), 180);
    }
}
