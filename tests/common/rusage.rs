//! The end of one child process as the kernel accounts it: its exit and its own peak memory
//! (`wait4`'s rusage, which `std::process` does not give). Shared by tests/bounds.rs and
//! benches/scale.rs.

use std::process::Child;

/// How a child ended.
pub struct Ended {
    /// The exit code; `None` when a signal killed it (an abort, a stack overflow).
    pub code: Option<i32>,
    /// Peak resident memory, in bytes.
    pub peak: u64,
}

/// Waits for `child` when `block`, else looks once: `None` while it runs. The child is reaped here, so
/// it must not be waited for through `std` as well.
pub fn wait(child: &Child, block: bool) -> Option<Ended> {
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: a zeroed rusage is valid; status and usage are written by the kernel only.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let got = unsafe { libc::wait4(pid, &mut status, if block { 0 } else { libc::WNOHANG }, &mut usage) };
    if got != pid {
        assert!(got == 0 && !block, "wait4 on {pid}: {}", std::io::Error::last_os_error());
        return None;
    }
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    Some(Ended { code, peak: usage.ru_maxrss as u64 * 1024 })
}
