//! Obstacles against the truth: phantom obstacles (occupied cells on open floor, far from
//! every true object) and how much of the chairs' seats a grid has occupied.

use crate::route::true_obstacles;
use crate::truth::WorldTruth;
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_geometry::squared_distance_transform;
use hybridmap_geometry::{Point2, Polygon2, Pose2};
use hybridmap_topology::components::label_components;
use serde::Serialize;

/// An occupied cell is a phantom obstacle when its center lies on true open floor more than
/// this far from every true object in the robot's band, metres.
pub const PHANTOM_CLEARANCE_M: f64 = 0.15;

/// A chair is seen when the sweeps put at least this many points on its surfaces.
pub const SEEN_CHAIR_POINTS: usize = 20;

/// Phantom obstacles and chairs of one grid.
#[derive(Debug, Clone, Serialize)]
pub struct ObstacleScores {
    /// Area of the phantom obstacles, square metres.
    pub phantom_m2: f64,
    /// Each 4-connected patch of phantom cells: its center (world frame) and area, largest
    /// first.
    pub phantoms: Vec<Phantom>,
    /// Chairs the sweeps saw.
    pub chairs_seen: usize,
    /// Share of the seen chairs' seat area (cells whose center lies under a seat) the grid
    /// has occupied, pooled over the chairs (1 when no chair was seen).
    pub chair_seat_marked: f64,
    /// The smallest share of one seen chair (1 when no chair was seen).
    pub worst_chair_marked: f64,
    /// Each seen chair.
    pub chairs: Vec<ChairScore>,
}

/// A patch of phantom obstacle.
#[derive(Debug, Clone, Serialize)]
pub struct Phantom {
    /// Its center, world frame, metres.
    pub center: [f64; 2],
    /// Its area, square metres.
    pub area_m2: f64,
}

/// How one seen chair was marked.
#[derive(Debug, Clone, Serialize)]
pub struct ChairScore {
    /// Its index in the world's furniture.
    pub furniture: usize,
    /// Points the sweeps put on it.
    pub points: usize,
    /// Share of its seat's cells occupied.
    pub seat_marked: f64,
}

/// What the obstacle scores compare a grid with, made once for the grids of one frame: the
/// cells far from every true object, and the cells of each seen chair's seat.
pub struct ObstacleTruth {
    /// Per cell: more than [`PHANTOM_CLEARANCE_M`] from every true object in the band.
    far: Vec<bool>,
    /// The true rooms, world frame (a phantom lies on their floor).
    rooms: Vec<Polygon2>,
    /// The grids' frame and its place in the world.
    frame: OccupancyMap,
    world_from_map: Pose2,
    /// Each seen chair: its furniture index, its points, its seat's cells.
    seats: Vec<(usize, usize, Vec<usize>)>,
}

impl ObstacleTruth {
    /// The truth `world` on the grid of `frame` (its size, resolution and origin, map
    /// frame; `world_from_map` places it in the world), `points_on` counting the sweeps'
    /// points on each surface (by id).
    pub fn new(
        world: &WorldTruth,
        points_on: &[usize],
        world_from_map: &Pose2,
        frame: &OccupancyMap,
    ) -> Self {
        let (w, h) = (frame.width, frame.height);
        let map_from_world = world_from_map.inverse();
        let truth = true_obstacles(world, &map_from_world, frame);
        let free: Vec<bool> = truth.map.cells.iter().map(|&c| c == 0).collect();
        let clearance_cells = PHANTOM_CLEARANCE_M / frame.resolution_m;
        let far = squared_distance_transform(&free, w, h)
            .into_iter()
            .map(|d2| d2.sqrt() > clearance_cells)
            .collect();
        let rooms = world
            .rooms
            .iter()
            .map(|r| Polygon2::new(r.polygon.iter().map(|p| Point2::new(p[0], p[1])).collect()))
            .collect();
        let frame = OccupancyMap {
            cells: Vec::new(),
            ..frame.clone()
        };
        let mut seats = Vec::new();
        for chair in world.furniture.iter().filter(|f| f.kind == "chair") {
            let seen: usize = chair
                .surfaces
                .iter()
                .map(|&s| points_on.get(s as usize).copied().unwrap_or(0))
                .sum();
            if seen < SEEN_CHAIR_POINTS {
                continue;
            }
            // The seat: the chair's largest horizontal face.
            let seat = chair
                .surfaces
                .iter()
                .filter_map(|&s| world.surfaces.get(s as usize))
                .filter(|s| s.plane.normal.z.abs() > 0.7 && s.polygon.len() >= 3)
                .map(|s| Polygon2::new(s.polygon.iter().map(|p| Point2::new(p.x, p.y)).collect()))
                .max_by(|a, b| a.area().total_cmp(&b.area()));
            let Some(seat) = seat else { continue };
            let (cols, rows) = cell_box(&frame, &map_from_world, &seat);
            let cells: Vec<usize> = rows
                .flat_map(|r| cols.clone().map(move |c| (c, r)))
                .filter(|&(c, r)| seat.contains(&world_center(&frame, world_from_map, c, r)))
                .map(|(c, r)| r * w + c)
                .collect();
            if !cells.is_empty() {
                seats.push((chair.index, seen, cells));
            }
        }
        ObstacleTruth {
            far,
            rooms,
            frame,
            world_from_map: *world_from_map,
            seats,
        }
    }

    /// Scores the grid `map`, of the frame this truth was made for.
    pub fn score(&self, map: &OccupancyMap) -> ObstacleScores {
        let (w, h) = (map.width, map.height);
        let occupied = |i: usize| map.cells.get(i).is_some_and(|&v| v >= 65);
        let center = |i: usize| world_center(&self.frame, &self.world_from_map, i % w, i / w);
        let phantom: Vec<bool> = (0..w * h)
            .map(|i| {
                occupied(i)
                    && self.far.get(i).copied().unwrap_or(false)
                    && self.rooms.iter().any(|room| room.contains(&center(i)))
            })
            .collect();
        let phantom_cells = phantom.iter().filter(|&&p| p).count();
        let cell_m2 = map.resolution_m * map.resolution_m;
        let (labels, count) = label_components(&phantom, w, h, 1);
        let mut patches = vec![(0usize, 0.0f64, 0.0f64); count];
        for (i, &l) in labels.iter().enumerate() {
            if l > 0 {
                let p = center(i);
                let patch = &mut patches[l as usize - 1];
                *patch = (patch.0 + 1, patch.1 + p.x, patch.2 + p.y);
            }
        }
        let mut phantoms: Vec<Phantom> = patches
            .into_iter()
            .map(|(n, x, y)| Phantom {
                center: [x / n as f64, y / n as f64],
                area_m2: n as f64 * cell_m2,
            })
            .collect();
        phantoms.sort_by(|a, b| b.area_m2.total_cmp(&a.area_m2));

        let (mut seat_cells, mut marked_cells) = (0usize, 0usize);
        let chairs: Vec<ChairScore> = self
            .seats
            .iter()
            .map(|(furniture, points, cells)| {
                let marked = cells.iter().filter(|&&i| occupied(i)).count();
                seat_cells += cells.len();
                marked_cells += marked;
                ChairScore {
                    furniture: *furniture,
                    points: *points,
                    seat_marked: marked as f64 / cells.len() as f64,
                }
            })
            .collect();
        ObstacleScores {
            phantom_m2: phantom_cells as f64 * cell_m2,
            phantoms,
            chairs_seen: chairs.len(),
            chair_seat_marked: if seat_cells > 0 {
                marked_cells as f64 / seat_cells as f64
            } else {
                1.0
            },
            worst_chair_marked: chairs.iter().map(|c| c.seat_marked).fold(1.0, f64::min),
            chairs,
        }
    }
}

/// The world center of cell (`c`, `r`) of `frame`.
fn world_center(frame: &OccupancyMap, world_from_map: &Pose2, c: usize, r: usize) -> Point2 {
    let (x, y) = frame.cell_center(c, r);
    world_from_map.transform_point(Point2::new(x, y))
}

/// The ranges of columns and rows of `map` that hold the world polygon `polygon`.
fn cell_box(
    map: &OccupancyMap,
    map_from_world: &Pose2,
    polygon: &Polygon2,
) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    let grid_from_world = map.origin.inverse() * *map_from_world;
    let (mut c0, mut c1, mut r0, mut r1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for v in &polygon.vertices {
        let g = grid_from_world.transform_point(*v);
        let (c, r) = (g.x / map.resolution_m, g.y / map.resolution_m);
        (c0, c1, r0, r1) = (c0.min(c), c1.max(c), r0.min(r), r1.max(r));
    }
    let clamp = |v: f64, n: usize| (v.max(0.0) as usize).min(n);
    (
        clamp(c0.floor(), map.width)..clamp(c1.ceil() + 1.0, map.width),
        clamp(r0.floor(), map.height)..clamp(r1.ceil() + 1.0, map.height),
    )
}
