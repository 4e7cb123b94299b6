# WingPower: instantaneous power balance of one wing at one integration step.
#
# Units SI (REP 103): N m, W, s/m. Powers are positive when delivered to the wing.

# stamp: ROS (wall-clock) time at which the step was computed; frame_id: the wing frame.
std_msgs/Header header

# Actuator torque at the wing root about the stroke axis (N m).
float64 input_torque
# Mechanical power of the actuator, input_torque * stroke_rate (W).
float64 input_power

# Power of the aerodynamic loads (W).
float64 aerodynamic_power
# Power of the elastic (spring) hinges (W).
float64 spring_power
# Power of gravity on the wing (W).
float64 gravity_power

# Instantaneous power loading F_Z / P (s/m = N/W), F_Z the vertical force, P = input_power.
# Near P = 0 (stroke reversal) this is very large in magnitude and changes sign; it can reach
# +/-1e300 or be +/-inf or NaN when P is exactly 0. Consumers should use the wingbeat value in
# WingbeatSummary.power_loading, or clip, rather than average this field.
float64 power_loading
