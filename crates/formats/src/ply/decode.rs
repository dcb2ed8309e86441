//! The body of a PLY file: `ascii` rows, or `binary_little_endian`/`binary_big_endian`
//! data.

use super::header::{Element, Header, Property};
use crate::scalar::{Scalar, decode_column};
use crate::{FormatError, PointCloud};
use std::path::Path;

#[derive(Debug, Clone, Copy)]
pub(super) enum Target {
    Coord(usize),
    Channel(usize),
}

fn store(cloud: &mut PointCloud, target: Option<Target>, point: &mut [f32; 3], v: f64) {
    match target {
        Some(Target::Coord(c)) => point[c] = v as f32,
        Some(Target::Channel(k)) => {
            if let Some(ch) = cloud.channels.get_mut(k) {
                ch.values.push(v);
            }
        }
        None => {}
    }
}

pub(super) fn read_ascii(
    body: &[u8],
    header: &Header,
    vertex_index: usize,
    targets: &[Option<Target>],
    name: &Path,
    cloud: &mut PointCloud,
) -> Result<(), FormatError> {
    let mut lines = body.split(|&b| b == b'\n');
    let mut line_no = header.body_line;
    for (ei, element) in header.elements.iter().enumerate() {
        let is_vertex = ei == vertex_index;
        if is_vertex {
            let cap = element.count.min(body.len() / 6 + 1);
            cloud.points.reserve(cap);
            for ch in &mut cloud.channels {
                ch.values.reserve(cap);
            }
        }
        for row in 0..element.count {
            // The next non-blank line.
            let text = loop {
                let Some(raw) = lines.next() else {
                    // No body at all: name `end_header` (a file may end right after it).
                    let end_line = if body.is_empty() {
                        header.body_line
                    } else {
                        line_no
                    };
                    return Err(FormatError::at_line(
                        name,
                        end_line,
                        format!(
                            "file ends after {row} of {} `{}` rows",
                            element.count, element.name
                        ),
                    ));
                };
                line_no += 1;
                let text = String::from_utf8_lossy(raw);
                if !text.trim().is_empty() {
                    break text;
                }
            };
            let err = |m: String| {
                FormatError::at_line(name, line_no, format!("`{}` row {row}: {m}", element.name))
            };
            let mut tokens = text.split_ascii_whitespace();
            let mut point = [0.0f32; 3];
            for (pi, p) in element.properties.iter().enumerate() {
                match p {
                    Property::Scalar {
                        name: pname,
                        scalar,
                    } => {
                        let t = tokens
                            .next()
                            .ok_or_else(|| err(format!("line ends before property `{pname}`")))?;
                        let v = scalar
                            .parse(t)
                            .map_err(|m| err(format!("property `{pname}`: {m}")))?;
                        if is_vertex {
                            store(cloud, targets.get(pi).copied().flatten(), &mut point, v);
                        }
                    }
                    Property::List { count, item } => {
                        let t = tokens
                            .next()
                            .ok_or_else(|| err("line ends before a list count".into()))?;
                        let n = count
                            .parse(t)
                            .map_err(|m| err(format!("list count: {m}")))?;
                        if n < 0.0 {
                            return Err(err(format!("negative list count {n}")));
                        }
                        for k in 0..n as usize {
                            let t = tokens
                                .next()
                                .ok_or_else(|| err(format!("list ends after {k} of {n} items")))?;
                            item.parse(t)
                                .map_err(|m| err(format!("list item {k}: {m}")))?;
                        }
                    }
                }
            }
            if tokens.next().is_some() {
                return Err(err("more values than the element's properties".into()));
            }
            if is_vertex {
                cloud.points.push(point);
            }
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(super) fn read_binary(
    bytes: &[u8],
    body_offset: usize,
    header: &Header,
    vertex_index: usize,
    targets: &[Option<Target>],
    big: bool,
    name: &Path,
    cloud: &mut PointCloud,
) -> Result<(), FormatError> {
    let mut pos = body_offset;
    let truncated = |at: usize, element: &Element, row: usize| {
        FormatError::at_byte(
            name,
            bytes.len() as u64,
            format!(
                "binary data truncated in `{}` row {row} of {} (row starts at byte {at})",
                element.name, element.count
            ),
        )
    };
    for (ei, element) in header.elements.iter().enumerate() {
        let is_vertex = ei == vertex_index;
        if let Some(row_size) = element.fixed_size() {
            let total = element.count.checked_mul(row_size);
            let available = bytes.len().saturating_sub(pos);
            if total.is_none_or(|t| t > available) {
                let complete = available.checked_div(row_size).unwrap_or(0);
                return Err(truncated(pos + complete * row_size, element, complete));
            }
            let total = total.unwrap_or(0);
            let block = bytes.get(pos..pos + total).unwrap_or(&[]);
            if is_vertex {
                let n = element.count;
                cloud.points = vec![[0.0f32; 3]; n];
                for ch in &mut cloud.channels {
                    ch.values = vec![0.0; n];
                }
                let mut offset = 0usize;
                for (pi, p) in element.properties.iter().enumerate() {
                    let Property::Scalar { scalar, .. } = p else {
                        continue;
                    };
                    let column = block.get(offset..).unwrap_or(&[]);
                    match targets.get(pi).copied().flatten() {
                        Some(Target::Coord(c)) => {
                            let points = &mut cloud.points;
                            decode_column(column, row_size, n, *scalar, big, |i, v| {
                                if let Some(p) = points.get_mut(i) {
                                    p[c] = v as f32;
                                }
                            });
                        }
                        Some(Target::Channel(k)) => {
                            if let Some(ch) = cloud.channels.get_mut(k) {
                                let values = &mut ch.values;
                                decode_column(column, row_size, n, *scalar, big, |i, v| {
                                    if let Some(x) = values.get_mut(i) {
                                        *x = v;
                                    }
                                });
                            }
                        }
                        None => {}
                    }
                    offset += scalar.size();
                }
            }
            pos += total;
        } else {
            if is_vertex {
                let cap = element.count.min(bytes.len().saturating_sub(pos) / 4 + 1);
                cloud.points.reserve(cap);
            }
            for row in 0..element.count {
                let row_start = pos;
                let mut point = [0.0f32; 3];
                for (pi, p) in element.properties.iter().enumerate() {
                    match p {
                        Property::Scalar { scalar, .. } => {
                            let v = read_one(bytes, pos, *scalar, big)
                                .ok_or_else(|| truncated(row_start, element, row))?;
                            pos += scalar.size();
                            if is_vertex {
                                store(cloud, targets.get(pi).copied().flatten(), &mut point, v);
                            }
                        }
                        Property::List { count, item } => {
                            let n = read_one(bytes, pos, *count, big)
                                .ok_or_else(|| truncated(row_start, element, row))?;
                            if n < 0.0 {
                                return Err(FormatError::at_byte(
                                    name,
                                    pos as u64,
                                    format!(
                                        "`{}` row {row}: negative list count {n}",
                                        element.name
                                    ),
                                ));
                            }
                            pos += count.size();
                            let skip = (n as usize).checked_mul(item.size());
                            match skip {
                                Some(s) if s <= bytes.len().saturating_sub(pos) => pos += s,
                                _ => return Err(truncated(row_start, element, row)),
                            }
                        }
                    }
                }
                if is_vertex {
                    cloud.points.push(point);
                }
            }
        }
    }
    Ok(())
}

fn read_one(bytes: &[u8], pos: usize, scalar: Scalar, big: bool) -> Option<f64> {
    let slice = bytes.get(pos..pos.checked_add(scalar.size())?)?;
    let mut out = None;
    decode_column(slice, scalar.size(), 1, scalar, big, |_, v| out = Some(v));
    out
}

#[cfg(test)]
mod tests {
    use super::super::parse_ply;
    use super::super::test_support::{ASCII, binary, err_text, p};
    use crate::{FormatError, ScalarKind};

    #[test]
    fn ascii_with_faces_first() -> Result<(), FormatError> {
        let c = parse_ply(ASCII.as_bytes(), p("m.ply"))?;
        assert_eq!(c.len(), 3);
        assert_eq!((c.width, c.height), (3, 1));
        assert_eq!(c.points[1], [1.5, 2.0, 3.0]);
        assert!(c.points[2][0].is_nan());
        let names: Vec<&str> = c.channels.iter().map(|ch| ch.name.as_str()).collect();
        assert_eq!(names, ["red", "green", "blue", "label"]);
        assert_eq!(c.channel("red").map(|ch| ch.kind), Some(ScalarKind::U8));
        assert_eq!(
            c.channel("label").map(|ch| ch.values.clone()),
            Some(vec![-3.0, 7.0, 0.0])
        );
        Ok(())
    }

    #[test]
    fn binary_both_endians_with_lists_before_vertices() -> Result<(), FormatError> {
        for big in [false, true] {
            for faces in [false, true] {
                let c = parse_ply(&binary(big, faces), p("b.ply"))?;
                assert_eq!(
                    c.points,
                    vec![[0.0, 2.5, -1.0], [1.0, 2.5, -1.0]],
                    "big={big} faces={faces}"
                );
                assert_eq!(c.channels[0].values, vec![1000.0, 1001.0]);
                assert_eq!(c.channels[0].kind, ScalarKind::U16);
            }
        }
        Ok(())
    }

    #[test]
    fn binary_truncation_reports_byte_offset() {
        for faces in [false, true] {
            let full = binary(false, faces);
            for cut in [full.len() - 1, full.len() - 20, full.len() - 29] {
                let e = err_text(parse_ply(&full[..cut], p("t.ply")));
                assert!(
                    e.starts_with(&format!("t.ply byte {cut}:")) && e.contains("truncated"),
                    "{e}"
                );
            }
        }
        // vertex list properties are skipped in binary too
        let mut v = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty list uchar float n\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
        v.push(1);
        v.extend_from_slice(&9.0f32.to_le_bytes());
        for x in [1.0f32, 2.0, 3.0] {
            v.extend_from_slice(&x.to_le_bytes());
        }
        assert_eq!(
            parse_ply(&v, p("l.ply")).ok().map(|c| c.points),
            Some(vec![[1.0, 2.0, 3.0]])
        );
        v.truncate(v.len() - 2);
        assert!(err_text(parse_ply(&v, p("l.ply"))).contains("truncated"));
        // a huge count does not allocate
        let v = b"ply\nformat binary_little_endian 1.0\nelement vertex 99999999999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        assert!(err_text(parse_ply(v, p("h.ply"))).contains("truncated"));
    }
}
