//! The steps of the hybrid map, in the paper's order, and [`run`], which takes them one
//! after the other:
//!
//! 1. grid SLAM on the planar scans ([`slam_of`]);
//! 2. the scan stops placed in the map frame by the SLAM path ([`place_stops`]);
//! 3. the planes of each stop, and of all stops merged ([`planes_of_stops`]);
//! 4. the walls and wall candidates as 2D segments, fused over the stops ([`walls_of`]);
//! 5. the hybrid grid: 3D obstacles and wall cells in the planar grid ([`hybrid_grid_of`]);
//! 6. the rooms and doors on it, their rectangles refined by the 3D walls, and the 2D-only
//!    rooms beside them ([`rooms_of`]);
//! 7. the places (table tops, shelves) of each room.

use crate::config::MapConfig;
use crate::input::RunInput;
use crate::occupancy::occupancy_map;
use crate::rooms::{RoomMaps, room_near, rooms_of};
use crate::stops::{PlacedStop, Stop, place_stops};
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_fusion::walls::{
    FusedWall, WallConfig, WallSegment, fuse_walls, wall_points, wall_segments,
};
use hybridmap_fusion::{
    Footprint, GridFrame, HybridConfig, HybridGrid, Place, StopCloud, hybrid_grid, places,
};
use hybridmap_geometry::{Progress, Vector3};
use hybridmap_planes::{PlaneMap, PlanesConfig, PlanesError, ScanSet, pipeline};
use hybridmap_slam::{RangeScan, SlamConfig, SlamError, SlamResult, run_slam};
use hybridmap_topology::graph::TopologicalMap;
use hybridmap_topology::room_segmentation::RoomSegmentation;
use std::time::Instant;

/// Why the pipeline stopped.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The run has no scan stop.
    #[error("no scan stops; the hybrid map needs the 3D sweeps of at least one stop")]
    NoStops,
    /// Grid SLAM failed.
    #[error("grid SLAM: {0}")]
    Slam(#[from] SlamError),
    /// The SLAM path is empty, so the stops cannot be placed.
    #[error("the SLAM trajectory is empty")]
    EmptyTrajectory,
    /// The planes of one stop failed.
    #[error("planes of stop {stop}: {source}")]
    StopPlanes {
        /// The stop's index.
        stop: usize,
        /// The cause.
        source: PlanesError,
    },
    /// The planes of all stops together failed.
    #[error("planes of all stops: {0}")]
    MergedPlanes(PlanesError),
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
    /// What the caller should know: assumptions the pipeline made.
    pub warnings: Vec<String>,
    /// Wall time of each stage, seconds, in order.
    pub stage_s: Vec<(&'static str, f64)>,
}

/// Runs the whole pipeline on a loaded run.
pub fn run(
    input: RunInput,
    cfg: &MapConfig,
    progress: &dyn Progress,
) -> Result<HybridRun, PipelineError> {
    if input.stops.is_empty() {
        return Err(PipelineError::NoStops);
    }
    let mut laps = Laps::start();
    let mut warnings = Vec::new();

    let (slam, map_2d) = slam_of(&input.scans, &cfg.slam, progress)?;
    laps.lap("grid SLAM");

    let placed = place_stops(input.stops, &slam.trajectory, input.scanner_in_robot_m)
        .ok_or(PipelineError::EmptyTrajectory)?;
    laps.lap("stop poses");

    let stops = planes_of_stops(placed, &cfg.planes)?;
    laps.lap("planes per stop");
    let (merged_set, merged_planes) = merged_planes_of(&stops, &cfg.planes)?;
    laps.lap("planes merged");

    let (wall_views, walls) = walls_of(&stops, &cfg.walls);
    laps.lap("walls");

    // Table tops and shelves (their rooms come with the rooms); those in the band are
    // obstacles whole, beyond their sampled points.
    let floor_z_m = merged_planes.floor_height_m.unwrap_or_else(|| {
        warnings.push("no floor found in the merged stops: the floor is taken at z = 0".into());
        0.0
    });
    let mut places = places(
        &merged_planes,
        &merged_set.points,
        floor_z_m,
        &cfg.places,
        |_| None,
    );
    let hybrid = hybrid_grid_of(
        &map_2d,
        &stops,
        &wall_views,
        &places,
        &cfg.walls,
        &cfg.hybrid,
    );
    let map_hybrid = OccupancyMap {
        cells: hybrid.cells.clone(),
        ..map_2d.clone()
    };
    laps.lap("hybrid grid");

    let rooms = rooms_of(
        &map_2d,
        &hybrid,
        &map_hybrid,
        &walls,
        &slam.trajectory,
        &cfg.topology,
        &cfg.refine,
    );
    laps.lap("rooms and doors");

    for p in &mut places {
        p.room = room_near(&rooms.segmentation, &hybrid.frame, p.centroid, 1.0);
    }
    laps.lap("places");

    let RoomMaps {
        topology_2d,
        segmentation_2d,
        topology,
        segmentation,
        pushes,
    } = rooms;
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
        warnings,
        stage_s: laps.stage_s,
    })
}

/// Step 1: grid SLAM on the planar scans; its map also as a map_server map.
pub fn slam_of(
    scans: &[RangeScan],
    cfg: &SlamConfig,
    progress: &dyn Progress,
) -> Result<(SlamResult, OccupancyMap), PipelineError> {
    let slam = run_slam(scans, cfg, progress)?;
    let map_2d = occupancy_map(&slam.map, cfg.occupied_ratio);
    Ok((slam, map_2d))
}

/// Step 3: the planes of each stop, one stop after the other (each runs in parallel).
pub fn planes_of_stops(
    placed: Vec<PlacedStop>,
    cfg: &PlanesConfig,
) -> Result<Vec<Stop>, PipelineError> {
    placed
        .into_iter()
        .map(|stop| match pipeline(&stop.set, cfg) {
            Ok(planes) => Ok(stop.with_planes(planes)),
            Err(source) => Err(PipelineError::StopPlanes {
                stop: stop.index,
                source,
            }),
        })
        .collect()
}

/// Step 3, merged: all stops' points in one scan set, and its planes.
pub fn merged_planes_of(
    stops: &[Stop],
    cfg: &PlanesConfig,
) -> Result<(ScanSet, PlaneMap), PipelineError> {
    let mut merged_set = ScanSet {
        up: Some(Vector3::z()),
        ..ScanSet::default()
    };
    for s in stops {
        merged_set.push(&s.set.points, s.sensor);
    }
    let merged_planes = pipeline(&merged_set, cfg).map_err(PipelineError::MergedPlanes)?;
    Ok((merged_set, merged_planes))
}

/// Step 4: each stop's wall traces, and the walls fused over the stops.
pub fn walls_of(stops: &[Stop], cfg: &WallConfig) -> (Vec<WallSegment>, Vec<FusedWall>) {
    let wall_views: Vec<WallSegment> = stops
        .iter()
        .flat_map(|s| wall_segments(&s.planes, s.index, cfg))
        .collect();
    let walls = fuse_walls(&wall_views, cfg);
    (wall_views, walls)
}

/// Step 5: the hybrid grid over the planar grid `map_2d`: the stops' 3D points as obstacles
/// and wall cells, and the footprints of the places in the hybrid band filled.
pub fn hybrid_grid_of(
    map_2d: &OccupancyMap,
    stops: &[Stop],
    wall_views: &[WallSegment],
    places: &[Place],
    walls_cfg: &WallConfig,
    cfg: &HybridConfig,
) -> HybridGrid {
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
            wall_points(&s.planes, &views, walls_cfg)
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
    let footprints: Vec<&Footprint> = places
        .iter()
        .filter(|p| p.height_m >= cfg.band_m[0] && p.height_m < cfg.band_m[1])
        .map(|p| &p.footprint)
        .collect();
    hybrid_grid(frame, &map_2d.cells, &clouds, &footprints, cfg)
}

/// Wall time of each stage, in order.
struct Laps {
    clock: Instant,
    stage_s: Vec<(&'static str, f64)>,
}

impl Laps {
    fn start() -> Self {
        Laps {
            clock: Instant::now(),
            stage_s: Vec::new(),
        }
    }

    /// Ends the stage `name`, which started at the last lap.
    fn lap(&mut self, name: &'static str) {
        self.stage_s
            .push((name, self.clock.elapsed().as_secs_f64()));
        self.clock = Instant::now();
    }
}
