//! Simulates the paper's robot (Marvin) touring a hybridmap world.
//!
//! The pipeline ([`simulate`]): plan a tour through every room on the world's free space,
//! time it as a differential-drive robot would drive it, then record along it what the
//! robot's sensors see, with their noise: two planar laser scanners (front and rear, 10 cm
//! above the floor), drifting wheel odometry, and at every scan stop four sweeps of the
//! rotating 3D scanner. Everything comes with exact ground truth: true poses and, for every
//! beam, the surface it hit.
//!
//! Every random draw comes from a stream seeded by the run's seed and the draw's place
//! (scan, stop, sweep, step), so a run is the same bit for bit on any number of threads.

mod config;
mod odometry;
mod people;
mod planar_scanner;
mod raycast;
mod rng;
mod rotating_scanner;
mod simulate;
mod tour;

pub use config::{
    MotionConfig, OdometryNoise, PlanarScannerConfig, RotatingScannerConfig, SimConfig,
};
pub use hybridmap_geometry::{NoProgress, Progress};
pub use odometry::Odometer;
pub use planar_scanner::{LaserSide, PlanarScan};
pub use raycast::{Hit, RayCaster};
pub use rotating_scanner::ScanStop;
pub use simulate::{SimError, SimulatedRun, simulate};
pub use tour::{Motion, Tour, TourError, plan_tour};
