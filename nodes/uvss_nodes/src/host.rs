//! Hosts run components: one alone in its process (the node binaries), or several in one
//! container process (`component_container`), all on one single-threaded runtime so that
//! in-process delivery (`crate::node::intra`) keeps publish order.
//!
//! The host owns the signals. On SIGINT or SIGTERM a container stops its nodes first and its
//! recorders last, once no node can publish any more, so that a bag holds everything the
//! nodes sent.

pub mod layout;

use std::process::ExitCode;

use anyhow::{anyhow, bail, Result};
use futures::FutureExt;

use crate::components::{self, Running};
use crate::node::stop::{os_signal, Stage, StopSignal};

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
    let stop = StopSignal::install();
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
