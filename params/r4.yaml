# Case R4 of Table 3.1 (region 4: low lift)
flapwing:
  ros__parameters:
    description: "Case R4 of Table 3.1 (region 4: low lift)"
    k_phi: 33.92
    k_theta: 1800.0
    k_psi: 4.0
    m_max: 21.0
