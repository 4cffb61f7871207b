//! Ctrl-C. Without a handler SIGINT kills the process at once, silently, and a user cannot
//! tell whether a log was written. The first SIGINT only raises [`REQUESTED`]; the running
//! simulation looks at it between steps, stops, and the CLI says so and writes nothing. The
//! handler then restores the default action, so a second Ctrl-C still kills a process that
//! no longer looks (one busy writing a long log, say).

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by the SIGINT handler; read by the simulation loops.
pub static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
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
    /// from the `libc` crate: these two lines are all the CLI needs of it, and std links
    /// the C library anyway.
    const SIGINT: c_int = 2;
    const SIG_DFL: usize = 0;

    extern "C" {
        /// POSIX `signal`; `handler` is a `void (*)(int)` or `SIG_DFL`.
        fn signal(signum: c_int, handler: usize) -> usize;
    }

    /// Only async-signal-safe work: an atomic store, and `signal` (POSIX lists it as safe).
    extern "C" fn on_sigint(_: c_int) {
        super::REQUESTED.store(true, Ordering::Relaxed);
        // SAFETY: restores the default action of a valid signal number.
        unsafe {
            signal(SIGINT, SIG_DFL);
        }
    }

    pub(super) fn install() {
        let handler: extern "C" fn(c_int) = on_sigint;
        // SAFETY: `on_sigint` has the C signature `signal` expects and does only
        // async-signal-safe work.
        unsafe {
            signal(SIGINT, handler as usize);
        }
    }
}
