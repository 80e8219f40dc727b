name: hawkmoth_hover_sun_du
description: >
  Hawk-moth hover with the kinematics of Sun & Du (thesis 3.3.2, Figure 3-8, Table 3-6):
  planar stroke (beta = theta = 0), weaving amplitude 60.5 deg, pitching amplitude 32 deg about 0,
  f = 26.3 Hz. Table 3-6 gives L/W = 1.03 and P/W = 47.44 W/kg for the thesis model.
  NOT GIVEN by the thesis and assumed here: K = 0.01 (harmonic weaving, as Sun & Du's stroke),
  symmetric rotation (pitching phase 0 with weaving phase 90 deg; the opposite phase gives the
  same magnitudes with negative lift), and C_eta = 4.5. C_eta was CHOSEN from the grid 3.5..5 as the
  value closest to the table's P/W (C_eta 3.5 -> -4.9 %, 5 -> +2.1 % in P/W; L/W +3.8..+4.5 %):
  it is a fitted unstated parameter, not a prediction.
insect: hawkmoth                # the library's insect (python -m taichi_flap insects: each value with its source)
flight:
  speed_m_s: 0.0
kinematics:
  frequency_hz: 26.3
  stroke_plane_angle_deg: 0.0
  weaving_amplitude_deg: 60.5
  flapping_amplitude_deg: 0.0
  pitching_amplitude_deg: 32.0
  weaving_offset_deg: 0.0
  flapping_offset_deg: 0.0
  pitching_offset_deg: 0.0
  weaving_phase_deg: 90.0
  flapping_phase_deg: 0.0
  pitching_phase_deg: 0.0
  weaving_shape_K: 0.01
  flapping_multiplier_N: 1
  pitching_shape_C_eta: 4.5
model:
  induced_flow: thesis         # the thesis's iteration (docs/MODEL.md section 6), as Table 3-6 (no effect: v_z = 0, NOTES 15);
                               # the package default is the momentum model (section 6b)
  coefficients: thesis         # the thesis's C_t sin 2alpha, C_D0 cos^2 + C_D90 sin^2 (Eqs. 3-33, 3-34) with its
                               # induction; the default pairs the momentum inflow with robofly_deinduced (MODEL.md 8b)
  power_pairing: thesis        # the thesis's own readings of Eq. 3-23 and Eq. 3-15, as in its
  wing_inertia: eq_3_15        # Table 3-6 (docs/MODEL.md); the physical defaults give more power
  rotational_force: thesis_printed  # Eq. 3-17 as printed (+C_r eta_dot c^2 / 2), as the thesis's tables; the
                                   # default is the thin-airfoil term (docs/MODEL.md section 8)
  power_quadrature: trapezoid  # the cycle mean of |P| (Eq. 3-25) by the trapezoid on the samples, the plain
                               # reading the tables were reproduced with; the default integrates P's
                               # interpolant across its zero crossings (docs/MODEL.md section 11)
resolution:
  span_elements: 100
  time_steps: 1000
