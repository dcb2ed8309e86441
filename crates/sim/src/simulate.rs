//! The simulation pipeline: tour, odometry, planar scans, 3D sweeps.

use crate::config::SimConfig;
use crate::odometry::Odometer;
use crate::planar_scanner::{self, LaserSide, PlanarScan};
use crate::raycast::RayCaster;
use crate::rng;
use crate::rotating_scanner::{self, ScanStop};
use crate::tour::{Tour, TourError, plan_tour};
use hybridmap_geometry::{Pose2, Progress};
use hybridmap_world::World;
use rayon::prelude::*;

/// Why a simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// No tour through the world could be planned.
    #[error("cannot plan the tour of world '{world}'")]
    Tour {
        /// The world's name.
        world: String,
        /// Why.
        source: TourError,
    },
}

/// Everything a simulated run recorded, with its truth.
#[derive(Debug, Clone)]
pub struct SimulatedRun {
    /// The world's name.
    pub world_name: String,
    /// The configuration it ran with.
    pub config: SimConfig,
    /// The tour driven.
    pub tour: Tour,
    /// Planar scans of both scanners in time order.
    pub scans: Vec<PlanarScan>,
    /// The 3D scans, one per stop, in tour order.
    pub stops: Vec<ScanStop>,
}

impl SimulatedRun {
    /// The number of 3D points over all stops.
    pub fn point_count(&self) -> usize {
        self.stops.iter().map(|s| s.points.len()).sum()
    }
}

/// Simulates a tour of `world`: plans it, times it, and records every sensor along it.
pub fn simulate(
    world: &World,
    cfg: &SimConfig,
    progress: &dyn Progress,
) -> Result<SimulatedRun, SimError> {
    let rot = &cfg.rotating;
    let scan_duration_s = rot.sweeps as f64 * (rot.sweep_duration_s + rot.reposition_s);
    let tour = plan_tour(world, &cfg.motion, scan_duration_s).map_err(|source| SimError::Tour {
        world: world.name.clone(),
        source,
    })?;
    let caster = RayCaster::new(&world.triangles);
    let people: &[hybridmap_world::Person] = if cfg.people { &world.people } else { &[] };

    // Scan times: the rear scanner half a period after the front one.
    let period = 1.0 / cfg.planar.rate_hz.max(1e-3);
    let mut stamps = Vec::new();
    let mut k = 0u64;
    loop {
        let t = k as f64 * period;
        if t > tour.duration_s {
            break;
        }
        stamps.push((t, LaserSide::Front));
        if t + period / 2.0 <= tour.duration_s {
            stamps.push((t + period / 2.0, LaserSide::Rear));
        }
        k += 1;
    }

    // Odometry runs in sequence: each pose integrates the previous increment.
    let truth: Vec<(Pose2, f64, f64)> = stamps
        .iter()
        .map(|(t, _)| tour.state_at(*t, &cfg.motion))
        .collect();
    let mut odo_rng = rng::stream(cfg.seed, rng::ODOMETRY, 0);
    let start = truth.first().map_or(Pose2::IDENTITY, |s| s.0);
    let mut odometer = Odometer::new(cfg.odometry.clone(), start);
    let mut odom = Vec::with_capacity(truth.len());
    let mut previous = start;
    for (pose, _, _) in &truth {
        odom.push(odometer.advance(&previous.delta_to(pose), &mut odo_rng));
        previous = *pose;
    }

    progress.stage("planar scans", stamps.len() as u64);
    let scans: Vec<PlanarScan> = stamps
        .par_iter()
        .enumerate()
        .map(|(i, &(t, side))| {
            let mut rng = rng::stream(cfg.seed, rng::PLANAR, i as u64);
            let mount = match side {
                LaserSide::Front => cfg.planar.front_mount,
                LaserSide::Rear => cfg.planar.rear_mount,
            };
            let (true_pose, tv, rv) = truth[i];
            let (ranges_m, surfaces) = planar_scanner::scan(
                &caster,
                people,
                &cfg.planar,
                world.floor_z_m,
                &true_pose,
                &mount,
                t,
                &mut rng,
            );
            if i % 256 == 0 {
                progress.advance(256.min(stamps.len() - i) as u64);
            }
            PlanarScan {
                timestamp_s: t,
                side,
                ranges_m,
                surfaces,
                true_pose,
                odom_pose: odom[i],
                tv_m_s: tv,
                rv_rad_s: rv,
            }
        })
        .collect();

    progress.stage("3D sweeps", tour.stops.len() as u64);
    let mut stops = Vec::with_capacity(tour.stops.len());
    for (index, stop) in tour.stops.iter().enumerate() {
        let (points, surfaces, sweeps) = rotating_scanner::scan_stop(
            &caster,
            people,
            rot,
            world.floor_z_m,
            &stop.pose,
            stop.start_s,
            cfg.seed,
            index,
        );
        // The robot stands still during the scan: odometry at any scan of the stop holds.
        let at = stamps
            .partition_point(|(t, _)| *t < stop.start_s)
            .min(odom.len().saturating_sub(1));
        stops.push(ScanStop {
            index,
            room: Some(stop.room),
            timestamp_s: stop.start_s,
            true_pose: stop.pose,
            odom_pose: odom.get(at).copied().unwrap_or(start),
            points,
            surfaces,
            sweeps,
        });
        progress.advance(1);
    }
    Ok(SimulatedRun {
        world_name: world.name.clone(),
        config: cfg.clone(),
        tour,
        scans,
        stops,
    })
}
