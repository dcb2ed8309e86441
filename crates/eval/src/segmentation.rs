//! Scores of a room segmentation against ground truth, as the IPA room-segmentation
//! benchmark (Bormann et al., ICRA 2016) computes them, and a door detection score.
//!
//! Label images are row-major grids of room ids, 0 = no room; both images of a comparison
//! must have the same size and row order.

pub use hybridmap_topology::components::label_components;
use hybridmap_topology::free_space::{for_each_neighbour4, for_each_neighbour8};
use serde::Serialize;
use std::collections::BTreeMap;

/// Per-room recall and precision of a segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoomScores {
    /// Mean over true rooms of the largest overlap with one found room, divided by the true
    /// room's area.
    pub recall: f64,
    /// Mean over found rooms of the largest overlap with one true room, divided by the found
    /// room's area.
    pub precision: f64,
    /// Number of true rooms.
    pub true_rooms: usize,
    /// Number of found rooms.
    pub found_rooms: usize,
}

/// The IPA benchmark's room recall and precision of `found` against `truth`. An image with
/// no room scores 0 on its side.
pub fn room_scores(found: &[u32], truth: &[u32]) -> RoomScores {
    let mut overlap: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    let mut found_area: BTreeMap<u32, usize> = BTreeMap::new();
    let mut true_area: BTreeMap<u32, usize> = BTreeMap::new();
    for (&f, &t) in found.iter().zip(truth) {
        if f != 0 {
            *found_area.entry(f).or_default() += 1;
        }
        if t != 0 {
            *true_area.entry(t).or_default() += 1;
        }
        if f != 0 && t != 0 {
            *overlap.entry((t, f)).or_default() += 1;
        }
    }
    let mut best_for_true: BTreeMap<u32, usize> = BTreeMap::new();
    let mut best_for_found: BTreeMap<u32, usize> = BTreeMap::new();
    for (&(t, f), &n) in &overlap {
        let bt = best_for_true.entry(t).or_default();
        *bt = (*bt).max(n);
        let bf = best_for_found.entry(f).or_default();
        *bf = (*bf).max(n);
    }
    let mean = |areas: &BTreeMap<u32, usize>, best: &BTreeMap<u32, usize>| {
        if areas.is_empty() {
            return 0.0;
        }
        areas
            .iter()
            .map(|(id, &a)| best.get(id).copied().unwrap_or(0) as f64 / a as f64)
            .sum::<f64>()
            / areas.len() as f64
    };
    RoomScores {
        recall: mean(&true_area, &best_for_true),
        precision: mean(&found_area, &best_for_found),
        true_rooms: true_area.len(),
        found_rooms: found_area.len(),
    }
}

/// A door as a group of cells, with its center in cell units (`col + 0.5`, `row + 0.5`).
#[derive(Debug, Clone, PartialEq)]
pub struct DoorCells {
    /// The cells, row-major indices.
    pub cells: Vec<usize>,
    /// Mean of the cell centers, `(col, row)`.
    pub center: (f64, f64),
}

fn cell_groups(mark: &[bool], width: usize, height: usize, min_cells: usize) -> Vec<DoorCells> {
    let mut seen = vec![false; mark.len()];
    let mut groups = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mark.len() {
        if !mark[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut cells = Vec::new();
        while let Some(i) = stack.pop() {
            cells.push(i);
            for_each_neighbour8(i % width, i / width, width, height, |j| {
                if mark[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            });
        }
        if cells.len() >= min_cells {
            let (sc, sr) = cells.iter().fold((0.0, 0.0), |(sc, sr), &i| {
                (sc + (i % width) as f64 + 0.5, sr + (i / width) as f64 + 0.5)
            });
            let k = cells.len() as f64;
            groups.push(DoorCells {
                cells,
                center: (sc / k, sr / k),
            });
        }
    }
    groups
}

/// The true doors of a ground-truth segmentation: the separator lines drawn across free
/// space, i.e. cells free in the plain map (`map_free`) but not in the ground truth
/// (`truth_free`), grouped 8-connected; groups of fewer than `min_cells` are dropped.
pub fn true_doors(
    map_free: &[bool],
    truth_free: &[bool],
    width: usize,
    height: usize,
    min_cells: usize,
) -> Vec<DoorCells> {
    let mark: Vec<bool> = map_free
        .iter()
        .zip(truth_free)
        .map(|(&m, &t)| m && !t)
        .collect();
    cell_groups(&mark, width, height, min_cells)
}

/// The doors of a segmentation's label image: where two different rooms touch (4-adjacent
/// cells with different non-zero labels), grouped 8-connected; groups of fewer than
/// `min_cells` cells are dropped.
pub fn doors_of_labels(
    labels: &[u32],
    width: usize,
    height: usize,
    min_cells: usize,
) -> Vec<DoorCells> {
    let mut mark = vec![false; labels.len()];
    for i in 0..labels.len() {
        let li = labels[i];
        if li == 0 {
            continue;
        }
        for_each_neighbour4(i % width, i / width, width, height, |j| {
            if labels[j] != 0 && labels[j] != li {
                mark[i] = true;
            }
        });
    }
    cell_groups(&mark, width, height, min_cells)
}

/// Detection scores of found doors against true ones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DoorScores {
    /// Number of true doors.
    pub true_doors: usize,
    /// Number of found doors.
    pub found_doors: usize,
    /// Found doors matched one-to-one to a true door.
    pub matched: usize,
    /// `matched / found_doors` (1 when nothing was found and nothing was there).
    pub precision: f64,
    /// `matched / true_doors` (1 when there was no door).
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
}

/// Matches found door centers (cell units) one-to-one to true doors, nearest first: a pair
/// matches when the found center lies within `tolerance_cells` of one of the true door's
/// cells.
pub fn door_scores(
    found: &[(f64, f64)],
    truth: &[DoorCells],
    width: usize,
    tolerance_cells: f64,
) -> DoorScores {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (fi, &(fc, fr)) in found.iter().enumerate() {
        for (ti, t) in truth.iter().enumerate() {
            let d = t
                .cells
                .iter()
                .map(|&i| {
                    let (c, r) = ((i % width) as f64 + 0.5, (i / width) as f64 + 0.5);
                    (c - fc).hypot(r - fr)
                })
                .fold(f64::INFINITY, f64::min);
            if d <= tolerance_cells {
                pairs.push((d, fi, ti));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let (mut used_f, mut used_t) = (vec![false; found.len()], vec![false; truth.len()]);
    let mut matched = 0;
    for (_, fi, ti) in pairs {
        if !used_f[fi] && !used_t[ti] {
            used_f[fi] = true;
            used_t[ti] = true;
            matched += 1;
        }
    }
    let ratio = |m: usize, n: usize| if n == 0 { 1.0 } else { m as f64 / n as f64 };
    let precision = ratio(matched, found.len());
    let recall = ratio(matched, truth.len());
    let f1 = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };
    DoorScores {
        true_doors: truth.len(),
        found_doors: found.len(),
        matched,
        precision,
        recall,
        f1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_segmentation_scores_one_and_merging_costs_precision() {
        // Two rooms of 4 and 2 cells.
        let truth = [1, 1, 1, 1, 2, 2];
        let s = room_scores(&[5, 5, 5, 5, 7, 7], &truth);
        assert_eq!((s.recall, s.precision), (1.0, 1.0));
        // One found room over both: recall 1, precision 4/6.
        let s = room_scores(&[3; 6], &truth);
        assert_eq!(s.recall, 1.0);
        assert!((s.precision - 4.0 / 6.0).abs() < 1e-12);
        // The big room split in halves: recall (0.5 + 1) / 2.
        let s = room_scores(&[1, 1, 2, 2, 3, 3], &truth);
        assert!((s.recall - 0.75).abs() < 1e-12 && s.precision == 1.0);
    }

    #[test]
    fn door_lines_match_label_boundaries() {
        // A 6 x 3 corridor cut by a vertical line at column 3.
        let w = 6;
        let map_free = vec![true; 18];
        let truth_free: Vec<bool> = (0..18).map(|i| i % w != 3).collect();
        let truth = true_doors(&map_free, &truth_free, w, 3, 2);
        assert_eq!(truth.len(), 1);
        let labels: Vec<u32> = (0..18).map(|i| if i % w < 3 { 1 } else { 2 }).collect();
        let found = doors_of_labels(&labels, w, 3, 2);
        assert_eq!(found.len(), 1);
        let s = door_scores(&[found[0].center], &truth, w, 2.0);
        assert_eq!((s.matched, s.f1), (1, 1.0));
        let far = door_scores(&[(0.5, 0.5)], &truth, w, 2.0);
        assert_eq!((far.matched, far.precision, far.recall), (0, 0.0, 0.0));
    }
}
