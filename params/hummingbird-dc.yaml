# A Purdue-scale hummingbird robot wing driven by a DC motor through a gearbox, at 34 Hz.
# SI units (REP 103), ROS 2 parameter-file layout. Sources:
#  [F] Fei, Tu, Yang, Zhang, Deng, "Flappy Hummingbird: an open source dynamic simulation of
#      flapping wing robots and animals", ICRA 2019, and its code, github.com/purdue-biorobotics/
#      flappy (commit 55f61b4): config/mav_config_list.json ("flapper_sc_new_nominal"),
#      envs/fwmav/Actuator.cpp, urdf/fwmav/flapper_sc.urdf, envs/fwmav/controllers/pid_controller.py.
#  Derived values (inertia about the wing root, the link's inertia, k-hat) are computed from
#  those numbers as docs/hil.md §"The parameter files" shows; nothing is fitted to a result.
flapwing:
  ros__parameters:
    description: "Purdue hummingbird robot wing (flappy nominal), DC motor + gearbox, 34 Hz"
    # Drive frequency [F: frequency 34]; the time base of the non-dimensional coefficients.
    flap_frequency: 34.0
    # Robot mass: the URDF's torso 9.968 g + wings + leading-edge links [F] = 11.8 g.
    insect_mass: 0.0118
    gravity: 9.81
    # Wing [F: wing_length 0.07, mean_chord 0.0212, r11 0.4508; URDF left_wing mass 0.035 g,
    # centre of mass (0.0169, 37.4051, -9.7543) mm].
    wing_length: 0.07
    mean_chord: 0.021212121212121
    r1_hat: 0.4508
    # Membrane + veins as a uniform plate of the URDF's mass: rho h c R = 3.5e-5 kg.
    wing_density: 1200.0
    wing_thickness: 1.9643e-5
    com_span: 0.0374051
    com_chord: 0.0097543
    # The URDF's left-wing inertia at its centre of mass moved to the wing root (parallel axes):
    # I_root = I_com + m (|d|^2 1 - d d^T), I_yz as a tensor element (-integral of y z dm).
    inertia_xx: 6.34553e-8
    inertia_yy: 4.66973e-9
    inertia_zz: 5.94568e-8
    inertia_yz: 1.31395e-8
    inertia_model: "table"
    chord_model: "printed-r1"      # the chord from r1_hat (flappy's r11), Ellington's r2
    air_density: 1.18              # [F: Wing.cpp air_density_ 1.18009]
    rotational_damping_coefficient: 5.0
    rotation_axis_position: 0.0
    # Springs as k-hat = k / (I_xx f^2), I_xx f^2 = 7.33543e-5 N m:
    #  stroke: flappy's joint spring 0.0133 N m/rad [F: left_spring_stiffness] -> 181.31;
    #  deviation: flappy's wing has none (a fixed stroke plane): locked as category A, 5e4;
    #  rotation: flappy's hinge is free between stops at +-45 deg [F: rotate limits 0.785] and
    #  our model has no stops; this spring keeps the rotation amplitude at 45 deg at the 12 V
    #  drive below (docs/hil.md), a stand-in for the stops, not a measured stiffness.
    k_phi: 181.31
    k_theta: 50000.0
    k_psi: 24.8
    # The internal drive, if selected instead: the motor's stall torque at 12 V,
    # eta N k_t 12 V / R = 0.014395 N m, as M-hat = M / (2 pi I_xx f^2).
    m_max: 31.233
    # The actuator [F: left_motor_properties; Actuator.cpp]. flappy has no inductance.
    actuator: "dc_motor"
    motor_resistance: 12.4
    motor_inductance: 0.0
    motor_torque_constant: 1.75e-3
    gear_ratio: 10.0
    gear_efficiency: 0.85
    rotor_inertia: 7.03e-10
    motor_damping: 9.74e-9
    motor_friction: 2.0e-5
    # The leading-edge link (spar) moves with the stroke only [F: URDF left_leading_edge, 0.8692 g,
    # I_zz 95.1275e-9 kg m^2 at (-0.2901, 2.3354) mm from the stroke axis]: 9.99413e-8 kg m^2.
    link_inertia: 9.99413e-8
    max_drive: 18.0                # flappy clips the voltage at +-18 V [F: fwmav_sim_env.py]
    max_current: 2.0               # stall at 18 V is 1.45 A
    # The built-in waveform (simulate, or the engine fed its own drive): 12 V, flappy's starting
    # amplitude [F: pid_controller.py voltage_amplitude_ = 12; hover 9.3 V, at most 18 V].
    drive_waveform: "sine"
    drive_amplitude: 12.0
    drive_offset: 0.0
    split_cycle: 0.0
