//! `truth/world.json`: the ground truth of a world, for evaluation by any tool.

use hybridmap_geometry::Pose2;
use hybridmap_world::{Surface, World};
use serde::{Deserialize, Serialize};

/// The whole truth of a world.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WorldTruth {
    /// The world's name.
    pub world: String,
    /// A note on frames and units.
    pub frame: String,
    /// Lowest floor, metres.
    pub floor_z_m: f64,
    /// Highest ceiling, metres.
    pub ceiling_z_m: f64,
    /// Rooms.
    pub rooms: Vec<RoomTruth>,
    /// Doors and openings.
    pub doors: Vec<DoorTruth>,
    /// Planar surfaces; `surfaces[i].id == i`, the ids the per-point labels use.
    pub surfaces: Vec<Surface>,
    /// Furniture, with the surfaces that make it.
    pub furniture: Vec<FurnitureTruth>,
}

/// A room.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RoomTruth {
    /// Id, from 1.
    pub id: u32,
    /// Name.
    pub name: String,
    /// Kind (office, hallway, lab...).
    pub kind: String,
    /// Outline on the walls' center lines, `[x, y]`.
    pub polygon: Vec<[f64; 2]>,
    /// Area inside the outline, square metres.
    pub area_m2: f64,
    /// Floor height, metres.
    pub floor_z_m: f64,
    /// Ceiling height, metres.
    pub ceiling_z_m: f64,
}

/// A door or opening.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DoorTruth {
    /// Id, from 1.
    pub id: u32,
    /// The clear gap on the wall's center line, `[[x, y], [x, y]]`.
    pub segment: [[f64; 2]; 2],
    /// Clear width, metres.
    pub width_m: f64,
    /// Clear height, metres.
    pub height_m: f64,
    /// `door` or `opening`.
    pub kind: String,
    /// The two rooms it joins.
    pub rooms: [u32; 2],
}

/// A piece of furniture.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FurnitureTruth {
    /// Index in the world file.
    pub index: usize,
    /// What it is.
    pub kind: String,
    /// Its pose in plan.
    pub pose: Pose2,
    /// The room it stands in.
    pub room: Option<u32>,
    /// Ids of its surfaces.
    pub surfaces: Vec<u32>,
}

impl WorldTruth {
    /// The truth of a built world.
    pub fn of(world: &World) -> WorldTruth {
        WorldTruth {
            world: world.name.clone(),
            frame: "world frame, REP-103: x, y in plan, z up, metres; angles in radians".into(),
            floor_z_m: world.floor_z_m,
            ceiling_z_m: world.ceiling_z_m,
            rooms: world
                .rooms
                .iter()
                .map(|r| RoomTruth {
                    id: r.id,
                    name: r.name.clone(),
                    kind: r.kind.clone(),
                    polygon: r.polygon.vertices.iter().map(|p| [p.x, p.y]).collect(),
                    area_m2: r.polygon.area(),
                    floor_z_m: r.floor_z_m,
                    ceiling_z_m: r.ceiling_z_m,
                })
                .collect(),
            doors: world
                .doors
                .iter()
                .map(|d| DoorTruth {
                    id: d.id,
                    segment: [
                        [d.segment.a.x, d.segment.a.y],
                        [d.segment.b.x, d.segment.b.y],
                    ],
                    width_m: d.width_m,
                    height_m: d.height_m,
                    kind: if d.is_opening { "opening" } else { "door" }.into(),
                    rooms: d.rooms,
                })
                .collect(),
            surfaces: world.surfaces.clone(),
            furniture: world
                .furniture
                .iter()
                .enumerate()
                .map(|(index, f)| FurnitureTruth {
                    index,
                    kind: format!("{:?}", f.kind).to_lowercase(),
                    pose: f.world_from_furniture,
                    room: f.room,
                    surfaces: world
                        .surfaces
                        .iter()
                        .filter(|s| s.furniture == Some(index))
                        .map(|s| s.id)
                        .collect(),
                })
                .collect(),
        }
    }
}
