name: hawkmoth_table_4_1_V4
description: >
  Hawk moth at V = 4 m/s with the optimised kinematics of thesis Table 4-1, evaluated with and
  without induced flow (Table 4-3) and for the tear-drop and the real wing shape (Table 4-4).
insect: hawkmoth                # the library's insect (python -m taichi_flap insects: each value with its source)
compare_shapes: [tear_drop, hawkmoth_real]   # Eq. 3-1 and Eq. 3-2 / Table 3-2
flight:
  speed_m_s: 4.0
kinematics:                  # Table 4-1
  frequency_hz: 22.9
  stroke_plane_angle_deg: 52.19
  weaving_amplitude_deg: 50.53
  flapping_amplitude_deg: 10.0
  pitching_amplitude_deg: 21.76
  weaving_offset_deg: 19.25
  flapping_offset_deg: -17.77
  pitching_offset_deg: 69.77
  weaving_phase_deg: 90
  flapping_phase_deg: 124.87
  pitching_phase_deg: -122.94
  weaving_shape_K: 0.39
  flapping_multiplier_N: 2
  pitching_shape_C_eta: 0.36
model:                         # the thesis's own readings of Eqs. 3-15 and 3-23 (see docs/MODEL.md):
  induced_flow: thesis         # the thesis's iteration (docs/MODEL.md section 6), whose numbers this case reproduces;
                               # the package default is the momentum model (section 6b)
  coefficients: thesis         # the thesis's C_t sin 2alpha, C_D0 cos^2 + C_D90 sin^2 (Eqs. 3-33, 3-34) with its
                               # induction; the default pairs the momentum inflow with robofly_deinduced (MODEL.md 8b)
  power_pairing: thesis        # printed pairing M_x.Om_eta + M_y.Om_theta + M_z.Om_phi
  wing_inertia: eq_3_15        # printed inertia term (rotating-frame part only)
  rotational_force: thesis_printed  # Eq. 3-17 as printed (+C_r eta_dot c^2 / 2), as the thesis's tables; the
                                   # default is the thin-airfoil term (docs/MODEL.md section 8)
  power_quadrature: trapezoid  # the cycle mean of |P| (Eq. 3-25) by the trapezoid on the samples, the plain
                               # reading the tables were reproduced with; the default integrates P's
                               # interpolant across its zero crossings (docs/MODEL.md section 11)
resolution:
  span_elements: 100
  time_steps: 1000
