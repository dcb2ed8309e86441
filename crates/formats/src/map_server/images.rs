//! Images read as 8-bit grey values: PNG row by row, every other kind through `image`.

use crate::{FormatError, Location};
use image::{DynamicImage, ImageReader};
use std::path::Path;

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
    // Deflate expands at most 1032-fold: a header claiming more pixels than the file could
    // hold is corrupt, and is refused before anything is sized by it.
    let file_len = std::fs::metadata(path)
        .map_err(|e| FormatError::io(path, e))?
        .len();
    let raw_len = (width as u64 * channels as u64 + 1) * height as u64;
    if raw_len > 1032 * file_len + 4096 {
        return Err(FormatError::invalid(
            path,
            Location::None,
            format!(
                "cannot decode the image: {width} x {height} pixels cannot come out of a file \
                 of {file_len} bytes"
            ),
        ));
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

#[cfg(test)]
mod tests {
    use super::super::test_support::{tmp, write};
    use super::super::{OccupancyMap, read_map, write_map, write_png};
    use super::{grey_of_rgb, read_grayscale};
    use crate::{FormatError, Location};
    use hybridmap_geometry::Pose2;
    use image::DynamicImage;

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
}
