# WingState: kinematic state of one wing at one integration step.
#
# Units SI (REP 103): rad, rad/s.
# Frames:
#   body frame OXYZ: X forward, Z vertical up, Y = Z x X (to the left).
#   wing frame oxyz: y along the leading edge, root -> tip; z along the chord,
#     trailing edge -> leading edge; x = y x z.
# Euler angles (body -> wing): R_bw = R_Z(phi) * R_X(theta) * R_Y(psi), which maps
#   wing-frame vectors into the body frame:
#   phi   = stroke, about body Z;
#   theta = deviation, about x' (the x axis after the stroke rotation);
#   psi   = rotation (pitch), about the wing's y axis (leading edge).

# stamp: ROS (wall-clock) time at which the step was computed (the step index orders
# simulated time); frame_id: the wing frame this state describes.
std_msgs/Header header

# Euler angles (rad).
float64 stroke          # phi
float64 deviation       # theta
float64 rotation        # psi

# Euler angle rates (rad/s): d(phi)/dt, d(theta)/dt, d(psi)/dt.
float64 stroke_rate
float64 deviation_rate
float64 rotation_rate

# Angular velocity of the wing relative to the body, in the wing frame oxyz (rad/s).
geometry_msgs/Vector3 angular_velocity

# Phase within the current wingbeat, tau in [0, 1) (non-dimensional, 0 = start of the wingbeat).
float64 stroke_cycle

# Index of the current wingbeat, counted from 0.
uint64 wingbeat

# Integration step index, counted from 0.
uint64 step
