//! The hybrid grid: the planar SLAM grid filled with what the rotating scanner saw between
//! the floor and the robot's height, and the cells of the 3D walls marked.
//!
//! Evidence is kept per cell and per height layer, stop by stop. A stop *hits* a cell's
//! layer when enough of its points fall there, and *sees through* it when enough of its rays
//! cross it without ending there. A 3D obstacle is a cell some stop hit and no layer of
//! which as many stops saw through as hit: a table seen from one stop stays (no other ray
//! crosses its top), a chair seat seen from one stop stays (nothing was seen behind it), a
//! person who walked past one stop is rejected, because the other stops' rays went through
//! where they stood, or the planar scans did, again and again, at their height, where the
//! planar grid is free. The table tops and shelves the planes found come in as footprints:
//! the cells their own points cover.

mod evidence;

use crate::places::Footprint;
use evidence::{StopEvidence, stop_evidence};
use hybridmap_geometry::{Point2, Point3, Pose2, disc_closing, squared_distance_transform};
use hybridmap_topology::components::label_components;
use hybridmap_topology::free_space::{for_each_neighbour4, for_each_neighbour8};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A grid's geometry, ROS `OccupancyGrid` convention: row 0 at the bottom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridFrame {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Edge of a cell, metres.
    pub resolution_m: f64,
    /// `world_from_map`: the pose of cell (0, 0)'s lower-left corner.
    pub origin: Pose2,
}

impl GridFrame {
    /// Continuous grid coordinates (columns, rows) of a world point.
    pub fn to_grid(&self, p: Point2) -> (f64, f64) {
        let local = self.origin.inverse().transform_point(p);
        (local.x / self.resolution_m, local.y / self.resolution_m)
    }

    /// The cell index of continuous grid coordinates, if inside.
    pub fn index_of_grid(&self, col: f64, row: f64) -> Option<usize> {
        if !(col >= 0.0 && row >= 0.0) {
            return None;
        }
        let (c, r) = (col as usize, row as usize);
        (c < self.width && r < self.height).then(|| r * self.width + c)
    }

    /// The cell index of a world point, if inside.
    pub fn index_of(&self, p: Point2) -> Option<usize> {
        let (c, r) = self.to_grid(p);
        self.index_of_grid(c, r)
    }

    /// The world center of cell `index`.
    pub fn cell_center(&self, index: usize) -> Point2 {
        let (c, r) = (index % self.width, index / self.width);
        self.origin.transform_point(Point2::new(
            (c as f64 + 0.5) * self.resolution_m,
            (r as f64 + 0.5) * self.resolution_m,
        ))
    }
}

/// One scan stop's points in the map frame.
#[derive(Debug, Clone, Copy)]
pub struct StopCloud<'a> {
    /// The points, map frame, z up, metres (non-finite ones are skipped).
    pub points: &'a [[f32; 3]],
    /// Where the rotating scanner was, map frame.
    pub sensor: Point3,
    /// Height of the floor under the stop, metres.
    pub floor_z_m: f64,
    /// For every point, whether it lies on a wall or wall candidate (empty: none known).
    pub on_wall: &'a [bool],
}

/// Settings of [`hybrid_grid`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HybridConfig {
    /// The height band above the floor whose samples are obstacles to the robot, metres:
    /// above the floor's noise, up to the robot's height.
    pub band_m: [f64; 2],
    /// Height of the evidence layers in the band, metres.
    pub layer_m: f64,
    /// Points of one stop in a cell's layer and its eight neighbours' for the stop to hit
    /// it (the cell holding one of them).
    pub min_hits: u32,
    /// Rays of one stop through a cell's layer for the stop to see through it.
    pub min_passes: u32,
    /// Every how many points a ray is traced for the see-through evidence.
    pub ray_stride: usize,
    /// Wall points up to this height above the floor mark wall cells (below door lintels,
    /// so that doorways stay open), metres.
    pub wall_top_m: f64,
    /// Gaps between obstacles narrower than twice this, where the 3D evidence took part,
    /// are closed, metres: narrower than a robot, they are no passage, and what the only
    /// stop that saw a chair could not see of its seat behind its back lies in one.
    pub closing_m: f64,
    /// A 3D obstacle reaches this far into the space at its heights that no stop's point or
    /// ray reached (see `extend_into_unseen`), metres.
    pub unseen_reach_m: f64,
    /// Only obstacles up to this area seen from above reach into the unseen (a chair, a
    /// box: what hides a part of a small thing from every stop is the thing itself; the
    /// hidden sides of large pieces are left as seen, their tops come as footprints), m².
    pub max_unseen_object_m2: f64,
    /// Free pockets smaller than this that the 3D obstacles cut off (the knee space under
    /// a desk) are closed, square metres.
    pub max_pocket_m2: f64,
    /// Height of the planar scanners above the floor, metres: where the planar grid has a
    /// cell free, the layer at this height counts as seen through by one more stop (the
    /// planar scans crossed it again and again), so that a person the rotating scanner caught
    /// from its only stop is still rejected. A table top above the scan plane is untouched.
    pub planar_scan_height_m: f64,
    /// A connected blob of 3D evidence of which at least this part was seen through is
    /// rejected whole: a person's shoulders go with the legs the planar scans saw through.
    pub reject_blob_fraction: f64,
    /// What one stop alone saw over free planar cells this near a cell where something
    /// stood at the planar scanners' height that they then saw through is rejected (a
    /// person's body around their feet), metres.
    pub person_reach_m: f64,
}

impl Default for HybridConfig {
    fn default() -> Self {
        HybridConfig {
            band_m: [0.05, 1.25],
            layer_m: 0.05,
            min_hits: 2,
            min_passes: 2,
            ray_stride: 3,
            wall_top_m: 1.8,
            closing_m: 0.15,
            unseen_reach_m: 0.1,
            max_unseen_object_m2: 0.5,
            max_pocket_m2: 1.0,
            planar_scan_height_m: 0.1,
            reject_blob_fraction: 0.3,
            person_reach_m: 0.4,
        }
    }
}

/// The hybrid grid.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridGrid {
    /// Its geometry (that of the planar grid).
    pub frame: GridFrame,
    /// ROS occupancy: -1 unknown, 0 free, 100 occupied; the planar grid's cells with the 3D
    /// obstacles and the wall cells occupied.
    pub cells: Vec<i8>,
    /// Cells of 3D walls.
    pub wall: Vec<bool>,
    /// Cells the 3D samples made obstacles that the planar grid did not have occupied.
    pub added: Vec<bool>,
    /// Cells hit by some stop but rejected as seen through by more stops (people, things
    /// moved between stops).
    pub rejected: Vec<bool>,
}

/// Builds the hybrid grid on the planar grid `cells` (ROS occupancy, `frame`'s geometry)
/// from the stops' clouds and the `footprints` of horizontal surfaces in the band (table
/// tops, shelves: their sampled points alone leave gaps); see the [module docs](self).
pub fn hybrid_grid(
    frame: GridFrame,
    cells: &[i8],
    stops: &[StopCloud],
    footprints: &[&Footprint],
    config: &HybridConfig,
) -> HybridGrid {
    let n = frame.width * frame.height;
    let layers =
        (((config.band_m[1] - config.band_m[0]) / config.layer_m).ceil() as usize).clamp(1, 32);
    let evidence: Vec<StopEvidence> = stops
        .par_iter()
        .map(|s| stop_evidence(&frame, s, layers, config))
        .collect();
    let mut hybrid = HybridGrid {
        frame,
        cells: cells.to_vec(),
        wall: vec![false; n],
        added: vec![false; n],
        rejected: vec![false; n],
    };
    let planar_layer = (config.planar_scan_height_m >= config.band_m[0]
        && config.planar_scan_height_m < config.band_m[1])
        .then(|| {
            (((config.planar_scan_height_m - config.band_m[0]) / config.layer_m) as usize)
                .min(layers - 1)
        });
    let mut hit_stops = vec![0u32; layers];
    let mut through_stops = vec![0u32; layers];
    let mut seen_through = vec![false; n];
    // How many stops hit each cell (in any layer).
    let mut stops_hitting = vec![0u8; n];
    let mut feet_moved = vec![false; n];
    for (i, &planar) in cells.iter().enumerate().take(n) {
        if evidence.iter().all(|e| e.hit[i] == 0 && !e.wall[i]) {
            continue;
        }
        hit_stops.fill(0);
        through_stops.fill(0);
        for e in &evidence {
            for l in 0..layers {
                hit_stops[l] += u32::from((e.hit[i] >> l) & 1);
                through_stops[l] += u32::from((e.through[i] >> l) & 1);
            }
        }
        // The planar scans saw through the cell and its neighbours: a cell off by the
        // registration of the stop against the planar grid does not see through a chair leg.
        let mut planar_free = is_free(planar);
        for_each_neighbour8(
            i % frame.width,
            i / frame.width,
            frame.width,
            frame.height,
            |j| {
                planar_free &= is_free(cells[j]);
            },
        );
        if let Some(l) = planar_layer
            && planar_free
        {
            through_stops[l] += 1;
        }
        let contradicted =
            (0..layers).any(|l| hit_stops[l] > 0 && through_stops[l] >= hit_stops[l]);
        // Something stood here at the planar scanners' height that they then saw through.
        feet_moved[i] = planar_free
            && planar_layer.is_some_and(|l| hit_stops[l] > 0 && through_stops[l] >= hit_stops[l]);
        let hit = hit_stops.iter().any(|&h| h > 0);
        stops_hitting[i] = evidence.iter().filter(|e| e.hit[i] != 0).count().min(255) as u8;
        if hit && contradicted {
            hybrid.rejected[i] = true;
            seen_through[i] = true;
            continue;
        }
        if evidence.iter().any(|e| e.wall[i]) {
            hybrid.wall[i] = true;
        }
        if hit || hybrid.wall[i] {
            hybrid.occupy(i);
        }
    }
    hybrid.reject_blobs(
        cells,
        &seen_through,
        &feet_moved,
        &stops_hitting,
        config.reject_blob_fraction,
    );
    hybrid.reject_near_moved_feet(cells, &feet_moved, &stops_hitting, config.person_reach_m);
    for f in footprints {
        for i in cells_under(&frame, f) {
            hybrid.occupy(i);
        }
    }
    // Each cell's layers that some stop hit, and that some stop's points or rays reached.
    let (hit_layers, seen_layers): (Vec<u32>, Vec<u32>) = (0..n)
        .map(|i| {
            evidence
                .iter()
                .fold((0, 0), |(h, s), e| (h | e.hit[i], s | e.reached[i]))
        })
        .unzip();
    let above_planar = planar_layer.map_or(0, |l| l + 1);
    hybrid.extend_into_unseen(
        cells,
        &hit_layers,
        &seen_layers,
        above_planar,
        config.unseen_reach_m,
        config.max_unseen_object_m2,
    );
    hybrid.close_gaps(config.closing_m);
    hybrid.close_pockets(config.max_pocket_m2);
    hybrid
}

/// An occupied cell in ROS occupancy (`nav_msgs/OccupancyGrid`).
const OCCUPIED: i8 = 100;

impl HybridGrid {
    fn occupy(&mut self, i: usize) {
        if self.cells[i] != OCCUPIED {
            self.added[i] = true;
        }
        self.cells[i] = OCCUPIED;
        self.rejected[i] = false;
    }

    /// Extends each small 3D obstacle standing on the planar grid's `base` obstacles (up to
    /// `max_object_m2` seen from above), layer by layer from `lowest` up, by up to
    /// `radius_m` into the planar-free cells whose same layer no stop's point or ray
    /// reached: unseen is not free, and the part of a chair seat its back hid from the only
    /// stop that saw it lies there. Every cell it occupies lies within `radius_m` of an
    /// obstacle; unknown cells stay unknown.
    fn extend_into_unseen(
        &mut self,
        base: &[i8],
        hit_layers: &[u32],
        seen_layers: &[u32],
        lowest: usize,
        radius_m: f64,
        max_object_m2: f64,
    ) {
        let (w, h) = (self.frame.width as i64, self.frame.height as i64);
        let r = (radius_m / self.frame.resolution_m).floor() as i64;
        let max_object_cells =
            (max_object_m2 / (self.frame.resolution_m * self.frame.resolution_m)) as usize;
        let offsets: Vec<(i64, i64)> = (-r..=r)
            .flat_map(|dr| (-r..=r).map(move |dc| (dc, dr)))
            .filter(|&(dc, dr)| dc * dc + dr * dr <= r * r && (dc, dr) != (0, 0))
            .collect();
        let above = u32::MAX.checked_shl(lowest as u32).unwrap_or(0);
        // Small things only: 8-connected blobs of added cells (walls apart: their far side
        // is another room) up to `max_object_m2`.
        let source: Vec<bool> = (0..self.cells.len())
            .map(|i| self.added[i] && !self.wall[i])
            .collect();
        let (fw, fh) = (self.frame.width, self.frame.height);
        // ... that stand on the floor: a cell of the blob is, or touches, one the planar
        // scanners found occupied (a chair's legs, a box's base; stray points float).
        let standing: Vec<bool> = (0..self.cells.len())
            .map(|i| {
                let mut on = base[i] == OCCUPIED;
                for_each_neighbour8(i % fw, i / fw, fw, fh, |j| on |= base[j] == OCCUPIED);
                on
            })
            .collect();
        let small = blobs_up_to(&source, &standing, fw, fh, max_object_cells);
        let mut extended = Vec::new();
        for i in 0..self.cells.len() {
            let layers = hit_layers[i] & above;
            if !small[i] || layers == 0 {
                continue;
            }
            let (c, row) = ((i as i64) % w, (i as i64) / w);
            for &(dc, dr) in &offsets {
                let (x, y) = (c + dc, row + dr);
                if x < 0 || y < 0 || x >= w || y >= h {
                    continue;
                }
                let j = (y * w + x) as usize;
                if is_free(self.cells[j]) && layers & !seen_layers[j] != 0 {
                    extended.push(j);
                }
            }
        }
        for j in extended {
            self.occupy(j);
        }
    }

    /// Occupies the gaps narrower than twice `radius_m` between occupied cells, where 3D
    /// evidence took part (the morphological closing of the occupied cells by a disc, kept
    /// where it touches an added cell's neighbourhood): the part of a chair seat its back
    /// hid from the only stop that saw it, the strip between a table and the wall. It
    /// occupies free cells only (unknown ones stay unknown), each within `radius_m` of an
    /// occupied one.
    fn close_gaps(&mut self, radius_m: f64) {
        let (w, h) = (self.frame.width, self.frame.height);
        let r = radius_m / self.frame.resolution_m;
        if r < 1.0 {
            return;
        }
        let occupied: Vec<bool> = self.cells.iter().map(|&c| c == OCCUPIED).collect();
        let closed = disc_closing(&occupied, w, h, r);
        // Distance to the nearest cell 3D evidence added.
        let not_added: Vec<bool> = self.added.iter().map(|&a| !a).collect();
        let near_added = squared_distance_transform(&not_added, w, h);
        for i in 0..w * h {
            if closed[i] && is_free(self.cells[i]) && near_added[i] <= 4.0 * r * r {
                self.occupy(i);
            }
        }
    }

    /// Rejects what only one stop saw over free planar cells within `reach_m` of a cell
    /// where something stood at the planar scanners' height that they then saw through
    /// (`feet_moved`): the body of a person who walked on, where it touches furniture (whose
    /// blob is then not rejected whole), restoring the planar cells.
    fn reject_near_moved_feet(
        &mut self,
        base: &[i8],
        feet_moved: &[bool],
        stops_hitting: &[u8],
        reach_m: f64,
    ) {
        let (w, h) = (self.frame.width, self.frame.height);
        let not_through: Vec<bool> = feet_moved.iter().map(|&t| !t).collect();
        let d2 = squared_distance_transform(&not_through, w, h);
        let reach = reach_m / self.frame.resolution_m;
        for i in 0..w * h {
            if self.added[i]
                && !self.wall[i]
                && stops_hitting[i] < 2
                && is_free(base[i])
                && d2[i] <= reach * reach
            {
                self.cells[i] = base[i];
                self.added[i] = false;
                self.rejected[i] = true;
            }
        }
    }

    /// Rejects, whole, each 8-connected blob of 3D evidence (added or rejected cells, not
    /// walls) of which at least `fraction` was seen through by other stops, or which only
    /// one stop saw and where something stood that the planar scans then saw through
    /// (`feet_moved`: a person that one stop caught), restoring the planar cells `base`.
    fn reject_blobs(
        &mut self,
        base: &[i8],
        seen_through: &[bool],
        feet_moved: &[bool],
        stops_hitting: &[u8],
        fraction: f64,
    ) {
        let (w, h) = (self.frame.width, self.frame.height);
        let inside: Vec<bool> = (0..w * h)
            .map(|i| (self.added[i] || self.rejected[i]) && !self.wall[i])
            .collect();
        let mut reject = Vec::new();
        for_each_blob8(&inside, w, h, |blob| {
            let rejected = blob.iter().filter(|&&i| seen_through[i]).count();
            let seen_once = blob.iter().all(|&i| stops_hitting[i] < 2);
            let moved = blob.iter().any(|&i| feet_moved[i]);
            if rejected as f64 >= fraction * blob.len() as f64 || (seen_once && moved) {
                reject.extend_from_slice(blob);
            }
        });
        for i in reject {
            if self.added[i] {
                self.cells[i] = base[i];
                self.added[i] = false;
            }
            self.rejected[i] = true;
        }
    }

    /// Occupies the free 4-connected pockets smaller than `max_area_m2` that touch a cell
    /// the 3D samples added: space the robot cannot enter, cut off by furniture.
    fn close_pockets(&mut self, max_area_m2: f64) {
        let (w, h) = (self.frame.width, self.frame.height);
        let max_cells =
            (max_area_m2 / (self.frame.resolution_m * self.frame.resolution_m)) as usize;
        let free: Vec<bool> = self.cells.iter().map(|&c| is_free(c)).collect();
        let (labels, count) = label_components(&free, w, h, 1);
        let mut size = vec![0usize; count + 1];
        let mut touches_added = vec![false; count + 1];
        for (i, &l) in labels.iter().enumerate() {
            if l == 0 {
                continue;
            }
            size[l as usize] += 1;
            for_each_neighbour4(i % w, i / w, w, h, |j| {
                touches_added[l as usize] |= self.added[j];
            });
        }
        for (i, &l) in labels.iter().enumerate() {
            if l != 0 && size[l as usize] <= max_cells && touches_added[l as usize] {
                self.occupy(i);
            }
        }
    }
}

/// Calls `visit` with the cells of each 8-connected blob of `inside` cells, in scan order
/// of their first cells.
fn for_each_blob8(inside: &[bool], w: usize, h: usize, mut visit: impl FnMut(&[usize])) {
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
fn blobs_up_to(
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

/// Whether a ROS occupancy value is free (below map_server's free threshold, 0.196).
fn is_free(cell: i8) -> bool {
    (0..20).contains(&cell)
}

/// The cells of `frame` a footprint reaches into, if only in part: a footprint is an
/// obstacle, and a cell it reaches into is one a robot must not enter.
fn cells_under(frame: &GridFrame, footprint: &Footprint) -> Vec<usize> {
    let mut out = Vec::new();
    for corner in footprint.squares() {
        let (c0, r0) = frame.to_grid(corner);
        let (c1, r1) = frame.to_grid(Point2::new(
            corner.x + footprint.cell_m,
            corner.y + footprint.cell_m,
        ));
        // The square's corners in grid coordinates (a grid turned against the map frame
        // takes the box of the four).
        let (c2, r2) = frame.to_grid(Point2::new(corner.x + footprint.cell_m, corner.y));
        let (c3, r3) = frame.to_grid(Point2::new(corner.x, corner.y + footprint.cell_m));
        let (cl, ch) = (c0.min(c1).min(c2).min(c3), c0.max(c1).max(c2).max(c3));
        let (rl, rh) = (r0.min(r1).min(r2).min(r3), r0.max(r1).max(r2).max(r3));
        // Half-open: a square ending on a cell border does not reach the next cell.
        let span =
            |lo: f64, hi: f64| lo.floor() as i64..=((hi.ceil() as i64) - 1).max(lo.floor() as i64);
        for r in span(rl, rh) {
            for c in span(cl, ch) {
                if let Some(i) = frame.index_of_grid(c as f64 + 0.5, r as f64 + 0.5) {
                    out.push(i);
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a vertical box's faces `[x0, x1] x [y0, y1] x [z0, z1]`, every `step` m.
    fn box_points(x0: f64, x1: f64, y0: f64, y1: f64, z0: f64, z1: f64) -> Vec<[f32; 3]> {
        let mut out = Vec::new();
        let step = 0.02;
        let mut z = z0;
        while z <= z1 {
            let mut x = x0;
            while x <= x1 {
                out.push([x as f32, y0 as f32, z as f32]);
                out.push([x as f32, y1 as f32, z as f32]);
                x += step;
            }
            let mut y = y0;
            while y <= y1 {
                out.push([x0 as f32, y as f32, z as f32]);
                out.push([x1 as f32, y as f32, z as f32]);
                y += step;
            }
            z += step;
        }
        out
    }

    /// A ring of floor points around the sensor: rays that cross the whole band.
    fn floor_ring(cx: f64, cy: f64, radius: f64) -> Vec<[f32; 3]> {
        (0..3600)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 3600.0;
                [
                    (cx + radius * a.cos()) as f32,
                    (cy + radius * a.sin()) as f32,
                    0.0,
                ]
            })
            .collect()
    }

    fn frame() -> GridFrame {
        GridFrame {
            width: 200,
            height: 200,
            resolution_m: 0.05,
            origin: Pose2::new(-5.0, -5.0, 0.0),
        }
    }

    #[test]
    fn an_obstacle_above_the_planar_scan_is_added_and_a_passer_by_rejected() {
        let frame = frame();
        let base = vec![0i8; frame.width * frame.height];
        // A table top at 0.7-0.75 m east of stop A; a person west of stop A, there only
        // while stop A scanned; stop B, south-west, sees through where the person stood.
        let mut a_points = box_points(1.0, 1.6, -0.3, 0.3, 0.7, 0.75);
        a_points.extend(box_points(-1.7, -1.5, -0.1, 0.1, 0.0, 1.7));
        a_points.extend(floor_ring(0.0, 0.0, 3.0));
        // Stop B sees the table too (a thing over free planar cells needs two stops).
        let mut b_points = floor_ring(-3.2, 0.0, 3.5);
        b_points.extend(box_points(1.0, 1.6, -0.3, 0.3, 0.7, 0.75));
        let a = StopCloud {
            points: &a_points,
            sensor: Point3::new(0.0, 0.0, 1.0),
            floor_z_m: 0.0,
            on_wall: &[],
        };
        let b = StopCloud {
            points: &b_points,
            sensor: Point3::new(-3.2, 0.0, 1.0),
            floor_z_m: 0.0,
            on_wall: &[],
        };
        let g = hybrid_grid(frame, &base, &[a, b], &[], &HybridConfig::default());
        let at = |x: f64, y: f64| frame.index_of(Point2::new(x, y)).expect("inside");
        let i = at(1.32, 0.32);
        assert!(
            g.added[i] && g.cells[i] == 100,
            "table edge: {} {} {}",
            g.added[i],
            g.rejected[i],
            g.cells[i]
        );
        assert!(
            !g.added[at(-1.58, 0.12)] && g.rejected[at(-1.58, 0.12)],
            "person"
        );
        assert_eq!(g.cells[at(-1.58, 0.12)], 0);
        // Without the second stop and the planar grid (unknown there), nothing contradicts
        // the person.
        let unknown = vec![-1i8; frame.width * frame.height];
        let g = hybrid_grid(frame, &unknown, &[a], &[], &HybridConfig::default());
        assert!(g.added[at(-1.58, 0.12)]);
    }

    /// A footprint covering the rectangle `[x0, x1] x [y0, y1]` in 1 cm cells.
    fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Footprint {
        let cell_m = 0.01;
        let (width, height) = (
            ((x1 - x0) / cell_m).round() as usize,
            ((y1 - y0) / cell_m).round() as usize,
        );
        Footprint {
            origin: Point2::new(x0, y0),
            cell_m,
            width,
            height,
            cells: vec![true; width * height],
        }
    }

    #[test]
    fn one_stop_suffices_where_nothing_was_seen_behind_and_a_person_is_rejected() {
        let frame = frame();
        let mut base = vec![0i8; frame.width * frame.height];
        // A person who walked away (the planar grid is free where they stood), a table top
        // and a chair's seat and back (legs only in the planar scan), all seen from one stop.
        let mut points = box_points(-1.7, -1.5, -0.1, 0.1, 0.0, 1.7);
        points.extend(box_points(1.0, 1.6, -0.3, 0.3, 0.7, 0.75));
        points.extend(box_points(0.0, 0.45, -1.5, -1.05, 0.43, 0.46));
        points.extend(box_points(0.0, 0.45, -1.5, -1.48, 0.46, 0.9));
        let stop = StopCloud {
            points: &points,
            sensor: Point3::new(0.0, 0.0, 1.0),
            floor_z_m: 0.0,
            on_wall: &[],
        };
        let at = |x: f64, y: f64| frame.index_of(Point2::new(x, y)).expect("inside");
        let g = hybrid_grid(frame, &base, &[stop], &[], &HybridConfig::default());
        assert!(
            g.rejected[at(-1.58, 0.12)] && g.cells[at(-1.58, 0.12)] == 0,
            "person"
        );
        assert!(g.added[at(1.32, 0.32)], "the table's edge");
        assert!(
            g.added[at(0.22, -1.07)] && g.added[at(0.22, -1.49)],
            "the chair"
        );
        // The table's footprint fills its top.
        let top = rectangle(1.0, -0.3, 1.6, 0.3);
        let g = hybrid_grid(frame, &base, &[stop], &[&top], &HybridConfig::default());
        assert!(g.added[at(1.32, 0.0)] && g.rejected[at(-1.58, 0.12)]);
        // Where the planar grid saw the person (occupied), the 3D evidence agrees.
        base[at(-1.58, 0.12)] = 100;
        let g = hybrid_grid(frame, &base, &[stop], &[], &HybridConfig::default());
        assert!(!g.rejected[at(-1.58, 0.12)] && g.cells[at(-1.58, 0.12)] == 100);
    }

    #[test]
    fn a_footprint_marks_every_cell_it_reaches_into_and_no_other() {
        let frame = frame();
        let base = vec![0i8; frame.width * frame.height];
        // 5 cm cells from -5 m: the footprint [1.01, 1.24] x [0.0, 0.1] reaches into the
        // cells from x = 1.0 to 1.25, y = 0.0 to 0.1.
        let f = rectangle(1.01, 0.0, 1.24, 0.1);
        let g = hybrid_grid(
            frame,
            &base,
            &[],
            &[&f],
            &HybridConfig {
                max_pocket_m2: 0.0,
                ..HybridConfig::default()
            },
        );
        let at = |x: f64, y: f64| frame.index_of(Point2::new(x, y)).expect("inside");
        assert!(g.added[at(1.01, 0.02)] && g.added[at(1.24, 0.07)]);
        assert!(!g.added[at(0.98, 0.02)] && !g.added[at(1.27, 0.02)]);
        assert!(!g.added[at(1.1, 0.12)] && !g.added[at(1.1, -0.02)]);
    }

    #[test]
    fn footprints_fill_and_cut_off_pockets_close() {
        let frame = frame();
        let base = vec![0i8; frame.width * frame.height];
        // A U of table footprints around a 0.3 x 0.3 m pocket, open on nothing but itself.
        let parts = [
            rectangle(0.0, 0.0, 1.0, 0.3),
            rectangle(0.0, 0.6, 1.0, 0.9),
            rectangle(0.0, 0.3, 0.3, 0.6),
            rectangle(0.6, 0.3, 1.0, 0.6),
        ];
        let footprints: Vec<&Footprint> = parts.iter().collect();
        let g = hybrid_grid(frame, &base, &[], &footprints, &HybridConfig::default());
        let at = |x: f64, y: f64| frame.index_of(Point2::new(x, y)).expect("inside");
        assert!(g.added[at(0.5, 0.1)] && g.cells[at(0.5, 0.1)] == 100);
        assert!(g.added[at(0.45, 0.45)], "the pocket is closed");
        assert_eq!(g.cells[at(2.0, 2.0)], 0, "the room stays free");
        let open = HybridConfig {
            max_pocket_m2: 0.0,
            ..HybridConfig::default()
        };
        let g = hybrid_grid(frame, &base, &[], &footprints, &open);
        assert_eq!(g.cells[at(0.45, 0.45)], 0);
    }

    #[test]
    fn wall_points_mark_wall_cells_below_the_lintel_only() {
        let frame = frame();
        let base = vec![-1i8; frame.width * frame.height];
        // A wall plane at y = 2 from x = -2 to 2, with a doorway 0-1 m up to 2.05 m.
        let points: Vec<[f32; 3]> = box_points(-2.0, 2.0, 2.0, 2.0, 0.0, 2.8)
            .into_iter()
            .filter(|p| !(p[0] > 0.0 && p[0] < 1.0 && p[2] < 2.05))
            .collect();
        let on_wall = vec![true; points.len()];
        let stop = StopCloud {
            points: &points,
            sensor: Point3::new(0.0, 0.0, 1.0),
            floor_z_m: 0.0,
            on_wall: &on_wall,
        };
        let g = hybrid_grid(frame, &base, &[stop], &[], &HybridConfig::default());
        let at = |x: f64, y: f64| frame.index_of(Point2::new(x, y)).expect("inside");
        assert!(g.wall[at(-1.0, 2.0)] && g.cells[at(-1.0, 2.0)] == 100);
        assert!(
            !g.wall[at(0.5, 2.0)] && g.cells[at(0.5, 2.0)] == -1,
            "doorway"
        );
    }
}
