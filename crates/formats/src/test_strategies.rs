//! Property-test strategies and fixtures shared by the cloud formats' tests.

use crate::{CloudView, PointCloud, ScalarKind};
use proptest::prelude::*;

/// Any storage type a cloud channel can have.
pub fn kind_strategy() -> impl Strategy<Value = ScalarKind> {
    prop_oneof![
        Just(ScalarKind::I8),
        Just(ScalarKind::U8),
        Just(ScalarKind::I16),
        Just(ScalarKind::U16),
        Just(ScalarKind::I32),
        Just(ScalarKind::U32),
        Just(ScalarKind::F32),
        Just(ScalarKind::F64),
    ]
}

/// A value exactly representable in `kind`, from random bits `raw` (integers) or `f` (floats).
pub fn value_for(kind: ScalarKind, raw: u64, f: f64) -> f64 {
    match kind {
        ScalarKind::I8 => f64::from(raw as i8),
        ScalarKind::U8 => f64::from(raw as u8),
        ScalarKind::I16 => f64::from(raw as i16),
        ScalarKind::U16 => f64::from(raw as u16),
        ScalarKind::I32 => f64::from(raw as i32),
        ScalarKind::U32 => f64::from(raw as u32),
        ScalarKind::F32 => f64::from(f as f32),
        ScalarKind::F64 => f,
    }
}

/// The owned cloud of what an unorganized `view` borrows, each channel widened to `f64` as a
/// [`PointCloud`] keeps it: the writers must give both the same bytes.
pub fn owned_cloud(view: &CloudView<'_>) -> PointCloud {
    let mut cloud = PointCloud::from_points(view.points.to_vec());
    for ch in &view.channels {
        let values = (0..ch.values.len())
            .filter_map(|i| ch.values.get(i))
            .collect();
        cloud.set_channel(ch.name, ch.kind, values);
    }
    cloud
}
