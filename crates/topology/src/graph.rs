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
