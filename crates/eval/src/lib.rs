//! Evaluation against ground truth, one measure per file. Every comparison with the truth
//! lives here; the stage crates know nothing of it. Nothing here reads a file: the caller
//! loads the truth.
//!
//! * [`trajectory`]: ATE after SE(2) alignment, relative errors;
//! * [`topology`]: rooms matched by rectangle IoU, doors by center; [`topology_truth`]: the
//!   true and found rooms and doors as those scores take them;
//! * [`segmentation`]: the IPA room-segmentation benchmark's per-room recall and precision,
//!   and doors of label images;
//! * [`walls`]: wall recall by length;
//! * [`planes`]: Hoover et al.'s plane detection, label accuracy, rectangle errors;
//!   [`plane_map`]: a plane map against a simulated run's per-point truth;
//! * [`obstacles`]: phantom obstacles on open floor, chairs' seats marked;
//! * [`map`]: the whole hybrid map against a simulated run's truth;
//! * [`truth`]: `truth/world.json`, the truth of a world.

pub mod map;
pub mod obstacles;
pub mod plane_map;
pub mod planes;
pub mod route;
pub mod segmentation;
pub mod topology;
pub mod topology_truth;
mod trajectory;
pub mod truth;
pub mod walls;

pub use map::{MapEvaluation, RunTruth, evaluate as evaluate_map};
pub use topology::{
    DoorMatch, FoundDoor, FoundRoom, RoomMatch, TopologyScores, TrueDoor, TrueRoom, score_topology,
};
pub use trajectory::{EvalError, TrajectoryErrors, evaluate_trajectory};
pub use truth::WorldTruth;
pub use walls::{WallRecall, face_at_height, wall_recall};
