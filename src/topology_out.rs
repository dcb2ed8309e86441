//! The topological map's files: the input map, `rooms.png` (and its colour preview),
//! `topology.json` and `topology.svg`.

use anyhow::Result;
use hybridmap_eval::topology_truth::{found, rectangle_polygon};
use hybridmap_eval::{FoundDoor, FoundRoom};
use hybridmap_formats::FormatError;
use hybridmap_formats::label_image::{label_png, label_preview_png};
use hybridmap_formats::map_server::{
    MAX_RESOLUTION_M, MIN_RESOLUTION_M, OccupancyMap, read_grayscale, read_map,
};
use hybridmap_formats::write_bytes_atomically;
use hybridmap_geometry::Point2;
use hybridmap_render::room_colour;
use hybridmap_topology::graph::TopologicalMap;
use hybridmap_topology::room_segmentation::RoomSegmentation;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Reads the map to segment: a map_server YAML (with its image), or an image (PNG, PGM)
/// taken as a floor plan at `resolution_m` (0 = occupied, at least 250 = free, otherwise
/// unknown).
pub fn read_input_map(path: &Path, resolution_m: Option<f64>) -> Result<OccupancyMap> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if let Some(r) = resolution_m
        && !(MIN_RESOLUTION_M..=MAX_RESOLUTION_M).contains(&r)
    {
        anyhow::bail!(
            "{}: resolution {r} is not a cell size from {MIN_RESOLUTION_M} to {MAX_RESOLUTION_M} m",
            path.display()
        );
    }
    if ext == "yaml" || ext == "yml" {
        let mut map = read_map(path)?;
        if let Some(r) = resolution_m {
            map.resolution_m = r;
        }
        return Ok(map);
    }
    let resolution_m = resolution_m.unwrap_or(0.05);
    let (w, h, pixels) = read_grayscale(path)?;
    Ok(OccupancyMap::from_floor_plan(w, h, &pixels, resolution_m))
}

/// Writes the room labels as a 16-bit PNG the size of the map, top row first, and its
/// colour preview ([`ROOMS_PREVIEW`]) beside it.
pub fn write_rooms_png(path: &Path, segmentation: &RoomSegmentation) -> Result<(), FormatError> {
    write_bytes_atomically(path, &rooms_png(path, segmentation)?)?;
    let preview = path.with_file_name(ROOMS_PREVIEW);
    write_bytes_atomically(&preview, &rooms_preview_png(&preview, segmentation)?)
}

/// The bytes [`write_rooms_png`] writes to `path` (which errors name).
pub fn rooms_png(path: &Path, segmentation: &RoomSegmentation) -> Result<Vec<u8>, FormatError> {
    let (w, h) = (segmentation.width, segmentation.height);
    label_png(path, w, h, &labels_top_first(segmentation))
}

/// The file name of the colour picture of the rooms written beside `rooms.png`.
pub const ROOMS_PREVIEW: &str = "rooms_preview.png";

/// The colour of cells of no room in [`rooms_preview_png`].
const NO_ROOM_COLOUR: [u8; 3] = [48, 48, 48];

/// The bytes of `rooms_preview.png`: each room in its colour (the colours of
/// `topology.svg` and the report), cells of no room dark grey.
pub fn rooms_preview_png(
    path: &Path,
    segmentation: &RoomSegmentation,
) -> Result<Vec<u8>, FormatError> {
    let (w, h) = (segmentation.width, segmentation.height);
    label_preview_png(path, w, h, &labels_top_first(segmentation), |id| {
        if id == 0 {
            NO_ROOM_COLOUR
        } else {
            let (r, g, b) = room_colour(id);
            [r, g, b]
        }
    })
}

/// The labels of a segmentation in image order, top row first.
fn labels_top_first(segmentation: &RoomSegmentation) -> Vec<u32> {
    let (w, h) = (segmentation.width, segmentation.height);
    let mut top_first = vec![0u32; w * h];
    for row in 0..h {
        let image_row = h - 1 - row;
        top_first[image_row * w..(image_row + 1) * w]
            .copy_from_slice(&segmentation.labels[row * w..(row + 1) * w]);
    }
    top_first
}

/// The map a `topology.json` was made on.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MapJson {
    /// Cell size, metres.
    pub resolution: f64,
    /// map_server origin: x, y, yaw of the lower-left cell's corner.
    pub origin: [f64; 3],
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

/// A room's rectangle in `topology.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RectangleJson {
    /// Center, metres.
    pub center: [f64; 2],
    /// Direction of the `width` side, radians.
    pub yaw: f64,
    /// Side along `yaw`, metres.
    pub width: f64,
    /// Side across `yaw`, metres.
    pub depth: f64,
}

impl RectangleJson {
    /// The rectangle's corners, counter-clockwise.
    pub fn polygon(&self) -> hybridmap_geometry::Polygon2 {
        rectangle_polygon(self.center, self.yaw, self.width, self.depth)
    }
}

/// A room (node) in `topology.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RoomJson {
    /// Room id, as in `rooms.png`.
    pub id: u32,
    /// Outline, metres.
    pub polygon: Vec<[f64; 2]>,
    /// Fitted rectangle.
    pub rectangle: RectangleJson,
    /// Whether the rectangle is the room's model (else its polygon is).
    pub rectangular: bool,
    /// Free area, square metres.
    pub area_m2: f64,
    /// Centroid of the free cells, metres.
    pub centroid: [f64; 2],
}

/// A door (edge) in `topology.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DoorJson {
    /// Door id.
    pub id: usize,
    /// The two rooms it joins, smaller id first.
    pub rooms: [u32; 2],
    /// Across the doorway, metres.
    pub segment: [[f64; 2]; 2],
    /// Clear width, metres.
    pub width_m: f64,
}

/// What `topology.json` holds, as read back.
#[derive(Debug, Clone, Deserialize)]
pub struct TopologyFile {
    /// The map the rooms were found on.
    pub map: MapJson,
    /// The rooms.
    pub rooms: Vec<RoomJson>,
    /// The doors.
    pub doors: Vec<DoorJson>,
}

/// Reads a `topology.json`.
pub fn read_topology_json(path: &Path) -> Result<TopologyFile> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

#[derive(Serialize)]
struct TopologyJson<'a> {
    map: MapJson,
    rooms: Vec<RoomJson>,
    doors: Vec<DoorJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    extra: Option<&'a serde_json::Value>,
}

/// The rooms (by their rectangles) and doors of a `topology.json` as read back, for scoring.
pub fn found_in_file(file: &TopologyFile) -> (Vec<FoundRoom>, Vec<FoundDoor>) {
    let point = |p: [f64; 2]| Point2::new(p[0], p[1]);
    found(
        file.rooms.iter().map(|r| (r.id, r.rectangle.polygon())),
        file.doors.iter().map(|d| {
            (
                nalgebra::center(&point(d.segment[0]), &point(d.segment[1])),
                d.rooms,
            )
        }),
    )
}

fn xy(p: Point2) -> [f64; 2] {
    [round_mm(p.x), round_mm(p.y)]
}

fn round_mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// The topology as JSON, in map (world) coordinates; `extra` fields, if any, are added
/// under `"extra"`.
pub fn topology_json(
    map: &OccupancyMap,
    topo: &TopologicalMap,
    extra: Option<&serde_json::Value>,
) -> serde_json::Value {
    let json = TopologyJson {
        map: MapJson {
            resolution: map.resolution_m,
            origin: [map.origin.x, map.origin.y, map.origin.theta],
            width: map.width,
            height: map.height,
        },
        rooms: topo
            .rooms
            .iter()
            .map(|r| RoomJson {
                id: r.id,
                polygon: r.polygon.vertices.iter().map(|&p| xy(p)).collect(),
                rectangle: RectangleJson {
                    center: xy(r.rectangle.center),
                    yaw: r.rectangle.yaw,
                    width: round_mm(r.rectangle.width),
                    depth: round_mm(r.rectangle.depth),
                },
                rectangular: r.is_rectangular,
                area_m2: (r.area_m2 * 1000.0).round() / 1000.0,
                centroid: xy(r.centroid),
            })
            .collect(),
        doors: topo
            .doors
            .iter()
            .map(|d| DoorJson {
                id: d.id,
                rooms: d.rooms,
                segment: [xy(d.segment.a), xy(d.segment.b)],
                width_m: round_mm(d.width_m),
            })
            .collect(),
        extra,
    };
    serde_json::to_value(json).unwrap_or(serde_json::Value::Null)
}

/// Writes a text file atomically.
pub fn write_text(path: &Path, text: &str) -> Result<(), FormatError> {
    write_bytes_atomically(path, text.as_bytes())
}

/// The topological map read back from a `topology.json`.
pub fn topology_of_file(file: &TopologyFile) -> TopologicalMap {
    use hybridmap_geometry::{Polygon2, Segment2};
    use hybridmap_topology::graph::{Door, Room};
    use hybridmap_topology::room_shape::RoomRectangle;
    let point = |p: [f64; 2]| Point2::new(p[0], p[1]);
    TopologicalMap {
        rooms: file
            .rooms
            .iter()
            .map(|r| Room {
                id: r.id,
                polygon: Polygon2::new(r.polygon.iter().map(|&p| point(p)).collect()),
                rectangle: RoomRectangle {
                    center: point(r.rectangle.center),
                    yaw: r.rectangle.yaw,
                    width: r.rectangle.width,
                    depth: r.rectangle.depth,
                },
                is_rectangular: r.rectangular,
                area_m2: r.area_m2,
                centroid: point(r.centroid),
            })
            .collect(),
        doors: file
            .doors
            .iter()
            .map(|d| Door {
                id: d.id,
                rooms: d.rooms,
                segment: Segment2::new(point(d.segment[0]), point(d.segment[1])),
                width_m: d.width_m,
            })
            .collect(),
    }
}

/// The topology as a nav2 Route Server graph (GeoJSON, as `nav2_route`'s GeoJSON graph
/// loader reads it): a node at each room's center (its goal point) and at each door's
/// middle, and an edge each way between a room and each of its doors, `cost` the travel
/// distance on the grid, with the door's width and the room as metadata. Node ids are the
/// room ids, then 1000 + the door index; edge ids follow from 100000.
pub fn route_graph_geojson(
    topo: &TopologicalMap,
    room_centers: &[(u32, Point2)],
    edges: &[(u32, usize, f64)],
) -> serde_json::Value {
    use serde_json::json;
    let mut features = Vec::new();
    for &(id, c) in room_centers {
        features.push(json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": xy(c)},
            "properties": {"id": id, "frame": "map", "metadata": {"kind": "room", "room": id}},
        }));
    }
    for (k, d) in topo.doors.iter().enumerate() {
        features.push(json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": xy(d.segment.midpoint())},
            "properties": {
                "id": 1000 + k,
                "frame": "map",
                "metadata": {"kind": "door", "door": k, "rooms": d.rooms, "width_m": round_mm(d.width_m)},
            },
        }));
    }
    let mut next = 100_000;
    for &(room, door, cost) in edges {
        let Some(&(_, c)) = room_centers.iter().find(|(id, _)| *id == room) else {
            continue;
        };
        let d = &topo.doors[door];
        for (start, end, a, b) in [
            (u64::from(room), 1000 + door as u64, c, d.segment.midpoint()),
            (1000 + door as u64, u64::from(room), d.segment.midpoint(), c),
        ] {
            features.push(json!({
                "type": "Feature",
                "geometry": {"type": "MultiLineString", "coordinates": [[xy(a), xy(b)]]},
                "properties": {
                    "id": next,
                    "startid": start,
                    "endid": end,
                    "cost": round_mm(cost),
                    "overridable": true,
                    "metadata": {"length_m": round_mm(cost), "door_width_m": round_mm(d.width_m), "room": room, "door": door},
                },
            }));
            next += 1;
        }
    }
    json!({
        "type": "FeatureCollection",
        "name": "graph",
        "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::3857"}},
        "features": features,
    })
}
