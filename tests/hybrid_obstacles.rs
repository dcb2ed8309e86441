//! The hybrid grid's obstacles end to end on seeded, generated rooms: two tables of nearly
//! the same height near each other (which the plane detection merges into one plane) leave
//! the floor between them free, and chairs seen from the stop are obstacles, seat and all.

mod common;

use common::{hybridmap, json, s, simulate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write;

/// A room of random size (6-8 m x 5-6 m), the whole turned by a random angle: in its west
/// half two tables side by side, 0.3-0.9 m apart, 0.845 and 0.853 m high; a sideboard
/// 0.725 m high against the north wall with a table 0.74 m high 0.4-0.8 m in front of it;
/// in its east half two chairs standing free. One scan stop in the middle.
fn room_world(seed: u64) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (w, d) = (rng.random_range(6.0..8.0), rng.random_range(5.0..6.0));
    let yaw: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let (c, sn) = (yaw.cos(), yaw.sin());
    let rot = |x: f64, y: f64| [c * x - sn * y, sn * x + c * y];
    let p = |x: f64, y: f64| {
        let [a, b] = rot(x, y);
        format!("[{a:.3}, {b:.3}]")
    };
    let deg = yaw.to_degrees();
    let mut t = String::new();
    let start = rot(w / 2.0, d / 2.0 - 0.5);
    writeln!(
        t,
        "name = \"room_{seed}\"\nwall_thickness_m = 0.12\nceiling_z_m = 2.7"
    )
    .unwrap();
    writeln!(t, "start = [{:.3}, {:.3}, {deg:.2}]", start[0], start[1]).unwrap();
    writeln!(
        t,
        "[[rooms]]\nname = \"room\"\npolygon = [{}, {}, {}, {}]\nscan_stops = [{}]",
        p(0.0, 0.0),
        p(w, 0.0),
        p(w, d),
        p(0.0, d),
        p(w / 2.0, d / 2.0)
    )
    .unwrap();
    for (a, b) in [
        ((0.0, 0.0), (w, 0.0)),
        ((w, 0.0), (w, d)),
        ((w, d), (0.0, d)),
        ((0.0, d), (0.0, 0.0)),
    ] {
        writeln!(t, "[[walls]]\nfrom = {}\nto = {}", p(a.0, a.1), p(b.0, b.1)).unwrap();
    }
    let mut piece = |kind: &str, x: f64, y: f64, local_deg: f64, size: Option<[f64; 3]>| {
        writeln!(
            t,
            "[[furniture]]\nkind = \"{kind}\"\nat = {}\nyaw_deg = {:.2}",
            p(x, y),
            local_deg + deg
        )
        .unwrap();
        if let Some([l, dd, h]) = size {
            writeln!(t, "size = [{l}, {dd}, {h}]").unwrap();
        }
    };
    // Two tables 1.6 x 0.8 m side by side along x in the south-west quarter.
    let gap = rng.random_range(0.3..0.9);
    let ty = rng.random_range(1.2..1.6);
    piece("table", 1.2, ty, 0.0, Some([1.6, 0.8, 0.845]));
    piece("table", 1.2 + 1.6 + gap, ty, 0.0, Some([1.6, 0.8, 0.853]));
    // A sideboard against the north wall and a table of nearly its height in front of it.
    let sx = rng.random_range(1.2..2.0);
    piece(
        "sideboard",
        sx,
        d - 0.06 - 0.245,
        180.0,
        Some([1.6, 0.45, 0.725]),
    );
    let front = rng.random_range(0.4..0.8);
    piece(
        "table",
        sx,
        d - 0.06 - 0.47 - front - 0.4,
        0.0,
        Some([1.6, 0.8, 0.74]),
    );
    // Two chairs standing free in the east half, turned at random, one in the south and
    // one in the north (neither hides the other from the stop).
    for y in [1.2, d - 1.2] {
        let x = w - rng.random_range(1.0..1.6);
        piece("chair", x, y, rng.random_range(0.0..360.0), None);
    }
    t
}

#[test]
fn near_equal_tables_leave_the_floor_free_and_chairs_are_obstacles() {
    let dir = tempfile::tempdir().expect("temp dir");
    let dir = {
        let p = dir.keep();
        eprintln!("DIR {}", p.display());
        tempfile::TempDir::new_in(&p).map(|_| p).expect("x")
    };
    for seed in [1u64, 2] {
        let run = simulate(
            dir.as_path(),
            &room_world(seed),
            &format!("room_{seed}"),
            &[],
        );
        let out = dir.as_path().join(format!("map_{seed}"));
        let o = hybridmap(&["map", s(&run), "--out", s(&out)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let e = json(&out.join("evaluation.json"));
        let hybrid = &e["obstacles"];
        let phantom = hybrid["phantom_m2"].as_f64().expect("phantom");
        assert!(
            phantom <= 0.05,
            "seed {seed}: phantom obstacles {phantom} m2"
        );
        assert_eq!(hybrid["chairs_seen"], 2, "seed {seed}");
        // A chair turned with its back to the stop hides part of its seat from it; the
        // hidden part is inferred only near what was seen.
        let seats = hybrid["chair_seat_marked"].as_f64().expect("chairs");
        assert!(seats >= 0.6, "seed {seed}: chair seats {seats}");
        // The planar grid alone has the chairs' legs only.
        let seats_2d = e["obstacles_2d"]["chair_seat_marked"]
            .as_f64()
            .expect("chairs");
        assert!(seats_2d < 0.2, "seed {seed}: 2D chair seats {seats_2d}");
        // Each top (the three tables' and the sideboard's) is a place of its own.
        let tables = &e["tables"];
        assert_eq!(tables["true_tables"], 4, "seed {seed}: {tables}");
        assert_eq!(tables["found"], 4, "seed {seed}: {tables}");
        assert_eq!(tables["extra"], 0, "seed {seed}: {tables}");
    }
}
