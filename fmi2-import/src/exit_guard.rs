//! A guard against `exit()` called by loaded code: an FMU that ends the process from inside
//! one of its functions (some do, on an error) would otherwise end `levelsim` with the FMU's
//! exit code, often 0, as if the run had succeeded. While an [`ExitGuard`] is alive, an `exit()`
//! from anywhere runs our `atexit` handler, which says so on stderr and ends the process with
//! status 1 instead.

use std::os::raw::c_int;
use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};

static ARMED: AtomicBool = AtomicBool::new(false);
static REGISTER: Once = Once::new();

unsafe extern "C" {
    fn atexit(f: extern "C" fn()) -> c_int;
    fn _exit(status: c_int) -> !;
}

/// The `atexit` handler: runs on every `exit()`, does nothing unless a guard is alive.
extern "C" fn on_exit() {
    if ARMED.load(Ordering::SeqCst) {
        use std::io::Write;
        // no panic can leave this function: a failed write is ignored
        let _ = std::io::stderr().write_all(
            b"levelsim: error: the process was ended by exit() from loaded code (an FMU) before levelsim finished; exit status 1\n",
        );
        // SAFETY: _exit ends the process at once without running the remaining atexit
        // handlers (which could call back into the FMU's library); it takes any status.
        unsafe { _exit(1) }
    }
}

/// While alive, an `exit()` by anyone but its owner ends the process with status 1 (and a
/// message). Drop it before the program returns normally.
#[derive(Debug)]
pub struct ExitGuard(());

impl ExitGuard {
    /// Arm the guard (registering the handler once per process).
    pub fn arm() -> Self {
        REGISTER.call_once(|| {
            // SAFETY: `on_exit` is a plain `extern "C" fn()` that lives for the whole program
            // and cannot unwind; registering it has no other precondition.
            let _ = unsafe { atexit(on_exit) };
        });
        ARMED.store(true, Ordering::SeqCst);
        Self(())
    }
}

impl Drop for ExitGuard {
    fn drop(&mut self) {
        ARMED.store(false, Ordering::SeqCst);
    }
}
