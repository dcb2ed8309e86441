//! Behaviour of the simulator on the default office: what was measured agrees with the truth,
//! and the walls hidden behind furniture are hidden from the planar scanners only.

use hybridmap_geometry::{Point3, Pose2, Vector3};
use hybridmap_sim::{LaserSide, NoProgress, SimConfig, SimulatedRun, simulate};
use hybridmap_world::{Surface, SurfaceLabel, World, embedded_world};
use std::sync::OnceLock;

fn office() -> &'static (World, SimulatedRun) {
    static RUN: OnceLock<(World, SimulatedRun)> = OnceLock::new();
    RUN.get_or_init(|| {
        let text = embedded_world("office").expect("embedded office");
        let world = World::from_toml(text, "office").expect("office builds");
        let run = simulate(&world, &SimConfig::default(), &NoProgress).expect("tour");
        (world, run)
    })
}

/// Where the ray `o + t d` crosses the surface's polygon, by brute force: plane, then an
/// inside test in the plane's own 2D coordinates, with a tolerance at the edges.
fn crossing(s: &Surface, o: &Point3, d: &Vector3, edge_tolerance_m: f64) -> Option<f64> {
    let n = s.plane.normal;
    let denom = n.dot(d);
    if denom.abs() < 1e-9 {
        return None;
    }
    let t = (s.plane.d - n.dot(&o.coords)) / denom;
    if t <= 1e-4 {
        return None;
    }
    let q = o + d * t;
    let u = n
        .cross(
            &(if n.z.abs() < 0.9 {
                Vector3::z()
            } else {
                Vector3::x()
            }),
        )
        .normalize();
    let v = n.cross(&u);
    let to2 = |p: &Point3| {
        hybridmap_geometry::Point2::new(
            (p - Point3::origin()).dot(&u),
            (p - Point3::origin()).dot(&v),
        )
    };
    let poly = hybridmap_geometry::Polygon2::new(s.polygon.iter().map(to2).collect());
    let q2 = to2(&q);
    (poly.contains(&q2) || poly.boundary_distance(&q2) < edge_tolerance_m).then_some(t)
}

#[test]
fn the_tour_scans_every_room_with_about_240000_points_per_stop() {
    let (world, run) = office();
    for room in &world.rooms {
        assert!(
            run.stops.iter().any(|s| s.room == Some(room.id)),
            "no stop in {}",
            room.name
        );
    }
    for stop in &run.stops {
        assert!(
            (200_000..=240_800).contains(&stop.points.len()),
            "{} points",
            stop.points.len()
        );
    }
}

#[test]
fn sampled_3d_beams_recast_against_the_truth_surfaces_hit_their_labels() {
    let (world, run) = office();
    let cfg = &run.config.rotating;
    let (mut checked, mut exact) = (0, 0);
    for stop in &run.stops {
        let world_from_robot = stop.true_pose.to_isometry3(world.floor_z_m);
        let origin = world_from_robot * Point3::new(cfg.mount_m[0], cfg.mount_m[1], cfg.mount_m[2]);
        for i in (0..stop.points.len()).step_by(997) {
            let [x, y, z] = stop.points[i];
            let p = world_from_robot * Point3::new(x as f64, y as f64, z as f64);
            let d = (p - origin).normalize();
            let measured = (p - origin).norm();
            // The nearest surface by brute force over all of them.
            let nearest = world
                .surfaces
                .iter()
                .filter_map(|s| crossing(s, &origin, &d, 0.0).map(|t| (t, s.id)))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .expect("every beam that returned hits a surface");
            let label = u32::try_from(stop.surfaces[i]).expect("no people in this run");
            let labelled = crossing(&world.surfaces[label as usize], &origin, &d, 2e-3)
                .expect("the labelled surface lies on the beam");
            assert!(
                (labelled - nearest.0).abs() < 2e-3,
                "stop {} point {i}: label {label} at {labelled}, nearest {:?}",
                stop.index,
                nearest
            );
            assert!(
                (measured - labelled).abs() < 6.0 * cfg.range_noise_m,
                "range {measured} vs {labelled}"
            );
            checked += 1;
            exact += usize::from(nearest.1 == label);
        }
    }
    assert!(checked > 2000);
    assert!(
        exact as f64 >= 0.99 * checked as f64,
        "{exact} of {checked}"
    );
}

#[test]
fn planar_beams_hit_their_labelled_surfaces_at_scanner_height() {
    let (world, run) = office();
    let cfg = &run.config.planar;
    let mut checked = 0;
    for scan in run.scans.iter().step_by(41) {
        let mount = match scan.side {
            LaserSide::Front => cfg.front_mount,
            LaserSide::Rear => cfg.rear_mount,
        };
        let laser = scan.true_pose * mount;
        let n = scan.ranges_m.len();
        for i in (0..n).step_by(17) {
            let Some(id) = scan.surfaces[i] else { continue };
            let a = laser.theta - cfg.fov_deg.to_radians() / 2.0
                + i as f64 * cfg.fov_deg.to_radians() / (n - 1) as f64;
            let o = Point3::new(laser.x, laser.y, world.floor_z_m + cfg.height_m);
            let d = Vector3::new(a.cos(), a.sin(), 0.0);
            let t = crossing(&world.surfaces[id as usize], &o, &d, 2e-3)
                .expect("labelled surface on the beam");
            assert!((scan.ranges_m[i] as f64 - t).abs() < 6.0 * cfg.range_noise_m);
            checked += 1;
        }
    }
    assert!(checked > 3000, "{checked}");
}

/// Fraction of a wall's length (5 cm bins) that has at least one hit.
fn coverage(wall: &Surface, hits: &[Point3]) -> f64 {
    let u = Vector3::z().cross(&wall.plane.normal).normalize();
    let s: Vec<f64> = wall.polygon.iter().map(|p| p.coords.dot(&u)).collect();
    let (lo, hi) = (
        s.iter().cloned().fold(f64::INFINITY, f64::min),
        s.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    let bins = ((hi - lo) / 0.05).ceil().max(1.0) as usize;
    let mut seen = vec![false; bins];
    for p in hits {
        let b = ((p.coords.dot(&u) - lo) / 0.05).floor();
        if b >= 0.0 && (b as usize) < bins {
            seen[b as usize] = true;
        }
    }
    seen.iter().filter(|&&v| v).count() as f64 / bins as f64
}

#[test]
fn walls_hidden_behind_furniture_are_missed_by_the_planar_scanners_but_seen_in_3d() {
    let (world, run) = office();
    let cfg = &run.config.planar;
    let walls: Vec<&Surface> = world
        .surfaces
        .iter()
        .filter(|s| s.label == SurfaceLabel::Wall && s.room.is_some() && s.area_m2 > 3.0 * 2.8)
        .collect();
    let mut planar_hits: Vec<Vec<Point3>> = vec![Vec::new(); world.surfaces.len()];
    for scan in &run.scans {
        let mount: Pose2 = if scan.side == LaserSide::Front {
            cfg.front_mount
        } else {
            cfg.rear_mount
        };
        let laser = scan.true_pose * mount;
        let n = scan.ranges_m.len();
        for (i, s) in scan.surfaces.iter().enumerate() {
            if let Some(id) = s {
                let a = laser.theta - cfg.fov_deg.to_radians() / 2.0
                    + i as f64 * cfg.fov_deg.to_radians() / (n - 1) as f64;
                let r = scan.ranges_m[i] as f64;
                planar_hits[*id as usize].push(Point3::new(
                    laser.x + r * a.cos(),
                    laser.y + r * a.sin(),
                    cfg.height_m,
                ));
            }
        }
    }
    let mut upper_hits: Vec<Vec<Point3>> = vec![Vec::new(); world.surfaces.len()];
    for stop in &run.stops {
        let world_from_robot = stop.true_pose.to_isometry3(world.floor_z_m);
        for (p, &id) in stop.points.iter().zip(&stop.surfaces) {
            if id >= 0 && p[2] > 1.2 && p[2] < 2.6 {
                upper_hits[id as usize]
                    .push(world_from_robot * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64));
            }
        }
    }
    let mut hidden = Vec::new();
    for w in &walls {
        let planar = coverage(w, &planar_hits[w.id as usize]);
        let upper = coverage(w, &upper_hits[w.id as usize]);
        if planar < 0.15 && upper > 0.8 {
            hidden.push((w.id, planar, upper));
        }
    }
    eprintln!("walls hidden in 2D but seen in 3D (id, planar coverage, 3D coverage): {hidden:?}");
    assert!(
        hidden.len() >= 2,
        "walls hidden in 2D but seen in 3D: {hidden:?}"
    );
    // And the walls in general are seen by the planar scanners: this is not a blind robot.
    let seen = walls
        .iter()
        .filter(|w| coverage(w, &planar_hits[w.id as usize]) > 0.5)
        .count();
    assert!(
        seen * 2 > walls.len(),
        "{seen} of {} walls seen in 2D",
        walls.len()
    );
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let (world, run) = office();
    let again = simulate(world, &SimConfig::default(), &NoProgress).expect("tour");
    assert_eq!(run.scans, again.scans);
    assert_eq!(run.stops, again.stops);
    let other = simulate(
        world,
        &SimConfig {
            seed: 2,
            ..SimConfig::default()
        },
        &NoProgress,
    )
    .expect("tour");
    assert_ne!(run.scans[100].ranges_m, other.scans[100].ranges_m);
}

#[test]
fn odometry_drifts_from_the_truth() {
    let (_, run) = office();
    let last = run.scans.last().expect("scans");
    let drift = (last.odom_pose.translation() - last.true_pose.translation()).norm();
    assert!(
        drift > 0.2 && drift < 5.0,
        "drift after the tour: {drift} m"
    );
}
