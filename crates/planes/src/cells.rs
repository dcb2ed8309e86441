//! The 3D grid of cubic cells the points are sorted into (the paper's first step).
//!
//! Cells are kept sparse: the points' indices sorted by their cell's packed key, and one
//! entry per occupied cell in key order, so that finding a cell is a binary search and
//! every loop over cells runs in the same order on any number of threads.

use rayon::prelude::*;

/// Integer coordinates of a cell: `floor(p / cell_m)` per axis.
pub type CellKey = [i32; 3];

/// Largest dense box of cells [`CellGrid::build`] counts into; sparser clouds are sorted.
const DENSE_CELLS_MAX: u64 = 1 << 24;

/// Bits per axis in a packed key; coordinates beyond `+-2^20` cells are not binned.
const AXIS_BITS: u32 = 21;
const AXIS_OFFSET: i64 = 1 << (AXIS_BITS - 1);

/// No packed key: [`pack`] uses 63 bits.
const NO_KEY: u64 = u64::MAX;

/// Packs a key into a `u64` that sorts like the key (x, then y, then z).
pub fn pack(key: CellKey) -> Option<u64> {
    let mut packed = 0u64;
    for k in key {
        let v = i64::from(k) + AXIS_OFFSET;
        if !(0..(1 << AXIS_BITS)).contains(&v) {
            return None;
        }
        packed = (packed << AXIS_BITS) | v as u64;
    }
    Some(packed)
}

/// The key of the cell holding `p`; `None` for a non-finite point or one out of range.
pub fn key_of(p: &[f32; 3], cell_m: f64) -> Option<CellKey> {
    let mut key = [0i32; 3];
    for (k, &c) in key.iter_mut().zip(p) {
        let v = f64::from(c) / cell_m;
        if v.is_nan() || v.abs() >= (AXIS_OFFSET - 1) as f64 {
            return None;
        }
        // floor without a call into libm (the x86-64 baseline has no rounding instruction).
        let t = v as i64;
        *k = (if (t as f64) > v { t - 1 } else { t }) as i32;
    }
    Some(key)
}

/// One occupied cell: its key and its points' range in [`CellGrid::order`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// The cell's coordinates.
    pub key: CellKey,
    /// The packed key, for ordering and search.
    pub packed: u64,
    /// Start of its points in `order`.
    pub start: u32,
    /// End of its points in `order`.
    pub end: u32,
}

/// Points binned into cubic cells.
#[derive(Debug, Clone)]
pub struct CellGrid {
    /// Cell edge, metres.
    pub cell_m: f64,
    /// Indices of the binned points, grouped by cell, cells in key order.
    pub order: Vec<u32>,
    /// The occupied cells in key order.
    pub cells: Vec<Cell>,
}

impl CellGrid {
    /// Bins the points `indices` of `points` (non-finite ones are left out).
    pub fn build(points: &[[f32; 3]], indices: &[u32], cell_m: f64) -> CellGrid {
        // Packed (half the memory of the keys themselves); NO_KEY for a point not binned.
        let keys: Vec<u64> = indices
            .par_iter()
            .map(|&i| {
                key_of(&points[i as usize], cell_m)
                    .and_then(pack)
                    .unwrap_or(NO_KEY)
            })
            .collect();
        let binned = |k: &&u64| **k != NO_KEY;
        let (lo, hi) = keys
            .par_iter()
            .filter(binned)
            .fold(
                || ([i32::MAX; 3], [i32::MIN; 3]),
                |(lo, hi), &k| (min3(lo, unpack(k)), max3(hi, unpack(k))),
            )
            .reduce(
                || ([i32::MAX; 3], [i32::MIN; 3]),
                |(lo, hi), (l, h)| (min3(lo, l), max3(hi, h)),
            );
        let dims: Vec<u64> = (0..3)
            .map(|a| (i64::from(hi[a]) - i64::from(lo[a]) + 1).max(0) as u64)
            .collect();
        let volume = dims.iter().try_fold(1u64, |v, &d| v.checked_mul(d));
        match volume {
            // A counting sort over the dense box of cells: linear, and stable (points keep
            // their input order within a cell).
            Some(v) if v > 0 && v <= DENSE_CELLS_MAX && v <= 8 * indices.len() as u64 + 4096 => {
                let linear = |packed: u64| {
                    let k = unpack(packed);
                    let (x, y, z) = (
                        (k[0] - lo[0]) as u64,
                        (k[1] - lo[1]) as u64,
                        (k[2] - lo[2]) as u64,
                    );
                    ((x * dims[1] + y) * dims[2] + z) as usize
                };
                let mut start = vec![0u32; v as usize + 1];
                for &k in keys.iter().filter(binned) {
                    start[linear(k) + 1] += 1;
                }
                for c in 0..v as usize {
                    start[c + 1] += start[c];
                }
                let total = start[v as usize] as usize;
                let mut fill = start.clone();
                let mut order = vec![0u32; total];
                for (&i, &k) in indices.iter().zip(&keys) {
                    if k != NO_KEY {
                        let slot = &mut fill[linear(k)];
                        order[*slot as usize] = i;
                        *slot += 1;
                    }
                }
                let mut cells = Vec::new();
                for c in 0..v as usize {
                    if start[c + 1] > start[c] {
                        let z = (c as u64 % dims[2]) as i32 + lo[2];
                        let y = ((c as u64 / dims[2]) % dims[1]) as i32 + lo[1];
                        let x = (c as u64 / (dims[2] * dims[1])) as i32 + lo[0];
                        let key = [x, y, z];
                        cells.push(Cell {
                            key,
                            packed: pack(key).unwrap_or(0),
                            start: start[c],
                            end: start[c + 1],
                        });
                    }
                }
                CellGrid {
                    cell_m,
                    order,
                    cells,
                }
            }
            _ => Self::build_sorted(indices, &keys, cell_m),
        }
    }

    /// [`CellGrid::build`] for sparse boxes: a sort by packed key.
    fn build_sorted(indices: &[u32], keys: &[u64], cell_m: f64) -> CellGrid {
        let mut keyed: Vec<(u64, u32)> = indices
            .iter()
            .zip(keys)
            .filter(|(_, k)| **k != NO_KEY)
            .map(|(&i, &k)| (k, i))
            .collect();
        keyed.par_sort_unstable();
        let mut cells = Vec::new();
        let mut start = 0usize;
        while start < keyed.len() {
            let packed = keyed[start].0;
            let mut end = start + 1;
            while end < keyed.len() && keyed[end].0 == packed {
                end += 1;
            }
            cells.push(Cell {
                key: unpack(packed),
                packed,
                start: start as u32,
                end: end as u32,
            });
            start = end;
        }
        CellGrid {
            cell_m,
            order: keyed.into_iter().map(|(_, i)| i).collect(),
            cells,
        }
    }

    /// The points of cell `c`.
    pub fn points_of(&self, c: usize) -> &[u32] {
        let cell = &self.cells[c];
        &self.order[cell.start as usize..cell.end as usize]
    }

    /// The index of the cell with this key, if occupied.
    pub fn find(&self, key: CellKey) -> Option<usize> {
        let packed = pack(key)?;
        self.cells.binary_search_by_key(&packed, |c| c.packed).ok()
    }

    /// The occupied cells among the 26 neighbours of cell `c`, in a fixed order.
    pub fn neighbours(&self, c: usize) -> impl Iterator<Item = usize> + '_ {
        let [x, y, z] = self.cells[c].key;
        NEIGHBOURS
            .iter()
            .filter_map(move |[dx, dy, dz]| self.find([x + dx, y + dy, z + dz]))
    }
}

fn min3(a: CellKey, b: CellKey) -> CellKey {
    [a[0].min(b[0]), a[1].min(b[1]), a[2].min(b[2])]
}

fn max3(a: CellKey, b: CellKey) -> CellKey {
    [a[0].max(b[0]), a[1].max(b[1]), a[2].max(b[2])]
}

fn unpack(packed: u64) -> CellKey {
    let mask = (1u64 << AXIS_BITS) - 1;
    let axis = |shift: u32| (((packed >> shift) & mask) as i64 - AXIS_OFFSET) as i32;
    [axis(2 * AXIS_BITS), axis(AXIS_BITS), axis(0)]
}

/// The 26 neighbour offsets of a cell.
const NEIGHBOURS: [[i32; 3]; 26] = {
    let mut out = [[0i32; 3]; 26];
    let mut n = 0;
    let mut i = 0;
    while i < 27 {
        let d = [i / 9 - 1, (i / 3) % 3 - 1, i % 3 - 1];
        if !(d[0] == 0 && d[1] == 0 && d[2] == 0) {
            out[n] = d;
            n += 1;
        }
        i += 1;
    }
    out
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_pack_in_order_and_round_trip() {
        let keys = [[-3, 5, 0], [-3, 5, 1], [-2, -9, -9], [0, 0, 0], [4, -1, 2]];
        let packed: Vec<u64> = keys.iter().map(|&k| pack(k).expect("in range")).collect();
        assert!(packed.windows(2).all(|w| w[0] < w[1]));
        for (k, p) in keys.iter().zip(&packed) {
            assert_eq!(unpack(*p), *k);
        }
        assert!(pack([1 << 21, 0, 0]).is_none());
    }

    #[test]
    fn points_land_in_their_cells() {
        let pts = vec![
            [0.1, 0.1, 0.1],
            [0.9, 0.2, 0.3],
            [-0.1, 0.0, 0.0],
            [f32::NAN, 0.0, 0.0],
            [0.2, 0.4, 0.45],
        ];
        let all: Vec<u32> = (0..pts.len() as u32).collect();
        let g = CellGrid::build(&pts, &all, 0.5);
        assert_eq!(g.cells.len(), 3);
        let c = g.find([0, 0, 0]).expect("occupied");
        assert_eq!(g.points_of(c), &[0, 4]);
        assert_eq!(g.points_of(g.find([-1, 0, 0]).expect("occupied")), &[2]);
        assert_eq!(g.neighbours(c).count(), 2);
        assert_eq!(NEIGHBOURS.len(), 26);
        // The sorted path (a sparse box) gives the same grid.
        let far = vec![
            [0.1, 0.1, 0.1],
            [9000.0, 0.2, 0.3],
            [0.2, 0.4, 0.45],
            [-9000.0, 0.0, 0.0],
        ];
        let idx: Vec<u32> = (0..far.len() as u32).collect();
        let dense_like = CellGrid::build(&far, &idx, 0.5);
        let keys: Vec<u64> = far
            .iter()
            .map(|p| key_of(p, 0.5).and_then(pack).unwrap_or(NO_KEY))
            .collect();
        let sorted = CellGrid::build_sorted(&idx, &keys, 0.5);
        assert_eq!(dense_like.cells, sorted.cells);
        assert_eq!(dense_like.order, sorted.order);
    }
}
