//! `hybridmap map`: the whole pipeline on a recorded run, with its report.

use super::input::InputArgs;
use super::progress::Bars;
use anyhow::{Context, Result};
use hybridmap::map_out::{Extras, write_outputs};
use hybridmap::run_dir;
use hybridmap_eval::{MapEvaluation, evaluate_map};
use hybridmap_formats::carmen::ReadOptions;
use hybridmap_pipeline::{HybridRun, MapConfig};
use hybridmap_render::report_html;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `hybridmap map`.
#[derive(clap::Args)]
pub struct Args {
    /// The run: a directory with `log.clf`, `sweeps.json` and `sweeps/` (as `hybridmap
    /// simulate` writes it); scored against its `truth/` when it has one.
    #[arg(value_name = "RUN_DIR")]
    pub run: PathBuf,
    /// Output folder (see README: maps, trajectory, planes, topology, report.html).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace the output folder if it exists.
    #[arg(long)]
    pub force: bool,
    /// Seed of every random draw (SLAM, RANSAC) [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Settings (TOML with the sections slam, planes, walls, hybrid, topology, refine).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Bounds on what the run's log may hold.
    #[command(flatten)]
    pub input: InputArgs,
}

/// Runs the pipeline on `run` into `out` and prints its summary; returns what it made.
pub fn map_run(
    run: &Path,
    out: &Path,
    replace: bool,
    read: &ReadOptions,
    cfg: &MapConfig,
) -> Result<(HybridRun, Option<MapEvaluation>)> {
    hybridmap_formats::out_dir::check_replaceable(out, replace)?;
    let t = Instant::now();
    let loaded = run_dir::load(run, read)?;
    let load_s = t.elapsed().as_secs_f64();
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let bars = Bars::new();
    let result = hybridmap_pipeline::run(loaded.input, cfg, &bars)
        .with_context(|| format!("the hybrid map of {}", run.display()))?;
    bars.finish();
    for w in &result.warnings {
        eprintln!("warning: {w}");
    }
    let t = Instant::now();
    let evaluation = loaded
        .truth
        .as_ref()
        .map(|truth| evaluate_map(truth, &result))
        .transpose()
        .with_context(|| format!("scoring against {}", run.join("truth").display()))?;
    let eval_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let name = run
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| run.display().to_string());
    let mut routes = hybridmap::example_route::hybrid_routes(&result);
    let example = hybridmap::example_route::example_route(
        &result,
        &mut routes,
        loaded.truth.as_ref().zip(evaluation.as_ref()),
    );
    let html = report_html(&name, &result, evaluation.as_ref(), example.as_ref())?;
    let extras = Extras {
        evaluation: evaluation.as_ref(),
        report_html: &html,
        routes: &routes,
    };
    write_outputs(out, replace, &result, &extras)?;
    let write_s = t.elapsed().as_secs_f64();
    print_summary(&result, evaluation.as_ref(), [load_s, eval_s, write_s]);
    if let Some(e) = &example {
        println!(
            "route        example {}: hybrid {}; 2D alone {}",
            e.between,
            e.hybrid.describe(),
            e.planar.describe()
        );
    }
    println!("wrote        {}", hybridmap_formats::out_dir::contents(out));
    println!("report       {}", out.join("report.html").display());
    Ok((result, evaluation))
}

/// Prints the stages' times (`[load, evaluation, writing]` around the pipeline's) and the
/// figures of the map, and of its evaluation when the run has a truth.
fn print_summary(run: &HybridRun, e: Option<&MapEvaluation>, [load_s, eval_s, write_s]: [f64; 3]) {
    println!("  {load_s:>8.3} s  loading the run");
    for (name, s) in &run.stage_s {
        println!("  {:>8.3} s  {name}", s);
    }
    println!("  {eval_s:>8.3} s  evaluation");
    println!("  {write_s:>8.3} s  report and files");
    println!(
        "stops        {}, {} wall views fused into {} walls; {} places",
        run.stops.len(),
        run.wall_views.len(),
        run.walls.len(),
        run.places.len()
    );
    println!(
        "rooms        {} rooms, {} doors ({} rectangle sides moved to 3D walls); 2D alone: {} rooms, {} doors",
        run.topology.rooms.len(),
        run.topology.doors.len(),
        run.pushes,
        run.topology_2d.rooms.len(),
        run.topology_2d.doors.len()
    );
    let Some(e) = e else {
        return;
    };
    println!(
        "pose         ATE {:.3} m, heading {:.2} deg",
        e.pose.ate_rmse_m, e.pose.rotation_rmse_deg
    );
    for (what, t) in [("2D alone", &e.topology_2d), ("hybrid", &e.topology)] {
        println!(
            "{:<12} rooms {}/{} ({} extra), doors {}/{} ({} extra), rectangle IoU min {:.3}, mean {:.3}",
            what,
            t.rooms_found,
            t.rooms.len(),
            t.extra_rooms,
            t.doors_found,
            t.doors.len(),
            t.extra_doors,
            t.min_iou,
            t.mean_iou
        );
    }
    println!(
        "walls        recall by length {:.1} % (2D alone {:.1} %) of {:.1} m",
        100.0 * e.walls.recall,
        100.0 * e.walls_2d.recall,
        e.walls.true_m
    );
    println!(
        "tables       {} of {} found ({} of the {} observable), {} extra; height error max {:.3} m, mean {:.3} m",
        e.tables.found,
        e.tables.true_tables,
        e.tables.observable_found,
        e.tables.observable,
        e.tables.extra,
        e.tables.max_height_error_m,
        e.tables.mean_height_error_m
    );
    println!(
        "planes       precision {:.3}, recall {:.3}, label accuracy {:.4}",
        e.planes.detection.precision, e.planes.detection.recall, e.planes.label_accuracy
    );
    if e.people.cells > 0 {
        println!(
            "people       {} of the {} cells people were seen in are obstacles in the hybrid grid",
            e.people.left_in_hybrid, e.people.cells
        );
    }
}

/// Runs `hybridmap map`.
pub fn run(args: &Args) -> Result<()> {
    let mut cfg: MapConfig = super::read_config(args.config.as_deref())?;
    if let Some(seed) = args.seed {
        cfg.slam.seed = seed;
        cfg.planes.seed = seed;
    }
    map_run(
        &args.run,
        &args.out,
        args.force,
        &args.input.read_options(),
        &cfg,
    )?;
    Ok(())
}
