//! Evaluation against ground truth, one measure per file.

pub mod topology;
mod trajectory;
pub mod walls;

pub use topology::{
    DoorMatch, FoundDoor, FoundRoom, RoomMatch, TopologyScores, TrueDoor, TrueRoom, score_topology,
};
pub use trajectory::{EvalError, TrajectoryErrors, evaluate_trajectory};
pub use walls::{WallRecall, face_at_height, wall_recall};
