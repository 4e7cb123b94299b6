# Case R1 of Table 3.1 (region 1: erratic, lifting)
flapwing:
  ros__parameters:
    description: "Case R1 of Table 3.1 (region 1: erratic, lifting)"
    k_phi: 33.92
    k_theta: 70.0
    k_psi: 2.0
    m_max: 21.0
