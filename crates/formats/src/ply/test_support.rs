//! Helpers of the PLY tests: paths, error texts and sample files.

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

pub(super) const ASCII: &str = "ply\nformat ascii 1.0\ncomment made by hand\nobj_info nothing\n\
    element face 2\nproperty list uchar int vertex_indices\n\
    element vertex 3\nproperty double x\nproperty float y\nproperty float z\n\
    property uchar red\nproperty uint8 green\nproperty uchar blue\nproperty int16 label\n\
    element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n\
    3 0 1 2\n4 0 1 2 0\n\
    0 0 0 255 0 0 -3\n1.5 2 3 0 255 0 7\nnan 1 1 0 0 255 0\n\
    0 1\n";

pub(super) fn binary(big: bool, with_faces: bool) -> Vec<u8> {
    let fmt = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut v = format!(
        "ply\nformat {fmt} 1.0\n{}element vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty ushort intensity\nend_header\n",
        if with_faces { "element face 2\nproperty list uchar uint vertex_indices\nproperty uchar flags\n" } else { "" }
    )
    .into_bytes();
    macro_rules! put {
        ($x:expr) => {
            v.extend_from_slice(&if big {
                $x.to_be_bytes()
            } else {
                $x.to_le_bytes()
            })
        };
    }
    if with_faces {
        v.push(2);
        put!(7u32);
        put!(8u32);
        v.push(1);
        v.push(0);
        v.push(9);
    }
    for i in 0..2u16 {
        put!(f32::from(i));
        put!(2.5f32);
        put!(-1.0f32);
        put!(1000u16 + i);
    }
    v
}
