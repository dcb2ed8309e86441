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

mod decode;
mod header;
#[cfg(test)]
mod test_support;
mod writer;

use crate::atomic::write_atomically;
use crate::{Channel, CloudView, FormatError, Location, PointCloud};
use decode::{Target, read_ascii, read_binary};
use header::{Property, parse_header};
use std::path::Path;
use writer::write_body;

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

#[cfg(test)]
mod tests {
    use super::parse_ply;
    use super::test_support::{binary, p};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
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
