name: hawkmoth
species: Manduca sexta (hawk moth)
description: The thesis's hawk moth (Faisal 2016, Appendix A), one wing pair, tear-drop planform (Eq. 3-1).
sources:
  body_mass_mg: Faisal 2016, Table 5-1 (data of its ref. 135)
  wing.span_mm: Faisal 2016, Table 5-1
  wing.mean_chord_mm: Faisal 2016, Table 5-1
  wing.mass_mg: Faisal 2016, Table 5-1
  wing.drag_coefficient_0: Faisal 2016, Table 3-4
  wing.drag_coefficient_90: Faisal 2016, Table 3-4
  wing.rotational_coefficient: Faisal 2016, Table 3-4 (C_r = pi)
  wing.viscous_torque_mu1: Faisal 2016, below Eq. 3-22 (mu1 = mu2 = 0.2, its ref. 147)
  wing.viscous_torque_mu2: Faisal 2016, below Eq. 3-22
borrowed:
  wing.thickness_mm: not given by the thesis; 0.1 mm as in its cases (docs/MODEL.md section 2)
insect:
  body_mass_mg: 1648.0
  wing:
    span_mm: 51.9
    mean_chord_mm: 18.26
    mass_mg: 47.0
    thickness_mm: 0.1
    shape: tear_drop
    drag_coefficient_0: 0.07
    drag_coefficient_90: 3.06
    rotational_coefficient: 3.141592653589793
    viscous_torque_mu1: 0.2
    viscous_torque_mu2: 0.2
