//! The rotating 3D scanner: four sweeps of a panned vertical fan at every scan stop.

use crate::config::RotatingScannerConfig;
use crate::planar_scanner::dropout_probability;
use crate::raycast::RayCaster;
use crate::{people, rng};
use hybridmap_geometry::{Point3, Pose2, Vector3};
use hybridmap_world::Person;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

/// The 3D scan taken at one stop: all sweeps' points in the robot frame, with their truth.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanStop {
    /// Index of the stop in the tour.
    pub index: usize,
    /// The room the robot stands in (truth).
    pub room: Option<u32>,
    /// Time the first sweep starts, seconds.
    pub timestamp_s: f64,
    /// The true pose, `world_from_robot`.
    pub true_pose: Pose2,
    /// The odometry pose, `odom_from_robot`.
    pub odom_pose: Pose2,
    /// Points in the robot frame (x forward, y left, z up from the floor), metres.
    pub points: Vec<[f32; 3]>,
    /// For each point, the id of the surface hit; -1 for a person.
    pub surfaces: Vec<i32>,
    /// For each point, the sweep (0..sweeps) that measured it.
    pub sweeps: Vec<u8>,
}

/// Unit direction of the beam at elevation `elevation_rad` in a fan pointing at `azimuth_rad`,
/// in the robot frame.
pub fn beam_direction(azimuth_rad: f64, elevation_rad: f64) -> Vector3 {
    let (se, ce) = elevation_rad.sin_cos();
    let (sa, ca) = azimuth_rad.sin_cos();
    Vector3::new(ce * ca, ce * sa, se)
}

/// Simulates the sweeps of one stop. Points without a return are not recorded.
#[allow(clippy::too_many_arguments)]
pub fn scan_stop(
    caster: &RayCaster,
    people_now: &[Person],
    cfg: &RotatingScannerConfig,
    floor_z_m: f64,
    world_from_robot: &Pose2,
    start_s: f64,
    seed: u64,
    stop_index: usize,
) -> (Vec<[f32; 3]>, Vec<i32>, Vec<u8>) {
    let sweeps = cfg.sweeps.max(1);
    let steps = cfg.pan_steps.max(1);
    let beams = cfg.fan_beams.max(1);
    let robot3 = world_from_robot.to_isometry3(floor_z_m);
    let mount = Point3::new(cfg.mount_m[0], cfg.mount_m[1], cfg.mount_m[2]);
    let origin_world = robot3 * mount;
    let noise = Normal::new(0.0, cfg.range_noise_m.max(0.0)).ok();
    let lerp = |a: f64, b: f64, i: usize, n: usize| {
        if n > 1 {
            a + (b - a) * i as f64 / (n - 1) as f64
        } else {
            (a + b) / 2.0
        }
    };

    let fans: Vec<(Vec<[f32; 3]>, Vec<i32>, u8)> = (0..sweeps * steps)
        .into_par_iter()
        .map(|fan| {
            let (sweep, step) = (fan / steps, fan % steps);
            let mut rng = rng::stream(
                seed,
                rng::ROTATING,
                ((stop_index as u64) << 32) | fan as u64,
            );
            let heading = sweep as f64 * std::f64::consts::TAU / sweeps as f64;
            let azimuth =
                heading + lerp(cfg.pan_start_deg, cfg.pan_end_deg, step, steps).to_radians();
            let t = start_s
                + sweep as f64 * (cfg.sweep_duration_s + cfg.reposition_s)
                + cfg.sweep_duration_s * step as f64 / steps as f64;
            let mut points = Vec::with_capacity(beams);
            let mut surfaces = Vec::with_capacity(beams);
            for b in 0..beams {
                let elevation = lerp(cfg.fan_min_deg, cfg.fan_max_deg, b, beams).to_radians();
                let dir_robot = beam_direction(azimuth, elevation);
                let dir_world = robot3.rotation * dir_robot;
                let hit = caster.cast(&origin_world, &dir_world, cfg.max_range_m);
                let limit = hit.map_or(cfg.max_range_m, |h| h.range_m);
                let person =
                    people::cast(people_now, t, floor_z_m, &origin_world, &dir_world, limit);
                let (u, e) = (
                    rng.random::<f64>(),
                    noise.map_or(0.0, |d| d.sample(&mut rng)),
                );
                let (range, surface) = match (person, hit) {
                    (Some(r), _) => (r, -1),
                    (None, Some(h)) => {
                        let incidence = h.normal.dot(&dir_world).abs().min(1.0).acos();
                        if u < dropout_probability(
                            incidence,
                            cfg.dropout_start_deg,
                            cfg.dropout_full_deg,
                        ) {
                            continue;
                        }
                        (h.range_m, h.surface as i32)
                    }
                    (None, None) => continue,
                };
                let p = mount + dir_robot * (range + e).max(0.0);
                points.push([p.x as f32, p.y as f32, p.z as f32]);
                surfaces.push(surface);
            }
            (points, surfaces, sweep as u8)
        })
        .collect();

    let total: usize = fans.iter().map(|f| f.0.len()).sum();
    let (mut points, mut surfaces, mut sweep_ids) = (
        Vec::with_capacity(total),
        Vec::with_capacity(total),
        Vec::with_capacity(total),
    );
    for (p, s, sweep) in fans {
        sweep_ids.extend(std::iter::repeat_n(sweep, p.len()));
        points.extend(p);
        surfaces.extend(s);
    }
    (points, surfaces, sweep_ids)
}
