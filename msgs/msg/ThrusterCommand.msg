# What one DOF's thruster controller sends to its thruster for one control step (internal).
std_msgs/Header header
uint64 step       # control step k
float64 command   # motor voltage, V; or u itself for a first-order (pass-through) thruster
bool saturated    # the command sits at the thruster's limit (rated thrust in thrust_demand mode)
