//! Grid SLAM: the paper's section 2.
//!
//! A Rao-Blackwellized particle filter in the manner of GMapping and DP-SLAM: each particle
//! carries a pose, a weight, its own occupancy grid and its path. The pipeline ([`run_slam`])
//! for every update (the robot moved far enough since the last one):
//!
//! 1. sample each particle's pose from the odometry motion model;
//! 2. improve it by scan matching against the particle's own map (the proposal);
//! 3. weigh it by the likelihood of the scans at the matched pose, robust to clutter;
//! 4. integrate the front and rear scans into its map by ray casting;
//! 5. resample when the effective sample size falls below a threshold.
//!
//! After the last update, loop closures are searched for along the best particle's path;
//! where they disagree with it, a pose graph of odometry, the filter's steps and the loop
//! closures is optimized and the map rebuilt from it ([`GraphConfig`]).
//!
//! Maps are tiled and copy-on-write: particles that share an ancestor share every tile
//! neither has written since, so a hundred particles cost little more than one.

mod config;
mod graph_refinement;
mod grid;
mod motion_model;
mod observation;
mod particle_filter;
mod path;
mod pipeline;
pub mod pose_graph;
mod scan_matcher;
pub mod wall_correction;

pub use config::{GraphConfig, SlamConfig};
pub use graph_refinement::GraphStats;
pub use grid::{Cell, Grid};
pub use observation::{Observation, RangeScan, ScanPoints};
pub use pipeline::{SlamError, SlamResult, SlamStats, run_slam};
