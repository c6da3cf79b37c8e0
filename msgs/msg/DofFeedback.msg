# What the plant measures of one DOF at the start of a control step (internal: plant ->
# that DOF's velocity and thruster controllers). Body quantities in REP 103 (FLU) sense.
std_msgs/Header header
uint64 step          # control step k
float64 velocity     # v, m/s or rad/s
float64 acceleration # dv/dt, m/s^2 or rad/s^2
float64 thrust       # delivered thrust, N or N m
float64 rotor_speed  # rad/s; 0 for a first-order thruster
bool velocity_measured      # velocity was measured for this step (false: the last one repeated)
bool acceleration_measured  # acceleration was measured (a simulator's, an IMU's), not estimated
bool saturated              # the DOF's actuator sat at its limit in the step before
