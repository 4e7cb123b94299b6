# Case R2 of Table 3.1 (region 2: almost no lift)
flapwing:
  ros__parameters:
    description: "Case R2 of Table 3.1 (region 2: almost no lift)"
    k_phi: 33.92
    k_theta: 210.0
    k_psi: 14.0
    m_max: 21.0
