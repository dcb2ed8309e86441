//! The rooms and doors of a simulated world's truth (`truth/world.json`), for scoring
//! topological maps.

use crate::plane_map::room_rectangle;
use crate::topology::{FoundDoor, FoundRoom, TrueDoor, TrueRoom};
use crate::truth::WorldTruth;
use hybridmap_geometry::{Point2, Polygon2};
use hybridmap_topology::graph::TopologicalMap;

/// The true rooms, each outlined by its free rectangle (between the faces of its walls) when
/// it has one, else by its polygon; and the true doors.
pub fn true_topology(world: &WorldTruth) -> (Vec<TrueRoom>, Vec<TrueDoor>) {
    let point = |p: [f64; 2]| Point2::new(p[0], p[1]);
    let rooms = world
        .rooms
        .iter()
        .map(|r| TrueRoom {
            id: r.id,
            name: r.name.clone(),
            polygon: match room_rectangle(world, r.id) {
                Some(rect) => rectangle_polygon(rect.center, rect.yaw, rect.width, rect.depth),
                None => Polygon2::new(r.polygon.iter().map(|&p| point(p)).collect()),
            },
        })
        .collect();
    let doors = world
        .doors
        .iter()
        .map(|d| TrueDoor {
            id: d.id,
            center: nalgebra::center(&point(d.segment[0]), &point(d.segment[1])),
            rooms: d.rooms,
        })
        .collect();
    (rooms, doors)
}

/// The rooms (by their rectangles) and doors of a topological map, for scoring.
pub fn found_topology(topology: &TopologicalMap) -> (Vec<FoundRoom>, Vec<FoundDoor>) {
    found(
        topology.rooms.iter().map(|r| (r.id, r.rectangle.polygon())),
        topology
            .doors
            .iter()
            .map(|d| (d.segment.midpoint(), d.rooms)),
    )
}

/// Rooms (id, rectangle) and doors (center, rooms) as the scores take them.
pub fn found(
    rooms: impl Iterator<Item = (u32, Polygon2)>,
    doors: impl Iterator<Item = (Point2, [u32; 2])>,
) -> (Vec<FoundRoom>, Vec<FoundDoor>) {
    (
        rooms
            .map(|(id, rectangle)| FoundRoom { id, rectangle })
            .collect(),
        doors
            .map(|(center, rooms)| FoundDoor { center, rooms })
            .collect(),
    )
}

/// The corners of a rectangle, counter-clockwise.
pub fn rectangle_polygon(center: [f64; 2], yaw: f64, width: f64, depth: f64) -> Polygon2 {
    let c = Point2::new(center[0], center[1]);
    let u = hybridmap_geometry::Vector2::new(yaw.cos(), yaw.sin()) * (0.5 * width);
    let v = hybridmap_geometry::Vector2::new(-yaw.sin(), yaw.cos()) * (0.5 * depth);
    Polygon2::new(vec![c - u - v, c + u - v, c + u + v, c - u + v])
}
