//! Control laws: the self-tuning velocity controller and the thruster controllers, and the
//! allocation of a body wrench to thrusters.

pub mod allocation;
pub mod drift;
pub mod estimate;
mod identification;
pub mod latency;
pub mod mu_meter;
pub mod multirate;
pub mod predictor;
pub mod relay;
pub mod spatial;
pub mod thruster;
pub mod vss;

pub use mu_meter::{MuMeter, Structure, SwitchTime};
pub use multirate::{
    Measurement, MultirateController, MultirateOutput, MultirateParams, VelocityLaw,
};
pub use predictor::{Prediction, Predictor, PredictorParams};
pub use relay::Relay;
pub use vss::{TuningPhase, VssController, VssInput, VssOutput, VssParams};
