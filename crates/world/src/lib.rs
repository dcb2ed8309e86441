//! Indoor worlds: what a floor of a building is made of, and its exact ground truth.
//!
//! A world is described in TOML ([`WorldDescription`]): rooms as polygons with floor and
//! ceiling heights, walls as segments with doors and openings, furniture as named kinds
//! placed in plan, and people walking along paths. [`World::build`] turns a description into
//! planar surfaces (each with an id, a plane, a polygon and a label) and the triangles that
//! make them, which the simulator ray casts and the truth files export.

mod bounds;
mod build;
mod description;
mod extrude;
mod furniture;
pub mod plan_furniture;
mod surface;
mod triangulate;
mod walls;

pub use bounds::{MAX_COORDINATE_M, MAX_SIZE_M, check_bounds};
pub use build::{Door, Furniture, Obstacle, Person, Room, Triangle, World};
pub use description::{
    DoorDescription, FurnitureDescription, FurnitureKind, PersonDescription, RoomDescription,
    WallDescription, WaypointDescription, WorldDescription, WorldError,
};
pub use extrude::{
    FloorPlan, PlanDoor, PlanLayout, PlanRoom, check_floor_plan, world_from_floor_plan,
};
pub use surface::{Surface, SurfaceLabel};

/// The names of the worlds compiled into the binary.
pub const EMBEDDED_WORLDS: &[&str] = &["office", "lab_floor"];

/// The TOML text of an embedded world, by name.
pub fn embedded_world(name: &str) -> Option<&'static str> {
    match name {
        "office" => Some(include_str!("../worlds/office.toml")),
        "lab_floor" => Some(include_str!("../worlds/lab_floor.toml")),
        _ => None,
    }
}
