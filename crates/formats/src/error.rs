//! The error type shared by every reader and writer of this crate.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file an error was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// The file as a whole (or no better position is known).
    None,
    /// A line of a text file or text header, 1-based.
    Line(usize),
    /// A byte offset into binary data, 0-based from the start of the file.
    Byte(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::None => Ok(()),
            Location::Line(n) => write!(f, "line {n}"),
            Location::Byte(b) => write!(f, "byte {b}"),
        }
    }
}

fn location_suffix(location: &Location) -> String {
    match location {
        Location::None => String::new(),
        other => format!(" {other}"),
    }
}

/// An error reading or writing a file: names the file, the place in it and what was wrong.
///
/// Displays as `PATH LOCATION: MESSAGE`, e.g.
/// `log.clf line 17: FLASER: expected 361 ranges, found 12`.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// The content of the file (or of the data to write) is invalid.
    #[error("{}{}: {message}", .path.display(), location_suffix(.location))]
    Invalid {
        /// The file concerned.
        path: PathBuf,
        /// Where in the file.
        location: Location,
        /// What was wrong.
        message: String,
    },
    /// The operating system failed to read or write the file. The cause is part of the
    /// message (and not also chained as a source, which would print it twice).
    #[error("{}: {cause}", .path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        cause: std::io::Error,
    },
}

impl FormatError {
    /// An [`FormatError::Invalid`] error.
    pub fn invalid(path: &Path, location: Location, message: impl Into<String>) -> Self {
        FormatError::Invalid {
            path: path.to_path_buf(),
            location,
            message: message.into(),
        }
    }

    /// An [`FormatError::Invalid`] error at a 1-based line.
    pub fn at_line(path: &Path, line: usize, message: impl Into<String>) -> Self {
        Self::invalid(path, Location::Line(line), message)
    }

    /// An [`FormatError::Invalid`] error at a byte offset.
    pub fn at_byte(path: &Path, offset: u64, message: impl Into<String>) -> Self {
        Self::invalid(path, Location::Byte(offset), message)
    }

    /// An [`FormatError::Io`] error.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        FormatError::Io {
            path: path.to_path_buf(),
            cause: source,
        }
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            FormatError::Invalid { path, .. } | FormatError::Io { path, .. } => path,
        }
    }

    /// Where in the file the error is ([`Location::None`] for I/O errors).
    pub fn location(&self) -> Location {
        match self {
            FormatError::Invalid { location, .. } => *location,
            FormatError::Io { .. } => Location::None,
        }
    }

    /// What was wrong, without the file and location.
    pub fn message(&self) -> String {
        match self {
            FormatError::Invalid { message, .. } => message.clone(),
            FormatError::Io { cause, .. } => cause.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_location_and_message() {
        let e = FormatError::at_line(
            Path::new("log.clf"),
            17,
            "FLASER: expected 361 ranges, found 12",
        );
        assert_eq!(
            e.to_string(),
            "log.clf line 17: FLASER: expected 361 ranges, found 12"
        );
        assert_eq!(e.location(), Location::Line(17));
        assert_eq!(e.path(), Path::new("log.clf"));
        let e = FormatError::at_byte(Path::new("a.pcd"), 1024, "truncated");
        assert_eq!(e.to_string(), "a.pcd byte 1024: truncated");
        let e = FormatError::invalid(Path::new("a.pcd"), Location::None, "bad");
        assert_eq!(e.to_string(), "a.pcd: bad");
        assert_eq!(e.message(), "bad");
    }

    #[test]
    fn io_error_names_file() {
        let e = FormatError::io(
            Path::new("/no/such/file"),
            std::io::Error::new(std::io::ErrorKind::NotFound, "not found"),
        );
        assert_eq!(e.to_string(), "/no/such/file: not found");
        assert_eq!(e.location(), Location::None);
        // The cause is in the message, not chained again (which would print it twice).
        assert!(std::error::Error::source(&e).is_none());
    }
}
