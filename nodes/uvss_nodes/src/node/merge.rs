//! Several streams as one, polling only the ones woken since they last had nothing.
//!
//! `futures::stream::select_all` does the same through a `FuturesUnordered`, which allocates a
//! task for every item it yields (the stream goes back in after each one): in the composed
//! suite's lockstep loop, where every subscription merges its in-process queue with its DDS
//! reader and the plant merges six subscriptions, those allocations and wake-ups were the largest
//! share of a control step (`perf record`). Here each stream has one flag and one waker, made
//! once.

use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};

use futures::stream::{FusedStream, Stream};
use futures::task::{waker_ref, ArcWake, AtomicWaker};

/// Set when its stream's waker fires; wakes the merged stream's task.
struct Woken {
    flag: AtomicBool,
    task: Arc<AtomicWaker>,
}

impl ArcWake for Woken {
    fn wake_by_ref(me: &Arc<Self>) {
        me.flag.store(true, Ordering::Release);
        me.task.wake();
    }
}

/// The merged stream: items in the order their streams are found ready, starting the round
/// after the stream that yielded last, so that a busy stream cannot starve the others. Ends when
/// every stream has ended.
pub struct Merge<S> {
    streams: Vec<(Option<S>, Arc<Woken>)>,
    task: Arc<AtomicWaker>,
    next: usize,
}

/// Merge `streams` (see [`Merge`]).
pub fn merge<S: Stream + Unpin>(streams: impl IntoIterator<Item = S>) -> Merge<S> {
    let task = Arc::new(AtomicWaker::new());
    let streams = streams
        .into_iter()
        .map(|s| {
            let woken = Arc::new(Woken {
                flag: AtomicBool::new(true), // polled once to start
                task: Arc::clone(&task),
            });
            (Some(s), woken)
        })
        .collect();
    Merge {
        streams,
        task,
        next: 0,
    }
}

impl<S: Stream + Unpin> Stream for Merge<S> {
    type Item = S::Item;

    fn poll_next(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<S::Item>> {
        // The task's waker is registered only before going to sleep, not on every poll (an
        // atomic exchange per poll was the largest single item of a composed lockstep step);
        // a stream woken meanwhile is found by the look after it.
        loop {
            if let Some(ready) = self.poll_woken() {
                return ready;
            }
            self.task.register(cx.waker());
            if !self
                .streams
                .iter()
                .any(|(_, w)| w.flag.load(Ordering::Acquire))
            {
                return Poll::Pending;
            }
        }
    }
}

impl<S: Stream + Unpin> Merge<S> {
    /// Poll the woken streams in turn: the first item, the end of the last stream, or `None`
    /// when nothing woken had anything.
    fn poll_woken(&mut self) -> Option<Poll<Option<S::Item>>> {
        let n = self.streams.len();
        let start = self.next;
        for i in (0..n).map(|k| (start + k) % n) {
            let (slot, woken) = &mut self.streams[i];
            let Some(stream) = slot.as_mut() else {
                continue;
            };
            if !woken.flag.swap(false, Ordering::AcqRel) {
                continue;
            }
            let waker = waker_ref(woken);
            match Pin::new(stream).poll_next(&mut Context::from_waker(&waker)) {
                Poll::Ready(Some(item)) => {
                    // It may have more: poll it again next time, after the others.
                    woken.flag.store(true, Ordering::Release);
                    self.next = (i + 1) % n;
                    return Some(Poll::Ready(Some(item)));
                }
                Poll::Ready(None) => *slot = None,
                Poll::Pending => {}
            }
        }
        self.is_terminated().then_some(Poll::Ready(None))
    }
}

impl<S: Stream + Unpin> FusedStream for Merge<S> {
    fn is_terminated(&self) -> bool {
        self.streams.iter().all(|(s, _)| s.is_none())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use futures::StreamExt;

    #[test]
    fn yields_every_item_of_every_stream_and_ends_with_the_last() {
        let a = futures::stream::iter(vec![1, 2, 3]);
        let b = futures::stream::iter(vec![10, 20]);
        let got: Vec<i32> = futures::executor::block_on(merge([a, b]).collect());
        // Alternating: a busy stream does not starve the other.
        assert_eq!(got, vec![1, 10, 2, 20, 3]);
    }

    #[test]
    fn a_stream_is_polled_again_only_once_woken() {
        let (tx, rx) = futures::channel::mpsc::unbounded::<u8>();
        let mut merged = merge([rx]);
        let waker = futures::task::noop_waker();
        let mut cx = Context::from_waker(&waker);
        assert!(Pin::new(&mut merged).poll_next(&mut cx).is_pending());
        assert!(!merged.streams[0].1.flag.load(Ordering::Acquire));
        tx.unbounded_send(7).unwrap(); // wakes the receiver's waker: ours
        assert!(merged.streams[0].1.flag.load(Ordering::Acquire));
        assert_eq!(
            Pin::new(&mut merged).poll_next(&mut cx),
            Poll::Ready(Some(7))
        );
        drop(tx);
        assert_eq!(Pin::new(&mut merged).poll_next(&mut cx), Poll::Ready(None));
        assert!(merged.is_terminated());
    }
}
