//! `hybridmap route` end to end on a generated floor plan: simulated, mapped, then routed
//! room to room on both grids, one query and a file of them; its errors; and the nav2
//! route graph `map` writes beside the maps.

mod common;

use common::{generated_plan, hybridmap, json, s, simulate_plan, stderr};
use std::path::{Path, PathBuf};

/// A run of a three-room generated plan, mapped: `(map_dir, room rectangles)`.
fn mapped_plan(dir: &Path) -> (PathBuf, Vec<[f64; 4]>) {
    let plan_px = generated_plan(3, 11);
    let run = simulate_plan(dir, &plan_px, "plan", &[]);
    let map = dir.join("map");
    let o = hybridmap(&["map", s(&run), "--out", s(&map)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("route        example"));
    (map, plan_px.rooms)
}

#[test]
fn routes_cross_the_rooms_on_both_grids_and_bad_queries_say_why() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (map, rooms) = mapped_plan(tmp.path());
    // From the scan stop of the first room to that of the last (the most open places), on
    // both grids; the simulated odometry starts at the true start pose, so the map frame is
    // the world's up to the SLAM error.
    let stops = json(&tmp.path().join("plan_run/truth/sweeps.json"));
    let stop_in = |r: &[f64; 4]| -> [f64; 2] {
        stops["stops"]
            .as_array()
            .expect("stops")
            .iter()
            .map(|st| {
                [
                    st["pose"]["x"].as_f64().expect("x"),
                    st["pose"]["y"].as_f64().expect("y"),
                ]
            })
            .find(|p| r[0] < p[0] && p[0] < r[2] && r[1] < p[1] && p[1] < r[3])
            .expect("a stop in the room")
    };
    let (a, b) = (stop_in(&rooms[0]), stop_in(&rooms[2]));
    let arg = |p: [f64; 2]| format!("{},{}", p[0], p[1]);
    for grid in ["hybrid", "2d"] {
        let out = tmp.path().join(format!("route_{grid}.json"));
        let o = hybridmap(&[
            "route",
            s(&map),
            "--from",
            &arg(a),
            "--to",
            &arg(b),
            "--map",
            grid,
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{grid}: {}", stderr(&o));
        let r = json(&out);
        assert_eq!(r["rooms"].as_array().map(Vec::len), Some(3), "{grid}: {r}");
        assert_eq!(r["doors"].as_array().map(Vec::len), Some(2), "{grid}: {r}");
        let length = r["length_m"].as_f64().expect("length");
        let straight = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        assert!(
            length >= straight - 1e-6 && length <= 1.6 * straight,
            "{grid}: {length} vs {straight}"
        );
        assert!(r["path"].as_array().is_some_and(|p| p.len() >= 2));
        assert!(r["time_ms"].as_f64().is_some());
    }
    // A room as the goal.
    let o = hybridmap(&["route", s(&map), "--from", &arg(a), "--to-room", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Queries, one per line: JSON Lines out, an error object for a bad one.
    let queries = tmp.path().join("queries.txt");
    std::fs::write(
        &queries,
        format!(
            "# x0 y0 x1 y1\n{} {} {} {}\n{} {} -50 -50\n",
            a[0], a[1], b[0], b[1], a[0], a[1]
        ),
    )
    .expect("queries");
    let lines = tmp.path().join("routes.jsonl");
    let o = hybridmap(&[
        "route",
        s(&map),
        "--queries",
        s(&queries),
        "--out",
        s(&lines),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&lines).expect("routes");
    let rows: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(rows.len(), 2);
    assert!(rows[0]["length_m"].as_f64().is_some());
    assert!(
        rows[1]["error"]
            .as_str()
            .is_some_and(|e| e.contains("outside the map"))
    );
    // Errors: exit 1, naming the point and why.
    let (from, to) = (arg(a), arg(b));
    for (args, says) in [
        (
            vec!["--from", "-50,-50", "--to", to.as_str()],
            "the start (-50.00, -50.00) is outside the map",
        ),
        (
            vec!["--from", from.as_str(), "--to-room", "99"],
            "no room 99",
        ),
        (
            vec![
                "--from",
                from.as_str(),
                "--to",
                to.as_str(),
                "--radius",
                "-1",
            ],
            "radius",
        ),
    ] {
        let mut all = vec!["route", s(&map)];
        all.extend(args);
        let o = hybridmap(&all);
        assert_eq!(o.status.code(), Some(1), "{all:?}");
        assert!(stderr(&o).contains(says), "{all:?}: {}", stderr(&o));
    }
    let bad_queries = tmp.path().join("bad.txt");
    std::fs::write(&bad_queries, "1 2 3\n").expect("bad");
    let o = hybridmap(&["route", s(&map), "--queries", s(&bad_queries)]);
    assert!(
        !o.status.success() && stderr(&o).contains("bad.txt:1"),
        "{}",
        stderr(&o)
    );
}

/// `eval route` scores the planner against the truth: on a generated plan it finds the
/// routes, near the optimum (its speed is `bench/route.sh`'s to measure).
#[test]
fn routes_are_scored_against_the_truth() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (map, _) = mapped_plan(tmp.path());
    let run = tmp.path().join("plan_run");
    let o = hybridmap(&["eval", "route", s(&map), s(&run), "--pairs", "30", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let pairs = e["pairs"].as_u64().expect("pairs");
    assert!(pairs >= 20, "{e}");
    for grid in e["grids"].as_array().expect("grids") {
        let g = &grid[1];
        let found = g["found"].as_u64().expect("found");
        assert!(found * 10 >= pairs * 9, "{}: {g}", grid[0]);
        assert!(
            g["length_ratio_median"]
                .as_f64()
                .is_some_and(|r| (0.99..1.1).contains(&r)),
            "{g}"
        );
        assert!(g["time_ms_median"].as_f64().is_some() && g["astar_ms_median"].as_f64().is_some());
    }
}

#[test]
fn map_writes_the_topology_as_a_nav2_route_graph() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (map, _) = mapped_plan(tmp.path());
    let g = json(&map.join("topology.geojson"));
    assert_eq!(g["type"], "FeatureCollection");
    let features = g["features"].as_array().expect("features");
    let ids_of = |kind: &str| -> Vec<u64> {
        features
            .iter()
            .filter(|f| f["geometry"]["type"] == kind)
            .filter_map(|f| f["properties"]["id"].as_u64())
            .collect()
    };
    let nodes = ids_of("Point");
    let edges = ids_of("MultiLineString");
    // Three rooms and two doors as nodes; each door joined to its two rooms, both ways.
    assert_eq!(nodes.len(), 5, "{g}");
    assert_eq!(edges.len(), 8, "{g}");
    for f in features
        .iter()
        .filter(|f| f["geometry"]["type"] == "MultiLineString")
    {
        let p = &f["properties"];
        for end in ["startid", "endid"] {
            assert!(nodes.contains(&p[end].as_u64().expect(end)), "{p}");
        }
        assert!(p["cost"].as_f64().is_some_and(|c| c > 0.0), "{p}");
        assert!(
            p["metadata"]["door_width_m"]
                .as_f64()
                .is_some_and(|w| w > 0.6),
            "{p}"
        );
    }
}
