//! Planar surfaces: the ground truth a plane extractor is judged against.

use hybridmap_geometry::{Plane, Point3};
use serde::{Deserialize, Serialize};

/// What a planar surface is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceLabel {
    /// A room's floor.
    Floor,
    /// A room's ceiling.
    Ceiling,
    /// A main face of a wall.
    Wall,
    /// A horizontal work surface 0.6-1.1 m above the floor: table, desk, counter, sideboard top.
    Table,
    /// A shelf board.
    Shelf,
    /// A face of a cabinet, a fridge or the closed body of a piece of furniture.
    Cabinet,
    /// Anything else: legs, chairs, screens, door reveals, clutter.
    Other,
}

impl SurfaceLabel {
    /// The label as written in files.
    pub fn as_str(&self) -> &'static str {
        match self {
            SurfaceLabel::Floor => "floor",
            SurfaceLabel::Ceiling => "ceiling",
            SurfaceLabel::Wall => "wall",
            SurfaceLabel::Table => "table",
            SurfaceLabel::Shelf => "shelf",
            SurfaceLabel::Cabinet => "cabinet",
            SurfaceLabel::Other => "other",
        }
    }
}

/// One planar surface of the world: a planar polygon with an outward normal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    /// Id, unique in the world, equal to the index in [`crate::World::surfaces`].
    pub id: u32,
    /// The plane; its normal points out of the solid, into the free space it faces.
    pub plane: Plane,
    /// The outline, a simple polygon in 3D on the plane (counter-clockwise seen from the normal).
    pub polygon: Vec<Point3>,
    /// What it is.
    pub label: SurfaceLabel,
    /// Id of the room the surface faces, where it faces one.
    pub room: Option<u32>,
    /// Index of the furniture it belongs to, where it belongs to one.
    pub furniture: Option<usize>,
    /// Area, square metres.
    pub area_m2: f64,
}
