//! The `ascii` data of a PCD file: one point a line.

use super::header::{Header, is_colour};
use super::layout::{Layout, Target};
use crate::scalar::Scalar;
use crate::{FormatError, PointCloud};
use std::borrow::Cow;
use std::path::Path;

pub(super) fn read_ascii(
    data: &[u8],
    header: &Header,
    layout: &Layout,
    name: &Path,
    cloud: &mut PointCloud,
) -> Result<(), FormatError> {
    let n = header.points;
    let per_point = layout.slots.len();
    // Never trust the header's count for allocation: a point needs at least 2 bytes a value.
    let cap = n.min(data.len() / (2 * per_point).max(1) + 1);
    cloud.points = Vec::with_capacity(cap);
    for ch in &mut cloud.channels {
        ch.values = Vec::with_capacity(cap);
    }
    // Float-packed colours are written by PCL as the integer of their bits.
    let colour_slots: Vec<bool> = layout
        .slots
        .iter()
        .map(|slot| match slot.target {
            Target::Channel(k) => {
                slot.scalar == Scalar::U32
                    && layout.channel_names.get(k).is_some_and(|c| is_colour(c))
            }
            _ => false,
        })
        .collect();
    let mut line_no = header.data_line;
    let mut read = 0usize;
    for raw in data.split(|&b| b == b'\n') {
        line_no += 1;
        let text: Cow<'_, str> = String::from_utf8_lossy(raw);
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        if read == n {
            return Err(FormatError::at_line(
                name,
                line_no,
                format!("more data rows than the header's {n} points"),
            ));
        }
        let mut point = [0.0f32; 3];
        for (index, ((slot, &colour), token)) in layout
            .slots
            .iter()
            .zip(&colour_slots)
            .zip(text.split_ascii_whitespace())
            .enumerate()
        {
            let value = if colour {
                parse_colour(token)
            } else {
                slot.scalar.parse(token)
            }
            .map_err(|m| {
                FormatError::at_line(
                    name,
                    line_no,
                    format!("value {} of point {read}: {m}", index + 1),
                )
            })?;
            match slot.target {
                Target::Coord(c) => point[c] = value as f32,
                Target::Channel(k) => {
                    if let Some(ch) = cloud.channels.get_mut(k) {
                        ch.values.push(value);
                    }
                }
                Target::Skip => {}
            }
        }
        let total = text.split_ascii_whitespace().count();
        if total != per_point {
            return Err(FormatError::at_line(
                name,
                line_no,
                format!("point {read}: expected {per_point} values, found {total}"),
            ));
        }
        cloud.points.push(point);
        read += 1;
    }
    if read != n {
        // No data at all: name the `DATA` line (a file may end without a newline after it).
        let end_line = if data.is_empty() {
            header.data_line
        } else {
            line_no
        };
        return Err(FormatError::at_line(
            name,
            end_line,
            format!("data ends after {read} of the header's {n} points"),
        ));
    }
    Ok(())
}

/// A colour token: PCL writes float-packed `rgb` as the integer of its bits; older files
/// write the float itself.
fn parse_colour(token: &str) -> Result<f64, String> {
    if let Ok(u) = token.parse::<u32>() {
        return Ok(f64::from(u));
    }
    token
        .parse::<f32>()
        .map(|f| f64::from(f.to_bits()))
        .map_err(|_| format!("`{token}` is not a colour value"))
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{ASCII, binary_file, err_text, p};
    use super::super::{PcdEncoding, parse_pcd, read_pcd, write_pcd};
    use crate::{FormatError, Location, ScalarKind};
    use hybridmap_geometry::nalgebra::Vector3;

    #[test]
    fn ascii_with_channels_and_viewpoint() -> Result<(), FormatError> {
        let c = parse_pcd(ASCII.as_bytes(), p("a.pcd"))?;
        assert_eq!(c.len(), 3);
        assert_eq!((c.width, c.height), (3, 1));
        assert_eq!(c.points[0], [1.0, 2.0, 3.0]);
        assert!(c.points[1][0].is_nan());
        assert_eq!(c.points[2], [-1.5, 0.0, 1000.0]);
        assert_eq!(c.channels.len(), 2);
        assert_eq!(
            c.channel("normal_x").map(|ch| ch.kind),
            Some(ScalarKind::F32)
        );
        assert_eq!(
            c.channel("label").map(|ch| ch.values.clone()),
            Some(vec![7.0, 0.0, 65535.0])
        );
        assert_eq!(c.channel("label").map(|ch| ch.kind), Some(ScalarKind::U16));
        assert_eq!(c.viewpoint.translation.vector, Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(c.points_in_parent()[0], [2.0, 4.0, 6.0]);
        Ok(())
    }

    #[test]
    fn ascii_errors_name_the_line() {
        let bad = ASCII.replace("-0.25", "oops");
        let e = err_text(parse_pcd(bad.as_bytes(), p("a.pcd")));
        assert!(e.starts_with("a.pcd line 14:") && e.contains("oops"), "{e}");
        let short = ASCII.replace("1 2 3 0.5 7", "1 2 3 0.5");
        let e = err_text(parse_pcd(short.as_bytes(), p("a.pcd")));
        assert!(
            e.contains("line 12") && e.contains("expected 5 values, found 4"),
            "{e}"
        );
        let long = ASCII.replace("1 2 3 0.5 7", "1 2 3 0.5 7 8");
        assert!(err_text(parse_pcd(long.as_bytes(), p("a.pcd"))).contains("line 12"));
        let few = ASCII.replace("-1.5 0 1e3 -0.25 65535\n", "");
        let e = err_text(parse_pcd(few.as_bytes(), p("a.pcd")));
        assert!(e.contains("after 2 of the header's 3 points"), "{e}");
        let many = format!("{ASCII}1 1 1 1 1\n");
        assert!(err_text(parse_pcd(many.as_bytes(), p("a.pcd"))).contains("line 15"));
        let range = ASCII.replace("65535", "65536");
        assert!(err_text(parse_pcd(range.as_bytes(), p("a.pcd"))).contains("out of range"));
    }

    #[test]
    fn ascii_tolerates_non_utf8_and_blank_lines() -> Result<(), FormatError> {
        let mut bytes =
            b"# .PCD v0.7 \xff\xfe caf\xe9\nVERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n\
            WIDTH 2\nPOINTS 2\nDATA ascii\r\n1 2 3\r\n\n"
                .to_vec();
        bytes.extend_from_slice(b"# comment \xff\n4 5 6");
        let c = parse_pcd(&bytes, p("x.pcd"))?;
        assert_eq!(c.points, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        // A stray byte in a number is an error, not a crash.
        let bad = b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 \xff 3\n";
        assert!(err_text(parse_pcd(bad, p("x.pcd"))).contains("line 6"));
        Ok(())
    }

    #[test]
    fn float_packed_rgb_keeps_bits() -> Result<(), FormatError> {
        let header = "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\n";
        let bits = 0xFF80_4020u32; // a NaN pattern as a float
        let mut body = Vec::new();
        for v in [1.0f32, 2.0, 3.0] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        body.extend_from_slice(&bits.to_le_bytes());
        let c = parse_pcd(&binary_file(header, 1, &body, "binary"), p("c.pcd"))?;
        let rgb = c
            .channel("rgb")
            .ok_or_else(|| FormatError::invalid(p("c"), Location::None, "no rgb"))?;
        assert_eq!(rgb.kind, ScalarKind::U32);
        assert_eq!(rgb.values, vec![f64::from(bits)]);
        // ASCII: PCL writes the bits as an integer; old files write the float.
        let text = format!("{header}WIDTH 2\nDATA ascii\n0 0 0 {bits}\n0 0 0 4.2108e+06\n");
        let c = parse_pcd(text.as_bytes(), p("c.pcd"))?;
        let v = &c.channels[0].values;
        assert_eq!(v[0], f64::from(bits));
        assert_eq!(v[1], f64::from(4.2108e+06f32.to_bits()));
        // Written back as F 4 with the same bits.
        let dir = tempfile::tempdir().map_err(|e| FormatError::io(p("tmp"), e))?;
        for enc in [
            PcdEncoding::Ascii,
            PcdEncoding::Binary,
            PcdEncoding::BinaryCompressed,
        ] {
            let path = dir.path().join("rgb.pcd");
            write_pcd(&path, &c, enc)?;
            let text = std::fs::read(&path).map_err(|e| FormatError::io(&path, e))?;
            assert!(String::from_utf8_lossy(&text).contains("TYPE F F F F\n"));
            assert_eq!(read_pcd(&path)?, c);
        }
        Ok(())
    }
}
