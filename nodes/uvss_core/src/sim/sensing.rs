//! What a one-DOF experiment's controller is told of the plant: odometry at a rate, with noise,
//! dropouts and a wandering rate; an IMU's acceleration; and which law runs on them.

use serde::{Deserialize, Serialize};

use crate::control::{MultirateParams, PredictorParams};
use crate::params::{Checker, ParamError};
use crate::presets::VehicleSet;
use crate::rng::Rng;

/// Which velocity law the experiment runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// The law at its internal rate on the predictor between messages ([`crate::control::multirate`]).
    Multirate,
    /// The law once per control message on what was measured.
    Plain,
}

impl LawKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Multirate => "multirate",
            Self::Plain => "plain",
        }
    }
}

/// An IMU: the DOF's acceleration at its own rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuModel {
    pub rate_hz: f64,
    /// σ_a per sample, m/s² (rad/s² in rotation).
    pub acceleration_noise: f64,
}

/// The sensing of a one-DOF experiment. The odometry comes at the experiment's control rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensing {
    /// σ_v per odometry sample, m/s.
    pub velocity_noise: f64,
    /// With an IMU the control messages are its samples; without, the odometry's.
    pub imu: Option<ImuModel>,
    /// The odometry's rate wanders between these two rates (a DVL with altitude), Hz.
    pub odometry_rate_range_hz: Option<[f64; 2]>,
    /// No odometry from the first time for the second's length, s.
    pub odometry_dropout_s: Option<[f64; 2]>,
    pub law: LawKind,
    /// The multirate law's parameters; its predictor's model is what the controller believes of
    /// the vehicle (the description), not necessarily the plant. Its noise is set from this
    /// sensing ([`Sensing::multirate_params`]).
    pub multirate: MultirateParams,
    /// Seed of the measurement noise.
    pub seed: u64,
}

impl Default for Sensing {
    /// Exact odometry with dv/dt, the law once per message: the paper's setting.
    fn default() -> Self {
        Self {
            velocity_noise: 0.0,
            imu: None,
            odometry_rate_range_hz: None,
            odometry_dropout_s: None,
            law: LawKind::Plain,
            multirate: MultirateParams::default(),
            seed: 1,
        }
    }
}

impl Sensing {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        c.non_negative("velocity_noise", self.velocity_noise)?;
        if let Some(imu) = &self.imu {
            c.positive("imu.rate_hz", imu.rate_hz)?;
            c.non_negative("imu.acceleration_noise", imu.acceleration_noise)?;
        }
        if let Some([lo, hi]) = self.odometry_rate_range_hz {
            c.positive("odometry_rate_range_hz[0]", lo)?;
            c.less(
                "odometry_rate_range_hz[0]",
                lo,
                "odometry_rate_range_hz[1]",
                hi,
            )?;
        }
        if let Some([start, length]) = self.odometry_dropout_s {
            c.non_negative("odometry_dropout_s[0]", start)?;
            c.non_negative("odometry_dropout_s[1]", length)?;
        }
        self.multirate.validate(&c.name("multirate"))
    }

    /// This sensing with the multirate predictor modelled on DOF `dof` of `description`, what
    /// the controller believes of the vehicle (its identification switch kept).
    pub fn described_by(&self, description: &VehicleSet, dof: usize) -> Self {
        let mut s = self.clone();
        s.multirate.predictor = PredictorParams {
            identify: self.multirate.predictor.identify,
            ..description.predictor(dof)
        };
        s
    }

    /// The multirate parameters with the predictor's noise set from this sensing.
    pub fn multirate_params(&self) -> MultirateParams {
        let mut p = self.multirate.clone();
        p.predictor = self.predictor(&p.predictor);
        p
    }

    /// `model` with the noise of this sensing: σ_v, σ_a, and the identification's residual that
    /// an acceleration of σ_a brings (10·m·σ_a).
    pub fn predictor(&self, model: &PredictorParams) -> PredictorParams {
        let acceleration_noise = self.imu.as_ref().map_or(model.acceleration_noise, |imu| {
            imu.acceleration_noise.max(model.acceleration_noise)
        });
        PredictorParams {
            velocity_noise: self.velocity_noise.max(model.velocity_noise),
            acceleration_noise,
            force_noise: model
                .force_noise
                .max(10.0 * model.inertia * acceleration_noise),
            ..model.clone()
        }
    }
}

/// Gaussian noise of standard deviation σ from the seeded generator (Box–Muller).
pub fn gaussian(rng: &mut Rng, sigma: f64) -> f64 {
    if sigma == 0.0 {
        return 0.0;
    }
    let unit = |rng: &mut Rng| ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let (u1, u2) = (unit(rng), unit(rng));
    sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// When the odometry samples come: every `period` ticks, or at a rate wandering within a range,
/// none within a dropout.
#[derive(Debug, Clone)]
pub struct OdometryClock {
    next_tick: u64,
    period_ticks: u64,
    tick_s: f64,
    range_hz: Option<[f64; 2]>,
    dropout_s: Option<[f64; 2]>,
    rng: Rng,
}

impl OdometryClock {
    pub fn new(sensing: &Sensing, rate_hz: f64, tick_s: f64) -> Self {
        Self {
            next_tick: 0,
            period_ticks: ((1.0 / (rate_hz * tick_s)).round() as u64).max(1),
            tick_s,
            range_hz: sensing.odometry_rate_range_hz,
            dropout_s: sensing.odometry_dropout_s,
            rng: Rng::new(sensing.seed ^ 0x0D0_0D0),
        }
    }

    pub fn period_ticks(&self) -> u64 {
        self.period_ticks
    }

    /// Whether an odometry sample is taken at tick `k` (called for every tick in order).
    pub fn due(&mut self, k: u64) -> bool {
        if k < self.next_tick {
            return false;
        }
        self.next_tick = k + match self.range_hz {
            Some([lo, hi]) => {
                let share = (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                let rate = lo + share * (hi - lo);
                ((1.0 / (rate * self.tick_s)).round() as u64).max(1)
            }
            None => self.period_ticks,
        };
        let t = k as f64 * self.tick_s;
        !self
            .dropout_s
            .is_some_and(|[start, length]| t >= start && t < start + length)
    }
}
