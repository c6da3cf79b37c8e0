# u of one DOF's velocity controller for one control step (internal: velocity -> thruster controller).
std_msgs/Header header
uint64 step       # control step k the signal was computed for
float64 u         # control signal
