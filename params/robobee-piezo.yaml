# A RoboBee-scale wing (Harvard Microrobotics Lab) driven by a piezoelectric bimorph through a
# transmission, at 120 Hz. SI units (REP 103), ROS 2 parameter-file layout. Sources:
#  [M] Ma, Chirarattananon, Fuller, Wood, "Controlled flight of a biologically inspired,
#      insect-scale robot", Science 340 (2013) 603: 80 mg, 3 cm wingspan, flapping at 120 Hz.
#  [W08] Wood, "The first takeoff of a biologically inspired at-scale robotic insect",
#      IEEE T-RO 24 (2008): the power actuator, transmission and wing of the 60 mg HMF.
#  [W05] Wood, Steltz, Fearing, "Optimal energy density piezoelectric bending actuators",
#      Sens. Actuators A 119 (2005): the bimorph bender's lumped model.
#  [J16] Jafferis, Lok, Winey, Wei, Wood, "Design and manufacturing rules for maximizing the
#      performance of polycrystalline piezoelectric bending actuators", Smart Mater. Struct. 25
#      (2016): RoboBee actuators, blocked force ~75 mN and free displacement ~300 um.
#  [K12] Karpelson, Wei, Wood, "Driving high voltage piezoelectric actuators in microrobotic
#      applications", Sens. Actuators A 176 (2012): the bias-rail (simultaneous) drive.
#  The figures marked ~ are the round values quoted for these papers in flapwing issue 12; the
#  papers' own text was not at hand when this file was written. Values marked (estimate) are
#  computed here from those figures, as docs/hil.md §"The parameter files" shows.
flapwing:
  ros__parameters:
    description: "RoboBee-scale wing, piezo bimorph + transmission, 120 Hz"
    flap_frequency: 120.0          # [M]
    insect_mass: 8.0e-5            # [M] 80 mg
    gravity: 9.81
    # Wing: ~15 mm long (half the 3 cm span [M]), mean chord 4 mm (estimate: aspect ratio
    # 2R/c = 7.5), Diptera-like planform r1 = 0.45 as the thesis's fruit fly; 0.55 mg
    # (estimate: a 6.5 um PET-equivalent plate, rho h c R = 5.5e-7 kg). Inertia from that plate.
    wing_length: 0.015
    mean_chord: 0.004
    r1_hat: 0.45
    wing_density: 1400.0
    wing_thickness: 6.548e-6
    com_span: 6.75e-3              # r1 R
    com_chord: 2.0e-3              # c/2, as the thesis's c_com
    inertia_model: "plate"         # I_xx 3.670e-11, I_yy 3.515e-12, I_zz 3.318e-11, I_yz 7.479e-12 kg m^2
    chord_model: "printed-r1"
    air_density: 1.2
    rotational_damping_coefficient: 5.0
    rotation_axis_position: 0.0
    # Springs as k-hat = k / (I_xx f^2), I_xx f^2 = 5.2844e-7 N m:
    #  stroke: the wing has none of its own; the actuator is the stroke spring (k_a / T^2 =
    #  3.517e-5 N m/rad, added by the actuator model), so k_phi = 0;
    #  deviation: the transmission allows none: locked as category A, 5e4;
    #  rotation: the passive hinge flexure; 10 (5.28e-6 N m/rad) keeps the rotation amplitude
    #  near 45 deg at the drive below (docs/hil.md): a stand-in, not a measured stiffness.
    k_phi: 0.0
    k_theta: 50000.0
    k_psi: 10.0
    # The internal drive, if selected instead: the actuator's blocked torque at 150 V,
    # alpha 150 V / T = 2.110e-5 N m, as M-hat = M / (2 pi I_xx f^2).
    m_max: 6.355
    actuator: "piezo"
    # k_a = blocked force / free displacement = 75 mN / 300 um [J16].
    piezo_stiffness: 250.0
    # alpha = blocked force / drive voltage = 75 mN / 200 V (the drive of the quoted figures).
    piezo_coupling: 3.75e-4
    # m_a: 0.23 of a ~20 mg bender, the tip-equivalent mass of a uniform cantilever (estimate).
    piezo_mass: 4.6e-6
    # b_a: no published value for the bender alone; the wing's air damping dominates.
    piezo_damping: 0.0
    # C: two PZT-5H plates (eps_r ~3400) of ~10 mm^2 and 127 um (estimate), 5 nF.
    piezo_capacitance: 5.0e-9
    transmission_ratio: 2666.0     # ~ rad/m [W08, J16]
    max_drive: 300.0               # the bias rail's voltage [K12]
    max_current: 0.05
    # The built-in waveform: signal 150 V + 150 V cos 2 pi f t on a 300 V bias rail, i.e. 0 to
    # 300 V, the largest swing that never reverses a plate's field in the simultaneous drive
    # [K12]: the bender sees u0 - u1/2 = 150 V cos 2 pi f t.
    drive_waveform: "sine"
    drive_amplitude: 150.0
    drive_bias: 300.0
    drive_offset: 150.0
    split_cycle: 0.0
