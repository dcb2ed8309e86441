//! `hybridmap demo`: the pipeline on the embedded office.

use super::simulate::{print_summary, simulate_to};
use anyhow::Result;
use hybridmap_sim::SimConfig;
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

/// Runs `hybridmap demo`: simulates the office tour into `DIR/run` and prints a summary.
pub fn run(args: &Args) -> Result<()> {
    let text = embedded_world("office")
        .ok_or_else(|| anyhow::anyhow!("the office world is not embedded"))?;
    let world = World::from_toml(text, "office")?;
    let cfg = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let (summary, run, sim_s) = simulate_to(&world, &cfg, &args.out.join("run"), true)?;
    print_summary(&world, &run, &summary, sim_s);
    Ok(())
}
