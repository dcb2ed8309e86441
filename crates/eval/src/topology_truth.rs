//! The rooms and doors of a simulated world's truth (`truth/world.json`), for scoring
//! topological maps.

use crate::plane_map::room_rectangle;
use crate::topology::{FoundDoor, FoundRoom, TrueDoor, TrueRoom};
use crate::truth::WorldTruth;
use hybridmap_geometry::{Point2, Polygon2};
use hybridmap_topology::graph::TopologicalMap;

/// The true rooms, each outlined by its free rectangle (between the faces of its walls) when
/// it is a rectangle, else by its polygon (an L-shaped corridor); and the true doors.
pub fn true_topology(world: &WorldTruth) -> (Vec<TrueRoom>, Vec<TrueDoor>) {
    let point = |p: [f64; 2]| Point2::new(p[0], p[1]);
    let rooms = world
        .rooms
        .iter()
        .map(|r| {
            let outline = Polygon2::new(r.polygon.iter().map(|&p| point(p)).collect());
            let rectangle = is_rectangle(&outline)
                .then(|| room_rectangle(world, r.id))
                .flatten();
            TrueRoom {
                id: r.id,
                name: r.name.clone(),
                polygon: match rectangle {
                    Some(rect) => rectangle_polygon(rect.center, rect.yaw, rect.width, rect.depth),
                    None => outline,
                },
            }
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

/// The rooms (by their rectangles, or their outlines where they are not rectangular) and
/// doors of a topological map, for scoring.
pub fn found_topology(topology: &TopologicalMap) -> (Vec<FoundRoom>, Vec<FoundDoor>) {
    found(
        topology.rooms.iter().map(|r| {
            let model = if r.is_rectangular {
                r.rectangle.polygon()
            } else {
                r.polygon.clone()
            };
            (r.id, model)
        }),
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

/// Whether a polygon is a rectangle: it fills its bounding rectangle along its longest
/// edge to 1 % (collinear vertices along a side allowed, an L or a notch not).
fn is_rectangle(polygon: &Polygon2) -> bool {
    let v = &polygon.vertices;
    let n = v.len();
    let Some(longest) = (0..n)
        .map(|i| v[(i + 1) % n] - v[i])
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
    else {
        return false;
    };
    let u = longest.normalize();
    let w = hybridmap_geometry::Vector2::new(-u.y, u.x);
    let span = |axis: hybridmap_geometry::Vector2| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let t = p.coords.dot(&axis);
                (lo.min(t), hi.max(t))
            });
        hi - lo
    };
    let box_area = span(u) * span(w);
    box_area > 0.0 && polygon.area() >= 0.99 * box_area
}

/// The corners of a rectangle, counter-clockwise.
pub fn rectangle_polygon(center: [f64; 2], yaw: f64, width: f64, depth: f64) -> Polygon2 {
    let c = Point2::new(center[0], center[1]);
    let u = hybridmap_geometry::Vector2::new(yaw.cos(), yaw.sin()) * (0.5 * width);
    let v = hybridmap_geometry::Vector2::new(-yaw.sin(), yaw.cos()) * (0.5 * depth);
    Polygon2::new(vec![c - u - v, c + u - v, c + u + v, c - u + v])
}
