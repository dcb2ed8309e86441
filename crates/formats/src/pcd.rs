//! Point Cloud Library PCD files (header versions 0.5 to 0.7; `ascii`, `binary` and
//! `binary_compressed` data).
//!
//! # Reading
//!
//! Any field layout is accepted as long as `x`, `y` and `z` exist (each with `COUNT 1`, of any
//! type and in any order). Every other field becomes a [`Channel`]; a field with `COUNT k > 1`
//! becomes `k` channels named `NAME_0` .. `NAME_{k-1}`; fields named `_` (padding) are
//! skipped. Types: `F` with `SIZE` 4 or 8, `I`/`U` with `SIZE` 1, 2, 4 or 8; 8-byte integers
//! are kept as [`ScalarKind::F64`] channels (exact up to 2^53).
//!
//! Fields named `rgb` or `rgba` stored as `F 4` hold PCL's float-packed colour: their bit
//! pattern is kept, as the `u32` value of those bits in a [`ScalarKind::U32`] channel (so
//! `(v as u32) >> 16 & 0xff` is red). `U 4` colour fields are read the same way.
//!
//! `COUNT` defaults to 1 for every field, `HEIGHT` to 1, `WIDTH` to `POINTS`, `POINTS` to
//! `WIDTH * HEIGHT` and `VIEWPOINT` to the identity. Data after the last point (PCL pads
//! binary files) is ignored.
//!
//! # Writing
//!
//! [`write_pcd`] writes `x y z` as `F 4`, then each channel with its kind's `TYPE`/`SIZE`
//! (`COUNT 1`); a `U32` channel named `rgb` is written as `F 4` with the same bits, as PCL
//! expects. `WIDTH`/`HEIGHT` come from the cloud and `VIEWPOINT` from its viewpoint.

use crate::atomic::{WRITE_BUFFER_BYTES, invalid_input, write_atomically};
use crate::scalar::{Scalar, decode_column, encode_values};
use crate::{
    Channel, ChannelValues, CloudView, FormatError, Location, PointCloud, ScalarKind, lzf,
};
use hybridmap_geometry::Isometry3;
use hybridmap_geometry::nalgebra::{Quaternion, Translation3, UnitQuaternion};
use rayon::prelude::*;
use std::borrow::Cow;
use std::io::{self, Write};
use std::path::Path;

/// How the data section of a PCD file is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PcdEncoding {
    /// Text, one point per line.
    Ascii,
    /// Little-endian binary, point by point.
    Binary,
    /// LZF-compressed little-endian binary, field by field.
    BinaryCompressed,
}

/// Reads a PCD file (see the [module documentation](self)).
pub fn read_pcd(path: &Path) -> Result<PointCloud, FormatError> {
    let bytes = crate::whole_file::read_whole(path).map_err(|e| FormatError::io(path, e))?;
    parse_pcd(&bytes, path)
}

/// Parses the bytes of a PCD file; `name` is used in error messages.
pub fn parse_pcd(bytes: &[u8], name: &Path) -> Result<PointCloud, FormatError> {
    let header = parse_header(bytes, name)?;
    let layout = Layout::new(&header, name)?;
    let n = header.points;
    let mut cloud = PointCloud {
        points: Vec::new(),
        channels: layout
            .channel_names
            .iter()
            .zip(&layout.channel_kinds)
            .map(|(name, &kind)| Channel {
                name: name.clone(),
                kind,
                values: Vec::new(),
            })
            .collect(),
        width: header.width,
        height: header.height,
        viewpoint: header.viewpoint,
    };
    let data = bytes.get(header.data_offset..).unwrap_or(&[]);
    match header.encoding {
        PcdEncoding::Ascii => read_ascii(data, &header, &layout, name, &mut cloud)?,
        PcdEncoding::Binary => {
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
            decode_binary(&data[..need], n, &layout, false, &mut cloud);
        }
        PcdEncoding::BinaryCompressed => {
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
            decode_binary(&raw, n, &layout, true, &mut cloud);
        }
    }
    Ok(cloud)
}

/// Writes a PCD file atomically (see the [module documentation](self)).
pub fn write_pcd(
    path: &Path,
    cloud: &PointCloud,
    encoding: PcdEncoding,
) -> Result<(), FormatError> {
    write_pcd_view(path, &cloud.view(), encoding)
}

/// [`write_pcd`] of a borrowed cloud.
pub fn write_pcd_view(
    path: &Path,
    cloud: &CloudView<'_>,
    encoding: PcdEncoding,
) -> Result<(), FormatError> {
    let columns = check_cloud(cloud).map_err(|m| FormatError::invalid(path, Location::None, m))?;
    write_atomically(path, |w| write_body(w, cloud, &columns, encoding))
}

// ---------------------------------------------------------------------------------------
// Header

#[derive(Debug)]
struct Field {
    name: String,
    scalar: Scalar,
    count: usize,
}

#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    fields_line: usize,
    points_line: usize,
    width: usize,
    height: usize,
    points: usize,
    viewpoint: Isometry3,
    encoding: PcdEncoding,
    data_offset: usize,
    data_line: usize,
}

fn parse_header(bytes: &[u8], name: &Path) -> Result<Header, FormatError> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut names: Option<(usize, Vec<String>)> = None;
    let mut sizes: Option<(usize, Vec<String>)> = None;
    let mut types: Option<(usize, Vec<String>)> = None;
    let mut counts: Option<(usize, Vec<String>)> = None;
    let mut width: Option<(usize, usize)> = None;
    let mut height: Option<(usize, usize)> = None;
    let mut points: Option<(usize, usize)> = None;
    let mut viewpoint = Isometry3::identity();
    let mut seen_viewpoint = false;
    let err = |line: usize, msg: String| FormatError::at_line(name, line, msg);
    let (encoding, data_line) = loop {
        if pos >= bytes.len() {
            return Err(err(
                line_no.max(1),
                "header ends without a DATA line".into(),
            ));
        }
        line_no += 1;
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let text = String::from_utf8_lossy(&bytes[pos..end]);
        pos = (end + 1).min(bytes.len());
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let mut tokens = text.split_ascii_whitespace();
        let keyword = tokens.next().unwrap_or_default().to_ascii_uppercase();
        let rest: Vec<String> = tokens.map(str::to_string).collect();
        let once = |slot: &Option<(usize, Vec<String>)>| match slot {
            Some((first, _)) => Err(err(
                line_no,
                format!("duplicate {keyword} line (first at line {first})"),
            )),
            None => Ok(()),
        };
        let number = |what: &str, rest: &[String]| -> Result<usize, FormatError> {
            match rest {
                [v] => v.parse::<usize>().map_err(|_| {
                    err(
                        line_no,
                        format!("{what}: `{v}` is not a non-negative integer"),
                    )
                }),
                _ => Err(err(
                    line_no,
                    format!("{what}: expected one value, found {}", rest.len()),
                )),
            }
        };
        match keyword.as_str() {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => {
                once(&names)?;
                if rest.is_empty() {
                    return Err(err(line_no, "FIELDS lists no field".into()));
                }
                names = Some((line_no, rest));
            }
            "SIZE" => {
                once(&sizes)?;
                sizes = Some((line_no, rest));
            }
            "TYPE" => {
                once(&types)?;
                types = Some((line_no, rest));
            }
            "COUNT" => {
                once(&counts)?;
                counts = Some((line_no, rest));
            }
            "WIDTH" => width = Some((line_no, number("WIDTH", &rest)?)),
            "HEIGHT" => height = Some((line_no, number("HEIGHT", &rest)?)),
            "POINTS" => points = Some((line_no, number("POINTS", &rest)?)),
            "VIEWPOINT" => {
                if seen_viewpoint {
                    return Err(err(line_no, "duplicate VIEWPOINT line".into()));
                }
                seen_viewpoint = true;
                viewpoint = parse_viewpoint(&rest).map_err(|m| err(line_no, m))?;
            }
            "DATA" => {
                let kind = match rest.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                    Some("ascii") => PcdEncoding::Ascii,
                    Some("binary") => PcdEncoding::Binary,
                    Some("binary_compressed") => PcdEncoding::BinaryCompressed,
                    Some(other) => {
                        return Err(err(
                            line_no,
                            format!(
                                "DATA: unknown encoding `{other}` (expected ascii, binary or binary_compressed)"
                            ),
                        ));
                    }
                    None => return Err(err(line_no, "DATA: missing encoding".into())),
                };
                break (kind, line_no);
            }
            _ => {
                let shown: String = keyword.chars().take(40).collect();
                return Err(err(line_no, format!("unknown header keyword `{shown}`")));
            }
        }
    };
    let data_offset = pos;
    let missing = |what: &str| err(data_line, format!("header has no {what} line"));
    let (fields_line, names) = names.ok_or_else(|| missing("FIELDS"))?;
    let (sizes_line, sizes) = sizes.ok_or_else(|| missing("SIZE"))?;
    let (types_line, types) = types.ok_or_else(|| missing("TYPE"))?;
    let nf = names.len();
    let check_len = |line: usize, what: &str, v: &[String]| {
        if v.len() == nf {
            Ok(())
        } else {
            Err(err(
                line,
                format!("{what} has {} entries but FIELDS has {nf}", v.len()),
            ))
        }
    };
    check_len(sizes_line, "SIZE", &sizes)?;
    check_len(types_line, "TYPE", &types)?;
    let counts: Vec<usize> = match &counts {
        Some((line, c)) => {
            check_len(*line, "COUNT", c)?;
            c.iter()
                .map(|v| match v.parse::<usize>() {
                    Ok(k) if k > 0 => Ok(k),
                    _ => Err(err(
                        *line,
                        format!("COUNT: `{v}` is not a positive integer"),
                    )),
                })
                .collect::<Result<_, _>>()?
        }
        None => vec![1; nf],
    };
    let mut fields = Vec::with_capacity(nf);
    for (i, field_name) in names.iter().enumerate() {
        let size = sizes[i]
            .parse::<usize>()
            .map_err(|_| err(sizes_line, format!("SIZE: `{}` is not a number", sizes[i])))?;
        let ty = types[i].to_ascii_uppercase();
        let scalar = match (ty.as_str(), size) {
            ("F", 4) => Scalar::F32,
            ("F", 8) => Scalar::F64,
            ("I", 1) => Scalar::I8,
            ("I", 2) => Scalar::I16,
            ("I", 4) => Scalar::I32,
            ("I", 8) => Scalar::I64,
            ("U", 1) => Scalar::U8,
            ("U", 2) => Scalar::U16,
            ("U", 4) => Scalar::U32,
            ("U", 8) => Scalar::U64,
            _ => {
                return Err(err(
                    types_line,
                    format!(
                        "field `{field_name}`: unsupported TYPE {} with SIZE {size}",
                        types[i]
                    ),
                ));
            }
        };
        let scalar = if scalar == Scalar::F32 && is_colour(field_name) {
            Scalar::U32
        } else {
            scalar
        };
        fields.push(Field {
            name: field_name.clone(),
            scalar,
            count: counts[i],
        });
    }
    let (width, height, npoints, points_line) = match (width, height, points) {
        (Some((_, w)), h, p) => {
            let h = h.map_or(1, |(_, h)| h);
            let (line, _) = height.or(width).unwrap_or((data_line, 0));
            let wh = w
                .checked_mul(h)
                .ok_or_else(|| err(line, "WIDTH * HEIGHT is too large".into()))?;
            if let Some((pl, p)) = p {
                if p != wh {
                    return Err(err(
                        pl,
                        format!("POINTS {p} does not match WIDTH {w} * HEIGHT {h}"),
                    ));
                }
            }
            (w, h, wh, p.map_or(line, |(l, _)| l))
        }
        (None, h, Some((pl, p))) => {
            let h = h.map_or(1, |(_, h)| h);
            if h != 1 {
                return Err(err(pl, "HEIGHT given without WIDTH".into()));
            }
            (p, 1, p, pl)
        }
        (None, _, None) => return Err(missing("WIDTH or POINTS")),
    };
    Ok(Header {
        fields,
        fields_line,
        points_line,
        width,
        height,
        points: npoints,
        viewpoint,
        encoding,
        data_offset,
        data_line,
    })
}

fn is_colour(name: &str) -> bool {
    name == "rgb" || name == "rgba"
}

fn parse_viewpoint(rest: &[String]) -> Result<Isometry3, String> {
    if rest.len() != 7 {
        return Err(format!(
            "VIEWPOINT: expected 7 values (tx ty tz qw qx qy qz), found {}",
            rest.len()
        ));
    }
    let mut v = [0.0f64; 7];
    for (slot, token) in v.iter_mut().zip(rest) {
        *slot = token
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("VIEWPOINT: `{token}` is not a finite number"))?;
    }
    let q = Quaternion::new(v[3], v[4], v[5], v[6]);
    let norm = q.norm();
    if !(norm.is_finite() && norm > 1e-12) {
        return Err("VIEWPOINT: the quaternion is zero".into());
    }
    Ok(Isometry3::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

// ---------------------------------------------------------------------------------------
// Layout: where each stored value goes

#[derive(Debug, Clone, Copy)]
enum Target {
    Coord(usize),
    Channel(usize),
    Skip,
}

#[derive(Debug)]
struct Slot {
    target: Target,
    scalar: Scalar,
    /// Byte offset of the value inside a point (binary).
    point_offset: usize,
    /// Byte offset of the field's block per point (binary_compressed: block at n * this).
    field_offset: usize,
    /// Index of the value inside its field.
    element: usize,
    /// Bytes per point of the field.
    field_size: usize,
}

#[derive(Debug)]
struct Layout {
    slots: Vec<Slot>,
    point_size: usize,
    channel_names: Vec<String>,
    channel_kinds: Vec<ScalarKind>,
}

impl Layout {
    fn new(header: &Header, name: &Path) -> Result<Layout, FormatError> {
        let mut slots = Vec::new();
        let mut channel_names = Vec::new();
        let mut channel_kinds = Vec::new();
        let mut offset = 0usize;
        let mut coords = [false; 3];
        for f in &header.fields {
            let field_size =
                f.scalar.size().checked_mul(f.count).ok_or_else(|| {
                    FormatError::at_line(name, header.fields_line, "field too large")
                })?;
            let coord = ["x", "y", "z"].iter().position(|c| *c == f.name);
            if let Some(c) = coord {
                if coords[c] {
                    return Err(FormatError::at_line(
                        name,
                        header.fields_line,
                        format!("field `{}` appears twice", f.name),
                    ));
                }
                if f.count != 1 {
                    return Err(FormatError::at_line(
                        name,
                        header.fields_line,
                        format!("field `{}` has COUNT {}; expected 1", f.name, f.count),
                    ));
                }
                coords[c] = true;
            }
            for element in 0..f.count {
                let target = if let Some(c) = coord {
                    Target::Coord(c)
                } else if f.name == "_" {
                    Target::Skip
                } else {
                    channel_names.push(if f.count > 1 {
                        format!("{}_{element}", f.name)
                    } else {
                        f.name.clone()
                    });
                    channel_kinds.push(f.scalar.kind());
                    Target::Channel(channel_names.len() - 1)
                };
                slots.push(Slot {
                    target,
                    scalar: f.scalar,
                    point_offset: offset + element * f.scalar.size(),
                    field_offset: offset,
                    element,
                    field_size,
                });
            }
            offset = offset
                .checked_add(field_size)
                .ok_or_else(|| FormatError::at_line(name, header.fields_line, "point too large"))?;
        }
        if let Some(missing) = coords.iter().position(|c| !c) {
            return Err(FormatError::at_line(
                name,
                header.fields_line,
                format!("FIELDS has no `{}` field", ["x", "y", "z"][missing]),
            ));
        }
        Ok(Layout {
            slots,
            point_size: offset,
            channel_names,
            channel_kinds,
        })
    }
}

fn read_u32(data: &[u8], at: usize) -> Option<u32> {
    data.get(at..at + 4)?
        .first_chunk::<4>()
        .map(|b| u32::from_le_bytes(*b))
}

/// Points decoded by one task of [`decode_binary`].
const DECODE_CHUNK: usize = 1 << 15;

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

fn read_ascii(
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
        return Err(FormatError::at_line(
            name,
            line_no,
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

// ---------------------------------------------------------------------------------------
// Writer

/// A written field: name, stored type, and the values' source.
struct Column<'a> {
    name: &'a str,
    scalar: Scalar,
    source: Source<'a>,
}

#[derive(Clone, Copy)]
enum Source<'a> {
    Coord(usize),
    Channel(ChannelValues<'a>),
}

fn check_cloud<'a>(cloud: &CloudView<'a>) -> Result<Vec<Column<'a>>, String> {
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

fn write_body(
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
    use super::*;
    use hybridmap_geometry::nalgebra::Vector3;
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

    const ASCII: &str = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n\
        FIELDS x y z normal_x label\nSIZE 4 4 4 4 2\nTYPE F F F F U\nCOUNT 1 1 1 1 1\n\
        WIDTH 3\nHEIGHT 1\nVIEWPOINT 1 2 3 1 0 0 0\nPOINTS 3\nDATA ascii\n\
        1 2 3 0.5 7\nnan nan nan 0 0\n-1.5 0 1e3 -0.25 65535\n";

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
    fn header_errors() {
        let cases: &[(&str, &str)] = &[
            (
                "FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n",
                "line 1: FIELDS has no `z`",
            ),
            (
                "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n",
                "line 2: SIZE has 2 entries",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n",
                "line 3: field `z`: unsupported TYPE F with SIZE 3",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nDATA ascii\n",
                "unsupported TYPE Q",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\nWIDTH 1\nDATA ascii\n",
                "line 4: COUNT",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH abc\nDATA ascii\n",
                "line 4: WIDTH: `abc`",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 5\nDATA ascii\n",
                "line 6: POINTS 5",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA zip\n",
                "line 5: DATA: unknown encoding",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n",
                "without a DATA line",
            ),
            ("", "without a DATA line"),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nVIEWPOINT 0 0 0 0 0 0 0\nDATA ascii\n",
                "line 5: VIEWPOINT: the quaternion is zero",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nVIEWPOINT 0 0 0 1 0 0\nDATA ascii\n",
                "expected 7 values",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nVIEWPOINT 0 0 x 1 0 0 0\nDATA ascii\n",
                "`x` is not a finite",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nGARBAGE 1\nDATA ascii\n",
                "line 4: unknown header keyword",
            ),
            ("FIELDS x y z\nFIELDS x y z\n", "line 2: duplicate FIELDS"),
            (
                "FIELDS x y z x\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 1\nDATA ascii\n",
                "`x` appears twice",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 2 1\nWIDTH 1\nDATA ascii\n",
                "`y` has COUNT 2",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nWIDTH 1\nDATA ascii\n",
                "line 4: header has no TYPE line",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nDATA ascii\n",
                "no WIDTH or POINTS",
            ),
        ];
        for (text, expected) in cases {
            let e = err_text(parse_pcd(text.as_bytes(), p("h.pcd")));
            assert!(
                e.starts_with("h.pcd") && e.contains(expected),
                "{text:?}: {e}"
            );
        }
    }

    fn binary_file(header_fields: &str, n: usize, body: &[u8], encoding: &str) -> Vec<u8> {
        let mut v = format!("{header_fields}WIDTH {n}\nHEIGHT 1\nPOINTS {n}\nDATA {encoding}\n")
            .into_bytes();
        v.extend_from_slice(body);
        v
    }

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

    #[test]
    fn huge_counts_do_not_allocate() {
        let text = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100000000000\nDATA ascii\n1 2 3\n";
        assert!(err_text(parse_pcd(text.as_bytes(), p("h.pcd"))).contains("after 1 of"));
        let text = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100000000000\nDATA binary\n";
        assert!(err_text(parse_pcd(text.as_bytes(), p("h.pcd"))).contains("truncated"));
        let text = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4000000000000000000\nHEIGHT 100\nDATA binary\n";
        assert!(err_text(parse_pcd(text.as_bytes(), p("h.pcd"))).contains("too large"));
        let mut v =
            b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 357913941\nDATA binary_compressed\n"
                .to_vec();
        v.extend_from_slice(&4u32.to_le_bytes());
        v.extend_from_slice(&4294967292u32.to_le_bytes());
        v.extend_from_slice(&[0xe0, 0xff, 0, 0]);
        assert!(err_text(parse_pcd(&v, p("h.pcd"))).contains("LZF"));
    }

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

    /// Compares clouds bit for bit (NaN == NaN), the viewpoint to rounding.
    fn same(a: &PointCloud, b: &PointCloud) -> bool {
        let pts = a.points.len() == b.points.len()
            && a.points.iter().zip(&b.points).all(|(p, q)| {
                p.iter()
                    .zip(q)
                    .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
            });
        let chans = a.channels.len() == b.channels.len()
            && a.channels.iter().zip(&b.channels).all(|(c, d)| {
                c.name == d.name
                    && c.kind == d.kind
                    && c.values
                        .iter()
                        .zip(&d.values)
                        .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
                    && c.values.len() == d.values.len()
            });
        let vp = (a.viewpoint.translation.vector - b.viewpoint.translation.vector).norm() < 1e-9
            && a.viewpoint.rotation.angle_to(&b.viewpoint.rotation) < 1e-9;
        pts && chans && vp && a.width == b.width && a.height == b.height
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

        #[test]
        fn garbage_never_panics(data in proptest::collection::vec(any::<u8>(), 0..400), cut in 0usize..400) {
            let _ = parse_pcd(&data, p("g.pcd"));
            let mut file = binary_file("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n", 3, &data, "binary_compressed");
            file.truncate(cut.max(60));
            let _ = parse_pcd(&file, p("g.pcd"));
            let text = ASCII.as_bytes();
            let mut mutated = text.to_vec();
            for (i, b) in data.iter().enumerate().take(8) {
                let at = (*b as usize * 7 + i * 31) % mutated.len();
                mutated[at] = data[(i + 1) % data.len().max(1)] ;
            }
            let _ = parse_pcd(&mutated, p("g.pcd"));
        }
    }
}
