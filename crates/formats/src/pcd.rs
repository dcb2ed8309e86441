//! Point Cloud Library PCD files (header versions 0.5 to 0.7; `ascii`, `binary` and
//! `binary_compressed` data).
//!
//! # Reading
//!
//! Any field layout is accepted as long as `x`, `y` and `z` exist (each with `COUNT 1`, of any
//! type and in any order). Every other field becomes a [`Channel`]; a field with `COUNT k > 1`
//! becomes `k` channels named `NAME_0` .. `NAME_{k-1}`; fields named `_` (padding) are
//! skipped. Types: `F` with `SIZE` 4 or 8, `I`/`U` with `SIZE` 1, 2, 4 or 8; 8-byte integers
//! are kept as [`ScalarKind::F64`](crate::ScalarKind::F64) channels (exact up to 2^53).
//! A point may hold at most 65536 values (the sum of the `COUNT`s): a corrupt `COUNT` is an
//! error, not gigabytes reserved for the channels it announces.
//!
//! Fields named `rgb` or `rgba` stored as `F 4` hold PCL's float-packed colour: their bit
//! pattern is kept, as the `u32` value of those bits in a [`ScalarKind::U32`](crate::ScalarKind::U32) channel (so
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

mod ascii;
mod binary;
mod header;
mod layout;
#[cfg(test)]
mod test_support;
mod writer;

use crate::atomic::write_atomically;
use crate::{Channel, CloudView, FormatError, Location, PointCloud};
use ascii::read_ascii;
use binary::{read_binary, read_binary_compressed};
use header::parse_header;
use layout::Layout;
use std::path::Path;
use writer::{check_cloud, write_body};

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
        PcdEncoding::Binary => read_binary(bytes, data, &header, &layout, name, &mut cloud)?,
        PcdEncoding::BinaryCompressed => {
            read_binary_compressed(bytes, data, &header, &layout, name, &mut cloud)?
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

#[cfg(test)]
mod tests {
    use super::parse_pcd;
    use super::test_support::{ASCII, binary_file, err_text, p};
    use proptest::prelude::*;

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

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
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
