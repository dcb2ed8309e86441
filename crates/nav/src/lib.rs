//! Navigation on a hybrid map, as the paper intends it: the topological graph guides the
//! robot from room to room, the grid within a room.
//!
//! - [`Traversable`]: where a disc-shaped robot may stand on a grid, from the exact
//!   Euclidean distance to the nearest cell that is not free (unknown cells are not free).
//! - [`grid_path`]: 16-connected Dijkstra and A* searches over traversable cells, and the
//!   shortening of their paths by lines of sight (near any-angle paths).
//! - [`portals`]: the rooms' traversable cells cut into connected components, and the
//!   portals where two components touch (the doors, and any other passage the grid has).
//! - [`RouteMap`]: a cost field from every portal over its components, computed once; a
//!   query reads the start's and the goal's costs off the fields, searches the portal
//!   graph, joins the legs and shortens the whole path.

pub mod grid_path;
pub mod portals;
mod route;
mod traversable;

pub use route::{Route, RouteError, RouteMap, Usable};
pub use traversable::Traversable;

/// The robot's radius routes are planned for by default, metres.
pub const DEFAULT_RADIUS_M: f64 = 0.3;

/// The clearance a route keeps beyond the robot's radius by default, metres: for the map's
/// own error (its SLAM poses and the 3D footprints drawn from sampled points are off by a
/// few centimetres).
pub const DEFAULT_MARGIN_M: f64 = 0.05;
