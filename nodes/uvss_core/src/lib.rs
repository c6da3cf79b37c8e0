//! The pure core of uvss: control laws, vehicle and thruster physics, closed-loop simulation and
//! step-response metrics. It knows nothing of ROS, DDS or files; the nodes and the CLI wrap it.
//!
//! ```no_run
//! use uvss_core::control::{VssController, VssInput, VssParams};
//! let mut controller = VssController::new(VssParams::default()).expect("valid parameters");
//! let out = controller.step(
//!     &VssInput { setpoint: -1.0, velocity: 0.0, acceleration: Some(0.0), thrust: 0.0, saturated: false },
//!     0.001,
//! );
//! println!("u = {}, C = {}, mu = {}", out.u, out.c, out.mu);
//! ```

pub use nalgebra;

pub mod control;
pub mod derive;
pub mod external;
pub mod param_file;
pub mod params;
pub mod plant;
pub mod presets;
pub mod rng;
pub mod sim;
