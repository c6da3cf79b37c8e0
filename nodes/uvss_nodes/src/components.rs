//! The suite's nodes as components: each is an async `run(args)` over the shell's
//! publish/subscribe/timer interface, and knows nothing of the process it runs in.

pub mod join;
pub mod plant_simulator;
pub mod recorder;
pub mod spatial_attitude_controller;
pub mod thruster_allocator;
pub mod thruster_controller;
pub mod vehicle_interface;
pub mod velocity_controller;

use std::future::Future;
use std::pin::Pin;

use anyhow::{bail, Result};

/// A running component.
pub type Running = Pin<Box<dyn Future<Output = Result<()>>>>;

/// The component kinds a container can load, by their executable names.
pub const KINDS: [&str; 7] = [
    "plant_simulator",
    "vehicle_interface",
    "thruster_allocator",
    "velocity_controller",
    "thruster_controller",
    "spatial_attitude_controller",
    "recorder",
];

/// Start component `kind` with its command line `args`.
pub fn start(kind: &str, args: Vec<String>) -> Result<Running> {
    Ok(match kind {
        "plant_simulator" => Box::pin(plant_simulator::run(args)),
        "vehicle_interface" => Box::pin(vehicle_interface::run(args)),
        "thruster_allocator" => Box::pin(thruster_allocator::run(args)),
        "velocity_controller" => Box::pin(velocity_controller::run(args)),
        "thruster_controller" => Box::pin(thruster_controller::run(args)),
        "spatial_attitude_controller" => Box::pin(spatial_attitude_controller::run(args)),
        "recorder" => Box::pin(recorder::run(args)),
        other => bail!("unknown component `{other}` (one of {})", KINDS.join(", ")),
    })
}
