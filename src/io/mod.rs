//! Files in and out. An output never costs the user what was there before, unless it is the
//! output's own earlier version:
//!
//! - a regular file is written into a temporary file beside it, then renamed over it, so an
//!   interrupted or failed run never leaves a half-written CSV, JSON or picture behind; the file
//!   keeps its permissions;
//! - a symbolic link is followed, and its target written the same way (the link stays a link);
//! - a read-only file is refused, not replaced (renaming over it would succeed, since only the
//!   folder's permissions matter to a rename);
//! - standard output (`-`), a FIFO or a character device (`/dev/null`, `/dev/stdout`) cannot be
//!   renamed over: it is written in place, in one piece, once the whole output is ready;
//! - a folder, a block device or a socket is refused.
//!
//! The CSV tables the command reads and writes are in [`tables`].

pub mod tables;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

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

    /// An output the command will not write, and why.
    fn refused(path: &Path, why: String) -> Self {
        Self::new(path, std::io::Error::other(why))
    }
}

/// The path that names standard output.
pub const STANDARD_OUTPUT: &str = "-";

static STDOUT_CARRIES_DATA: AtomicBool = AtomicBool::new(false);

/// Whether an output was written to standard output: reports then go to standard error, so they
/// do not mix with the data.
pub fn stdout_carries_data() -> bool {
    STDOUT_CARRIES_DATA.load(Ordering::Relaxed)
}

/// Where an output at a given path goes, from what is there now.
#[derive(Debug, PartialEq)]
enum Destination {
    /// A regular file, there or not yet: replaced through a temporary file beside it. `mode` is
    /// the permission bits of the file it replaces.
    Replace { target: PathBuf, mode: Option<u32> },
    /// Standard output.
    Stdout,
    /// A FIFO or a character device, written in place.
    Special { target: PathBuf },
}

/// Symbolic links followed before giving up (Linux's own limit).
const MAX_LINKS: usize = 40;

fn destination(path: &Path) -> Result<Destination, FileError> {
    // The names of the process's own standard output: written as `-` is, also when it is
    // redirected to a regular file (replacing that file would orphan the shell's descriptor).
    if [STANDARD_OUTPUT, "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"].iter().any(|name| path.as_os_str() == *name) {
        return Ok(Destination::Stdout);
    }
    // Links the kernel resolves itself (/proc/self/fd/N, whose targets are names like "pipe:[…]")
    // lead to a FIFO or a terminal: write through them as given.
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() && !meta.is_dir() {
            return special_file(path, path.to_path_buf(), meta.file_type());
        }
    }
    let mut target = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&target) {
            Ok(meta) => meta,
            // Nothing there (or a dangling link's target): a new file.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Destination::Replace { target, mode: None }),
            Err(e) => return Err(FileError::new(path, e)),
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let link = std::fs::read_link(&target).map_err(|e| FileError::new(path, e))?;
            target = if link.is_absolute() { link } else { parent_dir(&target).join(link) };
            continue;
        }
        if kind.is_dir() {
            return Err(FileError::refused(path, "is a folder: expected the path of a file to write".into()));
        }
        if kind.is_file() {
            return regular_file(path, target, &meta);
        }
        return special_file(path, target, kind);
    }
    Err(FileError::refused(path, format!("more than {MAX_LINKS} symbolic links to follow")))
}

fn regular_file(path: &Path, target: PathBuf, meta: &std::fs::Metadata) -> Result<Destination, FileError> {
    let read_only =
        || FileError::refused(path, "is read-only, so it is not replaced: make it writable or choose another output path".into());
    // No write bit is refused even for root, who could write it: the owner said it must not change.
    if meta.permissions().readonly() {
        return Err(read_only());
    }
    // Opening for writing (without truncating) asks the system whether this user may write it.
    if let Err(e) = std::fs::OpenOptions::new().write(true).open(&target) {
        return Err(if e.kind() == std::io::ErrorKind::PermissionDenied { read_only() } else { FileError::new(path, e) });
    }
    Ok(Destination::Replace { target, mode: permission_bits(meta) })
}

#[cfg(unix)]
fn permission_bits(meta: &std::fs::Metadata) -> Option<u32> {
    use std::os::unix::fs::PermissionsExt;
    Some(meta.permissions().mode() & 0o7777)
}

#[cfg(not(unix))]
fn permission_bits(_: &std::fs::Metadata) -> Option<u32> {
    None
}

#[cfg(unix)]
fn special_file(path: &Path, target: PathBuf, kind: std::fs::FileType) -> Result<Destination, FileError> {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_fifo() || kind.is_char_device() {
        Ok(Destination::Special { target })
    } else if kind.is_block_device() {
        Err(FileError::refused(path, "is a block device: the command writes files, not disks".into()))
    } else {
        Err(FileError::refused(path, "is a socket: expected the path of a file to write".into()))
    }
}

#[cfg(not(unix))]
fn special_file(_: &Path, target: PathBuf, _: std::fs::FileType) -> Result<Destination, FileError> {
    Ok(Destination::Special { target })
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Creates `dir` and its parents if missing, and says so: a mistyped path should not go unnoticed.
pub fn create_folder(dir: &Path) -> Result<(), FileError> {
    match std::fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(_) => Err(FileError::refused(dir, "is a file: expected a folder (or a path where one can be made)".into())),
        Err(_) => {
            std::fs::create_dir_all(dir).map_err(|e| FileError::new(dir, e))?;
            eprintln!("created folder {}", dir.display());
            Ok(())
        }
    }
}

/// Runs `produce` on a temporary path that ends like `path` does (so tools that pick a format from
/// the extension behave), then moves the result to `path` (see the module's rules). On any error
/// the temporary file is removed and `path` is left as it was.
pub fn write_via_temp_path<E>(path: &Path, produce: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E>
where
    E: From<FileError>,
{
    match destination(path)? {
        Destination::Replace { target, mode } => replace_via_temp(path, &target, mode, produce),
        streamed => {
            // Made whole in a private temporary file first, then copied in one piece.
            let temp = temporary_file(path, &std::env::temp_dir(), None)?;
            produce(temp.path())?;
            let bytes = std::fs::read(temp.path()).map_err(|e| FileError::new(path, e))?;
            Ok(write_in_place(path, &streamed, &bytes)?)
        }
    }
}

/// Produces the output in a temporary file beside `target`, then renames it over `target`.
fn replace_via_temp<E>(path: &Path, target: &Path, mode: Option<u32>, produce: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E>
where
    E: From<FileError>,
{
    let dir = parent_dir(target);
    create_folder(&dir)?;
    let temp = temporary_file(path, &dir, mode)?;
    produce(temp.path())?;
    temp.persist(target).map_err(|e| FileError::new(path, e.error))?;
    Ok(())
}

fn temporary_file(path: &Path, dir: &Path, mode: Option<u32>) -> Result<tempfile::NamedTempFile, FileError> {
    let suffix = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    let mut builder = tempfile::Builder::new();
    builder.prefix(".shutter-fmu-").suffix(&suffix);
    // Outputs are ordinary files: readable by others like any file the user writes (tempfile's 0600
    // is for secrets), or with the permissions of the file they replace.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(mode.unwrap_or(0o644)));
    }
    #[cfg(not(unix))]
    let _ = mode;
    builder.tempfile_in(dir).map_err(|e| FileError::new(path, e))
}

fn write_in_place(path: &Path, destination: &Destination, bytes: &[u8]) -> Result<(), FileError> {
    match destination {
        Destination::Stdout => {
            STDOUT_CARRIES_DATA.store(true, Ordering::Relaxed);
            let mut out = std::io::stdout().lock();
            out.write_all(bytes).and_then(|()| out.flush()).map_err(|e| FileError::new(path, e))
        }
        Destination::Special { target } => {
            let mut file = std::fs::OpenOptions::new().write(true).open(target).map_err(|e| FileError::new(path, e))?;
            file.write_all(bytes).and_then(|()| file.flush()).map_err(|e| FileError::new(path, e))
        }
        Destination::Replace { .. } => unreachable!("regular files are replaced, not written in place"),
    }
}

/// Writes `bytes` to `path` (see the module's rules).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    match destination(path)? {
        Destination::Replace { target, mode } => replace_via_temp(path, &target, mode, |temp| {
            let mut file = std::fs::File::create(temp).map_err(|e| FileError::new(path, e))?;
            file.write_all(bytes).map_err(|e| FileError::new(path, e))?;
            file.sync_all().map_err(|e| FileError::new(path, e))
        }),
        streamed => write_in_place(path, &streamed, bytes),
    }
}
