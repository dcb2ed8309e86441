//! 3D features: planes from the rotating scanner's sweeps, classified into floor, ceiling,
//! walls, wall candidates, table tops and shelves, and the room outline they give
//! (Wettach & Berns, section 4).
//!
//! [`pipeline`] runs the steps on a [`ScanSet`] (one or several scans in one frame):
//!
//! 1. `cells`: the points go into a 3D grid of cells;
//! 2. `cell_fit`: the best plane of each cell with enough points, by RANSAC refined by PCA;
//! 3. `region_growing`: planes of neighbouring cells fused within an angle and an offset,
//!    regions of few cells dropped; `assign`: points to their region's plane; the same once
//!    more with finer cells on the points left over;
//! 4. `merge`: coplanar regions (`region`) merged into one surface unless the scan proves
//!    them apart (`plane_grid`, `barriers`, `beam_index`); points off a plane by more than
//!    their beam's noise leave it (`refine`);
//! 5. `gravity`: up from the sensor pose, or estimated from the dominant planes;
//! 6. `classify`: floor, ceiling, wall, wall candidate, table, shelf, other;
//! 7. `outline`: walls in 2D, gaps closed by virtual segments, the room rectangle.
//!
//! Scores against per-point truth are in the `hybridmap-eval` crate.

mod assign;
mod barriers;
mod beam_index;
mod cell_fit;
mod cells;
mod chunked;
mod classify;
mod config;
mod gravity;
mod hull;
mod input;
mod loose_points;
mod map;
mod merge;
mod moments;
mod outline;
mod pipeline;
mod plane_grid;
mod refine;
mod region;
mod region_growing;
#[cfg(test)]
mod test_rng;

pub use assign::NO_PLANE;
pub use classify::PlaneLabel;
pub use config::PlanesConfig;
pub use hull::PlaneBasis;
pub use input::{ScanInfo, ScanSet};
pub use map::{DetectedPlane, PlaneMap, Stats};
pub use outline::{Outline, OutlineSegment, RoomRectangle, normalize_yaw};
pub use pipeline::{PlanesError, pipeline};
