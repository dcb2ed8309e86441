//! `hybridmap slam` and `hybridmap eval trajectory` end to end on a simulated run.

mod common;

use common::{
    Door, Furniture, Room, Row, SharedRun, Waypoint, hybridmap, rooms_in_a_row, s, stderr,
};
use hybridmap_formats::map_server::read_map;
use hybridmap_formats::tum::read_tum;

/// Two rooms of 5 m x 4 m with a door of the default width and a table; a tour through
/// both without 3D scans.
fn world() -> String {
    rooms_in_a_row(&Row {
        name: "two_rooms",
        start: Some([1.5, 1.5, 0.0]),
        depth_m: 4.0,
        rooms: &[
            Room {
                name: "a",
                width_m: 5.0,
                scan_stops: &[],
            },
            Room {
                name: "b",
                width_m: 5.0,
                scan_stops: &[],
            },
        ],
        doors: &[Door {
            y_m: 2.0,
            width_m: None,
        }],
        furniture: &[Furniture {
            kind: "table",
            at: [7.5, 3.0],
            yaw_deg: None,
        }],
        tour: &[
            Waypoint {
                at: [8.5, 1.2],
                scan: false,
            },
            Waypoint {
                at: [2.0, 3.0],
                scan: false,
            },
        ],
        ..Row::default()
    })
}

/// The run of [`world`], shared by the tests of this file (none changes it).
static RUN: SharedRun = SharedRun::new(world);

#[test]
fn slam_writes_a_map_and_one_pose_per_front_scan_and_eval_scores_it() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let shared = RUN.get();
    let run = &shared.run;
    let out = tmp.path().join("slam");
    let o = hybridmap(&[
        "slam",
        s(&run.join("log.clf")),
        "--out",
        s(&out),
        "--particles",
        "8",
        "--seed",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));

    let map = read_map(&out.join("map.yaml")).expect("map_server map");
    assert!((map.resolution_m - 0.035).abs() < 1e-12);
    assert!(map.cells.contains(&100) && map.cells.contains(&0));
    assert!(out.join("map.png").exists() && out.join("map.pgm").exists());

    let trajectory =
        read_tum(&out.join("trajectory.tum"), &Default::default()).expect("trajectory");
    let log = std::fs::read_to_string(run.join("log.clf")).expect("log");
    let front_stamps: Vec<f64> = log
        .lines()
        .filter(|l| l.starts_with("FLASER"))
        .map(|l| {
            let t: Vec<&str> = l.split_whitespace().collect();
            let n: usize = t[1].parse().expect("count");
            t[2 + n + 6].parse().expect("stamp")
        })
        .collect();
    assert_eq!(trajectory.len(), front_stamps.len());
    assert!(
        trajectory
            .iter()
            .zip(&front_stamps)
            .all(|(p, t)| (p.timestamp_s - t).abs() < 1e-6)
    );

    let o = hybridmap(&[
        "eval",
        "trajectory",
        s(&out.join("trajectory.tum")),
        s(&run.join("truth/trajectory.tum")),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let ate = e["ate_rmse_m"].as_f64().expect("ate");
    assert!(ate < 0.03, "ATE {ate}");
    assert_eq!(e["matched"].as_u64(), Some(front_stamps.len() as u64));
}

#[test]
fn corrupt_lines_are_skipped_with_a_warning_each() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let shared = RUN.get();
    let run = &shared.run;
    let log = std::fs::read_to_string(run.join("log.clf")).expect("log");
    let mut lines: Vec<String> = log.lines().map(str::to_string).collect();
    let flaser: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].starts_with("FLASER"))
        .collect();
    lines[flaser[10]] = "FLASER 361 1.0 2.0 oops".into();
    lines[flaser[20]].truncate(40);
    lines[flaser[30]] = lines[flaser[30]].replacen("FLASER 361", "FLASER 9999", 1);
    let broken = tmp.path().join("broken.clf");
    std::fs::write(&broken, lines.join("\n")).expect("write");
    let o = hybridmap(&[
        "slam",
        s(&broken),
        "--out",
        s(&tmp.path().join("out")),
        "--particles",
        "4",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("warning").count(), 3, "{err}");
    assert!(err.contains(&format!("line {}", flaser[10] + 1)), "{err}");
}

#[test]
fn a_log_without_scans_fails_clearly() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let log = tmp.path().join("empty.clf");
    std::fs::write(&log, "# nothing\nODOM 0 0 0 0 0 0 1.0 host 1.0\n").expect("write");
    let out = tmp.path().join("out");
    let o = hybridmap(&["slam", s(&log), "--out", s(&out)]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("empty.clf") && err.contains("no laser scans"),
        "{err}"
    );
    assert!(!out.join("map.pgm").exists());
    let o = hybridmap(&["slam", s(&tmp.path().join("missing.clf")), "--out", s(&out)]);
    assert!(!o.status.success() && stderr(&o).contains("missing.clf"));
}

#[test]
fn a_truncated_compressed_log_fails_with_its_name_and_no_output() {
    use std::io::Write;
    let tmp = tempfile::tempdir().expect("tempdir");
    let shared = RUN.get();
    let run = &shared.run;
    let text = std::fs::read(run.join("log.clf")).expect("log");
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&text).expect("compress");
    let bytes = gz.finish().expect("compress");
    let cut = tmp.path().join("cut.clf.gz");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let out = tmp.path().join("out");
    let o = hybridmap(&["slam", s(&cut), "--out", s(&out)]);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("cut.clf.gz"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.join("trajectory.tum").exists());
}

/// The log of [`RUN`] with `edit` applied to its lines; returns the path written.
fn edited_log(
    dir: &std::path::Path,
    name: &str,
    mut edit: impl FnMut(&mut Vec<String>),
) -> std::path::PathBuf {
    let shared = RUN.get();
    let log = std::fs::read_to_string(shared.run.join("log.clf")).expect("log");
    let mut lines: Vec<String> = log.lines().map(str::to_string).collect();
    edit(&mut lines);
    let path = dir.join(name);
    std::fs::write(&path, lines.join("\n")).expect("write");
    path
}

/// Indices of the lines starting with `kind`.
fn lines_of(lines: &[String], kind: &str) -> Vec<usize> {
    (0..lines.len())
        .filter(|&i| lines[i].starts_with(kind))
        .collect()
}

/// Replaces token `k` of a message line.
fn set_token(line: &mut String, k: usize, value: &str) {
    let mut t: Vec<&str> = line.split_whitespace().collect();
    t[k] = value;
    *line = t.join(" ");
}

/// A laser pose whose `y` lost its decimal point (`2.546269` read as `23546269`, the line
/// of a real log that once aborted the filter with a capacity overflow) and an odometry
/// pose 40 km away: each line is skipped with a warning naming it, and the map is made.
#[test]
fn a_pose_no_robot_could_reach_is_skipped_with_a_warning() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut corrupted = (0, 0);
    let log = edited_log(tmp.path(), "corrupt.clf", |lines| {
        let flaser = lines_of(lines, "FLASER");
        let odom = lines_of(lines, "ODOM");
        let (f, o) = (flaser[flaser.len() / 2], odom[odom.len() / 3]);
        let n: usize = lines[f]
            .split_whitespace()
            .nth(1)
            .expect("count")
            .parse()
            .expect("n");
        set_token(&mut lines[f], 2 + n + 1, "23546269");
        set_token(&mut lines[o], 1, "40000.5");
        corrupted = (f + 1, o + 1);
    });
    let out = tmp.path().join("out");
    let o = hybridmap(&["slam", s(&log), "--out", s(&out), "--particles", "4"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.matches("warning").count(), 2, "{err}");
    for line in [corrupted.0, corrupted.1] {
        assert!(err.contains(&format!("corrupt.clf line {line}: ")), "{err}");
    }
    assert!(
        err.contains("23546 km") && err.contains("not a possible motion"),
        "{err}"
    );
    let map = read_map(&out.join("map.yaml")).expect("map");
    // The two rooms and the range around them, not a map stretched towards the bad pose.
    assert!(
        map.width as f64 * map.resolution_m < 60.0 && map.height as f64 * map.resolution_m < 60.0,
        "{} x {} cells",
        map.width,
        map.height
    );
}

/// When more than the share a log may lose is skipped, the log is refused with the count and
/// no output; `--max-skipped-share` allows more.
#[test]
fn a_log_that_loses_too_many_lines_is_refused() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let log = edited_log(tmp.path(), "many.clf", |lines| {
        for k in lines_of(lines, "ODOM").into_iter().step_by(2) {
            lines[k] = "ODOM not a number".into();
        }
    });
    let out = tmp.path().join("out");
    let o = hybridmap(&["slam", s(&log), "--out", s(&out), "--particles", "4"]);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("many.clf") && err.contains("more than the 10.0 %"),
        "{err}"
    );
    assert!(!out.join("map.pgm").exists());
    // With a larger share allowed, the same log maps.
    let o = hybridmap(&[
        "slam",
        s(&log),
        "--out",
        s(&out),
        "--particles",
        "4",
        "--max-skipped-share",
        "0.5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A log whose odometry and range span more than the largest map is an error naming the
/// line of the scan from which on it does, before the filter runs; no output is written.
#[test]
fn a_log_wider_than_the_largest_map_is_an_error_naming_the_line() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let config = tmp.path().join("small.toml");
    // The tour spans 7 m, and beams reach 20 m beyond it: 47 m.
    std::fs::write(&config, "max_extent_m = 45.0\n").expect("write");
    let out = tmp.path().join("out");
    let shared = RUN.get();
    let log = shared.run.join("log.clf");
    let o = hybridmap(&["slam", s(&log), "--out", s(&out), "--config", s(&config)]);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("log.clf line ") && err.contains("more than the largest map: 45 m on a side"),
        "{err}"
    );
    assert!(!out.join("map.pgm").exists());
}

/// A negative number is the value of the option it follows (clap takes `-1` for a flag by
/// default), and reaches the option's own check.
#[test]
fn a_negative_number_is_an_option_value() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let log = edited_log(tmp.path(), "log.clf", |_| {});
    let out = tmp.path().join("out");
    let o = hybridmap(&["slam", s(&log), "--out", s(&out), "--max-speed", "-1"]);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("must be positive") && !err.contains("unexpected argument"),
        "{err}"
    );
}
