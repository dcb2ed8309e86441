//! hybridmap: reliable 2D maps of indoor buildings from planar and 3D laser features.
//!
//! The library half of the `hybridmap` command: the run directory a simulated or recorded
//! tour is stored in, and the ground-truth export. The stages themselves live in the
//! workspace crates: `hybridmap-geometry`, `hybridmap-world`, `hybridmap-sim`,
//! `hybridmap-formats`.

pub mod laser_log;
pub mod map_eval;
pub mod map_out;
pub mod map_pipeline;
pub mod maps;
pub mod planes_out;
pub mod planes_truth;
pub mod report;
pub mod run_dir;
pub mod scan_input;
pub mod topology_out;
pub mod topology_truth;
pub mod world_json;
