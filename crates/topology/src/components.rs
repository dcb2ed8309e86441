//! Connected components of a grid's cells, labelled in scan order.

use crate::free_space::for_each_neighbour4;

/// Labels the 4-connected components of `inside` cells from 1, in scan order; components of
/// fewer than `min_cells` cells get 0. Returns the labels and the number of components.
///
/// This is how the IPA benchmark reads its ground truth: free pixels (above 250) cut into
/// rooms by black lines across the doorways, specks under 100 pixels being no room.
pub fn label_components(
    inside: &[bool],
    width: usize,
    height: usize,
    min_cells: usize,
) -> (Vec<u32>, usize) {
    let mut labels = vec![0u32; width * height];
    let mut seen = vec![false; width * height];
    let mut stack = Vec::new();
    let mut members = Vec::new();
    let mut count = 0u32;
    for start in 0..width * height {
        if !inside[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        members.clear();
        while let Some(i) = stack.pop() {
            members.push(i);
            for_each_neighbour4(i % width, i / width, width, height, |j| {
                if inside[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            });
        }
        if members.len() >= min_cells {
            count += 1;
            for &i in &members {
                labels[i] = count;
            }
        }
    }
    (labels, count as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_are_four_connected_and_specks_dropped() {
        // Cell 8 touches cell 4 only diagonally: a component of its own, a speck at min 2.
        let inside = [true, false, false, true, true, false, false, false, true];
        let (labels, n) = label_components(&inside, 3, 3, 1);
        assert_eq!(n, 2);
        assert_eq!(labels, vec![1, 0, 0, 1, 1, 0, 0, 0, 2]);
        let (_, n) = label_components(&inside, 3, 3, 2);
        assert_eq!(n, 1);
    }
}
