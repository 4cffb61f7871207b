//! Where an output goes, and writing it so that a regular file appears whole or not at all.
//!
//! Both the MCAP log and the SVG plot are written through `Output`, which decides what to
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
//!
//! An [`Interrupt`] (the CLI's Ctrl-C) stops an output between two writes: its temporary
//! file is removed and an existing file at the path is left as it was.

use std::fs::{File, OpenOptions};
use std::io::{self, ErrorKind, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Why `path` is the wrong name for a file of the format `extension` (`"mcap"`, `"svg"`):
/// a name with another extension (`p.png` for an SVG) would get a file that no viewer of
/// that extension opens. A name without one, or a FIFO or device already there
/// (`log.fifo`, `/dev/stdout`), is taken as is. `what` names the output in the message.
pub fn extension_mismatch(what: &str, path: &Path, extension: &str) -> Option<String> {
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return None;
    }
    let given = path.extension()?.to_string_lossy().to_lowercase();
    (given != extension).then(|| {
        format!(
            "the {what} '{}': the file is {}, so its name must end in .{extension} (or have \
             no extension)",
            path.display(),
            extension.to_uppercase()
        )
    })
}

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
    if is_standard_output(requested) {
        return Ok(Destination {
            path: PathBuf::from(STANDARD_OUTPUT),
            mode: WriteMode::Stream,
        });
    }
    // A device, FIFO or socket reached through the kernel's own links (`/dev/stdout` to
    // a pipe: `/proc/self/fd/1` reads as `pipe:[…]`, which is no path) is written where
    // it is asked for.
    if let Ok(m) = std::fs::metadata(requested) {
        if !m.is_file() && !m.is_dir() {
            let canonical = std::fs::canonicalize(requested).ok().filter(|p| p.exists());
            let path = canonical.unwrap_or_else(|| requested.to_owned());
            return Ok(Destination {
                path,
                mode: WriteMode::Stream,
            });
        }
    }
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

/// The name of standard output as an output path (`--out -`).
pub const STANDARD_OUTPUT: &str = "-";

/// Whether `path` names this process's standard output: `-`, or `/dev/stdout` and its
/// kin. Written through the descriptor itself, so that a shell's `>>` appends and an
/// earlier writer's output stays (opening the path again would start at its beginning, or
/// replace a regular file that standard output is).
pub fn is_standard_output(path: &Path) -> bool {
    let names = [
        STANDARD_OUTPUT,
        "/dev/stdout",
        "/dev/fd/1",
        "/proc/self/fd/1",
    ];
    names.iter().any(|n| path == Path::new(n))
}

/// [`destination`], and for a file to be replaced, a temporary file made beside it and
/// removed at once: a folder this process may not write to (permissions, a read-only
/// file system) fails now, before a run, instead of after it (`destination` only reads).
pub fn writable_destination(
    requested: &Path,
    interrupt: Option<Interrupt<'_>>,
) -> io::Result<Destination> {
    let dest = destination(requested)?;
    if dest.mode == WriteMode::Replace {
        drop(Output::beside(dest.path.clone(), interrupt)?);
    }
    Ok(dest)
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

/// Lets a signal handler stop outputs being written without leaving a temporary file
/// behind. The CLI's Ctrl-C handler owns both atomics (a handler can reach only statics);
/// the writers of this crate take an `Interrupt` where the caller has one.
#[derive(Clone, Copy, Debug)]
pub struct Interrupt<'a> {
    /// Once set, every write, and the commit, of an output fails: its temporary file is
    /// removed and the file at its path is left as it was. A FIFO or device stops where
    /// it was.
    pub requested: &'a AtomicBool,
    /// The temporary files that exist now: raised before one is created, lowered after it
    /// is renamed or removed. While it is not zero, a signal that killed the process
    /// would leave one behind; the handler must let [`Interrupt::requested`] stop the
    /// writer instead.
    pub temp_files: &'a AtomicUsize,
}

impl Interrupt<'_> {
    fn check(&self) -> io::Result<()> {
        if self.requested.load(Ordering::SeqCst) {
            // Not `ErrorKind::Interrupted`: `write_all` retries that forever.
            Err(io::Error::other("interrupted before it was complete"))
        } else {
            Ok(())
        }
    }
}

/// One count in [`Interrupt::temp_files`], held for as long as a temporary file may exist.
#[derive(Debug)]
struct TempFileCount<'a>(Option<&'a AtomicUsize>);

impl<'a> TempFileCount<'a> {
    fn raise(interrupt: Option<Interrupt<'a>>) -> Self {
        let count = interrupt.map(|i| i.temp_files);
        if let Some(c) = count {
            c.fetch_add(1, Ordering::SeqCst);
        }
        TempFileCount(count)
    }
}

impl Drop for TempFileCount<'_> {
    fn drop(&mut self) {
        if let Some(c) = self.0 {
            c.fetch_sub(1, Ordering::SeqCst);
        }
    }
}

/// An output being written: the temporary file beside the destination, or the device or
/// FIFO itself. A temporary file is removed on drop unless [`Output::commit`] renamed it.
#[derive(Debug)]
pub(crate) struct Output<'a> {
    file: File,
    /// `(temporary, destination)` of a [`WriteMode::Replace`] output.
    rename: Option<(PathBuf, PathBuf)>,
    committed: bool,
    interrupt: Option<Interrupt<'a>>,
    /// Dropped after [`Drop::drop`] removed the temporary file, so the count never says
    /// none while one exists.
    _count: TempFileCount<'a>,
}

impl<'a> Output<'a> {
    /// Starts writing `requested` as [`destination`] says, stopped by `interrupt` where
    /// given. Opening a FIFO waits for its reader, as any writer does (until interrupted).
    pub(crate) fn create(requested: &Path, interrupt: Option<Interrupt<'a>>) -> io::Result<Self> {
        let dest = destination(requested)?;
        let output = match dest.mode {
            WriteMode::Stream => Output {
                file: open_stream(&dest.path, interrupt)?,
                rename: None,
                committed: false,
                interrupt,
                _count: TempFileCount(None),
            },
            WriteMode::Replace => Self::beside(dest.path, interrupt)?,
        };
        output.keep_permissions()?;
        Ok(output)
    }

    /// A new temporary file beside `dest`, to be renamed onto it.
    fn beside(dest: PathBuf, interrupt: Option<Interrupt<'a>>) -> io::Result<Self> {
        // Counted before the file exists and checked after: a handler that saw no
        // temporary file had set `requested` first, and then none is made.
        let count = TempFileCount::raise(interrupt);
        interrupt.map_or(Ok(()), |i| i.check())?;
        let (temp, file) = create_temp_beside(&dest)?;
        Ok(Output {
            file,
            rename: Some((temp, dest)),
            committed: false,
            interrupt,
            _count: count,
        })
    }

    /// Whether this output can seek (a regular file) or must be written front to back.
    pub(crate) fn is_stream(&self) -> bool {
        self.rename.is_none()
    }

    /// Fails once the interrupt was requested.
    fn check(&self) -> io::Result<()> {
        self.interrupt.map_or(Ok(()), |i| i.check())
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

    /// Finishes the output: a regular file is synced and renamed onto its destination,
    /// unless interrupted before the rename (a sync can take long). A stream was written
    /// in place and is not synced: `fsync` fails on a FIFO or `/dev/null`, and what
    /// reaches a device is not ours to make durable.
    pub(crate) fn commit(mut self) -> io::Result<()> {
        if let Some((temp, dest)) = &self.rename {
            self.check()?;
            self.file.sync_all()?;
            self.check()?;
            std::fs::rename(temp, dest)?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Write for Output<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.check()?;
        self.file.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Seek for Output<'_> {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.file.seek(pos)
    }
}

impl Drop for Output<'_> {
    fn drop(&mut self) {
        if let (false, Some((temp, _))) = (self.committed, &self.rename) {
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// Opens a device or FIFO for writing, in place. No truncation: a device has nothing to
/// truncate, and a FIFO must not be.
fn open_stream(path: &Path, interrupt: Option<Interrupt<'_>>) -> io::Result<File> {
    if is_standard_output(path) {
        // A second handle on descriptor 1: its offset and append flag are standard
        // output's own.
        use std::os::fd::AsFd;
        return Ok(File::from(std::io::stdout().as_fd().try_clone_to_owned()?));
    }
    #[cfg(unix)]
    if let Some(interrupt) = interrupt {
        use std::os::unix::fs::FileTypeExt;
        if std::fs::metadata(path)?.file_type().is_fifo() {
            return open_fifo(path, interrupt);
        }
    }
    let _ = interrupt;
    OpenOptions::new().write(true).open(path)
}

/// How often a FIFO without a reader is tried again, and the interrupt checked.
#[cfg(unix)]
const FIFO_RETRY: std::time::Duration = std::time::Duration::from_millis(20);

/// Opens a FIFO for writing once it has a reader, as a blocking open would, but stops when
/// `interrupt` is requested: a blocking open is restarted after the signal handler, so
/// Ctrl-C alone could not end a wait for a reader that never comes.
#[cfg(unix)]
fn open_fifo(path: &Path, interrupt: Interrupt<'_>) -> io::Result<File> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::OpenOptionsExt;
    loop {
        interrupt.check()?;
        let opened = OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(path);
        match opened {
            Ok(file) => {
                // Blocking writes from here on, as a plain open gives.
                // SAFETY: `fcntl` on a descriptor this `File` owns and keeps open.
                let cleared = unsafe {
                    let flags = libc::fcntl(file.as_raw_fd(), libc::F_GETFL);
                    libc::fcntl(file.as_raw_fd(), libc::F_SETFL, flags & !libc::O_NONBLOCK)
                };
                return match cleared {
                    -1 => Err(io::Error::last_os_error()),
                    _ => Ok(file),
                };
            }
            // No reader yet (POSIX: ENXIO for a write-only, non-blocking open).
            Err(e) if e.raw_os_error() == Some(libc::ENXIO) => std::thread::sleep(FIFO_RETRY),
            Err(e) => return Err(e),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty folder for one test (no `CARGO_TARGET_TMPDIR` in unit tests),
    /// removed when dropped so that test runs leave nothing in the system's temporary
    /// folder; a failing test's folder is kept, for a look at what it wrote.
    struct Scratch(PathBuf);

    impl std::ops::Deref for Scratch {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            if !std::thread::panicking() {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    fn scratch(test: &str) -> Scratch {
        let name = format!("aeromanip-atomic-{test}-{}", std::process::id());
        let dir = std::env::temp_dir().join(name);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn files_in(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// The two atomics a Ctrl-C handler owns, here local to one test.
    #[derive(Default)]
    struct Handler {
        requested: AtomicBool,
        temp_files: AtomicUsize,
    }

    impl Handler {
        fn interrupt(&self) -> Option<Interrupt<'_>> {
            Some(Interrupt {
                requested: &self.requested,
                temp_files: &self.temp_files,
            })
        }

        fn press(&self) {
            self.requested.store(true, Ordering::SeqCst);
        }

        fn temp_files(&self) -> usize {
            self.temp_files.load(Ordering::SeqCst)
        }
    }

    #[test]
    fn a_temporary_file_is_counted_while_it_exists() {
        let dir = scratch("counted");
        let handler = Handler::default();
        let mut out = Output::create(&dir.join("x"), handler.interrupt()).unwrap();
        out.write_all(b"new").unwrap();
        assert_eq!(handler.temp_files(), 1);
        assert_eq!(files_in(&dir), [format!(".x.tmp-{}", std::process::id())]);
        out.commit().unwrap();
        assert_eq!(handler.temp_files(), 0);
        assert_eq!(std::fs::read(dir.join("x")).unwrap(), b"new");
        assert_eq!(files_in(&dir), ["x"]);
    }

    #[test]
    fn an_interrupt_between_writes_removes_the_temporary_file() {
        let dir = scratch("between-writes");
        std::fs::write(dir.join("x"), "old").unwrap();
        let handler = Handler::default();
        let mut out = Output::create(&dir.join("x"), handler.interrupt()).unwrap();
        out.write_all(b"half").unwrap();
        handler.press();
        let err = out.write_all(b" and the rest").unwrap_err();
        assert!(err.to_string().contains("interrupted"), "{err}");
        assert!(out.commit().is_err());
        assert_eq!(std::fs::read(dir.join("x")).unwrap(), b"old");
        assert_eq!(files_in(&dir), ["x"]);
        assert_eq!(handler.temp_files(), 0);
    }

    #[test]
    fn an_interrupt_after_the_last_write_stops_the_rename() {
        let dir = scratch("before-rename");
        let handler = Handler::default();
        let mut out = Output::create(&dir.join("x"), handler.interrupt()).unwrap();
        out.write_all(b"whole").unwrap();
        handler.press();
        assert!(out.commit().is_err());
        assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
        assert_eq!(handler.temp_files(), 0);
    }

    #[test]
    fn an_interrupt_before_creating_creates_nothing() {
        let dir = scratch("before-create");
        let handler = Handler::default();
        handler.press();
        assert!(Output::create(&dir.join("x"), handler.interrupt()).is_err());
        assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
        assert_eq!(handler.temp_files(), 0);
    }

    #[test]
    fn temporary_names_count_up_after_the_first() {
        let x = Path::new("dir/x.mcap");
        let pid = std::process::id();
        assert_eq!(
            temp_path_beside(x, 0),
            Path::new(&format!("dir/.x.mcap.tmp-{pid}"))
        );
        assert_eq!(
            temp_path_beside(x, 3),
            Path::new(&format!("dir/.x.mcap.tmp-{pid}-3"))
        );
    }
}
