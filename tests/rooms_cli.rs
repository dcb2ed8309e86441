//! `hybridmap rooms` and `hybridmap eval rooms` end to end on a synthetic floor plan of
//! three rooms in a row, given as an image and as a map_server PGM + YAML; and on bad
//! inputs (a clear error naming the file, no panic, and no output left behind).

mod common;

use common::{hybridmap, json, s, stderr};
use hybridmap_formats::label_image::write_label_png;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

/// Metres per pixel of the plan.
const RES: f64 = 0.05;
/// Unknown pixels around the building.
const MARGIN: usize = 10;
/// Wall thickness, pixels.
const WALL: usize = 3;
/// Inside of a room, pixels (4 m x 3 m).
const ROOM_W: usize = 80;
const ROOM_H: usize = 60;
/// Door width, pixels (0.9 m).
const DOOR: usize = 18;
/// First image row of each inner wall's door (row 0 at the top): one high, one low, so
/// that a flipped y axis shows.
const DOOR_ROWS: [usize; 2] = [20, 48];
const W: usize = 2 * MARGIN + 4 * WALL + 3 * ROOM_W;
const H: usize = 2 * MARGIN + 2 * WALL + ROOM_H;

const WALL_PX: u8 = 0;
const FREE_PX: u8 = 255;
const UNKNOWN_PX: u8 = 205;

/// Pixel rectangle `[col0, col1) x [row0, row1)`, image rows (row 0 at the top).
#[derive(Clone, Copy)]
struct Rect {
    col0: usize,
    col1: usize,
    row0: usize,
    row1: usize,
}

impl Rect {
    fn contains(&self, col: usize, row: usize) -> bool {
        (self.col0..self.col1).contains(&col) && (self.row0..self.row1).contains(&row)
    }

    fn fill(&self, pixels: &mut [u8], value: u8) {
        for row in self.row0..self.row1 {
            for col in self.col0..self.col1 {
                pixels[row * W + col] = value;
            }
        }
    }

    /// Center in map metres for an image input (origin at the lower-left corner, y up).
    fn center_m(&self) -> [f64; 2] {
        [
            (self.col0 + self.col1) as f64 / 2.0 * RES,
            (H as f64 - (self.row0 + self.row1) as f64 / 2.0) * RES,
        ]
    }
}

/// The synthetic plan: three rooms of 4 m x 3 m in a row, 3-pixel walls, a 0.9 m door in
/// each inner wall, small furniture blocks in every room, unknown outside.
struct Plan {
    pixels: Vec<u8>,
    rooms: [Rect; 3],
    doors: [Rect; 2],
    furniture: Vec<Rect>,
}

impl Plan {
    fn new() -> Plan {
        let mut pixels = vec![UNKNOWN_PX; W * H];
        let building = Rect {
            col0: MARGIN,
            col1: W - MARGIN,
            row0: MARGIN,
            row1: H - MARGIN,
        };
        building.fill(&mut pixels, WALL_PX);
        let rooms: [Rect; 3] = std::array::from_fn(|k| {
            let col0 = MARGIN + WALL + k * (ROOM_W + WALL);
            Rect {
                col0,
                col1: col0 + ROOM_W,
                row0: MARGIN + WALL,
                row1: MARGIN + WALL + ROOM_H,
            }
        });
        for r in &rooms {
            r.fill(&mut pixels, FREE_PX);
        }
        let doors: [Rect; 2] = std::array::from_fn(|k| Rect {
            col0: rooms[k].col1,
            col1: rooms[k].col1 + WALL,
            row0: DOOR_ROWS[k],
            row1: DOOR_ROWS[k] + DOOR,
        });
        for d in &doors {
            d.fill(&mut pixels, FREE_PX);
        }
        // Furniture well inside the rooms, each under 0.5 m² even at 0.1 m per pixel.
        let block = |room: &Rect, dc: usize, dr: usize, w: usize, h: usize| Rect {
            col0: room.col0 + dc,
            col1: room.col0 + dc + w,
            row0: room.row0 + dr,
            row1: room.row0 + dr + h,
        };
        let furniture = vec![
            block(&rooms[0], 20, 35, 8, 6),
            block(&rooms[1], 45, 12, 6, 7),
            block(&rooms[2], 50, 30, 6, 6),
            block(&rooms[2], 15, 10, 5, 5),
        ];
        for f in &furniture {
            f.fill(&mut pixels, WALL_PX);
        }
        Plan {
            pixels,
            rooms,
            doors,
            furniture,
        }
    }

    fn is_furniture(&self, col: usize, row: usize) -> bool {
        self.furniture.iter().any(|f| f.contains(col, row))
    }

    /// The ground truth of `eval rooms`: the plan with black lines across the doorways.
    fn truth_pixels(&self) -> Vec<u8> {
        let mut truth = self.pixels.clone();
        for d in &self.doors {
            d.fill(&mut truth, WALL_PX);
        }
        truth
    }
}

fn write_png(path: &Path, pixels: &[u8]) {
    image::GrayImage::from_raw(W as u32, H as u32, pixels.to_vec())
        .expect("image size")
        .save(path)
        .expect("write png");
}

fn write_pgm(path: &Path, pixels: &[u8]) {
    let mut bytes = format!("P5\n{W} {H}\n255\n").into_bytes();
    bytes.extend_from_slice(pixels);
    std::fs::write(path, bytes).expect("write pgm");
}

/// Runs `hybridmap rooms MAP --out OUT EXTRA...`, which must succeed.
fn rooms(map: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["rooms", s(map), "--out", s(out), "--force"];
    args.extend_from_slice(extra);
    let o = hybridmap(&args);
    let err = stderr(&o);
    assert!(o.status.success(), "rooms {extra:?} failed: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// The plan as `plan.png` in `dir`, segmented into `dir/NAME` with `extra` options.
fn segmented_png(dir: &Path, plan: &Plan, name: &str, extra: &[&str]) -> PathBuf {
    let map = dir.join("plan.png");
    if !map.exists() {
        write_png(&map, &plan.pixels);
    }
    let out = dir.join(name);
    rooms(&map, &out, extra);
    out
}

/// rooms.png: must be a 16-bit grey image of the map's size; its labels, top row first.
fn read_rooms_png(path: &Path) -> Vec<u32> {
    let img = image::open(path).expect("rooms.png decodes");
    assert_eq!(
        img.color(),
        image::ColorType::L16,
        "rooms.png is 16-bit grey"
    );
    assert_eq!((img.width() as usize, img.height() as usize), (W, H));
    img.to_luma16()
        .into_raw()
        .into_iter()
        .map(u32::from)
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn point(v: &Value) -> [f64; 2] {
    [f(&v[0]), f(&v[1])]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A door of topology.json: its rooms, the center of its segment and its width.
struct JsonDoor {
    rooms: [u64; 2],
    center: [f64; 2],
    width_m: f64,
}

fn doors_of(json: &Value) -> Vec<JsonDoor> {
    json["doors"]
        .as_array()
        .expect("doors array")
        .iter()
        .map(|d| {
            let (a, b) = (point(&d["segment"][0]), point(&d["segment"][1]));
            let rooms = [
                d["rooms"][0].as_u64().expect("room id"),
                d["rooms"][1].as_u64().expect("room id"),
            ];
            JsonDoor {
                rooms,
                center: [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0],
                width_m: f(&d["width_m"]),
            }
        })
        .collect()
}

/// The label that covers most of each true room's free pixels, checked to cover at least
/// 90 % of them; the three are distinct and non-zero.
fn room_labels(plan: &Plan, labels: &[u32]) -> [u32; 3] {
    let ids = plan.rooms.map(|room| {
        let mut counts: std::collections::BTreeMap<u32, usize> = Default::default();
        let mut free = 0;
        for row in room.row0..room.row1 {
            for col in room.col0..room.col1 {
                if plan.pixels[row * W + col] == FREE_PX {
                    free += 1;
                    *counts.entry(labels[row * W + col]).or_default() += 1;
                }
            }
        }
        let (&id, &n) = counts
            .iter()
            .max_by_key(|&(_, &n)| n)
            .expect("room has pixels");
        assert_ne!(id, 0, "a room is mostly unlabelled: {counts:?}");
        assert!(
            n as f64 >= 0.9 * free as f64,
            "room {id} covers {n} of {free} free pixels of its true room: {counts:?}"
        );
        id
    });
    assert!(
        ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2],
        "two true rooms share a label: {ids:?}"
    );
    ids
}

/// rooms_preview.png: RGB, each room in its colour (as the report draws it), no room dark.
fn check_preview(path: &Path, labels: &[u32]) {
    let img = image::open(path).expect("rooms_preview.png decodes");
    let rgb = img.as_rgb8().expect("rooms_preview.png is 8-bit RGB");
    assert_eq!(rgb.as_raw().len(), labels.len() * 3);
    for (pixel, &id) in rgb.as_raw().chunks_exact(3).zip(labels) {
        let want = match id {
            0 => [48, 48, 48],
            _ => {
                let (r, g, b) = hybridmap_render::room_colour(id);
                [r, g, b]
            }
        };
        assert_eq!(pixel, want, "room {id}");
    }
}

/// Checks rooms.png and topology.json of the plan's segmentation with the map at `origin`
/// and `res` metres per pixel; returns the JSON.
fn check_segmentation(plan: &Plan, out: &Path, origin: [f64; 2], res: f64) -> Value {
    let labels = read_rooms_png(&out.join("rooms.png"));
    let distinct: std::collections::BTreeSet<u32> =
        labels.iter().copied().filter(|&l| l != 0).collect();
    assert_eq!(distinct.len(), 3, "room ids in rooms.png: {distinct:?}");
    check_preview(&out.join("rooms_preview.png"), &labels);
    let ids = room_labels(plan, &labels);
    for row in 0..H {
        for col in 0..W {
            let v = plan.pixels[row * W + col];
            if v == UNKNOWN_PX || (v == WALL_PX && !plan.is_furniture(col, row)) {
                assert_eq!(
                    labels[row * W + col],
                    0,
                    "wall or unknown pixel ({col}, {row}) has a room"
                );
            }
        }
    }

    let json = json(&out.join("topology.json"));
    assert_eq!(f(&json["map"]["resolution"]), res);
    assert_eq!(f(&json["map"]["origin"][0]), origin[0]);
    assert_eq!(f(&json["map"]["origin"][1]), origin[1]);
    assert_eq!(json["map"]["width"].as_u64(), Some(W as u64));
    assert_eq!(json["map"]["height"].as_u64(), Some(H as u64));
    let scale = res / RES;
    let to_map = |p: [f64; 2]| [origin[0] + p[0] * scale, origin[1] + p[1] * scale];

    let json_rooms = json["rooms"].as_array().expect("rooms array");
    assert_eq!(json_rooms.len(), 3, "{json:#}");
    let mut json_ids: Vec<u64> = json_rooms
        .iter()
        .map(|r| r["id"].as_u64().expect("id"))
        .collect();
    json_ids.sort_unstable();
    let png_ids: Vec<u64> = distinct.iter().map(|&l| u64::from(l)).collect();
    assert_eq!(json_ids, png_ids, "topology.json and rooms.png ids differ");
    for (k, room) in plan.rooms.iter().enumerate() {
        let r = json_rooms
            .iter()
            .find(|r| r["id"].as_u64() == Some(u64::from(ids[k])))
            .expect("room in topology.json");
        let true_area = (ROOM_W * ROOM_H) as f64 * res * res;
        let area = f(&r["area_m2"]);
        assert!(
            (area - true_area).abs() < 0.1 * true_area,
            "room {k}: area {area} m², true {true_area} m²"
        );
        let c = point(&r["centroid"]);
        let truth = to_map(room.center_m());
        assert!(
            dist(c, truth) < 0.3 * scale,
            "room {k}: centroid {c:?}, true center {truth:?}"
        );
    }

    let doors = doors_of(&json);
    assert_eq!(doors.len(), 2, "{:#}", json["doors"]);
    for (k, true_door) in plan.doors.iter().enumerate() {
        let pair = [
            u64::from(ids[k].min(ids[k + 1])),
            u64::from(ids[k].max(ids[k + 1])),
        ];
        let truth = to_map(true_door.center_m());
        let d = doors
            .iter()
            .find(|d| d.rooms == pair)
            .unwrap_or_else(|| panic!("no door between rooms {pair:?}: {:#}", json["doors"]));
        assert!(
            dist(d.center, truth) < 0.3 * scale,
            "door {k}: center {:?}, true center {truth:?}",
            d.center
        );
        assert!(
            (0.6 * scale..=1.2 * scale).contains(&d.width_m),
            "door {k}: width {} m",
            d.width_m
        );
    }
    json
}

#[test]
fn a_three_room_plan_gives_three_rooms_and_two_doors() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = Plan::new();
    let out = segmented_png(tmp.path(), &plan, "out", &[]);
    check_segmentation(&plan, &out, [0.0, 0.0], RES);

    let svg = std::fs::read_to_string(out.join("topology.svg")).expect("topology.svg");
    assert!(svg.starts_with("<svg "), "{}", &svg[..svg.len().min(200)]);
    assert!(svg.trim_end().ends_with("</svg>"));
    // The map's image covers its W x H cells, inside the margins of the axes.
    assert!(
        svg.contains(&format!(r#"width="{W}" height="{H}" href="data:image/png"#)),
        "{}",
        &svg[..svg.len().min(400)]
    );
    assert!(svg.contains("x, y in metres"));
    assert_eq!(svg.matches("<circle").count(), 3, "one node per room");
    assert_eq!(
        svg.matches(r#"stroke="rgb(220,30,30)""#).count(),
        2,
        "one red segment per door"
    );
    assert!(svg.contains("data:image/png;base64,"));
}

#[test]
fn a_map_server_yaml_places_rooms_and_doors_by_its_origin() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = Plan::new();
    let png_out = segmented_png(tmp.path(), &plan, "png", &[]);
    let maps = tmp.path().join("maps");
    std::fs::create_dir_all(&maps).expect("mkdir");
    write_pgm(&maps.join("plan.pgm"), &plan.pixels);
    let yaml = maps.join("plan.yaml");
    std::fs::write(
        &yaml,
        "image: plan.pgm\nresolution: 0.05\norigin: [-3.0, 1.5, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .expect("write yaml");
    let out = tmp.path().join("yaml");
    rooms(&yaml, &out, &[]);
    check_segmentation(&plan, &out, [-3.0, 1.5], RES);

    // The same cells: the same labels; the metric outputs moved by the origin.
    assert_eq!(
        read_rooms_png(&out.join("rooms.png")),
        read_rooms_png(&png_out.join("rooms.png"))
    );
    let (shifted, plain) = (
        doors_of(&json(&out.join("topology.json"))),
        doors_of(&json(&png_out.join("topology.json"))),
    );
    assert_eq!(shifted.len(), plain.len());
    for (a, b) in shifted.iter().zip(&plain) {
        assert_eq!(a.rooms, b.rooms);
        assert!((a.width_m - b.width_m).abs() < 1e-9);
        let moved = [b.center[0] - 3.0, b.center[1] + 1.5];
        assert!(dist(a.center, moved) < 2e-3, "{:?} vs {moved:?}", a.center);
    }
}

#[test]
fn the_resolution_option_scales_the_metric_outputs() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = Plan::new();
    let fine = segmented_png(tmp.path(), &plan, "fine", &[]);
    let coarse = segmented_png(tmp.path(), &plan, "coarse", &["--resolution", "0.1"]);
    check_segmentation(&plan, &coarse, [0.0, 0.0], 0.1);
    let (fine_doors, coarse_doors) = (
        doors_of(&json(&fine.join("topology.json"))),
        doors_of(&json(&coarse.join("topology.json"))),
    );
    assert_eq!(fine_doors.len(), coarse_doors.len());
    for (a, b) in fine_doors.iter().zip(&coarse_doors) {
        assert_eq!(a.rooms, b.rooms);
        assert!(
            (b.width_m - 2.0 * a.width_m).abs() < 2e-3,
            "width {} at 0.05 m, {} at 0.1 m",
            a.width_m,
            b.width_m
        );
        let doubled = [2.0 * a.center[0], 2.0 * a.center[1]];
        assert!(
            dist(b.center, doubled) < 4e-3,
            "{:?} vs {doubled:?}",
            b.center
        );
    }

    // A YAML's own resolution is overridden by the option too.
    write_pgm(&tmp.path().join("plan.pgm"), &plan.pixels);
    let yaml = tmp.path().join("plan.yaml");
    std::fs::write(
        &yaml,
        "image: plan.pgm\nresolution: 0.05\norigin: [1.0, -2.0, 0.0]\n",
    )
    .expect("write yaml");
    let out = tmp.path().join("yaml_coarse");
    rooms(&yaml, &out, &["--resolution", "0.1"]);
    check_segmentation(&plan, &out, [1.0, -2.0], 0.1);
}

#[test]
fn two_runs_write_identical_files() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = Plan::new();
    let a = segmented_png(tmp.path(), &plan, "a", &[]);
    let b = segmented_png(tmp.path(), &plan, "b", &[]);
    for name in [
        "rooms.png",
        "rooms_preview.png",
        "topology.json",
        "topology.svg",
    ] {
        let (x, y) = (
            std::fs::read(a.join(name)).expect("first run's file"),
            std::fs::read(b.join(name)).expect("second run's file"),
        );
        assert!(!x.is_empty(), "{name} is empty");
        assert!(x == y, "{name} differs between two runs");
    }
    // Nothing else (no temporary files) is left in the output folder.
    let mut names: Vec<String> = std::fs::read_dir(&a)
        .expect("out dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "rooms.png",
            "rooms_preview.png",
            "topology.json",
            "topology.svg"
        ]
    );
}

fn eval_json(args: &[&str]) -> Value {
    let mut all = vec!["eval", "rooms"];
    all.extend_from_slice(args);
    all.push("--json");
    let o = hybridmap(&all);
    assert!(o.status.success(), "eval rooms failed: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("eval JSON")
}

#[test]
fn eval_rooms_scores_a_good_segmentation_high_and_a_merged_one_low() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = Plan::new();
    let out = segmented_png(tmp.path(), &plan, "out", &[]);
    let truth = tmp.path().join("truth.png");
    write_png(&truth, &plan.truth_pixels());
    let found = out.join("rooms.png");
    let map = tmp.path().join("plan.png");

    let good = eval_json(&[s(&found), s(&truth)]);
    let r = &good["rooms"];
    assert_eq!(r["true_rooms"].as_u64(), Some(3), "{good:#}");
    assert_eq!(r["found_rooms"].as_u64(), Some(3), "{good:#}");
    let (recall, precision) = (f(&r["recall"]), f(&r["precision"]));
    assert!((0.95..=1.0).contains(&recall), "recall {recall}");
    assert!((0.95..=1.0).contains(&precision), "precision {precision}");
    assert!(good["doors"].is_null(), "no door scores without --map");

    // With the plain map the doors are scored too: both found where they are.
    let with_doors = eval_json(&[s(&found), s(&truth), "--map", s(&map)]);
    assert_eq!(with_doors["rooms"], good["rooms"]);
    let d = &with_doors["doors"];
    assert_eq!(d["true_doors"].as_u64(), Some(2), "{with_doors:#}");
    assert_eq!(d["found_doors"].as_u64(), Some(2), "{with_doors:#}");
    assert_eq!(d["matched"].as_u64(), Some(2), "{with_doors:#}");
    assert_eq!(f(&d["f1"]), 1.0);

    // One room over all free pixels: every true room is covered (recall 1), but the
    // found room is only a third true (precision about 1/3), and no door is found.
    let merged: Vec<u32> = plan
        .pixels
        .iter()
        .map(|&v| u32::from(v == FREE_PX))
        .collect();
    let bad = tmp.path().join("merged.png");
    write_label_png(&bad, W, H, &merged).expect("write labels");
    let e = eval_json(&[s(&bad), s(&truth), "--map", s(&map)]);
    let r = &e["rooms"];
    assert_eq!(r["found_rooms"].as_u64(), Some(1), "{e:#}");
    assert!(f(&r["recall"]) > 0.99, "{e:#}");
    let bad_precision = f(&r["precision"]);
    assert!(
        bad_precision < 0.4 && bad_precision < precision - 0.5,
        "merged precision {bad_precision}, good {precision}"
    );
    assert_eq!(e["doors"]["found_doors"].as_u64(), Some(0), "{e:#}");
    assert_eq!(f(&e["doors"]["recall"]), 0.0, "{e:#}");
}

/// A failed run: non-zero exit, stderr naming `name`, no panic, and `out` (created empty
/// beforehand) still empty.
fn assert_fails_cleanly(o: &Output, name: &str, out: &Path) {
    let err = stderr(o);
    assert!(!o.status.success(), "should fail; stderr: {err}");
    assert!(err.contains(name), "stderr does not name {name}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let left: Vec<_> = std::fs::read_dir(out)
        .expect("out dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert!(left.is_empty(), "files left in {}: {left:?}", out.display());
}

/// A fresh, empty output folder `dir/NAME`.
fn empty_out(dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(name);
    std::fs::create_dir_all(&out).expect("mkdir");
    out
}

#[test]
fn a_missing_or_corrupt_map_fails_naming_it() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = empty_out(tmp.path(), "out");
    let missing = tmp.path().join("missing.png");
    let o = hybridmap(&["rooms", s(&missing), "--out", s(&out)]);
    assert_fails_cleanly(&o, "missing.png", &out);

    // Random bytes, and random bytes behind a PNG signature.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let noise: Vec<u8> = (0..4096)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 24) as u8
        })
        .collect();
    let corrupt = tmp.path().join("corrupt.png");
    std::fs::write(&corrupt, &noise).expect("write");
    let o = hybridmap(&["rooms", s(&corrupt), "--out", s(&out)]);
    assert_fails_cleanly(&o, "corrupt.png", &out);
    let mut signed = b"\x89PNG\r\n\x1a\n".to_vec();
    signed.extend_from_slice(&noise);
    let garbled = tmp.path().join("garbled.png");
    std::fs::write(&garbled, &signed).expect("write");
    let o = hybridmap(&["rooms", s(&garbled), "--out", s(&out)]);
    assert_fails_cleanly(&o, "garbled.png", &out);

    // A truncated PNG of the real plan.
    let plan = Plan::new();
    let whole = tmp.path().join("whole.png");
    write_png(&whole, &plan.pixels);
    let bytes = std::fs::read(&whole).expect("read");
    let cut = tmp.path().join("cut.png");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let o = hybridmap(&["rooms", s(&cut), "--out", s(&out)]);
    assert_fails_cleanly(&o, "cut.png", &out);
}

#[test]
fn a_yaml_naming_a_missing_image_fails_naming_the_image() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = empty_out(tmp.path(), "out");
    let yaml = tmp.path().join("map.yaml");
    std::fs::write(
        &yaml,
        "image: nowhere.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n",
    )
    .expect("write yaml");
    let o = hybridmap(&["rooms", s(&yaml), "--out", s(&out)]);
    assert_fails_cleanly(&o, "nowhere.pgm", &out);
}

#[test]
fn a_map_without_free_cells_fails() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = empty_out(tmp.path(), "out");
    // The plan's walls and unknown outside, but its rooms unknown too.
    let mut pixels = Plan::new().pixels;
    for v in &mut pixels {
        if *v == FREE_PX {
            *v = UNKNOWN_PX;
        }
    }
    let blind = tmp.path().join("blind.png");
    write_png(&blind, &pixels);
    let o = hybridmap(&["rooms", s(&blind), "--out", s(&out)]);
    assert_fails_cleanly(&o, "blind.png", &out);
    assert!(stderr(&o).contains("no free cell"), "{}", stderr(&o));

    // The same as a map_server map.
    write_pgm(&tmp.path().join("blind.pgm"), &pixels);
    let yaml = tmp.path().join("blind.yaml");
    std::fs::write(
        &yaml,
        "image: blind.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n",
    )
    .expect("write yaml");
    let o = hybridmap(&["rooms", s(&yaml), "--out", s(&out)]);
    assert_fails_cleanly(&o, "blind.yaml", &out);
}

#[test]
fn an_unknown_config_field_fails_naming_the_file_and_field() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = Plan::new();
    let map = tmp.path().join("plan.png");
    write_png(&map, &plan.pixels);
    let out = empty_out(tmp.path(), "out");
    let config = tmp.path().join("rooms.toml");
    std::fs::write(&config, "[segmentation]\ndoor_max_widht_m = 1.5\n").expect("write");
    let o = hybridmap(&["rooms", s(&map), "--out", s(&out), "--config", s(&config)]);
    assert_fails_cleanly(&o, "rooms.toml", &out);
    assert!(stderr(&o).contains("door_max_widht_m"), "{}", stderr(&o));

    // A known field is accepted: doors no wider than 0.5 m make the plan one room.
    std::fs::write(&config, "[segmentation]\ndoor_max_width_m = 0.5\n").expect("write");
    rooms(&map, &out, &["--config", s(&config)]);
    let json = json(&out.join("topology.json"));
    assert_eq!(json["rooms"].as_array().map(Vec::len), Some(1), "{json:#}");
    assert_eq!(json["doors"].as_array().map(Vec::len), Some(0), "{json:#}");

    let missing = tmp.path().join("absent.toml");
    let out = empty_out(tmp.path(), "out2");
    let o = hybridmap(&["rooms", s(&map), "--out", s(&out), "--config", s(&missing)]);
    assert_fails_cleanly(&o, "absent.toml", &out);
}

#[test]
fn a_bad_resolution_override_of_a_yaml_fails_before_writing() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = Plan::new();
    write_pgm(&tmp.path().join("plan.pgm"), &plan.pixels);
    let yaml = tmp.path().join("plan.yaml");
    std::fs::write(
        &yaml,
        "image: plan.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n",
    )
    .expect("write yaml");
    for bad in ["0", "-0.05", "NaN", "inf", "1e-25"] {
        let out = empty_out(tmp.path(), &format!("out_{bad}"));
        let o = hybridmap(&[
            "rooms",
            s(&yaml),
            "--out",
            s(&out),
            &format!("--resolution={bad}"),
        ]);
        assert_fails_cleanly(&o, "plan.yaml", &out);
    }
    // An image map already refuses them.
    let png = tmp.path().join("plan.png");
    write_png(&png, &plan.pixels);
    let out = empty_out(tmp.path(), "out_png");
    let o = hybridmap(&["rooms", s(&png), "--out", s(&out), "--resolution=0"]);
    assert_fails_cleanly(&o, "plan.png", &out);
}

/// Found by `bench/fuzz.sh` (mapserver_yaml, 21 of 10,000 cases): a YAML resolution of
/// 1e-25 m (a number token mutated) passed the reader's positive check, and the wall search
/// of the room segmentation sized a buffer by its line tolerance in cells, 10^23 of them:
/// `capacity overflow`. Cells under a millimetre are now refused where the map is read.
#[test]
fn a_map_of_cells_finer_than_a_millimetre_is_refused() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let plan = Plan::new();
    write_pgm(&tmp.path().join("plan.pgm"), &plan.pixels);
    let yaml = tmp.path().join("plan.yaml");
    std::fs::write(
        &yaml,
        "image: plan.pgm\nresolution: 0.0000000000000000000000001\norigin: [0, 0.07, 0]\n",
    )
    .expect("write yaml");
    let out = empty_out(tmp.path(), "out");
    let o = hybridmap(&["rooms", s(&yaml), "--out", s(&out)]);
    assert_fails_cleanly(&o, "plan.yaml line 2", &out);
    assert!(
        stderr(&o).contains("not a cell size from 0.001 to 100 m"),
        "{}",
        stderr(&o)
    );
}
