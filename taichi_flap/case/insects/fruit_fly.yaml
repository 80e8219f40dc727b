name: fruit_fly
species: Drosophila melanogaster (fruit fly, wild type Canton S)
description: >
  Outside the thesis. Morphology of tethered wild-type Canton S flies (N = 10) of Barton et al.
  2005, J. Exp. Biol. 208:549-560, Table 3 (means; body mass 1.10 +- 0.15 mg, wing length
  2.41 +- 0.16 mm, wing area 2.00 +- 0.13 mm^2 per wing; at maximum locomotor capacity they flapped at
  221 Hz with a stroke amplitude of 176 deg). Drag coefficients from the robotic fly wing of
  Dickinson, Lehmann & Sane 1999, Science 284:1954 (C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg)
  at alpha = 0 and 90 deg). Tear-drop planform with the mean chord = area / length.
sources:
  body_mass_mg: Barton et al. 2005, J. Exp. Biol. 208:549, Table 3 (wild type)
  wing.span_mm: Barton et al. 2005, Table 3 (wing length)
  wing.mean_chord_mm: Barton et al. 2005, Table 3 (wing area 2.00 mm^2 / wing length 2.41 mm)
  wing.drag_coefficient_0: Dickinson, Lehmann & Sane 1999, C_D(0) = 1.92 - 1.55 cos(-9.82 deg)
  wing.drag_coefficient_90: Dickinson, Lehmann & Sane 1999, C_D(90 deg) = 1.92 - 1.55 cos(173.78 deg)
borrowed:
  wing.mass_mg: 1 % of the body mass, the thesis dragonfly's rule (Table 5-2); not measured in the source
  wing.rotational_coefficient: the thesis's C_r = pi (Table 3-4)
  wing.viscous_torque_mu1: the thesis's mu1 = mu2 = 0.2 (below Eq. 3-22)
  wing.viscous_torque_mu2: the thesis's mu1 = mu2 = 0.2 (below Eq. 3-22)
  wing.thickness_mm: the thesis's 0.1 mm (docs/MODEL.md section 2); not measured
insect:
  body_mass_mg: 1.10
  wing:
    span_mm: 2.41
    mean_chord_mm: 0.82988
    mass_mg: 0.011
    thickness_mm: 0.1
    shape: tear_drop
    drag_coefficient_0: 0.3927
    drag_coefficient_90: 3.4609
    rotational_coefficient: 3.141592653589793
    viscous_torque_mu1: 0.2
    viscous_torque_mu2: 0.2
