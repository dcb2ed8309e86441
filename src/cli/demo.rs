//! `hybridmap demo`: the whole pipeline on the embedded office.

use super::input::InputArgs;
use super::map::map_run;
use super::simulate::{print_summary, simulate_to};
use anyhow::Result;
use hybridmap_pipeline::MapConfig;
use hybridmap_sim::SimConfig;
use hybridmap_world::{EMBEDDED_WORLDS, World, embedded_world};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `hybridmap demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Where the demo writes its outputs (replaced if it exists).
    #[arg(long, default_value = "demo-out", value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The embedded world to tour.
    #[arg(
        long,
        default_value = "office",
        value_name = "NAME",
        value_parser = clap::builder::PossibleValuesParser::new(EMBEDDED_WORLDS)
    )]
    pub world: String,
}

/// Runs `hybridmap demo`: simulates the tour into `DIR/run`, runs the pipeline on it into
/// `DIR/map`, and prints the figures against the truth and where the report is.
pub fn run(args: &Args) -> Result<()> {
    let started = Instant::now();
    let text = embedded_world(&args.world)
        .ok_or_else(|| anyhow::anyhow!("no embedded world named {:?}", args.world))?;
    let world = World::from_toml(text, &args.world)?;
    let cfg = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let run_dir = args.out.join("run");
    let (summary, run, sim_s) = simulate_to(&world, &cfg, &run_dir, true)?;
    print_summary(&world, &run, &summary, sim_s);

    let mut map_cfg = MapConfig::default();
    map_cfg.slam.seed = args.seed;
    map_cfg.planes.seed = args.seed;
    map_run(
        &run_dir,
        &args.out.join("map"),
        true,
        &InputArgs::default().read_options(),
        &map_cfg,
    )?;
    println!(
        "demo done in {:.1} s; open {} in a browser",
        started.elapsed().as_secs_f64(),
        args.out.join("map").join("report.html").display()
    );
    Ok(())
}
