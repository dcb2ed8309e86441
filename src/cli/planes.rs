//! `hybridmap planes`: planes from 3D scans, classified, and the room outline.

use anyhow::{Context, Result};
use hybridmap::planes_out::{OUTPUT_FILES, ScanOutputs, write_outputs};
use hybridmap::run_dir::load_stop_truth;
use hybridmap::scan_input::{InputOptions, is_index, load_scans};
use hybridmap_eval::plane_map::{Evaluation, evaluate};
use hybridmap_formats::out_dir::check_replaceable;
use hybridmap_planes::{PlaneLabel, PlaneMap, PlanesConfig, ScanSet, pipeline};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `hybridmap planes`.
#[derive(clap::Args)]
pub struct Args {
    /// Point clouds (PCD, PLY, XYZ; merged by their VIEWPOINT) or a run directory's
    /// `sweeps.json` (merged by the stops' poses).
    #[arg(required = true, value_name = "CLOUD")]
    pub inputs: Vec<PathBuf>,
    /// Where to write planes.json, segmented.pcd, planes.ply and outline.svg.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Edge of the cells of the first pass, metres (default 0.5).
    #[arg(long, value_name = "M")]
    pub cell: Option<f64>,
    /// Only these stops of a sweeps.json, e.g. `0,3`.
    #[arg(long, value_delimiter = ',', value_name = "N,...")]
    pub stops: Vec<usize>,
    /// Where the sensor sits in each cloud's own frame, `x,y,z` metres (default: the run's
    /// scanner mount for a sweeps.json, the cloud frame's origin for a cloud).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "X,Y,Z",
        allow_negative_numbers = true
    )]
    pub sensor: Option<Vec<f64>>,
    /// Seed of the RANSAC draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Plane settings (TOML with the fields of the planes config; missing ones keep their defaults).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Score against the run's truth (for a sweeps.json of a simulated run): writes
    /// evaluation.json and prints precision, recall, label accuracy and rectangle errors.
    #[arg(long)]
    pub evaluate: bool,
    /// Print the time each step of the extraction took.
    #[arg(long)]
    pub timings: bool,
    /// Replace the output folder if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The plane settings from the options.
fn config(args: &Args) -> Result<PlanesConfig> {
    let mut cfg = super::read_config::<PlanesConfig>(args.config.as_deref())?;
    if let Some(cell) = args.cell {
        cfg.cell_m = cell;
    }
    cfg.seed = args.seed;
    Ok(cfg)
}

/// Runs `hybridmap planes`.
pub fn run(args: &Args) -> Result<()> {
    let started = Instant::now();
    let cfg = config(args)?;
    let options = InputOptions {
        stops: args.stops.clone(),
        sensor_m: match args.sensor.as_deref() {
            None => None,
            Some(&[x, y, z]) => Some([x, y, z]),
            Some(v) => anyhow::bail!("--sensor takes three numbers, x,y,z, not {}", v.len()),
        },
    };
    check_replaceable(&args.out, args.force)?;
    let loaded = load_scans(&args.inputs, &options)?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let set = &loaded.set;
    let load_s = started.elapsed().as_secs_f64();

    let t = Instant::now();
    let map = pipeline(set, &cfg)?;
    let extract_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let evaluation = if args.evaluate {
        let index = args
            .inputs
            .iter()
            .find(|p| is_index(p))
            .context("--evaluate needs a run directory's sweeps.json")?;
        anyhow::ensure!(
            args.inputs.len() == 1,
            "--evaluate takes a single sweeps.json as input"
        );
        Some(evaluate(&map, &load_stop_truth(index, &args.stops)?))
    } else {
        None
    };
    let input = ScanOutputs {
        set,
        channels: &loaded.channels,
        map: &map,
    };
    write_outputs(&args.out, args.force, &input, evaluation.as_ref())?;
    let write_s = t.elapsed().as_secs_f64();

    print_summary(loaded.scans.len(), set, &map, evaluation.as_ref());
    println!(
        "time         load {:.3} s, extract {:.3} s, write {:.3} s",
        load_s, extract_s, write_s
    );
    if args.timings {
        for (step, s) in &map.stats.step_s {
            println!("  {:>8.1} ms  {step}", s * 1e3);
        }
    }
    println!(
        "written      {} ({})",
        args.out.display(),
        OUTPUT_FILES.join(", ")
    );
    Ok(())
}

/// Prints what the planes are: their labels, up, the room and the scores when evaluated.
fn print_summary(scans: usize, set: &ScanSet, map: &PlaneMap, evaluation: Option<&Evaluation>) {
    println!("input        {} scans, {} points", scans, set.points.len());
    // Where the beams were taken to start: the outline's rays and the merge depend on it.
    if let [only] = set.scans.as_slice() {
        let s = only.sensor_m;
        println!("sensor       ({:.2}, {:.2}, {:.2})", s.x, s.y, s.z);
    } else if let (Some(first), Some(last)) = (set.scans.first(), set.scans.last()) {
        let (a, b) = (first.sensor_m, last.sensor_m);
        println!(
            "sensor       ({:.2}, {:.2}, {:.2}) for the first scan ... ({:.2}, {:.2}, {:.2}) for the last",
            a.x, a.y, a.z, b.x, b.y, b.z
        );
    }
    println!(
        "planes       {} ({} points on planes)",
        map.planes.len(),
        map.point_planes.iter().filter(|&&p| p >= 0).count()
    );
    for label in PlaneLabel::ALL {
        let n = map.planes.iter().filter(|p| p.label == label).count();
        if n > 0 {
            println!("  {:<12} {n}", label.as_str());
        }
    }
    println!(
        "up           [{:.3}, {:.3}, {:.3}] ({})",
        map.up.x,
        map.up.y,
        map.up.z,
        if map.up_given {
            "from the sensor pose"
        } else {
            "estimated from the planes"
        }
    );
    match map.outline.room {
        Some(r) => println!(
            "room         center ({:.3}, {:.3}), {:.3} x {:.3} m, yaw {:.2} deg",
            r.center[0],
            r.center[1],
            r.width,
            r.depth,
            r.yaw.to_degrees()
        ),
        None => println!("room         no rectangle"),
    }
    if let Some(e) = evaluation {
        println!(
            "detection    precision {:.3}, recall {:.3} ({} correct of {} found, {} true; planes of >= {} points)",
            e.detection.precision,
            e.detection.recall,
            e.detection.correct,
            e.detection.found,
            e.detection.truth,
            e.min_points
        );
        println!(
            "labels       {:.4} of floor, ceiling, wall and table points right",
            e.label_accuracy
        );
        if let Some(r) = e.room_errors {
            println!(
                "room errors  center {:.3} m, width {:.3} m, depth {:.3} m, yaw {:.2} deg",
                r.center_m, r.width_m, r.depth_m, r.yaw_deg
            );
        }
    }
}
