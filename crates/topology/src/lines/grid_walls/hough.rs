//! The progressive probabilistic Hough transform over the border cells of a grid: votes,
//! and the lines it seeds followed along their corridors and refitted.

use super::GridLineConfig;
use crate::lines::{LineFit, fit_line};
use hybridmap_geometry::{Point2, Vector2};

/// Step along a followed grid line, cells.
const ALONG_STEP_CELLS: f64 = 0.5;

/// Most refits of a grid line before its cells are taken as they are.
const GRID_REFINEMENTS: usize = 6;

/// Cell states of the Hough transform.
pub(super) const NOT_BORDER: u8 = 0;
pub(super) const AVAILABLE: u8 = 1;
const VOTED: u8 = 2;
const CONSUMED: u8 = 3;
pub(super) const INTERIOR: u8 = 4;
/// Set on a border cell's state while the walk under way has collected it (and cleared when
/// the walk ends), so that each cell is collected once.
const COLLECTED: u8 = 0x80;

/// A line found in the grid, in cell coordinates (cell `(i, j)` centered at `(i, j)`).
#[derive(Debug, Clone, Copy)]
pub(super) struct CellSegment {
    pub(super) a: Point2,
    pub(super) b: Point2,
    pub(super) points: usize,
    pub(super) rms_cells: f64,
}

/// The progressive probabilistic Hough transform over the border cells of a grid.
pub(super) struct Hough {
    width: usize,
    height: usize,
    /// Per cell: `NOT_BORDER` (free), `INTERIOR` (occupied, not on a border), or a border cell
    /// `AVAILABLE`, `VOTED` (and available), `CONSUMED`; with `COLLECTED` during a walk.
    pub(super) state: Vec<u8>,
    cos: Vec<f64>,
    sin: Vec<f64>,
    n_rho: usize,
    rho_offset: f64,
    accumulator: Vec<u32>,
    /// Corridor half-width, cells.
    pub(super) half_width: f64,
    /// Largest bridged gap, cells.
    max_gap: f64,
    /// Offsets across the line sampled at each step, cells.
    across: Vec<f64>,
    /// Cells collected by the last walk with their position along the line, sorted by it.
    hits: Vec<(usize, f64)>,
}

impl Hough {
    /// The transform of a grid of `width` by `height` cells in the `state`s of its cells
    /// (`NOT_BORDER`, `INTERIOR` or `AVAILABLE`), with the accumulator, the corridor and the
    /// bridged gap of `config` at `resolution_m`.
    pub(super) fn new(
        width: usize,
        height: usize,
        state: Vec<u8>,
        resolution_m: f64,
        config: &GridLineConfig,
    ) -> Self {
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
        Hough {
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
        }
    }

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
    pub(super) fn vote(&mut self, cell: usize) -> (u32, usize) {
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
    pub(super) fn extract(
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
