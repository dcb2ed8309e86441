//! The hybrid map pipeline (the paper's section 4) as a library: from a run's loaded
//! values — planar scans with odometry, the scan stops' clouds with their times, and where
//! the 3D scanner sits on the robot — to a [`HybridRun`]: the grid SLAM map and path, the
//! planes of every stop, the walls fused over the stops, the hybrid grid, and the rooms and
//! doors of the 2D and the hybrid maps.
//!
//! Nothing here reads a file or prints: the caller loads the run (the `hybridmap` binary's
//! `run_dir::load`), and the steps of [`run`] are public, so that a navigation or
//! exploration loop can call them one at a time.

mod config;
mod input;
pub mod laser_log;
pub mod occupancy;
mod pipeline;
pub mod rooms;
pub mod stops;

pub use config::MapConfig;
pub use input::{RunInput, StopInput};
pub use pipeline::{
    HybridRun, PipelineError, hybrid_grid_of, merged_planes_of, planes_of_stops, run, slam_of,
    walls_of,
};
pub use rooms::{RoomMaps, rooms_of};
pub use stops::{PlacedStop, Stop, place_stops, transformed};
