//! Settings of the filter, with defaults that need no tuning for indoor laser logs.

use crate::wall_correction::WallCorrectionConfig;
use serde::{Deserialize, Serialize};

/// Everything the filter takes besides its input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SlamConfig {
    /// Number of particles.
    pub particles: usize,
    /// Grid cell size, metres.
    pub resolution_m: f64,
    /// Seed of every random draw.
    pub seed: u64,
    /// Distance driven that triggers an update, metres.
    pub update_distance_m: f64,
    /// Rotation that triggers an update, radians.
    pub update_angle_rad: f64,
    /// Beams used for matching and weighting, about: every n-th beam is taken so that about
    /// this many remain.
    pub match_beams: usize,
    /// Readings beyond this are not used, metres.
    pub max_range_m: f64,
    /// The largest map, metres on a side: a log whose odometry and beams span more is an
    /// error (a corrupt pose), and no grid grows past it.
    pub max_extent_m: f64,
    /// The most cells the map's bounding box may hold (the dense map written at the end has
    /// one byte per cell): a log that spans more is an error that asks for coarser cells.
    pub max_map_cells: u64,
    /// Motion noise: rotation from rotation (rad/rad).
    pub alpha_rot_rot: f64,
    /// Motion noise: rotation from translation (rad/m).
    pub alpha_rot_trans: f64,
    /// Motion noise: translation from translation (m/m).
    pub alpha_trans_trans: f64,
    /// Motion noise: translation from rotation (m/rad).
    pub alpha_trans_rot: f64,
    /// Standard deviation of the matching score's Gaussian, metres.
    pub match_sigma_m: f64,
    /// Standard deviation of the likelihood's Gaussian, metres.
    pub likelihood_sigma_m: f64,
    /// Log-likelihood of a beam that matches nothing (bounds the effect of clutter).
    pub no_hit_log_likelihood: f64,
    /// Smoothing of the weights: the log-likelihood is divided by this (beams are not
    /// independent; this keeps one scan from deciding alone).
    pub weight_gain: f64,
    /// Resample when the effective sample size falls below this fraction of the particles.
    pub resample_threshold: f64,
    /// First linear step of the matcher's hill climbing, metres.
    pub match_linear_step_m: f64,
    /// First angular step of the matcher's hill climbing, radians.
    pub match_angular_step_rad: f64,
    /// Times the matcher halves its steps.
    pub match_refinements: usize,
    /// A cell is occupied when its hit ratio exceeds this.
    pub occupied_ratio: f64,
    /// Re-match every logged scan against the final map for the output trajectory.
    pub refine_trajectory: bool,
    /// Pose correction by the walls seen so far.
    pub walls: WallCorrectionConfig,
    /// Refinement of the best path by a pose graph with loop closures.
    pub graph: GraphConfig,
}

impl Default for SlamConfig {
    fn default() -> Self {
        SlamConfig {
            particles: 30,
            resolution_m: 0.035,
            seed: 1,
            update_distance_m: 0.25,
            update_angle_rad: 0.2,
            match_beams: 240,
            max_range_m: 20.0,
            max_extent_m: 2000.0,
            max_map_cells: 1 << 28,
            alpha_rot_rot: 0.05,
            alpha_rot_trans: 0.05,
            alpha_trans_trans: 0.02,
            alpha_trans_rot: 0.02,
            match_sigma_m: 0.05,
            likelihood_sigma_m: 0.075,
            no_hit_log_likelihood: -0.5,
            weight_gain: 3.0,
            resample_threshold: 0.5,
            match_linear_step_m: 0.03,
            match_angular_step_rad: 0.03,
            match_refinements: 5,
            occupied_ratio: 0.25,
            refine_trajectory: false,
            walls: WallCorrectionConfig::default(),
            graph: GraphConfig::default(),
        }
    }
}

/// Settings of the pose-graph refinement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraphConfig {
    /// Refine the filter's path by the pose graph.
    pub enabled: bool,
    /// Earlier updates within this distance of an update (on the filter's path) are loop
    /// closure candidates, metres.
    pub loop_search_radius_m: f64,
    /// ... once the robot has travelled at least this far since, metres.
    pub loop_min_travel_m: f64,
    /// A loop submap holds the updates within this travel of its center update, metres.
    pub submap_travel_m: f64,
    /// A match is kept when at least this fraction of its beams fit the map.
    pub min_matched_fraction: f64,
    /// A loop closure may move the pose at most this far from the current estimate, metres...
    pub max_loop_correction_m: f64,
    /// ... and turn it at most this much, radians.
    pub max_loop_turn_rad: f64,
    /// A loop closure whose squared Mahalanobis error after optimization exceeds this is
    /// dropped as a wrong match.
    pub max_loop_chi2: f64,
    /// The filter's path is kept when 90 % of the first loop closures agree with it within
    /// this, metres.
    pub consistent_gap_m: f64,
    /// Rounds of loop closure search and optimization, each from the poses of the last.
    pub rounds: usize,
    /// Noise of one beam end across the surface it hit, metres.
    pub beam_sigma_m: f64,
    /// A match from the guess that fits at least this fraction of the beams is taken without
    /// the coarse search.
    pub clear_matched_fraction: f64,
    /// A loop closure away from the current estimate must score this many times better than
    /// the match at the estimate.
    pub ambiguity_ratio: f64,
    /// Beams are not independent: a match's information is divided by this.
    pub beam_dependency: f64,
    /// Gauss-Newton iterations at most.
    pub iterations: usize,
}

impl Default for GraphConfig {
    fn default() -> Self {
        GraphConfig {
            enabled: true,
            loop_search_radius_m: 3.0,
            loop_min_travel_m: 8.0,
            submap_travel_m: 4.0,
            min_matched_fraction: 0.3,
            max_loop_correction_m: 1.0,
            max_loop_turn_rad: 0.1,
            max_loop_chi2: 25.0,
            consistent_gap_m: 0.2,
            rounds: 3,
            clear_matched_fraction: 0.85,
            ambiguity_ratio: 1.2,
            beam_sigma_m: 0.05,
            beam_dependency: 10.0,
            iterations: 30,
        }
    }
}
