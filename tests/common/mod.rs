//! What the CLI tests share: the `hybridmap` binary and helpers around its output, the
//! small worlds they simulate (rooms side by side, generated), and a simulated run that
//! the tests of one file share.

// Each test file is its own crate and uses only some of these helpers.
#![allow(dead_code)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Arc, Mutex, PoisonError, Weak};

/// Says that the running test skips part or all of its checks, and why, where the test
/// output shows it: `eprintln!` is captured for a passing test, a write to the process's
/// stderr is not.
pub fn say_skipped(why: &str) {
    use std::io::Write;
    let test = std::thread::current()
        .name()
        .unwrap_or("a test")
        .to_string();
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
}

/// Runs the `hybridmap` binary with `args` and returns its output, whatever its status.
pub fn hybridmap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hybridmap"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `p` as a command-line argument; panics on a path that is not UTF-8.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The standard error of `o`, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The JSON file `path`, parsed; panics naming it when it is unreadable or not JSON.
pub fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// Writes `world_toml` to `DIR/NAME.toml` and simulates it into the run directory
/// `DIR/NAME` with `hybridmap simulate` and the options `extra`; panics with the command's
/// stderr when it fails. Returns the run directory.
pub fn simulate(dir: &Path, world_toml: &str, name: &str, extra: &[&str]) -> PathBuf {
    let world = dir.join(format!("{name}.toml"));
    std::fs::write(&world, world_toml).expect("write world");
    let run = dir.join(name);
    let mut args = vec!["simulate", "--world", s(&world), "--out", s(&run)];
    args.extend_from_slice(extra);
    let o = hybridmap(&args);
    assert!(o.status.success(), "simulate failed: {}", stderr(&o));
    run
}

/// Copies the directory `from` with everything in it to `to` (which must not exist), for
/// a test that changes a shared run.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir(to).unwrap_or_else(|e| panic!("cannot create {}: {e}", to.display()));
    for entry in std::fs::read_dir(from).expect("list the directory") {
        let entry = entry.expect("directory entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("file type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).expect("copy a file");
        }
    }
}

/// One room of [`rooms_in_a_row`]: a rectangle as deep as the row.
#[derive(Clone, Copy, Debug, Default)]
pub struct Room<'a> {
    /// Its name.
    pub name: &'a str,
    /// Its extent along x, metres.
    pub width_m: f64,
    /// Where the 3D scanner stops in it (`scan_stops`), world metres.
    pub scan_stops: &'a [[f64; 2]],
}

/// The door in the wall between two neighbouring rooms of [`rooms_in_a_row`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Door {
    /// The y of its center on the wall, metres.
    pub y_m: f64,
    /// Its width, metres; the world format's default when `None`.
    pub width_m: Option<f64>,
}

/// A piece of furniture (`[[furniture]]`) of [`rooms_in_a_row`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Furniture<'a> {
    /// Its kind: `table`, `sideboard`, `desk`, `cabinet`, ...
    pub kind: &'a str,
    /// Where it stands, world metres.
    pub at: [f64; 2],
    /// Its heading, degrees; the format's default (0) when `None`.
    pub yaw_deg: Option<f64>,
}

/// A waypoint of the robot's tour (`[[tour]]`) of [`rooms_in_a_row`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Waypoint {
    /// Where, world metres.
    pub at: [f64; 2],
    /// Whether the robot stops there for a 3D scan.
    pub scan: bool,
}

/// A world of rooms side by side along x, from x = 0, all `depth_m` deep (y from 0), for
/// [`rooms_in_a_row`]; the optional fields are left to the format's defaults when `None`
/// or empty.
#[derive(Clone, Copy, Debug, Default)]
pub struct Row<'a> {
    /// The world's name.
    pub name: &'a str,
    /// The rooms' extent along y, metres.
    pub depth_m: f64,
    /// The rooms, west to east.
    pub rooms: &'a [Room<'a>],
    /// One door per inner wall, west to east.
    pub doors: &'a [Door],
    /// Where the robot starts, `[x, y, yaw_deg]`.
    pub start: Option<[f64; 3]>,
    /// The ceiling's height, metres.
    pub ceiling_z_m: Option<f64>,
    /// The walls' thickness, metres.
    pub wall_thickness_m: Option<f64>,
    /// The furniture.
    pub furniture: &'a [Furniture<'a>],
    /// The robot's tour.
    pub tour: &'a [Waypoint],
}

/// The world TOML of `row`: its rooms, the four outer walls (south, east, north, west), a
/// wall between each two neighbours with its door, then the furniture and the tour.
pub fn rooms_in_a_row(row: &Row) -> String {
    assert!(!row.rooms.is_empty(), "a row needs a room");
    assert_eq!(
        row.doors.len(),
        row.rooms.len() - 1,
        "one door per inner wall"
    );
    let mut toml = format!("name = {:?}\n", row.name);
    if let Some(t) = row.wall_thickness_m {
        writeln!(toml, "wall_thickness_m = {t:?}").expect("write");
    }
    if let Some(z) = row.ceiling_z_m {
        writeln!(toml, "ceiling_z_m = {z:?}").expect("write");
    }
    if let Some([x, y, yaw]) = row.start {
        writeln!(toml, "start = [{x:?}, {y:?}, {yaw:?}]").expect("write");
    }
    let d = row.depth_m;
    // The x of each room's west side, and of the last one's east side.
    let mut xs = vec![0.0];
    for room in row.rooms {
        xs.push(xs[xs.len() - 1] + room.width_m);
    }
    for (room, x) in row.rooms.iter().zip(xs.windows(2)) {
        let (x0, x1) = (x[0], x[1]);
        writeln!(
            toml,
            "[[rooms]]\nname = {:?}\npolygon = [[{x0:?}, 0.0], [{x1:?}, 0.0], [{x1:?}, {d:?}], \
             [{x0:?}, {d:?}]]",
            room.name
        )
        .expect("write");
        if !room.scan_stops.is_empty() {
            let stops: Vec<String> = room
                .scan_stops
                .iter()
                .map(|[x, y]| format!("[{x:?}, {y:?}]"))
                .collect();
            writeln!(toml, "scan_stops = [{}]", stops.join(", ")).expect("write");
        }
    }
    let east = xs[xs.len() - 1];
    let mut wall = |from: [f64; 2], to: [f64; 2]| {
        writeln!(
            toml,
            "[[walls]]\nfrom = [{:?}, {:?}]\nto = [{:?}, {:?}]",
            from[0], from[1], to[0], to[1]
        )
        .expect("write");
    };
    wall([0.0, 0.0], [east, 0.0]);
    wall([east, 0.0], [east, d]);
    wall([east, d], [0.0, d]);
    wall([0.0, d], [0.0, 0.0]);
    for &x in &xs[1..xs.len() - 1] {
        wall([x, 0.0], [x, d]);
    }
    for (door, x) in row.doors.iter().zip(&xs[1..]) {
        writeln!(toml, "[[doors]]\ncenter = [{x:?}, {:?}]", door.y_m).expect("write");
        if let Some(w) = door.width_m {
            writeln!(toml, "width_m = {w:?}").expect("write");
        }
    }
    for f in row.furniture {
        writeln!(
            toml,
            "[[furniture]]\nkind = {:?}\nat = [{:?}, {:?}]",
            f.kind, f.at[0], f.at[1]
        )
        .expect("write");
        if let Some(yaw) = f.yaw_deg {
            writeln!(toml, "yaw_deg = {yaw:?}").expect("write");
        }
    }
    for w in row.tour {
        writeln!(toml, "[[tour]]\nat = [{:?}, {:?}]", w.at[0], w.at[1]).expect("write");
        if w.scan {
            writeln!(toml, "scan = true").expect("write");
        }
    }
    toml
}

/// A simulated run in a temporary directory that is deleted with its last user.
pub struct SharedRunDir {
    /// The temporary directory.
    _dir: tempfile::TempDir,
    /// The run directory in it.
    pub run: PathBuf,
}

/// One simulated run of a world for the tests of a file: simulated by the first test that
/// asks, shared by every test that asks while another still holds it, and deleted when the
/// last one is done (so a test file never leaves it behind). Tests use it as it is: one
/// that changes the run works on a [`copy_dir`] of it.
pub struct SharedRun {
    /// The world's TOML.
    world: fn() -> String,
    /// The run while some test holds it.
    live: Mutex<Weak<SharedRunDir>>,
}

impl SharedRun {
    /// A shared run of the world `world` (simulated with the default seed and settings).
    pub const fn new(world: fn() -> String) -> SharedRun {
        SharedRun {
            world,
            live: Mutex::new(Weak::new()),
        }
    }

    /// The run, simulated now unless another test holds it.
    pub fn get(&self) -> Arc<SharedRunDir> {
        // A test that panicked while simulating leaves nothing behind: simulate again.
        let mut live = self.live.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(shared) = live.upgrade() {
            return shared;
        }
        let dir = tempfile::tempdir().expect("tempdir");
        let run = simulate(dir.path(), &(self.world)(), "run", &[]);
        let shared = Arc::new(SharedRunDir { _dir: dir, run });
        *live = Arc::downgrade(&shared);
        shared
    }
}

/// A generated floor plan: rooms side by side behind an outer wall, doors in the walls
/// between them, unknown space around, and a furnished variant.
pub struct GeneratedPlan {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// The plain plan, top row first: 0 wall, 205 unknown, 255 free.
    pub plain: Vec<u8>,
    /// The same with furniture drawn in as a planar laser sees it (table legs as dots,
    /// shelves as solid bars).
    pub furnished: Vec<u8>,
    /// Each room's free rectangle `[x0, y0, x1, y1]`, metres from the lower-left corner.
    pub rooms: Vec<[f64; 4]>,
}

/// Pixel size of [`generated_plan`], metres.
pub const PLAN_RESOLUTION_M: f64 = 0.05;

/// A plan of `rooms` rooms of random widths (3-5 m) and one random depth (3.5-5 m), walls
/// 0.1 m thick, a door of 0.9-1.2 m at a random place in each wall between two rooms, and
/// in each room a table (four legs, 1.4 x 0.7 m) at a random place and a shelf along the
/// lower wall; the same `seed`, the same plan.
pub fn generated_plan(rooms: usize, seed: u64) -> GeneratedPlan {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let res = PLAN_RESOLUTION_M;
    let px = |m: f64| (m / res).round() as usize;
    let (margin, wall) = (10, 2);
    let depth = px(rng.random_range(3.5..5.0));
    let widths: Vec<usize> = (0..rooms).map(|_| px(rng.random_range(3.0..5.0))).collect();
    let width = 2 * margin + wall + widths.iter().map(|w| w + wall).sum::<usize>();
    let height = 2 * margin + 2 * wall + depth;
    // Drawn with rows from the bottom, flipped at the end.
    let mut grid = vec![205u8; width * height];
    let set = |grid: &mut Vec<u8>, c0: usize, r0: usize, c1: usize, r1: usize, v: u8| {
        for r in r0..r1 {
            for c in c0..c1 {
                grid[r * width + c] = v;
            }
        }
    };
    let (x0, y0) = (margin, margin);
    set(&mut grid, x0, y0, width - margin, height - margin, 0);
    let mut out_rooms = Vec::new();
    let mut c = x0 + wall;
    let (r0, r1) = (y0 + wall, y0 + wall + depth);
    for (k, &w) in widths.iter().enumerate() {
        set(&mut grid, c, r0, c + w, r1, 255);
        out_rooms.push([
            c as f64 * res,
            r0 as f64 * res,
            (c + w) as f64 * res,
            r1 as f64 * res,
        ]);
        if k + 1 < widths.len() {
            let door = px(rng.random_range(0.9..1.2));
            let at = rng.random_range(r0 + 10..r1 - 10 - door);
            set(&mut grid, c + w, at, c + w + wall, at + door, 255);
        }
        c += w + wall;
    }
    let mut furnished = grid.clone();
    for room in &out_rooms {
        let [rx0, ry0, rx1, ry1] = room.map(px);
        // A shelf of 1.2 x 0.35 m along the lower wall, 0.4 m from the left one.
        set(&mut furnished, rx0 + 8, ry0, rx0 + 32, ry0 + 7, 100);
        // A table's four legs of 0.1 m, clear of the shelf and the walls.
        let (tw, td) = (px(1.4), px(0.7));
        let tc = rng.random_range(rx0 + 10..rx1 - 10 - tw);
        let tr = rng.random_range(ry0 + 20..ry1 - 10 - td);
        for (lc, lr) in [
            (tc, tr),
            (tc + tw - 2, tr),
            (tc, tr + td - 2),
            (tc + tw - 2, tr + td - 2),
        ] {
            set(&mut furnished, lc, lr, lc + 2, lr + 2, 100);
        }
    }
    let flip = |g: &[u8]| -> Vec<u8> {
        (0..height)
            .rev()
            .flat_map(|r| g[r * width..(r + 1) * width].iter().copied())
            .collect()
    };
    GeneratedPlan {
        width,
        height,
        plain: flip(&grid),
        furnished: flip(&furnished),
        rooms: out_rooms,
    }
}

/// Writes grey `pixels` (top row first) as a PNG.
pub fn write_grey_png(path: &Path, width: usize, height: usize, pixels: &[u8]) {
    image::GrayImage::from_raw(width as u32, height as u32, pixels.to_vec())
        .expect("pixels fill the image")
        .save(path)
        .expect("write png");
}

/// Writes `plan` as `DIR/NAME.png` and `DIR/NAME_furnitures.png` and simulates it, furnished,
/// into `DIR/NAME_run` with the options `extra`; panics with the command's stderr when it
/// fails. Returns the run directory.
pub fn simulate_plan(dir: &Path, plan: &GeneratedPlan, name: &str, extra: &[&str]) -> PathBuf {
    let plain = dir.join(format!("{name}.png"));
    let furnished = dir.join(format!("{name}_furnitures.png"));
    write_grey_png(&plain, plan.width, plan.height, &plan.plain);
    write_grey_png(&furnished, plan.width, plan.height, &plan.furnished);
    let run = dir.join(format!("{name}_run"));
    let mut args = vec![
        "simulate",
        "--world",
        s(&plain),
        "--plan-furniture",
        s(&furnished),
        "--out",
        s(&run),
    ];
    args.extend_from_slice(extra);
    let o = hybridmap(&args);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    run
}
