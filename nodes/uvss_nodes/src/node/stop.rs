//! When a component stops: the stages of a container's shutdown (nodes first, recorders last)
//! and the OS signals of a component alone in its process. Components wait on [`stopped`]; the
//! host drives the stages.

use std::cell::{Cell, RefCell};
use std::future::Future;
use std::pin::Pin;
use std::rc::{Rc, Weak};
use std::task::{Context, Poll, Waker};

/// How far a container's shutdown has come.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    Running,
    /// The nodes stop.
    Nodes,
    /// The recorders stop, after every node has.
    Last,
}

/// A container's shutdown stage, for its components on the container's one thread. Every node
/// polls it whenever it wakes (many times a control step): a look at a cell, where a tokio
/// `watch` took a mutex each time (a few % of a composed lockstep step, `perf record`).
pub(crate) struct StopSignal {
    stage: Cell<Stage>,
    /// The wakers of the futures waiting, each in a slot of its own.
    waiting: RefCell<Vec<Weak<RefCell<Option<Waker>>>>>,
}

impl StopSignal {
    /// This thread's signal: what [`stopped`] waits on from now on.
    pub(crate) fn install() -> Rc<Self> {
        let signal = Self::new();
        STOP.with(|s| *s.borrow_mut() = Some(Rc::clone(&signal)));
        signal
    }

    fn new() -> Rc<Self> {
        Rc::new(Self {
            stage: Cell::new(Stage::Running),
            waiting: RefCell::new(Vec::new()),
        })
    }

    pub(crate) fn advance(&self, stage: Stage) {
        self.stage.set(stage);
        let waiting = self.waiting.borrow();
        for w in waiting.iter().filter_map(Weak::upgrade) {
            if let Some(w) = w.borrow().as_ref() {
                w.wake_by_ref();
            }
        }
    }
}

/// Resolves once its signal has reached `stage`.
struct StageReached {
    signal: Rc<StopSignal>,
    stage: Stage,
    /// This future's waker, which the signal wakes; listed with the signal at the first poll.
    waker: Option<Rc<RefCell<Option<Waker>>>>,
}

impl Future for StageReached {
    type Output = ();

    fn poll(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<()> {
        if self.signal.stage.get() >= self.stage {
            return Poll::Ready(());
        }
        let slot = match &self.waker {
            Some(slot) => Rc::clone(slot),
            None => {
                let slot = Rc::new(RefCell::new(None));
                let mut waiting = self.signal.waiting.borrow_mut();
                waiting.retain(|w| w.strong_count() > 0);
                waiting.push(Rc::downgrade(&slot));
                drop(waiting);
                self.waker = Some(Rc::clone(&slot));
                slot
            }
        };
        let mut waker = slot.borrow_mut();
        if !waker.as_ref().is_some_and(|w| w.will_wake(cx.waker())) {
            *waker = Some(cx.waker().clone());
        }
        Poll::Pending
    }
}

thread_local! {
    static STOP: RefCell<Option<Rc<StopSignal>>> = const { RefCell::new(None) };
}

/// Resolves when the host tells a component of `stage` to stop: the container's shutdown has
/// reached it, or, for a component alone in its process, on SIGINT or SIGTERM.
pub async fn stopped(stage: Stage) {
    match STOP.with(|s| s.borrow().clone()) {
        Some(signal) => {
            StageReached {
                signal,
                stage,
                waker: None,
            }
            .await
        }
        None => os_signal().await,
    }
}

/// Resolves on SIGINT or SIGTERM.
pub async fn os_signal() {
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_wakes_its_waiters_and_later_stages_still_wait() {
        let signal = StopSignal::new();
        let waiter = |stage| StageReached {
            signal: Rc::clone(&signal),
            stage,
            waker: None,
        };
        let (mut nodes, mut last) = (
            Box::pin(waiter(Stage::Nodes)),
            Box::pin(waiter(Stage::Last)),
        );
        let waker = futures::task::noop_waker();
        let mut cx = Context::from_waker(&waker);
        assert!(nodes.as_mut().poll(&mut cx).is_pending());
        assert!(last.as_mut().poll(&mut cx).is_pending());
        signal.advance(Stage::Nodes);
        assert!(nodes.as_mut().poll(&mut cx).is_ready());
        assert!(
            last.as_mut().poll(&mut cx).is_pending(),
            "polled again after a stage"
        );
        signal.advance(Stage::Last);
        assert!(last.as_mut().poll(&mut cx).is_ready());
    }
}
