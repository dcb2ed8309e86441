//! Fuzz-style property tests, the stable-Rust replacement for cargo-fuzz: every reader of
//! this crate is fed arbitrary bytes and valid files (written by the crate's own writers)
//! changed by [`common::mutate`], and must return, `Ok` or `Err`, without panicking, without
//! hanging and without allocating out of proportion to its input.
//!
//! What each property checks of a call, besides that it returned:
//!
//! * it took less than [`CALL_LIMIT`] (inputs are at most a few kilobytes: a reader that
//!   takes seconds on them loops on something the input says, not on the input);
//! * an error names the file it is about (its `Display` contains the path, and the path is
//!   one of the files read), says what was wrong (a non-empty message), and its location
//!   lies inside that file: line `n` with `1 <= n <= lines + 1`, byte `b <= length`;
//! * a cloud read is consistent (every channel has one value per point, `width * height` is
//!   the point count) and no larger than its input can encode ([`max_values`]); a grey or
//!   label image has `width * height` pixels.
//!
//! `PROPTEST_CASES=10000` runs every property 10000 times instead of 256. A case that aborts
//! the process (an allocation failure, a stack overflow) gives no proptest report: run with
//! `HYBRIDMAP_FUZZ_TRACE=<dir>` and the input of the last case of each property is in
//! `<dir>/<property>.last`. To catch allocations the kernel would grant without touching
//! memory, run the long run under a memory limit, e.g. `ulimit -v 8000000`.
//!
//! Failing inputs found are kept below as named regression tests.

mod common;

use common::mutate::{self, Bytes, arbitrary_bytes, mutated, mutations};
use common::{config, trace};
use hybridmap_formats::carmen::{self, CarmenLog, ParseMode};
use hybridmap_formats::map_server::{self, OccupancyMap};
use hybridmap_formats::motion_limits::MotionLimits;
use hybridmap_formats::pcd::{self, PcdEncoding};
use hybridmap_formats::ply::{self, PlyEncoding};
use hybridmap_formats::tum::{self, StampedPose};
use hybridmap_formats::{
    FormatError, Location, PointCloud, ScalarKind, label_image, lzf, read_cloud, xyz,
};
use hybridmap_geometry::Pose2;
use hybridmap_geometry::nalgebra::{Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::sample::select;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The longest any one call may take on these small inputs.
const CALL_LIMIT: Duration = Duration::from_secs(10);

/// Cases per property unless `PROPTEST_CASES` says otherwise.
const CASES: u32 = 256;

/// The most values (3 per point, plus one per point and channel) a cloud read from `len`
/// bytes may hold: a value takes at least one byte of text or binary data, and LZF (PCD's
/// `binary_compressed`) expands its input at most 88-fold (3 bytes make 264).
fn max_values(len: usize) -> usize {
    100 * len + 64
}

/// The most channels a cloud read from `len` bytes may have: one per header line or column
/// at most, and for PCD up to the 65536 values a point may hold (`COUNT` can turn a short
/// header into many channels of no points).
fn max_channels(len: usize) -> usize {
    len + 65536
}

// ---------------------------------------------------------------------------------------
// Checks shared by the properties.
// ---------------------------------------------------------------------------------------

fn fail(message: String) -> TestCaseError {
    TestCaseError::fail(message)
}

/// Lines of a text for location checks: the 1-based line numbers a reader may report are
/// `1..=newlines + 1`.
fn line_count(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count() + 1
}

/// A file a reader was given: its path and (where the error locations refer to them) its
/// bytes.
struct Input<'a> {
    path: &'a Path,
    bytes: Option<&'a [u8]>,
}

impl<'a> Input<'a> {
    fn new(path: &'a Path, bytes: &'a [u8]) -> Self {
        Input {
            path,
            bytes: Some(bytes),
        }
    }

    /// A file whose error locations are not in the bytes given (gzip: lines of the
    /// decompressed text).
    fn opaque(path: &'a Path) -> Self {
        Input { path, bytes: None }
    }
}

/// Checks an error: it names one of `inputs` (or, with `other_ok`, a file it returns true
/// for), says what was wrong, and its location lies inside that file.
fn check_error_with(
    e: &FormatError,
    inputs: &[Input<'_>],
    other_ok: impl Fn(&Path) -> bool,
) -> Result<(), TestCaseError> {
    let text = e.to_string();
    let shown = e.path().display().to_string();
    if !text.contains(&shown) || shown.is_empty() {
        return Err(fail(format!("the error does not name its file: {text:?}")));
    }
    if e.message().trim().is_empty() {
        return Err(fail(format!("the error says nothing: {text:?}")));
    }
    let Some(input) = inputs.iter().find(|i| i.path == e.path()) else {
        if other_ok(e.path()) {
            return Ok(());
        }
        return Err(fail(format!(
            "the error names a file that was not read: {text:?}"
        )));
    };
    if let Some(bytes) = input.bytes {
        match e.location() {
            Location::Line(n) if n == 0 || n > line_count(bytes) => {
                return Err(fail(format!(
                    "line {n} is outside the file's {} lines: {text:?}",
                    line_count(bytes)
                )));
            }
            Location::Byte(b) if b > bytes.len() as u64 => {
                return Err(fail(format!(
                    "byte {b} is past the file's {} bytes: {text:?}",
                    bytes.len()
                )));
            }
            _ => {}
        }
    }
    Ok(())
}

fn check_error(e: &FormatError, inputs: &[Input<'_>]) -> Result<(), TestCaseError> {
    check_error_with(e, inputs, |_| false)
}

/// Runs a reader, failing the case if it takes longer than [`CALL_LIMIT`].
fn timed<T>(what: &str, call: impl FnOnce() -> T) -> Result<T, TestCaseError> {
    let start = Instant::now();
    let out = call();
    let took = start.elapsed();
    if took > CALL_LIMIT {
        return Err(fail(format!(
            "{what} took {took:?} on a small input (limit {CALL_LIMIT:?})"
        )));
    }
    Ok(out)
}

/// Checks a cloud read from `len` bytes: consistent, and no larger than the input encodes.
fn check_cloud(cloud: &PointCloud, len: usize) -> Result<(), TestCaseError> {
    let n = cloud.points.len();
    if let Some(ch) = cloud.channels.iter().find(|c| c.values.len() != n) {
        return Err(fail(format!(
            "channel `{}` has {} values for {n} points",
            ch.name,
            ch.values.len()
        )));
    }
    if cloud.width.checked_mul(cloud.height) != Some(n) {
        return Err(fail(format!(
            "{} x {} organization for {n} points",
            cloud.width, cloud.height
        )));
    }
    let values = n * (3 + cloud.channels.len());
    if values > max_values(len) || cloud.channels.len() > max_channels(len) {
        return Err(fail(format!(
            "{n} points of {} channels from {len} bytes",
            cloud.channels.len()
        )));
    }
    Ok(())
}

/// Checks a cloud reader's result.
fn check_cloud_result(
    r: &Result<PointCloud, FormatError>,
    path: &Path,
    bytes: &[u8],
) -> Result<(), TestCaseError> {
    match r {
        Ok(cloud) => check_cloud(cloud, bytes.len()),
        Err(e) => check_error(e, &[Input::new(path, bytes)]),
    }
}

/// Checks an image reader's `(width, height, pixels)`.
fn check_image<T>(
    r: &Result<(usize, usize, Vec<T>), FormatError>,
    inputs: &[Input<'_>],
) -> Result<(), TestCaseError> {
    match r {
        Ok((w, h, px)) if w.checked_mul(*h) != Some(px.len()) => {
            Err(fail(format!("a {w} x {h} image of {} pixels", px.len())))
        }
        Ok(_) => Ok(()),
        Err(e) => check_error(e, inputs),
    }
}

fn io_fail(e: impl std::fmt::Display) -> TestCaseError {
    fail(format!("test setup: {e}"))
}

/// A fresh temporary folder for one case.
fn tmp() -> Result<tempfile::TempDir, TestCaseError> {
    tempfile::tempdir().map_err(io_fail)
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), TestCaseError> {
    std::fs::write(path, bytes).map_err(io_fail)
}

/// Builds a seed: `write` writes a file into a temporary folder, whose bytes are returned.
/// Seeds are built once per property, outside the cases: a writer failing is a broken test.
fn written(file: &str, write: impl FnOnce(&Path) -> Result<(), FormatError>) -> Vec<u8> {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join(file);
    write(&path).expect("the writer writes the seed");
    std::fs::read(&path).expect("the seed reads back")
}

// ---------------------------------------------------------------------------------------
// CARMEN logs.
// ---------------------------------------------------------------------------------------

/// A log with every supported message, as [`carmen::write_log`] writes it (the motion is
/// plausible, so the seed reads back whole in both modes).
fn carmen_log() -> CarmenLog {
    let ranges = |n: usize| -> String {
        (0..n)
            .map(|i| format!("{}", 1.0 + i as f64 * 0.25))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let text = format!(
        "# a hand-made log\n\
         PARAM robot_front_laser_max 81.9 1000.0 host 1000.0\n\
         ODOM 0.0 0.0 0.0 0.1 0.2 0.3 1000.0 radish 1000.05\n\
         FLASER 5 {} 0.1 0.0 0.0 0.0 0.0 0.0 1000.1 radish 1000.15\n\
         ODOM 0.05 0.01 0.02 0.1 0.2 0.3 1000.2 radish 1000.25\n\
         RLASER 4 {} 0.0 0.0 3.1 0.05 0.01 0.02 1000.3\n\
         ROBOTLASER1 0 -1.5707 3.1415 0.7853 81.9 0.01 0 5 {} 2 10 20 0.1 0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.5 0.3 0.2 1000.4 radish 1000.45\n\
         RAWLASER2 0 -1.0 2.0 0.5 30.0 0.01 0 5 {} 0 1000.5 radish 1000.55\n\
         ODOM 0.1 0.02 0.04 0.1 0.2 0.3 1000.6 radish 1000.65\n",
        ranges(5),
        ranges(4),
        ranges(5),
        ranges(5)
    );
    carmen::parse_log(text.as_bytes(), Path::new("seed.clf"), ParseMode::Strict)
        .expect("the hand-made log parses")
}

fn carmen_seeds() -> Vec<Vec<u8>> {
    let log = carmen_log();
    let full = written("seed.clf", |p| carmen::write_log(p, &log));
    // A short log too: mutations of it change a larger share of the lines.
    let short = CarmenLog {
        messages: log.messages[..3].to_vec(),
        ..CarmenLog::default()
    };
    vec![full, written("short.clf", |p| carmen::write_log(p, &short))]
}

fn gz_seeds() -> Vec<Vec<u8>> {
    let log = carmen_log();
    vec![written("seed.clf.gz", |p| carmen::write_log(p, &log))]
}

/// Parses a log from memory in `mode` and checks the result and every warning.
fn check_carmen(bytes: &[u8], mode: ParseMode) -> Result<(), TestCaseError> {
    let name = Path::new("fuzz.clf");
    let r = timed("carmen::parse_log", || carmen::parse_log(bytes, name, mode))?;
    check_carmen_result(&r, &[Input::new(name, bytes)], mode)
}

fn check_carmen_result(
    r: &Result<CarmenLog, FormatError>,
    inputs: &[Input<'_>],
    mode: ParseMode,
) -> Result<(), TestCaseError> {
    match r {
        Ok(log) => {
            if mode == ParseMode::Strict && !log.warnings.is_empty() {
                return Err(fail(format!(
                    "strict mode gave warnings: {}",
                    log.warnings[0]
                )));
            }
            for w in &log.warnings {
                check_error(w, inputs)?;
            }
            Ok(())
        }
        Err(e) => check_error(e, inputs),
    }
}

/// Reads a (gzip-compressed or plain) log file written with `bytes`.
fn check_carmen_file(bytes: &[u8], mode: ParseMode) -> Result<(), TestCaseError> {
    let dir = tmp()?;
    let path = dir.path().join("fuzz.clf.gz");
    write_file(&path, bytes)?;
    let r = timed("carmen::read_log", || carmen::read_log(&path, mode))?;
    let gz = bytes.starts_with(&[0x1f, 0x8b]);
    let input = if gz {
        Input::opaque(&path)
    } else {
        Input::new(&path, bytes)
    };
    check_carmen_result(&r, &[input], mode)
}

/// The bytes of a gzip stream: the magic, then arbitrary bytes.
fn gz_arbitrary() -> impl Strategy<Value = Bytes> {
    arbitrary_bytes(200).prop_map(|Bytes(mut b)| {
        b.splice(0..0, [0x1f, 0x8b, 8]);
        Bytes(b)
    })
}

proptest! {
    #![proptest_config(config(CASES))]

    /// Arbitrary bytes as a CARMEN log, lenient and strict.
    #[test]
    fn carmen_arbitrary(Bytes(bytes) in arbitrary_bytes(512)) {
        trace("carmen_arbitrary", &bytes);
        check_carmen(&bytes, ParseMode::Lenient)?;
        check_carmen(&bytes, ParseMode::Strict)?;
    }

    /// Mutated logs, lenient: malformed lines become warnings naming their line, or the log
    /// is refused with an error naming the file.
    #[test]
    fn carmen_mutated_lenient((_seed, Bytes(bytes)) in mutated(carmen_seeds())) {
        trace("carmen_mutated_lenient", &bytes);
        check_carmen(&bytes, ParseMode::Lenient)?;
    }

    /// Mutated logs, strict: the first malformed line is an error naming it.
    #[test]
    fn carmen_mutated_strict((_seed, Bytes(bytes)) in mutated(carmen_seeds())) {
        trace("carmen_mutated_strict", &bytes);
        check_carmen(&bytes, ParseMode::Strict)?;
    }

    /// A gzip magic followed by arbitrary bytes, read from a file with `read_log`.
    #[test]
    fn carmen_gzip_arbitrary(Bytes(bytes) in gz_arbitrary()) {
        trace("carmen_gzip_arbitrary", &bytes);
        check_carmen_file(&bytes, ParseMode::Lenient)?;
    }

    /// A gzip-compressed log, mutated, read from a file in both modes.
    #[test]
    fn carmen_gzip_mutated((_seed, Bytes(bytes)) in mutated(gz_seeds())) {
        trace("carmen_gzip_mutated", &bytes);
        check_carmen_file(&bytes, ParseMode::Lenient)?;
        check_carmen_file(&bytes, ParseMode::Strict)?;
    }
}

// ---------------------------------------------------------------------------------------
// Point clouds: PCD, PLY, XYZ and `read_cloud`.
// ---------------------------------------------------------------------------------------

/// An organized 3 x 2 cloud with channels of several kinds, a NaN point and a viewpoint.
fn sample_cloud() -> PointCloud {
    let mut c = PointCloud::from_points(vec![
        [1.0, 2.0, 3.0],
        [-1.5, 0.25, 1000.0],
        [f32::NAN, f32::NAN, f32::NAN],
        [0.0, -0.0, 1e-3],
        [123.456, -7.5, 2.0],
        [4.0, 5.0, 6.0],
    ]);
    c.width = 3;
    c.height = 2;
    c.set_channel(
        "label",
        ScalarKind::U16,
        vec![7.0, 0.0, 65535.0, 1.0, 2.0, 3.0],
    );
    c.set_channel(
        "intensity",
        ScalarKind::F32,
        vec![0.5, -0.25, 1e6, 0.0, 3.5, 9.0],
    );
    c.set_channel(
        "rgb",
        ScalarKind::U32,
        vec![f64::from(0x00ff_8040u32), 0.0, 1.0, 2.0, 3.0, 4.0],
    );
    c.set_channel(
        "ring",
        ScalarKind::I8,
        vec![-3.0, 0.0, 127.0, -128.0, 1.0, 2.0],
    );
    c.set_channel(
        "range",
        ScalarKind::F64,
        vec![1e-9, 2.5, 0.0, -1.0, 7.0, 8.0],
    );
    c.viewpoint = hybridmap_geometry::Isometry3::from_parts(
        Translation3::new(1.0, 2.0, 3.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.5),
    );
    c
}

/// PCD fields the writer never writes: `COUNT` above 1, `_` padding, 8-byte integers,
/// `WIDTH` omitted.
const PCD_HAND: &str = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n\
    FIELDS x y z normal _ id\nSIZE 4 4 4 4 1 8\nTYPE F F F F U I\nCOUNT 1 1 1 3 2 1\n\
    POINTS 2\nDATA ascii\n1 2 3 0.1 0.2 0.3 0 0 -9\n4 5 6 1 0 0 255 255 9007199254740992\n";

fn pcd_seeds() -> Vec<Vec<u8>> {
    let c = sample_cloud();
    let mut seeds: Vec<Vec<u8>> = [
        PcdEncoding::Ascii,
        PcdEncoding::Binary,
        PcdEncoding::BinaryCompressed,
    ]
    .into_iter()
    .map(|enc| written("seed.pcd", |p| pcd::write_pcd(p, &c, enc)))
    .collect();
    // The hand-made layout, in each encoding (the writer keeps COUNT-split channels apart,
    // so the ascii text is the seed and the others are written from what it reads as).
    let hand = pcd::parse_pcd(PCD_HAND.as_bytes(), Path::new("hand.pcd")).expect("hand PCD");
    seeds.push(PCD_HAND.as_bytes().to_vec());
    for enc in [PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
        seeds.push(written("hand.pcd", |p| pcd::write_pcd(p, &hand, enc)));
    }
    seeds
}

fn check_pcd(bytes: &[u8]) -> Result<(), TestCaseError> {
    let name = Path::new("fuzz.pcd");
    let r = timed("pcd::parse_pcd", || pcd::parse_pcd(bytes, name))?;
    check_cloud_result(&r, name, bytes)
}

/// A PLY file with a `face` list element before the vertices and one after, in ASCII.
const PLY_HAND: &str = "ply\nformat ascii 1.0\ncomment made by hand\nobj_info none\n\
    element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\n\
    element vertex 3\nproperty float x\nproperty double y\nproperty int z\n\
    property list ushort float extra\nproperty uchar red\n\
    element edge 1\nproperty int a\nproperty int b\nend_header\n\
    3 0 1 2 7\n4 0 1 2 0 9\n\
    1 2 3 2 0.5 0.25 255\n1.5 -2 -3 0 0\nnan inf 0 1 9 12\n0 1\n";

/// The same layout as [`PLY_HAND`] in binary: face (list, uchar), vertex (float x, double
/// y, int z, list ushort float, uchar red), edge (int a, int b).
fn ply_hand_binary(big: bool) -> Vec<u8> {
    let format = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let header = PLY_HAND
        .split("end_header\n")
        .next()
        .unwrap_or_default()
        .replace("format ascii", &format!("format {format}"));
    let mut v = format!("{header}end_header\n").into_bytes();
    macro_rules! put {
        ($x:expr) => {
            if big {
                v.extend_from_slice(&$x.to_be_bytes())
            } else {
                v.extend_from_slice(&$x.to_le_bytes())
            }
        };
    }
    for (list, flags) in [(&[0i32, 1, 2][..], 7u8), (&[0, 1, 2, 0][..], 9)] {
        put!(list.len() as u8);
        for &i in list {
            put!(i);
        }
        put!(flags);
    }
    for (x, y, z, extra, red) in [
        (1.0f32, 2.0f64, 3i32, &[0.5f32, 0.25][..], 255u8),
        (1.5, -2.0, -3, &[][..], 0),
        (f32::NAN, f64::INFINITY, 0, &[9.0][..], 12),
    ] {
        put!(x);
        put!(y);
        put!(z);
        put!(extra.len() as u16);
        for &e in extra {
            put!(e);
        }
        put!(red);
    }
    put!(0i32);
    put!(1i32);
    v
}

fn ply_seeds() -> Vec<Vec<u8>> {
    let mut c = sample_cloud();
    // PLY has no organization.
    c.width = c.points.len();
    c.height = 1;
    let mut seeds: Vec<Vec<u8>> = [
        PlyEncoding::Ascii,
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ]
    .into_iter()
    .map(|enc| written("seed.ply", |p| ply::write_ply(p, &c, enc)))
    .collect();
    seeds.push(PLY_HAND.as_bytes().to_vec());
    seeds.push(ply_hand_binary(false));
    seeds.push(ply_hand_binary(true));
    seeds
}

fn check_ply(bytes: &[u8]) -> Result<(), TestCaseError> {
    let name = Path::new("fuzz.ply");
    let r = timed("ply::parse_ply", || ply::parse_ply(bytes, name))?;
    check_cloud_result(&r, name, bytes)
}

fn xyz_seeds() -> Vec<Vec<u8>> {
    let c = sample_cloud();
    let mut plain = PointCloud::from_points(c.points.clone());
    plain.points.truncate(3);
    plain.width = 3;
    vec![
        written("seed.xyz", |p| xyz::write_xyz(p, &c)),
        written("plain.xyz", |p| xyz::write_xyz(p, &plain)),
        b"# x, y, z\n1,2,3\n\t4\t5\t6\n\n7 8 9\r\n".to_vec(),
    ]
}

fn check_xyz(bytes: &[u8]) -> Result<(), TestCaseError> {
    let name = Path::new("fuzz.xyz");
    let r = timed("xyz::parse_xyz", || xyz::parse_xyz(bytes, name))?;
    check_cloud_result(&r, name, bytes)
}

/// The file names `read_cloud` is tried under: every extension it knows, in another case,
/// one it does not and none.
const CLOUD_NAMES: &[&str] = &[
    "c.pcd", "c.PLY", "c.xyz", "c.txt", "c.pts", "c.ply", "c.Pcd", "c.las", "noext",
];

fn cloud_seeds() -> Vec<Vec<u8>> {
    let mut seeds = pcd_seeds();
    seeds.extend(ply_seeds());
    seeds.extend(xyz_seeds());
    seeds
}

proptest! {
    #![proptest_config(config(CASES))]

    /// Arbitrary bytes as a PCD file.
    #[test]
    fn pcd_arbitrary(Bytes(bytes) in arbitrary_bytes(512)) {
        trace("pcd_arbitrary", &bytes);
        check_pcd(&bytes)?;
    }

    /// Arbitrary bytes after a valid PCD header of each encoding: the data decoders get
    /// garbage of any length.
    #[test]
    fn pcd_arbitrary_data(
        encoding in select(&["ascii", "binary", "binary_compressed"][..]),
        points in select(&[0usize, 1, 2, 7, 1000, 4294967295][..]),
        Bytes(data) in arbitrary_bytes(300),
    ) {
        let mut bytes = format!(
            "FIELDS x y z rgb label\nSIZE 4 4 4 4 2\nTYPE F F F F U\nWIDTH {points}\n\
             DATA {encoding}\n"
        )
        .into_bytes();
        bytes.extend_from_slice(&data);
        trace("pcd_arbitrary_data", &bytes);
        check_pcd(&bytes)?;
    }

    /// Mutated PCD files: ascii, binary and binary_compressed from the writer, and a
    /// hand-made layout with `COUNT`, padding and 8-byte integers.
    #[test]
    fn pcd_mutated((_seed, Bytes(bytes)) in mutated(pcd_seeds())) {
        trace("pcd_mutated", &bytes);
        check_pcd(&bytes)?;
    }

    /// Arbitrary bytes as a PLY file.
    #[test]
    fn ply_arbitrary(Bytes(bytes) in arbitrary_bytes(512)) {
        trace("ply_arbitrary", &bytes);
        check_ply(&bytes)?;
    }

    /// Arbitrary bytes after a valid PLY header (with a list element) of each encoding.
    #[test]
    fn ply_arbitrary_body(
        format in select(&["ascii", "binary_little_endian", "binary_big_endian"][..]),
        faces in select(&[0usize, 1, 3, 4294967295][..]),
        vertices in select(&[0usize, 1, 2, 1000, 18446744073709551615][..]),
        Bytes(body) in arbitrary_bytes(300),
    ) {
        let mut bytes = format!(
            "ply\nformat {format} 1.0\nelement face {faces}\n\
             property list uint int vertex_indices\nelement vertex {vertices}\n\
             property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
             end_header\n"
        )
        .into_bytes();
        bytes.extend_from_slice(&body);
        trace("ply_arbitrary_body", &bytes);
        check_ply(&bytes)?;
    }

    /// Mutated PLY files: the writer's three encodings and hand-made files with list
    /// elements before and after the vertices.
    #[test]
    fn ply_mutated((_seed, Bytes(bytes)) in mutated(ply_seeds())) {
        trace("ply_mutated", &bytes);
        check_ply(&bytes)?;
    }

    /// Arbitrary bytes as an XYZ file.
    #[test]
    fn xyz_arbitrary(Bytes(bytes) in arbitrary_bytes(512)) {
        trace("xyz_arbitrary", &bytes);
        check_xyz(&bytes)?;
    }

    /// Mutated XYZ files.
    #[test]
    fn xyz_mutated((_seed, Bytes(bytes)) in mutated(xyz_seeds())) {
        trace("xyz_mutated", &bytes);
        check_xyz(&bytes)?;
    }

    /// `read_cloud` on any cloud file, mutated, under any file name: the extension picks
    /// the reader (the wrong one for the content, at times), and every error names the
    /// file.
    #[test]
    fn read_cloud_mutated(
        name in select(CLOUD_NAMES),
        (_seed, Bytes(bytes)) in mutated(cloud_seeds()),
    ) {
        let dir = tmp()?;
        let path = dir.path().join(name);
        write_file(&path, &bytes)?;
        trace("read_cloud_mutated", &bytes);
        let r = timed("read_cloud", || read_cloud(&path))?;
        check_cloud_result(&r, &path, &bytes)?;
    }
}

// ---------------------------------------------------------------------------------------
// LZF.
// ---------------------------------------------------------------------------------------

/// The output lengths `lzf::decompress` is asked for: small, the true one, and absurd.
fn lzf_len() -> impl Strategy<Value = usize> {
    prop_oneof![
        0usize..600,
        select(
            &[
                4096usize,
                1 << 20,
                u32::MAX as usize,
                usize::MAX / 2,
                usize::MAX
            ][..]
        ),
    ]
}

/// What the LZF seeds decompress to: text with repeats, a long run, a short period.
fn lzf_data() -> Vec<Vec<u8>> {
    let text = b"abcabcabcabc the quick brown fox jumps over the lazy dog abcabc".to_vec();
    let zeros = vec![0u8; 1000];
    let ramp: Vec<u8> = (0..700u32).map(|i| (i % 7) as u8).collect();
    vec![text, zeros, ramp]
}

fn lzf_seeds() -> Vec<Vec<u8>> {
    lzf_data().iter().map(|d| lzf::compress(d)).collect()
}

/// Checks a decompression: an output of exactly `len` bytes, or an error with a message
/// and an offset inside the input.
fn check_lzf(input: &[u8], len: usize) -> Result<(), TestCaseError> {
    let r = timed("lzf::decompress", || lzf::decompress(input, len))?;
    match r {
        Ok(out) if out.len() != len => {
            Err(fail(format!("asked for {len} bytes, got {}", out.len())))
        }
        Ok(_) => Ok(()),
        Err(e) if e.to_string().trim().is_empty() || e.offset(input.len()) > input.len() => {
            Err(fail(format!(
                "error {e:?} says nothing or points past the {} input bytes",
                input.len()
            )))
        }
        Err(_) => Ok(()),
    }
}

proptest! {
    #![proptest_config(config(CASES))]

    /// Arbitrary bytes as an LZF stream, asked for any output length.
    #[test]
    fn lzf_arbitrary(Bytes(bytes) in arbitrary_bytes(512), len in lzf_len()) {
        trace("lzf_arbitrary", &bytes);
        check_lzf(&bytes, len)?;
    }

    /// Mutated LZF streams from `lzf::compress`, asked for the true length (or any other).
    #[test]
    fn lzf_mutated(
        (seed, Bytes(bytes)) in mutated(lzf_seeds()),
        len in prop_oneof![Just(None), lzf_len().prop_map(Some)],
    ) {
        let true_len = lzf_data()[seed].len();
        trace("lzf_mutated", &bytes);
        check_lzf(&bytes, len.unwrap_or(true_len))?;
    }
}

// ---------------------------------------------------------------------------------------
// TUM trajectories.
// ---------------------------------------------------------------------------------------

fn tum_seeds() -> Vec<Vec<u8>> {
    let poses: Vec<StampedPose> = (0..6)
        .map(|i| {
            let t = f64::from(i);
            StampedPose::from_planar(1000.0 + 0.5 * t, Pose2::new(0.3 * t, -0.1 * t, 0.2 * t))
        })
        .collect();
    let mut tilted = poses[0];
    tilted.pose.rotation = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
    vec![
        written("seed.tum", |p| tum::write_tum(p, &poses)),
        written("one.tum", |p| tum::write_tum(p, &[tilted])),
    ]
}

fn check_tum(bytes: &[u8]) -> Result<(), TestCaseError> {
    let name = Path::new("fuzz.tum");
    let r = timed("tum::parse_tum", || {
        tum::parse_tum(bytes, name, &MotionLimits::default())
    })?;
    match r {
        Ok(poses) if poses.len() > line_count(bytes) => Err(fail(format!(
            "{} poses from {} lines",
            poses.len(),
            line_count(bytes)
        ))),
        Ok(_) => Ok(()),
        Err(e) => check_error(&e, &[Input::new(name, bytes)]),
    }
}

proptest! {
    #![proptest_config(config(CASES))]

    /// Arbitrary bytes as a TUM trajectory.
    #[test]
    fn tum_arbitrary(Bytes(bytes) in arbitrary_bytes(512)) {
        trace("tum_arbitrary", &bytes);
        check_tum(&bytes)?;
    }

    /// Mutated TUM trajectories from the writer.
    #[test]
    fn tum_mutated((_seed, Bytes(bytes)) in mutated(tum_seeds())) {
        trace("tum_mutated", &bytes);
        check_tum(&bytes)?;
    }
}

// ---------------------------------------------------------------------------------------
// Images: map_server maps, grey images, label images.
// ---------------------------------------------------------------------------------------

fn sample_map() -> OccupancyMap {
    OccupancyMap {
        width: 5,
        height: 3,
        resolution_m: 0.05,
        origin: Pose2::new(-1.5, 2.25, 0.1),
        cells: vec![100, 0, -1, 50, 19, 65, 0, 0, 100, -1, -1, 0, 100, 0, 30],
    }
}

/// The PNG chunks' CRCs recomputed, so that a mutation inside a chunk reaches the decoder
/// instead of failing the checksum. Chunks whose length runs past the end are left alone.
fn fix_png_crcs(bytes: &mut [u8]) {
    const SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
    if !bytes.starts_with(SIGNATURE) {
        return;
    }
    let mut pos = SIGNATURE.len();
    while let Some(len) = bytes.get(pos..pos + 4) {
        let len = u32::from_be_bytes([len[0], len[1], len[2], len[3]]) as usize;
        let data_end = pos + 8 + len;
        let Some(end) = data_end.checked_add(4).filter(|&e| e <= bytes.len()) else {
            return;
        };
        let mut crc = flate2::Crc::new();
        crc.update(&bytes[pos + 4..data_end]);
        bytes[data_end..end].copy_from_slice(&crc.sum().to_be_bytes());
        pos = end;
    }
}

/// A seed mutated, then (mostly) with its PNG checksums made right again.
fn mutated_png(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = (usize, Bytes)> {
    (mutated(seeds), prop::bool::weighted(0.8)).prop_map(|((k, Bytes(mut b)), fix)| {
        if fix {
            fix_png_crcs(&mut b);
        }
        (k, Bytes(b))
    })
}

/// A PNG of `width x height` pixels of the given colour type and depth, encoded by the
/// `png` crate (the only way to get a palette image or a 1-bit one).
fn png_of(
    width: u32,
    height: u32,
    colour: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(colour);
        enc.set_depth(depth);
        if colour == png::ColorType::Indexed {
            enc.set_palette(vec![0, 0, 0, 255, 255, 255, 128, 64, 32, 9, 9, 9]);
        }
        let mut w = enc.write_header().expect("PNG header");
        w.write_image_data(data).expect("PNG data");
    }
    out
}

/// PNGs of every colour type the readers handle differently.
fn png_seeds() -> Vec<Vec<u8>> {
    use png::{BitDepth as D, ColorType as C};
    let map = sample_map();
    let px = |n: usize| -> Vec<u8> { (0..n).map(|i| (i * 37 % 251) as u8).collect() };
    vec![
        map_server::png_bytes(&map).expect("map PNG"),
        label_image::label_png(Path::new("l.png"), 3, 2, &[0, 1, 2, 300, 65535, 7])
            .expect("label PNG"),
        png_of(3, 2, C::Rgb, D::Eight, &px(18)),
        png_of(3, 2, C::Rgba, D::Eight, &px(24)),
        png_of(3, 2, C::GrayscaleAlpha, D::Eight, &px(12)),
        png_of(3, 2, C::Rgb, D::Sixteen, &px(36)),
        png_of(4, 2, C::Indexed, D::Two, &[0b0001_1011, 0b1110_0100]),
        png_of(9, 2, C::Grayscale, D::One, &[0xa5, 0x80, 0x5a, 0x00]),
    ]
}

/// PGM images, binary and text, as the `image` crate reads them.
fn pgm_seeds() -> Vec<Vec<u8>> {
    let map = sample_map();
    let pgm = {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let yaml = dir.path().join("m.yaml");
        map_server::write_map(&yaml, &map).expect("the map writes");
        std::fs::read(dir.path().join("m.pgm")).expect("the PGM reads back")
    };
    vec![
        pgm,
        b"P2\n# a comment\n3 2\n255\n0 254 205\n255 100 10\n".to_vec(),
        b"P5\n2 2\n65535\n\x00\x01\xff\xff\x80\x00\x00\x00".to_vec(),
    ]
}

/// The YAML of a map and its image (PGM or PNG): the writer's, and one with every
/// optional key.
fn map_seeds() -> Vec<(Vec<u8>, Vec<u8>, &'static str)> {
    let map = sample_map();
    let dir = tempfile::tempdir().expect("a temporary folder");
    let yaml = dir.path().join("m.yaml");
    map_server::write_map(&yaml, &map).expect("the map writes");
    let yaml_text = std::fs::read(&yaml).expect("the YAML reads back");
    let pgm = std::fs::read(dir.path().join("m.pgm")).expect("the PGM reads back");
    let png = map_server::png_bytes(&map).expect("map PNG");
    let scale = b"image: m.png\nresolution: 0.1\norigin: [0.5, -2, 3.14]\nnegate: true\n\
        occupied_thresh: 0.7\nfree_thresh: 0.2\nmode: scale\nextra: ignored\n"
        .to_vec();
    let raw =
        b"{image: \"m.pgm\", resolution: 1e-2, origin: [0, 0, 0], negate: 1, mode: raw}\n".to_vec();
    vec![
        (yaml_text, pgm.clone(), "m.pgm"),
        (scale, png, "m.png"),
        (raw, pgm, "m.pgm"),
    ]
}

/// Which files of a map a case mutates.
#[derive(Debug, Clone, Copy)]
enum MapTarget {
    Yaml,
    Image,
    Both,
}

/// A map's YAML and image, one or both mutated (the image's PNG checksums mostly fixed),
/// and the image's file name.
fn mutated_map() -> impl Strategy<Value = (Bytes, Bytes, &'static str)> {
    let seeds = map_seeds();
    (
        0..seeds.len(),
        prop_oneof![
            Just(MapTarget::Yaml),
            Just(MapTarget::Image),
            Just(MapTarget::Both)
        ],
        mutations(),
        mutations(),
        prop::bool::weighted(0.8),
    )
        .prop_map(move |(k, target, yaml_muts, image_muts, fix)| {
            let (yaml_seed, image_seed, image_name) = &seeds[k];
            let yaml = match target {
                MapTarget::Yaml | MapTarget::Both => mutate::apply(yaml_seed, &yaml_muts),
                MapTarget::Image => yaml_seed.clone(),
            };
            let mut image = match target {
                MapTarget::Image | MapTarget::Both => mutate::apply(image_seed, &image_muts),
                MapTarget::Yaml => image_seed.clone(),
            };
            if fix {
                fix_png_crcs(&mut image);
            }
            (Bytes(yaml), Bytes(image), *image_name)
        })
}

/// Reads the grey image written with `bytes` under `file`.
fn check_grayscale(file: &str, bytes: &[u8]) -> Result<(), TestCaseError> {
    let dir = tmp()?;
    let path = dir.path().join(file);
    write_file(&path, bytes)?;
    let r = timed("map_server::read_grayscale", || {
        map_server::read_grayscale(&path)
    })?;
    check_image(&r, &[Input::opaque(&path)])
}

/// Reads the label image written with `bytes`.
fn check_label(bytes: &[u8]) -> Result<(), TestCaseError> {
    let dir = tmp()?;
    let path = dir.path().join("labels.png");
    write_file(&path, bytes)?;
    let r = timed("label_image::read_label_png", || {
        label_image::read_label_png(&path)
    })?;
    check_image(&r, &[Input::opaque(&path)])
}

/// A PNG seed with the width and height of its header replaced (and the checksum fixed):
/// a header may announce an image of any size.
fn png_with_size() -> impl Strategy<Value = Bytes> {
    let dims = prop_oneof![
        0u32..64,
        select(&[1u32 << 16, 1 << 20, (1 << 31) - 1, 1 << 31, u32::MAX][..]),
        any::<u32>(),
    ];
    let seeds = png_seeds();
    (0..seeds.len(), dims.clone(), dims).prop_map(move |(k, w, h)| {
        let mut b = seeds[k].clone();
        // The IHDR data starts after the signature (8), length (4) and type (4).
        b[16..20].copy_from_slice(&w.to_be_bytes());
        b[20..24].copy_from_slice(&h.to_be_bytes());
        fix_png_crcs(&mut b);
        Bytes(b)
    })
}

proptest! {
    #![proptest_config(config(CASES))]

    /// A map's YAML, its image or both mutated; `read_map` reads the pair. Errors name the
    /// YAML file, or the image (or the file a mutated `image` key names instead).
    #[test]
    fn map_server_mutated(
        (Bytes(yaml_bytes), Bytes(image_bytes), image_name) in mutated_map()
    ) {
        let dir = tmp()?;
        let yaml = dir.path().join("m.yaml");
        let image = dir.path().join(image_name);
        write_file(&yaml, &yaml_bytes)?;
        write_file(&image, &image_bytes)?;
        trace("map_server_mutated.yaml", &yaml_bytes);
        trace("map_server_mutated.image", &image_bytes);
        let r = timed("map_server::read_map", || map_server::read_map(&yaml))?;
        match r {
            Ok(map) => prop_assert_eq!(map.cells.len(), map.width * map.height),
            Err(e) => {
                let yaml_text = String::from_utf8_lossy(&yaml_bytes).into_owned();
                let dir_path: PathBuf = dir.path().to_path_buf();
                // A mutated `image` key names another file: the error may be about it.
                let named = |p: &Path| {
                    p.starts_with(&dir_path)
                        || p.file_name()
                            .is_some_and(|n| yaml_text.contains(&*n.to_string_lossy()))
                };
                check_error_with(
                    &e,
                    &[Input::new(&yaml, &yaml_bytes), Input::opaque(&image)],
                    named,
                )?;
            }
        }
    }

    /// Arbitrary bytes as a map's YAML file (naming no valid image, mostly).
    #[test]
    fn map_server_arbitrary_yaml(Bytes(bytes) in arbitrary_bytes(256)) {
        let dir = tmp()?;
        let yaml = dir.path().join("m.yaml");
        write_file(&yaml, &bytes)?;
        trace("map_server_arbitrary_yaml", &bytes);
        let r = timed("map_server::read_map", || map_server::read_map(&yaml))?;
        if let Err(e) = r {
            let dir_path: PathBuf = dir.path().to_path_buf();
            let text = String::from_utf8_lossy(&bytes).into_owned();
            check_error_with(&e, &[Input::new(&yaml, &bytes)], |p| {
                p.starts_with(&dir_path)
                    || p.file_name().is_some_and(|n| text.contains(&*n.to_string_lossy()))
            })?;
        }
    }

    /// Arbitrary bytes as a grey image, under a PNG and a PGM name.
    #[test]
    fn grayscale_arbitrary(Bytes(bytes) in arbitrary_bytes(256)) {
        trace("grayscale_arbitrary", &bytes);
        check_grayscale("g.png", &bytes)?;
        check_grayscale("g.pgm", &bytes)?;
    }

    /// A PNG signature and IHDR chunk type, then arbitrary bytes.
    #[test]
    fn grayscale_arbitrary_png(Bytes(body) in arbitrary_bytes(256)) {
        let mut bytes = b"\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR".to_vec();
        bytes.extend_from_slice(&body);
        fix_png_crcs(&mut bytes);
        trace("grayscale_arbitrary_png", &bytes);
        check_grayscale("g.png", &bytes)?;
    }

    /// Mutated PNGs of every colour type (checksums mostly fixed), read as grey images.
    #[test]
    fn grayscale_mutated_png((_seed, Bytes(bytes)) in mutated_png(png_seeds())) {
        trace("grayscale_mutated_png", &bytes);
        check_grayscale("g.png", &bytes)?;
    }

    /// Mutated PGMs (binary and text), read as grey images.
    #[test]
    fn grayscale_mutated_pgm((_seed, Bytes(bytes)) in mutated(pgm_seeds())) {
        trace("grayscale_mutated_pgm", &bytes);
        check_grayscale("g.pgm", &bytes)?;
    }

    /// Arbitrary bytes as a label image.
    #[test]
    fn label_png_arbitrary(Bytes(bytes) in arbitrary_bytes(256)) {
        trace("label_png_arbitrary", &bytes);
        check_label(&bytes)?;
    }

    /// Mutated PNGs of every colour type (checksums mostly fixed), read as label images.
    #[test]
    fn label_png_mutated((_seed, Bytes(bytes)) in mutated_png(png_seeds())) {
        trace("label_png_mutated", &bytes);
        check_label(&bytes)?;
    }
}

proptest! {
    #![proptest_config(config(CASES))]

    /// PNG headers announcing images of any size, up to 2^32 - 1 pixels a side, over a few
    /// bytes of image data: the grey reader must refuse them (or read the few rows there
    /// are) without reserving memory for the announced size (see
    /// `grayscale_png_header_of_2_pow_55_pixels`).
    #[test]
    fn grayscale_png_any_size(Bytes(bytes) in png_with_size()) {
        trace("grayscale_png_any_size", &bytes);
        check_grayscale("g.png", &bytes)?;
    }

    /// PNG headers announcing images of any size, read as label images.
    #[test]
    fn label_png_any_size(Bytes(bytes) in png_with_size()) {
        trace("label_png_any_size", &bytes);
        check_label(&bytes)?;
    }
}

// ---------------------------------------------------------------------------------------
// The checks themselves: each can fail.
// ---------------------------------------------------------------------------------------

/// The error check refuses an error naming no file read, a location past the file and an
/// empty message; it accepts a good one.
#[test]
fn the_error_check_can_fail() {
    let path = Path::new("a.pcd");
    let bytes = b"one\ntwo\n";
    let inputs = [Input::new(path, bytes)];
    assert!(check_error(&FormatError::at_line(path, 3, "bad"), &inputs).is_ok());
    assert!(check_error(&FormatError::at_byte(path, 8, "bad"), &inputs).is_ok());
    for e in [
        FormatError::at_line(Path::new("b.pcd"), 1, "bad"),
        FormatError::at_line(path, 4, "bad"),
        FormatError::at_line(path, 0, "bad"),
        FormatError::at_byte(path, 9, "bad"),
        FormatError::invalid(path, Location::None, " "),
    ] {
        assert!(check_error(&e, &inputs).is_err(), "{e}");
    }
}

/// The cloud check refuses channels of the wrong length, a wrong organization and a cloud
/// larger than its input.
#[test]
fn the_cloud_check_can_fail() {
    let c = sample_cloud();
    assert!(check_cloud(&c, 100).is_ok());
    let mut short = c.clone();
    short.channels[0].values.pop();
    assert!(check_cloud(&short, 100).is_err());
    let mut flat = c.clone();
    flat.height = 1;
    assert!(check_cloud(&flat, 100).is_err());
    assert!(check_cloud(&PointCloud::from_points(vec![[0.0; 3]; 1000]), 10).is_err());
}

/// The CRC fix makes a mutated PNG's checksums right: the `png` crate gets past them.
#[test]
fn png_crcs_are_fixed() {
    let mut bytes = png_seeds().swap_remove(0);
    bytes[17] ^= 0x01; // width
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("w.png");
    std::fs::write(&path, &bytes).expect("write");
    let e = map_server::read_grayscale(&path).expect_err("a bad checksum");
    assert!(e.to_string().to_lowercase().contains("crc"), "{e}");
    fix_png_crcs(&mut bytes);
    std::fs::write(&path, &bytes).expect("write");
    let e = map_server::read_grayscale(&path).expect_err("short image data");
    assert!(!e.to_string().to_lowercase().contains("crc"), "{e}");
}

/// Every seed reads: the mutations start from valid files.
#[test]
fn seeds_are_valid() {
    for (i, s) in carmen_seeds().iter().enumerate() {
        let log = carmen::parse_log(&s[..], Path::new("s.clf"), ParseMode::Strict)
            .unwrap_or_else(|e| panic!("carmen seed {i}: {e}"));
        assert!(
            log.messages.len() >= 3 && log.warnings.is_empty(),
            "carmen seed {i}"
        );
    }
    for (i, s) in pcd_seeds().iter().enumerate() {
        let c = pcd::parse_pcd(s, Path::new("s.pcd")).unwrap_or_else(|e| panic!("pcd {i}: {e}"));
        assert!(!c.is_empty(), "pcd seed {i}");
    }
    for (i, s) in ply_seeds().iter().enumerate() {
        let c = ply::parse_ply(s, Path::new("s.ply")).unwrap_or_else(|e| panic!("ply {i}: {e}"));
        assert_eq!(c.len(), if i < 3 { 6 } else { 3 }, "ply seed {i}");
    }
    for (i, s) in xyz_seeds().iter().enumerate() {
        xyz::parse_xyz(&s[..], Path::new("s.xyz")).unwrap_or_else(|e| panic!("xyz {i}: {e}"));
    }
    for (i, s) in tum_seeds().iter().enumerate() {
        tum::parse_tum(&s[..], Path::new("s.tum"), &MotionLimits::default())
            .unwrap_or_else(|e| panic!("tum {i}: {e}"));
    }
    let dir = tempfile::tempdir().expect("a temporary folder");
    for (i, s) in png_seeds().iter().enumerate() {
        let path = dir.path().join(format!("{i}.png"));
        std::fs::write(&path, s).expect("write");
        map_server::read_grayscale(&path).unwrap_or_else(|e| panic!("png {i}: {e}"));
        label_image::read_label_png(&path).unwrap_or_else(|e| panic!("label {i}: {e}"));
    }
    for (i, s) in pgm_seeds().iter().enumerate() {
        let path = dir.path().join(format!("{i}.pgm"));
        std::fs::write(&path, s).expect("write");
        map_server::read_grayscale(&path).unwrap_or_else(|e| panic!("pgm {i}: {e}"));
    }
    for (i, (yaml, image, name)) in map_seeds().into_iter().enumerate() {
        let sub = dir.path().join(format!("map{i}"));
        std::fs::create_dir(&sub).expect("mkdir");
        std::fs::write(sub.join("m.yaml"), yaml).expect("write");
        std::fs::write(sub.join(name), image).expect("write");
        let m =
            map_server::read_map(&sub.join("m.yaml")).unwrap_or_else(|e| panic!("map {i}: {e}"));
        assert_eq!((m.width, m.height), (5, 3), "map seed {i}");
    }
    for (s, d) in lzf_seeds().iter().zip(lzf_data()) {
        assert_eq!(lzf::decompress(s, d.len()).as_ref(), Ok(&d));
    }
}

// ---------------------------------------------------------------------------------------
// Regression tests: inputs the properties found.
// ---------------------------------------------------------------------------------------

/// Found by `pcd_mutated`: a `COUNT` of 2^31 (a digit changed) made the PCD reader reserve
/// a slot and a channel for each of the 2^31 values, 7.5 GB for a 100-byte header, and the
/// process aborted. Now an error at the `COUNT` line.
#[test]
fn pcd_count_of_2_pow_31_is_an_error() {
    let text =
        "FIELDS x y z a\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 2147483648\nWIDTH 0\nDATA ascii\n";
    let e = pcd::parse_pcd(text.as_bytes(), Path::new("c.pcd")).expect_err("too many values");
    assert!(
        e.to_string()
            .starts_with("c.pcd line 4: COUNT: the fields hold 2147483651 values per point"),
        "{e}"
    );
    // The most a point may hold still reads; no COUNT line at all is checked too.
    let most = text.replace("2147483648", "65533");
    assert!(pcd::parse_pcd(most.as_bytes(), Path::new("c.pcd")).is_ok());
    let names: Vec<String> = (0..65534).map(|i| format!("f{i}")).collect();
    let wide = format!(
        "FIELDS x y z {}\nSIZE 4 4 4 {}\nTYPE F F F {}\nWIDTH 0\nDATA ascii\n",
        names.join(" "),
        vec!["4"; 65534].join(" "),
        vec!["F"; 65534].join(" ")
    );
    let e = pcd::parse_pcd(wide.as_bytes(), Path::new("c.pcd")).expect_err("too many fields");
    assert!(
        e.to_string()
            .starts_with("c.pcd line 1: FIELDS: the fields hold 65537"),
        "{e}"
    );
}

/// Found by `map_server_mutated`: for an error at the end of a YAML text without a final
/// newline, `read_map` named the line after the last (`line 3` of a two-line file), as the
/// YAML parser's mark had moved past the end. Now the last line.
#[test]
fn map_yaml_error_at_the_end_names_a_line_that_exists() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let yaml = dir.path().join("m.yaml");
    std::fs::write(&yaml, "image: m.png\no").expect("write");
    let e = map_server::read_map(&yaml).expect_err("bad YAML");
    assert_eq!(e.location(), Location::Line(2), "{e}");
}

/// Found by `grayscale_png_any_size` (and by `grayscale_mutated_png` at 2000 cases): a
/// 67-byte 8-bit grey PNG whose header announces 2^24 x (2^31 - 1) pixels made
/// `read_grayscale` reserve `width * height` bytes (`Vec::with_capacity` in
/// `png_grey_rows`) before reading a row: the allocation of 32 PB failed and the process
/// aborted. (The `png` crate refuses rows over 64 MiB, not images.) Smaller sizes, such as
/// the 28 x 471036966 pixels (13 GB) the property found, were granted by the kernel's
/// overcommit without being touched, or aborted under a memory limit. Now an error naming
/// the file.
#[test]
fn grayscale_png_header_of_2_pow_55_pixels() {
    let mut bytes = map_server::png_bytes(&sample_map()).expect("PNG");
    bytes[16..20].copy_from_slice(&(1u32 << 24).to_be_bytes());
    bytes[20..24].copy_from_slice(&0x7fff_ffffu32.to_be_bytes());
    fix_png_crcs(&mut bytes);
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("huge.png");
    std::fs::write(&path, &bytes).expect("write");
    let e = map_server::read_grayscale(&path).expect_err("a few bytes of 2^55 pixels");
    assert!(e.to_string().contains("huge.png"), "{e}");
}

/// Found by `pcd_mutated` and `ply_mutated` at 10000 cases: a header that ends the file
/// without a final newline and announces points made the reader name the line after the
/// last. Now the `DATA` or `end_header` line.
#[test]
fn a_header_that_ends_the_file_names_its_last_line() {
    let pcd =
        b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 2\nDATA ascii";
    let e = pcd::parse_pcd(pcd, Path::new("c.pcd")).expect_err("no data");
    assert_eq!(e.location(), Location::Line(7), "{e}");
    let ply = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header";
    let e = ply::parse_ply(ply, Path::new("c.ply")).expect_err("no body");
    assert_eq!(e.location(), Location::Line(7), "{e}");
}
