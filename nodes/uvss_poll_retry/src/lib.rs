//! `epoll_wait` for the executables that link this crate: the same system call, retried on
//! `EINTR` with what is left of the timeout.
//!
//! Why: Linux ends a blocked `epoll_wait` with `EINTR` when the process is stopped and then
//! continued (SIGSTOP/SIGTSTP, then SIGCONT), with or without signal handlers (signal(7),
//! "Interruption of system calls and library functions by stop signals"). RustDDS 0.15.1 ends its
//! participant and discovery event loops on any poll error, so a node that was stopped for a
//! moment (Ctrl-Z, a debugger, a frozen cgroup, a stall) came back deaf: its threads were gone and
//! it never received or sent another sample. mio, which RustDDS and tokio poll through, calls
//! the C library's `epoll_wait`; a definition in the executable takes precedence over the C
//! library's, so every poll of the process goes through [`epoll_wait`] below. Retrying is what
//! mio asks of its callers, and it is harmless to tokio: a signal it handles also makes its
//! signal pipe readable, so the retried wait returns at once.

#![allow(unsafe_code)]

use std::time::{Duration, Instant};

use libc::{c_int, epoll_event};

/// The kernel's signal set size (_NSIG / 8), which `epoll_pwait` expects beside a mask.
const KERNEL_SIGSET_BYTES: usize = 8;

/// The C library's `epoll_wait`, retried on `EINTR`. The system call is `epoll_pwait` with no
/// signal mask (the same as `epoll_wait`, and present on every Linux architecture).
///
/// # Safety
/// As for `epoll_wait(2)`: `events` points to room for `maxevents` entries.
#[no_mangle]
pub unsafe extern "C" fn epoll_wait(
    epfd: c_int,
    events: *mut epoll_event,
    maxevents: c_int,
    timeout: c_int,
) -> c_int {
    let deadline = u64::try_from(timeout)
        .ok()
        .map(|ms| Instant::now() + Duration::from_millis(ms));
    let mut wait_ms = timeout;
    loop {
        // SAFETY: the caller's arguments, passed on unchanged; a null signal mask is allowed.
        let n = unsafe {
            libc::syscall(
                libc::SYS_epoll_pwait,
                epfd,
                events,
                maxevents,
                wait_ms,
                std::ptr::null::<libc::sigset_t>(),
                KERNEL_SIGSET_BYTES,
            )
        };
        if n >= 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::EINTR) {
            return n as c_int;
        }
        if let Some(deadline) = deadline {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return 0;
            }
            // Round up, as mio does, so a short remainder does not become a busy zero.
            wait_ms = c_int::try_from(left.as_nanos().div_ceil(1_000_000)).unwrap_or(c_int::MAX);
        }
    }
}

/// Makes sure this crate is linked into the executable (a crate nothing refers to is left out,
/// and with it the `epoll_wait` above). Returns the function so that the reference is real.
pub fn linked() -> unsafe extern "C" fn(c_int, *mut epoll_event, c_int, c_int) -> c_int {
    epoll_wait
}
