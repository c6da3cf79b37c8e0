# BlueROV2 Heavy as `uvss params derive` reads it: apparent inertias (rigid body + added mass)
# and drags of von Benzon et al. 2022 (the values of the `bluerov2_heavy` preset), eight T200s
# at -40 / +60 N in auv_controllers' FRD TAM. Each DOF's max_force is what four thrusters give
# on the weaker (reverse) side: 4 · 40 N times the TAM entries of that DOF.
dofs:
  surge: {inertia: 19.86, linear_drag: 13.7, quadratic_drag: 141.0, max_force: 113.0, typical_step: 0.5}
  sway: {inertia: 20.62, linear_drag: 0.0, quadratic_drag: 217.0, max_force: 113.0, typical_step: 0.5}
  heave: {inertia: 32.18, linear_drag: 33.0, quadratic_drag: 190.0, max_force: 160.0, typical_step: 0.3}
  roll: {inertia: 0.449, linear_drag: 0.0, quadratic_drag: 1.19, max_force: 34.9, typical_step: 0.5}
  pitch: {inertia: 0.365, linear_drag: 0.8, quadratic_drag: 0.47, max_force: 19.2, typical_step: 0.5}
  yaw: {inertia: 0.592, linear_drag: 0.0, quadratic_drag: 1.5, max_force: 30.2, typical_step: 0.5}
actuator_time_constant: 0.1
control_rate_hz: 1000
thrusters:
  names: [thruster1, thruster2, thruster3, thruster4, thruster5, thruster6, thruster7, thruster8]
  frame: frd
  min_thrust: -40.0
  max_thrust: 60.0
  tam:
    x: [-0.707, -0.707, 0.707, 0.707, 0, 0, 0, 0]
    y: [0.707, -0.707, 0.707, -0.707, 0, 0, 0, 0]
    z: [0, 0, 0, 0, 1, 1, 1, 1]
    rx: [0, 0, 0, 0, -0.21805, 0.21805, -0.21805, 0.21805]
    ry: [0, 0, 0, 0, -0.12, -0.12, 0.12, 0.12]
    rz: [0.1888, -0.1888, -0.1888, 0.1888, 0, 0, 0, 0]
