//! `hybridmap demo`: the pipeline on the embedded office.

use super::simulate::{print_summary, simulate_to};
use super::slam::slam_log;
use anyhow::Result;
use hybridmap_eval::evaluate_trajectory;
use hybridmap_sim::{LaserSide, SimConfig};
use hybridmap_slam::SlamConfig;
use hybridmap_world::{World, embedded_world};
use std::path::PathBuf;

/// Options of `hybridmap demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Where the demo writes its outputs (replaced if it exists).
    #[arg(long, default_value = "demo-out", value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs `hybridmap demo`: simulates the office tour into `DIR/run`, maps it with grid SLAM
/// into `DIR/slam`, and prints what came out against the truth.
pub fn run(args: &Args) -> Result<()> {
    let text = embedded_world("office")
        .ok_or_else(|| anyhow::anyhow!("the office world is not embedded"))?;
    let world = World::from_toml(text, "office")?;
    let cfg = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let run_dir = args.out.join("run");
    let (summary, run, sim_s) = simulate_to(&world, &cfg, &run_dir, true)?;
    print_summary(&world, &run, &summary, sim_s);

    let slam_dir = args.out.join("slam");
    let slam_cfg = SlamConfig {
        seed: args.seed,
        ..SlamConfig::default()
    };
    let (result, slam_s) = slam_log(&run_dir.join("log.clf"), &slam_cfg, &slam_dir)?;
    let truth: Vec<_> = run
        .scans
        .iter()
        .filter(|s| s.side == LaserSide::Front)
        .map(|s| (s.timestamp_s, s.true_pose))
        .collect();
    let odometry: Vec<_> = run
        .scans
        .iter()
        .filter(|s| s.side == LaserSide::Front)
        .map(|s| (s.timestamp_s, s.odom_pose))
        .collect();
    let e = evaluate_trajectory(&result.trajectory, &truth, 1e-6, 1.0)?;
    let raw = evaluate_trajectory(&odometry, &truth, 1e-6, 1.0)?;
    println!(
        "grid SLAM    {} particles, {:.1} s ({:.0} scans/s): ATE {:.3} m, heading {:.2} deg (odometry alone: {:.3} m, {:.2} deg)",
        slam_cfg.particles,
        slam_s,
        result.stats.scans as f64 / slam_s.max(1e-9),
        e.ate_rmse_m,
        e.rotation_rmse_deg,
        raw.ate_rmse_m,
        raw.rotation_rmse_deg
    );
    println!("map written  {}", slam_dir.join("map.png").display());
    Ok(())
}
