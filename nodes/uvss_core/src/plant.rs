//! Physics: thrusters, the one-DOF vehicle, the 6-DOF Fossen vehicle, fixed-step integration.

pub mod fossen;
pub mod integrator;
pub mod one_dof;
pub mod thruster;

pub use fossen::{SixDofPlant, VehicleParams, VehicleState, DOF_NAMES};
pub use one_dof::{OneDofParams, OneDofPlant};
pub use thruster::{Rotor, ThrustMapKind, Thruster, ThrusterKind, ThrusterParams, ThrusterReading};
