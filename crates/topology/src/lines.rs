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
//!
//! The code, one concern a file: `scan_segments.rs` (split-and-merge of scans),
//! `grid_walls.rs` with `grid_walls/hough.rs` (the Hough-seeded line search on grids) and
//! `wall_openings.rs` (openings and cubicle fronts). Their public items are re-exported here.

mod grid_walls;
mod scan_segments;
mod wall_openings;

pub use grid_walls::{GridLineConfig, LinesError, grid_segments};
pub use scan_segments::{ScanLineConfig, split_and_merge};
pub use wall_openings::{Opening, OpeningConfig, corner_openings, openings};

use hybridmap_geometry::{Point2, Segment2, Vector2};
use serde::{Deserialize, Serialize};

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

/// The segments at least `min_wall_length_m` long.
pub fn walls(lines: &[FittedSegment], min_wall_length_m: f64) -> Vec<FittedSegment> {
    lines
        .iter()
        .filter(|l| l.segment.length() >= min_wall_length_m)
        .copied()
        .collect()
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

/// Helpers of the tests of the submodules: points, segments, simulated scans, matching.
#[cfg(test)]
mod test_support {
    use super::{FittedSegment, SplitMix64};
    use hybridmap_geometry::{Point2, Segment2, Vector2};
    use std::f64::consts::TAU;

    /// A standard normal draw (Box-Muller).
    pub(super) fn gauss(rng: &mut SplitMix64) -> f64 {
        let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let u2 = ((rng.next_u64() >> 11) as f64) / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }

    pub(super) fn p(x: f64, y: f64) -> Point2 {
        Point2::new(x, y)
    }

    pub(super) fn seg(ax: f64, ay: f64, bx: f64, by: f64) -> Segment2 {
        Segment2::new(p(ax, ay), p(bx, by))
    }

    pub(super) fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Segment2> {
        vec![
            seg(x0, y0, x1, y0),
            seg(x1, y0, x1, y1),
            seg(x1, y1, x0, y1),
            seg(x0, y1, x0, y0),
        ]
    }

    /// A full turn of `beams` beams from the origin starting at `start_rad`, with Gaussian range
    /// noise; beams that hit nothing give NaN points.
    pub(super) fn scan(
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
    pub(super) fn matches(s: &Segment2, t: &Segment2, tol: f64) -> bool {
        ((s.a - t.a).norm() < tol && (s.b - t.b).norm() < tol)
            || ((s.a - t.b).norm() < tol && (s.b - t.a).norm() < tol)
    }

    /// The worst endpoint error of the best match of `t` among `found`.
    pub(super) fn endpoint_error(found: &[FittedSegment], t: &Segment2) -> f64 {
        found
            .iter()
            .map(|f| {
                let s = f.segment;
                ((s.a - t.a).norm().max((s.b - t.b).norm()))
                    .min((s.a - t.b).norm().max((s.b - t.a).norm()))
            })
            .fold(f64::INFINITY, f64::min)
    }
}
