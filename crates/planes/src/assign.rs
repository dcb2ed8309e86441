//! Points to planes: each point goes to the nearest of the planes found in its cell or a
//! neighbouring one, when it lies close enough to it; otherwise to none.

use crate::cells::CellGrid;
use crate::moments::Moments;
use hybridmap_geometry::{Plane, Point3};
use rayon::prelude::*;

/// Label of a point on no plane.
pub const NO_PLANE: i32 = -1;

/// Assigns the grid's points to the planes `planes`: `cell_planes[c]` lists the planes that
/// own cell `c`. A point goes to the nearest plane of its cell within `max_distance_m`, else
/// to the nearest plane of the 26 cells around it within that distance. Writes `labels[point] = first_label + plane`; other points
/// are untouched.
pub fn assign_points(
    points: &[[f32; 3]],
    grid: &CellGrid,
    planes: &[Plane],
    cell_planes: &[Vec<u32>],
    max_distance_m: f64,
    first_label: i32,
    labels: &mut [i32],
) {
    let per_cell: Vec<Vec<(u32, i32)>> = (0..grid.cells.len())
        .into_par_iter()
        .map(|c| {
            let own = &cell_planes[c];
            let mut candidates: Vec<u32> = Vec::new();
            for nb in grid.neighbours(c) {
                candidates.extend_from_slice(&cell_planes[nb]);
            }
            if candidates.is_empty() && own.is_empty() {
                return Vec::new();
            }
            candidates.sort_unstable();
            candidates.dedup();
            grid.points_of(c)
                .iter()
                .filter_map(|&i| {
                    let p = point(&points[i as usize]);
                    // The cell's own plane first: a point on it stays, even where a plane of
                    // the next cell passes close by (a table top cutting a chair's back).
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
                    let best = nearest(own).or_else(|| nearest(&candidates));
                    best.map(|(_, k)| (i, first_label + k as i32))
                })
                .collect()
        })
        .collect();
    for (i, k) in per_cell.into_iter().flatten() {
        labels[i as usize] = k;
    }
}

/// Moves points to a nearer plane of a second set: `owned` lists, sorted by packed key of
/// cells of edge `cell_m`, the planes (indices into `planes`) owning each cell. A point
/// whose cell or a neighbouring cell is owned goes to the nearest owner within
/// `max_distance_m` when that one is nearer than the plane it is on (`planes[label]`).
pub fn reassign_to_nearer(
    points: &[[f32; 3]],
    cell_m: f64,
    owned: &[(u64, u32)],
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
            let packed = crate::cells::pack(key)?;
            let lo = owned.partition_point(|(k, _)| *k < packed);
            let q = point(p);
            let current = usize::try_from(label)
                .ok()
                .and_then(|l| planes.get(l))
                .map_or(f64::INFINITY, |pl| distance(pl, &q).abs());
            let mut best: Option<(f64, u32)> = None;
            for &(k, r) in &owned[lo..] {
                if k != packed {
                    break;
                }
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

/// The (packed key, plane) pairs of every cell within one cell of a cell owned by a plane,
/// sorted: what [`reassign_to_nearer`] looks up.
pub fn owned_neighbourhoods(
    grid: &CellGrid,
    cell_planes: &[Vec<u32>],
    first: u32,
) -> Vec<(u64, u32)> {
    let mut out = Vec::new();
    for (c, owners) in cell_planes.iter().enumerate() {
        if owners.is_empty() {
            continue;
        }
        let [x, y, z] = grid.cells[c].key;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(k) = crate::cells::pack([x + dx, y + dy, z + dz]) {
                        out.extend(owners.iter().map(|&o| (k, first + o)));
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The members of each plane: for labels `0..count`, the indices of the points carrying it,
/// in point order.
pub fn members(labels: &[i32], count: usize) -> Vec<Vec<u32>> {
    let mut sizes = vec![0usize; count];
    for &l in labels {
        if l >= 0 && (l as usize) < count {
            sizes[l as usize] += 1;
        }
    }
    let mut out: Vec<Vec<u32>> = sizes.iter().map(|&n| Vec::with_capacity(n)).collect();
    for (i, &l) in labels.iter().enumerate() {
        if l >= 0 && (l as usize) < count {
            out[l as usize].push(i as u32);
        }
    }
    out
}

/// The moments of the points `indices`.
pub fn moments_of(points: &[[f32; 3]], indices: &[u32]) -> Moments {
    let reference = indices
        .first()
        .map_or(Point3::origin(), |&i| point(&points[i as usize]));
    let mut m = Moments::new(reference);
    for &i in indices {
        m.add(&points[i as usize]);
    }
    m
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
}
