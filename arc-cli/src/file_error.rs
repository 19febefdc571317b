//! The file-system errors the commands that write files share (`arc gen`,
//! `arc sim`): which path, and the I/O error.

use std::path::{Path, PathBuf};

/// A directory or file the command could not create or write.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The output directory could not be created.
    #[error("cannot create {}: {source}", .path.display())]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Create the directory `path` (and its parents).
pub fn create_dir(path: &Path) -> Result<(), FileError> {
    std::fs::create_dir_all(path).map_err(|source| FileError::CreateDir {
        path: path.to_path_buf(),
        source,
    })
}

/// [`FileError::Write`] for `path`, as a `map_err` argument.
pub fn write_error(path: &Path) -> impl Fn(std::io::Error) -> FileError + '_ {
    move |source| FileError::Write {
        path: path.to_path_buf(),
        source,
    }
}
