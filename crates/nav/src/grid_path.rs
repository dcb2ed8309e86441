//! Searches over a grid's traversable cells, 16-connected (the eight neighbours and the
//! eight knight's moves, so headings come in steps of about 27 degrees rather than 45),
//! and the shortening of their paths by lines of sight.

use crate::Traversable;
use hybridmap_geometry::Point2;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The moves: `(d_col, d_row)`, and the cells a move passes besides its ends, which must
/// be traversable too (no corner cutting).
const MOVES: [(i32, i32); 16] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
    (2, 1),
    (2, -1),
    (-2, 1),
    (-2, -1),
    (1, 2),
    (1, -2),
    (-1, 2),
    (-1, -2),
];

/// A search's buffers, kept from one search to the next (only the cells a search touched
/// are reset).
pub struct Search {
    cost: Vec<f32>,
    parent: Vec<u32>,
    touched: Vec<u32>,
    heap: BinaryHeap<Reverse<u64>>,
    /// Cells popped by the last search.
    pub expanded: usize,
}

/// A heap key: a non-negative `f32` cost's bits order as the cost does.
fn key(cost: f32, cell: usize) -> u64 {
    (u64::from(cost.to_bits()) << 32) | cell as u64
}

const NONE: u32 = u32::MAX;

impl Search {
    /// Buffers for a grid of `cells` cells.
    pub fn new(cells: usize) -> Search {
        Search {
            cost: vec![f32::INFINITY; cells],
            parent: vec![NONE; cells],
            touched: Vec::new(),
            heap: BinaryHeap::new(),
            expanded: 0,
        }
    }

    fn reset(&mut self) {
        for &i in &self.touched {
            self.cost[i as usize] = f32::INFINITY;
            self.parent[i as usize] = NONE;
        }
        self.touched.clear();
        self.heap.clear();
        self.expanded = 0;
    }

    /// The cost of the last search to `cell`, metres (infinite where it was not reached).
    pub fn cost(&self, cell: usize) -> f64 {
        f64::from(self.cost[cell])
    }

    /// The cells from the last search's start to `cell`, in order (empty where it was not
    /// reached).
    pub fn path_to(&self, cell: usize) -> Vec<usize> {
        if !self.cost[cell].is_finite() {
            return Vec::new();
        }
        let mut out = vec![cell];
        let mut at = cell;
        while self.parent[at] != NONE {
            at = self.parent[at] as usize;
            out.push(at);
        }
        out.reverse();
        out
    }

    /// Searches from `start` over the traversable cells where `allowed` holds, cheapest
    /// first, guided towards `goal` when one is given (A* with the straight-line distance,
    /// which never overestimates), until the goal, or every one of `targets`, is settled.
    pub fn run(
        &mut self,
        t: &Traversable,
        allowed: &dyn Fn(usize) -> bool,
        start: usize,
        goal: Option<usize>,
        targets: &[usize],
    ) {
        self.reset();
        let goal_at = goal.map(|g| t.center(g));
        let heuristic =
            |i: usize| -> f32 { goal_at.map_or(0.0, |g| (t.center(i) - g).norm() as f32 * 0.999) };
        let mut left: Vec<usize> = targets.to_vec();
        self.cost[start] = 0.0;
        self.touched.push(start as u32);
        self.heap.push(Reverse(key(heuristic(start), start)));
        while let Some(Reverse(k)) = self.heap.pop() {
            let i = (k & 0xffff_ffff) as usize;
            let f = f32::from_bits((k >> 32) as u32);
            if f > self.cost[i] + heuristic(i) + 1e-6 {
                continue;
            }
            self.expanded += 1;
            if goal == Some(i) {
                break;
            }
            if goal.is_none() && !targets.is_empty() {
                left.retain(|&x| x != i);
                if left.is_empty() {
                    break;
                }
            }
            let here = self.cost[i];
            for_each_move(t, allowed, i, |j, step| {
                let nc = here + step;
                if nc < self.cost[j] {
                    if self.cost[j].is_infinite() {
                        self.touched.push(j as u32);
                    }
                    self.cost[j] = nc;
                    self.parent[j] = i as u32;
                    self.heap.push(Reverse(key(nc + heuristic(j), j)));
                }
            });
        }
    }
}

/// Calls `f(j, step_m)` for each move from cell `i` to a traversable cell `j` where
/// `allowed` holds, whose passed cells are traversable and allowed too.
fn for_each_move(
    t: &Traversable,
    allowed: &dyn Fn(usize) -> bool,
    i: usize,
    mut f: impl FnMut(usize, f32),
) {
    let (w, h) = (t.width as i64, t.height as i64);
    let res = t.resolution_m as f32;
    let (c, r) = ((i as i64) % w, (i as i64) / w);
    let ok = |cc: i64, rr: i64| {
        cc >= 0 && rr >= 0 && cc < w && rr < h && {
            let j = (rr * w + cc) as usize;
            t.ok[j] && allowed(j)
        }
    };
    for &(dc, dr) in &MOVES {
        let (dc, dr) = (i64::from(dc), i64::from(dr));
        let (c2, r2) = (c + dc, r + dr);
        if !ok(c2, r2) {
            continue;
        }
        // The cells the move passes: both neighbours of a diagonal; the two cells beside
        // a knight's move's middle.
        let passes = match (dc.abs(), dr.abs()) {
            (1, 1) => ok(c + dc, r) && ok(c, r + dr),
            (2, 1) => ok(c + dc.signum(), r) && ok(c + dc.signum(), r + dr),
            (1, 2) => ok(c, r + dr.signum()) && ok(c + dc, r + dr.signum()),
            _ => true,
        };
        if passes {
            let step = ((dc * dc + dr * dr) as f32).sqrt() * res;
            f((r2 * w + c2) as usize, step);
        }
    }
}

/// The cells from `from` down a cost field (`cost_of`: the cost from a source to each
/// cell, as a search left it) to its source, each step to the neighbour that the cheapest
/// path to `from` came through; empty where `from` has no finite cost.
pub fn descend(
    t: &Traversable,
    allowed: &dyn Fn(usize) -> bool,
    cost_of: &dyn Fn(usize) -> f32,
    from: usize,
) -> Vec<usize> {
    if !cost_of(from).is_finite() {
        return Vec::new();
    }
    let mut out = vec![from];
    let mut at = from;
    while cost_of(at) > 0.0 {
        let mut best: Option<(f32, usize)> = None;
        for_each_move(t, allowed, at, |j, step| {
            let via = cost_of(j) + step;
            if cost_of(j) < cost_of(at) && best.is_none_or(|(b, _)| via < b) {
                best = Some((via, j));
            }
        });
        let Some((_, next)) = best else {
            break;
        };
        out.push(next);
        at = next;
    }
    out
}

/// The length of a polyline, metres.
pub fn length_m(path: &[Point2]) -> f64 {
    // A fold from +0: an empty sum of floats is -0.
    path.windows(2)
        .fold(0.0, |sum, w| sum + (w[1] - w[0]).norm())
}

/// The centers of a cell path's cells where its direction changes (and its ends).
fn turning_points(t: &Traversable, cells: &[usize]) -> Vec<Point2> {
    let mut out: Vec<Point2> = Vec::new();
    let w = t.width as i64;
    let dir = |a: usize, b: usize| (b as i64 % w - a as i64 % w, b as i64 / w - a as i64 / w);
    for k in 0..cells.len() {
        let keep = k == 0
            || k + 1 == cells.len()
            || dir(cells[k - 1], cells[k]) != dir(cells[k], cells[k + 1]);
        if keep {
            out.push(t.center(cells[k]));
        }
    }
    out
}

/// Shortens a path of points by straight lines of sight over traversable cells: from each
/// kept point, on to the farthest later point in sight (looking on a few points past the
/// first out of sight, as a corner can hide a nearer one).
pub fn shorten(t: &Traversable, points: &[Point2]) -> Vec<Point2> {
    let Some(&first) = points.first() else {
        return Vec::new();
    };
    let mut out = vec![first];
    let mut i = 0;
    while i + 1 < points.len() {
        let mut best = i + 1;
        let mut misses = 0;
        for j in i + 2..points.len() {
            if t.line_ok(points[i], points[j]) {
                best = j;
                misses = 0;
            } else {
                misses += 1;
                if misses > 6 {
                    break;
                }
            }
        }
        out.push(points[best]);
        i = best;
    }
    out
}

/// A cell path as points, shortened: its turning points, then [`shorten`].
pub fn smooth(t: &Traversable, cells: &[usize]) -> Vec<Point2> {
    shorten(t, &turning_points(t, cells))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 100 x 60 cells of 0.05 m, a wall across x = 2.5 m with a gap at y 2.2..2.8 m.
    fn walled() -> Traversable {
        let (w, h) = (100, 60);
        let mut cells = vec![0i8; w * h];
        for r in 0..h {
            if !(44..56).contains(&r) {
                cells[r * w + 50] = 100;
            }
        }
        let map = crate::traversable::test_map(w, h, cells);
        Traversable::of(&map, 0.2, 0.0)
    }

    #[test]
    fn a_path_goes_through_the_gap_and_is_shortened_to_near_the_optimum() {
        let t = walled();
        let (a, b) = (Point2::new(1.0, 0.5), Point2::new(4.0, 0.5));
        let (sa, sb) = (t.cell_of(a).expect("a"), t.cell_of(b).expect("b"));
        let mut search = Search::new(t.width * t.height);
        search.run(&t, &|_| true, sa, Some(sb), &[]);
        let cells = search.path_to(sb);
        assert!(!cells.is_empty());
        let path = smooth(&t, &cells);
        // The optimum touches the gap's inflated corner near (2.5, 2.2 + 0.225).
        let corner = Point2::new(2.5, 2.2 + 0.225);
        let optimum = (corner - t.center(sa)).norm() + (t.center(sb) - corner).norm();
        let len = length_m(&path);
        assert!(
            len >= optimum - 0.1 && len <= optimum * 1.03,
            "{len} vs {optimum}"
        );
        for w in path.windows(2) {
            assert!(t.line_ok(w[0], w[1]));
        }
        // Dijkstra to the same cell costs the same as A*.
        let astar = search.cost(sb);
        search.run(&t, &|_| true, sa, None, &[sb]);
        assert!((search.cost(sb) - astar).abs() < 1e-3);
    }

    #[test]
    fn a_region_that_excludes_the_gap_has_no_path() {
        let t = walled();
        let (sa, sb) = (
            t.cell_of(Point2::new(1.0, 0.5)).expect("a"),
            t.cell_of(Point2::new(4.0, 0.5)).expect("b"),
        );
        let mut search = Search::new(t.width * t.height);
        search.run(&t, &|i| i % t.width < 50, sa, Some(sb), &[]);
        assert!(search.path_to(sb).is_empty());
        assert!(search.cost(sb).is_infinite());
    }
}
