//! Where an output goes, and writing it so that a regular file appears whole or not at all.
//!
//! Both the MCAP log and the SVG plot are written through [`Output`], which decides what to
//! do from what is at the path now (see [`destination`]):
//!
//! - nothing, or a regular file: write a new `.NAME.tmp-PID` beside it and rename it onto
//!   the path at the end, so a half-written file never appears and a failed write leaves
//!   an existing file untouched. The temporary file is always a new one: a file or link
//!   already at that name is left alone and the next name (`.NAME.tmp-PID-1`, …) tried;
//! - a symbolic link: the same at the file the link points to, so the link stays;
//! - a device, FIFO or socket (`/dev/null`, `mkfifo`): open it and write in place. Renaming
//!   onto it would replace the node itself with a regular file (as root, even `/dev/null`).
//! - a folder: an error.

use std::fs::{File, OpenOptions};
use std::io::{self, ErrorKind, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Links followed before giving up, as Linux's `ELOOP` limit.
const MAX_LINK_HOPS: usize = 40;

/// How an output path is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WriteMode {
    /// A regular file (or none yet): written beside and renamed onto it.
    Replace,
    /// A device, FIFO or socket: written in place, no temporary file, no seeking.
    Stream,
}

/// The file that writing a path really writes, and how.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Destination {
    /// The requested path with every symbolic link followed and its folder made absolute
    /// and canonical: two outputs are the same file when their `path`s are equal.
    pub path: PathBuf,
    /// How it is written.
    pub mode: WriteMode,
}

/// Where writing `requested` goes. Fails, with a message naming the folder or link at
/// fault, when the folder does not exist or is not a folder, when the path is a folder, or
/// when links loop. Nothing is created; the CLI calls this for every output before it
/// simulates, so a bad path fails in milliseconds rather than after the run.
pub fn destination(requested: &Path) -> io::Result<Destination> {
    let resolved = follow_links(requested)?;
    locate(&resolved).map_err(|e| {
        if resolved == requested {
            e
        } else {
            let note = format!("{e} (the link resolves to '{}')", resolved.display());
            io::Error::new(e.kind(), note)
        }
    })
}

/// [`destination`] of a path that is not a link.
fn locate(path: &Path) -> io::Result<Destination> {
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(ErrorKind::InvalidInput, "the path names no file"))?;
    let path = canonical_folder(parent_dir(path))?.join(name);
    let mode = write_mode(&path)?;
    Ok(Destination { path, mode })
}

/// `dir`, absolute and without links, `.` or `..`; an error naming it if it is missing or
/// not a folder.
fn canonical_folder(dir: &Path) -> io::Result<PathBuf> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => std::fs::canonicalize(dir),
        Ok(_) => Err(io::Error::new(
            ErrorKind::NotADirectory,
            format!("'{}' is not a folder", dir.display()),
        )),
        Err(e) if e.kind() == ErrorKind::NotFound => Err(io::Error::new(
            ErrorKind::NotFound,
            format!("folder '{}' does not exist", dir.display()),
        )),
        Err(e) => Err(e),
    }
}

/// How to write what is at `path` now (links already followed).
fn write_mode(path: &Path) -> io::Result<WriteMode> {
    match std::fs::metadata(path) {
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(WriteMode::Replace),
        Err(e) => Err(e),
        Ok(m) if m.is_file() => Ok(WriteMode::Replace),
        Ok(m) if m.is_dir() => Err(io::Error::new(
            ErrorKind::IsADirectory,
            "the path is a folder; give a file name",
        )),
        Ok(_) => Ok(WriteMode::Stream),
    }
}

/// `path` with symbolic links followed one hop at a time, so that a dangling link still
/// resolves (to the file it would create). `canonicalize` cannot: it needs the file.
fn follow_links(path: &Path) -> io::Result<PathBuf> {
    let mut current = path.to_owned();
    for _ in 0..MAX_LINK_HOPS {
        match std::fs::symlink_metadata(&current) {
            Ok(m) if m.file_type().is_symlink() => {
                // A relative link is relative to the folder holding it; `join` keeps an
                // absolute one as it is.
                current = parent_dir(&current).join(std::fs::read_link(&current)?);
            }
            _ => return Ok(current),
        }
    }
    Err(io::Error::other(format!(
        "more than {MAX_LINK_HOPS} symbolic links from '{}' (a loop?)",
        path.display()
    )))
}

/// The folder holding `path`: `.` for a bare file name.
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// An output being written: the temporary file beside the destination, or the device or
/// FIFO itself. A temporary file is removed on drop unless [`Output::commit`] renamed it.
#[derive(Debug)]
pub(crate) struct Output {
    file: File,
    /// `(temporary, destination)` of a [`WriteMode::Replace`] output.
    rename: Option<(PathBuf, PathBuf)>,
    committed: bool,
}

impl Output {
    /// Starts writing `requested` as [`destination`] says. Opening a FIFO waits for its
    /// reader, as any writer does.
    pub(crate) fn create(requested: &Path) -> io::Result<Self> {
        let dest = destination(requested)?;
        let output = match dest.mode {
            // No truncation: a device has nothing to truncate, and a FIFO must not be.
            WriteMode::Stream => Output {
                file: OpenOptions::new().write(true).open(&dest.path)?,
                rename: None,
                committed: false,
            },
            WriteMode::Replace => {
                let (temp, file) = create_temp_beside(&dest.path)?;
                Output {
                    file,
                    rename: Some((temp, dest.path)),
                    committed: false,
                }
            }
        };
        output.keep_permissions()?;
        Ok(output)
    }

    /// Whether this output can seek (a regular file) or must be written front to back.
    pub(crate) fn is_stream(&self) -> bool {
        self.rename.is_none()
    }

    /// Gives the new file the permissions of the one it replaces: overwriting a private
    /// (0600) or group-writable log should not reset it to the umask's default.
    fn keep_permissions(&self) -> io::Result<()> {
        let Some((_, dest)) = &self.rename else {
            return Ok(());
        };
        match std::fs::metadata(dest) {
            Ok(m) => self.file.set_permissions(m.permissions()),
            Err(_) => Ok(()),
        }
    }

    /// Finishes the output: a regular file is synced and renamed onto its destination. A
    /// stream was written in place and is not synced: `fsync` fails on a FIFO or
    /// `/dev/null`, and what reaches a device is not ours to make durable.
    pub(crate) fn commit(mut self) -> io::Result<()> {
        if let Some((temp, dest)) = &self.rename {
            self.file.sync_all()?;
            std::fs::rename(temp, dest)?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Seek for Output {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.file.seek(pos)
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if let (false, Some((temp, _))) = (self.committed, &self.rename) {
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// Names tried for the temporary file: `.NAME.tmp-PID`, then `.NAME.tmp-PID-1` and on.
/// A name is taken when a run with the same process id (a container's, say) was killed
/// before it could remove its file; a few of those are plenty.
const TEMP_NAME_TRIES: u32 = 16;

/// Creates a new temporary file beside `target`, which names a file ([`destination`]
/// checked that). Never opens an existing name: a stale file there is not truncated, and
/// a link planted there is not followed (`O_EXCL` fails on any link, even a dangling one).
fn create_temp_beside(target: &Path) -> io::Result<(PathBuf, File)> {
    for attempt in 0..TEMP_NAME_TRIES {
        let temp = temp_path_beside(target, attempt);
        match OpenOptions::new().write(true).create_new(true).open(&temp) {
            Ok(file) => return Ok((temp, file)),
            Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
            Err(e) => {
                let note = format!("cannot create temporary file '{}': {e}", temp.display());
                return Err(io::Error::new(e.kind(), note));
            }
        }
    }
    Err(io::Error::new(
        ErrorKind::AlreadyExists,
        format!(
            "temporary files '{}' to '{}' all exist already (left by killed runs?); \
             remove them",
            temp_path_beside(target, 0).display(),
            temp_path_beside(target, TEMP_NAME_TRIES - 1).display()
        ),
    ))
}

/// The `attempt`-th temporary name beside `target`: `.NAME.tmp-PID`, then
/// `.NAME.tmp-PID-ATTEMPT`.
fn temp_path_beside(target: &Path, attempt: u32) -> PathBuf {
    let name = target.file_name().unwrap_or_default().to_string_lossy();
    let pid = std::process::id();
    let temp = match attempt {
        0 => format!(".{name}.tmp-{pid}"),
        n => format!(".{name}.tmp-{pid}-{n}"),
    };
    parent_dir(target).join(temp)
}
