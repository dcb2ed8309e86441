//! The topological map of the paper's section 3: rooms as nodes, doors as edges.
//!
//! Stages, one per module, all free of I/O:
//! * [`lines`]: wall segments and door openings from planar scans and from grids;
//! * [`free_space`]: the free cells of an occupancy grid, as a binary mask;
//! * [`room_segmentation`]: the free space cut into rooms at narrow passages (doors);
//! * [`room_shape`]: each room's rectangle, or its polygon where it is not rectangular;
//! * [`graph`]: rooms and doors as the topological graph;
//! * [`components`]: connected components of a grid's cells.

pub mod components;
pub mod free_space;
pub mod graph;
pub mod lines;
pub mod room_segmentation;
pub mod room_shape;
