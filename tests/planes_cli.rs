//! `hybridmap planes` end to end: on a simulated run directory (also with a robot's
//! minimal `config.json`, or none), and on clouds that are truncated or garbled (a clear
//! error naming the file, and no output left behind).

mod common;

use common::{
    Furniture, Room, Row, SharedRun, Waypoint, copy_dir, hybridmap, rooms_in_a_row, s, stderr,
};
use hybridmap_formats::pcd::{PcdEncoding, read_pcd, write_pcd};
use hybridmap_formats::ply::read_ply;
use hybridmap_formats::{Channel, PointCloud, ScalarKind};
use std::path::{Path, PathBuf};

/// One furnished room of 5 m x 4 m (a desk, a sideboard, a cabinet) with one stop.
fn room() -> String {
    rooms_in_a_row(&Row {
        name: "one_room",
        ceiling_z_m: Some(2.7),
        depth_m: 4.0,
        rooms: &[Room {
            name: "office",
            width_m: 5.0,
            scan_stops: &[],
        }],
        furniture: &[
            Furniture {
                kind: "desk",
                at: [1.2, 0.46],
                yaw_deg: Some(180.0),
            },
            Furniture {
                kind: "sideboard",
                at: [3.6, 3.715],
                yaw_deg: None,
            },
            Furniture {
                kind: "cabinet",
                at: [4.715, 2.0],
                yaw_deg: Some(-90.0),
            },
        ],
        tour: &[Waypoint {
            at: [2.4, 2.1],
            scan: true,
        }],
        ..Row::default()
    })
}

/// The run of [`room`], shared by the tests of this file.
static RUN: SharedRun = SharedRun::new(room);

#[test]
fn planes_of_a_simulated_stop_with_their_outputs_and_scores() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let shared = RUN.get();
    let run = shared.run.clone();
    let out = tmp.path().join("planes");
    let o = hybridmap(&[
        "planes",
        s(&run.join("truth/sweeps.json")),
        "--out",
        s(&out),
        "--evaluate",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout.contains("precision") && stdout.contains("room errors"),
        "{stdout}"
    );

    // segmented.pcd: every input point, in input order, with its plane.
    let input = read_pcd(&run.join("truth/sweeps/0000.pcd")).expect("the stop");
    let segmented = read_pcd(&out.join("segmented.pcd")).expect("segmented.pcd");
    assert_eq!(segmented.len(), input.len());
    let plane = segmented.channel("plane").expect("a plane channel");
    assert_eq!(plane.kind, hybridmap_formats::ScalarKind::I32);
    let on_planes = plane.values.iter().filter(|&&v| v >= 0.0).count();
    assert!(on_planes as f64 > 0.95 * input.len() as f64);

    // planes.json: planes with their fields, walls in 2D with virtual gaps, the room.
    let json = common::json(&out.join("planes.json"));
    let planes = json["planes"].as_array().expect("planes");
    let labels: Vec<&str> = planes.iter().filter_map(|p| p["label"].as_str()).collect();
    for wanted in ["floor", "ceiling", "wall", "table"] {
        assert!(labels.contains(&wanted), "no {wanted} in {labels:?}");
    }
    for key in ["id", "normal", "d", "centroid", "area_m2", "points", "hull"] {
        assert!(!planes[0][key].is_null(), "plane field {key}");
    }
    let walls = json["walls_2d"].as_array().expect("walls_2d");
    assert!(walls.iter().all(|w| w["virtual"].is_boolean()));
    let room = &json["room"];
    let (w, d) = (
        room["width"].as_f64().expect("width"),
        room["depth"].as_f64().expect("depth"),
    );
    // The free room between wall faces: 5 x 4 m less the walls' half thickness.
    let (w, d) = (w.max(d), w.min(d));
    assert!(
        (w - 4.88).abs() < 0.1 && (d - 3.88).abs() < 0.1,
        "{w} x {d}"
    );

    // evaluation.json and the coloured PLY.
    let eval = common::json(&out.join("evaluation.json"));
    assert!(eval["detection"]["precision"].as_f64().expect("precision") >= 0.8);
    assert!(eval["label_accuracy"].as_f64().expect("labels") >= 0.95);
    let ply = read_ply(&out.join("planes.ply")).expect("planes.ply");
    assert_eq!(ply.len(), on_planes);
    assert!(ply.channel("red").is_some() && ply.channel("blue").is_some());
    let svg = std::fs::read_to_string(out.join("outline.svg")).expect("svg");
    assert!(svg.starts_with("<svg") && svg.contains("<polygon"));

    // The odometry index with its stop selection gives the same planes (the same points,
    // another frame): as many planes, as many points on them.
    let out2 = tmp.path().join("planes2");
    let o = hybridmap(&[
        "planes",
        s(&run.join("sweeps.json")),
        "--stops",
        "0",
        "--out",
        s(&out2),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = read_pcd(&out2.join("segmented.pcd")).expect("segmented.pcd");
    assert_eq!(again.len(), segmented.len());
}

/// A flat floor of 5,000 points, 5 m x 2.5 m, written as binary PCD at `at`.
fn floor_cloud(at: &Path) -> PathBuf {
    let points: Vec<[f32; 3]> = (0..5000)
        .map(|i| [(i % 100) as f32 * 0.05, (i / 100) as f32 * 0.05, 0.0])
        .collect();
    write_pcd(at, &PointCloud::from_points(points), PcdEncoding::Binary).expect("write");
    at.to_path_buf()
}

#[test]
fn a_truncated_or_garbled_cloud_is_an_error_naming_it_and_leaves_no_output() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let good = floor_cloud(&tmp.path().join("good.pcd"));
    let bytes = std::fs::read(&good).expect("read");

    let truncated = tmp.path().join("truncated.pcd");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).expect("write");
    let garbled = tmp.path().join("garbled.pcd");
    let mut g = bytes.clone();
    let at = g
        .windows(6)
        .position(|w| w == b"POINTS")
        .expect("a POINTS line");
    g[at..at + 6].copy_from_slice(b"PO!NTS");
    std::fs::write(&garbled, &g).expect("write");

    for bad in [&truncated, &garbled] {
        let out = tmp.path().join("out");
        let o = hybridmap(&["planes", s(&good), s(bad), "--out", s(&out)]);
        let err = stderr(&o);
        assert!(!o.status.success(), "{} was accepted", bad.display());
        let name = bad.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        assert!(err.contains(name), "the error does not name {name}: {err}");
        let left: Vec<_> = std::fs::read_dir(&out)
            .map(|d| d.flatten().map(|e| e.file_name()).collect())
            .unwrap_or_default();
        assert!(left.is_empty(), "left behind: {left:?}");
    }
    // And a good cloud alone works, into a directory created on the way.
    let out = tmp.path().join("deep/out");
    let o = hybridmap(&["planes", s(&good), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("planes.json").is_file() && out.join("segmented.pcd").is_file());
}

#[test]
fn the_sensor_is_given_as_x_y_z_and_anything_else_is_an_error() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cloud = floor_cloud(&tmp.path().join("floor.pcd"));
    let out = tmp.path().join("out");
    let o = hybridmap(&[
        "planes",
        s(&cloud),
        "--sensor",
        "2.5,-1,1.2",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A first coordinate below zero is a value, not a flag.
    let o = hybridmap(&[
        "planes",
        s(&cloud),
        "--sensor",
        "-1,2,1",
        "--out",
        s(&out),
        "--force",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for bad in ["1,2", "1,2,3,4", "1,x,3", "-1,-2", "--out"] {
        let o = hybridmap(&["planes", s(&cloud), "--sensor", bad, "--out", s(&out)]);
        assert!(!o.status.success(), "--sensor {bad} was accepted");
        let err = stderr(&o);
        assert!(
            err.contains("--sensor"),
            "the error does not name the option: {err}"
        );
    }
}

#[test]
fn a_robot_run_with_only_the_mount_in_config_json_is_read() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = tmp.path().join("run");
    copy_dir(&RUN.get().run, &run);
    let config = run.join("config.json");
    let index = run.join("sweeps.json");
    // Without config.json the stops cannot be placed on the robot.
    std::fs::remove_file(&config).expect("remove config.json");
    let out = tmp.path().join("none");
    let o = hybridmap(&["planes", s(&index), "--stops", "0", "--out", s(&out)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("config.json") && err.contains("mount_m"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written on failure");

    // A real robot's settings: the mount and none of the simulator's other fields.
    std::fs::write(&config, r#"{"rotating": {"mount_m": [0.0, 0.0, 1.0]}}"#)
        .expect("write config.json");
    let out = tmp.path().join("planes");
    let o = hybridmap(&["planes", s(&index), "--stops", "0", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let input = read_pcd(&run.join("sweeps/0000.pcd")).expect("the stop");
    let segmented = read_pcd(&out.join("segmented.pcd")).expect("segmented.pcd");
    assert_eq!(segmented.len(), input.len());
    assert!(out.join("planes.json").is_file());
}

/// `segmented.pcd` keeps the fields every input has (here `label`, and `intensity` of the
/// first cloud alone is dropped), values in input order, and adds `plane`.
#[test]
fn segmented_pcd_keeps_the_inputs_fields() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let floor = |at: &str, intensity: bool| {
        let mut cloud = PointCloud::from_points(
            (0..5000)
                .map(|i| [(i % 100) as f32 * 0.05, (i / 100) as f32 * 0.05, 0.0])
                .collect(),
        );
        cloud.channels.push(Channel {
            name: "label".into(),
            kind: ScalarKind::U32,
            values: (0..5000).map(|i| f64::from(i % 7)).collect(),
        });
        if intensity {
            cloud.channels.push(Channel {
                name: "intensity".into(),
                kind: ScalarKind::F32,
                values: vec![0.5; 5000],
            });
        }
        let path = tmp.path().join(at);
        write_pcd(&path, &cloud, PcdEncoding::Binary).expect("write");
        path
    };
    let (a, b) = (floor("a.pcd", true), floor("b.pcd", false));
    let out = tmp.path().join("one");
    let o = hybridmap(&["planes", s(&a), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let one = read_pcd(&out.join("segmented.pcd")).expect("segmented");
    let names: Vec<&str> = one.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["label", "intensity", "plane"]);
    assert_eq!(
        one.channels[0].values[..8],
        [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0]
    );
    let out = tmp.path().join("two");
    let o = hybridmap(&["planes", s(&a), s(&b), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let two = read_pcd(&out.join("segmented.pcd")).expect("segmented");
    let names: Vec<&str> = two.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["label", "plane"]);
    assert_eq!(two.len(), 10_000);
    assert_eq!(two.channels[0].values[4999..5002], [1.0, 0.0, 1.0]);
}

/// The six faces of a room `size` metres wide, deep and high with its corner at `corner`,
/// sampled every 5 cm, as an unorganized cloud with no pose (world coordinates).
fn box_room(corner: [f32; 3], size: [f32; 3]) -> PointCloud {
    let step = 0.05;
    let n = |len: f32| (len / step).round() as usize + 1;
    let mut points = Vec::new();
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0.0, size[axis]] {
            for i in 0..n(size[u]) {
                for j in 0..n(size[v]) {
                    let mut p = [0.0f32; 3];
                    p[axis] = side;
                    p[u] = i as f32 * step;
                    p[v] = j as f32 * step;
                    points.push([p[0] + corner[0], p[1] + corner[1], p[2] + corner[2]]);
                }
            }
        }
    }
    PointCloud::from_points(points)
}

/// A cloud in world coordinates, its room far from the origin: the sensor is taken inside
/// the cloud, with a warning saying so, and the room comes out right; a `--sensor` given
/// is used as it is, without a warning.
#[test]
fn a_cloud_in_world_coordinates_gets_its_sensor_inside_and_a_warning() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cloud = tmp.path().join("world.pcd");
    let room = box_room([12.0, -7.0, 0.0], [5.0, 4.0, 2.6]);
    write_pcd(&cloud, &room, PcdEncoding::Binary).expect("write");
    let out = tmp.path().join("out");
    let o = hybridmap(&["planes", s(&cloud), "--out", s(&out)]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("world.pcd: the cloud frame's origin lies outside the cloud")
            && err.contains("(14.50, -5.00, 1.30)"),
        "{err}"
    );
    let planes = common::json(&out.join("planes.json"));
    let r = &planes["room"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let (w, d) = (
        f(&r["width"]).max(f(&r["depth"])),
        f(&r["width"]).min(f(&r["depth"])),
    );
    assert!((w - 5.0).abs() < 0.2 && (d - 4.0).abs() < 0.2, "room {r}");
    assert!(
        (f(&r["center"][0]) - 14.5).abs() < 0.2 && (f(&r["center"][1]) + 5.0).abs() < 0.2,
        "room {r}"
    );
    // A sensor given is the user's word.
    let o = hybridmap(&[
        "planes",
        s(&cloud),
        "--sensor",
        "14,-5,1",
        "--out",
        s(&out),
        "--force",
    ]);
    let err = stderr(&o);
    assert!(o.status.success() && !err.contains("warning"), "{err}");
}

/// The shared bobkov office cloud is in world coordinates, its room 0.7 m beside the
/// origin: with the sensor at the origin the room came out 4.1 x 0.75 m; taken inside the
/// cloud, it is the office (about 3.5 x 5.3 m of walls seen).
#[test]
fn the_bobkov_office_cloud_gets_its_room() {
    let cloud = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/clouds/bobkov_office_room1_labelled.pcd");
    if !cloud.is_file() {
        common::say_skipped(&format!("{} is absent", cloud.display()));
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("out");
    let o = hybridmap(&["planes", s(&cloud), "--out", s(&out)]);
    let err = stderr(&o);
    assert!(
        o.status.success() && err.contains("origin lies outside the cloud"),
        "{err}"
    );
    let planes = common::json(&out.join("planes.json"));
    let r = &planes["room"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let (w, d) = (f(&r["width"]), f(&r["depth"]));
    assert!(w.min(d) > 3.0 && w.max(d) > 4.5, "room {r}");
}
