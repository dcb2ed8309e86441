//! Reading a whole file into memory, a large one in pieces side by side: each piece's pages
//! are faulted in and copied from the page cache by a thread of its own.

use rayon::prelude::*;
use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// Bytes read by one task.
const PIECE_BYTES: usize = 1 << 20;

/// The bytes of the file at `path`.
pub(crate) fn read_whole(path: &Path) -> io::Result<Vec<u8>> {
    let mut file = File::open(path)?;
    let len = match usize::try_from(file.metadata()?.len()) {
        Ok(len) if len >= 2 * PIECE_BYTES => len,
        _ => {
            let mut bytes = Vec::new();
            file.read_to_end(&mut bytes)?;
            return Ok(bytes);
        }
    };
    let mut bytes = vec![0u8; len];
    read_pieces(&file, &mut bytes)?;
    // Whatever the file grew by since its length was taken.
    io::Seek::seek(&mut file, io::SeekFrom::Start(len as u64))?;
    file.read_to_end(&mut bytes)?;
    Ok(bytes)
}

#[cfg(unix)]
fn read_pieces(file: &File, bytes: &mut [u8]) -> io::Result<()> {
    use std::os::unix::fs::FileExt;
    bytes
        .par_chunks_mut(PIECE_BYTES)
        .enumerate()
        .try_for_each(|(k, piece)| file.read_exact_at(piece, (k * PIECE_BYTES) as u64))
}

#[cfg(not(unix))]
fn read_pieces(mut file: &File, bytes: &mut [u8]) -> io::Result<()> {
    file.read_exact(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_and_large_files_read_back_whole() -> io::Result<()> {
        let dir = tempfile::tempdir()?;
        for len in [
            0,
            5,
            2 * PIECE_BYTES - 1,
            2 * PIECE_BYTES,
            3 * PIECE_BYTES + 777,
        ] {
            let bytes: Vec<u8> = (0..len).map(|i| (i * 13 % 253) as u8).collect();
            let path = dir.path().join(format!("f{len}"));
            std::fs::write(&path, &bytes)?;
            assert_eq!(read_whole(&path)?, bytes, "{len}");
        }
        assert!(read_whole(&dir.path().join("absent")).is_err());
        Ok(())
    }
}
