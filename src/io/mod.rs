//! Files in and out. Output files are written atomically: into a temporary file beside the target,
//! then renamed over it, so an interrupted or failed run never leaves a half-written CSV, JSON or
//! picture behind. The CSV tables the command reads and writes are in [`tables`].

pub mod tables;

use std::io::Write;
use std::path::{Path, PathBuf};

/// Error of a file operation, carrying the path it concerns.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct FileError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl FileError {
    pub fn new(path: &Path, source: std::io::Error) -> Self {
        Self { path: path.to_path_buf(), source }
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Runs `produce` on a temporary path in the target's directory that ends like `path` does (so tools
/// that pick a format from the extension behave), then moves the result onto `path`. On any error the
/// temporary file is removed and `path` is left as it was.
pub fn write_via_temp_path<E>(path: &Path, produce: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E>
where
    E: From<FileError>,
{
    let dir = parent_dir(path);
    std::fs::create_dir_all(&dir).map_err(|e| FileError::new(path, e))?;
    let suffix = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    let mut builder = tempfile::Builder::new();
    builder.prefix(".shutter-fmu-").suffix(&suffix);
    // Outputs are ordinary files: readable by others like any file the user writes (tempfile's 0600
    // is for secrets).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let temp = builder.tempfile_in(&dir).map_err(|e| FileError::new(path, e))?;
    produce(temp.path())?;
    temp.persist(path).map_err(|e| FileError::new(path, e.error))?;
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_via_temp_path(path, |temp| {
        let mut file = std::fs::File::create(temp).map_err(|e| FileError::new(path, e))?;
        file.write_all(bytes).map_err(|e| FileError::new(path, e))?;
        file.sync_all().map_err(|e| FileError::new(path, e))
    })
}
