# Case R3 of Table 3.1 (region 3: regular, lifting)
flapwing:
  ros__parameters:
    description: "Case R3 of Table 3.1 (region 3: regular, lifting)"
    k_phi: 33.92
    k_theta: 1410.0
    k_psi: 8.0
    m_max: 21.0
