//! The topological map: rooms are the nodes, doors the edges.

use crate::free_space::FreeSpace;
use crate::room_segmentation::{RoomSegmentation, SegmentationConfig, segment_rooms};
use crate::room_shape::{RoomRectangle, ShapeConfig, room_shapes};
use hybridmap_geometry::{Point2, Polygon2, Segment2};
use serde::{Deserialize, Serialize};

/// A node of the graph.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    /// Id, from 1; the room's label in the segmentation.
    pub id: u32,
    /// Outline, world coordinates, counter-clockwise.
    pub polygon: Polygon2,
    /// The least-area rectangle around the room.
    pub rectangle: RoomRectangle,
    /// Whether the room is rectangular: the rectangle is its model, else the polygon.
    pub is_rectangular: bool,
    /// Free area, m².
    pub area_m2: f64,
    /// Centroid of the free area.
    pub centroid: Point2,
}

/// An edge of the graph.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    /// Index in [`TopologicalMap::doors`].
    pub id: usize,
    /// The two rooms it joins, lower id first.
    pub rooms: [u32; 2],
    /// Across the doorway, world coordinates.
    pub segment: Segment2,
    /// Free width, metres.
    pub width_m: f64,
}

/// Rooms and doors.
#[derive(Debug, Clone, PartialEq)]
pub struct TopologicalMap {
    /// The rooms, by id (`rooms[k].id == k + 1`).
    pub rooms: Vec<Room>,
    /// The doors.
    pub doors: Vec<Door>,
}

impl TopologicalMap {
    /// The rooms a room shares a door with.
    pub fn neighbours(&self, room: u32) -> impl Iterator<Item = u32> + '_ {
        self.doors.iter().filter_map(move |d| {
            if d.rooms[0] == room {
                Some(d.rooms[1])
            } else if d.rooms[1] == room {
                Some(d.rooms[0])
            } else {
                None
            }
        })
    }
}

/// Parameters of the whole topological mapping of a grid.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TopologyConfig {
    /// Room segmentation.
    pub segmentation: SegmentationConfig,
    /// Room shapes.
    pub shape: ShapeConfig,
}

/// The topological map of a grid's free space, with the segmentation it comes from.
pub fn topological_map(
    space: &FreeSpace,
    config: &TopologyConfig,
) -> (TopologicalMap, RoomSegmentation) {
    let segmentation = segment_rooms(space, &config.segmentation);
    let map = graph_of(space, &segmentation, &config.shape);
    (map, segmentation)
}

/// The graph of a segmentation: a node per room with its shape, an edge per door.
pub fn graph_of(
    space: &FreeSpace,
    segmentation: &RoomSegmentation,
    config: &ShapeConfig,
) -> TopologicalMap {
    let rooms = room_shapes(space, &segmentation.labels, config)
        .into_iter()
        .map(|s| Room {
            id: s.id,
            polygon: s.outline,
            rectangle: s.rectangle,
            is_rectangular: s.is_rectangular,
            area_m2: s.area_m2,
            centroid: s.centroid,
        })
        .collect();
    let doors = segmentation
        .doors
        .iter()
        .enumerate()
        .map(|(id, d)| Door {
            id,
            rooms: d.rooms,
            segment: d.segment,
            width_m: d.width_m,
        })
        .collect();
    TopologicalMap { rooms, doors }
}

/// Keeps the rooms for which `keep` holds, in both the graph and its segmentation (whose
/// dropped rooms' cells become 0), renumbering the rest from 1 in order and dropping the
/// doors of dropped rooms.
pub fn retain_rooms(
    map: &mut TopologicalMap,
    segmentation: &mut RoomSegmentation,
    keep: impl Fn(&Room) -> bool,
) {
    let mut new_id = vec![0u32; map.rooms.len() + 1];
    let mut next = 0;
    for r in &map.rooms {
        if keep(r) {
            next += 1;
            new_id[r.id as usize] = next;
        }
    }
    let renumber = |id: u32| new_id.get(id as usize).copied().unwrap_or(0);
    map.rooms.retain(|r| renumber(r.id) != 0);
    for r in &mut map.rooms {
        r.id = renumber(r.id);
    }
    let both = |rooms: [u32; 2]| {
        let (a, b) = (renumber(rooms[0]), renumber(rooms[1]));
        (a != 0 && b != 0).then(|| [a.min(b), a.max(b)])
    };
    map.doors.retain(|d| both(d.rooms).is_some());
    for (k, d) in map.doors.iter_mut().enumerate() {
        d.id = k;
        d.rooms = both(d.rooms).unwrap_or(d.rooms);
    }
    for l in &mut segmentation.labels {
        *l = renumber(*l);
    }
    segmentation.rooms.retain(|r| renumber(r.id) != 0);
    for r in &mut segmentation.rooms {
        r.id = renumber(r.id);
    }
    segmentation.doors.retain(|d| both(d.rooms).is_some());
    for d in &mut segmentation.doors {
        d.rooms = both(d.rooms).unwrap_or(d.rooms);
    }
}

#[cfg(test)]
mod retain_tests {
    use super::*;
    use crate::free_space::FreeSpace;
    use hybridmap_geometry::Pose2;

    #[test]
    fn dropping_a_room_renumbers_the_rest_and_their_doors() {
        // Three rooms in a row joined by doors, 0.1 m cells: 1 | 2 | 3.
        let (w, h) = (62, 20);
        let cells: Vec<i8> = (0..w * h)
            .map(|i| {
                let (c, r) = (i % w, i / w);
                let wall = (c == 20 || c == 41) && !(6..14).contains(&r);
                if wall || c == 0 || c == w - 1 || r == 0 || r == h - 1 {
                    100
                } else {
                    0
                }
            })
            .collect();
        let space = FreeSpace::from_occupancy(w, h, 0.1, Pose2::IDENTITY, &cells);
        let (mut map, mut seg) = topological_map(&space, &TopologyConfig::default());
        assert_eq!((map.rooms.len(), map.doors.len()), (3, 2), "{map:?}");
        let middle = map
            .rooms
            .iter()
            .find(|r| (r.centroid.x - 3.1).abs() < 0.5)
            .map(|r| r.id)
            .expect("the middle room");
        retain_rooms(&mut map, &mut seg, |r| r.id != middle);
        assert_eq!(map.rooms.len(), 2);
        assert!(map.doors.is_empty() && seg.doors.is_empty());
        let ids: Vec<u32> = map.rooms.iter().map(|r| r.id).collect();
        assert_eq!(ids, vec![1, 2]);
        let mut labels: Vec<u32> = seg.labels.clone();
        labels.sort_unstable();
        labels.dedup();
        assert_eq!(labels, vec![0, 1, 2]);
        assert_eq!(
            seg.labels[10 * w + 31],
            0,
            "the middle room's cells are no room"
        );
    }
}
