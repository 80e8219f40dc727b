name: wang_russell_dragonfly
species: dragonfly of Wang & Russell 2007 (tethered hover; morphology as Libellula pulchella)
description: >
  The dragonfly of Wang & Russell 2007 (J. Exp. Biol. / PRL) as re-described by
  jpecquet/dragonfly-flight-control (MIT), docs/validation/wang2007.md, Table 1 (commit cf19b0a);
  ../shared/validation/wang_russell_2007/. Only the chord at 2/3 span (10.3 mm) is the paper's;
  spans and areas were scaled from a reference image, the body mass is an allometric estimate.
  Tear-drop planforms with the mean chord = area / span.
sources:
  body_mass_mg: jpecquet/dragonfly-flight-control, wang2007 Table 1 (allometric estimate from the forewing span, Wakeling 1997 data)
  wing.span_mm: jpecquet/dragonfly-flight-control, wang2007 Table 1
  wing.mean_chord_mm: forewing area 380 mm^2 / span 46 mm (same Table 1)
  hindwing.span_mm: jpecquet/dragonfly-flight-control, wang2007 Table 1
  hindwing.mean_chord_mm: hindwing area 440 mm^2 / span 43 mm (same Table 1)
borrowed:
  wing.mass_mg: 1 % of the body mass, the thesis dragonfly's rule (Table 5-2); not measured
  hindwing.mass_mg: 1 % of the body mass, the thesis dragonfly's rule (Table 5-2); not measured
  wing.drag_coefficient_0: the thesis dragonfly's forewing (Table 3-4)
  wing.drag_coefficient_90: the thesis dragonfly's forewing (Table 3-4)
  hindwing.drag_coefficient_0: the thesis dragonfly's hindwing (Table 3-4)
  hindwing.drag_coefficient_90: the thesis dragonfly's hindwing (Table 3-4)
  wing.rotational_coefficient: the thesis's C_r = pi (Table 3-4)
  hindwing.rotational_coefficient: the thesis's C_r = pi (Table 3-4)
  wing.viscous_torque_mu1: the thesis's mu1 = mu2 = 0.2 (below Eq. 3-22)
  wing.viscous_torque_mu2: the thesis's mu1 = mu2 = 0.2 (below Eq. 3-22)
  hindwing.viscous_torque_mu1: the thesis's mu1 = mu2 = 0.2 (below Eq. 3-22)
  hindwing.viscous_torque_mu2: the thesis's mu1 = mu2 = 0.2 (below Eq. 3-22)
  wing.thickness_mm: 0.1 mm as the thesis's cases (docs/MODEL.md section 2)
  hindwing.thickness_mm: 0.1 mm as the thesis's cases (docs/MODEL.md section 2)
insect:
  body_mass_mg: 620.0
  wing:
    span_mm: 46.0
    mean_chord_mm: 8.26087
    mass_mg: 6.2
    thickness_mm: 0.1
    shape: tear_drop
    drag_coefficient_0: 0.12
    drag_coefficient_90: 2.71
    rotational_coefficient: 3.141592653589793
    viscous_torque_mu1: 0.2
    viscous_torque_mu2: 0.2
  hindwing:
    span_mm: 43.0
    mean_chord_mm: 10.23256
    mass_mg: 6.2
    thickness_mm: 0.1
    shape: tear_drop
    drag_coefficient_0: 0.14
    drag_coefficient_90: 2.85
    rotational_coefficient: 3.141592653589793
    viscous_torque_mu1: 0.2
    viscous_torque_mu2: 0.2
