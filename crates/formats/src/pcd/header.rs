//! The PCD header: its lines read up to `DATA`, then checked against each other.

use super::PcdEncoding;
use crate::FormatError;
use crate::scalar::Scalar;
use hybridmap_geometry::Isometry3;
use hybridmap_geometry::nalgebra::{Quaternion, Translation3, UnitQuaternion};
use std::path::Path;

#[derive(Debug)]
pub(super) struct Field {
    pub(super) name: String,
    pub(super) scalar: Scalar,
    pub(super) count: usize,
}

#[derive(Debug)]
pub(super) struct Header {
    pub(super) fields: Vec<Field>,
    pub(super) fields_line: usize,
    pub(super) points_line: usize,
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) points: usize,
    pub(super) viewpoint: Isometry3,
    pub(super) encoding: PcdEncoding,
    pub(super) data_offset: usize,
    pub(super) data_line: usize,
}

/// The values of a list line (`FIELDS`, `SIZE`, `TYPE`, `COUNT`), with the line's number.
type ListLine = Option<(usize, Vec<String>)>;

/// The value of a number line (`WIDTH`, `HEIGHT`, `POINTS`), with the line's number.
type NumberLine = Option<(usize, usize)>;

/// The header's lines as read, before their values are checked against each other.
struct HeaderLines {
    names: ListLine,
    sizes: ListLine,
    types: ListLine,
    counts: ListLine,
    width: NumberLine,
    height: NumberLine,
    points: NumberLine,
    viewpoint: Isometry3,
    seen_viewpoint: bool,
}

/// Where the header's `DATA` line was found.
struct DataLine {
    encoding: PcdEncoding,
    line: usize,
    /// Offset of the first byte after the `DATA` line.
    offset: usize,
}

/// Parses the header of a PCD file, up to and including its `DATA` line.
pub(super) fn parse_header(bytes: &[u8], name: &Path) -> Result<Header, FormatError> {
    let mut lines = HeaderLines::new();
    let data = lines.read(bytes, name)?;
    let err = |line: usize, msg: String| FormatError::at_line(name, line, msg);
    let missing = |what: &str| err(data.line, format!("header has no {what} line"));
    let (fields_line, names) = lines.names.ok_or_else(|| missing("FIELDS"))?;
    let (sizes_line, sizes) = lines.sizes.ok_or_else(|| missing("SIZE"))?;
    let (types_line, types) = lines.types.ok_or_else(|| missing("TYPE"))?;
    let nf = names.len();
    check_len(name, nf, sizes_line, "SIZE", &sizes)?;
    check_len(name, nf, types_line, "TYPE", &types)?;
    let counts = field_counts(name, nf, &lines.counts, fields_line)?;
    let fields = parse_fields(
        name,
        &names,
        (sizes_line, &sizes),
        (types_line, &types),
        &counts,
    )?;
    let (width, height, npoints, points_line) =
        point_count(name, lines.width, lines.height, lines.points, data.line)?;
    Ok(Header {
        fields,
        fields_line,
        points_line,
        width,
        height,
        points: npoints,
        viewpoint: lines.viewpoint,
        encoding: data.encoding,
        data_offset: data.offset,
        data_line: data.line,
    })
}

impl HeaderLines {
    fn new() -> HeaderLines {
        HeaderLines {
            names: None,
            sizes: None,
            types: None,
            counts: None,
            width: None,
            height: None,
            points: None,
            viewpoint: Isometry3::identity(),
            seen_viewpoint: false,
        }
    }

    /// Reads the header's lines up to and including `DATA`.
    fn read(&mut self, bytes: &[u8], name: &Path) -> Result<DataLine, FormatError> {
        let mut pos = 0usize;
        let mut line_no = 0usize;
        let err = |line: usize, msg: String| FormatError::at_line(name, line, msg);
        loop {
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
            if let Some(encoding) = self.keyword_line(name, line_no, &keyword, rest)? {
                return Ok(DataLine {
                    encoding,
                    line: line_no,
                    offset: pos,
                });
            }
        }
    }

    /// Takes in one header line; returns the encoding if it is the `DATA` line.
    fn keyword_line(
        &mut self,
        name: &Path,
        line_no: usize,
        keyword: &str,
        rest: Vec<String>,
    ) -> Result<Option<PcdEncoding>, FormatError> {
        let err = |line: usize, msg: String| FormatError::at_line(name, line, msg);
        let once = |slot: &ListLine| once(name, line_no, keyword, slot);
        let number = |what: &str, rest: &[String]| number(name, line_no, what, rest);
        match keyword {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => {
                once(&self.names)?;
                if rest.is_empty() {
                    return Err(err(line_no, "FIELDS lists no field".into()));
                }
                self.names = Some((line_no, rest));
            }
            "SIZE" => {
                once(&self.sizes)?;
                self.sizes = Some((line_no, rest));
            }
            "TYPE" => {
                once(&self.types)?;
                self.types = Some((line_no, rest));
            }
            "COUNT" => {
                once(&self.counts)?;
                self.counts = Some((line_no, rest));
            }
            "WIDTH" => self.width = Some((line_no, number("WIDTH", &rest)?)),
            "HEIGHT" => self.height = Some((line_no, number("HEIGHT", &rest)?)),
            "POINTS" => self.points = Some((line_no, number("POINTS", &rest)?)),
            "VIEWPOINT" => {
                if self.seen_viewpoint {
                    return Err(err(line_no, "duplicate VIEWPOINT line".into()));
                }
                self.seen_viewpoint = true;
                self.viewpoint = parse_viewpoint(&rest).map_err(|m| err(line_no, m))?;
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
                return Ok(Some(kind));
            }
            _ => {
                let shown: String = keyword.chars().take(40).collect();
                return Err(err(line_no, format!("unknown header keyword `{shown}`")));
            }
        }
        Ok(None)
    }
}

/// Refuses a second line of a list keyword.
fn once(name: &Path, line_no: usize, keyword: &str, slot: &ListLine) -> Result<(), FormatError> {
    match slot {
        Some((first, _)) => Err(FormatError::at_line(
            name,
            line_no,
            format!("duplicate {keyword} line (first at line {first})"),
        )),
        None => Ok(()),
    }
}

/// The one non-negative integer of a number line.
fn number(name: &Path, line_no: usize, what: &str, rest: &[String]) -> Result<usize, FormatError> {
    let err = |line: usize, msg: String| FormatError::at_line(name, line, msg);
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
}

/// Checks that a list line has one entry per field.
fn check_len(
    name: &Path,
    nf: usize,
    line: usize,
    what: &str,
    v: &[String],
) -> Result<(), FormatError> {
    if v.len() == nf {
        Ok(())
    } else {
        Err(FormatError::at_line(
            name,
            line,
            format!("{what} has {} entries but FIELDS has {nf}", v.len()),
        ))
    }
}

/// The most values a point may hold, the sum of the fields' `COUNT`s: far more than any PCL
/// point type has (`ShapeContext1980` holds 1989), few enough that a corrupt `COUNT` (one
/// digit more, a sign lost) cannot make a header of a few bytes reserve gigabytes for the
/// channels it announces.
const MAX_VALUES_PER_POINT: usize = 1 << 16;

/// The `COUNT` of each field (1 for all without a `COUNT` line); `fields_line` is the line
/// of `FIELDS`, where an error is reported without a `COUNT` line.
fn field_counts(
    name: &Path,
    nf: usize,
    counts: &ListLine,
    fields_line: usize,
) -> Result<Vec<usize>, FormatError> {
    let err = |line: usize, msg: String| FormatError::at_line(name, line, msg);
    let values: Vec<usize> = match counts {
        Some((line, c)) => {
            check_len(name, nf, *line, "COUNT", c)?;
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
    let total = values.iter().fold(0usize, |sum, &k| sum.saturating_add(k));
    if total > MAX_VALUES_PER_POINT {
        let (line, what) = match counts {
            Some((line, _)) => (*line, "COUNT"),
            None => (fields_line, "FIELDS"),
        };
        return Err(err(
            line,
            format!(
                "{what}: the fields hold {total} values per point, more than the \
                 {MAX_VALUES_PER_POINT} a point may have"
            ),
        ));
    }
    Ok(values)
}

/// The fields of `FIELDS`, with the scalar types of `SIZE` and `TYPE`.
fn parse_fields(
    name: &Path,
    names: &[String],
    (sizes_line, sizes): (usize, &[String]),
    (types_line, types): (usize, &[String]),
    counts: &[usize],
) -> Result<Vec<Field>, FormatError> {
    let err = |line: usize, msg: String| FormatError::at_line(name, line, msg);
    let mut fields = Vec::with_capacity(names.len());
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
    Ok(fields)
}

/// `WIDTH`, `HEIGHT`, the number of points and the line that gave it, from the lines given.
fn point_count(
    name: &Path,
    width: NumberLine,
    height: NumberLine,
    points: NumberLine,
    data_line: usize,
) -> Result<(usize, usize, usize, usize), FormatError> {
    let err = |line: usize, msg: String| FormatError::at_line(name, line, msg);
    let missing = |what: &str| err(data_line, format!("header has no {what} line"));
    let counts = match (width, height, points) {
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
    Ok(counts)
}

pub(super) fn is_colour(name: &str) -> bool {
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

#[cfg(test)]
mod tests {
    use super::super::parse_pcd;
    use super::super::test_support::{err_text, p};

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
}
