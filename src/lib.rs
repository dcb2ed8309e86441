//! hybridmap: reliable 2D maps of indoor buildings from planar and 3D laser features.
//!
//! The library half of the `hybridmap` command: the edges of the pipeline. The run
//! directory a simulated or recorded tour is stored in, read once and written atomically
//! ([`run_dir`]), the clouds `planes` takes ([`scan_input`]), and the writers of every
//! output ([`planes_out`], [`topology_out`], [`map_out`]); the pictures and the report they
//! write are drawn by `hybridmap-render`. The stages live in the
//! workspace crates; the hybrid pipeline that orders them in `hybridmap-pipeline`, and every
//! comparison with the truth in `hybridmap-eval`.

pub mod example_route;
pub mod map_out;
pub mod plan_world;
pub mod planes_out;
pub mod route_map;
pub mod run_dir;
pub mod scan_input;
pub mod topology_out;
