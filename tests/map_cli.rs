//! `hybridmap map` end to end on a small simulated world: two rooms, a door, sideboards
//! hiding a wall from the planar scanners, a table; and its failures on bad input (no
//! run, a corrupt sweep index, no valid scanner mount in the run's `config.json`, an
//! unknown setting).

mod common;

use common::{
    Door, Furniture, Room, Row, SharedRun, copy_dir, hybridmap, json, rooms_in_a_row, s, stderr,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Two rooms of 5 m x 4 m, a 1 m door, a stop in each; a table in room a and three
/// sideboards along room b's south wall.
fn world() -> String {
    let sideboard = |x| Furniture {
        kind: "sideboard",
        at: [x, 0.35],
        yaw_deg: Some(180.0),
    };
    rooms_in_a_row(&Row {
        name: "two_rooms",
        wall_thickness_m: Some(0.12),
        ceiling_z_m: Some(2.6),
        start: Some([1.5, 2.0, 0.0]),
        depth_m: 4.0,
        rooms: &[
            Room {
                name: "a",
                width_m: 5.0,
                scan_stops: &[[2.5, 2.2]],
            },
            Room {
                name: "b",
                width_m: 5.0,
                scan_stops: &[[7.5, 2.0]],
            },
        ],
        doors: &[Door {
            y_m: 2.0,
            width_m: Some(1.0),
        }],
        furniture: &[
            Furniture {
                kind: "table",
                at: [2.5, 3.0],
                yaw_deg: None,
            },
            sideboard(5.9),
            sideboard(7.5),
            sideboard(9.1),
        ],
        tour: &[],
    })
}

/// The run of [`world`], shared by the tests of this file.
static RUN: SharedRun = SharedRun::new(world);

/// Few particles: the test suite runs in debug builds.
const CONFIG: &str = "[slam]\nparticles = 6\n";

/// `hybridmap map RUN --out OUT --config DIR/map.toml EXTRA...`, with `DIR` the folder of
/// `out` (where each test writes its settings).
fn map(run: &Path, out: &Path, extra: &[&str]) -> Output {
    let config = out.parent().expect("parent").join("map.toml");
    let mut args = vec!["map", s(run), "--out", s(out), "--config", s(&config)];
    args.extend_from_slice(extra);
    hybridmap(&args)
}

/// A copy of the shared run as `DIR/run`, for a test that changes it.
fn copied_run(dir: &Path) -> PathBuf {
    let run = dir.join("run");
    copy_dir(&RUN.get().run, &run);
    run
}

#[test]
fn the_pipeline_finds_both_rooms_the_door_the_hidden_wall_and_the_table() {
    let tmp = tempfile::tempdir().expect("tempdir");
    std::fs::write(tmp.path().join("map.toml"), CONFIG).expect("config");
    let shared = RUN.get();
    let run = shared.run.clone();
    let out = tmp.path().join("map");
    let o = map(&run, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in [
        "map_2d.pgm",
        "map_2d.yaml",
        "map_2d.png",
        "map_hybrid.pgm",
        "map_hybrid.yaml",
        "map_hybrid.png",
        "trajectory.tum",
        "planes/stop_0000.json",
        "planes/stop_0001.json",
        "planes/merged.json",
        "rooms.png",
        "rooms_preview.png",
        "topology.json",
        "topology_2d.json",
        "evaluation.json",
        "report.html",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    // The command ends by listing what it wrote.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let wrote = stdout
        .lines()
        .find(|l| l.starts_with("wrote "))
        .unwrap_or_default();
    assert!(
        wrote.contains("map_2d.pgm")
            && wrote.contains("planes/ (3 files)")
            && wrote.contains("rooms_preview.png"),
        "{stdout}"
    );
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .expect("list")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "staging left behind");

    let e = json(&out.join("evaluation.json"));
    assert!(e["pose"]["ate_rmse_m"].as_f64().expect("ate") < 0.05);
    let t = &e["topology"];
    assert_eq!(t["rooms_found"], 2, "{t}");
    assert_eq!(t["doors_found"], 1, "{t}");
    assert_eq!(t["extra_rooms"], 0, "{t}");
    // The sideboards hide room b's south wall from the planar scanners: the hybrid
    // rectangle reaches the wall, the planar one stops at the sideboards.
    let iou = |t: &serde_json::Value, name: &str| {
        t["rooms"]
            .as_array()
            .expect("rooms")
            .iter()
            .find(|r| r["name"] == name)
            .and_then(|r| r["iou"].as_f64())
            .expect("room b")
    };
    let (hybrid_b, planar_b) = (iou(t, "b"), iou(&e["topology_2d"], "b"));
    assert!(hybrid_b >= 0.9, "hybrid IoU {hybrid_b}");
    assert!(hybrid_b > planar_b + 0.03, "{hybrid_b} vs 2D {planar_b}");
    let walls = e["walls"]["recall"].as_f64().expect("recall");
    let walls_2d = e["walls_2d"]["recall"].as_f64().expect("recall");
    assert!(
        walls >= 0.95 && walls > walls_2d + 0.03,
        "{walls} vs {walls_2d}"
    );
    assert!(e["tables"]["found"].as_u64().expect("tables") >= 1);
    assert!(e["tables"]["max_height_error_m"].as_f64().expect("error") <= 0.03);

    let topology = json(&out.join("topology.json"));
    let places: Vec<&serde_json::Value> = topology["rooms"]
        .as_array()
        .expect("rooms")
        .iter()
        .flat_map(|r| r["places"].as_array().expect("places"))
        .collect();
    assert!(
        places
            .iter()
            .any(|p| p["kind"] == "table_top"
                && p["outline"].as_array().is_some_and(|o| o.len() >= 3)),
        "{places:?}"
    );
    assert!(!topology["walls_3d"].as_array().expect("walls").is_empty());

    // One self-contained page: images inline, no script, nothing fetched.
    let html = std::fs::read_to_string(out.join("report.html")).expect("report");
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    assert!(html.contains("data:image/png;base64,"));
    assert!(!html.contains("<script"));
    for fetch in ["src=\"http", "href=\"http", "url(http", "<link"] {
        assert!(
            !html.contains(fetch),
            "the report fetches something: {fetch}"
        );
    }
    assert!(html.contains("2D alone") && html.contains("hybrid"));
    // Every map has metric axes and a scale bar (two grids, two topologies); the grids
    // show the path and every stop by its number; legends keep each swatch with its label.
    assert_eq!(html.matches("x, y in metres").count(), 4);
    assert!(html.matches("<polyline").count() >= 2);
    let stops = json(&run.join("sweeps.json"))["stops"]
        .as_array()
        .map_or(0, Vec::len);
    assert!(stops > 0);
    // Each stop on both grids and on its planes tile.
    let discs = html.matches("fill=\"rgb(0,150,160)\"").count();
    assert_eq!(discs, 3 * stops, "{discs} discs for {stops} stops");
    assert!(html.contains(".key .item { white-space: nowrap;"));
    assert!(
        !html.contains("class=\"sw\"></span>"),
        "a swatch with no style"
    );
    screenshot_if_chromium(&out.join("report.html"), tmp.path());

    // Same run, same seed: the same maps and graph.
    let again = tmp.path().join("again");
    let o = map(&run, &again, &[]);
    assert!(o.status.success());
    for file in ["topology.json", "map_hybrid.pgm", "rooms.png"] {
        assert_eq!(
            std::fs::read(out.join(file)).expect("first"),
            std::fs::read(again.join(file)).expect("second"),
            "{file} differs between runs"
        );
    }
    // An existing output folder is kept unless --force.
    let o = map(&run, &out, &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--force"));
    assert!(out.join("report.html").is_file());
}

/// Renders the report with headless Chromium, where one is installed, at 1400 and 900 px
/// wide, into `CARGO_TARGET_TMPDIR/report_WIDTH.png` for a person to look at; each shows
/// the maps with the robot's path and stops drawn (the path's colour covers many pixels).
fn screenshot_if_chromium(report: &Path, dir: &Path) {
    let Some(browser) = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
    else {
        common::say_skipped("no chromium: the report's rendering is not checked");
        return;
    };
    for width in [1400u32, 900] {
        let shot = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("report_{width}.png"));
        let profile = dir.join(format!("chromium_{width}"));
        let o = Command::new(browser)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--hide-scrollbars",
                &format!("--user-data-dir={}", profile.display()),
                &format!("--screenshot={}", shot.display()),
                &format!("--window-size={width},4000"),
                &format!("file://{}", report.display()),
            ])
            .output()
            .expect("chromium runs");
        assert!(o.status.success(), "{}", stderr(&o));
        let image = image::open(&shot)
            .unwrap_or_else(|e| panic!("{}: {e}", shot.display()))
            .to_rgb8();
        assert_eq!(image.width(), width);
        // The path and stops are drawn in rgb(0, 150, 160) on both grids, side by side:
        // on the left half of the page and on the right.
        let mut halves = [0usize; 2];
        for (x, _, p) in image.enumerate_pixels() {
            if p[0] < 40 && (130..=170).contains(&p[1]) && (140..=180).contains(&p[2]) {
                halves[usize::from(x >= width / 2)] += 1;
            }
        }
        assert!(
            halves.iter().all(|&n| n > 300),
            "{width} px: {halves:?} pixels of the path, left and right"
        );
    }
}

#[test]
fn bad_runs_fail_naming_what_is_wrong() {
    let tmp = tempfile::tempdir().expect("tempdir");
    std::fs::write(tmp.path().join("map.toml"), CONFIG).expect("config");
    let out = tmp.path().join("out");
    // Not a run directory.
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).expect("mkdir");
    let o = map(&empty, &out, &[]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("empty") && err.contains("log.clf"), "{err}");
    assert!(!err.contains("panicked"));
    // A run whose sweep index is corrupt.
    let run = copied_run(tmp.path());
    std::fs::write(run.join("sweeps.json"), "{ \"stops\": [ oops").expect("corrupt");
    let o = map(&run, &out, &[]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("sweeps.json") && err.contains("line 1"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    assert!(!out.exists(), "nothing is written on failure");
    // An unknown setting.
    std::fs::write(tmp.path().join("map.toml"), "[slam]\nparticels = 3\n").expect("config");
    let o = map(&run, &out, &[]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("map.toml") && err.contains("particels"),
        "{err}"
    );
}

#[test]
fn the_run_must_give_its_scanner_mount_in_config_json() {
    let tmp = tempfile::tempdir().expect("tempdir");
    std::fs::write(tmp.path().join("map.toml"), CONFIG).expect("config");
    let run = copied_run(tmp.path());
    let config = run.join("config.json");
    let out = tmp.path().join("out");
    // No config.json, then one whose mount is not on the robot.
    std::fs::remove_file(&config).expect("remove config.json");
    let far = r#"{"rotating": {"mount_m": [0.0, 0.0, 1e308]}}"#;
    for settings in [None, Some(far)] {
        if let Some(text) = settings {
            std::fs::write(&config, text).expect("write config.json");
        }
        let o = map(&run, &out, &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "config.json {settings:?}: {err}");
        assert!(
            err.contains("config.json") && err.contains("mount_m"),
            "{settings:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{settings:?}: nothing is written on failure");
    }
}
