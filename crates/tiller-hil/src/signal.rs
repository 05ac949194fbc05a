//! SIGINT as a flag: a run checks it each sample and stops with its safe output, its log
//! complete and its report printed (exit 130), instead of dying mid-write.

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_sigint(_: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Installs a SIGINT handler that sets the returned flag (once per process; later calls
/// return the same flag). A second Ctrl-C is caught too: the run still stops cleanly.
pub fn sigint_flag() -> &'static AtomicBool {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        // SAFETY: a handler that only stores to an atomic, installed with a zeroed
        // sigaction (an empty mask) and SA_RESTART so that interrupted reads resume.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(libc::SIGINT, &sa, std::ptr::null_mut());
        }
    });
    &INTERRUPTED
}
