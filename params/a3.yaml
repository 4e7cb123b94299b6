# Case A3 of Table 4.2 (category A optimum, deviation locked, M_max 21)
flapwing:
  ros__parameters:
    description: "Case A3 of Table 4.2 (category A optimum, deviation locked, M_max 21)"
    k_phi: 113.68
    k_theta: 50000.0
    k_psi: 21.5
    m_max: 21.0
