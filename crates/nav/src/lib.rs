//! Navigation on a hybrid map, as the paper intends it: the topological graph guides the
//! robot from room to room, the grid within a room.
//!
//! - [`Traversable`]: where a disc-shaped robot may stand on a grid, from the exact
//!   Euclidean distance to the nearest cell that is not free (unknown cells are not free).
//! - [`grid_path`]: 16-connected Dijkstra and A* searches over traversable cells, and the
//!   shortening of their paths by lines of sight (near any-angle paths).
//! - [`RouteMap`]: the rooms and doors of a map with the travel cost between each room's
//!   doors computed once; a query searches the start's and the goal's rooms, then the door
//!   graph, then joins the legs and shortens the whole path.

pub mod grid_path;
mod route;
mod traversable;

pub use route::{Route, RouteError, RouteMap, Usable};
pub use traversable::Traversable;

/// The clearance a route keeps beyond the robot's radius by default, metres: for the map's
/// own error (its SLAM poses and the 3D footprints drawn from sampled points are off by a
/// few centimetres).
pub const DEFAULT_MARGIN_M: f64 = 0.05;
