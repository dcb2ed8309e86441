//! The PLY header: its elements and their properties, up to `end_header`.

use super::PlyEncoding;
use crate::FormatError;
use crate::scalar::Scalar;
use hybridmap_geometry::Isometry3;
use hybridmap_geometry::nalgebra::{Quaternion, Translation3, UnitQuaternion};
use std::path::Path;

#[derive(Debug, Clone)]
pub(super) enum Property {
    Scalar { name: String, scalar: Scalar },
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: usize,
    pub(super) line: usize,
    pub(super) properties: Vec<Property>,
}

impl Element {
    /// Bytes per row if the element has no list property.
    pub(super) fn fixed_size(&self) -> Option<usize> {
        self.properties.iter().try_fold(0usize, |acc, p| match p {
            Property::Scalar { scalar, .. } => Some(acc + scalar.size()),
            Property::List { .. } => None,
        })
    }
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

pub(super) struct Header {
    pub(super) encoding: PlyEncoding,
    pub(super) elements: Vec<Element>,
    pub(super) viewpoint: Isometry3,
    pub(super) body_offset: usize,
    pub(super) body_line: usize,
}

pub(super) fn parse_header(bytes: &[u8], name: &Path) -> Result<Header, FormatError> {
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

#[cfg(test)]
mod tests {
    use super::super::parse_ply;
    use super::super::test_support::{ASCII, err_text, p};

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
}
