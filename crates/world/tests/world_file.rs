//! Building worlds from their files: the default office, and descriptions that are wrong.

use hybridmap_world::{SurfaceLabel, World, WorldError, embedded_world};

fn office() -> World {
    World::from_toml(embedded_world("office").expect("embedded"), "office").expect("builds")
}

#[test]
fn the_office_has_a_hallway_four_offices_and_a_lab_of_two_parts() {
    let w = office();
    let names: Vec<&str> = w.rooms.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "hallway", "office_1", "office_2", "office_3", "office_4", "lab_a", "lab_b", "kitchen"
        ]
    );
    let id = |name: &str| w.rooms.iter().find(|r| r.name == name).expect("room").id;
    let hallway = id("hallway");
    for office in [
        "office_1", "office_2", "office_3", "office_4", "lab_a", "lab_b", "kitchen",
    ] {
        assert!(
            w.doors
                .iter()
                .any(|d| d.rooms.contains(&hallway) && d.rooms.contains(&id(office))),
            "{office} has no door"
        );
    }
    let opening = w
        .doors
        .iter()
        .find(|d| d.is_opening)
        .expect("the lab's opening");
    assert_eq!(opening.rooms, [id("lab_a"), id("lab_b")]);
    assert!((opening.height_m - 2.8).abs() < 1e-9);
}

#[test]
fn every_surface_is_a_planar_polygon_covered_by_its_triangles() {
    let w = office();
    let mut area = vec![0.0; w.surfaces.len()];
    for t in &w.triangles {
        let [a, b, c] = t.vertices;
        area[t.surface as usize] += (b - a).cross(&(c - a)).norm() / 2.0;
        for v in t.vertices {
            assert!(
                w.surfaces[t.surface as usize]
                    .plane
                    .signed_distance(&v)
                    .abs()
                    < 1e-9
            );
        }
    }
    for s in &w.surfaces {
        assert_eq!(w.surface(s.id).map(|x| x.id), Some(s.id));
        for p in &s.polygon {
            assert!(
                s.plane.signed_distance(p).abs() < 1e-9,
                "surface {} vertex off its plane",
                s.id
            );
        }
        assert!(
            (area[s.id as usize] - s.area_m2).abs() < 1e-6 * s.area_m2.max(1.0),
            "surface {}: triangles {} vs polygon {}",
            s.id,
            area[s.id as usize],
            s.area_m2
        );
    }
    for label in [SurfaceLabel::Floor, SurfaceLabel::Ceiling] {
        assert_eq!(
            w.surfaces.iter().filter(|s| s.label == label).count(),
            w.rooms.len()
        );
    }
    assert!(w.surfaces.iter().any(|s| s.label == SurfaceLabel::Table));
    assert!(w.surfaces.iter().any(|s| s.label == SurfaceLabel::Shelf));
    assert!(w.surfaces.iter().any(|s| s.label == SurfaceLabel::Cabinet));
}

const TWO_ROOMS: &str = r#"
name = "two"
[[rooms]]
name = "a"
polygon = [[0, 0], [4, 0], [4, 3], [0, 3]]
[[rooms]]
name = "b"
polygon = [[4, 0], [8, 0], [8, 3], [4, 3]]
[[walls]]
from = [0, 0]
to = [8, 0]
[[walls]]
from = [8, 0]
to = [8, 3]
[[walls]]
from = [8, 3]
to = [0, 3]
[[walls]]
from = [0, 3]
to = [0, 0]
[[walls]]
from = [4, 0]
to = [4, 3]
[[doors]]
center = [4.0, 1.5]
"#;

fn error_of(text: &str) -> String {
    match World::from_toml(text, "test.toml") {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_small_world_builds() {
    let w = World::from_toml(TWO_ROOMS, "test.toml").expect("builds");
    assert_eq!(w.doors.len(), 1);
    assert_eq!(w.doors[0].rooms, [1, 2]);
}

#[test]
fn syntax_errors_name_the_file_and_line() {
    let e = error_of("name = \"x\"\n[[rooms]\n");
    assert!(e.starts_with("test.toml: "), "{e}");
    assert!(e.contains("line 2"), "{e}");
    let e = error_of(&TWO_ROOMS.replace("polygon", "polygone"));
    assert!(e.contains("polygone"), "{e}");
}

#[test]
fn inconsistent_worlds_are_rejected_with_the_element_named() {
    let e = error_of(&TWO_ROOMS.replace("center = [4.0, 1.5]", "center = [2.0, 1.5]"));
    assert!(e.contains("doors[0]") && e.contains("no wall"), "{e}");
    let e = error_of(&TWO_ROOMS.replace("center = [4.0, 1.5]", "center = [4.0, 0.2]"));
    assert!(e.contains("doors[0]") && e.contains("does not fit"), "{e}");
    let e = error_of(&format!(
        "{TWO_ROOMS}\n[[furniture]]\nkind = \"table\"\nat = [20, 20]\n"
    ));
    assert!(e.contains("furniture[0]") && e.contains("no room"), "{e}");
    let e = error_of(&format!(
        "{TWO_ROOMS}\n[[furniture]]\nkind = \"sofa\"\nat = [1, 1]\n"
    ));
    assert!(e.contains("sofa"), "{e}");
    let e = error_of(&TWO_ROOMS.replace("[[0, 0], [4, 0], [4, 3], [0, 3]]", "[[0, 0], [4, 0]]"));
    assert!(e.contains("rooms[0]"), "{e}");
    let e = error_of(&format!("{TWO_ROOMS}\n[[tour]]\nat = [30, 1]\n"));
    assert!(e.contains("tour[0]"), "{e}");
    assert!(matches!(
        World::from_toml("", "empty.toml"),
        Err(WorldError::Parse { .. })
    ));
}
