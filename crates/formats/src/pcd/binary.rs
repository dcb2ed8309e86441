//! The `binary` (point by point) and `binary_compressed` (LZF, field by field) data of a
//! PCD file.

use super::header::Header;
use super::layout::{Layout, Target};
use crate::scalar::{Scalar, decode_column};
use crate::{FormatError, PointCloud, lzf};
use rayon::prelude::*;
use std::path::Path;

/// Decodes the `binary` data of a file: `bytes` is the whole file, `data` what follows its
/// header.
pub(super) fn read_binary(
    bytes: &[u8],
    data: &[u8],
    header: &Header,
    layout: &Layout,
    name: &Path,
    cloud: &mut PointCloud,
) -> Result<(), FormatError> {
    let n = header.points;
    let need = n.checked_mul(layout.point_size).ok_or_else(|| {
        FormatError::at_line(name, header.points_line, "the point count is too large")
    })?;
    if data.len() < need {
        return Err(FormatError::at_byte(
            name,
            bytes.len() as u64,
            format!(
                "binary data truncated: {n} points of {} bytes need {need} bytes after \
                 the header (from byte {}), found {}",
                layout.point_size,
                header.data_offset,
                data.len()
            ),
        ));
    }
    decode_binary(&data[..need], n, layout, false, cloud);
    Ok(())
}

/// Decodes the `binary_compressed` data of a file: `bytes` is the whole file, `data` what
/// follows its header.
pub(super) fn read_binary_compressed(
    bytes: &[u8],
    data: &[u8],
    header: &Header,
    layout: &Layout,
    name: &Path,
    cloud: &mut PointCloud,
) -> Result<(), FormatError> {
    let n = header.points;
    let base = header.data_offset as u64;
    let (Some(csize), Some(usize_)) = (read_u32(data, 0), read_u32(data, 4)) else {
        return Err(FormatError::at_byte(
            name,
            bytes.len() as u64,
            "binary_compressed data truncated: the 8-byte size header is missing",
        ));
    };
    let (csize, usize_) = (csize as usize, usize_ as usize);
    let need = n.checked_mul(layout.point_size);
    if need != Some(usize_) {
        return Err(FormatError::at_byte(
            name,
            base + 4,
            format!(
                "binary_compressed: uncompressed size {usize_} does not match {n} points \
                 of {} bytes",
                layout.point_size
            ),
        ));
    }
    let compressed = data.get(8..8 + csize).ok_or_else(|| {
        FormatError::at_byte(
            name,
            bytes.len() as u64,
            format!(
                "binary_compressed data truncated: {csize} compressed bytes announced \
                 at byte {base}, only {} present",
                data.len().saturating_sub(8)
            ),
        )
    })?;
    let raw = if usize_ == 0 && csize == 0 {
        Vec::new()
    } else {
        lzf::decompress(compressed, usize_).map_err(|e| {
            FormatError::at_byte(name, base + 8 + e.offset(csize) as u64, e.to_string())
        })?
    };
    decode_binary(&raw, n, layout, true, cloud);
    Ok(())
}

fn read_u32(data: &[u8], at: usize) -> Option<u32> {
    data.get(at..at + 4)?
        .first_chunk::<4>()
        .map(|b| u32::from_le_bytes(*b))
}

/// Points decoded by one task of [`decode_binary`].
pub(super) const DECODE_CHUNK: usize = 1 << 15;

/// Decodes `n` points from binary data: point-interleaved, or field-major (`field_major`).
/// The caller checked `data.len() >= n * point_size`. Each field is decoded in chunks of
/// [`DECODE_CHUNK`] points in parallel.
fn decode_binary(
    data: &[u8],
    n: usize,
    layout: &Layout,
    field_major: bool,
    cloud: &mut PointCloud,
) {
    cloud.points = vec![[0.0f32; 3]; n];
    for ch in &mut cloud.channels {
        ch.values = vec![0.0; n];
    }
    for slot in &layout.slots {
        let (start, stride) = if field_major {
            (
                n * slot.field_offset + slot.element * slot.scalar.size(),
                slot.field_size,
            )
        } else {
            (slot.point_offset, layout.point_size)
        };
        // The bytes of chunk `k`'s first value of this field.
        let column = |k: usize| data.get(start + k * DECODE_CHUNK * stride..).unwrap_or(&[]);
        match slot.target {
            Target::Coord(c) => {
                cloud
                    .points
                    .par_chunks_mut(DECODE_CHUNK)
                    .enumerate()
                    .for_each(|(k, points)| {
                        let column = column(k);
                        if slot.scalar == Scalar::F32 {
                            // Fast path for the common layout: f32 coordinates.
                            for (p, chunk) in points.iter_mut().zip(column.chunks(stride)) {
                                if let Some(b) = chunk.first_chunk::<4>() {
                                    p[c] = f32::from_le_bytes(*b);
                                }
                            }
                        } else {
                            let count = points.len();
                            decode_column(column, stride, count, slot.scalar, false, |i, v| {
                                if let Some(p) = points.get_mut(i) {
                                    p[c] = v as f32;
                                }
                            });
                        }
                    });
            }
            Target::Channel(k) => {
                if let Some(ch) = cloud.channels.get_mut(k) {
                    ch.values
                        .par_chunks_mut(DECODE_CHUNK)
                        .enumerate()
                        .for_each(|(k, values)| {
                            let count = values.len();
                            decode_column(column(k), stride, count, slot.scalar, false, |i, v| {
                                if let Some(x) = values.get_mut(i) {
                                    *x = v;
                                }
                            });
                        });
                }
            }
            Target::Skip => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{binary_file, err_text, p, same};
    use super::super::{PcdEncoding, parse_pcd, read_pcd, write_pcd};
    use crate::{FormatError, ScalarKind, lzf};
    use proptest::prelude::*;

    #[test]
    fn binary_any_layout_with_padding_and_counts() -> Result<(), FormatError> {
        // fields: label U1, _ padding 3 bytes, z F8, x I2, y U4, h F4 count 2
        let header =
            "FIELDS label _ z x y h\nSIZE 1 1 8 2 4 4\nTYPE U U F I U F\nCOUNT 1 3 1 1 1 2\n";
        let mut body = Vec::new();
        for i in 0..3u8 {
            body.push(i + 10);
            body.extend_from_slice(&[0xAA; 3]);
            body.extend_from_slice(&(f64::from(i) * 0.5).to_le_bytes());
            body.extend_from_slice(&(-i16::from(i)).to_le_bytes());
            body.extend_from_slice(&u32::from(i).to_le_bytes());
            body.extend_from_slice(&1.5f32.to_le_bytes());
            body.extend_from_slice(&f32::from(i).to_le_bytes());
        }
        body.extend_from_slice(&[0; 100]); // PCL pads binary files
        let c = parse_pcd(&binary_file(header, 3, &body, "binary"), p("b.pcd"))?;
        assert_eq!(
            c.points,
            vec![[0.0, 0.0, 0.0], [-1.0, 1.0, 0.5], [-2.0, 2.0, 1.0]]
        );
        let names: Vec<&str> = c.channels.iter().map(|ch| ch.name.as_str()).collect();
        assert_eq!(names, ["label", "h_0", "h_1"]);
        assert_eq!(c.channels[0].values, vec![10.0, 11.0, 12.0]);
        assert_eq!(c.channels[2].values, vec![0.0, 1.0, 2.0]);
        assert_eq!(c.channels[2].kind, ScalarKind::F32);
        // Truncated: error with a byte offset.
        let file = binary_file(header, 3, &body[..50], "binary");
        let e = err_text(parse_pcd(&file, p("b.pcd")));
        assert!(
            e.contains(&format!("b.pcd byte {}", file.len())) && e.contains("truncated"),
            "{e}"
        );
        Ok(())
    }

    #[test]
    fn compressed_errors() -> Result<(), FormatError> {
        let header = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
        let raw: Vec<u8> = (0..24u8).collect();
        let comp = lzf::compress(&raw);
        let mut body = (comp.len() as u32).to_le_bytes().to_vec();
        body.extend_from_slice(&24u32.to_le_bytes());
        body.extend_from_slice(&comp);
        let good = binary_file(header, 2, &body, "binary_compressed");
        let c = parse_pcd(&good, p("z.pcd"))?;
        // field-major: x block = bytes 0..8
        assert_eq!(c.points[0][0], f32::from_le_bytes([0, 1, 2, 3]));
        assert_eq!(c.points[1][0], f32::from_le_bytes([4, 5, 6, 7]));
        assert_eq!(c.points[0][1], f32::from_le_bytes([8, 9, 10, 11]));
        // wrong uncompressed size
        let mut bad = body.clone();
        bad[4] = 25;
        let e = err_text(parse_pcd(
            &binary_file(header, 2, &bad, "binary_compressed"),
            p("z.pcd"),
        ));
        assert!(e.contains("uncompressed size 25"), "{e}");
        // truncated compressed data
        let e = err_text(parse_pcd(&good[..good.len() - 3], p("z.pcd")));
        assert!(e.contains("truncated") && e.contains("byte"), "{e}");
        // missing size header
        let e = err_text(parse_pcd(
            &binary_file(header, 2, &body[..5], "binary_compressed"),
            p("z.pcd"),
        ));
        assert!(e.contains("size header"), "{e}");
        // corrupt LZF: a back reference before the start
        let mut bad = body.clone();
        bad[8] = 0x20;
        let e = err_text(parse_pcd(
            &binary_file(header, 2, &bad, "binary_compressed"),
            p("z.pcd"),
        ));
        assert!(e.contains("corrupt LZF"), "{e}");
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_layout_binary_decodes_like_ascii(
            spec in proptest::collection::vec((0usize..10, 1usize..3), 0..5),
            xyz_order in 0usize..6,
            n in 1usize..20,
            bytes in proptest::collection::vec(any::<u8>(), 20 * 200),
        ) {
            // Build a random header with x y z (F 4) at random places between other fields,
            // fill a binary body with random (finite) values and check every value decodes.
            const TYPES: [(&str, usize); 10] = [("I",1),("U",1),("I",2),("U",2),("I",4),("U",4),("F",4),("F",8),("I",8),("U",8)];
            let mut fields: Vec<(String, &str, usize, usize)> = spec.iter().enumerate()
                .map(|(i, (t, c))| (format!("f{i}"), TYPES[*t].0, TYPES[*t].1, *c)).collect();
            let orders = [[0,1,2],[0,2,1],[1,0,2],[1,2,0],[2,0,1],[2,1,0]];
            for (k, &axis) in orders[xyz_order].iter().enumerate() {
                let at = (k * 7 + n) % (fields.len() + 1);
                fields.insert(at, (["x","y","z"][axis].to_string(), "F", 4, 1));
            }
            let point_size: usize = fields.iter().map(|f| f.2 * f.3).sum();
            let mut body = bytes[..n * point_size].to_vec();
            // make floats finite so comparisons are simple
            let mut off = 0;
            for _ in 0..n {
                for f in &fields {
                    for _ in 0..f.3 {
                        if f.1 == "F" { body[off + f.2 - 1] &= 0x3f; }
                        off += f.2;
                    }
                }
            }
            let header = format!(
                "FIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\n",
                fields.iter().map(|f| f.0.clone()).collect::<Vec<_>>().join(" "),
                fields.iter().map(|f| f.2.to_string()).collect::<Vec<_>>().join(" "),
                fields.iter().map(|f| f.1).collect::<Vec<_>>().join(" "),
                fields.iter().map(|f| f.3.to_string()).collect::<Vec<_>>().join(" "),
            );
            let file = binary_file(&header, n, &body, "binary");
            let c = parse_pcd(&file, p("r.pcd")).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let expected_channels: usize = fields.iter().filter(|f| f.0.starts_with('f')).map(|f| f.3).sum();
            prop_assert_eq!(c.channels.len(), expected_channels);
            // Check x against the raw bytes.
            let mut xoff = 0;
            for f in &fields { if f.0 == "x" { break; } xoff += f.2 * f.3; }
            for i in 0..n {
                let b = &body[i * point_size + xoff..i * point_size + xoff + 4];
                prop_assert_eq!(c.points[i][0].to_bits(), u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
            }
            // The same cloud survives being written and read in every encoding.
            let dir = tempfile::tempdir().map_err(|e| TestCaseError::fail(e.to_string()))?;
            for enc in [PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
                let path = dir.path().join("r.pcd");
                write_pcd(&path, &c, enc).map_err(|e| TestCaseError::fail(e.to_string()))?;
                let back = read_pcd(&path).map_err(|e| TestCaseError::fail(e.to_string()))?;
                prop_assert!(same(&c, &back), "{:?}", enc);
            }
        }
    }
}
