//! Label images: a 16-bit greyscale PNG whose every pixel holds an id (a room's, say),
//! 0 = none. Rows are stored top row first, as images are.

use crate::atomic::write_bytes_atomically;
use crate::{FormatError, Location};
use image::{DynamicImage, ImageBuffer, ImageFormat, ImageReader, Luma, Rgb};
use std::io::Cursor;
use std::path::Path;

/// Writes `labels` (`width * height` ids, row-major, top row first) as a 16-bit greyscale
/// PNG, atomically. Ids above 65535 are an error.
pub fn write_label_png(
    path: &Path,
    width: usize,
    height: usize,
    labels: &[u32],
) -> Result<(), FormatError> {
    let png = label_png(path, width, height, labels)?;
    write_bytes_atomically(path, &png)
}

/// The bytes [`write_label_png`] writes to `path` (which errors name), to encode apart from
/// writing.
pub fn label_png(
    path: &Path,
    width: usize,
    height: usize,
    labels: &[u32],
) -> Result<Vec<u8>, FormatError> {
    check_size(path, width, height, labels)?;
    let mut pixels = Vec::with_capacity(labels.len());
    for &l in labels {
        let v = u16::try_from(l).map_err(|_| {
            FormatError::invalid(
                path,
                Location::None,
                format!("label {l} does not fit 16 bits"),
            )
        })?;
        pixels.push(v);
    }
    let buffer: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_raw(width as u32, height as u32, pixels).ok_or_else(|| {
            FormatError::invalid(path, Location::None, "image buffer size mismatch")
        })?;
    encode_png(path, DynamicImage::ImageLuma16(buffer))
}

/// An error unless `labels` fill a non-empty `width` x `height` image.
fn check_size(path: &Path, width: usize, height: usize, labels: &[u32]) -> Result<(), FormatError> {
    if labels.len() != width * height || width == 0 || height == 0 {
        return Err(FormatError::invalid(
            path,
            Location::None,
            format!("{} labels for a {width} x {height} image", labels.len()),
        ));
    }
    Ok(())
}

/// An image's PNG bytes; errors name `path`.
fn encode_png(path: &Path, image: DynamicImage) -> Result<Vec<u8>, FormatError> {
    let mut png = Cursor::new(Vec::new());
    image.write_to(&mut png, ImageFormat::Png).map_err(|e| {
        FormatError::invalid(path, Location::None, format!("cannot encode PNG: {e}"))
    })?;
    Ok(png.into_inner())
}

/// A colour picture of `labels` (as [`label_png`] takes them) for a person to look at: an
/// 8-bit RGB PNG whose every pixel is `colour(label)`. A 16-bit id image shows as black in
/// most viewers; this one beside it shows the regions.
pub fn label_preview_png(
    path: &Path,
    width: usize,
    height: usize,
    labels: &[u32],
    colour: impl Fn(u32) -> [u8; 3],
) -> Result<Vec<u8>, FormatError> {
    check_size(path, width, height, labels)?;
    let pixels: Vec<u8> = labels.iter().flat_map(|&l| colour(l)).collect();
    let buffer: ImageBuffer<Rgb<u8>, Vec<u8>> =
        ImageBuffer::from_raw(width as u32, height as u32, pixels).ok_or_else(|| {
            FormatError::invalid(path, Location::None, "image buffer size mismatch")
        })?;
    encode_png(path, DynamicImage::ImageRgb8(buffer))
}

/// Reads a label image: `(width, height, labels)`, top row first. 16-bit grey images keep
/// their values; 8-bit ones too; colour images give `r << 16 | g << 8 | b` (so that each
/// colour of a false-colour segmentation is one label, black being none).
pub fn read_label_png(path: &Path) -> Result<(usize, usize, Vec<u32>), FormatError> {
    let img = ImageReader::open(path)
        .map_err(|e| FormatError::io(path, e))?
        .with_guessed_format()
        .map_err(|e| FormatError::io(path, e))?
        .decode()
        .map_err(|e| {
            FormatError::invalid(
                path,
                Location::None,
                format!("cannot decode the image: {e}"),
            )
        })?;
    let (width, height) = (img.width() as usize, img.height() as usize);
    let labels = if img.color().has_color() {
        img.to_rgb8()
            .pixels()
            .map(|p| u32::from(p[0]) << 16 | u32::from(p[1]) << 8 | u32::from(p[2]))
            .collect()
    } else if img.color().bytes_per_pixel() / img.color().channel_count().max(1) >= 2 {
        img.to_luma16()
            .into_raw()
            .into_iter()
            .map(u32::from)
            .collect()
    } else {
        img.to_luma8()
            .into_raw()
            .into_iter()
            .map(u32::from)
            .collect()
    };
    Ok((width, height, labels))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_round_trip_through_sixteen_bits() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("rooms.png");
        let labels: Vec<u32> = (0..12).map(|i| i * 5000).collect();
        write_label_png(&path, 4, 3, &labels).expect("write");
        assert_eq!(read_label_png(&path).expect("read"), (4, 3, labels));
        let too_big = write_label_png(&path, 1, 1, &[70_000]);
        assert!(too_big.is_err());
        let garbled = dir.path().join("bad.png");
        std::fs::write(&garbled, b"\x89PNG\r\n\x1a\nnot really").expect("write");
        let e = read_label_png(&garbled).expect_err("garbled");
        assert!(e.to_string().contains("bad.png"), "{e}");
    }
}
