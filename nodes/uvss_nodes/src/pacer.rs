//! The wall-clock pace of a realtime loop. tokio's timers round a deadline up to the next
//! millisecond, which at 1 kHz stretched every period by a fraction of one (a realtime plant
//! kept 0.79× of wall time); a thread of its own sleeps to each absolute tick instead and hands
//! the tick to the loop.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::watch;

/// Behind by more than this, the pacer goes on from now instead of catching up (the process
/// was stopped or starved): missed ticks are not replayed at once.
const STALL: Duration = Duration::from_millis(50);

/// Ticks every `period` from its start.
pub struct Pacer {
    ticks: watch::Receiver<u64>,
    stop: Arc<AtomicBool>,
}

impl Pacer {
    /// Ticks every `period`, from a thread at realtime `priority` where the system allows it
    /// (0: normal; see [`crate::priority`]; a refusal was reported by the node's own thread).
    pub fn start(period: Duration, priority: u32) -> std::io::Result<Self> {
        let (tx, ticks) = watch::channel(0u64);
        let stop = Arc::new(AtomicBool::new(false));
        let stopped = Arc::clone(&stop);
        std::thread::Builder::new()
            .name("uvss pacer".into())
            .spawn(move || {
                let _ = crate::priority::make_this_thread_realtime(priority);
                let mut next = Instant::now();
                let mut n = 0u64;
                while !stopped.load(Ordering::Relaxed) {
                    next += period;
                    let now = Instant::now();
                    if now > next + STALL {
                        next = now;
                    } else if next > now {
                        std::thread::sleep(next - now);
                    }
                    n += 1;
                    if tx.send(n).is_err() {
                        break;
                    }
                }
            })?;
        Ok(Self { ticks, stop })
    }

    /// The next tick (at once if one came since the last call; ticks missed meanwhile are one).
    pub async fn tick(&mut self) {
        if self.ticks.changed().await.is_err() {
            // The pacer thread is gone: nothing will tick again.
            std::future::pending::<()>().await;
        }
    }
}

impl Drop for Pacer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_keep_the_wall_clock_rate() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap_or_else(|e| panic!("{e}"));
        let n = rt.block_on(async {
            let mut p = Pacer::start(Duration::from_millis(1), 0).unwrap_or_else(|e| panic!("{e}"));
            let start = Instant::now();
            let mut n = 0;
            while start.elapsed() < Duration::from_millis(500) {
                p.tick().await;
                n += 1;
            }
            n
        });
        // A tokio interval of 1 ms gives about 2 ticks per 2 ms here (a stretched period shows
        // as fewer); the pacer gives one per millisecond, a tick or two lost to scheduling.
        assert!((480..=501).contains(&n), "{n} ticks in 500 ms");
    }
}
