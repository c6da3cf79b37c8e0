//! Hosts run components: one alone in its process (the node binaries), or several in one
//! container process (`component_container`), all on one single-threaded runtime so that
//! in-process delivery (`crate::intra`) keeps publish order.
//!
//! The host owns the signals. On SIGINT or SIGTERM a container stops its nodes first and its
//! recorders last, once no node can publish any more, so that a bag holds everything the
//! nodes sent.

use std::cell::{Cell, RefCell};
use std::future::Future;
use std::pin::Pin;
use std::process::ExitCode;
use std::rc::{Rc, Weak};
use std::task::{Context, Poll, Waker};

use anyhow::{anyhow, bail, Result};
use futures::FutureExt;

use crate::components::{self, Running};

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
struct StopSignal {
    stage: Cell<Stage>,
    /// The wakers of the futures waiting, each in a slot of its own.
    waiting: RefCell<Vec<Weak<RefCell<Option<Waker>>>>>,
}

impl StopSignal {
    fn new() -> Rc<Self> {
        Rc::new(Self {
            stage: Cell::new(Stage::Running),
            waiting: RefCell::new(Vec::new()),
        })
    }

    fn advance(&self, stage: Stage) {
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

fn runtime() -> Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| anyhow!("cannot start the runtime: {e}"))
}

fn exit(result: Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Run one component alone in this process with the process's arguments; an error is exit
/// code 2 with its message.
pub fn run_alone<F: std::future::Future<Output = Result<()>>>(
    run: impl FnOnce(Vec<String>) -> F,
) -> ExitCode {
    exit(runtime().and_then(|rt| rt.block_on(run(std::env::args().skip(1).collect()))))
}

/// Run `main` on the host's runtime (for programs that are not components: the launcher, the
/// player); an error is exit code 2 with its message.
pub fn run_program(main: impl std::future::Future<Output = Result<()>>) -> ExitCode {
    exit(runtime().and_then(|rt| rt.block_on(main)))
}

/// One component of a container: its kind and its command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComponentSpec {
    pub kind: String,
    pub args: Vec<String>,
}

/// A container's command line: `--component KIND ARGS…`, repeated; each component's
/// arguments are those of its own executable.
pub fn parse_container_args(args: &[String]) -> Result<Vec<ComponentSpec>> {
    let mut specs: Vec<ComponentSpec> = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--component" {
            let kind = it.next().ok_or_else(|| {
                anyhow!(
                    "--component needs a kind (one of {})",
                    components::KINDS.join(", ")
                )
            })?;
            if !components::KINDS.contains(&kind.as_str()) {
                bail!(
                    "--component {kind}: unknown (one of {})",
                    components::KINDS.join(", ")
                );
            }
            specs.push(ComponentSpec {
                kind: kind.clone(),
                args: Vec::new(),
            });
        } else {
            match specs.last_mut() {
                Some(s) => s.args.push(a.clone()),
                None => bail!("`{a}`: a container's arguments start with --component KIND"),
            }
        }
    }
    if specs.is_empty() {
        bail!("no components: give --component KIND ARGS… for each");
    }
    Ok(specs)
}

/// The command line of a container hosting `specs`.
pub fn container_args(specs: &[ComponentSpec]) -> Vec<String> {
    specs
        .iter()
        .flat_map(|s| {
            ["--component".to_string(), s.kind.clone()]
                .into_iter()
                .chain(s.args.iter().cloned())
        })
        .collect()
}

/// Run every component of `specs` in this process until SIGINT/SIGTERM; a component that
/// fails stops the container with exit code 2, naming it.
pub fn run_container(specs: Vec<ComponentSpec>) -> ExitCode {
    exit(runtime().and_then(|rt| {
        let local = tokio::task::LocalSet::new();
        local.block_on(&rt, contain(specs))
    }))
}

async fn contain(specs: Vec<ComponentSpec>) -> Result<()> {
    let stop = StopSignal::new();
    STOP.with(|s| *s.borrow_mut() = Some(Rc::clone(&stop)));
    let (done_tx, mut done) = tokio::sync::mpsc::unbounded_channel::<(usize, Result<()>)>();
    let mut last = Vec::new();
    let mut handles = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        let running: Running = components::start(&spec.kind, spec.args.clone())?;
        let tx = done_tx.clone();
        handles.push(tokio::task::spawn_local(async move {
            // A panic is that component's failure, not a silent end (its sender would just go).
            let result = std::panic::AssertUnwindSafe(running)
                .catch_unwind()
                .await
                .unwrap_or_else(|_| Err(anyhow!("panicked")));
            let _ = tx.send((i, result));
        }));
        if spec.kind == "recorder" {
            last.push(i);
        }
    }
    drop(done_tx);
    let name = |i: usize| {
        let s = &specs[i];
        format!("{} {}", s.kind, s.args.join(" "))
    };
    let mut open: Vec<bool> = vec![true; specs.len()];
    let mut failure: Option<anyhow::Error> = None;
    let mut signal = std::pin::pin!(os_signal());
    // Run until a signal or a failure.
    loop {
        tokio::select! {
            _ = &mut signal => break,
            ended = done.recv() => match ended {
                Some((i, result)) => {
                    open[i] = false;
                    if let Err(e) = result {
                        failure = Some(e.context(format!("component {}", name(i))));
                        break;
                    }
                }
                None => break,
            },
        }
    }
    // Nodes first, then the recorders.
    for (stage, members) in [(Stage::Nodes, false), (Stage::Last, true)] {
        stop.advance(stage);
        while (0..specs.len()).any(|i| open[i] && last.contains(&i) == members) {
            let Some((i, result)) = done.recv().await else {
                break;
            };
            open[i] = false;
            if let Err(e) = result {
                failure.get_or_insert(e.context(format!("component {}", name(i))));
            }
        }
    }
    drop(handles);
    match failure {
        Some(e) => Err(e),
        None => Ok(()),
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
