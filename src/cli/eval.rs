//! `hybridmap eval`: results against ground truth.

use super::input::MotionArgs;
use anyhow::Result;
use hybridmap_eval::segmentation::{
    DoorScores, RoomScores, door_scores, doors_of_labels, label_components, room_scores, true_doors,
};
use hybridmap_eval::{TopologyScores, evaluate_trajectory, score_topology};
use hybridmap_formats::label_image::read_label_png;
use hybridmap_formats::map_server::read_grayscale;
use hybridmap_formats::tum::read_tum;
use std::path::{Path, PathBuf};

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
        /// A step between two poses of a trajectory beyond these limits is an error.
        #[command(flatten)]
        motion: MotionArgs,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Room segmentation scores as the IPA benchmark computes them (per-room recall and
    /// precision), and the door F1 when the plain map is given.
    Rooms {
        /// The segmentation: a label image (16-bit ids as `hybridmap rooms` writes, 8-bit
        /// ids, or one colour per room), 0 = no room.
        rooms: PathBuf,
        /// The ground truth: free pixels (above 250) cut into rooms by black lines across
        /// the doorways; 4-connected regions of at least 100 pixels are the rooms.
        truth: PathBuf,
        /// The plain map the truth was drawn on: where it is free and the truth is not, the
        /// truth's door lines are; found doors are where two rooms touch.
        #[arg(long, value_name = "MAP.png")]
        map: Option<PathBuf>,
        /// Cell size, metres, for the door matching distance.
        #[arg(long, value_name = "M", default_value_t = 0.05)]
        resolution: f64,
        /// A found door matches a true one within this distance, metres.
        #[arg(long, value_name = "M", default_value_t = 0.5)]
        door_tolerance: f64,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// A topological map against a simulated world's truth: rooms matched one to one by
    /// the IoU of their rectangles with the true rooms' free rectangles (between the faces
    /// of their walls), doors by their centers.
    Topology {
        /// The map: a `topology.json` as `hybridmap rooms` or `hybridmap map` writes it.
        topology: PathBuf,
        /// The truth: a run's `truth/world.json`.
        world: PathBuf,
        /// A room matches a true room from this IoU on.
        #[arg(long, value_name = "IOU", default_value_t = 0.5)]
        min_iou: f64,
        /// A found door matches a true one within this distance of its center, metres.
        #[arg(long, value_name = "M", default_value_t = 0.5)]
        door_tolerance: f64,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Routes on a map's grids against a simulated run's truth: random start and goal pairs
    /// in different true rooms, at least 0.5 m from any true obstacle and reachable in the
    /// truth; planned on the hybrid grid and on the planar grid alone, each path checked
    /// for collisions with the true obstacles in the robot's height band (0-1.2 m) and
    /// compared with the optimal path on the truth; a whole-building grid A* as the peer.
    Route {
        /// What `hybridmap map` wrote for the run.
        map_dir: PathBuf,
        /// The simulated run (its `truth/`).
        run_dir: PathBuf,
        /// Pairs to draw.
        #[arg(long, default_value_t = 200)]
        pairs: usize,
        /// Seed of the draws.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The robot's radius, metres.
        #[arg(long, default_value_t = hybridmap_nav::DEFAULT_RADIUS_M, value_name = "M")]
        radius: f64,
        /// The clearance routes keep beyond the radius, metres.
        #[arg(long, default_value_t = hybridmap_nav::DEFAULT_MARGIN_M, value_name = "M")]
        margin: f64,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `hybridmap eval`.
pub fn run(args: &Args) -> Result<()> {
    match &args.what {
        What::Route {
            map_dir,
            run_dir,
            pairs,
            seed,
            radius,
            margin,
            json,
        } => route(map_dir, run_dir, *pairs, *seed, [*radius, *margin], *json),
        What::Trajectory {
            estimate,
            truth,
            max_dt,
            segment,
            motion,
            json,
        } => {
            let limits = motion.limits();
            let e = evaluate_trajectory(
                &planar_poses(estimate, &limits)?,
                &planar_poses(truth, &limits)?,
                *max_dt,
                *segment,
            )?;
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
        What::Rooms {
            rooms,
            truth,
            map,
            resolution,
            door_tolerance,
            json,
        } => {
            for (name, v) in [
                ("--resolution", *resolution),
                ("--door-tolerance", *door_tolerance),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    anyhow::bail!("{name} {v} is not a positive length");
                }
            }
            let e = evaluate_rooms(rooms, truth, map.as_deref(), *resolution, *door_tolerance)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&e)?);
            } else {
                let r = &e.rooms;
                println!("rooms found   {} (truth {})", r.found_rooms, r.true_rooms);
                println!("recall        {:.1} %", 100.0 * r.recall);
                println!("precision     {:.1} %", 100.0 * r.precision);
                if let Some(d) = &e.doors {
                    println!(
                        "doors         {} found, {} true, {} matched: precision {:.3}, recall {:.3}, F1 {:.3}",
                        d.found_doors, d.true_doors, d.matched, d.precision, d.recall, d.f1
                    );
                }
            }
            Ok(())
        }
        What::Topology {
            topology,
            world,
            min_iou,
            door_tolerance,
            json,
        } => {
            let s = evaluate_topology(topology, world, *min_iou, *door_tolerance)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&s)?);
            } else {
                print_topology_scores(&s);
            }
            Ok(())
        }
    }
}

/// Scores `topology.json` against `world.json` (see `eval topology`).
pub fn evaluate_topology(
    topology: &Path,
    world: &Path,
    min_iou: f64,
    door_tolerance_m: f64,
) -> Result<TopologyScores> {
    let found = hybridmap::topology_out::read_topology_json(topology)?;
    let truth: hybridmap_eval::WorldTruth = hybridmap::run_dir::read_json(world)?;
    let (true_rooms, true_doors) = hybridmap_eval::topology_truth::true_topology(&truth);
    let (found_rooms, found_doors) = hybridmap::topology_out::found_in_file(&found);
    Ok(score_topology(
        &true_rooms,
        &true_doors,
        &found_rooms,
        &found_doors,
        min_iou,
        door_tolerance_m,
    ))
}

/// Prints topology scores as a table.
pub fn print_topology_scores(s: &TopologyScores) {
    println!("{:<16} {:>6} {:>7}", "room", "found", "IoU");
    for r in &s.rooms {
        let found = r.found_id.map_or("-".to_string(), |id| id.to_string());
        println!("{:<16} {:>6} {:>7.3}", r.name, found, r.iou);
    }
    println!(
        "rooms         {} of {} found, {} extra; rectangle IoU mean {:.3}, min {:.3}",
        s.rooms_found,
        s.rooms.len(),
        s.extra_rooms,
        s.mean_iou,
        s.min_iou
    );
    println!(
        "doors         {} of {} found, {} extra",
        s.doors_found,
        s.doors.len(),
        s.extra_doors
    );
}

/// Room and door scores of a segmentation.
#[derive(serde::Serialize)]
pub struct RoomEvaluation {
    /// Per-room recall and precision.
    pub rooms: RoomScores,
    /// Door detection, when the plain map was given.
    pub doors: Option<DoorScores>,
}

/// Scores the label image `rooms` against the ground truth image `truth` (see `eval rooms`).
pub fn evaluate_rooms(
    rooms: &Path,
    truth: &Path,
    map: Option<&Path>,
    resolution_m: f64,
    door_tolerance_m: f64,
) -> Result<RoomEvaluation> {
    let (w, h, found) = read_label_png(rooms)?;
    let (tw, th, truth_pixels) = read_grayscale(truth)?;
    if (tw, th) != (w, h) {
        anyhow::bail!(
            "{} is {w} x {h} pixels but {} is {tw} x {th}",
            rooms.display(),
            truth.display()
        );
    }
    let truth_free: Vec<bool> = truth_pixels.iter().map(|&v| v > 250).collect();
    let (truth_labels, _) = label_components(&truth_free, w, h, 100);
    let room_scores = room_scores(&found, &truth_labels);
    let doors = match map {
        None => None,
        Some(map) => {
            let (mw, mh, map_pixels) = read_grayscale(map)?;
            if (mw, mh) != (w, h) {
                anyhow::bail!(
                    "{} is {mw} x {mh} pixels but {} is {w} x {h}",
                    map.display(),
                    rooms.display()
                );
            }
            let map_free: Vec<bool> = map_pixels.iter().map(|&v| v > 250).collect();
            let true_doors = true_doors(&map_free, &truth_free, w, h, 3);
            let found_doors: Vec<(f64, f64)> = doors_of_labels(&found, w, h, 2)
                .into_iter()
                .map(|d| d.center)
                .collect();
            Some(door_scores(
                &found_doors,
                &true_doors,
                w,
                door_tolerance_m / resolution_m,
            ))
        }
    };
    Ok(RoomEvaluation {
        rooms: room_scores,
        doors,
    })
}

/// `hybridmap eval route`.
fn route(
    map_dir: &Path,
    run_dir: &Path,
    pairs: usize,
    seed: u64,
    [radius, margin]: [f64; 2],
    json: bool,
) -> Result<()> {
    use hybridmap::route_map::{Grid, load_route_map};
    use hybridmap_eval::route::{fine_frame, score_routes, true_obstacles};
    let limits = hybridmap_formats::motion_limits::MotionLimits::default();
    let alignment = evaluate_trajectory(
        &planar_poses(&map_dir.join("trajectory.tum"), &limits)?,
        &planar_poses(&run_dir.join("truth/trajectory.tum"), &limits)?,
        0.02,
        1.0,
    )?
    .alignment;
    let world: hybridmap_eval::WorldTruth =
        hybridmap::run_dir::read_json(&run_dir.join("truth/world.json"))?;
    let frame = hybridmap_formats::map_server::read_map(&map_dir.join("map_hybrid.yaml"))?;
    let obstacles = true_obstacles(&world, &alignment.inverse(), &frame);
    let fine = true_obstacles(&world, &alignment.inverse(), &fine_frame(&frame));
    let mut grids = vec![
        (
            "hybrid".to_string(),
            load_route_map(map_dir, Grid::Hybrid, radius, margin)?,
        ),
        (
            "2d".to_string(),
            load_route_map(map_dir, Grid::Planar, radius, margin)?,
        ),
    ];
    // Points the sweeps put on each true surface.
    let stop_truth = hybridmap::run_dir::load_stop_truth(&run_dir.join("truth/sweeps.json"), &[])?;
    let mut observed = vec![0usize; world.surfaces.len()];
    for &id in &stop_truth.surfaces {
        if let Some(n) = usize::try_from(id).ok().and_then(|i| observed.get_mut(i)) {
            *n += 1;
        }
    }
    let scores = score_routes(
        &world, &alignment, &obstacles, &fine, &observed, &mut grids, pairs, seed,
    );
    if json {
        println!("{}", serde_json::to_string_pretty(&scores)?);
        return Ok(());
    }
    println!(
        "{} pairs in different true rooms, reachable in the truth, in space the map saw; robot radius {} m; colliding (obs): routes meeting a true obstacle (one the sweeps observed)",
        scores.pairs, scores.radius_m
    );
    println!(
        "{:<7} {:>7} {:>8} {:>15} {:>15} {:>13} {:>15} {:>15}",
        "grid",
        "found",
        "blocked",
        "colliding (obs)",
        "depth cm med/max",
        "length/opt",
        "ms med/max",
        "A* ms med/max"
    );
    for (name, g) in &scores.grids {
        println!(
            "{:<7} {:>7} {:>8} {:>15} {:>15} {:>13} {:>15} {:>15}",
            name,
            format!("{}/{}", g.found, g.pairs),
            g.false_blocks,
            format!("{} ({})", g.colliding, g.colliding_observed),
            {
                let mut d = g.collision_depths_m.clone();
                d.sort_by(f64::total_cmp);
                match (d.get(d.len() / 2), d.last()) {
                    (Some(m), Some(x)) => format!("{:.1}/{:.1}", 100.0 * m, 100.0 * x),
                    _ => "-".into(),
                }
            },
            format!("{:.3}/{:.3}", g.length_ratio_median, g.length_ratio_p95),
            format!("{:.2}/{:.2}", g.time_ms_median, g.time_ms_max),
            format!("{:.1}/{:.1}", g.astar_ms_median, g.astar_ms_max),
        );
    }
    Ok(())
}

/// The planar poses of a TUM file, `(stamp, pose)` in time order.
fn planar_poses(
    path: &Path,
    limits: &hybridmap_formats::motion_limits::MotionLimits,
) -> Result<Vec<(f64, hybridmap_geometry::Pose2)>> {
    let mut poses: Vec<_> = read_tum(path, limits)?
        .iter()
        .map(|p| (p.timestamp_s, p.planar()))
        .collect();
    poses.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(poses)
}
