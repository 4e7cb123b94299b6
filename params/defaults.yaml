# flapwing defaults: the thesis's morphology and insect data (Yi Qin 2014, Table 2.1 and
# chapter 3), SI units (REP 103). ROS 2 parameter-file layout: the same file feeds the node.
# Readings of the damaged text are explained in docs/model.md.
flapwing:
  ros__parameters:
    description: "thesis defaults, case R3 of Table 3.1"
    # Non-dimensional coefficients (thesis eqs. 2.81-2.84)
    k_phi: 33.92
    k_theta: 1410.0
    k_psi: 8.0
    m_max: 21.0
    # Insect (fruit fly, thesis chapter 3)
    flap_frequency: 240.0        # Hz
    insect_mass: 2.0e-6          # kg
    gravity: 9.81                # m/s^2
    # Wing morphology (Table 2.1)
    wing_length: 3.0e-3          # m
    mean_chord: 0.97e-3          # m
    wing_thickness: 4.5e-7       # m
    wing_density: 1200.0         # kg/m^3
    r1_hat: 0.45                 # printed radius of the first moment of area
    com_span: 1.5e-3             # m, r_com (eq. 2.68)
    com_chord: 0.485e-3          # m, c_com (eq. 2.68; printed 4.85 mm, see docs/model.md)
    # Inertia tensor in the wing frame (Table 2.1 with its value column moved back one row)
    inertia_xx: 6.77e-15         # kg m^2
    inertia_yy: 6.53e-16
    inertia_zz: 5.82e-15
    inertia_yz: 1.64e-15
    # Aerodynamics (thesis section 2.4)
    air_density: 1.23            # kg/m^3
    rotational_damping_coefficient: 5.0
    rotation_axis_position: 0.0  # z0_hat: leading edge
    # Model readings (docs/model.md)
    chord_model: "inertia-implied"   # or "printed-r1"
    inertia_model: "table"           # or "plate"
    lift_direction: "physical"       # or "as-printed"
    switch_width: 1.0e-3
    include_gravity: true
    include_aerodynamics: true
    # Simulation protocol (thesis section 3.1)
    beats: 40
    eval_beats: 10
    rtol: 1.0e-6
    atol: 1.0e-9
    max_steps: 400000
    samples_per_beat: 512
    averaging: "time"                # or "solver-points"
