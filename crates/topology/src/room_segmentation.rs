//! Room segmentation of an occupancy grid's free space.
//!
//! Rooms are the basins of the clearance (the distance to the nearest blocked cell), and
//! doors the saddles between them that are narrow both in absolute terms (a door is at most
//! [`SegmentationConfig::door_max_width_m`] wide) and relative to the rooms on either side
//! (a constriction). The steps:
//!
//! 1. Small blocked islands (chairs, bins, free-standing furniture) are taken as free, so
//!    that clutter neither divides a room nor is left out of it.
//! 2. The exact Euclidean clearance of every free cell.
//! 3. A watershed from the clearance maxima downwards over 4-connected free cells: every
//!    local maximum starts a basin, and where two basins meet first, at the highest level,
//!    is their saddle.
//! 4. Basins are merged, highest saddle first, unless the saddle is a door: no wider than a
//!    door, and at most [`SegmentationConfig::constriction_ratio`] of the smaller of the two
//!    regions' peak clearances. This is a persistence hierarchy: a corridor whose width
//!    wavers stays one room, a room behind a doorway does not.
//! 5. Regions smaller than a room are merged into the neighbour they share the widest
//!    saddle with; isolated specks are no room.
//! 6. The remaining saddles between two rooms are the doors: the segment across the passage
//!    between the two nearest blocked cells.

use crate::free_space::{FreeSpace, for_each_neighbour4};
use crate::lines::{
    LineConfig, Opening, OpeningConfig, corner_openings, grid_segments, openings, walls,
};
use hybridmap_geometry::{Point2, Pose2, Segment2, Vector2, squared_distance_transform_capped};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Parameters of [`segment_rooms`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentationConfig {
    /// Blocked islands (not touching the map border) up to this area are clutter and taken
    /// as free, m².
    pub clutter_max_area_m2: f64,
    /// Passages narrower than this are no doors (a robot cannot pass): they are not listed,
    /// though they still keep apart two regions they constrict (a gap in a drawn wall),
    /// metres.
    pub door_min_width_m: f64,
    /// Passages wider than this are no doors: the regions they join are one room, metres.
    pub door_max_width_m: f64,
    /// A saddle is a door only where its clearance is at most this fraction of the peak
    /// clearance of both regions it joins.
    pub constriction_ratio: f64,
    /// Regions smaller than this are merged into a neighbour, m².
    pub min_room_area_m2: f64,
    /// Free components smaller than this, with no neighbour, are not rooms, m².
    pub min_free_area_m2: f64,
    /// Close the door-wide gaps between collinear walls of the grid before the watershed,
    /// so that a doorway as wide as the room behind it (a cubicle's open front) is still a
    /// door.
    pub close_openings: bool,
    /// Walls and openings of the grid, for `close_openings`; walls from 0.6 m, as the jambs
    /// beside a door are often short.
    pub lines: LineConfig,
}

impl Default for SegmentationConfig {
    fn default() -> Self {
        SegmentationConfig {
            clutter_max_area_m2: 0.5,
            door_min_width_m: 0.5,
            door_max_width_m: 2.0,
            constriction_ratio: 0.7,
            min_room_area_m2: 1.0,
            min_free_area_m2: 0.25,
            close_openings: true,
            lines: LineConfig {
                min_wall_length_m: 0.6,
                ..LineConfig::default()
            },
        }
    }
}

/// One room of a segmentation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoomRegion {
    /// Label of the room's cells, from 1.
    pub id: u32,
    /// Number of cells.
    pub cells: usize,
    /// Largest clearance inside the room, metres.
    pub peak_clearance_m: f64,
}

/// A door: the narrowest passage between two rooms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DoorPassage {
    /// The two rooms, lower id first.
    pub rooms: [u32; 2],
    /// The saddle cell (the passage's centre).
    pub cell: usize,
    /// Across the passage, between the centres of the two nearest blocked cells, in world
    /// coordinates.
    pub segment: Segment2,
    /// Free width of the passage, metres.
    pub width_m: f64,
}

/// The rooms and doors of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct RoomSegmentation {
    /// Columns of the grid.
    pub width: usize,
    /// Rows of the grid.
    pub height: usize,
    /// A room id per cell (row-major, row 0 at the bottom), 0 where there is no room.
    pub labels: Vec<u32>,
    /// The rooms, by id (`rooms[k].id == k + 1`).
    pub rooms: Vec<RoomRegion>,
    /// The doors.
    pub doors: Vec<DoorPassage>,
    /// Cells of blocked clutter taken as free.
    pub clutter_cells: usize,
}

/// A watershed basin meeting another one.
#[derive(Debug, Clone, Copy)]
struct Saddle {
    a: u32,
    b: u32,
    /// Squared clearance at the saddle, cells².
    level: u32,
    cell: usize,
}

/// Cuts the free space into rooms and finds the doors between them (see the module docs).
pub fn segment_rooms(input: &FreeSpace, config: &SegmentationConfig) -> RoomSegmentation {
    let (w, h) = (input.width, input.height);
    let Some((c0, r0, cw, ch)) = input.free_bounds(1) else {
        return RoomSegmentation {
            width: w,
            height: h,
            labels: vec![0; w * h],
            rooms: Vec::new(),
            doors: Vec::new(),
            clutter_cells: 0,
        };
    };
    // Work on the block around the free space only: maps have wide margins outside.
    let block = input.crop(c0, r0, cw, ch);
    let inner = segment_block(&block, config);
    let to_full = |i: usize| (i / cw + r0) * w + i % cw + c0;
    let mut labels = vec![0u32; w * h];
    for (r, row) in inner.labels.chunks_exact(cw).enumerate() {
        let start = (r + r0) * w + c0;
        labels[start..start + cw].copy_from_slice(row);
    }
    let doors = inner
        .doors
        .into_iter()
        .map(|d| DoorPassage {
            cell: to_full(d.cell),
            ..d
        })
        .collect();
    RoomSegmentation {
        width: w,
        height: h,
        labels,
        rooms: inner.rooms,
        doors,
        clutter_cells: inner.clutter_cells,
    }
}

/// [`segment_rooms`] on a block of cells holding all the free space.
fn segment_block(input: &FreeSpace, config: &SegmentationConfig) -> RoomSegmentation {
    let (mut space, clutter_cells) = input.without_clutter(config.clutter_max_area_m2);
    let (w, h) = (space.width, space.height);
    let res = space.resolution_m;
    let barriers = if config.close_openings {
        opening_barriers(&space, &config.lines)
    } else {
        Vec::new()
    };
    for b in &barriers {
        for &i in &b.cells {
            space.free[i] = false;
        }
    }
    let cap = u32::try_from(w * w + h * h).unwrap_or(u32::MAX);
    let level = squared_distance_transform_capped(&space.free, w, h, cap);

    let (basin_of, peaks, saddles) = watershed(&space.free, &level, w, h);

    // Persistence merge, widest saddle first.
    let clearance_m = |lvl: u32| f64::from(lvl).sqrt() * res;
    // The free width of a passage whose centre has clearance `c` cells: 2c - 1 cells.
    let passage_width_m = |lvl: u32| (2.0 * f64::from(lvl).sqrt() - 1.0).max(0.0) * res;
    let mut sets = DisjointSets::new(peaks.iter().map(|&p| clearance_m(p)).collect());
    for s in &saddles {
        let (ra, rb) = (sets.find(s.a), sets.find(s.b));
        if ra == rb {
            continue;
        }
        let width = passage_width_m(s.level);
        let smaller_peak = sets.peak_m[ra as usize].min(sets.peak_m[rb as usize]);
        let constriction = clearance_m(s.level) <= config.constriction_ratio * smaller_peak;
        if !(width <= config.door_max_width_m && constriction) {
            sets.union(ra, rb);
        }
    }

    let min_room_cells = config.min_room_area_m2 / (res * res);
    join_passages(&space, &barriers, &basin_of, min_room_cells, &mut sets);

    // Regions too small for a room join the neighbour with the widest saddle.
    // Each basin's cells and its first cell in scan order, by bands of rows in parallel
    // (one pair of lists per parallel split, not per band: their size is the number of
    // basins).
    let basins = peaks.len();
    let per_basin = || (vec![0usize; basins], vec![usize::MAX; basins]);
    let (basin_area, first_cell) = row_bands(h)
        .into_par_iter()
        .fold(per_basin, |(mut area, mut first), rows| {
            let cells = rows.start * w..rows.end * w;
            for (i, &b) in cells.clone().zip(&basin_of[cells]) {
                if b != NONE {
                    area[b as usize] += 1;
                    first[b as usize] = first[b as usize].min(i);
                }
            }
            (area, first)
        })
        .reduce(per_basin, |(mut area, mut first), (a, f)| {
            area.iter_mut().zip(&a).for_each(|(x, y)| *x += y);
            first
                .iter_mut()
                .zip(&f)
                .for_each(|(x, y)| *x = (*x).min(*y));
            (area, first)
        });
    let mut area = vec![0usize; peaks.len()];
    for (b, &cells) in basin_area.iter().enumerate() {
        area[sets.find(b as u32) as usize] += cells;
    }
    for s in &saddles {
        let (ra, rb) = (sets.find(s.a), sets.find(s.b));
        if ra == rb {
            continue;
        }
        if (area[ra as usize] as f64) < min_room_cells
            || (area[rb as usize] as f64) < min_room_cells
        {
            let total = area[ra as usize] + area[rb as usize];
            let root = sets.union(ra, rb);
            area[root as usize] = total;
        }
    }

    // Final labels, numbered in scan order.
    let min_free_cells = config.min_free_area_m2 / (res * res);
    // The room id of each set's root (0: none yet); indexed, not hashed: it is looked up
    // for every free cell.
    let mut id_of_root: Vec<u32> = vec![0; sets.parent.len()];
    // The same per basin (0: none), given to the basins in the order of their first cells:
    // rooms are numbered in scan order.
    let mut id_of_basin: Vec<u32> = vec![0; basins];
    let mut rooms: Vec<RoomRegion> = Vec::new();
    let mut by_first: Vec<u32> = (0..basins as u32)
        .filter(|&b| first_cell[b as usize] != usize::MAX)
        .collect();
    by_first.sort_unstable_by_key(|&b| first_cell[b as usize]);
    for b in by_first {
        let root = sets.find(b);
        if (area[root as usize] as f64) < min_free_cells {
            continue;
        }
        let slot = &mut id_of_root[root as usize];
        if *slot == 0 {
            rooms.push(RoomRegion {
                id: rooms.len() as u32 + 1,
                cells: area[root as usize],
                peak_clearance_m: sets.peak_m[root as usize],
            });
            *slot = rooms.len() as u32;
        }
        id_of_basin[b as usize] = *slot;
    }
    let mut labels: Vec<u32> = basin_of
        .par_iter()
        .map(|&b| {
            if b == NONE {
                0
            } else {
                id_of_basin[b as usize]
            }
        })
        .collect();

    let mut doors = find_doors(&space, &level, &saddles, &mut sets, &id_of_root, config);
    doors.extend(barrier_doors(&space, &barriers, &labels, &doors, config));
    // Barrier cells join a neighbouring room, so that rooms meet at their doors.
    for _ in 0..2 {
        for b in &barriers {
            for &i in &b.cells {
                if labels[i] != 0 || !input.free[i] {
                    continue;
                }
                let mut found = 0;
                for_each_neighbour4(i % w, i / w, w, h, |j| {
                    if found == 0 && labels[j] != 0 {
                        found = labels[j];
                    }
                });
                labels[i] = found;
            }
        }
    }
    space.free.clone_from(&input.free);
    RoomSegmentation {
        width: w,
        height: h,
        labels,
        rooms,
        doors,
        clutter_cells,
    }
}

const NONE: u32 = u32::MAX;

/// Regions bounded more by closed openings than by walls are passages, not rooms: the aisle
/// between two rows of cubicles whose fronts were closed (closed at its ends too, where the
/// rows' outer walls leave a door-wide gap), or what is left of a doorway's recess; so are
/// pieces smaller than a room that a closed opening cut off (a pocket between furniture and
/// a wall). Touching passages join up, and each passage then joins the largest region it
/// meets, through the free space or across a closed opening.
fn join_passages(
    space: &FreeSpace,
    barriers: &[Barrier],
    basin_of: &[u32],
    min_room_cells: f64,
    sets: &mut DisjointSets,
) {
    if barriers.is_empty() {
        return;
    }
    let (w, h) = (space.width, space.height);
    let mut is_barrier = vec![false; w * h];
    for b in barriers {
        for &i in &b.cells {
            is_barrier[i] = true;
        }
    }
    let regions = sets.parent.len();
    // The region of each basin, looked up once.
    let root: Vec<u32> = (0..regions as u32).map(|b| sets.find(b)).collect();
    // Each region's area and how many of its cells' sides face a closed opening or a wall;
    // bands of rows in parallel.
    // Folded into one set of counts per parallel split, not per band: their size is the
    // number of regions.
    let counts = |mut c: RegionCounts, rows: std::ops::Range<usize>| {
        for row in rows {
            for col in 0..w {
                let i = row * w + col;
                if basin_of[i] == NONE || is_barrier[i] {
                    continue;
                }
                let r = root[basin_of[i] as usize] as usize;
                c.area[r] += 1;
                for_each_neighbour4(col, row, w, h, |j| {
                    if is_barrier[j] {
                        c.on_barrier[r] += 1;
                    } else if !space.free[j] {
                        c.on_wall[r] += 1;
                    }
                });
            }
        }
        c
    };
    let RegionCounts {
        area,
        on_barrier,
        on_wall,
    } = row_bands(h)
        .into_par_iter()
        .fold(|| RegionCounts::new(regions), counts)
        .reduce(|| RegionCounts::new(regions), RegionCounts::add);
    let passage = |r: u32| {
        on_barrier[r as usize] > on_wall[r as usize]
            || (on_barrier[r as usize] > 0 && (area[r as usize] as f64) < min_room_cells)
    };
    if !(0..regions as u32).any(|r| root[r as usize] == r && passage(r)) {
        return;
    }
    // Where the regions next to a passage meet it: across a closed opening (the regions
    // within two cells of its cells), or through the free space (side by side cells of two
    // regions; each pair of cells once, from its left or lower cell).
    let mut touching: Vec<(u32, u32)> = Vec::new();
    for &i in barriers.iter().flat_map(|b| &b.cells) {
        let (c, r) = ((i % w) as i64, (i / w) as i64);
        let mut near: Vec<u32> = Vec::new();
        for dy in -2..=2i64 {
            for dx in -2..=2i64 {
                let (x, y) = (c + dx, r + dy);
                if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                    continue;
                }
                let b = basin_of[y as usize * w + x as usize];
                if b != NONE && !near.contains(&root[b as usize]) {
                    near.push(root[b as usize]);
                }
            }
        }
        for (k, &a) in near.iter().enumerate() {
            for &b in &near[k + 1..] {
                if passage(a) || passage(b) {
                    touching.push((a.min(b), a.max(b)));
                }
            }
        }
    }
    let meetings = |rows: std::ops::Range<usize>| {
        let mut pairs = Vec::new();
        for row in rows {
            for col in 0..w {
                let i = row * w + col;
                let bi = basin_of[i];
                if bi == NONE || is_barrier[i] {
                    continue;
                }
                let right = (col + 1 < w).then_some(i + 1);
                let up = (row + 1 < h).then_some(i + w);
                for j in right.into_iter().chain(up) {
                    let bj = basin_of[j];
                    // One basin is one region: only a change of basin can meet another.
                    if bj == bi || bj == NONE || is_barrier[j] {
                        continue;
                    }
                    let (ri, rj) = (root[bi as usize], root[bj as usize]);
                    if ri != rj && (passage(ri) || passage(rj)) {
                        pairs.push((ri.min(rj), ri.max(rj)));
                    }
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        pairs
    };
    let through_free: Vec<Vec<(u32, u32)>> = row_bands(h).into_par_iter().map(meetings).collect();
    touching.extend(through_free.into_iter().flatten());
    touching.sort_unstable();
    touching.dedup();
    // Touching passages are one passage.
    for &(a, b) in &touching {
        if passage(a) && passage(b) {
            let (ra, rb) = (sets.find(a), sets.find(b));
            if ra != rb {
                sets.union(ra, rb);
            }
        }
    }
    // Each passage joins the largest room it meets (ties to the lower id).
    let mut best: HashMap<u32, (usize, u32)> = HashMap::new();
    for &(a, b) in &touching {
        for (p, o) in [(a, b), (b, a)] {
            if !passage(p) || passage(o) {
                continue;
            }
            let group = sets.find(p);
            let e = best.entry(group).or_insert((0, u32::MAX));
            let size = area[o as usize];
            if size > e.0 || (size == e.0 && o < e.1) {
                *e = (size, o);
            }
        }
    }
    let mut joins: Vec<(u32, u32)> = best.into_iter().map(|(g, (_, o))| (g, o)).collect();
    joins.sort_unstable();
    for (g, o) in joins {
        let (a, b) = (sets.find(g), sets.find(o));
        if a != b {
            sets.union(a, b);
        }
    }
}

/// Per region: its free cells (closed openings aside) and the sides of them that face a
/// closed opening or a wall.
struct RegionCounts {
    area: Vec<usize>,
    on_barrier: Vec<usize>,
    on_wall: Vec<usize>,
}

impl RegionCounts {
    fn new(regions: usize) -> Self {
        RegionCounts {
            area: vec![0; regions],
            on_barrier: vec![0; regions],
            on_wall: vec![0; regions],
        }
    }

    fn add(mut self, other: Self) -> Self {
        for (a, b) in [
            (&mut self.area, &other.area),
            (&mut self.on_barrier, &other.on_barrier),
            (&mut self.on_wall, &other.on_wall),
        ] {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
        self
    }
}

/// Rows `0..h` in bands of about 64 rows, for work spread over threads.
fn row_bands(h: usize) -> Vec<std::ops::Range<usize>> {
    const ROWS: usize = 64;
    (0..h.div_ceil(ROWS))
        .map(|k| k * ROWS..((k + 1) * ROWS).min(h))
        .collect()
}

/// The watershed of the squared clearance `level` over 4-connected free cells, from the
/// maxima down: the basin of every free cell, each basin's peak level, and the saddles
/// between basins, highest first.
fn watershed(
    free: &[bool],
    level: &[u32],
    w: usize,
    h: usize,
) -> (Vec<u32>, Vec<u32>, Vec<Saddle>) {
    // The flooding works on the grid framed by one blocked cell on each side, so that every
    // free cell has its four neighbours at fixed offsets, with no test of the grid's edges.
    let pw = w + 2;
    let unframed = |p: usize| (p / pw - 1) * w + p % pw - 1;
    // Counting sort of the free cells by level, highest first; ties in scan order. The
    // counts by bands of rows in parallel.
    let levels = free
        .par_iter()
        .zip(level)
        .filter(|(f, _)| **f)
        .map(|(_, &l)| l as usize + 1)
        .max()
        .unwrap_or(0);
    // One count per level and parallel split (not per band: levels can be many).
    let count: Vec<u32> = row_bands(h)
        .into_par_iter()
        .fold(
            || vec![0u32; levels],
            |mut c, rows| {
                let cells = rows.start * w..rows.end * w;
                for (&f, &l) in free[cells.clone()].iter().zip(&level[cells]) {
                    if f {
                        c[l as usize] += 1;
                    }
                }
                c
            },
        )
        .reduce(
            || vec![0u32; levels],
            |mut a, b| {
                a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                a
            },
        );
    // The first slot of each level, highest level first.
    let mut start = vec![0u32; levels];
    let mut next = 0u32;
    for l in (0..levels).rev() {
        start[l] = next;
        next += count[l];
    }
    let mut order = vec![0u32; next as usize];
    // The slots are filled by two groups of levels side by side, the higher and the lower
    // half of the cells (each group's slots are one stretch of `order`); each visits the
    // cells in scan order, so ties stay in scan order.
    // Levels `split..` are the higher group; `start[split - 1]` slots are theirs.
    let slots_above = |split: usize| if split == 0 { next } else { start[split - 1] };
    let split = (1..=levels)
        .rev()
        .find(|&l| slots_above(l) >= next / 2)
        .unwrap_or(0);
    let (high, low) = order.split_at_mut(slots_above(split) as usize);
    let fill = |slots: &mut [u32], lo: usize, hi: usize| {
        // Levels `lo..hi`; slots counted from the stretch's start.
        let offset = start.get(hi.wrapping_sub(1)).copied().unwrap_or(0);
        let mut slot: Vec<u32> = start[lo..hi].iter().map(|&s| s - offset).collect();
        for r in 0..h {
            for c in 0..w {
                let i = r * w + c;
                let l = level[i] as usize;
                if free[i] && (lo..hi).contains(&l) {
                    let k = &mut slot[l - lo];
                    slots[*k as usize] = ((r + 1) * pw + c + 1) as u32;
                    *k += 1;
                }
            }
        }
    };
    rayon::join(|| fill(high, split, levels), || fill(low, 0, split));
    // Each cell's level and basin side by side: the flooding visits cells all over the
    // grid, and a neighbour's two values then share a cache line. Blocked cells and the
    // frame have no basin.
    let mut cell: Vec<[u32; 2]> = (0..pw * (h + 2))
        .into_par_iter()
        .map(|p| {
            let (r, c) = (p / pw, p % pw);
            if r == 0 || r > h || c == 0 || c > w {
                [0, NONE]
            } else {
                [level[(r - 1) * w + c - 1], NONE]
            }
        })
        .collect();

    let mut peaks: Vec<u32> = Vec::new();
    let mut first_meeting: HashMap<u64, Saddle, BuildHasherDefault<PairHasher>> =
        HashMap::default();
    for &p in &order {
        let p = p as usize;
        // The neighbour basin reached by steepest ascent, and every other one touched; the
        // neighbours in the order of `for_each_neighbour4`.
        let mut best: Option<(u32, u32)> = None;
        let mut touched = [NONE; 4];
        let mut touched_count = 0;
        for q in [p - 1, p + 1, p - pw, p + pw] {
            let [lvl, b] = cell[q];
            if b == NONE {
                continue;
            }
            if best.is_none_or(|(l, _)| lvl > l) {
                best = Some((lvl, b));
            }
            if !touched[..touched_count].contains(&b) {
                touched[touched_count] = b;
                touched_count += 1;
            }
        }
        let lvl = cell[p][0];
        match best {
            None => {
                cell[p][1] = peaks.len() as u32;
                peaks.push(lvl);
            }
            Some((_, b)) => {
                cell[p][1] = b;
                for &other in &touched[..touched_count] {
                    if other != b {
                        let (lo, hi) = (b.min(other), b.max(other));
                        let key = u64::from(lo) << 32 | u64::from(hi);
                        first_meeting.entry(key).or_insert(Saddle {
                            a: lo,
                            b: hi,
                            level: lvl,
                            cell: p,
                        });
                    }
                }
            }
        }
    }
    let basin_of: Vec<u32> = (0..w * h)
        .into_par_iter()
        .map(|i| cell[(i / w + 1) * pw + i % w + 1][1])
        .collect();
    let mut saddles: Vec<Saddle> = first_meeting
        .into_values()
        .map(|s| Saddle {
            cell: unframed(s.cell),
            ..s
        })
        .collect();
    saddles.sort_by(|x, y| y.level.cmp(&x.level).then(x.cell.cmp(&y.cell)));
    (basin_of, peaks, saddles)
}

/// A closed opening: the free cells across a door-wide gap between two collinear walls.
struct Barrier {
    cells: Vec<usize>,
    /// Across the gap, world coordinates.
    segment: Segment2,
    width_m: f64,
}

/// The openings of the grid's walls, as cells to close: each gap between two collinear
/// walls that is door-wide and lies across free space.
fn opening_barriers(space: &FreeSpace, config: &LineConfig) -> Vec<Barrier> {
    let (w, h) = (space.width, space.height);
    let res = space.resolution_m;
    let occupied: Vec<bool> = space.free.iter().map(|&f| !f).collect();
    // Lines in the block's own metric frame (cell (0, 0) at the origin).
    let Ok(lines) = grid_segments(&occupied, w, h, res, Pose2::IDENTITY, &config.grid) else {
        return Vec::new();
    };
    let wall_segments: Vec<Segment2> = walls(&lines, config.min_wall_length_m)
        .iter()
        .map(|l| l.segment)
        .collect();
    let widths = OpeningConfig {
        max_width_m: config.openings.max_width_m + WIDTH_SLACK_CELLS * res,
        ..config.openings.clone()
    };
    let mut barriers = Vec::new();
    let mut found = openings(&wall_segments, &widths);
    found.extend(corner_openings(&wall_segments, MAX_STUB_M, &widths));
    for opening in one_per_doorway(found) {
        let (a, b) = (opening.segment.a, opening.segment.b);
        let length = (b - a).norm();
        if length <= 0.0 {
            continue;
        }
        // Sample every half cell, one cell past each end, so the line meets the walls.
        let dir = (b - a) / length;
        let (start, end) = (a - dir * res, b + dir * res);
        let steps = ((end - start).norm() / (0.5 * res)).ceil() as usize;
        let mut cells: Vec<usize> = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let p = start + (end - start) * (k as f64 / steps as f64);
            let (c, r) = ((p.x / res).floor(), (p.y / res).floor());
            if c >= 0.0 && r >= 0.0 && (c as usize) < w && (r as usize) < h {
                let i = r as usize * w + c as usize;
                if cells.last() != Some(&i) && !cells.contains(&i) {
                    cells.push(i);
                }
            }
        }
        let free_cells: Vec<usize> = cells.into_iter().filter(|&i| space.free[i]).collect();
        // Across free space: at least the gap's length in free cells.
        if (free_cells.len() as f64) < 0.8 * length / res {
            continue;
        }
        let to_world = |p: Point2| space.grid_point_to_world(p.x / res, p.y / res);
        barriers.push(Barrier {
            cells: free_cells,
            segment: Segment2::new(to_world(a), to_world(b)),
            width_m: opening.width_m,
        });
    }
    barriers
}

/// How much wider than the widest door a measured gap may be, cells: a passage's width, and
/// the gap between two fitted wall ends, are read to within a cell at each end (a wall's
/// last cell may go to the line across its end).
const WIDTH_SLACK_CELLS: f64 = 2.0;

/// Longest wall beside an entrance that a wall running across may close (the stub at a
/// cubicle's front), metres.
const MAX_STUB_M: f64 = 1.2;

/// Most distance between the two faces of a wall whose openings are one doorway, metres.
const MAX_WALL_THICKNESS_M: f64 = 0.6;

/// One opening per doorway: a thick wall has a line on each face, and so an opening on each
/// side of its doorway; closing both would leave the doorway's recess a room of its own.
/// Two parallel openings that overlap along most of their width and lie a wall's thickness
/// apart are replaced by one across the middle of the recess.
fn one_per_doorway(mut found: Vec<Opening>) -> Vec<Opening> {
    let mut out: Vec<Opening> = Vec::with_capacity(found.len());
    // Widest first, so that a doorway keeps its full width.
    found.sort_by(|a, b| b.width_m.total_cmp(&a.width_m));
    'next: for o in found {
        for kept in &mut out {
            if let Some(middle) = middle_of(&kept.segment, &o.segment) {
                kept.segment = middle;
                kept.width_m = middle.length();
                continue 'next;
            }
        }
        out.push(o);
    }
    out
}

/// The segment midway between two openings of one doorway, if they are.
fn middle_of(a: &Segment2, b: &Segment2) -> Option<Segment2> {
    let (la, lb) = (a.length(), b.length());
    if la < 1e-9 || lb < 1e-9 {
        return None;
    }
    let u = (a.b - a.a) / la;
    let v = (b.b - b.a) / lb;
    if u.dot(&v).abs() < 10f64.to_radians().cos() {
        return None;
    }
    // b in a's frame: along u from a.a, and across.
    let normal = Vector2::new(-u.y, u.x);
    let across = |p: &Point2| (p - a.a).dot(&normal);
    let (d0, d1) = (across(&b.a), across(&b.b));
    if d0.abs() > MAX_WALL_THICKNESS_M || d1.abs() > MAX_WALL_THICKNESS_M || d0 * d1 < 0.0 {
        return None;
    }
    let along = |p: &Point2| (p - a.a).dot(&u);
    let (t0, t1) = (along(&b.a).min(along(&b.b)), along(&b.a).max(along(&b.b)));
    let overlap = t1.min(la) - t0.max(0.0);
    if overlap < 0.5 * la.min(lb) {
        return None;
    }
    // Both over a's span, moved halfway across.
    let shift = normal * ((d0 + d1) / 4.0);
    Some(Segment2::new(a.a + shift, a.b + shift))
}

/// The doors at closed openings: each barrier with a different room on either side that
/// is not already a door between them.
fn barrier_doors(
    space: &FreeSpace,
    barriers: &[Barrier],
    labels: &[u32],
    existing: &[DoorPassage],
    config: &SegmentationConfig,
) -> Vec<DoorPassage> {
    let res = space.resolution_m;
    let mut doors: Vec<DoorPassage> = Vec::new();
    for b in barriers {
        let mid = b.segment.midpoint();
        let along = b.segment.direction();
        let normal = hybridmap_geometry::Vector2::new(-along.y, along.x);
        let label_at = |p: Point2| space.world_to_cell(p).map_or(0, |i| labels[i]);
        let (la, lb) = (
            label_at(mid + normal * (2.0 * res)),
            label_at(mid - normal * (2.0 * res)),
        );
        if la == 0 || lb == 0 || la == lb {
            continue;
        }
        let rooms = [la.min(lb), la.max(lb)];
        let separate = config.door_max_width_m.max(b.width_m);
        let duplicate = existing
            .iter()
            .chain(doors.iter())
            .any(|d| d.rooms == rooms && (d.segment.midpoint() - mid).norm() < separate);
        let Some(cell) = space.world_to_cell(mid) else {
            continue;
        };
        if !duplicate {
            doors.push(DoorPassage {
                rooms,
                cell,
                segment: b.segment,
                width_m: b.width_m,
            });
        }
    }
    doors
}

/// The doors: saddles between two different rooms that are passable and narrow enough,
/// one per passage (saddles of one pair of rooms closer than a door width apart are one
/// passage; the widest stands for it).
fn find_doors(
    space: &FreeSpace,
    level: &[u32],
    saddles: &[Saddle],
    sets: &mut DisjointSets,
    id_of_root: &[u32],
    config: &SegmentationConfig,
) -> Vec<DoorPassage> {
    let res = space.resolution_m;
    let mut doors: Vec<DoorPassage> = Vec::new();
    for s in saddles {
        let room = |sets: &mut DisjointSets, b: u32| {
            id_of_root
                .get(sets.find(b) as usize)
                .copied()
                .filter(|&id| id != 0)
        };
        let (Some(ia), Some(ib)) = (room(sets, s.a), room(sets, s.b)) else {
            continue;
        };
        if ia == ib {
            continue;
        }
        let Some((segment, width_m)) = passage_across(space, level, s.cell) else {
            continue;
        };
        if width_m < config.door_min_width_m
            || width_m > config.door_max_width_m + WIDTH_SLACK_CELLS * res
        {
            continue;
        }
        let rooms = [ia.min(ib), ia.max(ib)];
        let centre = space.cell_center(s.cell);
        let separate = config.door_max_width_m.max(width_m);
        let duplicate = doors
            .iter()
            .any(|d| d.rooms == rooms && (space.cell_center(d.cell) - centre).norm() < separate);
        if !duplicate {
            doors.push(DoorPassage {
                rooms,
                cell: s.cell,
                segment,
                width_m,
            });
        }
    }
    doors
}

/// The segment across the passage through free cell `cell`: from the nearest blocked cell
/// to the nearest blocked cell on the opposite side, with the passage's free width.
fn passage_across(space: &FreeSpace, level: &[u32], cell: usize) -> Option<(Segment2, f64)> {
    let (w, h) = (space.width as i64, space.height as i64);
    let (c, r) = ((cell % space.width) as i64, (cell / space.width) as i64);
    let radius = (f64::from(level[cell]).sqrt().ceil() as i64 + 2).min(w.max(h));
    let blocked_within = |reach: i64| {
        let mut found = Vec::new();
        for rr in (r - reach).max(0)..=(r + reach).min(h - 1) {
            for cc in (c - reach).max(0)..=(c + reach).min(w - 1) {
                if !space.free[(rr * w + cc) as usize] {
                    found.push((cc - c, rr - r));
                }
            }
        }
        found
    };
    let near = blocked_within(radius);
    let &(ax, ay) = near
        .iter()
        .min_by_key(|&&(dx, dy)| (dx * dx + dy * dy, dy, dx))?;
    let far = blocked_within(2 * radius + 1);
    let &(bx, by) = far
        .iter()
        .filter(|&&(dx, dy)| dx * ax + dy * ay < 0)
        .min_by_key(|&&(dx, dy)| (dx * dx + dy * dy, dy, dx))?;
    let to_world = |dx: i64, dy: i64| -> Point2 {
        space.grid_point_to_world((c + dx) as f64 + 0.5, (r + dy) as f64 + 0.5)
    };
    let segment = Segment2::new(to_world(ax, ay), to_world(bx, by));
    let width_m = (segment.length() - space.resolution_m).max(0.0);
    Some((segment, width_m))
}

/// A multiplicative hash of the `u64` key of a basin pair: the watershed looks pairs up
/// once per boundary cell, where SipHash costs more than the rest of the flood.
#[derive(Default)]
struct PairHasher(u64);

impl Hasher for PairHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0 ^ v)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .rotate_left(29);
    }
}

/// Union-find over basins, keeping each set's peak clearance.
struct DisjointSets {
    parent: Vec<u32>,
    peak_m: Vec<f64>,
}

impl DisjointSets {
    fn new(peak_m: Vec<f64>) -> Self {
        DisjointSets {
            parent: (0..peak_m.len() as u32).collect(),
            peak_m,
        }
    }

    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grand = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grand;
            x = grand;
        }
        x
    }

    /// Joins the sets of roots `a` and `b`; the lower index becomes the root (so the result
    /// does not depend on the order of the arguments). Returns the root.
    fn union(&mut self, a: u32, b: u32) -> u32 {
        let (root, child) = (a.min(b), a.max(b));
        self.parent[child as usize] = root;
        self.peak_m[root as usize] = self.peak_m[root as usize].max(self.peak_m[child as usize]);
        root
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opening(a: (f64, f64), b: (f64, f64)) -> Opening {
        let segment = Segment2::new(Point2::new(a.0, a.1), Point2::new(b.0, b.1));
        Opening {
            segment,
            width_m: segment.length(),
            walls: [0, 1],
        }
    }

    #[test]
    fn the_two_faces_of_a_doorway_give_one_barrier_across_its_middle() {
        // A door 1 m wide in a wall 0.3 m thick (faces at y = 0 and y = 0.3), and another
        // door 3 m along.
        let found = vec![
            opening((1.0, 0.0), (2.0, 0.0)),
            opening((2.0, 0.3), (1.0, 0.3)),
            opening((5.0, 0.0), (6.0, 0.0)),
        ];
        let kept = one_per_doorway(found);
        assert_eq!(kept.len(), 2);
        let first = kept
            .iter()
            .find(|o| o.segment.a.x < 3.0)
            .expect("the first door");
        assert!((first.segment.a.y - 0.15).abs() < 1e-9 && (first.segment.b.y - 0.15).abs() < 1e-9);
        assert!((first.width_m - 1.0).abs() < 1e-9);
        // Openings a room apart stay two.
        let far = vec![
            opening((1.0, 0.0), (2.0, 0.0)),
            opening((1.0, 2.0), (2.0, 2.0)),
        ];
        assert_eq!(one_per_doorway(far).len(), 2);
    }

    /// A plan of 0.05 m cells: walls as occupied rectangles (metres) in a free box.
    fn plan(w_m: f64, h_m: f64, walls: &[(f64, f64, f64, f64)]) -> FreeSpace {
        let res = 0.05;
        let (w, h) = ((w_m / res) as usize, (h_m / res) as usize);
        let mut cells = vec![0i8; w * h];
        for (i, cell) in cells.iter_mut().enumerate() {
            let (x, y) = ((i % w) as f64 * res + 0.025, (i / w) as f64 * res + 0.025);
            let border = x < 0.1 || y < 0.1 || x > w_m - 0.1 || y > h_m - 0.1;
            let wall = walls
                .iter()
                .any(|&(x0, y0, x1, y1)| x >= x0 && x <= x1 && y >= y0 && y <= y1);
            if border || wall {
                *cell = 100;
            }
        }
        FreeSpace::from_occupancy(w, h, res, Pose2::IDENTITY, &cells)
    }

    /// A corridor 3 m wide below a row of four cubicles `pitch` wide and 3 m deep, each open
    /// to it but for a stub `stub` long (with its partition) at its left; beyond the last
    /// cubicle the corridor goes on to the east wall. The plan, and the room of a point.
    fn cubicle_row(pitch: f64, stub: f64) -> (FreeSpace, RoomSegmentation) {
        let mut walls = vec![(0.0, 6.9, 0.2 + 4.0 * pitch, 7.0)];
        for k in 0..5 {
            let x = 0.1 + pitch * k as f64;
            walls.push((x, 3.9, x + 0.1, 7.0));
            if k < 4 {
                walls.push((x, 3.9, x + stub, 4.0));
            }
        }
        let space = plan(4.0 * pitch + 4.0, 9.0, &walls);
        let seg = segment_rooms(&space, &SegmentationConfig::default());
        (space, seg)
    }

    fn room_at(space: &FreeSpace, seg: &RoomSegmentation, x: f64, y: f64) -> u32 {
        let i = space.world_to_cell(Point2::new(x, y)).expect("inside");
        seg.labels[i]
    }

    #[test]
    fn open_cubicles_are_rooms_and_the_aisle_stays_with_the_corridor() {
        // Cubicles 2.5 m wide, a 0.6 m stub beside each entrance.
        let (space, seg) = cubicle_row(2.5, 0.7);
        let room_at = |x, y| room_at(&space, &seg, x, y);
        let corridor = room_at(5.0, 1.5);
        let cubicles: Vec<u32> = (0..4).map(|k| room_at(1.5 + 2.5 * k as f64, 5.5)).collect();
        assert!(
            corridor != 0 && cubicles.iter().all(|&c| c != 0 && c != corridor),
            "corridor {corridor}, cubicles {cubicles:?}"
        );
        for (k, &c) in cubicles.iter().enumerate() {
            assert!(cubicles[k + 1..].iter().all(|&o| o != c), "{cubicles:?}");
            assert!(
                seg.doors
                    .iter()
                    .any(|d| d.rooms.contains(&c) && d.rooms.contains(&corridor)),
                "no door from cubicle {k} to the corridor"
            );
        }
        // The corridor beyond the row and above it is the corridor.
        assert_eq!(room_at(12.0, 5.0), corridor);
        assert_eq!(room_at(5.0, 8.0), corridor);
    }

    #[test]
    fn a_cubicle_front_as_wide_as_the_widest_door_is_closed() {
        // Cubicles 2.8 m wide whose fronts, between a 0.8 m stub and the next partition, are
        // 2 m wide: the widest door. On the grid the gap between the two fitted ends may
        // measure a cell or two more.
        let (space, seg) = cubicle_row(2.8, 0.8);
        let corridor = room_at(&space, &seg, 5.0, 1.5);
        for k in 0..4 {
            let cubicle = room_at(&space, &seg, 1.6 + 2.8 * k as f64, 5.5);
            assert!(
                cubicle != 0 && cubicle != corridor,
                "cubicle {k} is {cubicle}, the corridor {corridor}"
            );
        }
    }
}
