//! ROS `map_server` occupancy maps: a YAML file naming a PGM or PNG image.
//!
//! Cells follow ROS `nav_msgs/OccupancyGrid`: row-major, `index = row * width + col`, row 0
//! is the *bottom* row of the image (the pixel at `origin` is the image's lower-left pixel);
//! `-1` is unknown, `0..=100` the occupancy probability in percent.
//!
//! Reading follows `map_server`: a pixel's value `v` (the average of its colour channels;
//! alpha is ignored) is first negated if `negate` is set (`v = 255 - v`); then
//! `p = (255 - v) / 255` and
//!
//! * `trinary` (default): `p > occupied_thresh` → 100, `p < free_thresh` → 0, else -1;
//! * `scale`: the same, but between the thresholds `99 * (p - free) / (occ - free)`, rounded;
//! * `raw`: the value `v` itself (values above 100 become -1: they are not occupancies).
//!
//! Writing follows `map_saver`: occupied (`>= 65`) → 0, free (`0..=19`) → 254, anything else
//! (unknown or in between) → 205, with `occupied_thresh: 0.65` and `free_thresh: 0.196`, so
//! that a trinary map reads back exactly (205 gives `p = 0.19608`, just above 0.196).

use crate::atomic::{write_atomically, write_bytes_atomically};
use crate::{FormatError, Location};
use hybridmap_geometry::{Point2, Pose2};
use image::{DynamicImage, ImageReader};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// An occupied cell of an [`OccupancyMap`] (`nav_msgs/OccupancyGrid`'s certain obstacle).
pub const OCCUPIED: i8 = 100;
/// A free cell of an [`OccupancyMap`].
pub const FREE: i8 = 0;
/// A cell of an [`OccupancyMap`] never observed.
pub const UNKNOWN: i8 = -1;

/// An occupancy grid map in ROS `OccupancyGrid` convention (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyMap {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Edge length of a cell, metres.
    pub resolution_m: f64,
    /// Pose of the lower-left corner of cell (0, 0) in the world (`world_from_map`).
    pub origin: Pose2,
    /// `width * height` cells, row 0 at the bottom: -1 unknown, 0..=100 occupancy percent.
    pub cells: Vec<i8>,
}

/// Cells in ROS order (row 0 at the bottom) from an image's pixels (top row first), each
/// the occupancy `cell_of` gives its grey value; missing pixels are unknown (-1).
fn rows_flipped(width: usize, height: usize, pixels: &[u8], cell_of: impl Fn(u8) -> i8) -> Vec<i8> {
    let mut cells = vec![-1i8; width * height];
    if width == 0 {
        return cells;
    }
    for (image_row, row_pixels) in pixels.chunks(width).take(height).enumerate() {
        let row = height - 1 - image_row;
        for (cell, &v) in cells[row * width..].iter_mut().zip(row_pixels) {
            *cell = cell_of(v);
        }
    }
    cells
}

impl OccupancyMap {
    /// The cell at column `col`, row `row` (row 0 at the bottom), if inside the map.
    pub fn get(&self, col: usize, row: usize) -> Option<i8> {
        if col >= self.width || row >= self.height {
            return None;
        }
        self.cells.get(row * self.width + col).copied()
    }

    /// The cell `(col, row)` containing the world point `(x, y)`, if inside the map. The
    /// origin's yaw is applied.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let local = self.origin.inverse().transform_point(Point2::new(x, y));
        let col = (local.x / self.resolution_m).floor();
        let row = (local.y / self.resolution_m).floor();
        if !(col >= 0.0 && row >= 0.0 && col.is_finite() && row.is_finite()) {
            return None;
        }
        let (col, row) = (col as usize, row as usize);
        (col < self.width && row < self.height).then_some((col, row))
    }

    /// The world coordinates of the centre of cell `(col, row)`; the origin's yaw is applied.
    pub fn cell_center(&self, col: usize, row: usize) -> (f64, f64) {
        let local = Point2::new(
            (col as f64 + 0.5) * self.resolution_m,
            (row as f64 + 0.5) * self.resolution_m,
        );
        let p = self.origin.transform_point(local);
        (p.x, p.y)
    }

    /// A map from a floor-plan image given top row first (as [`read_grayscale`] returns it):
    /// 0 → occupied (100), `>= 250` → free (0), anything else unknown (-1). Rows are flipped
    /// into ROS order; the origin is `(0, 0, 0)`. Missing pixels (if `pixels` is shorter
    /// than `width * height`) are unknown; extra ones are ignored.
    pub fn from_floor_plan(
        width: usize,
        height: usize,
        pixels: &[u8],
        resolution_m: f64,
    ) -> OccupancyMap {
        let cells = rows_flipped(width, height, pixels, |v| match v {
            0 => 100,
            250..=255 => 0,
            _ => -1,
        });
        OccupancyMap {
            width,
            height,
            resolution_m,
            origin: Pose2::IDENTITY,
            cells,
        }
    }

    /// A map from a floor-plan image (top row first) with the IPA room-segmentation
    /// benchmark's convention: pixels `>= 250` are free (0), all others occupied (100). Many
    /// benchmark maps draw walls in dark greys and the outside in light grey (178, 180),
    /// which [`OccupancyMap::from_floor_plan`] would take as unknown. Rows are flipped into
    /// ROS order; the origin is `(0, 0, 0)`; missing pixels are unknown.
    pub fn from_floor_plan_binarized(
        width: usize,
        height: usize,
        pixels: &[u8],
        resolution_m: f64,
    ) -> OccupancyMap {
        let cells = rows_flipped(width, height, pixels, |v| if v >= 250 { 0 } else { 100 });
        OccupancyMap {
            width,
            height,
            resolution_m,
            origin: Pose2::IDENTITY,
            cells,
        }
    }

    fn check(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "map is empty ({} x {} cells)",
                self.width, self.height
            ));
        }
        if self.width.checked_mul(self.height) != Some(self.cells.len()) {
            return Err(format!(
                "map has {} cells for {} x {}",
                self.cells.len(),
                self.width,
                self.height
            ));
        }
        if u32::try_from(self.width).is_err() || u32::try_from(self.height).is_err() {
            return Err("map too large for an image".into());
        }
        if !(self.resolution_m > 0.0 && self.resolution_m.is_finite()) {
            return Err(format!(
                "resolution {} is not a positive number",
                self.resolution_m
            ));
        }
        if ![self.origin.x, self.origin.y, self.origin.theta]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err("origin is not finite".into());
        }
        Ok(())
    }

    /// The image as `map_saver` writes it: top row first, 0 occupied, 254 free, 205 other.
    fn saver_pixels(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.cells.len());
        for row in (0..self.height).rev() {
            let start = row * self.width;
            for &c in self.cells.get(start..start + self.width).unwrap_or(&[]) {
                out.push(match c {
                    65..=100 => 0,
                    0..=19 => 254,
                    _ => 205,
                });
            }
        }
        out
    }
}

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
    let yaml: MapYaml = serde_yaml_ng::from_str(&text).map_err(|e| {
        let location = e
            .location()
            .map_or(Location::None, |l| Location::Line(l.line()));
        let message = e.to_string();
        let message = message
            .split(" at line ")
            .next()
            .unwrap_or_default()
            .to_string();
        FormatError::invalid(yaml_path, location, format!("YAML: {message}"))
    })?;
    let bad =
        |key: &str, message: String| FormatError::invalid(yaml_path, key_line(&text, key), message);
    let missing =
        |key: &str| FormatError::invalid(yaml_path, Location::None, format!("missing key `{key}`"));
    let image = yaml.image.ok_or_else(|| missing("image"))?;
    let resolution = yaml.resolution.ok_or_else(|| missing("resolution"))?;
    if !(resolution > 0.0 && resolution.is_finite()) {
        return Err(bad(
            "resolution",
            format!("resolution {resolution} is not a positive number"),
        ));
    }
    let origin = yaml.origin.ok_or_else(|| missing("origin"))?;
    let origin = match origin.as_slice() {
        [x, y, yaw] if x.is_finite() && y.is_finite() && yaw.is_finite() => {
            Pose2::new(*x, *y, *yaw)
        }
        _ => {
            return Err(bad(
                "origin",
                format!("origin must be 3 finite numbers [x, y, yaw], found {origin:?}"),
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
    let mut cells = vec![-1i8; width * height];
    for row in 0..height {
        let image_row = height - 1 - row;
        for col in 0..width {
            let Some(&v) = pixels.get(image_row * width + col) else {
                continue;
            };
            let v = if negate { 255 - v } else { v };
            let p = (255.0 - f64::from(v)) / 255.0;
            cells[row * width + col] = match mode {
                Mode::Raw => {
                    if v <= 100 {
                        v as i8
                    } else {
                        -1
                    }
                }
                _ if p > occupied => 100,
                _ if p < free => 0,
                Mode::Trinary => -1,
                Mode::Scale => {
                    let ratio = (p - free) / (occupied - free);
                    (99.0 * ratio).round().clamp(0.0, 100.0) as i8
                }
            };
        }
    }
    Ok(OccupancyMap {
        width,
        height,
        resolution_m: resolution,
        origin,
        cells,
    })
}

/// Reads an image as 8-bit grey values: `(width, height, pixels)`, row-major, top row first.
///
/// Grey images keep their value (16-bit ones are scaled to 8 bits); colour images give the
/// rounded average of red, green and blue, as `map_server` does. Alpha is ignored.
pub fn read_grayscale(path: &Path) -> Result<(usize, usize, Vec<u8>), FormatError> {
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png && let Some(grey) = png_grey_rows(path)? {
        return Ok(grey);
    }
    let reader = ImageReader::open(path)
        .map_err(|e| FormatError::io(path, e))?
        .with_guessed_format()
        .map_err(|e| FormatError::io(path, e))?;
    let img = reader.decode().map_err(|e| {
        FormatError::invalid(
            path,
            Location::None,
            format!("cannot decode the image: {e}"),
        )
    })?;
    let (width, height) = (img.width() as usize, img.height() as usize);
    // The common layouts are read from their bytes in one pass; others are converted first.
    let pixels = match img {
        DynamicImage::ImageLuma8(g) => g.into_raw(),
        DynamicImage::ImageRgb8(rgb) => rgb.as_raw().chunks_exact(3).map(grey_of_rgb).collect(),
        DynamicImage::ImageRgba8(rgba) => rgba.as_raw().chunks_exact(4).map(grey_of_rgb).collect(),
        other if other.color().has_color() => other
            .to_rgb8()
            .as_raw()
            .chunks_exact(3)
            .map(grey_of_rgb)
            .collect(),
        other => other.to_luma8().into_raw(),
    };
    Ok((width, height, pixels))
}

/// The grey value of an RGB(A) pixel: the rounded average of red, green and blue.
fn grey_of_rgb(p: &[u8]) -> u8 {
    ((u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2]) + 1) / 3) as u8
}

/// An 8-bit grey, RGB or RGBA PNG (the usual floor plan) read row by row straight into the
/// grey values of [`read_grayscale`], without the decoded image in memory: a large plan's
/// RGBA pixels are megabytes of fresh memory. `None` for the other kinds (16-bit, palette,
/// grey with alpha, interlaced), which the `image` crate reads.
fn png_grey_rows(path: &Path) -> Result<Option<(usize, usize, Vec<u8>)>, FormatError> {
    let file = std::fs::File::open(path).map_err(|e| FormatError::io(path, e))?;
    let invalid = |e: png::DecodingError| {
        FormatError::invalid(
            path,
            Location::None,
            format!("cannot decode the image: {e}"),
        )
    };
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(invalid)?;
    let info = reader.info();
    let (width, height) = (info.width as usize, info.height as usize);
    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        _ => return Ok(None),
    };
    if info.bit_depth != png::BitDepth::Eight || info.interlaced {
        return Ok(None);
    }
    let mut row = vec![0u8; width * channels];
    let mut pixels = Vec::with_capacity(width * height);
    for r in 0..height {
        if reader.read_row(&mut row).map_err(invalid)?.is_none() {
            return Err(FormatError::invalid(
                path,
                Location::None,
                format!("cannot decode the image: it ends after {r} of its {height} rows"),
            ));
        }
        if channels == 1 {
            pixels.extend_from_slice(&row);
        } else {
            pixels.extend(row.chunks_exact(channels).map(grey_of_rgb));
        }
    }
    Ok(Some((width, height, pixels)))
}

fn yaml_scalar(name: &str) -> String {
    let plain = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '/'))
        && !name.starts_with('-');
    if plain {
        name.to_string()
    } else {
        let escaped: String = name
            .chars()
            .flat_map(|c| match c {
                '"' => vec!['\\', '"'],
                '\\' => vec!['\\', '\\'],
                c => vec![c],
            })
            .collect();
        format!("\"{escaped}\"")
    }
}

/// Writes a map as `map_saver` does: `<stem>.pgm` (binary P5) beside the YAML file, then the
/// YAML (`image` is the file name only), both atomically. See the [module docs](self).
pub fn write_map(yaml_path: &Path, map: &OccupancyMap) -> Result<(), FormatError> {
    map.check()
        .map_err(|m| FormatError::invalid(yaml_path, Location::None, m))?;
    let stem = yaml_path.file_stem().ok_or_else(|| {
        FormatError::invalid(yaml_path, Location::None, "the path has no file name")
    })?;
    let mut image_name = stem.to_os_string();
    image_name.push(".pgm");
    let pgm_path = yaml_path.with_file_name(&image_name);
    let pixels = map.saver_pixels();
    write_atomically(&pgm_path, |w| {
        write!(
            w,
            "P5\n# CREATOR: hybridmap {:.3} m/pix\n{} {}\n255\n",
            map.resolution_m, map.width, map.height
        )?;
        w.write_all(&pixels)
    })?;
    let o = map.origin;
    let yaml = format!(
        "image: {}\nresolution: {}\norigin: [{}, {}, {}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n",
        yaml_scalar(&image_name.to_string_lossy()),
        map.resolution_m,
        o.x,
        o.y,
        o.theta
    );
    write_bytes_atomically(yaml_path, yaml.as_bytes())
}

/// Writes the map as an 8-bit grey PNG with the `map_saver` convention (top row first;
/// occupied 0, free 254, other 205), atomically.
pub fn write_png(path: &Path, map: &OccupancyMap) -> Result<(), FormatError> {
    let png = png_bytes(map).map_err(|m| FormatError::invalid(path, Location::None, m))?;
    write_bytes_atomically(path, &png)
}

/// The map as the bytes of an 8-bit grey PNG, as [`write_png`] writes it.
pub fn png_bytes(map: &OccupancyMap) -> Result<Vec<u8>, String> {
    map.check()?;
    let mut png = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut png);
    image::ImageEncoder::write_image(
        encoder,
        &map.saver_pixels(),
        map.width as u32,
        map.height as u32,
        image::ExtendedColorType::L8,
    )
    .map_err(|e| format!("cannot encode PNG: {e}"))?;
    Ok(png)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn tmp() -> Result<tempfile::TempDir, FormatError> {
        tempfile::tempdir().map_err(|e| FormatError::io(Path::new("tmp"), e))
    }

    fn write(path: &Path, bytes: &[u8]) -> Result<(), FormatError> {
        std::fs::write(path, bytes).map_err(|e| FormatError::io(path, e))
    }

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
                "line 2: resolution -1 is not a positive",
            ),
            (
                "image: m.pgm\nresolution: 1\norigin: [0, 0]\n",
                "line 3: origin must be 3 finite numbers",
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

    #[test]
    fn coordinates_apply_the_origin_yaw() {
        let m = OccupancyMap {
            width: 4,
            height: 2,
            resolution_m: 0.5,
            origin: Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_2),
            cells: vec![0; 8],
        };
        // column axis points along world +y, row axis along world -x
        let (x, y) = m.cell_center(0, 0);
        assert!(
            (x - 0.75).abs() < 1e-12 && (y - 1.25).abs() < 1e-12,
            "{x} {y}"
        );
        assert_eq!(m.world_to_cell(0.75, 1.25), Some((0, 0)));
        let (x, y) = m.cell_center(3, 1);
        assert_eq!(m.world_to_cell(x, y), Some((3, 1)));
        assert_eq!(m.world_to_cell(1.5, 1.25), None);
        assert_eq!(m.world_to_cell(f64::NAN, 0.0), None);
        let plain = OccupancyMap {
            origin: Pose2::new(-1.0, -1.0, 0.0),
            ..m
        };
        assert_eq!(plain.world_to_cell(-0.9, -0.1), Some((0, 1)));
        assert_eq!(plain.cell_center(1, 0), (-0.25, -0.75));
    }

    #[test]
    fn floor_plan_conversion() {
        // 2 x 2, top row first: [0, 255] / [205, 250]
        let m = OccupancyMap::from_floor_plan(2, 2, &[0, 255, 205, 250], 0.05);
        assert_eq!(m.cells, vec![-1, 0, 100, 0]);
        assert_eq!(m.origin, Pose2::IDENTITY);
        let short = OccupancyMap::from_floor_plan(2, 2, &[0], 0.05);
        assert_eq!(short.cells, vec![-1, -1, 100, -1]);
        let bin = OccupancyMap::from_floor_plan_binarized(2, 2, &[0, 255, 205, 250], 0.05);
        assert_eq!(bin.cells, vec![100, 0, 100, 0]);
        let short = OccupancyMap::from_floor_plan_binarized(2, 2, &[180], 0.05);
        assert_eq!(short.cells, vec![-1, -1, 100, -1]);
    }

    #[test]
    fn every_kind_of_png_reads_as_its_grey() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tmp()?;
        let (w, h) = (5u32, 3u32);
        let rgba: Vec<u8> = (0..w * h * 4).map(|i| (i * 37 % 256) as u8).collect();
        let grey: Vec<u8> = rgba.chunks_exact(4).map(grey_of_rgb).collect();
        let red: Vec<u8> = rgba.iter().step_by(4).copied().collect();
        let rgba_image =
            DynamicImage::ImageRgba8(image::RgbaImage::from_raw(w, h, rgba.clone()).ok_or("rgba")?);
        let grey16 = DynamicImage::ImageLuma16(
            image::ImageBuffer::from_raw(w, h, red.iter().map(|&v| u16::from(v) * 250).collect())
                .ok_or("grey16")?,
        );
        let grey_alpha = DynamicImage::ImageLumaA8(
            image::ImageBuffer::from_raw(w, h, red.iter().flat_map(|&v| [v, 7]).collect())
                .ok_or("grey alpha")?,
        );
        // Row by row (8-bit grey, RGB, RGBA) and through `image` (the others) alike.
        let cases = [
            ("rgba", rgba_image.clone(), grey.clone()),
            ("rgb", DynamicImage::ImageRgb8(rgba_image.to_rgb8()), grey),
            (
                "grey",
                DynamicImage::ImageLuma8(rgba_image.to_luma8()),
                rgba_image.to_luma8().into_raw(),
            ),
            ("grey16", grey16.clone(), grey16.to_luma8().into_raw()),
            ("grey_alpha", grey_alpha, red),
        ];
        for (name, img, expected) in cases {
            let path = dir.path().join(format!("{name}.png"));
            img.save(&path)?;
            assert_eq!(read_grayscale(&path)?, (5, 3, expected), "{name}");
        }
        // Cut short: the error names the file.
        let bytes = std::fs::read(dir.path().join("rgba.png"))?;
        let cut = dir.path().join("cut.png");
        write(&cut, &bytes[..bytes.len() / 2])?;
        let err = read_grayscale(&cut).err().ok_or("a cut PNG reads")?;
        assert!(err.to_string().contains("cut.png"), "{err}");
        Ok(())
    }

    #[test]
    fn png_and_grayscale() -> Result<(), FormatError> {
        let dir = tmp()?;
        let m = OccupancyMap {
            width: 3,
            height: 2,
            resolution_m: 0.1,
            origin: Pose2::IDENTITY,
            cells: vec![100, 0, -1, 50, 19, 65],
        };
        let png = dir.path().join("m.png");
        write_png(&png, &m)?;
        let (w, h, px) = read_grayscale(&png)?;
        assert_eq!((w, h), (3, 2));
        assert_eq!(px, vec![205, 254, 0, 0, 254, 205]);
        // A YAML may name a PNG.
        let yaml = dir.path().join("p.yaml");
        write(&yaml, b"image: m.png\nresolution: 0.1\norigin: [0, 0, 0]\n")?;
        assert_eq!(read_map(&yaml)?.cells, vec![100, 0, -1, -1, 0, 100]);
        // colour PNGs average their channels
        let rgb = image::RgbImage::from_raw(2, 1, vec![255, 0, 0, 90, 90, 90])
            .map(DynamicImage::ImageRgb8);
        let path = dir.path().join("c.png");
        if let Some(rgb) = rgb {
            rgb.save(&path)
                .map_err(|e| FormatError::invalid(&path, Location::None, e.to_string()))?;
        }
        assert_eq!(read_grayscale(&path)?.2, vec![85, 90]);
        let bad = dir.path().join("bad.png");
        write(&bad, b"\x89PNG\r\n\x1a\ngarbage")?;
        assert!(
            read_grayscale(&bad)
                .err()
                .is_some_and(|e| e.to_string().contains("bad.png"))
        );
        let empty = OccupancyMap {
            width: 0,
            height: 0,
            resolution_m: 0.1,
            origin: Pose2::IDENTITY,
            cells: vec![],
        };
        assert!(write_png(&dir.path().join("e.png"), &empty).is_err());
        let wrong = OccupancyMap {
            cells: vec![0; 5],
            ..m
        };
        assert!(write_map(&dir.path().join("w.yaml"), &wrong).is_err());
        assert!(!dir.path().join("w.pgm").exists());
        Ok(())
    }

    #[test]
    fn writes_map_saver_files() -> Result<(), FormatError> {
        let dir = tmp()?;
        let m = OccupancyMap {
            width: 2,
            height: 2,
            resolution_m: 0.05,
            origin: Pose2::new(-3.5, 1.25, 0.5),
            cells: vec![100, 0, -1, 42],
        };
        let yaml = dir.path().join("my map.yaml");
        write_map(&yaml, &m)?;
        let pgm =
            std::fs::read(dir.path().join("my map.pgm")).map_err(|e| FormatError::io(&yaml, e))?;
        assert!(pgm.starts_with(b"P5\n"));
        assert!(pgm.ends_with(&[205, 205, 0, 254]));
        let text = std::fs::read_to_string(&yaml).map_err(|e| FormatError::io(&yaml, e))?;
        assert!(
            text.contains("image: \"my map.pgm\"\n") && text.contains("origin: [-3.5, 1.25, 0.5]"),
            "{text}"
        );
        assert!(
            text.contains("negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")
        );
        let back = read_map(&yaml)?;
        assert_eq!(back.cells, vec![100, 0, -1, -1]);
        assert_eq!(back.origin, m.origin);
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn trinary_round_trip(
            w in 1usize..30,
            h in 1usize..30,
            seed in proptest::collection::vec(0u8..3, 900),
            res in 0.001f64..2.0,
            origin in proptest::array::uniform3(-100.0f64..100.0),
            png in any::<bool>(),
        ) {
            let cells: Vec<i8> = seed[..w * h].iter().map(|s| [-1, 0, 100][*s as usize]).collect();
            let map = OccupancyMap { width: w, height: h, resolution_m: res, origin: Pose2::new(origin[0], origin[1], origin[2]), cells };
            let dir = tempfile::tempdir().map_err(|e| TestCaseError::fail(e.to_string()))?;
            let yaml = dir.path().join("map.yaml");
            write_map(&yaml, &map).map_err(|e| TestCaseError::fail(e.to_string()))?;
            if png {
                write_png(&dir.path().join("map.png"), &map).map_err(|e| TestCaseError::fail(e.to_string()))?;
                let text = format!("image: map.png\nresolution: {res}\norigin: [{}, {}, {}]\n", map.origin.x, map.origin.y, map.origin.theta);
                std::fs::write(&yaml, text).map_err(|e| TestCaseError::fail(e.to_string()))?;
            }
            let back = read_map(&yaml).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(back, map);
        }
    }
}
