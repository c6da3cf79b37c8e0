//! The plant's start: its options and vehicle from the parameters, and the wait until every
//! controller it steps is there.

use super::*;

/// The node's own arguments (see the module's doc).
pub(super) struct Options {
    pub(super) duration_s: f64,
    pub(super) wait_readers: usize,
    pub(super) stats_file: Option<String>,
}

impl Options {
    pub(super) fn parse(own: &[String]) -> Result<Self> {
        let parse = |name: &str, default: f64| -> Result<f64> {
            match flag_value(own, name) {
                None => Ok(default),
                Some(v) => v
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x >= 0.0)
                    .ok_or_else(|| anyhow!("{name} {v}: expected a number >= 0")),
            }
        };
        Ok(Self {
            duration_s: parse("--duration", f64::INFINITY)?,
            wait_readers: parse("--wait-readers", 2.0)? as usize,
            stats_file: flag_value(own, "--stats").map(String::from),
        })
    }
}

/// The vehicle of the node's parameters with its six thrusters (the paper's light vehicle by
/// default), and its name.
pub(super) fn vehicle(shell: &Shell) -> Result<(SixDofPlant, String)> {
    let set = shell
        .params
        .vehicle_set(&paper(PaperVehicle::Light, DragLaw::Quadratic))?;
    let thrusters: Vec<Thruster> = set
        .real_thrusters
        .iter()
        .map(|t| Thruster::new(t.clone()))
        .collect::<Result<_, _>>()?;
    let thrusters: [Thruster; 6] = thrusters.try_into().map_err(|_| anyhow!("six thrusters"))?;
    Ok((SixDofPlant::new(set.vehicle.clone(), thrusters)?, set.name))
}

/// What still holds step 0 back, named, so that a start that never happens says why. Every
/// controller's readers must be matched before it: each feedback topic's (velocity and
/// thruster controller), odometry's (spatial-attitude controller), and a writer on each command
/// topic; and a recorder (`--wait-recorders`) on each topic it records.
pub(super) fn missing_peers(
    shell: &Shell,
    outputs: &Outputs,
    commands: &[Sub<ThrusterCommand>],
    wait_readers: usize,
) -> Vec<String> {
    let controllers = usize::from(wait_readers > 0);
    let readers = [
        (&outputs.clock.name, shell.has_readers(&outputs.clock, 0)),
        (&outputs.tf.name, shell.has_readers(&outputs.tf, 0)),
        (
            &outputs.odometry.name,
            shell.has_readers(&outputs.odometry, controllers),
        ),
    ]
    .into_iter()
    .chain(
        outputs
            .feedback
            .iter()
            .map(|t| (&t.name, shell.has_readers(t, wait_readers))),
    );
    let mut missing: Vec<String> = readers
        .filter(|(_, ok)| !ok)
        .map(|(name, _)| format!("readers of {name}"))
        .collect();
    if wait_readers > 0 {
        missing.extend(
            commands
                .iter()
                .zip(DOF_NAMES)
                .filter(|(s, _)| s.publishers() == 0)
                .map(|(_, d)| format!("a writer of {d}/thruster_command")),
        );
    }
    missing
}

/// Start once the controllers are listening, so that step 0 reaches all of them; false when
/// shut down first.
pub(super) async fn wait_for_controllers(
    shell: &Shell,
    outputs: &Outputs,
    commands: &[Sub<ThrusterCommand>],
    wait_readers: usize,
    mut shutdown: Pin<&mut impl Future<Output = ()>>,
) -> Result<bool> {
    let since = Instant::now();
    while !missing_peers(shell, outputs, commands, wait_readers).is_empty() {
        tokio::select! {
            _ = shutdown.as_mut() => return Ok(false),
            _ = tokio::time::sleep(Duration::from_millis(20)) => {}
        }
        if since.elapsed() > Duration::from_secs(60) {
            return Err(anyhow!(
                "the controllers did not appear within 60 s; missing: {}",
                missing_peers(shell, outputs, commands, wait_readers).join(", ")
            ));
        }
    }
    Ok(true)
}
