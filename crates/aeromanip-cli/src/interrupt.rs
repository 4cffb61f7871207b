//! Ctrl-C. Without a handler SIGINT kills the process at once, silently, and a user cannot
//! tell whether a log was written. A SIGINT only raises [`REQUESTED`]; the running
//! simulation looks at it between steps, stops, and the CLI says so and writes nothing.
//! An output being written looks at it between writes: its temporary file is removed, an
//! existing file at its path is left as it was, and the CLI says which outputs it wrote
//! before (see `commands::write_outputs`).
//!
//! After a SIGINT the handler restores the default action, so that a second Ctrl-C still
//! kills a process that does not look (a scenario being set up, a FIFO whose reader never
//! comes). Not while a temporary file exists ([`TEMP_FILES`]): killing the process then
//! would leave it behind, and its writer looks again at its next write (a regular file
//! does not block the way a FIFO does).

use aeromanip_cli::atomic::Interrupt;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Set by the SIGINT handler; read by the simulation loops and the output writers.
pub static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Temporary output files that exist now, counted by the writers ([`Interrupt`]).
static TEMP_FILES: AtomicUsize = AtomicUsize::new(0);

/// Held by the tests that set [`REQUESTED`]: they run on threads of one process.
#[cfg(test)]
pub static TEST_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// What the output writers need to stop on Ctrl-C without leaving a temporary file.
pub fn for_writers() -> Interrupt<'static> {
    Interrupt {
        requested: &REQUESTED,
        temp_files: &TEMP_FILES,
    }
}

/// Installs the handler (Unix; elsewhere Ctrl-C keeps its default).
pub fn install() {
    #[cfg(unix)]
    unix::install();
}

#[cfg(unix)]
mod unix {
    use std::ffi::c_int;
    use std::sync::atomic::Ordering;

    /// `SIGINT` and `SIG_DFL` are 2 and 0 on every Unix. Declared here rather than taken
    /// from the `libc` crate: these lines are all the CLI needs of it, and std links the C
    /// library anyway.
    pub(super) const SIGINT: c_int = 2;
    pub(super) const SIG_DFL: usize = 0;

    extern "C" {
        /// POSIX `signal`; `handler` is a `void (*)(int)` or `SIG_DFL`. Returns the
        /// previous handler.
        pub(super) fn signal(signum: c_int, handler: usize) -> usize;
    }

    /// Only async-signal-safe work: atomic loads and stores, and `signal` (POSIX lists it
    /// as safe). `REQUESTED` is stored before `TEMP_FILES` is read, and a writer counts
    /// its file before it reads `REQUESTED`: if this sees no file, the writer sees the
    /// request and makes none.
    pub(super) extern "C" fn on_sigint(_: c_int) {
        super::REQUESTED.store(true, Ordering::SeqCst);
        let next = if super::TEMP_FILES.load(Ordering::SeqCst) == 0 {
            SIG_DFL
        } else {
            // Installed again, not merely kept: where `signal` has System V semantics
            // the action was reset to the default on entry.
            handler()
        };
        // SAFETY: sets the action of a valid signal number to the default or to this
        // handler.
        unsafe {
            signal(SIGINT, next);
        }
    }

    /// [`on_sigint`] as `signal` takes it.
    pub(super) fn handler() -> usize {
        let handler: extern "C" fn(c_int) = on_sigint;
        handler as usize
    }

    pub(super) fn install() {
        // SAFETY: `on_sigint` has the C signature `signal` expects and does only
        // async-signal-safe work.
        unsafe {
            signal(SIGINT, handler());
        }
    }
}

#[cfg(all(test, unix))]
mod tests {
    use super::unix::{handler, signal, SIGINT, SIG_DFL};
    use super::*;
    use std::ffi::c_int;

    extern "C" {
        /// POSIX `raise`: the handler has run when it returns.
        fn raise(sig: c_int) -> c_int;
    }

    /// The action SIGINT has now.
    fn action() -> usize {
        // SAFETY: reads the action by setting it, and sets it back at once.
        unsafe {
            let now = signal(SIGINT, SIG_DFL);
            signal(SIGINT, now);
            now
        }
    }

    /// The only test of the process-wide signal action. A second SIGINT that killed the
    /// process fails it outright.
    #[test]
    fn sigint_kills_only_once_no_temporary_file_exists() {
        let _lock = TEST_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        install();
        TEMP_FILES.fetch_add(1, Ordering::SeqCst);
        for _ in 0..2 {
            // SAFETY: SIGINT is handled: the handler sets an atomic and the action.
            assert_eq!(unsafe { raise(SIGINT) }, 0);
            assert!(requested());
            assert_eq!(action(), handler(), "a temporary file exists: still caught");
        }
        TEMP_FILES.fetch_sub(1, Ordering::SeqCst);
        // SAFETY: as above; the handler is still installed.
        assert_eq!(unsafe { raise(SIGINT) }, 0);
        assert_eq!(
            action(),
            SIG_DFL,
            "no temporary file: the next SIGINT kills"
        );
        REQUESTED.store(false, Ordering::SeqCst);
    }
}
