//! The wall-clock pace of a realtime loop. tokio's timers round a deadline up to the next
//! millisecond, which at 1 kHz stretched every period by a fraction of one (a realtime plant
//! kept 0.79× of wall time); a thread of its own sleeps to each absolute tick instead and hands
//! the tick to the loop.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::watch;

/// Behind by more than this, the pacer goes on from now instead of catching up (the process
/// was stopped or starved): missed ticks are not replayed at once.
const STALL: Duration = Duration::from_millis(50);

/// What the pacer thread has counted, as it hands it to the loop.
#[derive(Debug, Clone, Copy)]
struct Counts {
    ticks: u64,
    /// When the newest tick was due.
    tick_at: Instant,
    /// Wake-ups asked for with [`Pacer::wake_at`] that have come.
    wakes: u64,
}

/// What the loop is woken for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Paced {
    /// Tick number `count` since the start, due at `at` (ticks missed meanwhile are one).
    Tick { count: u64, at: Instant },
    /// The instant asked for with [`Pacer::wake_at`].
    Wake,
}

/// Ticks every `period` from its start.
pub struct Pacer {
    counts: watch::Receiver<Counts>,
    seen: (u64, u64),
    wake: Arc<Mutex<Option<Instant>>>,
    thread: std::thread::Thread,
    stop: Arc<AtomicBool>,
}

impl Pacer {
    /// Ticks every `period`, from a thread at realtime `priority` where the system allows it
    /// (0: normal; see [`crate::node::priority`]; a refusal was reported by the node's own thread).
    pub fn start(period: Duration, priority: u32) -> std::io::Result<Self> {
        let start = Instant::now();
        let (tx, counts) = watch::channel(Counts {
            ticks: 0,
            tick_at: start,
            wakes: 0,
        });
        let stop = Arc::new(AtomicBool::new(false));
        let wake = Arc::new(Mutex::new(None::<Instant>));
        let (stopped, wake_asked) = (Arc::clone(&stop), Arc::clone(&wake));
        let thread = std::thread::Builder::new()
            .name("uvss pacer".into())
            .spawn(move || {
                let _ = crate::node::priority::make_this_thread_realtime(priority);
                let mut next = start + period;
                while !stopped.load(Ordering::Relaxed) {
                    let now = Instant::now();
                    // Read and cleared under one lock: a wake-up asked for meanwhile stays.
                    let (due, asked) = {
                        let mut asked = wake_asked.lock().unwrap_or_else(|e| e.into_inner());
                        let due = asked.is_some_and(|w| w <= now);
                        if due {
                            *asked = None;
                        }
                        (due, *asked)
                    };
                    if due {
                        tx.send_modify(|c| c.wakes += 1);
                        continue;
                    }
                    if now > next + STALL {
                        next = now;
                    }
                    if now >= next {
                        tx.send_modify(|c| {
                            c.ticks += 1;
                            c.tick_at = next;
                        });
                        if tx.is_closed() {
                            break;
                        }
                        next += period;
                        continue;
                    }
                    // Until the next tick or the wake-up asked for; `wake_at` unparks to move it.
                    let until = asked.map_or(next, |w| w.min(next));
                    std::thread::park_timeout(until - now);
                }
            })?
            .thread()
            .clone();
        Ok(Self {
            counts,
            seen: (0, 0),
            wake,
            thread,
            stop,
        })
    }

    /// The next tick or asked-for wake-up (at once if one came since the last call). A wake-up
    /// that came with a tick comes first.
    pub async fn next(&mut self) -> Paced {
        loop {
            let c = *self.counts.borrow_and_update();
            if c.wakes > self.seen.1 {
                self.seen.1 = c.wakes;
                return Paced::Wake;
            }
            if c.ticks > self.seen.0 {
                self.seen.0 = c.ticks;
                return Paced::Tick {
                    count: c.ticks,
                    at: c.tick_at,
                };
            }
            if self.counts.changed().await.is_err() {
                // The pacer thread is gone: nothing will tick again.
                std::future::pending::<()>().await;
            }
        }
    }

    /// Also wake the loop at `at`, to the microsecond (tokio's timers round up to the next
    /// millisecond).
    pub fn wake_at(&self, at: Instant) {
        *self.wake.lock().unwrap_or_else(|e| e.into_inner()) = Some(at);
        self.thread.unpark();
    }
}

impl Drop for Pacer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.unpark();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f` on a single-threaded runtime, as a node's loop runs.
    fn block_on<F: std::future::Future>(f: F) -> F::Output {
        tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap_or_else(|e| panic!("{e}"))
            .block_on(f)
    }

    #[test]
    fn ticks_keep_the_wall_clock_rate() {
        let (counted, elapsed) = block_on(async {
            let mut p = Pacer::start(Duration::from_millis(1), 0).unwrap_or_else(|e| panic!("{e}"));
            let start = Instant::now();
            let mut counted = 0;
            while start.elapsed() < Duration::from_millis(500) {
                if let Paced::Tick { count, .. } = p.next().await {
                    counted = count;
                }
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

    #[test]
    fn a_wake_up_asked_for_comes_between_ticks_to_the_microsecond() {
        block_on(async {
            let period = Duration::from_millis(50);
            let mut p = Pacer::start(period, 0).unwrap_or_else(|e| panic!("{e}"));
            let Paced::Tick { count: 1, at } = p.next().await else {
                panic!("the first tick first");
            };
            let asked = at + Duration::from_micros(3_300);
            p.wake_at(asked);
            assert_eq!(p.next().await, Paced::Wake);
            let woke = Instant::now();
            // Not early, and not at the next tick: the sleeping pacer thread was woken to
            // sleep until the instant asked for instead.
            assert!(woke >= asked, "woken {:?} early", asked - woke);
            assert!(woke < at + period, "woken {:?} late", woke - asked);
            assert!(
                matches!(p.next().await, Paced::Tick { count: 2, at: next } if next == at + period),
                "the ticks go on"
            );
        });
    }
}
