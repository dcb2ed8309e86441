//! `hybridmap eval`: results against ground truth.

use anyhow::Result;
use hybridmap_eval::evaluate_trajectory;
use hybridmap_formats::tum::read_tum;
use std::path::PathBuf;

/// Options of `hybridmap eval`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Trajectory errors: ATE (RMSE after the best SE(2) alignment) and relative errors per metre.
    Trajectory {
        /// The estimated trajectory (TUM).
        estimate: PathBuf,
        /// The true trajectory (TUM).
        truth: PathBuf,
        /// Largest time difference for two poses to be compared, seconds.
        #[arg(long, default_value_t = 0.02)]
        max_dt: f64,
        /// Length of the stretches for relative errors, metres.
        #[arg(long, default_value_t = 1.0)]
        segment: f64,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `hybridmap eval`.
pub fn run(args: &Args) -> Result<()> {
    match &args.what {
        What::Trajectory {
            estimate,
            truth,
            max_dt,
            segment,
            json,
        } => {
            let planar = |path: &PathBuf| -> Result<Vec<(f64, hybridmap_geometry::Pose2)>> {
                let mut poses: Vec<_> = read_tum(path)?
                    .iter()
                    .map(|p| (p.timestamp_s, p.planar()))
                    .collect();
                poses.sort_by(|a, b| a.0.total_cmp(&b.0));
                Ok(poses)
            };
            let e = evaluate_trajectory(&planar(estimate)?, &planar(truth)?, *max_dt, *segment)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&e)?);
            } else {
                println!("poses compared      {}", e.matched);
                println!("path length         {:.2} m", e.path_length_m);
                println!(
                    "ATE RMSE            {:.4} m (max {:.4} m)",
                    e.ate_rmse_m, e.ate_max_m
                );
                println!("rotation RMSE       {:.3} deg", e.rotation_rmse_deg);
                println!(
                    "relative error      {:.4} m/m, {:.4} deg/m (over {segment} m stretches)",
                    e.relative_translation_per_m, e.relative_rotation_deg_per_m
                );
            }
            Ok(())
        }
    }
}
