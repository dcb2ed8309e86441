//! The odometry motion model: the measured increment with noise growing with the motion.

use crate::config::SlamConfig;
use hybridmap_geometry::Pose2;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Draws where a particle at `pose` went, given the odometry moved from `odom_from` to
/// `odom_to`. The noise is drawn in the robot frame of the increment, each axis growing with
/// the motion along it and with the rotation (as GMapping does); unlike rotate-translate-rotate
/// it stays small when the robot turns in place with a tiny sideways slip.
pub fn sample(
    pose: &Pose2,
    odom_from: &Pose2,
    odom_to: &Pose2,
    cfg: &SlamConfig,
    rng: &mut impl Rng,
) -> Pose2 {
    let d = odom_from.delta_to(odom_to);
    let (dx, dy, dt) = (d.x.abs(), d.y.abs(), d.theta.abs());
    let mut n = || -> f64 { StandardNormal.sample(rng) };
    let sx =
        cfg.alpha_trans_trans * dx + cfg.alpha_trans_rot * dt + 0.3 * cfg.alpha_trans_trans * dy;
    let sy =
        cfg.alpha_trans_trans * dy + cfg.alpha_trans_rot * dt + 0.3 * cfg.alpha_trans_trans * dx;
    let st = cfg.alpha_rot_rot * dt + cfg.alpha_rot_trans * dx.hypot(dy);
    *pose * Pose2::new(d.x + n() * sx, d.y + n() * sy, d.theta + n() * st)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn no_motion_no_noise_and_motion_spreads_around_the_increment() {
        let cfg = SlamConfig::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let start = Pose2::new(1.0, 2.0, 0.5);
        let odom = Pose2::new(-3.0, 4.0, -1.0);
        let still = sample(&start, &odom, &odom, &cfg, &mut rng);
        assert!(
            (still.x - start.x).abs() < 1e-12
                && (still.y - start.y).abs() < 1e-12
                && (still.theta - start.theta).abs() < 1e-12
        );
        let moved = odom * Pose2::new(0.5, 0.0, 0.2);
        let n = 4000;
        let (mut mx, mut mt) = (0.0, 0.0);
        for _ in 0..n {
            let d = start.delta_to(&sample(&start, &odom, &moved, &cfg, &mut rng));
            mx += d.x / n as f64;
            mt += d.theta / n as f64;
        }
        assert!(
            (mx - 0.5).abs() < 0.01 && (mt - 0.2).abs() < 0.01,
            "{mx} {mt}"
        );
    }
}
