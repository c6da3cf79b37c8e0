#![allow(unsafe_code, clippy::unwrap_used)]
//! A process blocked in `epoll_wait`, stopped and continued: the wait goes on to its timeout
//! instead of ending with EINTR (which, without this crate, it does: that is the test's teeth).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CHILD: &str = "UVSS_POLL_RETRY_CHILD";
const WAIT_MS: i32 = 1500;

/// In the child: one wait on an empty epoll set; prints what it returned and how long it took.
fn child() {
    let _ = uvss_poll_retry::linked();
    let mut event = libc::epoll_event { events: 0, u64: 0 };
    let start = Instant::now();
    // SAFETY: a fresh epoll descriptor and room for one event.
    let (n, errno) = unsafe {
        let fd = libc::epoll_create1(0);
        assert!(fd >= 0);
        let n = libc::epoll_wait(fd, &mut event, 1, WAIT_MS);
        (
            n,
            std::io::Error::last_os_error().raw_os_error().unwrap_or(0),
        )
    };
    println!("{n} {errno} {}", start.elapsed().as_millis());
}

fn proc_field(pid: u32, file: &str) -> String {
    std::fs::read_to_string(format!("/proc/{pid}/{file}")).unwrap_or_default()
}

/// Spin until `ready` holds (a state change of the child that /proc shows), for at most 10 s.
fn until(what: &str, ready: impl Fn() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while !ready() {
        assert!(Instant::now() < deadline, "the child never got {what}");
        std::thread::yield_now();
    }
}

#[test]
fn a_stopped_and_continued_wait_runs_to_its_timeout() {
    if std::env::var_os(CHILD).is_some() {
        return child();
    }
    let c = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_stopped_and_continued_wait_runs_to_its_timeout",
            "--nocapture",
        ])
        .env(CHILD, "1")
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = c.id();
    // The test harness runs the test in a thread of its own: look at every thread.
    let in_wait = || {
        std::fs::read_dir(format!("/proc/{pid}/task")).is_ok_and(|tasks| {
            tasks.flatten().any(|t| {
                let tid = t.file_name().to_string_lossy().to_string();
                let call = proc_field(pid, &format!("task/{tid}/syscall"));
                call.split_whitespace().next() == Some(&libc::SYS_epoll_pwait.to_string())
                    || call.split_whitespace().next() == Some(&format!("{}", sys_epoll_wait()))
            })
        })
    };
    until("into its wait", in_wait);
    // SAFETY: signals to our own child.
    unsafe { libc::kill(pid as i32, libc::SIGSTOP) };
    until("stopped", || {
        proc_field(pid, "stat")
            .rsplit(')')
            .next()
            .is_some_and(|s| s.trim_start().starts_with('T'))
    });
    unsafe { libc::kill(pid as i32, libc::SIGCONT) };
    let out = c.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| {
            l.split_whitespace().count() == 3
                && l.chars()
                    .next()
                    .is_some_and(|ch| ch == '-' || ch.is_ascii_digit())
        })
        .unwrap_or_else(|| panic!("no result from the child: {text}"));
    let v: Vec<i64> = line
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(
        v[0], 0,
        "the wait ended early (errno {}, after {} ms)",
        v[1], v[2]
    );
    assert!(
        v[2] >= i64::from(WAIT_MS),
        "the wait returned after {} ms",
        v[2]
    );
}

/// `epoll_wait`'s own number where the architecture has one (x86_64), else one that never matches.
fn sys_epoll_wait() -> i64 {
    #[cfg(target_arch = "x86_64")]
    return libc::SYS_epoll_wait;
    #[cfg(not(target_arch = "x86_64"))]
    return -1;
}
