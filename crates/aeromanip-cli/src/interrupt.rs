//! Ctrl-C, SIGTERM and SIGHUP. Without a handler each kills the process at once,
//! silently: a user cannot tell whether a log was written, and a log being written leaves
//! its temporary file behind (a batch scheduler's SIGTERM at a job's time limit, a closed
//! terminal's SIGHUP). One of them only raises [`REQUESTED`]; the running simulation looks
//! at it between steps, stops, and the CLI says so and writes nothing. An output being
//! written looks at it between writes: its temporary file is removed, an existing file at
//! its path is left as it was, and the CLI says which outputs it wrote before (see
//! `commands::write_outputs`). Then the process ends by the signal itself
//! ([`end_by_signal`]): a shell sees it killed by the signal (128 + its number) and a
//! script's loop stops, as for any program the signal stops.
//!
//! After a signal the handler restores that signal's default action, so that a second one
//! still kills a process that does not look (a scenario being set up, a FIFO whose reader
//! never comes). Not while a temporary file exists ([`TEMP_FILES`]): killing the process
//! then would leave it behind, and its writer looks again at its next write (a regular
//! file does not block the way a FIFO does).
//!
//! A signal the process was started with ignored stays ignored: `nohup aeromanip …`
//! survives a hang-up, and a shell's background job `aeromanip … &` in a script is not
//! stopped by a Ctrl-C meant for the foreground.

use aeromanip_cli::atomic::Interrupt;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicUsize, Ordering};

/// Set by the signal handler; read by the simulation loops and the output writers.
pub static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The first handled signal that arrived (0: none yet), for the message and exit status.
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// Temporary output files that exist now, counted by the writers ([`Interrupt`]).
static TEMP_FILES: AtomicUsize = AtomicUsize::new(0);

/// Held by the tests that set [`REQUESTED`]: they run on threads of one process.
#[cfg(test)]
pub static TEST_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Whether a stop was requested (Ctrl-C, SIGTERM or SIGHUP).
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// What stopped the process, as the CLI reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cause {
    /// How the message says it: "interrupted (Ctrl-C)", "terminated (SIGTERM)", ….
    pub what: &'static str,
    /// The exit status a shell gives a process killed by the signal: 128 + its number.
    pub exit_code: u8,
}

/// The cause of the stop requested: the first signal that arrived. A request without a
/// signal (the tests set [`REQUESTED`]) reads as Ctrl-C.
pub fn cause() -> Cause {
    cause_of(SIGNAL.load(Ordering::SeqCst))
}

/// [`Cause`] of signal number `signal` (POSIX numbers, the same on every Unix).
fn cause_of(signal: i32) -> Cause {
    match signal {
        15 => Cause {
            what: "terminated (SIGTERM)",
            exit_code: 143,
        },
        1 => Cause {
            what: "hung up (SIGHUP)",
            exit_code: 129,
        },
        _ => Cause {
            what: "interrupted (Ctrl-C)",
            exit_code: 130,
        },
    }
}

/// What the output writers need to stop on a signal without leaving a temporary file.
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

/// Ends the process by the signal that stopped it, with that signal's default action, once
/// the CLI has cleaned up and said what it did. A shell then sees the process killed by
/// the signal (status 128 + its number, as [`Cause::exit_code`]), and a script's loop
/// stops at Ctrl-C as it does for any program killed by it; an exit with status 130 would
/// let the loop go on. Returns only where no signal arrived (a test set [`REQUESTED`]) or
/// off Unix; the caller then exits with [`Cause::exit_code`].
pub fn end_by_signal() {
    #[cfg(unix)]
    unix::end_by(SIGNAL.load(Ordering::SeqCst));
}

#[cfg(unix)]
mod unix {
    use std::ffi::c_int;
    use std::sync::atomic::Ordering;

    /// Signal numbers and actions, the same on every Unix (POSIX fixes these three
    /// numbers). Declared here rather than taken from the `libc` crate: these lines are all
    /// the CLI needs of it, and std links the C library anyway.
    pub(super) const SIGHUP: c_int = 1;
    pub(super) const SIGINT: c_int = 2;
    pub(super) const SIGTERM: c_int = 15;
    pub(super) const SIG_DFL: usize = 0;
    pub(super) const SIG_IGN: usize = 1;

    /// The signals that stop a run: installed in this order, SIGINT last (a test that sees
    /// SIGINT caught knows the others are).
    pub(super) const HANDLED: [c_int; 3] = [SIGHUP, SIGTERM, SIGINT];

    extern "C" {
        /// POSIX `signal`; `handler` is a `void (*)(int)`, `SIG_DFL` or `SIG_IGN`.
        /// Returns the previous handler.
        pub(super) fn signal(signum: c_int, handler: usize) -> usize;
    }

    /// Only async-signal-safe work: atomic loads and stores, and `signal` (POSIX lists it
    /// as safe). `REQUESTED` is stored before `TEMP_FILES` is read, and a writer counts
    /// its file before it reads `REQUESTED`: if this sees no file, the writer sees the
    /// request and makes none.
    pub(super) extern "C" fn on_signal(signum: c_int) {
        // The first signal names the cause; a later one of another kind does not rename it.
        let _ = super::SIGNAL.compare_exchange(0, signum, Ordering::SeqCst, Ordering::SeqCst);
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
            signal(signum, next);
        }
    }

    /// [`on_signal`] as `signal` takes it.
    pub(super) fn handler() -> usize {
        let handler: extern "C" fn(c_int) = on_signal;
        handler as usize
    }

    extern "C" {
        /// POSIX `raise`: delivers `signum` to the calling thread.
        fn raise(signum: c_int) -> c_int;
    }

    /// Restores `signum`'s default action and raises it (nothing for 0).
    pub(super) fn end_by(signum: c_int) {
        if signum != 0 {
            // SAFETY: a valid signal number and its default action; its default ends the
            // process.
            unsafe {
                signal(signum, SIG_DFL);
                raise(signum);
            }
        }
    }

    pub(super) fn install() {
        for signum in HANDLED {
            // `signal` cannot read an action without setting one: ignoring the signal
            // for that instant never breaks a `nohup` (its signal stays ignored
            // throughout); a signal in that instant of start-up is lost.
            // SAFETY: `on_signal` has the C signature `signal` expects and does only
            // async-signal-safe work; `SIG_IGN` is a valid action.
            unsafe {
                if signal(signum, SIG_IGN) != SIG_IGN {
                    signal(signum, handler());
                }
            }
        }
    }
}

#[cfg(all(test, unix))]
mod tests {
    use super::unix::{handler, signal, HANDLED, SIGHUP, SIGINT, SIGTERM, SIG_DFL, SIG_IGN};
    use super::*;
    use std::ffi::c_int;

    extern "C" {
        /// POSIX `raise`: the handler has run when it returns.
        fn raise(sig: c_int) -> c_int;
    }

    /// The action `signum` has now.
    fn action(signum: c_int) -> usize {
        // SAFETY: reads the action by setting it, and sets it back at once.
        unsafe {
            let now = signal(signum, SIG_DFL);
            signal(signum, now);
            now
        }
    }

    /// The only test of the process-wide signal actions. A second signal that killed the
    /// process fails it outright.
    #[test]
    fn each_signal_kills_only_once_no_temporary_file_exists() {
        let _lock = TEST_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // The defaults, whatever this test process was started with (`nohup cargo test`
        // ignores SIGHUP; a script's background job, SIGINT): `install` keeps an ignored
        // signal ignored.
        for signum in HANDLED {
            // SAFETY: the default action of a valid signal number.
            unsafe { signal(signum, SIG_DFL) };
        }
        for signum in HANDLED {
            SIGNAL.store(0, Ordering::SeqCst);
            install();
            TEMP_FILES.fetch_add(1, Ordering::SeqCst);
            for _ in 0..2 {
                // SAFETY: the signal is handled: the handler sets atomics and the action.
                assert_eq!(unsafe { raise(signum) }, 0);
                assert!(requested());
                assert_eq!(cause(), cause_of(signum), "signal {signum}");
                assert_eq!(action(signum), handler(), "a temporary file exists: caught");
            }
            TEMP_FILES.fetch_sub(1, Ordering::SeqCst);
            // SAFETY: as above; the handler is still installed.
            assert_eq!(unsafe { raise(signum) }, 0);
            assert_eq!(
                action(signum),
                SIG_DFL,
                "no temporary file: the next one kills"
            );
            REQUESTED.store(false, Ordering::SeqCst);
        }
        // The first signal names the cause.
        SIGNAL.store(0, Ordering::SeqCst);
        install();
        TEMP_FILES.fetch_add(1, Ordering::SeqCst);
        // SAFETY: as above.
        assert_eq!(unsafe { raise(SIGTERM) }, 0);
        // SAFETY: as above.
        assert_eq!(unsafe { raise(SIGINT) }, 0);
        assert_eq!(cause().exit_code, 143);
        TEMP_FILES.fetch_sub(1, Ordering::SeqCst);
        // An ignored signal stays ignored (`nohup`), the others are caught.
        // SAFETY: `SIG_IGN` is a valid action; restored below.
        unsafe { signal(SIGHUP, SIG_IGN) };
        install();
        assert_eq!(action(SIGHUP), SIG_IGN);
        assert_eq!((action(SIGINT), action(SIGTERM)), (handler(), handler()));
        for signum in HANDLED {
            // SAFETY: the default actions, as the test harness had them.
            unsafe { signal(signum, SIG_DFL) };
        }
        SIGNAL.store(0, Ordering::SeqCst);
        REQUESTED.store(false, Ordering::SeqCst);
    }

    #[test]
    fn each_cause_has_the_shells_exit_status() {
        assert_eq!(cause_of(SIGINT).exit_code, 128 + 2);
        assert_eq!(cause_of(SIGHUP).exit_code, 128 + 1);
        assert_eq!(cause_of(SIGTERM).exit_code, 128 + 15);
        assert!(cause_of(SIGTERM).what.contains("SIGTERM"));
    }
}
