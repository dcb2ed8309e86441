//! Rooms and doors of the 2D and the hybrid maps, and the glue between them and the places:
//! the doorless rooms the robot never entered are dropped, and each place gets the room
//! nearest to it.

use crate::occupancy::free_space_of;
use hybridmap_formats::map_server::{OCCUPIED, OccupancyMap};
use hybridmap_fusion::walls::FusedWall;
use hybridmap_fusion::{GridFrame, HybridGrid, RefineConfig, refine_rectangles};
use hybridmap_geometry::{Point2, Pose2};
use hybridmap_topology::graph::{TopologicalMap, TopologyConfig, retain_rooms, topological_map};
use hybridmap_topology::room_segmentation::RoomSegmentation;

/// The rooms and doors of the planar grid alone and of the hybrid map.
pub struct RoomMaps {
    /// Rooms and doors of the planar grid alone.
    pub topology_2d: TopologicalMap,
    /// Its segmentation.
    pub segmentation_2d: RoomSegmentation,
    /// Rooms and doors of the planar grid with the 3D wall cells, rectangles refined by the
    /// 3D walls.
    pub topology: TopologicalMap,
    /// Its segmentation.
    pub segmentation: RoomSegmentation,
    /// Rectangle sides the 3D walls moved.
    pub pushes: usize,
}

/// Rooms and doors on the planar grid `map_2d` alone, and on it with the hybrid grid's wall
/// cells; the hybrid rooms' rectangle sides that stop at furniture are pushed out to the
/// 3D `walls` behind it. Doorless rooms that `trajectory` never entered are dropped from both.
pub fn rooms_of(
    map_2d: &OccupancyMap,
    hybrid: &HybridGrid,
    map_hybrid: &OccupancyMap,
    walls: &[FusedWall],
    trajectory: &[(f64, Pose2)],
    topology_cfg: &TopologyConfig,
    refine_cfg: &RefineConfig,
) -> RoomMaps {
    let frame = &hybrid.frame;
    let (mut topology_2d, mut segmentation_2d) =
        topological_map(&free_space_of(map_2d), topology_cfg);
    drop_unreached_rooms(&mut topology_2d, &mut segmentation_2d, frame, trajectory);
    // Rooms are bounded by walls, not furniture: they are found on the planar grid with
    // the 3D wall cells added; the hybrid grid's furniture only checks that a rectangle
    // side pushed out to a wall crosses furniture, not free space.
    let mut structure = map_2d.clone();
    for (cell, &wall) in structure.cells.iter_mut().zip(&hybrid.wall) {
        if wall {
            *cell = OCCUPIED;
        }
    }
    let (mut topology, mut segmentation) =
        topological_map(&free_space_of(&structure), topology_cfg);
    drop_unreached_rooms(&mut topology, &mut segmentation, frame, trajectory);
    let hybrid_space = free_space_of(map_hybrid);
    let mut rectangles: Vec<_> = topology.rooms.iter().map(|r| r.rectangle).collect();
    let pushes = refine_rectangles(&mut rectangles, walls, &hybrid_space, refine_cfg).len();
    for (room, r) in topology.rooms.iter_mut().zip(rectangles) {
        room.rectangle = r;
    }
    RoomMaps {
        topology_2d,
        segmentation_2d,
        topology,
        segmentation,
        pushes,
    }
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
pub fn room_near(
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
