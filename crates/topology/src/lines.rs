//! Wall segments and openings from planar scans and from occupancy grids.
//!
//! The paper extracts walls and openings from the front and rear planar scans: rooms are
//! rectangular compositions of walls, doors are the gaps between collinear walls. The steps:
//!
//! * [`split_and_merge`]: one ordered planar scan (sensor at the origin) to line segments. The
//!   scan is cut into runs at range jumps, each run split recursively at the point farthest
//!   from its chord, neighbouring pieces merged where one line explains both as well as two
//!   (a test on the growth of the squared residuals, so that range noise does not leave a wall
//!   in pieces), and each piece refitted by total least squares.
//! * [`grid_segments`]: the occupied cells of an occupancy grid to wall segments in the world.
//!   A progressive probabilistic Hough transform (Matas, Galambos and Kittler, 2000) over the
//!   occupied cells that border unoccupied ones, visited in a seeded random order: when a
//!   cell's vote makes a line through it strong enough, the line is followed from the cell
//!   along a corridor of `line_tolerance_m`, bridging gaps of at most `max_gap_m` (a doorway
//!   stays a gap), refitted by total least squares until its cells stop changing, and its
//!   cells leave the transform. Collinear pieces closer than `max_gap_m` are joined last.
//! * [`walls`] keeps the segments long enough to be walls, [`openings`] finds the door-wide
//!   gaps between collinear walls.
//!
//! Everything is deterministic: the same input and configuration give the same output.

use hybridmap_geometry::{Point2, Pose2, Segment2, Vector2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Chi-square quantile for 2 degrees of freedom at 99 %: two neighbouring pieces of a scan are
/// one line when fitting one line to both adds less than this many `merge_noise_m²` to the sum
/// of squared residuals of their two lines.
const MERGE_CHI2: f64 = 9.21;

/// Step along a followed grid line, cells.
const ALONG_STEP_CELLS: f64 = 0.5;

/// Most refits of a grid line before its cells are taken as they are.
const GRID_REFINEMENTS: usize = 6;

/// A straight segment fitted to points (scan points or grid cells).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FittedSegment {
    /// The segment on the fitted line, metres. For scans its ends are the first and last point
    /// projected onto the line; for grids the extreme cells projected onto it, extended by half
    /// a cell to the cells' edges (so a gap between two segments is the free length between
    /// their cells).
    pub segment: Segment2,
    /// How many points (or cells) support it.
    pub points: usize,
    /// Root mean square distance of those points from the fitted line, metres.
    pub rms_m: f64,
}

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

/// Settings of [`openings`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OpeningConfig {
    /// Narrowest gap reported as an opening, metres.
    pub min_width_m: f64,
    /// Widest gap reported as an opening, metres.
    pub max_width_m: f64,
    /// Most angle between the two walls of an opening, radians.
    pub max_angle_rad: f64,
    /// Most distance of the second wall's facing end from the first wall's line, metres.
    pub max_lateral_m: f64,
}

impl Default for OpeningConfig {
    fn default() -> Self {
        OpeningConfig {
            min_width_m: 0.7,
            max_width_m: 2.0,
            max_angle_rad: 5f64.to_radians(),
            max_lateral_m: 0.1,
        }
    }
}

/// Every setting of this module, for a configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineConfig {
    /// Lines of planar scans.
    pub scan: ScanLineConfig,
    /// Lines of occupancy grids.
    pub grid: GridLineConfig,
    /// [`walls`] keeps the segments at least this long; metres.
    pub min_wall_length_m: f64,
    /// Openings between walls.
    pub openings: OpeningConfig,
}

impl Default for LineConfig {
    fn default() -> Self {
        LineConfig {
            scan: ScanLineConfig::default(),
            grid: GridLineConfig::default(),
            min_wall_length_m: 1.0,
            openings: OpeningConfig::default(),
        }
    }
}

/// An opening: a door-wide gap between two collinear walls.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    /// Across the gap, from the facing end of `walls[0]` to the facing end of `walls[1]`.
    pub segment: Segment2,
    /// Width of the gap (the length of `segment`), metres.
    pub width_m: f64,
    /// Indices of the two walls in the slice given to [`openings`], the smaller first.
    pub walls: [usize; 2],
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

/// A line fitted by total least squares.
#[derive(Debug, Clone, Copy)]
struct LineFit {
    centroid: Point2,
    /// Unit direction, oriented from the first point towards the last.
    direction: Vector2,
    /// Sum of the squared distances of the points from the line.
    sse: f64,
}

/// The total least squares (principal axis) line of the points; `None` when there are none.
fn fit_line(points: &[Point2]) -> Option<LineFit> {
    let (first, last) = (points.first()?, points.last()?);
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.x, y + p.y));
    let centroid = Point2::new(sx / n, sy / n);
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    for p in points {
        let d = p - centroid;
        cxx += d.x * d.x;
        cxy += d.x * d.y;
        cyy += d.y * d.y;
    }
    let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let half_diff = 0.5 * (cxx - cyy);
    let sse = (0.5 * (cxx + cyy) - (half_diff * half_diff + cxy * cxy).sqrt()).max(0.0);
    let mut direction = Vector2::new(angle.cos(), angle.sin());
    if (last - first).dot(&direction) < 0.0 {
        direction = -direction;
    }
    Some(LineFit {
        centroid,
        direction,
        sse,
    })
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

/// A small deterministic generator (SplitMix64).
#[derive(Debug, Clone)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// Cell states of the Hough transform.
const NOT_BORDER: u8 = 0;
const AVAILABLE: u8 = 1;
const VOTED: u8 = 2;
const CONSUMED: u8 = 3;
const INTERIOR: u8 = 4;
/// Set on a border cell's state while the walk under way has collected it (and cleared when
/// the walk ends), so that each cell is collected once.
const COLLECTED: u8 = 0x80;

/// A line found in the grid, in cell coordinates (cell `(i, j)` centred at `(i, j)`).
#[derive(Debug, Clone, Copy)]
struct CellSegment {
    a: Point2,
    b: Point2,
    points: usize,
    rms_cells: f64,
}

/// The progressive probabilistic Hough transform over the border cells of a grid.
struct Hough {
    width: usize,
    height: usize,
    /// Per cell: `NOT_BORDER` (free), `INTERIOR` (occupied, not on a border), or a border cell
    /// `AVAILABLE`, `VOTED` (and available), `CONSUMED`; with `COLLECTED` during a walk.
    state: Vec<u8>,
    cos: Vec<f64>,
    sin: Vec<f64>,
    n_rho: usize,
    rho_offset: f64,
    accumulator: Vec<u32>,
    /// Corridor half-width, cells.
    half_width: f64,
    /// Largest bridged gap, cells.
    max_gap: f64,
    /// Offsets across the line sampled at each step, cells.
    across: Vec<f64>,
    /// Cells collected by the last walk with their position along the line, sorted by it.
    hits: Vec<(usize, f64)>,
}

impl Hough {
    fn point(&self, cell: usize) -> Point2 {
        Point2::new((cell % self.width) as f64, (cell / self.width) as f64)
    }

    fn bin(&self, p: &Point2, k: usize) -> usize {
        // Never negative: the offset is at least the grid's diagonal. The signed conversion
        // is the cheaper one.
        k * self.n_rho
            + ((p.x * self.cos[k] + p.y * self.sin[k]).round() + self.rho_offset) as i64 as usize
    }

    /// Votes for every line through the cell; returns the strongest (votes, angle bin).
    fn vote(&mut self, cell: usize) -> (u32, usize) {
        let p = self.point(cell);
        let (mut best, mut best_k) = (0, 0);
        for k in 0..self.cos.len() {
            let b = self.bin(&p, k);
            self.accumulator[b] += 1;
            if self.accumulator[b] > best {
                best = self.accumulator[b];
                best_k = k;
            }
        }
        self.state[cell] = VOTED;
        (best, best_k)
    }

    fn unvote(&mut self, cell: usize) {
        let p = self.point(cell);
        for k in 0..self.cos.len() {
            let b = self.bin(&p, k);
            self.accumulator[b] = self.accumulator[b].saturating_sub(1);
        }
    }

    /// Collects the border cells (consumed or not) within the corridor of the line
    /// `origin + s * dir`, walking both ways from `s_seed` until a gap longer than the bridged
    /// one, or into the inside of an occupied region (where a wall's face ends at a corner);
    /// leaves them in `hits`, sorted along the line.
    fn walk(&mut self, origin: Point2, dir: Vector2, s_seed: f64) {
        self.hits.clear();
        let normal = Vector2::new(-dir.y, dir.x);
        let limit = self.max_gap + dir.x.abs() + dir.y.abs() + 1.0;
        let (w, h) = (self.width as f64, self.height as f64);
        let offsets: Vec<Vector2> = self.across.iter().map(|&a| normal * a).collect();
        for sign in [1.0, -1.0] {
            let mut last = s_seed;
            let mut s = if sign > 0.0 {
                s_seed
            } else {
                s_seed - ALONG_STEP_CELLS
            };
            while (s - last) * sign <= limit {
                let q = origin + dir * s;
                let mut any = false;
                for offset in &offsets {
                    let c = q + offset;
                    let (cx, cy) = (c.x.round(), c.y.round());
                    if cx < 0.0 || cy < 0.0 || cx >= w || cy >= h {
                        continue;
                    }
                    // In range: the signed conversion is the cheaper one.
                    let cell = cy as i64 as usize * self.width + cx as i64 as usize;
                    let state = self.state[cell];
                    if matches!(state, NOT_BORDER | INTERIOR) {
                        continue;
                    }
                    let rel = Point2::new(cx, cy) - origin;
                    if rel.dot(&normal).abs() > self.half_width {
                        continue;
                    }
                    any = true;
                    if state & COLLECTED != 0 {
                        continue;
                    }
                    self.state[cell] = state | COLLECTED;
                    let along = rel.dot(&dir);
                    self.hits.push((cell, along));
                    if (along - last) * sign > 0.0 {
                        last = along;
                    }
                }
                if !any {
                    let (cx, cy) = (q.x.round(), q.y.round());
                    let inside = cx >= 0.0
                        && cy >= 0.0
                        && cx < w
                        && cy < h
                        && self.state[cy as usize * self.width + cx as usize] == INTERIOR;
                    if inside {
                        break;
                    }
                }
                s += sign * ALONG_STEP_CELLS;
            }
        }
        for &(cell, _) in &self.hits {
            self.state[cell] &= !COLLECTED;
        }
        self.hits
            .sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    }

    /// The range of `hits` around `s_seed` without a gap longer than the bridged one, for cells
    /// `extent` long along the line.
    fn seed_run(&self, s_seed: f64, extent: f64) -> Option<(usize, usize)> {
        let hits = &self.hits;
        let pos = hits.partition_point(|h| h.1 < s_seed);
        let nearest = match (pos.checked_sub(1), (pos < hits.len()).then_some(pos)) {
            (Some(a), Some(b)) if s_seed - hits[a].1 <= hits[b].1 - s_seed => a,
            (_, Some(b)) => b,
            (Some(a), None) => a,
            (None, None) => return None,
        };
        if (hits[nearest].1 - s_seed).abs() > self.max_gap + extent {
            return None;
        }
        let joined = |a: f64, b: f64| b - a - extent <= self.max_gap + 1e-9;
        let (mut lo, mut hi) = (nearest, nearest);
        while lo > 0 && joined(hits[lo - 1].1, hits[lo].1) {
            lo -= 1;
        }
        while hi + 1 < hits.len() && joined(hits[hi].1, hits[hi + 1].1) {
            hi += 1;
        }
        Some((lo, hi))
    }

    /// Follows the line of angle bin `k` through `seed`, refits it until its cells settle, and
    /// takes it (consuming its cells) when it is long enough, made of at least `min_cells`
    /// cells no other line took, which are at least half of its cells and one per two cells
    /// of its length.
    fn extract(
        &mut self,
        seed: usize,
        k: usize,
        min_length_cells: f64,
        min_cells: usize,
    ) -> Option<CellSegment> {
        let seed_point = self.point(seed);
        let mut origin = seed_point;
        let mut dir = Vector2::new(-self.sin[k], self.cos[k]);
        let mut run: Vec<usize> = Vec::new();
        let mut available: Vec<Point2> = Vec::new();
        let mut fit: Option<LineFit> = None;
        for _ in 0..GRID_REFINEMENTS {
            let s_seed = (seed_point - origin).dot(&dir);
            self.walk(origin, dir, s_seed);
            let (lo, hi) = self.seed_run(s_seed, dir.x.abs() + dir.y.abs())?;
            let mut cells: Vec<usize> = self.hits[lo..=hi].iter().map(|h| h.0).collect();
            cells.sort_unstable();
            if cells == run {
                break;
            }
            available.clear();
            available.extend(
                self.hits[lo..=hi]
                    .iter()
                    .filter(|h| matches!(self.state[h.0], AVAILABLE | VOTED))
                    .map(|h| self.point(h.0)),
            );
            let f = fit_line(&available)?;
            if available.len() < 2 {
                return None;
            }
            let direction = if f.direction.dot(&dir) < 0.0 {
                -f.direction
            } else {
                f.direction
            };
            origin = f.centroid;
            dir = direction;
            fit = Some(LineFit { direction, ..f });
            run = cells;
        }
        let fit = fit?;
        if 2 * available.len() < run.len() || available.len() < min_cells {
            return None;
        }
        let (mut s_min, mut s_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for &c in &run {
            let s = (self.point(c) - fit.centroid).dot(&fit.direction);
            s_min = s_min.min(s);
            s_max = s_max.max(s);
        }
        let half_extent = 0.5 * (fit.direction.x.abs() + fit.direction.y.abs());
        let length = s_max - s_min + 2.0 * half_extent;
        if length < min_length_cells || 2.0 * (available.len() as f64) < length {
            return None;
        }
        for &c in &run {
            match self.state[c] {
                VOTED => {
                    self.unvote(c);
                    self.state[c] = CONSUMED;
                }
                AVAILABLE => self.state[c] = CONSUMED,
                _ => {}
            }
        }
        Some(CellSegment {
            a: fit.centroid + fit.direction * (s_min - half_extent),
            b: fit.centroid + fit.direction * (s_max + half_extent),
            points: available.len(),
            rms_cells: (fit.sse / available.len() as f64).sqrt(),
        })
    }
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
    let n_theta = config.angle_bins.max(4);
    let (cos, sin): (Vec<f64>, Vec<f64>) = (0..n_theta)
        .map(|k| (std::f64::consts::PI * k as f64 / n_theta as f64).sin_cos())
        .map(|(s, c)| (c, s))
        .unzip();
    let rho_max = ((width * width + height * height) as f64).sqrt().ceil() + 1.0;
    let n_rho = 2 * rho_max as usize + 1;
    let half_width = (config.line_tolerance_m / resolution_m).max(0.75);
    let samples = (2.0 * half_width / ALONG_STEP_CELLS).ceil().max(1.0) as usize;
    let across = (0..=samples)
        .map(|j| -half_width + 2.0 * half_width * j as f64 / samples as f64)
        .collect();
    let mut hough = Hough {
        width,
        height,
        state,
        cos,
        sin,
        n_rho,
        rho_offset: rho_max,
        accumulator: vec![0; n_theta * n_rho],
        half_width,
        max_gap: config.max_gap_m.max(0.0) / resolution_m,
        across,
        hits: Vec::new(),
    };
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
        half_width * resolution_m,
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

/// The segments at least `min_wall_length_m` long.
pub fn walls(lines: &[FittedSegment], min_wall_length_m: f64) -> Vec<FittedSegment> {
    lines
        .iter()
        .filter(|l| l.segment.length() >= min_wall_length_m)
        .copied()
        .collect()
}

/// Whether a wall other than `ends` (the two it joins) crosses the gap `segment`, shrunk a
/// little so that walls meeting its ends do not count.
fn crossed_by_another(segment: &Segment2, walls: &[Segment2], ends: [usize; 2]) -> bool {
    let margin = (0.05 * segment.length()).min(0.05);
    let u = segment.direction();
    let inner = Segment2::new(segment.a + u * margin, segment.b - u * margin);
    walls
        .iter()
        .enumerate()
        .any(|(k, w)| !ends.contains(&k) && segments_cross(&inner, w))
}

/// Whether the two segments cross at a point inside both.
fn segments_cross(p: &Segment2, q: &Segment2) -> bool {
    let side = |o: &Point2, a: &Point2, b: &Point2| (a - o).perp(&(b - o));
    side(&q.a, &q.b, &p.a) * side(&q.a, &q.b, &p.b) < 0.0
        && side(&p.a, &p.b, &q.a) * side(&p.a, &p.b, &q.b) < 0.0
}

/// Openings from a stub to the end of a wall running across: at each end of each wall no
/// longer than `max_stub_m`, the nearest end of a wall at least 45 degrees to it that lies
/// on its line beyond the end (within `max_lateral_m`), between `min_width_m` and
/// `max_width_m` away, with no wall crossing the gap. This is the front of a cubicle: the
/// stub beside its entrance and the end of the partition to the next one. A long wall's end
/// does not count: across a corridor, a partition's end often lines up with a door jamb.
pub fn corner_openings(
    walls: &[Segment2],
    max_stub_m: f64,
    config: &OpeningConfig,
) -> Vec<Opening> {
    let cos_across = 45f64.to_radians().cos();
    gaps_at_wall_ends(walls, |i, forward, measured| {
        let (wall, (length, d)) = (&walls[i], measured[i]);
        if length < 1e-9 || length > max_stub_m {
            return None;
        }
        let normal = Vector2::new(-d.y, d.x);
        let (end, out) = if forward { (wall.b, d) } else { (wall.a, -d) };
        let mut nearest: Option<(f64, usize, Point2)> = None;
        for (j, (other, &(other_length, other_d))) in walls.iter().zip(measured).enumerate() {
            if j == i || other_length < 1e-9 || d.dot(&other_d).abs() > cos_across {
                continue;
            }
            for p in [other.a, other.b] {
                let v = p - end;
                let along = v.dot(&out);
                if along < config.min_width_m
                    || along > config.max_width_m
                    || v.dot(&normal).abs() > config.max_lateral_m
                {
                    continue;
                }
                if nearest.is_none_or(|(u, _, _)| along < u) {
                    nearest = Some((along, j, p));
                }
            }
        }
        let (width, j, near) = nearest?;
        Some(gap_between(walls, i, j, Segment2::new(end, near), width))
    })
}

/// The gaps `gap` finds at each end of each wall (`i`, `forward` for its end `b`, with the
/// walls' lengths and unit directions), searched on their own in parallel, then taken in
/// the order of the ends: those no other wall crosses, the first of each pair of walls.
fn gaps_at_wall_ends(
    walls: &[Segment2],
    gap: impl Fn(usize, bool, &[(f64, Vector2)]) -> Option<(Opening, bool)> + Sync,
) -> Vec<Opening> {
    let measured: Vec<(f64, Vector2)> = walls.iter().map(|w| (w.length(), w.direction())).collect();
    let gaps: Vec<Option<(Opening, bool)>> = (0..2 * walls.len())
        .into_par_iter()
        .map(|end| gap(end / 2, end % 2 == 0, &measured))
        .collect();
    uncrossed_first_per_pair(gaps)
}

/// The gap `segment` (`width_m` wide) between walls `i` and `j` as an opening, and whether
/// another wall crosses it.
fn gap_between(
    walls: &[Segment2],
    i: usize,
    j: usize,
    segment: Segment2,
    width_m: f64,
) -> (Opening, bool) {
    let opening = Opening {
        segment,
        width_m,
        walls: [i.min(j), i.max(j)],
    };
    (opening, crossed_by_another(&segment, walls, [i, j]))
}

/// Of the gaps, in order, those no other wall crosses, the first of each pair of walls.
fn uncrossed_first_per_pair(gaps: Vec<Option<(Opening, bool)>>) -> Vec<Opening> {
    let mut found: Vec<Opening> = Vec::new();
    for (opening, crossed) in gaps.into_iter().flatten() {
        if crossed || found.iter().any(|o| o.walls == opening.walls) {
            continue;
        }
        found.push(opening);
    }
    found
}

/// Door-wide gaps between collinear walls (for example `walls(..)` mapped to their segments).
///
/// At each end of each wall, the nearest wall beyond it that runs within `max_angle_rad` of
/// it, with its facing end within `max_lateral_m` of its line, closes the gap; the gap is an
/// opening when it is between `min_width_m` and `max_width_m` wide, when no such wall
/// overlaps the end, and when no other wall crosses it. A gap found from both of its walls is
/// reported once, and of openings on top of each other (the two faces of a thick wall: parallel,
/// midpoints closer than half the narrower width) only the narrowest is kept. In a single scan
/// a gap may also be a wall's shadow behind an obstacle: this function cannot tell.
pub fn openings(walls: &[Segment2], config: &OpeningConfig) -> Vec<Opening> {
    let cos_max = config.max_angle_rad.cos();
    let candidates = gaps_at_wall_ends(walls, |i, forward, measured| {
        let (wall, (length, d)) = (&walls[i], measured[i]);
        if length < 1e-9 {
            return None;
        }
        let normal = Vector2::new(-d.y, d.x);
        let end = if forward { wall.b } else { wall.a };
        // Distance beyond this end along the wall's line.
        let beyond = |p: &Point2| {
            let s = (p - wall.a).dot(&d);
            if forward { s - length } else { -s }
        };
        let mut nearest: Option<(f64, usize, Point2)> = None;
        for (j, (other, &(other_length, other_d))) in walls.iter().zip(measured).enumerate() {
            if j == i || other_length < 1e-9 || d.dot(&other_d).abs() < cos_max {
                continue;
            }
            let (ua, ub) = (beyond(&other.a), beyond(&other.b));
            let (near, near_u, far_u) = if ua <= ub {
                (other.a, ua, ub)
            } else {
                (other.b, ub, ua)
            };
            if far_u <= 0.0 || (near - wall.a).dot(&normal).abs() > config.max_lateral_m {
                continue;
            }
            if near_u <= 0.0 {
                // Another wall overlaps this end.
                return None;
            }
            if nearest.is_none_or(|(u, _, _)| near_u < u) {
                nearest = Some((near_u, j, near));
            }
        }
        let (_, j, near) = nearest?;
        let width = (near - end).norm();
        if width < config.min_width_m || width > config.max_width_m {
            return None;
        }
        let segment = if i < j {
            Segment2::new(end, near)
        } else {
            Segment2::new(near, end)
        };
        Some(gap_between(walls, i, j, segment, width))
    });
    // Of openings on top of each other, keep the narrowest, in the order found.
    let mut by_width: Vec<usize> = (0..candidates.len()).collect();
    by_width.sort_by(|&a, &b| candidates[a].width_m.total_cmp(&candidates[b].width_m));
    let mut kept: Vec<usize> = Vec::new();
    for a in by_width {
        let o = &candidates[a];
        let duplicate = kept.iter().any(|&b| {
            let k = &candidates[b];
            o.segment.direction().dot(&k.segment.direction()).abs() >= cos_max
                && (o.segment.midpoint() - k.segment.midpoint()).norm()
                    < 0.5 * o.width_m.min(k.width_m)
        });
        if !duplicate {
            kept.push(a);
        }
    }
    kept.sort_unstable();
    kept.into_iter().map(|a| candidates[a]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{PI, TAU};

    /// A standard normal draw (Box-Muller).
    fn gauss(rng: &mut SplitMix64) -> f64 {
        let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let u2 = ((rng.next_u64() >> 11) as f64) / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }

    fn p(x: f64, y: f64) -> Point2 {
        Point2::new(x, y)
    }

    fn seg(ax: f64, ay: f64, bx: f64, by: f64) -> Segment2 {
        Segment2::new(p(ax, ay), p(bx, by))
    }

    fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Segment2> {
        vec![
            seg(x0, y0, x1, y0),
            seg(x1, y0, x1, y1),
            seg(x1, y1, x0, y1),
            seg(x0, y1, x0, y0),
        ]
    }

    /// A full turn of `beams` beams from the origin starting at `start_rad`, with Gaussian range
    /// noise; beams that hit nothing give NaN points.
    fn scan(
        walls: &[Segment2],
        beams: usize,
        start_rad: f64,
        noise_m: f64,
        seed: u64,
    ) -> Vec<Point2> {
        let mut rng = SplitMix64(seed);
        let origin = Point2::origin();
        (0..beams)
            .map(|i| {
                let angle = start_rad + TAU * i as f64 / beams as f64;
                let dir = Vector2::new(angle.cos(), angle.sin());
                let range = walls
                    .iter()
                    .filter_map(|w| w.ray_intersection(&origin, &dir))
                    .min_by(f64::total_cmp);
                match range {
                    Some(r) => origin + dir * (r + noise_m * gauss(&mut rng)),
                    None => p(f64::NAN, f64::NAN),
                }
            })
            .collect()
    }

    /// Whether `s` runs from `t.a` to `t.b` (either way) within `tol` at both ends.
    fn matches(s: &Segment2, t: &Segment2, tol: f64) -> bool {
        ((s.a - t.a).norm() < tol && (s.b - t.b).norm() < tol)
            || ((s.a - t.b).norm() < tol && (s.b - t.a).norm() < tol)
    }

    /// The worst endpoint error of the best match of `t` among `found`.
    fn endpoint_error(found: &[FittedSegment], t: &Segment2) -> f64 {
        found
            .iter()
            .map(|f| {
                let s = f.segment;
                ((s.a - t.a).norm().max((s.b - t.b).norm()))
                    .min((s.a - t.b).norm().max((s.b - t.a).norm()))
            })
            .fold(f64::INFINITY, f64::min)
    }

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
    fn door_in_a_scanned_wall_is_one_opening() {
        // The top wall has a 0.9 m door from x = 0.5 to 1.4; behind it, far away, another wall.
        let mut room = rectangle(-2.0, -1.5, 4.0, 2.5);
        room[2] = seg(4.0, 2.5, 1.4, 2.5);
        room.push(seg(0.5, 2.5, -2.0, 2.5));
        room.push(seg(-10.0, 6.0, 10.0, 6.0));
        let start = (-1.5f64).atan2(-2.0) + 1e-4;
        for seed in 0..5 {
            let points = scan(&room, 1440, start, 0.01, seed);
            let lines = split_and_merge(&points, &ScanLineConfig::default());
            let long = walls(&lines, 1.0);
            // Four walls (the top one in two pieces) and the far wall seen through the door.
            assert_eq!(long.len(), 6, "seed {seed}: {long:#?}");
            let segments: Vec<Segment2> = long.iter().map(|l| l.segment).collect();
            let found = openings(&segments, &OpeningConfig::default());
            assert_eq!(found.len(), 1, "seed {seed}: {found:#?}");
            let door = found[0];
            assert!((door.width_m - 0.9).abs() < 0.05, "width {}", door.width_m);
            assert!((door.segment.length() - door.width_m).abs() < 1e-12);
            assert!(
                (door.segment.midpoint() - p(0.95, 2.5)).norm() < 0.04,
                "{door:?}"
            );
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
        let centre = origin.transform_point(p(3.45, 6.05));
        assert!((found[0].segment.midpoint() - centre).norm() < 0.02);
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
        // Cell centres (20, 50) to (180, 142), extended by about half a cell.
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
    fn openings_take_the_nearest_collinear_wall_only() {
        let config = OpeningConfig::default();
        let a = seg(0.0, 0.0, 2.0, 0.0);
        let b = seg(2.9, 0.02, 4.0, 0.03); // 0.9 m gap from a
        let c = seg(7.0, 0.0, 5.2, 0.0); // 1.2 m gap from b, reversed
        let far = seg(9.5, 0.0, 12.0, 0.0); // 2.5 m gap from c: too wide
        let found = openings(&[a, b, c, far], &config);
        assert_eq!(found.len(), 2, "{found:#?}");
        assert_eq!(found[0].walls, [0, 1]);
        assert!((found[0].width_m - (0.9f64.powi(2) + 0.02f64.powi(2)).sqrt()).abs() < 1e-12);
        assert!(matches(&found[0].segment, &seg(2.0, 0.0, 2.9, 0.02), 1e-12));
        assert_eq!(found[1].walls, [1, 2]);
        assert!((found[1].width_m - 1.2).abs() < 0.01);
        // A wall overlapping an end closes it; a wall across the gap closes it.
        let over = seg(1.5, 0.05, 2.5, 0.05);
        assert!(
            openings(&[a, b, over], &config)
                .iter()
                .all(|o| o.walls != [0, 1])
        );
        let across = seg(2.4, -1.0, 2.45, 1.0);
        assert!(openings(&[a, b, across], &config).is_empty());
        // Not collinear: offset, or at an angle.
        assert!(openings(&[a, seg(2.9, 0.3, 4.0, 0.3)], &config).is_empty());
        assert!(openings(&[a, seg(2.9, 0.0, 4.0, 0.2)], &config).is_empty());
        // Two faces of a thick wall: one opening.
        let faces = [a, b, seg(0.0, 0.2, 2.0, 0.2), seg(2.9, 0.2, 4.0, 0.2)];
        assert_eq!(openings(&faces, &config).len(), 1);
    }

    #[test]
    fn a_cubicle_front_runs_from_its_stub_to_the_partition_end() {
        let config = OpeningConfig::default();
        // A stub 0.6 m long along y = 3, then a partition ending 1.5 m beyond it, running
        // from the front line back to y = 0.
        let stub = seg(0.0, 3.0, 0.6, 3.0);
        let partition = seg(2.1, 3.02, 2.1, 0.0);
        let found = corner_openings(&[stub, partition], 1.2, &config);
        assert_eq!(found.len(), 1, "{found:#?}");
        assert!((found[0].width_m - 1.5).abs() < 0.01);
        // A long wall's end does not count (a corridor wall's end across from a jamb).
        let long = seg(-3.0, 3.0, 0.6, 3.0);
        assert!(corner_openings(&[long, partition], 1.2, &config).is_empty());
        // Off the stub's line, too far, or closed by a wall across: none.
        assert!(corner_openings(&[stub, seg(2.1, 3.4, 2.1, 6.0)], 1.2, &config).is_empty());
        assert!(corner_openings(&[stub, seg(3.0, 3.0, 3.0, 0.0)], 1.2, &config).is_empty());
        let across = seg(1.3, 2.0, 1.3, 4.0);
        assert!(
            corner_openings(&[stub, partition, across], 1.2, &config)
                .iter()
                .all(|o| o.walls != [0, 1])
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
