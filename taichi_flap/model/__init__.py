"""The model as data: the 14 kinematic parameters (`parameters`), the option table (`options`), the
insect, its wings and the model inputs (`insect`), the kinematic forms (`kinematic_forms`) and the
flight modes (`flight`). Stdlib and NumPy only; every other room reads its facts from here.

The names of `insect` (Insect, Wing, ModelOptions, FlightCondition, Resolution, ...) are re-exported,
so `from taichi_flap import model; model.Insect(...)` reads as before.
"""
from .insect import *  # noqa: F401,F403  (the public model inputs)
from .insect import (AIR_DENSITY, AREA_QUADRATURE_POINTS, DRAGONFLY_EDGES, GRAVITY, HAWKMOTH_LOWER,
    HAWKMOTH_UPPER, REAL_WING_SCALINGS, SECTION_LIFT_SLOPE, SHAPES, WINGS_PER_PAIR)
