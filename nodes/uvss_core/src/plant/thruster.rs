//! Thruster physics: what a thruster really does with its command.
//!
//! Models (each thruster has its own parameters):
//! - `first_order`: the ideal model the velocity law assumes, T_d·dτ/dt + τ = K_d·u, command u.
//! - `yoerger` (Yoerger et al. 1990): dΩ/dt = β·V − α·Ω|Ω|, command the motor voltage V.
//! - `bessa` (Bessa et al.): J·dΩ/dt = (K_t/R)·V − K_v1·Ω − K_v2·Ω|Ω|, command V.
//!
//! Rotor models turn speed into thrust through a thrust map: `quadratic`, T = c·Ω|Ω| (c_right for
//! Ω > 0, c_left for Ω < 0), or `dead_zone`, with φ = Ω|Ω|: T = c_left·(φ − δ_left) for
//! φ < δ_left ≤ 0, c_right·(φ − δ_right) for φ > δ_right ≥ 0, and 0 between. The voltage is
//! limited to ±voltage_limit. An optional first-order lag `lag_s` sits between the produced and
//! the delivered thrust (a slow actuator or a flexible mount).
//!
//! Linearised, the rotor's time constant is J/(K_v1 + 2·K_v2·|Ω|): slow near zero speed and moving
//! with the operating point, which is what the adaptive thruster controller hides.

use serde::{Deserialize, Serialize};

use crate::params::{Checker, ParamError};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThrusterKind {
    FirstOrder,
    Yoerger,
    Bessa,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThrustMapKind {
    Quadratic,
    DeadZone,
}

/// Parameters of one thruster's physics. Fields not used by `model` are ignored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThrusterParams {
    pub model: ThrusterKind,
    /// first_order: T_d, time constant, s. Paper: 0.1.
    pub t_d_s: f64,
    /// first_order: K_d, thrust per unit of u (N per control unit). Paper: 50.
    pub k_d: f64,
    /// yoerger: α, 1/rad.
    pub alpha: f64,
    /// yoerger: β, rad/s² per volt.
    pub beta: f64,
    /// bessa: J, rotor and entrained-water inertia, kg·m².
    pub inertia: f64,
    /// bessa: K_t/R, motor torque per volt, N·m/V.
    pub torque_gain: f64,
    /// bessa: K_v1, linear rotor friction, N·m·s/rad.
    pub k_v1: f64,
    /// bessa: K_v2, quadratic rotor drag, N·m·s²/rad².
    pub k_v2: f64,
    pub thrust_map: ThrustMapKind,
    /// Thrust coefficient for Ω > 0, N·s²/rad².
    pub c_right: f64,
    /// Thrust coefficient for Ω < 0, N·s²/rad².
    pub c_left: f64,
    /// dead_zone: δ_right ≥ 0, rad²/s².
    pub delta_right: f64,
    /// dead_zone: δ_left ≤ 0, rad²/s².
    pub delta_left: f64,
    /// Rotor models: |V| is limited to this, V.
    pub voltage_limit: f64,
    /// Extra first-order lag between produced and delivered thrust, s; 0 = none.
    pub lag_s: f64,
}

impl Default for ThrusterParams {
    /// The paper's ideal thruster: T_d = 0.1 s, K_d = 50.
    fn default() -> Self {
        Self {
            model: ThrusterKind::FirstOrder,
            t_d_s: 0.1,
            k_d: 50.0,
            alpha: 0.0,
            beta: 0.0,
            inertia: 1.0,
            torque_gain: 0.0,
            k_v1: 0.0,
            k_v2: 0.0,
            thrust_map: ThrustMapKind::Quadratic,
            c_right: 0.0,
            c_left: 0.0,
            delta_right: 0.0,
            delta_left: 0.0,
            voltage_limit: f64::INFINITY,
            lag_s: 0.0,
        }
    }
}

/// Rotor dynamics in the common form J·dΩ/dt = k_t·V − k_1·Ω − k_2·Ω|Ω|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotor {
    pub inertia: f64,
    pub torque_gain: f64,
    pub k_1: f64,
    pub k_2: f64,
}

impl Rotor {
    /// A rotor whose top speed at `voltage_limit` is `speed_max` and whose linearised time
    /// constant at half speed is `time_constant_half_s`, with `linear_share` of the steady-state
    /// torque taken by the linear friction term.
    pub fn from_design(
        inertia: f64,
        speed_max: f64,
        time_constant_half_s: f64,
        linear_share: f64,
        voltage_limit: f64,
    ) -> Self {
        // Steady torque at top speed Q = k_1·Ω_max + k_2·Ω_max², split by `linear_share`. The
        // linearised time constant at Ω_max/2 is J/(k_1 + k_2·Ω_max) = J·Ω_max/Q.
        let q = inertia * speed_max / time_constant_half_s;
        let k_1 = linear_share * q / speed_max;
        let k_2 = (1.0 - linear_share) * q / (speed_max * speed_max);
        Self {
            inertia,
            torque_gain: q / voltage_limit,
            k_1,
            k_2,
        }
    }

    #[inline]
    pub fn acceleration(&self, speed: f64, voltage: f64) -> f64 {
        (self.torque_gain * voltage - self.k_1 * speed - self.k_2 * speed * speed.abs())
            / self.inertia
    }
}

impl ThrusterParams {
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let c = Checker::new(prefix);
        match self.model {
            ThrusterKind::FirstOrder => {
                c.positive("t_d_s", self.t_d_s)?;
                c.positive("k_d", self.k_d)?;
            }
            ThrusterKind::Yoerger => {
                c.positive("alpha", self.alpha)?;
                c.positive("beta", self.beta)?;
            }
            ThrusterKind::Bessa => {
                c.positive("inertia", self.inertia)?;
                c.positive("torque_gain", self.torque_gain)?;
                c.non_negative("k_v1", self.k_v1)?;
                c.non_negative("k_v2", self.k_v2)?;
            }
        }
        if self.model != ThrusterKind::FirstOrder {
            c.positive("c_right", self.c_right)?;
            c.positive("c_left", self.c_left)?;
            c.non_negative("delta_right", self.delta_right)?;
            c.non_negative("delta_left", -self.delta_left)
                .map_err(|_| ParamError::OutOfRange {
                    name: c.name("delta_left"),
                    value: self.delta_left,
                    bound: "a finite number <= 0".into(),
                })?;
            if self.voltage_limit.is_nan() || self.voltage_limit <= 0.0 {
                return Err(ParamError::OutOfRange {
                    name: c.name("voltage_limit"),
                    value: self.voltage_limit,
                    bound: "a number > 0".into(),
                });
            }
        }
        c.non_negative("lag_s", self.lag_s)?;
        Ok(())
    }

    /// The rotor in common form; `None` for the first-order model.
    pub fn rotor(&self) -> Option<Rotor> {
        match self.model {
            ThrusterKind::FirstOrder => None,
            ThrusterKind::Yoerger => Some(Rotor {
                inertia: 1.0,
                torque_gain: self.beta,
                k_1: 0.0,
                k_2: self.alpha,
            }),
            ThrusterKind::Bessa => Some(Rotor {
                inertia: self.inertia,
                torque_gain: self.torque_gain,
                k_1: self.k_v1,
                k_2: self.k_v2,
            }),
        }
    }

    /// Thrust produced at rotor speed `speed`, by the thrust map.
    #[inline]
    pub fn map_thrust(&self, speed: f64) -> f64 {
        let phi = speed * speed.abs();
        match self.thrust_map {
            ThrustMapKind::Quadratic => {
                if phi >= 0.0 {
                    self.c_right * phi
                } else {
                    self.c_left * phi
                }
            }
            ThrustMapKind::DeadZone => {
                if phi > self.delta_right {
                    self.c_right * (phi - self.delta_right)
                } else if phi < self.delta_left {
                    self.c_left * (phi - self.delta_left)
                } else {
                    0.0
                }
            }
        }
    }
}

/// A thruster's physics, ready to integrate. Its state is two numbers: x (thrust τ for the
/// first-order model, rotor speed Ω in rad/s otherwise) and the lagged delivered thrust.
#[derive(Debug, Clone, PartialEq)]
pub struct Thruster {
    params: ThrusterParams,
    rotor: Option<Rotor>,
}

/// The measurable outputs of a thruster.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThrusterReading {
    /// Delivered thrust, N (or N·m for a rotational DOF).
    pub thrust: f64,
    /// Rotor speed, rad/s; 0 for the first-order model.
    pub rotor_speed: f64,
}

impl Thruster {
    pub fn new(params: ThrusterParams) -> Result<Self, ParamError> {
        params.validate("")?;
        Ok(Self {
            rotor: params.rotor(),
            params,
        })
    }

    pub fn params(&self) -> &ThrusterParams {
        &self.params
    }

    /// The command the thruster accepts, limited as the hardware limits it.
    #[inline]
    pub fn limit_command(&self, command: f64) -> f64 {
        match self.rotor {
            Some(_) => command.clamp(-self.params.voltage_limit, self.params.voltage_limit),
            None => command,
        }
    }

    /// Thrust produced (before the lag) at state `x`.
    #[inline]
    fn produced(&self, x: f64) -> f64 {
        match self.rotor {
            Some(_) => self.params.map_thrust(x),
            None => x,
        }
    }

    /// d/dt of the state (x, lagged thrust) under the already limited `command`.
    #[inline]
    pub fn derivative(&self, x: f64, lagged: f64, command: f64) -> (f64, f64) {
        let dx = match &self.rotor {
            Some(rotor) => rotor.acceleration(x, command),
            None => (self.params.k_d * command - x) / self.params.t_d_s,
        };
        let dlag = if self.params.lag_s > 0.0 {
            (self.produced(x) - lagged) / self.params.lag_s
        } else {
            0.0
        };
        (dx, dlag)
    }

    /// Delivered thrust at state (x, lagged).
    #[inline]
    pub fn thrust(&self, x: f64, lagged: f64) -> f64 {
        if self.params.lag_s > 0.0 {
            lagged
        } else {
            self.produced(x)
        }
    }

    /// What a sensor on the thruster reads at state (x, lagged).
    #[inline]
    pub fn reading(&self, x: f64, lagged: f64) -> ThrusterReading {
        ThrusterReading {
            thrust: self.thrust(x, lagged),
            rotor_speed: if self.rotor.is_some() { x } else { 0.0 },
        }
    }
}
