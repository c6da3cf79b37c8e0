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

    /// The next tick (at once if one came since the last call; ticks missed meanwhile are one):
    /// the number of periods the pacer has counted since its start.
    pub async fn tick(&mut self) -> u64 {
        if self.ticks.changed().await.is_err() {
            // The pacer thread is gone: nothing will tick again.
            std::future::pending::<()>().await;
        }
        *self.ticks.borrow_and_update()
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
        let (counted, elapsed) = rt.block_on(async {
            let mut p = Pacer::start(Duration::from_millis(1), 0).unwrap_or_else(|e| panic!("{e}"));
            let start = Instant::now();
            let mut counted = 0;
            while start.elapsed() < Duration::from_millis(500) {
                counted = p.tick().await;
            }
            (counted, start.elapsed())
        });
        // The pacer counts periods against absolute deadlines: a late wake-up of its thread or of
        // the loop (a loaded machine) delays ticks but loses none, so the count follows the wall
        // clock (a tokio interval of 1 ms stretched each period and counted about one per 2 ms
        // here). Only a stall of more than 50 ms would restart the count from then.
        let periods = elapsed.as_secs_f64() * 1000.0;
        assert!(
            (counted as f64 - periods).abs() <= 5.0,
            "{counted} ticks counted in {periods:.1} ms"
        );
    }
}
