//! Writing maps as `map_saver` does: a PGM and its YAML file, or a PNG.

use super::OccupancyMap;
use crate::atomic::{write_atomically, write_bytes_atomically};
use crate::{FormatError, Location};
use std::path::Path;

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
/// YAML (`image` is the file name only), both atomically. See the [module docs](super).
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
    use super::super::read_map;
    use super::super::test_support::tmp;
    use super::{write_map, write_png};
    use crate::FormatError;
    use crate::map_server::OccupancyMap;
    use hybridmap_geometry::Pose2;
    use proptest::prelude::*;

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
