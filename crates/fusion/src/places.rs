//! Semantic places: the table tops and shelves of the 3D planes, where the robot can put
//! or find things.

use hybridmap_geometry::{Point2, Polygon2, convex_hull};
use hybridmap_planes::{PlaneLabel, PlaneMap};
use serde::Serialize;

/// What a place is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaceKind {
    /// A horizontal surface at table height.
    TableTop,
    /// Another horizontal surface between floor and ceiling.
    Shelf,
}

/// A place of interest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Place {
    /// What it is.
    pub kind: PlaceKind,
    /// Height of the surface above the floor, metres.
    pub height_m: f64,
    /// Its outline seen from above, map frame, counter-clockwise.
    pub outline: Polygon2,
    /// Area of the surface, square metres.
    pub area_m2: f64,
    /// The center of the outline, map frame.
    pub centroid: Point2,
    /// The plane it came from (an id of the planes it was taken from).
    pub plane: usize,
    /// The room it stands in, if known.
    pub room: Option<u32>,
}

/// The table tops and shelves of `planes` (map frame, z up) with their heights above
/// `floor_z_m`; `room_of` tells the room a point of the map lies in.
pub fn places(
    planes: &PlaneMap,
    floor_z_m: f64,
    room_of: impl Fn(Point2) -> Option<u32>,
) -> Vec<Place> {
    planes
        .planes
        .iter()
        .enumerate()
        .filter_map(|(id, p)| {
            let kind = match p.label {
                PlaneLabel::Table => PlaceKind::TableTop,
                PlaneLabel::Shelf => PlaceKind::Shelf,
                _ => return None,
            };
            let flat: Vec<Point2> = p.hull.iter().map(|v| Point2::new(v.x, v.y)).collect();
            let outline = Polygon2::new(convex_hull(&flat));
            let centroid = outline.centroid();
            Some(Place {
                kind,
                height_m: p.centroid.coords.dot(&planes.up) - floor_z_m,
                area_m2: p.area_m2,
                centroid,
                room: room_of(centroid),
                outline,
                plane: id,
            })
        })
        .collect()
}
