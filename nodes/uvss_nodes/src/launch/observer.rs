//! The launcher's own node: what it reads of the suite (tuning states, logs, odometry,
//! diagnostics) and what it sends into it (a goal pose, `cmd_vel`, its supervision status).

use anyhow::Result;
use ros2_client::qos::History;
use uvss_core::plant::DOF_NAMES;
use uvss_msgs::{DiagnosticArray, Log, Odometry, PoseStamped, TuningState, Twist};

use super::recording::RecorderWait;
use super::{namespace_args, LaunchOptions};
use crate::node::shell::{self, Counted, Diagnostics, Shell, Sub};

pub(super) struct Observer {
    pub shell: Shell,
    /// The observed DOFs' tuning states, each with its DOF's index.
    pub tuning: Vec<(usize, Sub<TuningState>)>,
    pub rosout: Sub<Log>,
    /// Odometry, when something is timed by it or the run is observed.
    pub odometry: Option<Sub<Odometry>>,
    pub diagnostics: Sub<DiagnosticArray>,
    pub goal: Counted<PoseStamped>,
    pub cmd_vel: Counted<Twist>,
    /// The launcher's own status on `/diagnostics`.
    pub status: Diagnostics,
}

impl Observer {
    /// The node `uvss_launcher` in the suite's namespace, subscribed to the tuning states of the
    /// `observed` DOFs, and to the odometry when `odometry` says so.
    /// Its status waits for the run's recorder as the nodes' do (`waits`).
    pub fn open(
        opts: &LaunchOptions,
        observed: &[bool; 6],
        odometry: bool,
        waits: &RecorderWait,
    ) -> Result<Self> {
        let mut own_args = waits.add(Vec::new());
        own_args.push("--ros-args".to_string());
        own_args.extend(namespace_args(opts));
        // A participant of this launch's own, closed with the observer: what an earlier launch
        // in this process observed stays with that one's (see `release_context`).
        shell::release_context();
        let (mut shell, _) = Shell::start("uvss_launcher", own_args)?;
        shell::release_context();
        // Each observed tuning state is one more delivery out of the suite's process per step.
        let tuning = DOF_NAMES
            .iter()
            .enumerate()
            .filter(|(i, _)| observed[*i])
            .map(|(i, d)| {
                shell
                    .subscription(&format!("{d}/tuning_state"))
                    .map(|s| (i, s))
            })
            .collect::<Result<_>>()?;
        let rosout = shell.subscription_with::<Log>(
            "/rosout",
            shell::reliable_qos().history(History::KeepLast { depth: 1000 }),
        )?;
        let odometry = odometry
            .then(|| shell.subscription::<Odometry>("odometry"))
            .transpose()?;
        let diagnostics = shell.subscription_with::<DiagnosticArray>(
            "/diagnostics",
            shell::reliable_qos().history(History::KeepLast { depth: 100 }),
        )?;
        let goal = shell.publisher::<PoseStamped>("goal_pose")?;
        let cmd_vel = shell.publisher::<Twist>("cmd_vel")?;
        let status = shell.diagnostics()?;
        shell.spawn_spinner()?;
        Ok(Self {
            shell,
            tuning,
            rosout,
            odometry,
            diagnostics,
            goal,
            cmd_vel,
            status,
        })
    }
}
