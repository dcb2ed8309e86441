//! Plane extraction on simulated rooms scored against the simulator's per-point truth:
//! rooms of different size and orientation, furniture and noise, one scan stop each.
//!
//! Targets (the issue's): precision and recall of at least 0.9 by the Hoover et al. metric
//! (planes of at least 400 points, 80% overlap both ways), at least 95% of the floor,
//! ceiling, wall and table points labelled right, and the room rectangle within 10 cm and
//! 2 degrees.

use hybridmap_eval::planes::{
    LabelAccuracy, TruthPlanes, detection, rectangle_errors, true_room_rectangle,
};
use hybridmap_geometry::{Point3, Polygon2, Vector3};
use hybridmap_planes::{PlaneLabel, PlaneMap, PlanesConfig, ScanSet, pipeline};
use hybridmap_sim::{NoProgress, SimConfig, simulate};
use hybridmap_world::{SurfaceLabel, World};

/// A piece of furniture in the room's own frame: kind, center `[x, y]` from the room's
/// center, yaw in degrees relative to the room, optional size.
struct Piece(&'static str, [f64; 2], f64, Option<[f64; 3]>);

/// A rectangular room of `width` x `depth` centered at `center`, turned by `yaw_deg`, with
/// walls on its outline, the furniture placed in its frame and one scan stop at `stop`
/// (room frame).
fn room_world(
    width: f64,
    depth: f64,
    yaw_deg: f64,
    center: [f64; 2],
    ceiling_m: f64,
    furniture: &[Piece],
    stop: [f64; 2],
) -> String {
    let (s, c) = yaw_deg.to_radians().sin_cos();
    let at = |p: [f64; 2]| {
        [
            center[0] + c * p[0] - s * p[1],
            center[1] + s * p[0] + c * p[1],
        ]
    };
    let (hw, hd) = (width / 2.0, depth / 2.0);
    let corners = [[-hw, -hd], [hw, -hd], [hw, hd], [-hw, hd]].map(at);
    let fmt = |p: [f64; 2]| format!("[{:.4}, {:.4}]", p[0], p[1]);
    let mut t = format!(
        "name = \"room\"\nceiling_z_m = {ceiling_m}\n[[rooms]]\nname = \"room\"\npolygon = [{}]\n",
        corners.map(fmt).join(", ")
    );
    for k in 0..4 {
        t += &format!(
            "[[walls]]\nfrom = {}\nto = {}\n",
            fmt(corners[k]),
            fmt(corners[(k + 1) % 4])
        );
    }
    for Piece(kind, p, yaw, size) in furniture {
        t += &format!(
            "[[furniture]]\nkind = \"{kind}\"\nat = {}\nyaw_deg = {}\n",
            fmt(at(*p)),
            yaw + yaw_deg
        );
        if let Some([l, d, h]) = size {
            t += &format!("size = [{l}, {d}, {h}]\n");
        }
    }
    t += &format!("[[tour]]\nat = {}\nscan = true\n", fmt(at(stop)));
    t
}

/// The scores of one simulated stop.
#[derive(Debug)]
struct Scores {
    found: usize,
    truth: usize,
    correct: usize,
    precision: f64,
    recall: f64,
    labels: f64,
    center_m: f64,
    size_m: f64,
    yaw_deg: f64,
}

fn score(world_toml: &str, noise_m: f64, seed: u64) -> (Scores, PlaneMap) {
    if let Ok(dir) = std::env::var("PLANES_DUMP_WORLDS") {
        let _ = std::fs::write(format!("{dir}/world_{seed}.toml"), world_toml);
    }
    let world = World::from_toml(world_toml, "test room").expect("the room builds");
    let mut sim = SimConfig {
        seed,
        ..SimConfig::default()
    };
    sim.rotating.range_noise_m = noise_m;
    let run = simulate(&world, &sim, &NoProgress).expect("the tour plans");
    let stop = &run.stops[0];
    let world_from_robot = stop.true_pose.to_isometry3(world.floor_z_m);
    let points: Vec<[f32; 3]> = stop
        .points
        .iter()
        .map(|p| {
            let q = world_from_robot * Point3::new(p[0].into(), p[1].into(), p[2].into());
            [q.x as f32, q.y as f32, q.z as f32]
        })
        .collect();
    let m = sim.rotating.mount_m;
    let sensor = world_from_robot * Point3::new(m[0], m[1], m[2]);
    let set = ScanSet::single(points, sensor, Some(Vector3::z()));
    let map = pipeline(&set, &PlanesConfig::default()).expect("planes");

    let truth = TruthPlanes::new(&world.surfaces).of_points(&stop.surfaces);
    let det = detection(&map.point_planes, &truth, 400, 0.8);
    let found: Vec<Option<PlaneLabel>> = map
        .point_planes
        .iter()
        .map(|&p| usize::try_from(p).ok().map(|p| map.planes[p].label))
        .collect();
    let truth_labels: Vec<Option<SurfaceLabel>> = stop
        .surfaces
        .iter()
        .map(|&s| usize::try_from(s).ok().map(|s| world.surfaces[s].label))
        .collect();
    let labels = LabelAccuracy::new(&found, &truth_labels);
    let room = &world.rooms[0];
    let walls: Vec<_> = world
        .surfaces
        .iter()
        .filter(|s| s.label == SurfaceLabel::Wall && s.room == Some(room.id))
        .collect();
    let true_rect =
        true_room_rectangle(&Polygon2::new(room.polygon.vertices.clone()), &walls).expect("walls");
    let found_rect = map.outline.room.expect("a room rectangle");
    let e = rectangle_errors(&found_rect, &true_rect);
    let scores = Scores {
        found: det.found,
        truth: det.truth,
        correct: det.correct,
        precision: det.precision,
        recall: det.recall,
        labels: labels.overall(),
        center_m: e.center_m,
        size_m: e.width_m.max(e.depth_m),
        yaw_deg: e.yaw_deg,
    };
    eprintln!(
        "{scores:?} (found {}, true {}, correct {})",
        det.found, det.truth, det.correct
    );
    (scores, map)
}

/// Per room: labels and rectangle to the targets, detection no worse than 0.8 (a room with
/// a desk loses a point or two to the screen on its stand).
fn assert_room(s: &Scores) {
    assert!(s.precision >= 0.8 && s.recall >= 0.8, "detection {s:?}");
    assert!(s.labels >= 0.95, "labels {s:?}");
    assert!(s.center_m <= 0.10 && s.size_m <= 0.10, "rectangle {s:?}");
    assert!(s.yaw_deg <= 2.0, "yaw {s:?}");
}

fn small_office() -> String {
    room_world(
        4.2,
        3.6,
        0.0,
        [2.1, 1.8],
        2.7,
        &[
            Piece("desk", [-1.0, -1.34], 180.0, None),
            Piece("chair", [-1.0, -0.6], 0.0, None),
            Piece("cabinet", [1.71, 0.5], -90.0, None),
            Piece("sideboard", [0.2, 1.515], 0.0, None),
        ],
        [0.3, 0.1],
    )
}

fn rotated_lab() -> String {
    room_world(
        6.5,
        5.0,
        23.0,
        [10.0, -4.0],
        2.9,
        &[
            Piece("table", [-1.0, 1.0], 0.0, None),
            Piece("table", [1.2, 1.0], 0.0, None),
            Piece("chair", [-1.0, 0.25], 180.0, None),
            Piece("shelf", [-3.05, -1.0], 90.0, None),
            Piece("workbench", [1.5, -2.07], 180.0, None),
            Piece("box", [2.6, 1.9], 0.0, None),
        ],
        [0.0, -0.6],
    )
}

fn long_kitchen() -> String {
    room_world(
        8.0,
        3.6,
        -37.0,
        [-3.0, 5.0],
        2.6,
        &[
            Piece("sideboard", [-2.0, 1.575], 0.0, None),
            Piece("sideboard", [-0.4, 1.575], 0.0, None),
            Piece("kitchenette", [2.5, 1.5], 0.0, None),
            Piece("fridge", [3.62, -0.6], -90.0, None),
            Piece("table", [0.0, -0.8], 0.0, Some([1.4, 0.8, 0.72])),
            Piece("chair", [0.4, -1.5], 180.0, None),
        ],
        [-1.5, 0.0],
    )
}

fn tall_room() -> String {
    room_world(
        5.0,
        5.5,
        64.0,
        [0.0, 0.0],
        3.2,
        &[
            Piece("desk", [0.0, 2.34], 0.0, None),
            Piece("chair", [0.0, 1.6], 180.0, None),
            Piece("fridge", [-2.17, -2.0], 90.0, None),
            Piece("box", [1.5, -1.5], 30.0, Some([0.6, 0.6, 0.5])),
            Piece("cabinet", [2.27, 0.0], -90.0, Some([1.2, 0.45, 2.0])),
        ],
        [0.2, -0.3],
    )
}

#[test]
fn varied_rooms_meet_the_targets() {
    // (world, range noise, seed): a small office with a desk; a lab turned 23 degrees with
    // two tables at one height; a long kitchen turned -37 degrees with more noise and two
    // sideboards standing flush; a tall room at 64 degrees with less noise.
    let rooms = [
        (small_office(), 0.01, 1),
        (rotated_lab(), 0.01, 2),
        (long_kitchen(), 0.015, 3),
        (tall_room(), 0.005, 4),
    ];
    let (mut found, mut truth, mut correct) = (0, 0, 0);
    for (world, noise, seed) in &rooms {
        let (s, map) = score(world, *noise, *seed);
        assert_room(&s);
        found += s.found;
        truth += s.truth;
        correct += s.correct;
        let count = |l: PlaneLabel| map.planes.iter().filter(|p| p.label == l).count();
        assert!(count(PlaneLabel::Floor) >= 1, "a floor");
        assert_eq!(count(PlaneLabel::Ceiling), 1, "one ceiling");
        assert!(count(PlaneLabel::Wall) >= 3, "walls");
        assert!(count(PlaneLabel::Table) >= 1, "a table top");
    }
    // Over all rooms: the targets.
    let precision = correct as f64 / found as f64;
    let recall = correct as f64 / truth as f64;
    eprintln!(
        "all rooms: precision {precision:.3}, recall {recall:.3} ({correct}/{found}/{truth})"
    );
    assert!(precision >= 0.9 && recall >= 0.9, "{precision} {recall}");
}

#[test]
fn two_tables_at_one_height_stay_two() {
    let (_, map) = score(&rotated_lab(), 0.01, 2);
    let tables = map
        .planes
        .iter()
        .filter(|p| p.label == PlaneLabel::Table && p.points >= 400)
        .count();
    assert!(tables >= 2, "{tables} tables");
}

#[test]
fn the_same_stop_and_seed_give_the_same_planes_on_any_thread_count() {
    let world = room_world(
        4.0,
        3.0,
        10.0,
        [0.0, 0.0],
        2.6,
        &[Piece("table", [0.5, 0.6], 0.0, None)],
        [-0.5, -0.3],
    );
    let (_, a) = score(&world, 0.01, 5);
    let world = World::from_toml(&world, "test room").expect("the room builds");
    let run = simulate(
        &world,
        &SimConfig {
            seed: 5,
            ..SimConfig::default()
        },
        &NoProgress,
    )
    .expect("the tour plans");
    let stop = &run.stops[0];
    let iso = stop.true_pose.to_isometry3(0.0);
    let points: Vec<[f32; 3]> = stop
        .points
        .iter()
        .map(|p| {
            let q = iso * Point3::new(p[0].into(), p[1].into(), p[2].into());
            [q.x as f32, q.y as f32, q.z as f32]
        })
        .collect();
    let m = SimConfig::default().rotating.mount_m;
    let set = ScanSet::single(
        points,
        iso * Point3::new(m[0], m[1], m[2]),
        Some(Vector3::z()),
    );
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    let b = one.install(|| pipeline(&set, &PlanesConfig::default()).expect("planes"));
    assert_eq!(a.point_planes, b.point_planes);
    assert_eq!(a.planes, b.planes);
    assert_eq!(a.outline, b.outline);
}
