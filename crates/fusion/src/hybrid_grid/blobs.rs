//! Blobs of cells for the hybrid grid: 8-connected components, the small ones that stand on
//! the planar grid's obstacles.

use super::{GridFrame, OCCUPIED};
use hybridmap_topology::free_space::for_each_neighbour8;

/// Per cell: whether it is, or touches, a cell the planar grid `base` has occupied: where a
/// thing in the band stands on the floor, the planar scanners saw its legs or base.
pub(super) fn on_planar_obstacles(frame: &GridFrame, base: &[i8]) -> Vec<bool> {
    let (w, h) = (frame.width, frame.height);
    (0..w * h)
        .map(|i| {
            let mut on = base[i] == OCCUPIED;
            for_each_neighbour8(i % w, i / w, w, h, |j| on |= base[j] == OCCUPIED);
            on
        })
        .collect()
}

/// Calls `visit` with the cells of each 8-connected blob of `inside` cells, in scan order
/// of their first cells.
pub(super) fn for_each_blob8(inside: &[bool], w: usize, h: usize, mut visit: impl FnMut(&[usize])) {
    let mut seen = vec![false; w * h];
    let (mut stack, mut blob) = (Vec::new(), Vec::new());
    for start in 0..w * h {
        if seen[start] || !inside[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        blob.clear();
        while let Some(i) = stack.pop() {
            blob.push(i);
            for_each_neighbour8(i % w, i / w, w, h, |j| {
                if inside[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            });
        }
        visit(&blob);
    }
}

/// Per cell: whether it lies in an 8-connected blob of `inside` cells of at most
/// `max_cells` cells with a cell where `anchored` holds.
pub(super) fn blobs_up_to(
    inside: &[bool],
    anchored: &[bool],
    w: usize,
    h: usize,
    max_cells: usize,
) -> Vec<bool> {
    let mut out = vec![false; w * h];
    for_each_blob8(inside, w, h, |blob| {
        if blob.len() <= max_cells && blob.iter().any(|&i| anchored[i]) {
            for &i in blob {
                out[i] = true;
            }
        }
    });
    out
}
