//! The binary PCD reader and writer handle millions of points in well under a second
//! (generous bounds here: the test may run on a loaded machine).

use hybridmap_formats::pcd::{PcdEncoding, read_pcd, write_pcd};
use hybridmap_formats::{PointCloud, ScalarKind};
use std::time::Instant;

#[test]
fn four_million_points_binary() -> Result<(), Box<dyn std::error::Error>> {
    let n = 4_000_000usize;
    let points: Vec<[f32; 3]> = (0..n)
        .map(|i| [i as f32 * 1e-3, (i % 1000) as f32, -(i as f32)])
        .collect();
    let mut cloud = PointCloud::from_points(points);
    cloud.set_channel(
        "label",
        ScalarKind::U32,
        (0..n).map(|i| (i % 97) as f64).collect(),
    );
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("big.pcd");
    let t = Instant::now();
    write_pcd(&path, &cloud, PcdEncoding::Binary)?;
    let write = t.elapsed();
    let t = Instant::now();
    let back = read_pcd(&path)?;
    let read = t.elapsed();
    eprintln!("4M points binary PCD: write {write:?}, read {read:?}");
    assert_eq!(back, cloud);
    assert!(
        read.as_secs_f64() < 3.0 && write.as_secs_f64() < 5.0,
        "read {read:?} write {write:?}"
    );
    Ok(())
}
