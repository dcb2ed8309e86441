//! Grid SLAM on simulated tours: accuracy against the truth, determinism, robustness.

use hybridmap_eval::evaluate_trajectory;
use hybridmap_geometry::{NoProgress, Pose2};
use hybridmap_sim::{LaserSide, SimConfig, SimulatedRun, simulate};
use hybridmap_slam::{RangeScan, SlamConfig, SlamError, run_slam};
use hybridmap_world::World;

/// An L-shaped floor: a corridor and two rooms, some furniture, a loop back to the start.
const FLOOR: &str = r#"
name = "l_floor"
start = [1.0, 1.0, 0]
[[rooms]]
name = "corridor"
polygon = [[0, 0], [12, 0], [12, 2], [0, 2]]
[[rooms]]
name = "room_a"
polygon = [[0, 2], [6, 2], [6, 7], [0, 7]]
[[rooms]]
name = "room_b"
polygon = [[6, 2], [12, 2], [12, 7], [6, 7]]
[[walls]]
from = [0, 0]
to = [12, 0]
[[walls]]
from = [12, 0]
to = [12, 7]
[[walls]]
from = [12, 7]
to = [0, 7]
[[walls]]
from = [0, 7]
to = [0, 0]
[[walls]]
from = [0, 2]
to = [12, 2]
[[walls]]
from = [6, 2]
to = [6, 7]
[[doors]]
center = [3.0, 2.0]
[[doors]]
center = [9.0, 2.0]
[[doors]]
center = [6.0, 5.0]
[[furniture]]
kind = "table"
at = [3.0, 5.5]
[[furniture]]
kind = "cabinet"
at = [11.6, 4.5]
yaw_deg = -90
[[furniture]]
kind = "sideboard"
at = [8.0, 6.6]
"#;

fn scans_of(run: &SimulatedRun) -> Vec<RangeScan> {
    let cfg = &run.config.planar;
    run.scans
        .iter()
        .map(|s| {
            let n = s.ranges_m.len();
            RangeScan {
                timestamp_s: s.timestamp_s,
                odom_pose: s.odom_pose,
                robot_from_laser: if s.side == LaserSide::Front {
                    cfg.front_mount
                } else {
                    cfg.rear_mount
                },
                start_angle_rad: -cfg.fov_deg.to_radians() / 2.0,
                angle_increment_rad: cfg.fov_deg.to_radians() / (n - 1) as f64,
                max_range_m: Some(cfg.max_range_m),
                ranges_m: s.ranges_m.clone(),
                primary: s.side == LaserSide::Front,
            }
        })
        .collect()
}

fn truth_of(run: &SimulatedRun) -> Vec<(f64, Pose2)> {
    run.scans
        .iter()
        .map(|s| (s.timestamp_s, s.true_pose))
        .collect()
}

fn floor_run() -> SimulatedRun {
    let world = World::from_toml(FLOOR, "l_floor").expect("world");
    simulate(&world, &SimConfig::default(), &NoProgress).expect("tour")
}

#[test]
fn the_path_of_a_simulated_tour_is_within_three_centimetres() {
    let run = floor_run();
    let scans = scans_of(&run);
    let result = run_slam(
        &scans,
        &SlamConfig {
            particles: 10,
            ..SlamConfig::default()
        },
        &NoProgress,
    )
    .expect("slam");
    assert_eq!(
        result.trajectory.len(),
        scans.iter().filter(|s| s.primary).count()
    );
    let e =
        evaluate_trajectory(&result.trajectory, &truth_of(&run), 1e-6, 1.0).expect("comparable");
    let odometry: Vec<(f64, Pose2)> = run
        .scans
        .iter()
        .filter(|s| s.side == LaserSide::Front)
        .map(|s| (s.timestamp_s, s.odom_pose))
        .collect();
    let raw = evaluate_trajectory(&odometry, &truth_of(&run), 1e-6, 1.0).expect("comparable");
    assert!(
        e.ate_rmse_m < 0.03 && e.rotation_rmse_deg < 1.0,
        "SLAM {e:?}"
    );
    assert!(
        raw.ate_rmse_m > 2.0 * e.ate_rmse_m,
        "odometry {} m vs SLAM {} m",
        raw.ate_rmse_m,
        e.ate_rmse_m
    );
}

#[test]
fn the_same_seed_gives_the_same_result() {
    let run = floor_run();
    let scans = scans_of(&run);
    let cfg = SlamConfig {
        particles: 4,
        ..SlamConfig::default()
    };
    let a = run_slam(&scans, &cfg, &NoProgress).expect("slam");
    let b = run_slam(&scans, &cfg, &NoProgress).expect("slam");
    assert_eq!(a.trajectory, b.trajectory);
    assert_eq!(a.map.observed_bounds(), b.map.observed_bounds());
}

#[test]
fn invalid_ranges_are_ignored_and_no_scans_is_an_error() {
    let run = floor_run();
    let mut scans = scans_of(&run);
    for (i, s) in scans.iter_mut().enumerate() {
        let n = s.ranges_m.len();
        s.ranges_m[i % n] = f32::NAN;
        s.ranges_m[(i * 7) % n] = f32::INFINITY;
        s.ranges_m[(i * 13) % n] = -1.0;
    }
    let result = run_slam(
        &scans,
        &SlamConfig {
            particles: 4,
            ..SlamConfig::default()
        },
        &NoProgress,
    )
    .expect("slam");
    let e =
        evaluate_trajectory(&result.trajectory, &truth_of(&run), 1e-6, 1.0).expect("comparable");
    assert!(e.ate_rmse_m < 0.05, "{e:?}");
    assert!(matches!(
        run_slam(&[], &SlamConfig::default(), &NoProgress),
        Err(SlamError::NoScans)
    ));
}
