//! The robot and its sensors, as configurable values with the paper robot's defaults.

use hybridmap_geometry::Pose2;
use serde::{Deserialize, Serialize};

/// Everything a simulation run takes besides the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Seed of every random draw.
    pub seed: u64,
    /// Whether the world's people walk through the scene.
    pub people: bool,
    /// The two planar scanners.
    pub planar: PlanarScannerConfig,
    /// The rotating 3D scanner.
    pub rotating: RotatingScannerConfig,
    /// Wheel odometry errors.
    pub odometry: OdometryNoise,
    /// How the robot drives.
    pub motion: MotionConfig,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 1,
            people: false,
            planar: PlanarScannerConfig::default(),
            rotating: RotatingScannerConfig::default(),
            odometry: OdometryNoise::default(),
            motion: MotionConfig::default(),
        }
    }
}

/// The planar laser scanners: one at the front, one at the rear, each a 180 degree fan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanarScannerConfig {
    /// Beams per scan over the field of view (361 = 0.5 degree steps over 180 degrees).
    pub beams: usize,
    /// Field of view, degrees, centered on the scanner's x axis.
    pub fov_deg: f64,
    /// Height of the scan plane above the floor, metres.
    pub height_m: f64,
    /// `robot_from_front_laser`.
    pub front_mount: Pose2,
    /// `robot_from_rear_laser` (facing backwards).
    pub rear_mount: Pose2,
    /// Maximum range; beams without a return report this value.
    pub max_range_m: f64,
    /// Standard deviation of the Gaussian range noise, metres.
    pub range_noise_m: f64,
    /// Incidence angle from which returns start to drop out, degrees from the normal.
    pub dropout_start_deg: f64,
    /// Incidence angle from which no return comes back.
    pub dropout_full_deg: f64,
    /// Scans per second of each scanner; the rear scan comes half a period after the front.
    pub rate_hz: f64,
}

impl Default for PlanarScannerConfig {
    fn default() -> Self {
        PlanarScannerConfig {
            beams: 361,
            fov_deg: 180.0,
            height_m: 0.10,
            front_mount: Pose2::new(0.28, 0.0, 0.0),
            rear_mount: Pose2::new(-0.28, 0.0, std::f64::consts::PI),
            max_range_m: 30.0,
            range_noise_m: 0.01,
            dropout_start_deg: 75.0,
            dropout_full_deg: 88.0,
            rate_hz: 10.0,
        }
    }
}

/// The rotating scanner: a planar scanner with a vertical fan, panned about the vertical
/// axis. At a stop it sweeps four times, the sweeps' center headings 90 degrees apart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RotatingScannerConfig {
    /// Position of the scanner's center in the robot frame, `[x, y, z]` metres.
    pub mount_m: [f64; 3],
    /// Sweeps per stop, evenly spread over the full turn.
    pub sweeps: usize,
    /// Start of each sweep's pan, degrees from the sweep's center heading.
    pub pan_start_deg: f64,
    /// End of each sweep's pan.
    pub pan_end_deg: f64,
    /// Fans per sweep.
    pub pan_steps: usize,
    /// Lowest beam of the fan, degrees of elevation.
    pub fan_min_deg: f64,
    /// Highest beam of the fan.
    pub fan_max_deg: f64,
    /// Beams per fan.
    pub fan_beams: usize,
    /// Duration of one sweep, seconds.
    pub sweep_duration_s: f64,
    /// Time to turn the head between sweeps, seconds.
    pub reposition_s: f64,
    /// Maximum range, metres; beams without a return give no point.
    pub max_range_m: f64,
    /// Standard deviation of the range noise, metres.
    pub range_noise_m: f64,
    /// Incidence angle from which returns start to drop out, degrees.
    pub dropout_start_deg: f64,
    /// Incidence angle from which no return comes back.
    pub dropout_full_deg: f64,
}

impl Default for RotatingScannerConfig {
    fn default() -> Self {
        RotatingScannerConfig {
            mount_m: [0.1, 0.0, 1.05],
            sweeps: 4,
            pan_start_deg: -65.0,
            pan_end_deg: 65.0,
            pan_steps: 200,
            fan_min_deg: -60.0,
            fan_max_deg: 90.0,
            fan_beams: 301,
            sweep_duration_s: 2.5,
            reposition_s: 0.5,
            max_range_m: 30.0,
            range_noise_m: 0.01,
            dropout_start_deg: 80.0,
            dropout_full_deg: 89.0,
        }
    }
}

/// Errors of wheel odometry. Each increment `(trans, rot)` is reported as
/// `trans * (1 + translation_scale_error) + N(0, translation_noise^2 |trans|)` and
/// `rot * (1 + rotation_scale_error) + heading_bias * trans + N(...)`, so errors grow with
/// the distance driven and nothing drifts while the robot stands still.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OdometryNoise {
    /// Relative error of the measured distance (wheel radius).
    pub translation_scale_error: f64,
    /// Relative error of the measured rotation (wheel base).
    pub rotation_scale_error: f64,
    /// Heading drift per metre driven, degrees (unequal wheels).
    pub heading_bias_deg_per_m: f64,
    /// Random walk of distance, metres per square root of metre driven.
    pub translation_noise_m_per_sqrt_m: f64,
    /// Random walk of heading, degrees per square root of metre driven.
    pub rotation_noise_deg_per_sqrt_m: f64,
    /// Random walk of heading, degrees per square root of radian turned.
    pub rotation_noise_deg_per_sqrt_rad: f64,
}

impl Default for OdometryNoise {
    fn default() -> Self {
        OdometryNoise {
            translation_scale_error: 0.015,
            rotation_scale_error: 0.01,
            heading_bias_deg_per_m: 0.5,
            translation_noise_m_per_sqrt_m: 0.005,
            rotation_noise_deg_per_sqrt_m: 0.2,
            rotation_noise_deg_per_sqrt_rad: 0.5,
        }
    }
}

/// How the robot drives its tour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    /// Forward speed, m/s.
    pub speed_m_s: f64,
    /// Turning rate in place, rad/s.
    pub turn_rate_rad_s: f64,
    /// Radius of the robot's footprint, metres.
    pub robot_radius_m: f64,
    /// Clearance the planner keeps beyond the radius where it can, metres.
    pub preferred_clearance_m: f64,
    /// Height of the robot: it cannot pass under anything lower, metres.
    pub robot_height_m: f64,
    /// Cell size of the planning grid, metres.
    pub planning_resolution_m: f64,
    /// The most cells the planning grid may hold (about 28 bytes each): a larger world is
    /// an error before the grid is made. The default, 2^24, is a 5 cm grid over 42,000 m².
    pub max_planning_cells: u64,
    /// Whether the tour ends where it started (closing a loop).
    pub return_to_start: bool,
}

impl Default for MotionConfig {
    fn default() -> Self {
        MotionConfig {
            speed_m_s: 0.4,
            turn_rate_rad_s: 0.6,
            robot_radius_m: 0.3,
            preferred_clearance_m: 0.25,
            robot_height_m: 1.2,
            planning_resolution_m: 0.05,
            max_planning_cells: 1 << 24,
            return_to_start: true,
        }
    }
}
