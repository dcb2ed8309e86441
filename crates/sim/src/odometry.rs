//! Wheel odometry with scale errors, heading bias and random walk.

use crate::config::OdometryNoise;
use hybridmap_geometry::Pose2;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Integrates true motion into the pose a robot's wheel encoders would report.
#[derive(Debug, Clone)]
pub struct Odometer {
    noise: OdometryNoise,
    /// The odometry pose: `odom_from_robot`.
    pub pose: Pose2,
}

impl Odometer {
    /// An odometer that starts at `start`.
    pub fn new(noise: OdometryNoise, start: Pose2) -> Self {
        Odometer { noise, pose: start }
    }

    /// Advances by the true motion `true_delta` (in the robot frame of the previous pose)
    /// and returns the new odometry pose.
    pub fn advance(&mut self, true_delta: &Pose2, rng: &mut impl Rng) -> Pose2 {
        let n = &self.noise;
        let trans = true_delta.x.hypot(true_delta.y);
        let rot = true_delta.theta;
        let mut normal = || -> f64 { StandardNormal.sample(rng) };
        let measured_trans = trans * (1.0 + n.translation_scale_error)
            + n.translation_noise_m_per_sqrt_m * trans.sqrt() * normal();
        let rot_noise_var = (n.rotation_noise_deg_per_sqrt_m.to_radians().powi(2) * trans)
            + (n.rotation_noise_deg_per_sqrt_rad.to_radians().powi(2) * rot.abs());
        let measured_rot = rot * (1.0 + n.rotation_scale_error)
            + n.heading_bias_deg_per_m.to_radians() * trans
            + rot_noise_var.sqrt() * normal();
        let measured = if trans > 0.0 {
            let scale = measured_trans / trans;
            Pose2::new(true_delta.x * scale, true_delta.y * scale, measured_rot)
        } else {
            Pose2::new(0.0, 0.0, measured_rot)
        };
        self.pose = self.pose * measured;
        self.pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn standing_still_does_not_drift_and_driving_does() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut odo = Odometer::new(OdometryNoise::default(), Pose2::IDENTITY);
        for _ in 0..100 {
            odo.advance(&Pose2::IDENTITY, &mut rng);
        }
        assert_eq!(odo.pose, Pose2::IDENTITY);
        for _ in 0..100 {
            odo.advance(&Pose2::new(0.1, 0.0, 0.0), &mut rng);
        }
        // 10 m: about 1.5% long and bent by the heading bias.
        assert!((odo.pose.x - 10.15).abs() < 0.1, "{:?}", odo.pose);
        assert!(odo.pose.theta.to_degrees() > 2.0, "{:?}", odo.pose);
    }
}
