//! `hybridmap simulate`: tour a world with the simulated robot and write the run directory.

use super::progress::Bars;
use anyhow::{Context, Result};
use hybridmap::plan_world::segmented_plan_world;
use hybridmap::run_dir::{RunSummary, write_run};
use hybridmap_sim::{SimConfig, SimulatedRun, simulate};
use hybridmap_world::{EMBEDDED_WORLDS, FloorPlan, World, embedded_world};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `hybridmap simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// The world: the name of an embedded world (`office`, `lab_floor`), a world file
    /// (`.toml`), or a floor plan to extrude into walls: a ROS map (`.yaml`) or an image
    /// (`.png`, `.pgm`; pixels of at least 250 are free, all others solid). A plan is cut
    /// into rooms as `hybridmap rooms` does, and the robot scans once in each room.
    #[arg(
        long,
        default_value = "office",
        value_name = "office|lab_floor|FILE.toml|MAP.yaml|PLAN.png"
    )]
    pub world: String,
    /// Pixel size of a floor-plan image given as the world, metres.
    #[arg(long, default_value_t = 0.05, value_name = "M")]
    pub plan_resolution: f64,
    /// The same floor plan with furniture drawn in (an image of the same size): pixels solid
    /// only there become tables, chairs, shelves and boxes of plausible heights.
    #[arg(long, value_name = "PLAN.png")]
    pub plan_furniture: Option<PathBuf>,
    /// Seed of every random draw (sensor noise, odometry drift); same seed, same run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Let the world's people walk through the scene.
    #[arg(long)]
    pub people: bool,
    /// Robot and sensor settings (TOML, the fields of `config.json`; missing ones keep their defaults).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// The run directory to write.
    #[arg(long, value_name = "RUN_DIR")]
    pub out: PathBuf,
    /// Replace the run directory if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Loads an embedded world by name, a world file, or a floor plan (map_server YAML or image)
/// segmented into rooms and extruded into walls, furnished from `plan_furniture` if given.
pub fn load_world(
    spec: &str,
    plan_resolution_m: f64,
    plan_furniture: Option<&Path>,
) -> Result<World> {
    if let Some(text) = embedded_world(spec) {
        refuse_furniture(plan_furniture, spec)?;
        return Ok(World::from_toml(text, spec)?);
    }
    let path = Path::new(spec);
    if !path.exists() {
        anyhow::bail!(
            "world '{spec}' is neither an embedded world ({}) nor an existing file",
            EMBEDDED_WORLDS.join(", ")
        );
    }
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plan".into());
    if extension == "yaml" || extension == "yml" {
        refuse_furniture(plan_furniture, spec)?;
        let map = hybridmap_formats::map_server::read_map(path)?;
        // map_server rows start at the bottom; plans are read top row first.
        let pixels: Vec<u8> = (0..map.height)
            .rev()
            .flat_map(|r| {
                map.cells[r * map.width..(r + 1) * map.width]
                    .iter()
                    .map(|&c| if c == 0 { 255 } else { 0 })
            })
            .collect();
        let plan = FloorPlan {
            width: map.width,
            height: map.height,
            pixels: &pixels,
            resolution_m: map.resolution_m,
            free_threshold: 250,
            furnished: None,
        };
        return Ok(segmented_plan_world(&name, &plan, PLAN_CEILING_M)?);
    }
    if extension == "png" || extension == "pgm" {
        if !(plan_resolution_m.is_finite() && plan_resolution_m > 0.0) {
            anyhow::bail!(
                "--plan-resolution must be a positive number of metres, not {plan_resolution_m}"
            );
        }
        let (width, height, pixels) = hybridmap_formats::map_server::read_grayscale(path)?;
        let furnished = match plan_furniture {
            Some(f) => {
                let (fw, fh, fp) = hybridmap_formats::map_server::read_grayscale(f)?;
                if (fw, fh) != (width, height) {
                    anyhow::bail!(
                        "{}: a furnished plan of {fw} x {fh} pixels for the plan {} of {width} x \
                         {height}: both must be the same size",
                        f.display(),
                        path.display()
                    );
                }
                Some(fp)
            }
            None => None,
        };
        let plan = FloorPlan {
            width,
            height,
            pixels: &pixels,
            resolution_m: plan_resolution_m,
            free_threshold: 250,
            furnished: furnished.as_deref(),
        };
        return Ok(segmented_plan_world(&name, &plan, PLAN_CEILING_M)?);
    }
    refuse_furniture(plan_furniture, spec)?;
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the world file {}", path.display()))?;
    Ok(World::from_toml(&text, &path.display().to_string())?)
}

/// Ceiling height of a world made from a floor plan, metres.
const PLAN_CEILING_M: f64 = 2.8;

/// `--plan-furniture` is for floor-plan images only.
fn refuse_furniture(plan_furniture: Option<&Path>, spec: &str) -> Result<()> {
    match plan_furniture {
        Some(f) => anyhow::bail!(
            "--plan-furniture {} furnishes a floor-plan image (.png, .pgm), and '{spec}' is none",
            f.display()
        ),
        None => Ok(()),
    }
}

/// The simulation settings from the options.
pub fn config(args: &Args) -> Result<SimConfig> {
    let mut cfg = super::read_config::<SimConfig>(args.config.as_deref())?;
    cfg.seed = args.seed;
    cfg.people |= args.people;
    Ok(cfg)
}

/// Simulates and writes the run; returns what was written and the run itself.
pub fn simulate_to(
    world: &World,
    cfg: &SimConfig,
    out: &Path,
    force: bool,
) -> Result<(RunSummary, SimulatedRun, f64)> {
    let bars = Bars::new();
    let started = Instant::now();
    let run = simulate(world, cfg, &bars)?;
    bars.finish();
    let sim_s = started.elapsed().as_secs_f64();
    for why in &run.tour.skipped_rooms {
        eprintln!("warning: left out of the tour: {why}");
    }
    let summary = write_run(&run, world, out, force)?;
    Ok((summary, run, sim_s))
}

/// Prints what a run holds.
pub fn print_summary(world: &World, run: &SimulatedRun, summary: &RunSummary, sim_s: f64) {
    let n = summary.points_per_stop.len().max(1);
    let mean = summary.points_per_stop.iter().sum::<usize>() / n;
    println!(
        "world        {} ({} rooms, {} doors, {} surfaces)",
        world.name,
        world.rooms.len(),
        world.doors.len(),
        world.surfaces.len()
    );
    println!(
        "tour         {:.1} m in {:.1} s, {} scan stops",
        run.tour.length_m,
        run.tour.duration_s,
        run.stops.len()
    );
    println!(
        "planar scans {} (front and rear, {} beams each)",
        summary.scans, run.config.planar.beams
    );
    println!(
        "3D points    {} in all, {} per stop on average",
        run.point_count(),
        mean
    );
    println!("simulated in {sim_s:.2} s");
    println!("run written  {}", summary.dir.display());
}

/// Runs `hybridmap simulate`.
pub fn run(args: &Args) -> Result<()> {
    let world = load_world(
        &args.world,
        args.plan_resolution,
        args.plan_furniture.as_deref(),
    )?;
    let cfg = config(args)?;
    let (summary, run, sim_s) = simulate_to(&world, &cfg, &args.out, args.force)?;
    print_summary(&world, &run, &summary, sim_s);
    Ok(())
}
