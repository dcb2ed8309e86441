//! Writing a simulated run's directory.

use super::{RunDirError, SweepEntry, SweepIndex, io_err, write_json};
use hybridmap_eval::WorldTruth;
use hybridmap_formats::carmen::{self, CarmenLog, LaserKind, LaserScan, Message, Odometry};
use hybridmap_formats::pcd::{PcdEncoding, write_pcd};
use hybridmap_formats::tum::{StampedPose, write_tum};
use hybridmap_formats::{PointCloud, ScalarKind};
use hybridmap_geometry::Pose2;
use hybridmap_sim::{LaserSide, SimulatedRun};
use hybridmap_world::World;
use std::path::{Path, PathBuf};

/// What [`write_run`] wrote.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// The run directory.
    pub dir: PathBuf,
    /// Planar scans (front and rear).
    pub scans: usize,
    /// Points per stop.
    pub points_per_stop: Vec<usize>,
}

/// Host name written into the CARMEN log.
const HOST: &str = "hybridmap-sim";

/// The CARMEN log of a run: laser offsets as `PARAM`s, then an `ODOM` and a laser message
/// for every scan, poses from odometry as a real robot logs them.
pub fn carmen_log(run: &SimulatedRun) -> CarmenLog {
    let cfg = &run.config.planar;
    let mut messages = Vec::with_capacity(2 * run.scans.len() + 8);
    let params = [
        ("robot_frontlaser_offset", cfg.front_mount.x),
        ("robot_frontlaser_side_offset", cfg.front_mount.y),
        ("robot_frontlaser_angular_offset", cfg.front_mount.theta),
        ("robot_rearlaser_offset", cfg.rear_mount.x),
        ("robot_rearlaser_side_offset", cfg.rear_mount.y),
        ("robot_rearlaser_angular_offset", cfg.rear_mount.theta),
        ("laser_front_laser_max_range", cfg.max_range_m),
        ("laser_rear_laser_max_range", cfg.max_range_m),
    ];
    for (name, value) in params {
        messages.push(Message::Param {
            name: name.to_string(),
            value: format!("{value:.6}"),
        });
    }
    let fov = cfg.fov_deg.to_radians();
    for scan in &run.scans {
        let t = scan.timestamp_s;
        messages.push(Message::Odometry(Odometry {
            pose: scan.odom_pose,
            tv_m_s: scan.tv_m_s,
            rv_rad_s: scan.rv_rad_s,
            accel_m_s2: 0.0,
            timestamp_s: t,
            host: HOST.into(),
            logger_timestamp_s: t,
            line: 0,
        }));
        let (kind, mount) = match scan.side {
            LaserSide::Front => (LaserKind::Front, cfg.front_mount),
            LaserSide::Rear => (LaserKind::Rear, cfg.rear_mount),
        };
        let n = scan.ranges_m.len();
        messages.push(Message::Laser(LaserScan {
            kind,
            start_angle_rad: -fov / 2.0,
            angle_increment_rad: if n > 1 { fov / (n - 1) as f64 } else { 0.0 },
            max_range_m: Some(cfg.max_range_m),
            ranges_m: scan.ranges_m.clone(),
            remissions: Vec::new(),
            laser_pose: Some(scan.odom_pose * mount),
            robot_pose: Some(scan.odom_pose),
            timestamp_s: t,
            host: HOST.into(),
            logger_timestamp_s: t,
            line: 0,
        }));
    }
    CarmenLog {
        messages,
        warnings: Vec::new(),
        skipped_unknown: 0,
    }
}

fn stop_cloud(points: &[[f32; 3]], sweeps: &[u8], pose: &Pose2) -> PointCloud {
    let mut cloud = PointCloud::from_points(points.to_vec());
    cloud.viewpoint = pose.to_isometry3(0.0);
    cloud.set_channel(
        "sweep",
        ScalarKind::U8,
        sweeps.iter().map(|&s| s as f64).collect(),
    );
    cloud
}

/// Writes the run directory `out` for a simulated run of `world`.
pub fn write_run(
    run: &SimulatedRun,
    world: &World,
    out: &Path,
    force: bool,
) -> Result<RunSummary, RunDirError> {
    hybridmap_formats::out_dir::write_whole(out, force, |staging| {
        write_contents(run, world, staging)
    })?;
    let points_per_stop = run.stops.iter().map(|s| s.points.len()).collect();
    Ok(RunSummary {
        dir: out.to_path_buf(),
        scans: run.scans.len(),
        points_per_stop,
    })
}

fn write_contents(run: &SimulatedRun, world: &World, dir: &Path) -> Result<(), RunDirError> {
    for sub in ["sweeps", "truth/sweeps"] {
        let p = dir.join(sub);
        std::fs::create_dir_all(&p).map_err(io_err(&p))?;
    }
    carmen::write_log(&dir.join("log.clf"), &carmen_log(run))?;
    write_json(&dir.join("config.json"), &run.config)?;

    let truth: Vec<StampedPose> = run
        .scans
        .iter()
        .map(|s| StampedPose::from_planar(s.timestamp_s, s.true_pose))
        .collect();
    write_tum(&dir.join("truth/trajectory.tum"), &truth)?;
    write_json(&dir.join("truth/world.json"), &WorldTruth::of(world))?;

    let mut index = SweepIndex {
        poses: "odometry".into(),
        frame: "robot (base on the floor; x forward, y left, z up)".into(),
        stops: Vec::new(),
    };
    let mut truth_index = SweepIndex {
        poses: "truth".into(),
        frame: index.frame.clone(),
        stops: Vec::new(),
    };
    for stop in &run.stops {
        let file = format!("sweeps/{:04}.pcd", stop.index);
        write_pcd(
            &dir.join(&file),
            &stop_cloud(&stop.points, &stop.sweeps, &stop.odom_pose),
            PcdEncoding::Binary,
        )?;
        let mut labelled = stop_cloud(&stop.points, &stop.sweeps, &stop.true_pose);
        labelled.set_channel(
            "label",
            ScalarKind::I32,
            stop.surfaces.iter().map(|&s| s as f64).collect(),
        );
        write_pcd(
            &dir.join("truth").join(&file),
            &labelled,
            PcdEncoding::Binary,
        )?;
        let entry = SweepEntry {
            index: stop.index,
            timestamp_s: stop.timestamp_s,
            pose: stop.odom_pose,
            file: file.clone(),
            points: stop.points.len(),
            room: None,
        };
        truth_index.stops.push(SweepEntry {
            pose: stop.true_pose,
            room: stop.room,
            ..entry.clone()
        });
        index.stops.push(entry);
    }
    write_json(&dir.join("sweeps.json"), &index)?;
    write_json(&dir.join("truth/sweeps.json"), &truth_index)?;
    Ok(())
}
