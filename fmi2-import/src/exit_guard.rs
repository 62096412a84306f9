//! A guard against `exit()` called by loaded code: an FMU that ends the process from inside
//! one of its functions (some do, on an error) would otherwise end `levelsim` with the FMU's
//! exit code, often 0, as if the run had succeeded. While an [`ExitGuard`] is alive, an `exit()`
//! from anywhere runs our `atexit` handler, which says so on stderr and ends the process with
//! status 1 instead.

use std::os::raw::c_int;
use std::sync::Once;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static ARMED: AtomicBool = AtomicBool::new(false);
static REGISTER: Once = Once::new();
/// The status the handler ends the process with (1 unless [`ExitGuard::arm_with`] chose one).
static STATUS: AtomicI32 = AtomicI32::new(1);
/// Set by [`ExitGuard::arm_with`]: the handler's message is then the host's.
static HOST: AtomicBool = AtomicBool::new(false);

unsafe extern "C" {
    fn atexit(f: extern "C" fn()) -> c_int;
    fn _exit(status: c_int) -> !;
}

/// The `atexit` handler: runs on every `exit()`, does nothing unless a guard is alive.
extern "C" fn on_exit() {
    if ARMED.load(Ordering::SeqCst) {
        use std::io::Write;
        let msg: &[u8] = if HOST.load(Ordering::SeqCst) {
            b"levelsim fmu-host: the FMU called exit() inside one of its functions; the host ends (levelsim names the call)\n"
        } else {
            b"levelsim: error: the process was ended by exit() from loaded code (an FMU) before levelsim finished; exit status 1\n"
        };
        // no panic can leave this function: a failed write is ignored
        let _ = std::io::stderr().write_all(msg);
        // SAFETY: _exit ends the process at once without running the remaining atexit
        // handlers (which could call back into the FMU's library); it takes any status.
        unsafe { _exit(STATUS.load(Ordering::SeqCst)) }
    }
}

/// While alive, an `exit()` by anyone but its owner ends the process with status 1 (and a
/// message). Drop it before the program returns normally.
#[derive(Debug)]
pub struct ExitGuard(());

impl ExitGuard {
    /// Arm the guard (registering the handler once per process).
    pub fn arm() -> Self {
        Self::arm_status(1, false)
    }

    /// As [`ExitGuard::arm`] for an FMU host process: an `exit()` ends it with `status` (which
    /// its parent reads as "the FMU called exit()") and a host's message.
    pub fn arm_with(status: i32) -> Self {
        Self::arm_status(status, true)
    }

    fn arm_status(status: i32, host: bool) -> Self {
        STATUS.store(status, Ordering::SeqCst);
        HOST.store(host, Ordering::SeqCst);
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
