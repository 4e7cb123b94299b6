# WingAero: aerodynamic loads on one wing at one integration step (quasi-steady model).
#
# Units SI (REP 103): N, N m, rad.
# Frames: body frame OXYZ (X forward, Z vertical up); wing frame oxyz (y along the
#   leading edge root -> tip, z along the chord trailing -> leading edge, x = y x z).

# stamp: ROS (wall-clock) time at which the step was computed; frame_id: the body frame
# (<node>/body) in which the forces are expressed.
std_msgs/Header header

# Total aerodynamic force on the wing, body frame (N): force = force_translational + force_rotational.
geometry_msgs/Vector3 force
# Translational (lift + drag) part, body frame (N).
geometry_msgs/Vector3 force_translational
# Rotational part, body frame (N).
geometry_msgs/Vector3 force_rotational

# Aerodynamic moment about the wing root, wing frame oxyz (N m).
geometry_msgs/Vector3 moment

# Geometric angle of attack of the wing (rad).
float64 angle_of_attack

# Vertical force coefficient C_F = 2 F_Z / (m g) (non-dimensional; thesis eq. 2.87):
# F_Z is this wing's vertical force (body Z), counted for two wings (the factor 2),
# m the mass to carry, g gravity. C_F = 1 means two such wings carry the weight.
float64 force_coefficient
