//! Plain-text point lists: `x y z [more columns]` per line.
//!
//! Columns are separated by spaces, tabs or commas. Blank lines and lines starting with `#`
//! are skipped. Every other line must have the same number (at least 3) of numeric columns;
//! columns after `z` become [`ScalarKind::F64`] channels named `c3`, `c4`, ...

use crate::atomic::{invalid_input, write_atomically};
use crate::{Channel, FormatError, PointCloud, ScalarKind};
use std::io::{BufRead, BufReader};
use std::path::Path;

/// Reads an XYZ file (see the [module documentation](self)).
pub fn read_xyz(path: &Path) -> Result<PointCloud, FormatError> {
    let file = std::fs::File::open(path).map_err(|e| FormatError::io(path, e))?;
    parse_xyz(BufReader::new(file), path)
}

/// Parses XYZ text from a reader; `name` is used in messages.
pub fn parse_xyz(mut reader: impl BufRead, name: &Path) -> Result<PointCloud, FormatError> {
    let mut points = Vec::new();
    let mut extra: Vec<Vec<f64>> = Vec::new();
    let mut columns: Option<(usize, usize)> = None; // (count, first data line)
    let mut buf = Vec::new();
    let mut row = Vec::new();
    let mut xyz = [0.0f32; 3];
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let n = reader
            .read_until(b'\n', &mut buf)
            .map_err(|e| FormatError::io(name, e))?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let text = String::from_utf8_lossy(&buf);
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        row.clear();
        for token in text.split([' ', '\t', ',']).filter(|t| !t.is_empty()) {
            let v = token.parse::<f64>().map_err(|_| {
                FormatError::at_line(
                    name,
                    line_no,
                    format!(
                        "column {} `{}` is not a number",
                        row.len() + 1,
                        token.chars().take(24).collect::<String>()
                    ),
                )
            })?;
            if let Some(slot) = xyz.get_mut(row.len()) {
                // Parsed as f32 directly: exact for text written from f32 values.
                *slot = token.parse::<f32>().unwrap_or(v as f32);
            }
            row.push(v);
        }
        match columns {
            None => {
                if row.len() < 3 {
                    return Err(FormatError::at_line(
                        name,
                        line_no,
                        format!("expected at least 3 columns (x y z), found {}", row.len()),
                    ));
                }
                columns = Some((row.len(), line_no));
                extra = vec![Vec::new(); row.len() - 3];
            }
            Some((count, first)) if count != row.len() => {
                return Err(FormatError::at_line(
                    name,
                    line_no,
                    format!(
                        "expected {count} columns as on line {first}, found {}",
                        row.len()
                    ),
                ));
            }
            Some(_) => {}
        }
        points.push(xyz);
        for (col, v) in extra.iter_mut().zip(&row[3..]) {
            col.push(*v);
        }
    }
    let mut cloud = PointCloud::from_points(points);
    cloud.channels = extra
        .into_iter()
        .enumerate()
        .map(|(i, values)| Channel {
            name: format!("c{}", i + 3),
            kind: ScalarKind::F64,
            values,
        })
        .collect();
    Ok(cloud)
}

/// Writes an XYZ file atomically: a `#` comment naming the columns, then `x y z` and every
/// channel's value per line, space-separated, in shortest exact form (`NaN`, `inf`). Channel
/// names and kinds are not stored: reading the file back gives `F64` channels `c3`, `c4`, ...
/// Organization (`width`/`height`) and the viewpoint are not stored either.
pub fn write_xyz(path: &Path, cloud: &PointCloud) -> Result<(), FormatError> {
    write_atomically(path, |w| {
        let n = cloud.points.len();
        if let Some(ch) = cloud.channels.iter().find(|c| c.values.len() != n) {
            return Err(invalid_input(format!(
                "channel `{}` has {} values for {n} points",
                ch.name,
                ch.values.len()
            )));
        }
        write!(w, "# x y z")?;
        for ch in &cloud.channels {
            let name: String = ch.name.chars().filter(|c| !c.is_control()).collect();
            write!(w, " {name}")?;
        }
        writeln!(w)?;
        for (i, p) in cloud.points.iter().enumerate() {
            write!(w, "{} {} {}", p[0], p[1], p[2])?;
            for ch in &cloud.channels {
                write!(w, " {}", ch.values.get(i).copied().unwrap_or(f64::NAN))?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn parse(text: &str) -> Result<PointCloud, FormatError> {
        parse_xyz(text.as_bytes(), Path::new("p.xyz"))
    }

    #[test]
    fn separators_comments_and_channels() -> Result<(), FormatError> {
        let c = parse("# x y z i\n1 2 3 4\n\n1.5,2.5,3.5,4.5\n\t-1\t-2\t-3\t nan\r\n")?;
        assert_eq!(
            c.points,
            vec![[1.0, 2.0, 3.0], [1.5, 2.5, 3.5], [-1.0, -2.0, -3.0]]
        );
        assert_eq!(c.channels.len(), 1);
        assert_eq!(c.channels[0].name, "c3");
        assert_eq!(c.channels[0].kind, ScalarKind::F64);
        assert_eq!(&c.channels[0].values[..2], &[4.0, 4.5]);
        assert!(c.channels[0].values[2].is_nan());
        assert_eq!((c.width, c.height), (3, 1));
        assert!(parse("")?.is_empty());
        Ok(())
    }

    #[test]
    fn errors_name_the_line() {
        for (text, expected) in [
            (
                "1 2\n",
                "p.xyz line 1: expected at least 3 columns (x y z), found 2",
            ),
            (
                "1 2 3\n\n1 2 3 4\n",
                "p.xyz line 3: expected 3 columns as on line 1, found 4",
            ),
            ("1 2 3 4\n1 2 3\n", "line 2: expected 4 columns"),
            ("1 2 3\n1 two 3\n", "line 2: column 2 `two` is not a number"),
        ] {
            let e = parse(text).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains(expected), "{text:?}: {e}");
        }
        let e = parse_xyz(&b"1 2 \xff3\n"[..], Path::new("b.xyz"))
            .err()
            .map(|e| e.to_string());
        assert!(e.unwrap_or_default().starts_with("b.xyz line 1: column 3"));
    }

    proptest! {
        #[test]
        fn round_trip(rows in proptest::collection::vec((any::<[f32; 3]>(), -1e9..1e9f64, any::<f64>()), 0..40), extra in 0usize..3) {
            let points: Vec<[f32; 3]> = rows.iter().map(|r| r.0).collect();
            let mut cloud = PointCloud::from_points(points);
            // Without rows there are no columns to tell the channels from.
            for k in 0..if rows.is_empty() { 0 } else { extra } {
                let values = rows.iter().map(|r| if k == 0 { r.1 } else { r.2 }).collect();
                cloud.set_channel(&format!("c{}", k + 3), ScalarKind::F64, values);
            }
            let dir = tempfile::tempdir().map_err(|e| TestCaseError::fail(e.to_string()))?;
            let path = dir.path().join("r.xyz");
            write_xyz(&path, &cloud).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let back = read_xyz(&path).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(format!("{:?}", cloud), format!("{:?}", back));
        }

        #[test]
        fn garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let _ = parse_xyz(&bytes[..], Path::new("g.xyz"));
        }
    }
}
