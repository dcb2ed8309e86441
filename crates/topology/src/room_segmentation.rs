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
//!
//! The steps, one file each under `room_segmentation/`: `watershed.rs` (3),
//! `closed_openings.rs` (the openings closed before it), `merging.rs` (4 and 5: persistence
//! merging, passages, small regions) and `doors.rs` (6); the clutter of step 1 is
//! [`FreeSpace::without_clutter`], the clearance of step 2
//! [`squared_distance_transform_capped`].

mod closed_openings;
mod doors;
mod merging;
mod watershed;

use crate::free_space::FreeSpace;
use crate::lines::LineConfig;
use closed_openings::{label_barrier_cells, opening_barriers};
use doors::{barrier_doors, find_doors};
use hybridmap_geometry::{Segment2, squared_distance_transform_capped};
use merging::{DisjointSets, basin_areas, join_passages, merge_at_saddles, merge_small_regions};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use watershed::{NONE, watershed};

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
    /// The saddle cell (the passage's center).
    pub cell: usize,
    /// Across the passage, between the centers of the two nearest blocked cells, in world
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
    let mut sets = merge_at_saddles(&peaks, &saddles, res, config);

    let min_room_cells = config.min_room_area_m2 / (res * res);
    join_passages(&space, &barriers, &basin_of, min_room_cells, &mut sets);

    // Regions too small for a room join the neighbour with the widest saddle.
    let (basin_area, first_cell) = basin_areas(&basin_of, peaks.len(), w, h);
    let area = merge_small_regions(&saddles, &basin_area, min_room_cells, &mut sets);

    // Final labels, numbered in scan order.
    let min_free_cells = config.min_free_area_m2 / (res * res);
    let (rooms, id_of_root, mut labels) =
        number_rooms(&basin_of, &first_cell, &area, min_free_cells, &mut sets);

    let mut doors = find_doors(&space, &level, &saddles, &mut sets, &id_of_root, config);
    doors.extend(barrier_doors(&space, &barriers, &labels, &doors, config));
    // Barrier cells join a neighbouring room, so that rooms meet at their doors.
    label_barrier_cells(&input.free, w, h, &barriers, &mut labels);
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

/// The rooms: the regions of at least `min_free_cells` cells (`area`, at their roots in
/// `sets`), numbered in scan order of the first cells of their basins (`first_cell`).
/// Returns the rooms, the room id of each root (0: none) and the room of each cell.
fn number_rooms(
    basin_of: &[u32],
    first_cell: &[usize],
    area: &[usize],
    min_free_cells: f64,
    sets: &mut DisjointSets,
) -> (Vec<RoomRegion>, Vec<u32>, Vec<u32>) {
    let basins = first_cell.len();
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
    let labels: Vec<u32> = basin_of
        .par_iter()
        .map(|&b| {
            if b == NONE {
                0
            } else {
                id_of_basin[b as usize]
            }
        })
        .collect();
    (rooms, id_of_root, labels)
}

/// Rows `0..h` in bands of about 64 rows, for work spread over threads.
fn row_bands(h: usize) -> Vec<std::ops::Range<usize>> {
    const ROWS: usize = 64;
    (0..h.div_ceil(ROWS))
        .map(|k| k * ROWS..((k + 1) * ROWS).min(h))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::{Point2, Pose2};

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
