# Tuning state of one DOF's self-tuning velocity controller, once per control step.
std_msgs/Header header
string dof            # surge, sway, heave, roll, pitch or yaw
float64 setpoint      # v_d
float64 velocity      # v
float64 error         # e = v_d - v
float64 error_rate    # de/dt
float64 s             # switching function s = de/dt + C e
int8 relay            # g(s): -1 or +1; 0 before the first switch
float64 c             # slope C of the sliding line
float64 mu            # last completed mu = t_u+ / (t_u+ + t_u-); NaN before the first cycle
float64 mu_max
float64 t_hyperbolic  # last completed interval on the hyperbolic structure, s
float64 t_other       # last completed interval on the other structure, s
uint32 cycles         # completed switching cycles since the last setpoint step
bool tuning           # true while C adapts
float64 u             # control signal
float64 thrust        # tau_d used in the k_u2 term
