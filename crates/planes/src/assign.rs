//! Points to planes: each point goes to the nearest of the planes found in its cell or a
//! neighbouring one, when it lies close enough to it; otherwise to none.

use crate::cells::{CellGrid, CellKey};
use crate::chunked;
use crate::moments::Moments;
use hybridmap_geometry::{Plane, Point3};
use rayon::prelude::*;

/// Label of a point on no plane.
pub const NO_PLANE: i32 = -1;

/// Assigns the grid's points to the planes `planes`: `cell_planes[c]` lists the planes that
/// own cell `c`. A point goes to the nearest plane of its cell within `max_distance_m`, else
/// to the nearest plane of the 26 cells around it within that distance. Writes
/// `labels[point] = first_label + plane` (`first_label` at least 0); other points are
/// untouched.
pub fn assign_points(
    points: &[[f32; 3]],
    grid: &CellGrid,
    planes: &[Plane],
    cell_planes: &[Vec<u32>],
    max_distance_m: f64,
    first_label: i32,
    labels: &mut [i32],
) {
    // Each cell's points are a run of `grid.order`: their planes are found cell by cell in
    // parallel, into the runs of one array in that order, and then written to the points.
    let mut found = vec![NO_PLANE; grid.order.len()];
    let mut runs: Vec<&mut [i32]> = Vec::with_capacity(grid.cells.len());
    let mut rest = &mut found[..];
    for cell in &grid.cells {
        let (run, tail) = rest.split_at_mut((cell.end - cell.start) as usize);
        runs.push(run);
        rest = tail;
    }
    runs.into_par_iter().enumerate().for_each(|(c, run)| {
        let own = &cell_planes[c];
        let mut candidates: Vec<u32> = Vec::new();
        for nb in grid.neighbours(c) {
            candidates.extend_from_slice(&cell_planes[nb]);
        }
        if candidates.is_empty() && own.is_empty() {
            return;
        }
        candidates.sort_unstable();
        candidates.dedup();
        for (label, &i) in run.iter_mut().zip(grid.points_of(c)) {
            let p = point(&points[i as usize]);
            // The cell's own plane first: a point on it stays, even where a plane of the
            // next cell passes close by (a table top cutting a chair's back).
            let nearest = |ks: &[u32]| {
                let mut best: Option<(f64, u32)> = None;
                for &k in ks {
                    let d = distance(&planes[k as usize], &p).abs();
                    if d < max_distance_m && best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, k));
                    }
                }
                best
            };
            if let Some((_, k)) = nearest(own).or_else(|| nearest(&candidates)) {
                *label = first_label + k as i32;
            }
        }
    });
    for (&i, &label) in grid.order.iter().zip(&found) {
        if label != NO_PLANE {
            labels[i as usize] = label;
        }
    }
}

/// The planes owning each cell within one cell of a cell a plane owns: what
/// [`reassign_to_nearer`] looks up.
#[derive(Debug, Clone, Default)]
pub struct OwnedCells {
    /// (cell key, plane) pairs, sorted by key.
    pairs: Vec<(CellKey, u32)>,
    /// The lowest key of the box around the pairs' cells.
    lo: CellKey,
    /// The box's cells per axis.
    dims: [usize; 3],
    /// For each cell of the box (x major, then y, then z: the pairs' order), the first of
    /// its pairs; one entry more than cells. Empty when the box would be too large, and
    /// cells are then found by a binary search.
    start: Vec<u32>,
}

/// Largest box [`OwnedCells`] indexes densely, in cells.
const OWNED_BOX_MAX: usize = 1 << 24;

impl OwnedCells {
    /// The owned cells of `grid` (`cell_planes[c]`, numbered from `first`) and the cells
    /// around them.
    pub fn new(grid: &CellGrid, cell_planes: &[Vec<u32>], first: u32) -> OwnedCells {
        let mut pairs = Vec::new();
        for (c, owners) in cell_planes.iter().enumerate() {
            if owners.is_empty() {
                continue;
            }
            let [x, y, z] = grid.cells[c].key;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let k = [x + dx, y + dy, z + dz];
                        pairs.extend(owners.iter().map(|&o| (k, first + o)));
                    }
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let Some(&(first_key, _)) = pairs.first() else {
            return OwnedCells::default();
        };
        let (mut lo, mut hi) = (first_key, first_key);
        for (k, _) in &pairs {
            for a in 0..3 {
                lo[a] = lo[a].min(k[a]);
                hi[a] = hi[a].max(k[a]);
            }
        }
        let dims = [0, 1, 2].map(|a| (i64::from(hi[a]) - i64::from(lo[a]) + 1) as usize);
        let cells = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
        let mut owned = OwnedCells {
            pairs,
            lo,
            dims,
            start: Vec::new(),
        };
        if cells <= OWNED_BOX_MAX && owned.pairs.len() < u32::MAX as usize {
            let mut start = vec![0u32; cells + 1];
            for (k, _) in &owned.pairs {
                if let Some(c) = owned.index(k) {
                    start[c + 1] += 1;
                }
            }
            for c in 0..cells {
                start[c + 1] += start[c];
            }
            owned.start = start;
        }
        owned
    }

    /// The index of cell `k` in the box, if inside.
    fn index(&self, k: &CellKey) -> Option<usize> {
        let mut c = 0usize;
        for ((&k, &lo), &dim) in k.iter().zip(&self.lo).zip(&self.dims) {
            let v = i64::from(k) - i64::from(lo);
            if v < 0 || v as usize >= dim {
                return None;
            }
            c = c * dim + v as usize;
        }
        Some(c)
    }

    /// The planes owning cell `k`.
    fn owners(&self, k: &CellKey) -> &[(CellKey, u32)] {
        if self.start.is_empty() {
            let lo = self.pairs.partition_point(|(q, _)| q < k);
            let hi = lo + self.pairs[lo..].partition_point(|(q, _)| q == k);
            return &self.pairs[lo..hi];
        }
        match self.index(k) {
            Some(c) => &self.pairs[self.start[c] as usize..self.start[c + 1] as usize],
            None => &[],
        }
    }

    /// Whether no cell is owned.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }
}

/// Moves points to a nearer plane of a second set, whose planes (indices into `planes`)
/// own the cells of edge `cell_m` in `owned`: a point in an owned cell goes to the nearest
/// owner within `max_distance_m` when that one is nearer than the plane it is on
/// (`planes[label]`).
pub fn reassign_to_nearer(
    points: &[[f32; 3]],
    cell_m: f64,
    owned: &OwnedCells,
    planes: &[Plane],
    max_distance_m: f64,
    labels: &mut [i32],
) {
    if owned.is_empty() {
        return;
    }
    let moves: Vec<(usize, i32)> = labels
        .par_iter()
        .enumerate()
        .filter_map(|(i, &label)| {
            let p = &points[i];
            let key = crate::cells::key_of(p, cell_m)?;
            let owners = owned.owners(&key);
            if owners.is_empty() {
                return None;
            }
            let q = point(p);
            let current = usize::try_from(label)
                .ok()
                .and_then(|l| planes.get(l))
                .map_or(f64::INFINITY, |pl| distance(pl, &q).abs());
            let mut best: Option<(f64, u32)> = None;
            for &(_, r) in owners {
                let d = distance(&planes[r as usize], &q).abs();
                if d < max_distance_m && d < current && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, r));
                }
            }
            best.map(|(_, r)| (i, r as i32))
        })
        .collect();
    for (i, r) in moves {
        labels[i] = r;
    }
}

/// The members of each plane: for labels `0..count`, the indices of the points carrying it,
/// in point order.
pub fn members(labels: &[i32], count: usize) -> Vec<Vec<u32>> {
    let of_chunk = |r: std::ops::Range<usize>| {
        let mut sizes = vec![0usize; count];
        for &l in &labels[r.clone()] {
            if l >= 0 && (l as usize) < count {
                sizes[l as usize] += 1;
            }
        }
        let mut out: Vec<Vec<u32>> = sizes.iter().map(|&n| Vec::with_capacity(n)).collect();
        for (i, &l) in labels[r.clone()].iter().enumerate() {
            if l >= 0 && (l as usize) < count {
                out[l as usize].push((r.start + i) as u32);
            }
        }
        out
    };
    let mut parts = chunked::per_chunk(labels.len(), of_chunk);
    if parts.len() == 1 {
        return parts.pop().unwrap_or_default();
    }
    // The chunks' lists of each label, one after the other.
    (0..count)
        .into_par_iter()
        .map(|l| {
            let mut all = Vec::with_capacity(parts.iter().map(|p| p[l].len()).sum());
            for p in &parts {
                all.extend_from_slice(&p[l]);
            }
            all
        })
        .collect()
}

/// The moments of the points `indices`; a large set's are summed per chunk (see
/// [`crate::chunked`]) and merged in order.
pub fn moments_of(points: &[[f32; 3]], indices: &[u32]) -> Moments {
    let sum = |indices: &[u32]| {
        let reference = indices
            .first()
            .map_or(Point3::origin(), |&i| point(&points[i as usize]));
        let mut m = Moments::new(reference);
        for &i in indices {
            m.add(&points[i as usize]);
        }
        m
    };
    let parts = chunked::per_chunk(indices.len(), |r| sum(&indices[r]));
    let mut all = parts[0];
    for part in &parts[1..] {
        all.merge(part);
    }
    all
}

/// Signed distance of `p` from `plane` (inlined: the hot loops call it for every point).
#[inline]
pub fn distance(plane: &Plane, p: &Point3) -> f64 {
    plane.normal.dot(&p.coords) - plane.d
}

/// A stored point in `f64`.
pub fn point(p: &[f32; 3]) -> Point3 {
    Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::Vector3;

    #[test]
    fn points_go_to_the_nearest_plane_of_their_neighbourhood() {
        let pts = vec![
            [0.1, 0.1, 0.01],
            [0.1, 0.1, 0.2],
            [0.6, 0.1, 0.02],
            [3.0, 3.0, 0.0],
        ];
        let idx: Vec<u32> = (0..4).collect();
        let grid = CellGrid::build(&pts, &idx, 0.5);
        let floor = Plane {
            normal: Vector3::z(),
            d: 0.0,
        };
        let mut cell_planes = vec![Vec::new(); grid.cells.len()];
        if let Some(c) = grid.find([0, 0, 0]) {
            cell_planes[c].push(0);
        }
        let mut labels = vec![NO_PLANE; 4];
        assign_points(&pts, &grid, &[floor], &cell_planes, 0.03, 0, &mut labels);
        // Near and in (or beside) the plane's cell: assigned; too far off or far away: not.
        assert_eq!(labels, vec![0, NO_PLANE, 0, NO_PLANE]);
        assert_eq!(members(&labels, 1), vec![vec![0, 2]]);
    }

    #[test]
    fn owned_cells_are_found_densely_and_by_search_alike() {
        let pts: Vec<[f32; 3]> = (0..40)
            .map(|k| [k as f32 * 0.13, (k % 7) as f32 * 0.21, (k % 3) as f32 * 0.4])
            .collect();
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let grid = CellGrid::build(&pts, &idx, 0.2);
        let cell_planes: Vec<Vec<u32>> = (0..grid.cells.len())
            .map(|c| {
                if c % 4 == 0 {
                    vec![(c % 3) as u32]
                } else {
                    Vec::new()
                }
            })
            .collect();
        let dense = OwnedCells::new(&grid, &cell_planes, 5);
        assert!(!dense.start.is_empty());
        let mut sparse = dense.clone();
        sparse.start.clear();
        let mut found = 0;
        for x in -2..30 {
            for y in -2..9 {
                for z in -2..8 {
                    let k = [x, y, z];
                    assert_eq!(dense.owners(&k), sparse.owners(&k), "cell {k:?}");
                    found += dense.owners(&k).len();
                }
            }
        }
        assert_eq!(found, dense.pairs.len());
    }
}
