//! Helpers of the PCD tests: paths, error texts, a sample file and cloud comparison.

use crate::{FormatError, PointCloud};
use std::path::Path;

pub(super) fn p(s: &str) -> &Path {
    Path::new(s)
}

pub(super) fn err_text(r: Result<PointCloud, FormatError>) -> String {
    match r {
        Ok(c) => panic!("expected an error, got {} points", c.len()),
        Err(e) => e.to_string(),
    }
}

pub(super) const ASCII: &str = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n\
    FIELDS x y z normal_x label\nSIZE 4 4 4 4 2\nTYPE F F F F U\nCOUNT 1 1 1 1 1\n\
    WIDTH 3\nHEIGHT 1\nVIEWPOINT 1 2 3 1 0 0 0\nPOINTS 3\nDATA ascii\n\
    1 2 3 0.5 7\nnan nan nan 0 0\n-1.5 0 1e3 -0.25 65535\n";

pub(super) fn binary_file(header_fields: &str, n: usize, body: &[u8], encoding: &str) -> Vec<u8> {
    let mut v =
        format!("{header_fields}WIDTH {n}\nHEIGHT 1\nPOINTS {n}\nDATA {encoding}\n").into_bytes();
    v.extend_from_slice(body);
    v
}

/// Compares clouds bit for bit (NaN == NaN), the viewpoint to rounding.
pub(super) fn same(a: &PointCloud, b: &PointCloud) -> bool {
    let pts = a.points.len() == b.points.len()
        && a.points.iter().zip(&b.points).all(|(p, q)| {
            p.iter()
                .zip(q)
                .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
        });
    let chans = a.channels.len() == b.channels.len()
        && a.channels.iter().zip(&b.channels).all(|(c, d)| {
            c.name == d.name
                && c.kind == d.kind
                && c.values
                    .iter()
                    .zip(&d.values)
                    .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
                && c.values.len() == d.values.len()
        });
    let vp = (a.viewpoint.translation.vector - b.viewpoint.translation.vector).norm() < 1e-9
        && a.viewpoint.rotation.angle_to(&b.viewpoint.rotation) < 1e-9;
    pts && chans && vp && a.width == b.width && a.height == b.height
}
