//! Writing PCD files: the header, then the data in one of the three encodings.

use super::PcdEncoding;
use crate::atomic::{WRITE_BUFFER_BYTES, invalid_input};
use crate::scalar::{Scalar, encode_values};
use crate::{ChannelValues, CloudView, lzf};
use std::io::{self, Write};

/// A written field: name, stored type, and the values' source.
pub(super) struct Column<'a> {
    name: &'a str,
    scalar: Scalar,
    source: Source<'a>,
}

#[derive(Clone, Copy)]
enum Source<'a> {
    Coord(usize),
    Channel(ChannelValues<'a>),
}

pub(super) fn check_cloud<'a>(cloud: &CloudView<'a>) -> Result<Vec<Column<'a>>, String> {
    let n = cloud.points.len();
    if cloud.width.checked_mul(cloud.height) != Some(n) {
        return Err(format!(
            "cloud WIDTH {} * HEIGHT {} does not match its {n} points",
            cloud.width, cloud.height
        ));
    }
    let mut columns: Vec<Column<'a>> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(i, name)| Column {
            name,
            scalar: Scalar::F32,
            source: Source::Coord(i),
        })
        .collect();
    for ch in &cloud.channels {
        if ch.values.len() != n {
            return Err(format!(
                "channel `{}` has {} values for {n} points",
                ch.name,
                ch.values.len()
            ));
        }
        if ch.name.is_empty()
            || ch.name == "_"
            || ch.name.chars().any(|c| c.is_whitespace() || c.is_control())
        {
            return Err(format!(
                "channel name `{}` cannot be written to PCD",
                ch.name
            ));
        }
        if ["x", "y", "z"].contains(&ch.name) {
            return Err(format!("a channel may not be named `{}`", ch.name));
        }
        columns.push(Column {
            name: ch.name,
            scalar: Scalar::of_kind(ch.kind),
            source: Source::Channel(ch.values),
        });
    }
    Ok(columns)
}

fn type_letter(column: &Column<'_>) -> &'static str {
    match column.scalar {
        Scalar::U32 if column.name == "rgb" => "F",
        Scalar::F32 | Scalar::F64 => "F",
        Scalar::I8 | Scalar::I16 | Scalar::I32 | Scalar::I64 => "I",
        Scalar::U8 | Scalar::U16 | Scalar::U32 | Scalar::U64 => "U",
    }
}

fn column_value(points: &[[f32; 3]], source: Source<'_>, i: usize) -> f64 {
    match source {
        Source::Coord(c) => points.get(i).map_or(0.0, |p| f64::from(p[c])),
        Source::Channel(v) => v.get(i).unwrap_or(0.0),
    }
}

pub(super) fn write_body(
    w: &mut dyn Write,
    cloud: &CloudView<'_>,
    columns: &[Column<'_>],
    encoding: PcdEncoding,
) -> io::Result<()> {
    let n = cloud.points.len();
    let join =
        |f: &dyn Fn(&Column<'_>) -> String| columns.iter().map(f).collect::<Vec<_>>().join(" ");
    let t = cloud.viewpoint.translation.vector;
    let q = cloud.viewpoint.rotation.quaternion();
    write!(
        w,
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\n\
         WIDTH {}\nHEIGHT {}\nVIEWPOINT {} {} {} {} {} {} {}\nPOINTS {n}\nDATA {}\n",
        join(&|c| c.name.to_string()),
        join(&|c| c.scalar.size().to_string()),
        join(&|c| type_letter(c).to_string()),
        join(&|_| "1".to_string()),
        cloud.width,
        cloud.height,
        t.x,
        t.y,
        t.z,
        q.w,
        q.i,
        q.j,
        q.k,
        match encoding {
            PcdEncoding::Ascii => "ascii",
            PcdEncoding::Binary => "binary",
            PcdEncoding::BinaryCompressed => "binary_compressed",
        }
    )?;
    let point_size: usize = columns.iter().map(|c| c.scalar.size()).sum();
    match encoding {
        PcdEncoding::Ascii => {
            for i in 0..n {
                for (k, c) in columns.iter().enumerate() {
                    if k > 0 {
                        w.write_all(b" ")?;
                    }
                    c.scalar
                        .write_text(w, column_value(cloud.points, c.source, i))?;
                }
                w.write_all(b"\n")?;
            }
        }
        PcdEncoding::Binary => {
            // Block by block, through one buffer: the whole cloud's bytes would be fresh
            // memory for the kernel to zero.
            let block = (WRITE_BUFFER_BYTES / point_size.max(1)).max(1);
            let mut buf = vec![0u8; block.min(n) * point_size];
            for start in (0..n).step_by(block) {
                let end = (start + block).min(n);
                let bytes = &mut buf[..(end - start) * point_size];
                let mut offset = 0;
                for c in columns {
                    let source = match c.source {
                        Source::Coord(k) => Source::Coord(k),
                        Source::Channel(values) => Source::Channel(values.slice(start..end)),
                    };
                    fill_column(
                        bytes.get_mut(offset..).unwrap_or(&mut []),
                        point_size,
                        &cloud.points[start..end],
                        &Column { source, ..*c },
                    );
                    offset += c.scalar.size();
                }
                w.write_all(bytes)?;
            }
        }
        PcdEncoding::BinaryCompressed => {
            let total = n
                .checked_mul(point_size)
                .ok_or_else(|| invalid_input("cloud too large"))?;
            let mut buf = vec![0u8; total];
            let mut offset = 0;
            for c in columns {
                let size = c.scalar.size();
                let block = buf.get_mut(offset..offset + n * size).unwrap_or(&mut []);
                fill_column(block, size, cloud.points, c);
                offset += n * size;
            }
            let compressed = lzf::compress(&buf);
            let too_big = || invalid_input("cloud too large for binary_compressed (over 4 GiB)");
            let csize = u32::try_from(compressed.len()).map_err(|_| too_big())?;
            let usize_ = u32::try_from(buf.len()).map_err(|_| too_big())?;
            w.write_all(&csize.to_le_bytes())?;
            w.write_all(&usize_.to_le_bytes())?;
            w.write_all(&compressed)?;
        }
    }
    Ok(())
}

fn fill_column(out: &mut [u8], stride: usize, points: &[[f32; 3]], column: &Column<'_>) {
    match column.source {
        Source::Coord(c) => {
            for (chunk, p) in out.chunks_mut(stride).zip(points) {
                if let Some(dst) = chunk.first_chunk_mut::<4>() {
                    *dst = p[c].to_le_bytes();
                }
            }
        }
        Source::Channel(values) => encode_values(out, stride, values, column.scalar, false),
    }
}

#[cfg(test)]
mod tests {
    use super::super::binary::DECODE_CHUNK;
    use super::super::test_support::{p, same};
    use super::super::{PcdEncoding, read_pcd, write_pcd, write_pcd_view};
    use crate::atomic::WRITE_BUFFER_BYTES;
    use crate::{Channel, ChannelValues, CloudView, FormatError, PointCloud, ScalarKind};
    use hybridmap_geometry::Isometry3;
    use hybridmap_geometry::nalgebra::{Quaternion, Translation3, UnitQuaternion};
    use proptest::prelude::*;

    #[test]
    fn writer_rejects_bad_clouds() -> Result<(), FormatError> {
        let dir = tempfile::tempdir().map_err(|e| FormatError::io(p("tmp"), e))?;
        let path = dir.path().join("w.pcd");
        let mut c = PointCloud::from_points(vec![[0.0; 3]; 2]);
        c.width = 3;
        assert!(write_pcd(&path, &c, PcdEncoding::Binary).is_err());
        let mut c = PointCloud::from_points(vec![[0.0; 3]; 2]);
        c.channels.push(Channel {
            name: "a b".into(),
            kind: ScalarKind::U8,
            values: vec![0.0; 2],
        });
        assert!(write_pcd(&path, &c, PcdEncoding::Binary).is_err());
        let mut c = PointCloud::from_points(vec![[0.0; 3]; 2]);
        c.channels.push(Channel {
            name: "a".into(),
            kind: ScalarKind::U8,
            values: vec![0.0; 1],
        });
        let e = write_pcd(&path, &c, PcdEncoding::Ascii)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("w.pcd") && e.contains("channel `a`"), "{e}");
        assert!(!path.exists());
        let empty = PointCloud::from_points(Vec::new());
        for enc in [
            PcdEncoding::Ascii,
            PcdEncoding::Binary,
            PcdEncoding::BinaryCompressed,
        ] {
            write_pcd(&path, &empty, enc)?;
            assert_eq!(read_pcd(&path)?, empty);
        }
        Ok(())
    }

    use crate::test_strategies::{kind_strategy, owned_cloud, value_for};

    prop_compose! {
        fn cloud_strategy()(
            n in 0usize..60,
            organized in any::<bool>(),
            kinds in proptest::collection::vec(kind_strategy(), 0..6),
            seed in proptest::collection::vec((any::<u64>(), -1e6f64..1e6), 60 * 9),
            nan_point in any::<bool>(),
            t in proptest::array::uniform3(-100.0f64..100.0),
            q in proptest::array::uniform4(-1.0f64..1.0),
        ) -> PointCloud {
            let mut points: Vec<[f32; 3]> = (0..n).map(|i| {
                let s = &seed[i * 9..i * 9 + 3];
                [s[0].1 as f32, (s[1].1 * 1e-3) as f32, f32::from_bits(s[2].0 as u32 & 0x3fff_ffff)]
            }).collect();
            if nan_point && n > 0 {
                points[0] = [f32::NAN; 3];
            }
            let mut cloud = PointCloud::from_points(points);
            if organized && n % 2 == 0 && n > 0 {
                cloud.width = n / 2;
                cloud.height = 2;
            }
            for (k, kind) in kinds.iter().enumerate() {
                let values = (0..n).map(|i| {
                    let (raw, f) = seed[i * 9 + 3 + k];
                    value_for(*kind, raw, f)
                }).collect();
                cloud.channels.push(Channel { name: format!("ch{k}"), kind: *kind, values });
            }
            let quat = Quaternion::new(q[0], q[1], q[2], q[3]);
            if quat.norm() > 1e-3 {
                cloud.viewpoint = Isometry3::from_parts(
                    Translation3::new(t[0], t[1], t[2]),
                    UnitQuaternion::from_quaternion(quat),
                );
            }
            cloud
        }
    }

    #[test]
    fn binary_clouds_of_several_write_blocks_round_trip() -> Result<(), Box<dyn std::error::Error>>
    {
        // Three blocks of the writer and a part of a fourth; decoded in several chunks.
        let n = 3 * WRITE_BUFFER_BYTES / 16 + 123;
        assert!(n > DECODE_CHUNK + 1);
        let points = (0..n)
            .map(|i| [i as f32, -0.5 * i as f32, (i % 7) as f32])
            .collect();
        let mut cloud = PointCloud::from_points(points);
        cloud.set_channel(
            "plane",
            ScalarKind::I32,
            (0..n).map(|i| (i % 61) as f64 - 1.0).collect(),
        );
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("blocks.pcd");
        for encoding in [PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
            write_pcd(&path, &cloud, encoding)?;
            assert!(same(&cloud, &read_pcd(&path)?), "{encoding:?}");
        }
        Ok(())
    }

    #[test]
    fn a_borrowed_view_writes_the_bytes_of_its_cloud() -> Result<(), Box<dyn std::error::Error>> {
        // Integer and byte channels kept in their own types, over several write blocks.
        let n = 2 * WRITE_BUFFER_BYTES / 17 + 5;
        let points: Vec<[f32; 3]> = (0..n)
            .map(|i| [i as f32 * 0.25, -(i as f32), (i % 5) as f32])
            .collect();
        let planes: Vec<i32> = (0..n).map(|i| (i % 13) as i32 - 1).collect();
        let shade: Vec<u8> = (0..n).map(|i| (i * 7 % 256) as u8).collect();
        let view = CloudView::unorganized(&points)
            .with_channel("plane", ScalarKind::I32, ChannelValues::I32(&planes))
            .with_channel("shade", ScalarKind::U8, ChannelValues::U8(&shade));
        let cloud = owned_cloud(&view);
        let dir = tempfile::tempdir()?;
        let (a, b) = (dir.path().join("a.pcd"), dir.path().join("b.pcd"));
        for enc in [
            PcdEncoding::Ascii,
            PcdEncoding::Binary,
            PcdEncoding::BinaryCompressed,
        ] {
            write_pcd(&a, &cloud, enc)?;
            write_pcd_view(&b, &view, enc)?;
            assert_eq!(std::fs::read(&a)?, std::fs::read(&b)?, "{enc:?}");
        }
        // A channel of the wrong length is refused, naming the file, and nothing is written.
        let short = CloudView::unorganized(&points).with_channel(
            "plane",
            ScalarKind::I32,
            ChannelValues::I32(&planes[1..]),
        );
        let bad = dir.path().join("bad.pcd");
        let e = write_pcd_view(&bad, &short, PcdEncoding::Binary).expect_err("refused");
        assert!(
            e.to_string().contains("bad.pcd") && e.to_string().contains("plane"),
            "{e}"
        );
        assert!(!bad.exists());
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn round_trip_all_encodings(cloud in cloud_strategy()) {
            let dir = tempfile::tempdir().map_err(|e| TestCaseError::fail(e.to_string()))?;
            for enc in [PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
                let path = dir.path().join("r.pcd");
                write_pcd(&path, &cloud, enc).map_err(|e| TestCaseError::fail(e.to_string()))?;
                let back = read_pcd(&path).map_err(|e| TestCaseError::fail(e.to_string()))?;
                prop_assert!(same(&cloud, &back), "{:?}: {:?} vs {:?}", enc, cloud, back);
            }
        }
    }
}
