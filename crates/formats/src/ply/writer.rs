//! Writing PLY files: the header of one `vertex` element, then the rows.

use super::PlyEncoding;
use crate::CloudView;
use crate::atomic::WRITE_BUFFER_BYTES;
use crate::scalar::{Scalar, encode_column, encode_values};
use hybridmap_geometry::Isometry3;
use std::io::{self, Write};

fn type_name(scalar: Scalar) -> &'static str {
    match scalar {
        Scalar::I8 => "char",
        Scalar::U8 => "uchar",
        Scalar::I16 => "short",
        Scalar::U16 => "ushort",
        Scalar::I32 => "int",
        Scalar::U32 => "uint",
        Scalar::F32 => "float",
        Scalar::F64 | Scalar::I64 | Scalar::U64 => "double",
    }
}

pub(super) fn write_body(
    w: &mut dyn Write,
    cloud: &CloudView<'_>,
    encoding: PlyEncoding,
) -> io::Result<()> {
    let n = cloud.points.len();
    let format = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    write!(
        w,
        "ply\nformat {format} 1.0\ncomment written by hybridmap\n"
    )?;
    if cloud.viewpoint != Isometry3::identity() {
        let t = cloud.viewpoint.translation.vector;
        let q = cloud.viewpoint.rotation.quaternion();
        writeln!(
            w,
            "comment hybridmap viewpoint {} {} {} {} {} {} {}",
            t.x, t.y, t.z, q.w, q.i, q.j, q.k
        )?;
    }
    write!(
        w,
        "element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"
    )?;
    let scalars: Vec<Scalar> = cloud
        .channels
        .iter()
        .map(|c| Scalar::of_kind(c.kind))
        .collect();
    for (ch, s) in cloud.channels.iter().zip(&scalars) {
        writeln!(w, "property {} {}", type_name(*s), ch.name)?;
    }
    w.write_all(b"end_header\n")?;
    match encoding {
        PlyEncoding::Ascii => {
            for (i, p) in cloud.points.iter().enumerate() {
                for (k, v) in p.iter().enumerate() {
                    if k > 0 {
                        w.write_all(b" ")?;
                    }
                    Scalar::F32.write_text(w, f64::from(*v))?;
                }
                for (ch, s) in cloud.channels.iter().zip(&scalars) {
                    w.write_all(b" ")?;
                    s.write_text(w, ch.values.get(i).unwrap_or(0.0))?;
                }
                w.write_all(b"\n")?;
            }
        }
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
            let big = encoding == PlyEncoding::BinaryBigEndian;
            let stride = 12 + scalars.iter().map(|s| s.size()).sum::<usize>();
            // Block by block, through one buffer: the whole cloud's bytes would be fresh
            // memory for the kernel to zero.
            let block = (WRITE_BUFFER_BYTES / stride).max(1);
            let mut buf = vec![0u8; block.min(n) * stride];
            for start in (0..n).step_by(block) {
                let end = (start + block).min(n);
                let bytes = &mut buf[..(end - start) * stride];
                for c in 0..3 {
                    let out = bytes.get_mut(c * 4..).unwrap_or(&mut []);
                    encode_column(
                        out,
                        stride,
                        cloud.points[start..end].iter().map(|p| f64::from(p[c])),
                        Scalar::F32,
                        big,
                    );
                }
                let mut offset = 12;
                for (ch, s) in cloud.channels.iter().zip(&scalars) {
                    let out = bytes.get_mut(offset..).unwrap_or(&mut []);
                    encode_values(out, stride, ch.values.slice(start..end), *s, big);
                    offset += s.size();
                }
                w.write_all(bytes)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{PlyEncoding, read_ply, write_ply, write_ply_view};
    use crate::atomic::WRITE_BUFFER_BYTES;
    use crate::{Channel, CloudView, PointCloud, ScalarKind};
    use hybridmap_geometry::Isometry3;
    use hybridmap_geometry::nalgebra::{Translation3, UnitQuaternion};
    use proptest::prelude::*;

    #[test]
    fn writer_rejects_bad_channels() {
        let dir = tempfile::tempdir().ok();
        let Some(dir) = dir else { return };
        let path = dir.path().join("w.ply");
        let mut c = PointCloud::from_points(vec![[0.0; 3]]);
        c.channels.push(Channel {
            name: "x".into(),
            kind: ScalarKind::U8,
            values: vec![0.0],
        });
        assert!(write_ply(&path, &c, PlyEncoding::Ascii).is_err());
        c.channels[0] = Channel {
            name: "ok".into(),
            kind: ScalarKind::U8,
            values: vec![],
        };
        assert!(write_ply(&path, &c, PlyEncoding::Ascii).is_err());
        assert!(!path.exists());
    }

    use crate::test_strategies::{kind_strategy, owned_cloud, value_for};

    prop_compose! {
        fn cloud_strategy()(
            points in proptest::collection::vec(proptest::array::uniform3(any::<f32>()), 0..50),
            kinds in proptest::collection::vec(kind_strategy(), 0..5),
            seed in proptest::collection::vec((any::<u64>(), any::<f64>()), 50 * 5),
            rotate in any::<bool>(),
        ) -> PointCloud {
            let n = points.len();
            let mut cloud = PointCloud::from_points(points);
            for (k, kind) in kinds.iter().enumerate() {
                let values = (0..n).map(|i| { let (r, f) = seed[i * 5 + k]; value_for(*kind, r, f) }).collect();
                cloud.channels.push(Channel { name: format!("prop{k}"), kind: *kind, values });
            }
            if rotate {
                cloud.viewpoint = Isometry3::from_parts(
                    Translation3::new(1.0, -2.0, 0.5),
                    UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
                );
            }
            cloud
        }
    }

    fn same(a: &PointCloud, b: &PointCloud) -> bool {
        let bits = |x: f32, y: f32| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        a.points.len() == b.points.len()
            && a.points
                .iter()
                .zip(&b.points)
                .all(|(p, q)| p.iter().zip(q).all(|(x, y)| bits(*x, *y)))
            && a.channels.len() == b.channels.len()
            && a.channels.iter().zip(&b.channels).all(|(c, d)| {
                c.name == d.name
                    && c.kind == d.kind
                    && c.values.len() == d.values.len()
                    && c.values
                        .iter()
                        .zip(&d.values)
                        .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
            })
            && (a.viewpoint.translation.vector - b.viewpoint.translation.vector).norm() < 1e-12
            && a.viewpoint.rotation.angle_to(&b.viewpoint.rotation) < 1e-9
    }

    #[test]
    fn binary_clouds_of_several_write_blocks_round_trip() -> Result<(), Box<dyn std::error::Error>>
    {
        // Three blocks of the writer and a part of a fourth, in both byte orders.
        let n = 3 * WRITE_BUFFER_BYTES / 15 + 45;
        let points = (0..n)
            .map(|i| [i as f32, -0.5 * i as f32, (i % 7) as f32])
            .collect();
        let mut cloud = PointCloud::from_points(points);
        for (k, name) in ["red", "green", "blue"].iter().enumerate() {
            let values = (0..n).map(|i| ((i * (k + 3)) % 256) as f64).collect();
            cloud.set_channel(name, ScalarKind::U8, values);
        }
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("blocks.ply");
        for enc in [
            PlyEncoding::BinaryLittleEndian,
            PlyEncoding::BinaryBigEndian,
        ] {
            write_ply(&path, &cloud, enc)?;
            assert!(same(&cloud, &read_ply(&path)?), "{enc:?}");
        }
        Ok(())
    }

    #[test]
    fn a_borrowed_view_writes_the_bytes_of_its_cloud() -> Result<(), Box<dyn std::error::Error>> {
        use crate::ChannelValues;
        // Byte colours and an integer channel kept in their own types, over several blocks.
        let n = 2 * WRITE_BUFFER_BYTES / 19 + 7;
        let points: Vec<[f32; 3]> = (0..n)
            .map(|i| [i as f32 * 0.5, (i % 9) as f32, -(i as f32)])
            .collect();
        let colours: Vec<Vec<u8>> = (0..3)
            .map(|k| (0..n).map(|i| ((i * (k + 2)) % 256) as u8).collect())
            .collect();
        let ids: Vec<i32> = (0..n).map(|i| (i % 11) as i32 - 1).collect();
        let mut view = CloudView::unorganized(&points);
        for (name, c) in ["red", "green", "blue"].into_iter().zip(&colours) {
            view = view.with_channel(name, ScalarKind::U8, ChannelValues::U8(c));
        }
        view = view.with_channel("id", ScalarKind::I32, ChannelValues::I32(&ids));
        let cloud = owned_cloud(&view);
        let dir = tempfile::tempdir()?;
        let (a, b) = (dir.path().join("a.ply"), dir.path().join("b.ply"));
        for enc in [
            PlyEncoding::Ascii,
            PlyEncoding::BinaryLittleEndian,
            PlyEncoding::BinaryBigEndian,
        ] {
            write_ply(&a, &cloud, enc)?;
            write_ply_view(&b, &view, enc)?;
            assert_eq!(std::fs::read(&a)?, std::fs::read(&b)?, "{enc:?}");
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn round_trip_all_encodings(cloud in cloud_strategy()) {
            let dir = tempfile::tempdir().map_err(|e| TestCaseError::fail(e.to_string()))?;
            for enc in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian] {
                let path = dir.path().join("r.ply");
                write_ply(&path, &cloud, enc).map_err(|e| TestCaseError::fail(e.to_string()))?;
                let back = read_ply(&path).map_err(|e| TestCaseError::fail(e.to_string()))?;
                prop_assert!(same(&cloud, &back), "{:?}: {:?} vs {:?}", enc, cloud, back);
                prop_assert_eq!((back.width, back.height), (cloud.len(), 1));
            }
        }
    }
}
