//! Output folders, the one rule of every command that writes one: an existing folder is
//! replaced only when asked (`--force`), and a folder is written as a whole — staged beside
//! its target and renamed into place when complete — so that a failed or interrupted run
//! leaves the old folder, or none, never a half-written one.

use std::path::{Path, PathBuf};

/// Why an output folder could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutDirError {
    /// The target exists and replacing it was not asked for.
    #[error("{0} exists; choose another --out or pass --force to replace it")]
    Exists(PathBuf),
    /// A file system operation on the folder failed.
    #[error("{path}: {source}")]
    Io {
        /// The folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutDirError + '_ {
    move |source| OutDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Refuses an existing `out` unless `replace` (an empty folder holds nothing to lose, and
/// is taken). Commands call it before their work too, so that a long run does not end in
/// this error.
pub fn check_replaceable(out: &Path, replace: bool) -> Result<(), OutDirError> {
    let empty_dir = std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_none());
    if out.exists() && !empty_dir && !replace {
        return Err(OutDirError::Exists(out.to_path_buf()));
    }
    Ok(())
}

/// Writes the folder `out` through `write`, which fills the staging folder it is given
/// (`.NAME.partial-PID` beside `out`, created empty); then removes `out` if it exists (which
/// `replace` must allow unless it is an empty folder) and renames the staging folder to it. On any error the staging
/// folder is removed and `out` is as it was.
pub fn write_whole<E: From<OutDirError>>(
    out: &Path,
    replace: bool,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    check_replaceable(out, replace)?;
    let name = out
        .file_name()
        .ok_or_else(|| OutDirError::Io {
            path: out.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a folder name (such as `..`)",
            ),
        })?
        .to_string_lossy()
        .into_owned();
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(io_err(&staging))?;
    }
    std::fs::create_dir(&staging).map_err(io_err(&staging))?;
    let placed = write(&staging).and_then(|()| {
        if out.is_dir() {
            std::fs::remove_dir_all(out).map_err(io_err(out))?;
        } else if out.exists() {
            std::fs::remove_file(out).map_err(io_err(out))?;
        }
        std::fs::rename(&staging, out).map_err(|e| E::from(io_err(out)(e)))
    });
    if placed.is_err() {
        let _ = std::fs::remove_dir_all(&staging);
    }
    placed
}

/// What a written folder holds, for a command to end with: `DIR: a.pgm, b.json, sub/ (N
/// files)`, names sorted. A folder that cannot be read gives its name alone.
pub fn contents(dir: &Path) -> String {
    let entries = |d: &Path| -> Vec<(String, bool)> {
        let mut v: Vec<(String, bool)> = std::fs::read_dir(d)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| {
                let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
                (e.file_name().to_string_lossy().into_owned(), is_dir)
            })
            .collect();
        v.sort();
        v
    };
    let listed: Vec<String> = entries(dir)
        .into_iter()
        .map(|(name, is_dir)| {
            if is_dir {
                let n = entries(&dir.join(&name)).len();
                format!("{name}/ ({n} file{})", if n == 1 { "" } else { "s" })
            } else {
                name
            }
        })
        .collect();
    format!("{}: {}", dir.display(), listed.join(", "))
}

#[cfg(test)]
mod tests {
    use super::{OutDirError, contents, write_whole};

    #[test]
    fn a_folder_is_replaced_only_when_asked_and_never_half_written() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let out = tmp.path().join("out");
        let write = |dir: &std::path::Path, text: &str| -> Result<(), OutDirError> {
            std::fs::write(dir.join("a.txt"), text).map_err(|source| OutDirError::Io {
                path: dir.to_path_buf(),
                source,
            })
        };
        std::fs::create_dir(&out).expect("an empty folder");
        write_whole(&out, false, |d| write(d, "one")).expect("an empty folder is taken");
        let refused = write_whole(&out, false, |d| write(d, "two"));
        assert!(matches!(refused, Err(OutDirError::Exists(_))));
        // A write that fails leaves the old folder and no staging folder.
        let failed = write_whole(&out, true, |d| {
            write(d, "half")?;
            Err(OutDirError::Exists(d.to_path_buf()))
        });
        assert!(failed.is_err());
        assert_eq!(
            std::fs::read_to_string(out.join("a.txt")).ok().as_deref(),
            Some("one")
        );
        write_whole(&out, true, |d| write(d, "three")).expect("replaced");
        assert_eq!(
            std::fs::read_to_string(out.join("a.txt")).ok().as_deref(),
            Some("three")
        );
        let names: Vec<_> = std::fs::read_dir(tmp.path())
            .expect("list")
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out")]);
        std::fs::create_dir(out.join("sub")).expect("sub");
        std::fs::write(out.join("sub/b.txt"), "b").expect("b");
        assert_eq!(
            contents(&out),
            format!("{}: a.txt, sub/ (1 file)", out.display())
        );
    }
}
