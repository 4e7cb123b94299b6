# Case B3 of Table 4.3 (category B optimum, deviation free, M_max 21)
flapwing:
  ros__parameters:
    description: "Case B3 of Table 4.3 (category B optimum, deviation free, M_max 21)"
    k_phi: 120.24
    k_theta: 1388.6
    k_psi: 11.31
    m_max: 21.0
