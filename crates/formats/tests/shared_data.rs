//! Loads every file of the reference data in `../shared/data` (beside the workspace root)
//! and checks what is known about it; then checks that truncated and garbled copies give a
//! clean error naming the file. Each test skips, and says so in the test output, when the folder is absent.

use hybridmap_formats::carmen::{self, LaserKind, ParseMode};
use hybridmap_formats::map_server::{self, OccupancyMap};
use hybridmap_formats::pcd::{self, PcdEncoding};
use hybridmap_formats::{FormatError, PointCloud, ScalarKind, read_cloud, tum};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn data_dir(sub: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(sub);
    if dir.is_dir() {
        Some(dir)
    } else {
        say_skipped(&dir);
        None
    }
}

fn files(dir: &Path, suffix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().ends_with(suffix))
        })
        .collect();
    v.sort();
    v
}

fn name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

type TestResult = Result<(), Box<dyn std::error::Error>>;

#[test]
fn every_file_loads() -> TestResult {
    let Some(root) = data_dir("") else {
        return Ok(());
    };
    let mut loaded = 0;
    for sub in ["laser2d", "floorplans", "clouds"] {
        for path in files(&root.join(sub), "") {
            let n = name(&path);
            if n.ends_with(".clf.gz") {
                carmen::read_log(&path, ParseMode::Strict)?;
            } else if n.ends_with(".tum") {
                tum::read_tum(&path, &Default::default())?;
            } else if n.ends_with(".png") {
                map_server::read_grayscale(&path)?;
            } else if n.ends_with(".pcd") {
                read_cloud(&path)?;
            } else {
                assert!(
                    n.starts_with("LICENSE") || n.starts_with("README"),
                    "unexpected data file {n}"
                );
                continue;
            }
            loaded += 1;
        }
    }
    assert!(loaded >= 6 + 30 + 7, "loaded only {loaded} files");
    Ok(())
}

#[test]
fn carmen_logs_and_trajectories() -> TestResult {
    let Some(dir) = data_dir("laser2d") else {
        return Ok(());
    };
    let expected = [
        ("intel", 910usize, 180usize),
        ("aces", 440, 180),
        ("freiburg-079", 4791, 360),
    ];
    for (stem, scans, beams) in expected {
        let path = dir.join(format!("{stem}.clf.gz"));
        let log = carmen::read_log(&path, ParseMode::Strict)?;
        let lasers: Vec<_> = log.lasers().collect();
        assert_eq!(
            lasers.iter().filter(|l| l.kind == LaserKind::Front).count(),
            scans,
            "{stem}"
        );
        assert_eq!(log.odometry().count(), scans, "{stem}");
        assert!(log.warnings.is_empty() && log.skipped_unknown == 0);
        for l in &lasers {
            assert!(
                [180, 181, 360, 361].contains(&l.ranges_m.len()),
                "{stem} line {}",
                l.line
            );
            assert_eq!(l.ranges_m.len(), beams);
            assert!(l.laser_pose.is_some() && l.robot_pose.is_some());
            assert!((l.beam_angle_rad(0) + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
            assert!(l.beam_angle_rad(beams - 1) < std::f64::consts::FRAC_PI_2);
        }
        let traj = tum::read_tum(
            &dir.join(format!("{stem}.gmapping.tum")),
            &Default::default(),
        )?;
        assert_eq!(traj.len(), scans, "{stem}");
        assert!(
            (traj[0].timestamp_s - lasers[0].timestamp_s).abs() < 1e-6,
            "{stem}"
        );
        // Writing the log and reading it back gives the same messages.
        let tmp = tempfile::tempdir()?;
        let out = tmp.path().join(format!("{stem}.clf.gz"));
        carmen::write_log(&out, &log)?;
        let back = carmen::read_log(&out, ParseMode::Strict)?;
        assert_eq!(back.messages.len(), log.messages.len());
        for (a, b) in log.messages.iter().zip(&back.messages) {
            assert_eq!(carmen::format_message(a), carmen::format_message(b));
        }
        assert_eq!(
            back.lasers().map(|l| &l.ranges_m).collect::<Vec<_>>(),
            lasers.iter().map(|l| &l.ranges_m).collect::<Vec<_>>()
        );
    }
    Ok(())
}

#[test]
fn floor_plans() -> TestResult {
    let Some(dir) = data_dir("floorplans") else {
        return Ok(());
    };
    let pngs = files(&dir, ".png");
    assert_eq!(pngs.len(), 30);
    for path in &pngs {
        let (w, h, px) = map_server::read_grayscale(path)?;
        assert!(
            w > 100 && h > 100 && px.len() == w * h,
            "{}",
            path.display()
        );
        let map = OccupancyMap::from_floor_plan(w, h, &px, 0.05);
        let count = |m: &OccupancyMap, v: i8| m.cells.iter().filter(|&&c| c == v).count();
        assert!(count(&map, 0) > 1000, "{}", path.display());
        // Only some plans are trinary (0 wall, 205 unknown, 254 free); the others draw walls
        // in dark greys, which the benchmark's own binarization (>= 250 free) turns into walls.
        let trinary = px.iter().all(|&v| v == 0 || v == 205 || v >= 250);
        let n = name(path);
        if trinary {
            assert!(count(&map, 100) > 1000, "{n}");
            assert!(
                ["Freiburg79_scan.png", "lab_c_scan.png", "lab_d_scan.png"].contains(&n.as_str()),
                "{n}"
            );
        }
        let bin = OccupancyMap::from_floor_plan_binarized(w, h, &px, 0.05);
        assert_eq!(count(&bin, 0), count(&map, 0));
        assert!(count(&bin, 100) > 5000 && count(&bin, -1) == 0, "{n}");
        // The top-left pixel is the top row's first cell.
        assert_eq!(
            map.get(0, h - 1),
            OccupancyMap::from_floor_plan(1, 1, &px[..1], 0.05).get(0, 0)
        );
    }
    // A real floor plan survives map_saver's format.
    let (w, h, px) = map_server::read_grayscale(&dir.join("lab_a_scan.png"))?;
    let map = OccupancyMap::from_floor_plan(w, h, &px, 0.05);
    let tmp = tempfile::tempdir()?;
    map_server::write_map(&tmp.path().join("lab_a.yaml"), &map)?;
    assert_eq!(map_server::read_map(&tmp.path().join("lab_a.yaml"))?, map);
    Ok(())
}

fn same_bits(a: &PointCloud, b: &PointCloud) -> bool {
    a.points.len() == b.points.len()
        && a.points
            .iter()
            .zip(&b.points)
            .all(|(p, q)| p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits()))
        && a.channels.len() == b.channels.len()
        && a.channels.iter().zip(&b.channels).all(|(c, d)| {
            c.name == d.name
                && c.kind == d.kind
                && c.values.len() == d.values.len()
                && c.values
                    .iter()
                    .zip(&d.values)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
        })
        && (a.width, a.height) == (b.width, b.height)
}

#[test]
fn point_clouds() -> TestResult {
    let Some(dir) = data_dir("clouds") else {
        return Ok(());
    };
    let t = Instant::now();
    let bobkov = pcd::read_pcd(&dir.join("bobkov_office_room1_labelled.pcd"))?;
    eprintln!(
        "read_pcd(bobkov_office_room1_labelled.pcd): {:?}",
        t.elapsed()
    );
    assert_eq!(bobkov.len(), 237_907);
    assert_eq!((bobkov.width, bobkov.height), (237_907, 1));
    let label = bobkov.channel("label").ok_or("no label")?;
    assert_eq!(label.kind, ScalarKind::U32);
    assert!(label.values.contains(&0.0) && label.values.iter().any(|&l| l > 0.0));
    assert!(
        bobkov
            .points
            .iter()
            .all(|p| p.iter().all(|v| v.is_finite() && v.abs() < 100.0))
    );

    let room = pcd::read_pcd(&dir.join("pcl_room_scan1.pcd"))?;
    assert_eq!(room.len(), 112_586);
    assert!(room.channels.is_empty());
    assert!(
        room.points
            .iter()
            .all(|p| p.iter().all(|v| v.is_finite() && v.abs() < 100.0))
    );

    let plane = pcd::read_pcd(&dir.join("pcl_sac_plane_test.pcd"))?;
    assert_eq!(plane.len(), 3_283);
    let names: Vec<&str> = plane.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["normal_x", "normal_y", "normal_z", "curvature"]);
    // PCL's reference plane a/d x + b/d y + c/d z + 1 = 0: most points lie on it.
    let n = [-0.8964f64, -0.5868, -1.208];
    let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let near = plane
        .points
        .iter()
        .filter(|p| {
            let d =
                (n[0] * f64::from(p[0]) + n[1] * f64::from(p[1]) + n[2] * f64::from(p[2]) + 1.0)
                    / norm;
            d.abs() < 0.02
        })
        .count();
    assert!(
        near > plane.len() / 2,
        "{near} of {} points near the plane",
        plane.len()
    );

    for path in files(&dir, ".pcd")
        .iter()
        .filter(|p| name(p).starts_with("mosd_test"))
    {
        let c = pcd::read_pcd(path)?;
        assert_eq!(
            (c.width, c.height, c.len()),
            (640, 480, 307_200),
            "{}",
            path.display()
        );
        let names: Vec<&str> = c.channels.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["label", "rgba"]);
        assert!(c.channels.iter().all(|ch| ch.kind == ScalarKind::U32));
        let finite = c.points.iter().filter(|p| p[2].is_finite()).count();
        assert!(finite > 100_000, "{finite} valid points");
        assert!(
            c.channel("label")
                .is_some_and(|l| l.values.iter().any(|&v| (1.0..=9.0).contains(&v)))
        );
    }

    // Real clouds survive every encoding bit for bit.
    let tmp = tempfile::tempdir()?;
    for (cloud, what) in [(&bobkov, "bobkov"), (&room, "room"), (&plane, "plane")] {
        for enc in [
            PcdEncoding::Ascii,
            PcdEncoding::Binary,
            PcdEncoding::BinaryCompressed,
        ] {
            let out = tmp.path().join(format!("{what}.pcd"));
            pcd::write_pcd(&out, cloud, enc)?;
            assert!(same_bits(cloud, &pcd::read_pcd(&out)?), "{what} {enc:?}");
        }
    }
    Ok(())
}

/// A copy of `src` in `dir`, changed by `f`.
fn copy_with(
    dir: &Path,
    src: &Path,
    tag: &str,
    f: impl FnOnce(&mut Vec<u8>),
) -> Result<PathBuf, std::io::Error> {
    let mut bytes = std::fs::read(src)?;
    f(&mut bytes);
    let out = dir.join(format!("{tag}-{}", name(src)));
    std::fs::write(&out, bytes)?;
    Ok(out)
}

fn find(bytes: &[u8], needle: &[u8]) -> usize {
    bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .unwrap_or(0)
}

fn assert_clean_error<T>(result: Result<T, FormatError>, path: &Path) {
    match result {
        Ok(_) => panic!("{} was accepted", path.display()),
        Err(e) => {
            let text = e.to_string();
            assert!(
                text.contains(&name(path)),
                "error does not name the file: {text}"
            );
            eprintln!("ok: {text}");
        }
    }
}

fn load(path: &Path) -> Result<(), FormatError> {
    let n = name(path);
    if n.ends_with(".clf.gz") || n.ends_with(".clf") {
        carmen::read_log(path, ParseMode::Strict).map(|_| ())
    } else if n.ends_with(".tum") {
        tum::read_tum(path, &Default::default()).map(|_| ())
    } else if n.ends_with(".png") {
        map_server::read_grayscale(path).map(|_| ())
    } else {
        read_cloud(path).map(|_| ())
    }
}

#[test]
fn truncated_and_garbled_copies_fail_cleanly() -> TestResult {
    let Some(root) = data_dir("") else {
        return Ok(());
    };
    let tmp = tempfile::tempdir()?;
    let mut originals: Vec<PathBuf> = Vec::new();
    originals.extend(files(&root.join("laser2d"), ".clf.gz"));
    originals.extend(files(&root.join("laser2d"), ".tum"));
    originals.extend(files(&root.join("clouds"), ".pcd"));
    originals.extend(files(&root.join("floorplans"), "_scan.png"));
    assert!(!originals.is_empty());
    for src in &originals {
        let n = name(src);
        let text_file = n.ends_with(".tum") || n == "pcl_sac_plane_test.pcd";
        // Truncated at half length (text files: just after a space in the middle of a line,
        // so that the last line is short whatever the half falls on).
        let cut = copy_with(tmp.path(), src, "half", |b| {
            let mut at = b.len() / 2;
            if text_file {
                while at < b.len() && b[at] != b' ' {
                    at += 1;
                }
                at += 1;
            }
            b.truncate(at.min(b.len()));
        })?;
        assert_clean_error(load(&cut), &cut);

        // Garbled header.
        let header = copy_with(tmp.path(), src, "header", |b| {
            if n.ends_with(".pcd") {
                let at = find(b, b"SIZE ") + 5;
                b[at] = b'Q';
            } else if n.ends_with(".png") {
                b[1..4].copy_from_slice(b"XYZ");
            } else if n.ends_with(".gz") {
                b[2] = 0x07; // compression method other than deflate
            } else {
                let at = find(b, b"\n") + 1;
                b[at..at + 4].copy_from_slice(b"\xffx!\xfe");
            }
        })?;
        assert_clean_error(load(&header), &header);

        // Garbled non-UTF-8 bytes over a header keyword.
        if n.ends_with(".pcd") {
            let keyword = copy_with(tmp.path(), src, "keyword", |b| {
                let at = find(b, b"WIDTH");
                b[at..at + 5].copy_from_slice(&[0xff, 0xfe, 0x80, 0x81, 0xc3]);
            })?;
            assert_clean_error(load(&keyword), &keyword);
            // A header promising more points than the data holds.
            let more = copy_with(tmp.path(), src, "more", |b| {
                let at = find(b, b"POINTS ") + 7;
                b.insert(at, b'9');
                let at = find(b, b"WIDTH ") + 6;
                b.insert(at, b'9');
            })?;
            assert_clean_error(load(&more), &more);
        }

        // Garbled body (the raw floats of plain binary PCD cannot be checked: skipped).
        if n == "bobkov_office_room1_labelled.pcd" {
            continue;
        }
        let body = copy_with(tmp.path(), src, "body", |b| {
            let at = b.len() * 3 / 5;
            if text_file {
                let start = at + b[at..].iter().position(|&c| c == b' ').unwrap_or(0) + 1;
                b[start..start + 3].copy_from_slice(b"a\xffc");
            } else {
                for byte in &mut b[at..at + 64] {
                    *byte = 0xff;
                }
            }
        })?;
        assert_clean_error(load(&body), &body);
    }
    // A garbled line in a plain-text CARMEN log names the line.
    let src = root.join("laser2d/intel.clf.gz");
    if src.exists() {
        let log = carmen::read_log(&src, ParseMode::Strict)?;
        let mut text = String::new();
        for m in &log.messages {
            text.push_str(&carmen::format_message(m));
            text.push('\n');
        }
        let mut lines: Vec<&str> = text.lines().collect();
        let bad = lines[100].replacen(" 1", " x", 1);
        lines[100] = &bad;
        let path = tmp.path().join("garbled-intel.clf");
        std::fs::write(&path, lines.join("\n"))?;
        let e = carmen::read_log(&path, ParseMode::Strict)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("garbled-intel.clf line 101"), "{e}");
        let lenient = carmen::read_log(&path, ParseMode::Lenient)?;
        assert_eq!(lenient.warnings.len(), 1);
        assert_eq!(lenient.messages.len(), log.messages.len() - 1);
    }
    Ok(())
}

/// The first 400 lines of the intel log with the laser pose's `y` of line 235 read without
/// its decimal point (`2.546269` as `23546269`: the input that once aborted `slam`): in
/// lenient mode that one message is dropped with a warning naming its line and the jump,
/// in strict mode it is the error.
#[test]
fn a_laser_pose_without_its_decimal_point_is_one_skipped_line() -> TestResult {
    let Some(dir) = data_dir("laser2d") else {
        return Ok(());
    };
    use std::io::Read;
    let mut text = String::new();
    flate2::read::MultiGzDecoder::new(std::fs::File::open(dir.join("intel.clf.gz"))?)
        .read_to_string(&mut text)?;
    let mut lines: Vec<String> = text.lines().take(400).map(str::to_string).collect();
    let mut tokens: Vec<String> = lines[234].split_whitespace().map(str::to_string).collect();
    assert_eq!(tokens[0], "FLASER");
    let n: usize = tokens[1].parse()?;
    let y = &mut tokens[2 + n + 1];
    assert_eq!(y, "2.546269", "line 235 of intel.clf changed");
    *y = "23546269".into();
    lines[234] = tokens.join(" ");
    let tmp = tempfile::tempdir()?;
    let path = tmp.path().join("intel-400.clf");
    std::fs::write(&path, lines.join("\n"))?;

    let clean = carmen::parse_log(
        text.lines()
            .take(400)
            .collect::<Vec<_>>()
            .join("\n")
            .as_bytes(),
        &path,
        ParseMode::Lenient,
    )?;
    let log = carmen::read_log(&path, ParseMode::Lenient)?;
    assert_eq!(log.warnings.len(), 1);
    let w = log.warnings[0].to_string();
    assert!(
        w.contains("intel-400.clf line 235: FLASER: laser pose moves 23546 km"),
        "{w}"
    );
    assert_eq!(log.messages.len(), clean.messages.len() - 1);
    let e = carmen::read_log(&path, ParseMode::Strict)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("line 235") && e.contains("not a possible motion"),
        "{e}"
    );
    Ok(())
}

/// Says that the running test skips, where the test output shows it: `eprintln!` is captured
/// for a passing test, a write to the process's stderr is not.
fn say_skipped(absent: &Path) {
    use std::io::Write;
    let test = std::thread::current()
        .name()
        .unwrap_or("a test")
        .to_string();
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: {} is absent",
        absent.display()
    );
}
