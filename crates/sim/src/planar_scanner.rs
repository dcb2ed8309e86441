//! The planar laser scanners: a horizontal fan of beams 10 cm above the floor.

use crate::config::PlanarScannerConfig;
use crate::people;
use crate::raycast::RayCaster;
use hybridmap_geometry::{Point3, Pose2, Vector3};
use hybridmap_world::Person;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Which of the two planar scanners took a scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LaserSide {
    /// The scanner at the front, looking forward.
    Front,
    /// The scanner at the rear, looking backward.
    Rear,
}

/// One planar scan with what the robot knows (odometry) and the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarScan {
    /// Time of the scan, seconds.
    pub timestamp_s: f64,
    /// Which scanner took it.
    pub side: LaserSide,
    /// Measured ranges, first beam at `-fov/2` (to the right), counter-clockwise;
    /// `max_range_m` where no return came back.
    pub ranges_m: Vec<f32>,
    /// For each beam, the surface it hit; `None` for no return or a person.
    pub surfaces: Vec<Option<u32>>,
    /// The true pose, `world_from_robot`.
    pub true_pose: Pose2,
    /// The odometry pose, `odom_from_robot`.
    pub odom_pose: Pose2,
    /// Commanded forward speed, m/s.
    pub tv_m_s: f64,
    /// Commanded turn rate, rad/s.
    pub rv_rad_s: f64,
}

/// The probability that a return at incidence `incidence_rad` (from the normal) is lost.
pub fn dropout_probability(incidence_rad: f64, start_deg: f64, full_deg: f64) -> f64 {
    let a = incidence_rad.to_degrees();
    if a <= start_deg {
        0.0
    } else if a >= full_deg {
        1.0
    } else {
        (a - start_deg) / (full_deg - start_deg).max(1e-9)
    }
}

/// What one scanner measures from `world_from_robot` at time `t_s`:
/// ranges and the surface behind each.
#[allow(clippy::too_many_arguments)]
pub fn scan(
    caster: &RayCaster,
    people_now: &[Person],
    cfg: &PlanarScannerConfig,
    floor_z_m: f64,
    world_from_robot: &Pose2,
    robot_from_laser: &Pose2,
    t_s: f64,
    rng: &mut impl Rng,
) -> (Vec<f32>, Vec<Option<u32>>) {
    let world_from_laser = *world_from_robot * *robot_from_laser;
    let origin = Point3::new(
        world_from_laser.x,
        world_from_laser.y,
        floor_z_m + cfg.height_m,
    );
    let n = cfg.beams.max(1);
    let fov = cfg.fov_deg.to_radians();
    let step = if n > 1 { fov / (n - 1) as f64 } else { 0.0 };
    let noise = Normal::new(0.0, cfg.range_noise_m.max(0.0)).ok();
    let mut ranges = Vec::with_capacity(n);
    let mut surfaces = Vec::with_capacity(n);
    for i in 0..n {
        let a = world_from_laser.theta - fov / 2.0 + i as f64 * step;
        let dir = Vector3::new(a.cos(), a.sin(), 0.0);
        let hit = caster.cast(&origin, &dir, cfg.max_range_m);
        let person = people::cast(
            people_now,
            t_s,
            floor_z_m,
            &origin,
            &dir,
            hit.map_or(cfg.max_range_m, |h| h.range_m),
        );
        // Draw the same number of variates for every beam so that streams stay aligned.
        let (u, e) = (rng.random::<f64>(), noise.map_or(0.0, |d| d.sample(rng)));
        let (range, surface) = match (person, hit) {
            (Some(t), _) => (Some(t), None),
            (None, Some(h)) => {
                let incidence = h.normal.dot(&dir).abs().min(1.0).acos();
                if u < dropout_probability(incidence, cfg.dropout_start_deg, cfg.dropout_full_deg) {
                    (None, None)
                } else {
                    (Some(h.range_m), Some(h.surface))
                }
            }
            (None, None) => (None, None),
        };
        match range {
            Some(r) => {
                let measured = (r + e).clamp(0.0, cfg.max_range_m);
                ranges.push(measured as f32);
                surfaces.push(surface);
            }
            None => {
                ranges.push(cfg.max_range_m as f32);
                surfaces.push(None);
            }
        }
    }
    (ranges, surfaces)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grazing_returns_drop_out() {
        assert_eq!(dropout_probability(0.3, 75.0, 88.0), 0.0);
        assert_eq!(dropout_probability(89f64.to_radians(), 75.0, 88.0), 1.0);
        let mid = dropout_probability(81.5f64.to_radians(), 75.0, 88.0);
        assert!((mid - 0.5).abs() < 1e-9);
    }
}
