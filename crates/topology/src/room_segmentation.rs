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
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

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
///
/// It is the flood that visits the free cells from the highest level down (ties in scan
/// order), each cell joining the basin of its highest neighbour already visited (the first
/// of them in the order of [`for_each_neighbour4`]), or starting a basin where it has none;
/// two basins' saddle is the first cell visited that joins one of them beside the other.
/// Which neighbours a cell's visit sees depends on the levels alone, so the flood runs in
/// parallel: each cell's steepest ascent is found on its own, the ascents are followed up
/// to their peaks, and the basins are numbered in the flood's order of their peaks.
///
/// Cells are numbered in 32 bits: the grid has fewer than `u32::MAX` cells.
fn watershed(
    free: &[bool],
    level: &[u32],
    w: usize,
    h: usize,
) -> (Vec<u32>, Vec<u32>, Vec<Saddle>) {
    // Whether the flood visits free cell `q` before cell `p`.
    let before =
        |q: usize, p: usize| free[q] && (level[q] > level[p] || (level[q] == level[p] && q < p));
    // The neighbours visited before free cell `p`, in the order of `for_each_neighbour4`.
    let visited_neighbours = |p: usize| {
        let (c, r) = (p % w, p / w);
        let mut found = [NONE; 4];
        let mut count = 0;
        for_each_neighbour4(c, r, w, h, |q| {
            if before(q, p) {
                found[count] = q as u32;
                count += 1;
            }
        });
        (found, count)
    };
    // Each free cell's steepest ascent: its first highest neighbour visited before it, or
    // the cell itself at a peak; blocked cells `NONE`.
    let ascent_at_edge = |p: usize| -> u32 {
        let (found, count) = visited_neighbours(p);
        let mut up = p as u32;
        for &q in &found[..count] {
            if up == p as u32 || level[q as usize] > level[up as usize] {
                up = q;
            }
        }
        up
    };
    let ascent: Vec<AtomicU32> = (0..w * h)
        .into_par_iter()
        .map(|_| AtomicU32::new(NONE))
        .collect();
    ascent.par_chunks(w).enumerate().for_each(|(r, out)| {
        let row = r * w;
        let edge = |c: usize| {
            if free[row + c] {
                out[c].store(ascent_at_edge(row + c), Relaxed);
            }
        };
        if r == 0 || r + 1 == h || w < 3 {
            (0..w).for_each(edge);
            return;
        }
        edge(0);
        edge(w - 1);
        // Inside the grid, without branches on the levels: the left and lower neighbours
        // come first in scan order, so they are visited before the cell from its level on,
        // the others from above it. Free cells have a level of at least 1.
        let (below, here, above) = (
            &level[row - w..row],
            &level[row..row + w],
            &level[row + w..row + 2 * w],
        );
        let (free_below, free_here, free_above) = (
            &free[row - w..row],
            &free[row..row + w],
            &free[row + w..row + 2 * w],
        );
        for c in 1..w - 1 {
            if !free_here[c] {
                continue;
            }
            let lp = here[c];
            let (mut up, mut best) = (row + c, 0);
            for (l, f, ties_before, q) in [
                (here[c - 1], free_here[c - 1], true, row + c - 1),
                (here[c + 1], free_here[c + 1], false, row + c + 1),
                (below[c], free_below[c], true, row - w + c),
                (above[c], free_above[c], false, row + w + c),
            ] {
                let visited = f & ((l > lp) | (ties_before & (l == lp)));
                let take = visited & (l > best);
                up = if take { q } else { up };
                best = if take { l } else { best };
            }
            out[c].store(up as u32, Relaxed);
        }
    });
    // The ascents followed up to their peaks, every cell on the way set to its peak (writers
    // race only to write the same peak); the peaks found on the way.
    let mut peak_cells: Vec<u32> = row_bands(h)
        .into_par_iter()
        .fold(
            || (Vec::new(), Vec::new()),
            |(mut path, mut peaks): (Vec<u32>, Vec<u32>), rows| {
                for p in rows.start * w..rows.end * w {
                    let up = ascent[p].load(Relaxed);
                    if up == NONE {
                        continue;
                    }
                    if up == p as u32 {
                        peaks.push(up);
                        continue;
                    }
                    path.clear();
                    let mut q = p as u32;
                    let peak = loop {
                        let up = ascent[q as usize].load(Relaxed);
                        if up == q {
                            break q;
                        }
                        path.push(q);
                        q = up;
                    };
                    // The last cell on the way already ascends to the peak.
                    for &x in &path[..path.len() - 1] {
                        ascent[x as usize].store(peak, Relaxed);
                    }
                }
                (path, peaks)
            },
        )
        .map(|(_, peaks)| peaks)
        .flatten_iter()
        .collect();
    // The peaks in the flood's order; a basin's number is its peak's place in it.
    peak_cells.sort_unstable_by(|&a, &b| level[b as usize].cmp(&level[a as usize]).then(a.cmp(&b)));
    let peaks: Vec<u32> = peak_cells.iter().map(|&p| level[p as usize]).collect();
    // Peak cells in scan order with their basins, looked up by cells whose peak changed
    // from the cell before (most cells share their row neighbour's).
    let mut basin_at: Vec<(u32, u32)> = peak_cells
        .iter()
        .enumerate()
        .map(|(b, &p)| (p, b as u32))
        .collect();
    basin_at.sort_unstable();
    let mut basin_of = vec![NONE; w * h];
    basin_of.par_chunks_mut(w).enumerate().for_each(|(r, row)| {
        let (mut last_peak, mut last_basin) = (NONE, NONE);
        for (c, b) in row.iter_mut().enumerate() {
            let peak = ascent[r * w + c].load(Relaxed);
            if peak == NONE {
                continue;
            }
            if peak != last_peak {
                let k = basin_at.partition_point(|&(p, _)| p < peak);
                (last_peak, last_basin) = (peak, basin_at[k].1);
            }
            *b = last_basin;
        }
    });
    drop(ascent);
    // Each pair of basins' first meeting: a cell of one beside a cell of the other visited
    // before it; the first in the flood's order is the highest, then the first in scan order.
    type Meetings = HashMap<u64, (u32, usize), BuildHasherDefault<PairHasher>>;
    let earlier = |(level_a, cell_a): (u32, usize), (level_b, cell_b): (u32, usize)| {
        level_a > level_b || (level_a == level_b && cell_a < cell_b)
    };
    let meet = |meetings: &mut Meetings, key: u64, at: (u32, usize)| {
        meetings
            .entry(key)
            .and_modify(|m| {
                if earlier(at, *m) {
                    *m = at;
                }
            })
            .or_insert(at);
    };
    // Two neighbours of different basins meet at the one visited later.
    let meeting = |meetings: &mut Meetings, p: usize, q: usize| {
        let (bp, bq) = (basin_of[p], basin_of[q]);
        if bp == NONE || bq == NONE {
            return;
        }
        let at = if before(q, p) { p } else { q };
        meet(
            meetings,
            u64::from(bp.min(bq)) << 32 | u64::from(bp.max(bq)),
            (level[at], at),
        );
    };
    let meetings: Meetings = row_bands(h)
        .into_par_iter()
        .fold(Meetings::default, |mut meetings, rows| {
            for r in rows {
                let row = r * w;
                let here = &basin_of[row..row + w];
                for (c, pair) in here.windows(2).enumerate() {
                    if pair[0] != pair[1] {
                        meeting(&mut meetings, row + c, row + c + 1);
                    }
                }
                if r + 1 < h {
                    let above = &basin_of[row + w..row + 2 * w];
                    for (c, (a, b)) in here.iter().zip(above).enumerate() {
                        if a != b {
                            meeting(&mut meetings, row + c, row + w + c);
                        }
                    }
                }
            }
            meetings
        })
        .reduce(Meetings::default, |mut a, b| {
            for (key, at) in b {
                meet(&mut a, key, at);
            }
            a
        });
    let mut saddles: Vec<Saddle> = meetings
        .into_iter()
        .map(|(key, (level, cell))| Saddle {
            a: (key >> 32) as u32,
            b: key as u32,
            level,
            cell,
        })
        .collect();
    saddles.sort_unstable_by(|x, y| {
        y.level
            .cmp(&x.level)
            .then(x.cell.cmp(&y.cell))
            .then(x.a.cmp(&y.a))
            .then(x.b.cmp(&y.b))
    });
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

    /// A saddle as (level, cell, basin, basin).
    type SaddleTuple = (u32, usize, u32, u32);

    /// The watershed as the flood it is defined by: the free cells visited one by one from
    /// the highest level down, ties in scan order.
    fn sequential_flood(
        free: &[bool],
        level: &[u32],
        w: usize,
        h: usize,
    ) -> (Vec<u32>, Vec<u32>, Vec<SaddleTuple>) {
        let mut order: Vec<usize> = (0..w * h).filter(|&i| free[i]).collect();
        order.sort_by(|&a, &b| level[b].cmp(&level[a]).then(a.cmp(&b)));
        let mut basin = vec![NONE; w * h];
        let mut peaks = Vec::new();
        let mut first: HashMap<(u32, u32), (u32, usize)> = HashMap::new();
        for p in order {
            let mut best: Option<(u32, u32)> = None;
            let mut touched = Vec::new();
            for_each_neighbour4(p % w, p / w, w, h, |q| {
                let b = basin[q];
                if b == NONE {
                    return;
                }
                if best.is_none_or(|(l, _)| level[q] > l) {
                    best = Some((level[q], b));
                }
                if !touched.contains(&b) {
                    touched.push(b);
                }
            });
            match best {
                None => {
                    basin[p] = peaks.len() as u32;
                    peaks.push(level[p]);
                }
                Some((_, b)) => {
                    basin[p] = b;
                    for o in touched.into_iter().filter(|&o| o != b) {
                        first.entry((b.min(o), b.max(o))).or_insert((level[p], p));
                    }
                }
            }
        }
        let mut saddles: Vec<SaddleTuple> = first
            .into_iter()
            .map(|((a, b), (l, cell))| (l, cell, a, b))
            .collect();
        saddles.sort_by(|x, y| y.0.cmp(&x.0).then((x.1, x.2, x.3).cmp(&(y.1, y.2, y.3))));
        (basin, peaks, saddles)
    }

    #[test]
    fn the_parallel_watershed_is_the_sequential_flood() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut below = |n: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % n as u64) as usize
        };
        for case in 0..60 {
            let (w, h) = (1 + below(90), 1 + below(70));
            let mut free = vec![true; w * h];
            for _ in 0..below(12) {
                let (c0, r0) = (below(w), below(h));
                let (c1, r1) = (
                    (c0 + 1 + below(w / 3 + 1)).min(w),
                    (r0 + 1 + below(h / 3 + 1)).min(h),
                );
                for r in r0..r1 {
                    free[r * w + c0..r * w + c1].fill(false);
                }
            }
            for _ in 0..below(w * h / 20 + 1) {
                free[below(w * h)] = false;
            }
            // Small caps give wide plateaus of equal levels, where ties decide.
            let cap = if case % 3 == 0 {
                2 + below(6) as u32
            } else {
                (w * w + h * h) as u32
            };
            let level = squared_distance_transform_capped(&free, w, h, cap);
            let (basin_of, peaks, saddles) = watershed(&free, &level, w, h);
            let (want_basins, want_peaks, want_saddles) = sequential_flood(&free, &level, w, h);
            assert_eq!(basin_of, want_basins, "case {case}: {w} x {h}");
            assert_eq!(peaks, want_peaks, "case {case}");
            let saddles: Vec<SaddleTuple> = saddles
                .iter()
                .map(|s| (s.level, s.cell, s.a, s.b))
                .collect();
            assert_eq!(saddles, want_saddles, "case {case}");
        }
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
