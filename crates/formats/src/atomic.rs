//! Atomic file replacement: write a temporary file beside the target, then rename it.

use crate::FormatError;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file when dropped unless it was renamed into place.
struct TempGuard {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Creates a fresh temporary file in `dir` whose name starts with `.NAME.`.
fn create_temp(dir: &Path, name: &str) -> io::Result<(File, PathBuf)> {
    let pid = std::process::id();
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let candidate = dir.join(format!(".{name}.{pid}.{n}.tmp"));
        match OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&candidate)
        {
            Ok(file) => return Ok((file, candidate)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

/// Writes `path` atomically: `f` writes the content into a buffered temporary file in the
/// same directory, which is flushed, synced to disk and renamed over `path`.
///
/// If `f` (or flushing, syncing or renaming) fails, the temporary file is removed and `path`
/// is left as it was: no half-written output is ever visible under `path`. An error returned
/// by `f` with kind [`io::ErrorKind::InvalidData`] or [`io::ErrorKind::InvalidInput`] is
/// reported as [`FormatError::Invalid`], any other as [`FormatError::Io`]; both name `path`.
pub fn write_atomically(
    path: &Path,
    f: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), FormatError> {
    let io_err = |e: io::Error| match e.kind() {
        io::ErrorKind::InvalidData | io::ErrorKind::InvalidInput => {
            FormatError::invalid(path, crate::Location::None, e.to_string())
        }
        _ => FormatError::io(path, e),
    };
    let name = path
        .file_name()
        .ok_or_else(|| {
            FormatError::invalid(path, crate::Location::None, "the path has no file name")
        })?
        .to_string_lossy()
        .into_owned();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let (file, temp_path) = create_temp(&dir, &name).map_err(|e| FormatError::io(path, e))?;
    let mut guard = TempGuard {
        path: temp_path,
        armed: true,
    };
    let mut writer = BufWriter::with_capacity(WRITE_BUFFER_BYTES, EarlyWriteback::new(file));
    f(&mut writer).map_err(io_err)?;
    let file = writer
        .into_inner()
        .map_err(|e| FormatError::io(path, e.into_error()))?
        .file;
    file.sync_all().map_err(|e| FormatError::io(path, e))?;
    drop(file);
    fs::rename(&guard.path, path).map_err(|e| FormatError::io(path, e))?;
    guard.armed = false;
    Ok(())
}

/// Bytes written before they are handed to the disk (see [`EarlyWriteback`]).
const WRITEBACK_BYTES: u64 = 256 << 10;

/// A file being written whose data goes to the disk while the rest is still being written:
/// every [`WRITEBACK_BYTES`] the range just written is advised as not needed again
/// (`posix_fadvise(POSIX_FADV_DONTNEED)`), on which Linux starts writing its dirty pages
/// out. The `fsync` at the end then waits for the last range instead of the whole file:
/// `planes` writes two 4 MB clouds side by side, whose fsyncs took 1-1.5 ms instead of
/// 3-4 ms. The advice is only advice: a failure of it is ignored, and elsewhere than on
/// Linux it is not given.
struct EarlyWriteback {
    file: File,
    /// Bytes written.
    written: u64,
    /// Bytes handed to the disk.
    handed: u64,
}

impl EarlyWriteback {
    fn new(file: File) -> Self {
        EarlyWriteback {
            file,
            written: 0,
            handed: 0,
        }
    }
}

impl Write for EarlyWriteback {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.file.write(buf)?;
        self.written += n as u64;
        if self.written - self.handed >= WRITEBACK_BYTES {
            start_writeback(&self.file, self.handed, self.written - self.handed);
            self.handed = self.written;
        }
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

/// Starts writing `len` bytes of `file` from `offset` to the disk, without waiting.
#[cfg(target_os = "linux")]
fn start_writeback(file: &File, offset: u64, len: u64) {
    let _ = rustix::fs::fadvise(
        file,
        offset,
        std::num::NonZeroU64::new(len),
        rustix::fs::Advice::DontNeed,
    );
}

#[cfg(not(target_os = "linux"))]
fn start_writeback(_file: &File, _offset: u64, _len: u64) {}

/// The buffer of [`write_atomically`]'s writer. Binary encoders hand it blocks of at least
/// this size, which it passes straight to the file.
pub(crate) const WRITE_BUFFER_BYTES: usize = 256 * 1024;

/// Writes a complete in-memory buffer atomically (see [`write_atomically`]).
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<(), FormatError> {
    write_atomically(path, |w| w.write_all(bytes))
}

/// An `io::Error` of kind `InvalidInput`, for writers that refuse their input.
pub(crate) fn invalid_input(message: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message.into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_file_handed_to_the_disk_while_written_keeps_every_byte() -> Result<(), FormatError> {
        let dir = tempfile::tempdir().map_err(|e| FormatError::io(Path::new("tmp"), e))?;
        let path = dir.path().join("big.bin");
        let bytes: Vec<u8> = (0..3 * WRITEBACK_BYTES as usize + 12_345)
            .map(|i| (i * 7 % 251) as u8)
            .collect();
        // In pieces of odd sizes, small and larger than the buffer.
        write_atomically(&path, |w| {
            for piece in bytes.chunks(WRITE_BUFFER_BYTES + 999) {
                let (a, b) = piece.split_at(piece.len() / 3);
                w.write_all(a)?;
                w.write_all(b)?;
            }
            Ok(())
        })?;
        assert_eq!(fs::read(&path).ok(), Some(bytes));
        Ok(())
    }

    #[test]
    fn writes_and_replaces() -> Result<(), FormatError> {
        let dir = tempfile::tempdir().map_err(|e| FormatError::io(Path::new("tmp"), e))?;
        let path = dir.path().join("out.txt");
        write_atomically(&path, |w| w.write_all(b"first"))?;
        assert_eq!(fs::read(&path).ok().as_deref(), Some(&b"first"[..]));
        write_atomically(&path, |w| w.write_all(b"second"))?;
        assert_eq!(fs::read(&path).ok().as_deref(), Some(&b"second"[..]));
        assert_eq!(entries(dir.path()), vec!["out.txt".to_string()]);
        Ok(())
    }

    #[test]
    fn failure_leaves_old_content_and_no_temp() -> Result<(), FormatError> {
        let dir = tempfile::tempdir().map_err(|e| FormatError::io(Path::new("tmp"), e))?;
        let path = dir.path().join("out.txt");
        write_atomically(&path, |w| w.write_all(b"old"))?;
        let err = write_atomically(&path, |w| {
            w.write_all(b"half of the new")?;
            Err(io::Error::other("disk on fire"))
        });
        let err = err.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(
            err.contains("out.txt") && err.contains("disk on fire"),
            "{err}"
        );
        assert_eq!(fs::read(&path).ok().as_deref(), Some(&b"old"[..]));
        assert_eq!(entries(dir.path()), vec!["out.txt".to_string()]);
        Ok(())
    }

    #[test]
    fn invalid_input_becomes_invalid_error() -> Result<(), FormatError> {
        let dir = tempfile::tempdir().map_err(|e| FormatError::io(Path::new("tmp"), e))?;
        let path = dir.path().join("x.pcd");
        let err = write_atomically(&path, |_| Err(invalid_input("bad cloud")));
        assert!(matches!(err, Err(FormatError::Invalid { .. })));
        assert!(!path.exists());
        assert!(entries(dir.path()).is_empty());
        Ok(())
    }

    #[test]
    fn missing_directory_is_an_io_error() {
        let err = write_atomically(Path::new("/no/such/dir/file.txt"), |w| w.write_all(b"x"));
        match err {
            Err(FormatError::Io { path, .. }) => {
                assert_eq!(path, Path::new("/no/such/dir/file.txt"))
            }
            other => panic!("unexpected {other:?}"),
        }
    }
}
