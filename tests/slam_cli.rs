//! `hybridmap slam` and `hybridmap eval trajectory` end to end on a simulated run.

use hybridmap_formats::map_server::read_map;
use hybridmap_formats::tum::read_tum;
use std::path::Path;
use std::process::{Command, Output};

const WORLD: &str = r#"
name = "two_rooms"
start = [1.5, 1.5, 0]
[[rooms]]
name = "a"
polygon = [[0, 0], [5, 0], [5, 4], [0, 4]]
[[rooms]]
name = "b"
polygon = [[5, 0], [10, 0], [10, 4], [5, 4]]
[[walls]]
from = [0, 0]
to = [10, 0]
[[walls]]
from = [10, 0]
to = [10, 4]
[[walls]]
from = [10, 4]
to = [0, 4]
[[walls]]
from = [0, 4]
to = [0, 0]
[[walls]]
from = [5, 0]
to = [5, 4]
[[doors]]
center = [5.0, 2.0]
[[furniture]]
kind = "table"
at = [7.5, 3.0]
[[tour]]
at = [8.5, 1.2]
[[tour]]
at = [2.0, 3.0]
"#;

fn hybridmap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hybridmap"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn simulated_run(dir: &Path) -> std::path::PathBuf {
    let world = dir.join("world.toml");
    std::fs::write(&world, WORLD).expect("write world");
    let run = dir.join("run");
    let o = hybridmap(&["simulate", "--world", s(&world), "--out", s(&run)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    run
}

#[test]
fn slam_writes_a_map_and_one_pose_per_front_scan_and_eval_scores_it() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = simulated_run(tmp.path());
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
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let map = read_map(&out.join("map.yaml")).expect("map_server map");
    assert!((map.resolution_m - 0.035).abs() < 1e-12);
    assert!(map.cells.contains(&100) && map.cells.contains(&0));
    assert!(out.join("map.png").exists() && out.join("map.pgm").exists());

    let trajectory = read_tum(&out.join("trajectory.tum")).expect("trajectory");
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
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let ate = e["ate_rmse_m"].as_f64().expect("ate");
    assert!(ate < 0.03, "ATE {ate}");
    assert_eq!(e["matched"].as_u64(), Some(front_stamps.len() as u64));
}

#[test]
fn corrupt_lines_are_skipped_with_a_warning_each() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = simulated_run(tmp.path());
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
    let err = String::from_utf8_lossy(&o.stderr);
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
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("empty.clf") && err.contains("no laser scans"),
        "{err}"
    );
    assert!(!out.join("map.pgm").exists());
    let o = hybridmap(&["slam", s(&tmp.path().join("missing.clf")), "--out", s(&out)]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("missing.clf"));
}

#[test]
fn a_truncated_compressed_log_fails_with_its_name_and_no_output() {
    use std::io::Write;
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = simulated_run(tmp.path());
    let text = std::fs::read(run.join("log.clf")).expect("log");
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&text).expect("compress");
    let bytes = gz.finish().expect("compress");
    let cut = tmp.path().join("cut.clf.gz");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let out = tmp.path().join("out");
    let o = hybridmap(&["slam", s(&cut), "--out", s(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("cut.clf.gz"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.join("trajectory.tum").exists());
}
