//! Rooms and doors of the 2D and the hybrid maps, and the glue between them and the places:
//! the doorless rooms the robot never entered are dropped, every door of the 2D map is kept
//! in the hybrid one, and each place gets the room nearest to it.

use crate::occupancy::free_space_of;
use hybridmap_formats::map_server::{OCCUPIED, OccupancyMap};
use hybridmap_fusion::walls::FusedWall;
use hybridmap_fusion::{GridFrame, HybridGrid, RefineConfig, refine_rectangles};
use hybridmap_geometry::{Point2, Pose2, Segment2, Vector2};
use hybridmap_topology::graph::{
    Door, TopologicalMap, TopologyConfig, retain_rooms, topological_map,
};
use hybridmap_topology::room_segmentation::{DoorPassage, RoomSegmentation};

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
    let doorways = doorways_in_walls(&topology_2d, &structure, &hybrid.wall, frame);
    let (mut topology, segmentation) =
        topology_keeping_doors(&mut structure, &doorways, frame, trajectory, topology_cfg);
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

/// The rooms and doors of `structure` (unreached doorless rooms dropped) with every door of
/// `keep` kept: where `structure` merged a door's two rooms into one, its doorway is closed
/// in `structure` and the rooms are found again; a door the segmentation did not find
/// between two rooms is added.
fn topology_keeping_doors(
    structure: &mut OccupancyMap,
    keep: &[Door],
    frame: &GridFrame,
    trajectory: &[(f64, Pose2)],
    topology_cfg: &TopologyConfig,
) -> (TopologicalMap, RoomSegmentation) {
    let (mut topology, mut segmentation) = topological_map(&free_space_of(structure), topology_cfg);
    drop_unreached_rooms(&mut topology, &mut segmentation, frame, trajectory);
    let lost = lost_doors(keep, &topology, &segmentation, frame);
    if lost.iter().any(|(_, sides)| sides.is_none()) {
        for (door, _) in &lost {
            let reach = topology_cfg.segmentation.door_max_width_m;
            close_doorway(structure, frame, &door.segment, reach);
        }
        (topology, segmentation) = topological_map(&free_space_of(structure), topology_cfg);
        drop_unreached_rooms(&mut topology, &mut segmentation, frame, trajectory);
    }
    for (door, sides) in lost_doors(keep, &topology, &segmentation, frame) {
        if let Some(rooms) = sides {
            add_door(&mut topology, &mut segmentation, frame, door, rooms);
        }
    }
    (topology, segmentation)
}

/// A door's jamb is a wall when a wall cell lies this near its segment's end, metres.
const JAMB_M: f64 = 0.15;

/// A doorway is a gap in a wall: beyond each end of its segment the wall goes on along it,
/// not free (most of it occupied) for at least this long, metres. A cut across a corridor, from one wall to the
/// one facing it, is no doorway: beyond its ends lie the walls' thickness and the rooms
/// behind them.
const WALL_BEYOND_JAMB_M: f64 = 0.25;

/// The doors of `topology` (found on `map`) that are gaps in walls: both jambs near `wall`
/// cells, and the wall going on in line beyond both in `map`. A passage between two pieces
/// of furniture, or across a corridor, that the planar grid took for a door is none.
fn doorways_in_walls(
    topology: &TopologicalMap,
    map: &OccupancyMap,
    wall: &[bool],
    frame: &GridFrame,
) -> Vec<Door> {
    let reach = (JAMB_M / frame.resolution_m).ceil() as i64;
    let near_wall = |p: Point2| {
        let (c, r) = frame.to_grid(p);
        let (c, r) = (c.floor() as i64, r.floor() as i64);
        (-reach..=reach).any(|dr| {
            (-reach..=reach).any(|dc| {
                let (x, y) = (c + dc, r + dr);
                x >= 0
                    && y >= 0
                    && (x as usize) < frame.width
                    && (y as usize) < frame.height
                    && wall[y as usize * frame.width + x as usize]
            })
        })
    };
    let in_line = |end: Point2, outwards: Vector2| {
        let step = 0.5 * frame.resolution_m;
        let steps = (WALL_BEYOND_JAMB_M / step).ceil() as usize;
        let across = Vector2::new(-outwards.y, outwards.x) * frame.resolution_m;
        // From a cell beyond the end (the end is a blocked cell's center, to rounding), on
        // the line or a cell beside it (a segment between two blocked cells may slant):
        // nothing free, and most of it occupied (a thin wall's middle may be unknown).
        let cells: Vec<Option<i8>> = (2..=steps + 2)
            .map(|k| {
                let p = end + outwards * (step * k as f64);
                [p, p + across, p - across]
                    .into_iter()
                    .filter_map(|q| frame.index_of(q).map(|i| map.cells[i]))
                    .max_by_key(|&v| (v == OCCUPIED, !(0..20).contains(&v)))
            })
            .collect();
        let occupied = cells.iter().filter(|c| **c == Some(OCCUPIED)).count();
        cells
            .iter()
            .all(|c| c.is_some_and(|v| !(0..20).contains(&v)))
            && 2 * occupied >= cells.len()
    };
    topology
        .doors
        .iter()
        .filter(|d| {
            let along = d.segment.direction();
            near_wall(d.segment.a)
                && near_wall(d.segment.b)
                && in_line(d.segment.a, -along)
                && in_line(d.segment.b, along)
        })
        .cloned()
        .collect()
}

/// A door of one map and one of another are the same doorway when their middles lie this
/// near, metres.
const SAME_DOOR_M: f64 = 0.5;

/// The doors of `keep` that `topology` has no door near, each with the two rooms of
/// `segmentation` on its two sides (`None` where both sides lie in one room, or a side in
/// none).
fn lost_doors(
    keep: &[Door],
    topology: &TopologicalMap,
    segmentation: &RoomSegmentation,
    frame: &GridFrame,
) -> Vec<(Door, Option<[u32; 2]>)> {
    keep.iter()
        .filter(|d| {
            !topology
                .doors
                .iter()
                .any(|h| (h.segment.midpoint() - d.segment.midpoint()).norm() <= SAME_DOOR_M)
        })
        .map(|d| {
            let along = d.segment.direction();
            let normal = Vector2::new(-along.y, along.x);
            // The first labelled cell on each side, up to half a metre out.
            let side = |sign: f64| {
                (1..=10).find_map(|k| {
                    let p = d.segment.midpoint() + normal * (sign * 0.05 * k as f64);
                    let label = frame.index_of(p).map_or(0, |i| segmentation.labels[i]);
                    (label != 0).then_some(label)
                })
            };
            let sides = match (side(1.0), side(-1.0)) {
                (Some(a), Some(b)) if a != b => Some([a.min(b), a.max(b)]),
                _ => None,
            };
            (d.clone(), sides)
        })
        .collect()
}

/// Occupies the cells of `grid` along a doorway's line, from its middle out both ways to
/// the first occupied cell (the jambs), if both lie within `max_reach_m`.
fn close_doorway(grid: &mut OccupancyMap, frame: &GridFrame, segment: &Segment2, max_reach_m: f64) {
    let along = segment.direction();
    let step = 0.5 * frame.resolution_m;
    let steps = (max_reach_m / step).ceil() as usize;
    let mut line = Vec::new();
    for sign in [1.0, -1.0] {
        let mut jamb = false;
        for k in 0..=steps {
            let Some(i) = frame.index_of(segment.midpoint() + along * (sign * step * k as f64))
            else {
                break;
            };
            if grid.cells[i] == OCCUPIED {
                jamb = true;
                break;
            }
            line.push(i);
        }
        if !jamb {
            return;
        }
    }
    for i in line {
        grid.cells[i] = OCCUPIED;
    }
}

/// Adds `door` between the rooms `rooms` to the graph and the segmentation.
fn add_door(
    topology: &mut TopologicalMap,
    segmentation: &mut RoomSegmentation,
    frame: &GridFrame,
    door: Door,
    rooms: [u32; 2],
) {
    let cell = frame.index_of(door.segment.midpoint()).unwrap_or(0);
    segmentation.doors.push(DoorPassage {
        rooms,
        cell,
        segment: door.segment,
        width_m: door.width_m,
    });
    topology.doors.push(Door {
        id: topology.doors.len(),
        rooms,
        ..door
    });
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

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_formats::map_server::FREE;

    /// Two 4 x 4 m rooms side by side (x from 0 to 8.2 m, a 0.2 m wall at x = 4), joined
    /// by an opening `opening_m` wide in the middle of the wall, on 5 cm cells.
    fn two_rooms(opening_m: f64) -> OccupancyMap {
        let res = 0.05;
        let (w, h) = (180, 100);
        let mut cells = vec![FREE; w * h];
        for r in 0..h {
            for c in 0..w {
                let (x, y) = ((c as f64 + 0.5) * res - 0.4, (r as f64 + 0.5) * res - 0.4);
                let outer = !(0.0..8.2).contains(&x) || !(0.0..4.0).contains(&y);
                let wall = (4.0..4.2).contains(&x) && ((y - 2.0).abs() > opening_m / 2.0);
                if outer || wall {
                    cells[r * w + c] = OCCUPIED;
                }
            }
        }
        OccupancyMap {
            width: w,
            height: h,
            resolution_m: res,
            origin: Pose2::new(-0.4, -0.4, 0.0),
            cells,
        }
    }

    fn frame_of(map: &OccupancyMap) -> GridFrame {
        GridFrame {
            width: map.width,
            height: map.height,
            resolution_m: map.resolution_m,
            origin: map.origin,
        }
    }

    #[test]
    fn a_door_of_the_2d_map_is_never_lost() {
        let cfg = TopologyConfig::default();
        let path = [
            (0.0, Pose2::new(2.0, 2.0, 0.0)),
            (1.0, Pose2::new(6.0, 2.0, 0.0)),
        ];
        // The 2D map has a 1 m door; the other map an opening too wide for a door.
        let map_2d = two_rooms(1.0);
        let frame = frame_of(&map_2d);
        let (topology_2d, _) = topological_map(&free_space_of(&map_2d), &cfg);
        assert_eq!((topology_2d.rooms.len(), topology_2d.doors.len()), (2, 1));
        // The 3D wall cells stand where the 2D map has its walls.
        let wall: Vec<bool> = map_2d.cells.iter().map(|&c| c == OCCUPIED).collect();
        let doorways = doorways_in_walls(&topology_2d, &map_2d, &wall, &frame);
        assert_eq!(doorways.len(), 1);
        let mut wide = two_rooms(3.0);
        let (merged, _) = topological_map(&free_space_of(&wide), &cfg);
        assert_eq!(merged.rooms.len(), 1, "the wide opening joins the rooms");
        let (topology, segmentation) =
            topology_keeping_doors(&mut wide, &doorways, &frame, &path, &cfg);
        assert_eq!((topology.rooms.len(), topology.doors.len()), (2, 1));
        assert_eq!(segmentation.doors.len(), 1);
        let door = &topology.doors[0];
        assert!((door.segment.midpoint() - topology_2d.doors[0].segment.midpoint()).norm() < 0.1);
        assert_eq!(door.rooms, [1, 2]);
        // A map that has the door already is left as it is.
        let mut same = two_rooms(1.0);
        let (kept, _) = topology_keeping_doors(&mut same, &doorways, &frame, &path, &cfg);
        assert_eq!(kept, topology_2d);
        // Jambs that are no 3D walls make no doorway to keep.
        let no_walls = vec![false; wall.len()];
        assert!(doorways_in_walls(&topology_2d, &map_2d, &no_walls, &frame).is_empty());
    }

    #[test]
    fn a_cut_across_a_corridor_is_no_doorway() {
        // A corridor 1.8 m wide (y from 0 to 1.8) between two 0.12 m walls, rooms behind;
        // a "door" across it from wall to wall.
        let res = 0.05;
        let (w, h) = (120, 100);
        let mut cells = vec![FREE; w * h];
        for r in 0..h {
            let y = (r as f64 + 0.5) * res - 1.0;
            if (-0.12..0.0).contains(&y) || (1.8..1.92).contains(&y) {
                cells[r * w..(r + 1) * w].fill(OCCUPIED);
            }
        }
        let map = OccupancyMap {
            width: w,
            height: h,
            resolution_m: res,
            origin: Pose2::new(0.0, -1.0, 0.0),
            cells,
        };
        let frame = frame_of(&map);
        let wall: Vec<bool> = map.cells.iter().map(|&c| c == OCCUPIED).collect();
        let across = Door {
            id: 0,
            rooms: [1, 2],
            segment: Segment2::new(Point2::new(3.0, -0.025), Point2::new(3.0, 1.825)),
            width_m: 1.8,
        };
        let topology = TopologicalMap {
            rooms: Vec::new(),
            doors: vec![across],
        };
        assert!(doorways_in_walls(&topology, &map, &wall, &frame).is_empty());
    }
}
