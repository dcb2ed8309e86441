//! Stanford PLY files (`ascii 1.0`, `binary_little_endian 1.0`, `binary_big_endian 1.0`).
//!
//! # Reading
//!
//! The `vertex` element becomes the cloud: its `x`, `y` and `z` properties (required, any
//! scalar type) the points, every other scalar property a [`Channel`] of the matching
//! [`ScalarKind`](crate::ScalarKind) (so `red`/`green`/`blue` of type `uchar` become `U8` channels). List
//! properties of the vertex element and every other element (e.g. `face` with
//! `property list uchar int vertex_indices`) are parsed past and ignored, wherever they
//! come. Types: `char uchar short ushort int uint float double` and their aliases
//! `int8 uint8 int16 uint16 int32 uint32 float32 float64`. `comment` and `obj_info` lines
//! are ignored, except the `comment hybridmap viewpoint tx ty tz qw qx qy qz` line this
//! module's writer adds for a non-identity viewpoint. PLY has no organization: the cloud
//! read has `width = points`, `height = 1`.
//!
//! # Writing
//!
//! [`write_ply`] writes one `vertex` element: `x y z` as `float`, then each channel as a
//! property of its kind (a coloured cloud is simply one with `U8` channels `red`, `green`,
//! `blue`).

use crate::atomic::{WRITE_BUFFER_BYTES, write_atomically};
use crate::scalar::{Scalar, decode_column, encode_column, encode_values};
use crate::{Channel, CloudView, FormatError, Location, PointCloud};
use hybridmap_geometry::Isometry3;
use hybridmap_geometry::nalgebra::{Quaternion, Translation3, UnitQuaternion};
use std::io::{self, Write};
use std::path::Path;

/// How the body of a PLY file is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlyEncoding {
    /// `format ascii 1.0`
    Ascii,
    /// `format binary_little_endian 1.0`
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`
    BinaryBigEndian,
}

/// Reads a PLY file (see the [module documentation](self)).
pub fn read_ply(path: &Path) -> Result<PointCloud, FormatError> {
    let bytes = crate::whole_file::read_whole(path).map_err(|e| FormatError::io(path, e))?;
    parse_ply(&bytes, path)
}

#[derive(Debug, Clone)]
enum Property {
    Scalar { name: String, scalar: Scalar },
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    line: usize,
    properties: Vec<Property>,
}

impl Element {
    /// Bytes per row if the element has no list property.
    fn fixed_size(&self) -> Option<usize> {
        self.properties.iter().try_fold(0usize, |acc, p| match p {
            Property::Scalar { scalar, .. } => Some(acc + scalar.size()),
            Property::List { .. } => None,
        })
    }
}

#[derive(Debug, Clone, Copy)]
enum Target {
    Coord(usize),
    Channel(usize),
}

fn scalar_type(name: &str) -> Option<Scalar> {
    Some(match name {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return None,
    })
}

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

struct Header {
    encoding: PlyEncoding,
    elements: Vec<Element>,
    viewpoint: Isometry3,
    body_offset: usize,
    body_line: usize,
}

fn parse_header(bytes: &[u8], name: &Path) -> Result<Header, FormatError> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut viewpoint = Isometry3::identity();
    loop {
        if pos >= bytes.len() {
            return Err(FormatError::at_line(
                name,
                line_no.max(1),
                "header ends without `end_header`",
            ));
        }
        line_no += 1;
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let text = String::from_utf8_lossy(&bytes[pos..end]);
        pos = (end + 1).min(bytes.len());
        let err = |m: String| FormatError::at_line(name, line_no, m);
        let tokens: Vec<&str> = text.split_ascii_whitespace().collect();
        if line_no == 1 {
            if tokens != ["ply"] {
                return Err(err("not a PLY file: the first line is not `ply`".into()));
            }
            continue;
        }
        match tokens.as_slice() {
            [] => {}
            ["end_header"] => {
                let encoding = encoding.ok_or_else(|| err("header has no `format` line".into()))?;
                return Ok(Header {
                    encoding,
                    elements,
                    viewpoint,
                    body_offset: pos,
                    body_line: line_no,
                });
            }
            ["comment", "hybridmap", "viewpoint", values @ ..] => {
                viewpoint = parse_viewpoint(values).map_err(err)?;
            }
            ["comment" | "obj_info", ..] => {}
            ["format", kind, _version] => {
                if encoding.is_some() {
                    return Err(err("duplicate `format` line".into()));
                }
                encoding = Some(match *kind {
                    "ascii" => PlyEncoding::Ascii,
                    "binary_little_endian" => PlyEncoding::BinaryLittleEndian,
                    "binary_big_endian" => PlyEncoding::BinaryBigEndian,
                    other => return Err(err(format!("unknown format `{other}`"))),
                });
            }
            ["element", element, count] => {
                let count = count.parse::<usize>().map_err(|_| {
                    err(format!(
                        "element `{element}`: count `{count}` is not a non-negative integer"
                    ))
                })?;
                if *element == "vertex" && elements.iter().any(|e| e.name == "vertex") {
                    return Err(err("a second `vertex` element".into()));
                }
                elements.push(Element {
                    name: element.to_string(),
                    count,
                    line: line_no,
                    properties: Vec::new(),
                });
            }
            ["property", "list", count_type, item_type, prop] => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| err("property before any element".into()))?;
                let count = scalar_type(count_type)
                    .filter(|s| !matches!(s, Scalar::F32 | Scalar::F64))
                    .ok_or_else(|| {
                        err(format!(
                            "property list `{prop}`: bad count type `{count_type}`"
                        ))
                    })?;
                let item = scalar_type(item_type).ok_or_else(|| {
                    err(format!(
                        "property list `{prop}`: unknown type `{item_type}`"
                    ))
                })?;
                element.properties.push(Property::List { count, item });
            }
            ["property", ty, prop] => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| err("property before any element".into()))?;
                let scalar = scalar_type(ty)
                    .ok_or_else(|| err(format!("property `{prop}`: unknown type `{ty}`")))?;
                element.properties.push(Property::Scalar {
                    name: prop.to_string(),
                    scalar,
                });
            }
            _ => {
                let shown: String = text.trim().chars().take(40).collect();
                return Err(err(format!("unexpected header line `{shown}`")));
            }
        }
    }
}

fn parse_viewpoint(values: &[&str]) -> Result<Isometry3, String> {
    let v: Vec<f64> = values
        .iter()
        .map(|t| t.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<_>>()
        .filter(|v: &Vec<f64>| v.len() == 7)
        .ok_or("hybridmap viewpoint comment: expected 7 finite numbers (tx ty tz qw qx qy qz)")?;
    let q = Quaternion::new(v[3], v[4], v[5], v[6]);
    if !(q.norm().is_finite() && q.norm() > 1e-12) {
        return Err("hybridmap viewpoint comment: the quaternion is zero".into());
    }
    Ok(Isometry3::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// Parses the bytes of a PLY file; `name` is used in error messages.
pub fn parse_ply(bytes: &[u8], name: &Path) -> Result<PointCloud, FormatError> {
    let header = parse_header(bytes, name)?;
    let end_line = header.body_line;
    let vertex_index = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| {
            FormatError::at_line(name, end_line, "the header has no `vertex` element")
        })?;
    let vertex = &header.elements[vertex_index];
    // Where each vertex property goes.
    let mut targets: Vec<Option<Target>> = Vec::new();
    let mut channels: Vec<Channel> = Vec::new();
    let mut coords = [false; 3];
    for p in &vertex.properties {
        targets.push(match p {
            Property::Scalar {
                name: pname,
                scalar,
            } => match ["x", "y", "z"].iter().position(|c| c == pname) {
                Some(c) if coords[c] => {
                    return Err(FormatError::at_line(
                        name,
                        vertex.line,
                        format!("element vertex has two `{pname}` properties"),
                    ));
                }
                Some(c) => {
                    coords[c] = true;
                    Some(Target::Coord(c))
                }
                None => {
                    channels.push(Channel {
                        name: pname.clone(),
                        kind: scalar.kind(),
                        values: Vec::new(),
                    });
                    Some(Target::Channel(channels.len() - 1))
                }
            },
            Property::List { .. } => None,
        });
    }
    if let Some(c) = coords.iter().position(|c| !c) {
        return Err(FormatError::at_line(
            name,
            vertex.line,
            format!("element vertex has no `{}` property", ["x", "y", "z"][c]),
        ));
    }
    let mut cloud = PointCloud {
        points: Vec::new(),
        channels,
        width: 0,
        height: 1,
        viewpoint: header.viewpoint,
    };
    let body = bytes.get(header.body_offset..).unwrap_or(&[]);
    match header.encoding {
        PlyEncoding::Ascii => read_ascii(body, &header, vertex_index, &targets, name, &mut cloud)?,
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
            let big = header.encoding == PlyEncoding::BinaryBigEndian;
            read_binary(
                bytes,
                header.body_offset,
                &header,
                vertex_index,
                &targets,
                big,
                name,
                &mut cloud,
            )?
        }
    }
    cloud.width = cloud.points.len();
    Ok(cloud)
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

fn read_ascii(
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
                    return Err(FormatError::at_line(
                        name,
                        line_no,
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
fn read_binary(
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

/// Writes a PLY file atomically (see the [module documentation](self)).
pub fn write_ply(
    path: &Path,
    cloud: &PointCloud,
    encoding: PlyEncoding,
) -> Result<(), FormatError> {
    write_ply_view(path, &cloud.view(), encoding)
}

/// [`write_ply`] of a borrowed cloud.
pub fn write_ply_view(
    path: &Path,
    cloud: &CloudView<'_>,
    encoding: PlyEncoding,
) -> Result<(), FormatError> {
    let n = cloud.points.len();
    for ch in &cloud.channels {
        let problem = if ch.values.len() != n {
            Some(format!(
                "channel `{}` has {} values for {n} points",
                ch.name,
                ch.values.len()
            ))
        } else if ch.name.is_empty() || ch.name.chars().any(|c| c.is_whitespace() || c.is_control())
        {
            Some(format!(
                "channel name `{}` cannot be written to PLY",
                ch.name
            ))
        } else if ["x", "y", "z"].contains(&ch.name) {
            Some(format!("a channel may not be named `{}`", ch.name))
        } else {
            None
        };
        if let Some(m) = problem {
            return Err(FormatError::invalid(path, Location::None, m));
        }
    }
    write_atomically(path, |w| write_body(w, cloud, encoding))
}

fn write_body(w: &mut dyn Write, cloud: &CloudView<'_>, encoding: PlyEncoding) -> io::Result<()> {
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
    use super::*;
    use crate::ScalarKind;
    use proptest::prelude::*;

    fn p(s: &str) -> &Path {
        Path::new(s)
    }

    fn err_text(r: Result<PointCloud, FormatError>) -> String {
        match r {
            Ok(c) => panic!("expected an error, got {} points", c.len()),
            Err(e) => e.to_string(),
        }
    }

    const ASCII: &str = "ply\nformat ascii 1.0\ncomment made by hand\nobj_info nothing\n\
        element face 2\nproperty list uchar int vertex_indices\n\
        element vertex 3\nproperty double x\nproperty float y\nproperty float z\n\
        property uchar red\nproperty uint8 green\nproperty uchar blue\nproperty int16 label\n\
        element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n\
        3 0 1 2\n4 0 1 2 0\n\
        0 0 0 255 0 0 -3\n1.5 2 3 0 255 0 7\nnan 1 1 0 0 255 0\n\
        0 1\n";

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
    fn ascii_errors() {
        let cases: Vec<(String, &str)> = vec![
            (
                ASCII.replace("1.5 2 3", "1.5 two 3"),
                "m.ply line 22: `vertex` row 1: property `y`: `two` is not a number",
            ),
            (
                ASCII.replace("1.5 2 3 0 255 0 7", "1.5 2 3 0 255 0"),
                "line 22: `vertex` row 1: line ends before property `label`",
            ),
            (
                ASCII.replace("1.5 2 3 0 255 0 7", "1.5 2 3 0 256 0 7"),
                "out of range",
            ),
            (
                ASCII.replace("4 0 1 2 0", "4 0 1 2"),
                "line 20: `face` row 1: list ends after 3 of 4 items",
            ),
            (ASCII.replace("4 0 1 2 0", "4 0 1 2 0 9"), "more values"),
            (
                ASCII.replace("0 1\n", ""),
                "file ends after 0 of 1 `edge` rows",
            ),
            (ASCII.replace("ply\n", "plx\n"), "line 1: not a PLY file"),
            (ASCII.replace("format ascii 1.0\n", ""), "no `format` line"),
            (
                ASCII.replace("ascii 1.0", "binary_middle_endian 1.0"),
                "line 2: unknown format",
            ),
            (
                ASCII.replace("element face 2", "element face two"),
                "line 5: element `face`: count `two`",
            ),
            (
                ASCII.replace("property float z", "property float w"),
                "line 7: element vertex has no `z` property",
            ),
            (
                ASCII.replace("property float z", "property float x"),
                "two `x` properties",
            ),
            (
                ASCII.replace("property uchar red", "property quad red"),
                "line 11: property `red`: unknown type `quad`",
            ),
            (
                ASCII.replace("list uchar int", "list float int"),
                "bad count type",
            ),
            (
                ASCII.replace("end_header\n", ""),
                "line 18: unexpected header line `3 0 1 2`",
            ),
            (
                "ply\nformat ascii 1.0\n".into(),
                "line 2: header ends without `end_header`",
            ),
            (
                ASCII.replace("element vertex 3", "element vertices 3"),
                "no `vertex` element",
            ),
            (
                ASCII.replace("comment made by hand", "nonsense here"),
                "line 3: unexpected header line",
            ),
            (
                "ply\nformat ascii 1.0\nproperty float x\nend_header\n".into(),
                "property before any element",
            ),
            (String::new(), "without `end_header`"),
        ];
        for (text, expected) in cases {
            let e = err_text(parse_ply(text.as_bytes(), p("m.ply")));
            assert!(
                e.starts_with("m.ply") && e.contains(expected),
                "{expected}: {e}"
            );
        }
    }

    fn binary(big: bool, with_faces: bool) -> Vec<u8> {
        let fmt = if big {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut v = format!(
            "ply\nformat {fmt} 1.0\n{}element vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty ushort intensity\nend_header\n",
            if with_faces { "element face 2\nproperty list uchar uint vertex_indices\nproperty uchar flags\n" } else { "" }
        )
        .into_bytes();
        macro_rules! put {
            ($x:expr) => {
                v.extend_from_slice(&if big {
                    $x.to_be_bytes()
                } else {
                    $x.to_le_bytes()
                })
            };
        }
        if with_faces {
            v.push(2);
            put!(7u32);
            put!(8u32);
            v.push(1);
            v.push(0);
            v.push(9);
        }
        for i in 0..2u16 {
            put!(f32::from(i));
            put!(2.5f32);
            put!(-1.0f32);
            put!(1000u16 + i);
        }
        v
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

        #[test]
        fn garbage_never_panics(data in proptest::collection::vec(any::<u8>(), 0..300), cut in 0usize..200) {
            let _ = parse_ply(&data, p("g.ply"));
            for big in [false, true] {
                let mut file = binary(big, true);
                file.truncate(cut.min(file.len()));
                let _ = parse_ply(&file, p("g.ply"));
                let mut file = binary(big, true);
                for (i, b) in data.iter().enumerate().take(4) {
                    let at = (*b as usize * 3 + i * 17) % file.len();
                    file[at] = data[(i + 1) % data.len()];
                }
                let _ = parse_ply(&file, p("g.ply"));
            }
        }
    }
}
