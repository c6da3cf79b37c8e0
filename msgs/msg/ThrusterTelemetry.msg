# What one DOF's thruster reports at the start of a control step (internal: plant -> controllers).
std_msgs/Header header
uint64 step          # control step k
float64 thrust       # delivered thrust, N or N m, in the DOF's REP 103 sense
float64 rotor_speed  # rad/s; 0 for a first-order thruster
