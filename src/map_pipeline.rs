//! `hybridmap map`: the whole pipeline on a recorded run (the paper's section 4).
//!
//! 1. grid SLAM on the run's `log.clf`;
//! 2. the scan stops placed in the map frame by the SLAM trajectory;
//! 3. the planes of each stop, and of all stops merged, in the map frame;
//! 4. the walls and wall candidates as 2D segments, fused over the stops;
//! 5. the hybrid grid (3D obstacles and wall cells in the planar grid), the rooms and doors
//!    on it, their rectangles refined by the 3D walls, and the places of each room.
//!
//! The 2D-only topological map (rooms on the planar grid alone) is made beside it, for
//! comparison.

use crate::laser_log::range_scans;
use crate::maps::occupancy_map;
use crate::run_dir::{SweepIndex, read_json};
use crate::scan_input::transformed;
use crate::topology_out::free_space_of;
use anyhow::{Context, Result};
use hybridmap_formats::carmen::{ParseMode, read_log};
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_formats::read_cloud;
use hybridmap_fusion::walls::{
    FusedWall, WallConfig, WallSegment, fuse_walls, wall_points, wall_segments,
};
use hybridmap_fusion::{
    GridFrame, HybridConfig, HybridGrid, Place, RefineConfig, StopCloud, hybrid_grid, places,
    pose_at, refine_rectangles,
};
use hybridmap_geometry::{Point2, Point3, Polygon2, Pose2, Progress, Vector3};
use hybridmap_planes::{PlaneMap, PlanesConfig, ScanSet, pipeline};
use hybridmap_sim::SimConfig;
use hybridmap_slam::{SlamConfig, SlamResult, run_slam};
use hybridmap_topology::graph::{TopologicalMap, TopologyConfig, retain_rooms, topological_map};
use hybridmap_topology::room_segmentation::RoomSegmentation;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Every setting of the pipeline, by stage.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapConfig {
    /// Grid SLAM. Its wall correction (`[slam.walls] enabled`) stays off as in `slam`: it
    /// brings the simulated office from 1.3 to 1.0 cm, but with people walking past the walls
    /// it thins the mapped walls until doors no longer separate rooms.
    pub slam: SlamConfig,
    /// Planes of the 3D scans.
    pub planes: PlanesConfig,
    /// Wall traces and their fusion.
    pub walls: WallConfig,
    /// The hybrid grid.
    pub hybrid: HybridConfig,
    /// Rooms and doors.
    pub topology: TopologyConfig,
    /// Rectangles refined by the 3D walls.
    pub refine: RefineConfig,
}

/// One scan stop, placed and with its planes.
pub struct Stop {
    /// Index in `sweeps.json`.
    pub index: usize,
    /// When its first sweep started, seconds.
    pub timestamp_s: f64,
    /// `map_from_robot` from the SLAM trajectory.
    pub pose: Pose2,
    /// Where the rotating scanner was, map frame.
    pub sensor: Point3,
    /// Its points in the map frame.
    pub set: ScanSet,
    /// Its planes, map frame.
    pub planes: PlaneMap,
}

/// Everything the pipeline made.
pub struct HybridRun {
    /// Grid SLAM's map and path.
    pub slam: SlamResult,
    /// The planar grid as a map_server map.
    pub map_2d: OccupancyMap,
    /// The stops.
    pub stops: Vec<Stop>,
    /// All stops' points together.
    pub merged_set: ScanSet,
    /// The planes of all stops together.
    pub merged_planes: PlaneMap,
    /// Each stop's wall traces.
    pub wall_views: Vec<WallSegment>,
    /// The walls, fused over the stops.
    pub walls: Vec<FusedWall>,
    /// The hybrid grid.
    pub hybrid: HybridGrid,
    /// The hybrid grid as a map_server map.
    pub map_hybrid: OccupancyMap,
    /// Rooms and doors of the planar grid alone.
    pub topology_2d: TopologicalMap,
    /// Its segmentation.
    pub segmentation_2d: RoomSegmentation,
    /// Rooms and doors of the hybrid grid, rectangles refined by the 3D walls.
    pub topology: TopologicalMap,
    /// Its segmentation.
    pub segmentation: RoomSegmentation,
    /// Rectangle sides the 3D walls moved.
    pub pushes: usize,
    /// Table tops and shelves.
    pub places: Vec<Place>,
    /// Wall time of each stage, seconds, in order.
    pub stage_s: Vec<(&'static str, f64)>,
}

/// Runs the pipeline on the run directory `run` (`log.clf`, `sweeps.json`, `sweeps/`).
pub fn run_pipeline(run: &Path, cfg: &MapConfig, progress: &dyn Progress) -> Result<HybridRun> {
    let mut stage_s = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, stage_s: &mut Vec<(&'static str, f64)>| {
        stage_s.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };

    let index_path = run.join("sweeps.json");
    let index: SweepIndex = read_json(&index_path)?;
    if index.stops.is_empty() {
        anyhow::bail!(
            "{}: no scan stops; the hybrid map needs the 3D sweeps of at least one stop",
            index_path.display()
        );
    }

    // 1. Grid SLAM.
    let log_path = run.join("log.clf");
    let log = read_log(&log_path, ParseMode::Lenient)?;
    for w in &log.warnings {
        eprintln!("warning: skipped a malformed line: {w}");
    }
    let input = range_scans(&log);
    for (line, why) in &input.skipped {
        eprintln!("warning: {} line {line}: {why}", log_path.display());
    }
    let slam = run_slam(&input.scans, &cfg.slam, progress)
        .with_context(|| format!("grid SLAM on {}", log_path.display()))?;
    let map_2d = occupancy_map(&slam.map, cfg.slam.occupied_ratio);
    lap("grid SLAM", &mut stage_s);

    // 2. The stops in the map frame, with their clouds.
    let mount = read_json::<SimConfig>(&run.join("config.json"))
        .map(|c| c.rotating.mount_m)
        .unwrap_or(SimConfig::default().rotating.mount_m);
    let dir = index_path.parent().unwrap_or(Path::new("."));
    let placed: Vec<(usize, f64, Pose2, Point3, ScanSet)> = index
        .stops
        .par_iter()
        .map(|entry| -> Result<_> {
            let pose = pose_at(&slam.trajectory, entry.timestamp_s)
                .context("the SLAM trajectory is empty")?;
            let cloud = read_cloud(&dir.join(&entry.file))?;
            let iso = pose.to_isometry3(0.0);
            let sensor = iso * Point3::new(mount[0], mount[1], mount[2]);
            let points = transformed(cloud.points, &iso);
            Ok((
                entry.index,
                entry.timestamp_s,
                pose,
                sensor,
                ScanSet::single(points, sensor, Some(Vector3::z())),
            ))
        })
        .collect::<Result<_>>()?;
    lap("stop poses and clouds", &mut stage_s);

    // 3. Planes, per stop and merged.
    let mut stops = Vec::with_capacity(placed.len());
    for (index, timestamp_s, pose, sensor, set) in placed {
        let planes = pipeline(&set, &cfg.planes)
            .with_context(|| format!("planes of stop {index} ({})", index_path.display()))?;
        stops.push(Stop {
            index,
            timestamp_s,
            pose,
            sensor,
            set,
            planes,
        });
    }
    lap("planes per stop", &mut stage_s);
    let mut merged_set = ScanSet {
        up: Some(Vector3::z()),
        ..ScanSet::default()
    };
    for s in &stops {
        merged_set.push(&s.set.points, s.sensor);
    }
    let merged_planes = pipeline(&merged_set, &cfg.planes)
        .with_context(|| format!("planes of all stops ({})", index_path.display()))?;
    lap("planes merged", &mut stage_s);

    // 4. Walls.
    let wall_views: Vec<WallSegment> = stops
        .iter()
        .flat_map(|s| wall_segments(&s.planes, s.index, &cfg.walls))
        .collect();
    let walls = fuse_walls(&wall_views, &cfg.walls);
    lap("walls", &mut stage_s);

    // 5. The hybrid grid.
    let frame = GridFrame {
        width: map_2d.width,
        height: map_2d.height,
        resolution_m: map_2d.resolution_m,
        origin: map_2d.origin,
    };
    let on_wall: Vec<Vec<bool>> = stops
        .iter()
        .map(|s| {
            let views: Vec<WallSegment> = wall_views
                .iter()
                .filter(|v| v.stop == s.index)
                .cloned()
                .collect();
            wall_points(&s.planes, &views, &cfg.walls)
        })
        .collect();
    let clouds: Vec<StopCloud> = stops
        .iter()
        .zip(&on_wall)
        .map(|(s, on_wall)| StopCloud {
            points: &s.set.points,
            sensor: s.sensor,
            floor_z_m: s.planes.floor_height_m.unwrap_or(0.0),
            on_wall,
        })
        .collect();
    // Table tops and shelves (their rooms come with the rooms); those in the band are
    // obstacles whole, beyond their sampled points.
    let floor = merged_planes.floor_height_m.unwrap_or(0.0);
    let mut places = places(&merged_planes, floor, |_| None);
    let footprints: Vec<Polygon2> = places
        .iter()
        .filter(|p| p.height_m >= cfg.hybrid.band_m[0] && p.height_m < cfg.hybrid.band_m[1])
        .map(|p| p.outline.clone())
        .collect();
    let hybrid = hybrid_grid(frame, &map_2d.cells, &clouds, &footprints, &cfg.hybrid);
    let map_hybrid = OccupancyMap {
        cells: hybrid.cells.clone(),
        ..map_2d.clone()
    };
    lap("hybrid grid", &mut stage_s);

    // 6. Rooms and doors: 2D alone, and hybrid with refined rectangles.
    let (mut topology_2d, mut segmentation_2d) =
        topological_map(&free_space_of(&map_2d), &cfg.topology);
    drop_unreached_rooms(
        &mut topology_2d,
        &mut segmentation_2d,
        &frame,
        &slam.trajectory,
    );
    // Rooms are bounded by walls, not furniture: they are found on the planar grid with
    // the 3D wall cells added; the hybrid grid's furniture only checks that a rectangle
    // side pushed out to a wall crosses furniture, not free space.
    let mut structure = map_2d.clone();
    for (cell, &wall) in structure.cells.iter_mut().zip(&hybrid.wall) {
        if wall {
            *cell = 100;
        }
    }
    let (mut topology, mut segmentation) =
        topological_map(&free_space_of(&structure), &cfg.topology);
    drop_unreached_rooms(&mut topology, &mut segmentation, &frame, &slam.trajectory);
    let hybrid_space = free_space_of(&map_hybrid);
    let mut rectangles: Vec<_> = topology.rooms.iter().map(|r| r.rectangle).collect();
    let pushes = refine_rectangles(&mut rectangles, &walls, &hybrid_space, &cfg.refine).len();
    for (room, r) in topology.rooms.iter_mut().zip(rectangles) {
        room.rectangle = r;
    }
    lap("rooms and doors", &mut stage_s);

    // 7. The places' rooms.
    for p in &mut places {
        p.room = room_near(&segmentation, &frame, p.centroid, 1.0);
    }
    lap("places", &mut stage_s);

    Ok(HybridRun {
        slam,
        map_2d,
        stops,
        merged_set,
        merged_planes,
        wall_views,
        walls,
        hybrid,
        map_hybrid,
        topology_2d,
        segmentation_2d,
        topology,
        segmentation,
        pushes,
        places,
        stage_s,
    })
}

/// Drops the rooms with no door that the robot never entered: free space it could not
/// reach, such as the inside of an open shelf.
fn drop_unreached_rooms(
    topology: &mut TopologicalMap,
    segmentation: &mut RoomSegmentation,
    frame: &GridFrame,
    trajectory: &[(f64, Pose2)],
) {
    let mut visited = vec![false; topology.rooms.len() + 1];
    for (_, pose) in trajectory {
        if let Some(i) = frame.index_of(Point2::new(pose.x, pose.y)) {
            let label = segmentation.labels[i] as usize;
            if label < visited.len() {
                visited[label] = true;
            }
        }
    }
    let doors: Vec<[u32; 2]> = topology.doors.iter().map(|d| d.rooms).collect();
    retain_rooms(topology, segmentation, |r| {
        visited[r.id as usize] || doors.iter().any(|d| d.contains(&r.id))
    });
}

/// The room of the labelled cell nearest to `p` within `radius_m` (a table stands on
/// cells that are obstacles, not room).
fn room_near(
    segmentation: &RoomSegmentation,
    frame: &GridFrame,
    p: Point2,
    radius_m: f64,
) -> Option<u32> {
    let (c, r) = frame.to_grid(p);
    let reach = (radius_m / frame.resolution_m).ceil() as i64;
    let (c, r) = (c.floor() as i64, r.floor() as i64);
    let mut best: Option<(i64, u32)> = None;
    for dr in -reach..=reach {
        for dc in -reach..=reach {
            let d2 = dr * dr + dc * dc;
            if d2 > reach * reach || best.is_some_and(|(b, _)| b <= d2) {
                continue;
            }
            let (x, y) = (c + dc, r + dr);
            if x < 0 || y < 0 || x >= frame.width as i64 || y >= frame.height as i64 {
                continue;
            }
            let label = segmentation.labels[y as usize * frame.width + x as usize];
            if label != 0 {
                best = Some((d2, label));
            }
        }
    }
    best.map(|(_, l)| l)
}
