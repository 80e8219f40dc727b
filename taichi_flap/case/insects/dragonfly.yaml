name: dragonfly
species: dragonfly of the thesis (Faisal 2016, Appendix A)
description: The thesis's dragonfly, fore- and hindwing in tandem (thesis 3.2.2), tear-drop planforms (Eq. 3-1).
sources:
  body_mass_mg: Faisal 2016, Table 5-2
  wing.span_mm: Faisal 2016, Table 5-2
  wing.mean_chord_mm: Faisal 2016, Table 5-2
  wing.mass_mg: Faisal 2016, Table 5-2 (1 % of the body mass)
  wing.drag_coefficient_0: Faisal 2016, Table 3-4 (forewing)
  wing.drag_coefficient_90: Faisal 2016, Table 3-4 (forewing)
  hindwing.span_mm: Faisal 2016, Table 5-2
  hindwing.mean_chord_mm: Faisal 2016, Table 5-2
  hindwing.mass_mg: Faisal 2016, Table 5-2 (1 % of the body mass)
  hindwing.drag_coefficient_0: Faisal 2016, Table 3-4 (hindwing)
  hindwing.drag_coefficient_90: Faisal 2016, Table 3-4 (hindwing)
  wing.rotational_coefficient: Faisal 2016, Table 3-4 (C_r = pi)
  wing.viscous_torque_mu1: Faisal 2016, below Eq. 3-22 (mu1 = mu2 = 0.2, its ref. 147)
  wing.viscous_torque_mu2: Faisal 2016, below Eq. 3-22
  hindwing.viscous_torque_mu1: Faisal 2016, below Eq. 3-22
  hindwing.viscous_torque_mu2: Faisal 2016, below Eq. 3-22
  hindwing.rotational_coefficient: Faisal 2016, Table 3-4 (C_r = pi)
borrowed:
  wing.thickness_mm: not given by the thesis; 0.1 mm as in its cases (docs/MODEL.md section 2)
  hindwing.thickness_mm: not given by the thesis; 0.1 mm as in its cases (docs/MODEL.md section 2)
insect:
  body_mass_mg: 121.9
  wing:
    span_mm: 27.85
    mean_chord_mm: 5.88
    mass_mg: 1.219
    thickness_mm: 0.1
    shape: tear_drop
    drag_coefficient_0: 0.12
    drag_coefficient_90: 2.71
    rotational_coefficient: 3.141592653589793
    viscous_torque_mu1: 0.2
    viscous_torque_mu2: 0.2
  hindwing:
    span_mm: 26.9
    mean_chord_mm: 7.68
    mass_mg: 1.219
    thickness_mm: 0.1
    shape: tear_drop
    drag_coefficient_0: 0.14
    drag_coefficient_90: 2.85
    rotational_coefficient: 3.141592653589793
    viscous_torque_mu1: 0.2
    viscous_torque_mu2: 0.2
