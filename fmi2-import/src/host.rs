//! Process set-up for an FMU host (a child process that loads one foreign FMU and serves its
//! calls to its parent over stdin and stdout, so that a crash, an `exit()` or a hang of the FMU
//! ends the child only): [`protect_stdout`] keeps the protocol's stdout away from what the FMU
//! prints, [`die_with_parent`] ends the host when its parent does.

use std::fs::File;
use std::os::fd::AsFd;
use std::os::raw::{c_int, c_ulong};

unsafe extern "C" {
    fn dup2(old: c_int, new: c_int) -> c_int;
    fn prctl(option: c_int, arg2: c_ulong, arg3: c_ulong, arg4: c_ulong, arg5: c_ulong) -> c_int;
    fn kill(pid: c_int, sig: c_int) -> c_int;
    fn waitid(idtype: c_int, id: u32, info: *mut SigInfo, options: c_int) -> c_int;
}

/// `siginfo_t` (128 bytes on Linux): only its first field, `si_signo`, is read.
#[repr(C, align(8))]
struct SigInfo {
    signo: c_int,
    rest: [u8; 124],
}

/// `P_PID`, `WEXITED`, `WNOHANG`, `WNOWAIT` (Linux), `SIGCHLD`.
const P_PID: c_int = 1;
const WEXITED: c_int = 4;
const WNOHANG: c_int = 1;
const WNOWAIT: c_int = 0x0100_0000;
const SIGCHLD: c_int = 17;

/// Linux `PR_SET_PDEATHSIG`.
const PR_SET_PDEATHSIG: c_int = 1;
/// `SIGKILL`.
const SIGKILL: c_ulong = 9;

/// A copy of stdout for the protocol, and file descriptor 1 pointed at stderr: whatever the
/// FMU prints (with `printf`, `puts`, Rust's `println!`) goes to stderr and cannot break the
/// frames its host writes.
pub fn protect_stdout() -> std::io::Result<File> {
    let proto = std::io::stdout().as_fd().try_clone_to_owned()?;
    // SAFETY: dup2 on two descriptors this process holds open (1 and 2) only replaces
    // descriptor 1; Rust's `Stdout` keeps writing to descriptor 1 (now stderr), which is still a
    // valid descriptor, and nothing else in this process owns descriptor 1.
    if unsafe { dup2(2, 1) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(File::from(proto))
}

/// Have the kernel kill this process (SIGKILL) when the thread that started it ends (Linux), so
/// that a host whose FMU hangs does not outlive a parent that was killed; a no-op error
/// elsewhere.
pub fn die_with_parent() -> std::io::Result<()> {
    // SAFETY: prctl(PR_SET_PDEATHSIG, signal) takes plain integers and only sets this
    // process's parent-death signal.
    if unsafe { prctl(PR_SET_PDEATHSIG, SIGKILL, 0, 0, 0) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// Send SIGKILL to every process in the process group `group` (a host started as the leader
/// of a group of its own: the group's id is the host's pid). Refused for 0 and 1 (the caller's
/// own group and init's); an error (ESRCH) if no process is left in the group.
pub fn kill_group(group: u32) -> std::io::Result<()> {
    let g = match c_int::try_from(group) {
        Ok(g) if g > 1 => g,
        _ => return Err(std::io::Error::from(std::io::ErrorKind::InvalidInput)),
    };
    // SAFETY: kill(2) takes plain integers; with -g, g > 1, it signals one process group
    // only (never -1, every process, or 0, the caller's own group).
    if unsafe { kill(-g, SIGKILL as c_int) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// Whether the child `pid` of this process has ended, without collecting it (it stays a
/// zombie: its pid, and the id of the process group it leads, are not reused until it is
/// collected, so [`kill_group`] may still name its group).
pub fn has_ended(pid: u32) -> bool {
    let mut info = SigInfo {
        signo: 0,
        rest: [0; 124],
    };
    // SAFETY: waitid writes at most one siginfo_t (128 bytes, 8-aligned) into `info`, which is
    // that size and alignment and lives across the call; WNOHANG makes it return at once and
    // WNOWAIT leaves the child to be collected later (by `Child::try_wait`).
    let r = unsafe { waitid(P_PID, pid, &mut info, WEXITED | WNOHANG | WNOWAIT) };
    r == 0 && info.signo == SIGCHLD
}
