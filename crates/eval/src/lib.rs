//! Evaluation against ground truth, one measure per file.

mod trajectory;

pub use trajectory::{EvalError, TrajectoryErrors, evaluate_trajectory};
