# WingCommand: new non-dimensional coefficients for the wing (see Coefficients.msg).
#
# All four fields are required and are applied together, atomically, at the next
# integration step (never some of them). A field set to exactly the value currently in
# force is a no-op for that field. The answer is a CommandStatus.
# Units: non-dimensional (k_hat = k / (I_xx f^2), M_hat = M_max / (2 pi I_xx f^2)).

# stamp: time the command was sent; frame_id: unused (empty).
std_msgs/Header header

# Stroke hinge stiffness k_hat_phi.
float64 k_phi
# Deviation hinge stiffness k_hat_theta.
float64 k_theta
# Rotation (pitch) hinge stiffness k_hat_psi.
float64 k_psi
# Non-dimensional input torque amplitude M_hat.
float64 m_max
