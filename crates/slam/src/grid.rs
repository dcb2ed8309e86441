//! A tiled, copy-on-write occupancy grid that grows as the robot explores.
//!
//! Each cell counts how often a beam ended in it (`hits`) and how often a beam passed through
//! or ended in it (`visits`); the hit ratio is its occupancy. It also keeps the mean of the
//! hit points within it, so that scan matching is finer than the cells. Cells are four bytes,
//! in square tiles behind `Arc`s: cloning a grid copies only the tile pointers, and a tile is
//! copied the first time a clone writes to it.

use std::sync::Arc;

const TILE_BITS: i32 = 5;
const TILE: i32 = 1 << TILE_BITS;
const TILE_CELLS: usize = (TILE * TILE) as usize;
const MASK: i32 = TILE - 1;
/// Tiles added on every side when the grid grows, so that growth is rare.
const GROWTH_MARGIN_TILES: i64 = 4;

/// One cell: hit and visit counts and the mean hit position within the cell.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Cell {
    /// Beams that ended here.
    pub hits: u8,
    /// Beams that passed through or ended here.
    pub visits: u8,
    /// Mean hit offset from the cell center along x, in `resolution / 254` units.
    pub mean_x: i8,
    /// Mean hit offset along y.
    pub mean_y: i8,
}

impl Cell {
    /// The hit ratio; `None` for a cell never observed.
    pub fn occupancy(&self) -> Option<f64> {
        (self.visits > 0).then(|| self.hits as f64 / self.visits as f64)
    }
}

#[derive(Clone)]
struct Tile([Cell; TILE_CELLS]);

/// The grid: cells addressed by integer coordinates `(floor(x / res), floor(y / res))`.
#[derive(Clone)]
pub struct Grid {
    resolution_m: f64,
    /// Cell coordinates of the lower-left corner of tile (0, 0); multiples of the tile size.
    origin: (i32, i32),
    tiles_w: i32,
    tiles_h: i32,
    tiles: Vec<Option<Arc<Tile>>>,
    /// The most tiles the grid may span in either direction.
    max_tiles: i64,
}

impl Grid {
    /// An empty grid of the given cell size that never grows past `max_extent_m` on a side
    /// (plus its growth margin): a request to cover more leaves it as it is, and what lies
    /// outside is not recorded.
    pub fn new(resolution_m: f64, max_extent_m: f64) -> Self {
        let cells = (max_extent_m / resolution_m).ceil();
        let max_tiles = if cells.is_finite() && cells > 0.0 {
            (cells / f64::from(TILE)).ceil().min(f64::from(1 << 20)) as i64
                + 2 * GROWTH_MARGIN_TILES
                + 2
        } else {
            0
        };
        Grid {
            resolution_m,
            origin: (0, 0),
            tiles_w: 0,
            tiles_h: 0,
            tiles: Vec::new(),
            max_tiles,
        }
    }

    /// Cell size, metres.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The cell containing a point.
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> (i32, i32) {
        (
            floor_i32(x / self.resolution_m),
            floor_i32(y / self.resolution_m),
        )
    }

    /// The center of a cell.
    #[inline]
    pub fn center(&self, c: (i32, i32)) -> (f64, f64) {
        (
            (c.0 as f64 + 0.5) * self.resolution_m,
            (c.1 as f64 + 0.5) * self.resolution_m,
        )
    }

    #[inline]
    fn index(&self, c: (i32, i32)) -> Option<(usize, usize)> {
        let (lx, ly) = (c.0 - self.origin.0, c.1 - self.origin.1);
        if lx < 0 || ly < 0 {
            return None;
        }
        let (tx, ty) = (lx >> TILE_BITS, ly >> TILE_BITS);
        if tx >= self.tiles_w || ty >= self.tiles_h {
            return None;
        }
        Some((
            (ty * self.tiles_w + tx) as usize,
            (((ly & MASK) << TILE_BITS) | (lx & MASK)) as usize,
        ))
    }

    /// The cell at integer coordinates (an unobserved cell outside the grid).
    #[inline]
    pub fn get(&self, c: (i32, i32)) -> Cell {
        match self.index(c) {
            Some((t, i)) => self.tiles[t]
                .as_ref()
                .map_or(Cell::default(), |tile| tile.0[i]),
            None => Cell::default(),
        }
    }

    /// The tile holding a cell, as its cells (row-major, 32 x 32) and the cell's column and
    /// row within it; `None` where no tile exists. Lets hot loops read a neighbourhood
    /// without a lookup per cell.
    #[inline]
    pub fn tile_of(&self, c: (i32, i32)) -> Option<(&[Cell], i32, i32)> {
        let (t, i) = self.index(c)?;
        let tile = self.tiles[t].as_ref()?;
        Some((&tile.0[..], i as i32 & MASK, i as i32 >> TILE_BITS))
    }

    /// Edge length of a tile, cells.
    pub const TILE_SIZE: i32 = TILE;

    /// The mean hit position of a cell, metres.
    #[inline]
    pub fn mean_hit(&self, c: (i32, i32), cell: &Cell) -> (f64, f64) {
        let (x, y) = self.center(c);
        let k = self.resolution_m / 254.0;
        (x + cell.mean_x as f64 * k, y + cell.mean_y as f64 * k)
    }

    /// Makes the grid cover every one of `points` (metres), keeping its contents; false when
    /// that would exceed its extent (see [`Grid::reserve`]).
    pub fn reserve_covering(&mut self, points: impl IntoIterator<Item = (f64, f64)>) -> bool {
        let mut bounds: Option<((i32, i32), (i32, i32))> = None;
        for (x, y) in points {
            let c = self.cell_of(x, y);
            bounds = Some(match bounds {
                None => (c, c),
                Some((lo, hi)) => (
                    (lo.0.min(c.0), lo.1.min(c.1)),
                    (hi.0.max(c.0), hi.1.max(c.1)),
                ),
            });
        }
        match bounds {
            Some((lo, hi)) => self.reserve(lo, hi),
            None => true,
        }
    }

    /// Makes the grid cover the cells from `lo` to `hi` (inclusive), keeping its contents;
    /// returns false, and leaves the grid as it was, when that would exceed its extent.
    pub fn reserve(&mut self, lo: (i32, i32), hi: (i32, i32)) -> bool {
        // In 64 bits: cells near the ends of i32 (a pose far away) must not wrap around.
        let tile = i64::from(TILE);
        let floor_tile = |v: i64| v.div_euclid(tile) * tile;
        let (lo, hi) = (
            (i64::from(lo.0), i64::from(lo.1)),
            (i64::from(hi.0), i64::from(hi.1)),
        );
        let origin = (i64::from(self.origin.0), i64::from(self.origin.1));
        let (cur_lo, cur_hi) = if self.tiles_w == 0 {
            (
                (floor_tile(lo.0), floor_tile(lo.1)),
                (floor_tile(lo.0), floor_tile(lo.1)),
            )
        } else {
            (
                origin,
                (
                    origin.0 + i64::from(self.tiles_w) * tile,
                    origin.1 + i64::from(self.tiles_h) * tile,
                ),
            )
        };
        if self.tiles_w > 0
            && lo.0 >= cur_lo.0
            && lo.1 >= cur_lo.1
            && hi.0 < cur_hi.0
            && hi.1 < cur_hi.1
        {
            return true;
        }
        // Grow with a margin of a few tiles so that growth is rare.
        let margin = GROWTH_MARGIN_TILES * tile;
        let new_lo = (
            floor_tile(lo.0.min(cur_lo.0) - margin),
            floor_tile(lo.1.min(cur_lo.1) - margin),
        );
        let new_hi = (
            floor_tile(hi.0.max(cur_hi.0 - 1) + margin) + tile,
            floor_tile(hi.1.max(cur_hi.1 - 1) + margin) + tile,
        );
        let (w, h) = ((new_hi.0 - new_lo.0) / tile, (new_hi.1 - new_lo.1) / tile);
        let cell_range = i64::from(i32::MIN)..=i64::from(i32::MAX);
        if w > self.max_tiles
            || h > self.max_tiles
            || !cell_range.contains(&new_lo.0)
            || !cell_range.contains(&new_lo.1)
            || !cell_range.contains(&new_hi.0)
            || !cell_range.contains(&new_hi.1)
        {
            return false;
        }
        let (w, h) = (w as i32, h as i32);
        let new_lo = (new_lo.0 as i32, new_lo.1 as i32);
        let mut tiles = vec![None; (w as usize) * (h as usize)];
        for ty in 0..self.tiles_h {
            for tx in 0..self.tiles_w {
                let (nx, ny) = (
                    tx + (self.origin.0 - new_lo.0) / TILE,
                    ty + (self.origin.1 - new_lo.1) / TILE,
                );
                tiles[(ny * w + nx) as usize] =
                    self.tiles[(ty * self.tiles_w + tx) as usize].take();
            }
        }
        self.origin = new_lo;
        self.tiles_w = w;
        self.tiles_h = h;
        self.tiles = tiles;
        true
    }

    #[inline]
    fn cell_mut(&mut self, c: (i32, i32)) -> Option<&mut Cell> {
        let (t, i) = self.index(c)?;
        let tile =
            self.tiles[t].get_or_insert_with(|| Arc::new(Tile([Cell::default(); TILE_CELLS])));
        Some(&mut Arc::make_mut(tile).0[i])
    }

    /// Records a beam from `from` to `to` (metres): every cell it passes is visited, and the
    /// end cell, if `hit`, is hit at `to`. The grid must cover both ends ([`Grid::reserve`]).
    pub fn integrate_beam(&mut self, from: (f64, f64), to: (f64, f64), hit: bool) {
        let (c0, c1) = (self.cell_of(from.0, from.1), self.cell_of(to.0, to.1));
        let (dx, dy) = ((c1.0 - c0.0).abs(), -(c1.1 - c0.1).abs());
        let (sx, sy) = (
            if c0.0 < c1.0 { 1 } else { -1 },
            if c0.1 < c1.1 { 1 } else { -1 },
        );
        let (mut x, mut y, mut err) = (c0.0, c0.1, dx + dy);
        // Consecutive cells mostly share a tile: take it for writing once per tile.
        let (origin, tiles_w, tiles_h) = (self.origin, self.tiles_w, self.tiles_h);
        let mut current: Option<(usize, &mut Tile)> = None;
        while (x, y) != c1 {
            let (lx, ly) = (x - origin.0, y - origin.1);
            if lx >= 0 && ly >= 0 && (lx >> TILE_BITS) < tiles_w && (ly >> TILE_BITS) < tiles_h {
                let t = ((ly >> TILE_BITS) * tiles_w + (lx >> TILE_BITS)) as usize;
                if current.as_ref().is_none_or(|(ct, _)| *ct != t) {
                    let tile = self.tiles[t]
                        .get_or_insert_with(|| Arc::new(Tile([Cell::default(); TILE_CELLS])));
                    current = Some((t, Arc::make_mut(tile)));
                }
                if let Some((_, tile)) = current.as_mut() {
                    visit(&mut tile.0[(((ly & MASK) << TILE_BITS) | (lx & MASK)) as usize]);
                }
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }

        let center = self.center(c1);
        let scale = 254.0 / self.resolution_m;
        if let Some(cell) = self.cell_mut(c1) {
            visit(cell);
            if hit {
                let n = cell.hits.saturating_add(1).max(1);
                cell.hits = n;
                let w = 1.0 / n as f64;
                let ox = ((to.0 - center.0) * scale).clamp(-127.0, 127.0);
                let oy = ((to.1 - center.1) * scale).clamp(-127.0, 127.0);
                cell.mean_x = (cell.mean_x as f64 * (1.0 - w) + ox * w).round() as i8;
                cell.mean_y = (cell.mean_y as f64 * (1.0 - w) + oy * w).round() as i8;
            }
        }
    }

    /// The observed extent: lowest and highest cell coordinates of any visited cell.
    pub fn observed_bounds(&self) -> Option<((i32, i32), (i32, i32))> {
        let mut bounds: Option<((i32, i32), (i32, i32))> = None;
        for ty in 0..self.tiles_h {
            for tx in 0..self.tiles_w {
                let Some(tile) = &self.tiles[(ty * self.tiles_w + tx) as usize] else {
                    continue;
                };
                for (i, cell) in tile.0.iter().enumerate() {
                    if cell.visits == 0 {
                        continue;
                    }
                    let c = (
                        self.origin.0 + tx * TILE + (i as i32 & MASK),
                        self.origin.1 + ty * TILE + (i as i32 >> TILE_BITS),
                    );
                    bounds = Some(match bounds {
                        None => (c, c),
                        Some((lo, hi)) => (
                            (lo.0.min(c.0), lo.1.min(c.1)),
                            (hi.0.max(c.0), hi.1.max(c.1)),
                        ),
                    });
                }
            }
        }
        bounds
    }

    /// Tiles allocated by this grid, shared or not.
    pub fn tile_count(&self) -> usize {
        self.tiles.iter().filter(|t| t.is_some()).count()
    }

    /// Bytes of one tile.
    pub const TILE_BYTES: usize = TILE_CELLS * std::mem::size_of::<Cell>();

    /// Identities of the allocated tiles, to count memory shared between grids.
    pub fn tile_ids(&self) -> impl Iterator<Item = usize> + '_ {
        self.tiles.iter().flatten().map(|t| Arc::as_ptr(t) as usize)
    }
}

/// `floor(v)` as an integer without a libm call (the baseline x86-64 has no rounding
/// instruction); saturates like `as`.
#[inline]
fn floor_i32(v: f64) -> i32 {
    let t = v as i32;
    if (t as f64) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// One more visit; counts are halved together when they would overflow, keeping the ratio.
#[inline]
fn visit(cell: &mut Cell) {
    if cell.visits == u8::MAX {
        cell.visits /= 2;
        cell.hits /= 2;
    }
    cell.visits += 1;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_beam_frees_its_path_and_hits_its_end() {
        let mut g = Grid::new(0.05, 1000.0);
        g.reserve(g.cell_of(-1.0, -1.0), g.cell_of(3.0, 3.0));
        g.integrate_beam((0.01, 0.01), (2.01, 1.03), true);
        let end = g.cell_of(2.01, 1.03);
        assert_eq!(g.get(end).hits, 1);
        let (mx, my) = g.mean_hit(end, &g.get(end));
        assert!((mx - 2.01).abs() < 1e-3 && (my - 1.03).abs() < 1e-3);
        let mid = g.cell_of(1.0, 0.5);
        assert!(g.get(mid).visits >= 1 && g.get(mid).hits == 0);
        assert_eq!(g.get(g.cell_of(-0.5, 2.0)).visits, 0);
    }

    #[test]
    fn the_grid_never_grows_past_its_extent() {
        let mut g = Grid::new(0.05, 100.0);
        assert!(g.reserve_covering([(0.0, 0.0), (90.0, 40.0)]));
        g.integrate_beam((1.0, 1.0), (2.0, 1.0), true);
        let tiles = g.tile_count();
        // A pose 23,546 km away, or at the ends of the cell range, is refused, not allocated.
        assert!(!g.reserve_covering([(8.0, 23_546_269.0)]));
        assert!(!g.reserve_covering([(f64::MAX, -f64::MAX)]));
        assert!(!g.reserve((i32::MIN, i32::MIN), (i32::MAX, i32::MAX)));
        assert_eq!(g.tile_count(), tiles);
        assert_eq!(g.get(g.cell_of(2.0, 1.0)).hits, 1);
        // Beams outside are not recorded, and do not panic.
        g.integrate_beam((8.0, 23_546_269.0), (9.0, 23_546_270.0), true);
        assert_eq!(g.get(g.cell_of(9.0, 23_546_270.0)).hits, 0);
    }

    #[test]
    fn clones_share_tiles_until_written() {
        let mut a = Grid::new(0.05, 1000.0);
        a.reserve((-10, -10), (100, 100));
        a.integrate_beam((0.0, 0.0), (4.0, 0.0), true);
        let mut b = a.clone();
        let shared: Vec<usize> = a.tile_ids().collect();
        assert_eq!(shared, b.tile_ids().collect::<Vec<_>>());
        b.integrate_beam((0.0, 0.0), (0.0, 0.5), true);
        assert_eq!(a.get(a.cell_of(0.0, 0.5)).hits, 0);
        assert_eq!(b.get(b.cell_of(0.0, 0.5)).hits, 1);
        let b_ids: Vec<usize> = b.tile_ids().collect();
        assert!(shared.iter().filter(|t| b_ids.contains(t)).count() >= shared.len() - 1);
    }

    #[test]
    fn growing_keeps_the_contents() {
        let mut g = Grid::new(0.1, 1000.0);
        g.reserve((0, 0), (10, 10));
        g.integrate_beam((0.05, 0.05), (0.55, 0.05), true);
        g.reserve((-500, -500), (500, 500));
        assert_eq!(g.get(g.cell_of(0.55, 0.05)).hits, 1);
        assert_eq!(g.observed_bounds(), Some(((0, 0), (5, 0))));
    }
}
