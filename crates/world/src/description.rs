//! The world file: a TOML description of one floor of a building.

use serde::Deserialize;

/// Why a world description could not be read or built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The TOML text does not parse or does not match the schema.
    #[error("{source_name}: {message}")]
    Parse {
        /// The file or embedded world name.
        source_name: String,
        /// What the TOML parser said, with line and column.
        message: String,
    },
    /// The description parses but is inconsistent (e.g. a door not on any wall).
    #[error("{source_name}: {what}: {message}")]
    Invalid {
        /// The file or embedded world name.
        source_name: String,
        /// Which element is wrong, e.g. `doors[2]`.
        what: String,
        /// What is wrong with it.
        message: String,
    },
}

/// A floor of a building, as written in a world file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldDescription {
    /// Name of the world.
    pub name: String,
    /// Default wall thickness, metres.
    #[serde(default = "default_wall_thickness")]
    pub wall_thickness_m: f64,
    /// Default floor height of rooms, metres.
    #[serde(default)]
    pub floor_z_m: f64,
    /// Default ceiling height of rooms, metres.
    #[serde(default = "default_ceiling")]
    pub ceiling_z_m: f64,
    /// Where the robot starts: `[x, y, yaw_deg]`; defaults to the first scan stop.
    #[serde(default)]
    pub start: Option<[f64; 3]>,
    /// The rooms.
    pub rooms: Vec<RoomDescription>,
    /// The walls.
    pub walls: Vec<WallDescription>,
    /// Doors and openings in the walls.
    #[serde(default)]
    pub doors: Vec<DoorDescription>,
    /// Furniture.
    #[serde(default)]
    pub furniture: Vec<FurnitureDescription>,
    /// People walking through the scene (simulated only when asked for).
    #[serde(default)]
    pub people: Vec<PersonDescription>,
    /// An explicit tour: waypoints visited in this order. When absent, the tour visits the
    /// rooms' scan stops, nearest first.
    #[serde(default)]
    pub tour: Vec<WaypointDescription>,
}

/// A waypoint of an explicit tour.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointDescription {
    /// Where, `[x, y]`.
    pub at: [f64; 2],
    /// Whether the robot stops here for a 3D scan.
    #[serde(default)]
    pub scan: bool,
}

/// A room: a simple polygon in plan with floor and ceiling heights.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomDescription {
    /// Unique name, e.g. `office_1`.
    pub name: String,
    /// What the room is, free text: `office`, `hallway`, `lab`, `kitchen`...
    #[serde(default = "default_room_kind")]
    pub kind: String,
    /// The outline in plan, `[x, y]` vertices on the walls' center lines.
    pub polygon: Vec<[f64; 2]>,
    /// Floor height; the world's default when absent.
    #[serde(default)]
    pub floor_z_m: Option<f64>,
    /// Ceiling height; the world's default when absent.
    #[serde(default)]
    pub ceiling_z_m: Option<f64>,
    /// Where the robot stops for 3D scans in this room, `[x, y]`; several allowed.
    /// When empty, the tour planner chooses one stop.
    #[serde(default)]
    pub scan_stops: Vec<[f64; 2]>,
}

/// A straight wall between two points of its center line.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallDescription {
    /// Start of the center line, `[x, y]`.
    pub from: [f64; 2],
    /// End of the center line, `[x, y]`.
    pub to: [f64; 2],
    /// Thickness, metres; the world's default when absent.
    #[serde(default)]
    pub thickness_m: Option<f64>,
}

/// A door or opening: a gap in a wall, centered at `center` on the wall's center line.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorDescription {
    /// Center of the gap, `[x, y]`, on a wall's center line.
    pub center: [f64; 2],
    /// Clear width, metres.
    #[serde(default = "default_door_width")]
    pub width_m: f64,
    /// Clear height, metres; an `opening` reaches the ceiling whatever this says.
    #[serde(default = "default_door_height")]
    pub height_m: f64,
    /// `door` (with a lintel above) or `opening` (full height, no lintel).
    #[serde(default = "default_door_kind")]
    pub kind: String,
}

/// The kinds of furniture a world can hold; each is built from boxes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FurnitureKind {
    /// A top board on four legs.
    Table,
    /// A table with a screen on it.
    Desk,
    /// Seat, back and four legs.
    Chair,
    /// A closed box, by default from floor to ceiling.
    Cabinet,
    /// A low closed cabinet with a top (by default 0.75 m high).
    Sideboard,
    /// Two side panels and open boards.
    Shelf,
    /// A heavy bench with a closed front and clutter on its top.
    Workbench,
    /// Lower cabinets with a counter top and wall cabinets above.
    Kitchenette,
    /// A tall closed box.
    Fridge,
    /// A plain box on the floor.
    Box,
}

/// A piece of furniture placed in plan.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FurnitureDescription {
    /// What it is.
    pub kind: FurnitureKind,
    /// Center of its footprint, `[x, y]`.
    pub at: [f64; 2],
    /// Rotation about z, degrees: the furniture's x axis is its length, its -y side its front.
    #[serde(default)]
    pub yaw_deg: f64,
    /// `[length, depth, height]` in metres; each kind has defaults.
    #[serde(default)]
    pub size: Option<[f64; 3]>,
    /// For a workbench: how many clutter items lie on it.
    #[serde(default)]
    pub clutter: Option<usize>,
}

/// A person walking back and forth along a path.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonDescription {
    /// Waypoints in plan, `[x, y]`, walked in order, then back.
    pub path: Vec<[f64; 2]>,
    /// Walking speed, m/s.
    #[serde(default = "default_walking_speed")]
    pub speed_m_s: f64,
    /// Where along the round trip the person is at time zero, seconds of walking.
    #[serde(default)]
    pub phase_s: f64,
}

fn default_wall_thickness() -> f64 {
    0.12
}
fn default_ceiling() -> f64 {
    2.8
}
fn default_room_kind() -> String {
    "room".to_string()
}
fn default_door_width() -> f64 {
    0.9
}
fn default_door_height() -> f64 {
    2.05
}
fn default_door_kind() -> String {
    "door".to_string()
}
fn default_walking_speed() -> f64 {
    1.0
}

impl WorldDescription {
    /// Parses a world file's text; `source_name` names it in errors.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self, WorldError> {
        toml::from_str(text).map_err(|e| WorldError::Parse {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })
    }
}
