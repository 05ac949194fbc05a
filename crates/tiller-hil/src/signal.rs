//! SIGINT and SIGTERM as flags: a run checks SIGINT's each sample and stops with its safe
//! output, its log complete and its report printed (exit 130), instead of dying
//! mid-write; a device emulator checks SIGTERM's between sessions and exits 0 with its
//! summary.

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static TERMINATED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_sigint(_: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    INTERRUPTED.store(true, Ordering::SeqCst);
}

extern "C" fn on_sigterm(_: libc::c_int) {
    TERMINATED.store(true, Ordering::SeqCst);
}

/// Installs `handler` for `signal` with SA_RESTART (interrupted reads resume).
fn install(signal: libc::c_int, handler: extern "C" fn(libc::c_int)) {
    // SAFETY: a handler that only stores to an atomic, installed with a zeroed sigaction
    // (an empty mask).
    unsafe {
        let mut sa: libc::sigaction = std::mem::zeroed();
        sa.sa_sigaction = handler as libc::sighandler_t;
        sa.sa_flags = libc::SA_RESTART;
        libc::sigemptyset(&mut sa.sa_mask);
        libc::sigaction(signal, &sa, std::ptr::null_mut());
    }
}

/// Installs a SIGINT handler that sets the returned flag (once per process; later calls
/// return the same flag). A second Ctrl-C is caught too: the run still stops cleanly.
pub fn sigint_flag() -> &'static AtomicBool {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| install(libc::SIGINT, on_sigint));
    &INTERRUPTED
}

/// Installs a SIGTERM handler that sets the returned flag (once per process).
pub fn sigterm_flag() -> &'static AtomicBool {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| install(libc::SIGTERM, on_sigterm));
    &TERMINATED
}
