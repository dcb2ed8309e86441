//! The hybrid grid: the planar SLAM grid filled with what the rotating scanner saw between
//! the floor and the robot's height, and the cells of the 3D walls marked.
//!
//! Evidence is kept per cell and per height layer, stop by stop. A stop *hits* a cell's
//! layer when enough of its points fall there, and *sees through* it when enough of its rays
//! cross it without ending there. A 3D obstacle is a cell some stop hit and no layer of
//! which as many stops saw through as hit: a table seen from one stop stays (no other ray
//! crosses its top), a person who walked past one stop is rejected, because the other stops'
//! rays went through where they stood, or the planar scans did, again and again, at their
//! height, where the planar grid is free. Over cells the planar grid has free, a 3D obstacle
//! must be seen from two stops (the table tops the planes found come in as footprints).

use hybridmap_geometry::{Point2, Point3, Polygon2, Pose2};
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
    /// Points of one stop in a cell's layer for the stop to hit it.
    pub min_hits: u32,
    /// Rays of one stop through a cell's layer for the stop to see through it.
    pub min_passes: u32,
    /// Every how many points a ray is traced for the see-through evidence.
    pub ray_stride: usize,
    /// Wall points up to this height above the floor mark wall cells (below door lintels,
    /// so that doorways stay open), metres.
    pub wall_top_m: f64,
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
}

impl Default for HybridConfig {
    fn default() -> Self {
        HybridConfig {
            band_m: [0.05, 1.25],
            layer_m: 0.15,
            min_hits: 2,
            min_passes: 2,
            ray_stride: 3,
            wall_top_m: 1.8,
            max_pocket_m2: 1.0,
            planar_scan_height_m: 0.1,
            reject_blob_fraction: 0.3,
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

/// One stop's evidence: per cell, a bit per layer.
struct StopEvidence {
    hit: Vec<u16>,
    through: Vec<u16>,
    wall: Vec<bool>,
}

/// Builds the hybrid grid on the planar grid `cells` (ROS occupancy, `frame`'s geometry)
/// from the stops' clouds and the `footprints` of horizontal surfaces in the band (table
/// tops, shelves: their sampled points alone leave gaps); see the [module docs](self).
pub fn hybrid_grid(
    frame: GridFrame,
    cells: &[i8],
    stops: &[StopCloud],
    footprints: &[Polygon2],
    config: &HybridConfig,
) -> HybridGrid {
    let n = frame.width * frame.height;
    let layers =
        (((config.band_m[1] - config.band_m[0]) / config.layer_m).ceil() as usize).clamp(1, 16);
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
        let planar_free = is_free(planar);
        if let Some(l) = planar_layer
            && planar_free
        {
            through_stops[l] += 1;
        }
        let contradicted =
            (0..layers).any(|l| hit_stops[l] > 0 && through_stops[l] >= hit_stops[l]);
        let hit = hit_stops.iter().any(|&h| h > 0);
        // Where the planar scans saw free space, one stop's glimpse is not enough: a thing
        // there must be seen from two stops (table tops come in as footprints).
        let stops_hitting = evidence.iter().filter(|e| e.hit[i] != 0).count();
        let seen_once_over_free = planar_free && stops_hitting < 2;
        if hit && (contradicted || seen_once_over_free) {
            hybrid.rejected[i] = true;
            seen_through[i] = contradicted;
            continue;
        }
        if evidence.iter().any(|e| e.wall[i]) {
            hybrid.wall[i] = true;
        }
        if hit || hybrid.wall[i] {
            hybrid.occupy(i);
        }
    }
    hybrid.reject_blobs(cells, &seen_through, config.reject_blob_fraction);
    for f in footprints {
        for i in cells_inside(&frame, f) {
            hybrid.occupy(i);
        }
    }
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

    /// Rejects, whole, each 8-connected blob of 3D evidence (added or rejected cells, not
    /// walls) of which at least `fraction` was seen through by other stops, restoring the
    /// planar cells `base`.
    fn reject_blobs(&mut self, base: &[i8], seen_through: &[bool], fraction: f64) {
        let (w, h) = (self.frame.width, self.frame.height);
        let in_blob = |g: &HybridGrid, i: usize| (g.added[i] || g.rejected[i]) && !g.wall[i];
        let mut seen = vec![false; w * h];
        let mut blob = Vec::new();
        let mut stack = Vec::new();
        for start in 0..w * h {
            if seen[start] || !in_blob(self, start) {
                continue;
            }
            blob.clear();
            seen[start] = true;
            stack.push(start);
            while let Some(i) = stack.pop() {
                blob.push(i);
                for_each_neighbour8(i % w, i / w, w, h, |j| {
                    if !seen[j] && in_blob(self, j) {
                        seen[j] = true;
                        stack.push(j);
                    }
                });
            }
            let rejected = blob.iter().filter(|&&i| seen_through[i]).count();
            if rejected as f64 >= fraction * blob.len() as f64 {
                for &i in &blob {
                    if self.added[i] {
                        self.cells[i] = base[i];
                        self.added[i] = false;
                    }
                    self.rejected[i] = true;
                }
            }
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

/// Whether a ROS occupancy value is free (below map_server's free threshold, 0.196).
fn is_free(cell: i8) -> bool {
    (0..20).contains(&cell)
}

/// The parameters `[t0, t1]` (within `range`) of `origin + t dir` inside the box
/// `[0, size.0] x [0, size.1]` (Liang–Barsky); `None` when it misses the box.
fn clip_to_box(
    origin: (f64, f64),
    dir: (f64, f64),
    size: (f64, f64),
    range: (f64, f64),
) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = range;
    for (o, d, hi) in [(origin.0, dir.0, size.0), (origin.1, dir.1, size.1)] {
        if d.abs() < 1e-12 {
            if !(o >= 0.0 && o <= hi) {
                return None;
            }
            continue;
        }
        let (a, b) = ((0.0 - o) / d, (hi - o) / d);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 < t1).then_some((t0, t1))
}

/// The cells of `frame` that `polygon` covers, if only in part: their centers lie inside it
/// or within half a cell's diagonal of its boundary. A footprint is an obstacle, and a cell
/// it reaches into is one a robot must not enter.
fn cells_inside(frame: &GridFrame, polygon: &Polygon2) -> Vec<usize> {
    let Some((lo, hi)) = polygon.bounds() else {
        return Vec::new();
    };
    // Scan the grid-aligned box of the polygon's corners in grid coordinates.
    let corners = [
        frame.to_grid(lo),
        frame.to_grid(hi),
        frame.to_grid(Point2::new(lo.x, hi.y)),
        frame.to_grid(Point2::new(hi.x, lo.y)),
    ];
    let c0 = corners
        .iter()
        .map(|c| c.0)
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0) as usize;
    let c1 = corners
        .iter()
        .map(|c| c.0)
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil()
        .max(0.0) as usize;
    let r0 = corners
        .iter()
        .map(|c| c.1)
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0) as usize;
    let r1 = corners
        .iter()
        .map(|c| c.1)
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil()
        .max(0.0) as usize;
    let reach = frame.resolution_m * std::f64::consts::FRAC_1_SQRT_2;
    let mut out = Vec::new();
    let (c0, r0) = (c0.saturating_sub(1), r0.saturating_sub(1));
    for r in r0..=(r1 + 1).min(frame.height.saturating_sub(1)) {
        for c in c0..=(c1 + 1).min(frame.width.saturating_sub(1)) {
            let i = r * frame.width + c;
            let center = frame.cell_center(i);
            if polygon.contains(&center) || polygon.boundary_distance(&center) <= reach {
                out.push(i);
            }
        }
    }
    out
}

fn stop_evidence(
    frame: &GridFrame,
    stop: &StopCloud,
    layers: usize,
    config: &HybridConfig,
) -> StopEvidence {
    let n = frame.width * frame.height;
    let (z_lo, z_hi) = (
        stop.floor_z_m + config.band_m[0],
        stop.floor_z_m + config.band_m[1],
    );
    let layer_of = |z: f64| -> Option<usize> {
        (z >= z_lo && z < z_hi).then(|| (((z - z_lo) / config.layer_m) as usize).min(layers - 1))
    };
    let mut hits = vec![0u16; n * layers];
    let mut wall_points = vec![0u16; n];
    let wall_top = stop.floor_z_m + config.wall_top_m;
    for (k, p) in stop.points.iter().enumerate() {
        let (x, y, z) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            continue;
        }
        let Some(i) = frame.index_of(Point2::new(x, y)) else {
            continue;
        };
        if let Some(l) = layer_of(z) {
            hits[i * layers + l] = hits[i * layers + l].saturating_add(1);
        }
        if stop.on_wall.get(k).copied().unwrap_or(false) && z >= z_lo && z < wall_top {
            wall_points[i] = wall_points[i].saturating_add(1);
        }
    }
    let mut passes = vec![0u16; n * layers];
    let step = 0.5;
    let s = stop.sensor;
    let (sc, sr) = frame.to_grid(Point2::new(s.x, s.y));
    for p in stop.points.iter().step_by(config.ray_stride.max(1)) {
        let (x, y, z) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            continue;
        }
        // The part of the ray inside the band, as parameters of sensor + t (point - sensor).
        let dz = z - s.z;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        if dz.abs() < 1e-9 {
            if layer_of(s.z).is_none() {
                continue;
            }
        } else {
            let (a, b) = ((z_lo - s.z) / dz, (z_hi - s.z) / dz);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        let (pc, pr) = frame.to_grid(Point2::new(x, y));
        // Only the part over the grid: a stray far point must not make a long walk.
        let Some((t0, t1)) = clip_to_box(
            (sc, sr),
            (pc - sc, pr - sr),
            (frame.width as f64, frame.height as f64),
            (t0, t1),
        ) else {
            continue;
        };
        let end = frame.index_of_grid(pc, pr);
        let cells_long = ((pc - sc).hypot(pr - sr) * (t1 - t0)).max(0.0);
        let samples = (cells_long / step).ceil() as usize;
        let mut last = usize::MAX;
        for k in 0..samples {
            let t = t0 + (t1 - t0) * ((k as f64 + 0.5) / samples as f64);
            let Some(i) = frame.index_of_grid(sc + t * (pc - sc), sr + t * (pr - sr)) else {
                continue;
            };
            if Some(i) == end {
                break;
            }
            let Some(l) = layer_of(s.z + t * dz) else {
                continue;
            };
            let slot = i * layers + l;
            if slot != last {
                passes[slot] = passes[slot].saturating_add(1);
                last = slot;
            }
        }
    }
    let mut hit = vec![0u16; n];
    let mut through = vec![0u16; n];
    for i in 0..n {
        for l in 0..layers {
            let (h, p) = (hits[i * layers + l], passes[i * layers + l]);
            if u32::from(h) >= config.min_hits {
                hit[i] |= 1 << l;
            } else if h == 0 && u32::from(p) >= config.min_passes {
                through[i] |= 1 << l;
            }
        }
    }
    StopEvidence {
        hit,
        through,
        wall: wall_points
            .iter()
            .map(|&c| u32::from(c) >= config.min_hits)
            .collect(),
    }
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

    #[test]
    fn what_one_stop_alone_saw_over_free_planar_cells_is_rejected() {
        let frame = frame();
        let mut base = vec![0i8; frame.width * frame.height];
        let mut points = box_points(-1.7, -1.5, -0.1, 0.1, 0.0, 1.7);
        points.extend(box_points(1.0, 1.6, -0.3, 0.3, 0.7, 0.75));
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
        assert!(
            !g.added[at(1.32, 0.32)],
            "one glimpse of the table over free cells"
        );
        // The table as a plane's footprint stays.
        let top = [Polygon2::rectangle(1.0, -0.3, 1.6, 0.3)];
        let g = hybrid_grid(frame, &base, &[stop], &top, &HybridConfig::default());
        assert!(g.added[at(1.32, 0.28)] && g.rejected[at(-1.58, 0.12)]);
        // Where the planar grid saw the person (occupied), the 3D evidence agrees.
        base[at(-1.58, 0.12)] = 100;
        let g = hybrid_grid(frame, &base, &[stop], &[], &HybridConfig::default());
        assert!(!g.rejected[at(-1.58, 0.12)] && g.cells[at(-1.58, 0.12)] == 100);
    }

    #[test]
    fn footprints_fill_and_cut_off_pockets_close() {
        let frame = frame();
        let base = vec![0i8; frame.width * frame.height];
        // A U of table footprints around a 0.3 x 0.3 m pocket, open on nothing but itself.
        let footprints = [
            Polygon2::rectangle(0.0, 0.0, 1.0, 0.3),
            Polygon2::rectangle(0.0, 0.6, 1.0, 0.9),
            Polygon2::rectangle(0.0, 0.3, 0.3, 0.6),
            Polygon2::rectangle(0.6, 0.3, 1.0, 0.6),
        ];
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
