//! Realtime scheduling for realtime runs. A 1 kHz loop on a shared machine meets its period only
//! if it runs first when it wakes: ros2_control's controller manager runs its loop under
//! SCHED_FIFO for that reason, and so do the nodes here (the thread that runs a process's nodes,
//! and the plant's pacer) when `run_mode` is realtime and `thread_priority` > 0. The loop sleeps
//! between ticks, so the other work (the bag's compression, DDS's threads, the rest of a
//! vehicle's software) keeps the time it leaves.

use std::cell::Cell;

use thread_priority::unix::{
    set_thread_priority_and_policy, thread_native_id, NormalThreadSchedulePolicy,
    RealtimeThreadSchedulePolicy, ThreadSchedulePolicy,
};
use thread_priority::{ThreadPriority, ThreadPriorityValue};

thread_local! {
    /// The realtime priority this thread was given, or was refused (0: not tried yet).
    static TRIED: Cell<u32> = const { Cell::new(0) };
}

/// Run this thread under SCHED_FIFO at `priority` (1–99; 0 leaves its scheduling alone). Every
/// node of a container asks on the same thread: only the first call tries, and only it reports
/// a refusal (without CAP_SYS_NICE or an rtprio limit the kernel refuses, and the thread keeps
/// its normal scheduling).
pub fn make_this_thread_realtime(priority: u32) -> Result<(), String> {
    if priority == 0 || TRIED.with(Cell::get) == priority {
        return Ok(());
    }
    TRIED.with(|t| t.set(priority));
    let value = u8::try_from(priority)
        .ok()
        .and_then(|p| ThreadPriorityValue::try_from(p).ok())
        .ok_or_else(|| format!("thread_priority {priority}: expected 0 to 99"))?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| {
        format!(
            "running without realtime priority: SCHED_FIFO at {priority} refused ({e:?}); it \
             needs CAP_SYS_NICE or `ulimit -r` {priority}, or set thread_priority to 0"
        )
    })
}

/// Back to normal scheduling, for a thread started from a realtime one (threads inherit their
/// creator's policy) whose work can wait: the bag's compression. An error changes only timing.
pub fn make_this_thread_normal() {
    let _ = set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Min,
        ThreadSchedulePolicy::Normal(NormalThreadSchedulePolicy::Other),
    );
}
