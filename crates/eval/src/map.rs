//! `hybridmap map` against a simulated run's truth: pose, rooms and doors (2D alone and
//! hybrid), wall recall by length (2D alone and hybrid), table tops and planes.

use crate::obstacles::{ObstacleScores, ObstacleTruth};
use crate::plane_map::{Evaluation as PlanesEvaluation, StopTruth, evaluate as evaluate_planes};
use crate::topology::{FoundDoor, FoundRoom, TopologyScores, score_topology};
use crate::topology_truth::{found_topology, true_topology};
use crate::trajectory::{EvalError, TrajectoryErrors, evaluate_trajectory};
use crate::walls::{WallRecall, face_at_height, hidden_wall_recall, wall_recall};
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_fusion::PlaceKind;
use hybridmap_geometry::{Point2, Polygon2, Pose2};
use hybridmap_pipeline::HybridRun;
use hybridmap_world::SurfaceLabel;
use serde::Serialize;

/// Height at which the true walls are cut for the wall recall: a robot's body height, below
/// furniture tops, where a wall hidden behind a sideboard is missing from a planar map.
pub const WALL_CUT_M: f64 = 0.5;
/// A wall sample is found when an occupied cell lies this near, metres.
pub const WALL_TOLERANCE_M: f64 = 0.1;
/// Height of the simulator's planar scanners above the floor, metres: furniture cut there
/// hides the walls behind it from them.
pub const PLANAR_SCAN_HEIGHT_M: f64 = 0.1;
/// Furniture faces shorter than this at the planar scanners' height (legs) hide no wall,
/// metres.
pub const MIN_BLOCKER_M: f64 = 0.1;
/// A found table top matches a true one when its center lies inside it or this near.
pub const TABLE_TOLERANCE_M: f64 = 0.3;
/// A true table top is observable when the sweeps put at least this many points on it
/// (tops near a wall, seen at grazing angles from the stops, get a few dozen).
pub const OBSERVABLE_TABLE_POINTS: usize = 200;

/// How the table tops were found.
#[derive(Debug, Clone, Serialize)]
pub struct TableScores {
    /// True table tops (work surfaces of at least 0.25 m²).
    pub true_tables: usize,
    /// Of them, matched by a found table top.
    pub found: usize,
    /// True table tops with at least [`OBSERVABLE_TABLE_POINTS`] points in the sweeps.
    pub observable: usize,
    /// Of them, matched by a found table top.
    pub observable_found: usize,
    /// Found table tops matching none.
    pub extra: usize,
    /// Largest height error of the matched ones, metres.
    pub max_height_error_m: f64,
    /// Mean height error of the matched ones, metres.
    pub mean_height_error_m: f64,
}

/// People the rotating scanner caught, against the hybrid grid.
#[derive(Debug, Clone, Serialize)]
pub struct PeopleScores {
    /// Cells holding points of people between the floor and the robot's height.
    pub cells: usize,
    /// Of them, occupied in the hybrid grid while free or unknown in the planar one.
    pub left_in_hybrid: usize,
}

/// What `evaluation.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct MapEvaluation {
    /// The SLAM path against the true one.
    pub pose: TrajectoryErrors,
    /// Rooms and doors of the planar grid alone.
    pub topology_2d: TopologyScores,
    /// Rooms and doors of the hybrid map.
    pub topology: TopologyScores,
    /// Wall recall of the planar grid alone.
    pub walls_2d: WallRecall,
    /// Wall recall of the hybrid grid.
    pub walls: WallRecall,
    /// Recall of the walls hidden behind furniture from the planar scanners, planar grid.
    pub hidden_walls_2d: WallRecall,
    /// Recall of the hidden walls, hybrid grid.
    pub hidden_walls: WallRecall,
    /// True doors the planar grid's topology found and the hybrid one did not.
    pub doors_lost: usize,
    /// Phantom obstacles and chairs of the planar grid.
    pub obstacles_2d: ObstacleScores,
    /// Phantom obstacles and chairs of the hybrid grid.
    pub obstacles: ObstacleScores,
    /// Table tops.
    pub tables: TableScores,
    /// The merged planes against the per-point truth.
    pub planes: PlanesEvaluation,
    /// People rejected from the hybrid grid.
    pub people: PeopleScores,
}

/// The truth of a simulated run (its `truth/` folder), loaded by the caller.
#[derive(Debug, Clone)]
pub struct RunTruth {
    /// The true robot pose at every laser scan's time, `(timestamp, world_from_robot)`.
    pub trajectory: Vec<(f64, Pose2)>,
    /// The world and the per-point truth of every stop, in the run's stop order.
    pub stops: StopTruth,
}

/// Scores `result` against the truth of its run.
pub fn evaluate(truth: &RunTruth, result: &HybridRun) -> Result<MapEvaluation, EvalError> {
    let world = &truth.stops.world;
    let pose = evaluate_trajectory(&result.slam.trajectory, &truth.trajectory, 0.02, 1.0)?;
    // Found geometry into the world frame.
    let world_from_map = pose.alignment;

    let (true_rooms, true_doors) = true_topology(world);
    let score = |topology| {
        let (rooms, doors) = found_topology(topology);
        let rooms: Vec<FoundRoom> = rooms
            .into_iter()
            .map(|r| FoundRoom {
                rectangle: transform_polygon(&world_from_map, &r.rectangle),
                ..r
            })
            .collect();
        let doors: Vec<FoundDoor> = doors
            .into_iter()
            .map(|d| FoundDoor {
                center: world_from_map.transform_point(d.center),
                ..d
            })
            .collect();
        score_topology(&true_rooms, &true_doors, &rooms, &doors, 0.5, 0.5)
    };
    let topology_2d = score(&result.topology_2d);
    let topology = score(&result.topology);

    let faces: Vec<_> = world
        .surfaces
        .iter()
        .filter(|s| s.label == SurfaceLabel::Wall && s.room.is_some())
        .flat_map(|s| {
            let polygon: Vec<[f64; 3]> = s.polygon.iter().map(|p| [p.x, p.y, p.z]).collect();
            face_at_height(&polygon, WALL_CUT_M)
        })
        .collect();
    let map_from_world = world_from_map.inverse();
    let recall = |map: &OccupancyMap| {
        wall_recall(&faces, 0.02, |p| {
            occupied_near(map, map_from_world.transform_point(p), WALL_TOLERANCE_M)
        })
    };
    let walls_2d = recall(&result.map_2d);
    let walls = recall(&result.map_hybrid);
    let blockers: Vec<_> = world
        .surfaces
        .iter()
        .filter(|s| s.furniture.is_some() && s.plane.normal.z.abs() < 0.3)
        .flat_map(|s| {
            let polygon: Vec<[f64; 3]> = s.polygon.iter().map(|p| [p.x, p.y, p.z]).collect();
            face_at_height(&polygon, world.floor_z_m + PLANAR_SCAN_HEIGHT_M)
        })
        .filter(|b| b.length() >= MIN_BLOCKER_M)
        .collect();
    let hidden = |map: &OccupancyMap| {
        hidden_wall_recall(&faces, &blockers, 0.02, |p| {
            occupied_near(map, map_from_world.transform_point(p), WALL_TOLERANCE_M)
        })
    };
    let hidden_walls_2d = hidden(&result.map_2d);
    let hidden_walls = hidden(&result.map_hybrid);
    let doors_lost = topology_2d
        .doors
        .iter()
        .zip(&topology.doors)
        .filter(|(d2, dh)| d2.found && !dh.found)
        .count();

    let planes_truth = &truth.stops;
    let mut points_on = vec![0usize; world.surfaces.len()];
    for &s in &planes_truth.surfaces {
        if let Some(n) = usize::try_from(s).ok().and_then(|s| points_on.get_mut(s)) {
            *n += 1;
        }
    }
    let true_tables: Vec<(Polygon2, f64, bool)> = world
        .surfaces
        .iter()
        .filter(|s| s.label == SurfaceLabel::Table && s.area_m2 >= 0.25)
        .map(|s| {
            let outline = Polygon2::new(s.polygon.iter().map(|p| Point2::new(p.x, p.y)).collect());
            let z = s.polygon.first().map_or(0.0, |p| p.z);
            let observable =
                points_on.get(s.id as usize).copied().unwrap_or(0) >= OBSERVABLE_TABLE_POINTS;
            (outline, z - world.floor_z_m, observable)
        })
        .collect();
    let found_tables: Vec<(Point2, f64)> = result
        .places
        .iter()
        .filter(|p| p.kind == PlaceKind::TableTop)
        .map(|p| (world_from_map.transform_point(p.centroid), p.height_m))
        .collect();
    let tables = score_tables(&true_tables, &found_tables);
    // Both grids share the planar grid's frame: the truth is laid on it once.
    let obstacle_truth = ObstacleTruth::new(world, &points_on, &world_from_map, &result.map_2d);
    let obstacles_2d = obstacle_truth.score(&result.map_2d);
    let obstacles = obstacle_truth.score(&result.map_hybrid);

    let planes = evaluate_planes(&result.merged_planes, planes_truth);
    let people = people_scores(result, &planes_truth.surfaces);
    Ok(MapEvaluation {
        pose,
        topology_2d,
        topology,
        walls_2d,
        walls,
        hidden_walls_2d,
        hidden_walls,
        doors_lost,
        obstacles_2d,
        obstacles,
        tables,
        planes,
        people,
    })
}

/// Counts the cells of people's points (truth label -1) in the band and those the hybrid grid
/// added as obstacles.
fn people_scores(result: &HybridRun, surfaces: &[i32]) -> PeopleScores {
    let frame = result.hybrid.frame;
    let floor = result.merged_planes.floor_height_m.unwrap_or(0.0);
    let band = [0.05, 1.25];
    let mut cells: Vec<usize> = result
        .merged_set
        .points
        .iter()
        .zip(surfaces)
        .filter(|(p, s)| {
            let z = f64::from(p[2]) - floor;
            **s == -1 && z >= band[0] && z < band[1]
        })
        .filter_map(|(p, _)| frame.index_of(Point2::new(f64::from(p[0]), f64::from(p[1]))))
        .collect();
    cells.sort_unstable();
    cells.dedup();
    PeopleScores {
        left_in_hybrid: cells.iter().filter(|&&i| result.hybrid.added[i]).count(),
        cells: cells.len(),
    }
}

fn transform_polygon(pose: &Pose2, polygon: &Polygon2) -> Polygon2 {
    Polygon2::new(
        polygon
            .vertices
            .iter()
            .map(|&p| pose.transform_point(p))
            .collect(),
    )
}

/// Whether an occupied cell of `map` has its center within `radius_m` of `p`.
fn occupied_near(map: &OccupancyMap, p: Point2, radius_m: f64) -> bool {
    let res = map.resolution_m;
    let reach = (radius_m / res).ceil() as i64;
    let Some((c, r)) = map.world_to_cell(p.x, p.y) else {
        return false;
    };
    for dr in -reach..=reach {
        for dc in -reach..=reach {
            let (x, y) = (c as i64 + dc, r as i64 + dr);
            if x < 0 || y < 0 {
                continue;
            }
            let (x, y) = (x as usize, y as usize);
            if map.get(x, y).is_some_and(|v| v >= 65) {
                let (cx, cy) = map.cell_center(x, y);
                if (cx - p.x).hypot(cy - p.y) <= radius_m + 0.5 * res {
                    return true;
                }
            }
        }
    }
    false
}

/// Matches found table tops (center, height) to true ones (outline, height, observable), each used once,
/// the found center inside the outline or within [`TABLE_TOLERANCE_M`] of it.
fn score_tables(truth: &[(Polygon2, f64, bool)], found: &[(Point2, f64)]) -> TableScores {
    let mut used = vec![false; found.len()];
    let mut errors = Vec::new();
    let mut observable_found = 0;
    for (outline, height, observable) in truth {
        let best = found
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, (c, h))| {
                let d = if outline.contains(c) {
                    0.0
                } else {
                    outline.boundary_distance(c)
                };
                (k, d, (h - height).abs())
            })
            .filter(|&(_, d, _)| d <= TABLE_TOLERANCE_M)
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
        if let Some((k, _, e)) = best {
            used[k] = true;
            errors.push(e);
            observable_found += usize::from(*observable);
        }
    }
    TableScores {
        true_tables: truth.len(),
        found: errors.len(),
        observable: truth.iter().filter(|t| t.2).count(),
        observable_found,
        extra: used.iter().filter(|&&u| !u).count(),
        max_height_error_m: errors.iter().copied().fold(0.0, f64::max),
        mean_height_error_m: if errors.is_empty() {
            0.0
        } else {
            errors.iter().sum::<f64>() / errors.len() as f64
        },
    }
}
