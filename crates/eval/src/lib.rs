//! Evaluation against ground truth, one measure per file.

pub mod topology;
mod trajectory;

pub use topology::{
    DoorMatch, FoundDoor, FoundRoom, RoomMatch, TopologyScores, TrueDoor, TrueRoom, score_topology,
};
pub use trajectory::{EvalError, TrajectoryErrors, evaluate_trajectory};
