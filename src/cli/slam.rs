//! `hybridmap slam`: grid SLAM over a CARMEN log; writes the map and the trajectory.

use super::input::InputArgs;
use super::progress::Bars;
use anyhow::Result;
use hybridmap_formats::carmen::{ReadOptions, read_log};
use hybridmap_formats::map_server::{write_map, write_png};
use hybridmap_formats::out_dir::{check_replaceable, write_whole};
use hybridmap_formats::tum::{StampedPose, write_tum};
use hybridmap_pipeline::laser_log::range_scans;
use hybridmap_pipeline::occupancy::occupancy_map;
use hybridmap_slam::{SlamConfig, SlamError, SlamResult, run_slam};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `hybridmap slam`.
#[derive(clap::Args)]
pub struct Args {
    /// The CARMEN log (`.clf`, `.log`, optionally `.gz`); FLASER scans give the poses, RLASER
    /// scans join them.
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// Output folder: map.pgm, map.yaml, map.png, trajectory.tum.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Number of particles [default: 30].
    #[arg(long)]
    pub particles: Option<usize>,
    /// Grid cell size, metres [default: 0.035].
    #[arg(long, value_name = "M")]
    pub resolution: Option<f64>,
    /// Seed of every random draw; same log and seed, same map and trajectory [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Filter settings (TOML with the fields of `hybridmap_slam::SlamConfig`; missing ones keep
    /// their defaults; the flags above override it).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Bounds on what the log may hold.
    #[command(flatten)]
    pub input: InputArgs,
    /// Replace the output folder if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Runs SLAM on a log file and writes its outputs into the folder `out` (which must not
/// exist unless `replace`); returns the result and the seconds the filter took.
pub fn slam_log(
    log_path: &Path,
    read: &ReadOptions,
    cfg: &SlamConfig,
    out: &Path,
    replace: bool,
) -> Result<(SlamResult, f64)> {
    check_replaceable(out, replace)?;
    let log = read_log(log_path, *read)?;
    for w in &log.warnings {
        eprintln!("warning: skipped {w}");
    }
    let input = range_scans(&log);
    for (line, why) in &input.skipped {
        eprintln!("warning: {} line {line}: {why}", log_path.display());
    }
    let bars = Bars::new();
    let started = Instant::now();
    let result = run_slam(&input.scans, cfg, &bars).map_err(|e| {
        // The scan the error names, by its line in the log.
        let line = match &e {
            SlamError::MapTooLarge { scan, .. } | SlamError::NonFinitePose { scan, .. } => {
                input.lines.get(*scan).copied()
            }
            _ => None,
        };
        let at = line.map_or_else(String::new, |n| format!(" line {n}"));
        anyhow::Error::new(e).context(format!("grid SLAM on {}{at}", log_path.display()))
    })?;
    let seconds = started.elapsed().as_secs_f64();
    bars.finish();

    let map = occupancy_map(&result.map, cfg.occupied_ratio);
    let poses: Vec<StampedPose> = result
        .trajectory
        .iter()
        .map(|(t, p)| StampedPose::from_planar(*t, *p))
        .collect();
    write_whole(out, replace, |dir| -> Result<()> {
        write_map(&dir.join("map.yaml"), &map)?;
        write_png(&dir.join("map.png"), &map)?;
        write_tum(&dir.join("trajectory.tum"), &poses)?;
        Ok(())
    })?;
    Ok((result, seconds))
}

/// Runs `hybridmap slam`.
pub fn run(args: &Args) -> Result<()> {
    let base = super::read_config::<SlamConfig>(args.config.as_deref())?;
    let cfg = SlamConfig {
        particles: args.particles.unwrap_or(base.particles),
        resolution_m: args.resolution.unwrap_or(base.resolution_m),
        seed: args.seed.unwrap_or(base.seed),
        ..base
    };
    let (result, seconds) = slam_log(
        &args.log,
        &args.input.read_options(),
        &cfg,
        &args.out,
        args.force,
    )?;
    let s = &result.stats;
    println!(
        "scans        {} ({} filter updates, {} resamplings)",
        s.scans, s.updates, s.resamples
    );
    println!(
        "particles    {} at {} m cells",
        cfg.particles, cfg.resolution_m
    );
    println!(
        "time         {seconds:.2} s, {:.0} scans/s",
        s.scans as f64 / seconds.max(1e-9)
    );
    if cfg.walls.enabled {
        println!(
            "walls        {} mapped; {} of {} updates corrected by them",
            s.walls, s.wall_corrections, s.updates
        );
    }
    if cfg.graph.enabled {
        let g = &s.graph;
        if g.kept_filter_path {
            println!(
                "pose graph   {} loop closures of {} candidates agree with the filter's path: kept",
                g.loop_closures, g.loop_candidates
            );
        } else {
            println!(
                "pose graph   {} loop closures of {} candidates; path optimized in {} iterations",
                g.loop_closures, g.loop_candidates, g.iterations
            );
        }
    }
    println!(
        "map memory   {:.1} MiB of tiles over all particles",
        s.map_bytes as f64 / (1 << 20) as f64
    );
    println!(
        "written      {}/{{map.pgm, map.yaml, map.png, trajectory.tum}}",
        args.out.display()
    );
    Ok(())
}
