//! Subcommands of the `hybridmap` binary: argument parsing, progress and printing only.

pub mod demo;
pub mod eval;
pub mod planes;
pub mod progress;
pub mod simulate;
pub mod slam;
