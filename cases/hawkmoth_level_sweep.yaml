name: hawkmoth_level_sweep
description: >
  Hawk moth, level flight at V = 0, 1, 2, 3, 4, 5 m/s (thesis 3.4, 4.1; the power curve of
  Willmott & Ellington 1997, thesis Table 4-2): minimise P/W subject to L/W >= 1,
  D_body/W <= T/W <= D_body/W + 0.02 (trimmed, body drag of insect.body) and P/W <= 90 W/kg,
  one optimisation per speed. One set of bounds for every speed: the union of Table 3-7's bounds
  at 0, 3, 4 and 5 m/s (the thesis gives none at 1 and 2 m/s), so f, the stroke-plane angle and
  the stroke amplitude are free between the table's extremes instead of fixed per speed; the
  weaving phase is fixed as in the table. K is capped at 0.95 as in cases/hawkmoth_hover_opt.yaml
  (see its description). The search runs on a 40 x 400 grid and the optimum is re-evaluated on
  100 x 1000, as the other hawk-moth optimisations. The induced flow is the package default
  (induced_flow: momentum, docs/MODEL.md section 6b); docs/VALIDATION.md ("Against independent
  data") reports this sweep with a reduced search protocol.
mode: level
insect:                      # the library's hawkmoth (python -m taichi_flap insects: each value with its source)
  base: hawkmoth
  body:                        # parasite drag 1/2 rho V^2 S C_D (docs/MODEL.md section 14). ESTIMATE, not a
    # measurement of this insect: S from the frontal-area allometry S = 0.00813 m^0.666 (m in kg) of
    # Pennycuick et al. 1988 (birds), C_D = 0.1, the body drag coefficient of Pennycuick's bird model
    # (Warfvinge et al. 2017 compared that model with free-flying M. sexta); Willmott & Ellington
    # 1997b measured M. sexta bodies ("amongst the most streamlined for any insect") but their values
    # were not available here. D/W = 0.0069 at 4 m/s, 0.0108 at 5 m/s.
    frontal_area_mm2: 113.9
    drag_coefficient: 0.1
    source: "estimate: frontal area by Pennycuick et al. 1988 allometry (birds), C_D 0.1 of Pennycuick's model"
flight:
  speed_m_s: 0.0
sweep:
  speed_m_s: [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
optimise:
  parameters:                  # Table 3-7: a value is fixed, [lower, upper] is free
    frequency_hz: [22.9, 26.3]               # Table 3-7: 26.3 / 25.0 / 22.9 / 24.8 Hz at 0 / 3 / 4 / 5 m/s
    stroke_plane_angle_deg: [13.2, 53.2]     # Table 3-7: [13.2, 17.9] at 0 m/s ... [49.2, 53.2] at 5 m/s
    weaving_amplitude_deg: [49.4, 61.8]      # Table 3-7: [59.4, 61.8] at 0 m/s ... [49.4, 50.45] at 5 m/s
    flapping_amplitude_deg: [1.0, 20.0]
    pitching_amplitude_deg: [1.0, 90.0]
    weaving_offset_deg: [-30.0, 30.0]
    flapping_offset_deg: [-30.0, 30.0]
    pitching_offset_deg: [-90.0, 90.0]
    weaving_phase_deg: 90.0
    flapping_phase_deg: [-180.0, 180.0]
    pitching_phase_deg: [-180.0, 180.0]
    weaving_shape_K: [0.01, 0.95]   # Table 3-7 allows 1.00; see the description
    flapping_multiplier_N: [1, 2]
    pitching_shape_C_eta: [0.01, 5.0]
  seed: 1
  particles_per_dimension: 10  # 3.4.2: 10 particles per optimised parameter
  max_iterations: 1000         # 3.4.1: 1000 iterations or 1e-4, whichever comes first
  tolerance: 1.0e-4
  window: 50
  checkpoint_every: 5
  lift_to_weight_min: 1.0
  available_power_W_per_kg: 90.0
  search_resolution:
    span_elements: 40
    time_steps: 400
resolution:                    # the optimum is re-evaluated on the thesis grid
  span_elements: 100
  time_steps: 1000
