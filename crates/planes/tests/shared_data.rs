//! Plane extraction on the real clouds of `../shared/data/clouds` (beside the workspace
//! root). Each test skips, and says so in the test output, when the folder is absent.

use hybridmap_formats::{PointCloud, read_cloud};
use hybridmap_geometry::{Point3, Vector3};
use hybridmap_planes::{PlaneLabel, PlaneMap, PlanesConfig, ScanSet, pipeline};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn cloud(name: &str) -> Option<PointCloud> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/clouds")
        .join(name);
    if !path.is_file() {
        say_skipped(&path);
        return None;
    }
    Some(read_cloud(&path).expect("the reference cloud reads"))
}

/// The planes of a cloud with no pose: the sensor at its origin, up estimated.
fn planes(cloud: &PointCloud) -> PlaneMap {
    let set = ScanSet::single(cloud.points_in_parent(), Point3::origin(), None);
    pipeline(&set, &PlanesConfig::default()).expect("planes")
}

#[test]
fn the_pcl_reference_plane_is_recovered_within_a_degree() {
    let Some(c) = cloud("pcl_sac_plane_test.pcd") else {
        return;
    };
    let map = planes(&c);
    // PCL's unit test: a/d, b/d, c/d = (-0.8964, -0.5868, -1.208).
    let reference = Vector3::new(-0.8964, -0.5868, -1.208);
    let d_ref = -1.0 / reference.norm();
    let n_ref = reference.normalize();
    let best = map.planes.first().expect("a plane");
    let angle = best
        .plane
        .normal
        .dot(&n_ref)
        .abs()
        .min(1.0)
        .acos()
        .to_degrees();
    let offset = (best.plane.d * best.plane.normal.dot(&n_ref).signum() - d_ref).abs();
    eprintln!(
        "angle {angle:.3} deg, offset {offset:.4} m, {} points",
        best.points
    );
    assert!(angle < 1.0, "{angle} degrees");
    assert!(offset < 0.01, "{offset} m");
    assert!(best.points > 2000);
}

#[test]
fn the_pcl_room_scan_yields_its_floor_and_ceiling() {
    let Some(c) = cloud("pcl_room_scan1.pcd") else {
        return;
    };
    let map = planes(&c);
    let find = |l: PlaneLabel| {
        map.planes
            .iter()
            .filter(|p| p.label == l)
            .max_by_key(|p| p.points)
            .unwrap_or_else(|| panic!("no {l:?}"))
    };
    let (floor, ceiling) = (find(PlaneLabel::Floor), find(PlaneLabel::Ceiling));
    eprintln!(
        "up {:?}; floor at {:.3} m ({} points), ceiling at {:.3} m ({} points)",
        map.up, floor.centroid.z, floor.points, ceiling.centroid.z, ceiling.points
    );
    assert!(map.up.z > 0.99, "up {:?}", map.up);
    assert!(ceiling.centroid.z - floor.centroid.z > 2.0);
    assert!(floor.points > 5000 && ceiling.points > 5000);
    let walls = map
        .planes
        .iter()
        .filter(|p| matches!(p.label, PlaneLabel::Wall | PlaneLabel::WallCandidate))
        .count();
    assert!(walls >= 2, "{walls} walls and wall candidates");
}

#[test]
fn the_real_office_gives_its_walls_and_the_desk_top() {
    let Some(c) = cloud("bobkov_office_room1_labelled.pcd") else {
        return;
    };
    assert_eq!(c.len(), 237_907);
    let labels: Vec<u32> = c
        .channel("label")
        .expect("a label channel")
        .values
        .iter()
        .map(|&v| v as u32)
        .collect();
    let map = planes(&c);
    assert!(map.up.z > 0.99, "up {:?}", map.up);
    // This scan holds no floor and no ceiling (cropped at 0.07 m and 2.2 m): none may be
    // made up from a desk or a shelf.
    let walls = map
        .planes
        .iter()
        .filter(|p| p.label == PlaneLabel::Wall)
        .count();
    eprintln!("{walls} walls");
    assert!(walls >= 3, "{walls} walls");
    // The largest table: its points are one labelled object's (the desk), horizontal at
    // desk height, and hold most of that object's points at that height.
    let (id, desk) = map
        .planes
        .iter()
        .enumerate()
        .filter(|(_, p)| p.label == PlaneLabel::Table)
        .max_by_key(|(_, p)| p.points)
        .expect("a table");
    let mut by_label: BTreeMap<u32, usize> = BTreeMap::new();
    for (i, &p) in map.point_planes.iter().enumerate() {
        if p == id as i32 {
            *by_label.entry(labels[i]).or_default() += 1;
        }
    }
    let (&object, &on_desk) = by_label.iter().max_by_key(|(_, n)| **n).expect("points");
    let share = on_desk as f64 / desk.points as f64;
    let object_top = labels
        .iter()
        .zip(&c.points)
        .filter(|(l, p)| **l == object && (p[2] - desk.centroid.z as f32).abs() < 0.03)
        .count();
    let coverage = on_desk as f64 / object_top as f64;
    eprintln!(
        "desk top: plane {id}, {} points at {:.3} m, {:.1}% of them object {object}, covering {:.1}% of its points at that height",
        desk.points,
        desk.centroid.z,
        100.0 * share,
        100.0 * coverage
    );
    assert_ne!(object, 0, "the desk top is one of the labelled objects");
    assert!(share >= 0.8, "{share}");
    assert!(coverage >= 0.8, "{coverage}");
    assert!((0.6..1.0).contains(&desk.centroid.z));
    assert!(
        map.planes
            .iter()
            .all(|p| !matches!(p.label, PlaneLabel::Floor | PlaneLabel::Ceiling)),
        "no floor or ceiling in this scan"
    );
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
