//! Published and paper parameter sets, complete for all six DOFs.
//!
//! # The paper vehicle
//!
//! Surge is the paper's: apparent mass m = 700 kg and d = 500 N·s²/m² ("light"), 1500 kg and
//! 1000 N·s²/m² ("heavy"), split 80 % rigid body / 20 % added mass. The other five DOFs are not
//! in the paper; they are chosen for a box-shaped work-class vehicle of that mass: sway and heave
//! added mass 2× and 2.6× surge's, damping 1.6× and 1.8×; rotational inertias and damping in
//! proportion. Neutral buoyancy, centre of buoyancy 5 cm above the centre of gravity.
//!
//! # Controller gains
//!
//! Every DOF uses the paper's thruster model T_d = 0.1 s, K_d = 50 (N or N·m per control unit),
//! k_u2 = 1/K_d = 0.02, μ_max = 0.9. The loop gain a = K_d·k_u1/(T_d·m) sets how fast the
//! sliding mode can be; k_u1 is scaled per DOF from the paper's surge value (100 for m = 700)
//! so that a = 71.4 s⁻² on the nominal (light) apparent mass of each DOF:
//! k_u1 = a·T_d·m_nominal/K_d. The heavy vehicle keeps the light vehicle's gains: finding the
//! right C for an unknown plant is what the self-tuning is for. RexROV and BlueROV2 use the
//! same rule on their own apparent masses (BlueROV2 with K_d = 1 N per unit).
//!
//! # Thrusters
//!
//! Each DOF has one effective thruster. The realistic one is a Bessa rotor with a quadratic thrust
//! map: top speed 300 rad/s at the voltage limit, linearised time constant 25 ms at half speed
//! (T200-class thrusters measure 20–30 ms), 20 % of the top-speed torque in linear friction,
//! reverse thrust coefficient 90 % of the forward one, rated forward thrust sized to the DOF.
//! The adaptive controller's nominal values are 30–50 % off the true ones (inertia +40 %, torque
//! gain −35 %, linear friction +50 %, quadratic drag −30 %, thrust coefficient +30 %).

use serde::{Deserialize, Serialize};

use crate::control::thruster::{ThrusterControlMode, ThrusterControlParams};
use crate::control::{MultirateParams, PredictorParams, VssParams};
use crate::plant::{Rotor, ThrustMapKind, ThrusterKind, ThrusterParams, VehicleParams};

/// Target loop gain a = K_d·k_u1/(T_d·m), s⁻²: the paper's surge value.
pub const LOOP_GAIN: f64 = 50.0 * 100.0 / (0.1 * 700.0);

/// The paper's two vehicles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PaperVehicle {
    Light,
    Heavy,
}

/// Which drag law the paper vehicle's damping uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragLaw {
    /// Paper eqs. 8–9: F_v = d·v|v|.
    Quadratic,
    /// Paper eqs. 1–2: F_v = d·v.
    Linear,
}

/// A complete vehicle: physics and every node's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSet {
    pub name: String,
    pub vehicle: VehicleParams,
    pub velocity: [VssParams; 6],
    /// The first-order thruster the law assumes.
    pub ideal_thrusters: [ThrusterParams; 6],
    /// Rotor thrusters with realistic, unknown-to-the-controller parameters.
    pub real_thrusters: [ThrusterParams; 6],
    /// Adaptive thruster controllers with the nominal (wrong) parameters.
    pub thruster_control: [ThrusterControlParams; 6],
}

impl VehicleSet {
    /// Every velocity controller on the multirate law (1 kHz on a predictor modelled on this
    /// description), for feedback slower than the law's rate.
    pub fn with_multirate_law(mut self) -> Self {
        for dof in 0..6 {
            self.velocity[dof].multirate = Some(MultirateParams {
                predictor: self.predictor(dof),
                ..MultirateParams::default()
            });
        }
        self
    }

    /// The predictor of DOF `dof`'s multirate law, modelled on this description: its apparent
    /// mass and drag, and the first-order thruster the law assumes.
    pub fn predictor(&self, dof: usize) -> PredictorParams {
        let one = self.vehicle.one_dof(dof);
        let thruster = &self.ideal_thrusters[dof];
        PredictorParams {
            inertia: one.mass,
            linear_drag: one.linear_damping,
            quadratic_drag: one.quadratic_damping,
            actuator_time_constant_s: thruster.t_d_s,
            actuator_gain: thruster.k_d,
            ..PredictorParams::default()
        }
    }
}

fn apparent(v: &VehicleParams) -> [f64; 6] {
    std::array::from_fn(|i| v.one_dof(i).mass)
}

/// Velocity controller with k_u1 for apparent mass `m` (see module docs).
fn velocity_params(m: f64, k_d: f64, t_d_s: f64) -> VssParams {
    VssParams {
        k_u1: LOOP_GAIN * t_d_s * m / k_d,
        k_u2: 1.0 / k_d,
        ..VssParams::default()
    }
}

/// The realistic rotor thruster of rated forward thrust `rated`.
pub fn real_thruster(rated: f64) -> ThrusterParams {
    let speed_max = 300.0;
    let voltage_limit = 300.0;
    let rotor = Rotor::from_design(0.005, speed_max, 0.025, 0.2, voltage_limit);
    let c = rated / (speed_max * speed_max);
    ThrusterParams {
        model: ThrusterKind::Bessa,
        inertia: rotor.inertia,
        torque_gain: rotor.torque_gain,
        k_v1: rotor.k_1,
        k_v2: rotor.k_2,
        thrust_map: ThrustMapKind::Quadratic,
        c_right: c,
        c_left: 0.9 * c,
        voltage_limit,
        ..ThrusterParams::default()
    }
}

/// The adaptive controller for `real`, believing nominal values 30–50 % off.
pub fn adaptive_control(
    real: &ThrusterParams,
    rated: f64,
    k_d: f64,
    t_d_s: f64,
) -> ThrusterControlParams {
    ThrusterControlParams {
        mode: ThrusterControlMode::Adaptive,
        t_d_s,
        k_d,
        nominal_inertia: 1.4 * real.inertia,
        nominal_torque_gain: 0.65 * real.torque_gain,
        nominal_k_v1: 1.5 * real.k_v1,
        nominal_k_v2: 0.7 * real.k_v2,
        nominal_thrust_coefficient: 1.3 * real.c_right,
        rated_thrust: rated,
        voltage_limit: real.voltage_limit,
        ..ThrusterControlParams::default()
    }
}

fn assemble(
    name: &str,
    vehicle: VehicleParams,
    nominal_mass: [f64; 6],
    k_d: f64,
    rated: [f64; 6],
) -> VehicleSet {
    let t_d_s = 0.1;
    // The first-order fields of the real thrusters are the DOF's model, so that switching a
    // thruster's `model` to `first_order` gives the ideal thruster of that DOF.
    let real_thrusters: [ThrusterParams; 6] = std::array::from_fn(|i| ThrusterParams {
        t_d_s,
        k_d,
        ..real_thruster(rated[i])
    });
    VehicleSet {
        name: name.to_string(),
        velocity: std::array::from_fn(|i| velocity_params(nominal_mass[i], k_d, t_d_s)),
        ideal_thrusters: std::array::from_fn(|_| ThrusterParams {
            t_d_s,
            k_d,
            ..ThrusterParams::default()
        }),
        thruster_control: std::array::from_fn(|i| {
            adaptive_control(&real_thrusters[i], rated[i], k_d, t_d_s)
        }),
        real_thrusters,
        vehicle,
    }
}

fn paper_vehicle_params(which: PaperVehicle, drag: DragLaw) -> VehicleParams {
    let (m_surge, d_surge) = match which {
        PaperVehicle::Light => (700.0, 500.0),
        PaperVehicle::Heavy => (1500.0, 1000.0),
    };
    let scale = m_surge / 700.0;
    let dscale = d_surge / 500.0;
    let rigid = 0.8 * m_surge;
    let added_surge = 0.2 * m_surge;
    let damping = [500.0, 800.0, 900.0, 150.0, 250.0, 250.0].map(|d| d * dscale);
    let (linear, quadratic) = match drag {
        DragLaw::Quadratic => ([0.0; 6], damping),
        DragLaw::Linear => (damping, [0.0; 6]),
    };
    VehicleParams {
        mass: rigid,
        inertia: [120.0 * scale, 200.0 * scale, 200.0 * scale],
        added_mass: [
            added_surge,
            2.0 * added_surge,
            2.6 * added_surge,
            30.0 * scale,
            60.0 * scale,
            60.0 * scale,
        ],
        linear_damping: linear,
        quadratic_damping: quadratic,
        buoyancy: rigid * crate::plant::fossen::GRAVITY,
        center_of_gravity: [0.0; 3],
        center_of_buoyancy: [0.0, 0.0, -0.05],
        current: [0.0; 3],
    }
}

/// The paper vehicle, light or heavy, with either drag law.
pub fn paper(which: PaperVehicle, drag: DragLaw) -> VehicleSet {
    let vehicle = paper_vehicle_params(which, drag);
    let nominal = apparent(&paper_vehicle_params(PaperVehicle::Light, drag));
    // Rated thrust: 8 kN forward in surge for 700 kg, in proportion elsewhere.
    let rated = nominal.map(|m| 8000.0 * m / 700.0);
    let name = match which {
        PaperVehicle::Light => "paper_light",
        PaperVehicle::Heavy => "paper_heavy",
    };
    assemble(name, vehicle, nominal, 50.0, rated)
}

/// RexROV (large work-class), the UUV Simulator parameter set; neutral trim assumed.
pub fn rexrov() -> VehicleSet {
    let mass = 1862.87;
    let vehicle = VehicleParams {
        mass,
        inertia: [525.39, 794.20, 691.23],
        added_mass: [779.79, 1222.0, 3659.9, 534.9, 842.69, 224.32],
        linear_damping: [74.82, 69.48, 728.4, 268.8, 309.77, 105.0],
        quadratic_damping: [748.22, 992.53, 1821.01, 672.0, 774.44, 523.27],
        buoyancy: mass * crate::plant::fossen::GRAVITY,
        center_of_gravity: [0.0; 3],
        center_of_buoyancy: [0.0, 0.0, -0.3],
        current: [0.0; 3],
    };
    let m = apparent(&vehicle);
    let rated = m.map(|m| 8000.0 * m / 2642.66);
    assemble("rexrov", vehicle, m, 50.0, rated)
}

/// BlueROV2 Heavy (von Benzon et al. 2022), 13.5 kg, V = 0.0134 m³ (fresh water, nearly neutral).
pub fn bluerov2_heavy() -> VehicleSet {
    let vehicle = VehicleParams {
        mass: 13.5,
        inertia: [0.26, 0.23, 0.37],
        added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222],
        linear_damping: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0],
        quadratic_damping: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5],
        buoyancy: 0.0134 * 1000.0 * crate::plant::fossen::GRAVITY,
        center_of_gravity: [0.0; 3],
        center_of_buoyancy: [0.0, 0.0, -0.01],
        current: [0.0; 3],
    };
    let m = apparent(&vehicle);
    // Four T200s give about 140 N forward; torques from their lever arms.
    let rated = [140.0, 140.0, 140.0, 20.0, 20.0, 30.0];
    assemble("bluerov2_heavy", vehicle, m, 1.0, rated)
}

/// Every named preset.
pub fn by_name(name: &str) -> Option<VehicleSet> {
    match name {
        "paper_light" => Some(paper(PaperVehicle::Light, DragLaw::Quadratic)),
        "paper_heavy" => Some(paper(PaperVehicle::Heavy, DragLaw::Quadratic)),
        "rexrov" => Some(rexrov()),
        "bluerov2_heavy" => Some(bluerov2_heavy()),
        _ => None,
    }
}

/// Names accepted by [`by_name`].
pub const PRESET_NAMES: [&str; 4] = ["paper_light", "paper_heavy", "rexrov", "bluerov2_heavy"];
