//! Reading `map_server` maps: the YAML file, then the image it names as cells.

use super::{OccupancyMap, read_grayscale};
use crate::{FormatError, Location};
use hybridmap_geometry::Pose2;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The smallest cell a map may have, metres: a millimetre. Finer cells are a corrupt number
/// (`0.05` that lost its decimal point the other way), and every length the map's users
/// count in cells (a door's width, a wall's tolerance) would overflow.
pub const MIN_RESOLUTION_M: f64 = 1e-3;
/// The largest cell a map may have, metres.
pub const MAX_RESOLUTION_M: f64 = 100.0;
/// The farthest a map's origin and edges may lie from the frame's origin, metres: about the
/// Earth's radius, beyond which a coordinate is a corrupt number.
const MAX_COORDINATE_M: f64 = 1e7;

/// How image values become cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Trinary,
    Scale,
    Raw,
}

#[derive(Deserialize)]
struct MapYaml {
    image: Option<String>,
    resolution: Option<f64>,
    origin: Option<Vec<f64>>,
    negate: Option<serde_yaml_ng::Value>,
    occupied_thresh: Option<f64>,
    free_thresh: Option<f64>,
    mode: Option<String>,
}

/// The 1-based line of the first `key:` in a YAML text, for messages about its value.
fn key_line(text: &str, key: &str) -> Location {
    text.lines()
        .position(|l| {
            let l = l.trim_start();
            l.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with(':'))
        })
        .map_or(Location::None, |i| Location::Line(i + 1))
}

/// Reads a `map_server` map: the YAML file and the image it names (relative to the YAML's
/// folder unless absolute).
///
/// Keys: `image`, `resolution` and `origin` (`[x, y, yaw]`) are required; `negate` (0/1 or
/// a boolean, default 0), `occupied_thresh` (default 0.65), `free_thresh` (default 0.196)
/// and `mode` (`trinary`, `scale` or `raw`; default `trinary`) are optional; other keys are
/// ignored. The image may be a PGM (P5 or P2) or PNG of any bit depth or colour type.
pub fn read_map(yaml_path: &Path) -> Result<OccupancyMap, FormatError> {
    let text = std::fs::read_to_string(yaml_path).map_err(|e| FormatError::io(yaml_path, e))?;
    let yaml = parse_yaml(yaml_path, &text)?;
    let bad =
        |key: &str, message: String| FormatError::invalid(yaml_path, key_line(&text, key), message);
    let missing =
        |key: &str| FormatError::invalid(yaml_path, Location::None, format!("missing key `{key}`"));
    let image = yaml.image.ok_or_else(|| missing("image"))?;
    let resolution = yaml.resolution.ok_or_else(|| missing("resolution"))?;
    if !(MIN_RESOLUTION_M..=MAX_RESOLUTION_M).contains(&resolution) {
        return Err(bad(
            "resolution",
            format!(
                "resolution {resolution} is not a cell size from {MIN_RESOLUTION_M} to \
                 {MAX_RESOLUTION_M} m"
            ),
        ));
    }
    let origin = yaml.origin.ok_or_else(|| missing("origin"))?;
    let origin = match origin.as_slice() {
        [x, y, yaw]
            if x.abs() <= MAX_COORDINATE_M && y.abs() <= MAX_COORDINATE_M && yaw.is_finite() =>
        {
            Pose2::new(*x, *y, *yaw)
        }
        _ => {
            return Err(bad(
                "origin",
                format!(
                    "origin must be [x, y, yaw], finite and x, y within {MAX_COORDINATE_M} m, \
                     found {origin:?}"
                ),
            ));
        }
    };
    let negate = match &yaml.negate {
        None => false,
        Some(serde_yaml_ng::Value::Bool(b)) => *b,
        Some(serde_yaml_ng::Value::Number(n)) if n.as_f64() == Some(0.0) => false,
        Some(serde_yaml_ng::Value::Number(n)) if n.as_f64() == Some(1.0) => true,
        Some(other) => {
            return Err(bad(
                "negate",
                format!("negate must be 0, 1, true or false, found {other:?}"),
            ));
        }
    };
    let threshold = |key: &str, value: Option<f64>, default: f64| match value {
        None => Ok(default),
        Some(v) if (0.0..=1.0).contains(&v) => Ok(v),
        Some(v) => Err(bad(key, format!("{key} {v} is not between 0 and 1"))),
    };
    let occupied = threshold("occupied_thresh", yaml.occupied_thresh, 0.65)?;
    let free = threshold("free_thresh", yaml.free_thresh, 0.196)?;
    let mode = match yaml.mode.as_deref() {
        None | Some("trinary") => Mode::Trinary,
        Some("scale") => Mode::Scale,
        Some("raw") => Mode::Raw,
        Some(other) => {
            return Err(bad(
                "mode",
                format!("unknown mode `{other}` (expected trinary, scale or raw)"),
            ));
        }
    };
    let image_path = match yaml_path.parent() {
        Some(dir) => dir.join(&image),
        None => PathBuf::from(&image),
    };
    let (width, height, pixels) = read_grayscale(&image_path)?;
    let extent_m = width.max(height) as f64 * resolution;
    if extent_m > MAX_COORDINATE_M {
        return Err(bad(
            "resolution",
            format!(
                "{width} x {height} cells of {resolution} m span {extent_m} m, more than \
                 {MAX_COORDINATE_M} m"
            ),
        ));
    }
    let levels = Levels {
        negate,
        mode,
        occupied,
        free,
    };
    let cells = cells_of(&pixels, width, height, &levels);
    Ok(OccupancyMap {
        width,
        height,
        resolution_m: resolution,
        origin,
        cells,
    })
}

/// The YAML of a map, its errors located at a line of the text.
fn parse_yaml(yaml_path: &Path, text: &str) -> Result<MapYaml, FormatError> {
    serde_yaml_ng::from_str(text).map_err(|e| {
        // The parser's mark can sit past the end of a text without a final newline: name
        // the last line then.
        let last_line = text.lines().count().max(1);
        let location = e
            .location()
            .map_or(Location::None, |l| Location::Line(l.line().min(last_line)));
        let message = e.to_string();
        let message = message
            .split(" at line ")
            .next()
            .unwrap_or_default()
            .to_string();
        FormatError::invalid(yaml_path, location, format!("YAML: {message}"))
    })
}

/// How a map's grey values become occupancy.
struct Levels {
    negate: bool,
    mode: Mode,
    occupied: f64,
    free: f64,
}

/// The cells of a map, bottom row first, from its image's grey values, top row first.
fn cells_of(pixels: &[u8], width: usize, height: usize, levels: &Levels) -> Vec<i8> {
    let mut cells = vec![-1i8; width * height];
    for row in 0..height {
        let image_row = height - 1 - row;
        for col in 0..width {
            let Some(&v) = pixels.get(image_row * width + col) else {
                continue;
            };
            let v = if levels.negate { 255 - v } else { v };
            let p = (255.0 - f64::from(v)) / 255.0;
            cells[row * width + col] = match levels.mode {
                Mode::Raw => {
                    if v <= 100 {
                        v as i8
                    } else {
                        -1
                    }
                }
                _ if p > levels.occupied => 100,
                _ if p < levels.free => 0,
                Mode::Trinary => -1,
                Mode::Scale => {
                    let ratio = (p - levels.free) / (levels.occupied - levels.free);
                    (99.0 * ratio).round().clamp(0.0, 100.0) as i8
                }
            };
        }
    }
    cells
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{tmp, write};
    use super::read_map;
    use crate::FormatError;
    use hybridmap_geometry::Pose2;

    #[test]
    fn reads_ascii_pgm_trinary_with_bottom_row_first() -> Result<(), FormatError> {
        let dir = tmp()?;
        // 3 x 2 image, top row: 0 254 205, bottom row: 255 100 10
        write(
            &dir.path().join("m.pgm"),
            b"P2\n# c\n3 2\n255\n0 254 205\n255 100 10\n",
        )?;
        let yaml = dir.path().join("m.yaml");
        write(&yaml, b"image: m.pgm\nresolution: 0.05\norigin: [-1.0, 2, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")?;
        let m = read_map(&yaml)?;
        assert_eq!((m.width, m.height, m.resolution_m), (3, 2, 0.05));
        assert_eq!(m.origin, Pose2::new(-1.0, 2.0, 0.0));
        // bottom row (row 0): 255 free, 100 -> p=0.608 unknown, 10 -> p=0.96 occupied
        assert_eq!(m.cells, vec![0, -1, 100, 100, 0, -1]);
        assert_eq!(m.get(2, 0), Some(100));
        assert_eq!(m.get(0, 1), Some(100));
        assert_eq!(m.get(3, 0), None);
        assert_eq!(m.get(0, 2), None);
        // negate as a boolean and scale mode
        write(
            &yaml,
            b"image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: true\nmode: scale\n",
        )?;
        let m = read_map(&yaml)?;
        // negated: 255 -> 0 -> p=1 occupied; 100 -> 155 -> p=0.392 -> 99*(0.392-0.196)/(0.454) = 43
        assert_eq!(m.cells[0], 100);
        assert_eq!(
            m.cells[1],
            (99.0 * ((100.0 / 255.0) - 0.196) / (0.65 - 0.196f64)).round() as i8
        );
        assert_eq!(m.cells[2], 0);
        write(
            &yaml,
            b"image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: raw\n",
        )?;
        assert_eq!(read_map(&yaml)?.cells, vec![-1, 100, 10, 0, -1, -1]);
        Ok(())
    }

    #[test]
    fn yaml_errors_name_the_line() -> Result<(), FormatError> {
        let dir = tmp()?;
        write(&dir.path().join("m.pgm"), b"P5\n1 1\n255\n\x00")?;
        let yaml = dir.path().join("m.yaml");
        let cases: &[(&str, &str)] = &[
            ("image: m.pgm\nresolution: [1\n", "m.yaml line "),
            (
                "image: m.pgm\nresolution: fast\norigin: [0, 0, 0]\n",
                "line 2: YAML: resolution: invalid type",
            ),
            (
                "image: m.pgm\norigin: [0, 0, 0]\n",
                "m.yaml: missing key `resolution`",
            ),
            ("resolution: 1\norigin: [0, 0, 0]\n", "missing key `image`"),
            ("image: m.pgm\nresolution: 1\n", "missing key `origin`"),
            (
                "image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n",
                "line 2: resolution -1 is not a cell size",
            ),
            (
                "image: m.pgm\nresolution: 1\norigin: [0, 0]\n",
                "line 3: origin must be [x, y, yaw]",
            ),
            (
                "image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 2\n",
                "line 4: negate must be",
            ),
            (
                "image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: fancy\n",
                "line 4: unknown mode `fancy`",
            ),
            (
                "image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\nfree_thresh: 3\n",
                "line 4: free_thresh 3",
            ),
            ("", "missing key"),
        ];
        for (text, expected) in cases {
            write(&yaml, text.as_bytes())?;
            let e = read_map(&yaml)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(
                e.contains(expected) && e.contains("m.yaml"),
                "{text:?}: {e}"
            );
        }
        write(
            &yaml,
            b"image: none.pgm\nresolution: 1\norigin: [0, 0, 0]\n",
        )?;
        let e = read_map(&yaml)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("none.pgm"), "{e}");
        write(&dir.path().join("bad.pgm"), b"P5\n4 4\n255\n\x00\x00")?;
        write(&yaml, b"image: bad.pgm\nresolution: 1\norigin: [0, 0, 0]\n")?;
        let e = read_map(&yaml)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("bad.pgm") && e.contains("decode"), "{e}");
        Ok(())
    }
}
