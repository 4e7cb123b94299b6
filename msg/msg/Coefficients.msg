# Coefficients: non-dimensional stiffness and actuation coefficients of the wing (thesis eqs 2.81-2.84).
#
#   k_hat = k / (I_xx f^2)               (k: hinge stiffness in N m/rad, I_xx: wing moment of
#                                         inertia in kg m^2, f: flapping frequency in Hz)
#   M_hat = M_max / (2 pi I_xx f^2)      (M_max: amplitude of the input torque in N m)
# All four fields are non-dimensional.

# Stroke hinge stiffness k_hat_phi.
float64 k_phi
# Deviation hinge stiffness k_hat_theta.
float64 k_theta
# Rotation (pitch) hinge stiffness k_hat_psi.
float64 k_psi
# Non-dimensional input torque amplitude M_hat.
float64 m_max
