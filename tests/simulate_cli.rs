//! `hybridmap simulate` end to end: the run directory it writes, read back with the
//! project's own readers, and its errors.

mod common;

use common::{
    Door, Furniture, PLAN_RESOLUTION_M, Room, Row, Waypoint, generated_plan, hybridmap, json,
    rooms_in_a_row, s, simulate, simulate_plan, stderr, write_grey_png,
};
use hybridmap::run_dir::{SweepIndex, read_json};
use hybridmap_formats::carmen::{LaserKind, ParseMode, read_log};
use hybridmap_formats::pcd::read_pcd;
use hybridmap_formats::tum::read_tum;
use std::path::{Path, PathBuf};

/// Two rooms of 4 m x 3 m with a door of the default width, a table and a sideboard, and
/// a tour that scans in each room.
fn small_world() -> String {
    rooms_in_a_row(&Row {
        name: "two_rooms",
        start: Some([1.5, 1.5, 0.0]),
        depth_m: 3.0,
        rooms: &[
            Room {
                name: "a",
                width_m: 4.0,
                scan_stops: &[],
            },
            Room {
                name: "b",
                width_m: 4.0,
                scan_stops: &[],
            },
        ],
        doors: &[Door {
            y_m: 1.5,
            width_m: None,
        }],
        furniture: &[
            Furniture {
                kind: "table",
                at: [6.0, 2.4],
                yaw_deg: None,
            },
            Furniture {
                kind: "sideboard",
                at: [2.0, 0.3],
                yaw_deg: Some(180.0),
            },
        ],
        tour: &[
            Waypoint {
                at: [2.0, 1.5],
                scan: true,
            },
            Waypoint {
                at: [6.0, 1.2],
                scan: true,
            },
        ],
        ..Row::default()
    })
}

/// [`small_world`] simulated with `seed` into `DIR/NAME` (its world in `DIR/NAME.toml`).
fn simulate_small(dir: &Path, name: &str, seed: &str) -> PathBuf {
    simulate(dir, &small_world(), name, &["--seed", seed])
}

#[test]
fn the_run_directory_reads_back_with_standard_readers() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = simulate_small(tmp.path(), "run", "7");
    let log = read_log(&run.join("log.clf"), ParseMode::Strict).expect("the log parses");
    let front = log.lasers().filter(|l| l.kind == LaserKind::Front).count();
    let rear = log.lasers().filter(|l| l.kind == LaserKind::Rear).count();
    assert!(
        front > 50 && front.abs_diff(rear) <= 1,
        "{front} front, {rear} rear scans"
    );
    assert_eq!(log.odometry().count(), front + rear);
    for scan in log.lasers() {
        assert_eq!(scan.ranges_m.len(), 361);
        assert!(scan.robot_pose.is_some() && scan.laser_pose.is_some());
    }
    let params = log.params();
    assert_eq!(
        params.get("robot_frontlaser_offset").map(String::as_str),
        Some("0.280000")
    );

    let truth =
        read_tum(&run.join("truth/trajectory.tum"), &Default::default()).expect("truth trajectory");
    assert_eq!(truth.len(), front + rear);

    let index: SweepIndex = read_json(&run.join("sweeps.json")).expect("sweeps.json");
    let truth_index: SweepIndex =
        read_json(&run.join("truth/sweeps.json")).expect("truth/sweeps.json");
    assert_eq!(index.stops.len(), 2);
    for (stop, true_stop) in index.stops.iter().zip(&truth_index.stops) {
        let cloud = read_pcd(&run.join(&stop.file)).expect("sweep PCD");
        assert_eq!(cloud.len(), stop.points);
        assert!(
            (200_000..=240_800).contains(&cloud.len()),
            "{} points",
            cloud.len()
        );
        let vp = cloud.viewpoint.translation.vector;
        assert!((vp.x - stop.pose.x).abs() < 1e-9 && (vp.y - stop.pose.y).abs() < 1e-9);
        let labelled = read_pcd(&run.join("truth").join(&true_stop.file)).expect("truth PCD");
        assert_eq!(labelled.points, cloud.points);
        let labels = labelled.channel("label").expect("label field");
        assert!(
            labels.values.iter().all(|&l| l >= 0.0),
            "no people in this world"
        );
        assert!(true_stop.room.is_some());
    }
    let world: serde_json::Value = read_json(&run.join("truth/world.json")).expect("world.json");
    assert_eq!(world["rooms"].as_array().map(Vec::len), Some(2));
    assert_eq!(world["doors"][0]["rooms"], serde_json::json!([1, 2]));
    assert!(
        world["surfaces"]
            .as_array()
            .is_some_and(|s| s.iter().any(|s| s["label"] == "table"))
    );
    // Nothing but the run is left beside it.
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .expect("dir")
        .filter_map(Result::ok)
        .map(|e| e.file_name())
        .collect();
    assert_eq!(leftovers.len(), 2, "{leftovers:?}");
}

#[test]
fn the_same_seed_writes_the_same_files_and_another_seed_others() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let a = simulate_small(tmp.path(), "a", "3");
    let b = simulate_small(tmp.path(), "b", "3");
    let c = simulate_small(tmp.path(), "c", "4");
    for file in [
        "log.clf",
        "sweeps/0000.pcd",
        "sweeps/0001.pcd",
        "truth/trajectory.tum",
    ] {
        let (fa, fb) = (
            std::fs::read(a.join(file)).expect("a"),
            std::fs::read(b.join(file)).expect("b"),
        );
        assert!(fa == fb, "{file} differs between two runs of the same seed");
    }
    assert_ne!(
        std::fs::read(a.join("log.clf")).expect("a"),
        std::fs::read(c.join("log.clf")).expect("c")
    );
}

#[test]
fn an_existing_run_is_kept_unless_forced() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = simulate_small(tmp.path(), "run", "1");
    let world = tmp.path().join("run.toml");
    let args = ["simulate", "--world", s(&world), "--out", s(&run)];
    let o = hybridmap(&args);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("exists; choose another --out or pass --force"));
    let o = hybridmap(&[&args[..], &["--force"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_worlds_fail_with_the_file_and_the_place_named() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let bad = tmp.path().join("bad.toml");
    // The door's line cut short: a TOML syntax error.
    let world = small_world();
    let unclosed = world.replace(
        "[[doors]]\ncenter = [4.0, 1.5]",
        "[[doors]]\ncenter = [4.0, 1.5",
    );
    assert_ne!(unclosed, world, "the world has the door to break");
    std::fs::write(&bad, unclosed).expect("write");
    let out = tmp.path().join("never");
    let o = hybridmap(&["simulate", "--world", s(&bad), "--out", s(&out)]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("bad.toml") && err.contains("line"), "{err}");
    assert!(!out.exists());

    // The door moved off the wall.
    let misplaced = world.replace("center = [4.0, 1.5]", "center = [2.0, 1.5]");
    assert_ne!(misplaced, world, "the world has the door to move");
    std::fs::write(&bad, misplaced).expect("write");
    let o = hybridmap(&["simulate", "--world", s(&bad), "--out", s(&out)]);
    let err = stderr(&o);
    assert!(!o.status.success() && err.contains("doors[0]"), "{err}");

    let o = hybridmap(&["simulate", "--world", "atlantis", "--out", s(&out)]);
    assert!(!o.status.success() && stderr(&o).contains("office"));
    assert!(!out.exists());
}

#[test]
fn help_explains_every_option() {
    let o = hybridmap(&["simulate", "--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for option in [
        "--world", "--seed", "--people", "--config", "--out", "--force",
    ] {
        assert!(text.contains(option), "{option} missing from:\n{text}");
    }
}

/// A generated plan of rooms in a row is segmented into its rooms, scanned once in each,
/// furnished from its furnished variant, and mapped end to end by `map`.
#[test]
fn a_floor_plan_is_segmented_furnished_toured_and_mapped() {
    let tmp = tempfile::tempdir().expect("tempdir");
    for seed in 1..=3u64 {
        let n_rooms = 2 + seed as usize % 2;
        let plan_px = generated_plan(n_rooms, seed);
        let seed_arg = seed.to_string();
        let run = simulate_plan(
            tmp.path(),
            &plan_px,
            &format!("plan{seed}"),
            &["--seed", &seed_arg],
        );
        // One scan stop in each room, where the truth says the robot stood.
        let truth: SweepIndex = read_json(&run.join("truth/sweeps.json")).expect("sweeps.json");
        let mut visited: Vec<usize> = truth
            .stops
            .iter()
            .filter_map(|stop| {
                let (x, y) = (stop.pose.x, stop.pose.y);
                plan_px
                    .rooms
                    .iter()
                    .position(|r| r[0] < x && x < r[2] && r[1] < y && y < r[3])
            })
            .collect();
        visited.sort_unstable();
        assert_eq!(visited, (0..n_rooms).collect::<Vec<_>>(), "seed {seed}");
        // A table and a shelf in every room.
        let world = json(&run.join("truth/world.json"));
        let kinds: Vec<&str> = world["furniture"]
            .as_array()
            .expect("furniture")
            .iter()
            .filter_map(|f| f["kind"].as_str())
            .collect();
        for kind in ["table", "shelf"] {
            let count = kinds.iter().filter(|&&k| k == kind).count();
            assert_eq!(count, n_rooms, "seed {seed}: {kind} in {kinds:?}");
        }
        assert_eq!(world["doors"].as_array().map(Vec::len), Some(n_rooms - 1));
    }
    // And `map` takes such a run: every room and door found, against the plan's truth.
    let out = tmp.path().join("map1");
    let o = hybridmap(&["map", s(&tmp.path().join("plan1_run")), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let topology = &json(&out.join("evaluation.json"))["topology"];
    let n_rooms = 3;
    assert_eq!(
        topology["rooms_found"].as_u64(),
        Some(n_rooms),
        "{topology}"
    );
    assert_eq!(
        topology["doors_found"].as_u64(),
        Some(n_rooms - 1),
        "{topology}"
    );
}

/// A plan whose rooms the robot cannot all reach is toured where it can go, with a warning
/// naming each room left out.
#[test]
fn rooms_out_of_reach_are_left_out_with_a_warning() {
    let mut plan_px = generated_plan(2, 7);
    // Close the door between the two rooms: a wall with no gap.
    let [_, _, x1, _] = plan_px.rooms[0];
    let c = (x1 / PLAN_RESOLUTION_M).round() as usize;
    for r in 0..plan_px.height {
        for k in c..c + 2 {
            let v = &mut plan_px.plain[r * plan_px.width + k];
            if *v == 255 {
                *v = 0;
            }
        }
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = tmp.path().join("closed.png");
    write_grey_png(&plan, plan_px.width, plan_px.height, &plan_px.plain);
    let run = tmp.path().join("run");
    let o = hybridmap(&["simulate", "--world", s(&plan), "--out", s(&run)]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(
        err.matches("left out of the tour: room").count(),
        1,
        "{err}"
    );
    let index: SweepIndex = read_json(&run.join("sweeps.json")).expect("sweeps.json");
    assert_eq!(index.stops.len(), 1);
}

/// The help names every embedded world, an unknown one is an error listing them, and no
/// default is printed twice.
#[test]
fn help_lists_the_embedded_worlds_and_an_unknown_world_names_them() {
    let help = hybridmap(&["simulate", "--help"]);
    let text = String::from_utf8_lossy(&help.stdout).to_string();
    assert!(
        text.contains("office") && text.contains("lab_floor"),
        "{text}"
    );
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("run");
    for args in [
        vec!["simulate", "--world", "nowhere", "--out", s(&out)],
        vec!["demo", "--world", "nowhere", "--out", s(&out)],
    ] {
        let o = hybridmap(&args);
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?}: {err}");
        assert!(
            err.contains("office") && err.contains("lab_floor"),
            "{args:?}: {err}"
        );
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    for command in [
        &["simulate"][..],
        &["slam"],
        &["planes"],
        &["rooms"],
        &["map"],
        &["demo"],
        &["eval", "rooms"],
        &["eval", "trajectory"],
        &["eval", "topology"],
        &["eval", "route"],
        &["route"],
    ] {
        let mut args = command.to_vec();
        args.push("--help");
        let o = hybridmap(&args);
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(o.status.success(), "{args:?}");
        for line in text.lines() {
            assert!(line.matches("[default").count() <= 1, "{args:?}: {line}");
        }
    }
}
