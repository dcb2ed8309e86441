//! The rooms of a map as the inflated grid connects them: each room's traversable cells cut
//! into connected components, and the portals where two components touch.
//!
//! A door of the topological map is such a portal, but so is any other place where the
//! robot can pass from one room's cells to another's (a passage the segmentation merged, a
//! room whose cells the inflation cut in two). Routing over components and portals keeps a
//! route through every passage the grid has, whatever the segmentation made of it.

use crate::Traversable;
use std::collections::HashMap;

/// The components of a grid's traversable cells, each within one room.
pub struct Components {
    /// Per cell: its component, `u32::MAX` where the cell is not traversable.
    pub comp: Vec<u32>,
    /// Per component: its room (0 for traversable cells of no room and none near).
    pub room: Vec<u32>,
    /// Per component: the bounds `(c0, r0, c1, r1)` of its cells, half-open.
    pub bounds: Vec<(usize, usize, usize, usize)>,
}

/// Where two components touch: a traversable cell of each, side by side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Portal {
    /// The two components, lower first.
    pub comps: [u32; 2],
    /// The cell of each on its side, in the order of `comps`.
    pub cells: [usize; 2],
}

const NONE: u32 = u32::MAX;

/// The 4-neighbours of cell `i`.
fn neighbours4(w: usize, h: usize, i: usize) -> impl Iterator<Item = usize> {
    let (c, r) = (i % w, i / w);
    [
        (c > 0).then(|| i - 1),
        (c + 1 < w).then(|| i + 1),
        (r > 0).then(|| i - w),
        (r + 1 < h).then(|| i + w),
    ]
    .into_iter()
    .flatten()
}

/// The components of `grid`'s traversable cells: each traversable cell takes the room of
/// `labels` (row 0 at the bottom) or, unlabelled, that of the nearest labelled traversable
/// cell it connects to; cells of one room that connect (4-neighbours, which every move of
/// the searches keeps to) are one component.
pub fn components(grid: &Traversable, labels: &[u32]) -> Components {
    let (w, h) = (grid.width, grid.height);
    let n = w * h;
    // The rooms spread over the unlabelled traversable cells, breadth first.
    let mut room: Vec<u32> = (0..n)
        .map(|i| {
            if grid.ok[i] {
                labels.get(i).copied().unwrap_or(0)
            } else {
                0
            }
        })
        .collect();
    let mut queue: std::collections::VecDeque<usize> =
        (0..n).filter(|&i| grid.ok[i] && room[i] != 0).collect();
    while let Some(i) = queue.pop_front() {
        for j in neighbours4(w, h, i) {
            if grid.ok[j] && room[j] == 0 {
                room[j] = room[i];
                queue.push_back(j);
            }
        }
    }
    let mut comp = vec![NONE; n];
    let mut rooms = Vec::new();
    let mut bounds = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..n {
        if !grid.ok[seed] || comp[seed] != NONE {
            continue;
        }
        let id = rooms.len() as u32;
        let r = room[seed];
        comp[seed] = id;
        stack.push(seed);
        let mut b = (seed % w, seed / w, seed % w + 1, seed / w + 1);
        while let Some(i) = stack.pop() {
            let (c, rr) = (i % w, i / w);
            b = (b.0.min(c), b.1.min(rr), b.2.max(c + 1), b.3.max(rr + 1));
            for j in neighbours4(w, h, i) {
                if grid.ok[j] && comp[j] == NONE && room[j] == r {
                    comp[j] = id;
                    stack.push(j);
                }
            }
        }
        rooms.push(r);
        bounds.push(b);
    }
    Components {
        comp,
        room: rooms,
        bounds,
    }
}

/// The portals between components: for each pair that touches, one per stretch of their
/// common border (8-connected), at the pair of cells nearest the stretch's middle.
pub fn portals(grid: &Traversable, comps: &Components) -> Vec<Portal> {
    let (w, h) = (grid.width, grid.height);
    let mut pairs: HashMap<(u32, u32), Vec<(usize, usize)>> = HashMap::new();
    for i in 0..w * h {
        let a = comps.comp[i];
        if a == NONE {
            continue;
        }
        for j in [
            (i % w + 1 < w).then(|| i + 1),
            (i / w + 1 < h).then(|| i + w),
        ]
        .into_iter()
        .flatten()
        {
            let b = comps.comp[j];
            if b != NONE && b != a {
                let (key, cells) = if a < b {
                    ((a, b), (i, j))
                } else {
                    ((b, a), (j, i))
                };
                pairs.entry(key).or_default().push(cells);
            }
        }
    }
    let mut keys: Vec<(u32, u32)> = pairs.keys().copied().collect();
    keys.sort_unstable();
    let mut out = Vec::new();
    for key in keys {
        let list = &pairs[&key];
        // Stretches: the first side's cells, 8-connected.
        let mut index: HashMap<usize, Vec<usize>> = HashMap::new();
        for (k, p) in list.iter().enumerate() {
            index.entry(p.0).or_default().push(k);
        }
        let mut cluster = vec![usize::MAX; list.len()];
        let mut next = 0;
        for start in 0..list.len() {
            if cluster[start] != usize::MAX {
                continue;
            }
            cluster[start] = next;
            let mut stack = vec![start];
            while let Some(k) = stack.pop() {
                let (c, r) = ((list[k].0 % w) as i64, (list[k].0 / w) as i64);
                for dr in -1..=1 {
                    for dc in -1..=1 {
                        let (cc, rr) = (c + dc, r + dr);
                        if cc < 0 || rr < 0 || cc >= w as i64 || rr >= h as i64 {
                            continue;
                        }
                        for &m in index
                            .get(&(rr as usize * w + cc as usize))
                            .map_or(&[][..], |v| &v[..])
                        {
                            if cluster[m] == usize::MAX {
                                cluster[m] = next;
                                stack.push(m);
                            }
                        }
                    }
                }
            }
            next += 1;
        }
        for id in 0..next {
            let members: Vec<(usize, usize)> = (0..list.len())
                .filter(|&k| cluster[k] == id)
                .map(|k| list[k])
                .collect();
            let (sx, sy) = members.iter().fold((0.0, 0.0), |(x, y), &(a, _)| {
                let p = grid.center(a);
                (x + p.x, y + p.y)
            });
            let k = members.len() as f64;
            let middle = hybridmap_geometry::Point2::new(sx / k, sy / k);
            let &(a, b) = members
                .iter()
                .min_by(|p, q| {
                    (grid.center(p.0) - middle)
                        .norm()
                        .total_cmp(&(grid.center(q.0) - middle).norm())
                        .then(p.0.cmp(&q.0))
                })
                .unwrap_or(&members[0]);
            out.push(Portal {
                comps: [key.0, key.1],
                cells: [a, b],
            });
        }
    }
    out
}
