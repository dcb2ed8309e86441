//! Fuzz-style property tests of the world readers, the stable-Rust replacement for
//! cargo-fuzz: the world TOML reader gets the embedded worlds changed by the mutation
//! operators of the formats crate's tests (and arbitrary bytes), the floor-plan extrusion
//! arbitrary small plans with absurd resolutions and heights. Each must return without
//! panicking or hanging; what it returns must hold together (see [`check_world`]).
//!
//! `PROPTEST_CASES=10000` runs every property 10000 times instead of 256. With
//! `HYBRIDMAP_FUZZ_TRACE=<dir>`, the input of the last case of each property is written to
//! `<dir>/<property>.last` before the call, for a case that aborts the process.

#[path = "../../formats/tests/common/mutate.rs"]
mod mutate;

use hybridmap_world::{
    EMBEDDED_WORLDS, FloorPlan, SurfaceLabel, World, embedded_world, world_from_floor_plan,
};
use mutate::{Bytes, arbitrary_bytes, mutated};
use proptest::prelude::*;
use proptest::sample::select;
use proptest::test_runner::{Config as ProptestConfig, RngSeed, contextualize_config};
use std::path::Path;
use std::time::{Duration, Instant};

/// The longest one call may take: the embedded worlds build in milliseconds.
const CALL_LIMIT: Duration = Duration::from_secs(10);

/// Cases per property unless `PROPTEST_CASES` says otherwise.
const CASES: u32 = 256;

/// The name the mutated world files are read under, which every error must show.
const SOURCE: &str = "fuzzed_world.toml";

/// A proptest configuration of `default_cases` cases unless `PROPTEST_CASES` says otherwise
/// (the environment applied after the literal, so that it has the last word), without
/// failure persistence: as `config` of the formats crate's `tests/common`.
fn config(default_cases: u32) -> ProptestConfig {
    contextualize_config(ProptestConfig {
        cases: default_cases,
        failure_persistence: None,
        // Same cases on every run; `PROPTEST_RNG_SEED=<n>` draws others.
        rng_seed: RngSeed::Fixed(1),
        ..ProptestConfig::default()
    })
}

/// With `HYBRIDMAP_FUZZ_TRACE=<dir>` set, writes `bytes` to `<dir>/<test>.last`.
fn trace(test: &str, bytes: &[u8]) {
    if let Some(dir) = std::env::var_os("HYBRIDMAP_FUZZ_TRACE") {
        let _ = std::fs::write(Path::new(&dir).join(format!("{test}.last")), bytes);
    }
}

fn fail(message: String) -> TestCaseError {
    TestCaseError::fail(message)
}

/// Runs a call, failing the case if it takes longer than [`CALL_LIMIT`].
fn timed<T>(what: &str, call: impl FnOnce() -> T) -> Result<T, TestCaseError> {
    let start = Instant::now();
    let out = call();
    let took = start.elapsed();
    if took > CALL_LIMIT {
        return Err(fail(format!("{what} took {took:?} (limit {CALL_LIMIT:?})")));
    }
    Ok(out)
}

/// What every built world owes its users: `surfaces[i].id == i`, every triangle belongs to
/// a surface, rooms are numbered from 1 in order, and each door joins two rooms that exist.
fn check_world(w: &World) -> Result<(), TestCaseError> {
    if let Some((i, s)) = w
        .surfaces
        .iter()
        .enumerate()
        .find(|(i, s)| s.id as usize != *i)
    {
        return Err(fail(format!("surface {i} has id {}", s.id)));
    }
    if let Some(t) = w
        .triangles
        .iter()
        .find(|t| t.surface as usize >= w.surfaces.len())
    {
        return Err(fail(format!(
            "a triangle of surface {} of {}",
            t.surface,
            w.surfaces.len()
        )));
    }
    if let Some((i, r)) = w
        .rooms
        .iter()
        .enumerate()
        .find(|(i, r)| r.id as usize != i + 1)
    {
        return Err(fail(format!("room {i} has id {}", r.id)));
    }
    let rooms = w.rooms.len() as u32;
    if let Some(d) = w
        .doors
        .iter()
        .find(|d| d.rooms.iter().any(|&r| r == 0 || r > rooms))
    {
        return Err(fail(format!(
            "door {} joins rooms {:?} of {rooms}",
            d.id, d.rooms
        )));
    }
    Ok(())
}

/// Reads a world file's text: an error names the source and says what is wrong; a world
/// read holds together.
fn check_toml(text: &str) -> Result<(), TestCaseError> {
    let r = timed("World::from_toml", || World::from_toml(text, SOURCE))?;
    match r {
        Ok(world) => check_world(&world),
        Err(e) => {
            let shown = e.to_string();
            let said = shown.strip_prefix(SOURCE).unwrap_or_default();
            if said.trim_start_matches(':').trim().is_empty() {
                return Err(fail(format!(
                    "the error does not start with the source name and a message: {shown:?}"
                )));
            }
            Ok(())
        }
    }
}

/// Every embedded world's text.
fn world_seeds() -> Vec<Vec<u8>> {
    EMBEDDED_WORLDS
        .iter()
        .map(|name| {
            embedded_world(name)
                .unwrap_or_else(|| panic!("embedded world {name}"))
                .as_bytes()
                .to_vec()
        })
        .collect()
}

/// A small valid world to mutate besides the large ones: each mutation of it changes a
/// larger share of what the builder checks. It holds what the embedded worlds do not: a
/// workbench with a clutter count, a person and an explicit tour.
const SMALL_WORLD: &str = "name = \"small\"\nceiling_z_m = 2.5\nstart = [1.0, 1.0, 90.0]\n\n\
    [[rooms]]\nname = \"a\"\npolygon = [[0, 0], [4, 0], [4, 3], [0, 3]]\nscan_stops = [[2.0, 1.5]]\n\n\
    [[rooms]]\nname = \"b\"\nfloor_z_m = 0.1\nceiling_z_m = 2.4\n\
    polygon = [[4, 0], [8, 0], [8, 3], [4, 3]]\n\n\
    [[walls]]\nfrom = [0, 0]\nto = [8, 0]\nthickness_m = 0.2\n\
    [[walls]]\nfrom = [4, 0]\nto = [4, 3]\n\n\
    [[doors]]\ncenter = [4, 1.5]\nwidth_m = 0.8\n\n\
    [[furniture]]\nkind = \"workbench\"\nat = [6, 2.4]\nyaw_deg = 180\nsize = [1.6, 0.7, 0.9]\nclutter = 3\n\n\
    [[furniture]]\nkind = \"table\"\nat = [2, 1.5]\n\n\
    [[people]]\npath = [[1, 1], [3, 2], [6, 1]]\nspeed_m_s = 0.8\nphase_s = 2\n\n\
    [[tour]]\nat = [2, 1]\nscan = true\n[[tour]]\nat = [6, 1]\n";

fn all_seeds() -> Vec<Vec<u8>> {
    let mut seeds = world_seeds();
    seeds.push(SMALL_WORLD.as_bytes().to_vec());
    seeds
}

proptest! {
    #![proptest_config(config(CASES))]

    /// Arbitrary bytes as a world file.
    #[test]
    fn world_toml_arbitrary(Bytes(bytes) in arbitrary_bytes(512)) {
        trace("world_toml_arbitrary", &bytes);
        check_toml(&String::from_utf8_lossy(&bytes))?;
    }

    /// The embedded worlds and a small one, mutated: numbers replaced by `nan`, `inf`,
    /// `1e308`, `-1`..., digits and dots swapped, bytes flipped, cut and inserted. TOML
    /// reads `nan` and `inf` as floats, so those reach the builder's checks.
    #[test]
    fn world_toml_mutated((_seed, Bytes(bytes)) in mutated(all_seeds())) {
        trace("world_toml_mutated", &bytes);
        check_toml(&String::from_utf8_lossy(&bytes))?;
    }
}

/// Lengths and heights worth trying: ordinary ones, zero, negative, tiny, huge and not
/// numbers at all.
fn absurd_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.01f64..2.0,
        1 => select(&[
            0.0,
            -0.0,
            -1.0,
            f64::MIN_POSITIVE,
            5e-324,
            1e-300,
            1e300,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ][..]),
        1 => any::<f64>(),
    ]
}

/// A floor plan's inputs: `width x height` pixels, the pixel list as long as the plan or
/// not, any threshold, any resolution and ceiling height.
#[derive(Debug, Clone)]
struct PlanCase {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
    resolution_m: f64,
    free_threshold: u8,
    ceiling_z_m: f64,
}

/// Up to 40 x 40 pixels of any value (mostly the pixel list the plan needs, at times one
/// too short or too long), any threshold, and resolutions and ceilings that are mostly
/// ordinary and at times zero, negative, tiny, huge, infinite or NaN.
fn plan_case() -> impl Strategy<Value = PlanCase> {
    let pixel = prop_oneof![Just(0u8), Just(255u8), any::<u8>()];
    (0usize..=40, 0usize..=40)
        .prop_flat_map(move |(width, height)| {
            let n = width * height;
            let pixels = prop_oneof![
                8 => proptest::collection::vec(pixel.clone(), n..=n),
                1 => proptest::collection::vec(pixel.clone(), 0..=n + 8),
            ];
            (
                Just(width),
                Just(height),
                pixels,
                absurd_f64(),
                prop_oneof![Just(250u8), any::<u8>()],
                absurd_f64(),
            )
        })
        .prop_map(
            |(width, height, pixels, resolution_m, free_threshold, ceiling_z_m)| PlanCase {
                width,
                height,
                pixels,
                resolution_m,
                free_threshold,
                ceiling_z_m,
            },
        )
}

/// Plans of absurd size whose work stays small: a huge width of no rows, long and short
/// sides (pixels a short pattern repeated), or a list of pixels that does not fill a
/// plan of up to `usize::MAX` pixels a side. Not a huge height of no columns: see
/// `a_plan_of_no_columns_and_2_pow_40_rows_returns`.
fn absurd_size_case() -> impl Strategy<Value = PlanCase> {
    let huge = select(
        &[
            1usize << 20,
            1 << 40,
            u32::MAX as usize,
            usize::MAX / 2,
            usize::MAX,
        ][..],
    );
    let size = prop_oneof![
        (huge.clone(), Just(0usize)).prop_map(|(w, h)| (w, h, true)),
        (1usize..=1 << 16, 0usize..=3).prop_map(|(w, h)| (w, h, true)),
        (0usize..=3, 0usize..=1 << 14).prop_map(|(w, h)| (w, h, true)),
        (huge.clone(), huge).prop_map(|(w, h)| (w, h, false)),
    ];
    (
        size,
        proptest::collection::vec(any::<u8>(), 1..8),
        absurd_f64(),
        any::<u8>(),
        absurd_f64(),
    )
        .prop_map(
            |((width, height, fill), pattern, resolution_m, free_threshold, ceiling_z_m)| {
                let n = if fill { width * height } else { pattern.len() };
                PlanCase {
                    width,
                    height,
                    pixels: pattern.iter().copied().cycle().take(n).collect(),
                    resolution_m,
                    free_threshold,
                    ceiling_z_m,
                }
            },
        )
}

/// A plan case as a trace file: its numbers on a line, then the pixels.
fn plan_trace(case: &PlanCase) -> Vec<u8> {
    let mut b = format!(
        "{} {} {} {:e} {:e}\n",
        case.width, case.height, case.free_threshold, case.resolution_m, case.ceiling_z_m
    )
    .into_bytes();
    b.extend_from_slice(&case.pixels);
    b
}

/// Solid pixels of a plan: those below the threshold.
fn solid_pixels(case: &PlanCase) -> usize {
    case.pixels
        .iter()
        .filter(|&&v| v < case.free_threshold)
        .count()
}

/// The name plans are extruded under, which every error must show.
const PLAN: &str = "fuzzed_plan";

/// Extrudes a plan. An error names the plan and says what is wrong. A world holds
/// together, is one room, has a floor, a ceiling and four walls per obstacle, and (with
/// `exact_cover`) its obstacles cover exactly the solid pixels.
fn check_plan(case: &PlanCase, exact_cover: bool) -> Result<(), TestCaseError> {
    let plan = FloorPlan {
        width: case.width,
        height: case.height,
        pixels: &case.pixels,
        resolution_m: case.resolution_m,
        free_threshold: case.free_threshold,
        furnished: None,
    };
    let r = timed("world_from_floor_plan", || {
        world_from_floor_plan(PLAN, &plan, None, case.ceiling_z_m)
    })?;
    let world = match r {
        Ok(world) => world,
        Err(e) => {
            let shown = e.to_string();
            let said = shown.strip_prefix(PLAN).unwrap_or_default();
            prop_assert!(
                !said.trim_start_matches(':').trim().is_empty(),
                "the error does not start with the plan's name and a message: {:?}",
                shown
            );
            return Ok(());
        }
    };
    check_world(&world)?;
    // The same plan furnished with its own pixels in another order: furniture of any
    // shape, which holds together too.
    let shuffled: Vec<u8> = (0..case.pixels.len())
        .map(|i| case.pixels[(i * 7919 + 13) % case.pixels.len()])
        .collect();
    let furnished = FloorPlan {
        furnished: Some(&shuffled),
        ..plan
    };
    let with_furniture = timed("world_from_floor_plan, furnished", || {
        world_from_floor_plan(PLAN, &furnished, None, case.ceiling_z_m)
    })?;
    check_world(&with_furniture.map_err(|e| TestCaseError::fail(e.to_string()))?)?;
    prop_assert_eq!(world.rooms.len(), 1);
    let walls = world
        .surfaces
        .iter()
        .filter(|s| s.label == SurfaceLabel::Wall)
        .count();
    prop_assert_eq!(walls, 4 * world.obstacles.len());
    prop_assert_eq!(world.surfaces.len(), 2 + walls);
    if exact_cover {
        let area: f64 = world.obstacles.iter().map(|o| o.footprint.area()).sum();
        let expected = solid_pixels(case) as f64 * case.resolution_m * case.resolution_m;
        prop_assert!(
            (area - expected).abs() <= 1e-9 * expected.max(f64::MIN_POSITIVE),
            "obstacles cover {} m², the solid pixels {} m²",
            area,
            expected
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(CASES))]

    /// Arbitrary plans up to 40 x 40 pixels (a pixel list of the wrong length at times),
    /// any threshold, and resolutions and ceilings that are zero, negative, tiny, huge,
    /// infinite or NaN: an error, or a world whose obstacles cover the solid pixels.
    #[test]
    fn floor_plan_arbitrary(case in plan_case()) {
        trace("floor_plan_arbitrary", &plan_trace(&case));
        check_plan(&case, true)?;
    }

    /// Plans of absurd width or height (up to `usize::MAX` pixels a side, with no pixel,
    /// a short pattern repeated, or too few): the extrusion returns, in time, an error or
    /// a world that holds together.
    #[test]
    fn floor_plan_absurd_size(case in absurd_size_case()) {
        trace("floor_plan_absurd_size", &plan_trace(&case));
        check_plan(&case, false)?;
    }
}

/// The world check refuses a surface out of place, a triangle of no surface and a door
/// to a room that does not exist; it accepts the office.
#[test]
fn the_world_check_can_fail() {
    let office = World::from_toml(embedded_world("office").expect("office"), "office")
        .expect("the office builds");
    assert!(check_world(&office).is_ok());
    let mut w = office.clone();
    w.surfaces.swap(0, 1);
    assert!(check_world(&w).is_err());
    let mut w = office.clone();
    w.triangles[0].surface = w.surfaces.len() as u32;
    assert!(check_world(&w).is_err());
    let mut w = office;
    w.doors[0].rooms[1] = 99;
    assert!(check_world(&w).is_err());
}

/// Every seed builds: the mutations start from valid worlds.
#[test]
fn seeds_are_valid() {
    for (i, s) in all_seeds().iter().enumerate() {
        let text = std::str::from_utf8(s).expect("UTF-8");
        let w = World::from_toml(text, "seed").unwrap_or_else(|e| panic!("seed {i}: {e}"));
        assert!(check_world(&w).is_ok() && !w.rooms.is_empty(), "seed {i}");
    }
}

/// Found by `floor_plan_absurd_size`: a plan of no columns and 2^40 rows has no pixel, so
/// its empty pixel list filled it and the checks passed, but `rectangles` walked every row:
/// `world_from_floor_plan` ran for hours (for `usize::MAX` rows, for ever). Now an empty
/// plan is an error. The call runs on a thread of its own, left behind if it hangs.
#[test]
fn a_plan_of_no_columns_and_2_pow_40_rows_returns() {
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let plan = FloorPlan {
            width: 0,
            height: 1 << 40,
            pixels: &[],
            resolution_m: 0.05,
            free_threshold: 250,
            furnished: None,
        };
        let _ = done.send(world_from_floor_plan("tall", &plan, None, 2.5).is_ok());
    });
    assert!(
        finished.recv_timeout(CALL_LIMIT).is_ok(),
        "world_from_floor_plan of 0 x 2^40 pixels still runs after {CALL_LIMIT:?}"
    );
}
