//! The suite's processes as the launcher started them, with what it needs of them at the end.

use super::*;
use tokio::time::Instant;

/// The suite's running processes.
pub(super) struct Suite {
    pub(super) processes: Vec<Process>,
    /// Where the plant writes its summary when it has run its duration.
    pub(super) stats: PathBuf,
    pub(super) node_count: usize,
    pub(super) started: Instant,
    /// CPU seconds of the processes when they had started.
    pub(super) cpu_at_start: f64,
    /// The topics the recorder was given (resolved), if it was given names.
    pub(super) recorded: Vec<String>,
}

impl Suite {
    /// Every process of the layout, started: the `observed` DOFs' controllers publish their
    /// tuning states; `external` is the external vehicle's set-up, if it is one.
    pub fn start(
        opts: &LaunchOptions,
        observed: &[bool; 6],
        external: Option<&ExternalSetup>,
    ) -> Result<Self> {
        let stats =
            std::env::temp_dir().join(format!("uvss-plant-stats-{}.json", std::process::id()));
        let _ = std::fs::remove_file(&stats);
        // With respawn, velocity controllers keep their C in a state directory fresh for this run.
        let state_dir = opts.respawn.then(|| {
            opts.log_dir
                .clone()
                .unwrap_or_else(std::env::temp_dir)
                .join(format!("state-{}", std::process::id()))
        });
        if let Some(dir) = &state_dir {
            let _ = std::fs::remove_dir_all(dir);
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create the state directory {}", dir.display()))?;
        }
        let plans = layout::plan(
            opts.layout,
            members(opts, observed, &stats, state_dir.as_deref(), external),
        );
        let node_count = plans.iter().map(|p| p.members.len()).sum();
        let processes: Vec<Process> = plans
            .iter()
            .map(|p| spawn(opts, p))
            .collect::<Result<_>>()?;
        let started = Instant::now();
        let cpu_at_start = Self::cpu_seconds(&processes);
        let recorded = match opts.record {
            Some(_) => recorded_names(opts, external).unwrap_or_default(),
            None => Vec::new(),
        };
        Ok(Self {
            processes,
            stats,
            node_count,
            started,
            cpu_at_start,
            recorded,
        })
    }

    pub(super) fn cpu_seconds(processes: &[Process]) -> f64 {
        processes
            .iter()
            .filter_map(|p| p.child.id())
            .filter_map(cpu_seconds)
            .sum()
    }

    pub(super) fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}
