# State of one DOF's thruster controller, once per control step.
std_msgs/Header header
string dof
float64 command          # u received from the velocity controller
float64 thrust_reference # tau_m of T_d dtau_m/dt + tau_m = K_d u
float64 thrust           # thrust delivered, as measured or estimated
float64 voltage          # command sent to the thruster
float64 rotor_speed      # rad/s, as the thruster reports it
bool adapting
float64[] parameters     # current estimates of the adaptive law, documented
