//! The hybrid map (the paper's section 4): what the rotating scanner sees fused into the
//! planar maps.
//!
//! 1. [`stop_poses`]: each scan stop placed in the map frame by the SLAM trajectory.
//! 2. [`walls`]: walls and wall candidates of each stop's planes as 2D segments; the same
//!    wall seen from several stops fused into one.
//! 3. [`hybrid_grid`](mod@hybrid_grid): the SLAM grid filled with the 3D samples between the floor and the
//!    robot's height (evidence of all stops combined, what only one stop saw and others saw
//!    through rejected) and the 3D wall cells marked.
//! 4. [`room_refinement`]: the room rectangles of the topological map pushed out to the 3D
//!    walls hidden behind furniture.
//! 5. [`places`](mod@places): table tops and shelves, the semantic places of each room, each
//!    the cells its own points cover.

pub mod hybrid_grid;
pub mod places;
pub mod room_refinement;
pub mod stop_poses;
pub mod walls;

pub use hybrid_grid::{GridFrame, HybridConfig, HybridGrid, StopCloud, hybrid_grid};
pub use places::{Footprint, Place, PlaceConfig, PlaceKind, places};
pub use room_refinement::{RefineConfig, refine_rectangles};
pub use stop_poses::pose_at;
pub use walls::{FusedWall, WallConfig, WallSegment, fuse_walls, wall_points, wall_segments};
